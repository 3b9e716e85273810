//! The director field from the orientation tensor, and the wrapped angle
//! increments that winding numbers are made of.
//!
//! With `D22 = 1 - D11`, the director angle is
//! `theta = atan2(2 D12, D11 - D22) / 2 = atan2(2 D12, 2 D11 - 1) / 2`, in
//! `(-pi/2, pi/2]`, and the smaller eigenvalue is
//! `lam1 = 1/2 - sqrt((D11 - 1/2)^2 + D12^2)`.
//!
//! The increment of `theta` along an edge `p -> q` is wrapped into
//! `(-pi/2, pi/2]`: `w = (theta_q - theta_p) - pi n` for an integer
//! `n in {-1, 0, 1}`. Around a closed loop the raw differences telescope to
//! zero, so the loop's charge is `-(sum of n) / 2` exactly: charges are
//! counted in integer half-units and never suffer rounding. The integer of an
//! edge is computed with the edge oriented from its lower to its higher node
//! index and negated for the other direction, so an edge shared by two cells
//! cancels exactly even when an increment is exactly `+-pi/2`.

use std::f64::consts::{FRAC_PI_2, PI};

pub use activenem_ground::tensor::{director_angle, lam1};

/// The integer `n` with `(theta_q - theta_p) - pi n` in `(-pi/2, pi/2]`, for
/// angles in `(-pi/2, pi/2]`.
#[inline]
pub fn wrap_count(theta_p: f64, theta_q: f64) -> i32 {
    let d = theta_q - theta_p;
    if d > FRAC_PI_2 {
        1
    } else if d <= -FRAC_PI_2 {
        -1
    } else {
        0
    }
}

/// The wrapped increment itself: `(theta_q - theta_p) - pi n`.
#[inline]
pub fn wrapped_increment(theta_p: f64, theta_q: f64) -> f64 {
    (theta_q - theta_p) - PI * wrap_count(theta_p, theta_q) as f64
}

/// The integer of the directed edge `p -> q` in the canonical orientation
/// (lower node index first), so `edge_count(p, q) == -edge_count(q, p)`.
#[inline]
pub fn edge_count(theta: &[f64], p: u32, q: u32) -> i32 {
    if p <= q {
        wrap_count(theta[p as usize], theta[q as usize])
    } else {
        -wrap_count(theta[q as usize], theta[p as usize])
    }
}

/// Charge of a closed loop of nodes (the last node connects back to the
/// first), in half-units: `+1` is a `+1/2` winding, `+2` is `+1`.
pub fn loop_half_charge(theta: &[f64], nodes: &[u32]) -> i32 {
    let n = nodes.len();
    -(0..n)
        .map(|i| edge_count(theta, nodes[i], nodes[(i + 1) % n]))
        .sum::<i32>()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angle_and_eigenvalue() {
        // D = lam2 n n + lam1 (I - n n) with theta = 0.3, lam1 = 0.1
        let (t, l1) = (0.3f64, 0.1);
        let (c, s) = (t.cos(), t.sin());
        let d11 = (1.0 - l1) * c * c + l1 * s * s;
        let d12 = (1.0 - 2.0 * l1) * c * s;
        assert!((director_angle(d11, d12) - t).abs() < 1e-14);
        assert!((lam1(d11, d12) - l1).abs() < 1e-14);
        // the branch: theta = pi/2 exactly
        assert_eq!(director_angle(0.0, 0.0), FRAC_PI_2);
    }

    #[test]
    fn wrapping_is_antisymmetric_on_edges() {
        let theta = [FRAC_PI_2, 0.0, -FRAC_PI_2 + 1e-3];
        for p in 0..3u32 {
            for q in 0..3u32 {
                assert_eq!(edge_count(&theta, p, q), -edge_count(&theta, q, p));
            }
        }
        assert!((wrapped_increment(1.5, -1.5) - (PI - 3.0)).abs() < 1e-15);
    }

    #[test]
    fn loop_charges() {
        // director winding once around a loop of 8 nodes: +1/2 and +1
        for (m, want) in [(0.5, 1), (1.0, 2), (-0.5, -1), (0.0, 0)] {
            let theta: Vec<f64> = (0..8)
                .map(|i| {
                    let phi = 2.0 * PI * i as f64 / 8.0;
                    let t = m * phi;
                    let (c, s) = (t.cos(), t.sin());
                    director_angle(c * c, c * s)
                })
                .collect();
            let nodes: Vec<u32> = (0..8).collect();
            assert_eq!(loop_half_charge(&theta, &nodes), want, "m = {m}");
        }
    }
}
