//! `activenem validate`: the paper's numbers re-earned by runs. The cases of
//! `data/validation/suite.toml` run as one sweep (finished runs are reused
//! on a rerun, locally or on Slurm), then every check of
//! `data/reference/paper.json` whose case ran becomes a row of
//! `validation.parquet` and `validation.md`.

use super::sweep::{Execution, Runner, execute};
use activenem_analyze::study;
use activenem_analyze::validation::{Observed, checks, markdown, observe_run, row, short};
use activenem_schemas::staged::Staged;
use activenem_schemas::tables::{
    SummaryRow, TableMeta, ValidationRow, read_table, table_path, write_table_staged,
};
use activenem_sweep::manifest::{self, State};
use activenem_sweep::spec::{Plan, Point, SlurmSpec};
use anyhow::{Context, bail};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `activenem validate`.
#[derive(Debug, clap::Args)]
pub struct ValidateArgs {
    /// The quick suite: the fixed point, the aligned model, the five held
    /// objects and a stretch of the limit cycle from a shipped state
    /// (about 10 minutes here with -j 2) [the default].
    #[arg(long, conflicts_with = "full")]
    pub quick: bool,
    /// The full suite: the quick one, the paper's chaotic starts to
    /// t = 6000, its alpha = 5 limit cycle and nineteen runs from it
    /// (alpha, zeta and d_T varied, past the bounds where the cycle ends,
    /// the flow's end at low zeta, the spirograph), six ramps of the fixed
    /// point, and the square and the ellipse (its cases sum to about
    /// seven CPU hours here, about three and a half hours with -j 2, the
    /// chaotic starts the longest runs at 40 minutes;
    /// `--list --full` gives each case's time).
    #[arg(long)]
    pub full: bool,
    /// Only list the cases and checks of the suite, with expected run times.
    #[arg(long)]
    pub list: bool,
    /// Where and how many runs at once.
    #[command(flatten)]
    pub runner: Runner,
    /// Output folder: runs under DIR/runs/<case>, and validation.parquet
    /// and validation.md.
    #[arg(short, long, value_name = "DIR", default_value = "out/validation")]
    pub output: PathBuf,
    /// The suite file (paths in it are relative to it; the default is
    /// relative to the repository's root).
    #[arg(
        long,
        value_name = "FILE",
        default_value = "data/validation/suite.toml"
    )]
    pub suite: PathBuf,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SuiteFile {
    case: Vec<Case>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    id: String,
    #[serde(default)]
    kind: Option<String>,
    #[serde(default)]
    scene: Option<PathBuf>,
    #[serde(default)]
    set: Vec<String>,
    /// Start from the last frame of this case's run (`initial.from`): it
    /// runs first.
    #[serde(default)]
    from: Option<String>,
    suites: Vec<String>,
    minutes: f64,
}

impl Case {
    fn is_aligned(&self) -> bool {
        self.kind.as_deref() == Some("aligned")
    }
}

fn load_suite(path: &Path, level: &str) -> anyhow::Result<Vec<Case>> {
    let text = std::fs::read_to_string(path).with_context(|| {
        format!(
            "reading the suite {} (run from the repository's root, or give --suite FILE)",
            path.display()
        )
    })?;
    let file: SuiteFile =
        toml::from_str(&text).with_context(|| format!("{}: not a suite file", path.display()))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut cases = Vec::new();
    for mut c in file.case {
        match (c.kind.as_deref(), &c.scene) {
            (Some("aligned"), None) => {}
            (None, Some(scene)) => c.scene = Some(lexical(&dir.join(scene))),
            (kind, scene) => bail!(
                "{}: case {}: kind = {kind:?} with scene = {scene:?} (allowed: a scene, or kind = \"aligned\" without one)",
                path.display(),
                c.id
            ),
        }
        if c.suites.iter().any(|s| s == level) {
            cases.push(c);
        }
    }
    for c in &cases {
        if let Some(f) = &c.from
            && !cases
                .iter()
                .any(|o| &o.id == f && o.from.is_none() && o.scene.is_some())
        {
            bail!(
                "{}: case {}: from = {f:?} names no run of the {level} suite that starts from its scene",
                path.display(),
                c.id
            );
        }
    }
    Ok(cases)
}

/// `path` with each `dir/..` dropped (`data/validation/../scenarios/x`
/// is `data/scenarios/x`), for the messages and the report.
fn lexical(path: &Path) -> PathBuf {
    use std::path::Component;
    let mut out: Vec<Component> = Vec::new();
    for c in path.components() {
        match (c, out.last()) {
            (Component::ParentDir, Some(Component::Normal(_))) => {
                out.pop();
            }
            _ => out.push(c),
        }
    }
    out.iter().collect()
}

/// The sharply aligned model's equilibrium, as `activenem aligned`
/// computes it by default.
fn aligned_r_eq() -> anyhow::Result<Observed> {
    Ok(match super::aligned::default_r_eq()? {
        Some(r) => Observed::of(r, None),
        None => Observed::none("no stable equilibrium over the default offsets"),
    })
}

/// The sweep point of case `c` (with a scene): its resolved scenario, or
/// why it cannot run (for a case `from` another, that run's recording is
/// missing: it failed).
fn point(c: &Case, dir: &Path) -> Point {
    let scene = c.scene.as_ref().expect("a case with a scene");
    let mut sets = c.set.clone();
    if let Some(f) = &c.from {
        let rec = manifest::run_dir(dir, f).join("run.mcap");
        sets.push(format!("initial.from={}", rec.display()));
    }
    let scenario = super::sim::load_scenario(Some(scene), &sets, None)
        .map(|s| s.to_toml())
        .map_err(|e| format!("{e:#}"));
    Point {
        name: c.id.clone(),
        params: Vec::new(),
        step: None,
        chain: None,
        prev: None,
        scenario,
    }
}

/// `activenem validate`.
pub fn validate(a: ValidateArgs) -> anyhow::Result<ExitCode> {
    let level = if a.full { "full" } else { "quick" };
    let cases = load_suite(&a.suite, level)?;
    let all_checks = checks().map_err(anyhow::Error::msg)?;
    let wanted: Vec<_> = all_checks
        .iter()
        .filter(|k| cases.iter().any(|c| c.id == k.case))
        .collect();
    if a.list {
        let minutes: f64 = cases.iter().map(|c| c.minutes).sum();
        let longest = cases.iter().map(|c| c.minutes).fold(0.0, f64::max);
        println!(
            "suite {level}: {} cases, {} checks; their run times here sum to about \
             {minutes:.0} minutes (-j 2 about halves that, but takes no less than the \
             longest case, {longest:.0} minutes, and the runs that start from another's \
             recording wait for all of the first ones)",
            cases.len(),
            wanted.len()
        );
        for c in &cases {
            let what = c.scene.as_ref().map_or_else(
                || "the sharply aligned model".to_string(),
                |s| s.display().to_string(),
            );
            println!("  {:<16} {what} (~{} min)", c.id, c.minutes);
            for k in wanted.iter().filter(|k| k.case == c.id) {
                let (p, t) = (short(k.paper), short(k.tolerance));
                if k.beyond {
                    println!("      {:<28} paper not {p}: beyond {t}", k.id);
                } else {
                    println!("      {:<28} paper {p} +- {t}", k.id);
                }
            }
        }
        return Ok(ExitCode::SUCCESS);
    }
    let exec = a.runner.execution(false);
    let dir = &a.output;
    // the runs, as sweeps: those from a scene first, then those that start
    // from one of their recordings (a case whose source run failed is
    // recorded as failed, with the reason)
    let mut all = Vec::new();
    for second in [false, true] {
        let points: Vec<Point> = cases
            .iter()
            .filter(|c| c.scene.is_some() && c.from.is_some() == second)
            .map(|c| point(c, dir))
            .collect();
        if points.is_empty() {
            continue;
        }
        let plan = Plan {
            name: format!("validation_{level}"),
            keys: Vec::new(),
            points,
            slurm: SlurmSpec::default(),
        };
        let exec = Execution {
            skip_invalid: second,
            ..exec
        };
        execute(&plan, &a.suite, dir, &exec)?;
        all.extend(plan.points);
        if super::safety::interrupt_flag().load(std::sync::atomic::Ordering::Relaxed) {
            eprintln!("interrupted: rerun the same command to continue (finished runs are reused)");
            return Ok(ExitCode::from(super::safety::INTERRUPTED));
        }
    }
    // one plan and manifest for every run of the suite
    let plan = Plan {
        name: format!("validation_{level}"),
        keys: Vec::new(),
        points: all,
        slurm: SlurmSpec::default(),
    };
    if !plan.points.is_empty() {
        manifest::write_plan(dir, &plan)?;
        manifest::rebuild(dir, &plan)?;
    }
    // the table
    let mut rows: Vec<ValidationRow> = Vec::new();
    let aligned = if cases.iter().any(Case::is_aligned) {
        Some(aligned_r_eq()?)
    } else {
        None
    };
    for k in &wanted {
        let case = cases.iter().find(|c| c.id == k.case).expect("filtered");
        let observed = if case.is_aligned() {
            aligned.clone().unwrap_or_default()
        } else {
            let st = manifest::read_status(dir, &case.id);
            let run = manifest::run_dir(dir, &case.id);
            if st.state == State::Done {
                observe_run(&k.observable, &run)?
            } else {
                Observed::none(format!(
                    "the run is {}: see {}",
                    st.state.as_str(),
                    run.join("sweep.log").display()
                ))
            }
        };
        rows.push(row(k, &observed));
    }
    let charts = limit_cycle_charts(&cases, dir)?;
    let mut report = report(level, &cases, dir, &rows);
    if !charts.is_empty() {
        report.push_str(
            "\nThe limit cycle against each parameter (the `limit_cycle` case and the runs \
             started from it that vary one parameter and end on a cycle):\n\n",
        );
        for c in charts
            .iter()
            .filter(|c| c.extension().is_some_and(|e| e == "png"))
        {
            let rel = c.strip_prefix(dir).unwrap_or(c);
            report.push_str(&format!("![{}]({})\n", rel.display(), rel.display()));
        }
    }
    let parquet = table_path::<ValidationRow>(dir);
    let md = dir.join("validation.md");
    let suite_text = std::fs::read_to_string(&a.suite).unwrap_or_default();
    let mut meta = TableMeta::new(suite_text, String::new());
    meta.extra.push(("suite".into(), level.into()));
    let mut staged = Staged::new();
    write_table_staged(&mut staged, &parquet, &rows, &meta)?;
    staged.write(&md, report.as_bytes())?;
    staged
        .commit()
        .map_err(|(p, e)| anyhow::anyhow!("{}: {e}", p.display()))?;
    let count = |s: &str| rows.iter().filter(|r| r.status == s).count();
    println!(
        "validation ({level}): {} checks: {} pass, {} differ (known reasons), {} fail, {} missing",
        rows.len(),
        count("pass"),
        count("differs"),
        count("fail"),
        count("missing")
    );
    println!("table: {}\nreport: {}", parquet.display(), md.display());
    Ok(if count("fail") + count("missing") > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// The last summary row of a finished case's run.
fn last_summary(dir: &Path, id: &str) -> Option<SummaryRow> {
    if manifest::read_status(dir, id).state != State::Done {
        return None;
    }
    let run = manifest::run_dir(dir, id);
    read_table::<SummaryRow>(&table_path::<SummaryRow>(&run))
        .ok()
        .and_then(|(rows, _)| rows.into_iter().last())
}

/// Period and amplitude against each parameter, from the `limit_cycle`
/// case and the cases started from it (`from = "limit_cycle"`) whose run
/// ends on a cycle and differs from it in that parameter alone (the
/// fig:limit-prms ramps), under `DIR/charts/`; nothing when the suite has
/// no such runs. A run that leaves the cycle is in the table, not here.
fn limit_cycle_charts(cases: &[Case], dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let written = write_limit_cycle_charts(cases, dir)?;
    remove_stale_charts(&dir.join("charts"), &written)?;
    Ok(written)
}

/// The charts [`limit_cycle_charts`] keeps, written.
fn write_limit_cycle_charts(cases: &[Case], dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let periodic = |r: &SummaryRow| study::PERIODIC.contains(&r.label.as_str());
    let Some(base) = last_summary(dir, "limit_cycle").filter(periodic) else {
        return Ok(Vec::new());
    };
    let rows: Vec<SummaryRow> = cases
        .iter()
        .filter(|c| c.from.as_deref() == Some("limit_cycle"))
        .filter_map(|c| last_summary(dir, &c.id))
        .filter(periodic)
        .collect();
    let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs());
    let mut out = Vec::new();
    for p in study::PARAMETERS {
        let mut along: Vec<SummaryRow> = rows
            .iter()
            .filter(|r| {
                r.container == base.container
                    && study::PARAMETERS.iter().all(|q| {
                        *q == p || same(study::parameter(r, q), study::parameter(&base, q))
                    })
                    && !same(study::parameter(r, p), study::parameter(&base, p))
            })
            .cloned()
            .collect();
        if along.is_empty() {
            continue;
        }
        along.push(base.clone());
        let charts = dir.join("charts");
        std::fs::create_dir_all(&charts)
            .with_context(|| format!("creating {}", charts.display()))?;
        out.extend(study::dependence_charts(&along, p, &charts)?);
    }
    Ok(out)
}

/// Removes the dependence charts of `charts` (`<quantity>_vs_<parameter>`,
/// PNG and SVG) that this validation did not write, so the folder shows
/// only what the runs now give. Called after the new charts are written.
fn remove_stale_charts(charts: &Path, written: &[PathBuf]) -> anyhow::Result<()> {
    for p in study::PARAMETERS {
        for q in ["r_eq", "amplitude", "period"] {
            for ext in ["png", "svg"] {
                let f = charts.join(format!("{q}_vs_{p}.{ext}"));
                if f.exists() && !written.contains(&f) {
                    std::fs::remove_file(&f)
                        .with_context(|| format!("removing the stale chart {}", f.display()))?;
                }
            }
        }
    }
    Ok(())
}

/// `validation.md`: the cases with their resolution and run time, then the
/// table.
fn report(level: &str, cases: &[Case], dir: &Path, rows: &[ValidationRow]) -> String {
    let mut s = format!(
        "# Validation ({level} suite)\n\nWritten by `activenem validate{}`: every value \
         below is read from the runs' tables (the paper's values, tolerances and sources: \
         `data/reference/paper.json`, `checks`).\n\n| case | scene | resolution | wall time |\n|---|---|---|---|\n",
        if level == "full" { " --full" } else { "" }
    );
    for c in cases {
        let (scene, resolution, wall) = match &c.scene {
            None => (
                "the sharply aligned model".to_string(),
                "`activenem aligned`'s defaults".to_string(),
                "< 1 s".to_string(),
            ),
            Some(scene) => {
                let run = manifest::run_dir(dir, &c.id);
                let st = manifest::read_status(dir, &c.id);
                let res = std::fs::read_to_string(run.join("scenario.toml"))
                    .ok()
                    .and_then(|t| {
                        activenem_schemas::scenario::Scenario::from_toml_str(&t, &[]).ok()
                    })
                    .map_or("–".to_string(), |s| {
                        let d = &s.discretisation;
                        format!("k = {}, {} x {}, dt = {}", d.k, d.n_theta, d.n_r, d.dt)
                    });
                (
                    scene.display().to_string(),
                    res,
                    st.wall_time_s
                        .map_or("–".to_string(), |w| format!("{w:.0} s")),
                )
            }
        };
        s.push_str(&format!("| {} | {scene} | {resolution} | {wall} |\n", c.id));
    }
    s.push('\n');
    s.push_str(&markdown(rows));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A dependence chart the validation did not write this time is removed;
    /// the ones it wrote and files it does not own stay.
    #[test]
    fn stale_dependence_charts_are_removed() {
        let dir = tempfile::tempdir().unwrap();
        let charts = dir.path().join("charts");
        std::fs::create_dir_all(&charts).unwrap();
        let file = |name: &str| {
            let f = charts.join(name);
            std::fs::write(&f, b"x").unwrap();
            f
        };
        let stale = file("period_vs_alpha.png");
        let kept = file("amplitude_vs_zeta.svg");
        let other = file("notes.png");
        remove_stale_charts(&charts, std::slice::from_ref(&kept)).unwrap();
        assert!(!stale.exists());
        assert!(kept.exists());
        assert!(other.exists());
    }
}
