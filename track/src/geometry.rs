//! Distances to the boundaries of the fluid region.

/// Distance from `(px, py)` to the closed polygon through the nodes `loop_`
/// (coordinates `x`, `y`): the object surface or the wall, as recorded.
pub fn distance_to_loop(px: f64, py: f64, loop_: &[u32], x: &[f64], y: &[f64]) -> f64 {
    let n = loop_.len();
    let mut best = f64::INFINITY;
    for i in 0..n {
        let (a, b) = (loop_[i] as usize, loop_[(i + 1) % n] as usize);
        let (ax, ay, bx, by) = (x[a], y[a], x[b], y[b]);
        let (ex, ey) = (bx - ax, by - ay);
        let len2 = ex * ex + ey * ey;
        let s = if len2 > 0.0 {
            (((px - ax) * ex + (py - ay) * ey) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let d = (px - ax - s * ex).hypot(py - ay - s * ey);
        best = best.min(d);
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_square() {
        let x = [0.0, 1.0, 1.0, 0.0];
        let y = [0.0, 0.0, 1.0, 1.0];
        let l = [0, 1, 2, 3];
        assert!((distance_to_loop(0.5, 0.2, &l, &x, &y) - 0.2).abs() < 1e-15);
        assert!((distance_to_loop(2.0, 2.0, &l, &x, &y) - 2f64.sqrt()).abs() < 1e-15);
        assert!((distance_to_loop(0.5, -0.5, &l, &x, &y) - 0.5).abs() < 1e-15);
    }
}
