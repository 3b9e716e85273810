//! Mass and stiffness matrices of the nodal Q_k space on the moving mesh,
//! their SPD combination `c M + d_T K` with one symbolic Cholesky analysis
//! per mesh topology, and the element quadrature geometry they need.

use crate::fem::{GEOM_STRIDE, Lagrange1d, Tabulation, gauss_legendre, gemm};
use crate::geometry::Vec2;
use crate::linalg::{PermutedLower, dot};
use crate::mesh::Mesh;
use faer::dyn_stack::{MemBuffer, MemStack};

use faer::sparse::linalg::cholesky::{LltRef, SymbolicCholesky};
use faer::{Conj, MatMut, MatRef, Par, Side};
use rayon::prelude::*;

/// Geometry at every quadrature point for one object position: the records
/// of [`crate::fem::geometry_record`] and the mesh-velocity map
/// `dx/dx_o - I` (4 numbers `a11, a12, a21, a22` per point), so the mesh
/// velocity for object velocity `U` is `w = U + A U`.
#[derive(Debug, Clone)]
pub struct QuadGeometry {
    /// Gauss points per direction.
    pub nq: usize,
    /// 1-D Gauss points.
    pub qx: Vec<f64>,
    /// 1-D Gauss weights.
    pub qw: Vec<f64>,
    /// Records, `GEOM_STRIDE` per point, point `e * nq^2 + qj * nq + qi`.
    pub records: Vec<f64>,
    /// `dx/dx_o - I` per point.
    pub mesh_map: Vec<f64>,
}

impl QuadGeometry {
    /// Empty buffers for `mesh` with `nq` points per direction.
    pub fn new(mesh: &Mesh, nq: usize) -> Self {
        let (qx, qw) = gauss_legendre(nq);
        let n = mesh.n_elements() * nq * nq;
        Self {
            nq,
            qx,
            qw,
            records: vec![0.0; n * GEOM_STRIDE],
            mesh_map: vec![0.0; 4 * n],
        }
    }

    /// Fills the geometry for object centre `x_o` (parallel over elements).
    pub fn update(&mut self, mesh: &Mesh, x_o: Vec2) {
        mesh.quadrature_geometry_into(
            x_o,
            &self.qx,
            &self.qw,
            &mut self.records,
            Some(&mut self.mesh_map),
        );
    }

    /// Mesh velocity at point `q` for object velocity `u`.
    #[inline]
    pub fn mesh_velocity(&self, q: usize, u: Vec2) -> Vec2 {
        let a = &self.mesh_map[4 * q..4 * q + 4];
        [
            u[0] + a[0] * u[0] + a[1] * u[1],
            u[1] + a[2] * u[0] + a[3] * u[1],
        ]
    }
}

/// Mass and stiffness of the nodal space, assembled in place on a fixed
/// pattern (upper triangle, CSC), and the Cholesky factor of `c M + d K`.
pub struct DOperator {
    /// Basis of the nodal space at the Gauss points.
    pub tab: Tabulation,
    /// Element connectivity, `(k+1)^2` per element.
    pub elements: Vec<u32>,
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    pos: Vec<u32>,
    mass: Vec<f64>,
    stiff: Vec<f64>,
    /// Fill-reducing order and the permuted lower triangle of `c M + d K`.
    perm: PermutedLower,
    elem: Vec<f64>,
    kscratch: Vec<f64>,
    per_group: usize,
    symbolic: SymbolicCholesky<usize>,
    l_values: Vec<f64>,
    factor_buf: MemBuffer,
    solve_buf: MemBuffer,
    factored: bool,
    batch: DBatch,
    /// PCG work vectors `r, z, p, q` (2n each).
    pcg: [Vec<f64>; 4],
}

impl std::fmt::Debug for DOperator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DOperator")
            .field("n", &self.n)
            .field("nnz", &self.row_idx.len())
            .finish()
    }
}

/// The Cholesky factorization failed (the matrix is not positive definite:
/// a degenerate mesh or a non-positive time step or diffusivity).
#[derive(Debug, thiserror::Error)]
#[error("D operator: {0}")]
pub struct OperatorError(pub String);

impl DOperator {
    /// Analyses the pattern of `mesh` (with `nq` Gauss points per direction).
    pub fn new(mesh: &Mesh, nq: usize) -> Result<Self, OperatorError> {
        Self::with_factorization(mesh, nq, DEFAULT_FACTORIZATION)
    }

    /// As [`DOperator::new`], with the sparse Cholesky chosen by `threshold`.
    pub fn with_factorization(
        mesh: &Mesh,
        nq: usize,
        threshold: faer::sparse::linalg::SupernodalThreshold,
    ) -> Result<Self, OperatorError> {
        let k = mesh.k;
        let basis = Lagrange1d::gll(k);
        let (qx, _) = gauss_legendre(nq);
        let tab = Tabulation::new(&basis, &qx);
        let nb = tab.nb();
        let n_el = mesh.n_elements();
        let n = mesh.n_nodes();
        let mut elements = Vec::with_capacity(n_el * nb);
        for e in 0..n_el {
            for j in 0..=k {
                for i in 0..=k {
                    elements.push(mesh.global_node(e, i, j) as u32);
                }
            }
        }
        let mut cols: Vec<Vec<usize>> = vec![Vec::new(); n];
        for e in 0..n_el {
            let conn = &elements[e * nb..(e + 1) * nb];
            for &a in conn {
                for &b in conn {
                    let (i, j) = (a.min(b) as usize, a.max(b) as usize);
                    cols[j].push(i);
                }
            }
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for c in &mut cols {
            c.sort_unstable();
            c.dedup();
            row_idx.extend_from_slice(c);
            col_ptr.push(row_idx.len());
        }
        let mut pos = vec![u32::MAX; n_el * nb * nb];
        for e in 0..n_el {
            let conn = &elements[e * nb..(e + 1) * nb];
            for (la, &a) in conn.iter().enumerate() {
                for (lb, &b) in conn.iter().enumerate() {
                    if a <= b {
                        let (i, j) = (a as usize, b as usize);
                        let rows = &row_idx[col_ptr[j]..col_ptr[j + 1]];
                        let at = rows.binary_search(&i).expect("pattern holds every pair");
                        pos[(e * nb + la) * nb + lb] = (col_ptr[j] + at) as u32;
                    }
                }
            }
        }
        let perm = PermutedLower::new(n, &col_ptr, &row_idx, false)
            .map_err(|e| OperatorError(format!("AMD order: {e}")))?;
        let symbolic = perm
            .analyse(threshold)
            .map_err(|e| OperatorError(format!("symbolic Cholesky: {e}")))?;
        let l_values = vec![0.0; symbolic.len_val()];
        let factor_buf = MemBuffer::new(
            symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()),
        );
        let solve_buf = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(2, Par::Seq));
        let nnz = row_idx.len();
        let per_group = n_el.div_ceil(D_GROUPS);
        let batch = DBatch::new(&tab, n_el);
        Ok(Self {
            tab,
            elements,
            n,
            col_ptr,
            row_idx,
            pos,
            mass: vec![0.0; nnz],
            stiff: vec![0.0; nnz],
            perm,
            elem: vec![0.0; n_el * 2 * nb * nb],
            kscratch: vec![0.0; D_GROUPS * d_scratch_len(nb, nq * nq)],
            per_group,
            symbolic,
            l_values,
            factor_buf,
            solve_buf,
            factored: false,
            batch,
            pcg: std::array::from_fn(|_| vec![0.0; 2 * n]),
        })
    }

    /// Number of nodes.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Stored entries of the upper triangle.
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Assembles `M` and `K` for the given geometry (parallel element
    /// kernels, sequential scatter: deterministic).
    ///
    /// Per element both are GEMMs over the quadrature points:
    /// `M = V (w V)^T` and `K = [G_x | G_y] (w [G_x | G_y])^T` with `V`, `G`
    /// the basis values and physical gradients (`nb x nq2`); each local
    /// matrix is then copied from its lower triangle, so it is exactly
    /// symmetric.
    pub fn assemble(&mut self, geom: &QuadGeometry) {
        let nb = self.tab.nb();
        let nq2 = geom.nq * geom.nq;
        let tab = &self.tab;
        let pg = self.per_group;
        let sl = d_scratch_len(nb, nq2);
        self.elem
            .par_chunks_mut(2 * nb * nb * pg)
            .zip(self.kscratch.par_chunks_mut(sl))
            .enumerate()
            .for_each(|(gi, (bufs, scratch))| {
                let (vw, rest) = scratch.split_at_mut(nb * nq2);
                let (gm, gw) = rest.split_at_mut(2 * nb * nq2);
                for (el, buf) in bufs.chunks_mut(2 * nb * nb).enumerate() {
                    let e = gi * pg + el;
                    let g = &geom.records[e * nq2 * GEOM_STRIDE..(e + 1) * nq2 * GEOM_STRIDE];
                    for q in 0..nq2 {
                        let gq = &g[q * GEOM_STRIDE..(q + 1) * GEOM_STRIDE];
                        let w = gq[6];
                        let (cx, cy) = (q * nb, (nq2 + q) * nb);
                        for l in 0..nb {
                            let (dxi, deta) = (tab.dxi[q * nb + l], tab.deta[q * nb + l]);
                            let x = gq[2] * dxi + gq[4] * deta;
                            let y = gq[3] * dxi + gq[5] * deta;
                            gm[cx + l] = x;
                            gm[cy + l] = y;
                            gw[cx + l] = w * x;
                            gw[cy + l] = w * y;
                            vw[cx + l] = w * tab.val[q * nb + l];
                        }
                    }
                    let (m, kk) = buf.split_at_mut(nb * nb);
                    let v = MatRef::from_column_major_slice(&tab.val[..nb * nq2], nb, nq2);
                    gemm(
                        m,
                        v,
                        MatRef::from_column_major_slice(&*vw, nb, nq2).transpose(),
                    );
                    gemm(
                        kk,
                        MatRef::from_column_major_slice(&*gm, nb, 2 * nq2),
                        MatRef::from_column_major_slice(&*gw, nb, 2 * nq2).transpose(),
                    );
                    for a in 0..nb {
                        for b in 0..a {
                            m[b * nb + a] = m[a * nb + b];
                            kk[b * nb + a] = kk[a * nb + b];
                        }
                    }
                }
            });
        self.mass.fill(0.0);
        self.stiff.fill(0.0);
        for e in 0..self.elements.len() / nb {
            let buf = &self.elem[e * 2 * nb * nb..(e + 1) * 2 * nb * nb];
            let pos = &self.pos[e * nb * nb..(e + 1) * nb * nb];
            for (idx, &p) in pos.iter().enumerate() {
                if p != u32::MAX {
                    self.mass[p as usize] += buf[idx];
                    self.stiff[p as usize] += buf[nb * nb + idx];
                }
            }
        }
        self.factored = false;
    }

    /// Factorizes `c M + d K` (both assembled by [`DOperator::assemble`]).
    pub fn factor(&mut self, c: f64, d: f64) -> Result<(), OperatorError> {
        self.perm.gather(c, &self.mass, d, Some(&self.stiff));
        let a = self.perm.matrix();
        let stack = MemStack::new(&mut self.factor_buf);
        self.symbolic
            .factorize_numeric_llt(
                &mut self.l_values,
                a,
                Side::Lower,
                Default::default(),
                Par::Seq,
                stack,
                Default::default(),
            )
            .map_err(|e| OperatorError(format!("Cholesky of c M + d_T K: {e:?}")))?;
        self.factored = true;
        Ok(())
    }

    /// `y += M x` for the two components `x = [x0 | x1]`, `y = [y0 | y1]`
    /// (each of length n) in one pass over the matrix.
    pub fn mass_mul_add_two(&self, x: &[f64], y: &mut [f64]) {
        let n = self.n;
        let (x0, x1) = x.split_at(n);
        let (y0, y1) = y.split_at_mut(n);
        for j in 0..n {
            let (xj0, xj1) = (x0[j], x1[j]);
            let (mut a0, mut a1) = (0.0, 0.0);
            for p in self.col_ptr[j]..self.col_ptr[j + 1] {
                let i = self.row_idx[p];
                let m = self.mass[p];
                if i != j {
                    y0[i] += m * xj0;
                    y1[i] += m * xj1;
                }
                a0 += m * x0[i];
                a1 += m * x1[i];
            }
            y0[j] += a0;
            y1[j] += a1;
        }
    }

    /// Solves `(c M + d K) X = B` in place for the two columns of `rhs`
    /// (`[col0 | col1]`, each of length n).
    pub fn solve_two(&mut self, rhs: &mut [f64]) -> Result<(), OperatorError> {
        if !self.factored {
            return Err(OperatorError("solve before factor".into()));
        }
        let llt = LltRef::<usize, f64>::new(&self.symbolic, &self.l_values);
        let buf = &mut self.solve_buf;
        self.perm.solve_two_with(rhs, |w| {
            let n = w.len() / 2;
            let mat = MatMut::from_column_major_slice_mut(w, n, 2);
            llt.solve_in_place_with_conj(Conj::No, mat, Par::Seq, MemStack::new(buf));
        });
        if rhs.iter().any(|v| !v.is_finite()) {
            return Err(OperatorError(
                "the D solve produced a non-finite value".into(),
            ));
        }
        Ok(())
    }

    /// `y = (c M + d K) x` for the two components `x = [x0 | x1]` on the
    /// geometry `geom`, without the matrices (see [`DBatch`]).
    pub fn apply_two(&mut self, geom: &QuadGeometry, c: f64, d: f64, x: &[f64], y: &mut [f64]) {
        self.batch
            .apply(&self.elements, self.n, &geom.records, c, d, x, y);
    }

    /// Solves `(c M + d K) X = B` for the two columns of `b` on the geometry
    /// `geom` by preconditioned conjugate gradients, each column to the
    /// relative residual `tol`, with the held Cholesky factorization (of
    /// `c' M' + d' K'` on a nearby mesh) as the preconditioner, from the
    /// guess in `x`. `Some(iterations)` with the solution in `x`, or `None`
    /// when `max_iterations` did not reach `tol` (then `x` is not a
    /// solution and the caller factors afresh).
    #[allow(clippy::too_many_arguments)]
    pub fn solve_two_pcg(
        &mut self,
        geom: &QuadGeometry,
        c: f64,
        d: f64,
        b: &[f64],
        x: &mut [f64],
        tol: f64,
        max_iterations: usize,
    ) -> Result<Option<usize>, OperatorError> {
        if !self.factored {
            return Err(OperatorError("PCG before a factorization".into()));
        }
        let n = self.n;
        let [mut r, mut z, mut p, mut q] = std::mem::take(&mut self.pcg);
        // r = b - A x
        self.apply_two(geom, c, d, x, &mut q);
        for ((ri, &bi), &qi) in r.iter_mut().zip(b).zip(&q) {
            *ri = bi - qi;
        }
        let norm2 = |v: &[f64]| -> [f64; 2] {
            let (a, b) = v.split_at(n);
            [dot(a, a), dot(b, b)]
        };
        let bn = norm2(b);
        let done = |r: &[f64]| {
            let rn = norm2(r);
            (0..2).all(|j| rn[j] <= tol * tol * bn[j])
        };
        let mut out = None;
        let mut rz = [0.0; 2];
        for it in 0..=max_iterations {
            if done(&r) {
                out = Some(it);
                break;
            }
            if it == max_iterations {
                break;
            }
            z.copy_from_slice(&r);
            self.solve_two(&mut z)?;
            let rz_new = [dot(&r[..n], &z[..n]), dot(&r[n..], &z[n..])];
            for j in 0..2 {
                let beta = if it == 0 || rz[j] == 0.0 {
                    0.0
                } else {
                    rz_new[j] / rz[j]
                };
                let (pj, zj) = (&mut p[j * n..(j + 1) * n], &z[j * n..(j + 1) * n]);
                for (pi, &zi) in pj.iter_mut().zip(zj) {
                    *pi = zi + beta * *pi;
                }
            }
            rz = rz_new;
            self.apply_two(geom, c, d, &p, &mut q);
            for j in 0..2 {
                let s = j * n..(j + 1) * n;
                let pq = dot(&p[s.clone()], &q[s.clone()]);
                // a column already solved exactly has r = 0, so rz = 0
                let alpha = if pq > 0.0 { rz[j] / pq } else { 0.0 };
                for ((xi, ri), (&pi, &qi)) in x[s.clone()]
                    .iter_mut()
                    .zip(&mut r[s.clone()])
                    .zip(p[s.clone()].iter().zip(&q[s]))
                {
                    *xi += alpha * pi;
                    *ri -= alpha * qi;
                }
            }
        }
        self.pcg = [r, z, p, q];
        if x.iter().any(|v| !v.is_finite()) {
            return Ok(None);
        }
        Ok(out)
    }

    /// Assembles `b_i = int phi_i F` from `F` at the quadrature points
    /// (`f`: 2 per point) into `out` (`[b11 | b12]`, 2n), parallel element
    /// kernels into `scratch` (`2 nb` per element), sequential scatter.
    pub fn load_vector(
        &self,
        geom: &QuadGeometry,
        f: &[f64],
        scratch: &mut [f64],
        out: &mut [f64],
    ) {
        let nb = self.tab.nb();
        let nq2 = geom.nq * geom.nq;
        let tab = &self.tab;
        scratch
            .par_chunks_mut(2 * nb)
            .enumerate()
            .for_each(|(e, be)| {
                be.fill(0.0);
                for q in 0..nq2 {
                    let gq = e * nq2 + q;
                    let w = geom.records[gq * GEOM_STRIDE + 6];
                    let (f0, f1) = (w * f[2 * gq], w * f[2 * gq + 1]);
                    for l in 0..nb {
                        let v = tab.val[q * nb + l];
                        be[l] += v * f0;
                        be[nb + l] += v * f1;
                    }
                }
            });
        out.fill(0.0);
        let n = self.n;
        for e in 0..self.elements.len() / nb {
            let be = &scratch[e * 2 * nb..(e + 1) * 2 * nb];
            for l in 0..nb {
                let i = self.elements[e * nb + l] as usize;
                out[i] += be[l];
                out[n + i] += be[nb + l];
            }
        }
    }
}

/// Elements are assembled in this many contiguous groups, each with its own
/// scratch (the result does not depend on the grouping).
const D_GROUPS: usize = 8;

/// Scratch per group: `w V`, `G`, `w G`.
fn d_scratch_len(nb: usize, nq2: usize) -> usize {
    5 * nb * nq2
}

/// The D system's Cholesky by default: simplicial (its PCG makes three
/// two-column triangular solves per step: 0.42 to 0.52 ms per step against
/// 0.54 to 0.61 supernodal, `activenem bench step` at k = 3 on 24 x 4).
pub const DEFAULT_FACTORIZATION: faer::sparse::linalg::SupernodalThreshold =
    faer::sparse::linalg::SupernodalThreshold::FORCE_SIMPLICIAL;

/// `c M + d K` applied without the matrices, batched over all elements:
/// with `B = [V; D_xi; D_eta]` (`3 nq2 x nb`: the basis values and
/// reference derivatives at the points), `G = B U` for the local vectors
/// of every element and component (`U`, `nb x 2 n_e`), then per point
/// `c w u` and `d w J^-1 J^-T` applied to the reference gradient, then
/// `Y = B^T G`: two GEMMs and a pass over the points.
struct DBatch {
    nb: usize,
    nq2: usize,
    b_ref: Vec<f64>,
    u: Vec<f64>,
    g: Vec<f64>,
    y: Vec<f64>,
}

impl DBatch {
    fn new(tab: &Tabulation, ne: usize) -> Self {
        let nb = tab.nb();
        let nq2 = tab.nq * tab.nq;
        let b_ref = tab.stacked(&[&tab.val, &tab.dxi, &tab.deta]);
        Self {
            nb,
            nq2,
            b_ref,
            u: vec![0.0; nb * 2 * ne],
            g: vec![0.0; 3 * nq2 * 2 * ne],
            y: vec![0.0; nb * 2 * ne],
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn apply(
        &mut self,
        elements: &[u32],
        n: usize,
        records: &[f64],
        c: f64,
        d: f64,
        x: &[f64],
        out: &mut [f64],
    ) {
        let (nb, nq2) = (self.nb, self.nq2);
        let ne = elements.len() / nb;
        for (e, conn) in elements.chunks_exact(nb).enumerate() {
            for comp in 0..2 {
                let col = &mut self.u[(2 * e + comp) * nb..(2 * e + comp + 1) * nb];
                for (u, &i) in col.iter_mut().zip(conn) {
                    *u = x[comp * n + i as usize];
                }
            }
        }
        let b = MatRef::from_column_major_slice(&self.b_ref, 3 * nq2, nb);
        gemm(
            &mut self.g,
            b,
            MatRef::from_column_major_slice(&self.u, nb, 2 * ne),
        );
        for (col, gc) in self.g.chunks_exact_mut(3 * nq2).enumerate() {
            let e = col / 2;
            let (val, rest) = gc.split_at_mut(nq2);
            let (ga, gb) = rest.split_at_mut(nq2);
            let rec = &records[e * nq2 * GEOM_STRIDE..(e + 1) * nq2 * GEOM_STRIDE];
            for (q, g) in rec.chunks_exact(GEOM_STRIDE).enumerate() {
                let w = g[6];
                let gx = g[2] * ga[q] + g[4] * gb[q];
                let gy = g[3] * ga[q] + g[5] * gb[q];
                let (gx, gy) = (d * w * gx, d * w * gy);
                val[q] *= c * w;
                ga[q] = g[2] * gx + g[3] * gy;
                gb[q] = g[4] * gx + g[5] * gy;
            }
        }
        gemm(
            &mut self.y,
            b.transpose(),
            MatRef::from_column_major_slice(&self.g, 3 * nq2, 2 * ne),
        );
        out.fill(0.0);
        for (e, conn) in elements.chunks_exact(nb).enumerate() {
            for comp in 0..2 {
                let col = &self.y[(2 * e + comp) * nb..(2 * e + comp + 1) * nb];
                for (&y, &i) in col.iter().zip(conn) {
                    out[comp * n + i as usize] += y;
                }
            }
        }
    }
}
