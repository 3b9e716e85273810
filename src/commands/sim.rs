//! `activenem sim`: simulate a scenario into `run.mcap`, with a progress
//! bar, Ctrl-C and SIGTERM handling (checkpoint, closed file, exit 130) and
//! resume.

use super::safety::FolderLock;
use super::{DEFAULT_SCENARIO, ScenarioArgs};
use activenem_schemas::recording::Recording;
use activenem_schemas::scenario::Scenario;
use activenem_schemas::staged::Staged;
use activenem_sim::simulation::{Ending, McapWriter, SimError, Simulation, recorded_start};
use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `activenem sim`.
#[derive(Debug, clap::Args)]
pub struct SimArgs {
    /// Scenario file (TOML) [default: the embedded default; with --resume,
    /// the scenario recorded in the file].
    pub scenario: Option<PathBuf>,
    /// Run folder [default: <output.directory>/<scenario name>, with the
    /// scenario's output.directory defaulting to out; with --resume, the
    /// resumed file's folder].
    #[arg(short, long, value_name = "DIR")]
    pub output: Option<PathBuf>,
    /// Continue the run recorded in RUN.MCAP from its last checkpoint; the
    /// continuation is bit-for-bit what an uninterrupted run computes. Use
    /// `--set run.t_end=...` to run longer.
    #[arg(long, value_name = "RUN.MCAP")]
    pub resume: Option<PathBuf>,
    /// Replace an existing run.mcap in the run folder.
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub scenario_args: ScenarioArgs,
}

/// What `simulate` did.
#[derive(Debug)]
pub struct SimReport {
    /// The recording written.
    pub mcap: PathBuf,
    /// How the run ended.
    pub ending: Ending,
}

/// Simulates `scenario` into `dir/run.mcap` (optionally resuming `resume`).
/// The file is complete and readable whatever happens.
pub fn simulate(
    scenario: Scenario,
    dir: &Path,
    resume: Option<&Recording>,
) -> anyhow::Result<SimReport> {
    let mcap = dir.join("run.mcap");
    let partial = dir.join("run.mcap.partial");
    let mut sim = if resume.is_none() && !scenario.initial.from.is_empty() {
        let source = recorded_start(&scenario)?;
        let (sim, projected) = Simulation::new_from(scenario.clone(), &source)?;
        eprintln!(
            "starting from {} (object at ({:.6}, {:.6})){}",
            scenario.initial.from,
            source.x_o[0],
            source.x_o[1],
            if projected > 0 {
                format!("; {projected} interpolated values of D projected onto lam1 = 0")
            } else {
                String::new()
            }
        );
        sim
    } else if resume.is_some() {
        // the state comes from the checkpoint: set up from the pattern,
        // keep the scenario as given (initial.from included)
        let mut pattern = scenario.clone();
        pattern.initial.from.clear();
        pattern.initial.at = None;
        let mut sim = Simulation::new(pattern)?;
        sim.scenario = scenario.clone();
        sim
    } else {
        Simulation::new(scenario.clone())?
    };
    // The checkpoint is checked (restored) before the partial file is
    // created: a refused resume leaves every file as it was, the input
    // (which may be this very `run.mcap.partial`) included.
    let ck = match resume {
        Some(rec) => {
            let ck = rec.last_checkpoint.as_ref().with_context(|| {
                format!("{} holds no checkpoint to resume from", rec.path.display())
            })?;
            let t_end = scenario.run.t_end;
            if !(ck.t.is_finite() && ck.t < t_end - 1e-9 * t_end.abs().max(1.0)) {
                bail!(
                    "run.t_end = {t_end} is not after the checkpoint of {} at t = {}: nothing to \
                     resume (set run.t_end beyond it with --set run.t_end=...)",
                    rec.path.display(),
                    ck.t
                );
            }
            sim.restore(ck)?;
            Some(ck)
        }
        None => None,
    };
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut writer = McapWriter::create(&partial, &sim)
        .map_err(anyhow::Error::msg)?
        .with_observer(Box::new(super::in_situ::InSitu::new(sim.topology())));
    if let (Some(rec), Some(ck)) = (resume, ck) {
        writer.replay(rec, ck.step).map_err(anyhow::Error::msg)?;
        eprintln!(
            "resuming {} from its checkpoint at t = {} (step {})",
            rec.path.display(),
            ck.t,
            ck.step
        );
    }
    sim.add_writer(Box::new(writer));
    sim.set_interrupt_flag(super::safety::interrupt_flag());

    let dt = scenario.discretisation.dt;
    let t_end = scenario.run.t_end;
    let bar = ProgressBar::new((t_end / dt).round() as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:30} t = {msg} ({per_sec}, eta {eta})",
        )
        .expect("a valid template"),
    );
    bar.set_position(sim.stepper.state.step);
    let result = sim.run(|p| {
        if p.steps % 10 == 0 {
            bar.set_position((p.t / dt).round() as u64);
            bar.set_message(format!(
                "{:.2} / {t_end}  |U| {:.2e}  lam1 [{:.3}, {:.3}]",
                p.t,
                p.flow.u[0].hypot(p.flow.u[1]),
                p.flow.lam1_min,
                p.flow.lam1_max
            ));
        }
    });
    bar.finish_and_clear();
    // A write that failed (a full disk, say) may have left the partial file
    // unreadable: it stays where it is and nothing is replaced by it.
    if let Err(e @ SimError::Write(_)) = &result {
        bail!(
            "{e}; the recording so far stays in {} and {} is untouched",
            partial.display(),
            mcap.display()
        );
    }
    // Otherwise the partial file is complete (writers are finished in every
    // case) and replaces run.mcap.
    // The resolved scenario goes beside it (it is in the recording too),
    // replacing the old one only now that the recording it describes is
    // complete.
    let mut staged = Staged::new();
    let toml_path = dir.join("scenario.toml");
    staged
        .write(&toml_path, scenario.to_toml().as_bytes())
        .with_context(|| {
            format!(
                "writing {}; the complete recording stays in {} and {} is untouched",
                toml_path.display(),
                partial.display(),
                mcap.display()
            )
        })?;
    std::fs::rename(&partial, &mcap)
        .with_context(|| format!("moving {} to {}", partial.display(), mcap.display()))?;
    staged.commit().map_err(|(path, e)| {
        anyhow::anyhow!("{}: {e} ({} is complete)", path.display(), mcap.display())
    })?;
    let ending = result.with_context(|| {
        format!(
            "the simulation stopped; {} is complete up to that point",
            mcap.display()
        )
    })?;
    Ok(SimReport { mcap, ending })
}

/// Loads the scenario for `sim`/`run`: a file, the embedded default, or the
/// one recorded in a resumed file. A fresh run from `initial.from` gets the
/// recording's absolute path (a relative one is taken from the scenario
/// file's folder, or from the current directory when `--set` gives it) and
/// its frame's object centre, so that the resolved scenario says where the
/// run starts.
pub fn load_scenario(
    file: Option<&Path>,
    sets: &[String],
    resume: Option<&Recording>,
) -> anyhow::Result<Scenario> {
    let mut s = match (file, resume) {
        (Some(path), _) => Scenario::from_file(path, sets)?,
        (None, Some(rec)) => Scenario::from_toml_str(&rec.config.scenario_toml, sets)
            .with_context(|| format!("the scenario recorded in {}", rec.path.display()))?,
        (None, None) => Scenario::from_toml_str(DEFAULT_SCENARIO, sets)
            .context("the embedded default scenario")?,
    };
    if resume.is_none() && !s.initial.from.is_empty() {
        // Scenario::from_file made a relative path in the file the file's
        // folder's; one from --set is the current directory's
        let abs = std::fs::canonicalize(&s.initial.from)
            .with_context(|| format!("initial.from = {}", s.initial.from))?;
        s.initial.from = abs.to_string_lossy().into_owned();
        s.geometry.object_centre = recorded_start(&s)?.x_o;
    }
    Ok(s)
}

/// Refuses a fresh run into `dir` that would replace its `run.mcap`, or the
/// `run.mcap.partial` a killed run left (resumable), unless `force`.
pub fn refuse_to_replace(dir: &Path, force: bool) -> anyhow::Result<()> {
    if force {
        return Ok(());
    }
    let mcap = dir.join("run.mcap");
    if mcap.exists() {
        bail!(
            "{} already exists; pass --force to replace it, or -o another folder",
            mcap.display()
        );
    }
    let partial = dir.join("run.mcap.partial");
    if partial.exists() {
        bail!(
            "{} holds a run that was killed: resume it with `activenem sim --resume {}`, \
             pass --force to replace it, or -o another folder",
            partial.display(),
            partial.display()
        );
    }
    Ok(())
}

/// Exit code for an ending: 0, or 130 after Ctrl-C or SIGTERM.
pub fn exit_code(ending: Ending) -> ExitCode {
    match ending {
        Ending::Interrupted => ExitCode::from(super::safety::INTERRUPTED),
        _ => ExitCode::SUCCESS,
    }
}

/// `activenem sim`.
pub fn sim(args: SimArgs) -> anyhow::Result<ExitCode> {
    let resume = match &args.resume {
        Some(p) => {
            let rec = Recording::open(p)?;
            for w in &rec.warnings {
                eprintln!("warning: {w}");
            }
            Some(rec)
        }
        None => None,
    };
    let scenario = load_scenario(
        args.scenario.as_deref(),
        &args.scenario_args.sets,
        resume.as_ref(),
    )?;
    let dir = match (&args.output, &args.resume) {
        (Some(d), _) => d.clone(),
        (None, Some(p)) => p
            .parent()
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf),
        (None, None) => scenario.run_folder(),
    };
    let _lock = FolderLock::take(&dir)?;
    if resume.is_none() {
        refuse_to_replace(&dir, args.force)?;
    }
    let report = simulate(scenario, &dir, resume.as_ref())?;
    eprintln!("{}: {:?}", report.mcap.display(), report.ending);
    Ok(exit_code(report.ending))
}
