//! The moving O-grid between a circular object and the container.
//!
//! `N_theta` rays leave the object centre `x_o`; each carries `N_r` elements
//! graded symmetrically toward both walls. A point with angle `phi` and
//! graded radial coordinate `s in [0, 1]` sits at
//! `x = x_o + (a + s (L(phi) - a)) e(phi)` with `L` the ray distance from
//! `x_o` to the wall. The map is evaluated exactly wherever it is needed.
//! In the circle and the ellipse the rays keep fixed lab-frame angles
//! ([`RayLayout::Uniform`]); in the rounded square the element edges lie
//! on the rays through the wall's side-arc junctions, whose angles move
//! with `x_o` ([`RayLayout::Aligned`]), because an element straddling a
//! junction has a map that is only once differentiable and the drag then
//! did not converge under refinement.
//!
//! Numbering (the data contract): [`activenem_ground::ogrid`], through
//! [`Mesh::grid`]; `a` counts counterclockwise from lab angle 0 in both
//! layouts, local nodes sit at the GLL points of
//! [`activenem_ground::element`].

use crate::fem::{GEOM_STRIDE, gauss_lobatto, geometry_record};
use crate::geometry::{Container, Vec2};
use activenem_ground::ogrid::{OGrid, Resolution};
use rayon::prelude::*;
use std::f64::consts::PI;

/// Errors from mesh construction.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MeshError {
    /// A parameter is out of range.
    #[error("invalid mesh parameter: {0}")]
    Invalid(String),
    /// The object does not fit inside the container at this position.
    #[error("object at ({0}, {1}) does not fit in the container")]
    NoFit(f64, f64),
}

/// Exact geometric derivatives of the map at one reference point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapPoint {
    /// Physical position.
    pub x: Vec2,
    /// `[[dx/dxi, dx/deta], [dy/dxi, dy/deta]]`.
    pub jac: [[f64; 2]; 2],
}

/// Where the angular element edges lie.
#[derive(Debug, Clone, PartialEq)]
pub enum RayLayout {
    /// At the fixed lab angles `2 pi e_theta / N_theta` (circle, ellipse).
    Uniform,
    /// On the rays from `x_o` through the wall's junction points, where its
    /// curvature jumps (the rounded square's side-arc joins), so that no
    /// element straddles a join and each element's map is smooth: the ray
    /// at lab angle 0 and the 8 junction rays cut the wall into 9
    /// segments, segment `m` holding `counts[m]` elements evenly spaced in
    /// angle. The edges move with `x_o` (angles `phi(x_o)`, and the mesh
    /// velocity has a tangential part). Without it the rounded square's
    /// drag did not converge under refinement (it wandered by 0.5 to 1.5%:
    /// test `ellipse_and_rounded_square_drag_converges`).
    Aligned {
        /// The junction points, counterclockwise from lab angle 0.
        points: Vec<Vec2>,
        /// Elements per segment (9 segments).
        counts: Vec<usize>,
        /// First angular element of each segment, then `N_theta`.
        first: Vec<usize>,
    },
    /// Rays clustered toward the far side of an off-centre object, where
    /// the gap and the flow are largest: the ray of uniform angle `theta`
    /// points at lab angle
    /// `phi = theta + (c / l) (x_o sin theta - y_o cos theta)`,
    /// so `d phi / d theta = 1 + (c / l) |x_o| cos(theta - theta_o)` with
    /// `theta_o` the object's direction from the container centre: rays
    /// are `(1 + beta) / (1 - beta)` times denser on the far side than on
    /// the near side, `beta = c |x_o| / l`, and uniform with the object at
    /// the centre. `l` is the container's largest extent less the object
    /// radius, an upper bound on `|x_o|`, so `beta <= c < 1` and the map is
    /// monotone. The angles move with `x_o` (linearly), and the mesh
    /// velocity has the matching tangential part.
    Clustered {
        /// Clustering strength `c` in `[0, 0.9]`.
        strength: f64,
        /// `l`: the bound on `|x_o|` the strength is scaled by.
        reach: f64,
        /// Rays also gathered at the contact point, in proportion to the
        /// gap ([`contact_angle`]): the weight `m` in `[0, 0.8]` (circle
        /// only; 0: none).
        contact: f64,
    },
}

/// Largest ray clustering [`Mesh::with_ray_clustering`] accepts: rays at most
/// 19 times denser on the far side than on the near side.
pub const MAX_RAY_CLUSTERING: f64 = 0.9;

/// Largest contact clustering weight [`Mesh::with_contact_clustering`]
/// accepts (rays elsewhere at least 1 / (1 - 0.8) = 5 times sparser at
/// most).
pub const MAX_CONTACT_CLUSTERING: f64 = 0.8;

/// The contact map: a fraction `m` of the rays gathered at the contact
/// point of a circular container (radius `l + a`, object radius `a`, object
/// at `x_o`), composed after a map `(phi1, dphi1/deta, dphi1/dx_o)`. The
/// lab angle `phi` solves `G(phi) = phi1` with
///
/// ```text
/// G(phi) = phi - m h(phi - theta_n, Q),  h(u, Q) = u - 2 atan(Q tan(u / 2)),
/// ```
///
/// the distribution of a uniform density mixed with weight `m` with a
/// Poisson kernel centred on the contact direction `theta_n` (the direction
/// of `x_o`): the ray density at the contact point is `(1 - m) + m Q` times
/// the uniform one, and the kernel's half width `2 / (Q + 1)` follows the
/// lubrication layer, `Q = 1 + (r / l) (sqrt(1 + a / (2 delta)) - 1)` with
/// `r = |x_o|` and `delta = l - r` the gap (half width `2 sqrt(2 delta / a)`
/// radians when `delta` is small; `Q = 1`, no gathering, with the object at
/// the centre, where `theta_n` is undefined). `G' >= 1 - m > 0`, so `phi`
/// is found by a bracketed Newton iteration; its gradients follow from
/// `G(phi(x_o), x_o) = phi1(x_o)`.
pub fn contact_angle(
    (phi1, dphi1, gphi1): (f64, f64, Vec2),
    x_o: Vec2,
    m: f64,
    l: f64,
    a: f64,
) -> (f64, f64, Vec2) {
    let r = x_o[0].hypot(x_o[1]);
    let delta = (l - r).max(1e-300);
    let big_s = (1.0 + a / (2.0 * delta)).sqrt();
    let q = 1.0 + (r / l) * (big_s - 1.0);
    // dQ/dr, for the gradient
    let dq_dr = (big_s - 1.0) / l + (r / l) * a / (4.0 * big_s * delta * delta);
    let theta_n = x_o[1].atan2(x_o[0]);
    // h(u) with u wrapped to (-pi, pi]: continuous across the wrap (h = 0 at
    // u = +-pi), with its derivatives in u and Q
    let h = |phi: f64| {
        let u = (phi - theta_n + PI).rem_euclid(2.0 * PI) - PI;
        let (sh, ch) = (0.5 * u).sin_cos();
        let den = ch * ch + q * q * sh * sh;
        let hv = u - 2.0 * (q * sh).atan2(ch);
        let hu = 1.0 - q / den;
        let hq = -u.sin() / den;
        (hv, hu, hq)
    };
    // G(phi) = phi1 with |h| <= pi: phi in [phi1 - m pi, phi1 + m pi]
    let (mut lo, mut hi) = (phi1 - m * PI, phi1 + m * PI);
    let mut phi = phi1;
    for _ in 0..100 {
        let (hv, hu, _) = h(phi);
        let g = phi - m * hv - phi1;
        if g.abs() < 1e-15 {
            break;
        }
        if g > 0.0 {
            hi = phi;
        } else {
            lo = phi;
        }
        let next = phi - g / (1.0 - m * hu);
        phi = if next > lo && next < hi {
            next
        } else {
            0.5 * (lo + hi)
        };
    }
    let (_, hu, hq) = h(phi);
    let gp = 1.0 - m * hu;
    // d(theta_n)/dx_o and dQ/dx_o; at the centre h_u = 0 and Q = 1 exactly,
    // and the product h_u grad theta_n tends to -dQ/dr (sin, -cos)(phi)
    // which the limit below takes
    let (g_theta, g_q) = if r > 1e-12 {
        (
            [-x_o[1] / (r * r), x_o[0] / (r * r)],
            [dq_dr * x_o[0] / r, dq_dr * x_o[1] / r],
        )
    } else {
        ([0.0; 2], [0.0; 2])
    };
    // G_xo = m h_u grad theta_n - m h_Q grad Q
    let mut gx = [
        m * hu * g_theta[0] - m * hq * g_q[0],
        m * hu * g_theta[1] - m * hq * g_q[1],
    ];
    if r <= 1e-12 {
        // G ~ phi + m (Q - 1) sin(phi - theta_n), Q - 1 ~ dQ/dr r: G_xo =
        // m dQ/dr (sin phi, -cos phi)
        let (sp, cp) = phi.sin_cos();
        gx = [m * dq_dr * sp, -m * dq_dr * cp];
    }
    (
        phi,
        dphi1 / gp,
        [(gphi1[0] - gx[0]) / gp, (gphi1[1] - gx[1]) / gp],
    )
}

/// The structured O-grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// Container wall.
    pub container: Container,
    /// Object radius `a`.
    pub radius: f64,
    /// Element order `k`.
    pub k: usize,
    /// Elements around.
    pub n_theta: usize,
    /// Elements along each ray.
    pub n_r: usize,
    /// Ratio of largest to smallest radial element.
    pub grading: f64,
    /// Radial element boundaries in `s`, `n_r + 1` values from 0 to 1.
    pub s_edges: Vec<f64>,
    /// GLL points of order `k` on [-1, 1].
    pub gll: Vec<f64>,
    /// Where the angular element edges lie.
    pub layout: RayLayout,
}

impl Mesh {
    /// Build the mesh topology (positions follow from `x_o` on demand).
    pub fn new(
        container: Container,
        radius: f64,
        k: usize,
        n_theta: usize,
        n_r: usize,
        grading: f64,
    ) -> Result<Self, MeshError> {
        Resolution::new(k, n_theta, n_r)
            .validate()
            .map_err(|e| MeshError::Invalid(e.to_string()))?;
        container
            .check()
            .map_err(|e| MeshError::Invalid(e.to_string()))?;
        if !(grading >= 1.0 && grading.is_finite() && radius > 0.0) {
            return Err(MeshError::Invalid(format!(
                "grading = {grading}, radius = {radius}"
            )));
        }
        Ok(Mesh {
            container,
            radius,
            k,
            n_theta,
            n_r,
            grading,
            s_edges: graded_edges(n_r, grading),
            gll: gauss_lobatto(k).0,
            layout: ray_layout(container, radius, n_theta),
        })
    }

    /// The same mesh with its rays clustered toward the far side of the
    /// object with strength `c` ([`RayLayout::Clustered`]; `c = 0` leaves
    /// the mesh as it is). Only the circle and the ellipse, whose rays keep
    /// fixed lab angles otherwise, take it: the rounded square's rays
    /// follow its junctions.
    pub fn with_ray_clustering(mut self, c: f64) -> Result<Self, MeshError> {
        if !(0.0..=MAX_RAY_CLUSTERING).contains(&c) {
            return Err(MeshError::Invalid(format!(
                "ray clustering = {c} is outside 0..={MAX_RAY_CLUSTERING}"
            )));
        }
        if c == 0.0 {
            return Ok(self);
        }
        if self.layout != RayLayout::Uniform {
            return Err(MeshError::Invalid(format!(
                "ray clustering = {c}: only the circle and the ellipse take it (the rounded square's rays follow its junctions)"
            )));
        }
        let reach = self.container.max_extent() - self.radius;
        if reach.is_nan() || reach <= 0.0 {
            return Err(MeshError::Invalid(format!(
                "ray clustering = {c}: the object (radius {}) does not fit the container",
                self.radius
            )));
        }
        self.layout = RayLayout::Clustered {
            strength: c,
            reach,
            contact: 0.0,
        };
        Ok(self)
    }

    /// The same mesh with a fraction `m` of its rays gathered at the
    /// contact point, the wall point nearest the object, in a window whose
    /// width follows the lubrication layer `sqrt(2 a delta)`
    /// ([`contact_angle`]); composes with [`Mesh::with_ray_clustering`].
    /// The circle only (its contact point is along `x_o`). `m = 0` leaves
    /// the mesh as it is.
    pub fn with_contact_clustering(mut self, m: f64) -> Result<Self, MeshError> {
        if !(0.0..=MAX_CONTACT_CLUSTERING).contains(&m) {
            return Err(MeshError::Invalid(format!(
                "contact clustering = {m} is outside 0..={MAX_CONTACT_CLUSTERING}"
            )));
        }
        if m == 0.0 {
            return Ok(self);
        }
        let Container::Circle { r } = self.container else {
            return Err(MeshError::Invalid(format!(
                "contact clustering = {m}: only the circle takes it"
            )));
        };
        let reach = r - self.radius;
        if reach.is_nan() || reach <= 0.0 {
            return Err(MeshError::Invalid(format!(
                "contact clustering = {m}: the object (radius {}) does not fit the container",
                self.radius
            )));
        }
        self.layout = match self.layout {
            RayLayout::Clustered { strength, .. } => RayLayout::Clustered {
                strength,
                reach,
                contact: m,
            },
            _ => RayLayout::Clustered {
                strength: 0.0,
                reach,
                contact: m,
            },
        };
        Ok(self)
    }

    /// Angle and its gradient in `x_o` of segment boundary `m` (0..=9) of an
    /// aligned layout: the ray at lab angle 0, the junction rays, `2 pi`.
    fn boundary(points: &[Vec2], x_o: Vec2, m: usize) -> (f64, Vec2) {
        if m == 0 {
            return (0.0, [0.0, 0.0]);
        }
        if m > points.len() {
            return (2.0 * PI, [0.0, 0.0]);
        }
        let p = points[m - 1];
        let (dx, dy) = (p[0] - x_o[0], p[1] - x_o[1]);
        let r2 = dx * dx + dy * dy;
        (dy.atan2(dx).rem_euclid(2.0 * PI), [dy / r2, -dx / r2])
    }

    /// The edge angles `[phi_0, phi_1]` of angular element `e_theta` for
    /// object centre `x_o`, and their gradients in `x_o` (zero for the
    /// uniform layout).
    pub fn element_edges(&self, x_o: Vec2, e_theta: usize) -> ([f64; 2], [Vec2; 2]) {
        match &self.layout {
            RayLayout::Uniform => {
                let n = self.n_theta as f64;
                (
                    [
                        2.0 * PI * e_theta as f64 / n,
                        2.0 * PI * (e_theta + 1) as f64 / n,
                    ],
                    [[0.0; 2]; 2],
                )
            }
            RayLayout::Aligned {
                points,
                counts,
                first,
            } => {
                let m = first.partition_point(|&f| f <= e_theta) - 1;
                let (b0, d0) = Self::boundary(points, x_o, m);
                let (b1, d1) = Self::boundary(points, x_o, m + 1);
                let n = counts[m] as f64;
                let i = (e_theta - first[m]) as f64;
                let at = |t: f64| {
                    (
                        b0 + (b1 - b0) * t,
                        [d0[0] + (d1[0] - d0[0]) * t, d0[1] + (d1[1] - d0[1]) * t],
                    )
                };
                let (p0, g0) = at(i / n);
                // the segment's last edge is exactly its boundary, as the
                // next segment's first one is
                let (p1, g1) = if e_theta + 1 == first[m + 1] {
                    (b1, d1)
                } else {
                    at((i + 1.0) / n)
                };
                ([p0, p1], [g0, g1])
            }
            RayLayout::Clustered { .. } => {
                let (p0, _, g0) = self.angle_at(x_o, e_theta, -1.0);
                let (p1, _, g1) = self.angle_at(x_o, e_theta, 1.0);
                ([p0, p1], [g0, g1])
            }
        }
    }

    /// Lab angle of reference `eta` in angular element `e_theta`, `d phi /
    /// d eta`, and `d phi / d x_o`, for object centre `x_o`.
    pub fn angle_at(&self, x_o: Vec2, e_theta: usize, eta: f64) -> (f64, f64, Vec2) {
        match self.layout {
            RayLayout::Uniform => {
                return (self.angle(e_theta, eta), self.dangle_deta(), [0.0; 2]);
            }
            RayLayout::Clustered {
                strength,
                reach,
                contact,
            } => {
                let theta = self.angle(e_theta, eta);
                let f = strength / reach;
                let (s, c) = theta.sin_cos();
                let far = (
                    theta + f * (x_o[0] * s - x_o[1] * c),
                    (1.0 + f * (x_o[0] * c + x_o[1] * s)) * self.dangle_deta(),
                    [f * s, -f * c],
                );
                if contact == 0.0 {
                    return far;
                }
                return contact_angle(far, x_o, contact, reach, self.radius);
            }
            RayLayout::Aligned { .. } => {}
        }
        let ([p0, p1], [g0, g1]) = self.element_edges(x_o, e_theta);
        let t = 0.5 * (eta + 1.0);
        (
            p0 + (p1 - p0) * t,
            0.5 * (p1 - p0),
            [g0[0] + (g1[0] - g0[0]) * t, g0[1] + (g1[1] - g0[1]) * t],
        )
    }

    /// Angular node positions, `N_theta k`.
    pub fn n_ang(&self) -> usize {
        self.grid().n_ang()
    }

    /// Radial node positions, `N_r k + 1`.
    pub fn n_rad(&self) -> usize {
        self.grid().n_rad()
    }

    /// Number of velocity nodes.
    pub fn n_nodes(&self) -> usize {
        self.grid().n_nodes()
    }

    /// Number of elements.
    pub fn n_elements(&self) -> usize {
        self.grid().n_elements()
    }

    /// Nodes per element, `(k + 1)^2`.
    pub fn nodes_per_element(&self) -> usize {
        self.grid().nodes_per_element()
    }

    /// The O-grid numbering of this mesh.
    pub fn grid(&self) -> OGrid {
        Resolution::new(self.k, self.n_theta, self.n_r).grid()
    }

    /// Lab angle of element-local reference coordinate `eta` in angular
    /// element `e_theta` in the uniform layout (see [`Mesh::angle_at`] for
    /// any layout).
    pub fn angle(&self, e_theta: usize, eta: f64) -> f64 {
        2.0 * PI * (e_theta as f64 + 0.5 * (eta + 1.0)) / self.n_theta as f64
    }

    /// `d phi / d eta` in the uniform layout (constant).
    pub fn dangle_deta(&self) -> f64 {
        PI / self.n_theta as f64
    }

    /// Graded radial coordinate of reference `xi` in radial element `e_r`,
    /// and `ds/dxi`.
    pub fn s_of(&self, e_r: usize, xi: f64) -> (f64, f64) {
        let (s0, s1) = (self.s_edges[e_r], self.s_edges[e_r + 1]);
        (s0 + 0.5 * (xi + 1.0) * (s1 - s0), 0.5 * (s1 - s0))
    }

    /// Angle of angular node index `a` in the uniform layout (the aligned
    /// one seen from the container's centre).
    pub fn node_angle(&self, a: usize) -> f64 {
        self.node_angle_at([0.0, 0.0], a).0
    }

    /// Angle of angular node index `a` for object centre `x_o`, and its
    /// gradient in `x_o`.
    pub fn node_angle_at(&self, x_o: Vec2, a: usize) -> (f64, Vec2) {
        let (e, j) = (a / self.k, a % self.k);
        let (phi, _, g) = self.angle_at(x_o, e, self.gll[j]);
        (phi, g)
    }

    /// The element `e` and reference point `(xi, eta)` that object centre
    /// `x_o` maps to physical point `p`, or None if `p` is not in the
    /// fluid (beyond 1e-9 of its boundary): the ray through `p` from `x_o`
    /// gives the lab angle and the radial coordinate `s`; the angular
    /// element is the one whose edge angles bracket that angle, `eta` is
    /// found by bisection (the angle increases with it), and `xi` follows
    /// from `s` (linear in each radial element).
    pub fn locate(&self, x_o: Vec2, p: Vec2) -> Option<(usize, f64, f64)> {
        let (dx, dy) = (p[0] - x_o[0], p[1] - x_o[1]);
        let rho = dx.hypot(dy);
        if !(rho.is_finite() && rho > 0.0) {
            return None;
        }
        let dir = [dx / rho, dy / rho];
        let l = self.container.ray(x_o, dir).t;
        let s = (rho - self.radius) / (l - self.radius);
        if !(-1e-9..=1.0 + 1e-9).contains(&s) {
            return None;
        }
        let s = s.clamp(0.0, 1.0);
        let er = (0..self.n_r)
            .find(|&e| s <= self.s_edges[e + 1])
            .unwrap_or(self.n_r - 1);
        let (s0, s1) = (self.s_edges[er], self.s_edges[er + 1]);
        let xi = (2.0 * (s - s0) / (s1 - s0) - 1.0).clamp(-1.0, 1.0);
        let phi = dy.atan2(dx);
        for et in 0..self.n_theta {
            let p0 = self.angle_at(x_o, et, -1.0).0;
            let p1 = self.angle_at(x_o, et, 1.0).0;
            let target = p0 + (phi - p0).rem_euclid(2.0 * PI);
            if target > p1 {
                continue;
            }
            let (mut lo, mut hi) = (-1.0f64, 1.0f64);
            for _ in 0..64 {
                let mid = 0.5 * (lo + hi);
                if self.angle_at(x_o, et, mid).0 < target {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return Some((et * self.n_r + er, xi, 0.5 * (lo + hi)));
        }
        None
    }

    /// Graded radial coordinate of radial node index `r`.
    pub fn node_s(&self, r: usize) -> f64 {
        if r == self.n_rad() - 1 {
            return 1.0;
        }
        let (e, i) = (r / self.k, r % self.k);
        self.s_of(e, self.gll[i]).0
    }

    /// Global velocity node of local node `(i, j)` of element `e`.
    pub fn global_node(&self, e: usize, i: usize, j: usize) -> usize {
        self.grid().global_node(e, i, j)
    }

    /// Element connectivity, `(k + 1)^2` global nodes per element in local
    /// order `j (k + 1) + i`.
    pub fn element_connectivity(&self) -> Vec<u32> {
        self.grid().connectivity()
    }

    /// Object-surface nodes, counterclockwise.
    pub fn object_loop(&self) -> Vec<u32> {
        self.grid().object_loop()
    }

    /// Wall nodes, counterclockwise.
    pub fn wall_loop(&self) -> Vec<u32> {
        self.grid().wall_loop()
    }

    /// Check that the object fits at `x_o`.
    pub fn check_fit(&self, x_o: Vec2) -> Result<(), MeshError> {
        if self.container.gap(x_o, self.radius) > 0.0 {
            Ok(())
        } else {
            Err(MeshError::NoFit(x_o[0], x_o[1]))
        }
    }

    /// Node positions for object centre `x_o`, into `x`, `y` (length
    /// `n_nodes`).
    pub fn node_positions_into(&self, x_o: Vec2, x: &mut [f64], y: &mut [f64]) {
        let n_rad = self.n_rad();
        let s: Vec<f64> = (0..n_rad).map(|r| self.node_s(r)).collect();
        for a in 0..self.n_ang() {
            let phi = self.node_angle_at(x_o, a).0;
            let e = [phi.cos(), phi.sin()];
            let l = self.container.ray_distance(x_o, e);
            for (r, &sr) in s.iter().enumerate() {
                let rho = self.radius + sr * (l - self.radius);
                x[a * n_rad + r] = x_o[0] + rho * e[0];
                y[a * n_rad + r] = x_o[1] + rho * e[1];
            }
        }
    }

    /// Node positions for object centre `x_o`.
    pub fn node_positions(&self, x_o: Vec2) -> (Vec<f64>, Vec<f64>) {
        let mut x = vec![0.0; self.n_nodes()];
        let mut y = vec![0.0; self.n_nodes()];
        self.node_positions_into(x_o, &mut x, &mut y);
        (x, y)
    }

    /// Mesh velocity at the nodes for object centre `x_o` moving at `u`:
    /// `dx/dt = U + s (dL/dx_o . U) e(phi)` where the rays keep their lab
    /// angles, plus `(rho e_perp + s dL/dphi e) (dphi/dx_o . U)` where they
    /// follow the wall's junctions ([`RayLayout::Aligned`]), with
    /// `rho = a + s (L - a)`.
    pub fn node_velocities_into(&self, x_o: Vec2, u: Vec2, vx: &mut [f64], vy: &mut [f64]) {
        let n_rad = self.n_rad();
        let aligned = self.layout != RayLayout::Uniform;
        for a in 0..self.n_ang() {
            let (phi, gphi) = self.node_angle_at(x_o, a);
            let e = [phi.cos(), phi.sin()];
            let hit = self.container.ray(x_o, e);
            let dl = hit.dt_dp[0] * u[0] + hit.dt_dp[1] * u[1];
            let dphi = gphi[0] * u[0] + gphi[1] * u[1];
            for r in 0..n_rad {
                let s = self.node_s(r);
                vx[a * n_rad + r] = u[0] + s * dl * e[0];
                vy[a * n_rad + r] = u[1] + s * dl * e[1];
                if aligned {
                    let rho = self.radius + s * (hit.t - self.radius);
                    vx[a * n_rad + r] += (-rho * e[1] + s * hit.dt_dphi * e[0]) * dphi;
                    vy[a * n_rad + r] += (rho * e[0] + s * hit.dt_dphi * e[1]) * dphi;
                }
            }
        }
    }

    /// Mesh velocity at the nodes (see [`Mesh::node_velocities_into`]).
    pub fn node_velocities(&self, x_o: Vec2, u: Vec2) -> (Vec<f64>, Vec<f64>) {
        let mut x = vec![0.0; self.n_nodes()];
        let mut y = vec![0.0; self.n_nodes()];
        self.node_velocities_into(x_o, u, &mut x, &mut y);
        (x, y)
    }

    /// The exact map and its Jacobian at reference point `(xi, eta)` of
    /// element `e`, for object centre `x_o`.
    pub fn map(&self, x_o: Vec2, e: usize, xi: f64, eta: f64) -> MapPoint {
        let (et, er) = (e / self.n_r, e % self.n_r);
        let (phi, dphi, _) = self.angle_at(x_o, et, eta);
        let dir = [phi.cos(), phi.sin()];
        let hit = self.container.ray(x_o, dir);
        self.map_with_ray(x_o, er, xi, dir, hit.t, hit.dt_dphi, dphi)
    }

    /// The map given the ray data at the point's angle (`dir`, `L`,
    /// `dL/dphi`) and the element's `d phi / d eta`, for radial element
    /// `e_r`.
    #[allow(clippy::too_many_arguments)]
    pub fn map_with_ray(
        &self,
        x_o: Vec2,
        e_r: usize,
        xi: f64,
        dir: Vec2,
        l: f64,
        dl_dphi: f64,
        dphi: f64,
    ) -> MapPoint {
        let (s, ds) = self.s_of(e_r, xi);
        let a = self.radius;
        let rho = a + s * (l - a);
        let perp = [-dir[1], dir[0]];
        let x = [x_o[0] + rho * dir[0], x_o[1] + rho * dir[1]];
        let dxi = [ds * (l - a) * dir[0], ds * (l - a) * dir[1]];
        let deta = [
            dphi * (rho * perp[0] + s * dl_dphi * dir[0]),
            dphi * (rho * perp[1] + s * dl_dphi * dir[1]),
        ];
        MapPoint {
            x,
            jac: [[dxi[0], deta[0]], [dxi[1], deta[1]]],
        }
    }

    /// Geometry records ([`crate::fem::geometry_record`]) at the tensor
    /// Gauss points `qx` (weights `qw`) of every element for object centre
    /// `x_o`, point `e * nq^2 + qj * nq + qi`; optionally also the
    /// mesh-velocity map `dx/dx_o - I` (4 numbers per point), so the mesh
    /// velocity for object velocity `U` is `U + A U`. Parallel over elements.
    pub fn quadrature_geometry_into(
        &self,
        x_o: Vec2,
        qx: &[f64],
        qw: &[f64],
        records: &mut [f64],
        mesh_map: Option<&mut [f64]>,
    ) {
        let nq = qx.len();
        let nq2 = nq * nq;
        let n_r = self.n_r;
        // Elements `et n_r .. (et + 1) n_r` share their rays: one chunk per
        // angular element, so each ray (direction and container hit) is
        // found once, not once per radial element.
        let aligned = self.layout != RayLayout::Uniform;
        let fill = |et: usize, g: &mut [f64], mut a: Option<&mut [f64]>| {
            for qj in 0..nq {
                let (phi, dphi, gphi) = self.angle_at(x_o, et, qx[qj]);
                let dir = [phi.cos(), phi.sin()];
                let hit = self.container.ray(x_o, dir);
                for er in 0..n_r {
                    let ge = &mut g[er * nq2 * GEOM_STRIDE..(er + 1) * nq2 * GEOM_STRIDE];
                    for qi in 0..nq {
                        let mp = self.map_with_ray(x_o, er, qx[qi], dir, hit.t, hit.dt_dphi, dphi);
                        let q = qj * nq + qi;
                        geometry_record(
                            &mut ge[q * GEOM_STRIDE..(q + 1) * GEOM_STRIDE],
                            mp.x,
                            mp.jac,
                            qw[qi] * qw[qj],
                        );
                        if let Some(a) = a.as_deref_mut() {
                            let a = &mut a[er * 4 * nq2..(er + 1) * 4 * nq2];
                            let s = self.s_of(er, qx[qi]).0;
                            a[4 * q] = s * dir[0] * hit.dt_dp[0];
                            a[4 * q + 1] = s * dir[0] * hit.dt_dp[1];
                            a[4 * q + 2] = s * dir[1] * hit.dt_dp[0];
                            a[4 * q + 3] = s * dir[1] * hit.dt_dp[1];
                            if aligned {
                                // (rho e_perp + s dL/dphi e) (dphi/dx_o)^T
                                let rho = self.radius + s * (hit.t - self.radius);
                                let xp = [
                                    -rho * dir[1] + s * hit.dt_dphi * dir[0],
                                    rho * dir[0] + s * hit.dt_dphi * dir[1],
                                ];
                                a[4 * q] += xp[0] * gphi[0];
                                a[4 * q + 1] += xp[0] * gphi[1];
                                a[4 * q + 2] += xp[1] * gphi[0];
                                a[4 * q + 3] += xp[1] * gphi[1];
                            }
                        }
                    }
                }
            }
        };
        let chunks = records.par_chunks_mut(n_r * nq2 * GEOM_STRIDE).enumerate();
        match mesh_map {
            Some(map) => chunks
                .zip(map.par_chunks_mut(n_r * 4 * nq2))
                .for_each(|((et, g), a)| fill(et, g, Some(a))),
            None => chunks.for_each(|(et, g)| fill(et, g, None)),
        }
    }

    /// Smallest Jacobian determinant over the given 1-D reference points
    /// (tensor grid) of all elements, for object centre `x_o`.
    pub fn min_jacobian(&self, x_o: Vec2, pts: &[f64]) -> f64 {
        let mut m = f64::INFINITY;
        for e in 0..self.n_elements() {
            for &eta in pts {
                for &xi in pts {
                    let mp = self.map(x_o, e, xi, eta);
                    let d = mp.jac[0][0] * mp.jac[1][1] - mp.jac[0][1] * mp.jac[1][0];
                    m = m.min(d);
                }
            }
        }
        m
    }
}

/// Radial element edges in `s`: sizes grow geometrically from both walls to
/// the middle with ratio largest/smallest = `grading` (uniform if 1 or if
/// `n_r <= 2`).
pub fn graded_edges(n_r: usize, grading: f64) -> Vec<f64> {
    let half = (n_r - 1) / 2;
    let q = if half == 0 {
        1.0
    } else {
        grading.powf(1.0 / half as f64)
    };
    let sizes: Vec<f64> = (0..n_r)
        .map(|m| q.powi(m.min(n_r - 1 - m).min(half) as i32))
        .collect();
    let total: f64 = sizes.iter().sum();
    let mut edges = Vec::with_capacity(n_r + 1);
    let mut acc = 0.0;
    edges.push(0.0);
    for (m, h) in sizes.iter().enumerate() {
        acc += h;
        edges.push(if m + 1 == n_r { 1.0 } else { acc / total });
    }
    edges
}

/// The ray layout for a container: aligned with the rounded square's 8
/// junction points (side-arc joins) when every segment can hold an element
/// (`n_theta >= 9`) and the object is at least as large as the corner radius
/// (then its centre never reaches a corner's band `|y| > h - c` or
/// `|x| > h - c`, so the ray at lab angle 0 always meets the right side and
/// the segment boundaries keep their order); uniform otherwise. Elements
/// are shared among the segments in proportion to their angles seen from
/// the container's centre (largest remainders, at least one each), the
/// same number in segments that mirror each other about the x axis.
fn ray_layout(container: Container, radius: f64, n_theta: usize) -> RayLayout {
    let Container::RoundedSquare { h, c } = container else {
        return RayLayout::Uniform;
    };
    if n_theta < 9 || radius < c || c <= 0.0 {
        return RayLayout::Uniform;
    }
    let m = h - c;
    let points = vec![
        [h, m],
        [m, h],
        [-m, h],
        [-h, m],
        [-h, -m],
        [-m, -h],
        [m, -h],
        [h, -m],
    ];
    let mut bounds: Vec<f64> = (0..=9)
        .map(|i| Mesh::boundary(&points, [0.0, 0.0], i).0)
        .collect();
    bounds[9] = 2.0 * PI;
    let ext: Vec<f64> = bounds.windows(2).map(|w| w[1] - w[0]).collect();
    // Mirror-symmetric about the x axis (segment m and 8 - m alike), so an
    // object on the axis sees a mesh symmetric about it: the left side
    // (segment 4) takes its share with the parity that leaves an even
    // number, and the four pairs share the rest by largest remainders.
    let per = |e: f64| e / (2.0 * PI) * n_theta as f64;
    let max4 = n_theta - 8;
    let mut c4 = (per(ext[4]).round() as usize).clamp(1, max4);
    if (n_theta - c4) % 2 == 1 {
        // n_theta - max4 = 8 is even, so c4 < max4 here
        c4 = if per(ext[4]) > c4 as f64 || c4 == 1 {
            c4 + 1
        } else {
            c4 - 1
        };
    }
    let half = (n_theta - c4) / 2;
    let spare = half - 4;
    let total: f64 = ext[..4].iter().sum();
    let share: Vec<f64> = ext[..4].iter().map(|e| e / total * spare as f64).collect();
    let mut pair: Vec<usize> = share.iter().map(|x| 1 + x.floor() as usize).collect();
    let mut order: Vec<usize> = (0..4).collect();
    order.sort_by(|&a, &b| {
        let (ra, rb) = (share[a] - share[a].floor(), share[b] - share[b].floor());
        rb.total_cmp(&ra).then(a.cmp(&b))
    });
    let mut left = half - pair.iter().sum::<usize>();
    for &i in order.iter().cycle() {
        if left == 0 {
            break;
        }
        pair[i] += 1;
        left -= 1;
    }
    let counts: Vec<usize> = (0..9)
        .map(|m| match m {
            4 => c4,
            m if m < 4 => pair[m],
            m => pair[8 - m],
        })
        .collect();
    let mut first = Vec::with_capacity(10);
    let mut acc = 0;
    for &n in &counts {
        first.push(acc);
        acc += n;
    }
    first.push(acc);
    RayLayout::Aligned {
        points,
        counts,
        first,
    }
}
