//! The orientation-tensor equation on the moving O-grid.
//!
//! # The maths
//!
//! docs/model.md's D equation, for the two independent components `D11`, `D12`
//! (`D22 = 1 - D11`, so `tr D = 1` exactly):
//!
//! ```text
//! dD/dt + u.grad D - (G.D + D.G^T) + 2 S:E = 4 zeta (D.D - S:D) + d_T lap D - 4 d_R (D - I/2)
//! ```
//!
//! The nodal values `D_i(t)` ride on the mesh nodes, which move with the
//! object (ALE): with `w` the mesh velocity, the time derivative of a nodal
//! value is the derivative along the node's path, `dD/dt + w.grad D`. The
//! Galerkin form with Q_k basis functions `phi_i` (the velocity nodes) is
//!
//! ```text
//! M(t) dD/dt = b(D, u, w, t) - d_T K(t) D,
//! M_ij = int phi_i phi_j,  K_ij = int grad phi_i . grad phi_j,
//! b_i  = int phi_i F,   F = -(u - w).grad D + G.D + D.G^T - 2 S:E + 4 zeta (D.D - S:D) - 4 d_R (D - I/2)
//! ```
//!
//! with the natural (no-flux) condition `n.grad D = 0` on both walls. Every
//! integral uses the Stokes solver's Gauss points (`k + 3` per direction), so
//! the closure evaluated there serves both the Stokes viscosity and `b`.
//!
//! Time stepping is SBDF2 (second-order IMEX BDF): diffusion implicit,
//! everything else extrapolated,
//!
//! ```text
//! (3/(2 dt) M^{n+1} + d_T K^{n+1}) D^{n+1} = M^{n+1} (4 D^n - D^{n-1})/(2 dt) + 2 b^n - b^{n-1}
//! ```
//!
//! with one BDF1/forward-Euler start step. The matrix is SPD; one sparse
//! Cholesky factorization per step (the mesh moves) serves `D11` and `D12`.
//! The sparsity pattern is analysed once.

// Dense index loops are the clearest form for the element kernels.
#![allow(clippy::needless_range_loop)]

mod initial;
mod operator;
mod transfer;

pub use initial::{InitialField, director_angle, initial_d, random_modes};
pub use operator::{DEFAULT_FACTORIZATION, DOperator, OperatorError, QuadGeometry};
pub use transfer::{RecordedD, transfer_d};

use crate::closure::{Closure, ClosureError, Sym2};
use crate::fem::{GEOM_STRIDE, Tabulation};
use activenem_ground::ogrid::Resolution;

/// Parameters of the D equation at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NematicParams {
    /// Steric alignment zeta.
    pub zeta: f64,
    /// Rotational diffusion d_R.
    pub d_r: f64,
}

/// Per-quadrature-point results of the closure: what Stokes and `b` need.
#[derive(Debug, Clone, Default)]
pub struct QuadFields {
    /// `D11, D12` per point.
    pub d: Vec<f64>,
    /// `dD11/dx, dD11/dy, dD12/dx, dD12/dy` per point.
    pub grad_d: Vec<f64>,
    /// `S` as `s1111, s1112, s1122, s1222, s2222` per point.
    pub s: Vec<f64>,
    /// `D.D - S:D` as `xx, xy` per point (traceless).
    pub dd_minus_sd: Vec<f64>,
    /// Bingham parameter per point (the warm start of the next evaluation).
    pub b: Vec<f64>,
    /// Newton iterations per point.
    pub iters: Vec<u32>,
    /// `lam1` of the interpolated `D` per point, before any projection
    /// ([`Dips`]): below 0 where the interpolant dips out of the physical
    /// set between physical nodes.
    pub lam1: Vec<f64>,
}

/// What [`closure_at_quadrature`] does at a quadrature point whose
/// interpolated `D` has `lam1 < 0` (beyond the closure's 1e-13 rounding
/// tolerance) while every node of its element is physical (`lam1 >= -1e-12`,
/// the stepper's nodal guard): an interpolant's dip between nodes, not a
/// loss of positivity of the discrete solution. A point of an element with
/// an unphysical node is an error in both modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Dips {
    /// The closure is evaluated at the nearest physical `D`, the projection
    /// of `D - I/2` onto the disc `|D - I/2| <= 1/2` (`lam1 = 0`, the same
    /// director): `S` and `D.D - S:D` at the point are those of the
    /// projected `D`; the linear terms keep the interpolated `D`. The change
    /// is of the size of the dip, an interpolation error that vanishes
    /// under refinement (test `dips_shrink_under_refinement`).
    #[default]
    Project,
    /// The closure rejects the point ([`ClosureError::NegativeLam1`]).
    Stop,
}

/// `lam1` below which a node is unphysical (rounding of `|D - I/2|` at
/// `lam1 = 0` is ~1e-16).
pub const NODE_LAM1_TOL: f64 = -1e-12;

/// `lam1` below which the closure rejects a point (its rounding tolerance).
pub const POINT_LAM1_TOL: f64 = -1e-13;

/// `lam1 = 1/2 - |D - I/2|` of `D = (d11, d12)` (below 0 outside the
/// physical set): [`activenem_ground::tensor::lam1`].
pub use activenem_ground::tensor::lam1 as lam1_of;

/// The nearest physical `D` to one outside the set (`lam1 < 0`): `D - I/2`
/// scaled to radius 1/2, so `lam1 = 0` with the same director.
#[inline]
pub fn project_onto_physical(d11: f64, d12: f64) -> (f64, f64) {
    let f = 0.5 / (d11 - 0.5).hypot(d12);
    (0.5 + (d11 - 0.5) * f, d12 * f)
}

impl QuadFields {
    /// Buffers for `n` quadrature points, warm starts at `b0`.
    pub fn new(n: usize, b0: f64) -> Self {
        Self {
            d: vec![0.0; 2 * n],
            grad_d: vec![0.0; 4 * n],
            s: vec![0.0; 5 * n],
            dd_minus_sd: vec![0.0; 2 * n],
            b: vec![b0; n],
            iters: vec![0; n],
            lam1: vec![0.0; n],
        }
    }
}

/// The closure failed at the quadrature point `(x, y)`.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("{error} at (x, y) = ({x:.4}, {y:.4})")]
pub struct ClosureAtPoint {
    /// What the closure said.
    pub error: ClosureError,
    /// Where the point is.
    pub x: f64,
    /// Where the point is.
    pub y: f64,
}

/// Interpolates nodal `D` to the quadrature points of every element and
/// evaluates the closure there (warm-started from `out.b`). Parallel over
/// elements without allocating; each point's result depends only on its own
/// inputs, so the output is deterministic (on failure, which failing
/// element is reported may vary). A failure says where the point is. A
/// point whose interpolated `lam1` dips below 0 between physical nodes is
/// treated as `dips` says.
#[allow(clippy::too_many_arguments)]
pub fn closure_at_quadrature<C: Closure + Sync + ?Sized>(
    closure: &C,
    tab: &Tabulation,
    geom: &[f64],
    elements: &[u32],
    d11: &[f64],
    d12: &[f64],
    dips: Dips,
    out: &mut QuadFields,
) -> Result<(), ClosureAtPoint> {
    use rayon::prelude::*;
    let nb = tab.nb();
    let nq2 = tab.nq * tab.nq;
    out.d
        .par_chunks_mut(2 * nq2)
        .zip(out.grad_d.par_chunks_mut(4 * nq2))
        .zip(out.s.par_chunks_mut(5 * nq2))
        .zip(out.dd_minus_sd.par_chunks_mut(2 * nq2))
        .zip(out.b.par_chunks_mut(nq2))
        .zip(out.iters.par_chunks_mut(nq2))
        .zip(out.lam1.par_chunks_mut(nq2))
        .enumerate()
        .try_for_each(|(e, ((((((d, gd), s), c), b), it), lq))| {
            let conn = &elements[e * nb..(e + 1) * nb];
            let g = &geom[e * nq2 * GEOM_STRIDE..(e + 1) * nq2 * GEOM_STRIDE];
            // the element's nodal values, gathered once for all its points
            // (the sums below run over l in the same order either way)
            let mut x = [(0.0, 0.0); Resolution::MAX_ELEMENT_NODES];
            let x = &mut x[..nb];
            for (xl, &n) in x.iter_mut().zip(conn) {
                *xl = (d11[n as usize], d12[n as usize]);
            }
            for q in 0..nq2 {
                let gq = &g[q * GEOM_STRIDE..(q + 1) * GEOM_STRIDE];
                let (mut v11, mut v12) = (0.0, 0.0);
                let (mut a11, mut b11, mut a12, mut b12) = (0.0, 0.0, 0.0, 0.0);
                let rows = q * nb..(q + 1) * nb;
                for (((&v, &dxi), &deta), &(x11, x12)) in tab.val[rows.clone()]
                    .iter()
                    .zip(&tab.dxi[rows.clone()])
                    .zip(&tab.deta[rows])
                    .zip(x.iter())
                {
                    v11 += v * x11;
                    v12 += v * x12;
                    a11 += dxi * x11;
                    b11 += deta * x11;
                    a12 += dxi * x12;
                    b12 += deta * x12;
                }
                d[2 * q] = v11;
                d[2 * q + 1] = v12;
                gd[4 * q] = gq[2] * a11 + gq[4] * b11;
                gd[4 * q + 1] = gq[3] * a11 + gq[5] * b11;
                gd[4 * q + 2] = gq[2] * a12 + gq[4] * b12;
                gd[4 * q + 3] = gq[3] * a12 + gq[5] * b12;
                lq[q] = lam1_of(v11, v12);
                let (e11, e12) = if lq[q] < POINT_LAM1_TOL
                    && dips == Dips::Project
                    && x.iter().all(|&(a, b)| lam1_of(a, b) >= NODE_LAM1_TOL)
                {
                    project_onto_physical(v11, v12)
                } else {
                    (v11, v12)
                };
                let m = closure
                    .eval(e11, e12, b[q])
                    .map_err(|error| ClosureAtPoint {
                        error,
                        x: gq[0],
                        y: gq[1],
                    })?;
                s[5 * q..5 * q + 5].copy_from_slice(&m.components());
                c[2 * q] = m.dd_minus_sd.xx;
                c[2 * q + 1] = m.dd_minus_sd.xy;
                b[q] = m.b;
                it[q] = m.iters;
            }
            Ok(())
        })
}

/// `sigma_f = alpha D - 2 beta zeta (D.D - S:D)` per quadrature point
/// (`s11, s12, s22`), the active stress on the Stokes right-hand side.
pub fn active_stress(fields: &QuadFields, alpha: f64, beta: f64, zeta: f64, out: &mut [f64]) {
    let c = 2.0 * beta * zeta;
    for (q, o) in out.chunks_exact_mut(3).enumerate() {
        let (d11, d12) = (fields.d[2 * q], fields.d[2 * q + 1]);
        let (cxx, cxy) = (fields.dd_minus_sd[2 * q], fields.dd_minus_sd[2 * q + 1]);
        o[0] = alpha * d11 - c * cxx;
        o[1] = alpha * d12 - c * cxy;
        o[2] = alpha * (1.0 - d11) + c * cxx;
    }
}

/// The explicit right-hand side `F` of the D equation at one point, for
/// `D = (d11, d12)`, its gradient `gd`, relative velocity `a = u - w`,
/// velocity gradient `g = (G11, G12, G21, G22)`, `S` components `s`, and
/// `D.D - S:D = (cxx, cxy)`.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn point_rhs(
    d11: f64,
    d12: f64,
    gd: &[f64],
    a: [f64; 2],
    g: &[f64],
    s: &[f64],
    cxx: f64,
    cxy: f64,
    p: &NematicParams,
) -> [f64; 2] {
    let d22 = 1.0 - d11;
    let (g11, g12, g21, g22) = (g[0], g[1], g[2], g[3]);
    let adv11 = a[0] * gd[0] + a[1] * gd[1];
    let adv12 = a[0] * gd[2] + a[1] * gd[3];
    let jef11 = 2.0 * (g11 * d11 + g12 * d12);
    let jef12 = g11 * d12 + g12 * d22 + d11 * g21 + d12 * g22;
    let e = Sym2::new(g11, 0.5 * (g12 + g21), g22);
    // (S:E) with the fully symmetric S (s1212 = s1122)
    let se11 = s[0] * e.xx + 2.0 * s[1] * e.xy + s[2] * e.yy;
    let se12 = s[1] * e.xx + 2.0 * s[2] * e.xy + s[3] * e.yy;
    let f11 = -adv11 + jef11 - 2.0 * se11 + 4.0 * p.zeta * cxx - 4.0 * p.d_r * (d11 - 0.5);
    let f12 = -adv12 + jef12 - 2.0 * se12 + 4.0 * p.zeta * cxy - 4.0 * p.d_r * d12;
    [f11, f12]
}

/// Smallest and largest `lam1 = 1/2 - |D - I/2|` over nodal values.
pub fn lam1_range(d11: &[f64], d12: &[f64]) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for (&a, &b) in d11.iter().zip(d12) {
        let l = lam1_of(a, b);
        lo = lo.min(l);
        hi = hi.max(l);
    }
    (lo, hi)
}
