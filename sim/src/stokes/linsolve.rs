//! Sparse direct solvers for the fixed-pattern saddle-point system: faer's
//! supernodal LU (partial pivoting, COLAMD) or a sign-regularized LDL^T with
//! AMD (velocity and rigid pivots +, pressure pivots -), each analysed once
//! and refactored numerically in preallocated storage.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LdltRef, SymbolicCholesky, SymmetricOrdering,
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
}

/// Supernodal factorization, always: faer's automatic choice (a flop-ratio
/// heuristic) picks the simplicial one for our high-order matrices, which
/// `activenem bench step` measured 4x slower (5.9 ms against 1.4 ms for the
/// Stokes LDL^T at k = 3, 24 x 4). `ACTIVENEM_SUPERNODAL=0` forces the
/// simplicial one, `auto` faer's choice, to compare (for the D system too,
/// which is otherwise simplicial).
pub fn supernodal_threshold() -> SupernodalThreshold {
    match std::env::var("ACTIVENEM_SUPERNODAL").as_deref() {
        Ok("0") => SupernodalThreshold::FORCE_SIMPLICIAL,
        Ok("auto") => SupernodalThreshold::AUTO,
        _ => SupernodalThreshold::FORCE_SUPERNODAL,
    }
}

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
                supernodal_flop_ratio_threshold: supernodal_threshold(),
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
    ) -> Result<Self, String> {
        let perm = PermutedLower::new(n, col_ptr, row_idx, true)?;
        let symbolic = perm.analyse(supernodal_threshold())?;
        let factor_buf = MemBuffer::new(
            symbolic.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default()),
        );
        let solve_buf = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq));
        let values = vec![0.0; symbolic.len_val()];
        let signs = perm.permute_signs(&signs);
        Ok(LdltState {
            perm,
            symbolic,
            values,
            signs,
            factor_buf,
            solve_buf,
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
            .map_err(|e| format!("{e:?}"))
    }

    pub(crate) fn solve(&mut self, x: &mut [f64]) {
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
