//! Typed errors of the closures.

/// Why a closure evaluation (or a homogeneous-dynamics helper) refused its input.
///
/// Nothing in [`crate::closure`] returns NaN silently: every path that would
/// produce one returns one of these instead.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ClosureError {
    /// An input component is NaN or infinite.
    #[error("non-finite input to the closure: d11 = {d11}, d12 = {d12}")]
    NonFinite {
        /// The `D11` passed in.
        d11: f64,
        /// The `D12` passed in.
        d12: f64,
    },
    /// A scalar input (`lam1`, a parameter) is NaN or infinite.
    #[error("non-finite value {value}")]
    NonFiniteValue {
        /// The value.
        value: f64,
    },
    /// The smaller eigenvalue is negative beyond the rounding tolerance: `D`
    /// is not positive semi-definite, so it is not an orientation tensor.
    #[error("lam1 = {lam1:e} < 0: D is not positive semi-definite (unphysical)")]
    NegativeLam1 {
        /// The offending smaller eigenvalue.
        lam1: f64,
    },
    /// `lam1 > 1/2` beyond the rounding tolerance (only possible when `lam1`
    /// is passed directly to an eigenframe kernel).
    #[error("lam1 = {lam1} > 1/2: not the smaller eigenvalue of a trace-1 D")]
    Lam1AboveHalf {
        /// The offending eigenvalue.
        lam1: f64,
    },
    /// A full 2x2 `D` whose trace is not 1 within tolerance.
    #[error("trace of D is {trace}, not 1")]
    Trace {
        /// `D11 + D22`.
        trace: f64,
    },
    /// A full 2x2 `D` that is not symmetric within tolerance.
    #[error("D is not symmetric: D12 = {d12}, D21 = {d21}")]
    NotSymmetric {
        /// `D12`.
        d12: f64,
        /// `D21`.
        d21: f64,
    },
    /// Newton's iteration for `b` did not meet its tolerance in the allowed
    /// number of iterations.
    #[error(
        "Bingham Newton did not converge in {iters} iterations (lam1 = {lam1:e}, last b = {b:e})"
    )]
    NoConvergence {
        /// Target smaller eigenvalue.
        lam1: f64,
        /// Last iterate.
        b: f64,
        /// Iterations spent.
        iters: u32,
    },
    /// A model parameter is out of its domain (e.g. `d_R <= 0`).
    #[error("invalid parameter {name} = {value}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
}
