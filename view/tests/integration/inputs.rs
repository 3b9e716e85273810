//! Bad inputs to a replay give errors, never a panic (no Rerun needed).

use super::common;

use activenem_view::{Run, ViewError};

#[test]
fn missing_corrupt_and_foreign_inputs_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let e = Run::open(&dir.path().join("nope.mcap"), None).unwrap_err();
    assert!(matches!(e, ViewError::Recording(_)), "{e}");
    assert!(e.to_string().contains("nope.mcap"), "{e}");

    let junk = dir.path().join("junk.mcap");
    std::fs::write(&junk, b"this is not an mcap file at all").unwrap();
    let e = Run::open(&junk, None).unwrap_err();
    assert!(e.to_string().contains("junk.mcap"), "{e}");

    let good = common::synthetic_run(dir.path(), false);
    // a tables folder without tables
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let e = Run::open(&good, Some(&empty)).unwrap_err();
    assert!(matches!(e, ViewError::NoTables { .. }), "{e}");
    // a table that is not Parquet
    std::fs::write(empty.join("defects.parquet"), b"garbage").unwrap();
    let e = Run::open(&good, Some(&empty)).unwrap_err();
    assert!(matches!(e, ViewError::Table(_)), "{e}");

    // every cut of the file either opens (with warnings) or is an error
    let bytes = std::fs::read(&good).unwrap();
    for cut in (0..bytes.len()).step_by(bytes.len() / 37 + 1) {
        let p = dir.path().join("cut.mcap");
        std::fs::write(&p, &bytes[..cut]).unwrap();
        if let Ok(run) = Run::open(&p, None) {
            assert!(run.recording.n_frames > 0);
        }
    }
}

#[test]
fn tables_are_read_and_checked_against_the_recording() {
    let dir = tempfile::tempdir().unwrap();
    let path = common::synthetic_run(dir.path(), true);
    let run = Run::open(&path, Some(dir.path())).unwrap();
    let t = run.tables.as_ref().unwrap();
    assert_eq!(t.object.len(), common::N_FRAMES);
    assert!(!t.defects.is_empty());
    assert!(
        t.missing.is_empty() && !t.hash_mismatch,
        "{:?}",
        run.warnings
    );
    // tables of another recording are shown, with a warning
    let other = tempfile::tempdir().unwrap();
    let path2 = common::synthetic_run_of(other.path(), false, "# another run\n");
    let run2 = Run::open(&path2, Some(dir.path())).unwrap();
    assert!(run2.tables.as_ref().unwrap().hash_mismatch);
    assert!(
        run2.warnings
            .iter()
            .any(|w| w.contains("another recording")),
        "{:?}",
        run2.warnings
    );
}
