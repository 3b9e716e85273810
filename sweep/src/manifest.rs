//! Per-run status files and the manifest table rebuilt from them.
//!
//! Each run folder holds `sweep_status.json`, written atomically (temporary
//! file, then rename) by the one process that runs that point. The manifest
//! (`manifest.parquet` in the sweep folder) is rebuilt from the plan and
//! every status file under a file lock, so any number of processes (local
//! children, Slurm array tasks) may finish at once: the last rebuild sees
//! every status written before it.

use crate::spec::{Plan, Point};
use anyhow::Context;
use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray, UInt32Array};
use arrow_schema::{DataType, Field, Schema};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Where a run stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum State {
    /// Not started (or queued).
    #[default]
    Pending,
    /// Started and not finished.
    Running,
    /// Every stage finished.
    Done,
    /// A stage failed (see the error).
    Failed,
    /// Stopped by Ctrl-C or a signal after writing a checkpoint: pending,
    /// and the next attempt resumes from that checkpoint.
    Interrupted,
}

impl State {
    /// The name used in the manifest.
    pub fn as_str(self) -> &'static str {
        match self {
            State::Pending => "pending",
            State::Running => "running",
            State::Done => "done",
            State::Failed => "failed",
            State::Interrupted => "interrupted",
        }
    }
}

/// The contents of a run's `sweep_status.json`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Status {
    /// Where the run stands.
    pub state: State,
    /// The error of a failed run, or a note (interrupted at t = ...).
    pub error: Option<String>,
    /// Wall time of the last attempt, seconds.
    pub wall_time_s: Option<f64>,
    /// Attempts started.
    pub attempts: u32,
    /// Unix time the last attempt started, seconds.
    pub started: Option<f64>,
    /// Unix time it finished, seconds.
    pub finished: Option<f64>,
    /// Host that ran it.
    pub host: Option<String>,
    /// Process id of the task.
    pub pid: Option<u32>,
    /// Slurm job (`JOBID` or `JOBID_TASK`), if any.
    pub job: Option<String>,
    /// Simulated time reached (for a failed run, the time of the step that
    /// failed).
    pub t_reached: Option<f64>,
    /// CPU seconds of the simulation alone (every thread of the task,
    /// without tracking and analysis): the cost a work-precision study
    /// charts, steadier than wall time when other jobs share the machine.
    #[serde(default)]
    pub sim_cpu_s: Option<f64>,
    /// How a failed run failed (`lam1 guard (node)`, `NaN`, `contact`,
    /// ...: `activenem_sim::SimError::mode`); `None` for a run that did not
    /// fail in the simulation.
    #[serde(default)]
    pub failure: Option<String>,
}

/// Seconds since the Unix epoch.
pub fn now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// The run folder of a point.
pub fn run_dir(sweep_dir: &Path, name: &str) -> PathBuf {
    sweep_dir.join("runs").join(name)
}

fn status_path(sweep_dir: &Path, name: &str) -> PathBuf {
    run_dir(sweep_dir, name).join("sweep_status.json")
}

/// Reads a point's status; a missing or unreadable file is `Pending`.
pub fn read_status(sweep_dir: &Path, name: &str) -> Status {
    std::fs::read_to_string(status_path(sweep_dir, name))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default()
}

/// Writes `bytes` to `path` atomically (a temporary name unique to this
/// process, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    let tmp = path.with_extension(format!("tmp.{}", std::process::id()));
    let written = std::fs::write(&tmp, bytes)
        .with_context(|| format!("writing {}", path.display()))
        .and_then(|()| {
            std::fs::rename(&tmp, path)
                .with_context(|| format!("moving {} to {}", tmp.display(), path.display()))
        });
    if written.is_err() {
        // a full disk: the old file stays, the temporary one goes
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// Writes a point's status atomically.
pub fn write_status(sweep_dir: &Path, name: &str, s: &Status) -> anyhow::Result<()> {
    let dir = run_dir(sweep_dir, name);
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let text = serde_json::to_string_pretty(s).context("encoding a status")?;
    write_atomic(&status_path(sweep_dir, name), text.as_bytes())
}

/// The plan file of a sweep folder.
pub fn plan_path(sweep_dir: &Path) -> PathBuf {
    sweep_dir.join("sweep_plan.json")
}

/// Writes the plan (atomically).
pub fn write_plan(sweep_dir: &Path, plan: &Plan) -> anyhow::Result<()> {
    std::fs::create_dir_all(sweep_dir)
        .with_context(|| format!("creating {}", sweep_dir.display()))?;
    let text = serde_json::to_string_pretty(plan).context("encoding the plan")?;
    write_atomic(&plan_path(sweep_dir), text.as_bytes())
}

/// Reads the plan a sweep folder was started with.
pub fn read_plan(sweep_dir: &Path) -> anyhow::Result<Plan> {
    let p = plan_path(sweep_dir);
    let text = std::fs::read_to_string(&p).with_context(|| {
        format!(
            "{} is not a sweep folder (no {})",
            sweep_dir.display(),
            p.display()
        )
    })?;
    serde_json::from_str(&text).with_context(|| format!("{} is not a sweep plan", p.display()))
}

/// Whether a point's finished run matches its planned scenario.
pub fn is_done(sweep_dir: &Path, p: &Point) -> bool {
    read_status(sweep_dir, &p.name).state == State::Done
        && match &p.scenario {
            Ok(s) => std::fs::read_to_string(run_dir(sweep_dir, &p.name).join("scenario.toml"))
                .is_ok_and(|t| same_scenario(&t, s)),
            Err(_) => false,
        }
}

/// Whether two resolved scenarios are the same run: the same text, or the
/// same scenario once parsed (a run recorded before a key with a default
/// was added reads with that default, which is what it ran with).
fn same_scenario(a: &str, b: &str) -> bool {
    use activenem_schemas::scenario::Scenario;
    a == b
        || matches!(
            (Scenario::from_toml_str(a, &[]), Scenario::from_toml_str(b, &[])),
            (Ok(x), Ok(y)) if x == y
        )
}

/// The manifest's path.
pub fn manifest_path(sweep_dir: &Path) -> PathBuf {
    sweep_dir.join("manifest.parquet")
}

/// A numeric scalar parameter, for a Float64 column.
fn as_number(v: &str) -> Option<f64> {
    v.parse::<f64>().ok().filter(|x| x.is_finite())
}

fn opt_path(p: PathBuf) -> Option<String> {
    p.exists().then(|| p.display().to_string())
}

/// Rebuilds `manifest.parquet` from the plan and the status files, under
/// an exclusive lock on `manifest.lock`. Returns the statuses, in plan order.
pub fn rebuild(sweep_dir: &Path, plan: &Plan) -> anyhow::Result<Vec<Status>> {
    let lock_path = sweep_dir.join("manifest.lock");
    let lock = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&lock_path)
        .with_context(|| format!("opening {}", lock_path.display()))?;
    lock.lock()
        .with_context(|| format!("locking {}", lock_path.display()))?;
    let statuses: Vec<Status> = plan
        .points
        .iter()
        .map(|p| read_status(sweep_dir, &p.name))
        .collect();
    let n = plan.points.len();
    let mut fields = vec![
        Field::new("run", DataType::Utf8, false),
        Field::new("chain", DataType::Utf8, true),
        Field::new("step", DataType::UInt32, true),
    ];
    let mut cols: Vec<ArrayRef> = vec![
        Arc::new(StringArray::from(
            plan.points
                .iter()
                .map(|p| p.name.clone())
                .collect::<Vec<_>>(),
        )),
        Arc::new(StringArray::from(
            plan.points
                .iter()
                .map(|p| p.chain.clone())
                .collect::<Vec<_>>(),
        )),
        Arc::new(UInt32Array::from(
            plan.points.iter().map(|p| p.step).collect::<Vec<_>>(),
        )),
    ];
    for key in &plan.keys {
        let values: Vec<Option<String>> = plan
            .points
            .iter()
            .map(|p| {
                p.params
                    .iter()
                    .find(|(k, _)| k == key)
                    .map(|(_, v)| v.clone())
            })
            .collect();
        let numbers: Vec<Option<f64>> = values
            .iter()
            .map(|v| v.as_deref().and_then(as_number))
            .collect();
        if numbers.iter().all(Option::is_some) {
            fields.push(Field::new(key, DataType::Float64, false));
            cols.push(Arc::new(Float64Array::from(numbers)));
        } else {
            fields.push(Field::new(key, DataType::Utf8, true));
            cols.push(Arc::new(StringArray::from(values)));
        }
    }
    let string_col = |name: &str, v: Vec<Option<String>>, f: &mut Vec<Field>| -> ArrayRef {
        f.push(Field::new(name, DataType::Utf8, true));
        Arc::new(StringArray::from(v))
    };
    let float_col = |name: &str, v: Vec<Option<f64>>, f: &mut Vec<Field>| -> ArrayRef {
        f.push(Field::new(name, DataType::Float64, true));
        Arc::new(Float64Array::from(v))
    };
    fields.push(Field::new("status", DataType::Utf8, false));
    cols.push(Arc::new(StringArray::from(
        statuses
            .iter()
            .zip(&plan.points)
            .map(|(s, p)| {
                // an invalid point that never ran is failed with its error
                if p.scenario.is_err() && s.attempts == 0 {
                    State::Failed.as_str()
                } else {
                    s.state.as_str()
                }
            })
            .collect::<Vec<_>>(),
    )));
    let errors = statuses
        .iter()
        .zip(&plan.points)
        .map(|(s, p)| s.error.clone().or_else(|| p.scenario.clone().err()))
        .collect();
    cols.push(string_col("error", errors, &mut fields));
    cols.push(Arc::new(UInt32Array::from(
        statuses.iter().map(|s| s.attempts).collect::<Vec<_>>(),
    )));
    fields.push(Field::new("attempts", DataType::UInt32, false));
    cols.push(float_col(
        "wall_time_s",
        statuses.iter().map(|s| s.wall_time_s).collect(),
        &mut fields,
    ));
    cols.push(float_col(
        "t_reached",
        statuses.iter().map(|s| s.t_reached).collect(),
        &mut fields,
    ));
    cols.push(float_col(
        "sim_cpu_s",
        statuses.iter().map(|s| s.sim_cpu_s).collect(),
        &mut fields,
    ));
    cols.push(string_col(
        "failure",
        statuses.iter().map(|s| s.failure.clone()).collect(),
        &mut fields,
    ));
    cols.push(float_col(
        "started",
        statuses.iter().map(|s| s.started).collect(),
        &mut fields,
    ));
    cols.push(float_col(
        "finished",
        statuses.iter().map(|s| s.finished).collect(),
        &mut fields,
    ));
    cols.push(string_col(
        "host",
        statuses.iter().map(|s| s.host.clone()).collect(),
        &mut fields,
    ));
    cols.push(string_col(
        "job",
        statuses.iter().map(|s| s.job.clone()).collect(),
        &mut fields,
    ));
    let dirs: Vec<PathBuf> = plan
        .points
        .iter()
        .map(|p| run_dir(sweep_dir, &p.name))
        .collect();
    fields.push(Field::new("dir", DataType::Utf8, false));
    cols.push(Arc::new(StringArray::from(
        dirs.iter()
            .map(|d| d.display().to_string())
            .collect::<Vec<_>>(),
    )));
    cols.push(string_col(
        "mcap",
        dirs.iter().map(|d| opt_path(d.join("run.mcap"))).collect(),
        &mut fields,
    ));
    cols.push(string_col(
        "summary",
        dirs.iter()
            .map(|d| opt_path(d.join("summary.parquet")))
            .collect(),
        &mut fields,
    ));
    let meta = std::collections::HashMap::from([
        (
            "activenem.schema_version".to_string(),
            activenem_schemas::SCHEMA_VERSION.to_string(),
        ),
        ("activenem.sweep".to_string(), plan.name.clone()),
    ]);
    let schema = Arc::new(Schema::new(fields).with_metadata(meta));
    let batch = RecordBatch::try_new(schema.clone(), cols).context("building the manifest")?;
    debug_assert_eq!(batch.num_rows(), n);
    let path = manifest_path(sweep_dir);
    let tmp = path.with_extension(format!("parquet.tmp.{}", std::process::id()));
    let written = (|| -> anyhow::Result<()> {
        let file =
            std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        let props = parquet::file::properties::WriterProperties::builder()
            .set_compression(parquet::basic::Compression::ZSTD(Default::default()))
            .build();
        let mut w = parquet::arrow::ArrowWriter::try_new(file, schema, Some(props))
            .context("writing the manifest")?;
        w.write(&batch).context("writing the manifest")?;
        w.close()
            .with_context(|| format!("writing the manifest {}", path.display()))?;
        std::fs::rename(&tmp, &path)
            .with_context(|| format!("moving the manifest to {}", path.display()))
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written?;
    drop(lock);
    Ok(statuses)
}

#[cfg(test)]
mod tests {
    use super::same_scenario;
    use activenem_schemas::scenario::Scenario;

    /// A run recorded before `physics.closure` existed (its scenario.toml
    /// has no such key) is the same run as one resolved now with the
    /// default; a changed value is another run.
    #[test]
    fn a_key_added_with_its_default_keeps_finished_runs_finished() {
        let now = Scenario::default().to_toml();
        assert!(now.contains("closure = \"bingham\""), "{now}");
        let before: String = now
            .lines()
            .filter(|l| *l != "closure = \"bingham\"")
            .map(|l| format!("{l}\n"))
            .collect();
        assert_ne!(before, now);
        assert!(same_scenario(&before, &now));
        let other = now.replace("closure = \"bingham\"", "closure = \"fitted-6\"");
        assert!(!same_scenario(&before, &other));
        assert!(!same_scenario("not toml", &now));
    }
}
