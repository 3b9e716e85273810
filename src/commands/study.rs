//! `activenem study`: whole runs of a scene charted for cost against
//! accuracy. `study precision` runs the scene over a ladder of choices
//! (families: the mesh, the element order, the two traded against each
//! other, the time step, the closure, the defect-regime remedy; each
//! family varies one choice about the scene's own setting) and one
//! reference run, the finest rung of every family at once, as one sweep (finished runs are reused), then
//! writes each run's cost (CPU seconds of its simulation) and the error of
//! each observable against the reference: `precision.parquet`,
//! `precision.md` and one work-precision chart per observable.

use super::sweep::{Runner, execute};
use activenem_analyze::validation::{OBSERVABLES, TIMED, observe_run};
use activenem_analyze::{
    StabilityPoint, WorkPrecisionAxes, WorkPrecisionPoint, stability_map, work_precision_chart_with,
};
use activenem_ground::ogrid::Resolution;
use activenem_schemas::scenario::{ClosureModel, Scenario};
use activenem_schemas::staged::Staged;
use activenem_schemas::tables::{
    PrecisionRow, StabilityRow, TableMeta, table_path, write_table_staged,
};
use activenem_sweep::manifest::{self, State};
use activenem_sweep::spec::{Plan, Point, SlurmSpec};
use anyhow::{Context, bail};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `activenem study`.
#[derive(Debug, clap::Args)]
pub struct StudyArgs {
    #[command(subcommand)]
    command: StudyCommand,
}

#[derive(Debug, clap::Subcommand)]
enum StudyCommand {
    /// Work against precision for whole runs: the scene over a ladder of
    /// meshes, element orders (alone and traded for elements), time steps,
    /// closures and the defect-regime remedy, and a reference
    /// run finest in all; each run's CPU seconds against the error of each
    /// observable (precision.parquet, precision.md, one chart per
    /// observable; failed runs are marked with how they failed).
    Precision(PrecisionArgs),
    /// The cheapest configuration of a scene that meets a tolerance on an
    /// observable: the precision study (finished runs reused), then the
    /// cheapest run with the exact closure within the tolerance, its time
    /// step raised and its closure changed where the study shows that
    /// moves the observable by less than a tenth of the tolerance and than
    /// what the run's own error leaves of it; that
    /// configuration is run and its error and cost written beside the
    /// scene's own (recommend.md).
    Recommend(PrecisionArgs),
    /// Where the scene's runs fail: a map over one parameter's values and
    /// the time step, each run to a fixed time, with how each failed run
    /// stopped (lam1 guard at a node or a quadrature point, NaN, solver,
    /// contact) and the largest dt that ran through per value
    /// (stability.parquet, stability.md, the map as PNG and SVG).
    Stability(StabilityArgs),
}

/// The flags every study shares.
#[derive(Debug, clap::Args)]
pub struct StudyOutput {
    /// Only list the study's runs and exit.
    #[arg(long)]
    pub list: bool,
    /// Where and how many runs at once.
    #[command(flatten)]
    pub runner: Runner,
    /// Output folder: runs under DIR/runs/<run>, the table, the report and
    /// the charts [default: out/study/<scene name> for precision and
    /// recommend, out/study/<scene name>_stability_<key> for stability].
    #[arg(short, long, value_name = "DIR")]
    pub output: Option<PathBuf>,
}

/// Arguments of `activenem study stability`.
#[derive(Debug, clap::Args)]
pub struct StabilityArgs {
    /// The scene: a scenario file.
    pub scenario: PathBuf,
    /// The parameter the map spans and its values, `KEY=V1,V2,...`: any
    /// scenario key, e.g. `physics.zeta=0.5,0.7,1,2` or
    /// `discretisation.k=2,3,4`.
    #[arg(long, value_name = "KEY=V1,V2,...")]
    pub over: String,
    /// The time steps tried at every value, comma-separated (model time
    /// units, > 0) [default: the scene's dt times 1/4, 1/2, 1, 2, 4, 8].
    #[arg(long, value_delimiter = ',', value_name = "LIST")]
    pub dt: Vec<f64>,
    /// The model time a run must reach to count as stable (> 0), rounded
    /// up to a whole number of the largest dt [default: 100, or the
    /// scene's run.t_end if shorter].
    #[arg(long, value_name = "T")]
    pub t_end: Option<f64>,
    /// Scenario overrides for every run, e.g. `--set physics.alpha=4.8`.
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub sets: Vec<String>,
    /// The runs, where they go and how they execute.
    #[command(flatten)]
    pub out: StudyOutput,
}

/// The families a precision study can ladder.
const FAMILIES: [&str; 6] = ["mesh", "k", "k-mesh", "dt", "closure", "remedy"];

/// Arguments of `activenem study precision`.
#[derive(Debug, clap::Args)]
pub struct PrecisionArgs {
    /// The scene: a scenario file. Its own discretisation is the middle
    /// of every family.
    pub scenario: PathBuf,
    /// An observable whose error is charted (repeatable): r_eq, r_o_max
    /// (the overshoot of a fixed point), period, amplitude, settle_time,
    /// m_o, events_per_cycle, lam1_max_end, r_o_at:T, m_o_at:T,
    /// u_max_at:T (the largest fluid speed), f_r_at:T (the force on the
    /// object along the outward radius), defects_at:T (the bulk's +-1/2
    /// defects) or events_by:T (defect events up to T; model time T)
    /// [default: r_eq].
    #[arg(long = "observable", value_name = "OBS")]
    pub observables: Vec<String>,
    /// The families laddered, comma-separated: `mesh` (n_theta x n_r times
    /// 2/3, 1, 4/3, 2), `k` (k - 1 to k + 1, within 2..=7), `k-mesh` (order
    /// traded for elements: k + 1 on the mesh times 1/2 and 2/3, k - 1 on
    /// it times 4/3 and 2), `dt` (dt times 4, 2, 1, 1/2; 5 or 3 for the 4
    /// where 4 dt does not divide run.output_interval), `closure`
    /// (physics.closure: bingham, fitted-12, fitted-6, quadratic), `remedy`
    /// (the defect regime's: interpolant dips and nodes a hair outside the
    /// physical set not projected, dips = "stop" and node_dip_limit = 0;
    /// and, where the scene clusters its rays, no clustering).
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "LIST",
        default_value = "mesh,k,k-mesh,dt,closure,remedy"
    )]
    pub families: Vec<String>,
    /// Scenario overrides for every run, e.g. `--set run.t_end=800`.
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub sets: Vec<String>,
    /// A tolerance on the observable's error (same unit as the
    /// observable, > 0): drawn on the charts, and the report names the
    /// cheapest run within it [default: none].
    #[arg(long, value_name = "TOL")]
    pub tol: Option<f64>,
    /// The runs, where they go and how they execute.
    #[command(flatten)]
    pub out: StudyOutput,
}

/// `activenem study ...`.
pub fn study(args: StudyArgs) -> anyhow::Result<ExitCode> {
    match args.command {
        StudyCommand::Precision(a) => precision(a),
        StudyCommand::Recommend(a) => recommend(a),
        StudyCommand::Stability(a) => stability(a),
    }
}

/// One choice of the discretisation.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Choice {
    k: usize,
    n_theta: usize,
    n_r: usize,
    dt: f64,
    closure: ClosureModel,
    remedy: Remedy,
}

/// The defect regime's remedy in a run of the study: the scene's own, or
/// one part of it taken away.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Remedy {
    /// As the scene sets it.
    Scene,
    /// Interpolant dips stop the run (`dips = "stop"`) and so does every
    /// negative node (`node_dip_limit = 0`).
    NoProjection,
    /// Rays neither clustered toward the far side nor at the contact point.
    NoClustering,
}

impl Remedy {
    const ALL: [Remedy; 3] = [Remedy::Scene, Remedy::NoProjection, Remedy::NoClustering];

    /// The table's name of it.
    fn name(self) -> &'static str {
        match self {
            Remedy::Scene => "scene",
            Remedy::NoProjection => "no projection",
            Remedy::NoClustering => "no clustering",
        }
    }

    /// The run folder's suffix.
    fn suffix(self) -> &'static str {
        match self {
            Remedy::Scene => "",
            Remedy::NoProjection => "_noproject",
            Remedy::NoClustering => "_nocluster",
        }
    }

    fn sets(self) -> Vec<String> {
        match self {
            Remedy::Scene => Vec::new(),
            Remedy::NoProjection => vec![
                "discretisation.solver.dips=\"stop\"".into(),
                "discretisation.solver.node_dip_limit=0".into(),
            ],
            Remedy::NoClustering => vec![
                "discretisation.ray_clustering=0".into(),
                "discretisation.contact_clustering=0".into(),
            ],
        }
    }
}

impl Choice {
    fn of(s: &Scenario) -> Self {
        let d = &s.discretisation;
        Self {
            k: d.k as usize,
            n_theta: d.n_theta as usize,
            n_r: d.n_r as usize,
            dt: d.dt,
            closure: s.physics.closure,
            remedy: Remedy::Scene,
        }
    }

    /// The run folder's name (the closure named when it is not the exact
    /// one).
    fn name(&self) -> String {
        let closure = match self.closure {
            ClosureModel::Bingham => String::new(),
            other => format!("_{}", other.name()),
        };
        format!(
            "k{}_{}x{}_dt{}{closure}{}",
            self.k,
            self.n_theta,
            self.n_r,
            self.dt,
            self.remedy.suffix()
        )
    }

    fn sets(&self) -> Vec<String> {
        let mut v = vec![
            format!("discretisation.k={}", self.k),
            format!("discretisation.n_theta={}", self.n_theta),
            format!("discretisation.n_r={}", self.n_r),
            format!("discretisation.dt={}", self.dt),
            format!("physics.closure=\"{}\"", self.closure.name()),
        ];
        v.extend(self.remedy.sets());
        v
    }

    /// This choice on the mesh scaled by `m` each way (`n_theta` to a
    /// multiple of 4).
    fn scaled(self, m: f64) -> Self {
        Self {
            n_theta: rays(self.n_theta, m),
            n_r: ((self.n_r as f64 * m).round() as usize).max(1),
            ..self
        }
    }
}

/// A rung: a family, its setting and the choice it makes.
#[derive(Debug, Clone)]
struct Rung {
    family: String,
    label: String,
    choice: Choice,
}

/// `n_theta` scaled by `f`, to a multiple of 4 (a quadrant of rays each).
fn rays(n_theta: usize, f: f64) -> usize {
    ((n_theta as f64 * f / 4.0).round() as usize).max(1) * 4
}

/// The ladder about the scene's choice `base`, and the reference: the
/// finest rung of every family at once (k + 1, twice the elements each way,
/// half the step, the scene's remedy), so no rung is finer than it in any
/// choice. `clustered`: whether the scene clusters its rays (the remedy
/// family then also runs without).
fn ladder(
    base: Choice,
    output_interval: f64,
    clustered: bool,
    families: &[String],
) -> anyhow::Result<(Vec<Rung>, Rung)> {
    let mut rungs = Vec::new();
    for f in families {
        match f.as_str() {
            "mesh" => {
                for m in [2.0 / 3.0, 1.0, 4.0 / 3.0, 2.0] {
                    let c = base.scaled(m);
                    rungs.push(Rung {
                        family: "mesh".into(),
                        label: format!("{} x {}", c.n_theta, c.n_r),
                        choice: c,
                    });
                }
            }
            "k" => {
                for k in base.k.saturating_sub(1)..=base.k + 1 {
                    if Resolution::K.contains(&k) {
                        rungs.push(Rung {
                            family: "k".into(),
                            label: format!("k = {k}"),
                            choice: Choice { k, ..base },
                        });
                    }
                }
            }
            "dt" => {
                // the coarsest rung: 4 dt, or 5 or 3 dt where 4 dt does not
                // divide the output interval (a scenario rule)
                let whole = |m: f64| {
                    let steps = output_interval / (base.dt * m);
                    (steps - steps.round()).abs() < 1e-9 && steps.round() >= 1.0
                };
                let coarse = [4.0, 5.0, 3.0].into_iter().find(|&m| whole(m));
                for m in coarse.into_iter().chain([2.0, 1.0, 0.5]) {
                    let dt = base.dt * m;
                    rungs.push(Rung {
                        family: "dt".into(),
                        label: format!("dt = {dt}"),
                        choice: Choice { dt, ..base },
                    });
                }
            }
            "k-mesh" => {
                // the scene's own choice is the k and mesh families' rung
                let traded = [(1, 0.5), (1, 2.0 / 3.0), (-1, 4.0 / 3.0), (-1, 2.0)];
                for (dk, m) in traded {
                    let k = base.k as i64 + dk;
                    if k < 0 || !Resolution::K.contains(&(k as usize)) {
                        continue;
                    }
                    let c = Choice {
                        k: k as usize,
                        ..base.scaled(m)
                    };
                    rungs.push(Rung {
                        family: "k-mesh".into(),
                        label: format!("k = {k}, {} x {}", c.n_theta, c.n_r),
                        choice: c,
                    });
                }
            }
            "remedy" => {
                for remedy in Remedy::ALL {
                    if remedy == Remedy::NoClustering && !clustered {
                        continue;
                    }
                    rungs.push(Rung {
                        family: "remedy".into(),
                        label: remedy.name().into(),
                        choice: Choice { remedy, ..base },
                    });
                }
            }
            "closure" => {
                for closure in ClosureModel::ALL {
                    rungs.push(Rung {
                        family: "closure".into(),
                        label: closure.name().into(),
                        choice: Choice { closure, ..base },
                    });
                }
            }
            other => bail!(
                "--families: `{other}` is not a family (allowed: {})",
                FAMILIES.join(", ")
            ),
        }
    }
    let reference = Choice {
        k: (base.k + 1).min(*Resolution::K.end()),
        n_theta: base.n_theta * 2,
        n_r: base.n_r * 2,
        dt: base.dt / 2.0,
        closure: ClosureModel::Bingham,
        remedy: Remedy::Scene,
    };
    let reference = Rung {
        family: "reference".into(),
        label: format!(
            "k = {}, {} x {}, dt = {}, {}",
            reference.k,
            reference.n_theta,
            reference.n_r,
            reference.dt,
            reference.closure.name()
        ),
        choice: reference,
    };
    Ok((rungs, reference))
}

/// Checks an observable's name against what [`observe_run`] reads.
fn check_observable(name: &str) -> anyhow::Result<()> {
    let timed = TIMED.iter().find_map(|p| name.strip_prefix(p));
    match timed {
        Some(t) if t.parse::<f64>().is_ok_and(f64::is_finite) => Ok(()),
        Some(t) => bail!("--observable {name}: `{t}` is not a time (model time units)"),
        None if OBSERVABLES.contains(&name) => Ok(()),
        None => {
            let timed: Vec<String> = TIMED.iter().map(|p| format!("{p}T")).collect();
            bail!(
                "--observable {name}: not an observable (allowed: {}, {})",
                OBSERVABLES.join(", "),
                timed.join(", ")
            )
        }
    }
}

/// `activenem study precision`.
pub fn precision(a: PrecisionArgs) -> anyhow::Result<ExitCode> {
    Ok(match precision_study(&a)? {
        Ok(_) => ExitCode::SUCCESS,
        Err(code) => code,
    })
}

/// A finished precision study.
struct Study {
    /// The scene, resolved.
    scene: Scenario,
    /// Its folder.
    dir: PathBuf,
    /// The observables, the first one the recommendation's.
    observables: Vec<String>,
    /// The table.
    rows: Vec<PrecisionRow>,
}

/// Runs (or reuses) the study's runs and writes its table, report and
/// charts. `Err(code)` when there is nothing further to do: `--list`, an
/// interruption, or a reference without a value.
fn precision_study(a: &PrecisionArgs) -> anyhow::Result<Result<Study, ExitCode>> {
    let observables = if a.observables.is_empty() {
        vec!["r_eq".to_string()]
    } else {
        a.observables.clone()
    };
    for o in &observables {
        check_observable(o)?;
    }
    if let Some(t) = a.tol
        && !(t.is_finite() && t > 0.0)
    {
        bail!("--tol {t}: must be finite and > 0 (the observable's unit)");
    }
    let scene = super::sim::load_scenario(Some(&a.scenario), &a.sets, None)
        .with_context(|| format!("the scene {}", a.scenario.display()))?;
    let base = Choice::of(&scene);
    let clustered =
        scene.discretisation.ray_clustering > 0.0 || scene.discretisation.contact_clustering > 0.0;
    let (rungs, reference) = ladder(base, scene.run.output_interval, clustered, &a.families)?;
    let dir = a
        .out
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/study").join(&scene.name));
    // one run per distinct choice; the reference last
    let mut runs: Vec<Choice> = Vec::new();
    for c in rungs.iter().chain([&reference]).map(|r| r.choice) {
        if !runs.contains(&c) {
            runs.push(c);
        }
    }
    if a.out.list {
        println!(
            "study precision of {} ({} runs; the scene's own choice: {}):",
            scene.name,
            runs.len(),
            base.name()
        );
        for r in rungs.iter().chain([&reference]) {
            println!("  {:<10} {:<28} run {}", r.family, r.label, r.choice.name());
        }
        return Ok(Err(ExitCode::SUCCESS));
    }
    if let Err(code) = run_choices(a, &scene, &runs, &dir)? {
        return Ok(Err(code));
    }
    // the table: every rung (and the reference) times every observable
    let mut rows = Vec::new();
    let reference_values: Vec<Option<f64>> = observables
        .iter()
        .map(|o| observe(&dir, &reference.choice, o))
        .collect::<anyhow::Result<_>>()?;
    for r in rungs.iter().chain([&reference]) {
        let st = manifest::read_status(&dir, &r.choice.name());
        for (o, reference_value) in observables.iter().zip(&reference_values) {
            let value = observe(&dir, &r.choice, o)?;
            rows.push(PrecisionRow {
                family: r.family.clone(),
                rung: r.label.clone(),
                run: r.choice.name(),
                k: r.choice.k as u32,
                n_theta: r.choice.n_theta as u32,
                n_r: r.choice.n_r as u32,
                dt: r.choice.dt,
                closure: r.choice.closure.name().to_string(),
                remedy: r.choice.remedy.name().to_string(),
                state: st.state.as_str().to_string(),
                failure: if st.state == State::Failed {
                    Some(st.failure.clone().unwrap_or_else(|| "failed".into()))
                } else {
                    None
                },
                t_reached: st.t_reached,
                sim_cpu_s: st.sim_cpu_s,
                wall_s: st.wall_time_s,
                observable: o.clone(),
                value,
                reference: *reference_value,
                error: value.zip(*reference_value).map(|(v, r)| (v - r).abs()),
            });
        }
    }
    let mut staged = Staged::new();
    let parquet = table_path::<PrecisionRow>(&dir);
    let mut meta = TableMeta::new(scene.to_toml(), String::new());
    meta.extra.push(("study".into(), "precision".into()));
    write_table_staged(&mut staged, &parquet, &rows, &meta)?;
    let mut charts = Vec::new();
    for o in &observables {
        let points: Vec<WorkPrecisionPoint> = rows
            .iter()
            .filter(|r| &r.observable == o && r.family != "reference")
            .filter_map(|r| {
                Some(WorkPrecisionPoint {
                    // the traded family is two lines, one per order
                    method: if r.family == "k-mesh" {
                        format!("k-mesh, k = {}", r.k)
                    } else {
                        r.family.clone()
                    },
                    cost: r.sim_cpu_s?,
                    error: r.error.unwrap_or(f64::NAN),
                    failure: r.failure.clone(),
                })
            })
            .collect();
        let stem = dir.join(format!("precision_{}", o.replace(':', "_")));
        let files = work_precision_chart_with(
            &points,
            &format!("{}: |{o} - reference| against cost", scene.name),
            WorkPrecisionAxes {
                cost: "CPU time of the simulation [s]",
                error: &format!("|{o} - {o}_reference|"),
                tolerance: a.tol,
            },
            &stem,
        )?;
        charts.extend(files);
    }
    let md = dir.join("precision.md");
    staged.write(
        &md,
        report(&scene, a, &observables, &rows, &reference).as_bytes(),
    )?;
    staged
        .commit()
        .map_err(|(p, e)| anyhow::anyhow!("{}: {e}", p.display()))?;
    let failed = rows
        .iter()
        .filter(|r| r.state == "failed" && r.observable == observables[0])
        .count();
    println!(
        "study precision of {}: {} runs ({failed} failed); reference {}",
        scene.name,
        runs.len(),
        reference.label
    );
    println!("table: {}\nreport: {}", parquet.display(), md.display());
    for c in charts
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
    {
        println!("chart: {}", c.display());
    }
    if reference_values.iter().any(Option::is_none) {
        eprintln!(
            "the reference run ({}) has no value of every observable: see {}",
            reference.label,
            manifest::run_dir(&dir, &reference.choice.name())
                .join("sweep.log")
                .display()
        );
        return Ok(Err(ExitCode::from(1)));
    }
    Ok(Ok(Study {
        scene,
        dir,
        observables,
        rows,
    }))
}

/// Runs the choices of the study (finished runs reused) into `dir`.
/// `Err(code)` when interrupted.
fn run_choices(
    a: &PrecisionArgs,
    scene: &Scenario,
    runs: &[Choice],
    dir: &Path,
) -> anyhow::Result<Result<(), ExitCode>> {
    let named: Vec<(String, Vec<String>)> = runs.iter().map(|c| (c.name(), c.sets())).collect();
    run_named(
        &a.scenario,
        &a.sets,
        &format!("precision_{}", scene.name),
        &named,
        dir,
        a.out.runner,
    )
}

/// Runs the scene with each named list of overrides (after `sets`) into
/// `dir` as one sweep, finished runs reused; a run the scenario rules
/// reject is recorded as failed with its reason. `Err(code)` when
/// interrupted.
fn run_named(
    scene: &Path,
    sets: &[String],
    plan_name: &str,
    runs: &[(String, Vec<String>)],
    dir: &Path,
    runner: Runner,
) -> anyhow::Result<Result<(), ExitCode>> {
    let points: Vec<Point> = runs
        .iter()
        .map(|(name, own)| {
            let mut all = sets.to_vec();
            all.extend(own.iter().cloned());
            let scenario = super::sim::load_scenario(Some(scene), &all, None)
                .map(|s| s.to_toml())
                .map_err(|e| format!("{e:#}"));
            Point {
                name: name.clone(),
                params: Vec::new(),
                step: None,
                chain: None,
                prev: None,
                scenario,
            }
        })
        .collect();
    let plan = Plan {
        name: plan_name.to_string(),
        keys: Vec::new(),
        points,
        slurm: SlurmSpec::default(),
    };
    // a choice the solver or the mesh cannot take is a result of the study
    // (a failed run), not a reason to run nothing
    execute(&plan, scene, dir, &runner.execution(true))?;
    if super::safety::interrupt_flag().load(std::sync::atomic::Ordering::Relaxed) {
        eprintln!("interrupted: rerun the same command to continue (finished runs are reused)");
        return Ok(Err(ExitCode::from(super::safety::INTERRUPTED)));
    }
    Ok(Ok(()))
}

/// A measured configuration of the recommendation's table.
struct Measured {
    what: &'static str,
    choice: Choice,
    value: Option<f64>,
    error: Option<f64>,
    cpu: Option<f64>,
}

/// The choice of a table row.
fn choice_of(r: &PrecisionRow) -> Choice {
    Choice {
        k: r.k as usize,
        n_theta: r.n_theta as usize,
        n_r: r.n_r as usize,
        dt: r.dt,
        closure: ClosureModel::ALL
            .into_iter()
            .find(|c| c.name() == r.closure)
            .unwrap_or_default(),
        remedy: Remedy::ALL
            .into_iter()
            .find(|m| m.name() == r.remedy)
            .unwrap_or(Remedy::Scene),
    }
}

/// `activenem study recommend`.
pub fn recommend(a: PrecisionArgs) -> anyhow::Result<ExitCode> {
    let Some(tol) = a.tol else {
        bail!("study recommend needs --tol TOL (the largest error allowed, the observable's unit)");
    };
    let study = match precision_study(&a)? {
        Ok(s) => s,
        Err(code) => return Ok(code),
    };
    let o = &study.observables[0];
    let rows: Vec<&PrecisionRow> = study
        .rows
        .iter()
        .filter(|r| &r.observable == o && r.state == "done")
        .collect();
    let cpu = |r: &PrecisionRow| r.sim_cpu_s.unwrap_or(f64::INFINITY);
    let base = Choice::of(&study.scene);
    // 1. the cheapest measured run with the exact closure within the
    // tolerance (an approximate closure's error may happen to offset the
    // discretisation's in one observable: it is weighed on its own below)
    let Some(best) = rows
        .iter()
        .filter(|r| {
            r.family != "reference"
                && r.closure == ClosureModel::Bingham.name()
                && r.remedy == Remedy::Scene.name()
                && r.error.is_some_and(|e| e <= tol)
        })
        .min_by(|x, y| cpu(x).total_cmp(&cpu(y)))
    else {
        println!(
            "no run of the study is within {tol:e} of the reference in {o}: see {}",
            study.dir.join("precision.md").display()
        );
        return Ok(ExitCode::from(1));
    };
    let mut pick = choice_of(best);
    // what the error may still grow by: tol less the run's own error; a
    // change of step or closure may take a tenth of tol at most, and no
    // more than is left
    let mut slack = tol - best.error.unwrap_or(tol);
    let in_family =
        |f: &str| -> Vec<&&PrecisionRow> { rows.iter().filter(|r| r.family == f).collect() };
    // 2. the largest step whose change of the observable from the pick's
    // own step (in the dt family) fits
    let dts = in_family("dt");
    if let Some(own) = dts.iter().find(|r| r.dt == pick.dt).and_then(|r| r.value)
        && let Some((r, change)) = dts
            .iter()
            .filter(|r| r.dt > pick.dt)
            .filter_map(|r| r.value.map(|v| (r, (v - own).abs())))
            .filter(|(_, change)| *change <= (tol / 10.0).min(slack))
            .max_by(|x, y| x.0.dt.total_cmp(&y.0.dt))
    {
        pick.dt = r.dt;
        slack -= change;
    }
    // 3. the cheapest closure whose change from the exact one fits
    let closures = in_family("closure");
    if let Some(exact) = closures
        .iter()
        .find(|r| r.closure == ClosureModel::Bingham.name())
        .and_then(|r| r.value)
        && let Some(r) = closures
            .iter()
            .filter(|r| {
                r.value
                    .is_some_and(|v| (v - exact).abs() <= (tol / 10.0).min(slack))
            })
            .min_by(|x, y| cpu(x).total_cmp(&cpu(y)))
    {
        pick.closure = choice_of(r).closure;
    }
    // 4. run the pick (reused when the study has it) and measure it
    if let Err(code) = run_choices(&a, &study.scene, &[pick], &study.dir)? {
        return Ok(code);
    }
    let reference = rows
        .iter()
        .find(|r| r.family == "reference")
        .and_then(|r| r.value);
    let measured = |what, c: Choice| -> anyhow::Result<Measured> {
        let value = observe(&study.dir, &c, o)?;
        Ok(Measured {
            what,
            choice: c,
            value,
            error: value.zip(reference).map(|(v, r)| (v - r).abs()),
            cpu: manifest::read_status(&study.dir, &c.name()).sim_cpu_s,
        })
    };
    let table = [
        measured("the scene's own", base)?,
        measured(
            "cheapest run of the study within the tolerance",
            choice_of(best),
        )?,
        measured("recommended", pick)?,
    ];
    let mut md = format!(
        "# Recommended configuration: {} ({o} to {tol:e})\n\n\
         Written by `activenem study recommend {}`: the cheapest run of the precision \
         study with the exact closure within {tol:e} of the reference ({}), its time \
         step raised to the largest of the `dt` family, and its closure changed to the \
         cheapest of the `closure` family, where either moves {o} by at most {:e} (a \
         tenth of the tolerance) and by no more than the run's own error leaves of \
         it; then run. Errors are against the reference; cost is the simulation's CPU seconds.\n\n\
         | configuration | run | {o} | error | within {tol:e} | CPU s |\n|---|---|---|---|---|---|\n",
        study.scene.name,
        a.scenario.display(),
        fmt(reference, 6),
        tol / 10.0
    );
    for m in &table {
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} |
",
            m.what,
            m.choice.name(),
            fmt(m.value, 6),
            sci(m.error),
            match m.error {
                Some(e) if e <= tol => "yes",
                Some(_) => "no",
                None => "–",
            },
            fmt(m.cpu, 2)
        ));
    }
    let rec = &table[2];
    let own = &table[0];
    if let (Some(c), Some(c0)) = (rec.cpu, own.cpu) {
        md.push_str(&format!(
            "
The recommended configuration costs {:.2} times the scene's own.
",
            c / c0
        ));
    }
    let path = study.dir.join("recommend.md");
    let mut staged = Staged::new();
    staged.write(&path, md.as_bytes())?;
    staged
        .commit()
        .map_err(|(p, e)| anyhow::anyhow!("{}: {e}", p.display()))?;
    println!(
        "recommended for {} ({o} to {tol:e}): {} ({o} = {}, error {}, {} CPU s; the scene's own: error {}, {} CPU s)",
        study.scene.name,
        pick.name(),
        fmt(rec.value, 6),
        sci(rec.error),
        fmt(rec.cpu, 2),
        sci(own.error),
        fmt(own.cpu, 2)
    );
    println!("report: {}", path.display());
    Ok(if rec.error.is_some_and(|e| e <= tol) {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// `activenem study stability`.
pub fn stability(a: StabilityArgs) -> anyhow::Result<ExitCode> {
    let Some((key, values)) = a.over.split_once('=') else {
        bail!(
            "--over {}: expected KEY=V1,V2,... (e.g. physics.zeta=0.5,0.7,1)",
            a.over
        );
    };
    let values: Vec<&str> = values
        .split(',')
        .map(str::trim)
        .filter(|v| !v.is_empty())
        .collect();
    if values.is_empty() {
        bail!("--over {}: no values after `=`", a.over);
    }
    let scene = super::sim::load_scenario(Some(&a.scenario), &a.sets, None)
        .with_context(|| format!("the scene {}", a.scenario.display()))?;
    // a key or value the scene cannot take is a mistake on the command
    // line, not a point of the map (a time step it cannot take is)
    for v in &values {
        let mut sets = a.sets.clone();
        sets.push(format!("{key}={v}"));
        super::sim::load_scenario(Some(&a.scenario), &sets, None)
            .with_context(|| format!("--over {key}={v} (at the scene's own dt)"))?;
    }
    let dts: Vec<f64> = if a.dt.is_empty() {
        [0.25, 0.5, 1.0, 2.0, 4.0, 8.0]
            .iter()
            .map(|m| m * scene.discretisation.dt)
            .collect()
    } else {
        a.dt.clone()
    };
    if let Some(bad) = dts.iter().find(|d| !(d.is_finite() && **d > 0.0)) {
        bail!("--dt {bad}: every time step must be finite and > 0");
    }
    let t0 = a.t_end.unwrap_or(scene.run.t_end.min(100.0));
    if !(t0.is_finite() && t0 > 0.0) {
        bail!("--t-end {t0}: must be finite and > 0 (model time units)");
    }
    let dt_max = dts.iter().copied().fold(0.0, f64::max);
    let t_end = (t0 / dt_max - 1e-9).ceil().max(1.0) * dt_max;
    // about ten frames per run, on a whole number of the largest step
    let output = ((t_end / 10.0 / dt_max).round().max(1.0)) * dt_max;
    let short = key.rsplit('.').next().unwrap_or(key);
    let name = |v: &str, dt: f64| format!("{short}={v}_dt{dt}");
    let dir = a.out.output.clone().unwrap_or_else(|| {
        PathBuf::from("out/study").join(format!("{}_stability_{short}", scene.name))
    });
    let runs: Vec<(String, Vec<String>)> = values
        .iter()
        .flat_map(|v| {
            dts.iter().map(move |&dt| {
                (
                    name(v, dt),
                    vec![
                        format!("{key}={v}"),
                        format!("discretisation.dt={dt}"),
                        format!("run.t_end={t_end}"),
                        format!("run.output_interval={output}"),
                        format!("run.checkpoint_interval={t_end}"),
                    ],
                )
            })
        })
        .collect();
    if a.out.list {
        println!(
            "study stability of {} over {key} ({} runs, each to t = {t_end}):",
            scene.name,
            runs.len()
        );
        for (n, _) in &runs {
            println!("  {n}");
        }
        return Ok(ExitCode::SUCCESS);
    }
    if let Err(code) = run_named(
        &a.scenario,
        &a.sets,
        &format!("stability_{}_{short}", scene.name),
        &runs,
        &dir,
        a.out.runner,
    )? {
        return Ok(code);
    }
    let plan = manifest::read_plan(&dir)?;
    let mut rows = Vec::new();
    for v in &values {
        for &dt in &dts {
            let n = name(v, dt);
            let st = manifest::read_status(&dir, &n);
            let invalid = plan.point(&n).is_some_and(|p| p.scenario.is_err());
            rows.push(StabilityRow {
                key: key.to_string(),
                value: v.to_string(),
                x: v.parse::<f64>().ok().filter(|x| x.is_finite()),
                dt,
                t_end,
                state: st.state.as_str().to_string(),
                failure: match (st.state, invalid) {
                    (_, true) => Some("invalid scenario".into()),
                    (State::Failed, _) => {
                        Some(st.failure.clone().unwrap_or_else(|| "failed".into()))
                    }
                    _ => None,
                },
                t_reached: st.t_reached,
                sim_cpu_s: st.sim_cpu_s,
            });
        }
    }
    // a parameter with any value that is not a number is mapped by name
    let categories: Vec<String> = if rows.iter().any(|r| r.x.is_none()) {
        values
            .iter()
            .map(|v| v.trim_matches('"').to_string())
            .collect()
    } else {
        Vec::new()
    };
    let points: Vec<StabilityPoint> = rows
        .iter()
        .filter(|r| r.state == "done" || r.state == "failed")
        .filter(|r| r.failure.as_deref() != Some("invalid scenario"))
        .map(|r| StabilityPoint {
            // values by name are placed by their order
            x: match r.x {
                Some(x) if categories.is_empty() => x,
                _ => values.iter().position(|v| *v == r.value).unwrap_or(0) as f64,
            },
            dt: r.dt,
            failure: r.failure.clone(),
        })
        .collect();
    let mut staged = Staged::new();
    let parquet = table_path::<StabilityRow>(&dir);
    let mut meta = TableMeta::new(scene.to_toml(), String::new());
    meta.extra.push(("study".into(), "stability".into()));
    write_table_staged(&mut staged, &parquet, &rows, &meta)?;
    let stem = dir.join(format!("stability_{short}"));
    let files = stability_map(
        &points,
        key,
        &format!("{}: where runs to t = {t_end} stop", scene.name),
        &categories,
        &stem,
    )?;
    let md = dir.join("stability.md");
    let mut text = format!(
        "# Stability map: {} over {key}\n\nWritten by `activenem study stability {} --over {}`: \
         each run to t = {t_end}; `ran` reached it, otherwise how the run stopped and when.\n\n\
         | {key} | {} |\n|---|{}\n",
        scene.name,
        a.scenario.display(),
        a.over,
        dts.iter()
            .map(|d| format!("dt = {d}"))
            .collect::<Vec<_>>()
            .join(" | "),
        "---|".repeat(dts.len())
    );
    for v in &values {
        let cells: Vec<String> = rows
            .iter()
            .filter(|r| r.value == *v)
            .map(|r| match (&r.failure, r.state.as_str()) {
                (None, "done") => "ran".into(),
                (Some(f), _) => format!("{f} at t = {}", fmt(r.t_reached, 2)),
                (None, s) => s.to_string(),
            })
            .collect();
        text.push_str(&format!(
            "| {v} | {} |
",
            cells.join(" | ")
        ));
    }
    text.push_str(
        "
The largest dt that ran through:

",
    );
    for v in &values {
        let best = rows
            .iter()
            .filter(|r| r.value == *v && r.state == "done")
            .map(|r| r.dt)
            .fold(None, |m: Option<f64>, d| Some(m.map_or(d, |m| m.max(d))));
        text.push_str(&format!(
            "- {key} = {v}: {}\n",
            best.map_or("none of those tried".into(), |d| format!("dt = {d}"))
        ));
    }
    text.push_str(&format!("\n![map](stability_{short}.png)\n"));
    staged.write(&md, text.as_bytes())?;
    staged
        .commit()
        .map_err(|(p, e)| anyhow::anyhow!("{}: {e}", p.display()))?;
    let failed = rows.iter().filter(|r| r.failure.is_some()).count();
    println!(
        "study stability of {} over {key}: {} runs to t = {t_end}, {failed} stopped",
        scene.name,
        rows.len()
    );
    println!("table: {}\nreport: {}", parquet.display(), md.display());
    for f in files
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
    {
        println!("map: {}", f.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// The observable of a finished run, `None` for a run not done or without
/// the value.
fn observe(dir: &Path, c: &Choice, o: &str) -> anyhow::Result<Option<f64>> {
    let name = c.name();
    if manifest::read_status(dir, &name).state != State::Done {
        return Ok(None);
    }
    Ok(observe_run(o, &manifest::run_dir(dir, &name))?.value)
}

fn fmt(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".into(), |v| format!("{v:.digits$}"))
}

fn sci(v: Option<f64>) -> String {
    v.map_or("–".into(), |v| format!("{v:.2e}"))
}

/// `precision.md`: the table per observable, the cheapest run within the
/// tolerance, and the charts.
fn report(
    scene: &Scenario,
    a: &PrecisionArgs,
    observables: &[String],
    rows: &[PrecisionRow],
    reference: &Rung,
) -> String {
    let mut s = format!(
        "# Work against precision: {}\n\nWritten by `activenem study precision {}`. \
         Each family varies one choice about the scene's own ({}; `k-mesh` trades the \
         order for elements); the reference is {}. \
         Cost is the CPU seconds of each run's simulation (all threads; tracking and \
         analysis left out); the error is |value - reference|.\n",
        scene.name,
        a.scenario.display(),
        Choice::of(scene).name(),
        reference.label
    );
    for o in observables {
        s.push_str(&format!(
            "\n## {o}\n\n| family | rung | state | t reached | CPU s | {o} | error |\n|---|---|---|---|---|---|---|\n"
        ));
        for r in rows.iter().filter(|r| &r.observable == o) {
            let state = match &r.failure {
                Some(f) => format!("failed: {f}"),
                None => r.state.clone(),
            };
            s.push_str(&format!(
                "| {} | {} | {state} | {} | {} | {} | {} |\n",
                r.family,
                r.rung,
                fmt(r.t_reached, 1),
                fmt(r.sim_cpu_s, 2),
                fmt(r.value, 6),
                sci(r.error)
            ));
        }
        if let Some(tol) = a.tol {
            let best = rows
                .iter()
                .filter(|r| &r.observable == o && r.family != "reference")
                .filter(|r| r.error.is_some_and(|e| e <= tol) && r.sim_cpu_s.is_some())
                .min_by(|x, y| x.sim_cpu_s.unwrap().total_cmp(&y.sim_cpu_s.unwrap()));
            s.push_str(&match best {
                Some(b) => format!(
                    "\nThe cheapest run within {tol:e} of the reference: {} ({} s, error {}).\n",
                    b.run,
                    fmt(b.sim_cpu_s, 2),
                    sci(b.error)
                ),
                None => format!("\nNo run of the ladder is within {tol:e} of the reference.\n"),
            });
        }
        s.push_str(&format!(
            "\n![{o}](precision_{}.png)\n",
            o.replace(':', "_")
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ladder_brackets_the_scene_and_refines_every_choice() {
        let base = Choice {
            k: 3,
            n_theta: 24,
            n_r: 4,
            dt: 0.1,
            closure: ClosureModel::Bingham,
            remedy: Remedy::Scene,
        };
        let fams: Vec<String> = FAMILIES.iter().map(|s| s.to_string()).collect();
        let (rungs, reference) = ladder(base, 1.0, false, &fams).unwrap();
        let of = |f: &str| -> Vec<Choice> {
            rungs
                .iter()
                .filter(|r| r.family == f)
                .map(|r| r.choice)
                .collect()
        };
        let mesh: Vec<(usize, usize)> = of("mesh").iter().map(|c| (c.n_theta, c.n_r)).collect();
        assert_eq!(mesh, [(16, 3), (24, 4), (32, 5), (48, 8)]);
        let ks: Vec<usize> = of("k").iter().map(|c| c.k).collect();
        assert_eq!(ks, [2, 3, 4]);
        // order traded for elements: higher k on fewer, lower on more
        let traded: Vec<(usize, usize, usize)> = of("k-mesh")
            .iter()
            .map(|c| (c.k, c.n_theta, c.n_r))
            .collect();
        assert_eq!(traded, [(4, 12, 2), (4, 16, 3), (2, 32, 5), (2, 48, 8)]);
        let dts: Vec<f64> = of("dt").iter().map(|c| c.dt).collect();
        assert_eq!(dts, [0.5, 0.2, 0.1, 0.05]);
        // from dt = 0.02, 4 dt = 0.08 is 12.5 steps per output interval of
        // 1: the coarsest rung is 5 dt
        let (r02, _) = ladder(Choice { dt: 0.02, ..base }, 1.0, false, &fams).unwrap();
        let coarsest = r02.iter().find(|r| r.family == "dt").unwrap().choice.dt;
        assert!((coarsest - 0.1).abs() < 1e-15, "{coarsest}");
        // every family but the traded one holds the scene's own choice once
        for f in FAMILIES.iter().filter(|f| **f != "k-mesh") {
            assert_eq!(of(f).iter().filter(|c| **c == base).count(), 1, "{f}");
        }
        assert_eq!(
            reference.choice,
            Choice {
                k: 4,
                n_theta: 48,
                n_r: 8,
                dt: 0.05,
                closure: ClosureModel::Bingham,
                remedy: Remedy::Scene,
            }
        );
        let closures: Vec<String> = of("closure").iter().map(Choice::name).collect();
        assert_eq!(
            closures,
            [
                "k3_24x4_dt0.1",
                "k3_24x4_dt0.1_fitted-12",
                "k3_24x4_dt0.1_fitted-6",
                "k3_24x4_dt0.1_quadratic"
            ]
        );
        assert_eq!(base.name(), "k3_24x4_dt0.1");
        // the remedy: without clustering in the scene, only the projection
        // is taken away; with it, the clustering too
        let remedies: Vec<String> = of("remedy").iter().map(Choice::name).collect();
        assert_eq!(remedies, ["k3_24x4_dt0.1", "k3_24x4_dt0.1_noproject"]);
        let (clustered, _) = ladder(base, 1.0, true, &["remedy".to_string()]).unwrap();
        let names: Vec<String> = clustered.iter().map(|r| r.choice.name()).collect();
        assert_eq!(
            names,
            [
                "k3_24x4_dt0.1",
                "k3_24x4_dt0.1_noproject",
                "k3_24x4_dt0.1_nocluster"
            ]
        );
        let sets = Choice {
            remedy: Remedy::NoProjection,
            ..base
        }
        .sets();
        assert!(sets.contains(&"discretisation.solver.dips=\"stop\"".to_string()));
        assert!(sets.contains(&"discretisation.solver.node_dip_limit=0".to_string()));
        let err = ladder(base, 1.0, false, &["grading".to_string()]).unwrap_err();
        assert!(
            err.to_string().contains("`grading` is not a family"),
            "{err}"
        );
    }

    #[test]
    fn observables_are_checked_by_name() {
        for ok in ["r_eq", "r_o_max", "r_o_at:40", "m_o_at:1e3"] {
            check_observable(ok).unwrap();
        }
        let e = check_observable("r_equilibrium").unwrap_err().to_string();
        assert!(
            e.contains("r_equilibrium") && e.contains("allowed: r_eq"),
            "{e}"
        );
        let e = check_observable("r_o_at:soon").unwrap_err().to_string();
        assert!(e.contains("`soon` is not a time"), "{e}");
    }
}
