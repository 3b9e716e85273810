//! Solving the Stokes system: the direct factorizations (LDL^T, with LU as
//! the fallback), iterative refinement, and the reuse policy: GMRES on the
//! matrix-free operator preconditioned by an older factorization, started
//! from the extrapolated older solutions, factoring afresh when that
//! factorization is too old or GMRES needs too many iterations.

use super::*;
use crate::linalg::extrapolate;

impl StokesSolver {
    /// Choose the sparse direct method (default [`LinearSolver::Ldlt`], which
    /// falls back to LU by itself if its residual check fails).
    pub fn set_linear_solver(&mut self, m: LinearSolver) {
        self.method = m;
        self.factored_with = None;
    }

    /// Times the LDL^T path failed its residual check and LU was used.
    pub fn ldlt_fallbacks(&self) -> usize {
        self.ldlt_fallbacks
    }

    /// Relative residual `|A x - b| / |b|` of the last solve (after
    /// refinement).
    pub fn relative_residual(&self) -> f64 {
        self.last_residual
    }

    pub(super) fn factor_with(&mut self, m: LinearSolver) -> Result<()> {
        let n = self.n_unknowns;
        match m {
            LinearSolver::Lu => {
                if self.lu.is_none() {
                    self.lu = Some(
                        LuState::new(n, &self.col_ptr, &self.row_idx)
                            .map_err(StokesError::Factor)?,
                    );
                }
                let lu = self.lu.as_mut().expect("LU state");
                lu.factor(n, &self.col_ptr, &self.row_idx, &self.values)
                    .map_err(StokesError::Factor)?;
            }
            LinearSolver::Ldlt => {
                if self.ldlt.is_none() {
                    let signs: Vec<i8> = (0..n)
                        .map(|i| if i < self.p_offset { 1 } else { -1 })
                        .collect();
                    self.ldlt = Some(
                        LdltState::new(n, &self.col_ptr, &self.row_idx, signs, self.threshold)
                            .map_err(StokesError::Factor)?,
                    );
                }
                let scale = self
                    .diag_pos
                    .iter()
                    .fold(0.0f64, |m, &p| m.max(self.values[p].abs()));
                let st = self.ldlt.as_mut().expect("LDLT state");
                st.factor(&self.values, scale.max(1e-300))
                    .map_err(StokesError::Factor)?;
            }
        }
        self.factored_with = Some(m);
        Ok(())
    }

    /// Numeric factorization of the assembled matrix (symbolic analysis
    /// reused).
    pub fn factor(&mut self) -> Result<()> {
        if self.assembled_mask.is_none() {
            return Err(StokesError::NotAssembled);
        }
        self.build_matrix();
        match self.factor_with(self.method) {
            Ok(()) => Ok(()),
            Err(_) if self.method == LinearSolver::Ldlt => {
                self.ldlt_fallbacks += 1;
                self.factor_with(LinearSolver::Lu)
            }
            Err(e) => Err(e),
        }
    }

    pub(super) fn solve_refined(&mut self, m: LinearSolver) -> f64 {
        let n = self.n_unknowns;
        let (x, rest) = self.sol.split_at_mut(n);
        let (b, d) = rest.split_at_mut(n);
        let d = &mut d[..n];
        x.copy_from_slice(b);
        let mut apply = |v: &mut [f64]| match m {
            LinearSolver::Lu => self.lu.as_mut().expect("LU").solve(v),
            LinearSolver::Ldlt => self.ldlt.as_mut().expect("LDLT").solve(v),
        };
        apply(x);
        let bn = b
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt()
            .max(f64::MIN_POSITIVE);
        let steps = self.refine_steps;
        let mut res = f64::INFINITY;
        for it in 0..=steps {
            // The matrix is exactly symmetric (see `matrix_kernel` and
            // `reduce_ring0`), so `A x` is computed as `A^T x`: one dot
            // product per stored column, no scattered writes.
            sym_matvec(&self.col_ptr, &self.row_idx, &self.values, x, d);
            for (dc, &bc) in d.iter_mut().zip(b.iter()) {
                *dc = bc - *dc;
            }
            res = d.iter().map(|v| v * v).sum::<f64>().sqrt() / bn;
            // The LDL^T solve alone leaves 5e-15..2e-14 at k = 2..4 (test
            // `the_ldlt_solve_needs_no_refinement`), which a refinement step
            // does not lower: refine only when a regularized pivot left more.
            if it == steps || res < REFINE_ABOVE {
                break;
            }
            apply(d);
            for (xi, di) in x.iter_mut().zip(d.iter()) {
                *xi += di;
            }
        }
        res
    }

    /// Solve with the current factorization and prescribed rigid values, then
    /// post-process (nodal velocity, shifted pressure, loads).
    pub fn solve(&mut self) -> Result<()> {
        let mask: [bool; 3] = std::array::from_fn(|r| self.rigid[r].is_free());
        if self.assembled_mask != Some(mask) {
            return Err(StokesError::NotAssembled);
        }
        self.factor_seconds = 0.0;
        if self.factored_with.is_none() && self.can_reuse() && self.solve_lagged() {
            self.postprocess();
            return Ok(());
        }
        self.build_matrix();
        let n = self.n_unknowns;
        {
            let b = &mut self.sol[n..2 * n];
            b.copy_from_slice(&self.rhs);
            for r in 0..3 {
                if let RigidDof::Prescribed(v) = self.rigid[r] {
                    let g = self.rigid_offset + r;
                    let c0 = self.col_ptr[g];
                    for p in c0..self.col_ptr[g + 1] {
                        let row = self.row_idx[p];
                        if row != g {
                            b[row] -= self.rigid_col_saved[r][p - c0] * v;
                        }
                    }
                }
            }
            for r in 0..3 {
                if let RigidDof::Prescribed(v) = self.rigid[r] {
                    b[self.rigid_offset + r] = v;
                }
            }
        }
        if self.n_sols > 0 {
            self.sol_prev2.copy_from_slice(&self.sol_prev);
            self.sol_prev.copy_from_slice(&self.sol[..n]);
        }
        self.n_sols = (self.n_sols + 1).min(3);
        let t0 = std::time::Instant::now();
        if self.factored_with.is_none() {
            self.factor()?;
        }
        self.factor_seconds = t0.elapsed().as_secs_f64();
        let m = self.factored_with.expect("factored");
        let mut res = self.solve_refined(m);
        if m == LinearSolver::Ldlt && (res.is_nan() || res >= 1e-10) {
            self.ldlt_fallbacks += 1;
            let t0 = std::time::Instant::now();
            self.factor_with(LinearSolver::Lu)?;
            self.factor_seconds += t0.elapsed().as_secs_f64();
            res = self.solve_refined(LinearSolver::Lu);
        }
        self.last_residual = res;
        self.refactored = true;
        self.last_iterations = 0;
        self.pre_age = match (self.reuse, self.factored_with) {
            (Some(_), Some(LinearSolver::Ldlt)) => Some(0),
            _ => None,
        };
        if self.sol[..n].iter().any(|v| !v.is_finite()) {
            return Err(StokesError::NonFinite);
        }
        self.postprocess();
        Ok(())
    }

    /// GMRES on the matrix-free operator, preconditioned by the last LDL^T
    /// factorization (of a nearby matrix) and started from the linear
    /// extrapolation of the last three solutions; `false` (and the solution
    /// untouched) when GMRES did not reach the tolerance within the allowed
    /// iterations, so the caller factors afresh.
    pub(super) fn solve_lagged(&mut self) -> bool {
        let (Some(reuse), Some(age)) = (self.reuse, self.pre_age) else {
            return false;
        };
        let n = self.n_unknowns;
        let mut gm = self
            .gmres
            .take()
            .unwrap_or_else(|| Gmres::new(n, reuse.max_iterations));
        let prescribed: [Option<f64>; 3] = std::array::from_fn(|r| match self.rigid[r] {
            RigidDof::Prescribed(v) => Some(v),
            RigidDof::Free => None,
        });
        let ctx = MatrixFree {
            nfull: self.nfull,
            dl: data_len(self.k, self.nq),
            geom: &self.geom,
            edata: &self.edata,
            fmap: &self.fmap,
            lever: &self.rigid_lever,
            ro: self.rigid_offset,
            prescribed,
        };
        let (x, rest) = self.sol.split_at_mut(n);
        let (b, warm) = rest.split_at_mut(n);
        let warm = &mut warm[..n];
        // b = sum_e (f_e - K_e lift_e): walls and prescribed rigid values
        ctx.rhs(&mut self.batch, &self.wall_values, b);
        // start: the extrapolation of the last three solutions,
        // 3 x_n - 3 x_(n-1) + x_(n-2) (or of the last two, or x_n), kept in
        // `warm` until accepted. Quadratic instead of linear took GMRES
        // from 3.0 to 2.1 iterations per step (`activenem bench step`).
        match self.n_sols {
            3.. => extrapolate(warm, &[&*x, &self.sol_prev, &self.sol_prev2]),
            2 => extrapolate(warm, &[&*x, &self.sol_prev]),
            _ => extrapolate(warm, &[&*x]),
        }
        let ldlt = self.ldlt.as_mut().expect("LDLT");
        let batch = &mut self.batch;
        let info = gm.solve(
            b,
            warm,
            reuse.tol,
            1,
            |v, out| ctx.apply(batch, v, out),
            |v| ldlt.solve(v),
        );
        self.gmres = Some(gm);
        let ok = info.converged && warm.iter().all(|v| v.is_finite());
        if ok {
            self.sol_prev2.copy_from_slice(&self.sol_prev);
            self.sol_prev.copy_from_slice(x);
            self.n_sols = (self.n_sols + 1).min(3);
            x.copy_from_slice(warm);
            self.last_residual = info.residual;
            self.last_iterations = info.iterations;
            self.refactored = false;
            self.pre_age = Some(age + 1);
        }
        ok
    }

    /// Reuse the last LDL^T factorization as a GMRES preconditioner for up
    /// to `max_age` later solves (`None`: factor every solve, the default).
    /// A solve that does not reach `tol` within `max_iterations` factors
    /// afresh, so the accuracy is that of `tol` in every case.
    pub fn set_reuse(&mut self, reuse: Option<Reuse>) {
        self.set_reuse_inner(reuse);
    }

    /// The LDL^T factorization's supernodal threshold (the next
    /// factorization analyses the matrix afresh under it).
    pub fn set_factorization(&mut self, threshold: faer::sparse::linalg::SupernodalThreshold) {
        if threshold != self.threshold {
            self.threshold = threshold;
            self.ldlt = None;
            self.pre_age = None;
        }
    }

    pub(super) fn set_reuse_inner(&mut self, reuse: Option<Reuse>) {
        if reuse.map(|r| r.max_iterations) != self.reuse.map(|r| r.max_iterations) {
            self.gmres = None;
        }
        self.reuse = reuse;
        if reuse.is_none() {
            self.pre_age = None;
        }
    }

    /// Forget the solver's memory (the preconditioner and the last
    /// solutions): the next solve factors afresh and starts from nothing,
    /// as after construction. For a state set from elsewhere.
    pub fn forget_memory(&mut self) {
        self.pre_age = None;
        self.n_sols = 0;
    }

    /// Whether the last solve factored the matrix (otherwise it reused an
    /// older factorization with GMRES).
    pub fn refactored(&self) -> bool {
        self.refactored
    }

    /// Wall seconds the last [`StokesSolver::solve`] spent factoring (0 when
    /// it reused a factorization).
    pub fn factor_seconds(&self) -> f64 {
        self.factor_seconds
    }

    /// GMRES iterations of the last solve (0 for a direct one).
    pub fn last_iterations(&self) -> usize {
        self.last_iterations
    }

    /// Solves since the preconditioning factorization (`None`: none held).
    pub fn preconditioner_age(&self) -> Option<u64> {
        self.pre_age
    }

    /// The unknown vector of the last solve (velocity, rigid, pressure).
    pub fn solution(&self) -> &[f64] {
        &self.sol[..self.n_unknowns]
    }

    /// The unknown vector of the solve before the last, if there was one.
    pub fn previous_solution(&self) -> Option<&[f64]> {
        (self.n_sols >= 2).then_some(&self.sol_prev[..])
    }

    /// The unknown vector of the solve before that, if there was one.
    pub fn older_solution(&self) -> Option<&[f64]> {
        (self.n_sols >= 3).then_some(&self.sol_prev2[..])
    }

    /// Factor the assembled matrix and keep it as the preconditioner, as if
    /// it had been factored `age` solves ago (restoring a checkpoint).
    pub fn adopt_preconditioner(&mut self, age: u64) -> Result<()> {
        self.factor()?;
        if self.factored_with != Some(LinearSolver::Ldlt) {
            return Err(StokesError::Factor(
                "the preconditioner's LDL^T failed".into(),
            ));
        }
        self.pre_age = Some(age);
        Ok(())
    }

    /// Take `x` as the solution of the assembled system (a checkpoint's
    /// last solve; `previous` the one before and `older` the one before
    /// that, used only with `previous`), with the residual and iteration
    /// count it had, and post-process it.
    pub fn accept_solution(
        &mut self,
        x: &[f64],
        previous: Option<&[f64]>,
        older: Option<&[f64]>,
        residual: f64,
        iterations: usize,
    ) -> Result<()> {
        let n = self.n_unknowns;
        for (name, v) in [
            ("solution", Some(x)),
            ("previous solution", previous),
            ("older solution", older),
        ] {
            if let Some(v) = v
                && v.len() != n
            {
                return Err(StokesError::Length {
                    name,
                    got: v.len(),
                    want: n,
                });
            }
        }
        self.sol[..n].copy_from_slice(x);
        self.n_sols = 1;
        if let Some(p) = previous {
            self.sol_prev.copy_from_slice(p);
            self.n_sols = 2;
            if let Some(o) = older {
                self.sol_prev2.copy_from_slice(o);
                self.n_sols = 3;
            }
        }
        self.factor_seconds = 0.0;
        self.last_residual = residual;
        self.last_iterations = iterations;
        self.postprocess();
        Ok(())
    }

    /// Assemble, factor and solve in one call.
    pub fn assemble_and_solve(&mut self, forcing: &Forcing<'_>) -> Result<()> {
        self.assemble(forcing)?;
        self.factor()?;
        self.solve()
    }
}
