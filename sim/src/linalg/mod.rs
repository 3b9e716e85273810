//! General linear algebra, independent of the equations: restarted GMRES
//! with a right preconditioner and the dot product the solvers share
//! ([`krylov`]), and the sparse direct factorizations on faer (LU, LDL^T
//! with fixed signs, a fill-reducing order computed once and the permuted
//! lower triangle gathered in place, supernodal triangular solves:
//! [`sparse`]). The Stokes solver and the D operator both build on these.

// Dense index loops are the clearest form for the Hessenberg updates.
#![allow(clippy::needless_range_loop)]

pub(crate) mod krylov;
pub(crate) mod sparse;

pub(crate) use krylov::{Gmres, dot};
pub use sparse::LinearSolver;
pub(crate) use sparse::{LdltState, LuState, PermutedLower};

/// The start of an iteration at the next level from the last levels of a
/// history, newest first (`levels[0]` is level n): the quadratic
/// extrapolation `3 (y_n - y_(n-1)) + y_(n-2)` from three levels, the linear
/// `2 y_n - y_(n-1)` from two, `y_n` from one. Every multistep history of the
/// step starts its solver this way: the Stokes GMRES start (three levels:
/// 2.1 instead of 3.0 iterations per step against the linear start), the D
/// PCG guess (three: 2.34 instead of 2.92 at 1e-12) and the closure's warm
/// start (two: 1.07 Halley iterations per point against 1.94 from the last
/// level), all measured with `activenem bench step` and the run's
/// diagnostics.
pub fn extrapolate(out: &mut [f64], levels: &[&[f64]]) {
    match levels {
        [a, b, c, ..] => {
            for (((o, &a), &b), &c) in out.iter_mut().zip(*a).zip(*b).zip(*c) {
                *o = 3.0 * (a - b) + c;
            }
        }
        [a, b] => {
            for ((o, &a), &b) in out.iter_mut().zip(*a).zip(*b) {
                *o = 2.0 * a - b;
            }
        }
        [a] => out.copy_from_slice(a),
        [] => {}
    }
}

#[cfg(test)]
mod tests {
    use super::extrapolate;

    #[test]
    fn extrapolation_is_exact_on_polynomials_of_its_order() {
        // levels of y(t) = 1 + 2t + 3t^2 at t = 2, 1, 0: the quadratic
        // start is y(3) = 34 exactly, the linear one from y(2), y(1) is
        // 2 * 17 - 6 = 28 (exact for the line through them)
        let (y2, y1, y0) = ([17.0], [6.0], [1.0]);
        let mut out = [0.0];
        extrapolate(&mut out, &[&y2, &y1, &y0]);
        assert_eq!(out, [34.0]);
        extrapolate(&mut out, &[&y2, &y1]);
        assert_eq!(out, [28.0]);
        extrapolate(&mut out, &[&y2]);
        assert_eq!(out, [17.0]);
    }
}
