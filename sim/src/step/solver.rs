//! The solver settings of the coupled step: the closure's per-point method,
//! the reuse of older factorizations as preconditioners for the Stokes and D
//! systems with their tolerances, and the sparse factorization. They change
//! results at their tolerances, so they come from the scenario's
//! `[discretisation.solver]` (validated and recorded there) and nowhere
//! else.

use crate::closure::Solver;
use crate::nematic::Dips;
use crate::stokes::Reuse;
use activenem_schemas::scenario::{
    ClosureMethod, ClosureModel, DipTreatment, Factorization, SolverSettings,
};
use faer::sparse::linalg::SupernodalThreshold;

/// Reuse of an older D factorization as the PCG preconditioner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DReuse {
    /// Most solves one factorization preconditions.
    pub max_age: u64,
    /// Most PCG iterations before factoring afresh.
    pub max_iterations: usize,
    /// Relative residual PCG reaches, per component.
    pub tol: f64,
}

impl Default for DReuse {
    /// 200 solves, 10 iterations, 1e-10: 1.56 PCG iterations per step in
    /// the main job's transient (`activenem bench step`), and r_eq of the
    /// fixed-point scene the same to 10 digits as with 1e-12.
    fn default() -> Self {
        Self {
            max_age: 200,
            max_iterations: 10,
            tol: 1e-10,
        }
    }
}

/// The solver settings the stepper uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverParams {
    /// The closure (`physics.closure`).
    pub model: ClosureModel,
    /// The exact closure's per-point method.
    pub closure: Solver,
    /// Stokes: reuse of an older factorization (`None`: factor every step).
    pub stokes_reuse: Option<Reuse>,
    /// D: reuse of an older factorization (`None`: factor every step).
    pub d_reuse: Option<DReuse>,
    /// The Stokes system's factorization.
    pub stokes_factorization: SupernodalThreshold,
    /// The D system's factorization.
    pub d_factorization: SupernodalThreshold,
    /// What the closure does where the interpolant dips below lam1 = 0.
    pub dips: Dips,
    /// The largest lam1 deficit at a node a step projects back onto the
    /// physical set (0: none).
    pub node_dip_limit: f64,
}

impl Default for SolverParams {
    fn default() -> Self {
        Self::from(&SolverSettings::default())
    }
}

impl From<&SolverSettings> for SolverParams {
    fn from(s: &SolverSettings) -> Self {
        // Halley converges in 2 closure evaluations warm-started where
        // Newton needs 3 (closure module docs). Supernodal LDL^T for Stokes
        // (faer's heuristic picks the simplicial one, measured 4x slower at
        // k = 3 on 24 x 4), simplicial Cholesky for D
        // (`nematic::DEFAULT_FACTORIZATION`): `activenem bench step`.
        let (stokes_factorization, d_factorization) = match s.factorization {
            Factorization::Default => (
                SupernodalThreshold::FORCE_SUPERNODAL,
                crate::nematic::DEFAULT_FACTORIZATION,
            ),
            Factorization::Supernodal => (
                SupernodalThreshold::FORCE_SUPERNODAL,
                SupernodalThreshold::FORCE_SUPERNODAL,
            ),
            Factorization::Simplicial => (
                SupernodalThreshold::FORCE_SIMPLICIAL,
                SupernodalThreshold::FORCE_SIMPLICIAL,
            ),
            Factorization::Auto => (SupernodalThreshold::AUTO, SupernodalThreshold::AUTO),
        };
        Self {
            model: ClosureModel::Bingham,
            closure: match s.closure {
                ClosureMethod::Halley => Solver::Halley,
                ClosureMethod::Newton => Solver::Newton,
            },
            stokes_reuse: s.stokes_reuse.then_some(Reuse {
                max_age: u64::from(s.stokes_max_age),
                max_iterations: s.stokes_max_iterations as usize,
                tol: s.stokes_tol,
            }),
            d_reuse: s.d_reuse.then_some(DReuse {
                max_age: u64::from(s.d_max_age),
                max_iterations: s.d_max_iterations as usize,
                tol: s.d_tol,
            }),
            stokes_factorization,
            d_factorization,
            dips: match s.dips {
                DipTreatment::Project => Dips::Project,
                DipTreatment::Stop => Dips::Stop,
            },
            node_dip_limit: s.node_dip_limit,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scenario_defaults_are_the_solver_defaults() {
        let p = SolverParams::default();
        assert_eq!(p.closure, Solver::Halley);
        assert_eq!(p.stokes_reuse, Some(Reuse::default()));
        assert_eq!(p.d_reuse, Some(DReuse::default()));
    }

    #[test]
    fn reuse_off_means_a_factorization_every_step() {
        let s = SolverSettings {
            stokes_reuse: false,
            d_reuse: false,
            ..SolverSettings::default()
        };
        let p = SolverParams::from(&s);
        assert_eq!(p.stokes_reuse, None);
        assert_eq!(p.d_reuse, None);
    }
}
