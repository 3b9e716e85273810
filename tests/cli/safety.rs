//! The rule of docs/reliability.md, run as a user would meet it: no command
//! destroys or truncates an existing file before its replacement is
//! complete, every failure leaves what was there before and says so, no
//! panic reaches the user. Every writing command (`sim`, `sim --resume`,
//! `run`, `track`, `analyze`, `view`, `sweep`, `sweep status`, `sweep
//! collect`) is run on a finished run folder and sweep folder held on a
//! small tmpfs that is full (0, 16 kB, 128 kB and 1 MB left) and then
//! read-only. Mounting needs root (CI runs as root); elsewhere these tests
//! say so and do nothing.

use super::{bin, scenarios, stderr, tracked_smoke_run};
use activenem_schemas::recording::Recording;
use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A tmpfs mounted on a temporary folder, unmounted when dropped.
struct Tmpfs {
    dir: tempfile::TempDir,
}

const FILLER: &str = "filler";

impl Tmpfs {
    /// Mounts a tmpfs of `size_kb` kB, or says why not and returns None.
    fn mount(size_kb: u64) -> Option<Self> {
        let uid = Command::new("id").arg("-u").output().ok()?;
        if String::from_utf8_lossy(&uid.stdout).trim() != "0" {
            eprintln!("not root: the full-disk and read-only tests need a tmpfs mount; skipped");
            return None;
        }
        let dir = tempfile::tempdir().unwrap();
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size_kb}k"), "tmpfs"])
            .arg(dir.path())
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            eprintln!("mount -t tmpfs failed (no CAP_SYS_ADMIN?); skipped");
            return None;
        }
        Some(Self { dir })
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }

    /// Fills the file system, then frees about `bytes`.
    fn fill_leaving(&self, bytes: u64) {
        let path = self.path().join(FILLER);
        let mut f = std::fs::File::create(&path).unwrap();
        let chunk = vec![0u8; 4096];
        while f.write_all(&chunk).is_ok() {}
        let _ = f.flush();
        let len = std::fs::metadata(&path).unwrap().len();
        f.set_len(len.saturating_sub(bytes)).unwrap();
    }

    fn unfill(&self) {
        let _ = std::fs::remove_file(self.path().join(FILLER));
    }

    fn remount(&self, mode: &str) {
        let ok = Command::new("mount")
            .args(["-o", &format!("remount,{mode}")])
            .arg(self.path())
            .status()
            .unwrap()
            .success();
        assert!(ok, "remount {mode}");
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount")
            .arg("-l")
            .arg(self.dir.path())
            .status();
    }
}

/// Every file under `dir` (but the filler), by path relative to `dir`.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, d: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else if p.file_name().unwrap() != FILLER {
                let rel = p.strip_prefix(root).unwrap().to_path_buf();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// Whether a file a command wrote (at `path`, holding `bytes`) is
/// complete: recordings read without damage, tables open as Parquet,
/// images end as their formats end.
fn complete(path: &Path, bytes: &[u8]) -> bool {
    let ext = path.extension().map(|e| e.to_string_lossy().into_owned());
    match ext.as_deref() {
        Some("mcap") => {
            Recording::from_bytes(path, bytes.to_vec()).is_ok_and(|r| r.warnings.is_empty())
        }
        Some("parquet") => std::fs::File::open(path)
            .is_ok_and(|f| parquet::file::reader::SerializedFileReader::new(f).is_ok()),
        Some("png") => bytes.ends_with(&[0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82]),
        Some("svg") => String::from_utf8_lossy(bytes)
            .trim_end()
            .ends_with("</svg>"),
        _ => !bytes.is_empty(),
    }
}

/// Checks the rule on one command's outcome; returns whether it succeeded.
fn check_rule(what: &str, root: &Path, before: &BTreeMap<PathBuf, Vec<u8>>, o: &Output) -> bool {
    let err = stderr(o);
    assert_ne!(o.status.code(), Some(101), "{what}: a panic: {err}");
    assert!(!err.contains("panicked"), "{what}: a panic: {err}");
    let ok = o.status.success();
    if !ok {
        assert!(
            matches!(o.status.code(), Some(1 | 3)),
            "{what}: exit {:?}: {err}",
            o.status.code()
        );
        assert!(!err.trim().is_empty(), "{what} failed saying nothing");
    }
    let after = snapshot(root);
    for (p, bytes) in &after {
        let name = p.file_name().unwrap().to_string_lossy();
        assert!(
            !name.contains(".tmp"),
            "{what} left the temporary file {} ({err})",
            p.display()
        );
        if before.get(p) == Some(bytes) {
            continue;
        }
        if name == "run.mcap.partial" {
            // a failed simulation keeps what it recorded and says where
            assert!(!ok && err.contains("run.mcap.partial"), "{what}: {err}");
            continue;
        }
        assert!(
            complete(&root.join(p), bytes),
            "{what} ({}) left {} incomplete: {err}",
            if ok { "succeeded" } else { "failed" },
            p.display()
        );
    }
    for p in before.keys() {
        let lost = !after.contains_key(p);
        // a killed run's partial file is consumed by a successful resume
        let consumed = ok && p.file_name().unwrap() == "run.mcap.partial";
        assert!(!lost || consumed, "{what} deleted {} ({err})", p.display());
    }
    ok
}

/// A finished run folder `run` (scene, tables, plots, report) and a
/// finished sweep `sweep` (the 4-point smoke grid) under `dir`.
fn finished_folders(dir: &Path) -> PathBuf {
    tracked_smoke_run(dir, "run", &[]);
    let sweep = scenarios().join("../sweeps/smoke_grid.toml");
    let o = Command::new(bin())
        .args(["sweep", sweep.to_str().unwrap(), "-j", "1", "-o"])
        .arg(dir.join("sweep"))
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    sweep
}

/// The writing commands, each on the folders under `d`.
fn commands(d: &Path, sweep: &Path) -> Vec<(String, Vec<String>)> {
    let scene = scenarios().join("circle_fixed_point_smoke.toml");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let run = d.join("run");
    let mcap = run.join("run.mcap");
    let list: Vec<Vec<String>> = vec![
        vec!["track".into(), s(&mcap)],
        vec!["analyze".into(), s(&run)],
        vec![
            "view".into(),
            s(&mcap),
            "--tables".into(),
            s(&run),
            "--save".into(),
            s(&run.join("run.rrd")),
        ],
        vec![
            "sim".into(),
            s(&scene),
            "-o".into(),
            s(&run),
            "--force".into(),
        ],
        vec![
            "sim".into(),
            "--resume".into(),
            s(&mcap),
            "--set".into(),
            "run.t_end=3".into(),
        ],
        vec![
            "run".into(),
            s(&scene),
            "-o".into(),
            s(&run),
            "--force".into(),
        ],
        vec![
            "sweep".into(),
            s(sweep),
            "-j".into(),
            "1".into(),
            "-o".into(),
            s(&d.join("sweep")),
        ],
        vec!["sweep".into(), "status".into(), s(&d.join("sweep"))],
        vec!["sweep".into(), "collect".into(), s(&d.join("sweep"))],
    ];
    list.into_iter().map(|a| (a[..2].join(" "), a)).collect()
}

fn run_in(args: &[String], cwd: &Path) -> Output {
    Command::new(bin())
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap()
}

/// On a full disk every command either completes or fails leaving every
/// file as it was (a failed simulation keeps its `run.mcap.partial` and
/// says so); no temporary file is left behind.
#[test]
fn on_a_full_disk_no_command_loses_a_file() {
    let Some(fs) = Tmpfs::mount(32 * 1024) else {
        return;
    };
    let d = fs.path();
    let sweep = finished_folders(d);
    let mut failures = 0;
    for free in [0u64, 16 << 10, 128 << 10, 1 << 20] {
        for (what, args) in commands(d, &sweep) {
            let before = snapshot(d);
            fs.fill_leaving(free);
            let o = run_in(&args, d);
            fs.unfill();
            let what = format!("{what} with {free} bytes free");
            let ok = check_rule(&what, d, &before, &o);
            // Rerun's file writer may stop on the full disk without saying
            // why (its thread ends); view then names the file it could not
            // complete
            let why = if what.starts_with("view") {
                "run.rrd"
            } else {
                "No space left on device"
            };
            assert!(
                ok || o.status.code() == Some(3) || stderr(&o).contains(why),
                "{what}: the message does not say why: {}",
                stderr(&o)
            );
            let first = stderr(&o).lines().next().unwrap_or("").to_string();
            eprintln!("{what}: {}", if ok { "done".into() } else { first });
            failures += usize::from(!ok);
        }
    }
    // the budgets are small enough that most commands fail
    assert!(failures >= 9, "only {failures} commands failed");
}

/// In a read-only folder every command fails, naming the path it could
/// not write, and changes nothing.
#[test]
fn in_a_read_only_folder_every_command_fails_and_changes_nothing() {
    let Some(fs) = Tmpfs::mount(32 * 1024) else {
        return;
    };
    let d = fs.path();
    let sweep = finished_folders(d);
    let before = snapshot(d);
    fs.remount("ro");
    for (what, args) in commands(d, &sweep) {
        let o = run_in(&args, d);
        let ok = check_rule(&what, d, &before, &o);
        assert!(!ok, "{what} succeeded in a read-only folder");
        let err = stderr(&o);
        assert!(
            o.status.code() == Some(3) || err.contains(d.to_str().unwrap()),
            "{what}: the message does not name the folder: {err}"
        );
        assert!(
            o.status.code() == Some(3) || err.to_lowercase().contains("read-only"),
            "{what}: the message does not say why: {err}"
        );
    }
    assert_eq!(snapshot(d), before);
    fs.remount("rw");
}

/// Ctrl-C (SIGINT) while `run` is in its track stage stops it: exit 130,
/// the recording complete, no table half-written, and the message says how
/// to finish by hand.
#[test]
fn ctrl_c_during_runs_track_stage_stops_it() {
    use std::io::BufRead as _;
    let tmp = tempfile::tempdir().unwrap();
    let scene = scenarios().join("circle_fixed_point_smoke.toml");
    let dir = tmp.path().join("run");
    // 4,000 frames: the track stage takes about half a second
    let mut child = Command::new(bin())
        .args(["run", scene.to_str().unwrap(), "-o", dir.to_str().unwrap()])
        .args([
            "--set",
            "run.t_end=200",
            "--set",
            "run.output_interval=0.05",
            "--set",
            "discretisation.n_theta=24",
        ])
        .current_dir(tmp.path())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut out = std::io::BufReader::new(child.stdout.take().unwrap());
    let mut text = String::new();
    loop {
        let mut line = String::new();
        assert!(out.read_line(&mut line).unwrap() > 0, "run ended: {text}");
        text.push_str(&line);
        if line.contains("sim      done") {
            break;
        }
    }
    let sent = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut out, &mut rest).unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{text}{rest}");
    assert!(rest.contains("interrupted"), "{rest}");
    // (on a machine so loaded that track and analyze both finish before the
    // signal arrives, run says every stage had finished instead)
    assert!(
        rest.contains("activenem track") || rest.contains("every stage had finished"),
        "{rest}"
    );
    let rec = Recording::open(&dir.join("run.mcap")).unwrap();
    assert!(rec.warnings.is_empty(), "{:?}", rec.warnings);
    for (p, bytes) in snapshot(&dir) {
        assert!(
            complete(&dir.join(&p), &bytes),
            "{} incomplete",
            p.display()
        );
        assert!(!p.to_string_lossy().contains(".tmp"), "{}", p.display());
    }
}
