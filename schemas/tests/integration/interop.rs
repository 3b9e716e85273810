//! Interoperability: files we write are read by generic tools (Python's
//! `mcap` with its protobuf decoder, and `pyarrow`) with the same values.
//!
//! Needs `python3` with `mcap`, `mcap-protobuf-support` and `pyarrow`
//! (`.ci/run` installs them); the test fails, saying so, if they are missing.

use activenem_schemas::mesh::MeshTopology;
use activenem_schemas::proto;
use activenem_schemas::recording::RecordingWriter;
use activenem_schemas::tables::{DefectRow, ObjectRow, TableMeta, write_table};
use std::path::Path;
use std::process::Command;

fn python_reads(mcap: &Path, tables: &[&Path]) -> serde_json::Value {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/integration/read_back.py");
    let out = Command::new("python3")
        .arg(script)
        .arg(mcap)
        .args(tables)
        .output()
        .expect("python3 must be installed (see .ci/run)");
    assert!(
        out.status.success(),
        "python reader failed (install: pip install mcap mcap-protobuf-support pyarrow):\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn python_mcap_and_pyarrow_read_what_we_write() {
    let dir = tempfile::tempdir().unwrap();
    let mcap = dir.path().join("run.mcap");
    let topo = MeshTopology::o_grid(3, 8, 2);
    let n = topo.n_nodes();
    let config = proto::RunConfig {
        schema_version: activenem_schemas::SCHEMA_VERSION,
        code_version: "interop".into(),
        scenario_toml: "name = \"interop\"\n".into(),
        scenario_name: "interop".into(),
    };
    let frames: Vec<proto::Frame> = (0..4)
        .map(|i| proto::Frame {
            t: 0.25 * i as f64,
            step: 5 * i,
            x_o: -0.3 - 1e-3 * i as f64,
            y_o: 0.0,
            x: vec![0.0; n],
            y: vec![0.0; n],
            d11: (0..n)
                .map(|k| 0.5 + 0.49 * ((k + i as usize) as f64).sin())
                .collect(),
            d12: (0..n).map(|k| 1.0 / (k as f64 + 3.0)).collect(),
            ..Default::default()
        })
        .collect();
    let mut w = RecordingWriter::create(&mcap, &config).unwrap();
    w.write_topology(&topo.to_proto("circle:2", 1.0)).unwrap();
    for f in &frames {
        w.write_frame(f).unwrap();
        w.write_object(&proto::ObjectState {
            t: f.t,
            force_active_x: -std::f64::consts::E * f.t,
            ..Default::default()
        })
        .unwrap();
    }
    w.finish().unwrap();

    let object_path = dir.path().join("object.parquet");
    let object_rows: Vec<ObjectRow> = (0..3)
        .map(|i| ObjectRow {
            frame: i,
            t: i as f64 / 3.0,
            x: -0.3,
            y: 0.0,
            r: 0.3,
            u_x: 1e-3,
            u_y: 0.0,
            omega: 0.0,
            m_o: 1.0,
            m_wall: 1.0,
            lam1_max: 0.093,
            lam1_min: 0.016,
            u_max: 0.1,
            n_plus: 1,
            n_minus: 1,
            n_other: 0,
            f_x: Some(-0.25),
            f_y: None,
        })
        .collect();
    let meta = TableMeta::new("name = \"interop\"\n", "0123abcd");
    write_table(&object_path, &object_rows, &meta).unwrap();
    let defects_path = dir.path().join("defects.parquet");
    write_table(
        &defects_path,
        &[
            DefectRow {
                frame: Some(0),
                t: 0.0,
                track_id: 1,
                charge: 0.5,
                x: 0.1,
                y: 0.2,
                lam1: 0.45,
                orientation: Some(0.7),
                core_converged: true,
                step: Some(0),
            },
            DefectRow {
                frame: Some(0),
                t: 0.0,
                track_id: 2,
                charge: -0.5,
                x: 0.3,
                y: 0.4,
                lam1: 0.46,
                orientation: None,
                core_converged: false,
                step: Some(0),
            },
        ],
        &meta,
    )
    .unwrap();

    let seen = python_reads(&mcap, &[&object_path, &defects_path]);
    assert_eq!(seen["profile"], "activenem");
    assert_eq!(
        seen["metadata"]["activenem"]["scenario_toml"],
        config.scenario_toml
    );
    assert_eq!(seen["topics"]["/frame"], 4);
    assert_eq!(seen["topics"]["/run/config"], 1);
    assert_eq!(seen["n_nodes"], n as u64);
    assert_eq!(seen["n_elements_entries"], topo.elements.len() as u64);
    for (f, py) in frames.iter().zip(seen["frames"].as_array().unwrap()) {
        assert_eq!(py["t"].as_f64().unwrap(), f.t);
        assert_eq!(py["step"].as_u64().unwrap(), f.step);
        assert_eq!(py["log_time"].as_u64().unwrap(), (f.t * 1e9).round() as u64);
        let d11: Vec<f64> = py["d11"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let d12: Vec<f64> = py["d12"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        // JSON carries shortest round-trip decimals: equality is bit for bit
        assert_eq!(d11, f.d11);
        assert_eq!(d12, f.d12);
    }
    let fx: Vec<f64> = seen["force_active_x"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(
        fx,
        frames
            .iter()
            .map(|f| -std::f64::consts::E * f.t)
            .collect::<Vec<_>>()
    );

    let obj = &seen["tables"][object_path.to_str().unwrap()];
    assert_eq!(obj["metadata"]["activenem.source_hash"], "0123abcd");
    assert_eq!(obj["metadata"]["activenem.schema_version"], "1");
    let t: Vec<f64> = obj["columns"]["t"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(t, object_rows.iter().map(|r| r.t).collect::<Vec<_>>());
    assert_eq!(obj["columns"]["n_plus"][2], 1);
    let def = &seen["tables"][defects_path.to_str().unwrap()];
    assert_eq!(def["columns"]["orientation"][0].as_f64().unwrap(), 0.7);
    assert!(def["columns"]["orientation"][1].is_null());
    assert_eq!(def["columns"]["charge"][1].as_f64().unwrap(), -0.5);
}
