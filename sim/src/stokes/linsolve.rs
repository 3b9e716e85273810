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
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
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
/// simplicial one, `auto` faer's choice, to compare.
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
        let symbolic = factorize_symbolic_cholesky(
            sym(n, col_ptr, row_idx),
            Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: supernodal_threshold(),
                ..Default::default()
            },
        )
        .map_err(|e| format!("{e:?}"))?;
        let factor_buf = MemBuffer::new(
            symbolic.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default()),
        );
        let solve_buf = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq));
        let values = vec![0.0; symbolic.len_val()];
        Ok(LdltState {
            symbolic,
            values,
            signs,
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
        scale: f64,
    ) -> Result<(), String> {
        let mat = SparseColMatRef::new(sym(n, col_ptr, row_idx), values);
        self.symbolic
            .factorize_numeric_ldlt(
                &mut self.values,
                mat,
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
        let n = x.len();
        LdltRef::new(&self.symbolic, &self.values).solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(x, n, 1),
            Par::Seq,
            MemStack::new(&mut self.solve_buf),
        );
    }
}
