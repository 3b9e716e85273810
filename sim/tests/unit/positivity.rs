//! The nodal projection onto the physical set (`step::project_nodes`).

use activenem_sim::step::{NodeProjections, project_nodes};

fn lam1(a: f64, b: f64) -> f64 {
    0.5 - (a - 0.5).hypot(b)
}

/// A node a hair outside the physical set lands on lam1 = 0 with its
/// director unchanged; physical nodes and nodes beyond the limit are left
/// bit for bit as they were (the nodal guard stops the run on the latter);
/// the statistics count the projected nodes and keep the deepest deficit.
#[test]
fn nodes_a_hair_outside_are_projected_onto_lam1_zero() {
    let angle = 0.7_f64;
    let at = |lam: f64| {
        let r = 0.5 - lam;
        (0.5 + r * (2.0 * angle).cos(), r * (2.0 * angle).sin())
    };
    let values = [0.2, 0.0, -1e-6, -4e-4, -2e-3, 0.499];
    let (mut d11, mut d12): (Vec<f64>, Vec<f64>) = values.iter().map(|&l| at(l)).unzip();
    let before = (d11.clone(), d12.clone());
    let mut stats = NodeProjections::default();
    project_nodes(&mut d11, &mut d12, 1e-3, &mut stats);
    assert_eq!(stats.count, 2);
    assert_eq!(stats.deepest, lam1(before.0[3], before.1[3]));
    for i in [0, 1, 4, 5] {
        assert_eq!((d11[i], d12[i]), (before.0[i], before.1[i]), "node {i}");
    }
    for i in [2, 3] {
        let l = lam1(d11[i], d12[i]);
        assert!(l.abs() < 1e-15, "node {i}: lam1 = {l}");
        // the same director: the angle of (D11 - 1/2, D12) is 2 angle
        let a = d12[i].atan2(d11[i] - 0.5);
        assert!((a - 2.0 * angle).abs() < 1e-14, "node {i}: {a}");
    }
    // a limit of 0 would leave everything: the caller does not call it then
    let mut none = NodeProjections::default();
    let (mut e11, mut e12) = before.clone();
    project_nodes(&mut e11, &mut e12, 0.0, &mut none);
    assert_eq!(none.count, 0);
    assert_eq!((e11, e12), before);
}
