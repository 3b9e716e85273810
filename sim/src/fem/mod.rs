//! Spectral-element building blocks on the reference element of
//! [`activenem_ground::element`] (re-exported here): the tabulation of a
//! Lagrange basis on a tensor-product quadrature, geometry records and the
//! batched element products.

pub use activenem_ground::element::{Lagrange1d, gauss_legendre, gauss_lobatto, legendre};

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
