//! `activenem run`: every stage on one scenario, into one run folder.

use super::{ScenarioArgs, safety, sim};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `activenem run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Scenario file (TOML) [default: the embedded default scenario, see
    /// `activenem check`].
    pub scenario: Option<PathBuf>,
    /// Run folder [default: <output.directory>/<scenario name>, with the
    /// scenario's output.directory defaulting to out]. It receives
    /// scenario.toml (resolved), run.mcap, the Parquet tables and report.md.
    #[arg(short, long, value_name = "DIR")]
    pub output: Option<PathBuf>,
    /// Replace an existing run in the run folder (otherwise refused, so
    /// nothing already written is lost).
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub scenario_args: ScenarioArgs,
}

/// Loads the scenario, simulates it into the run folder, runs the stages
/// built so far.
pub fn run(args: RunArgs) -> anyhow::Result<ExitCode> {
    let scenario = sim::load_scenario(args.scenario.as_deref(), &args.scenario_args.sets, None)?;
    let dir = args.output.clone().unwrap_or_else(|| scenario.run_folder());
    let _lock = safety::FolderLock::take(&dir)?;
    sim::refuse_to_replace(&dir, args.force)?;
    let d = &scenario.discretisation;
    println!("run folder: {}", dir.display());
    println!(
        "scenario:   {} (k = {}, {} x {} elements, dt = {}, t_end = {})",
        scenario.name, d.k, d.n_theta, d.n_r, d.dt, scenario.run.t_end
    );
    let start = std::time::Instant::now();
    let report = sim::simulate(scenario, &dir, None)?;
    println!(
        "  sim      done       {} ({:?}, {:.1} s)",
        report.mcap.display(),
        report.ending,
        start.elapsed().as_secs_f64()
    );
    if report.ending == activenem_sim::simulation::Ending::Interrupted {
        println!(
            "  interrupted: resume with `activenem sim --resume {}`",
            report.mcap.display()
        );
        return Ok(sim::exit_code(report.ending));
    }
    let start = std::time::Instant::now();
    let stop = safety::interrupt_flag();
    let summary = match activenem_track::track_recording_until(
        &report.mcap,
        &dir,
        &activenem_track::TrackParams::default(),
        &stop,
    ) {
        Err(e @ activenem_track::TrackError::Interrupted { .. }) => {
            return Ok(interrupted_after_sim(&dir, &report.mcap, &e.to_string()));
        }
        r => r?,
    };
    println!(
        "  track    done       object, defects, tracks, events tables ({:.1} s)",
        start.elapsed().as_secs_f64()
    );
    for line in summary.to_string().lines() {
        println!("             {line}");
    }
    if safety::interrupted() {
        return Ok(interrupted_after_sim(
            &dir,
            &report.mcap,
            "interrupted after track (its tables are complete); analyze did not run",
        ));
    }
    let start = std::time::Instant::now();
    let analysis = activenem_analyze::analyze_runs(
        std::slice::from_ref(&dir),
        &dir,
        &activenem_analyze::AnalyzeParams::default(),
    )?;
    println!(
        "  analyze  done       {} and {} ({:.1} s)",
        analysis.summary_path.display(),
        analysis.report_path.display(),
        start.elapsed().as_secs_f64()
    );
    for r in &analysis.rows {
        println!("             outcome: {} ({})", r.label, r.evidence);
    }
    if safety::interrupted() {
        // analyze has no long loop to poll: its outputs are complete
        println!("  interrupted: every stage had finished");
        return Ok(sim::exit_code(
            activenem_sim::simulation::Ending::Interrupted,
        ));
    }
    for run in &analysis.runs {
        let (Some(scenario), Some(a)) = (&run.tables.scenario, run.analyses.last()) else {
            continue;
        };
        let rows = activenem_analyze::paper::fixed_point_headlines(scenario, &run.tables.series, a);
        if rows.is_empty() {
            continue;
        }
        println!("  the paper's fixed point (Freund, Phys. Rev. Fluids 9, 053302, 2024):");
        println!("             {:<28} {:>10} {:>10}", "", "this run", "paper");
        for h in rows {
            // five decimals, trailing zeros dropped (1031, 1, 0.85293)
            let run = h.run.map_or("-".to_string(), |v| {
                let s = format!("{v:.5}");
                s.trim_end_matches('0').trim_end_matches('.').to_string()
            });
            println!(
                "             {:<28} {:>10} {:>10}",
                h.quantity, run, h.paper
            );
        }
    }
    Ok(sim::exit_code(report.ending))
}

/// What `run` says and returns when Ctrl-C or SIGTERM arrives after the
/// simulation finished: the recording is complete and the remaining stages
/// can be run by hand; exit 130.
fn interrupted_after_sim(dir: &Path, mcap: &Path, what: &str) -> ExitCode {
    println!("  interrupted: {what}");
    println!(
        "  {} is complete; finish with `activenem track {}` and `activenem analyze {}`",
        mcap.display(),
        mcap.display(),
        dir.display()
    );
    sim::exit_code(activenem_sim::simulation::Ending::Interrupted)
}
