//! The Slurm executor: one batch script (`slurm/sweep.sbatch`) that runs
//! one point per task (`activenem sweep task DIR NAME` with the absolute
//! path of this binary), submitted as a job array for independent points and
//! as one job per chain link (the run name as the script's argument) with
//! `--dependency=afterok:<previous link>`.
//! `slurm/submit.sh` holds the same `sbatch` calls for `--emit`.

use crate::manifest::{self, State};
use crate::spec::{Plan, SlurmSpec};
use anyhow::{Context, bail};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Shell-quotes a word.
fn q(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-=,:+@%".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// What to submit: an array of independent points, and chains (each a list
/// of links in order; the first may depend on nothing).
#[derive(Debug, Default)]
pub struct Submission {
    /// Independent points (array tasks).
    pub array: Vec<String>,
    /// Chains: links to run, in order.
    pub chains: Vec<Vec<String>>,
}

impl Submission {
    /// Splits the points to run into the array and the chains.
    pub fn new(plan: &Plan, todo: &[String]) -> Self {
        let mut s = Submission::default();
        for name in todo {
            let Some(p) = plan.point(name) else { continue };
            match &p.chain {
                None => s.array.push(name.clone()),
                Some(c) => {
                    let same = |prev: &Vec<String>| {
                        plan.point(&prev[0]).and_then(|q| q.chain.as_ref()) == Some(c)
                    };
                    match s.chains.iter_mut().find(|ch| same(ch)) {
                        Some(ch) => ch.push(name.clone()),
                        None => s.chains.push(vec![name.clone()]),
                    }
                }
            }
        }
        s
    }

    /// Number of tasks.
    pub fn len(&self) -> usize {
        self.array.len() + self.chains.iter().map(Vec::len).sum::<usize>()
    }

    /// Whether there is nothing to submit.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Writes the batch script and `submit.sh`, whose tasks run `exe sweep
/// task ...` (`exe`: the activenem binary); returns the script's path.
pub fn write_script(
    exe: &Path,
    dir: &Path,
    plan: &Plan,
    opts: &SlurmSpec,
    sub: &Submission,
) -> anyhow::Result<PathBuf> {
    let exe = exe.canonicalize().unwrap_or_else(|_| exe.to_path_buf());
    let dir = dir
        .canonicalize()
        .with_context(|| format!("resolving {}", dir.display()))?;
    let sdir = dir.join("slurm");
    std::fs::create_dir_all(sdir.join("logs"))
        .with_context(|| format!("creating {}", sdir.display()))?;
    let mut s = String::new();
    let _ = writeln!(s, "#!/bin/bash");
    let _ = writeln!(
        s,
        "# activenem sweep {}: one point per task; written by `activenem sweep --executor slurm`",
        plan.name
    );
    let _ = writeln!(s, "#SBATCH --job-name={}", q(&format!("an-{}", plan.name)));
    let _ = writeln!(
        s,
        "#SBATCH --output={}",
        q(&sdir.join("logs/%A_%a.out").display().to_string())
    );
    // SIGINT two minutes before the time limit: the run checkpoints and is
    // marked interrupted (resumable) instead of being killed
    let _ = writeln!(s, "#SBATCH --signal=B:INT@120");
    if let Some(v) = &opts.partition {
        let _ = writeln!(s, "#SBATCH --partition={}", q(v));
    }
    if let Some(v) = &opts.time {
        let _ = writeln!(s, "#SBATCH --time={}", q(v));
    }
    if let Some(v) = &opts.mem {
        let _ = writeln!(s, "#SBATCH --mem={}", q(v));
    }
    if let Some(v) = &opts.account {
        let _ = writeln!(s, "#SBATCH --account={}", q(v));
    }
    if let Some(v) = opts.cpus_per_task {
        let _ = writeln!(s, "#SBATCH --cpus-per-task={v}");
    }
    for e in &opts.extra {
        let _ = writeln!(s, "#SBATCH {e}");
    }
    let _ = writeln!(s, "set -euo pipefail");
    let _ = writeln!(s, "POINTS=(");
    for n in &sub.array {
        let _ = writeln!(s, "  {}", q(n));
    }
    let _ = writeln!(s, ")");
    let _ = writeln!(
        s,
        "# array tasks pick their point from POINTS; chain links are submitted one"
    );
    let _ = writeln!(s, "# job each with the run name as the script's argument");
    let _ = writeln!(
        s,
        "point=\"${{1:-${{POINTS[${{SLURM_ARRAY_TASK_ID:-0}}]}}}}\""
    );
    let _ = writeln!(
        s,
        "export RAYON_NUM_THREADS=\"${{RAYON_NUM_THREADS:-${{SLURM_CPUS_PER_TASK:-1}}}}\""
    );
    let _ = writeln!(
        s,
        "exec {} sweep task {} \"$point\"",
        q(&exe.display().to_string()),
        q(&dir.display().to_string())
    );
    let script = sdir.join("sweep.sbatch");
    manifest::write_atomic(&script, s.as_bytes())?;

    let mut sh = String::new();
    let _ = writeln!(sh, "#!/bin/bash");
    let _ = writeln!(
        sh,
        "# submits the sweep {}: what `activenem sweep --executor slurm` does without --emit",
        plan.name
    );
    let _ = writeln!(sh, "set -euo pipefail");
    let script_q = q(&script.display().to_string());
    if !sub.array.is_empty() {
        let _ = writeln!(
            sh,
            "sbatch --parsable --array=0-{} {script_q}",
            sub.array.len() - 1
        );
    }
    for chain in &sub.chains {
        let _ = writeln!(sh, "prev=");
        for link in chain {
            let _ = writeln!(
                sh,
                "prev=$(sbatch --parsable ${{prev:+--dependency=afterok:$prev}} {script_q} {} | cut -d';' -f1); echo \"$prev\"",
                q(link)
            );
        }
    }
    manifest::write_atomic(&sdir.join("submit.sh"), sh.as_bytes())?;
    Ok(script)
}

fn sbatch(args: &[String]) -> anyhow::Result<String> {
    let out = Command::new("sbatch")
        .args(args)
        .output()
        .context("running sbatch (is Slurm installed and on PATH?)")?;
    if !out.status.success() {
        bail!(
            "sbatch {} failed ({}): {}",
            args.join(" "),
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    parse_job_id(&String::from_utf8_lossy(&out.stdout))
}

/// The job id in `sbatch --parsable` output (`123` or `123;cluster`) or in
/// its ordinary output (`Submitted batch job 123`).
pub fn parse_job_id(out: &str) -> anyhow::Result<String> {
    let word = out
        .split_whitespace()
        .last()
        .map(|w| w.split(';').next().unwrap_or(w));
    match word {
        Some(w) if !w.is_empty() && w.chars().all(|c| c.is_ascii_digit()) => Ok(w.to_string()),
        _ => bail!("cannot read a job id in sbatch's output {out:?}"),
    }
}

/// Submits the array and the chains; marks each point pending with its job.
/// Returns the job ids.
pub fn submit(dir: &Path, script: &Path, sub: &Submission) -> anyhow::Result<Vec<String>> {
    let mut ids = Vec::new();
    let mark = |name: &str, job: String| -> anyhow::Result<()> {
        let mut st = manifest::read_status(dir, name);
        st.state = State::Pending;
        st.job = Some(job);
        st.error = None;
        manifest::write_status(dir, name, &st)
    };
    let script = script.display().to_string();
    if !sub.array.is_empty() {
        let id = sbatch(&[
            "--parsable".into(),
            format!("--array=0-{}", sub.array.len() - 1),
            script.clone(),
        ])?;
        for (i, n) in sub.array.iter().enumerate() {
            mark(n, format!("{id}_{i}"))?;
        }
        ids.push(id);
    }
    for chain in &sub.chains {
        let mut prev: Option<String> = None;
        for link in chain {
            let mut args = vec!["--parsable".to_string()];
            if let Some(p) = &prev {
                args.push(format!("--dependency=afterok:{p}"));
            }
            args.push(script.clone());
            args.push(link.clone());
            let id = sbatch(&args)?;
            mark(link, id.clone())?;
            ids.push(id.clone());
            prev = Some(id);
        }
    }
    Ok(ids)
}

/// Job ids of `squeue` for this user still queued or running; `None` when
/// squeue cannot be asked.
pub fn queued_jobs() -> Option<Vec<String>> {
    let out = Command::new("squeue")
        .args(["-h", "--me", "-o", "%i"])
        .output()
        .ok()?;
    out.status.success().then(|| {
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .map(|l| l.trim().to_string())
            .collect()
    })
}

/// Whether `job` (`JOBID` or `JOBID_TASK`) is among squeue's ids (which
/// list pending array tasks as `JOBID_[0-3]`).
pub fn is_queued(queued: &[String], job: &str) -> bool {
    let base = job.split('_').next().unwrap_or(job);
    queued
        .iter()
        .any(|j| j == job || j == base || j.starts_with(&format!("{base}_[")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn job_ids_from_sbatch_output() {
        assert_eq!(parse_job_id("12345\n").unwrap(), "12345");
        assert_eq!(parse_job_id("12345;cluster\n").unwrap(), "12345");
        assert_eq!(parse_job_id("Submitted batch job 77\n").unwrap(), "77");
        assert!(parse_job_id("sbatch: error").is_err());
        let queue = vec!["12_[2-3]".to_string(), "13_0".into(), "14".into()];
        assert!(is_queued(&queue, "12_2") && is_queued(&queue, "13_0") && is_queued(&queue, "14"));
        assert!(!is_queued(&queue, "13_1") && !is_queued(&queue, "15"));
        assert_eq!(q("a b"), "'a b'");
        assert_eq!(q("alpha=4.8_seed=1"), "alpha=4.8_seed=1");
    }
}
