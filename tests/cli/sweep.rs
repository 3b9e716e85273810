//! `activenem sweep`: the local executor (grid, run-time failures, reruns,
//! Ctrl-C, chains), the up-front rejection of bad values, the Slurm script,
//! and (when a Slurm cluster answers) the Slurm executor for real.

use super::{activenem, bin, stderr};
use activenem_schemas::recording::Recording;
use arrow_array::{Array, Float64Array, StringArray, UInt32Array};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn sweeps() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/sweeps")
}

fn smoke_scenario() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data/scenarios/circle_fixed_point_smoke.toml")
        .display()
        .to_string()
}

/// Writes a sweep file over the smoke scenario (t_end = 1 and `extra` in
/// `set`) with the axes `axes`.
fn smoke_sweep(dir: &Path, name: &str, extra: &str, axes: &str) -> PathBuf {
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(
        &file,
        format!(
            "base = {:?}\nset = [\"run.t_end=1\"{extra}]\n{axes}",
            smoke_scenario()
        ),
    )
    .unwrap();
    file
}

/// `activenem sweep FILE -o OUT EXTRA...` run in `cwd`.
fn sweep(file: &Path, out: &Path, extra: &[&str], cwd: &Path) -> std::process::Output {
    let mut args = vec!["sweep", file.to_str().unwrap(), "-o", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    activenem(&args, cwd)
}

fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// One manifest row: column name to a printable value (None for null).
type Row = HashMap<String, Option<String>>;

fn manifest(dir: &Path) -> Vec<Row> {
    let f = std::fs::File::open(dir.join("manifest.parquet")).unwrap();
    let reader = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(f)
        .unwrap()
        .build()
        .unwrap();
    let mut rows = Vec::new();
    for batch in reader {
        let batch = batch.unwrap();
        let schema = batch.schema();
        for i in 0..batch.num_rows() {
            let mut row = Row::new();
            for (field, col) in schema.fields().iter().zip(batch.columns()) {
                let v = if col.is_null(i) {
                    None
                } else if let Some(a) = col.as_any().downcast_ref::<StringArray>() {
                    Some(a.value(i).to_string())
                } else if let Some(a) = col.as_any().downcast_ref::<Float64Array>() {
                    Some(a.value(i).to_string())
                } else if let Some(a) = col.as_any().downcast_ref::<UInt32Array>() {
                    Some(a.value(i).to_string())
                } else {
                    panic!("unexpected column type {}", field.data_type())
                };
                row.insert(field.name().clone(), v);
            }
            rows.push(row);
        }
    }
    rows
}

fn get<'a>(row: &'a Row, key: &str) -> &'a str {
    row.get(key)
        .unwrap_or_else(|| panic!("no column {key}"))
        .as_deref()
        .unwrap_or("")
}

fn num(row: &Row, key: &str) -> f64 {
    get(row, key).parse().unwrap()
}

fn statuses(dir: &Path) -> Vec<(String, String)> {
    manifest(dir)
        .iter()
        .map(|r| (get(r, "run").to_string(), get(r, "status").to_string()))
        .collect()
}

#[test]
fn sweep_local_grid_completes_and_a_rerun_skips_finished_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("grid");
    let file = sweeps().join("smoke_grid.toml");
    let args = [
        "sweep",
        file.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-j",
        "2",
    ];
    let o = activenem(&args, tmp.path());
    assert!(o.status.success(), "{}\n{}", stdout(&o), stderr(&o));
    let rows = manifest(&out);
    assert_eq!(rows.len(), 4);
    let names: Vec<&str> = rows.iter().map(|r| get(r, "run")).collect();
    assert_eq!(
        names,
        [
            "alpha=4.8_object_centre=-0.3,0",
            "alpha=4.8_object_centre=0.4,0",
            "alpha=5_object_centre=-0.3,0",
            "alpha=5_object_centre=0.4,0"
        ]
    );
    for r in &rows {
        assert_eq!(get(r, "status"), "done", "{r:?}");
        assert!(num(r, "wall_time_s") > 0.0);
        assert_eq!(num(r, "t_reached"), 1.0);
        assert!(Path::new(get(r, "mcap")).exists());
        assert!(Path::new(get(r, "summary")).exists());
    }
    assert_eq!(num(&rows[2], "physics.alpha"), 5.0);
    assert_eq!(get(&rows[1], "geometry.object_centre"), "[0.4, 0.0]");
    let scenario =
        std::fs::read_to_string(out.join("runs/alpha=5_object_centre=0.4,0/scenario.toml"))
            .unwrap();
    assert!(scenario.contains("alpha = 5.0") && scenario.contains("object_centre = [0.4, 0.0]"));
    // the same command again runs nothing
    let mcap = out.join("runs/alpha=5_object_centre=0.4,0/run.mcap");
    let before = std::fs::metadata(&mcap).unwrap().modified().unwrap();
    let o = activenem(&args, tmp.path());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("4 already done, 0 to run"),
        "{}",
        stdout(&o)
    );
    assert_eq!(
        std::fs::metadata(&mcap).unwrap().modified().unwrap(),
        before
    );
    assert!(manifest(&out).iter().all(|r| get(r, "attempts") == "1"));
    // status and collect
    let o = activenem(&["sweep", "status", out.to_str().unwrap()], tmp.path());
    assert!(o.status.success());
    assert!(
        stdout(&o).contains("4 runs: 4 done, 0 failed"),
        "{}",
        stdout(&o)
    );
    let o = activenem(&["sweep", "collect", out.to_str().unwrap()], tmp.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let (summary, _) =
        activenem_schemas::tables::read_table::<activenem_schemas::tables::SummaryRow>(
            &out.join("collect/summary.parquet"),
        )
        .unwrap();
    assert_eq!(summary.len(), 4);
    assert!(out.join("collect/report.md").exists());
}

#[test]
fn sweep_point_failing_at_run_time_fails_alone_and_is_retried() {
    let tmp = tempfile::tempdir().unwrap();
    // zeta = 100 is a valid value, but its explicit alignment term is
    // unstable at dt = 0.05: that run stops on the nodal lam1 guard within
    // a few steps, the other three finish
    let file = smoke_sweep(
        tmp.path(),
        "gap",
        "",
        "[[axis]]\nkey = \"physics.alpha\"\nvalues = [4.8, 5.0]\n\
         [[axis]]\nkey = \"physics.zeta\"\nvalues = [0.7, 100.0]\n",
    );
    let out = tmp.path().join("gap");
    let args = ["sweep", file.to_str().unwrap(), "-o", out.to_str().unwrap()];
    let o = activenem(&args, tmp.path());
    assert_eq!(o.status.code(), Some(1), "{}\n{}", stdout(&o), stderr(&o));
    let rows = manifest(&out);
    for r in &rows {
        if num(r, "physics.zeta") == 100.0 {
            assert_eq!(get(r, "status"), "failed", "{r:?}");
            assert!(
                get(r, "error").contains("the discrete D left the physical set"),
                "{r:?}"
            );
        } else {
            assert_eq!(get(r, "status"), "done", "{r:?}");
        }
    }
    let o = activenem(&["sweep", "status", out.to_str().unwrap()], tmp.path());
    assert!(stdout(&o).contains("2 done, 2 failed"), "{}", stdout(&o));
    assert!(
        stdout(&o).contains("left the physical set"),
        "{}",
        stdout(&o)
    );
    // a rerun retries the failed ones only
    let o = activenem(&args, tmp.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stdout(&o).contains("2 already done, 2 to run"),
        "{}",
        stdout(&o)
    );
    for r in manifest(&out) {
        let want = if num(&r, "physics.zeta") == 100.0 {
            "2"
        } else {
            "1"
        };
        assert_eq!(get(&r, "attempts"), want, "{r:?}");
    }
}

#[test]
fn sweep_rejects_bad_values_before_anything_runs_naming_the_key() {
    let tmp = tempfile::tempdir().unwrap();
    let bad_k = "[[axis]]\nkey = \"discretisation.k\"\nvalues = [2, 9]\n";
    let file = smoke_sweep(tmp.path(), "bad", "", bad_k);
    let out = tmp.path().join("bad");
    for extra in [
        &[][..],
        &["--executor", "slurm", "--emit"][..],
        &["--executor", "slurm"][..],
    ] {
        let mut args = vec!["sweep", file.to_str().unwrap(), "-o", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        let o = activenem(&args, tmp.path());
        assert_eq!(o.status.code(), Some(1), "{extra:?}");
        let e = stderr(&o);
        assert!(
            e.contains("discretisation.k = 9") && e.contains("2..=7"),
            "{e}"
        );
        assert!(e.contains("nothing was run"), "{e}");
        assert!(!out.exists(), "nothing is written for a bad sweep");
    }
    // unknown keys and malformed axes are named too
    std::fs::write(&file, "[[axis]]\nkey = \"physics.alfa\"\nvalues = [1]\n").unwrap();
    let o = sweep(&file, &out, &[], tmp.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("physics.alfa"), "{}", stderr(&o));
    std::fs::write(
        &file,
        "[[axis]]\nkey = \"physics.alpha\"\nrange = { start = 1.0, stop = 2.0 }\n",
    )
    .unwrap();
    let o = sweep(&file, &out, &[], tmp.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("physics.alpha") && stderr(&o).contains("range.num"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());
    // --skip-invalid runs the valid points; the invalid one fails alone
    let file = smoke_sweep(tmp.path(), "bad", "", bad_k);
    let o = sweep(&file, &out, &["--skip-invalid"], tmp.path());
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let rows = manifest(&out);
    assert_eq!(get(&rows[0], "status"), "done");
    assert_eq!(get(&rows[1], "status"), "failed");
    assert!(
        get(&rows[1], "error").contains("discretisation.k = 9"),
        "{:?}",
        rows[1]
    );
}

#[test]
fn sweep_chain_links_resume_in_order_from_the_previous_checkpoint() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("chain");
    let file = sweeps().join("smoke_chain.toml");
    let o = sweep(&file, &out, &[], tmp.path());
    assert!(o.status.success(), "{}\n{}", stdout(&o), stderr(&o));
    check_chain(&out);
}

/// The three links ran one after the other, each to a later end time, each
/// continuing the previous recording.
fn check_chain(out: &Path) {
    let rows = manifest(out);
    let names: Vec<&str> = rows.iter().map(|r| get(r, "run")).collect();
    assert_eq!(names, ["000_zeta=0.7", "001_zeta=0.65", "002_zeta=0.6"]);
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(get(r, "status"), "done", "{r:?}");
        assert_eq!(get(r, "step"), k.to_string());
        assert_eq!(num(r, "t_reached"), 1.0 + 0.5 * k as f64);
        if k > 0 {
            assert!(
                num(r, "started") >= num(&rows[k - 1], "finished"),
                "{rows:?}"
            );
        }
    }
    let last =
        activenem_schemas::recording::Recording::open(&out.join("runs/002_zeta=0.6/run.mcap"))
            .unwrap();
    assert!(last.config.scenario_toml.contains("zeta = 0.6"));
    let times: Vec<f64> = last.frames().map(|f| f.unwrap().t).collect();
    assert_eq!(
        times.first(),
        Some(&0.0),
        "the history of the earlier links is kept"
    );
    assert!((times.last().unwrap() - 2.0).abs() < 1e-9, "{times:?}");
}

#[test]
fn sweep_ctrl_c_leaves_every_run_resumable() {
    let tmp = tempfile::tempdir().unwrap();
    // run.t_end = 600 overrides the 1 set first. A smoke run simulates about
    // 150 time units per second here, so 600 leaves each run several seconds
    // for the Ctrl-C below (t_end = 60 once finished before it arrived).
    let file = smoke_sweep(
        tmp.path(),
        "long",
        ", \"run.t_end=600\", \"run.checkpoint_interval=1000\"",
        "[[axis]]\nkey = \"physics.alpha\"\nvalues = [4.8, 5.0]\n",
    );
    let out = tmp.path().join("long");
    let mut child = Command::new(bin())
        .args([
            "sweep",
            file.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "-j",
            "2",
        ])
        .current_dir(tmp.path())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // wait until both runs are simulating, then Ctrl-C the sweep (not the runs)
    let t0 = Instant::now();
    let running = |n: &str| {
        std::fs::read_to_string(out.join("runs").join(n).join("sweep_status.json"))
            .is_ok_and(|s| s.contains("\"running\""))
            && out.join("runs").join(n).join("run.mcap.partial").exists()
    };
    while !(running("alpha=4.8") && running("alpha=5")) {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the runs did not start"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the sweep ended before Ctrl-C"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stdout(&o));
    assert!(
        stdout(&o).contains("rerun the same command"),
        "{}",
        stdout(&o)
    );
    let rows = manifest(&out);
    for r in &rows {
        assert_eq!(get(r, "status"), "interrupted", "{r:?}");
        assert!(num(r, "t_reached") < 600.0);
    }
    // the rerun resumes both from their checkpoints and finishes
    let o = sweep(&file, &out, &["-j", "2"], tmp.path());
    assert!(o.status.success(), "{}\n{}", stdout(&o), stderr(&o));
    for r in manifest(&out) {
        assert_eq!(get(&r, "status"), "done");
        assert_eq!(num(&r, "t_reached"), 600.0);
        let log = std::fs::read_to_string(Path::new(get(&r, "dir")).join("sweep.log")).unwrap();
        assert!(log.contains("continuing"), "{log}");
    }
}

#[test]
fn sweep_slurm_emit_writes_the_array_script_and_the_chain_dependencies() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("grid");
    let file = sweeps().join("smoke_grid.toml");
    let o = sweep(
        &file,
        &out,
        &[
            "--executor",
            "slurm",
            "--emit",
            "--partition",
            "short",
            "--time",
            "00:10:00",
            "--mem",
            "1G",
        ],
        tmp.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let script = std::fs::read_to_string(out.join("slurm/sweep.sbatch")).unwrap();
    let exe = std::fs::canonicalize(bin()).unwrap();
    for want in [
        "#SBATCH --partition=short",
        "#SBATCH --time=00:10:00",
        "#SBATCH --mem=1G",
        "alpha=5_object_centre=0.4,0",
        &format!("exec {} sweep task", exe.display()),
    ] {
        assert!(script.contains(want), "{want} missing in\n{script}");
    }
    let submit = std::fs::read_to_string(out.join("slurm/submit.sh")).unwrap();
    assert!(submit.contains("--array=0-3"), "{submit}");
    assert!(statuses(&out).iter().all(|(_, s)| s == "pending"));
    let out = tmp.path().join("chain");
    let file = sweeps().join("smoke_chain.toml");
    let o = sweep(&file, &out, &["--executor", "slurm", "--emit"], tmp.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let submit = std::fs::read_to_string(out.join("slurm/submit.sh")).unwrap();
    assert_eq!(
        submit.matches("--dependency=afterok:$prev").count(),
        3,
        "{submit}"
    );
    assert!(submit.contains("sweep.sbatch 002_zeta=0.6"), "{submit}");
}

/// Whether a Slurm cluster answers here (sbatch on PATH and sinfo works).
fn slurm_available() -> bool {
    let ok = |cmd: &str, args: &[&str]| {
        Command::new(cmd)
            .args(args)
            .output()
            .is_ok_and(|o| o.status.success())
    };
    ok("sbatch", &["--version"]) && ok("sinfo", &["-h"])
}

#[test]
fn sweep_slurm_array_collect_and_chain_on_a_real_cluster() {
    if !slurm_available() {
        // .ci/run starts a cluster and sets this, so CI cannot skip silently
        assert!(
            std::env::var_os("ACTIVENEM_REQUIRE_SLURM").is_none(),
            "ACTIVENEM_REQUIRE_SLURM is set but no Slurm cluster answers (sbatch/sinfo)"
        );
        println!("skipped: no Slurm cluster answers here (sbatch/sinfo); .ci/run starts one");
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("grid");
    let file = sweeps().join("smoke_grid.toml");
    let t0 = Instant::now();
    let o = sweep(&file, &out, &["--executor", "slurm", "--wait"], tmp.path());
    assert!(o.status.success(), "{}\n{}", stdout(&o), stderr(&o));
    println!(
        "slurm array sweep of 4 smoke runs: {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    let rows = manifest(&out);
    assert_eq!(rows.len(), 4);
    for r in &rows {
        assert_eq!(get(r, "status"), "done", "{r:?}");
        assert!(get(r, "job").contains('_'), "an array task: {r:?}");
    }
    let o = activenem(&["sweep", "collect", out.to_str().unwrap()], tmp.path());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.join("collect/summary.parquet").exists());
    // rerunning submits nothing
    let o = sweep(&file, &out, &["--executor", "slurm"], tmp.path());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("nothing to submit"), "{}", stdout(&o));

    let out = tmp.path().join("chain");
    let file = sweeps().join("smoke_chain.toml");
    let t0 = Instant::now();
    let o = sweep(&file, &out, &["--executor", "slurm", "--wait"], tmp.path());
    assert!(o.status.success(), "{}\n{}", stdout(&o), stderr(&o));
    println!(
        "slurm chain of 3 smoke runs: {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    check_chain(&out);
}

/// Two sweeps into one folder at once share its points instead of running
/// one twice (two simulations into one run folder left an unreadable
/// run.mcap and a run marked failed): each point is claimed by its run
/// folder's lock, a point another process holds is left to it, and both
/// sweeps end with every point done once.
#[test]
fn two_sweeps_into_one_folder_share_the_points() {
    let tmp = tempfile::tempdir().unwrap();
    // several seconds per point (see sweep_ctrl_c_leaves_every_run_resumable)
    let file = smoke_sweep(
        tmp.path(),
        "shared",
        ", \"run.t_end=600\", \"run.checkpoint_interval=1000\"",
        "[[axis]]\nkey = \"physics.alpha\"\nvalues = [4.8, 5.0, 5.2]\n",
    );
    let out = tmp.path().join("shared");
    let start = |jobs: &str| {
        Command::new(bin())
            .args(["sweep", file.to_str().unwrap(), "-o", out.to_str().unwrap()])
            .args(["-j", jobs])
            .current_dir(tmp.path())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    let first = start("1");
    // the second starts once the first is simulating its first point
    let t0 = Instant::now();
    while !out.join("runs/alpha=4.8/run.mcap.partial").exists() {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the first sweep did not start"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let second = start("2");
    let a = first.wait_with_output().unwrap();
    let b = second.wait_with_output().unwrap();
    for (o, which) in [(&a, "first"), (&b, "second")] {
        assert!(
            o.status.success(),
            "{which}: {}{}",
            stdout(o),
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let text = format!("{}{}", stdout(&a), stdout(&b));
    // every point ran once, in one of the two
    for p in ["alpha=4.8", "alpha=5", "alpha=5.2"] {
        let done = text.matches(&format!("done        {p} ")).count();
        assert_eq!(done, 1, "{p} done {done} times:\n{text}");
        let rec = Recording::open(&out.join("runs").join(p).join("run.mcap")).unwrap();
        assert!(rec.warnings.is_empty(), "{p}: {:?}", rec.warnings);
    }
    assert!(
        statuses(&out).iter().all(|(_, s)| s == "done"),
        "{:?}",
        statuses(&out)
    );
}
