//! The element kernels of the Stokes system and their helpers: the
//! physical gradients of the basis, the per-element matrices in groups,
//! the reduction of the ring next to the object to the rigid DOFs, and the
//! symmetric matrix-vector product of the refinement step.

use super::*;

/// The rotation mode's values at the object nodes, `a e_perp(phi)` at node
/// `j` of angular element `e_theta` (`[e_theta (k + 1) + j]`).
pub(super) fn levers_into(mesh: &Mesh, x_o: Vec2, out: &mut [[f64; 2]]) {
    let k1 = mesh.k + 1;
    for et in 0..mesh.n_theta {
        for j in 0..k1 {
            let phi = mesh.angle_at(x_o, et, mesh.gll[j]).0;
            out[et * k1 + j] = [-mesh.radius * phi.sin(), mesh.radius * phi.cos()];
        }
    }
}

pub(super) fn sym(g: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
    let o = 0.5 * (g[0][1] + g[1][0]);
    [[g[0][0], o], [o, g[1][1]]]
}

/// Length of an element's prepared data: the weighted viscosity `D`
/// (6 per point) and the right-hand side (`nfull`, last). The geometry at
/// the points (the mesh's records) and the reference tabulations complete
/// it. Keeping the per-element data this small (3.7 KB at k = 3 against
/// 14 KB with the physical gradients stored) lets the matrix-free operator
/// and the factorization share the L2 cache in GMRES.
pub(super) fn data_len(k: usize, nq: usize) -> usize {
    let (nbv, nbp, nq2) = ((k + 1) * (k + 1), k * k, nq * nq);
    6 * nq2 + 2 * nbv + nbp
}

/// Physical gradients of the velocity basis at one point from the
/// reference ones and the geometry record `g` (`g_x = g2 d_xi + g4 d_eta`,
/// `g_y = g3 d_xi + g5 d_eta`).
#[inline(always)]
pub(super) fn physical_gradients(
    g: &[f64],
    dxi: &[f64],
    deta: &[f64],
    lx: &mut [f64],
    ly: &mut [f64],
) {
    for (((x, y), &a), &b) in lx.iter_mut().zip(ly.iter_mut()).zip(dxi).zip(deta) {
        *x = g[2] * a + g[4] * b;
        *y = g[3] * a + g[5] * b;
    }
}

/// First stage of the element kernel: at every point the weighted
/// viscosity `D = w (diag(2, 2, 1) + beta C)` in engineering-strain form
/// (`d00, d01, d02, d11, d12, d22`), and the element right-hand side's
/// body force part `int f . v` (local order velocity `2 l + c`, then
/// pressure; the stress part `-int sigma_f : grad v` follows for all
/// elements at once, [`matfree::BatchWork::subtract_stress`]). Both the
/// element matrix ([`matrix_kernel`]) and the
/// matrix-free operator ([`matfree`]) are built from it, with the
/// geometry records and the reference tabulations.
#[allow(clippy::too_many_arguments)]
pub(super) fn prepare_kernel(
    k: usize,
    tv: &Tabulation,
    geom: &[f64],
    beta: f64,
    s: Option<&[f64]>,
    body: Option<&[f64]>,
    data: &mut [f64],
) {
    let nbv = (k + 1) * (k + 1);
    let nq2 = tv.nq * tv.nq;
    let (dq, f) = data.split_at_mut(6 * nq2);
    f.fill(0.0);
    for q in 0..nq2 {
        let g = &geom[q * GEOM_STRIDE..(q + 1) * GEOM_STRIDE];
        let w = g[6];
        let mut d = [[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 1.0]];
        if let Some(s) = s {
            let s = &s[q * 5..q * 5 + 5];
            let c = [[s[0], s[2], s[1]], [s[2], s[4], s[3]], [s[1], s[3], s[2]]];
            for a in 0..3 {
                for b in 0..3 {
                    d[a][b] += beta * c[a][b];
                }
            }
        }
        for a in 0..3 {
            for b in 0..3 {
                d[a][b] *= w;
            }
        }
        dq[6 * q..6 * q + 6]
            .copy_from_slice(&[d[0][0], d[0][1], d[0][2], d[1][1], d[1][2], d[2][2]]);
        if let Some(bf) = body {
            let bf = &bf[q * 2..q * 2 + 2];
            for l in 0..nbv {
                let v = w * tv.val[q * nbv + l];
                f[2 * l] += v * bf[0];
                f[2 * l + 1] += v * bf[1];
            }
        }
    }
}

/// Second stage: the full local matrix (row-major, `nfull x nfull`) and
/// rhs into `buf` from the prepared `data`.
///
/// The strain rows are `B(l, x) = (g_x, 0, g_y)` and `B(l, y) = (0, g_y,
/// g_x)`, so every velocity block is a sum of `g_a(l) C_ab g_b(m)` terms:
/// one GEMM `L R^T` with `L = [G_x | G_y]` (`nbv x 2 nq2`) and `R` the three
/// blocks `xx`, `yx`, `yy` stacked (`3 nbv x 2 nq2`), half the flops of
/// `B^T (D B)` with the zeros of `B` stored. `K_xy = K_yx^T`, and `K_xx`,
/// `K_yy` are copied from their lower triangles, so the local matrix is
/// exactly symmetric. The pressure coupling `-int psi_m g_c(l)` is the GEMM
/// `P G_c^T`.
#[allow(clippy::too_many_arguments)]
pub(super) fn matrix_kernel(
    k: usize,
    tv: &Tabulation,
    tp: &Tabulation,
    geom: &[f64],
    data: &[f64],
    buf: &mut [f64],
    scratch: &mut [f64],
) {
    let nbv = (k + 1) * (k + 1);
    let nbp = k * k;
    let nv = 2 * nbv;
    let nfull = nv + nbp;
    let nq2 = tv.nq * tv.nq;
    let ncol = 2 * nq2;
    let r3 = 3 * nbv;
    let dq = &data[..6 * nq2];
    let (kmat, f) = buf.split_at_mut(nfull * nfull);
    f.copy_from_slice(&data[data.len() - nfull..]);
    let (rm, rest) = scratch.split_at_mut(r3 * ncol);
    let (kv, rest) = rest.split_at_mut(nbv * r3);
    let (bp, rest) = rest.split_at_mut(nbp * nv);
    let (lm, rest) = rest.split_at_mut(nbv * ncol);
    let pm = &mut rest[..nbp * nq2];
    // L = [G_x | G_y] (column q: the basis gradients at point q) and
    // P = -w psi
    {
        let (lxs, lys) = lm.split_at_mut(nq2 * nbv);
        for q in 0..nq2 {
            let g = &geom[q * GEOM_STRIDE..(q + 1) * GEOM_STRIDE];
            physical_gradients(
                g,
                &tv.dxi[q * nbv..(q + 1) * nbv],
                &tv.deta[q * nbv..(q + 1) * nbv],
                &mut lxs[q * nbv..(q + 1) * nbv],
                &mut lys[q * nbv..(q + 1) * nbv],
            );
            for (pq, &v) in pm[q * nbp..(q + 1) * nbp]
                .iter_mut()
                .zip(&tp.val[q * nbp..(q + 1) * nbp])
            {
                *pq = -g[6] * v;
            }
        }
    }
    let (lm, pm) = (&*lm, &*pm);
    for q in 0..nq2 {
        let d = &dq[6 * q..6 * q + 6];
        let (d00, d01, d02, d11, d12, d22) = (d[0], d[1], d[2], d[3], d[4], d[5]);
        let lx = &lm[q * nbv..(q + 1) * nbv];
        let ly = &lm[(nq2 + q) * nbv..(nq2 + q + 1) * nbv];
        let (lo, hi) = rm.split_at_mut(nq2 * r3);
        let rx = &mut lo[q * r3..(q + 1) * r3];
        let ry = &mut hi[q * r3..(q + 1) * r3];
        let (rx0, rx12) = rx.split_at_mut(nbv);
        let (rx1, rx2) = rx12.split_at_mut(nbv);
        let (ry0, ry12) = ry.split_at_mut(nbv);
        let (ry1, ry2) = ry12.split_at_mut(nbv);
        for l in 0..nbv {
            let (x, y) = (lx[l], ly[l]);
            // xx: g_x (D00 x + D02 y) + g_y (D20 x + D22 y)
            rx0[l] = d00 * x + d02 * y;
            ry0[l] = d02 * x + d22 * y;
            // yx (row y, column x): g_x (D20 x + D22 y) + g_y (D10 x + D12 y)
            rx1[l] = d02 * x + d22 * y;
            ry1[l] = d01 * x + d12 * y;
            // yy: g_x (D21 y + D22 x) + g_y (D11 y + D12 x)
            rx2[l] = d12 * y + d22 * x;
            ry2[l] = d11 * y + d12 * x;
        }
    }
    {
        let lhs = MatRef::from_column_major_slice(lm, nbv, ncol);
        let rhs = MatRef::from_column_major_slice(&*rm, r3, ncol);
        gemm(kv, lhs, rhs.transpose());
    }
    {
        let p = MatRef::from_column_major_slice(pm, nbp, nq2);
        let l = MatRef::from_column_major_slice(lm, nbv, ncol);
        let (bx, by) = bp.split_at_mut(nbp * nbv);
        gemm(bx, p, l.subcols(0, nq2).transpose());
        gemm(by, p, l.subcols(nq2, nq2).transpose());
    }
    // kv column-major nbv x 3 nbv: block b, entry (l, m) at l + nbv (b nbv + m).
    let kb = |b: usize, l: usize, m: usize| kv[l + nbv * (b * nbv + m)];
    for l in 0..nbv {
        let (rx, ry) = ((2 * l) * nfull, (2 * l + 1) * nfull);
        for m in 0..nbv {
            let (xx, yy) = if m <= l {
                (kb(0, l, m), kb(2, l, m))
            } else {
                (kb(0, m, l), kb(2, m, l))
            };
            kmat[rx + 2 * m] = xx;
            kmat[rx + 2 * m + 1] = kb(1, m, l);
            kmat[ry + 2 * m] = kb(1, l, m);
            kmat[ry + 2 * m + 1] = yy;
        }
        for m in 0..nbp {
            let (x, y) = (bp[m + nbp * l], bp[nbp * nbv + m + nbp * l]);
            kmat[rx + nv + m] = x;
            kmat[ry + nv + m] = y;
            let prow = (nv + m) * nfull;
            kmat[prow + 2 * l] = x;
            kmat[prow + 2 * l + 1] = y;
        }
    }
    for m in 0..nbp {
        let prow = (nv + m) * nfull;
        kmat[prow + nv..prow + nfull].fill(0.0);
    }
}

/// Scratch length per matrix-kernel invocation.
pub(super) fn kernel_scratch_len(k: usize, nq: usize) -> usize {
    let nbv = (k + 1) * (k + 1);
    let nbp = k * k;
    let nq2 = nq * nq;
    3 * nbv * 2 * nq2 + 3 * nbv * nbv + 2 * nbp * nbv + nbv * 2 * nq2 + nbp * nq2
}

/// Elements are processed in this many contiguous groups, each with its own
/// scratch (results do not depend on the grouping).
pub(super) const N_GROUPS: usize = 8;

/// Relative residual above which a solve is refined (see `solve_refined`).
pub(super) const REFINE_ABOVE: f64 = 1e-12;

/// `out = A v` for the exactly symmetric `A` stored with both triangles in
/// CSC: `A v = A^T v`, one dot product per column (no scattered writes).
/// One thread: split over rayon it was slower (measured, 2 cores).
pub(super) fn sym_matvec(cp: &[usize], ri: &[usize], vals: &[f64], v: &[f64], out: &mut [f64]) {
    for (c, oc) in out.iter_mut().enumerate() {
        let (p0, p1) = (cp[c], cp[c + 1]);
        let mut acc = 0.0;
        for (&r, &a) in ri[p0..p1].iter().zip(&vals[p0..p1]) {
            acc += a * v[r];
        }
        *oc = acc;
    }
}

/// Reduce a ring-0 element's full system to the layout of its targets:
/// object velocity DOFs (local nodes with `i = 0`) replaced by the rigid
/// DOFs at the end.
pub(super) fn reduce_ring0(k: usize, full: &[f64], lever: &[[f64; 2]], out: &mut [f64]) {
    let k1 = k + 1;
    let nbv = k1 * k1;
    let nbp = k * k;
    let nfull = 2 * nbv + nbp;
    let nred = nfull - 2 * k1 + 3;
    let (km, f) = full.split_at(nfull * nfull);
    let (ko, fo) = out.split_at_mut(nred * nred);
    // kept full indices in order
    let mut keep = [0usize; 2 * MAX_NB + MAX_NB];
    let mut nk = 0;
    for l in 0..nbv {
        if l % k1 != 0 {
            keep[nk] = 2 * l;
            keep[nk + 1] = 2 * l + 1;
            nk += 2;
        }
    }
    for m in 0..nbp {
        keep[nk] = 2 * nbv + m;
        nk += 1;
    }
    debug_assert_eq!(nk + 3, nred);
    // object DOFs with their rigid coefficients
    let tcoef = |j: usize, c: usize| -> [f64; 3] {
        [
            if c == 0 { 1.0 } else { 0.0 },
            if c == 1 { 1.0 } else { 0.0 },
            lever[j][c],
        ]
    };
    // K T for the rigid columns, for every full row.
    // kt[row][r] = sum_o K[row][o] T[o][r]
    let mut kt = [[0.0; 3]; 2 * MAX_NB + MAX_NB];
    for (row, ktr) in kt.iter_mut().enumerate().take(nfull) {
        let mut acc = [0.0; 3];
        for j in 0..k1 {
            for c in 0..2 {
                let o = 2 * (j * k1) + c;
                let v = km[row * nfull + o];
                let t = tcoef(j, c);
                for r in 0..3 {
                    acc[r] += v * t[r];
                }
            }
        }
        *ktr = acc;
    }
    for a in 0..nk {
        let ra = keep[a];
        for b in 0..nk {
            ko[a * nred + b] = km[ra * nfull + keep[b]];
        }
        for r in 0..3 {
            ko[a * nred + nk + r] = kt[ra][r];
        }
        fo[a] = f[ra];
    }
    // rigid rows: T^T K
    for r in 0..3 {
        let mut fr = 0.0;
        let mut rowacc = [0.0; 2 * MAX_NB + MAX_NB];
        let mut rr = [0.0; 3];
        for j in 0..k1 {
            for c in 0..2 {
                let o = 2 * (j * k1) + c;
                let t = tcoef(j, c)[r];
                if t == 0.0 {
                    continue;
                }
                for (b, &kb) in keep[..nk].iter().enumerate() {
                    rowacc[b] += t * km[o * nfull + kb];
                }
                for s in 0..3 {
                    rr[s] += t * kt[o][s];
                }
                fr += t * f[o];
            }
        }
        ko[(nk + r) * nred..(nk + r) * nred + nk].copy_from_slice(&rowacc[..nk]);
        for s in 0..3 {
            ko[(nk + r) * nred + nk + s] = rr[s];
        }
        fo[nk + r] = fr;
    }
    // T^T K T is symmetric; make its rounding symmetric too.
    for r in 0..3 {
        for s in 0..r {
            let (i, j) = ((nk + r) * nred + nk + s, (nk + s) * nred + nk + r);
            let v = 0.5 * (ko[i] + ko[j]);
            ko[i] = v;
            ko[j] = v;
        }
    }
}
