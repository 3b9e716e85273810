//! The generic charts other stages call.

use activenem_analyze::{WorkPrecisionPoint, line_chart, work_precision_chart};

#[test]
fn work_precision_and_line_charts_are_written() {
    let tmp = tempfile::tempdir().unwrap();
    let mut rows = Vec::new();
    for (m, rate) in [("k=2", 2.0), ("k=3", 3.0), ("k=4", 4.0)] {
        for i in 0..5 {
            let h = 0.5f64.powi(i);
            rows.push(WorkPrecisionPoint {
                method: m.into(),
                cost: 1e-3 / h.powi(2),
                error: h.powf(rate),
                failure: None,
            });
        }
    }
    // Points that cannot go on a log axis are skipped, not fatal.
    rows.push(WorkPrecisionPoint {
        method: "k=2".into(),
        cost: 0.0,
        error: f64::NAN,
        failure: None,
    });
    let stem = tmp.path().join("wp");
    let files = work_precision_chart(&rows, "work-precision: r_eq", &stem).unwrap();
    assert_eq!(files.len(), 2);
    let series = vec![
        (
            "U_r = 0.001".to_string(),
            (0..50)
                .map(|i| (0.8 + i as f64 * 0.002, (i as f64 * 0.2).sin()))
                .collect(),
        ),
        (
            "fixed".to_string(),
            vec![(0.8, 0.1), (0.85, 0.0), (0.86, -0.2)],
        ),
    ];
    let stem2 = tmp.path().join("force.curve");
    let files2 = line_chart(&series, "r_o", "F_r", "wall-normal force", &stem2).unwrap();
    for f in files.iter().chain(&files2) {
        assert!(
            std::fs::metadata(f).unwrap().len() > 1000,
            "{}",
            f.display()
        );
    }
    assert!(files2[1].ends_with("force.curve.png"));
    if let Ok(dst) = std::env::var("ANALYZE_KEEP_PLOTS") {
        std::fs::create_dir_all(&dst).unwrap();
        for f in files.iter().chain(&files2) {
            std::fs::copy(f, std::path::Path::new(&dst).join(f.file_name().unwrap())).unwrap();
        }
    }
    // Empty input still draws an (empty) chart.
    work_precision_chart(&[], "empty", &tmp.path().join("empty")).unwrap();
    line_chart(&[], "x", "y", "empty", &tmp.path().join("empty_line")).unwrap();
}
