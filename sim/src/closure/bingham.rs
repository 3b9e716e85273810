//! The exact Bingham closure.
//!
//! Given `lam1` (and `s = 1 - 2 lam1`), find `b >= 0` with
//! `g(b) = 1 - I1(b)/I0(b) = 2 lam1`, then the eigenframe components
//!
//! ```text
//! C = S1122' = s / (4 b)            (exact: I0 - I2 = 2 I1 / b)
//! B = S2222' = lam1 - C,   A = S1111' = lam2 - C.
//! ```
//!
//! `C = s/(4b)` is the recurrence identity `1 - c4 = 2 c2 / b` used *before*
//! anything cancels: it is a product and a quotient, accurate to a few ulps
//! given `b`. Only `B` near alignment is a difference of nearby numbers
//! (`B ~ 3 lam1^2` from `lam1 - C`); there the alignment branch computes it
//! directly as `lam1^2 P(lam1)`.
//!
//! Three branches, chosen by `lam1` alone:
//!
//! | range | method | Newton iterations |
//! |---|---|---|
//! | `lam1 < 2e-3` (`b > 125`) | alignment series `b = 1/(4 lam1) + 1/4 + 3 lam1/4 + ...` (10 terms), `B = lam1^2 (3 + 6 lam1^2 + 60 lam1^3 + ...)` | 0 |
//! | `s < 1/32` (`b < 0.063`) | isotropy series `b = 2 s (1 + s^2/2 + 5 s^4/12 + ...)` (8 terms), `C = 1 / (8 Q)` | 0 |
//! | otherwise | Newton (or Halley, or a fifth-order series step: [`Solver`]) on `g(b) = 2 lam1`, `g` from [`super::bessel::g_table`] (or the Bessel functions, [`RatioMethod::Bessel`]) | Newton 3 warm, 2-4 cold; Halley 2 warm, <= 3 cold; series 1-2 warm, <= 2 cold |
//!
//! Both series are exact rational expansions (generated in `gen_tables.py`
//! from the Riccati equation `r' = 1 - r/b - r^2` of `r = I1/I0`), truncated
//! where the omitted terms are below `1e-17` relative at the switch point, so
//! the branches agree to rounding there.

use super::ClosureError;
use super::bessel::{TABLE_B_MAX, TABLE_B_MIN, estrin, g_bessel, g_table};
use super::tables::{ALIGN_B, ALIGN_P, ISO_Q};

/// Below this `lam1` the alignment series is used (`b(LAM1_ALIGN) = 125.25`).
pub const LAM1_ALIGN: f64 = 2e-3;
/// Below this `s = 1 - 2 lam1` the isotropy series is used (`b ~ 0.0625`).
pub const S_ISO: f64 = 1.0 / 32.0;

/// How `g(b) = 1 - I1/I0` is evaluated inside Newton's iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RatioMethod {
    /// Piecewise polynomial table (fast; relative error `2e-16`).
    #[default]
    Table,
    /// Scaled Bessel power series / asymptotic series (slow reference path).
    Bessel,
}

/// The root finder for `b` on the middle branch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Solver {
    /// Newton's method (quadratic convergence; 3 iterations from a one-step-old
    /// warm start).
    #[default]
    Newton,
    /// Halley's method: Newton with the second derivative from the Riccati
    /// equation (cubic convergence; 2 iterations from a warm start).
    Halley,
    /// Newton generalised to fifth order: the Taylor series of `r = I1/I0`
    /// about the current `b`, its derivatives from the Riccati equation
    /// `r' = 1 - r/b - r^2` (no further Bessel evaluation), reverted to
    /// fifth order in the residual. Error after a step `~ (step/b)^6`: one
    /// evaluation from a warm start near alignment, two near isotropy or cold.
    Series5,
}

/// Parameters of the Bingham solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BinghamParams {
    /// Iteration cap for Newton; exceeding it is [`ClosureError::NoConvergence`].
    pub max_iter: u32,
    /// Newton stops once a step is below `step_tol * b` (the step is still
    /// applied; convergence is quadratic with constant <= 1 in relative
    /// terms, so the remaining error is about `step_tol^2`).
    pub step_tol: f64,
    /// `lam1` in `[-lam1_tol, 0)` is taken as 0 (and `(1/2, 1/2 + lam1_tol]`
    /// as 1/2); beyond, a typed error.
    pub lam1_tol: f64,
    /// Evaluation of `g(b)`.
    pub ratio: RatioMethod,
    /// Root finder.
    pub solver: Solver,
}

impl Default for BinghamParams {
    fn default() -> Self {
        Self {
            max_iter: 40,
            step_tol: 1e-8,
            lam1_tol: 1e-13,
            ratio: RatioMethod::Table,
            solver: Solver::Newton,
        }
    }
}

/// Eigenframe fourth moment: the three distinct nonzero components in the
/// frame of `D` (major axis first), plus `b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EigenMoment {
    /// Smaller eigenvalue of `D` (after clamping rounding-level excursions).
    pub lam1: f64,
    /// Bingham parameter (`+inf` at `lam1 = 0`, `0` at isotropy).
    pub b: f64,
    /// `S'1111 = <cos^4 t>`.
    pub a: f64,
    /// `S'2222 = <sin^4 t>` (the tiny one near alignment, `~3 lam1^2`).
    pub bb: f64,
    /// `S'1122 = <cos^2 t sin^2 t>`.
    pub c: f64,
    /// Newton iterations spent (0 on the series branches).
    pub iters: u32,
}

/// Validates `lam1` against `[0, 1/2]` with a rounding tolerance.
#[inline]
pub(crate) fn check_lam1(lam1: f64, tol: f64) -> Result<f64, ClosureError> {
    if !lam1.is_finite() {
        return Err(ClosureError::NonFiniteValue { value: lam1 });
    }
    if lam1 < 0.0 {
        if lam1 < -tol {
            return Err(ClosureError::NegativeLam1 { lam1 });
        }
        return Ok(0.0);
    }
    if lam1 > 0.5 {
        if lam1 > 0.5 + tol {
            return Err(ClosureError::Lam1AboveHalf { lam1 });
        }
        return Ok(0.5);
    }
    Ok(lam1)
}

/// Banerjee et al.'s approximation `b ~ s (2 - s^2) / (1 - s^2)` (exact to
/// leading order at both ends): the cold start.
#[inline]
pub fn cold_guess(lam1: f64) -> f64 {
    let s = 1.0 - 2.0 * lam1;
    // 1 - s^2 = 4 lam1 lam2 without cancellation
    s * (2.0 - s * s) / (4.0 * lam1 * (1.0 - lam1))
}

/// Newton's iteration for `g(b) = 2 lam1` on the middle branch.
///
/// Safeguarded: iterates are clamped to the table range, which brackets every
/// middle-branch root (`g` is convex and decreasing, so after the first step
/// the iterates approach the root monotonically from below).
#[inline]
pub fn solve_b(lam1: f64, b_warm: f64, p: &BinghamParams) -> Result<(f64, u32), ClosureError> {
    let target = 2.0 * lam1;
    let start = if b_warm.is_finite() && b_warm > 0.0 {
        b_warm
    } else {
        cold_guess(lam1)
    };
    let mut b = start.clamp(TABLE_B_MIN, TABLE_B_MAX);
    let mut it = 0;
    while it < p.max_iter {
        it += 1;
        let (g, dg) = match p.ratio {
            RatioMethod::Table => g_table(b),
            RatioMethod::Bessel => g_bessel(b),
        };
        let f = g - target;
        let step = match p.solver {
            Solver::Newton => f / dg,
            Solver::Series5 => {
                let r = 1.0 - g;
                let ib = 1.0 / b;
                let r1 = -dg;
                let r2 = -r1 * ib + r * ib * ib - 2.0 * r * r1;
                let ib2 = ib * ib;
                let ib3 = ib2 * ib;
                let r3 =
                    -(r2 * ib - 2.0 * r1 * ib2 + 2.0 * r * ib3) - (2.0 * r * r2 + 2.0 * r1 * r1);
                let ib4 = ib2 * ib2;
                let r4 = -(r3 * ib - 3.0 * r2 * ib2 + 6.0 * r1 * ib3 - 6.0 * r * ib4)
                    - (2.0 * r * r3 + 6.0 * r1 * r2);
                let r5 = -(r4 * ib - 4.0 * r3 * ib2 + 12.0 * r2 * ib3 - 24.0 * r1 * ib4
                    + 24.0 * r * ib4 * ib)
                    - (2.0 * r * r4 + 8.0 * r1 * r3 + 6.0 * r2 * r2);
                let ir1 = 1.0 / r1;
                // r(b + x) - r(b) = target residual y = g - 2 lam1 (as r = 1 - g)
                let u = f * ir1;
                let a2 = r2 * ir1 * 0.5;
                let a3 = r3 * ir1 * (1.0 / 6.0);
                let a4 = r4 * ir1 * (1.0 / 24.0);
                let a5 = r5 * ir1 * (1.0 / 120.0);
                let a22 = a2 * a2;
                let c3 = 2.0 * a22 - a3;
                let c4 = -5.0 * a22 * a2 + 5.0 * a2 * a3 - a4;
                let c5 = 14.0 * a22 * a22 - 21.0 * a22 * a3 + 6.0 * a2 * a4 + 3.0 * a3 * a3 - a5;
                // x = u - a2 u^2 + c3 u^3 + c4 u^4 + c5 u^5; the step is -x
                // in the convention bn = b - step
                let u2 = u * u;
                -(u + u2 * (-a2 + u * c3) + u2 * u2 * (c4 + u * c5))
            }
            Solver::Halley => {
                // g'' = -r'' with r' = -g', r = 1 - g:
                // r'' = -r'/b + r/b^2 - 2 r r'
                let r = 1.0 - g;
                let rp = -dg;
                let ib = 1.0 / b;
                let d2g = rp * ib - r * ib * ib + 2.0 * r * rp;
                2.0 * f * dg / (2.0 * dg * dg - f * d2g)
            }
        };
        let bn = (b - step).clamp(TABLE_B_MIN, TABLE_B_MAX);
        let tol = match p.solver {
            Solver::Newton => p.step_tol,
            // cubic convergence: a step of 2e-6 leaves ~1e-17
            Solver::Halley => p.step_tol.max(2e-6),
            // sixth-order error: a step of 1.5e-3 leaves ~1e-17
            Solver::Series5 => p.step_tol.max(1.5e-3),
        };
        if (bn - b).abs() <= tol * bn {
            return Ok((bn, it));
        }
        b = bn;
    }
    Err(ClosureError::NoConvergence { lam1, b, iters: it })
}

/// The exact Bingham closure in the eigenframe, from `lam1` directly.
///
/// `b_warm` is the caller's previous `b` at this point (any non-finite or
/// non-positive value means "cold start"). This is the kernel behind
/// [`super::Bingham`]; it is exposed because `lam1` passed directly keeps full
/// relative accuracy in the tiny components (a lab-frame `D` near alignment
/// determines `lam1` only to ~1e-16 absolute).
#[inline]
pub fn eigen(lam1: f64, b_warm: f64, p: &BinghamParams) -> Result<EigenMoment, ClosureError> {
    let lam1 = check_lam1(lam1, p.lam1_tol)?;
    let lam2 = 1.0 - lam1;
    let s = 1.0 - 2.0 * lam1;
    if lam1 < LAM1_ALIGN {
        let b = 0.25 / lam1 + estrin(&ALIGN_B, lam1);
        let bb = lam1 * lam1 * estrin(&ALIGN_P, lam1);
        let c = lam1 - bb;
        return Ok(EigenMoment {
            lam1,
            b,
            a: lam2 - c,
            bb,
            c,
            iters: 0,
        });
    }
    if s < S_ISO {
        let q = estrin(&ISO_Q, s * s);
        let c = 0.125 / q;
        return Ok(EigenMoment {
            lam1,
            b: 2.0 * s * q,
            a: lam2 - c,
            bb: lam1 - c,
            c,
            iters: 0,
        });
    }
    let (b, iters) = solve_b(lam1, b_warm, p)?;
    let c = s / (4.0 * b);
    Ok(EigenMoment {
        lam1,
        b,
        a: lam2 - c,
        bb: lam1 - c,
        c,
        iters,
    })
}
