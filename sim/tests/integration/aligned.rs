//! The sharply aligned model: the director from the Mobius map, the force on
//! the held object against its offset, and the equilibrium radius.

use activenem_sim::aligned::{
    AlignedModel, AlignedParams, AlignedState, Equilibrium, MobiusMap, Resolution, WallForce,
};
use activenem_sim::fem::gauss_legendre;
use activenem_sim::geometry::{Container, Vec2};
use activenem_sim::mesh::Mesh;
use activenem_sim::stokes::StokesSolver;
use std::f64::consts::PI;

const A: f64 = 1.0;
const R: f64 = 2.0;
/// The paper's aligned-model equilibrium (alpha = 4.8).
const PAPER_R_EQ: f64 = 0.872;

fn offsets() -> Vec<f64> {
    (0..=18).map(|i| 0.83 + 0.005 * i as f64).collect()
}

fn model(state: AlignedState, resolution: Resolution) -> AlignedModel {
    AlignedModel::new(AlignedParams {
        state,
        resolution,
        ..AlignedParams::default()
    })
    .unwrap()
}

/// Interior quadrature points of the Stokes solver, and Gauss points on the
/// object edge and the wall edge of the O-grid, for the object at `x_o`.
fn sample_points(x_o: Vec2) -> (Vec<Vec2>, Vec<Vec2>, Vec<Vec2>) {
    let mesh = Mesh::new(Container::Circle { r: R }, A, 4, 24, 4, 2.0).unwrap();
    let (eta, _) = gauss_legendre(7);
    let mut object = Vec::new();
    let mut wall = Vec::new();
    for et in 0..mesh.n_theta {
        for &y in &eta {
            object.push(mesh.map(x_o, et * mesh.n_r, -1.0, y).x);
            wall.push(mesh.map(x_o, et * mesh.n_r + mesh.n_r - 1, 1.0, y).x);
        }
    }
    let solver = StokesSolver::new(mesh, None, x_o).unwrap();
    let interior = solver
        .quadrature_points()
        .chunks_exact(2)
        .map(|p| [p[0], p[1]])
        .collect();
    (interior, object, wall)
}

fn wrap(d: f64) -> f64 {
    (d + PI).rem_euclid(2.0 * PI) - PI
}

#[test]
fn theta_is_harmonic_with_zero_normal_derivative_on_both_walls() {
    for (r_o, dir) in [
        (0.0, [-1.0, 0.0]),
        (0.3, [-1.0, 0.0]),
        (0.6, [0.6, 0.8]),
        (0.855, [-1.0, 0.0]),
        (0.92, [0.0, 1.0]),
        (0.97, [-1.0, 0.0]),
    ] {
        let x_o = [r_o * dir[0], r_o * dir[1]];
        let map = MobiusMap::new(A, R, x_o).unwrap();
        let (interior, object, wall) = sample_points(x_o);
        let (mut lap_max, mut fd_grad, mut fd_lap) = (0.0f64, 0.0f64, 0.0f64);
        for &x in &interior {
            // exact second derivatives of the map
            let h = map.theta_hessian(x);
            lap_max = lap_max.max((h[0][0] + h[1][1]).abs());
            // the exact gradient against central differences of theta itself:
            // truncation h^2 |theta'''| / 6 and rounding eps pi / h are both
            // below 1e-8 for h = 1e-5 (|theta'''| <~ 10^2 here)
            let g = map.theta_gradient(x);
            let t = |dx: f64, dy: f64| map.theta([x[0] + dx, x[1] + dy], AlignedState::Radial);
            let hh = 1e-5;
            let gx = wrap(t(hh, 0.0) - t(-hh, 0.0)) / (2.0 * hh);
            let gy = wrap(t(0.0, hh) - t(0.0, -hh)) / (2.0 * hh);
            fd_grad = fd_grad.max((gx - g[0]).abs().max((gy - g[1]).abs()));
            // five-point Laplacian of theta itself (independent of the
            // derivative formulas): truncation (h^2 / 12) |theta_xxxx +
            // theta_yyyy| <= (h^2 / 6) 6 / d^4 with d >= 0.29 the distance to
            // the inverse point z1 (r_o = 0.97), i.e. <~ 1.4e-4 for h = 1e-3;
            // rounding 4 eps pi / h^2 ~ 3e-9
            let hl = 1e-3;
            let t0 = t(0.0, 0.0);
            let lap = (wrap(t(hl, 0.0) - t0)
                + wrap(t(-hl, 0.0) - t0)
                + wrap(t(0.0, hl) - t0)
                + wrap(t(0.0, -hl) - t0))
                / (hl * hl);
            fd_lap = fd_lap.max(lap.abs());
        }
        assert!(lap_max < 1e-10, "r_o {r_o}: exact laplacian {lap_max:e}");
        assert!(
            fd_grad < 1e-6,
            "r_o {r_o}: gradient vs differences {fd_grad:e}"
        );
        assert!(
            fd_lap < 1e-3,
            "r_o {r_o}: finite-difference laplacian {fd_lap:e}"
        );

        let (mut dn_object, mut dn_wall, mut gmax) = (0.0f64, 0.0f64, 0.0f64);
        let (lw, mut lw_spread, mut lo_spread) = (map.wall_log_modulus(), 0.0f64, 0.0f64);
        for &x in &object {
            let n = [(x[0] - x_o[0]) / A, (x[1] - x_o[1]) / A];
            let g = map.theta_gradient(x);
            gmax = gmax.max(g[0].hypot(g[1]));
            dn_object = dn_object.max((n[0] * g[0] + n[1] * g[1]).abs());
            lo_spread = lo_spread.max((map.log_modulus(x) - A.ln()).abs());
        }
        for &x in &wall {
            let n = [x[0] / R, x[1] / R];
            let g = map.theta_gradient(x);
            dn_wall = dn_wall.max((n[0] * g[0] + n[1] * g[1]).abs());
            lw_spread = lw_spread.max((map.log_modulus(x) - lw).abs());
        }
        println!(
            "r_o {r_o}: z1 {:.6}, max |lap| {lap_max:.1e} (fd {fd_lap:.1e}, grad fd {fd_grad:.1e}), \
             max |dtheta/dn| object {dn_object:.1e} wall {dn_wall:.1e} (|grad| up to {gmax:.2})",
            map.z1
        );
        assert!(dn_object < 1e-10, "r_o {r_o}: object {dn_object:e}");
        assert!(dn_wall < 1e-10, "r_o {r_o}: wall {dn_wall:e}");
        // both walls are level curves of |w|; the object maps to the inner one
        assert!(
            lo_spread < 1e-12 && lw_spread < 1e-12,
            "{lo_spread:e} {lw_spread:e}"
        );
        assert!(lw > A.ln() + 0.1, "the object must map to the inner circle");

        // m_o = +1: theta winds once along the object and along the wall
        for loop_pts in [&object, &wall] {
            let th: Vec<f64> = loop_pts
                .iter()
                .map(|&x| map.theta(x, AlignedState::Radial))
                .collect();
            let turn: f64 = (0..th.len())
                .map(|i| wrap(th[(i + 1) % th.len()] - th[i]))
                .sum();
            assert!(
                (turn - 2.0 * PI).abs() < 1e-9,
                "winding {}",
                turn / (2.0 * PI)
            );
        }
    }
}

#[test]
fn concentric_limit_is_the_radial_director_and_d_is_n_n() {
    let map = MobiusMap::new(A, R, [0.0, 0.0]).unwrap();
    assert_eq!(map.z1, 0.0);
    for (x, y) in [(1.2, 0.3), (-0.4, -1.5), (0.0, 1.9)] {
        let r2 = x * x + y * y;
        let d = map.director_tensor([x, y], AlignedState::Radial);
        let want = [x * x / r2, x * y / r2, y * y / r2];
        for c in 0..3 {
            assert!((d[c] - want[c]).abs() < 1e-14, "{d:?} {want:?}");
        }
        let dc = map.director_tensor([x, y], AlignedState::Circumferential);
        assert!((dc[0] - want[2]).abs() < 1e-14 && (dc[1] + want[1]).abs() < 1e-14);
    }
    // off centre, D = n n with n at the angle theta, for either state
    let map = MobiusMap::new(A, R, [-0.87, 0.0]).unwrap();
    for state in [AlignedState::Radial, AlignedState::Circumferential] {
        for x in [[0.5, 0.2], [-1.95, 0.1], [0.3, -1.2]] {
            let t = map.theta(x, state);
            let d = map.director_tensor(x, state);
            let want = [t.cos().powi(2), t.cos() * t.sin(), t.sin().powi(2)];
            for c in 0..3 {
                assert!((d[c] - want[c]).abs() < 1e-14, "{state:?} {d:?} {want:?}");
            }
        }
    }
}

#[test]
fn every_force_vanishes_at_the_centre() {
    let mut m = model(AlignedState::Radial, Resolution::default());
    let f = m.force(0.0).unwrap();
    let l = f.loads;
    let worst = [l.pressure, l.viscous, l.active, l.total()]
        .iter()
        .flatten()
        .fold(0.0f64, |a, &v| a.max(v.abs()));
    println!("r_o = 0: largest load component {worst:e}, surface parts {f:?}");
    assert!(worst < 1e-10, "{worst:e}");
    for v in [f.pressure, f.viscous, f.active, f.total, f.transverse] {
        assert!(v.abs() < 1e-10, "{f:?}");
    }
    // for scale: the parts are O(10) away from the centre
    assert!(m.force(0.85).unwrap().pressure > 5.0);
}

#[test]
fn circumferential_state_flips_every_force_component() {
    let mut rad = model(AlignedState::Radial, Resolution::default());
    let mut circ = model(AlignedState::Circumferential, Resolution::default());
    for r_o in [0.4, 0.85, 0.9] {
        let (a, b) = (rad.force(r_o).unwrap(), circ.force(r_o).unwrap());
        let pairs = [
            (a.pressure, b.pressure),
            (a.viscous, b.viscous),
            (a.active, b.active),
            (a.total, b.total),
        ];
        for (x, y) in pairs {
            assert!(x.abs() > 1e-3, "{a:?}");
            assert!(
                (x + y).abs() < 1e-9 * (1.0 + x.abs()),
                "r_o {r_o}: {x} vs {y}"
            );
        }
        let la = [a.loads.pressure, a.loads.viscous, a.loads.active];
        let lb = [b.loads.pressure, b.loads.viscous, b.loads.active];
        for (pa, pb) in la.iter().zip(&lb) {
            for c in 0..3 {
                assert!((pa[c] + pb[c]).abs() < 1e-9 * (1.0 + pa[c].abs()));
            }
        }
    }
}

fn print_curve(curve: &[WallForce]) {
    println!("   r_o    pressure   viscous    active     total    mismatch");
    for f in curve {
        println!(
            "{:.3} {:+10.5} {:+9.5} {:+10.5} {:+10.6} {:+9.1e}",
            f.r_o, f.pressure, f.viscous, f.active, f.total, f.surface_mismatch
        );
    }
}

#[test]
fn pressure_nearly_cancels_active_and_the_total_crosses_zero_once() {
    let mut m = model(AlignedState::Radial, Resolution::default());
    let curve = m.force_curve(&offsets()).unwrap();
    print_curve(&curve);
    for f in &curve {
        // pressure pulls toward the wall, the active traction away from it
        assert!(f.pressure > 0.0 && f.active < 0.0, "{f:?}");
        // the two are of the same size: their sum is less than half of
        // either; the viscous part is small
        let sum = (f.pressure + f.active).abs();
        assert!(sum < 0.5 * f.pressure.min(-f.active), "{f:?}");
        assert!(f.viscous.abs() < 0.1 * f.pressure.min(-f.active), "{f:?}");
        // mirror symmetry, and the surface parts add up to the weak total
        assert!(f.transverse.abs() < 1e-10, "{f:?}");
        assert!(f.surface_mismatch.abs() < 1e-3 * f.pressure, "{f:?}");
    }
    let crossings = curve
        .windows(2)
        .filter(|w| w[0].total.signum() != w[1].total.signum())
        .count();
    assert_eq!(crossings, 1);
    assert!(curve[0].total > 0.0 && curve[curve.len() - 1].total < 0.0);
    // near the equilibrium they cancel to within the (small) viscous part
    let eq = m.equilibria(&curve, 1e-9).unwrap();
    assert_eq!(eq.len(), 1);
    let at = m.force(eq[0].r_eq).unwrap();
    println!("at r_eq: {at:?}");
    assert!(
        (at.pressure + at.active).abs() < 0.05 * at.pressure,
        "{at:?}"
    );
}

fn r_eq(state: AlignedState, resolution: Resolution) -> Equilibrium {
    let mut m = model(state, resolution);
    let curve = m.force_curve(&offsets()).unwrap();
    let eq = m.equilibria(&curve, 1e-9).unwrap();
    assert_eq!(eq.len(), 1, "{eq:?}");
    assert!(eq[0].evaluations > 2, "the root was not refined: {eq:?}");
    eq[0]
}

#[test]
fn r_eq_is_converged_near_the_paper_and_stable_only_for_the_radial_state() {
    let coarse = Resolution {
        k: 3,
        n_theta: 24,
        n_r: 3,
        grading: 2.0,
    };
    let fine = Resolution::default();
    let a = r_eq(AlignedState::Radial, coarse);
    let b = r_eq(AlignedState::Radial, fine);
    println!("radial: coarse {a:?}\n        fine   {b:?}");
    let diff = (a.r_eq - b.r_eq).abs();
    println!("r_eq difference between resolutions {diff:.2e}");
    assert!(diff < 5e-5, "not converged to 4 digits: {diff:e}");
    assert!(
        (b.r_eq - PAPER_R_EQ).abs() < 0.003,
        "r_eq {} vs the paper's {PAPER_R_EQ}",
        b.r_eq
    );
    assert!(b.stable && b.slope < 0.0);

    let c = r_eq(AlignedState::Circumferential, fine);
    println!("circumferential: {c:?}");
    assert!((c.r_eq - b.r_eq).abs() < 1e-6, "{c:?}");
    assert!(!c.stable && c.slope > 0.0);
    assert!((c.slope + b.slope).abs() < 1e-6 * b.slope.abs());
}

#[test]
fn bad_offsets_and_parameters_are_errors() {
    let mut m = model(AlignedState::Radial, Resolution::default());
    for r_o in [-0.1, 1.0, 1.5, f64::NAN] {
        assert!(m.force(r_o).is_err(), "{r_o}");
    }
    assert!(MobiusMap::new(1.0, 2.0, [0.0, 1.0]).is_err());
    let bad = AlignedParams {
        container_radius: 0.9,
        ..AlignedParams::default()
    };
    assert!(AlignedModel::new(bad).is_err());
    let bad = AlignedParams {
        resolution: Resolution {
            k: 9,
            ..Resolution::default()
        },
        ..AlignedParams::default()
    };
    assert!(AlignedModel::new(bad).is_err());
}
