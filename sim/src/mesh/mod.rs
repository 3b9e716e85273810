//! The moving O-grid between a circular object and the container.
//!
//! `N_theta` rays leave the object centre `x_o` at fixed lab-frame angles; each
//! carries `N_r` elements graded symmetrically toward both walls. A point with
//! angle `phi` and graded radial coordinate `s in [0, 1]` sits at
//! `x = x_o + (a + s (L(phi) - a)) e(phi)` with `L` the ray distance from
//! `x_o` to the wall. The map is evaluated exactly wherever it is needed.
//!
//! Numbering (the data contract): element order `k`,
//! `n_ang = N_theta k` angular node positions (periodic), `n_rad = N_r k + 1`
//! radial ones; velocity node `a * n_rad + r` (`a` counterclockwise from lab
//! angle 0, `r = 0` on the object, `r = n_rad - 1` on the wall); element
//! `e_theta * N_r + e_r`; local node `(i, j)` -> `j (k + 1) + i` with `i`
//! radial (outward) and `j` angular (counterclockwise), at GLL points.

use crate::fem::{GEOM_STRIDE, gauss_lobatto, geometry_record};
use crate::geometry::{Container, Vec2};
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

/// The structured O-grid.
#[derive(Debug, Clone)]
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
        if !(1..=12).contains(&k) {
            return Err(MeshError::Invalid(format!("order k = {k}")));
        }
        if n_theta < 3 || n_r < 1 {
            return Err(MeshError::Invalid(format!(
                "n_theta = {n_theta}, n_r = {n_r}"
            )));
        }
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
        })
    }

    /// Angular node positions, `N_theta k`.
    pub fn n_ang(&self) -> usize {
        self.n_theta * self.k
    }

    /// Radial node positions, `N_r k + 1`.
    pub fn n_rad(&self) -> usize {
        self.n_r * self.k + 1
    }

    /// Number of velocity nodes.
    pub fn n_nodes(&self) -> usize {
        self.n_ang() * self.n_rad()
    }

    /// Number of elements.
    pub fn n_elements(&self) -> usize {
        self.n_theta * self.n_r
    }

    /// Nodes per element, `(k + 1)^2`.
    pub fn nodes_per_element(&self) -> usize {
        (self.k + 1) * (self.k + 1)
    }

    /// Lab angle of element-local reference coordinate `eta` in angular
    /// element `e_theta`.
    pub fn angle(&self, e_theta: usize, eta: f64) -> f64 {
        2.0 * PI * (e_theta as f64 + 0.5 * (eta + 1.0)) / self.n_theta as f64
    }

    /// `d phi / d eta` (constant).
    pub fn dangle_deta(&self) -> f64 {
        PI / self.n_theta as f64
    }

    /// Graded radial coordinate of reference `xi` in radial element `e_r`,
    /// and `ds/dxi`.
    pub fn s_of(&self, e_r: usize, xi: f64) -> (f64, f64) {
        let (s0, s1) = (self.s_edges[e_r], self.s_edges[e_r + 1]);
        (s0 + 0.5 * (xi + 1.0) * (s1 - s0), 0.5 * (s1 - s0))
    }

    /// Angle of angular node index `a`.
    pub fn node_angle(&self, a: usize) -> f64 {
        let (e, j) = (a / self.k, a % self.k);
        self.angle(e, self.gll[j])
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
        let (et, er) = (e / self.n_r, e % self.n_r);
        let a = (et * self.k + j) % self.n_ang();
        let r = er * self.k + i;
        a * self.n_rad() + r
    }

    /// Element connectivity, `(k + 1)^2` global nodes per element in local
    /// order `j (k + 1) + i`.
    pub fn element_connectivity(&self) -> Vec<u32> {
        let k1 = self.k + 1;
        let mut out = Vec::with_capacity(self.n_elements() * k1 * k1);
        for e in 0..self.n_elements() {
            for j in 0..k1 {
                for i in 0..k1 {
                    out.push(self.global_node(e, i, j) as u32);
                }
            }
        }
        out
    }

    /// Object-surface nodes, counterclockwise.
    pub fn object_loop(&self) -> Vec<u32> {
        (0..self.n_ang())
            .map(|a| (a * self.n_rad()) as u32)
            .collect()
    }

    /// Wall nodes, counterclockwise.
    pub fn wall_loop(&self) -> Vec<u32> {
        (0..self.n_ang())
            .map(|a| (a * self.n_rad() + self.n_rad() - 1) as u32)
            .collect()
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
            let phi = self.node_angle(a);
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
    /// `dx/dt = U + s (dL/dx_o . U) e(phi)` (rays keep their lab angles).
    pub fn node_velocities_into(&self, x_o: Vec2, u: Vec2, vx: &mut [f64], vy: &mut [f64]) {
        let n_rad = self.n_rad();
        for a in 0..self.n_ang() {
            let phi = self.node_angle(a);
            let e = [phi.cos(), phi.sin()];
            let hit = self.container.ray(x_o, e);
            let dl = hit.dt_dp[0] * u[0] + hit.dt_dp[1] * u[1];
            for r in 0..n_rad {
                let s = self.node_s(r);
                vx[a * n_rad + r] = u[0] + s * dl * e[0];
                vy[a * n_rad + r] = u[1] + s * dl * e[1];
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
        let phi = self.angle(et, eta);
        let dir = [phi.cos(), phi.sin()];
        let hit = self.container.ray(x_o, dir);
        self.map_with_ray(x_o, er, xi, dir, hit.t, hit.dt_dphi)
    }

    /// The map given the ray data at the point's angle (`dir`, `L`,
    /// `dL/dphi`), for radial element `e_r`.
    pub fn map_with_ray(
        &self,
        x_o: Vec2,
        e_r: usize,
        xi: f64,
        dir: Vec2,
        l: f64,
        dl_dphi: f64,
    ) -> MapPoint {
        let (s, ds) = self.s_of(e_r, xi);
        let a = self.radius;
        let rho = a + s * (l - a);
        let perp = [-dir[1], dir[0]];
        let dphi = self.dangle_deta();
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
        let fill = |et: usize, g: &mut [f64], mut a: Option<&mut [f64]>| {
            for qj in 0..nq {
                let phi = self.angle(et, qx[qj]);
                let dir = [phi.cos(), phi.sin()];
                let hit = self.container.ray(x_o, dir);
                for er in 0..n_r {
                    let ge = &mut g[er * nq2 * GEOM_STRIDE..(er + 1) * nq2 * GEOM_STRIDE];
                    for qi in 0..nq {
                        let mp = self.map_with_ray(x_o, er, qx[qi], dir, hit.t, hit.dt_dphi);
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
