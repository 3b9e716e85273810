//! End to end through files: synthetic run folders written with schemas'
//! `write_table`, analysed with `analyze_runs`; and clear errors for
//! missing, empty, truncated and mismatched tables.

use super::common_synth;

use activenem_analyze::{AnalyzeError, AnalyzeParams, RunSeries, analyze_runs};
use activenem_schemas::scenario::Scenario;
use activenem_schemas::tables::{
    DefectRow, EventRow, ObjectRow, SummaryRow, TableMeta, TrackRow, read_table, write_table,
};
use common_synth::*;
use std::f64::consts::TAU;
use std::path::Path;

/// The run config the synthetic tables carry: the paper's limit-cycle
/// parameters, no ramps (overrides on top).
const BASE: &str = r#"
name = "circle_limit_cycle"
[geometry]
container = "circle"
radius = 2.0
object_radius = 1.0
object_centre = [0.5, 0.0]
[physics]
alpha = 5.0
zeta = 0.7
d_t = 0.01
[initial]
state = "uniform"
[discretisation]
k = 3
n_theta = 24
n_r = 4
grading = 2.0
dt = 0.02
[run]
t_end = 6000.0
"#;

fn scenario(overrides: &[&str]) -> String {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::from_toml_str(BASE, &o).unwrap().to_toml()
}

/// Writes the four tables of a run into `dir`; events at `event_times`
/// cycle through formation, annihilation and absorption.
fn write_run(dir: &Path, s: &RunSeries, event_times: &[f64], config: &str, hash: &str) {
    std::fs::create_dir_all(dir).unwrap();
    let meta = TableMeta::new(config, hash);
    let object: Vec<ObjectRow> = (0..s.len())
        .map(|i| ObjectRow {
            frame: i as u64,
            t: s.t[i],
            x: s.x[i],
            y: s.y[i],
            r: s.x[i].hypot(s.y[i]),
            u_x: s.u_x[i],
            u_y: s.u_y[i],
            omega: 0.0,
            m_o: s.m_o[i],
            m_wall: 1.0 - s.m_o[i],
            lam1_max: s.lam1_max[i],
            lam1_min: s.lam1_min[i],
            u_max: s.u_max[i],
            n_plus: s.n_plus[i] as u32,
            n_minus: s.n_minus[i] as u32,
            n_other: 0,
            f_x: None,
            f_y: None,
        })
        .collect();
    write_table(&dir.join("object.parquet"), &object, &meta).unwrap();
    let kinds = [
        ("pair_formation", "bulk"),
        ("pair_annihilation", "bulk"),
        ("object_emission", "object"),
        ("wall_absorption", "wall"),
    ];
    let events: Vec<EventRow> = event_times
        .iter()
        .enumerate()
        .map(|(i, &t)| EventRow {
            t,
            frame: Some(t as u64),
            kind: kinds[i % 4].0.into(),
            place: kinds[i % 4].1.into(),
            track_a: Some(i as i64),
            track_b: None,
            x: 0.0,
            y: 0.0,
            dm_o: 0.0,
            dm_wall: 0.0,
            balanced: true,
            travel: Some(0.1),
            why: None,
            t_before: Some(t - 1.0),
        })
        .collect();
    write_table(&dir.join("events.parquet"), &events, &meta).unwrap();
    let tracks: Vec<TrackRow> = (0..event_times.len().min(6))
        .map(|i| TrackRow {
            id: i as i64,
            charge: if i % 2 == 0 { 0.5 } else { -0.5 },
            birth_t: event_times[i],
            birth_frame: Some(event_times[i] as u64),
            birth_kind: "pair_formation".into(),
            death_t: None,
            death_frame: None,
            death_kind: None,
        })
        .collect();
    write_table(&dir.join("tracks.parquet"), &tracks, &meta).unwrap();
    let defects: Vec<DefectRow> = tracks
        .iter()
        .map(|tr| DefectRow {
            frame: tr.birth_frame,
            t: tr.birth_t,
            track_id: tr.id,
            charge: tr.charge,
            x: 0.1,
            y: 0.2,
            lam1: 0.5,
            orientation: None,
            core_converged: true,
            step: None,
        })
        .collect();
    write_table(&dir.join("defects.parquet"), &defects, &meta).unwrap();
}

fn non_empty(p: &Path) -> bool {
    std::fs::metadata(p).map(|m| m.len() > 0).unwrap_or(false)
}

/// Keeps the images of a test for a look, when ANALYZE_KEEP_PLOTS names a folder.
fn keep(out: &Path, name: &str) {
    if let Ok(dst) = std::env::var("ANALYZE_KEEP_PLOTS") {
        let dst = Path::new(&dst).join(name);
        std::fs::create_dir_all(&dst).unwrap();
        for e in std::fs::read_dir(out.join("plots")).unwrap() {
            let e = e.unwrap();
            std::fs::copy(e.path(), dst.join(e.file_name())).unwrap();
        }
        std::fs::copy(out.join("report.md"), dst.join("report.md")).unwrap();
    }
}

#[test]
fn parameter_study_end_to_end() {
    let tmp = tempfile::tempdir().unwrap();
    let mut dirs = Vec::new();
    // Limit cycles at alpha 4.5 and 5 (amplitude, period known), fixed
    // points at alpha 4.5 and 5.
    let lc = [(4.5, 250.0, 0.6), (5.0, 300.0, 0.7)];
    for (k, &(alpha, period, amp)) in lc.iter().enumerate() {
        let dir = tmp.path().join(format!("lc_alpha{alpha}"));
        let s = oscillation(period, amp, 0.0, 0.005, 6000.0, 1.0, 10 + k as u64);
        let events: Vec<f64> = (0..200).map(|i| 30.0 * i as f64 + 5.0).collect();
        let cfg = scenario(&[&format!("physics.alpha={alpha}")]);
        write_run(&dir, &s, &events, &cfg, "hash-lc");
        dirs.push(dir);
    }
    let fp = [(4.5, 0.84), (5.0, 0.855)];
    for &(alpha, r_eq) in &fp {
        let dir = tmp.path().join(format!("fp_alpha{alpha}"));
        let s = damped_approach(0.3, r_eq, 150.0, 4000.0, 1.0);
        let cfg = scenario(&[
            &format!("physics.alpha={alpha}"),
            "geometry.object_centre=[-0.3, 0.0]",
        ]);
        write_run(&dir, &s, &[5.0, 50.0], &cfg, "hash-fp");
        dirs.push(dir);
    }
    let out = tmp.path().join("out");
    let report = analyze_runs(&dirs, &out, &AnalyzeParams::default()).unwrap();
    assert_eq!(report.varying, vec!["alpha"]);

    let (rows, meta) = read_table::<SummaryRow>(&out.join("summary.parquet")).unwrap();
    assert_eq!(rows, report.rows);
    assert!(
        meta.extra
            .iter()
            .any(|(k, v)| k == "writer" && v == "activenem-analyze")
    );
    assert_eq!(rows.len(), 4);
    for (row, &(alpha, period, amp)) in rows.iter().zip(&lc) {
        println!("{row:?}");
        assert_eq!(row.label, "limit_cycle", "{}", row.evidence);
        assert_eq!(row.alpha, alpha);
        assert_eq!(row.container, "circle:2");
        let (t, ts) = (row.period.unwrap(), row.period_std.unwrap());
        let (a, as_) = (row.amplitude.unwrap(), row.amplitude_std.unwrap());
        assert!((t - period).abs() <= 2.0 * ts, "{t} ± {ts} vs {period}");
        assert!((a - amp).abs() <= 2.0 * as_, "{a} ± {as_} vs {amp}");
        // One event every 30 time units.
        let epc = row.events_per_cycle.unwrap();
        assert!((epc - period / 30.0).abs() < 1.0, "{epc}");
        assert!(row.window_start > 2900.0 && row.window_end == 6000.0);
    }
    for (row, &(alpha, r_eq)) in rows[2..].iter().zip(&fp) {
        println!("{row:?}");
        assert_eq!(row.label, "fixed_point", "{}", row.evidence);
        assert_eq!(row.alpha, alpha);
        assert_eq!((row.x0, row.y0), (-0.3, 0.0));
        assert!((row.r_eq.unwrap() - r_eq).abs() < 1e-4);
        assert_eq!(row.m_o, Some(1.0));
    }

    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("limit_cycle") && md.contains("fixed_point"));
    assert!(md.contains("### against alpha"));
    assert!(md.contains("plots/r_eq_vs_alpha.png"));
    for stem in [
        "lc_alpha4.5_r",
        "lc_alpha4.5_trajectory",
        "lc_alpha4.5_charges",
        "lc_alpha4.5_events",
        "fp_alpha5_r",
        "r_eq_vs_alpha",
        "amplitude_vs_alpha",
        "period_vs_alpha",
    ] {
        for ext in ["svg", "png"] {
            let p = out.join("plots").join(format!("{stem}.{ext}"));
            assert!(non_empty(&p), "{} missing or empty", p.display());
        }
    }
    for r in &report.runs {
        assert_eq!(r.plots.len(), 8);
        assert!(r.plots.iter().all(|p| non_empty(p)));
    }
    keep(&out, "study");
}

#[test]
fn continuation_run_is_analysed_in_windows() {
    // alpha ramps 5 -> 6 over [0, 8000]; the oscillation's period grows in
    // steps with it: 250 + 25 k in window k of 4.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("ramp");
    let n = 8001;
    let (mut t, mut x, mut y) = (Vec::new(), Vec::new(), Vec::new());
    let mut phase = 0.0f64;
    for i in 0..n {
        let ti = i as f64;
        let k = ((ti / 2000.0).floor() as usize).min(3);
        let period = 250.0 + 25.0 * k as f64;
        t.push(ti);
        x.push(0.7 * phase.sin());
        y.push(0.0);
        phase += TAU / period;
    }
    let s = RunSeries::from_positions(t, x, y);
    let cfg = scenario(&["physics.ramp.alpha={to = 6.0, t_start = 0.0, t_end = 8000.0}"]);
    write_run(&dir, &s, &[], &cfg, "h");
    let params = AnalyzeParams {
        ramp_windows: 4,
        ..Default::default()
    };
    let out = tmp.path().join("out");
    let report = analyze_runs(&[dir], &out, &params).unwrap();
    assert_eq!(report.rows.len(), 4);
    assert_eq!(report.varying, vec!["alpha"]);
    for (k, row) in report.rows.iter().enumerate() {
        println!("{row:?}");
        assert_eq!(row.label, "limit_cycle", "{}", row.evidence);
        assert!((row.alpha - (5.125 + 0.25 * k as f64)).abs() < 1e-9);
        let period = 250.0 + 25.0 * k as f64;
        assert!(
            (row.period.unwrap() - period).abs() < 1.0,
            "{:?}",
            row.period
        );
        assert_eq!(row.window_start, 2000.0 * k as f64);
    }
    assert!(non_empty(&out.join("plots/period_vs_alpha.png")));
    keep(&out, "ramp");
}

#[test]
fn every_label_through_files() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = scenario(&[]);
    let mut dirs = Vec::new();
    let mut put = |name: &str, s: RunSeries| {
        let dir = tmp.path().join(name);
        write_run(&dir, &s, &[10.0, 20.0], &cfg, "h");
        dirs.push(dir);
    };
    put(
        "spirograph",
        epicycle(0.6, 0.25, TAU / 400.0, -TAU / 90.0, 8000.0, 1.0),
    );
    put("chaos", lorenz_trajectory(6000.0, 1.0, 10.0));
    put("short", oscillation(300.0, 0.7, 0.0, 0.0, 400.0, 1.0, 1));
    let n = 600;
    let t: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let mut iso = RunSeries::from_positions(t.clone(), vec![0.2; n], vec![0.0; n]);
    iso.lam1_min = vec![0.499; n];
    iso.u_max = vec![0.0; n];
    put("isotropic", iso);
    let mut still = RunSeries::from_positions(t, vec![0.2; n], vec![0.0; n]);
    still.u_max = vec![1e-8; n];
    put("quiescent", still);
    let out = tmp.path().join("out");
    let report = analyze_runs(&dirs, &out, &AnalyzeParams::default()).unwrap();
    let labels: Vec<&str> = report.rows.iter().map(|r| r.label.as_str()).collect();
    assert_eq!(
        labels,
        [
            "precessing",
            "chaotic",
            "transient",
            "isotropic",
            "quiescent"
        ]
    );
    // Same parameters everywhere: no study charts.
    assert!(report.varying.is_empty() && report.study_plots.is_empty());
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("No parameter varies"));
    keep(&out, "labels");
}

fn good_run(dir: &Path) {
    let s = damped_approach(0.3, 0.855, 150.0, 3000.0, 1.0);
    write_run(dir, &s, &[1.0, 2.0], "", "");
}

fn err_of(dir: &Path) -> AnalyzeError {
    let out = dir.parent().unwrap().join("out");
    match analyze_runs(&[dir.to_path_buf()], &out, &AnalyzeParams::default()) {
        Ok(r) => panic!("{} analysed without error: {:?}", dir.display(), r.rows),
        Err(e) => e,
    }
}

fn assert_names(e: &AnalyzeError, file: &str) {
    let msg = e.to_string();
    println!("{msg}");
    assert!(msg.contains(file), "`{msg}` does not name {file}");
}

#[test]
fn missing_empty_truncated_and_mismatched_tables_are_clear_errors() {
    let tmp = tempfile::tempdir().unwrap();
    assert!(matches!(
        analyze_runs(&[], tmp.path(), &AnalyzeParams::default()),
        Err(AnalyzeError::NoRuns)
    ));

    // A folder without tables.
    let dir = tmp.path().join("nothing");
    std::fs::create_dir_all(&dir).unwrap();
    let e = err_of(&dir);
    assert!(matches!(e, AnalyzeError::Missing { .. }));
    assert_names(&e, "object.parquet");

    // Each table missing in turn.
    for f in ["events", "tracks", "defects"] {
        let dir = tmp.path().join(format!("no_{f}"));
        good_run(&dir);
        std::fs::remove_file(dir.join(format!("{f}.parquet"))).unwrap();
        let e = err_of(&dir);
        assert!(matches!(e, AnalyzeError::Missing { .. }), "{e}");
        assert_names(&e, &format!("{f}.parquet"));
    }

    // An object table without rows.
    let dir = tmp.path().join("empty");
    good_run(&dir);
    write_table::<ObjectRow>(&dir.join("object.parquet"), &[], &TableMeta::new("", "")).unwrap();
    let e = err_of(&dir);
    assert!(matches!(e, AnalyzeError::Empty { .. }), "{e}");
    assert_names(&e, "object.parquet");

    // Truncated, zero-length and garbage files.
    for (name, f) in [
        ("truncated", "events"),
        ("zero", "object"),
        ("garbage", "tracks"),
    ] {
        let dir = tmp.path().join(name);
        good_run(&dir);
        let p = dir.join(format!("{f}.parquet"));
        let bytes = std::fs::read(&p).unwrap();
        let new: Vec<u8> = match name {
            "truncated" => bytes[..bytes.len() / 2].to_vec(),
            "zero" => Vec::new(),
            _ => b"this is not parquet at all, just text".to_vec(),
        };
        std::fs::write(&p, new).unwrap();
        let e = err_of(&dir);
        assert!(matches!(e, AnalyzeError::Unreadable { .. }), "{e}");
        assert_names(&e, &format!("{f}.parquet"));
    }

    // The wrong table in a file's place.
    let dir = tmp.path().join("swapped");
    good_run(&dir);
    std::fs::copy(dir.join("defects.parquet"), dir.join("object.parquet")).unwrap();
    let e = err_of(&dir);
    assert!(matches!(e, AnalyzeError::Mismatch { .. }), "{e}");
    assert_names(&e, "object.parquet");
    assert!(e.to_string().contains("column `u_x` is missing"));
    let dir = tmp.path().join("swapped_events");
    good_run(&dir);
    std::fs::copy(dir.join("tracks.parquet"), dir.join("events.parquet")).unwrap();
    let e = err_of(&dir);
    assert!(matches!(e, AnalyzeError::Mismatch { .. }), "{e}");
    assert_names(&e, "events.parquet");

    // Tables of different runs in one folder.
    let dir = tmp.path().join("mixed");
    let s = damped_approach(0.3, 0.855, 150.0, 1000.0, 1.0);
    write_run(&dir, &s, &[1.0], "", "run-a");
    let other = tmp.path().join("mixed_other");
    write_run(&other, &s, &[1.0], "", "run-b");
    std::fs::copy(other.join("events.parquet"), dir.join("events.parquet")).unwrap();
    let e = err_of(&dir);
    assert!(matches!(e, AnalyzeError::MismatchedRun { .. }), "{e}");
    assert_names(&e, "events.parquet");

    // Events from another (longer) run.
    let dir = tmp.path().join("late_events");
    write_run(&dir, &s, &[1.0, 5000.0], "", "");
    let e = err_of(&dir);
    assert!(matches!(e, AnalyzeError::MismatchedRun { .. }), "{e}");
    assert_names(&e, "events.parquet");

    // A run config that is not a scenario.
    let dir = tmp.path().join("bad_config");
    write_run(&dir, &s, &[1.0], "geometry = 3", "");
    let e = err_of(&dir);
    assert!(matches!(e, AnalyzeError::BadConfig { .. }), "{e}");
    assert_names(&e, "object.parquet");

    // A good run without a stored config still works.
    let dir = tmp.path().join("good");
    good_run(&dir);
    let out = tmp.path().join("good_out");
    let r = analyze_runs(&[dir], &out, &AnalyzeParams::default()).unwrap();
    assert_eq!(r.rows[0].container, "unknown");
    assert_eq!(r.rows[0].label, "fixed_point");
}
