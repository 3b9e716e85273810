//! Spectral-element building blocks: Gauss-Lobatto-Legendre nodes, Gauss
//! quadrature, Lagrange bases in barycentric form and their tabulation on a
//! tensor-product quadrature.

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

/// A 2-D tensor-product basis tabulated at tensor-product Gauss points.
///
/// Local basis index is `j * n1 + i` (i along the first reference
/// coordinate `xi`, j along `eta`); quadrature point index is
/// `qj * nq + qi`.
#[derive(Debug, Clone)]
pub struct Tabulation {
    /// Basis functions per direction.
    pub n1: usize,
    /// Quadrature points per direction.
    pub nq: usize,
    /// Values, `[q * n1^2 + l]`.
    pub val: Vec<f64>,
    /// d/dxi, same layout.
    pub dxi: Vec<f64>,
    /// d/deta, same layout.
    pub deta: Vec<f64>,
}

impl Tabulation {
    /// Tabulate the tensor basis of `basis` at the 1-D points `qx`.
    pub fn new(basis: &Lagrange1d, qx: &[f64]) -> Self {
        let n1 = basis.len();
        let nq = qx.len();
        let mut v1 = vec![0.0; nq * n1];
        let mut d1 = vec![0.0; nq * n1];
        for (q, &x) in qx.iter().enumerate() {
            let (a, b) = (&mut v1[q * n1..(q + 1) * n1], &mut d1[q * n1..(q + 1) * n1]);
            basis.eval(x, a, b);
        }
        let nb = n1 * n1;
        let mut val = vec![0.0; nq * nq * nb];
        let mut dxi = vec![0.0; nq * nq * nb];
        let mut deta = vec![0.0; nq * nq * nb];
        for qj in 0..nq {
            for qi in 0..nq {
                let q = qj * nq + qi;
                for j in 0..n1 {
                    for i in 0..n1 {
                        let l = j * n1 + i;
                        val[q * nb + l] = v1[qi * n1 + i] * v1[qj * n1 + j];
                        dxi[q * nb + l] = d1[qi * n1 + i] * v1[qj * n1 + j];
                        deta[q * nb + l] = v1[qi * n1 + i] * d1[qj * n1 + j];
                    }
                }
            }
        }
        Tabulation {
            n1,
            nq,
            val,
            dxi,
            deta,
        }
    }

    /// Number of 2-D basis functions.
    pub fn nb(&self) -> usize {
        self.n1 * self.n1
    }

    /// The tabulated tables `tables` (each `[q * nb + l]`, e.g. `&t.val`,
    /// `&t.dxi`) stacked as the row blocks of one column-major
    /// `(tables.len() nq^2) x nb` matrix: column `l` holds basis function
    /// `l` at every point, table after table (the reference operator of a
    /// GEMM over all elements).
    pub fn stacked(&self, tables: &[&[f64]]) -> Vec<f64> {
        let nb = self.nb();
        let nq2 = self.nq * self.nq;
        let rows = tables.len() * nq2;
        let mut out = vec![0.0; rows * nb];
        for l in 0..nb {
            for (t, table) in tables.iter().enumerate() {
                for q in 0..nq2 {
                    out[l * rows + t * nq2 + q] = table[q * nb + l];
                }
            }
        }
        out
    }
}

/// Geometry of one element at its quadrature points: position, inverse
/// Jacobian and weight times determinant, 7 numbers per point
/// (`x, y, ixx, ixy, iyx, iyy, wdet`) where `inv = [[ixx, ixy], [iyx, iyy]]`
/// maps physical to reference gradients: `d/dx = ixx d/dxi + iyx d/deta`,
/// `d/dy = ixy d/dxi + iyy d/deta`.
pub const GEOM_STRIDE: usize = 7;

/// Fill one quadrature point's geometry record from position, Jacobian
/// `J = [[dx/dxi, dx/deta], [dy/dxi, dy/deta]]` and weight; returns `det J`.
pub fn geometry_record(out: &mut [f64], x: [f64; 2], jac: [[f64; 2]; 2], w: f64) -> f64 {
    let det = jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0];
    let id = 1.0 / det;
    // inverse of J: [[dxi/dx, dxi/dy], [deta/dx, deta/dy]]
    out[0] = x[0];
    out[1] = x[1];
    out[2] = jac[1][1] * id; // dxi/dx
    out[3] = -jac[0][1] * id; // dxi/dy
    out[4] = -jac[1][0] * id; // deta/dx
    out[5] = jac[0][0] * id; // deta/dy
    out[6] = w * det;
    det
}

/// `out = a b`, `out` column-major `a.nrows() x b.ncols()`: one
/// sequential GEMM (faer's SIMD kernels) for the batched element operators,
/// where the calling loops already run in parallel or the product is too
/// small to split.
pub fn gemm(out: &mut [f64], a: faer::MatRef<'_, f64>, b: faer::MatRef<'_, f64>) {
    faer::linalg::matmul::matmul(
        faer::MatMut::from_column_major_slice_mut(out, a.nrows(), b.ncols()),
        faer::Accum::Replace,
        a,
        b,
        1.0,
        faer::Par::Seq,
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadrature_exactness() {
        for n in 1..10 {
            let (x, w) = gauss_legendre(n);
            for p in 0..2 * n {
                let s: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(p as i32)).sum();
                let exact = if p % 2 == 1 {
                    0.0
                } else {
                    2.0 / (p as f64 + 1.0)
                };
                assert!((s - exact).abs() < 1e-14, "gauss n={n} p={p}");
            }
            let (x, w) = gauss_lobatto(n);
            for p in 0..2 * n {
                let s: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(p as i32)).sum();
                let exact = if p % 2 == 1 {
                    0.0
                } else {
                    2.0 / (p as f64 + 1.0)
                };
                assert!((s - exact).abs() < 1e-14, "gll n={n} p={p}");
            }
        }
    }

    #[test]
    fn lagrange_derivatives() {
        for k in 2..=6 {
            let b = Lagrange1d::gll(k);
            let mut v = vec![0.0; k + 1];
            let mut d = vec![0.0; k + 1];
            // interpolation of x^k is exact; so is its derivative
            for &x in &[-1.0, -0.37, 0.0, 0.81, 1.0] {
                b.eval(x, &mut v, &mut d);
                let f: f64 = (0..=k).map(|j| v[j] * b.nodes[j].powi(k as i32)).sum();
                let df: f64 = (0..=k).map(|j| d[j] * b.nodes[j].powi(k as i32)).sum();
                assert!((f - x.powi(k as i32)).abs() < 1e-13);
                assert!((df - k as f64 * x.powi(k as i32 - 1)).abs() < 1e-12);
            }
        }
    }
}
