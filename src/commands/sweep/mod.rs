//! `activenem sweep`: parameter grids, initial-condition ensembles and
//! continuation chains over `run`, on this machine or on a Slurm cluster.
//!
//! The sweep folder holds `sweep.toml` (the file as given), `sweep_plan.json`
//! (every point with its resolved scenario), `runs/<name>/` (one run folder
//! per point, with `sweep_status.json` and `sweep.log`), `manifest.parquet`
//! (one row per point) and, for Slurm, `slurm/`.

mod task;

use activenem_sweep::manifest::{self, State};
use activenem_sweep::spec::{self, Plan};
use activenem_sweep::{local, slurm};
use anyhow::{Context, bail};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Where the runs execute.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Executor {
    /// A pool of processes on this machine.
    Local,
    /// A Slurm job array (and one job per chain link).
    Slurm,
}

/// Arguments of `activenem sweep`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    command: Option<SweepCommand>,
    /// The sweep file (TOML): a base scenario, axes, an optional chain and
    /// Slurm options; see README.md, "Sweeps".
    #[arg(required = true, value_name = "SWEEP.TOML")]
    file: Option<PathBuf>,
    /// Sweep folder [default: out/<sweep name>]. Runs go to DIR/runs/<point>.
    #[arg(short, long, value_name = "DIR")]
    output: Option<PathBuf>,
    /// Where to run: `local` (processes on this machine) or `slurm`
    /// (sbatch).
    #[arg(long, value_enum, default_value_t = Executor::Local)]
    executor: Executor,
    /// Local executor: runs at once [default: the number of cores]; each
    /// run's solver gets cores / N threads.
    #[arg(short, long, value_name = "N")]
    jobs: Option<usize>,
    /// Slurm: only write slurm/sweep.sbatch and slurm/submit.sh, submit
    /// nothing.
    #[arg(long)]
    emit: bool,
    /// Slurm: after submitting, wait until every submitted run has finished
    /// (polls the status files every 2 s) and print the counts.
    #[arg(long)]
    wait: bool,
    /// Slurm partition [default: the sweep file's slurm.partition, else
    /// the cluster's default].
    #[arg(long, value_name = "NAME")]
    partition: Option<String>,
    /// Slurm time limit per run, in Slurm's format (minutes, HH:MM:SS or
    /// D-HH:MM:SS) [default: slurm.time, else the partition's].
    #[arg(long, value_name = "TIME")]
    time: Option<String>,
    /// Slurm memory per run (per node), in Slurm's format, e.g. 2G
    /// [default: slurm.mem, else the partition's].
    #[arg(long, value_name = "SIZE")]
    mem: Option<String>,
    /// Slurm account [default: slurm.account, else yours].
    #[arg(long, value_name = "NAME")]
    account: Option<String>,
    /// Slurm CPUs per run (also the solver's thread count) [default:
    /// slurm.cpus_per_task, else 1].
    #[arg(long, value_name = "N")]
    cpus_per_task: Option<u32>,
    /// Run the valid points even if some point's scenario is invalid; the
    /// invalid ones are recorded as failed with their error. By default a
    /// sweep with any invalid point is rejected before anything runs.
    #[arg(long)]
    skip_invalid: bool,
    /// Only print the points (name, parameters, state) and exit.
    #[arg(long)]
    dry_run: bool,
}

#[derive(Debug, clap::Subcommand)]
enum SweepCommand {
    /// Counts of pending, running, done, failed and interrupted runs, and
    /// every failure with its error; rebuilds manifest.parquet.
    Status {
        /// The sweep folder.
        dir: PathBuf,
    },
    /// Analyse every finished run together: one summary table and the
    /// parameter-dependence charts (activenem analyze over the runs).
    Collect {
        /// The sweep folder.
        dir: PathBuf,
        /// Output folder [default: DIR/collect].
        #[arg(short, long, value_name = "OUT")]
        output: Option<PathBuf>,
        /// Decide each run's label on its last T time units (model time,
        /// > 0) [default: the last half of the run].
        #[arg(long, value_name = "T", allow_negative_numbers = true)]
        window: Option<f64>,
    },
    /// Run one point (what the local pool and Slurm tasks call).
    #[command(hide = true)]
    Task {
        /// The sweep folder.
        dir: PathBuf,
        /// The point's run name.
        name: String,
    },
}

/// `activenem sweep ...`.
pub fn sweep(args: SweepArgs) -> anyhow::Result<ExitCode> {
    match args.command {
        Some(SweepCommand::Status { dir }) => status(&dir),
        Some(SweepCommand::Collect {
            dir,
            output,
            window,
        }) => collect(&dir, output.as_deref(), window),
        Some(SweepCommand::Task { dir, name }) => task::task(&dir, &name),
        None => start(args),
    }
}

fn counts(statuses: &[manifest::Status], plan: &Plan) -> String {
    let mut c = [0usize; 5];
    for (s, p) in statuses.iter().zip(&plan.points) {
        let st = if p.scenario.is_err() && s.attempts == 0 {
            State::Failed
        } else {
            s.state
        };
        c[st as usize] += 1;
    }
    format!(
        "{} runs: {} done, {} failed, {} pending, {} running, {} interrupted (resumable)",
        plan.points.len(),
        c[State::Done as usize],
        c[State::Failed as usize],
        c[State::Pending as usize],
        c[State::Running as usize],
        c[State::Interrupted as usize]
    )
}

fn start(args: SweepArgs) -> anyhow::Result<ExitCode> {
    let file = args.file.clone().context("give a sweep file")?;
    let mut plan = spec::load(&file)?;
    let dir = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(&plan.name));
    // flags override the file's Slurm options
    let s = &mut plan.slurm;
    s.partition = args.partition.clone().or(s.partition.take());
    s.time = args.time.clone().or(s.time.take());
    s.mem = args.mem.clone().or(s.mem.take());
    s.account = args.account.clone().or(s.account.take());
    s.cpus_per_task = args.cpus_per_task.or(s.cpus_per_task);
    let opts = Execution {
        executor: args.executor,
        jobs: args.jobs,
        emit: args.emit,
        wait: args.wait,
        dry_run: args.dry_run,
        skip_invalid: args.skip_invalid,
    };
    execute(&plan, &file, &dir, &opts)
}

/// The flags of a command that runs a set of runs through the sweep
/// executor and waits for them (`validate`, `study`).
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct Runner {
    /// Local executor: runs at once [default: the number of cores].
    #[arg(short, long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Where the runs execute: `local` or `slurm` (submitted, then waited
    /// for).
    #[arg(long, value_enum, default_value_t = Executor::Local)]
    pub executor: Executor,
}

impl Runner {
    /// Runs every point and waits for them (no dry run, no scripts only);
    /// `skip_invalid` runs the valid points of a plan with invalid ones.
    pub fn execution(self, skip_invalid: bool) -> Execution {
        Execution {
            executor: self.executor,
            jobs: self.jobs,
            emit: false,
            wait: true,
            dry_run: false,
            skip_invalid,
        }
    }
}

/// How [`execute`] runs a plan (the flags of `activenem sweep`).
#[derive(Debug, Clone, Copy)]
pub struct Execution {
    /// Where the runs execute.
    pub executor: Executor,
    /// Local executor: runs at once [default: the number of cores].
    pub jobs: Option<usize>,
    /// Slurm: only write the scripts.
    pub emit: bool,
    /// Slurm: wait until every submitted run has finished.
    pub wait: bool,
    /// Only print the points.
    pub dry_run: bool,
    /// Run the valid points even if some are invalid.
    pub skip_invalid: bool,
}

/// Runs the points of `plan` that are not done into the sweep folder `dir`
/// (`file`, the plan's source, is copied there as `sweep.toml`).
pub fn execute(plan: &Plan, file: &Path, dir: &Path, args: &Execution) -> anyhow::Result<ExitCode> {
    let (plan, dir) = (plan.clone(), dir.to_path_buf());
    let done: Vec<bool> = plan
        .points
        .iter()
        .map(|p| manifest::is_done(&dir, p))
        .collect();
    if args.dry_run {
        println!(
            "sweep {} into {}: {} points",
            plan.name,
            dir.display(),
            plan.points.len()
        );
        for (p, d) in plan.points.iter().zip(&done) {
            let params: Vec<String> = p.params.iter().map(|(k, v)| format!("{k}={v}")).collect();
            let state = match (&p.scenario, d) {
                (Err(e), _) => format!("invalid: {e}"),
                (_, true) => "done".into(),
                _ => manifest::read_status(&dir, &p.name).state.as_str().into(),
            };
            println!("  {:<36} {:<40} {state}", p.name, params.join(" "));
        }
        return Ok(ExitCode::SUCCESS);
    }
    if !args.skip_invalid
        && let Some(e) = plan.first_invalid()
    {
        let n = plan.points.iter().filter(|p| p.scenario.is_err()).count();
        bail!(
            "{}: {e} ({n} of {} points are invalid); nothing was run (fix the value, or pass --skip-invalid to run the valid points)",
            file.display(),
            plan.points.len()
        );
    }
    if args.emit && args.executor != Executor::Slurm {
        bail!("--emit writes a Slurm script: use it with --executor slurm");
    }
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    std::fs::copy(file, dir.join("sweep.toml"))
        .with_context(|| format!("copying {} into {}", file.display(), dir.display()))?;
    manifest::write_plan(&dir, &plan)?;
    // points that are done with the same scenario are skipped; the rest run
    // (failed, interrupted, missing, or done with another scenario)
    let queued = match args.executor {
        Executor::Slurm if !args.emit => slurm::queued_jobs(),
        _ => None,
    };
    let mut todo = Vec::new();
    let mut skipped_live = 0;
    for (p, d) in plan.points.iter().zip(&done) {
        if *d || p.scenario.is_err() {
            continue;
        }
        let st = manifest::read_status(&dir, &p.name);
        let live = match (&queued, &st.job, st.state) {
            (Some(q), Some(job), State::Pending | State::Running) => slurm::is_queued(q, job),
            // a local run still going (another sweep process on this host)
            (_, None, State::Running) => task::alive(&st),
            _ => false,
        };
        if live {
            skipped_live += 1;
            continue;
        }
        todo.push(p.name.clone());
    }
    let n_done = done.iter().filter(|d| **d).count();
    println!(
        "sweep {} into {}: {} points, {} already done, {} to run{}",
        plan.name,
        dir.display(),
        plan.points.len(),
        n_done,
        todo.len(),
        if skipped_live > 0 {
            format!(", {skipped_live} still queued or running elsewhere")
        } else {
            String::new()
        }
    );
    let code = match args.executor {
        Executor::Local => {
            let jobs = args
                .jobs
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            if jobs == 0 {
                bail!("--jobs 0 is not allowed (allowed: 1 or more)");
            }
            let start = std::time::Instant::now();
            let exe = std::env::current_exe().context("finding the activenem binary")?;
            let report = local::run_pool(&exe, &dir, &plan, &todo, jobs)?;
            let statuses = manifest::rebuild(&dir, &plan)?;
            println!(
                "{} ({:.1} s)",
                counts(&statuses, &plan),
                start.elapsed().as_secs_f64()
            );
            println!("manifest: {}", manifest::manifest_path(&dir).display());
            if report.cancelled {
                println!(
                    "interrupted: rerun the same command to continue (interrupted runs resume from their checkpoints)"
                );
                ExitCode::from(super::safety::INTERRUPTED)
            } else if statuses
                .iter()
                .zip(&plan.points)
                .all(|(s, p)| s.state == State::Done && p.scenario.is_ok())
            {
                ExitCode::SUCCESS
            } else if statuses.iter().zip(&plan.points).all(|(s, p)| {
                p.scenario.is_ok()
                    && (s.state == State::Done || (s.state == State::Running && task::alive(s)))
            }) {
                println!(
                    "the other runs are being run by another process: `activenem sweep status {}` follows them",
                    dir.display()
                );
                ExitCode::SUCCESS
            } else {
                println!("failed runs: `activenem sweep status {}`", dir.display());
                ExitCode::from(1)
            }
        }
        Executor::Slurm => {
            let sub = slurm::Submission::new(&plan, &todo);
            let exe = std::env::current_exe().context("finding the activenem binary")?;
            let script = slurm::write_script(&exe, &dir, &plan, &plan.slurm, &sub)?;
            println!("script: {}", script.display());
            if args.emit {
                manifest::rebuild(&dir, &plan)?;
                println!(
                    "submit with: bash {}",
                    script.with_file_name("submit.sh").display()
                );
                return Ok(ExitCode::SUCCESS);
            }
            if sub.is_empty() {
                manifest::rebuild(&dir, &plan)?;
                println!("nothing to submit");
                return Ok(ExitCode::SUCCESS);
            }
            let ids = slurm::submit(&dir, &script, &sub)?;
            manifest::rebuild(&dir, &plan)?;
            println!(
                "submitted {} runs as Slurm jobs {}",
                sub.len(),
                ids.join(", ")
            );
            if !args.wait {
                println!("follow with: activenem sweep status {}", dir.display());
                return Ok(ExitCode::SUCCESS);
            }
            wait(&dir, &plan, &todo)?
        }
    };
    Ok(code)
}

/// Polls the status files until none of `names` is pending or running.
fn wait(dir: &Path, plan: &Plan, names: &[String]) -> anyhow::Result<ExitCode> {
    let start = std::time::Instant::now();
    let open = || -> Vec<&String> {
        names
            .iter()
            .filter(|n| {
                matches!(
                    manifest::read_status(dir, n).state,
                    State::Pending | State::Running
                )
            })
            .collect()
    };
    loop {
        if open().is_empty() {
            break;
        }
        // a job that left the queue without writing its outcome
        if let Some(q) = slurm::queued_jobs()
            && q.is_empty()
        {
            std::thread::sleep(std::time::Duration::from_secs(2));
            let open_after = open();
            if !open_after.is_empty() {
                let statuses = manifest::rebuild(dir, plan)?;
                println!("{}", counts(&statuses, plan));
                bail!(
                    "the Slurm queue is empty but {} runs never reported (e.g. {}); see {}",
                    open_after.len(),
                    open_after[0],
                    dir.join("slurm/logs").display()
                );
            }
            break;
        }
        std::thread::sleep(std::time::Duration::from_secs(2));
    }
    let statuses = manifest::rebuild(dir, plan)?;
    println!(
        "{} ({:.1} s waiting)",
        counts(&statuses, plan),
        start.elapsed().as_secs_f64()
    );
    let ok = names
        .iter()
        .all(|n| manifest::read_status(dir, n).state == State::Done);
    Ok(if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn status(dir: &Path) -> anyhow::Result<ExitCode> {
    let plan = manifest::read_plan(dir)?;
    let statuses = manifest::rebuild(dir, &plan)?;
    let queued = slurm::queued_jobs();
    println!("sweep {} in {}", plan.name, dir.display());
    println!("{}", counts(&statuses, &plan));
    for (s, p) in statuses.iter().zip(&plan.points) {
        let failed = s.state == State::Failed || (p.scenario.is_err() && s.attempts == 0);
        if failed {
            let e = s.error.clone().or_else(|| p.scenario.clone().err());
            println!("  failed      {}: {}", p.name, e.unwrap_or_default());
        } else if s.state == State::Interrupted {
            println!(
                "  interrupted {} at t = {} (resumes on the next run of the sweep)",
                p.name,
                s.t_reached.map_or("?".into(), |t| t.to_string())
            );
        } else if matches!(s.state, State::Running | State::Pending)
            && let (Some(q), Some(job)) = (&queued, &s.job)
            && !slurm::is_queued(q, job)
        {
            println!(
                "  lost        {}: Slurm job {job} is no longer queued and never reported (cancelled or killed?); rerunning the sweep retries it",
                p.name
            );
        } else if s.state == State::Running {
            println!(
                "  running     {} on {} {}",
                p.name,
                s.host.clone().unwrap_or_default(),
                s.job
                    .clone()
                    .map(|j| format!("(job {j})"))
                    .unwrap_or_default()
            );
        }
    }
    println!("manifest: {}", manifest::manifest_path(dir).display());
    Ok(ExitCode::SUCCESS)
}

fn collect(dir: &Path, out: Option<&Path>, window: Option<f64>) -> anyhow::Result<ExitCode> {
    let plan = manifest::read_plan(dir)?;
    let statuses = manifest::rebuild(dir, &plan)?;
    let runs: Vec<PathBuf> = plan
        .points
        .iter()
        .zip(&statuses)
        .filter(|(p, s)| s.state == State::Done && p.scenario.is_ok())
        .map(|(p, _)| manifest::run_dir(dir, &p.name))
        .collect();
    if runs.is_empty() {
        bail!(
            "no finished runs in {} yet ({})",
            dir.display(),
            counts(&statuses, &plan)
        );
    }
    let out = out.map_or_else(|| dir.join("collect"), Path::to_path_buf);
    println!(
        "collecting {} finished runs of {} into {}",
        runs.len(),
        plan.points.len(),
        out.display()
    );
    super::stages::analyze(&runs, Some(&out), window)
}
