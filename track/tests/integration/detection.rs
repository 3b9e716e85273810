//! Detection on synthetic fields with known defects, on a real O-grid.

use activenem_schemas::mesh::MeshTopology;
use activenem_track::synth::{SyntheticField, circle_nodes};
use activenem_track::{FrameAnalyzer, FrameError};
use std::f64::consts::PI;

fn analyze(
    topo: &MeshTopology,
    field: &SyntheticField,
) -> (activenem_track::FrameDefects, Vec<f64>, Vec<f64>) {
    let (x, y) = circle_nodes(topo, field.object_centre, 1.0, 2.0);
    let (d11, d12) = field.sample(&x, &y);
    let mut a = FrameAnalyzer::new(topo.clone());
    let r = a.analyze(&x, &y, &d11, &d12).unwrap().clone();
    (r, x, y)
}

/// Smallest corner-to-corner side of an element: the local element size.
fn element_size(topo: &MeshTopology, e: usize, x: &[f64], y: &[f64]) -> f64 {
    let k = topo.order as usize;
    let n = topo.element(e);
    let c = [n[0], n[k], n[(k + 1) * (k + 1) - 1], n[k * (k + 1)]];
    (0..4)
        .map(|i| {
            let (a, b) = (c[i] as usize, c[(i + 1) % 4] as usize);
            (x[a] - x[b]).hypot(y[a] - y[b])
        })
        .fold(f64::INFINITY, f64::min)
}

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Random separated defects in the fluid: each is found once, at the right
/// place, with no false ones, and the charge identity holds.
#[test]
fn separated_defects_found_with_sub_cell_accuracy() {
    let mut rng = Lcg(7);
    let mut worst_ratio: f64 = 0.0;
    let mut n_total = 0;
    for (k, nt, nr) in [(3, 24, 4), (4, 24, 4), (3, 32, 6)] {
        let topo = MeshTopology::o_grid(k, nt, nr);
        for case in 0..40 {
            let xo = (0.6 * (rng.next() - 0.5), 0.6 * (rng.next() - 0.5));
            let n_def = 1 + (case % 6);
            let mut defects: Vec<(f64, f64, f64)> = Vec::new();
            while defects.len() < n_def {
                let p = (4.0 * rng.next() - 2.0, 4.0 * rng.next() - 2.0);
                let d_o = (p.0 - xo.0).hypot(p.1 - xo.1) - 1.0;
                let d_w = 2.0 - p.0.hypot(p.1);
                let far = defects.iter().all(|d| (d.0 - p.0).hypot(d.1 - p.1) > 0.5);
                if d_o > 0.15 && d_w > 0.15 && far {
                    let q = if defects.len().is_multiple_of(2) {
                        0.5
                    } else {
                        -0.5
                    };
                    defects.push((p.0, p.1, q));
                }
            }
            let field = SyntheticField {
                defects: defects.clone(),
                object_centre: xo,
                background: rng.next() * PI,
                gradient: (0.1 * rng.next(), -0.1 * rng.next()),
                ..Default::default()
            };
            let (r, x, y) = analyze(&topo, &field);
            let ch = r.charges;
            assert!(ch.identity_holds(), "case {case}: {ch:?}");
            assert_eq!(ch.n_other, 0);
            assert_eq!(
                r.defects.len(),
                n_def,
                "k {k} case {case}: {:?} vs {:?}",
                r.defects,
                defects
            );
            let q_total: f64 = defects.iter().map(|d| d.2).sum();
            assert_eq!(ch.m_o(), 0.0);
            assert_eq!(ch.m_wall(), q_total);
            for d in &defects {
                let found = r
                    .defects
                    .iter()
                    .min_by(|a, b| {
                        let da = (a.core.x - d.0).hypot(a.core.y - d.1);
                        let db = (b.core.x - d.0).hypot(b.core.y - d.1);
                        da.total_cmp(&db)
                    })
                    .unwrap();
                assert_eq!(found.charge(), d.2);
                assert!(found.core.refined, "core not refined: {found:?}");
                let err = (found.core.x - d.0).hypot(found.core.y - d.1);
                let size = element_size(&topo, found.element as usize, &x, &y);
                worst_ratio = worst_ratio.max(err / size);
                assert!(err < 0.1 * size, "error {err} vs element size {size}");
                assert!(found.core.lam1 > 0.49, "lam1 at core {}", found.core.lam1);
                n_total += 1;
            }
        }
    }
    println!("{n_total} defects, worst position error / element size = {worst_ratio:.2e}");
}

/// Two defects inside one element are both seen (sub-cells).
#[test]
fn two_defects_in_one_element() {
    let topo = MeshTopology::o_grid(4, 24, 4);
    let xo = (0.0, 0.0);
    let (x, y) = circle_nodes(&topo, xo, 1.0, 2.0);
    // element (e_theta = 3, e_r = 1): centres of sub-cells (1, 0) and (1, 3)
    let e = 3 * 4 + 1;
    let n = topo.element(e);
    let centre = |i: usize, j: usize| {
        let c = [
            n[j * 5 + i],
            n[j * 5 + i + 1],
            n[(j + 1) * 5 + i + 1],
            n[(j + 1) * 5 + i],
        ];
        let sx: f64 = c.iter().map(|&v| x[v as usize]).sum::<f64>() / 4.0;
        let sy: f64 = c.iter().map(|&v| y[v as usize]).sum::<f64>() / 4.0;
        (sx, sy)
    };
    let (a, b) = (centre(1, 0), centre(1, 3));
    let field = SyntheticField {
        defects: vec![(a.0, a.1, 0.5), (b.0, b.1, -0.5)],
        core: 0.05,
        ..Default::default()
    };
    let (r, _, _) = analyze(&topo, &field);
    assert_eq!(r.defects.len(), 2);
    assert!(r.defects.iter().all(|d| d.element as usize == e));
    assert!(r.charges.identity_holds());
    assert_eq!(r.charges.m_wall(), 0.0);
}

/// Radial, uniform and `+1/2` object states.
#[test]
fn object_charges() {
    let topo = MeshTopology::o_grid(3, 24, 4);
    for xo in [(0.0, 0.0), (0.3, 0.1), (-0.5, 0.2), (0.0, -0.8)] {
        for (m, bg) in [
            (1.0, 0.0),
            (0.0, 0.4),
            (0.5, 0.0),
            (0.5, 1.1),
            (1.0, PI / 2.0),
            (-0.5, 0.3),
        ] {
            let field = SyntheticField {
                object_winding: m,
                object_centre: xo,
                background: bg,
                ..Default::default()
            };
            let (r, _, _) = analyze(&topo, &field);
            let ch = r.charges;
            assert_eq!(ch.m_o(), m, "x_o {xo:?} m {m}");
            assert_eq!(ch.m_wall(), m);
            assert!(ch.identity_holds());
            assert!(r.defects.is_empty(), "false defects {:?}", r.defects);
            assert!((r.lam1_max - 0.02).abs() < 1e-12);
        }
    }
}

/// Orientation of a `+1/2` defect `theta = arg(z - z0)/2 + c` is `2c`.
#[test]
fn plus_half_orientation() {
    let topo = MeshTopology::o_grid(3, 24, 4);
    let mut worst: f64 = 0.0;
    for i in 0..12 {
        let c = -PI / 2.0 + PI * i as f64 / 12.0 + 0.05;
        let phi = 0.7 * i as f64;
        let z0 = (1.5 * phi.cos(), 1.5 * phi.sin());
        let field = SyntheticField {
            defects: vec![(z0.0, z0.1, 0.5)],
            background: c,
            ..Default::default()
        };
        let (r, _, _) = analyze(&topo, &field);
        assert_eq!(r.defects.len(), 1);
        let o = r.defects[0].orientation().unwrap();
        let want = 2.0 * c;
        let err = ((o - want + PI).rem_euclid(2.0 * PI) - PI).abs();
        worst = worst.max(err);
        assert!(err < 0.1, "c {c}: orientation {o}, want {want}");
    }
    println!("worst orientation error {worst:.3e} rad");
    // -1/2 defects carry none
    let field = SyntheticField {
        defects: vec![(1.5, 0.0, -0.5)],
        ..Default::default()
    };
    let (r, _, _) = analyze(&topo, &field);
    assert_eq!(r.defects[0].orientation(), None);
}

/// Frames that do not fit the mesh are errors, not panics.
#[test]
fn bad_frames_are_errors() {
    let topo = MeshTopology::o_grid(3, 8, 2);
    let (x, y) = circle_nodes(&topo, (0.0, 0.0), 1.0, 2.0);
    let (d11, mut d12) = SyntheticField::default().sample(&x, &y);
    let mut a = FrameAnalyzer::new(topo);
    assert!(matches!(
        a.analyze(&x[1..], &y, &d11, &d12),
        Err(FrameError::Length { name: "x", .. })
    ));
    let good = d12.clone();
    d12[5] = f64::NAN;
    assert_eq!(
        a.analyze(&x, &y, &d11, &d12).unwrap_err(),
        FrameError::NonFinite {
            name: "d12",
            node: 5
        }
    );
    // a D with a negative eigenvalue is not an orientation tensor
    let mut bad11 = d11.clone();
    bad11[7] = 1.2;
    let mut d12 = good.clone();
    d12[7] = 0.0;
    let e = a.analyze(&x, &y, &bad11, &d12).unwrap_err();
    assert!(
        matches!(e, FrameError::Unphysical { node: 7, lam1 } if (lam1 + 0.2).abs() < 1e-12),
        "{e}"
    );
    // frames must come in increasing time
    let topo = MeshTopology::o_grid(3, 8, 2);
    let mut ft = activenem_track::FrameTracker::new(topo, &activenem_track::TrackParams::default());
    let field = |t: f64, step: u64| activenem_schemas::field::FieldView {
        t,
        step,
        x_o: (0.0, 0.0),
        x: &x,
        y: &y,
        d11: &d11,
        d12: &good,
    };
    let e = ft.push(0, &field(f64::NAN, 0)).unwrap_err();
    assert!(matches!(e, FrameError::TimeNotIncreasing { .. }), "{e}");
    ft.push(0, &field(1.0, 0)).unwrap();
    for t in [1.0, 0.5, f64::NAN] {
        let e = ft.push(1, &field(t, 5)).unwrap_err();
        assert!(
            matches!(e, FrameError::TimeNotIncreasing { previous: 1.0, .. }),
            "{t}: {e}"
        );
    }
}

/// The winding of `Q = D - I/2` of the element polynomial around sub-cell
/// `(i, j)` of element `e`, counted independently of the detector: `m`
/// samples of the full tensor-product interpolant per side, the Q angle
/// unwrapped in (-pi, pi], half-units.
pub(crate) fn dense_cell_winding(
    topo: &MeshTopology,
    (e, i, j): (usize, usize, usize),
    m: usize,
    d11: &[f64],
    d12: &[f64],
) -> i32 {
    use activenem_ground::element::Lagrange1d;
    let k = topo.order as usize;
    let np = k + 1;
    let basis = Lagrange1d::gll(k);
    let nodes = topo.element(e);
    let g = &basis.nodes;
    let corners = [
        (g[i], g[j]),
        (g[i + 1], g[j]),
        (g[i + 1], g[j + 1]),
        (g[i], g[j + 1]),
    ];
    let (mut va, mut vb, mut da, mut db) =
        (vec![0.0; np], vec![0.0; np], vec![0.0; np], vec![0.0; np]);
    let mut q_angle = |xi: f64, eta: f64| {
        basis.eval(xi, &mut va, &mut da);
        basis.eval(eta, &mut vb, &mut db);
        let (mut a, mut b) = (0.0, 0.0);
        for jj in 0..np {
            for ii in 0..np {
                let n = nodes[jj * np + ii] as usize;
                let w = va[ii] * vb[jj];
                a += w * (d11[n] - 0.5);
                b += w * d12[n];
            }
        }
        b.atan2(a)
    };
    let mut total = 0.0;
    let mut prev = q_angle(corners[0].0, corners[0].1);
    for s in 0..4 {
        let (p, q) = (corners[s], corners[(s + 1) % 4]);
        for t in 1..=m {
            let f = t as f64 / m as f64;
            let a = q_angle(p.0 + f * (q.0 - p.0), p.1 + f * (q.1 - p.1));
            let mut d = a - prev;
            while d > PI {
                d -= 2.0 * PI;
            }
            while d <= -PI {
                d += 2.0 * PI;
            }
            total += d;
            prev = a;
        }
    }
    // the Q angle turns twice as fast as the director: 2 pi of Q is a
    // director charge of +1/2, one half-unit
    (total / (2.0 * PI)).round() as i32
}

/// A wiggly field, under-resolved by the nodes: the detector's sub-cell
/// charges are those of the element polynomial (every cell's charge equals
/// an independent dense winding of Q along its sides), the charge identity
/// holds, and the nodal angles alone would have counted some cells wrongly
/// (those are the spurious pairs and triples of node-only windings).
#[test]
fn a_nodal_winding_without_a_zero_is_not_a_defect() {
    let mut disagreements = 0;
    let mut defects = 0;
    for (k, nt, nr, wave) in [
        (3, 12, 2, 3.0),
        (3, 16, 3, 4.0),
        (4, 12, 2, 5.0),
        (3, 24, 4, 8.0),
        (5, 12, 2, 7.0),
        (2, 16, 3, 6.0),
    ] {
        let topo = MeshTopology::o_grid(k, nt, nr);
        let (x, y) = circle_nodes(&topo, (0.3, -0.2), 1.0, 2.0);
        // Q = 0.45 (f, g) / max |(f, g)|: lam1 = 1/2 - |Q| >= 0.05
        let f = |x: f64, y: f64| (wave * x + 1.3 * y).sin() - 0.2;
        let g = |x: f64, y: f64| (wave * 0.8 * y - 0.7 * x).cos() + 0.1 * x;
        let peak = x
            .iter()
            .zip(&y)
            .map(|(&a, &b)| f(a, b).hypot(g(a, b)))
            .fold(0.0f64, f64::max);
        let d11: Vec<f64> = x
            .iter()
            .zip(&y)
            .map(|(&a, &b)| 0.5 + 0.45 * f(a, b) / peak)
            .collect();
        let d12: Vec<f64> = x
            .iter()
            .zip(&y)
            .map(|(&a, &b)| 0.45 * g(a, b) / peak)
            .collect();
        let mut an = FrameAnalyzer::new(topo.clone());
        let r = an.analyze(&x, &y, &d11, &d12).unwrap().clone();
        assert!(r.charges.identity_holds(), "{:?}", r.charges);
        let mut found = std::collections::HashMap::new();
        for d in &r.defects {
            found.insert((d.element, d.cell_i, d.cell_j), d.half_charge);
        }
        for &(e, i, j, h) in &r.other {
            found.insert((e, i, j), h);
        }
        let n_el = topo.elements.len() / topo.nodes_per_element();
        for e in 0..n_el {
            for j in 0..k as usize {
                for i in 0..k as usize {
                    let want = dense_cell_winding(&topo, (e, i, j), 400, &d11, &d12);
                    let got = found
                        .get(&(e as u32, i as u32, j as u32))
                        .copied()
                        .unwrap_or(0);
                    assert_eq!(got, want, "k={k} {nt}x{nr}: element {e} cell ({i}, {j})");
                }
            }
        }
        println!(
            "k={k} {nt}x{nr}: {} defects, {} cells where the nodal winding differs, m_o {}, m_wall {}",
            r.defects.len(),
            r.nodal_disagreements,
            r.charges.m_o(),
            r.charges.m_wall()
        );
        disagreements += r.nodal_disagreements;
        defects += r.defects.len();
    }
    assert!(
        defects > 0 && disagreements > 0,
        "{defects} defects, {disagreements} disagreements"
    );
}

/// D = I/2 to rounding at every node (the gap lam2 - lam1 of 1e-13, random
/// director angles: the noise of an isotropic run) has no director: no
/// defects, the charges undefined. The same random angles at a gap of 1e-6, above the
/// floor, do give windings (they are not defects of any field, which is why
/// the floor is there), and an ordered field with a gap of only 2e-9 keeps
/// its charges.
#[test]
fn isotropic_field_has_no_charges() {
    use activenem_track::DIRECTOR_GAP_MIN;
    let topo = MeshTopology::o_grid(3, 24, 4);
    let (x, y) = circle_nodes(&topo, (0.2, 0.0), 1.0, 2.0);
    let mut rng = Lcg(11);
    let angles: Vec<f64> = (0..x.len()).map(|_| PI * rng.next()).collect();
    let noise = |gap: f64| -> (Vec<f64>, Vec<f64>) {
        angles
            .iter()
            .map(|&t| {
                (
                    0.5 + 0.5 * gap * (2.0 * t).cos(),
                    0.5 * gap * (2.0 * t).sin(),
                )
            })
            .unzip()
    };
    let mut a = FrameAnalyzer::new(topo.clone());
    let (d11, d12) = noise(1e-6);
    let r = a.analyze(&x, &y, &d11, &d12).unwrap();
    assert!(!r.charges.isotropic);
    assert!(r.defects.len() > 10, "{} windings", r.defects.len());
    let (d11, d12) = noise(1e-13);
    let r = a.analyze(&x, &y, &d11, &d12).unwrap().clone();
    assert!(r.charges.isotropic);
    assert!(r.defects.is_empty() && r.other.is_empty());
    assert_eq!((r.charges.n_plus, r.charges.n_minus), (0, 0));
    assert!(r.charges.m_o().is_nan() && r.charges.m_wall().is_nan());
    assert!(r.charges.identity_holds());
    // one node at D = I/2 (a core on a node) leaves the field ordered
    let field = SyntheticField {
        object_centre: (0.2, 0.0),
        object_winding: 1.0,
        ..Default::default()
    };
    let (mut d11, mut d12) = field.sample(&x, &y);
    (d11[40], d12[40]) = (0.5, 0.0);
    let r = a.analyze(&x, &y, &d11, &d12).unwrap();
    assert!(!r.charges.isotropic);
    assert_eq!(r.charges.m_o(), 1.0);
    // an ordered field just above the floor keeps its charges
    let weak = SyntheticField {
        lam1_far: 0.5 - DIRECTOR_GAP_MIN,
        ..field
    };
    let (d11, d12) = weak.sample(&x, &y);
    let r = a.analyze(&x, &y, &d11, &d12).unwrap();
    assert!(!r.charges.isotropic);
    assert_eq!((r.charges.m_o(), r.charges.m_wall()), (1.0, 1.0));
    assert!(r.defects.is_empty());
}
