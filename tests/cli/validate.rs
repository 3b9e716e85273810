//! `activenem validate` on a suite of smoke scenes: the table's values are
//! the runs' own, finished runs are reused, and the verdicts follow the
//! tolerances of `data/reference/paper.json`.

use super::{activenem, scenarios, stderr};
use activenem_schemas::tables::{ObjectRow, ValidationRow, read_table};

/// The quick suite's cases on smoke scenes (seconds, not minutes).
fn smoke_suite(dir: &std::path::Path) -> std::path::PathBuf {
    let scene = |s: &str| scenarios().join(s).display().to_string();
    let text = format!(
        "[[case]]\nid = \"fixed_point\"\nscene = \"{}\"\nsuites = [\"quick\"]\nminutes = 0.1\n\n\
         [[case]]\nid = \"aligned\"\nkind = \"aligned\"\nsuites = [\"quick\"]\nminutes = 0.1\n\n\
         [[case]]\nid = \"held_r085\"\nscene = \"{}\"\nsuites = [\"quick\"]\nminutes = 0.1\n\n\
         [[case]]\nid = \"held_r086\"\nscene = \"{}\"\nsuites = [\"quick\"]\nminutes = 0.1\n\n\
         [[case]]\nid = \"limit_cycle_x05\"\nscene = \"{}\"\nsuites = [\"quick\"]\nminutes = 0.1\n",
        scene("circle_fixed_point_smoke.toml"),
        scene("circle_held_r085_smoke.toml"),
        scene("circle_held_r086_smoke.toml"),
        scene("circle_limit_cycle_x05_smoke.toml")
    );
    let path = dir.join("suite.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Every check of the suite's cases is a row; the overshoot is the largest
/// r_o of the run's own object table; the aligned model's r_eq passes
/// (0.871 against 0.872 +- 0.002); the smoke runs are too short to settle,
/// so r_eq is missing and the run exits 1; a second call reuses the runs
/// and writes the same table.
#[test]
fn validate_reads_every_number_from_the_runs() {
    let dir = tempfile::tempdir().unwrap();
    let suite = smoke_suite(dir.path());
    let out = dir.path().join("v");
    let args = [
        "validate",
        "--suite",
        suite.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ];
    let o = activenem(&args, dir.path());
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let (rows, _) = read_table::<ValidationRow>(&out.join("validation.parquet")).unwrap();
    let ids: Vec<&str> = rows.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(
        ids,
        [
            "fixed_point.r_eq",
            "fixed_point.overshoot",
            "fixed_point.m_o",
            "fixed_point.settle_time",
            "fixed_point.lam1_max",
            "aligned.r_eq",
            "held_r085.steady",
            "held_r085.m_o",
            "held_r086.m_o",
            "limit_cycle_x05.label",
            "limit_cycle_x05.m_o"
        ]
    );
    let get = |id: &str| rows.iter().find(|r| r.id == id).unwrap();
    let (objects, _) =
        read_table::<ObjectRow>(&out.join("runs/fixed_point/object.parquet")).unwrap();
    let r_max = objects.iter().map(|r| r.r).fold(f64::MIN, f64::max);
    assert_eq!(get("fixed_point.overshoot").ours, Some(r_max));
    assert_eq!(get("fixed_point.overshoot").paper, 0.92);
    let a = get("aligned.r_eq");
    assert_eq!(a.status, "pass");
    assert!((a.ours.unwrap() - 0.872).abs() <= 0.002, "{a:?}");
    let r = get("fixed_point.r_eq");
    assert_eq!((r.status.as_str(), r.ours), ("missing", None));
    assert!(r.note.as_deref().unwrap().contains("transient"), "{r:?}");
    // the smoke run's lam1 is far from both the paper's 0.093 and this
    // code's converged 0.1067: a failure, not the known difference
    assert_eq!(get("fixed_point.lam1_max").status, "fail");
    let md = std::fs::read_to_string(out.join("validation.md")).unwrap();
    assert!(
        md.contains("| aligned.r_eq |") && md.contains("**pass**"),
        "{md}"
    );
    // the held objects' smoke runs (t = 2) have no 500-long window at
    // their end, nor a frame at t = 2000: the checks are missing and say
    // why; r_o = 0.86's m_o is compared beyond its tolerance
    let h = get("held_r085.steady");
    assert_eq!(
        (h.status.as_str(), h.compare.as_str()),
        ("missing", "within")
    );
    assert!(
        h.note.as_deref().unwrap().contains("no window of 500"),
        "{h:?}"
    );
    let h = get("held_r086.m_o");
    assert_eq!(
        (h.status.as_str(), h.compare.as_str()),
        ("missing", "beyond")
    );
    assert!(h.note.as_deref().unwrap().contains("t = 2000"), "{h:?}");
    assert!(md.contains("| > 0 |"), "{md}");

    let o = activenem(&args, dir.path());
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("4 already done, 0 to run"), "{stdout}");
    let (again, _) = read_table::<ValidationRow>(&out.join("validation.parquet")).unwrap();
    assert_eq!(again, rows);
}

/// `--list` names the shipped quick suite's cases and checks; a suite file
/// that is missing says how to give one.
#[test]
fn validate_lists_its_suite_and_names_a_missing_one() {
    let dir = tempfile::tempdir().unwrap();
    let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let o = activenem(&["validate", "--list"], repo);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    for s in [
        "fixed_point",
        "aligned",
        "limit_cycle_x05",
        "fixed_point.r_eq",
    ] {
        assert!(stdout.contains(s), "{stdout}");
    }
    let o = activenem(&["validate", "--list"], dir.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--suite"), "{}", stderr(&o));
}

/// Output into a closed pipe (`activenem validate --list | head`, the
/// reader gone) ends quietly with 141, as a Unix tool's, not with a panic.
#[test]
fn output_into_a_closed_pipe_is_not_a_panic() {
    let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let o = std::process::Command::new(super::bin())
        .args(["validate", "--list", "--full"])
        .current_dir(repo)
        .stdout(writer)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(141), "{}", stderr(&o));
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
}
