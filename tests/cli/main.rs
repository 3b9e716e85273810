//! The `activenem` binary run as a user would: exit codes, messages that
//! name the offending key, the run folder and what it contains.

mod in_situ;
mod safety;
mod study;
mod sweep;
mod validate;

use activenem_schemas::recording::Recording;
use std::path::Path;
use std::process::{Command, Output};

/// The binary under test: cargo's, or `ACTIVENEM_TEST_BIN` (a copy, when
/// several checkouts share one target dir and may replace cargo's).
fn bin() -> std::path::PathBuf {
    std::env::var_os("ACTIVENEM_TEST_BIN")
        .map_or_else(|| env!("CARGO_BIN_EXE_activenem").into(), Into::into)
}

fn activenem(args: &[&str], cwd: &Path) -> Output {
    Command::new(bin())
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn scenarios() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenarios")
}

#[test]
fn run_with_no_arguments_writes_the_default_run_folder() {
    let dir = tempfile::tempdir().unwrap();
    // the default scenario, shortened: every stage runs
    let short = [
        "run",
        "--set",
        "run.t_end=1",
        "--set",
        "run.output_interval=0.2",
    ];
    let o = activenem(&short, dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let run = dir.path().join("out/default");
    for f in [
        "run.mcap",
        "object.parquet",
        "defects.parquet",
        "tracks.parquet",
        "events.parquet",
        "summary.parquet",
        "report.md",
    ] {
        assert!(run.join(f).exists(), "{f} missing");
    }
    let (objects, meta) = activenem_schemas::tables::read_table::<
        activenem_schemas::tables::ObjectRow,
    >(&run.join("object.parquet"))
    .unwrap();
    assert_eq!(objects.len(), 6);
    // the radial start carries m_o = +1 and no defects
    assert!(
        objects
            .iter()
            .all(|o| o.m_o == 1.0 && o.n_plus + o.n_minus == 0),
        "{objects:?}"
    );
    assert_eq!(
        meta.source_hash,
        Recording::open(&run.join("run.mcap")).unwrap().sha256
    );
    let rec = Recording::open(&run.join("run.mcap")).unwrap();
    assert!(!rec.truncated);
    assert_eq!(rec.config.scenario_name, "default");
    let mesh = rec.mesh().unwrap();
    assert_eq!((mesh.order, mesh.n_theta, mesh.n_r), (3, 24, 4));
    let resolved = std::fs::read_to_string(run.join("scenario.toml")).unwrap();
    assert_eq!(resolved, rec.config.scenario_toml);
    // a second run into the same folder is refused, and nothing is lost
    let before = std::fs::read(run.join("run.mcap")).unwrap();
    let o = activenem(&["run"], dir.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("already exists"), "{}", stderr(&o));
    assert_eq!(std::fs::read(run.join("run.mcap")).unwrap(), before);
    // --force replaces it
    let o = activenem(
        &[
            "run",
            "--force",
            "--set",
            "physics.alpha=4.8",
            "--set",
            "run.t_end=0.2",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let rec = Recording::open(&run.join("run.mcap")).unwrap();
    assert!(rec.config.scenario_toml.contains("alpha = 4.8"));
}

#[test]
fn run_and_check_reject_bad_values_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let o = activenem(&["run", "--set", "discretisation.k=9"], dir.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("discretisation.k = 9"),
        "{}",
        stderr(&o)
    );
    assert!(stderr(&o).contains("2..=7"), "{}", stderr(&o));
    assert!(
        !dir.path().join("out").exists(),
        "nothing is written for a bad scenario"
    );
    let o = activenem(&["check", "--set", "physics.d_r=-1"], dir.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("physics.d_r = -1"), "{}", stderr(&o));
    let o = activenem(&["check", "missing.toml"], dir.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("missing.toml"), "{}", stderr(&o));
}

#[test]
fn check_accepts_every_shipped_scenario() {
    let files: Vec<String> = std::fs::read_dir(scenarios())
        .unwrap()
        .map(|e| e.unwrap().path().display().to_string())
        .filter(|p| p.ends_with(".toml"))
        .collect();
    let mut args = vec!["check", "--quiet"];
    args.extend(files.iter().map(String::as_str));
    let o = activenem(&args, Path::new("."));
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        String::from_utf8_lossy(&o.stdout).lines().count(),
        files.len()
    );
    // the embedded default is the shipped default.toml, resolved
    let o = activenem(&["check"], Path::new("."));
    assert!(o.status.success());
    let embedded = String::from_utf8(o.stdout).unwrap();
    let shipped = activenem(
        &["check", scenarios().join("default.toml").to_str().unwrap()],
        Path::new("."),
    );
    assert_eq!(embedded, String::from_utf8(shipped.stdout).unwrap());
}

/// A malformed `--set` (no `=`, or an empty key) is a bad command line:
/// exit 2, as for clap's own parse errors, with the argument named; a
/// well-formed `--set` whose value is out of range stays a bad input (1).
#[test]
fn a_malformed_set_is_a_bad_command_line() {
    let dir = tempfile::tempdir().unwrap();
    for bad in ["physics.alpha", "=3", "physics.alpha3"] {
        for cmd in ["check", "sim", "run"] {
            let o = activenem(&[cmd, "--set", bad], dir.path());
            assert_eq!(
                o.status.code(),
                Some(2),
                "{cmd} --set {bad}: {}",
                stderr(&o)
            );
            assert!(
                stderr(&o).contains(&format!("--set {bad}")),
                "{}",
                stderr(&o)
            );
        }
    }
    let o = activenem(&["check", "--set", "physics.alpha=1e9"], dir.path());
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    // nothing was written by the refused commands
    assert!(!dir.path().join("out").exists());
}

/// `output.directory` is the folder of the run folders: with no `-o`,
/// `sim` writes `<output.directory>/<name>/run.mcap`; `-o` names the run
/// folder itself and wins; an empty directory is refused, naming the key.
#[test]
fn output_directory_holds_the_run_folders() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scenarios().join("circle_fixed_point_smoke.toml");
    let sim = |extra: &[&str]| {
        let mut args = vec![
            "sim",
            scene.to_str().unwrap(),
            "--set",
            "output.directory=\"runs/here\"",
            "--set",
            "run.t_end=0.5",
        ];
        args.extend_from_slice(extra);
        let o = activenem(&args, dir.path());
        assert!(o.status.success(), "{}", stderr(&o));
    };
    sim(&[]);
    assert!(
        dir.path()
            .join("runs/here/circle_fixed_point_smoke/run.mcap")
            .exists()
    );
    assert!(!dir.path().join("out").exists());
    sim(&["-o", "mine"]);
    assert!(dir.path().join("mine/run.mcap").exists());
    let o = activenem(&["check", "--set", "output.directory=\" \""], dir.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("output.directory"), "{}", stderr(&o));
}

/// Without the `rerun` feature, `view` says how to get it and exits 3.
#[cfg(not(feature = "rerun"))]
#[test]
fn view_without_the_rerun_feature_says_how_to_build_it() {
    let dir = tempfile::tempdir().unwrap();
    let o = activenem(&["view", "run.mcap"], dir.path());
    assert_eq!(o.status.code(), Some(3));
    let e = stderr(&o);
    assert!(
        e.contains("not been built") && e.contains("--features rerun"),
        "{e}"
    );
}

/// With the feature, a missing recording is an error (exit 1), not a panic.
#[cfg(feature = "rerun")]
#[test]
fn view_of_a_missing_recording_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let o = activenem(&["view", "run.mcap", "--save", "x.rrd"], dir.path());
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("run.mcap"), "{}", stderr(&o));
}

#[test]
fn help_documents_every_flag() {
    for sub in [
        "run", "sim", "track", "analyze", "view", "check", "validate", "sweep", "study",
    ] {
        let o = activenem(&[sub, "--help"], Path::new("."));
        assert!(o.status.success());
        let text = String::from_utf8(o.stdout).unwrap();
        assert!(text.contains("Usage: activenem"), "{sub}");
    }
    let o = activenem(&["run", "--help"], Path::new("."));
    let text = String::from_utf8(o.stdout).unwrap();
    for flag in [
        "--output",
        "--set",
        "--force",
        "default: <output.directory>/<scenario name>",
    ] {
        assert!(text.contains(flag), "run --help lacks {flag}");
    }
}

#[test]
fn closure_reads_json_lines_and_names_bad_ones() {
    use std::io::Write;
    let mut child = Command::new(bin())
        .args(["closure", "--model", "bingham"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(b"{\"d11\": 0.5, \"d12\": 0.0}\n{\"d11\": 2.0, \"d12\": 0.0}\n")
        .unwrap();
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    let lines: Vec<serde_json::Value> = String::from_utf8(o.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    // isotropy: S1111 = S2222 = 3/8, S1122 = 1/8 (the 2-D isotropic moments)
    assert_eq!(lines[0]["lam1"].as_f64().unwrap(), 0.5);
    assert!((lines[0]["s1111"].as_f64().unwrap() - 0.375).abs() < 1e-15);
    assert!((lines[0]["s1122"].as_f64().unwrap() - 0.125).abs() < 1e-15);
    assert_eq!(lines[1]["line"], 2);
    assert!(lines[1]["error"].as_str().unwrap().contains("lam1"));
    let o = activenem(&["closure", "--model", "cubic"], Path::new("."));
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("--model cubic") && stderr(&o).contains("quadratic"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn homogeneous_reports_the_equilibrium_and_the_isotropic_threshold() {
    let o = activenem(&["homogeneous", "--zeta", "0.7", "--json"], Path::new("."));
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!((v["lam1_star"].as_f64().unwrap() - 0.0149572).abs() < 1e-6);
    assert_eq!(v["isotropic_stable"], false);
    assert!((v["zeta_threshold"].as_f64().unwrap() - 0.08).abs() < 1e-12);
    let o = activenem(&["homogeneous", "--zeta", "0.05", "--json"], Path::new("."));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["isotropic_stable"], true);
    assert_eq!(v["lam1_star"].as_f64().unwrap(), 0.5);
    let o = activenem(&["homogeneous", "--zeta=-1"], Path::new("."));
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("zeta"), "{}", stderr(&o));
}

#[test]
fn aligned_prints_the_force_curve_r_eq_and_its_stability_and_plots_it() {
    let dir = tempfile::tempdir().unwrap();
    let o = activenem(
        &[
            "aligned",
            "--alpha",
            "4.8",
            "--ro",
            "0.85:0.89:0.01",
            "--json",
            "-o",
            "plots",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["rows"].as_array().unwrap().len(), 5);
    let eq = &v["equilibria"][0];
    assert!((eq["r_eq"].as_f64().unwrap() - 0.8711).abs() < 1e-3, "{eq}");
    assert_eq!(eq["stable"], true);
    for ext in ["svg", "png"] {
        let f = dir.path().join(format!("plots/aligned_forces.{ext}"));
        assert!(
            std::fs::metadata(&f).unwrap().len() > 1000,
            "{}",
            f.display()
        );
    }
    let o = activenem(
        &[
            "aligned",
            "--ro",
            "0.86:0.88:0.01",
            "--state",
            "circumferential",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(
        text.contains("r_eq = 0.871") && text.contains("unstable"),
        "{text}"
    );

    for (ro, want) in [
        ("0.83:1.2:0.005", "[0, 1)"),
        ("0.83:0.92:0", "STEP must be > 0"),
        ("0.83:0.92:-0.01", "STEP must be > 0"),
        ("-0.1:0.5:0.1", "[0, 1)"),
        ("0.83-0.92", "is not a number"),
        // a STEP so small that the count overflows a usize
        ("0.83:0.92:1e-300", "at most 10000"),
    ] {
        let o = activenem(&["aligned", &format!("--ro={ro}")], dir.path());
        assert_eq!(o.status.code(), Some(1), "{ro}");
        let e = stderr(&o);
        assert!(e.contains("--ro") && e.contains(want), "{ro}: {e}");
        assert!(!e.contains("panicked"), "{e}");
    }
    let o = activenem(&["aligned", "--k", "9"], dir.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--k 9"), "{}", stderr(&o));

    let o = activenem(&["aligned", "--help"], dir.path());
    // clap wraps lines: compare with whitespace collapsed
    let text = String::from_utf8(o.stdout).unwrap();
    let text = text.split_whitespace().collect::<Vec<_>>().join(" ");
    for flag in [
        "--alpha",
        "--ro",
        "--state",
        "--json",
        "--output",
        "default: 4.8",
        "default: 0.83:0.92:0.005",
        "default: radial",
        "default: out/aligned",
        "object radii",
    ] {
        assert!(text.contains(flag), "aligned --help lacks {flag}");
    }
}

/// Starts `sim` of `scene` into `dir` to a t_end it will not reach, and
/// returns once it has written 100 kB of its partial recording.
fn start_long_sim(scene: &Path, dir: &Path, cwd: &Path) -> std::process::Child {
    use std::time::{Duration, Instant};
    let mut child = Command::new(bin())
        .args([
            "sim",
            scene.to_str().unwrap(),
            "--set",
            "run.t_end=100000",
            "-o",
            dir.to_str().unwrap(),
        ])
        .current_dir(cwd)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let partial = dir.join("run.mcap.partial");
    while !partial.exists() || std::fs::metadata(&partial).unwrap().len() < 100_000 {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the run did not start"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended by itself"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child
}

/// Sends SIGTERM to `child` and waits for it.
fn sigterm(child: std::process::Child) -> Output {
    let killed = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    child.wait_with_output().unwrap()
}

/// SIGTERM (what `scancel` and most batch systems send) stops `sim` like
/// Ctrl-C: a checkpoint, a closed recording, exit 130; `--resume` then
/// continues bit for bit: every frame and object state equals those of an
/// uninterrupted run to the same end time.
#[test]
fn sim_stops_on_sigterm_with_a_checkpoint_and_resumes_bit_for_bit() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = scenarios().join("circle_fixed_point_smoke.toml");
    let dir = tmp.path().join("cut");
    let child = start_long_sim(&scene, &dir, tmp.path());
    let partial = dir.join("run.mcap.partial");
    let o = sigterm(child);
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(!partial.exists());
    let cut = Recording::open(&dir.join("run.mcap")).unwrap();
    let ck = cut
        .last_checkpoint
        .clone()
        .expect("a checkpoint at the stop");
    let t_end = format!("run.t_end={}", ck.t + 1.0);
    // resume to ck.t + 1, and run the same uninterrupted
    let o = activenem(
        &[
            "sim",
            "--resume",
            dir.join("run.mcap").to_str().unwrap(),
            "--set",
            &t_end,
            "-o",
            tmp.path().join("resumed").to_str().unwrap(),
        ],
        tmp.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = activenem(
        &[
            "sim",
            scene.to_str().unwrap(),
            "--set",
            &t_end,
            "-o",
            tmp.path().join("whole").to_str().unwrap(),
        ],
        tmp.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let a = Recording::open(&tmp.path().join("resumed/run.mcap")).unwrap();
    let b = Recording::open(&tmp.path().join("whole/run.mcap")).unwrap();
    let fa: Vec<_> = a.frames().map(|f| f.unwrap()).collect();
    let fb: Vec<_> = b.frames().map(|f| f.unwrap()).collect();
    assert!(
        fa.len() > 2 && fa.len() == fb.len(),
        "{} frames against {}",
        fa.len(),
        fb.len()
    );
    assert_eq!(fa, fb, "frames of the resumed run differ");
    assert_eq!(
        a.objects, b.objects,
        "object states of the resumed run differ"
    );
    // the in-situ defect observations too (encoded: a -1/2's orientation
    // is NaN)
    let enc = |r: &Recording| -> Vec<Vec<u8>> {
        r.observations
            .iter()
            .map(prost::Message::encode_to_vec)
            .collect()
    };
    assert!(!a.observations.is_empty());
    assert_eq!(
        enc(&a),
        enc(&b),
        "in-situ observations of the resumed run differ"
    );
}

/// The smoke scene simulated into `cwd/run`: the scene file and the folder.
fn smoke_run(cwd: &Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let scene = scenarios().join("circle_fixed_point_smoke.toml");
    let dir = cwd.join("run");
    let o = activenem(
        &["sim", scene.to_str().unwrap(), "-o", dir.to_str().unwrap()],
        cwd,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    (scene, dir)
}

/// `activenem run` of the smoke scene (with `--set` for each of `sets`)
/// into `cwd/name`: the folder, with its recording, tables and report.
fn tracked_smoke_run(cwd: &Path, name: &str, sets: &[&str]) -> std::path::PathBuf {
    let scene = scenarios().join("circle_fixed_point_smoke.toml");
    let dir = cwd.join(name);
    let mut args = vec!["run", scene.to_str().unwrap(), "-o", dir.to_str().unwrap()];
    for s in sets {
        args.extend(["--set", s]);
    }
    let o = activenem(&args, cwd);
    assert!(o.status.success(), "{}", stderr(&o));
    dir
}

/// A resume the checkpoint refuses (another dt) leaves its input as it
/// was, even when the input is the run folder's own `run.mcap.partial`
/// (what kill -9 leaves): the partial file is created only after the
/// checkpoint is accepted.
#[test]
fn a_refused_resume_leaves_the_recording_intact() {
    let tmp = tempfile::tempdir().unwrap();
    let (scene, dir) = smoke_run(tmp.path());
    // a complete recording stands in for the partial file of a killed run
    let partial = dir.join("run.mcap.partial");
    std::fs::rename(dir.join("run.mcap"), &partial).unwrap();
    let before = std::fs::read(&partial).unwrap();
    let o = activenem(
        &[
            "sim",
            "--resume",
            partial.to_str().unwrap(),
            "--set",
            "discretisation.dt=0.025",
        ],
        tmp.path(),
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("checkpoint"), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(&partial).unwrap(),
        before,
        "the input changed"
    );
    assert!(!dir.join("run.mcap").exists());
    // a fresh run into the folder does not replace the killed run's file
    let o = activenem(
        &["sim", scene.to_str().unwrap(), "-o", dir.to_str().unwrap()],
        tmp.path(),
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("--resume"), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(&partial).unwrap(),
        before,
        "the partial changed"
    );
    // a resume to a t_end the checkpoint has passed says so
    let o = activenem(
        &[
            "sim",
            "--resume",
            partial.to_str().unwrap(),
            "--set",
            "run.t_end=1",
        ],
        tmp.path(),
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("nothing to resume"), "{}", stderr(&o));
}

/// Two commands into one run folder at once: the second is refused while
/// the first holds the folder's lock, and the first still ends with a
/// readable recording; a lock left by a killed process is taken over.
#[test]
fn a_run_folder_in_use_is_refused_and_a_stale_lock_taken_over() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = scenarios().join("circle_fixed_point_smoke.toml");
    let dir = tmp.path().join("run");
    let first = start_long_sim(&scene, &dir, tmp.path());
    for cmd in [
        vec![
            "sim",
            scene.to_str().unwrap(),
            "-o",
            dir.to_str().unwrap(),
            "--force",
        ],
        vec![
            "run",
            scene.to_str().unwrap(),
            "-o",
            dir.to_str().unwrap(),
            "--force",
        ],
    ] {
        let o = activenem(&cmd, tmp.path());
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("in use by activenem process"),
            "{}",
            stderr(&o)
        );
    }
    let o = sigterm(first);
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    Recording::open(&dir.join("run.mcap")).unwrap();
    assert!(!dir.join(".activenem.lock").exists());
    // a lock whose process is gone does not block the folder
    std::fs::write(dir.join(".activenem.lock"), "4000000000\n").unwrap();
    let o = activenem(
        &[
            "sim",
            scene.to_str().unwrap(),
            "-o",
            dir.to_str().unwrap(),
            "--force",
        ],
        tmp.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

/// A resume whose writes fail part way (a full disk; here the file-size
/// limit `ulimit -f`, with SIGXFSZ ignored so a write past it fails) says
/// so and leaves the good `run.mcap` it resumed from as it was, instead of
/// renaming the broken partial file over it.
#[test]
fn a_resume_that_cannot_write_leaves_the_good_recording() {
    let tmp = tempfile::tempdir().unwrap();
    let (_, dir) = smoke_run(tmp.path());
    let mcap = dir.join("run.mcap");
    let before = std::fs::read(&mcap).unwrap();
    // 400 blocks of 512 bytes: more than the replayed history (the file
    // above, about 150 kB), less than the run to t = 6
    assert!(before.len() < 400 * 512, "{} bytes", before.len());
    let o = Command::new("sh")
        .args(["-c", "trap '' XFSZ; ulimit -f 400; exec \"$0\" \"$@\""])
        .arg(bin())
        .args([
            "sim",
            "--resume",
            mcap.to_str().unwrap(),
            "--set",
            "run.t_end=6",
        ])
        .current_dir(tmp.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("untouched"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&mcap).unwrap(), before, "run.mcap changed");
}

/// A negative `--ro` reaches the range check (a clear error naming the flag
/// and the range) rather than clap's "unexpected argument".
#[test]
fn resistance_rejects_a_negative_offset_naming_the_flag() {
    let tmp = tempfile::tempdir().unwrap();
    let o = activenem(&["resistance", "--ro", "-0.5"], tmp.path());
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("--ro -0.5") && e.contains(">= 0"), "{e}");
}

/// `analyze --window T` decides the label on the last T time units: the
/// report says so; a window that is not a positive time is refused naming
/// the flag (a negative one reaches the check, not clap's parse error).
#[test]
fn analyze_window_is_the_last_t_time_units() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tracked_smoke_run(tmp.path(), "run", &[]);
    let o = activenem(
        &["analyze", dir.to_str().unwrap(), "--window", "1.5"],
        tmp.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // the smoke run ends at t = 2: the window is [0.5, 2]
    let (rows, _) = activenem_schemas::tables::read_table::<activenem_schemas::tables::SummaryRow>(
        &dir.join("summary.parquet"),
    )
    .unwrap();
    assert_eq!((rows[0].window_start, rows[0].window_end), (0.5, 2.0));
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("window = last 1.5 time units"), "{report}");
    for bad in ["-3", "0", "nan"] {
        let o = activenem(
            &["analyze", dir.to_str().unwrap(), "--window", bad],
            tmp.path(),
        );
        assert_eq!(o.status.code(), Some(1), "{bad}: {}", stderr(&o));
        assert!(stderr(&o).contains("--window"), "{bad}: {}", stderr(&o));
    }
}

/// `plot` draws a field snapshot (the last frame by default, and at --t)
/// and a montage as complete SVG and PNG files; bad values name the flag.
#[test]
fn plot_draws_snapshots_and_a_montage() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tracked_smoke_run(tmp.path(), "run", &[]);
    let mcap = dir.join("run.mcap");
    let o = activenem(&["plot", mcap.to_str().unwrap()], tmp.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let fields = dir.join("plots/fields");
    // the smoke run ends at t = 2
    for f in ["field_t2.0.png", "field_t2.0.svg"] {
        let bytes = std::fs::read(fields.join(f)).unwrap();
        assert!(bytes.len() > 10_000, "{f}: {} bytes", bytes.len());
    }
    let o = activenem(
        &[
            "plot",
            mcap.to_str().unwrap(),
            "--t",
            "1",
            "--montage",
            "0:2:3",
        ],
        tmp.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let png = std::fs::read(fields.join("montage_t0-2_n3.png")).unwrap();
    assert!(png.ends_with(&[0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82]));
    let svg = std::fs::read_to_string(fields.join("field_t1.0.svg")).unwrap();
    assert!(svg.contains("t = 1.0") && svg.trim_end().ends_with("</svg>"));
    // a movie of 5 frames: a looping GIF, complete (its trailer byte)
    let o = activenem(
        &[
            "plot",
            mcap.to_str().unwrap(),
            "--movie",
            "0:2:5",
            "--fps",
            "5",
        ],
        tmp.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let gif = std::fs::read(fields.join("movie_t0-2_n5.gif")).unwrap();
    assert!(gif.starts_with(b"GIF89a") && gif.ends_with(&[0x3b]));
    // five image descriptors (0x2c after a graphic control block's end)
    let frames = gif.windows(2).filter(|w| w == &[0x00, 0x2c]).count();
    assert!(frames >= 5, "{frames} frames");
    // the tables of another recording are refused, not drawn on this one
    let other = tracked_smoke_run(tmp.path(), "other", &["run.t_end=1"]);
    let o = activenem(
        &[
            "plot",
            mcap.to_str().unwrap(),
            "--tables",
            other.to_str().unwrap(),
        ],
        tmp.path(),
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("another recording"), "{}", stderr(&o));
    for (flag, bad) in [
        ("--movie", "0:2:5000"),
        ("--fps", "0"),
        ("--montage", "0:2:99"),
        ("--montage", "2:0:3"),
        ("--montage", "a:2:3"),
        ("--t", "nan"),
    ] {
        let o = activenem(&["plot", mcap.to_str().unwrap(), flag, bad], tmp.path());
        assert_eq!(o.status.code(), Some(1), "{flag} {bad}: {}", stderr(&o));
        assert!(stderr(&o).contains(flag), "{flag} {bad}: {}", stderr(&o));
    }
}

/// `plot --events` on the stretch of a real chaotic run in data/regression
/// (four events: two crossings of the gap, a pair formation, an
/// annihilation): one figure of a before and an at panel per event kind,
/// four panels to a row; refused with no events table.
#[test]
fn plot_draws_the_first_event_of_each_kind() {
    let tmp = tempfile::tempdir().unwrap();
    let mcap = tmp.path().join("run.mcap");
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("data/regression/circle_chaotic_x05_t272-279.mcap"),
        &mcap,
    )
    .unwrap();
    let o = activenem(&["plot", mcap.to_str().unwrap(), "--events"], tmp.path());
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("no events table"), "{}", stderr(&o));
    let o = activenem(&["track", mcap.to_str().unwrap()], tmp.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let o = activenem(&["plot", mcap.to_str().unwrap(), "--events"], tmp.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let png = std::fs::read(tmp.path().join("plots/fields/events.png")).unwrap();
    // IHDR: width and height, big-endian, at bytes 16..24
    let (w, h) = (
        u32::from_be_bytes(png[16..20].try_into().unwrap()),
        u32::from_be_bytes(png[20..24].try_into().unwrap()),
    );
    // gap_transfer, pair_formation, pair_annihilation: 6 panels, 4 to a row
    assert_eq!((w, h), (4 * 560, 2 * 520));
    let svg = std::fs::read_to_string(tmp.path().join("plots/fields/events.svg")).unwrap();
    for title in [
        "pair_formation before: t = 276.0",
        "pair_annihilation at: t = 278.0",
        "gap_transfer at: t = 273.0",
    ] {
        assert!(svg.contains(title), "{title}");
    }
}

/// `initial.from`: a run starts from a recorded frame. On the same mesh the
/// first frame is the recorded one (D and the object's centre, bit for
/// bit) and the resolved scenario holds the recording's absolute path and
/// that centre; at another resolution it runs; `initial.at` picks a frame
/// and names itself when there is none; without `initial.from` it is
/// refused.
#[test]
fn a_run_starts_from_a_recorded_frame() {
    let tmp = tempfile::tempdir().unwrap();
    let a = tracked_smoke_run(tmp.path(), "a", &[]);
    let src = Recording::open(&a.join("run.mcap")).unwrap();
    let frames: Vec<_> = src.frames().map(Result::unwrap).collect();
    let (last, mid) = (frames.last().unwrap(), &frames[2]);
    let b = tracked_smoke_run(tmp.path(), "b", &["initial.from=a/run.mcap"]);
    let first = Recording::open(&b.join("run.mcap"))
        .unwrap()
        .frames()
        .next()
        .unwrap()
        .unwrap();
    assert_eq!((first.t, first.x_o, first.y_o), (0.0, last.x_o, last.y_o));
    assert_eq!((&first.d11, &first.d12), (&last.d11, &last.d12));
    let toml = std::fs::read_to_string(b.join("scenario.toml")).unwrap();
    let abs = a.join("run.mcap").canonicalize().unwrap();
    assert!(
        toml.contains(&format!("from = \"{}\"", abs.display())),
        "{toml}"
    );
    let c = tracked_smoke_run(
        tmp.path(),
        "c",
        &[
            "initial.from=a/run.mcap",
            &format!("initial.at={}", mid.t),
            "discretisation.n_theta=20",
        ],
    );
    let first = Recording::open(&c.join("run.mcap"))
        .unwrap()
        .frames()
        .next()
        .unwrap()
        .unwrap();
    assert_eq!((first.x_o, first.y_o), (mid.x_o, mid.y_o));
    assert_ne!(first.d11.len(), mid.d11.len());
    let scene = scenarios().join("circle_fixed_point_smoke.toml");
    for (sets, key) in [
        (
            vec!["initial.from=a/run.mcap", "initial.at=0.7"],
            "initial.at = 0.7",
        ),
        (vec!["initial.at=1"], "initial.at"),
        (vec!["initial.from=none.mcap"], "initial.from"),
    ] {
        let mut args = vec!["run", scene.to_str().unwrap(), "-o", "d"];
        for s in &sets {
            args.extend(["--set", s]);
        }
        let o = activenem(&args, tmp.path());
        assert_ne!(o.status.code(), Some(0), "{sets:?}");
        assert!(stderr(&o).contains(key), "{sets:?}: {}", stderr(&o));
        assert!(!tmp.path().join("d/run.mcap").exists());
    }
}
