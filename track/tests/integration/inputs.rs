//! Corrupt, truncated, foreign and inconsistent inputs give clear errors,
//! never a panic.

use activenem_schemas::mesh::MeshTopology;
use activenem_schemas::proto;
use activenem_schemas::recording::{RecordingError, RecordingWriter};
use activenem_track::synth::{SyntheticField, circle_frame, write_recording};
use activenem_track::{TrackError, TrackParams, track_recording};
use std::collections::BTreeMap;
use std::path::Path;

fn frames(topo: &MeshTopology, n: usize) -> Vec<proto::Frame> {
    (0..n)
        .map(|i| {
            let f = SyntheticField {
                defects: vec![(-1.4, 0.05 * i as f64, 0.5), (1.4, 0.0, -0.5)],
                ..Default::default()
            };
            circle_frame(topo, &f, 0.1 * i as f64, i as u64)
        })
        .collect()
}

fn good_recording(path: &Path) -> usize {
    let topo = MeshTopology::o_grid(3, 12, 3);
    let fr = frames(&topo, 12);
    write_recording(path, "", &topo, &fr, &[]).unwrap();
    fr.len()
}

fn track(path: &Path, dir: &Path) -> Result<activenem_track::TrackSummary, TrackError> {
    track_recording(path, &dir.join("out"), &TrackParams::default())
}

#[test]
fn missing_and_not_mcap() {
    let dir = tempfile::tempdir().unwrap();
    let e = track(&dir.path().join("nope.mcap"), dir.path()).unwrap_err();
    assert!(
        matches!(e, TrackError::Recording(RecordingError::Io { .. })),
        "{e}"
    );
    let junk = dir.path().join("junk.mcap");
    std::fs::write(&junk, b"this is not an MCAP file at all, just text").unwrap();
    let e = track(&junk, dir.path()).unwrap_err();
    assert!(
        matches!(e, TrackError::Recording(RecordingError::NotMcap { .. })),
        "{e}"
    );
    assert!(e.to_string().contains("not a readable MCAP file"), "{e}");
    std::fs::write(&junk, b"").unwrap();
    assert!(track(&junk, dir.path()).is_err());
}

#[test]
fn foreign_mcap() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("foreign.mcap");
    {
        let file = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
        let mut w = mcap::Writer::new(file).unwrap();
        let ch = w
            .add_channel(0, "/camera", "json", &BTreeMap::new())
            .unwrap();
        let header = mcap::records::MessageHeader {
            channel_id: ch,
            sequence: 0,
            log_time: 1,
            publish_time: 1,
        };
        w.write_to_known_channel(&header, b"{}").unwrap();
        w.finish().unwrap();
    }
    let e = track(&path, dir.path()).unwrap_err();
    assert!(
        matches!(e, TrackError::Recording(RecordingError::Foreign { .. })),
        "{e}"
    );
    assert!(e.to_string().contains("not an activenem recording"), "{e}");
}

#[test]
fn truncated_recordings_recover_complete_frames() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let n = good_recording(&path);
    let bytes = std::fs::read(&path).unwrap();
    let full = track(&path, dir.path()).unwrap();
    assert_eq!(full.n_frames, n);
    assert!(full.warnings.is_empty(), "{:?}", full.warnings);
    let cut = dir.path().join("cut.mcap");
    let mut recovered = Vec::new();
    for tenth in 1..10 {
        std::fs::write(&cut, &bytes[..bytes.len() * tenth / 10]).unwrap();
        match track(&cut, dir.path()) {
            Ok(s) => {
                assert!(s.n_frames <= n);
                assert!(!s.warnings.is_empty(), "a truncated file must warn");
                assert!(s.identity_failures.is_empty());
                recovered.push(s.n_frames);
            }
            Err(e) => {
                assert!(matches!(e, TrackError::Recording(_)), "{e}");
                recovered.push(0);
            }
        }
    }
    println!("frames recovered at 10%..90% of the file: {recovered:?}");
    assert!(recovered.windows(2).all(|w| w[0] <= w[1]));
    assert!(recovered[8] >= n / 2);
}

#[test]
fn corrupt_bytes_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    good_recording(&path);
    let bytes = std::fs::read(&path).unwrap();
    let bad = dir.path().join("bad.mcap");
    let mut seed = 99u64;
    let (mut ok, mut err) = (0, 0);
    for _ in 0..40 {
        let mut b = bytes.clone();
        for _ in 0..8 {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let at = 8 + (seed >> 20) as usize % (b.len() - 8);
            b[at] ^= 0x5a;
        }
        std::fs::write(&bad, &b).unwrap();
        match track(&bad, dir.path()) {
            Ok(_) => ok += 1,
            Err(e) => {
                assert!(!e.to_string().is_empty());
                err += 1
            }
        }
    }
    println!("corrupted files: {ok} tracked (with warnings), {err} refused");
}

#[test]
fn no_topology_and_mismatched_frames() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("notopo.mcap");
    let config = proto::RunConfig {
        schema_version: activenem_schemas::SCHEMA_VERSION,
        ..Default::default()
    };
    let topo = MeshTopology::o_grid(3, 12, 3);
    let mut w = RecordingWriter::create(&path, &config).unwrap();
    w.write_frame(&frames(&topo, 1)[0]).unwrap();
    w.finish().unwrap();
    let e = track(&path, dir.path()).unwrap_err();
    assert!(matches!(e, TrackError::NoTopology { .. }), "{e}");

    // frames of another mesh
    let path = dir.path().join("mismatch.mcap");
    let other = MeshTopology::o_grid(3, 16, 3);
    write_recording(&path, "", &topo, &frames(&other, 2), &[]).unwrap();
    let e = track(&path, dir.path()).unwrap_err();
    assert!(matches!(e, TrackError::Frame { index: 0, .. }), "{e}");
    assert!(e.to_string().contains("frame 0"), "{e}");

    // bad parameters
    let path = dir.path().join("ok.mcap");
    good_recording(&path);
    let p = TrackParams {
        max_speed: -1.0,
        ..Default::default()
    };
    let e = track_recording(&path, dir.path(), &p).unwrap_err();
    assert!(matches!(e, TrackError::Params(_)), "{e}");
}

/// A topology whose sizes multiply past 2^32 (n_theta k (n_r k + 1) with
/// n_theta = 2^31 + 1, wrapping to a small node count in u32 arithmetic)
/// is refused by name when the recording is opened, before any array of
/// that size is made.
#[test]
fn a_mesh_size_wrapping_past_2_pow_31_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("huge.mcap");
    let config = proto::RunConfig {
        schema_version: activenem_schemas::SCHEMA_VERSION,
        ..Default::default()
    };
    let small = MeshTopology::o_grid(3, 12, 3);
    let mut m = small.to_proto("circle:2", 1.0);
    m.n_theta = (1 << 31) + 1;
    // what 32-bit arithmetic makes of n_theta k (n_r k + 1)
    m.n_nodes = m.n_theta.wrapping_mul(3).wrapping_mul(10);
    let mut w = RecordingWriter::create(&path, &config).unwrap();
    w.write_topology(&m).unwrap();
    w.write_frame(&frames(&small, 1)[0]).unwrap();
    w.finish().unwrap();
    let e = track(&path, dir.path()).unwrap_err();
    assert!(matches!(e, TrackError::Recording(_)), "{e}");
    let text = e.to_string();
    assert!(
        text.contains("n_theta") && text.contains("2147483649"),
        "{text}"
    );
}
