//! Defect cores to sub-cell accuracy, inside one element's polynomial
//! interpolant.
//!
//! Within an element, `D11`, `D12` and the node coordinates `x`, `y` are
//! interpolated with the tensor-product Lagrange basis on the GLL nodes,
//! `f(xi, eta) = sum_ij f_ij l_i(xi) l_j(eta)` (i radial, j angular). A core is
//! a zero of `Q = D - I/2`, i.e. of `(D11 - 1/2, D12)`: Newton's method in
//! reference coordinates from the centre of the sub-cell whose winding is
//! nonzero (the polynomial's winding, so a zero is inside: [`crate::edges`]),
//! and failing that from the centres of its four quarters. The root is
//! accepted if Newton converges to a point within half a
//! sub-cell width of the start cell (a point slightly past the element's
//! edge is an extrapolation of its polynomial, and is kept); otherwise the core is
//! placed at the sub-cell centre ([`Core::refined`] tells which). The
//! physical position is the interpolated `(x, y)` at the root.
//!
//! Orientation of a `+1/2` defect (Vromans & Giomi 2016): the direction of
//! `div Q`, `(dQ11/dx + dQ12/dy, dQ12/dx - dQ11/dy)`, at the core. Our sign
//! convention: the angle points from the core toward the side where the
//! director is radial (along the comet's tail, away from its rounded head).
//! For `theta = arg(z - z0)/2 + c` the orientation is `2c`.

use activenem_ground::element::Lagrange1d as Lagrange;

/// A core estimate in one element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Core {
    /// Reference coordinate along the ray (radial), in `[-1, 1]` up to half a sub-cell of extrapolation.
    pub xi: f64,
    /// Reference coordinate around the object (angular), likewise.
    pub eta: f64,
    /// Physical position x.
    pub x: f64,
    /// Physical position y.
    pub y: f64,
    /// Interpolated lam1 at the core.
    pub lam1: f64,
    /// Direction of `div Q` at the core (radians, in `(-pi, pi]`).
    pub div_q_angle: f64,
    /// Whether Newton converged inside the allowed box (else: sub-cell centre).
    pub refined: bool,
    /// Newton iterations used.
    pub iterations: u32,
}

/// Interpolated values and reference derivatives at one point.
#[derive(Debug, Clone, Copy, Default)]
struct Point {
    f: [f64; 4],
    d_xi: [f64; 4],
    d_eta: [f64; 4],
}

/// Reusable work space for core refinement in elements of one order.
#[derive(Debug, Clone)]
pub struct CoreFinder {
    basis: Lagrange,
    va: Vec<f64>,
    da: Vec<f64>,
    vb: Vec<f64>,
    db: Vec<f64>,
    /// Element-local fields: x, y, D11, D12, each (k+1)^2 in local order.
    local: [Vec<f64>; 4],
    /// Maximum Newton iterations.
    pub max_iterations: u32,
    /// Newton stops when `|Q|` falls below this.
    pub tolerance: f64,
}

impl CoreFinder {
    /// Work space for elements of order `k`.
    pub fn new(k: usize) -> Self {
        let n = k + 1;
        Self {
            basis: Lagrange::gll(k),
            va: vec![0.0; n],
            da: vec![0.0; n],
            vb: vec![0.0; n],
            db: vec![0.0; n],
            local: std::array::from_fn(|_| vec![0.0; n * n]),
            max_iterations: 30,
            tolerance: 1e-12,
        }
    }

    /// The GLL points of the reference element.
    pub fn points(&self) -> &[f64] {
        &self.basis.nodes
    }

    /// Loads one element's nodes (`nodes` in local order) from global arrays.
    pub fn load(&mut self, nodes: &[u32], x: &[f64], y: &[f64], d11: &[f64], d12: &[f64]) {
        for (l, &g) in nodes.iter().enumerate() {
            let g = g as usize;
            self.local[0][l] = x[g];
            self.local[1][l] = y[g];
            self.local[2][l] = d11[g];
            self.local[3][l] = d12[g];
        }
    }

    fn eval(&mut self, xi: f64, eta: f64) -> Point {
        self.basis.eval(xi, &mut self.va, &mut self.da);
        self.basis.eval(eta, &mut self.vb, &mut self.db);
        let n = self.va.len();
        let mut p = Point::default();
        for j in 0..n {
            for i in 0..n {
                let l = j * n + i;
                let w = self.va[i] * self.vb[j];
                let wx = self.da[i] * self.vb[j];
                let we = self.va[i] * self.db[j];
                for c in 0..4 {
                    let v = self.local[c][l];
                    p.f[c] += w * v;
                    p.d_xi[c] += wx * v;
                    p.d_eta[c] += we * v;
                }
            }
        }
        p
    }

    /// Newton's method on `Q = 0` from `(xi, eta)`; the root if it
    /// converges inside the sub-cell `(a0, a1, b0, b1)` grown by half its
    /// width on each side (a little extrapolation past the element edge is
    /// allowed, and a start in one sub-cell cannot land on the core of a
    /// defect two sub-cells away), and the iterations used.
    fn newton(
        &mut self,
        mut xi: f64,
        mut eta: f64,
        (a0, a1, b0, b1): (f64, f64, f64, f64),
    ) -> (Option<(f64, f64)>, u32) {
        let (wa, wb) = (a1 - a0, b1 - b0);
        let limit = 2.0 * wa.max(wb);
        let mut converged = false;
        let mut iterations = 0;
        for it in 0..self.max_iterations {
            iterations = it + 1;
            let p = self.eval(xi, eta);
            let (f1, f2) = (p.f[2] - 0.5, p.f[3]);
            if f1.hypot(f2) < self.tolerance {
                converged = true;
                break;
            }
            let (j11, j12, j21, j22) = (p.d_xi[2], p.d_eta[2], p.d_xi[3], p.d_eta[3]);
            let det = j11 * j22 - j12 * j21;
            if !det.is_finite() || det == 0.0 {
                break;
            }
            let mut sx = (j22 * f1 - j12 * f2) / det;
            let mut se = (-j21 * f1 + j11 * f2) / det;
            // damp long steps
            let len = sx.hypot(se);
            if len > limit {
                sx *= limit / len;
                se *= limit / len;
            }
            xi -= sx;
            eta -= se;
            if xi.abs() > 1.5 || eta.abs() > 1.5 {
                break;
            }
            if len < 1e-14 {
                converged = true;
                break;
            }
        }
        let inside = (a0 - 0.5 * wa..=a1 + 0.5 * wa).contains(&xi)
            && (b0 - 0.5 * wb..=b1 + 0.5 * wb).contains(&eta);
        ((converged && inside).then_some((xi, eta)), iterations)
    }

    /// Physical position of the reference point `(xi, eta)` of the loaded element.
    pub fn position(&mut self, xi: f64, eta: f64) -> (f64, f64) {
        let p = self.eval(xi, eta);
        (p.f[0], p.f[1])
    }

    /// The core in sub-cell `(i, j)` of the loaded element: Newton from the
    /// sub-cell's centre, then from the centres of its four quarters, the
    /// first root inside the accepted box.
    pub fn find(&mut self, i: usize, j: usize) -> Core {
        let pts = &self.basis.nodes;
        let (a0, a1, b0, b1) = (pts[i], pts[i + 1], pts[j], pts[j + 1]);
        let (wa, wb) = (a1 - a0, b1 - b0);
        let (cx, ce) = (0.5 * (a0 + a1), 0.5 * (b0 + b1));
        let mut iterations = 0;
        let mut found = None;
        for (fa, fb) in [
            (0.5, 0.5),
            (0.25, 0.25),
            (0.75, 0.25),
            (0.75, 0.75),
            (0.25, 0.75),
        ] {
            let (root, its) = self.newton(a0 + fa * wa, b0 + fb * wb, (a0, a1, b0, b1));
            iterations += its;
            if root.is_some() {
                found = root;
                break;
            }
        }
        let refined = found.is_some();
        let (xi, eta) = found.unwrap_or((cx, ce));
        let p = self.eval(xi, eta);
        // physical gradients: grad_x f = J^{-T} grad_ref f, J = [[x_xi, x_eta], [y_xi, y_eta]]
        let (x_xi, x_eta, y_xi, y_eta) = (p.d_xi[0], p.d_eta[0], p.d_xi[1], p.d_eta[1]);
        let jac = x_xi * y_eta - x_eta * y_xi;
        let grad = |c: usize| {
            let (fa, fb) = (p.d_xi[c], p.d_eta[c]);
            (
                (y_eta * fa - y_xi * fb) / jac,
                (-x_eta * fa + x_xi * fb) / jac,
            )
        };
        let (q11_x, q11_y) = grad(2);
        let (q12_x, q12_y) = grad(3);
        let div_q = (q11_x + q12_y, q12_x - q11_y);
        Core {
            xi,
            eta,
            x: p.f[0],
            y: p.f[1],
            lam1: crate::director::lam1(p.f[2], p.f[3]),
            div_q_angle: div_q.1.atan2(div_q.0),
            refined,
            iterations,
        }
    }
}
