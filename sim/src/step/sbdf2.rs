//! The time scheme of the coupled step, defined once: second-order
//! semi-implicit BDF (SBDF2) with a first-order (BDF1, IMEX Euler) start.
//!
//! For `y' = L y + N(y)` with `L` treated implicitly and `N` explicitly,
//! with `y^n`, `y^(n-1)` the last two levels,
//!
//! ```text
//! SBDF2:  (3/2 y^(n+1) - 2 y^n + 1/2 y^(n-1)) / dt = L y^(n+1) + 2 N^n - N^(n-1)
//! BDF1:   (y^(n+1) - y^n) / dt                      = L y^(n+1) + N^n
//! ```
//!
//! The D equation takes the `L = d_T` diffusion implicitly (its mass
//! coefficient [`mass_coefficient`] over dt, the rest of the left side in
//! [`mass_argument`]) and everything else explicitly ([`extrapolated`]);
//! the object's position `x' = U` has no implicit part ([`position`]). The
//! stepper evaluates exactly these expressions, so the scheme tested alone
//! on ODEs with exact solutions (`sim/tests/unit/sbdf2.rs`: second order,
//! and first order for the start) is the scheme the runs use.

/// The coefficient of `y^(n+1) / dt`: 3/2 (SBDF2), or 1 at the start.
pub const fn mass_coefficient(has_prev: bool) -> f64 {
    if has_prev { 1.5 } else { 1.0 }
}

/// The known part of the left side moved to the right, over dt:
/// `(2 y^n - y^(n-1) / 2) / dt` (SBDF2), `y^n / dt` at the start.
#[inline]
pub fn mass_argument(y: f64, y_prev: f64, dt: f64, has_prev: bool) -> f64 {
    if has_prev {
        (2.0 * y - 0.5 * y_prev) / dt
    } else {
        y / dt
    }
}

/// The explicit terms extrapolated to level n + 1: `2 N^n - N^(n-1)`
/// (SBDF2), `N^n` at the start.
#[inline]
pub fn extrapolated(n: f64, n_prev: f64, has_prev: bool) -> f64 {
    if has_prev { 2.0 * n - n_prev } else { n }
}

/// The position at level n + 1 of `x' = u` with `u` explicit:
/// `(4 x^n - x^(n-1)) / 3 + 2 dt / 3 (2 u^n - u^(n-1))` (SBDF2),
/// `x^n + dt u^n` at the start.
#[inline]
pub fn position(x: f64, x_prev: f64, u: f64, u_prev: f64, dt: f64, has_prev: bool) -> f64 {
    if has_prev {
        (4.0 * x - x_prev) / 3.0 + 2.0 * dt / 3.0 * (2.0 * u - u_prev)
    } else {
        x + dt * u
    }
}
