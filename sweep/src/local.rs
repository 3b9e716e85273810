//! The local executor: a pool of child processes of this binary, each
//! running one point (`activenem sweep task`), with one progress bar.
//! Ctrl-C is passed to every child (SIGINT): each writes a checkpoint and
//! exits 130, its run is marked interrupted and resumes on the next attempt.

use crate::manifest::{self, State, Status};
use crate::spec::Plan;
use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// What the pool did.
#[derive(Debug, Default)]
pub struct PoolReport {
    /// Runs another process was found running (left to it).
    pub elsewhere: usize,
    /// Runs finished in this session.
    pub done: usize,
    /// Runs that failed in this session.
    pub failed: usize,
    /// Runs left resumable by Ctrl-C.
    pub interrupted: usize,
    /// Whether Ctrl-C was pressed.
    pub cancelled: bool,
}

/// Exit code of a task whose point another process is running or has
/// finished (it leaves the point to that process; EX_TEMPFAIL).
pub const BUSY: u8 = 75;

fn sigint(pid: u32) {
    // `kill` keeps this crate free of unsafe code and of a libc binding
    let _ = Command::new("kill")
        .args(["-INT", &pid.to_string()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status();
}

/// Runs the points `todo` (names, in plan order) with at most `jobs`
/// children at once, each `exe sweep task ...` (`exe`: the activenem
/// binary). A chain link starts once its previous link is done.
pub fn run_pool(
    exe: &Path,
    dir: &Path,
    plan: &Plan,
    todo: &[String],
    jobs: usize,
) -> anyhow::Result<PoolReport> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = (cores / jobs.max(1)).max(1);
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // children install their own handlers; ignore a second installation
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed));
    }
    let bar = ProgressBar::new(todo.len() as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} runs {msg} (eta {eta})",
        )
        .expect("a valid template"),
    );
    bar.enable_steady_tick(Duration::from_millis(250));
    let mut queue: Vec<String> = todo.to_vec();
    let mut running: Vec<(String, Child)> = Vec::new();
    let mut report = PoolReport::default();
    let mut signalled = false;
    // a hidden bar (no terminal) prints nothing: print the lines plainly
    let say = |line: String| {
        if bar.is_hidden() {
            println!("{line}");
        } else {
            bar.println(line);
        }
    };
    loop {
        if stop.load(Ordering::Relaxed) && !signalled {
            signalled = true;
            report.cancelled = true;
            say("Ctrl-C: stopping every run at a checkpoint (runs stay resumable)".into());
            for (_, c) in &running {
                sigint(c.id());
            }
        }
        // reap finished children
        let mut i = 0;
        while i < running.len() {
            match running[i].1.try_wait() {
                Ok(Some(exit)) => {
                    let (name, _) = running.swap_remove(i);
                    if exit.code() == Some(i32::from(BUSY)) {
                        // another process holds the point: its status is
                        // that process's to write
                        report.elsewhere += 1;
                        say(format!("  elsewhere   {name}: run by another process"));
                        bar.inc(1);
                        continue;
                    }
                    let mut st = manifest::read_status(dir, &name);
                    if st.state == State::Running || st.state == State::Pending {
                        // the child died before writing its outcome
                        // SIGINT before the run's own handler was installed
                        let sigint = exit.code() == Some(130) || exit.signal() == Some(2);
                        st.state = if sigint {
                            State::Interrupted
                        } else {
                            State::Failed
                        };
                        st.error = Some(format!(
                            "the task exited with {exit} before recording its outcome; see {}",
                            manifest::run_dir(dir, &name).join("sweep.log").display()
                        ));
                        st.finished = Some(manifest::now());
                        manifest::write_status(dir, &name, &st)?;
                    }
                    let line = match st.state {
                        State::Done => {
                            report.done += 1;
                            format!(
                                "  done        {name} ({:.1} s)",
                                st.wall_time_s.unwrap_or(0.0)
                            )
                        }
                        State::Interrupted => {
                            report.interrupted += 1;
                            format!("  interrupted {name} (resumable)")
                        }
                        _ => {
                            report.failed += 1;
                            format!(
                                "  failed      {name}: {}",
                                st.error.clone().unwrap_or_default()
                            )
                        }
                    };
                    say(line);
                    bar.inc(1);
                }
                Ok(None) => i += 1,
                Err(e) => return Err(e).context("waiting for a run"),
            }
        }
        // links whose previous link failed (or will not run) fail too
        if !signalled {
            let mut k = 0;
            while k < queue.len() {
                let name = &queue[k];
                let p = plan.point(name).context("a queued point is in the plan")?;
                let blocked = p.prev.as_ref().is_some_and(|prev| {
                    let s = manifest::read_status(dir, prev).state;
                    let pending = queue.contains(prev) || running.iter().any(|(n, _)| n == prev);
                    !pending && s != State::Done
                });
                if blocked {
                    let name = queue.remove(k);
                    let prev = p.prev.clone().unwrap_or_default();
                    let mut st = manifest::read_status(dir, &name);
                    st.state = State::Failed;
                    st.error = Some(format!(
                        "not run: the previous link {prev} of the chain did not finish"
                    ));
                    manifest::write_status(dir, &name, &st)?;
                    report.failed += 1;
                    say(format!(
                        "  skipped     {name}: the previous link {prev} did not finish"
                    ));
                    bar.inc(1);
                } else {
                    k += 1;
                }
            }
        }
        // start what is ready
        while !signalled && running.len() < jobs.max(1) {
            let ready = queue.iter().position(|n| {
                plan.point(n)
                    .and_then(|p| p.prev.as_ref())
                    .is_none_or(|prev| manifest::read_status(dir, prev).state == State::Done)
            });
            let Some(pos) = ready else { break };
            let name = queue.remove(pos);
            let rd = manifest::run_dir(dir, &name);
            std::fs::create_dir_all(&rd).with_context(|| format!("creating {}", rd.display()))?;
            let log = std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(rd.join("sweep.log"))
                .with_context(|| format!("opening {}", rd.join("sweep.log").display()))?;
            let mut cmd = Command::new(exe);
            cmd.arg("sweep")
                .arg("task")
                .arg(dir)
                .arg(&name)
                .stdin(Stdio::null())
                .stdout(log.try_clone().context("the log file")?)
                .stderr(log);
            if std::env::var_os("RAYON_NUM_THREADS").is_none() {
                cmd.env("RAYON_NUM_THREADS", threads.to_string());
            }
            let child = cmd
                .spawn()
                .with_context(|| format!("starting {}", exe.display()))?;
            running.push((name, child));
        }
        bar.set_message(format!(
            "({} running, {} failed{})",
            running.len(),
            report.failed,
            if signalled { ", stopping" } else { "" }
        ));
        if running.is_empty() && (queue.is_empty() || signalled) {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    bar.finish_and_clear();
    // anything never started stays pending
    for name in &queue {
        let st = manifest::read_status(dir, name);
        if st.state == State::Running {
            manifest::write_status(
                dir,
                name,
                &Status {
                    state: State::Pending,
                    ..st
                },
            )?;
        }
    }
    Ok(report)
}
