//! Subcommands. Each stage is its own subcommand; `run` chains them.

mod aligned;
mod bench;
mod check;
mod closure;
mod in_situ;
mod plot;
mod run;
mod safety;
mod sim;
mod stages;
mod study;
mod sweep;
mod validate;
mod view;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

pub use activenem_schemas::scenario::DEFAULT_SCENARIO;

/// Exit code of a stage this build leaves out (`view` without the `rerun`
/// feature).
#[cfg(not(feature = "rerun"))]
pub const NOT_BUILT: u8 = 3;

/// activenem: a free rigid object in a confined active contractile nematic.
///
/// Simulates the object and the orientation tensor D (MCAP), tracks the
/// +-1/2 defects and the object's charge m_o (Parquet), labels the outcome
/// (fixed point, limit cycle, chaos) and replays runs in Rerun.
/// All quantities are non-dimensional as in docs/model.md (object radius a = 1).
#[derive(Debug, Parser)]
#[command(name = "activenem", version, about, long_about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Scenario selection shared by `run`, `sim` and `check`.
#[derive(Debug, clap::Args)]
pub struct ScenarioArgs {
    /// Override any scenario key, e.g. `--set physics.alpha=4.8` or
    /// `--set geometry.object_centre=[0.5,0]`; repeatable. Values are TOML.
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub sets: Vec<String>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run every stage on a scenario into one run folder (run.mcap, tables,
    /// report). With no SCENARIO, runs the embedded default scenario.
    Run(run::RunArgs),
    /// Simulate a scenario into run.mcap (the solver stage), with a progress
    /// bar; Ctrl-C or SIGTERM writes a checkpoint, closes the file and exits
    /// with 130.
    Sim(sim::SimArgs),
    /// Find and follow the +-1/2 defects and m_o in a recording; writes the
    /// object, defects, tracks and events tables (Parquet). Links the
    /// recording's in-situ defect observations (/defects, every
    /// run.defect_every steps) between its frames, in step order.
    Track {
        /// The recording to read.
        recording: PathBuf,
        /// Output directory [default: the recording's folder].
        #[arg(short, long, value_name = "DIR")]
        output: Option<PathBuf>,
        /// Track the frames alone, leaving out the in-situ observations
        /// between them [default: off].
        #[arg(long)]
        frames_only: bool,
    },
    /// Label outcomes (fixed point, limit cycle, chaos) with periods and
    /// amplitudes, over one run folder or many; writes summary.parquet,
    /// report.md and plots.
    Analyze {
        /// Run folders holding the tables `track` wrote.
        #[arg(required = true)]
        runs: Vec<PathBuf>,
        /// Output directory [default: the single run's folder, or ./analysis].
        #[arg(short, long, value_name = "DIR")]
        output: Option<PathBuf>,
        /// Decide each run's label on its last T time units (model time,
        /// > 0) [default: the last half of the run].
        #[arg(long, value_name = "T", allow_negative_numbers = true)]
        window: Option<f64>,
    },
    /// Field snapshots and montages of a recording: the fluid coloured by
    /// the order S, the director, streamlines, the +-1/2 defects, object and
    /// wall (SVG and PNG).
    Plot(plot::PlotArgs),
    /// Replay a recording in Rerun: the fluid coloured by lam1 and by
    /// director angle, the object, defects and time series, on timelines of
    /// simulated time and frame index (build with `--features rerun`).
    View {
        /// The recording to replay.
        recording: PathBuf,
        /// Folder with the track tables, to show defects, tracks and events.
        #[arg(long, value_name = "DIR")]
        tables: Option<PathBuf>,
        /// Write the Rerun recording to this file (open it with `rerun
        /// RUN.RRD`) [default without --spawn: the recording's name with
        /// .rrd].
        #[arg(long, value_name = "RUN.RRD", conflicts_with = "spawn")]
        save: Option<PathBuf>,
        /// Spawn the Rerun viewer (`rerun` on PATH) and stream to it.
        #[arg(long)]
        spawn: bool,
    },
    /// Parse and validate scenario files and print the resolved scenario
    /// (every key, defaults filled in). With no file, checks the embedded
    /// default.
    Check(check::CheckArgs),
    /// Evaluate a closure on D tensors read as JSON lines
    /// (`{"d11":..,"d12":..}`) from stdin; one JSON line out per line in.
    Closure(closure::ClosureArgs),
    /// The stable homogeneous (flow-free) equilibrium lam1* and whether
    /// isotropy is stable (it loses stability at zeta = 4 d_R).
    Homogeneous(closure::HomogeneousArgs),
    /// Benchmarks: tables of speed (and accuracy) printed, charts written.
    Bench {
        /// What to benchmark: `closure` (ns per evaluation and max error of
        /// each closure, with a chart), `track` (frames per second),
        /// `stokes` (assembly, factorization, solve against DOF count),
        /// `step` (ms per full time step against resolution, split into
        /// closure, Stokes, D and output), `aligned` (wall time of the
        /// aligned model's force curve and r_eq).
        #[arg(value_parser = ["closure", "track", "stokes", "step", "aligned"])]
        what: String,
        /// Folder for charts.
        #[arg(short, long, value_name = "DIR", default_value = "out/bench")]
        output: PathBuf,
        /// `step` only: timed steps per resolution (after 20 warm-up steps).
        #[arg(long, value_name = "N", default_value_t = 200)]
        steps: u64,
        /// `step` only: also bisect the largest stable dt (over t = 20, to
        /// 5%) at two resolutions, with and without activity (a few
        /// minutes).
        #[arg(long)]
        stability: bool,
        /// `step` only: scenario overrides applied to the embedded default
        /// before each row's resolution, e.g. `--set discretisation.dt=0.01`.
        #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
        sets: Vec<String>,
    },
    /// The sharply aligned model (docs/model.md): the wall-ward force on the held
    /// object against its offset r_o, split into pressure, viscous and active
    /// parts, the equilibrium r_eq and its stability, and the force plot
    /// (SVG and PNG).
    Aligned(aligned::AlignedArgs),
    /// The 3x3 resistance matrix of the object (force and torque per unit
    /// U_x, U_y, Omega) at one offset, with the DOF count.
    Resistance(stages::ResistanceArgs),
    /// Sweeps: a parameter grid, an ensemble of initial conditions or a
    /// continuation chain over `run`, on this machine (a pool of processes)
    /// or on a Slurm cluster (a job array); `sweep status DIR` and
    /// `sweep collect DIR` follow and aggregate it.
    Sweep(sweep::SweepArgs),
    /// Re-earn the paper's numbers: run the validation suite (finished runs
    /// are reused) and write validation.parquet and validation.md, one row
    /// per number with the paper's value, ours, the tolerance and the
    /// verdict.
    Validate(validate::ValidateArgs),
    /// Studies over whole runs of a scene: `study precision` charts each
    /// run's cost against the error of an observable over a ladder of
    /// meshes, element orders, time steps and closures.
    Study(study::StudyArgs),
}

/// Runs the chosen subcommand.
pub fn dispatch(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Run(args) => run::run(args),
        Command::Check(args) => check::check(args),
        Command::Sim(args) => sim::sim(args),
        Command::Track {
            recording,
            output,
            frames_only,
        } => stages::track(&recording, output.as_deref(), frames_only),
        Command::Analyze {
            runs,
            output,
            window,
        } => stages::analyze(&runs, output.as_deref(), window),
        Command::Resistance(args) => stages::resistance(args),
        Command::Aligned(args) => aligned::aligned(args),
        Command::Plot(args) => plot::plot(args),
        Command::Sweep(args) => sweep::sweep(args),
        Command::View {
            recording,
            tables,
            save,
            spawn,
        } => view::view(&recording, tables.as_deref(), save.as_deref(), spawn),
        Command::Validate(args) => validate::validate(args),
        Command::Study(args) => study::study(args),
        Command::Closure(args) => closure::closure(args),
        Command::Homogeneous(args) => closure::homogeneous(args),
        Command::Bench {
            what,
            output,
            steps,
            stability,
            sets,
        } => match what.as_str() {
            "closure" => closure::bench_closure(&output),
            "track" => stages::bench_track(),
            "stokes" => stages::bench_stokes(),
            "step" => bench::bench_step_cmd(&bench::StepBenchOptions {
                steps,
                stability,
                sets,
            }),
            "aligned" => aligned::bench_aligned(),
            other => unreachable!("clap restricts `bench` to known targets, got {other}"),
        },
    }
}
