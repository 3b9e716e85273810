//! The O-grid: numbering, exact map, mesh velocity, positive Jacobians.

use activenem_sim::fem::gauss_legendre;
use activenem_sim::geometry::Container;
use activenem_sim::mesh::{Mesh, graded_edges};
use std::f64::consts::PI;

#[test]
fn numbering_contract() {
    let m = Mesh::new(Container::PAPER_CIRCLE, 1.0, 3, 8, 4, 2.0).unwrap();
    assert_eq!(m.n_ang(), 24);
    assert_eq!(m.n_rad(), 13);
    let conn = m.element_connectivity();
    assert_eq!(conn.len(), 32 * 16);
    // element e_theta = 2, e_r = 1, local (i, j) = (1, 2) -> a = 8, r = 4
    let e = 2 * 4 + 1;
    assert_eq!(conn[e * 16 + 2 * 4 + 1], (8 * 13 + 4) as u32);
    // periodic: last angular element wraps to a = 0
    let e = 7 * 4;
    assert_eq!(conn[e * 16 + 3 * 4], 0);
    let obj = m.object_loop();
    let wall = m.wall_loop();
    let (x, y) = m.node_positions([0.3, -0.2]);
    for (a, (&o, &w)) in obj.iter().zip(&wall).enumerate() {
        let phi = (y[o as usize] + 0.2)
            .atan2(x[o as usize] - 0.3)
            .rem_euclid(2.0 * PI);
        let want = m.node_angle(a);
        assert!((phi - want).abs() < 1e-12 || (phi - want).abs() > 2.0 * PI - 1e-12);
        assert!(((x[o as usize] - 0.3).hypot(y[o as usize] + 0.2) - 1.0).abs() < 1e-14);
        assert!(
            Container::PAPER_CIRCLE
                .signed_distance([x[w as usize], y[w as usize]])
                .abs()
                < 1e-14
        );
    }
    assert_eq!(m.node_angle(0), 0.0);
    // each node's position agrees with the element map at GLL points
    let gll = m.gll.clone();
    for e in [0, 5, 31] {
        for j in 0..=3 {
            for i in 0..=3 {
                let g = conn[e * 16 + j * 4 + i] as usize;
                let mp = m.map([0.3, -0.2], e, gll[i], gll[j]);
                assert!((mp.x[0] - x[g]).abs() < 1e-13 && (mp.x[1] - y[g]).abs() < 1e-13);
            }
        }
    }
}

/// The solver's mesh and the recorded topology number nodes the same way
/// (every recording depends on it): for each layout and several
/// resolutions, the element connectivity and both loops agree.
#[test]
fn the_solver_mesh_and_the_recorded_topology_agree() {
    use activenem_schemas::mesh::MeshTopology;
    for c in [
        Container::PAPER_CIRCLE,
        Container::PAPER_ELLIPSE,
        Container::PAPER_SQUARE,
    ] {
        for (k, nt, nr) in [(2, 4, 1), (3, 24, 4), (4, 20, 3), (6, 12, 2)] {
            let m = Mesh::new(c, 1.0, k, nt, nr, 2.0).unwrap();
            let t = MeshTopology::o_grid(k as u32, nt as u32, nr as u32);
            assert_eq!(m.element_connectivity(), t.elements, "{c:?} {k} {nt}x{nr}");
            assert_eq!(m.object_loop(), t.object_loop);
            assert_eq!(m.wall_loop(), t.wall_loop);
            assert_eq!(m.n_nodes(), t.n_nodes());
        }
    }
}

#[test]
fn grading_ratio() {
    for (n, g) in [(1, 3.0), (4, 3.0), (5, 4.0), (8, 2.5)] {
        let e = graded_edges(n, g);
        assert_eq!(e.len(), n + 1);
        assert_eq!((e[0], e[n]), (0.0, 1.0));
        let h: Vec<f64> = e.windows(2).map(|w| w[1] - w[0]).collect();
        let (mx, mn) = h
            .iter()
            .fold((0.0f64, 1.0f64), |(a, b), &v| (a.max(v), b.min(v)));
        if n > 2 {
            assert!((mx / mn - g).abs() < 1e-12, "{n} {g} {}", mx / mn);
        }
        for i in 0..n {
            assert!((h[i] - h[n - 1 - i]).abs() < 1e-14);
        }
    }
}

/// The node velocities for object velocity `u` at `x_o` match central
/// finite differences of the node positions (to 1e-7, relative where the
/// nodes move faster than 1: near contact the contact map sweeps its rays
/// at up to ~25 times the object's speed, and the differences' own
/// truncation error grows with it).
fn assert_node_velocities_match_fd(m: &Mesh, x_o: [f64; 2], u: [f64; 2]) {
    let (vx, vy) = m.node_velocities(x_o, u);
    let h = 1e-6;
    let (xp, yp) = m.node_positions([x_o[0] + h * u[0], x_o[1] + h * u[1]]);
    let (xm, ym) = m.node_positions([x_o[0] - h * u[0], x_o[1] - h * u[1]]);
    for g in 0..m.n_nodes() {
        let fx = (xp[g] - xm[g]) / (2.0 * h);
        let fy = (yp[g] - ym[g]) / (2.0 * h);
        let tol = 1e-7 * vx[g].abs().max(vy[g].abs()).max(1.0);
        assert!(
            (fx - vx[g]).abs() < tol && (fy - vy[g]).abs() < tol,
            "{:?} node {g}: ({fx}, {fy}) against ({}, {})",
            m.layout,
            vx[g],
            vy[g]
        );
    }
}

/// The quadrature points' mesh velocity `U + A U` (`A` the mesh map of
/// [`Mesh::quadrature_geometry_into`]) matches central finite differences
/// of their positions.
fn assert_quadrature_mesh_map_matches_fd(m: &Mesh, x_o: [f64; 2], u: [f64; 2]) {
    use activenem_sim::fem::GEOM_STRIDE;
    let (qx, qw) = gauss_legendre(5);
    let nq = m.n_elements() * 25;
    let mut rec = vec![0.0; nq * GEOM_STRIDE];
    let mut map = vec![0.0; 4 * nq];
    m.quadrature_geometry_into(x_o, &qx, &qw, &mut rec, Some(&mut map));
    let h = 1e-6;
    let mut rp = vec![0.0; nq * GEOM_STRIDE];
    let mut rm = vec![0.0; nq * GEOM_STRIDE];
    let xp = [x_o[0] + h * u[0], x_o[1] + h * u[1]];
    let xm = [x_o[0] - h * u[0], x_o[1] - h * u[1]];
    m.quadrature_geometry_into(xp, &qx, &qw, &mut rp, None);
    m.quadrature_geometry_into(xm, &qx, &qw, &mut rm, None);
    for q in 0..nq {
        let a = &map[4 * q..4 * q + 4];
        let w = [
            u[0] + a[0] * u[0] + a[1] * u[1],
            u[1] + a[2] * u[0] + a[3] * u[1],
        ];
        for r in 0..2 {
            let fd = (rp[q * GEOM_STRIDE + r] - rm[q * GEOM_STRIDE + r]) / (2.0 * h);
            let tol = 1e-7 * w[r].abs().max(1.0);
            assert!((fd - w[r]).abs() < tol, "point {q}: {fd} against {}", w[r]);
        }
    }
}

#[test]
fn mesh_velocity_matches_finite_differences() {
    for c in [
        Container::PAPER_CIRCLE,
        Container::PAPER_ELLIPSE,
        Container::PAPER_SQUARE,
    ] {
        let m = Mesh::new(c, 1.0, 4, 12, 3, 2.0).unwrap();
        assert_node_velocities_match_fd(&m, [0.4, 0.3], [0.7, -1.3]);
    }
}

#[test]
fn exact_jacobian_matches_finite_differences() {
    let m = Mesh::new(Container::PAPER_SQUARE, 1.0, 3, 10, 3, 2.0).unwrap();
    let x_o = [0.5, 0.4];
    let h = 1e-6;
    for e in 0..m.n_elements() {
        let (xi, eta) = (0.3, -0.45);
        let mp = m.map(x_o, e, xi, eta);
        let a = m.map(x_o, e, xi + h, eta).x;
        let b = m.map(x_o, e, xi - h, eta).x;
        let c = m.map(x_o, e, xi, eta + h).x;
        let d = m.map(x_o, e, xi, eta - h).x;
        for r in 0..2 {
            assert!(((a[r] - b[r]) / (2.0 * h) - mp.jac[r][0]).abs() < 1e-7);
            assert!(((c[r] - d[r]) / (2.0 * h) - mp.jac[r][1]).abs() < 1e-7);
        }
    }
}

/// The largest offset `t` along the unit direction `e` at which a unit
/// object keeps a gap of at least `gap` to the wall (bisection).
fn offset_at_gap(c: Container, e: [f64; 2], gap: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 3.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if c.gap([mid * e[0], mid * e[1]], 1.0) >= gap {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

#[test]
fn jacobians_positive_down_to_gap_001() {
    let (q, _) = gauss_legendre(6);
    let mut pts = q.clone();
    pts.extend_from_slice(&[-1.0, 1.0]);
    for c in [
        Container::PAPER_CIRCLE,
        Container::PAPER_ELLIPSE,
        Container::PAPER_SQUARE,
    ] {
        let m = Mesh::new(c, 1.0, 4, 24, 4, 3.0).unwrap();
        let mut count = 0;
        for i in 0..24 {
            let dir = 2.0 * PI * i as f64 / 24.0 + 0.05;
            let e = [dir.cos(), dir.sin()];
            // walk out along the direction to gap 0.01
            for frac in [0.0, 0.3, 0.6, 0.9, 1.0] {
                let t = frac * offset_at_gap(c, e, 0.01);
                let x_o = [t * e[0], t * e[1]];
                assert!(c.gap(x_o, 1.0) >= 0.01 - 1e-12);
                let j = m.min_jacobian(x_o, &pts);
                assert!(j > 0.0, "{c:?} at {x_o:?}: min det J = {j}");
                count += 1;
            }
        }
        assert_eq!(count, 120);
    }
}

/// The rounded square's element edges follow its junction rays
/// (`RayLayout::Aligned`): every junction point is a node of the wall for
/// any object position, node 0 stays at lab angle 0, and the quadrature
/// points' mesh velocity `U + A U` (`A` the mesh map, with the rays'
/// tangential motion) matches finite differences of their positions.
#[test]
fn aligned_rays_pass_through_the_junctions_and_move_with_the_object() {
    use activenem_sim::mesh::RayLayout;
    let c = Container::PAPER_SQUARE;
    let m = Mesh::new(c, 1.0, 3, 20, 3, 2.0).unwrap();
    let RayLayout::Aligned { points, counts, .. } = &m.layout else {
        panic!("the rounded square is aligned");
    };
    assert_eq!(counts.iter().sum::<usize>(), 20);
    for nt in [9, 10, 11, 16, 17, 24, 33, 64, 101] {
        let RayLayout::Aligned { counts, .. } = Mesh::new(c, 1.0, 3, nt, 3, 2.0).unwrap().layout
        else {
            panic!("n_theta = {nt} is aligned");
        };
        assert_eq!(counts.iter().sum::<usize>(), nt, "{counts:?}");
        assert!(counts.iter().all(|&n| n >= 1), "{counts:?}");
        // mirror-symmetric about the x axis
        assert!((0..9).all(|m| counts[m] == counts[8 - m]), "{counts:?}");
    }
    assert_eq!(
        Mesh::new(c, 1.0, 3, 8, 3, 2.0).unwrap().layout,
        RayLayout::Uniform
    );
    // an object smaller than the corner radius (0.2) keeps the uniform rays
    assert_eq!(
        Mesh::new(c, 0.15, 3, 20, 3, 2.0).unwrap().layout,
        RayLayout::Uniform
    );
    for x_o in [[0.4, 0.3], [-0.7, 0.5], [0.0, -0.85]] {
        let (x, y) = m.node_positions(x_o);
        let n_rad = m.n_rad();
        for p in points {
            let hit = (0..m.n_ang()).any(|a| {
                let g = a * n_rad + n_rad - 1;
                (x[g] - p[0]).hypot(y[g] - p[1]) < 1e-12
            });
            assert!(hit, "junction {p:?} is not a wall node at x_o = {x_o:?}");
        }
        assert_eq!(m.node_angle_at(x_o, 0).0, 0.0);
        assert_quadrature_mesh_map_matches_fd(&m, x_o, [0.7, -1.3]);
    }
}

/// Rays clustered toward the far side (`RayLayout::Clustered`): with the
/// object at the centre the angles are the uniform ones; off centre the
/// angular node spacing on the far side is `(1 - beta) / (1 + beta)` times
/// that on the near side (`beta = c |x_o| / (R - a)`); the node and
/// quadrature-point velocities (with the rays' tangential motion) match
/// finite differences of their positions; and the Jacobian stays positive
/// at the strongest clustering down to a gap of 0.01, in the circle and
/// the ellipse.
#[test]
fn clustered_rays_are_denser_on_the_far_side_and_move_with_the_object() {
    use activenem_sim::mesh::{MAX_RAY_CLUSTERING, RayLayout};
    let c = Container::PAPER_CIRCLE;
    let uniform = Mesh::new(c, 1.0, 3, 24, 4, 1.0).unwrap();
    let m = uniform.clone().with_ray_clustering(0.6).unwrap();
    assert!(matches!(m.layout, RayLayout::Clustered { .. }));
    let (xu, yu) = uniform.node_positions([0.0, 0.0]);
    let (xc, yc) = m.node_positions([0.0, 0.0]);
    assert_eq!((xu, yu), (xc, yc));
    // object at (0.8, 0): beta = 0.6 * 0.8 / 1 = 0.48; the near side is at
    // lab angle 0 (node a = 0), the far side at pi (node a = n_ang / 2)
    let x_o = [0.8, 0.0];
    let beta = 0.48;
    let h = |a: usize| m.node_angle_at(x_o, a + 1).0 - m.node_angle_at(x_o, a).0;
    let n = m.n_ang();
    // spacing between the two nodes straddling each side (first order in h)
    let near = m.node_angle_at(x_o, 1).0 - (m.node_angle_at(x_o, n - 1).0 - 2.0 * PI);
    let far = m.node_angle_at(x_o, n / 2 + 1).0 - m.node_angle_at(x_o, n / 2 - 1).0;
    let ratio = far / near;
    let want = (1.0 - beta) / (1.0 + beta);
    assert!(
        (ratio - want).abs() < 0.02 * want,
        "far/near spacing {ratio} against {want}"
    );
    assert!((0..n - 1).all(|a| h(a) > 0.0), "angles increase");
    for c in [Container::PAPER_CIRCLE, Container::PAPER_ELLIPSE] {
        let m = Mesh::new(c, 1.0, 4, 12, 3, 2.0)
            .unwrap()
            .with_ray_clustering(0.7)
            .unwrap();
        let (x_o, u) = ([0.4, 0.3], [0.7, -1.3]);
        assert_node_velocities_match_fd(&m, x_o, u);
        assert_quadrature_mesh_map_matches_fd(&m, x_o, u);
        // the strongest clustering keeps every Jacobian positive near contact
        let m = Mesh::new(c, 1.0, 4, 24, 4, 3.0)
            .unwrap()
            .with_ray_clustering(MAX_RAY_CLUSTERING)
            .unwrap();
        let (q, _) = gauss_legendre(6);
        let mut pts = q.clone();
        pts.extend_from_slice(&[-1.0, 1.0]);
        for i in 0..12 {
            let dir = 2.0 * PI * i as f64 / 12.0 + 0.05;
            let e = [dir.cos(), dir.sin()];
            let lo = offset_at_gap(c, e, 0.01);
            let x_o = [lo * e[0], lo * e[1]];
            let j = m.min_jacobian(x_o, &pts);
            assert!(j > 0.0, "{c:?} at {x_o:?}: min det J = {j}");
        }
    }
    // out of range, and the rounded square (whose rays follow its junctions)
    let base = Mesh::new(Container::PAPER_CIRCLE, 1.0, 3, 24, 4, 1.0).unwrap();
    assert!(base.clone().with_ray_clustering(0.95).is_err());
    assert!(base.clone().with_ray_clustering(-0.1).is_err());
    assert!(base.with_ray_clustering(f64::NAN).is_err());
    let sq = Mesh::new(Container::PAPER_SQUARE, 1.0, 3, 24, 4, 1.0).unwrap();
    let err = sq.with_ray_clustering(0.5).unwrap_err().to_string();
    assert!(err.contains("rounded square"), "{err}");
}

/// Rays gathered at the contact point (`Mesh::with_contact_clustering`):
/// the ray density at the contact point grows as the gap closes, to about
/// `(1 - m) + m Q` times the uniform one (`Q ~ sqrt(a / (2 gap))`); the
/// map is the identity with the object at the centre and moves smoothly
/// through it; node and quadrature-point velocities match finite
/// differences (composed with the far-side clustering, near the centre,
/// mid-way and at a gap of 2e-3); and the Jacobian stays positive down to
/// a gap of 1e-4.
#[test]
fn contact_clustering_gathers_rays_where_the_gap_closes() {
    let c = Container::PAPER_CIRCLE;
    let base = Mesh::new(c, 1.0, 3, 24, 4, 1.0).unwrap();
    let m = base.clone().with_contact_clustering(0.3).unwrap();
    assert_eq!(
        base.node_positions([0.0, 0.0]),
        m.node_positions([0.0, 0.0])
    );
    // density at the contact point (lab angle 0 for x_o on +x): the spacing
    // of the two nodes straddling it against the uniform spacing
    let n = m.n_ang();
    let uniform = base.node_angle(1) - (base.node_angle(n - 1) - 2.0 * PI);
    let mut last = 1.0;
    for gap in [0.3, 0.05, 0.005, 5e-4] {
        let x_o = [1.0 - gap, 0.0];
        let spacing = m.node_angle_at(x_o, 1).0 - (m.node_angle_at(x_o, n - 1).0 - 2.0 * PI);
        let gain = uniform / spacing;
        let q = 1.0 + (1.0 - gap) * ((1.0 + 1.0 / (2.0 * gap)).sqrt() - 1.0);
        let want = 0.7 + 0.3 * q;
        println!("gap {gap}: density gain {gain:.2} (Q = {q:.1}, (1 - m) + m Q = {want:.2})");
        assert!(gain > last, "the gain grows as the gap closes");
        // the nodes straddling the contact sit inside the kernel's core
        // only once it is wider than the node spacing: within 20% there
        if gap >= 0.005 {
            assert!(
                (gain - want).abs() < 0.2 * want,
                "gain {gain} against {want}"
            );
        }
        last = gain;
    }
    let both = base
        .clone()
        .with_ray_clustering(0.6)
        .unwrap()
        .with_contact_clustering(0.3)
        .unwrap();
    for x_o in [[1e-4, -2e-4], [0.4, 0.3], [0.998 * 0.6, 0.998 * 0.8]] {
        for mesh in [&m, &both] {
            assert_node_velocities_match_fd(mesh, x_o, [0.7, -1.3]);
            assert_quadrature_mesh_map_matches_fd(mesh, x_o, [0.7, -1.3]);
        }
    }
    // exactly at the centre: the limit (no division by |x_o|), continuous
    // with a point next to it
    for a in [0, 5, 40] {
        let (p0, g0) = both.node_angle_at([0.0, 0.0], a);
        let (p1, g1) = both.node_angle_at([1e-9, 0.0], a);
        assert!((p0 - p1).abs() < 1e-8, "node {a}: {p0} against {p1}");
        assert!((g0[0] - g1[0]).abs() < 1e-6 && (g0[1] - g1[1]).abs() < 1e-6);
    }
    let (q, _) = gauss_legendre(6);
    let mut pts = q.clone();
    pts.extend_from_slice(&[-1.0, 1.0]);
    for gap in [1e-2, 1e-3, 1e-4] {
        for dir in [0.3_f64, 2.0, -2.5] {
            let x_o = [(1.0 - gap) * dir.cos(), (1.0 - gap) * dir.sin()];
            let j = both.min_jacobian(x_o, &pts);
            assert!(j > 0.0, "gap {gap} at {x_o:?}: min det J = {j}");
        }
    }
    // the circle only, and within range
    assert!(base.clone().with_contact_clustering(0.9).is_err());
    let e = Mesh::new(Container::PAPER_ELLIPSE, 1.0, 3, 24, 4, 1.0).unwrap();
    assert!(e.with_contact_clustering(0.3).is_err());
}

/// `Mesh::locate` inverts the map: points of known reference coordinates in
/// every container and layout (uniform, clustered with contact gathering,
/// aligned) are found in their element at those coordinates to 1e-9;
/// points outside the fluid are not found.
#[test]
fn locate_inverts_the_map() {
    let meshes = [
        (
            Mesh::new(Container::PAPER_CIRCLE, 1.0, 3, 12, 3, 2.0).unwrap(),
            [0.4, -0.3],
        ),
        (
            Mesh::new(Container::PAPER_CIRCLE, 1.0, 3, 24, 4, 1.0)
                .unwrap()
                .with_ray_clustering(0.6)
                .unwrap()
                .with_contact_clustering(0.3)
                .unwrap(),
            [0.9, 0.2],
        ),
        (
            Mesh::new(Container::PAPER_ELLIPSE, 1.0, 4, 16, 3, 1.5).unwrap(),
            [0.3, 0.2],
        ),
        (
            Mesh::new(Container::PAPER_SQUARE, 1.0, 3, 20, 3, 2.0).unwrap(),
            [-0.4, 0.5],
        ),
    ];
    for (m, x_o) in &meshes {
        let mut worst = 0.0f64;
        for e in 0..m.n_elements() {
            for &(xi, eta) in &[(-0.7, 0.3), (0.2, -0.9), (0.95, 0.95), (0.0, 0.0)] {
                let p = m.map(*x_o, e, xi, eta).x;
                let (e2, xi2, eta2) = m.locate(*x_o, p).unwrap();
                assert_eq!(e2, e, "{:?} at {p:?}", m.layout);
                worst = worst.max((xi2 - xi).abs()).max((eta2 - eta).abs());
            }
        }
        assert!(worst < 1e-9, "{:?}: {worst:e}", m.layout);
        assert!(m.locate(*x_o, *x_o).is_none(), "the object's centre");
        assert!(m.locate(*x_o, [5.0, 0.0]).is_none(), "outside the wall");
    }
}
