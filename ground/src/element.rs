//! The reference element: Gauss-Legendre quadrature, Gauss-Lobatto-Legendre
//! (GLL) nodes and the 1-D Lagrange basis on them, in barycentric form.
//!
//! An element of order `k` carries `(k+1)^2` nodes at the tensor product of
//! the `k+1` GLL points `-1 = xi_0 < xi_1 < ... < xi_k = 1`; local node
//! `(i, j)` (i radial, j angular) sits at `(xi_i, xi_j)`, and a field is
//! interpolated as `sum_ij f_ij l_i(xi) l_j(eta)`. The solver, the recorded
//! mesh and the tracker all use these tables, so they agree bit for bit.

/// Legendre polynomial `P_n(x)` and its derivative.
pub fn legendre(n: usize, x: f64) -> (f64, f64) {
    if n == 0 {
        return (1.0, 0.0);
    }
    let (mut p0, mut p1) = (1.0, x);
    for k in 2..=n {
        let kf = k as f64;
        let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
        p0 = p1;
        p1 = p2;
    }
    // P_n'(x) = n (x P_n - P_{n-1}) / (x^2 - 1); use the recurrence-free form
    // away from the ends, and the closed form at the ends.
    let nf = n as f64;
    let dp = if (x * x - 1.0).abs() < 1e-14 {
        0.5 * nf * (nf + 1.0) * x.signum().powi(n as i32 + 1)
    } else {
        nf * (x * p1 - p0) / (x * x - 1.0)
    };
    (p1, dp)
}

/// Gauss-Legendre points and weights on [-1, 1], `n` points, ascending.
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    assert!(n >= 1);
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n {
        // Initial guess: Chebyshev-like, ascending.
        let mut z = -(std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        for _ in 0..100 {
            let (p, dp) = legendre(n, z);
            let dz = p / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        let (_, dp) = legendre(n, z);
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
    symmetrize(&mut x, &mut w);
    (x, w)
}

/// Gauss-Lobatto-Legendre points and weights on [-1, 1]: `n + 1` points
/// (the ends and the roots of `P_n'`), ascending.
pub fn gauss_lobatto(n: usize) -> (Vec<f64>, Vec<f64>) {
    assert!(n >= 1);
    let m = n + 1;
    let mut x = vec![0.0; m];
    let mut w = vec![0.0; m];
    let nf = n as f64;
    for i in 0..m {
        let mut z = -(std::f64::consts::PI * i as f64 / nf).cos();
        if i > 0 && i < n {
            // Newton on (1 - x^2) P_n'(x), using P_n'' from the Legendre ODE.
            for _ in 0..100 {
                let (p, dp) = legendre(n, z);
                // (1-x^2) P'' - 2x P' + n(n+1) P = 0
                let d2p = (2.0 * z * dp - nf * (nf + 1.0) * p) / (1.0 - z * z);
                let dz = dp / d2p;
                z -= dz;
                if dz.abs() < 1e-16 {
                    break;
                }
            }
        }
        let (p, _) = legendre(n, z);
        x[i] = z;
        w[i] = 2.0 / (nf * (nf + 1.0) * p * p);
    }
    x[0] = -1.0;
    x[n] = 1.0;
    symmetrize(&mut x, &mut w);
    (x, w)
}

fn symmetrize(x: &mut [f64], w: &mut [f64]) {
    let n = x.len();
    for i in 0..n / 2 {
        let j = n - 1 - i;
        let xm = 0.5 * (x[j] - x[i]);
        x[i] = -xm;
        x[j] = xm;
        let wm = 0.5 * (w[i] + w[j]);
        w[i] = wm;
        w[j] = wm;
    }
    if n % 2 == 1 {
        x[n / 2] = 0.0;
    }
}

/// A 1-D Lagrange basis on given nodes, evaluated in barycentric form.
#[derive(Debug, Clone)]
pub struct Lagrange1d {
    /// Interpolation nodes on [-1, 1].
    pub nodes: Vec<f64>,
    /// Barycentric weights `1 / prod_{m != j} (x_j - x_m)`.
    pub weights: Vec<f64>,
}

impl Lagrange1d {
    /// Basis on the given nodes.
    pub fn new(nodes: Vec<f64>) -> Self {
        let n = nodes.len();
        let weights = (0..n)
            .map(|j| {
                1.0 / (0..n)
                    .filter(|&m| m != j)
                    .map(|m| nodes[j] - nodes[m])
                    .product::<f64>()
            })
            .collect();
        Lagrange1d { nodes, weights }
    }

    /// Basis on the `k + 1` GLL points (degree `k`).
    pub fn gll(k: usize) -> Self {
        Self::new(gauss_lobatto(k).0)
    }

    /// Number of basis functions.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// True if the basis is empty.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Values and first derivatives of all basis functions at `x`.
    pub fn eval(&self, x: f64, val: &mut [f64], der: &mut [f64]) {
        let n = self.len();
        for j in 0..n {
            let mut v = self.weights[j];
            let mut d = 0.0;
            for m in 0..n {
                if m == j {
                    continue;
                }
                // product rule: d(v * (x - x_m)) = d * (x - x_m) + v
                d = d * (x - self.nodes[m]) + v;
                v *= x - self.nodes[m];
            }
            val[j] = v;
            der[j] = d;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gll_points_are_the_known_ones() {
        // Closed forms: k = 2: 0; k = 3: +-sqrt(1/5); k = 4: 0, +-sqrt(3/7).
        assert_eq!(gauss_lobatto(2).0, vec![-1.0, 0.0, 1.0]);
        let p = gauss_lobatto(3).0;
        let a = (1.0f64 / 5.0).sqrt();
        assert!((p[1] + a).abs() < 1e-15 && (p[2] - a).abs() < 1e-15);
        let p = gauss_lobatto(4).0;
        let b = (3.0f64 / 7.0).sqrt();
        assert!((p[1] + b).abs() < 1e-15 && p[2].abs() < 1e-15);
        for k in 1..=16 {
            let (p, w) = gauss_lobatto(k);
            assert!(p.windows(2).all(|w| w[0] < w[1]), "order {k}");
            // the weights integrate 1 exactly
            assert!((w.iter().sum::<f64>() - 2.0).abs() < 1e-13, "order {k}");
        }
    }

    #[test]
    fn gauss_legendre_integrates_degree_2n_minus_1_exactly() {
        for n in 1..=12 {
            let (x, w) = gauss_legendre(n);
            let deg = 2 * n - 1;
            let exact = if deg % 2 == 0 {
                2.0 / (deg as f64 + 1.0)
            } else {
                0.0
            };
            let q: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(deg as i32)).sum();
            assert!((q - exact).abs() < 1e-14, "n = {n}: {q} vs {exact}");
            let even = deg - 1;
            let q: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(even as i32)).sum();
            assert!((q - 2.0 / (even as f64 + 1.0)).abs() < 1e-14, "n = {n}");
        }
    }

    #[test]
    fn lagrange_is_cardinal_and_exact_on_polynomials() {
        let b = Lagrange1d::gll(4);
        let mut v = vec![0.0; 5];
        let mut d = vec![0.0; 5];
        for (i, &x) in b.nodes.iter().enumerate() {
            b.eval(x, &mut v, &mut d);
            for (j, &vj) in v.iter().enumerate() {
                assert!((vj - if i == j { 1.0 } else { 0.0 }).abs() < 1e-13);
            }
        }
        // f = x^4 - 2x, f' = 4x^3 - 2
        let f: Vec<f64> = b.nodes.iter().map(|x| x.powi(4) - 2.0 * x).collect();
        let x = 0.3;
        b.eval(x, &mut v, &mut d);
        let fv: f64 = v.iter().zip(&f).map(|(a, b)| a * b).sum();
        let fd: f64 = d.iter().zip(&f).map(|(a, b)| a * b).sum();
        assert!((fv - (x.powi(4) - 2.0 * x)).abs() < 1e-13);
        assert!((fd - (4.0 * x.powi(3) - 2.0)).abs() < 1e-12);
    }
}
