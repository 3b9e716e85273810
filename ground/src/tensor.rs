//! The orientation tensor `D` of trace 1 in two dimensions, given by its
//! components `D11`, `D12` (with `D22 = 1 - D11`): its smaller eigenvalue,
//! its order and its director angle. The solver, the tracker, the analysis
//! and the replay all read `D` through these.
//!
//! The eigenvalues are `1/2 -+ |D - I/2|` with
//! `|D - I/2| = sqrt((D11 - 1/2)^2 + D12^2)`; the director (the eigenvector
//! of the larger one) is at `theta = atan2(2 D12, D11 - D22) / 2`.

/// The smaller eigenvalue `lam1 = 1/2 - |D - I/2|`: 0 fully ordered, 1/2
/// isotropic (and at a defect core); below 0 outside the physical set.
///
/// The root is the plain `sqrt(x^2 + y^2)` (within an ulp, as `hypot`): near
/// the physical set `|D - I/2| <= 1`, far from overflow, and the solver
/// takes this at every quadrature point of every step, where `hypot`'s
/// rescaling costs about 5% of a step (`perf record` of `activenem sim`).
#[inline]
pub fn lam1(d11: f64, d12: f64) -> f64 {
    let x = d11 - 0.5;
    0.5 - (x * x + d12 * d12).sqrt()
}

/// The order `S = lam2 - lam1 = 2 |D - I/2|`: 1 fully aligned, 0 isotropic.
#[inline]
pub fn order(d11: f64, d12: f64) -> f64 {
    (2.0 * d11 - 1.0).hypot(2.0 * d12)
}

/// The director angle in `(-pi/2, pi/2]`.
#[inline]
pub fn director_angle(d11: f64, d12: f64) -> f64 {
    0.5 * (2.0 * d12).atan2(2.0 * d11 - 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

    /// Isotropic, aligned along x, along y and at 45 degrees.
    #[test]
    fn known_tensors() {
        assert_eq!((lam1(0.5, 0.0), order(0.5, 0.0)), (0.5, 0.0));
        assert_eq!((lam1(1.0, 0.0), order(1.0, 0.0)), (0.0, 1.0));
        assert_eq!(director_angle(1.0, 0.0), 0.0);
        assert_eq!(director_angle(0.0, 0.0), FRAC_PI_2);
        assert!((director_angle(0.5, 0.5) - FRAC_PI_4).abs() < 1e-15);
        // lam1 + lam2 = 1 and lam2 - lam1 = S
        let (d11, d12) = (0.8, 0.1);
        let l1 = lam1(d11, d12);
        assert!((order(d11, d12) - (1.0 - 2.0 * l1)).abs() < 1e-15);
    }
}
