//! A short synthetic run replayed to a `.rrd` and read back with Rerun's own
//! decoder (`re_log_encoding`): the expected entities, static data and time
//! points are there.
#![cfg(feature = "rerun")]

use super::common;

use activenem_view::Run;
use activenem_view::rrd::{FRAME, Sink, TIME, ViewOptions, inspect_rrd, replay};

const SPATIAL: [&str; 7] = [
    "world/container",
    "world/fluid/lam1",
    "world/fluid/director_angle",
    "world/fluid/director",
    "world/object/outline",
    "world/object/velocity",
    "world/object/trajectory",
];
const TABLES: [&str; 7] = [
    "world/defects",
    "world/defects/tracks",
    "world/events",
    "events",
    "plots/m_o",
    "plots/defects/plus",
    "plots/defects/minus",
];

#[test]
fn synthetic_run_with_tables_reads_back_with_every_entity_and_time_point() {
    let dir = tempfile::tempdir().unwrap();
    let mcap = common::synthetic_run(dir.path(), true);
    let run = Run::open(&mcap, Some(dir.path())).unwrap();
    assert!(run.warnings.is_empty(), "{:?}", run.warnings);
    let rrd = dir.path().join("run.rrd");
    let summary = replay(&run, &Sink::Save(rrd.clone()), &ViewOptions::default()).unwrap();
    println!("{summary}");
    let (_, bytes) = summary.saved.clone().unwrap();
    assert!(bytes > 10_000, "{bytes} bytes");
    assert_eq!(bytes, std::fs::metadata(&rrd).unwrap().len());
    assert_eq!(summary.n_frames, common::N_FRAMES);
    assert_eq!(summary.n_defects, 2 * common::ANNIHILATION, "{summary:?}");
    assert!(summary.n_events > 0, "{summary:?}");

    let c = inspect_rrd(&rrd).unwrap();
    println!("{c:#?}");
    for e in SPATIAL
        .iter()
        .chain(&TABLES)
        .chain(&["plots/r_o", "plots/U", "plots/lam1_max"])
    {
        assert!(c.entities.contains(*e), "{e} missing from {:?}", c.entities);
    }
    assert_eq!(
        c.entities.iter().cloned().collect::<Vec<_>>(),
        summary.entities,
        "logged and decoded entities differ"
    );
    for e in ["world", "world/container", "world/fluid/lam1", "plots/r_o"] {
        assert!(c.static_entities.contains(e), "{e} not static");
    }
    assert!(c.has_blueprint);
    // one frame-timeline point per frame; the time timeline has the frames'
    // times and the object states' (two per frame, on the same grid)
    let frames = &c.time_points[FRAME];
    assert_eq!(frames.len(), common::N_FRAMES);
    assert_eq!(*frames.last().unwrap(), common::N_FRAMES as i64 - 1);
    let times = &c.time_points[TIME];
    assert_eq!(
        times.len(),
        common::N_FRAMES * common::OBJECTS_PER_FRAME,
        "{times:?}"
    );
    assert!(times.contains(&5_500_000_000), "t = 5.5 in nanoseconds");
    assert_eq!(
        c.time_points.keys().collect::<Vec<_>>(),
        [FRAME, TIME],
        "only our timelines"
    );
}

#[test]
fn synthetic_run_without_tables_has_no_defect_entities() {
    let dir = tempfile::tempdir().unwrap();
    let mcap = common::synthetic_run(dir.path(), false);
    let run = Run::open(&mcap, None).unwrap();
    let rrd = dir.path().join("bare.rrd");
    replay(&run, &Sink::Save(rrd.clone()), &ViewOptions::default()).unwrap();
    let c = inspect_rrd(&rrd).unwrap();
    for e in SPATIAL {
        assert!(c.entities.contains(e), "{e} missing from {:?}", c.entities);
    }
    for e in TABLES {
        assert!(!c.entities.contains(e), "{e} present without tables");
    }
    assert_eq!(c.time_points[FRAME].len(), common::N_FRAMES);
}

#[test]
fn unwritable_output_and_non_rrd_input_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let mcap = common::synthetic_run(dir.path(), false);
    let run = Run::open(&mcap, None).unwrap();
    // a path under a file, so no folder can be made for it
    let bad = mcap.join("run.rrd");
    let e = replay(&run, &Sink::Save(bad), &ViewOptions::default()).unwrap_err();
    assert!(!e.to_string().is_empty());
    let e = inspect_rrd(&mcap).unwrap_err();
    assert!(e.to_string().contains("run.mcap"), "{e}");
}
