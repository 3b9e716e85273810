//! `run.mcap`: every message round-trips; a killed writer's file is read up
//! to its last complete chunk with a warning; corrupt and foreign files give
//! clear errors and never a panic.

use activenem_schemas::mesh::MeshTopology;
use activenem_schemas::proto;
use activenem_schemas::recording::{Recording, RecordingError, RecordingWriter, Topic, rewritten};
use std::collections::BTreeMap;
use std::path::Path;

fn config() -> proto::RunConfig {
    proto::RunConfig {
        schema_version: activenem_schemas::SCHEMA_VERSION,
        code_version: "test".into(),
        scenario_toml: "name = \"test\"\n".into(),
        scenario_name: "test".into(),
    }
}

fn frame(i: u64, n: usize) -> proto::Frame {
    let f = |k: usize| (i as f64) * 0.1 + (k as f64).sin();
    proto::Frame {
        t: i as f64 * 0.5,
        step: i * 10,
        x_o: -0.3 - 1e-3 * i as f64,
        y_o: 1e-17 * i as f64,
        x: (0..n).map(|k| f(k) * 1.5).collect(),
        y: (0..n).map(|k| f(k + 1)).collect(),
        d11: (0..n).map(|k| 0.5 + 0.4 * f(k).cos()).collect(),
        d12: (0..n).map(|k| 0.3 * f(k).sin()).collect(),
        u_x: vec![1e-300, -0.0, f64::MIN_POSITIVE],
        u_y: vec![],
        p: vec![std::f64::consts::PI],
        traction_x: vec![-1.5, f64::MAX],
        traction_y: vec![0.25, -0.0],
    }
}

fn object(i: u64) -> proto::ObjectState {
    let v = i as f64;
    proto::ObjectState {
        t: v,
        step: i,
        x_o: -0.3 + v,
        y_o: 0.1,
        u_x: 1e-3,
        u_y: -2e-3,
        omega: 1e-9,
        force_pressure_x: 1.0 + v,
        force_pressure_y: 2.0,
        force_viscous_x: 3.0,
        force_viscous_y: 4.0,
        force_active_x: -4.0 - v,
        force_active_y: -6.0,
        torque_pressure: 0.1,
        torque_viscous: 0.2,
        torque_active: -0.3,
    }
}

fn diagnostics(i: u64) -> proto::Diagnostics {
    proto::Diagnostics {
        t: i as f64,
        step: i,
        lam1_min: 0.016,
        lam1_max: 0.093,
        newton_iterations_max: 3,
        newton_iterations_mean: 1.25,
        stokes_residual: 1e-13,
        wall_seconds_per_step: 0.002,
        gap: 0.145,
        lam1_min_quadrature: -3e-5,
        projected_points: 12,
        projected_nodes: 3,
        lam1_min_projected: -2e-5,
    }
}

fn checkpoint(i: u64) -> proto::Checkpoint {
    proto::Checkpoint {
        t: i as f64,
        step: i,
        dt: 0.02,
        arrays: vec![proto::NamedArray {
            name: "d11".into(),
            values: vec![0.1, 0.2, 1.0 / 3.0],
        }],
        scalars: vec![proto::NamedArray {
            name: "x_o".into(),
            values: vec![-0.3],
        }],
    }
}

/// Writes a complete recording of `n` frames.
fn write_run(path: &Path, n: u64) -> MeshTopology {
    let topo = MeshTopology::o_grid(3, 6, 2);
    let mut w = RecordingWriter::create(path, &config()).unwrap();
    w.write_topology(&topo.to_proto("circle:2", 1.0)).unwrap();
    for i in 0..n {
        w.write_frame(&frame(i, topo.n_nodes())).unwrap();
        w.write_object(&object(i)).unwrap();
        w.write_diagnostics(&diagnostics(i)).unwrap();
        if i % 4 == 3 {
            w.write_checkpoint(&checkpoint(i)).unwrap();
        }
    }
    w.finish().unwrap();
    topo
}

#[test]
fn every_message_round_trips_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let topo = write_run(&path, 10);
    let rec = Recording::open(&path).unwrap();
    assert!(!rec.truncated);
    assert!(rec.warnings.is_empty(), "{:?}", rec.warnings);
    assert_eq!(rec.config, config());
    assert_eq!(rec.mesh().unwrap(), topo);
    assert_eq!(rec.topology.as_ref().unwrap().container, "circle:2");
    assert_eq!(rec.n_frames, 10);
    let frames: Vec<_> = rec.frames().map(Result::unwrap).collect();
    assert_eq!(frames.len(), 10);
    for (i, f) in frames.iter().enumerate() {
        let want = frame(i as u64, topo.n_nodes());
        assert_eq!(f, &want);
        // bit for bit, including -0.0 and subnormals
        assert_eq!(f.u_x[1].to_bits(), (-0.0f64).to_bits());
    }
    assert_eq!(rec.objects, (0..10).map(object).collect::<Vec<_>>());
    assert_eq!(
        rec.diagnostics,
        (0..10).map(diagnostics).collect::<Vec<_>>()
    );
    assert_eq!(rec.last_checkpoint, Some(checkpoint(7)));
    assert_eq!(rec.sha256.len(), 64);
    assert_eq!(
        rec.sha256,
        activenem_schemas::recording::file_sha256(&path).unwrap()
    );
}

#[test]
fn the_file_is_self_describing() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    write_run(&path, 2);
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::read::Summary::read(&bytes).unwrap().unwrap();
    let mut topics = BTreeMap::new();
    for ch in summary.channels.values() {
        let schema = ch.schema.as_ref().unwrap();
        assert_eq!(schema.encoding, "protobuf");
        assert_eq!(ch.message_encoding, "protobuf");
        // the schema is a FileDescriptorSet naming our message
        let fds =
            <prost_types::FileDescriptorSet as prost::Message>::decode(&schema.data[..]).unwrap();
        let short = schema.name.rsplit('.').next().unwrap();
        assert!(fds.file[0].message_type.iter().any(|m| m.name() == short));
        topics.insert(ch.topic.clone(), schema.name.clone());
    }
    for t in Topic::ALL {
        assert_eq!(topics[t.name()], t.schema_name());
    }
    // the metadata record carries the scenario
    assert_eq!(summary.metadata_indexes.len(), 1);
    let meta = mcap::read::metadata(&bytes, &summary.metadata_indexes[0]).unwrap();
    assert_eq!(meta.name, "activenem");
    assert_eq!(meta.metadata["scenario_toml"], config().scenario_toml);
}

#[test]
fn a_killed_writer_is_read_up_to_its_last_complete_chunk() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let topo = MeshTopology::o_grid(3, 6, 2);
    let mut w = RecordingWriter::create(&path, &config()).unwrap();
    w.write_topology(&topo.to_proto("circle:2", 1.0)).unwrap();
    for i in 0..5 {
        w.write_frame(&frame(i, topo.n_nodes())).unwrap();
    }
    w.write_checkpoint(&checkpoint(4)).unwrap(); // flushes: a durable point
    for i in 5..8 {
        w.write_frame(&frame(i, topo.n_nodes())).unwrap();
    }
    // what is on disk now is what a killed process leaves
    let killed = std::fs::read(&path).unwrap();
    w.finish().unwrap();
    let killed_path = dir.path().join("killed.mcap");
    std::fs::write(&killed_path, &killed).unwrap();

    let rec = Recording::open(&killed_path).unwrap();
    assert!(rec.truncated);
    assert!(!rec.warnings.is_empty());
    assert!(
        rec.warnings.iter().any(|w| w.contains("incomplete")),
        "{:?}",
        rec.warnings
    );
    assert!(
        rec.warnings.iter().any(|w| w.contains("1 checkpoints")),
        "the recovery summary counts the one flushed checkpoint: {:?}",
        rec.warnings
    );
    assert_eq!(rec.config, config());
    assert_eq!(rec.last_checkpoint, Some(checkpoint(4)));
    assert!(
        rec.n_frames >= 5,
        "the flushed frames survive: {}",
        rec.n_frames
    );
    let frames: Vec<_> = rec.frames().map(Result::unwrap).collect();
    assert_eq!(frames.len(), rec.n_frames);
    for (i, f) in frames.iter().enumerate() {
        assert_eq!(f, &frame(i as u64, topo.n_nodes()));
    }
}

#[test]
fn every_truncation_point_reads_or_errors_without_panic() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    write_run(&path, 12);
    let bytes = std::fs::read(&path).unwrap();
    let mut recovered = 0;
    for cut in (0..bytes.len()).step_by(97) {
        let r = Recording::from_bytes(Path::new("cut.mcap"), bytes[..cut].to_vec());
        match r {
            Ok(rec) => {
                assert!(rec.truncated);
                assert!(!rec.warnings.is_empty());
                assert!(rec.frames().all(|f| f.is_ok()));
                recovered += 1;
            }
            Err(e) => {
                let m = e.to_string();
                assert!(m.contains("cut.mcap"), "{m}");
            }
        }
    }
    assert!(recovered > 0);
}

/// A record length that lies (u64::MAX, far past the end, one byte past
/// it) at any top-level record, or a 17-byte file of the magic and one
/// such header, reads or errors with the file named, never panics.
#[test]
fn lying_record_lengths_read_or_error_without_panic() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    write_run(&path, 6);
    let bytes = std::fs::read(&path).unwrap();
    // the 17-byte file of the defect report
    let mut tiny = b"\x89MCAP0\r\n".to_vec();
    tiny.push(0xff);
    tiny.extend_from_slice(&u64::MAX.to_le_bytes());
    assert_eq!(tiny.len(), 17);
    let e = Recording::from_bytes(Path::new("tiny.mcap"), tiny).unwrap_err();
    assert!(e.to_string().contains("tiny.mcap"), "{e}");
    // every top-level record of a real file, its length replaced
    let mut pos = 8;
    let mut tried = 0;
    while pos + 9 <= bytes.len() {
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap());
        let past = (bytes.len() - pos - 9) as u64 + 1;
        for lie in [u64::MAX, 1 << 40, past] {
            let mut b = bytes.clone();
            b[pos + 1..pos + 9].copy_from_slice(&lie.to_le_bytes());
            match Recording::from_bytes(Path::new("lie.mcap"), b) {
                Ok(rec) => assert!(!rec.warnings.is_empty(), "record at {pos}"),
                Err(e) => assert!(e.to_string().contains("lie.mcap"), "{e}"),
            }
            tried += 1;
        }
        pos += 9 + len as usize;
    }
    assert!(tried >= 9, "{tried} lies tried");
}

#[test]
fn corrupt_and_foreign_files_get_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    // not MCAP at all
    let junk = dir.path().join("junk.mcap");
    std::fs::write(&junk, b"this is a text file, not a recording").unwrap();
    let e = Recording::open(&junk).unwrap_err();
    assert!(matches!(e, RecordingError::NotMcap { .. }), "{e}");
    assert!(e.to_string().contains("magic"), "{e}");
    // empty
    let empty = dir.path().join("empty.mcap");
    std::fs::write(&empty, b"").unwrap();
    assert!(matches!(
        Recording::open(&empty),
        Err(RecordingError::NotMcap { .. })
    ));
    // missing
    let e = Recording::open(&dir.path().join("nope.mcap")).unwrap_err();
    assert!(matches!(e, RecordingError::Io { .. }), "{e}");
    // MCAP magic followed by garbage
    let mut garbage = mcap::MAGIC.to_vec();
    garbage.extend((0..4096u32).map(|i| (i.wrapping_mul(2654435761) >> 13) as u8));
    let e = Recording::from_bytes(Path::new("garbage.mcap"), garbage).unwrap_err();
    assert!(e.to_string().contains("garbage.mcap"), "{e}");
    // a foreign MCAP file
    let foreign = dir.path().join("foreign.mcap");
    {
        let mut w = mcap::Writer::new(std::io::BufWriter::new(
            std::fs::File::create(&foreign).unwrap(),
        ))
        .unwrap();
        let ch = w
            .add_channel(0, "/camera/image", "raw", &BTreeMap::new())
            .unwrap();
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: ch,
                sequence: 0,
                log_time: 0,
                publish_time: 0,
            },
            b"pixels",
        )
        .unwrap();
        w.finish().unwrap();
    }
    let e = Recording::open(&foreign).unwrap_err();
    assert!(matches!(e, RecordingError::Foreign { .. }), "{e}");
    assert!(e.to_string().contains("/camera/image"), "{e}");
    // flipped bytes inside a valid recording: an error or a warning, never a panic
    let path = dir.path().join("run.mcap");
    write_run(&path, 6);
    let bytes = std::fs::read(&path).unwrap();
    for pos in (16..bytes.len()).step_by(53) {
        let mut b = bytes.clone();
        b[pos] ^= 0x5a;
        if let Ok(rec) = Recording::from_bytes(Path::new("flipped.mcap"), b) {
            let _ = rec.frames().count();
        }
    }
}

#[test]
fn a_newer_schema_version_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("future.mcap");
    let mut c = config();
    c.schema_version = activenem_schemas::SCHEMA_VERSION + 1;
    RecordingWriter::create(&path, &c)
        .unwrap()
        .finish()
        .unwrap();
    let e = Recording::open(&path).unwrap_err();
    assert!(matches!(e, RecordingError::Version { .. }), "{e}");
}

/// Recordings other tools write with lz4 chunks or none are read message
/// for message; a compression this build cannot read is named as such
/// (lz4 was refused as "ended in the middle of a record").
#[test]
fn lz4_and_uncompressed_chunks_are_read_and_others_named() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    write_run(&path, 10);
    let ours = Recording::open(&path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    for (name, c) in [("lz4", Some(mcap::Compression::Lz4)), ("none", None)] {
        let other = rewritten(&bytes, c).unwrap();
        assert_ne!(other, bytes);
        let rec = Recording::from_bytes(&dir.path().join(name), other.clone()).unwrap();
        assert!(rec.warnings.is_empty(), "{name}: {:?}", rec.warnings);
        assert_eq!(rec.config, ours.config, "{name}");
        assert_eq!(rec.objects, ours.objects, "{name}");
        assert_eq!(rec.last_checkpoint, ours.last_checkpoint, "{name}");
        let a: Vec<_> = rec.frames().map(Result::unwrap).collect();
        let b: Vec<_> = ours.frames().map(Result::unwrap).collect();
        assert_eq!(a, b, "{name}");
        if name == "lz4" {
            // the compression's name in every chunk changed to one nobody reads
            let mut odd = other.clone();
            let needle = b"\x03\x00\x00\x00lz4";
            let mut n = 0;
            for i in 0..odd.len() - needle.len() {
                if &odd[i..i + needle.len()] == needle {
                    odd[i + 4] = b'x';
                    n += 1;
                }
            }
            assert!(n > 0);
            let e = Recording::from_bytes(&dir.path().join("xz4"), odd).unwrap_err();
            assert!(
                e.to_string()
                    .contains("unsupported chunk compression \"xz4\""),
                "{e}"
            );
        }
    }
}
