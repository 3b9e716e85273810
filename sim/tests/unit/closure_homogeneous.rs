//! Homogeneous dynamics: the isotropic-nematic threshold, the ordered
//! equilibria against the test's own quadrature, and Jeffery rotation of a rod
//! in simple shear.

use super::closure_quadrature as quad;

use activenem_sim::closure::{Bingham, BinghamParams, Closure, ClosureError, lab_frame};
use activenem_sim::homogeneous::{self, HomogeneousParams};

const D_R: f64 = 0.02;

fn growth_rate_at_isotropy(zeta: f64) -> f64 {
    let eps = 1e-6;
    let p = HomogeneousParams {
        zeta,
        d_r: D_R,
        shear: 0.0,
    };
    let r = homogeneous::rhs(&Bingham::default(), 0.5 + eps, 0.0, f64::NAN, &p).unwrap();
    r.d11 / eps
}

#[test]
fn isotropy_loses_stability_at_four_d_r() {
    let (mut lo, mut hi) = (0.0, 1.0);
    assert!(growth_rate_at_isotropy(lo) < 0.0 && growth_rate_at_isotropy(hi) > 0.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if growth_rate_at_isotropy(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let zc = 0.5 * (lo + hi);
    eprintln!("threshold from the linearised growth rate: zeta_c = {zc:.12}");
    assert!((zc - 4.0 * D_R).abs() < 1e-3);
    assert!((zc - 4.0 * D_R).abs() < 1e-9);
    // the rate itself is zeta - 4 d_R
    assert!((growth_rate_at_isotropy(0.7) - 0.62).abs() < 1e-9);
    // and runs agree: from lam1 = 0.499, order decays below and grows above
    for (zeta, grows) in [(0.079, false), (0.081, true)] {
        let p = HomogeneousParams {
            zeta,
            d_r: D_R,
            shear: 0.0,
        };
        let c = Bingham::default();
        let mut d = (0.501, 0.0);
        let mut b = f64::NAN;
        for _ in 0..2000 {
            d = homogeneous::step_rk4(&c, d, &mut b, 0.5, &p).unwrap();
        }
        let dev = d.0 - 0.5;
        // |rate| = 1e-3 for 1000 time units: a factor e^{+-1}
        assert_eq!(dev > 0.001, grows, "zeta {zeta}: D11 - 1/2 = {dev}");
    }
    let eq = homogeneous::equilibrium(0.079, D_R).unwrap();
    assert!(eq.isotropic_stable && eq.lam1_star == 0.5);
    let eq = homogeneous::equilibrium(0.081, D_R).unwrap();
    assert!(!eq.isotropic_stable && eq.lam1_star < 0.5);
}

/// The test's own equilibrium: bisection in log b on
/// `<sin^2 cos^2>_b = d_R / (2 zeta)` with the quadrature.
fn lam1_star_by_quadrature(zeta: f64) -> f64 {
    let kappa = D_R / (2.0 * zeta);
    let (mut lo, mut hi) = (-30.0f64, 30.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if quad::moments(mid.exp())[2] > kappa {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    quad::moments((0.5 * (lo + hi)).exp())[0]
}

#[test]
fn ordered_equilibria_match_quadrature() {
    for &zeta in &[0.1, 0.5, 0.7, 1.0, 2.0, 8.0] {
        let eq = homogeneous::equilibrium(zeta, D_R).unwrap();
        let want = lam1_star_by_quadrature(zeta);
        eprintln!(
            "zeta {zeta}: lam1* = {:.15} (quadrature {want:.15}), b* = {:.6}, order rate {:.6}",
            eq.lam1_star, eq.b_star, eq.order_growth_rate
        );
        assert!((eq.lam1_star - want).abs() < 1e-8);
        assert!((eq.lam1_star - want).abs() < 1e-13 * want.max(1e-3) * 10.0);
        assert!(!eq.isotropic_stable);
        assert!(eq.order_growth_rate < 0.0);
        assert!((eq.isotropic_growth_rate - (zeta - 4.0 * D_R)).abs() < 1e-15);
        // the rate is a zero of the homogeneous right-hand side
        let s = 1.0 - 2.0 * eq.lam1_star;
        let p = HomogeneousParams {
            zeta,
            d_r: D_R,
            shear: 0.0,
        };
        let r = homogeneous::rhs(&Bingham::default(), 0.5 + 0.5 * s, 0.0, eq.b_star, &p).unwrap();
        assert!(r.d11.abs() < 1e-13, "residual {}", r.d11);
        // the order growth rate is d(ds/dt)/ds there (ds/dt = 2 dD11/dt)
        let h = 1e-6 * s.min(1.0 - s);
        let f = |sv: f64| {
            2.0 * homogeneous::rhs(&Bingham::default(), 0.5 + 0.5 * sv, 0.0, eq.b_star, &p)
                .unwrap()
                .d11
        };
        let fd = (f(s + h) - f(s - h)) / (2.0 * h);
        assert!(
            (fd - eq.order_growth_rate).abs() < 1e-5 * eq.order_growth_rate.abs(),
            "rate {fd} vs {}",
            eq.order_growth_rate
        );
    }
    // zeta = 1: a run relaxes to it, at the predicted rate
    let zeta = 1.0;
    let eq = homogeneous::equilibrium(zeta, D_R).unwrap();
    let p = HomogeneousParams {
        zeta,
        d_r: D_R,
        shear: 0.0,
    };
    let c = Bingham::default();
    let mut d = (0.9, 0.05);
    let mut b = f64::NAN;
    for _ in 0..4000 {
        d = homogeneous::step_rk4(&c, d, &mut b, 0.01, &p).unwrap();
    }
    let l = c.eval(d.0, d.1, b).unwrap().lam1;
    assert!(
        (l - eq.lam1_star).abs() < 1e-8,
        "run {l} vs {}",
        eq.lam1_star
    );
    // bad parameters are typed errors
    assert!(homogeneous::equilibrium(1.0, 0.0).is_err());
    assert!(homogeneous::equilibrium(f64::NAN, 0.02).is_err());
}

fn angle(d11: f64, d12: f64) -> f64 {
    0.5 * (2.0 * d12).atan2(2.0 * d11 - 1.0)
}

#[test]
fn rod_in_shear_follows_jeffery() {
    let g = 0.8;
    let p = HomogeneousParams {
        zeta: 0.0,
        d_r: 0.0,
        shear: g,
    };
    let c = Bingham::default();
    // instantaneous rate at D = pp (lam1 = 0)
    for k in 0..24 {
        let phi = -1.5 + 0.13 * k as f64;
        let (sn, cs) = phi.sin_cos();
        let (d11, d12) = (cs * cs, cs * sn);
        let r = homogeneous::rhs(&c, d11, d12, f64::NAN, &p).unwrap();
        let dm = 2.0 * d11 - 1.0;
        let q = dm * dm + 4.0 * d12 * d12;
        let dphi = (dm * 2.0 * r.d12 - 2.0 * d12 * 2.0 * r.d11) / (2.0 * q);
        assert!(
            (dphi + g * sn * sn).abs() < 1e-14,
            "phi {phi}: {dphi} vs {}",
            -g * sn * sn
        );
        // and the rod stays a rod: d(det D)/dt = 0
        let ddet = r.d11 * (1.0 - d11) - d11 * r.d11 - 2.0 * d12 * r.d12;
        assert!(ddet.abs() < 1e-15);
    }
    // integrated from a nearly perfect rod: cot phi(t) = cot phi0 + g t
    let phi0: f64 = 1.2;
    let lam1 = 1e-9;
    let s = 1.0 - 2.0 * lam1;
    let mut d = (
        0.5 + 0.5 * s * (2.0 * phi0).cos(),
        0.5 * s * (2.0 * phi0).sin(),
    );
    let mut b = f64::NAN;
    let dt = 1e-3;
    // An explicit step is a straight line; the rods' manifold lam1 = 0 is the
    // circle |D - I/2| = 1/2, so an RK stage overshoots it by ~(dt |dD/dt|)^2:
    // with the default 1e-13 rounding tolerance that is a typed error...
    let mut dd = d;
    let mut bb = b;
    let mut failed = None;
    for _ in 0..3000 {
        match homogeneous::step_rk4(&c, dd, &mut bb, dt, &p) {
            Ok(x) => dd = x,
            Err(e) => {
                failed = Some(e);
                break;
            }
        }
    }
    eprintln!("default tolerance, RK4 dt = {dt} from lam1 = {lam1:e}: {failed:?}");
    assert!(matches!(failed, Some(ClosureError::NegativeLam1 { .. })));
    // ... and a caller integrating near-perfect rods widens the tolerance.
    let c = Bingham::with_params(BinghamParams {
        lam1_tol: 1e-6,
        ..BinghamParams::default()
    });
    let mut min_lam1 = f64::INFINITY;
    for n in 1..=3000 {
        d = homogeneous::step_rk4(&c, d, &mut b, dt, &p).unwrap();
        let (l, _) = lab_frame(d.0, d.1).unwrap();
        min_lam1 = min_lam1.min(l);
        if n % 500 == 0 {
            let t = n as f64 * dt;
            let want = (1.0 / (1.0 / phi0.tan() + g * t)).atan();
            let got = angle(d.0, d.1);
            assert!((got - want).abs() < 1e-7, "t {t}: {got} vs {want}");
        }
    }
    eprintln!("with lam1_tol = 1e-6: min lam1 over the run {min_lam1:e}");
}
