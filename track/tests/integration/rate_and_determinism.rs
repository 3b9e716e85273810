//! The measured-rate function works, and tracking is deterministic.

use activenem_schemas::mesh::MeshTopology;
use activenem_track::bench::{bench_frames, bench_track};
use activenem_track::synth::write_recording;
use activenem_track::{TrackParams, track_recording};

#[test]
fn bench_track_reports_rates() {
    let r = bench_track(0.05).unwrap();
    println!("{r}");
    assert!(r.to_string().contains("frames/s"));
    assert_eq!(r.nodes, 936);
    assert!((r.defects_per_frame - 4.0).abs() < 1e-12);
    assert!(r.track_fps > 0.0 && r.decode_fps > 0.0 && r.end_to_end_fps > 0.0);
}

#[test]
fn same_input_same_tables() {
    let topo = MeshTopology::o_grid(3, 24, 4);
    let frames = bench_frames(&topo, 30);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    write_recording(&path, "x = 1\n", &topo, &frames, &[]).unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let sa = track_recording(&path, &a, &TrackParams::default()).unwrap();
    let sb = track_recording(&path, &b, &TrackParams::default()).unwrap();
    assert_eq!(sa.n_tracks, 4);
    assert_eq!(sa.n_events, 0);
    assert_eq!(sa.n_defects, 4 * 30);
    for name in ["object", "defects", "tracks", "events"] {
        let fa = std::fs::read(a.join(format!("{name}.parquet"))).unwrap();
        let fb = std::fs::read(b.join(format!("{name}.parquet"))).unwrap();
        // the `source_path` metadata is identical too (same recording path)
        assert_eq!(fa, fb, "{name} differs between two runs");
    }
    assert_eq!(sa.tables.len(), sb.tables.len());
    assert!(
        sa.to_string()
            .starts_with("tracked 30 frames: 120 defect observations in 4 tracks"),
        "{sa}"
    );
}
