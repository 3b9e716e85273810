//! Gauss-Lobatto-Legendre points and the Lagrange basis on them: the
//! reference element of the recorded O-grid.
//!
//! An element of order `k` carries `(k+1)^2` nodes at the tensor product of
//! the `k+1` GLL points `-1 = xi_0 < xi_1 < ... < xi_k = 1`; local node
//! `(i, j)` (i radial, j angular) sits at `(xi_i, xi_j)`. A field is
//! interpolated with `sum_ij f_ij l_i(xi) l_j(eta)`.

/// The `k+1` GLL points of order `k >= 1` on `[-1, 1]`, ascending.
///
/// Newton's iteration on `(1 - x^2) P_k'(x)` from the Chebyshev-Gauss-Lobatto
/// points (converges to machine precision in a few steps).
pub fn gll_points(k: usize) -> Vec<f64> {
    assert!(k >= 1, "GLL points need order k >= 1");
    let n = k;
    let mut x: Vec<f64> = (0..=n)
        .map(|i| -(std::f64::consts::PI * i as f64 / n as f64).cos())
        .collect();
    let mut p = vec![0.0; n + 1];
    for _ in 0..100 {
        let mut change: f64 = 0.0;
        for xi in x.iter_mut().take(n).skip(1) {
            // Legendre P_0..P_n at xi
            p[0] = 1.0;
            p[1] = *xi;
            for m in 2..=n {
                p[m] = ((2 * m - 1) as f64 * *xi * p[m - 1] - (m - 1) as f64 * p[m - 2]) / m as f64;
            }
            let step = (*xi * p[n] - p[n - 1]) / ((n + 1) as f64 * p[n]);
            *xi -= step;
            change = change.max(step.abs());
        }
        if change < 1e-15 {
            break;
        }
    }
    x[0] = -1.0;
    x[n] = 1.0;
    x
}

/// The 1-D Lagrange basis on a set of distinct points.
#[derive(Debug, Clone)]
pub struct Lagrange {
    points: Vec<f64>,
    weights: Vec<f64>,
}

impl Lagrange {
    /// The basis on the GLL points of order `k`.
    pub fn gll(k: usize) -> Self {
        Self::new(gll_points(k))
    }

    /// The basis on `points` (distinct).
    pub fn new(points: Vec<f64>) -> Self {
        let weights = (0..points.len())
            .map(|i| {
                let mut w = 1.0;
                for (j, &pj) in points.iter().enumerate() {
                    if j != i {
                        w *= points[i] - pj;
                    }
                }
                1.0 / w
            })
            .collect();
        Self { points, weights }
    }

    /// The interpolation points.
    pub fn points(&self) -> &[f64] {
        &self.points
    }

    /// Number of basis functions.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the basis is empty (never, for a valid order).
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Values `l_i(x)` and derivatives `l_i'(x)` of every basis function,
    /// written to `value` and `deriv` (each of length [`Lagrange::len`]).
    pub fn eval(&self, x: f64, value: &mut [f64], deriv: &mut [f64]) {
        let n = self.points.len();
        for i in 0..n {
            // l_i(x) = w_i prod_{j != i} (x - x_j); l_i' by the product rule.
            let mut v = self.weights[i];
            let mut d = 0.0;
            for j in 0..n {
                if j != i {
                    let f = x - self.points[j];
                    d = d * f + v;
                    v *= f;
                }
            }
            value[i] = v;
            deriv[i] = d;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gll_known_points() {
        let p = gll_points(2);
        assert_eq!(p, vec![-1.0, 0.0, 1.0]);
        let p = gll_points(3);
        let a = (1.0f64 / 5.0).sqrt();
        assert!((p[1] + a).abs() < 1e-15 && (p[2] - a).abs() < 1e-15);
        let p = gll_points(4);
        let b = (3.0f64 / 7.0).sqrt();
        assert!((p[1] + b).abs() < 1e-15 && p[2].abs() < 1e-15);
        for k in 1..=16 {
            let p = gll_points(k);
            assert!(p.windows(2).all(|w| w[0] < w[1]), "order {k}");
        }
    }

    #[test]
    fn lagrange_is_cardinal_and_exact_on_polynomials() {
        let b = Lagrange::gll(4);
        let mut v = vec![0.0; 5];
        let mut d = vec![0.0; 5];
        for (i, &x) in b.points().iter().enumerate() {
            b.eval(x, &mut v, &mut d);
            for (j, &vj) in v.iter().enumerate() {
                assert!((vj - if i == j { 1.0 } else { 0.0 }).abs() < 1e-13);
            }
        }
        // f = x^4 - 2x, f' = 4x^3 - 2
        let f: Vec<f64> = b.points().iter().map(|x| x.powi(4) - 2.0 * x).collect();
        let x = 0.3;
        b.eval(x, &mut v, &mut d);
        let fv: f64 = v.iter().zip(&f).map(|(a, b)| a * b).sum();
        let fd: f64 = d.iter().zip(&f).map(|(a, b)| a * b).sum();
        assert!((fv - (x.powi(4) - 2.0 * x)).abs() < 1e-13);
        assert!((fd - (4.0 * x.powi(3) - 2.0)).abs() < 1e-12);
    }
}
