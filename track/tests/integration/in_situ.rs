//! In-situ defect observations (`/defects`) linked between frames: events
//! that one output interval hides, resolved to the observation interval.

use activenem_schemas::field::FieldView;
use activenem_schemas::mesh::MeshTopology;
use activenem_schemas::recording::Recording;
use activenem_track::synth::{
    SyntheticField, circle_frame, circle_nodes, write_recording_observed,
};
use activenem_track::{DefectObserver, TrackError, TrackParams, track_frames};

const TOML: &str = "[scene]\nname = \"synthetic\"\n";

/// The field at observation `i` (time `i / 4`): no defect at the frames
/// (i = 0, 4, 8), a +-1/2 pair 0.2 apart at t = 0.25, 0.4 apart at 0.5,
/// gone again at 0.75 (annihilated), all within the first output interval.
fn field(i: usize) -> SyntheticField {
    let sep = match i {
        1 => Some(0.2),
        2 => Some(0.4),
        _ => None,
    };
    SyntheticField {
        object_centre: (0.3, 0.0),
        background: 0.2,
        defects: sep.map_or_else(Vec::new, |s| {
            vec![(-1.25, 0.1 - s / 2.0, 0.5), (-1.25, 0.1 + s / 2.0, -0.5)]
        }),
        ..Default::default()
    }
}

/// Frames every 4 observations; the observations between them made by the
/// detector `track` runs, as the simulation makes them.
fn recording(dir: &std::path::Path, core_tolerance: f64) -> Recording {
    let topo = MeshTopology::o_grid(3, 24, 4);
    let mut observer = DefectObserver::new(topo.clone(), core_tolerance);
    let (mut frames, mut observations) = (Vec::new(), Vec::new());
    for i in 0..9 {
        let (t, step) = (0.25 * i as f64, 5 * i as u64);
        let f = field(i);
        if i % 4 == 0 {
            frames.push(circle_frame(&topo, &f, t, step));
        }
        let (x, y) = circle_nodes(&topo, f.object_centre, 1.0, 2.0);
        let (d11, d12) = f.sample(&x, &y);
        let o = observer
            .observe(&FieldView {
                t,
                step,
                x_o: f.object_centre,
                x: &x,
                y: &y,
                d11: &d11,
                d12: &d12,
            })
            .unwrap();
        observations.push(o.clone());
    }
    let path = dir.join("run.mcap");
    write_recording_observed(&path, TOML, &topo, &frames, &[], &observations).unwrap();
    Recording::open(&path).unwrap()
}

/// A pair that forms and annihilates between two frames: the frames alone
/// see nothing; with the in-situ observations it is a pair formation at
/// t = 0.25 and an annihilation at 0.75, each resolved to the observation
/// interval (t_before = t - 0.25) and dated to frame 1, the first frame
/// after it; its tracks are seen in no frame.
#[test]
fn a_pair_living_between_two_frames_is_seen_in_situ() {
    let dir = tempfile::tempdir().unwrap();
    let rec = recording(dir.path(), TrackParams::default().core_tolerance);
    assert_eq!(rec.observations.len(), 9);
    let frames_only = track_frames(
        &rec,
        &TrackParams {
            in_situ: false,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(frames_only.events.is_empty(), "{:?}", frames_only.events);
    assert!(frames_only.defects.is_empty());

    let out = track_frames(&rec, &TrackParams::default()).unwrap();
    // the observations at the frames' steps are the frames' own analyses:
    // 9 observations linked, 6 of them between frames
    assert_eq!(out.n_in_situ, 6);
    let events: Vec<String> = out
        .events
        .iter()
        .map(|e| {
            format!(
                "{} {} {:?} {:?} {}",
                e.kind, e.t, e.t_before, e.frame, e.balanced
            )
        })
        .collect();
    assert_eq!(
        events,
        [
            "pair_formation 0.25 Some(0.0) Some(1) true",
            "pair_annihilation 0.75 Some(0.5) Some(1) true",
        ]
    );
    assert_eq!(out.tracks.len(), 2);
    for tr in &out.tracks {
        assert_eq!((tr.birth_t, tr.death_t), (0.25, Some(0.5)), "{tr:?}");
        assert_eq!((tr.birth_frame, tr.death_frame), (None, None), "{tr:?}");
    }
    // four defect rows (two observations of two defects), none at a frame,
    // each with its step
    assert_eq!(out.defects.len(), 4);
    assert!(out.defects.iter().all(|d| d.frame.is_none()));
    let steps: Vec<Option<u64>> = out.defects.iter().map(|d| d.step).collect();
    assert_eq!(steps, [Some(5), Some(5), Some(10), Some(10)]);
    // the object table stays one row per frame
    assert_eq!(out.objects.len(), 3);
}

/// Observations made with another core tolerance are refused by name (their
/// cores would not be the frames'), unless the frames are tracked alone.
#[test]
fn observations_of_another_core_tolerance_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let rec = recording(dir.path(), 1e-8);
    let e = track_frames(&rec, &TrackParams::default()).unwrap_err();
    assert!(matches!(e, TrackError::Params(_)), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("core_tolerance = 1e-12") && msg.contains("made with 1e-8"),
        "{msg}"
    );
    assert!(msg.contains("--frames-only"), "{msg}");
    let params = TrackParams {
        in_situ: false,
        ..Default::default()
    };
    assert!(track_frames(&rec, &params).is_ok());
}
