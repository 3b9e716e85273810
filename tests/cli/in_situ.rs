//! In-situ defect tracking on a real run: `activenem run` from the recorded
//! chaotic stretch `data/regression/circle_chaotic_x05_t272-279.mcap`
//! observes the defects every `run.defect_every` steps, and `track` links
//! those observations between the frames.

use super::{activenem, stderr};
use activenem_schemas::recording::Recording;
use activenem_schemas::tables::{DefectRow, EventRow, ObjectRow, TrackRow, read_table};
use activenem_track::{DefectObserver, TrackParams};
use prost::Message;
use std::path::Path;

fn regression(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data/regression")
        .join(name)
}

/// From t = 272 of the shipped `circle_chaotic_x05` (the object 0.006 from
/// the wall), 7 time units at dt = 0.02 with the defects observed every 5
/// steps (the default): 71 observations, the frames' own among them
/// byte for byte; every event balanced and dated to within 0.1; the events
/// of `circle_chaotic_x05_t272-279_in_situ_events.csv` (a -1/2 replaced by
/// two pairs formed and annihilated within one output interval, which the
/// frames alone see as one defect moving 0.8); a track seen once only
/// where the field has a zero (a converged core); the counts of every
/// frame equal to its defect rows.
#[test]
fn a_run_observed_in_situ_resolves_its_events() {
    let dir = tempfile::tempdir().unwrap();
    let from = regression("circle_chaotic_x05_t272-279.mcap");
    let scene =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenarios/circle_chaotic_x05.toml");
    let run = dir.path().join("run");
    let o = activenem(
        &[
            "run",
            scene.to_str().unwrap(),
            "-o",
            run.to_str().unwrap(),
            "--set",
            &format!("initial.from={}", from.display()),
            "--set",
            "initial.at=272",
            "--set",
            "run.t_end=7",
            "--set",
            "run.checkpoint_interval=7",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let rec = Recording::open(&run.join("run.mcap")).unwrap();
    let steps: Vec<u64> = rec.observations.iter().map(|o| o.step).collect();
    assert_eq!(steps, (0..=350).step_by(5).collect::<Vec<u64>>());
    // the observation at each frame's step is the tracker's analysis of
    // that frame
    let mut observer =
        DefectObserver::new(rec.mesh().unwrap(), TrackParams::default().core_tolerance);
    let mut n_frames = 0;
    for f in rec.frames() {
        let f = f.unwrap();
        let recorded = rec.observations.iter().find(|o| o.step == f.step).unwrap();
        let fresh = observer
            .observe(&activenem_schemas::field::FieldView::of_frame(&f))
            .unwrap();
        assert_eq!(
            fresh.encode_to_vec(),
            recorded.encode_to_vec(),
            "t = {}",
            f.t
        );
        n_frames += 1;
    }
    assert_eq!(n_frames, 8);

    let (events, meta) = read_table::<EventRow>(&run.join("events.parquet")).unwrap();
    assert!(
        meta.extra
            .iter()
            .any(|(k, v)| k == "in_situ_observations" && v == "63")
    );
    for e in &events {
        assert!(e.balanced, "{e:?}");
        let dt = e.t - e.t_before.unwrap();
        assert!((dt - 0.1).abs() < 1e-9, "{e:?}");
    }
    // the reference list (kind, time to within one observation, frame)
    let want =
        std::fs::read_to_string(regression("circle_chaotic_x05_t272-279_in_situ_events.csv"))
            .unwrap();
    let want: Vec<Vec<&str>> = want
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let got: Vec<String> = events
        .iter()
        .map(|e| format!("{} {:.1} {:?}", e.kind, e.t, e.frame))
        .collect();
    assert_eq!(events.len(), want.len(), "{got:?}");
    for (e, w) in events.iter().zip(&want) {
        assert_eq!(e.kind, w[0], "{got:?}");
        let t: f64 = w[1].parse().unwrap();
        assert!((e.t - t).abs() <= 0.1 + 1e-9, "{got:?}");
        assert_eq!(e.frame, Some(w[2].parse().unwrap()), "{got:?}");
    }
    // the frames alone: fewer events, none of them in (2, 3]
    let frames_only = dir.path().join("frames_only");
    let o = activenem(
        &[
            "track",
            run.join("run.mcap").to_str().unwrap(),
            "-o",
            frames_only.to_str().unwrap(),
            "--frames-only",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let (coarse, _) = read_table::<EventRow>(&frames_only.join("events.parquet")).unwrap();
    assert!(coarse.len() < events.len(), "{coarse:?}");
    assert!(coarse.iter().all(|e| e.frame != Some(3)), "{coarse:?}");
    assert!(
        events.iter().filter(|e| e.frame == Some(3)).count() >= 4,
        "{got:?}"
    );

    let (defects, _) = read_table::<DefectRow>(&run.join("defects.parquet")).unwrap();
    let (tracks, _) = read_table::<TrackRow>(&run.join("tracks.parquet")).unwrap();
    for tr in &tracks {
        let rows: Vec<&DefectRow> = defects.iter().filter(|d| d.track_id == tr.id).collect();
        if rows.len() == 1 {
            assert!(rows[0].core_converged, "{tr:?} {rows:?}");
        }
    }
    let (objects, _) = read_table::<ObjectRow>(&run.join("object.parquet")).unwrap();
    for ob in &objects {
        let n = |q: f64| {
            defects
                .iter()
                .filter(|d| d.frame == Some(ob.frame) && d.charge == q)
                .count() as u32
        };
        assert_eq!(
            (ob.n_plus, ob.n_minus),
            (n(0.5), n(-0.5)),
            "frame {}",
            ob.frame
        );
    }
}
