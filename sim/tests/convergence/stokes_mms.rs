//! Manufactured solution on an eccentric curved mesh with anisotropic
//! viscosity `beta S:E`: convergence rates in h and exponential decay in k.

use activenem_sim::geometry::Container;
use activenem_sim::mesh::Mesh;
use activenem_sim::stokes::{Forcing, RigidDof, StokesSolver, WallVelocity};

const XO: [f64; 2] = [0.7, 0.0];
const BETA: f64 = 2.0;

/// Stream function psi = (rho^2 - 1)^2 g with g = sin(x + 0.5) cos(0.7 y) / 4:
/// returns (psi_x, psi_y, psi_xx, psi_xy, psi_yy).
fn psi_derivs(x: f64, y: f64) -> [f64; 5] {
    let (dx, dy) = (x - XO[0], y - XO[1]);
    let q = dx * dx + dy * dy - 1.0;
    let p = q * q;
    let (px, py) = (4.0 * q * dx, 4.0 * q * dy);
    let pxx = 8.0 * dx * dx + 4.0 * q;
    let pyy = 8.0 * dy * dy + 4.0 * q;
    let pxy = 8.0 * dx * dy;
    let (sx, cx) = (x + 0.5).sin_cos();
    let (sy, cy) = (0.7 * y).sin_cos();
    let g = 0.25 * sx * cy;
    let gx = 0.25 * cx * cy;
    let gy = -0.25 * 0.7 * sx * sy;
    let gxx = -0.25 * sx * cy;
    let gyy = -0.25 * 0.49 * sx * cy;
    let gxy = -0.25 * 0.7 * cx * sy;
    [
        px * g + p * gx,
        py * g + p * gy,
        pxx * g + 2.0 * px * gx + p * gxx,
        pxy * g + px * gy + py * gx + p * gxy,
        pyy * g + 2.0 * py * gy + p * gyy,
    ]
}

fn u_exact(x: f64, y: f64) -> [f64; 2] {
    let d = psi_derivs(x, y);
    [d[1], -d[0]]
}

/// grad u: [du_x/dx, du_x/dy, du_y/dx, du_y/dy]
fn grad_exact(x: f64, y: f64) -> [f64; 4] {
    let d = psi_derivs(x, y);
    [d[3], d[4], -d[2], -d[3]]
}

fn p_exact(x: f64, y: f64) -> f64 {
    x.cos() * y.sin() + 0.5 * x * y
}

/// A fully symmetric positive S from two smooth director fields.
fn s_field(x: f64, y: f64) -> [f64; 5] {
    let mut s = [0.0; 5];
    for (w, th) in [
        (0.7, 0.8 * x + 0.5 * y * y),
        (0.3, 0.8 * x + 0.5 * y * y + 1.1),
    ] {
        let (sn, c) = f64::sin_cos(th);
        let v = [
            c.powi(4),
            c.powi(3) * sn,
            c * c * sn * sn,
            c * sn.powi(3),
            sn.powi(4),
        ];
        for i in 0..5 {
            s[i] += w * v[i];
        }
    }
    s
}

struct Errors {
    u: f64,
    p: f64,
    dofs: usize,
}

fn run(k: usize, nt: usize, nr: usize) -> Errors {
    let mesh = Mesh::new(Container::Circle { r: 2.0 }, 1.0, k, nt, nr, 1.5).unwrap();
    let mut s = StokesSolver::new(mesh, None, XO).unwrap();
    let nq = s.n_quadrature();
    let xq = s.quadrature_points();
    let w = s.quadrature_weights();
    let mut sv = vec![0.0; 5 * nq];
    let mut sf = vec![0.0; 3 * nq];
    for q in 0..nq {
        let (x, y) = (xq[2 * q], xq[2 * q + 1]);
        let sq = s_field(x, y);
        let g = grad_exact(x, y);
        let e = [g[0], 0.5 * (g[1] + g[2]), g[3]];
        // (S:E)_ij with s = [1111, 1112, 1122, 1222, 2222]
        let se11 = sq[0] * e[0] + 2.0 * sq[1] * e[1] + sq[2] * e[2];
        let se12 = sq[1] * e[0] + 2.0 * sq[2] * e[1] + sq[3] * e[2];
        let se22 = sq[2] * e[0] + 2.0 * sq[3] * e[1] + sq[4] * e[2];
        let p = p_exact(x, y);
        // sigma_f = -(2E + beta S:E - p I): the weak form then holds for the
        // exact solution with no derivative of the data.
        sf[3 * q] = -(2.0 * e[0] + BETA * se11 - p);
        sf[3 * q + 1] = -(2.0 * e[1] + BETA * se12);
        sf[3 * q + 2] = -(2.0 * e[2] + BETA * se22 - p);
        sv[5 * q..5 * q + 5].copy_from_slice(&sq);
    }
    let (nx, ny) = s.node_positions();
    let wall: Vec<f64> = s
        .mesh()
        .wall_loop()
        .iter()
        .flat_map(|&g| u_exact(nx[g as usize], ny[g as usize]))
        .collect();
    s.set_wall_velocity(WallVelocity::Nodal(wall)).unwrap();
    s.set_rigid([RigidDof::Prescribed(0.0); 3]);
    s.assemble_and_solve(&Forcing {
        beta: BETA,
        s: Some(&sv),
        sigma_f: Some(&sf),
        body: None,
    })
    .unwrap();
    assert!(s.relative_residual() < 1e-10);
    let mut uh = vec![0.0; 2 * nq];
    let mut ph = vec![0.0; nq];
    s.fields_at_quadrature(Some(&mut uh), Some(&mut ph), None);
    let (mut eu, mut area, mut dp_mean) = (0.0, 0.0, 0.0);
    for q in 0..nq {
        let (x, y) = (xq[2 * q], xq[2 * q + 1]);
        let ue = u_exact(x, y);
        eu += w[q] * ((uh[2 * q] - ue[0]).powi(2) + (uh[2 * q + 1] - ue[1]).powi(2));
        area += w[q];
        dp_mean += w[q] * (ph[q] - p_exact(x, y));
    }
    dp_mean /= area;
    let mut ep = 0.0;
    for q in 0..nq {
        let (x, y) = (xq[2 * q], xq[2 * q + 1]);
        ep += w[q] * (ph[q] - p_exact(x, y) - dp_mean).powi(2);
    }
    Errors {
        u: eu.sqrt(),
        p: ep.sqrt(),
        dofs: s.n_dofs(),
    }
}

#[test]
fn mms_rates_in_h() {
    for k in 2..=4 {
        let levels = [(8, 2), (16, 4), (32, 8)];
        let errs: Vec<Errors> = levels.iter().map(|&(nt, nr)| run(k, nt, nr)).collect();
        for (l, e) in levels.iter().zip(&errs) {
            println!(
                "k={k} nt={} nr={} dofs={} |e_u|={:.3e} |e_p|={:.3e}",
                l.0, l.1, e.dofs, e.u, e.p
            );
        }
        let ru = (errs[1].u / errs[2].u).log2();
        let rp = (errs[1].p / errs[2].p).log2();
        let ru0 = (errs[0].u / errs[1].u).log2();
        let rp0 = (errs[0].p / errs[1].p).log2();
        println!("k={k}: velocity rates {ru0:.2} {ru:.2}, pressure rates {rp0:.2} {rp:.2}");
        assert!(ru >= k as f64 + 1.0 - 0.3, "k={k} velocity rate {ru}");
        assert!(rp >= k as f64 - 0.3, "k={k} pressure rate {rp}");
    }
}

#[test]
fn mms_exponential_in_k() {
    let mut prev = f64::INFINITY;
    let mut prevp = f64::INFINITY;
    for k in 2..=7 {
        let e = run(k, 8, 2);
        println!("k={k} dofs={} |e_u|={:.3e} |e_p|={:.3e}", e.dofs, e.u, e.p);
        assert!(e.u < 0.4 * prev, "k={k}: {} vs {prev}", e.u);
        assert!(e.p < 0.5 * prevp, "k={k}: {} vs {prevp}", e.p);
        prev = e.u;
        prevp = e.p;
    }
}
