//! A stretch of a real chaotic run (`circle_chaotic_x05`, t = 272 to 279,
//! the object 0.006 from the wall): every frame's sub-cell charges are
//! those of the element polynomial, and the events are the stored list
//! (`data/regression/circle_chaotic_x05_t272-279_events.csv`: two
//! half-defects across the gap and back, a pair born 0.63 apart, an
//! annihilation).

use crate::detection::dense_cell_winding;
use activenem_schemas::recording::Recording;
use activenem_schemas::tables::{EventRow, read_table, table_path};
use activenem_track::{FrameAnalyzer, TrackParams, track_recording};
use std::path::Path;

fn data(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../data/regression")
        .join(name)
}

#[test]
fn a_real_stretch_counts_on_the_polynomial_and_gives_its_events() {
    let path = data("circle_chaotic_x05_t272-279.mcap");
    let rec = Recording::open(&path).unwrap();
    let topo = rec.mesh().unwrap();
    let k = topo.order as usize;
    let n_el = topo.elements.len() / topo.nodes_per_element();
    let mut an = FrameAnalyzer::new(topo.clone());
    let (mut frames, mut defects, mut disagreements) = (0, 0, 0);
    for f in rec.frames() {
        let f = f.unwrap();
        let r = an.analyze(&f.x, &f.y, &f.d11, &f.d12).unwrap().clone();
        assert!(r.charges.identity_holds());
        assert!(r.other.is_empty());
        let mut charge = vec![0; n_el * k * k];
        for d in &r.defects {
            assert!(d.core.refined && d.core.lam1 > 0.5 - 1e-9, "{d:?}");
            charge[(d.element as usize * k + d.cell_j as usize) * k + d.cell_i as usize] =
                d.half_charge;
        }
        for e in 0..n_el {
            for j in 0..k {
                for i in 0..k {
                    let want = dense_cell_winding(&topo, (e, i, j), 100, &f.d11, &f.d12);
                    assert_eq!(
                        charge[(e * k + j) * k + i],
                        want,
                        "t = {}: {e} ({i}, {j})",
                        f.t
                    );
                }
            }
        }
        frames += 1;
        defects += r.defects.len();
        disagreements += r.nodal_disagreements;
    }
    println!(
        "{frames} frames, {defects} defects, {disagreements} cells where the nodes alone disagree"
    );
    assert_eq!(frames, 8);

    let dir = tempfile::tempdir().unwrap();
    track_recording(&path, dir.path(), &TrackParams::default()).unwrap();
    let (events, _) = read_table::<EventRow>(&table_path::<EventRow>(dir.path())).unwrap();
    let want = std::fs::read_to_string(data("circle_chaotic_x05_t272-279_events.csv")).unwrap();
    let rows: Vec<Vec<&str>> = want
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(events.len(), rows.len(), "{events:?}");
    let opt = |s: &str| (!s.is_empty()).then(|| s.parse::<i64>().unwrap());
    let num = |s: &str| {
        if s.is_empty() {
            f64::NAN
        } else {
            s.parse::<f64>().unwrap()
        }
    };
    for (e, w) in events.iter().zip(&rows) {
        assert_eq!(e.frame, Some(w[0].parse::<u64>().unwrap()));
        assert_eq!((e.kind.as_str(), e.place.as_str()), (w[1], w[2]));
        assert_eq!((e.track_a, e.track_b), (opt(w[3]), opt(w[4])));
        for (got, want) in [(e.x, num(w[5])), (e.y, num(w[6]))] {
            assert!(
                (got.is_nan() && want.is_nan()) || (got - want).abs() < 1e-9,
                "{e:?}"
            );
        }
        assert_eq!((e.dm_o, e.dm_wall), (num(w[7]), num(w[8])));
        assert_eq!(e.balanced, w[9] == "true");
    }
}
