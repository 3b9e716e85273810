//! The matrix-free Stokes operator, batched over all elements.
//!
//! With reference derivatives `A = [D_xi; D_eta]` (`2 nq2 x nbv`: the
//! velocity basis' `xi` and `eta` derivatives at the points) and the
//! pressure basis values `Psi` (`nq2 x nbp`), shared by every element,
//! `y = K x` for all elements at once is
//!
//! 1. two GEMMs: `G = A U` (reference gradients of both velocity
//!    components of every element, `U` is `nbv x 2 n_e`) and `P = Psi X_p`;
//! 2. a pass over the points: physical gradients with the geometry record
//!    (`d_x = g2 d_xi + g4 d_eta`, `d_y = g3 d_xi + g5 d_eta`), the stress
//!    `D E - p I` with the weighted viscosity `D` of the element data, mapped
//!    back to reference derivatives (`T`), and `-w div u`;
//! 3. two GEMMs: `Y = A^T T` and `Y_p = Psi^T (-w div u)`.
//!
//! The GEMMs run in faer's SIMD kernels, and the data read per point is
//! the geometry record and `D` (13 numbers) instead of the physical
//! gradients of every basis function: at k = 3 on 24 x 4 one operator
//! application takes about a third of the time of an element-by-element
//! loop.

use super::Full;
use crate::fem::{GEOM_STRIDE, Tabulation, gemm};

use faer::MatRef;

/// Reference operators and work arrays of the batched operator, allocated
/// once per mesh topology.
pub(super) struct BatchWork {
    nbv: usize,
    nbp: usize,
    nq2: usize,
    /// `A = [D_xi; D_eta]`, column-major `2 nq2 x nbv`.
    a_ref: Vec<f64>,
    /// `Psi`, column-major `nq2 x nbp`.
    psi: Vec<f64>,
    /// The velocity basis values `V`, column-major `nq2 x nbv`.
    v_ref: Vec<f64>,
    /// `V U`: velocity values at the points (`nq2 x 2 n_e`).
    uval: Vec<f64>,
    /// Velocities, column `2 e + c` (`nbv x 2 n_e`).
    u: Vec<f64>,
    /// Pressures, column `e` (`nbp x n_e`).
    xp: Vec<f64>,
    /// `A U`, then (reused) the mapped stresses `T` (`2 nq2 x 2 n_e`).
    g: Vec<f64>,
    /// `Psi X_p`, then (reused) `-w div u` (`nq2 x n_e`).
    pv: Vec<f64>,
    /// `A^T T` (`nbv x 2 n_e`).
    y: Vec<f64>,
    /// `Psi^T (-w div u)` (`nbp x n_e`).
    yp: Vec<f64>,
}

impl BatchWork {
    /// Work arrays for `ne` elements with the velocity and pressure
    /// tabulations `tv`, `tp` (same points).
    pub(super) fn new(tv: &Tabulation, tp: &Tabulation, ne: usize) -> Self {
        let nbv = tv.n1 * tv.n1;
        let nbp = tp.n1 * tp.n1;
        let nq2 = tv.nq * tv.nq;
        let a_ref = tv.stacked(&[&tv.dxi, &tv.deta]);
        let psi = tp.stacked(&[&tp.val]);
        let v_ref = tv.stacked(&[&tv.val]);
        Self {
            nbv,
            nbp,
            nq2,
            a_ref,
            psi,
            v_ref,
            uval: vec![0.0; nq2 * 2 * ne],
            u: vec![0.0; nbv * 2 * ne],
            xp: vec![0.0; nbp * ne],
            g: vec![0.0; 2 * nq2 * 2 * ne],
            pv: vec![0.0; nq2 * ne],
            y: vec![0.0; nbv * 2 * ne],
            yp: vec![0.0; nbp * ne],
        }
    }

    /// Subtracts `int sigma : grad v` (`sigma = [xx, xy, yy]` at every
    /// point) from the velocity rows of every element's right-hand side
    /// (the last `nfull` numbers of its `dl` of `edata`): per point the
    /// weighted stress against the reference derivatives (`T`), then one
    /// GEMM `A^T T`.
    pub(super) fn subtract_stress(
        &mut self,
        geom: &[f64],
        sigma: &[f64],
        edata: &mut [f64],
        dl: usize,
        nfull: usize,
    ) {
        let (nbv, nq2) = (self.nbv, self.nq2);
        let ne = self.y.len() / (2 * nbv);
        for (col, gc) in self.g.chunks_exact_mut(2 * nq2).enumerate() {
            let (e, c) = (col / 2, col % 2);
            let (ta, tb) = gc.split_at_mut(nq2);
            for q in 0..nq2 {
                let gq = e * nq2 + q;
                let r = &geom[gq * GEOM_STRIDE..(gq + 1) * GEOM_STRIDE];
                let sg = &sigma[3 * gq..3 * gq + 3];
                let w = r[6];
                // row c of sigma: (xx, xy) or (xy, yy)
                let (a0, a1) = (w * sg[c], w * sg[c + 1]);
                ta[q] = r[2] * a0 + r[3] * a1;
                tb[q] = r[4] * a0 + r[5] * a1;
            }
        }
        gemm(
            &mut self.y,
            MatRef::from_column_major_slice(&self.a_ref, 2 * nq2, nbv).transpose(),
            MatRef::from_column_major_slice(&self.g, 2 * nq2, 2 * ne),
        );
        for e in 0..ne {
            let f = &mut edata[(e + 1) * dl - nfull..(e + 1) * dl];
            for l in 0..nbv {
                f[2 * l] -= self.y[2 * e * nbv + l];
                f[2 * l + 1] -= self.y[(2 * e + 1) * nbv + l];
            }
        }
    }

    /// Sets element `e`'s local vectors: velocity `ue` (`2 l + c`) and
    /// pressure `pe`.
    pub(super) fn set_element(&mut self, e: usize, ue: &[f64], pe: &[f64]) {
        let (nbv, nbp) = (self.nbv, self.nbp);
        for (l, u) in ue[..2 * nbv].chunks_exact(2).enumerate() {
            self.u[2 * e * nbv + l] = u[0];
            self.u[(2 * e + 1) * nbv + l] = u[1];
        }
        self.xp[e * nbp..(e + 1) * nbp].copy_from_slice(&pe[..nbp]);
    }

    /// From the local vectors set by [`BatchWork::set_element`], at every
    /// point (`e nq2 + q`): the velocity (2 per point), the pressure, and
    /// the velocity gradient (`[du_x/dx, du_x/dy, du_y/dx, du_y/dy]`), each
    /// only if asked for; GEMMs with the reference tables, then the
    /// geometry records.
    pub(super) fn fields(
        &mut self,
        geom: &[f64],
        u: Option<&mut [f64]>,
        p: Option<&mut [f64]>,
        grad: Option<&mut [f64]>,
    ) {
        let (nbv, nbp, nq2) = (self.nbv, self.nbp, self.nq2);
        let ne = self.xp.len() / nbp;
        let uref = MatRef::from_column_major_slice(&self.u, nbv, 2 * ne);
        if let Some(u) = u {
            gemm(
                &mut self.uval,
                MatRef::from_column_major_slice(&self.v_ref, nq2, nbv),
                uref,
            );
            for e in 0..ne {
                for q in 0..nq2 {
                    let gq = e * nq2 + q;
                    u[2 * gq] = self.uval[2 * e * nq2 + q];
                    u[2 * gq + 1] = self.uval[(2 * e + 1) * nq2 + q];
                }
            }
        }
        if let Some(p) = p {
            gemm(
                p,
                MatRef::from_column_major_slice(&self.psi, nq2, nbp),
                MatRef::from_column_major_slice(&self.xp, nbp, ne),
            );
        }
        if let Some(grad) = grad {
            gemm(
                &mut self.g,
                MatRef::from_column_major_slice(&self.a_ref, 2 * nq2, nbv),
                uref,
            );
            for e in 0..ne {
                let gx = &self.g[2 * e * 2 * nq2..(2 * e + 1) * 2 * nq2];
                let gy = &self.g[(2 * e + 1) * 2 * nq2..(2 * e + 2) * 2 * nq2];
                for q in 0..nq2 {
                    let gq = e * nq2 + q;
                    let r = &geom[gq * GEOM_STRIDE..(gq + 1) * GEOM_STRIDE];
                    let (ax, bx, ay, by) = (gx[q], gx[nq2 + q], gy[q], gy[nq2 + q]);
                    grad[4 * gq..4 * gq + 4].copy_from_slice(&[
                        r[2] * ax + r[4] * bx,
                        r[3] * ax + r[5] * bx,
                        r[2] * ay + r[4] * by,
                        r[3] * ay + r[5] * by,
                    ]);
                }
            }
        }
    }

    /// `(y, y_p) = K (u, x_p)` for every element from the work arrays `u`,
    /// `xp` into `y`, `yp`, on one thread: split over two with
    /// `rayon::join` it took twice as long (measured).
    fn kernel(&mut self, geom: &[f64], edata: &[f64], dl: usize) {
        let (nbv, nbp, nq2) = (self.nbv, self.nbp, self.nq2);
        let ne = self.xp.len() / nbp;
        let a = MatRef::from_column_major_slice(&self.a_ref, 2 * nq2, nbv);
        let psi = MatRef::from_column_major_slice(&self.psi, nq2, nbp);
        gemm(
            &mut self.g,
            a,
            MatRef::from_column_major_slice(&self.u, nbv, 2 * ne),
        );
        gemm(
            &mut self.pv,
            psi,
            MatRef::from_column_major_slice(&self.xp, nbp, ne),
        );
        for (e, (ge, pe)) in self
            .g
            .chunks_exact_mut(4 * nq2)
            .zip(self.pv.chunks_exact_mut(nq2))
            .enumerate()
        {
            let (gxa, rest) = ge.split_at_mut(nq2);
            let (gxb, rest) = rest.split_at_mut(nq2);
            let (gya, gyb) = rest.split_at_mut(nq2);
            let geo = &geom[e * nq2 * GEOM_STRIDE..(e + 1) * nq2 * GEOM_STRIDE];
            let dq = &edata[e * dl..e * dl + 6 * nq2];
            for q in 0..nq2 {
                let (t, wdiv) = point_stress(
                    &geo[q * GEOM_STRIDE..(q + 1) * GEOM_STRIDE],
                    &dq[6 * q..6 * q + 6],
                    [gxa[q], gxb[q], gya[q], gyb[q]],
                    pe[q],
                );
                (gxa[q], gxb[q], gya[q], gyb[q]) = (t[0], t[1], t[2], t[3]);
                pe[q] = wdiv;
            }
        }
        gemm(
            &mut self.y,
            a.transpose(),
            MatRef::from_column_major_slice(&self.g, 2 * nq2, 2 * ne),
        );
        gemm(
            &mut self.yp,
            psi.transpose(),
            MatRef::from_column_major_slice(&self.pv, nq2, ne),
        );
    }
}

/// At one point with geometry record `g` and weighted viscosity `d`, from
/// the reference gradients `[d_xi u_x, d_eta u_x, d_xi u_y, d_eta u_y]`
/// and the pressure `p`: the stress `D E - p I` against the test
/// functions' reference derivatives (`[x: xi, eta, y: xi, eta]`) and
/// `-w div u`.
#[inline(always)]
pub(super) fn point_stress(g: &[f64], d: &[f64], r: [f64; 4], p: f64) -> ([f64; 4], f64) {
    let [ax, bx, ay, by] = r;
    let (g2, g3, g4, g5, w) = (g[2], g[3], g[4], g[5], g[6]);
    let uxx = g2 * ax + g4 * bx;
    let uxy = g3 * ax + g5 * bx;
    let uyx = g2 * ay + g4 * by;
    let uyy = g3 * ay + g5 * by;
    let wp = -w * p;
    let e2 = uxy + uyx;
    let s0 = d[0] * uxx + d[1] * uyy + d[2] * e2 + wp;
    let s1 = d[1] * uxx + d[3] * uyy + d[4] * e2 + wp;
    let s2 = d[2] * uxx + d[4] * uyy + d[5] * e2;
    (
        [
            g2 * s0 + g3 * s2,
            g4 * s0 + g5 * s2,
            g3 * s1 + g2 * s2,
            g5 * s1 + g4 * s2,
        ],
        -w * (uxx + uyy),
    )
}

/// The Stokes operator from the prepared element data (no matrix): gather
/// every element's local vector (unknowns; object nodes from the rigid
/// DOFs; walls and the pinned pressure as zero or as their lift) into the
/// batch layout, [`BatchWork`]'s kernel, and a scatter (rigid rows:
/// `T^T`). Sequential, so the result does not depend on the threads.
pub(super) struct MatrixFree<'a> {
    /// Full local DOFs per element.
    pub nfull: usize,
    /// Length of an element's prepared data (`D` first, `f` last).
    pub dl: usize,
    /// Geometry records at the points (`GEOM_STRIDE` each).
    pub geom: &'a [f64],
    /// Prepared element data.
    pub edata: &'a [f64],
    /// Where each local DOF lives.
    pub fmap: &'a [Full],
    /// Levers of the object nodes (rotation mode values).
    pub lever: &'a [[f64; 2]],
    /// Offset of the rigid DOFs among the unknowns.
    pub ro: usize,
    /// Prescribed rigid values (`None`: free).
    pub prescribed: [Option<f64>; 3],
}

impl MatrixFree<'_> {
    /// Gathers local vectors into `w.u`, `w.xp`: without `lift`, from `v`
    /// (prescribed rigid DOFs zero, walls zero); with it, the wall values
    /// and prescribed rigid values (unknowns zero). Returns whether any
    /// gathered value is non-zero.
    fn gather(&self, w: &mut BatchWork, v: &[f64], lift: Option<&[f64]>) -> bool {
        let (nbv, nbp, nfull) = (w.nbv, w.nbp, self.nfull);
        let nv = 2 * nbv;
        let rig: [f64; 3] = match lift {
            Some(_) => std::array::from_fn(|r| self.prescribed[r].unwrap_or(0.0)),
            None => std::array::from_fn(|r| {
                if self.prescribed[r].is_some() {
                    0.0
                } else {
                    v[self.ro + r]
                }
            }),
        };
        let mut any = false;
        for (e, fm) in self.fmap.chunks_exact(nfull).enumerate() {
            for (i, t) in fm.iter().enumerate() {
                let x = match (*t, lift) {
                    (Full::Unknown(g), None) => v[g as usize],
                    (Full::Wall(j), Some(wall)) => wall[j as usize],
                    (Full::Rigid(j, c), _) => {
                        let c = c as usize;
                        rig[c] + self.lever[j as usize][c] * rig[2]
                    }
                    _ => 0.0,
                };
                any |= x != 0.0;
                if i < nv {
                    w.u[(2 * e + i % 2) * nbv + i / 2] = x;
                } else {
                    w.xp[e * nbp + i - nv] = x;
                }
            }
        }
        any
    }

    /// Adds the local values `val(e, i)` into `out` (zeroed first).
    fn scatter(&self, out: &mut [f64], val: impl Fn(usize, usize) -> f64) {
        out.fill(0.0);
        for (e, fm) in self.fmap.chunks_exact(self.nfull).enumerate() {
            for (i, t) in fm.iter().enumerate() {
                match *t {
                    Full::Unknown(g) => out[g as usize] += val(e, i),
                    Full::Rigid(j, c) => {
                        let y = val(e, i);
                        let c = c as usize;
                        out[self.ro + c] += y;
                        out[self.ro + 2] += self.lever[j as usize][c] * y;
                    }
                    _ => {}
                }
            }
        }
    }

    /// Local value `i` of element `e` of the kernel's result.
    #[inline(always)]
    fn result(w: &BatchWork, e: usize, i: usize) -> f64 {
        let nv = 2 * w.nbv;
        if i < nv {
            w.y[(2 * e + i % 2) * w.nbv + i / 2]
        } else {
            w.yp[e * w.nbp + i - nv]
        }
    }

    /// `out = A v` with the prescribed rigid rows and columns of the
    /// identity (as the assembled matrix has them).
    pub(super) fn apply(&self, w: &mut BatchWork, v: &[f64], out: &mut [f64]) {
        self.gather(w, v, None);
        w.kernel(self.geom, self.edata, self.dl);
        self.scatter(out, |e, i| Self::result(w, e, i));
        for r in 0..3 {
            if self.prescribed[r].is_some() {
                out[self.ro + r] = v[self.ro + r];
            }
        }
    }

    /// The right-hand side `sum_e (f_e - K_e lift_e)` with the walls and
    /// prescribed rigid values lifted (as the assembled one has it); the
    /// kernel runs only when something is lifted.
    pub(super) fn rhs(&self, w: &mut BatchWork, wall: &[f64], b: &mut [f64]) {
        let (dl, nfull) = (self.dl, self.nfull);
        let f = |e: usize, i: usize| self.edata[(e + 1) * dl - nfull + i];
        if self.gather(w, &[], Some(wall)) {
            w.kernel(self.geom, self.edata, self.dl);
            self.scatter(b, |e, i| f(e, i) - Self::result(w, e, i));
        } else {
            self.scatter(b, f);
        }
        for r in 0..3 {
            if let Some(v) = self.prescribed[r] {
                b[self.ro + r] = v;
            }
        }
    }
}
