//! The exact Bingham closure against an independent quadrature, its branch
//! switches, Newton counts, rotation invariance and bad input.

use super::closure_quadrature as quad;

use activenem_sim::closure::bessel::{self, TABLE_B_MAX, TABLE_B_MIN};
use activenem_sim::closure::bingham::{self, LAM1_ALIGN, S_ISO};
use activenem_sim::closure::{
    Bingham, BinghamParams, Closure, ClosureError, OrientationTensor, RatioMethod, Solver,
};

fn lam1_grid() -> Vec<f64> {
    let mut g: Vec<f64> = (0..=64)
        .map(|k| 1e-8 * (0.5e8f64).powf(k as f64 / 64.0))
        .collect();
    g.extend((1..20).map(|k| 0.025 * k as f64));
    g.extend([
        LAM1_ALIGN,
        0.5 * (1.0 - S_ISO),
        0.499,
        0.4999999,
        0.5 - 1e-12,
        0.5,
        1e-8,
        1.5e-8,
    ]);
    g.iter_mut().for_each(|l| *l = l.min(0.5));
    g
}

fn d_of(lam1: f64, theta: f64) -> (f64, f64) {
    let s = 1.0 - 2.0 * lam1;
    let (s2, c2) = (2.0 * theta).sin_cos();
    (0.5 + 0.5 * s * c2, 0.5 * s * s2)
}

#[test]
fn eigenframe_matches_quadrature() {
    let p = BinghamParams::default();
    let pb = BinghamParams {
        ratio: RatioMethod::Bessel,
        ..p
    };
    let mut worst_abs = 0.0f64;
    let mut worst_rel = 0.0f64;
    for &l in &lam1_grid() {
        let (qa, qb, qc, qbeta) = quad::eigen_abc(l);
        for params in [p, pb] {
            let e = bingham::eigen(l, f64::NAN, &params).unwrap();
            for (got, want) in [(e.a, qa), (e.bb, qb), (e.c, qc)] {
                let abs = (got - want).abs();
                let rel = if want > 0.0 { abs / want } else { abs };
                worst_abs = worst_abs.max(abs);
                worst_rel = worst_rel.max(rel);
                assert!(abs <= 1e-14, "lam1 {l:e}: {got:e} vs {want:e}");
                assert!(rel <= 1e-9, "lam1 {l:e}: rel {rel:e} ({got:e} vs {want:e})");
            }
            // (the quadrature fixes a tiny b only to ~1e-15 absolute)
            assert!(
                (e.b - qbeta).abs() < 1e-9 * qbeta + 1e-14,
                "b at {l:e}: {} vs {}",
                e.b,
                qbeta
            );
        }
    }
    eprintln!("eigenframe vs quadrature: max abs {worst_abs:.2e}, max rel {worst_rel:.2e}");
}

#[test]
fn lab_frame_matches_quadrature_at_all_angles() {
    let c = Bingham::default();
    let mut worst = 0.0f64;
    let mut worst_id = 0.0f64;
    for &l in lam1_grid().iter().step_by(3) {
        let (qa, qb, qc, _) = quad::eigen_abc(l);
        for k in 0..12 {
            let theta = -1.3 + 0.37 * k as f64;
            let (d11, d12) = d_of(l, theta);
            let m = c.eval(d11, d12, f64::NAN).unwrap();
            let want = quad::rotate_full(qa, qb, qc, theta);
            for (g, w) in m.components().iter().zip(want) {
                worst = worst.max((g - w).abs());
                assert!(
                    (g - w).abs() <= 1e-14,
                    "lam1 {l:e} theta {theta}: {g:e} vs {w:e}"
                );
            }
            // the identities linking S to D
            let s = m.s;
            let id = [
                s.s1111 + s.s1122 - d11,
                s.s1112 + s.s1222 - d12,
                s.s1122 + s.s2222 - (1.0 - d11),
            ];
            for v in id {
                worst_id = worst_id.max(v.abs());
                assert!(v.abs() <= 1e-15, "identity off by {v:e}");
            }
        }
    }
    eprintln!("lab frame vs quadrature: max abs {worst:.2e}; S-D identities {worst_id:.2e}");
}

#[test]
fn tiny_components_keep_relative_accuracy_in_lab_frame() {
    // D given exactly aligned with the axes: lam1 is then exact in D
    let c = Bingham::default();
    for k in 0..=16 {
        let l0 = 1e-8 * 10f64.powf(k as f64 * 0.25);
        // theta = 0: D11 = 1 - l0 (rounded), true lam1 = 1 - D11 exactly
        let d11 = 1.0 - l0;
        let l = 1.0 - d11;
        let (_, qb, qc, _) = quad::eigen_abc(l);
        let m = c.eval(d11, 0.0, f64::NAN).unwrap();
        assert!((m.s.s2222 / qb - 1.0).abs() < 1e-9, "S2222 at {l:e}");
        assert!((m.s.s1122 / qc - 1.0).abs() < 1e-9, "S1122 at {l:e}");
        assert_eq!(m.s.s1112, 0.0);
        // theta = pi/2: D11 = lam1
        let m = c.eval(l, 0.0, f64::NAN).unwrap();
        assert!((m.s.s1111 / qb - 1.0).abs() < 1e-9, "S1111 at {l:e}");
    }
}

#[test]
fn no_jump_at_branch_switches() {
    let p = BinghamParams::default();
    let pb = BinghamParams {
        ratio: RatioMethod::Bessel,
        ..p
    };
    for (l0, name) in [(LAM1_ALIGN, "alignment"), (0.5 * (1.0 - S_ISO), "isotropy")] {
        let mut prev: Option<bingham::EigenMoment> = None;
        let mut iters = Vec::new();
        for k in -8i32..=8 {
            let l = l0 * (1.0 + k as f64 * f64::EPSILON);
            for params in [p, pb] {
                let e = bingham::eigen(l, f64::NAN, &params).unwrap();
                iters.push(e.iters);
                if let Some(q) = prev {
                    for (a, b) in [(e.a, q.a), (e.bb, q.bb), (e.c, q.c)] {
                        assert!((a - b).abs() <= 1e-13, "{name}: jump {:e}", (a - b).abs());
                        // and relatively, even for the small component
                        assert!((a - b).abs() <= 1e-12 * b.abs(), "{name}: rel jump");
                    }
                    assert!(
                        (e.b / q.b - 1.0).abs() <= 1e-12,
                        "{name}: b jump {} {}",
                        e.b,
                        q.b
                    );
                }
                prev = Some(e);
            }
        }
        // both sides were exercised
        assert!(
            iters.contains(&0) && iters.iter().any(|&i| i > 0),
            "{name}: {iters:?}"
        );
    }
}

#[test]
fn newton_iterations_against_lam1() {
    let p = BinghamParams::default();
    let mut max_warm = 0;
    let mut max_cold = 0;
    let mut max_bad = 0;
    let mut table = String::new();
    for k in 0..=200 {
        let l = LAM1_ALIGN + (0.5 * (1.0 - S_ISO) - LAM1_ALIGN) * (k as f64 / 200.0).powi(2);
        let exact = bingham::eigen(l, f64::NAN, &p).unwrap();
        let cold = exact.iters;
        let mut warm = 0;
        for f in [1.0 - 1e-3, 1.0 + 1e-3] {
            let bw = bingham::eigen((l * f).min(0.5), f64::NAN, &p).unwrap().b;
            let e = bingham::eigen(l, bw, &p).unwrap();
            assert!((e.b / exact.b - 1.0).abs() < 1e-14, "warm b differs at {l}");
            warm = warm.max(e.iters);
        }
        let mut bad = 0;
        for bw in [TABLE_B_MIN, TABLE_B_MAX, 1e300, -1.0, 0.0, f64::INFINITY] {
            let e = bingham::eigen(l, bw, &p).unwrap();
            assert!((e.b / exact.b - 1.0).abs() < 1e-14, "bad start {bw} at {l}");
            bad = bad.max(e.iters);
        }
        if k % 20 == 0 {
            table.push_str(&format!(
                "lam1 {l:.4e}  b {:.4e}  cold {cold}  warm {warm}  worst-start {bad}\n",
                exact.b
            ));
        }
        max_warm = max_warm.max(warm);
        max_cold = max_cold.max(cold);
        max_bad = max_bad.max(bad);
    }
    eprintln!("{table}max: cold {max_cold}, warm {max_warm}, worst start {max_bad}");
    assert!(max_warm <= 3, "warm {max_warm}");
    assert!(max_cold <= 6, "cold {max_cold}");
    assert!(max_bad <= 20, "bad {max_bad}");
    // a too-small cap is a typed error, not a wrong answer
    // Halley and the fifth-order series step: at most 2 iterations warm
    for solver in [Solver::Halley, Solver::Series5] {
        let ph = BinghamParams { solver, ..p };
        let mut max_h = (0, 0);
        let mut hist = [0usize; 4];
        for k in 0..=200 {
            let l = LAM1_ALIGN + (0.5 * (1.0 - S_ISO) - LAM1_ALIGN) * (k as f64 / 200.0).powi(2);
            let exact = bingham::eigen(l, f64::NAN, &p).unwrap();
            let cold = bingham::eigen(l, f64::NAN, &ph).unwrap();
            assert!(
                (cold.b / exact.b - 1.0).abs() < 1e-14,
                "{solver:?} cold at {l}"
            );
            max_h.0 = max_h.0.max(cold.iters);
            for f in [1.0 - 1e-3, 1.0 + 1e-3] {
                let bw = bingham::eigen(l * f, f64::NAN, &p).unwrap().b;
                let e = bingham::eigen(l, bw, &ph).unwrap();
                assert!(
                    (e.b / exact.b - 1.0).abs() < 1e-14,
                    "{solver:?} warm at {l}: {} vs {}",
                    e.b,
                    exact.b
                );
                max_h.1 = max_h.1.max(e.iters);
                hist[(e.iters as usize).min(3)] += 1;
            }
            // and from the worst starts
            for bw in [TABLE_B_MIN, TABLE_B_MAX, f64::INFINITY] {
                let e = bingham::eigen(l, bw, &ph).unwrap();
                assert!(
                    (e.b / exact.b - 1.0).abs() < 1e-14,
                    "{solver:?} bad start at {l}"
                );
            }
        }
        eprintln!(
            "{solver:?}: cold max {}, warm max {} (warm histogram by iterations {hist:?})",
            max_h.0, max_h.1
        );
        assert!(max_h.1 <= 2);
    }
    let capped = BinghamParams { max_iter: 1, ..p };
    assert!(matches!(
        bingham::eigen(0.1, f64::NAN, &capped),
        Err(ClosureError::NoConvergence { .. })
    ));
}

#[test]
fn rotation_invariance() {
    let c = Bingham::default();
    for &l in &[1e-7, 1e-3, 0.01, 0.1, 0.3, 0.49] {
        for k in 0..6 {
            let theta = 0.3 + 0.7 * k as f64;
            let (d11, d12) = d_of(l, theta);
            let base = c.eval(d11, d12, f64::NAN).unwrap();
            for j in 1..5 {
                let phi = 0.45 * j as f64;
                // R D R^T
                let (sn, cs) = phi.sin_cos();
                let d22 = 1.0 - d11;
                let r11 = cs * cs * d11 - 2.0 * cs * sn * d12 + sn * sn * d22;
                let r12 = cs * sn * (d11 - d22) + (cs * cs - sn * sn) * d12;
                let rot = c.eval(r11, r12, base.b).unwrap();
                // rotate the full tensor of `base` by phi
                let s = base.s;
                let mut t = [[[[0.0f64; 2]; 2]; 2]; 2];
                let comp = [s.s1111, s.s1112, s.s1122, s.s1222, s.s2222];
                for i in 0..2 {
                    for j2 in 0..2 {
                        for k2 in 0..2 {
                            for l2 in 0..2 {
                                t[i][j2][k2][l2] = comp[i + j2 + k2 + l2];
                            }
                        }
                    }
                }
                let r = [[cs, -sn], [sn, cs]];
                let mut want = [0.0; 5];
                for (n, &(i, j2, k2, l2)) in [
                    (0, 0, 0, 0),
                    (0, 0, 0, 1),
                    (0, 0, 1, 1),
                    (0, 1, 1, 1),
                    (1, 1, 1, 1),
                ]
                .iter()
                .enumerate()
                {
                    let mut acc = 0.0;
                    for p in 0..2 {
                        for q in 0..2 {
                            for u in 0..2 {
                                for v in 0..2 {
                                    acc += r[i][p] * r[j2][q] * r[k2][u] * r[l2][v] * t[p][q][u][v];
                                }
                            }
                        }
                    }
                    want[n] = acc;
                }
                for (g, w) in rot.components().iter().zip(want) {
                    assert!(
                        (g - w).abs() < 1e-14,
                        "lam1 {l} theta {theta} phi {phi}: {g} vs {w}"
                    );
                }
                assert!((rot.lam1 - base.lam1).abs() < 1e-15);
            }
        }
    }
}

#[test]
fn contractions_are_consistent() {
    let c = Bingham::default();
    for &(l, theta) in &[(1e-6, 0.4), (0.05, 2.0), (0.3, -0.7), (0.5, 0.0)] {
        let (d11, d12) = d_of(l, theta);
        let m = c.eval(d11, d12, f64::NAN).unwrap();
        let sd = m.s_colon_d();
        let dd = [
            d11 * d11 + d12 * d12,
            d12,
            (1.0 - d11) * (1.0 - d11) + d12 * d12,
        ];
        let a = m.dd_minus_sd;
        assert!((dd[0] - sd.xx - a.xx).abs() < 1e-15);
        assert!((dd[1] - sd.xy - a.xy).abs() < 1e-15);
        assert!((dd[2] - sd.yy - a.yy).abs() < 1e-15);
        assert!((a.xx + a.yy).abs() < 1e-16);
        // S:I = D
        let si = m.s_colon(activenem_sim::closure::Sym2::new(1.0, 0.0, 1.0));
        assert!((si.xx - d11).abs() < 1e-15 && (si.xy - d12).abs() < 1e-15);
    }
}

#[test]
fn bessel_functions_match_quadrature() {
    for &x in &[0.0, 1e-3, 0.5, 1.0, 3.0, 10.0, 24.9, 25.1, 60.0, 400.0, 1e4] {
        let n = 4096;
        let mut s = [0.0f64; 3];
        for k in 0..n {
            let t = std::f64::consts::PI * (k as f64 + 0.5) / n as f64;
            let w = (x * (t.cos() - 1.0)).exp();
            for (m, sm) in s.iter_mut().enumerate() {
                *sm += w * (m as f64 * t).cos();
            }
        }
        let got = bessel::i012e(x);
        for m in 0..3 {
            let want = s[m] / n as f64;
            assert!(
                (got[m] - want).abs() < 1e-13 * want + 1e-15,
                "I{m}e({x}): {} vs {want}",
                got[m]
            );
        }
    }
    // table vs Bessel evaluation of g over the table's range
    let mut worst = 0.0f64;
    let mut b = TABLE_B_MIN;
    while b < TABLE_B_MAX {
        let (gt, dgt) = bessel::g_table(b);
        let (gb, dgb) = bessel::g_bessel(b);
        worst = worst.max((gt / gb - 1.0).abs());
        assert!((dgt / dgb - 1.0).abs() < 1e-11, "g' at {b}");
        b *= 1.0 + 1.0 / 1024.0;
    }
    eprintln!("table vs Bessel g: max rel {worst:.2e}");
    // the Bessel path loses ~2b ulps in I0 - I1 below b = 25; the table is 2e-16
    assert!(worst < 1e-13);
}

#[test]
fn bad_input_is_a_typed_error() {
    let c = Bingham::default();
    assert!(matches!(
        c.eval(f64::NAN, 0.0, 1.0),
        Err(ClosureError::NonFinite { .. })
    ));
    assert!(matches!(
        c.eval(0.5, f64::INFINITY, 1.0),
        Err(ClosureError::NonFinite { .. })
    ));
    // det < 0: lam1 < 0
    assert!(matches!(
        c.eval(1.1, 0.0, 1.0),
        Err(ClosureError::NegativeLam1 { .. })
    ));
    assert!(matches!(
        c.eval(0.5, 0.6, 1.0),
        Err(ClosureError::NegativeLam1 { .. })
    ));
    let p = BinghamParams::default();
    assert!(matches!(
        bingham::eigen(-1e-9, 1.0, &p),
        Err(ClosureError::NegativeLam1 { .. })
    ));
    assert!(matches!(
        bingham::eigen(0.6, 1.0, &p),
        Err(ClosureError::Lam1AboveHalf { .. })
    ));
    assert!(matches!(
        bingham::eigen(f64::NAN, 1.0, &p),
        Err(ClosureError::NonFiniteValue { .. })
    ));
    // rounding-level excursions are clamped
    let e = bingham::eigen(-1e-15, 1.0, &p).unwrap();
    assert_eq!((e.lam1, e.a, e.bb, e.c), (0.0, 1.0, 0.0, 0.0));
    assert_eq!(e.b, f64::INFINITY);
    let e = bingham::eigen(0.5 + 1e-15, 1.0, &p).unwrap();
    assert_eq!((e.lam1, e.b), (0.5, 0.0));
    // D = pp exactly: S = pppp, nothing NaN
    let m = c.eval(1.0, 0.0, f64::NAN).unwrap();
    assert_eq!(m.components(), [1.0, 0.0, 0.0, 0.0, 0.0]);
    let (d11, d12) = (0.75, 0.433_012_701_892_219_3); // p at 30 degrees, lam1 ~ 1e-17
    let m = c.eval(d11, d12, f64::NAN).unwrap();
    assert!(m.components().iter().all(|v| v.is_finite()) && m.b > 1e15);
    // checked constructor
    assert!(OrientationTensor::from_full(0.7, 0.1, 0.1, 0.3, 1e-12).is_ok());
    assert!(matches!(
        OrientationTensor::from_full(0.7, 0.1, 0.1, 0.31, 1e-12),
        Err(ClosureError::Trace { .. })
    ));
    assert!(matches!(
        OrientationTensor::from_full(0.7, 0.1, 0.2, 0.3, 1e-12),
        Err(ClosureError::NotSymmetric { .. })
    ));
    assert!(matches!(
        OrientationTensor::from_full(0.5, 0.6, 0.6, 0.5, 1e-12),
        Err(ClosureError::NegativeLam1 { .. })
    ));
    assert!(OrientationTensor::new(f64::NAN, 0.0).is_err());
}

#[test]
fn deterministic_bits() {
    let c = Bingham::default();
    for &(d11, d12) in &[(0.9, 0.1), (0.5, 0.0), (0.99, 0.05), (0.3, -0.2)] {
        let a = c.eval(d11, d12, 3.0).unwrap();
        let b = c.eval(d11, d12, 3.0).unwrap();
        assert_eq!(
            a.components().map(f64::to_bits),
            b.components().map(f64::to_bits)
        );
        assert_eq!(a.b.to_bits(), b.b.to_bits());
    }
}
