//! Parquet tables: every row type round-trips with its metadata; wrong,
//! corrupt and missing files give clear errors.

use activenem_schemas::tables::{
    DefectRow, EventRow, ObjectRow, SummaryRow, TableError, TableMeta, TableRow, TrackRow,
    read_table, table_path, write_table,
};

fn meta() -> TableMeta {
    let mut m = TableMeta::new("name = \"x\"\n[physics]\nalpha = 5.0\n", "ab".repeat(32));
    m.extra.push(("writer".into(), "test".into()));
    m
}

fn round_trip<R: TableRow + PartialEq + std::fmt::Debug>(rows: Vec<R>) {
    let dir = tempfile::tempdir().unwrap();
    let path = table_path::<R>(dir.path());
    assert!(path.ends_with(format!("{}.parquet", R::NAME)));
    write_table(&path, &rows, &meta()).unwrap();
    let (back, m) = read_table::<R>(&path).unwrap();
    assert_eq!(back, rows);
    assert_eq!(m, meta());
    // empty tables are fine too
    write_table::<R>(&path, &[], &meta()).unwrap();
    assert!(read_table::<R>(&path).unwrap().0.is_empty());
    assert!(!path.with_extension("parquet.tmp").exists());
}

#[test]
fn object_rows_round_trip() {
    round_trip(
        (0..50)
            .map(|i| ObjectRow {
                frame: i,
                t: i as f64 * 0.5,
                x: -0.3 - 1e-3 * i as f64,
                y: 1e-18,
                r: 0.3,
                u_x: -1e-3,
                u_y: 0.0,
                omega: -0.0,
                m_o: 1.0,
                m_wall: 1.0,
                lam1_max: 0.093,
                lam1_min: 0.016,
                u_max: 0.1,
                n_plus: 2,
                n_minus: 2,
                n_other: 0,
                f_x: Some(0.125 * i as f64),
                f_y: None,
            })
            .collect(),
    );
}

#[test]
fn defect_track_event_and_summary_rows_round_trip() {
    round_trip(vec![
        DefectRow {
            frame: Some(3),
            t: 1.5,
            track_id: 7,
            charge: 0.5,
            x: 0.1,
            y: -1.2,
            lam1: 0.49,
            orientation: Some(1.25),
            core_converged: true,
            step: Some(30),
        },
        DefectRow {
            frame: None,
            t: 1.5,
            track_id: 8,
            charge: -0.5,
            x: 0.2,
            y: -1.3,
            lam1: 0.48,
            orientation: None,
            core_converged: false,
            step: None,
        },
    ]);
    round_trip(vec![
        TrackRow {
            id: 7,
            charge: 0.5,
            birth_t: 1.5,
            birth_frame: Some(3),
            birth_kind: "pair_formation".into(),
            death_t: None,
            death_frame: None,
            death_kind: None,
        },
        TrackRow {
            id: 8,
            charge: -0.5,
            birth_t: 1.5,
            birth_frame: None,
            birth_kind: "pair_formation".into(),
            death_t: Some(9.0),
            death_frame: Some(18),
            death_kind: Some("wall_absorption".into()),
        },
    ]);
    round_trip(vec![
        EventRow {
            t: 1.5,
            frame: Some(3),
            kind: "pair_formation".into(),
            place: "bulk".into(),
            track_a: Some(7),
            track_b: Some(8),
            x: 0.15,
            y: -1.25,
            dm_o: 0.0,
            dm_wall: 0.0,
            balanced: true,
            travel: Some(0.31),
            why: None,
            t_before: Some(1.0),
        },
        EventRow {
            t: 9.0,
            frame: None,
            kind: "wall_absorption".into(),
            place: "wall".into(),
            track_a: Some(8),
            track_b: None,
            x: 1.9,
            y: 0.3,
            dm_o: 0.0,
            dm_wall: -0.5,
            balanced: false,
            travel: None,
            why: Some("m_wall changed by -0.5 more than its events explain".into()),
            t_before: None,
        },
    ]);
    round_trip(vec![SummaryRow {
        run: "circle_fixed_point".into(),
        container: "circle:2".into(),
        alpha: 5.0,
        beta: 0.5,
        zeta: 0.7,
        d_t: 0.01,
        d_r: 0.02,
        x0: -0.3,
        y0: 0.0,
        label: "fixed_point".into(),
        window_start: 1200.0,
        window_end: 1500.0,
        period: None,
        period_std: None,
        amplitude: None,
        amplitude_std: None,
        r_eq: Some(0.855),
        r_eq_drift: Some(1e-5),
        m_o: Some(1.0),
        settle_time: Some(1180.0),
        events_per_cycle: None,
        evidence: "speed < 1e-5 over 300".into(),
    }]);
}

#[test]
fn wrong_corrupt_and_missing_tables_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    // a defects table read as an object table: names the missing column
    let path = dir.path().join("defects.parquet");
    write_table(
        &path,
        &[DefectRow {
            frame: Some(0),
            t: 0.0,
            track_id: 0,
            charge: 0.5,
            x: 0.0,
            y: 0.0,
            lam1: 0.4,
            orientation: None,
            core_converged: true,
            step: Some(0),
        }],
        &meta(),
    )
    .unwrap();
    let e = read_table::<ObjectRow>(&path).unwrap_err();
    assert!(matches!(e, TableError::Mismatch { .. }), "{e}");
    // the first object column a defects table lacks is `r`
    assert!(
        e.to_string()
            .contains("not a `object` table: column `r` is missing"),
        "{e}"
    );
    // a text file is not Parquet
    let junk = dir.path().join("junk.parquet");
    std::fs::write(&junk, b"PAR1 but not really").unwrap();
    let e = read_table::<ObjectRow>(&junk).unwrap_err();
    assert!(matches!(e, TableError::Parquet { .. }), "{e}");
    assert!(e.to_string().contains("junk.parquet"), "{e}");
    // a truncated Parquet file
    let good = dir.path().join("object.parquet");
    write_table(
        &good,
        &[ObjectRow {
            frame: 0,
            t: 0.0,
            x: 0.0,
            y: 0.0,
            r: 0.0,
            u_x: 0.0,
            u_y: 0.0,
            omega: 0.0,
            m_o: 0.0,
            m_wall: 0.0,
            lam1_max: 0.5,
            lam1_min: 0.5,
            u_max: f64::NAN,
            n_plus: 0,
            n_minus: 0,
            n_other: 0,
            f_x: None,
            f_y: None,
        }],
        &meta(),
    )
    .unwrap();
    // a table from a newer schema version is refused, naming both versions
    let mut newer = meta();
    newer.schema_version = 999;
    let future = dir.path().join("future.parquet");
    let rows: Vec<ObjectRow> = read_table(&good).unwrap().0;
    write_table(&future, &rows, &newer).unwrap();
    let e = read_table::<ObjectRow>(&future).unwrap_err();
    assert!(matches!(e, TableError::Mismatch { .. }), "{e}");
    assert!(e.to_string().contains("schema version 999"), "{e}");
    let bytes = std::fs::read(&good).unwrap();
    for cut in [0, 4, bytes.len() / 2, bytes.len() - 1] {
        std::fs::write(&junk, &bytes[..cut]).unwrap();
        assert!(read_table::<ObjectRow>(&junk).is_err());
    }
    let e = read_table::<ObjectRow>(&dir.path().join("missing.parquet")).unwrap_err();
    assert!(matches!(e, TableError::Io { .. }), "{e}");
}

/// A table written before a nullable column was added reads with that
/// column null: `tests/fuzz/corpus/events.parquet` was written by a build
/// whose events had no `travel` and `why` (785 events of a
/// `circle_chaotic_x05` run). A missing column that cannot be null is an
/// error that says to write the table again.
#[test]
fn an_older_table_reads_with_the_columns_added_since_null() {
    let old = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/fuzz/corpus/events.parquet");
    let (rows, _) = read_table::<EventRow>(&old).unwrap();
    assert_eq!(rows.len(), 785);
    assert!(rows.iter().all(|r| r.travel.is_none() && r.why.is_none()));
    assert_eq!(rows.iter().filter(|r| r.kind == "unbalanced").count(), 142);
    assert_eq!(rows.iter().filter(|r| !r.balanced).count(), 146);
    // the same file read as defects: columns that cannot be null are missing
    let err = read_table::<DefectRow>(&old).unwrap_err().to_string();
    assert!(
        err.contains("is missing") && err.contains("run `activenem track`"),
        "{err}"
    );
}
