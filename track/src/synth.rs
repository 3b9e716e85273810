//! Synthetic recordings with known defects, for tests and benchmarks: a real
//! O-grid between a circular object and a circular container, and director
//! fields built from prescribed windings.
//!
//! Node `(a, r)` sits at angle `phi_a` (GLL points within each of the
//! `n_theta` equal angular elements) and radial parameter `s_r` (GLL points
//! within each of the `n_r` equal radial elements):
//! `x = x_o + (a_o + s (L(phi) - a_o)) e(phi)`, with `L(phi)` the distance from
//! `x_o` to the container along `e(phi)` and `a_o` the object radius.
//!
//! The field is `D = lam2 n n + lam1 (I - n n)`, `n = (cos theta, sin theta)`,
//! `theta = theta_0 + g.z + m arg(z - x_o) + sum_i q_i arg(z - z_i)`, and
//! `lam1 = 1/2 - (1/2 - lam1_far) prod_i tanh(|z - z_i| / core)`, so
//! `D - I/2` vanishes linearly at each core (the generic, smooth case).

use activenem_ground::element::gauss_lobatto;
use activenem_schemas::mesh::MeshTopology;
use activenem_schemas::proto;
use std::f64::consts::PI;

/// Node coordinates of the O-grid `topology` for a circular object of radius
/// `object_radius` centred at `x_o` in a circle of radius `container_radius`
/// about the origin.
pub fn circle_nodes(
    topology: &MeshTopology,
    x_o: (f64, f64),
    object_radius: f64,
    container_radius: f64,
) -> (Vec<f64>, Vec<f64>) {
    let k = topology.order as usize;
    let g = gauss_lobatto(k).0;
    let (n_ang, n_rad) = (topology.n_ang(), topology.n_rad());
    let (nt, nr) = (topology.n_theta as f64, topology.n_r as f64);
    let mut x = vec![0.0; topology.n_nodes()];
    let mut y = vec![0.0; topology.n_nodes()];
    for a in 0..n_ang {
        let (et, j) = (a / k, a % k);
        let phi = 2.0 * PI * (et as f64 + 0.5 * (1.0 + g[j])) / nt;
        let (ex, ey) = (phi.cos(), phi.sin());
        let b = x_o.0 * ex + x_o.1 * ey;
        let c = x_o.0 * x_o.0 + x_o.1 * x_o.1 - container_radius * container_radius;
        let l = -b + (b * b - c).sqrt();
        for r in 0..n_rad {
            let (er, i) = if r == n_rad - 1 {
                (topology.n_r as usize - 1, k)
            } else {
                (r / k, r % k)
            };
            let s = (er as f64 + 0.5 * (1.0 + g[i])) / nr;
            let rho = object_radius + s * (l - object_radius);
            let n = a * n_rad + r;
            x[n] = x_o.0 + rho * ex;
            y[n] = x_o.1 + rho * ey;
        }
    }
    (x, y)
}

/// A director field with prescribed windings; see the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticField {
    /// Bulk defects `(x, y, q)`.
    pub defects: Vec<(f64, f64, f64)>,
    /// Winding `m` about the object centre.
    pub object_winding: f64,
    /// Object centre.
    pub object_centre: (f64, f64),
    /// Uniform angle `theta_0`.
    pub background: f64,
    /// Smooth background gradient `g` of theta.
    pub gradient: (f64, f64),
    /// Core size.
    pub core: f64,
    /// lam1 far from cores.
    pub lam1_far: f64,
}

impl Default for SyntheticField {
    fn default() -> Self {
        Self {
            defects: Vec::new(),
            object_winding: 0.0,
            object_centre: (0.0, 0.0),
            background: 0.0,
            gradient: (0.0, 0.0),
            core: 0.15,
            lam1_far: 0.02,
        }
    }
}

impl SyntheticField {
    /// Director angle at `(x, y)` (not reduced mod pi).
    pub fn theta(&self, x: f64, y: f64) -> f64 {
        let mut t = self.background + self.gradient.0 * x + self.gradient.1 * y;
        if self.object_winding != 0.0 {
            let (cx, cy) = self.object_centre;
            t += self.object_winding * (y - cy).atan2(x - cx);
        }
        for &(dx, dy, q) in &self.defects {
            t += q * (y - dy).atan2(x - dx);
        }
        t
    }

    /// lam1 at `(x, y)`.
    pub fn lam1(&self, x: f64, y: f64) -> f64 {
        let p: f64 = self
            .defects
            .iter()
            .map(|&(dx, dy, _)| ((x - dx).hypot(y - dy) / self.core).tanh())
            .product();
        0.5 - (0.5 - self.lam1_far) * p
    }

    /// `(D11, D12)` at `(x, y)`.
    pub fn d(&self, x: f64, y: f64) -> (f64, f64) {
        let t = self.theta(x, y);
        let l1 = self.lam1(x, y);
        let (c, s) = (t.cos(), t.sin());
        ((1.0 - l1) * c * c + l1 * s * s, (1.0 - 2.0 * l1) * c * s)
    }

    /// `D11`, `D12` at every node.
    pub fn sample(&self, x: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>) {
        x.iter().zip(y).map(|(&x, &y)| self.d(x, y)).unzip()
    }
}

/// A recorded frame of `field` on the circle-in-circle O-grid (object radius
/// 1, container radius 2) with the object centred at `field.object_centre`.
pub fn circle_frame(
    topology: &MeshTopology,
    field: &SyntheticField,
    t: f64,
    step: u64,
) -> proto::Frame {
    let (x, y) = circle_nodes(topology, field.object_centre, 1.0, 2.0);
    let (d11, d12) = field.sample(&x, &y);
    proto::Frame {
        t,
        step,
        x_o: field.object_centre.0,
        y_o: field.object_centre.1,
        x,
        y,
        d11,
        d12,
        ..Default::default()
    }
}

/// Writes a recording at `path` holding the mesh `topology` (circle
/// container of radius 2, object radius 1), `frames` and `objects`, with
/// `scenario_toml` as its run config.
pub fn write_recording(
    path: &std::path::Path,
    scenario_toml: &str,
    topology: &MeshTopology,
    frames: &[proto::Frame],
    objects: &[proto::ObjectState],
) -> Result<(), activenem_schemas::recording::RecordingError> {
    write_recording_observed(path, scenario_toml, topology, frames, objects, &[])
}

/// [`write_recording`] with in-situ defect observations on `/defects`.
pub fn write_recording_observed(
    path: &std::path::Path,
    scenario_toml: &str,
    topology: &MeshTopology,
    frames: &[proto::Frame],
    objects: &[proto::ObjectState],
    observations: &[proto::DefectObservation],
) -> Result<(), activenem_schemas::recording::RecordingError> {
    let mut w = activenem_schemas::recording::RecordingWriter::create(
        path,
        &proto::RunConfig {
            schema_version: activenem_schemas::SCHEMA_VERSION,
            code_version: format!("activenem-track {} (synthetic)", env!("CARGO_PKG_VERSION")),
            scenario_toml: scenario_toml.to_string(),
            scenario_name: "synthetic".into(),
        },
    )?;
    w.write_topology(&topology.to_proto("circle:2", 1.0))?;
    for f in frames {
        w.write_frame(f)?;
        w.flush()?;
    }
    for o in objects {
        w.write_object(o)?;
    }
    for o in observations {
        w.write_defects(o)?;
    }
    w.finish()
}
