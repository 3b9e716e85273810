//! The cheaper closures: quadratic and fitted; where the quadratic closure
//! drives lam1 negative; the bench table and CLI helpers.

use activenem_sim::closure::bench::{BenchParams, bench_table_with};
use activenem_sim::closure::bingham::{self};
use activenem_sim::closure::{
    Bingham, BinghamParams, Closure, ClosureError, ClosureKind, FitDegree, Fitted, Quadratic, Sym2,
    evaluate_one, lab_frame,
};
use activenem_sim::homogeneous::{self, HomogeneousParams};

fn d_of(lam1: f64, theta: f64) -> (f64, f64) {
    let s = 1.0 - 2.0 * lam1;
    let (s2, c2) = (2.0 * theta).sin_cos();
    (0.5 + 0.5 * s * c2, 0.5 * s * s2)
}

#[test]
fn quadratic_is_dd_and_exact_for_rods() {
    let q = Quadratic::default();
    for &(l, th) in &[(0.1, 0.3), (0.3, -1.0), (0.5, 0.0), (0.0, 0.7)] {
        let (d11, d12) = d_of(l, th);
        let d22 = 1.0 - d11;
        let m = q.eval(d11, d12, f64::NAN).unwrap();
        let e = Sym2::new(0.3, -0.2, 0.7);
        let de = d11 * e.xx + 2.0 * d12 * e.xy + d22 * e.yy;
        let se = m.s_colon(e);
        assert!((se.xx - d11 * de).abs() < 1e-15);
        assert!((se.xy - d12 * de).abs() < 1e-15);
        assert!((se.yy - d22 * de).abs() < 1e-15);
        let s = m.s;
        assert!((s.s1111 + s.s1122 - d11).abs() < 1e-15);
        assert!((s.s1112 + s.s1222 - d12).abs() < 1e-15);
        assert!((s.s1122 + s.s2222 - d22).abs() < 1e-15);
        // D.D - S:D
        let sd = m.s_colon_d();
        assert!((d11 * d11 + d12 * d12 - sd.xx - m.dd_minus_sd.xx).abs() < 1e-15);
        assert!((d12 - sd.xy - m.dd_minus_sd.xy).abs() < 1e-15);
        if l == 0.0 {
            let b = Bingham::default().eval(d11, d12, f64::NAN).unwrap();
            for (x, y) in m.components().iter().zip(b.components()) {
                assert!((x - y).abs() < 1e-15);
            }
        }
    }
}

#[test]
fn fitted_error_within_stated_bound() {
    let p = BinghamParams::default();
    for (deg, bound) in [
        (FitDegree::D6, Fitted::ERROR_BOUND_6),
        (FitDegree::D12, Fitted::ERROR_BOUND_12),
    ] {
        let f = Fitted::new(deg);
        assert!(f.measured_error() <= bound);
        let mut worst = 0.0f64;
        for k in 0..=5000 {
            let l = 0.5 * k as f64 / 5000.0;
            let e = bingham::eigen(l, f64::NAN, &p).unwrap();
            let g = f.eigen(l).unwrap();
            for (x, y) in [(g.a, e.a), (g.bb, e.bb), (g.c, e.c)] {
                worst = worst.max((x - y).abs());
            }
            assert!(g.bb >= -1e-16 && g.c >= 0.0, "fitted positivity at {l}");
        }
        // lab frame: at most twice the eigenframe bound
        let mut worst_lab = 0.0f64;
        for k in 0..200 {
            let l = 0.5 * ((k as f64 * 0.618_033_988_749_895) % 1.0);
            let (d11, d12) = d_of(l, 0.1 * k as f64);
            let a = f.eval(d11, d12, f64::NAN).unwrap();
            let b = Bingham::default().eval(d11, d12, f64::NAN).unwrap();
            for (x, y) in a.components().iter().zip(b.components()) {
                worst_lab = worst_lab.max((x - y).abs());
            }
        }
        eprintln!(
            "{}: max abs error eigen {worst:.3e}, lab {worst_lab:.3e} (bound {bound:e})",
            f.name()
        );
        assert!(worst <= bound, "{worst}");
        assert!(worst_lab <= 2.0 * bound, "{worst_lab}");
    }
}

#[test]
fn quadratic_overshoots_to_negative_lam1_under_explicit_steps() {
    let p = HomogeneousParams {
        zeta: 8.0,
        d_r: 0.02,
        shear: 0.0,
    };
    let (d11, d12) = d_of(0.25, 0.0);
    let mut b = f64::NAN;
    // one forward-Euler step of size 0.1
    let q = homogeneous::step_euler(&Quadratic::default(), (d11, d12), &mut b, 0.1, &p).unwrap();
    let bi = homogeneous::step_euler(&Bingham::default(), (d11, d12), &mut b, 0.1, &p).unwrap();
    let lq = lab_frame(q.0, q.1).unwrap().0;
    let lb = lab_frame(bi.0, bi.1).unwrap().0;
    eprintln!(
        "one Euler step dt = 0.1, zeta = 8, from lam1 = 0.25: quadratic {lq:.4}, Bingham {lb:.4}"
    );
    assert!(lq < 0.0 && lb > 0.0);
    // the next evaluation refuses it, with a typed error
    assert!(matches!(
        Quadratic::default().eval(q.0, q.1, f64::NAN),
        Err(ClosureError::NegativeLam1 { .. })
    ));
    assert!(matches!(
        homogeneous::rhs(&Quadratic::default(), q.0, q.1, f64::NAN, &p),
        Err(ClosureError::NegativeLam1 { .. })
    ));
}

#[test]
fn quadratic_keeps_lam1_positive_in_continuous_time() {
    // RK4 with a small step: homogeneous ordering, then shear + activity
    for shear in [0.0, 1.0] {
        let p = HomogeneousParams {
            zeta: 8.0,
            d_r: 0.02,
            shear,
        };
        let q = Quadratic::default();
        let mut d = d_of(0.25, 0.3);
        let mut b = f64::NAN;
        let mut min_l = 1.0f64;
        for _ in 0..20_000 {
            d = homogeneous::step_rk4(&q, d, &mut b, 1e-3, &p).unwrap();
            min_l = min_l.min(lab_frame(d.0, d.1).unwrap().0);
        }
        eprintln!("quadratic, zeta 8, shear {shear}: min lam1 {min_l:.3e}");
        assert!(min_l > 0.0);
        if shear == 0.0 {
            // its own equilibrium lam1 lam2 = d_R / (2 zeta), vs Bingham's
            let l = lab_frame(d.0, d.1).unwrap().0;
            let want = 0.5 - (0.25 - 0.02 / 16.0f64).sqrt();
            assert!((l - want).abs() < 1e-10, "{l} vs {want}");
            let bing = homogeneous::equilibrium(8.0, 0.02).unwrap().lam1_star;
            eprintln!("quadratic lam1* {l:.6e} vs Bingham {bing:.6e}");
        }
    }
    // its isotropic-nematic threshold is zeta = 2 d_R, not 4 d_R
    let eps = 1e-6;
    for (zeta, sign) in [(0.039, -1.0), (0.041, 1.0)] {
        let p = HomogeneousParams {
            zeta,
            d_r: 0.02,
            shear: 0.0,
        };
        let r = homogeneous::rhs(&Quadratic::default(), 0.5 + eps, 0.0, f64::NAN, &p).unwrap();
        assert!(r.d11 * sign > 0.0);
    }
}

#[test]
fn bench_table_and_cli_helpers() {
    let rows = bench_table_with(&BenchParams {
        points: 64,
        min_time: std::time::Duration::from_micros(200),
    });
    assert_eq!(rows.len(), ClosureKind::ALL.len());
    for r in &rows {
        assert!(r.ns_cold > 0.0 && r.ns_warm > 0.0 && r.max_abs_err.is_finite());
        match r.closure {
            "bingham" | "bingham-bessel" | "bingham-halley" | "bingham-series5" => {
                assert!(r.max_abs_err < 1e-14, "{r:?}");
                assert!(r.max_rel_err_small < 1e-9, "{r:?}");
                assert!(r.iters_warm <= 3.0);
            }
            "fitted-6" => assert!(r.max_abs_err < 2.0 * Fitted::ERROR_BOUND_6),
            "fitted-12" => assert!(r.max_abs_err < 2.0 * Fitted::ERROR_BOUND_12),
            "quadratic" => assert!(r.max_abs_err > 1e-3),
            other => panic!("unexpected {other}"),
        }
    }
    for k in ClosureKind::ALL {
        assert_eq!(ClosureKind::from_name(k.name()), Some(k));
        let e = evaluate_one(k, 0.8, 0.1).unwrap();
        assert!((e.s1111 + e.s1122 - 0.8).abs() < 1e-15);
        assert!((e.lam1 - lab_frame(0.8, 0.1).unwrap().0).abs() < 1e-15);
        assert!(e.b > 0.0 && e.b.is_finite());
    }
    assert!(evaluate_one(ClosureKind::Bingham, f64::NAN, 0.0).is_err());
}
