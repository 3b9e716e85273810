//! One point of a sweep, run in its own process (a local child or a Slurm
//! array task): sim (fresh, resumed after an interruption, or continued from
//! the previous link of a chain), track, analyze; its status file records
//! the outcome and the manifest is rebuilt.

use crate::commands::safety::{FolderLock, INTERRUPTED};
use crate::commands::sim;
use activenem_schemas::recording::Recording;
use activenem_schemas::scenario::Scenario;
use activenem_sim::simulation::Ending;
use activenem_sweep::manifest::{self, State, Status};
use activenem_sweep::spec::Point;
use anyhow::{Context, anyhow, bail};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn host() -> Option<String> {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
}

/// Whether the task that wrote `s` is still running on this host.
pub fn alive(s: &Status) -> bool {
    match (s.pid, &s.host) {
        (Some(pid), Some(h)) if Some(h) == host().as_ref() => {
            std::fs::read(format!("/proc/{pid}/cmdline")).is_ok_and(|c| {
                let c = String::from_utf8_lossy(&c);
                c.contains("sweep") && c.contains("task")
            })
        }
        _ => false,
    }
}

/// The Slurm job of this process, `JOBID_TASK` for array tasks.
fn slurm_job() -> Option<String> {
    let var = |k: &str| std::env::var(k).ok().filter(|v| !v.is_empty());
    match (var("SLURM_ARRAY_JOB_ID"), var("SLURM_ARRAY_TASK_ID")) {
        (Some(j), Some(t)) => Some(format!("{j}_{t}")),
        _ => var("SLURM_JOB_ID"),
    }
}

/// Runs the point `name` of the sweep in `dir`.
pub fn task(dir: &Path, name: &str) -> anyhow::Result<ExitCode> {
    // One process per point: a second sweep into the same folder (or a
    // Slurm task and a local one) claims each point by its run folder's
    // lock, and leaves a point another process holds to that process,
    // touching nothing.
    let _lock = match FolderLock::try_take(&manifest::run_dir(dir, name))? {
        Ok(lock) => lock,
        Err(pid) => {
            println!("{name}: being run by activenem process {pid}; left to it");
            return Ok(ExitCode::from(activenem_sweep::local::BUSY));
        }
    };
    let plan = manifest::read_plan(dir)?;
    let point = plan
        .point(name)
        .with_context(|| format!("the sweep in {} has no point {name}", dir.display()))?
        .clone();
    if manifest::is_done(dir, &point) {
        // another process finished it since this sweep made its list
        println!("{name}: already done by another process");
        return Ok(ExitCode::from(activenem_sweep::local::BUSY));
    }
    let mut status = manifest::read_status(dir, name);
    let resume_own = status.state == State::Interrupted;
    status = Status {
        state: State::Running,
        attempts: status.attempts + 1,
        started: Some(manifest::now()),
        host: host(),
        pid: Some(std::process::id()),
        job: slurm_job().or(status.job),
        ..Status::default()
    };
    manifest::write_status(dir, name, &status)?;
    let start = std::time::Instant::now();
    let mut sim_cpu = None;
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        run_point(dir, &point, resume_own, &mut sim_cpu)
    }))
    .unwrap_or_else(|panic| {
        let msg = panic
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown".into());
        Err(anyhow!("internal error (a bug, please report it): {msg}"))
    });
    status.wall_time_s = Some(start.elapsed().as_secs_f64());
    status.sim_cpu_s = sim_cpu;
    status.finished = Some(manifest::now());
    let code = match outcome {
        Ok((Ending::Interrupted, t)) => {
            status.state = State::Interrupted;
            status.t_reached = t;
            status.error = Some(format!(
                "interrupted at t = {}; the next attempt resumes from its checkpoint",
                t.map_or("?".into(), |t| format!("{t}"))
            ));
            println!("{name}: interrupted (resumable)");
            ExitCode::from(INTERRUPTED)
        }
        Ok((ending, t)) => {
            status.state = State::Done;
            status.t_reached = t;
            if ending == Ending::WallTime {
                status.error = Some("stopped at run.stop.wall_time".into());
            }
            println!("{name}: done ({ending:?})");
            ExitCode::SUCCESS
        }
        Err(e) => {
            status.state = State::Failed;
            if let Some(sim_error) = e
                .chain()
                .find_map(|c| c.downcast_ref::<activenem_sim::simulation::SimError>())
            {
                status.failure = Some(sim_error.mode().to_string());
                status.t_reached = sim_error.t();
            }
            status.error = Some(format!("{e:#}"));
            eprintln!("{name}: failed: {e:#}");
            ExitCode::from(1)
        }
    };
    manifest::write_status(dir, name, &status)?;
    if let Err(e) = manifest::rebuild(dir, &plan) {
        eprintln!(
            "warning: the manifest was not rebuilt ({e:#}); `activenem sweep status` rebuilds it"
        );
    }
    Ok(code)
}

/// Where this attempt starts from.
fn start_from(
    dir: &Path,
    point: &Point,
    scenario_toml: &str,
    resume_own: bool,
) -> anyhow::Result<Option<PathBuf>> {
    let rd = manifest::run_dir(dir, &point.name);
    let own = rd.join("run.mcap");
    let same_scenario =
        std::fs::read_to_string(rd.join("scenario.toml")).is_ok_and(|t| t == scenario_toml);
    if resume_own && own.exists() && same_scenario {
        return Ok(Some(own));
    }
    match &point.prev {
        None => Ok(None),
        Some(prev) => {
            let prev_status = manifest::read_status(dir, prev);
            if prev_status.state != State::Done {
                bail!(
                    "not run: the previous link {prev} of the chain is {} (a link resumes from the previous link's checkpoint)",
                    prev_status.state.as_str()
                );
            }
            Ok(Some(manifest::run_dir(dir, prev).join("run.mcap")))
        }
    }
}

/// CPU seconds this process has used so far, over all its threads: user
/// and system time from `/proc/self/stat` (Linux; in units of `USER_HZ`,
/// 100 per second in Linux's ABI, so to 10 ms). `None` elsewhere.
fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // the command name (field 2) is in parentheses and may hold spaces:
    // fields 14 and 15 (utime, stime) are the 12th and 13th after it
    let rest = &stat[stat.rfind(')')? + 1..];
    let mut f = rest.split_whitespace().skip(11);
    let utime: f64 = f.next()?.parse().ok()?;
    let stime: f64 = f.next()?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

/// Runs the point: sim, then track and analyze. `sim_cpu` receives the CPU
/// seconds of the simulation, whether it succeeds or fails.
fn run_point(
    dir: &Path,
    point: &Point,
    resume_own: bool,
    sim_cpu: &mut Option<f64>,
) -> anyhow::Result<(Ending, Option<f64>)> {
    let scenario_toml = point.scenario.clone().map_err(anyhow::Error::msg)?;
    let scenario = Scenario::from_toml_str(&scenario_toml, &[])?;
    let rd = manifest::run_dir(dir, &point.name);
    let from = start_from(dir, point, &scenario_toml, resume_own)?;
    let rec = match &from {
        Some(p) => {
            let rec = Recording::open(p)?;
            if rec.last_checkpoint.is_none() {
                if point.prev.is_some() && !p.starts_with(&rd) {
                    bail!("{} holds no checkpoint to continue from", p.display());
                }
                None // an interrupted run without a checkpoint starts again
            } else {
                Some(rec)
            }
        }
        None => None,
    };
    println!(
        "{}: {} (t_end = {})",
        point.name,
        match (&rec, &from) {
            (Some(_), Some(p)) => format!("continuing {}", p.display()),
            _ => "fresh start".into(),
        },
        scenario.run.t_end
    );
    let cpu0 = process_cpu_seconds();
    let report = sim::simulate(scenario, &rd, rec.as_ref());
    *sim_cpu = cpu0.zip(process_cpu_seconds()).map(|(a, b)| b - a);
    let report = report?;
    drop(rec);
    let t = Recording::open(&report.mcap)
        .ok()
        .and_then(|r| r.last_checkpoint.map(|c| c.t));
    if report.ending == Ending::Interrupted {
        return Ok((report.ending, t));
    }
    activenem_track::track_recording(&report.mcap, &rd, &activenem_track::TrackParams::default())?;
    activenem_analyze::analyze_runs(
        std::slice::from_ref(&rd),
        &rd,
        &activenem_analyze::AnalyzeParams::default(),
    )?;
    Ok((report.ending, t))
}
