//! Stokes solve: closed forms, manufactured solutions, resistance, free body.

use activenem_sim::geometry::Container;
use activenem_sim::mesh::Mesh;
use activenem_sim::stokes::{
    Forcing, LinearSolver, RigidDof, StokesSolver, WallVelocity, resistance_matrix,
};
use std::f64::consts::PI;

#[test]
fn concentric_drag_and_torque() {
    let (a, r) = (1.0f64, 2.0f64);
    let drag = 4.0 * PI / ((r / a).ln() - (r * r - a * a) / (r * r + a * a));
    let torque = 4.0 * PI * a * a * r * r / (r * r - a * a);
    for &(k, nt, nr) in &[(4, 8, 2), (6, 8, 3), (6, 12, 4), (7, 12, 4)] {
        let res =
            resistance_matrix(Container::Circle { r }, a, [0.0, 0.0], k, nt, nr, 1.0).unwrap();
        let m = res.matrix;
        println!(
            "k={k} nt={nt} nr={nr} dofs={} Rxx rel err {:.3e} Ryy {:.3e} Rtt {:.3e} off {:.1e} {:.1e} resid {:.1e}",
            res.n_dofs,
            (m[0][0] - drag).abs() / drag,
            (m[1][1] - drag).abs() / drag,
            (m[2][2] - torque).abs() / torque,
            m[0][1],
            m[0][2],
            res.residual
        );
    }
    let res = resistance_matrix(Container::Circle { r }, a, [0.0, 0.0], 7, 12, 4, 1.0).unwrap();
    let m = res.matrix;
    assert!((m[0][0] - drag).abs() / drag < 1e-10);
    assert!((m[1][1] - drag).abs() / drag < 1e-10);
    assert!((m[2][2] - torque).abs() / torque < 1e-10);
}

fn print_matrix(m: &[[f64; 3]; 3]) {
    for row in m {
        println!("    [{:+.12e} {:+.12e} {:+.12e}]", row[0], row[1], row[2]);
    }
}

/// Cholesky succeeds iff symmetric positive definite.
fn is_pos_def(m: &[[f64; 3]; 3]) -> bool {
    let mut l = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            if i == j {
                let d = m[i][i] - s;
                if d <= 0.0 {
                    return false;
                }
                l[i][i] = d.sqrt();
            } else {
                l[i][j] = (m[i][j] - s) / l[j][j];
            }
        }
    }
    true
}

fn check_resistance(ro: f64, coarse: (usize, usize, usize), fine: (usize, usize, usize), tol: f64) {
    let c = Container::PAPER_CIRCLE;
    let a = resistance_matrix(c, 1.0, [ro, 0.0], coarse.0, coarse.1, coarse.2, 4.0).unwrap();
    let b = resistance_matrix(c, 1.0, [ro, 0.0], fine.0, fine.1, fine.2, 4.0).unwrap();
    println!(
        "r_o = {ro}: coarse (k, n_theta, n_r) = {coarse:?} dofs {} / fine {fine:?} dofs {}",
        a.n_dofs, b.n_dofs
    );
    print_matrix(&b.matrix);
    let scale = (0..3).map(|i| b.matrix[i][i].abs()).fold(0.0, f64::max);
    let mut asym: f64 = 0.0;
    let mut diff: f64 = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            asym = asym.max((b.matrix[i][j] - b.matrix[j][i]).abs() / scale);
            let d = b.matrix[i][i].abs().min(b.matrix[j][j].abs());
            diff = diff.max((b.matrix[i][j] - a.matrix[i][j]).abs() / d);
        }
    }
    println!(
        "    asymmetry {asym:.2e}, relative change under refinement {diff:.2e}, residual {:.1e}",
        b.residual
    );
    assert!(asym < 1e-12, "asymmetry {asym}");
    assert!(is_pos_def(&b.matrix) && is_pos_def(&a.matrix));
    assert!(diff < tol, "r_o={ro}: change {diff}");
    // mirror symmetry about the x axis: no x-y or x-rotation coupling
    assert!(b.matrix[0][1].abs() < 1e-10 * scale && b.matrix[0][2].abs() < 1e-10 * scale);
}

#[test]
fn resistance_matrix_r03() {
    check_resistance(0.3, (4, 24, 6), (5, 24, 6), 1e-7);
}

#[test]
fn resistance_matrix_r0855() {
    check_resistance(0.855, (4, 32, 6), (5, 32, 6), 1e-7);
}

#[test]
fn resistance_matrix_r095() {
    check_resistance(0.95, (4, 32, 6), (5, 32, 6), 1e-5);
}

/// Smooth active forcing: sigma_f = alpha D for D = n n of an angle field,
/// S = n n n n; `odd` makes the angle field odd in y (mirror symmetric).
fn active_forcing(xq: &[f64], odd: bool) -> (Vec<f64>, Vec<f64>) {
    let nq = xq.len() / 2;
    let mut sv = vec![0.0; 5 * nq];
    let mut sf = vec![0.0; 3 * nq];
    for q in 0..nq {
        let (x, y) = (xq[2 * q], xq[2 * q + 1]);
        let th = if odd {
            0.6 * x * y + 0.9 * y
        } else {
            0.6 * x * y + 0.9 * y + 0.4 * x + 0.3
        };
        let (sn, c) = th.sin_cos();
        sv[5 * q..5 * q + 5].copy_from_slice(&[
            c.powi(4),
            c.powi(3) * sn,
            c * c * sn * sn,
            c * sn.powi(3),
            sn.powi(4),
        ]);
        let alpha = -1.5;
        sf[3 * q..3 * q + 3].copy_from_slice(&[alpha * c * c, alpha * c * sn, alpha * sn * sn]);
    }
    (sv, sf)
}

#[test]
fn free_object_force_and_torque_vanish() {
    for c in [
        Container::PAPER_CIRCLE,
        Container::PAPER_ELLIPSE,
        Container::PAPER_SQUARE,
    ] {
        let mesh = Mesh::new(c, 1.0, 4, 24, 4, 2.0).unwrap();
        let mut s = StokesSolver::new(mesh, None, [0.4, -0.3]).unwrap();
        s.set_rigid([RigidDof::Free; 3]);
        solve_active(&mut s, false);
        let l = s.loads();
        let scale = l.active.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let t = l.total();
        println!(
            "{c:?}: U = {:?}, active {:?}, pressure {:?}, viscous {:?}, |total|/scale = {:.2e} {:.2e} {:.2e}, residual {:.1e}",
            s.rigid_velocity(),
            l.active,
            l.pressure,
            l.viscous,
            t[0].abs() / scale,
            t[1].abs() / scale,
            t[2].abs() / scale,
            s.relative_residual()
        );
        assert!(scale > 1e-3);
        assert_eq!(s.ldlt_fallbacks(), 0);
        for v in t {
            assert!(
                v.abs() < 1e-11 * scale,
                "{c:?}: total {t:?} vs scale {scale}"
            );
        }
    }
}

#[test]
fn mirror_symmetric_forcing_gives_no_transverse_motion() {
    let mesh = Mesh::new(Container::PAPER_CIRCLE, 1.0, 4, 24, 4, 2.0).unwrap();
    let mut s = StokesSolver::new(mesh, None, [0.5, 0.0]).unwrap();
    s.set_rigid([RigidDof::Free; 3]);
    solve_active(&mut s, true);
    let u = s.rigid_velocity();
    println!("U = {u:?}");
    assert!(u[0].abs() > 1e-4);
    assert!(
        u[1].abs() < 1e-12 * u[0].abs() && u[2].abs() < 1e-12 * u[0].abs(),
        "{u:?}"
    );
}

#[test]
fn prescribed_and_free_are_consistent() {
    // Solve free, then prescribe the resulting velocities: the holding force
    // must vanish; and a rotating wall drives a concentric object at the
    // wall's rate (rigid rotation is an exact solution).
    let mesh = Mesh::new(Container::PAPER_ELLIPSE, 1.0, 4, 24, 4, 2.0).unwrap();
    let mut s = StokesSolver::new(mesh, None, [0.3, 0.2]).unwrap();
    let (sv, sf) = active_forcing(&s.quadrature_points(), false);
    let f = Forcing {
        beta: 0.8,
        s: Some(&sv),
        sigma_f: Some(&sf),
        body: None,
    };
    s.set_rigid([RigidDof::Free; 3]);
    s.assemble_and_solve(&f).unwrap();
    let u = s.rigid_velocity();
    s.set_rigid(u.map(RigidDof::Prescribed));
    s.assemble_and_solve(&f).unwrap();
    let t = s.loads().total();
    let scale = s.loads().active.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    println!("free U = {u:?}; prescribed at U: total load {t:?} (scale {scale:.3e})");
    for v in t {
        assert!(v.abs() < 1e-9 * scale);
    }
    let mesh = Mesh::new(Container::PAPER_CIRCLE, 1.0, 4, 16, 3, 1.0).unwrap();
    let mut s = StokesSolver::new(mesh, None, [0.0, 0.0]).unwrap();
    s.set_wall_velocity(WallVelocity::Rotation(0.7)).unwrap();
    s.set_rigid([RigidDof::Free; 3]);
    s.assemble_and_solve(&Forcing::default()).unwrap();
    let u = s.rigid_velocity();
    println!("rotating wall: U = {u:?}");
    assert!((u[2] - 0.7).abs() < 1e-10 && u[0].abs() < 1e-10 && u[1].abs() < 1e-10);
}

/// The resistance matrix's diagonal in the ellipse and the rounded square
/// converges under refinement to a k = 6, 64 x 6 reference: its largest
/// relative error falls at every level and ends below 1e-6. Smooth wall
/// (ellipse), or element edges on the rounded square's junction rays
/// (`RayLayout::Aligned`), so every element's map is smooth. Before the
/// aligned layout the rounded square's diagonal changed by 4.4e-3, 2.9e-3
/// and 8.0e-3 between these levels: no convergence.
#[test]
fn ellipse_and_rounded_square_drag_converges() {
    for c in [Container::PAPER_ELLIPSE, Container::PAPER_SQUARE] {
        let x_o = [0.35, 0.25];
        let reference = resistance_matrix(c, 1.0, x_o, 6, 64, 6, 2.0)
            .unwrap()
            .matrix;
        let levels = [(4, 16, 3), (4, 24, 4), (4, 32, 6), (4, 48, 8)];
        let mut errors = Vec::new();
        for &(k, nt, nr) in &levels {
            let mesh = Mesh::new(c, 1.0, k, nt, nr, 2.0).unwrap();
            let pts: Vec<f64> = (0..=8).map(|i| -1.0 + i as f64 / 4.0).collect();
            assert!(mesh.min_jacobian(x_o, &pts) > 0.0);
            let r = resistance_matrix(c, 1.0, x_o, k, nt, nr, 2.0).unwrap();
            let e = (0..3)
                .map(|i| (r.matrix[i][i] - reference[i][i]).abs() / reference[i][i])
                .fold(0.0, f64::max);
            errors.push(e);
            println!(
                "{c:?} k={k} nt={nt} nr={nr} dofs={} Rxx={:.12e} Ryy={:.12e} Rtt={:.12e}",
                r.n_dofs, r.matrix[0][0], r.matrix[1][1], r.matrix[2][2]
            );
        }
        println!("    relative errors against k = 6 on 64 x 6: {errors:?}");
        assert!(errors.windows(2).all(|w| w[1] < w[0]), "{c:?} {errors:?}");
        assert!(*errors.last().unwrap() < 1e-6, "{c:?} {errors:?}");
    }
}

/// Assemble and solve with the active forcing of `active_forcing` at the
/// solver's quadrature points (beta = 0.8).
fn solve_active(s: &mut StokesSolver, odd: bool) {
    let (sv, sf) = active_forcing(&s.quadrature_points(), odd);
    s.assemble_and_solve(&Forcing {
        beta: 0.8,
        s: Some(&sv),
        sigma_f: Some(&sf),
        body: None,
    })
    .unwrap();
}

#[test]
fn moving_object_resolve_is_bitwise_deterministic() {
    // The time-stepper cycle: move, re-assemble in place, refactor, solve.
    // Coming back to the same position with the same data gives the same bits.
    let mesh = Mesh::new(Container::PAPER_ELLIPSE, 1.0, 3, 24, 4, 2.0).unwrap();
    let mut s = StokesSolver::new(mesh, None, [0.2, 0.1]).unwrap();
    s.set_rigid([RigidDof::Free; 3]);
    let solve_at = |s: &mut StokesSolver, x: [f64; 2]| {
        s.set_position(x).unwrap();
        solve_active(s, false);
        let mut g = vec![0.0; 4 * s.n_quadrature()];
        s.fields_at_quadrature(None, None, Some(&mut g));
        (
            s.velocity().to_vec(),
            s.pressure().to_vec(),
            s.rigid_velocity(),
            g,
        )
    };
    let a = solve_at(&mut s, [0.2, 0.1]);
    let b = solve_at(&mut s, [0.5, -0.3]);
    let c = solve_at(&mut s, [0.2, 0.1]);
    assert!(a.2 != b.2);
    assert!(
        a.0.iter()
            .zip(&c.0)
            .all(|(x, y)| x.to_bits() == y.to_bits())
    );
    assert!(
        a.1.iter()
            .zip(&c.1)
            .all(|(x, y)| x.to_bits() == y.to_bits())
    );
    assert!(
        a.3.iter()
            .zip(&c.3)
            .all(|(x, y)| x.to_bits() == y.to_bits())
    );
    assert_eq!(a.2.map(f64::to_bits), c.2.map(f64::to_bits));
    // pressure has zero mean over the object surface (angular average of the
    // r = 0 velocity-node values is a GLL quadrature of it)
    let p = s.pressure_at_velocity_nodes();
    let n_rad = s.mesh().n_rad();
    let obj: f64 =
        (0..s.mesh().n_ang()).map(|a| p[a * n_rad]).sum::<f64>() / s.mesh().n_ang() as f64;
    let pmax = p.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    println!("object-surface mean pressure (trapezoid on nodes) {obj:.2e}, max |p| {pmax:.2e}");
    assert!(obj.abs() < 1e-3 * pmax);
    // the velocity on the object is the rigid motion
    let u = s.velocity();
    let (x, y) = s.node_positions();
    let [ux, uy, om] = c.2;
    for a in 0..s.mesh().n_ang() {
        let g = a * n_rad;
        assert!((u[2 * g] - (ux - om * (y[g] - 0.1))).abs() < 1e-14);
        assert!((u[2 * g + 1] - (uy + om * (x[g] - 0.2))).abs() < 1e-14);
    }
}

#[test]
fn ldlt_and_lu_agree() {
    let mesh = Mesh::new(Container::PAPER_SQUARE, 1.0, 3, 24, 4, 2.0).unwrap();
    let mut s = StokesSolver::new(mesh, None, [0.6, -0.4]).unwrap();
    let (sv, sf) = active_forcing(&s.quadrature_points(), false);
    let f = Forcing {
        beta: 0.8,
        s: Some(&sv),
        sigma_f: Some(&sf),
        body: None,
    };
    s.set_rigid([RigidDof::Free; 3]);
    s.assemble_and_solve(&f).unwrap();
    let a = s.rigid_velocity();
    let ra = s.relative_residual();
    s.set_linear_solver(LinearSolver::Lu);
    s.assemble_and_solve(&f).unwrap();
    let b = s.rigid_velocity();
    println!(
        "LDLT {a:?} (residual {ra:.1e}) / LU {b:?} (residual {:.1e})",
        s.relative_residual()
    );
    assert_eq!(s.ldlt_fallbacks(), 0);
    for i in 0..3 {
        assert!((a[i] - b[i]).abs() < 1e-11 * a.iter().fold(0.0f64, |m, v| m.max(v.abs())));
    }
}

/// Assemble and solve with the bench's forcing (`sample_forcing`, beta 0.5).
fn solve_sampled(s: &mut StokesSolver) {
    let (sv, sf) = activenem_sim::stokes::sample_forcing(s, 1.0);
    s.assemble_and_solve(&Forcing {
        beta: 0.5,
        s: Some(&sv),
        sigma_f: Some(&sf),
        body: None,
    })
    .unwrap();
}

/// The factorization of a nearby matrix (the object 0.02 away, S 1%
/// different) preconditions GMRES to the direct solution: a few
/// iterations, residual below a tolerance of 1e-13 (tighter than the
/// default 1e-10), the unknowns within
/// 1e-11 of a fresh direct solve (relative to their largest) and each part
/// of the loads within 1e-11 of the active part's size (measured 7e-15 and
/// 2e-13), for a free object and for a held one (prescribed rigid
/// motion, rotating wall: the lifted right-hand side). With one iteration
/// allowed GMRES cannot converge and the solver factors afresh, matching
/// the direct solve bit for bit.
#[test]
fn a_reused_factorization_preconditions_gmres_to_the_direct_solution() {
    use activenem_sim::stokes::{Reuse, sample_forcing};
    let mk = |x: [f64; 2], held: bool| {
        let mesh = Mesh::new(Container::PAPER_CIRCLE, 1.0, 3, 24, 4, 2.0).unwrap();
        let mut s = StokesSolver::new(mesh, None, x).unwrap();
        if held {
            // prescribed rigid motion and a rotating wall: both lifted
            s.set_rigid([
                RigidDof::Prescribed(0.01),
                RigidDof::Prescribed(-0.02),
                RigidDof::Prescribed(0.05),
            ]);
            s.set_wall_velocity(WallVelocity::Rotation(0.3)).unwrap();
        }
        s
    };
    let (x0, x1) = ([0.5, 0.2], [0.52, 0.21]);
    for (held, max_iterations, expect_reuse) in
        [(false, 10, true), (false, 1, false), (true, 10, true)]
    {
        let mut s = mk(x0, held);
        s.set_reuse(Some(Reuse {
            max_iterations,
            tol: 1e-13,
            ..Reuse::default()
        }));
        solve_sampled(&mut s);
        assert!(s.refactored());
        assert_eq!(s.preconditioner_age(), Some(0));
        // move and perturb: assemble, and solve without factoring
        s.set_position(x1).unwrap();
        let (sv1, sf1) = sample_forcing(&s, 1.01);
        let forcing = Forcing {
            beta: 0.5,
            s: Some(&sv1),
            sigma_f: Some(&sf1),
            body: None,
        };
        s.assemble(&forcing).unwrap();
        s.solve().unwrap();
        let mut d = mk(x1, held);
        d.assemble_and_solve(&forcing).unwrap();
        let (x, xd) = (s.solution(), d.solution());
        let big = xd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let diff = x
            .iter()
            .zip(xd)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
            / big;
        // each part of the loads (a free object's total is zero)
        let (ls, ld) = (s.loads(), d.loads());
        let mut fdiff = 0.0f64;
        for (a, b) in [
            (ls.pressure, ld.pressure),
            (ls.viscous, ld.viscous),
            (ls.active, ld.active),
            (ls.total(), ld.total()),
        ] {
            let scale = ld.active.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for r in 0..3 {
                fdiff = fdiff.max((a[r] - b[r]).abs() / scale);
            }
        }
        println!(
            "held {held}, max_iterations {max_iterations}: refactored {}, {} iterations, residual {:.2e}, diff {diff:.2e}, loads diff {fdiff:.2e}",
            s.refactored(),
            s.last_iterations(),
            s.relative_residual()
        );
        if expect_reuse {
            assert!(!s.refactored());
            assert_eq!(s.preconditioner_age(), Some(1));
            assert!((1..=10).contains(&s.last_iterations()));
            assert!(s.relative_residual() <= 1e-13);
            assert!(
                diff < 1e-11,
                "GMRES differs from the direct solve by {diff:.2e}"
            );
            assert!(fdiff < 1e-11, "the loads differ by {fdiff:.2e}");
        } else {
            assert!(s.refactored());
            assert_eq!(s.last_iterations(), 0);
            assert_eq!(x, xd, "a fresh factorization is the direct solve");
        }
    }
}

/// The LDL^T solve alone reaches a relative residual far below the 1e-12
/// above which the solver refines (measured 5e-15 to 2e-14 at k = 2..4):
/// why one refinement step is not taken by default.
#[test]
fn the_ldlt_solve_needs_no_refinement() {
    for (k, nt, nr) in [(2, 64, 8), (3, 24, 4), (4, 24, 4)] {
        let mesh = Mesh::new(Container::PAPER_CIRCLE, 1.0, k, nt, nr, 2.0).unwrap();
        let mut s = StokesSolver::new(mesh, None, [0.5, 0.2]).unwrap();
        s.set_refinement_steps(0);
        solve_sampled(&mut s);
        println!(
            "k = {k}, {nt} x {nr}: residual {:.2e}",
            s.relative_residual()
        );
        assert!(
            s.relative_residual() < 1e-13,
            "k = {k}: {:e}",
            s.relative_residual()
        );
        assert_eq!(s.ldlt_fallbacks(), 0);
    }
}

/// In the rounded square (elements of unequal angle, `RayLayout::Aligned`)
/// the pressure still has zero mean over the object's surface: the GLL
/// quadrature of the nodal pressure on the object, each element weighted
/// by its `d phi / d eta`, is exact for the degree k - 1 pressure.
#[test]
fn the_pressure_mean_is_zero_on_the_object_with_aligned_rays() {
    let mesh = Mesh::new(Container::PAPER_SQUARE, 1.0, 3, 20, 3, 2.0).unwrap();
    let x_o = [0.4, -0.3];
    let mut s = StokesSolver::new(mesh, None, x_o).unwrap();
    s.set_rigid([RigidDof::Free; 3]);
    solve_active(&mut s, true);
    let p = s.pressure_at_velocity_nodes();
    let m = s.mesh();
    let (_, w) = activenem_sim::fem::gauss_lobatto(m.k);
    let n_rad = m.n_rad();
    let mut mean = 0.0;
    for et in 0..m.n_theta {
        let width = m.angle_at(x_o, et, 0.0).1;
        for (j, wj) in w.iter().enumerate() {
            let a = (et * m.k + j) % m.n_ang();
            mean += wj * width * p[a * n_rad];
        }
    }
    mean /= 2.0 * PI;
    let pmax = p.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    println!("object-surface mean pressure {mean:.2e}, max |p| {pmax:.2e}");
    assert!(pmax > 1e-3);
    assert!(mean.abs() < 1e-12 * pmax, "{mean:e}");
}

/// Rays clustered toward the far side change the discretisation, not the
/// problem: the resistance matrix on clustered meshes (strength 0.6, the
/// chaotic scenes' layout) converges to the one on uniform rays (k = 6 on
/// 64 x 6), in the circle and the ellipse, and near the wall (gap 0.05).
#[test]
fn clustered_rays_drag_converges_to_the_uniform_one() {
    use activenem_sim::stokes::resistance_on;
    for (c, x_o) in [
        (Container::PAPER_CIRCLE, [0.95, 0.0]),
        (Container::PAPER_CIRCLE, [0.3, -0.4]),
        (Container::PAPER_ELLIPSE, [0.35, 0.25]),
    ] {
        let reference = resistance_matrix(c, 1.0, x_o, 6, 64, 6, 2.0)
            .unwrap()
            .matrix;
        let mut errors = Vec::new();
        for (k, nt, nr) in [(4, 16, 3), (4, 24, 4), (4, 32, 6), (4, 48, 8)] {
            let mesh = Mesh::new(c, 1.0, k, nt, nr, 2.0)
                .unwrap()
                .with_ray_clustering(0.6)
                .unwrap();
            let r = resistance_on(mesh, x_o).unwrap();
            let e = (0..3)
                .map(|i| (r.matrix[i][i] - reference[i][i]).abs() / reference[i][i])
                .fold(0.0, f64::max);
            errors.push(e);
        }
        println!("{c:?} at {x_o:?}: relative errors against uniform k = 6 on 64 x 6: {errors:?}");
        assert!(errors.windows(2).all(|w| w[1] < w[0]), "{c:?} {errors:?}");
        assert!(*errors.last().unwrap() < 1e-5, "{c:?} {errors:?}");
    }
}

/// The lubrication layer near contact: at a gap of 2e-4 the normal
/// resistance needs rays a few hundredths of a radian apart at the
/// contact point. With the chaotic scenes' far-side clustering alone, 24
/// rays give less than a tenth of it; with the contact clustering (weight
/// 0.3) the error is below 5% at 24 rays and falls with more rays, toward
/// k = 4 on 64 rays with weight 0.5 (1.333205e7, the same to 7 digits on
/// 96 rays and at k = 5).
#[test]
fn contact_clustering_resolves_the_lubrication_layer() {
    use activenem_sim::stokes::resistance_on;
    let c = Container::PAPER_CIRCLE;
    let x_o = [0.9998, 0.0];
    let mesh = |k, nt, far, contact| {
        Mesh::new(c, 1.0, k, nt, 8, 1.0)
            .unwrap()
            .with_ray_clustering(far)
            .unwrap()
            .with_contact_clustering(contact)
            .unwrap()
    };
    let reference = resistance_on(mesh(4, 64, 0.6, 0.5), x_o).unwrap().matrix[0][0];
    let far_only = resistance_on(mesh(3, 24, 0.6, 0.0), x_o).unwrap().matrix[0][0];
    let errors: Vec<f64> = [24, 32, 48]
        .iter()
        .map(|&nt| {
            let r = resistance_on(mesh(3, nt, 0.6, 0.3), x_o).unwrap().matrix[0][0];
            (r - reference).abs() / reference
        })
        .collect();
    println!(
        "R_xx at gap 2e-4: reference {reference:.6e}; far-side clustering alone on 24 rays {far_only:.4e}; with contact clustering, relative errors on 24, 32, 48 rays {errors:?}"
    );
    assert!((reference - 1.333205e7).abs() < 1e-6 * reference);
    assert!(far_only < 0.1 * reference);
    assert!(errors[0] < 0.05, "{errors:?}");
    assert!(errors.windows(2).all(|w| w[1] < w[0]), "{errors:?}");
}

/// Circular Couette flow: the object turns at `Omega` inside a fixed
/// concentric wall, `u_theta = A r + B / r` with `B = 4 Omega / 3` for
/// `a = 1`, `R = 2`, constant pressure. The traction on the object is
/// `(-p I + 2E) . n = -2B / a^2 e_theta = -(8/3) Omega e_theta` at every
/// surface node. The largest error falls from 1.0e-2 (k = 3, 12 x 2) to
/// 4.1e-4 (k = 4, 16 x 3) and 7.8e-7 (k = 6, 16 x 4).
#[test]
fn surface_tractions_match_couette_flow() {
    let omega = 0.7;
    let exact = -8.0 / 3.0 * omega;
    let mut errors = Vec::new();
    for &(k, nt, nr) in &[(3, 12, 2), (4, 16, 3), (6, 16, 4)] {
        let mesh = Mesh::new(Container::PAPER_CIRCLE, 1.0, k, nt, nr, 1.0).unwrap();
        let mut s = StokesSolver::new(mesh, None, [0.0, 0.0]).unwrap();
        s.set_rigid([
            RigidDof::Prescribed(0.0),
            RigidDof::Prescribed(0.0),
            RigidDof::Prescribed(omega),
        ]);
        s.assemble_and_solve(&Forcing::default()).unwrap();
        let t = s.surface_tractions();
        let (x, y) = s.node_positions();
        let lp = s.mesh().object_loop();
        assert_eq!(t.len(), 2 * lp.len());
        let mut err = 0.0f64;
        for (a, &g) in lp.iter().enumerate() {
            let (px, py) = (x[g as usize], y[g as usize]);
            let r = px.hypot(py);
            let (er, eth) = ([px / r, py / r], [-py / r, px / r]);
            let tn = t[2 * a] * er[0] + t[2 * a + 1] * er[1];
            let tt = t[2 * a] * eth[0] + t[2 * a + 1] * eth[1];
            err = err.max(tn.abs()).max((tt - exact).abs());
        }
        println!("k={k} {nt}x{nr}: max traction error {err:.3e} (exact t_theta {exact:.6})");
        errors.push(err);
    }
    assert!(errors.windows(2).all(|w| w[1] < w[0]), "{errors:?}");
    assert!(errors[2] < 2e-6, "{errors:?}");
}

/// With an active forcing (`beta = 0`, `sigma_f = alpha n n` of a smooth
/// angle field) and the free object off centre, the hydrodynamic and active
/// tractions integrated over the surface (Gauss-Lobatto along each element
/// edge) add up to no force and no torque: 4.8e-4, 5.0e-5 and 2.2e-6 of the
/// active traction's scale at the three levels. The weak-form split of
/// `ObjectLoads` is not this surface split: its pressure and viscous
/// parts also hold the ring elements' volume integral of `div sigma_f`,
/// so they differ from the surface integral by an amount that shrinks with
/// the ring's thickness (9.5e-3, 5.6e-3, 3.7e-3 of the scale here), while
/// the surface integral itself settles (F_x 0.79463, 0.79279, 0.79273).
#[test]
fn surface_tractions_add_up_to_the_loads() {
    let mut diffs = Vec::new();
    for &(k, nt, nr) in &[(3, 24, 4), (4, 32, 5), (5, 48, 6)] {
        let mesh = Mesh::new(Container::PAPER_CIRCLE, 1.0, k, nt, nr, 2.0).unwrap();
        let x_o = [0.5, -0.2];
        let mut s = StokesSolver::new(mesh, None, x_o).unwrap();
        s.set_rigid([RigidDof::Free; 3]);
        let (_, sf) = active_forcing(&s.quadrature_points(), false);
        s.assemble_and_solve(&Forcing {
            beta: 0.0,
            s: None,
            sigma_f: Some(&sf),
            body: None,
        })
        .unwrap();
        let t = s.surface_tractions();
        let (x, y) = s.node_positions();
        let lp = s.mesh().object_loop();
        let pts: Vec<f64> = lp
            .iter()
            .flat_map(|&g| [x[g as usize], y[g as usize]])
            .collect();
        let (_, sa) = active_forcing(&pts, false);
        let (_, w) = activenem_ground::element::gauss_lobatto(k);
        let n_ang = lp.len();
        // [hydrodynamic F_x, F_y, T; total F_x, F_y, T; |active| scale]
        let mut hyd = [0.0f64; 3];
        let mut tot = [0.0f64; 3];
        let mut scale = 0.0f64;
        for et in 0..nt {
            for (j, &wj) in w.iter().enumerate() {
                let a = (et * k + j) % n_ang;
                let eta = activenem_ground::element::gauss_lobatto(k).0[j];
                let m = s.mesh().map(x_o, et * nr, -1.0, eta);
                let ds = wj * m.jac[0][1].hypot(m.jac[1][1]);
                let (dx, dy) = (m.x[0] - x_o[0], m.x[1] - x_o[1]);
                let r = dx.hypot(dy);
                let n = [dx / r, dy / r];
                let sg = &sa[3 * a..3 * a + 3];
                let ta = [sg[0] * n[0] + sg[1] * n[1], sg[1] * n[0] + sg[2] * n[1]];
                let th = [t[2 * a], t[2 * a + 1]];
                for (acc, tr) in [(&mut hyd, th), (&mut tot, [th[0] + ta[0], th[1] + ta[1]])] {
                    acc[0] += ds * tr[0];
                    acc[1] += ds * tr[1];
                    acc[2] += ds * (dx * tr[1] - dy * tr[0]);
                }
                scale = scale.max(ds * ta[0].hypot(ta[1]) * nt as f64);
            }
        }
        let l = s.loads();
        let weak: [f64; 3] = std::array::from_fn(|i| l.pressure[i] + l.viscous[i]);
        let d = tot.iter().fold(0.0f64, |m, v| m.max(v.abs())) / scale;
        let split = (0..3).fold(0.0f64, |m, i| m.max((hyd[i] - weak[i]).abs())) / scale;
        println!(
            "k={k} {nt}x{nr}: surface {hyd:?} vs weak form {weak:?}; free-body total {tot:?}; scale {scale:.3}; free-body {d:.2e}, split {split:.2e}"
        );
        diffs.push(d);
    }
    assert!(diffs.windows(2).all(|w| w[1] < w[0]), "{diffs:?}");
    assert!(diffs[2] < 5e-6, "{diffs:?}");
}
