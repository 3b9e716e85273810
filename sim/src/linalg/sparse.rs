//! Sparse direct solvers for the fixed-pattern saddle-point system: faer's
//! supernodal LU (partial pivoting, COLAMD) or a sign-regularized LDL^T with
//! AMD (velocity and rigid pivots +, pressure pivots -), each analysed once
//! and refactored numerically in preallocated storage.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LdltRef, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::linalg::lu::{LuRef, NumericLu, SymbolicLu, factorize_symbolic_lu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

/// Which sparse direct method factors the system.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinearSolver {
    /// LU with partial pivoting (robust, slower).
    Lu,
    /// LDL^T with AMD and sign-guided dynamic regularization, followed by
    /// iterative refinement; falls back to LU if the residual check fails.
    Ldlt,
}

pub(crate) struct LuState {
    symbolic: SymbolicLu<usize>,
    numeric: NumericLu<usize, f64>,
    factor_buf: MemBuffer,
    solve_buf: MemBuffer,
}

pub(crate) struct LdltState {
    perm: PermutedLower,
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
    signs: Vec<i8>,
    factor_buf: MemBuffer,
    solve_buf: MemBuffer,
    /// The solves by plain loops (`None` for a simplicial factorization).
    plan: Option<SupernodalSolve>,
    /// Room for the longest supernode pattern.
    tmp: Vec<f64>,
}

/// The triangular solves of a supernodal `L D L^T` by plain loops over its
/// supernodes, with the factor copied out of faer's storage after every
/// numeric factorization.
///
/// faer's solve calls a dense triangular solve and a matrix product per
/// supernode. At k = 3 on 32 x 4 (2,690 unknowns) the factor has 190
/// supernodes of 14 columns and 42 rows below on average (172,251 stored
/// entries); there the calls cost more than the arithmetic. Timed with a
/// throwaway probe around the GMRES preconditioner in the time stepper
/// (t = 0 to 32): 225 to 230 us per solve with faer's, 180 us with these
/// loops, in runs whose operator application took 100 us. The result
/// equals faer's to rounding (test `plain_supernodal_solves_match_faer`).
struct SupernodalSolve {
    /// Per supernode: first column, columns, pattern offset, pattern length,
    /// value offset.
    nodes: Vec<[usize; 5]>,
    /// Rows below each supernode's diagonal block.
    pattern: Vec<u32>,
    /// Each supernode's `(ncols + npattern) x ncols` block, column-major
    /// (unit lower diagonal block, then the rows of its pattern).
    vals: Vec<f64>,
    /// `1 / D`.
    inv_d: Vec<f64>,
}

impl SupernodalSolve {
    fn new(
        sym: &faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky<usize>,
    ) -> Self {
        let values = vec![0.0; sym.len_val()];
        let l = faer::sparse::linalg::cholesky::supernodal::SupernodalLdltRef::new(sym, &values);
        let mut nodes = Vec::with_capacity(sym.n_supernodes());
        let mut pattern = Vec::new();
        let mut off = 0;
        for s in 0..sym.n_supernodes() {
            let sn = l.supernode(s);
            let nc = sn.val().ncols();
            let pat = sn.pattern();
            nodes.push([sn.start(), nc, pattern.len(), pat.len(), off]);
            pattern.extend(pat.iter().map(|&i| i as u32));
            off += (nc + pat.len()) * nc;
        }
        Self {
            nodes,
            pattern,
            vals: vec![0.0; off],
            inv_d: vec![0.0; sym.nrows()],
        }
    }

    /// Copies the factor out of faer's values.
    fn load(
        &mut self,
        sym: &faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky<usize>,
        values: &[f64],
    ) {
        let l = faer::sparse::linalg::cholesky::supernodal::SupernodalLdltRef::new(sym, values);
        for (s, &[start, nc, _, np, off]) in self.nodes.iter().enumerate() {
            let m = l.supernode(s).val();
            let nr = nc + np;
            for c in 0..nc {
                for r in 0..nr {
                    self.vals[off + c * nr + r] = m[(r, c)];
                }
                self.inv_d[start + c] = 1.0 / m[(c, c)];
            }
        }
    }

    /// `x <- (L D L^T)^-1 x` in the factor's (permuted) order; `tmp` holds
    /// at least the longest pattern.
    fn solve(&self, x: &mut [f64], tmp: &mut [f64]) {
        // L y = x: per supernode its unit lower block, then the rows below
        // as a dense product into `tmp` and one scatter
        for &[start, nc, po, np, off] in &self.nodes {
            let nr = nc + np;
            let pat = &self.pattern[po..po + np];
            let t = &mut tmp[..np];
            t.fill(0.0);
            for c in 0..nc {
                let col = &self.vals[off + c * nr..off + (c + 1) * nr];
                let xc = x[start + c];
                for r in c + 1..nc {
                    x[start + r] -= col[r] * xc;
                }
                for (ti, &v) in t.iter_mut().zip(&col[nc..]) {
                    *ti += v * xc;
                }
            }
            for (&i, &ti) in pat.iter().zip(t.iter()) {
                x[i as usize] -= ti;
            }
        }
        // D z = y
        for (xi, &d) in x.iter_mut().zip(&self.inv_d) {
            *xi *= d;
        }
        // L^T x = z: one gather of the rows below, dense dot products
        for &[start, nc, po, np, off] in self.nodes.iter().rev() {
            let nr = nc + np;
            let pat = &self.pattern[po..po + np];
            let t = &mut tmp[..np];
            for (ti, &i) in t.iter_mut().zip(pat) {
                *ti = x[i as usize];
            }
            for c in (0..nc).rev() {
                let col = &self.vals[off + c * nr..off + (c + 1) * nr];
                let mut acc = 0.0;
                for (&ti, &v) in t.iter().zip(&col[nc..]) {
                    acc += v * ti;
                }
                for r in c + 1..nc {
                    acc += col[r] * x[start + r];
                }
                x[start + c] -= acc;
            }
        }
    }
}

/// The threshold the fill-reducing order is computed under: the order (AMD)
/// does not depend on it, only the symbolic factorization does.
const ORDERING_THRESHOLD: SupernodalThreshold = SupernodalThreshold::FORCE_SUPERNODAL;

pub(crate) fn sym<'a>(
    n: usize,
    col_ptr: &'a [usize],
    row_idx: &'a [usize],
) -> SymbolicSparseColMatRef<'a, usize> {
    SymbolicSparseColMatRef::new_checked(n, n, col_ptr, None, row_idx)
}

/// A symmetric matrix's lower triangle in a fill-reducing order, stored
/// once so the numeric factorizations take it as is.
///
/// faer permutes its input matrix on every numeric factorization (it does
/// not keep the permuted pattern); `perf` showed that at 8% of a time step.
/// Here the AMD order is computed once, the permuted lower pattern is built
/// once with a map from each of its entries to the caller's storage, and
/// each refactorization gathers the values (`n_lower` loads) and factors
/// with the identity order.
pub(crate) struct PermutedLower {
    n: usize,
    /// The permuted lower pattern (its invariants checked once).
    pattern: SymbolicSparseColMat<usize>,
    /// Caller's storage position of each permuted entry.
    map: Vec<usize>,
    /// `fwd[i']` = original index of permuted index `i'`.
    fwd: Vec<usize>,
    /// `inv[i]` = permuted index of original index `i`.
    inv: Vec<usize>,
    /// Gathered values.
    values: Vec<f64>,
    /// Permuted right-hand sides for the solves (room for two).
    work: Vec<f64>,
}

impl PermutedLower {
    /// From a CSC pattern holding both triangles (`full`) or one of them, in
    /// the order AMD finds for it.
    pub(crate) fn new(
        n: usize,
        col_ptr: &[usize],
        row_idx: &[usize],
        full: bool,
    ) -> Result<Self, String> {
        let side = if full { Side::Lower } else { Side::Upper };
        let amd = factorize_symbolic_cholesky(
            sym(n, col_ptr, row_idx),
            side,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: ORDERING_THRESHOLD,
                ..Default::default()
            },
        )
        .map_err(|e| format!("{e:?}"))?;
        let (fwd, inv): (Vec<usize>, Vec<usize>) = match amd.perm() {
            Some(p) => {
                let (f, i) = p.arrays();
                (f.to_vec(), i.to_vec())
            }
            None => ((0..n).collect(), (0..n).collect()),
        };
        let mut cols: Vec<Vec<(usize, usize)>> = vec![Vec::new(); n];
        for j in 0..n {
            for p in col_ptr[j]..col_ptr[j + 1] {
                let (a, b) = (inv[row_idx[p]], inv[j]);
                if full && a < b {
                    continue;
                }
                let (r, c) = (a.max(b), a.min(b));
                cols[c].push((r, p));
            }
        }
        let mut pc = Vec::with_capacity(n + 1);
        let mut pr = Vec::new();
        let mut map = Vec::new();
        pc.push(0);
        for c in &mut cols {
            c.sort_unstable();
            for w in c.windows(2) {
                if w[0].0 == w[1].0 {
                    return Err(format!("duplicate entry in row {}", w[0].0));
                }
            }
            pr.extend(c.iter().map(|e| e.0));
            map.extend(c.iter().map(|e| e.1));
            pc.push(pr.len());
        }
        let values = vec![0.0; pr.len()];
        Ok(Self {
            n,
            pattern: SymbolicSparseColMat::new_checked(n, n, pc, None, pr),
            map,
            fwd,
            inv,
            values,
            work: vec![0.0; 2 * n],
        })
    }

    /// The permuted lower pattern.
    pub(crate) fn symbolic(&self) -> SymbolicSparseColMatRef<'_, usize> {
        self.pattern.as_ref()
    }

    /// Symbolic Cholesky of the permuted pattern (identity order, so the
    /// numeric factorization permutes nothing). faer's symbolic phase reads
    /// an identity-ordered input as the upper triangle, so it is given the
    /// transpose of the stored lower one. Supernodal or simplicial as
    /// `threshold` says.
    pub(crate) fn analyse(
        &self,
        threshold: SupernodalThreshold,
    ) -> Result<SymbolicCholesky<usize>, String> {
        let lower = self.symbolic();
        let mut cols: Vec<Vec<usize>> = vec![Vec::new(); self.n];
        for c in 0..self.n {
            for r in lower.row_idx_of_col(c) {
                cols[r].push(c);
            }
        }
        let mut pc = Vec::with_capacity(self.n + 1);
        let mut pr = Vec::new();
        pc.push(0);
        for c in &mut cols {
            c.sort_unstable();
            pr.extend_from_slice(c);
            pc.push(pr.len());
        }
        let upper = SymbolicSparseColMat::new_checked(self.n, self.n, pc, None, pr);
        factorize_symbolic_cholesky(
            upper.as_ref(),
            Side::Upper,
            SymmetricOrdering::Identity,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: threshold,
                ..Default::default()
            },
        )
        .map_err(|e| format!("{e:?}"))
    }

    /// Gathers `a = c x + d y` (caller's storage) into the permuted lower
    /// values; `y` may be absent (`d` ignored).
    pub(crate) fn gather(&mut self, c: f64, x: &[f64], d: f64, y: Option<&[f64]>) {
        match y {
            None => {
                for (v, &p) in self.values.iter_mut().zip(&self.map) {
                    *v = c * x[p];
                }
            }
            Some(y) => {
                for (v, &p) in self.values.iter_mut().zip(&self.map) {
                    *v = c * x[p] + d * y[p];
                }
            }
        }
    }

    /// The matrix for the numeric factorization.
    pub(crate) fn matrix(&self) -> SparseColMatRef<'_, usize, f64> {
        SparseColMatRef::new(self.symbolic(), &self.values)
    }

    /// Permute the signs of the original unknowns.
    pub(crate) fn permute_signs(&self, signs: &[i8]) -> Vec<i8> {
        self.fwd.iter().map(|&i| signs[i]).collect()
    }

    /// Solve in place for `x` in the original order with `solve` acting on
    /// the permuted vector.
    pub(crate) fn solve_with(&mut self, x: &mut [f64], solve: impl FnOnce(&mut [f64])) {
        let w = &mut self.work[..self.n];
        for (wi, &i) in w.iter_mut().zip(&self.fwd) {
            *wi = x[i];
        }
        solve(w);
        for (xi, &ip) in x.iter_mut().zip(&self.inv) {
            *xi = w[ip];
        }
    }

    /// Two columns `[x0 | x1]` at once.
    pub(crate) fn solve_two_with(&mut self, x: &mut [f64], solve: impl FnOnce(&mut [f64])) {
        let n = self.n;
        let w = &mut self.work;
        for c in 0..2 {
            for (wi, &i) in w[c * n..(c + 1) * n].iter_mut().zip(&self.fwd) {
                *wi = x[c * n + i];
            }
        }
        solve(w);
        for c in 0..2 {
            for (xi, &ip) in x[c * n..(c + 1) * n].iter_mut().zip(&self.inv) {
                *xi = w[c * n + ip];
            }
        }
    }
}

impl LuState {
    pub(crate) fn new(n: usize, col_ptr: &[usize], row_idx: &[usize]) -> Result<Self, String> {
        let symbolic = factorize_symbolic_lu(sym(n, col_ptr, row_idx), Default::default())
            .map_err(|e| format!("{e:?}"))?;
        let factor_buf = MemBuffer::new(
            symbolic.factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default()),
        );
        let solve_buf = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq));
        Ok(LuState {
            symbolic,
            numeric: NumericLu::new(),
            factor_buf,
            solve_buf,
        })
    }

    pub(crate) fn factor(
        &mut self,
        n: usize,
        col_ptr: &[usize],
        row_idx: &[usize],
        values: &[f64],
    ) -> Result<(), String> {
        let mat = SparseColMatRef::new(sym(n, col_ptr, row_idx), values);
        self.symbolic
            .factorize_numeric_lu(
                &mut self.numeric,
                mat,
                Par::Seq,
                MemStack::new(&mut self.factor_buf),
                Default::default(),
            )
            .map(|_| ())
            .map_err(|e| format!("{e:?}"))
    }

    pub(crate) fn solve(&mut self, x: &mut [f64]) {
        let n = x.len();
        LuRef::new_unchecked(&self.symbolic, &self.numeric).solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(x, n, 1),
            Par::Seq,
            MemStack::new(&mut self.solve_buf),
        );
    }
}

impl LdltState {
    pub(crate) fn new(
        n: usize,
        col_ptr: &[usize],
        row_idx: &[usize],
        signs: Vec<i8>,
        threshold: SupernodalThreshold,
    ) -> Result<Self, String> {
        let perm = PermutedLower::new(n, col_ptr, row_idx, true)?;
        let symbolic = perm.analyse(threshold)?;
        let factor_buf = MemBuffer::new(
            symbolic.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default()),
        );
        let solve_buf = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq));
        let values = vec![0.0; symbolic.len_val()];
        let signs = perm.permute_signs(&signs);
        let plan = match symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(s) => Some(SupernodalSolve::new(s)),
            SymbolicCholeskyRaw::Simplicial(_) => None,
        };
        Ok(LdltState {
            perm,
            symbolic,
            values,
            signs,
            factor_buf,
            solve_buf,
            tmp: vec![
                0.0;
                plan.as_ref()
                    .map_or(0, |p| p.nodes.iter().map(|n| n[3]).max().unwrap_or(0))
            ],
            plan,
        })
    }

    /// Numeric LDL^T of the matrix whose full-pattern values are `values`.
    pub(crate) fn factor(&mut self, values: &[f64], scale: f64) -> Result<(), String> {
        self.perm.gather(1.0, values, 0.0, None);
        self.symbolic
            .factorize_numeric_ldlt(
                &mut self.values,
                self.perm.matrix(),
                Side::Lower,
                LdltRegularization {
                    dynamic_regularization_signs: Some(&self.signs),
                    dynamic_regularization_delta: 1e-10 * scale,
                    dynamic_regularization_epsilon: 1e-13 * scale,
                },
                Par::Seq,
                MemStack::new(&mut self.factor_buf),
                Default::default(),
            )
            .map(|_| ())
            .map_err(|e| format!("{e:?}"))?;
        if let (Some(plan), SymbolicCholeskyRaw::Supernodal(s)) =
            (&mut self.plan, self.symbolic.raw())
        {
            plan.load(s, &self.values);
        }
        Ok(())
    }

    pub(crate) fn solve(&mut self, x: &mut [f64]) {
        if let Some(plan) = &self.plan {
            let tmp = &mut self.tmp;
            self.perm.solve_with(x, |w| plan.solve(w, tmp));
            return;
        }
        self.faer_solve(x);
    }

    /// faer's own solve (the simplicial path, and the reference in tests).
    fn faer_solve(&mut self, x: &mut [f64]) {
        let (sym, vals, buf) = (&self.symbolic, &self.values, &mut self.solve_buf);
        self.perm.solve_with(x, |w| {
            let n = w.len();
            LdltRef::new(sym, vals).solve_in_place_with_conj(
                Conj::No,
                MatMut::from_column_major_slice_mut(w, n, 1),
                Par::Seq,
                MemStack::new(buf),
            );
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A symmetric quasi-definite saddle-point matrix `[A B^T; B -C]` (full
    /// CSC pattern): `A` a 2-D grid Laplacian plus identity (`m x m` grid),
    /// `B` a sparse coupling, `C = 0.1 I`; with the pivot signs.
    fn saddle(m: usize) -> (usize, Vec<usize>, Vec<usize>, Vec<f64>, Vec<i8>) {
        let na = m * m;
        let nb = na / 4;
        let n = na + nb;
        let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        let mut add = |i: usize, j: usize, v: f64| {
            cols[j].push((i, v));
            if i != j {
                cols[i].push((j, v));
            }
        };
        for y in 0..m {
            for x in 0..m {
                let i = y * m + x;
                add(i, i, 5.0);
                if x + 1 < m {
                    add(i + 1, i, -1.0);
                }
                if y + 1 < m {
                    add(i + m, i, -1.0);
                }
            }
        }
        for p in 0..nb {
            let (y, x) = (2 * (p / (m / 2)), 2 * (p % (m / 2)));
            let i = y * m + x;
            add(na + p, i, 0.7);
            add(na + p, i + 1, -0.3 - 0.01 * p as f64);
            add(na + p, na + p, -0.1);
        }
        let (mut cp, mut ri, mut va) = (vec![0], Vec::new(), Vec::new());
        for c in &mut cols {
            c.sort_by_key(|e| e.0);
            ri.extend(c.iter().map(|e| e.0));
            va.extend(c.iter().map(|e| e.1));
            cp.push(ri.len());
        }
        let signs = (0..n).map(|i| if i < na { 1 } else { -1 }).collect();
        (n, cp, ri, va, signs)
    }

    /// The plain-loop supernodal solves give faer's result to rounding
    /// (here 1e-13 relative), and solve the system (residual 1e-12).
    #[test]
    fn plain_supernodal_solves_match_faer() {
        let (n, cp, ri, va, signs) = saddle(24);
        let mut st =
            LdltState::new(n, &cp, &ri, signs, SupernodalThreshold::FORCE_SUPERNODAL).unwrap();
        assert!(st.plan.is_some(), "the factorization is supernodal");
        st.factor(&va, 5.0).unwrap();
        let b: Vec<f64> = (0..n).map(|i| ((i * 7) % 13) as f64 - 6.0).collect();
        let (mut x1, mut x2) = (b.clone(), b.clone());
        st.solve(&mut x1);
        st.faer_solve(&mut x2);
        let scale = x2.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let diff = x1
            .iter()
            .zip(&x2)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(diff <= 1e-13 * scale, "{diff:e} against {scale:e}");
        let mut r = b.clone();
        for j in 0..n {
            for p in cp[j]..cp[j + 1] {
                r[ri[p]] -= va[p] * x1[j];
            }
        }
        let rn = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let bn = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(rn <= 1e-12 * bn, "residual {rn:e}");
    }
}
