//! The coupled D + Stokes stepper on exact solutions and symmetries.

use activenem_sim::closure::homogeneous::equilibrium;
use activenem_sim::geometry::Container;
use activenem_sim::mesh::Mesh;
use activenem_sim::nematic::{InitialField, initial_d};
use activenem_sim::step::{SolverParams, StepParams, Stepper};
use activenem_sim::stokes::{RigidDof, WallVelocity};

fn stepper(
    x_o: [f64; 2],
    field: InitialField,
    lam1: f64,
    dt: f64,
    rigid: [RigidDof; 3],
) -> Stepper {
    let mesh = Mesh::new(Container::Circle { r: 2.0 }, 1.0, 3, 16, 3, 1.5).unwrap();
    let (x, y) = mesh.node_positions(x_o);
    let n = x.len();
    let mut d = vec![0.0; 2 * n];
    let (d11, d12) = d.split_at_mut(n);
    initial_d(field, lam1, 0.0, 0, &x, &y, x_o, 1.0, d11, d12);
    Stepper::new(mesh, x_o, d, dt, rigid, 1e-3, &SolverParams::default()).unwrap()
}

fn params(alpha: f64, zeta: f64) -> StepParams {
    StepParams {
        alpha,
        beta: 0.5,
        zeta,
        d_t: 0.01,
        d_r: 0.02,
    }
}

fn lam1_nodes(s: &Stepper) -> Vec<f64> {
    let n = s.n_nodes();
    (0..n)
        .map(|i| 0.5 - (s.state.d[i] - 0.5).hypot(s.state.d[n + i]))
        .collect()
}

/// alpha = 0 and a uniform D: no flow, and lam1 relaxes to the homogeneous
/// equilibrium lam1*(zeta) of the closure module.
#[test]
fn uniform_d_without_activity_relaxes_to_the_homogeneous_equilibrium() {
    let zeta = 0.7;
    let star = equilibrium(zeta, 0.02).unwrap().lam1_star;
    let mut s = stepper(
        [0.2, 0.1],
        InitialField::Uniform(0.4),
        0.3,
        0.05,
        [RigidDof::Free; 3],
    );
    let p = params(0.0, zeta);
    for _ in 0..400 {
        let f = s.solve_flow(&p).unwrap();
        assert!(f.u[0].abs() + f.u[1].abs() < 1e-12, "{:?}", f.u);
        s.advance(&p, p.d_t).unwrap();
    }
    for l in lam1_nodes(&s) {
        assert!((l - star).abs() < 2e-6, "lam1 {l} vs lam1* {star}");
    }
    // the director did not turn
    let n = s.n_nodes();
    let angle = 0.5 * (2.0 * s.state.d[n]).atan2(2.0 * s.state.d[0] - 1.0);
    assert!((angle - 0.4).abs() < 1e-10, "{angle}");
}

/// A uniform D in solid-body rotation (object and container rotating
/// together at Omega) rotates rigidly at Omega, with second-order error in
/// dt (measured at t = 2 for dt = 0.02, 0.01, 0.005).
#[test]
fn uniform_d_in_solid_body_rotation_rotates_at_the_flow_rate() {
    let omega = 0.2;
    let zeta = 0.7;
    let star = equilibrium(zeta, 0.02).unwrap().lam1_star;
    let rigid = [
        RigidDof::Prescribed(0.0),
        RigidDof::Prescribed(0.0),
        RigidDof::Prescribed(omega),
    ];
    let p = params(0.0, zeta);
    let max_err = |dt: f64| {
        let mut s = stepper([0.0, 0.0], InitialField::Uniform(0.0), star, dt, rigid);
        s.stokes
            .set_wall_velocity(WallVelocity::Rotation(omega))
            .unwrap();
        let steps = (2.0 / dt).round() as usize;
        for _ in 0..steps {
            s.advance(&p, p.d_t).unwrap();
        }
        let t = steps as f64 * dt;
        let n = s.n_nodes();
        (0..n)
            .map(|i| {
                let angle = 0.5 * (2.0 * s.state.d[n + i]).atan2(2.0 * s.state.d[i] - 1.0);
                (angle - omega * t).abs()
            })
            .fold(0.0, f64::max)
    };
    // error = spatial floor (the Q_k velocity is not exactly rigid on curved
    // elements) + C dt^2: differences of successive errors fall fourfold.
    let (e1, e2, e3) = (max_err(0.02), max_err(0.01), max_err(0.005));
    let order = ((e1 - e2) / (e2 - e3)).log2();
    eprintln!("rotation angle error at t = 2: {e1:.3e}, {e2:.3e}, {e3:.3e}; order {order:.2}");
    assert!((order - 2.0).abs() < 0.3, "temporal order {order}");
    assert!(e3 < 1e-5, "{e3}");
}

/// An object at the centre with a radial m_o = +1 start stays at the centre
/// for alpha > 0 (mirror symmetry in every direction).
#[test]
fn centred_radial_start_keeps_the_object_at_the_centre() {
    let mut s = stepper(
        [0.0, 0.0],
        InitialField::Radial,
        0.3,
        0.02,
        [RigidDof::Free; 3],
    );
    let p = params(5.0, 0.7);
    let mut umax: f64 = 0.0;
    for _ in 0..100 {
        let f = s.solve_flow(&p).unwrap();
        umax = umax.max(f.u[0].hypot(f.u[1]));
        s.advance(&p, p.d_t).unwrap();
    }
    let r = s.state.x_o[0].hypot(s.state.x_o[1]);
    assert!(r < 1e-12, "drifted to r = {r}, max |U| = {umax}");
}

/// Free off-centre radial start: the object moves (the fixed-point
/// approach starts), the forces balance and lam1 stays physical. The
/// balance holds to the Stokes solve's tolerance: the time stepper's GMRES
/// stops at the relative residual 1e-8 (`Reuse::default`), and the net
/// force reaches 7.2e-9 of the active scale here (1e-10 with GMRES to
/// 1e-10; a direct solve balances to round-off, test
/// `free_object_force_and_torque_vanish`).
#[test]
fn off_centre_radial_start_moves_the_free_object() {
    let mut s = stepper(
        [-0.3, 0.0],
        InitialField::Radial,
        0.1,
        0.02,
        [RigidDof::Free; 3],
    );
    let p = params(5.0, 0.7);
    let t0 = std::time::Instant::now();
    let steps = 100;
    let mut last = None;
    for _ in 0..steps {
        let f = s.solve_flow(&p).unwrap();
        let tot = f.loads.total();
        let scale = f.loads.active[0]
            .abs()
            .max(f.loads.active[1].abs())
            .max(1.0);
        assert!(
            tot[0].abs() < 1e-7 * scale && tot[1].abs() < 1e-7 * scale,
            "{tot:?}"
        );
        assert!(f.lam1_min >= 0.0 && f.lam1_max <= 0.5);
        last = Some(f);
        s.advance(&p, p.d_t).unwrap();
    }
    eprintln!(
        "{} nodes: {:.2} ms/step; U = {:?}, x_o = {:?}",
        s.n_nodes(),
        t0.elapsed().as_secs_f64() * 1e3 / steps as f64,
        last.unwrap().u,
        s.state.x_o
    );
    // mirror symmetry about the x axis: no transverse motion
    assert!(s.state.x_o[1].abs() < 1e-12, "{:?}", s.state.x_o);
    assert!(last.unwrap().u[0].abs() > 1e-6, "the object should move");
}

/// `initial.noise`: the director angle moves by at most the amplitude (here
/// 0.01 rad on a uniform director at angle 0.3), and not everywhere by the
/// same amount; lam1 is untouched.
#[test]
fn initial_noise_perturbs_the_angle_by_at_most_its_amplitude() {
    let mesh = Mesh::new(Container::Circle { r: 2.0 }, 1.0, 3, 16, 3, 1.5).unwrap();
    let x_o = [0.5, 0.0];
    let (x, y) = mesh.node_positions(x_o);
    let n = x.len();
    let field = InitialField::Uniform(0.3);
    let (mut a11, mut a12) = (vec![0.0; n], vec![0.0; n]);
    initial_d(field, 0.2, 0.0, 7, &x, &y, x_o, 1.0, &mut a11, &mut a12);
    assert!(
        a12.iter().all(|&v| (v - a12[0]).abs() < 1e-15),
        "noise 0 is uniform"
    );
    let (mut b11, mut b12) = (vec![0.0; n], vec![0.0; n]);
    initial_d(field, 0.2, 0.01, 7, &x, &y, x_o, 1.0, &mut b11, &mut b12);
    let angles: Vec<f64> = (0..n)
        .map(|i| 0.5 * b12[i].atan2(b11[i] - 0.5) - 0.3)
        .collect();
    let max = angles.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let min = angles.iter().fold(f64::INFINITY, |m, v| m.min(v.abs()));
    println!("angle perturbation in [{min:.2e}, {max:.2e}]");
    assert!(max <= 0.01 + 1e-12 && max > 1e-3, "max {max}");
    assert!(max - min > 1e-3, "not a uniform rotation");
    // lam1 is untouched
    for i in 0..n {
        let l = 0.5 - (b11[i] - 0.5).hypot(b12[i]);
        assert!((l - 0.2).abs() < 1e-12);
    }
}

/// A D the closure rejects at a quadrature point (one node with lam1 =
/// -0.5 in a uniform lam1 = 0.4 field) is reported with where the point is:
/// next to the bad node, at a point where the interpolated lam1 is indeed
/// negative.
/// The closure at every quadrature point of `mesh` at `x_o` (`nq` Gauss
/// points per direction) for nodal `d11`, `d12`: the result, the fields and
/// the geometry records (positions of the points).
fn closure_on(
    mesh: &Mesh,
    x_o: [f64; 2],
    nq: usize,
    d11: &[f64],
    d12: &[f64],
    dips: activenem_sim::nematic::Dips,
) -> (
    Result<(), activenem_sim::nematic::ClosureAtPoint>,
    activenem_sim::nematic::QuadFields,
    Vec<f64>,
) {
    use activenem_sim::closure::Bingham;
    use activenem_sim::nematic::{DOperator, QuadFields, QuadGeometry, closure_at_quadrature};
    let op = DOperator::new(mesh, nq).unwrap();
    let mut geom = QuadGeometry::new(mesh, nq);
    geom.update(mesh, x_o);
    let mut fields = QuadFields::new(mesh.n_elements() * nq * nq, 1.0);
    let r = closure_at_quadrature(
        &Bingham::default(),
        &op.tab,
        &geom.records,
        &op.elements,
        d11,
        d12,
        dips,
        &mut fields,
    );
    (r, fields, geom.records)
}

#[test]
fn a_closure_failure_says_where_the_quadrature_point_is() {
    use activenem_sim::closure::ClosureError;
    let mesh = Mesh::new(Container::Circle { r: 2.0 }, 1.0, 3, 16, 3, 1.5).unwrap();
    let x_o = [0.3, 0.1];
    let (x, y) = mesh.node_positions(x_o);
    let n = x.len();
    let (mut d11, d12) = (vec![0.6; n], vec![0.0; n]);
    let bad = n / 2 + 4;
    d11[bad] = 1.5;
    let (r, _, _) = closure_on(
        &mesh,
        x_o,
        6,
        &d11,
        &d12,
        activenem_sim::nematic::Dips::Project,
    );
    let err = r.unwrap_err();
    let dist = (err.x - x[bad]).hypot(err.y - y[bad]);
    println!(
        "{err}; {dist:.3} from the bad node at ({:.3}, {:.3})",
        x[bad], y[bad]
    );
    assert!(
        matches!(err.error, ClosureError::NegativeLam1 { .. }),
        "{err}"
    );
    // elements here are at most 0.8 by 0.4: the point is in one touching the node
    assert!(dist < 0.9, "reported {dist} from the bad node");
    assert!(err.to_string().contains("at (x, y) = ("), "{err}");
}

/// An interpolant's dip between physical nodes (`Dips`): a smooth D whose
/// lam1 = 0.1 (x - 0.1)^2 touches 0 along a line, with a director that turns
/// across it, has every node physical and quadrature points a hair below
/// lam1 = 0. `Dips::Stop` rejects such a point, `Dips::Project` evaluates
/// the closure at lam1 = 0 there. The dip is an interpolation error: it is
/// never deeper than the interpolant's largest error against the exact D at
/// the quadrature points, and that error falls at the interpolation order
/// (k = 3: h^4; asserted: at least 10x per halving of h), so the projection
/// vanishes under refinement.
#[test]
fn dips_shrink_under_refinement() {
    use activenem_sim::fem::GEOM_STRIDE;
    use activenem_sim::nematic::Dips;
    let field = |x: f64, y: f64| {
        let lam1 = 0.1 * (x - 0.1) * (x - 0.1);
        let psi = 1.3 * x + 0.7 * y;
        let r = 0.5 - lam1;
        (0.5 + r * (2.0 * psi).cos(), r * (2.0 * psi).sin())
    };
    let x_o = [0.3, 0.1];
    let nq = 6;
    let (mut dips, mut errors) = (Vec::new(), Vec::new());
    for (nt, nr) in [(16, 3), (32, 6), (64, 12)] {
        let mesh = Mesh::new(Container::Circle { r: 2.0 }, 1.0, 3, nt, nr, 1.0).unwrap();
        let (x, y) = mesh.node_positions(x_o);
        let (d11, d12): (Vec<f64>, Vec<f64>) = x.iter().zip(&y).map(|(&x, &y)| field(x, y)).unzip();
        assert!(
            d11.iter()
                .zip(&d12)
                .all(|(a, b)| 0.5 - (a - 0.5).hypot(*b) >= -1e-15)
        );
        let (ok, f, records) = closure_on(&mesh, x_o, nq, &d11, &d12, Dips::Project);
        ok.unwrap();
        let dip = f.lam1.iter().copied().fold(f64::INFINITY, f64::min);
        let below = f.lam1.iter().filter(|&&l| l < -1e-13).count();
        let error = (0..f.lam1.len())
            .map(|q| {
                let g = &records[q * GEOM_STRIDE..];
                let (e11, e12) = field(g[0], g[1]);
                (f.d[2 * q] - e11).hypot(f.d[2 * q + 1] - e12)
            })
            .fold(0.0, f64::max);
        println!(
            "{nt} x {nr}: deepest dip {dip:.3e} ({below} points below 0), interpolation error {error:.3e}"
        );
        assert!(dip < -1e-13, "the field dips between nodes at {nt} x {nr}");
        assert!(
            -dip <= error,
            "a dip {dip} deeper than the interpolation error {error}"
        );
        let (stop, _, _) = closure_on(&mesh, x_o, nq, &d11, &d12, Dips::Stop);
        assert!(stop.is_err(), "Dips::Stop rejects the dip");
        dips.push(-dip);
        errors.push(error);
    }
    assert!(
        errors.windows(2).all(|w| w[1] < w[0] / 10.0),
        "interpolation errors {errors:?} do not fall at the interpolation order"
    );
    assert!(dips.windows(2).all(|w| w[1] < w[0]), "dips {dips:?}");
}

/// D carried from a recorded mesh onto another (`initial.from` at another
/// resolution): a smooth physical field sampled on meshes of k = 3 and
/// 8 x 2, 16 x 4, 32 x 8 elements and carried onto a fixed k = 4, 20 x 3
/// mesh has its error fall near the interpolant's order h^(k+1) = h^4
/// (largest errors 0.17, 1.4e-2, 1.2e-3: rates 3.6 and 3.6); on the same
/// mesh the values are copied exactly. The object is off centre in a
/// circle.
#[test]
fn recorded_d_carries_onto_another_mesh_at_the_interpolants_order() {
    use activenem_sim::geometry::Container;
    use activenem_sim::mesh::Mesh;
    use activenem_sim::nematic::{RecordedD, transfer_d};
    let x_o = [0.35, -0.2];
    // D = lam2 n n + lam1 (I - n n), theta and lam1 smooth
    let field = |x: f64, y: f64| {
        let th = 0.8 * x - 0.5 * y * y + 0.3 * (2.0 * y).sin();
        let l1 = 0.2 + 0.1 * (x * y).cos();
        let (s, c) = th.sin_cos();
        ((1.0 - l1) * c * c + l1 * s * s, (1.0 - 2.0 * l1) * c * s)
    };
    let target = Mesh::new(Container::PAPER_CIRCLE, 1.0, 4, 20, 3, 1.0).unwrap();
    let (tx, ty) = target.node_positions(x_o);
    let mut errors = Vec::new();
    for (nt, nr) in [(8, 2), (16, 4), (32, 8)] {
        let src = Mesh::new(Container::PAPER_CIRCLE, 1.0, 3, nt, nr, 1.0).unwrap();
        let (x, y) = src.node_positions(x_o);
        let (d11, d12): (Vec<f64>, Vec<f64>) = x.iter().zip(&y).map(|(&a, &b)| field(a, b)).unzip();
        let rec = RecordedD {
            mesh: src,
            x_o,
            d11,
            d12,
        };
        let n = target.n_nodes();
        let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
        let projected = transfer_d(&rec, &target, &mut a, &mut b).unwrap();
        assert_eq!(projected, 0);
        let err = (0..n).fold(0.0f64, |m, g| {
            let (w11, w12) = field(tx[g], ty[g]);
            m.max((a[g] - w11).abs()).max((b[g] - w12).abs())
        });
        errors.push(err);
    }
    let rates: Vec<f64> = errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    println!("errors {errors:?}, rates {rates:?}");
    assert!(rates.iter().all(|&r| r > 3.5), "{errors:?} {rates:?}");
    // the same mesh: a copy
    let (x, y) = target.node_positions(x_o);
    let (d11, d12): (Vec<f64>, Vec<f64>) = x.iter().zip(&y).map(|(&a, &b)| field(a, b)).unzip();
    let rec = RecordedD {
        mesh: target.clone(),
        x_o,
        d11: d11.clone(),
        d12: d12.clone(),
    };
    let n = target.n_nodes();
    let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
    transfer_d(&rec, &target, &mut a, &mut b).unwrap();
    assert_eq!((a, b), (d11, d12));
}
