//! The sharply aligned model (docs/model.md, "Sharply aligned model"): a perfectly
//! aligned, defect-free director around a held-fixed circular object in a
//! circular container, the Stokes flow it drives, and the wall-ward force on
//! the object against its offset.
//!
//! # The director
//!
//! `D = n n`, `n = (cos theta, sin theta)`, with `lap theta = 0` and
//! `n . grad theta = 0` on both walls. Work in a frame centred on the object,
//! its real axis along the offset direction `e` (the object sits at
//! `x_o = r_o e` in a container of radius `R` centred at the origin, so the
//! container centre is at `z' = -r_o`). The two points `z1`, `z2 = a^2 / z1`
//! on that axis that are mutually inverse with respect to both circles
//! satisfy `z1 z2 = a^2` and `(z1 + r_o)(z2 + r_o) = R^2`; the small one,
//!
//! `z1 = 2 a^2 r_o / (c + sqrt(c^2 - 4 a^2 r_o^2))`, `c = R^2 - a^2 - r_o^2`,
//!
//! lies inside the object, displaced toward the nearest wall. The Mobius map
//!
//! `w(z') = a^2 (z' - z1) / (a^2 - z1 z')`
//!
//! sends the object circle to `|w| = a` and the container to a concentric
//! circle `|w| = const > a` (the object goes to the *inner* circle, as
//! docs/model.md requires); at `r_o = 0` it is the identity. The radial
//! `m_o = +1` state is `theta = arg w + arg e` (the angle of `w` measured in
//! the physical plane), the circumferential one adds `pi / 2`. Since
//! `log w = log|w| + i arg w` is analytic, `theta` is harmonic, and its
//! gradient is tangent to the level curves of `|w|`, of which both walls are
//! two: the Neumann condition holds exactly. `D` needs no branch of `arg`:
//! `exp(2 i theta) = (w / |w|)^2 e^2` (times `-1` for the circumferential
//! state, which gives `D -> I - D`).
//!
//! # The force
//!
//! The Stokes solver (Newtonian viscosity `2E`, as in the paper's reduced
//! model: no `beta S:E` term) is driven by `sigma_f = alpha D` at the
//! quadrature points with all three rigid DOFs held at zero. Its
//! [`ObjectLoads`] are the force of the fluid on the object,
//! `int (-p I + 2E + alpha D) . n ds` (`n` out of the object), split into
//! pressure, viscous and active parts; [`WallForce`] projects them on the
//! wall-ward direction `e`. An equilibrium `r_eq` is a zero of the total; it
//! is stable (restoring) when the total decreases through it.

use crate::fem::{Lagrange1d, gauss_legendre, geometry_record};
use crate::geometry::{Container, Vec2};
use crate::mesh::{Mesh, MeshError};
use crate::stokes::{Forcing, ObjectLoads, RigidDof, StokesError, StokesSolver};
use faer::c64;
use std::f64::consts::FRAC_PI_2;

/// Errors of the aligned model.
#[derive(Debug, thiserror::Error)]
pub enum AlignedError {
    /// A parameter is out of range.
    #[error("{0}")]
    Invalid(String),
    /// The Stokes solve failed.
    #[error(transparent)]
    Stokes(#[from] StokesError),
    /// Mesh construction failed.
    #[error(transparent)]
    Mesh(#[from] MeshError),
}

/// Convenience result type.
pub type Result<T> = std::result::Result<T, AlignedError>;

/// Which defect-free `m_o = +1` director.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AlignedState {
    /// `theta = arg w`: rods point away from the object.
    Radial,
    /// `theta = arg w + pi / 2`: rods wrap around the object.
    Circumferential,
}

impl AlignedState {
    /// The phase added to `arg w`.
    pub fn phase(self) -> f64 {
        match self {
            AlignedState::Radial => 0.0,
            AlignedState::Circumferential => FRAC_PI_2,
        }
    }

    /// Lower-case name (`radial`, `circumferential`).
    pub fn name(self) -> &'static str {
        match self {
            AlignedState::Radial => "radial",
            AlignedState::Circumferential => "circumferential",
        }
    }

    /// Parses [`AlignedState::name`].
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "radial" => Some(AlignedState::Radial),
            "circumferential" => Some(AlignedState::Circumferential),
            _ => None,
        }
    }
}

/// The Mobius map of the eccentric annulus between an object of radius `a`
/// centred at `x_o` and a container circle of radius `R` centred at the
/// origin onto a concentric annulus (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MobiusMap {
    /// Object radius `a`.
    pub a: f64,
    /// Container radius `R`.
    pub container_radius: f64,
    /// Object centre.
    pub x_o: Vec2,
    /// Unit offset direction `e` (wall-ward); `(-1, 0)` when `x_o = 0`.
    pub e: Vec2,
    /// The inverse point inside the object, on the axis, in the object frame.
    pub z1: f64,
}

impl MobiusMap {
    /// The map for an object of radius `a` at `x_o` in a circle of radius
    /// `container_radius`. Needs `0 < a`, `|x_o| < R - a`.
    pub fn new(a: f64, container_radius: f64, x_o: Vec2) -> Result<Self> {
        let r_o = x_o[0].hypot(x_o[1]);
        if !(a > 0.0 && a.is_finite() && container_radius.is_finite()) {
            return Err(AlignedError::Invalid(format!(
                "object radius {a} and container radius {container_radius} must be finite, a > 0"
            )));
        }
        if !(r_o.is_finite() && r_o < container_radius - a) {
            return Err(AlignedError::Invalid(format!(
                "offset r_o = {r_o} must lie in [0, R - a) = [0, {})",
                container_radius - a
            )));
        }
        let e = if r_o > 0.0 {
            [x_o[0] / r_o, x_o[1] / r_o]
        } else {
            [-1.0, 0.0]
        };
        let c = container_radius * container_radius - a * a - r_o * r_o;
        let disc = (c * c - 4.0 * a * a * r_o * r_o).max(0.0);
        let z1 = 2.0 * a * a * r_o / (c + disc.sqrt());
        Ok(MobiusMap {
            a,
            container_radius,
            x_o,
            e,
            z1,
        })
    }

    /// Offset `r_o = |x_o|`.
    pub fn offset(&self) -> f64 {
        self.x_o[0].hypot(self.x_o[1])
    }

    /// `z'`: the point `x` in the object frame (origin at `x_o`, real axis
    /// along `e`).
    fn local(&self, x: Vec2) -> c64 {
        c64::new(x[0] - self.x_o[0], x[1] - self.x_o[1]) * c64::new(self.e[0], -self.e[1])
    }

    /// `w(z')` at the physical point `x`.
    pub fn w(&self, x: Vec2) -> c64 {
        let z = self.local(x);
        let a2 = self.a * self.a;
        (z - self.z1) * a2 / (c64::new(a2, 0.0) - z * self.z1)
    }

    /// `ln |w|` at `x`: `ln a` on the object, a larger constant on the wall.
    pub fn log_modulus(&self, x: Vec2) -> f64 {
        self.w(x).norm().ln()
    }

    /// `ln |w|` on the container wall (the outer radius of the image annulus).
    pub fn wall_log_modulus(&self) -> f64 {
        let r = self.container_radius;
        self.log_modulus([r * self.e[0], r * self.e[1]])
    }

    /// `d log w / dz'` and its derivative at `x`.
    fn dlog(&self, x: Vec2) -> (c64, c64) {
        let z = self.local(x);
        let a2 = c64::new(self.a * self.a, 0.0);
        let p = c64::new(1.0, 0.0) / (z - self.z1);
        let q = c64::new(self.z1, 0.0) / (a2 - z * self.z1);
        (p + q, q * q - p * p)
    }

    /// Director angle `theta` at `x` (lab frame, radians, defined up to the
    /// branch of `arg`; `D` does not depend on the branch).
    pub fn theta(&self, x: Vec2, state: AlignedState) -> f64 {
        self.w(x).arg() + self.e[1].atan2(self.e[0]) + state.phase()
    }

    /// `grad theta` at `x` (lab frame), from the exact derivative of the map
    /// (the same for both states).
    pub fn theta_gradient(&self, x: Vec2) -> Vec2 {
        // In the object frame d theta/dx' = Im g, d theta/dy' = Re g; as a
        // complex number that is i conj(g), rotated back by e.
        let (g, _) = self.dlog(x);
        let v = c64::new(0.0, 1.0) * g.conj() * c64::new(self.e[0], self.e[1]);
        [v.re, v.im]
    }

    /// The Hessian of `theta` at `x` (lab frame), `[[t_xx, t_xy], [t_xy,
    /// t_yy]]`, from the exact second derivative of the map.
    pub fn theta_hessian(&self, x: Vec2) -> [[f64; 2]; 2] {
        let (_, h) = self.dlog(x);
        // Object frame: t_x'x' = Im h, t_x'y' = Re h, t_y'y' = -Im h.
        let m = [[h.im, h.re], [h.re, -h.im]];
        let (c, s) = (self.e[0], self.e[1]);
        let q = [[c, -s], [s, c]];
        let mut out = [[0.0; 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                for k in 0..2 {
                    for l in 0..2 {
                        out[i][j] += q[i][k] * m[k][l] * q[j][l];
                    }
                }
            }
        }
        out
    }

    /// `D = n n` at `x` as `[D11, D12, D22]`, without any branch of `arg`.
    pub fn director_tensor(&self, x: Vec2, state: AlignedState) -> [f64; 3] {
        let w = self.w(x);
        let u = w / w.norm();
        let e = c64::new(self.e[0], self.e[1]);
        let mut z = u * u * e * e;
        if state == AlignedState::Circumferential {
            z = -z;
        }
        [0.5 * (1.0 + z.re), 0.5 * z.im, 0.5 * (1.0 - z.re)]
    }
}

/// Resolution of the Stokes solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resolution {
    /// Element order `k` (the range of [`activenem_ground::ogrid::Resolution`]).
    pub k: usize,
    /// Elements around the object.
    pub n_theta: usize,
    /// Elements along each ray.
    pub n_r: usize,
    /// Ratio of largest to smallest element along a ray.
    pub grading: f64,
}

impl Default for Resolution {
    /// The default, converged for `r_eq` to about 1e-7 and for the force
    /// parts to about 1e-5 (relative): `k = 4`, 24 x 4 elements, grading 2.
    fn default() -> Self {
        Resolution {
            k: 4,
            n_theta: 24,
            n_r: 4,
            grading: 2.0,
        }
    }
}

/// Parameters of the aligned model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlignedParams {
    /// Active stress coefficient alpha (the paper's figure: 4.8).
    pub alpha: f64,
    /// Object radius `a` (1).
    pub object_radius: f64,
    /// Container radius `R` (2).
    pub container_radius: f64,
    /// Radial or circumferential director.
    pub state: AlignedState,
    /// Unit offset direction (the object sits at `r_o * direction`); the
    /// paper's `(-1, 0)`.
    pub direction: Vec2,
    /// Resolution of the Stokes solve.
    pub resolution: Resolution,
}

impl Default for AlignedParams {
    /// The paper's figure: alpha 4.8, a = 1, R = 2, radial, offset along -x.
    fn default() -> Self {
        AlignedParams {
            alpha: 4.8,
            object_radius: 1.0,
            container_radius: 2.0,
            state: AlignedState::Radial,
            direction: [-1.0, 0.0],
            resolution: Resolution::default(),
        }
    }
}

/// The force of the fluid on the held object at one offset, projected on
/// the wall-ward direction `e`.
///
/// The parts are surface integrals of the traces on the object (`n` out of
/// the object, Gauss quadrature on each element edge): they are what the
/// paper plots and converge spectrally. The solver's weak-form split
/// ([`ObjectLoads`]) tests with a rigid mode spread over the first ring of
/// elements, so its parts differ from the surface integrals by volume terms
/// that vanish only as that ring thins (first order); its total is exact in
/// the limit and superconvergent, and is the `total` used for `r_eq`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallForce {
    /// Offset `r_o`.
    pub r_o: f64,
    /// Wall-ward pressure part, `e . int -p n ds`.
    pub pressure: f64,
    /// Wall-ward viscous part, `e . int 2E n ds`.
    pub viscous: f64,
    /// Wall-ward active part, `e . int alpha D n ds`.
    pub active: f64,
    /// Wall-ward total from the solver's weak-form residual (positive:
    /// pushed toward the wall).
    pub total: f64,
    /// `pressure + viscous + active - total`: how far the surface parts are
    /// from the weak-form total (a resolution diagnostic).
    pub surface_mismatch: f64,
    /// Total force across the offset direction (zero by mirror symmetry).
    pub transverse: f64,
    /// The solver's weak-form loads (`[F_x, F_y, T]` per part).
    pub loads: ObjectLoads,
}

/// A zero of the wall-ward force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Equilibrium {
    /// The equilibrium offset.
    pub r_eq: f64,
    /// `d F_total / d r_o` there (central difference).
    pub slope: f64,
    /// Restoring (`slope < 0`).
    pub stable: bool,
    /// Force evaluations the root finder used.
    pub evaluations: usize,
}

/// The aligned model at one resolution: a Stokes solver whose pattern is
/// analysed once and reused for every offset.
#[derive(Debug)]
pub struct AlignedModel {
    params: AlignedParams,
    solver: StokesSolver,
    xq: Vec<f64>,
    sigma: Vec<f64>,
    surface: SurfaceRule,
}

/// Gauss points along the object edge of the first ring of elements, with
/// the basis data needed for the traces there (`xi = -1`).
#[derive(Debug)]
struct SurfaceRule {
    /// Gauss points and weights on `[-1, 1]` (in `eta`).
    eta: Vec<f64>,
    w: Vec<f64>,
    /// Velocity basis: `d phi_i / d xi` at `xi = -1` (`k + 1`).
    dphi_r: Vec<f64>,
    /// Velocity basis along `eta`: values and derivatives, `q * (k + 1) + j`.
    phi_a: Vec<f64>,
    dphi_a: Vec<f64>,
    /// Pressure basis along `eta`: values, `q * k + j`.
    psi_a: Vec<f64>,
}

impl SurfaceRule {
    fn new(k: usize) -> Self {
        let n = k + 3;
        let (eta, w) = gauss_legendre(n);
        let bv = Lagrange1d::gll(k);
        let bp = Lagrange1d::gll(k - 1);
        let mut val = vec![0.0; k + 1];
        let mut dphi_r = vec![0.0; k + 1];
        bv.eval(-1.0, &mut val, &mut dphi_r);
        let (mut phi_a, mut dphi_a) = (vec![0.0; n * (k + 1)], vec![0.0; n * (k + 1)]);
        let (mut psi_a, mut scratch) = (vec![0.0; n * k], vec![0.0; k]);
        for (q, &x) in eta.iter().enumerate() {
            let r = q * (k + 1)..(q + 1) * (k + 1);
            bv.eval(x, &mut phi_a[r.clone()], &mut dphi_a[r]);
            bp.eval(x, &mut psi_a[q * k..(q + 1) * k], &mut scratch);
        }
        SurfaceRule {
            eta,
            w,
            dphi_r,
            phi_a,
            dphi_a,
            psi_a,
        }
    }
}

impl AlignedModel {
    /// Validate `params` and set up the solver (object at the centre).
    pub fn new(params: AlignedParams) -> Result<Self> {
        let AlignedParams {
            alpha,
            object_radius: a,
            container_radius: r,
            direction: d,
            resolution: res,
            ..
        } = params;
        if !alpha.is_finite() {
            return Err(AlignedError::Invalid(format!(
                "alpha = {alpha} must be finite"
            )));
        }
        if !(a > 0.0 && r > a && r.is_finite()) {
            return Err(AlignedError::Invalid(format!(
                "need 0 < object radius ({a}) < container radius ({r})"
            )));
        }
        let unit = (d[0].hypot(d[1]) - 1.0).abs() < 1e-12;
        if !unit {
            return Err(AlignedError::Invalid(format!(
                "direction {d:?} must be a unit vector"
            )));
        }
        // Mesh::new checks k, n_theta and n_r (activenem_ground::ogrid).
        let mesh = Mesh::new(
            Container::Circle { r },
            a,
            res.k,
            res.n_theta,
            res.n_r,
            res.grading,
        )?;
        let mut solver = StokesSolver::new(mesh, None, [0.0, 0.0])?;
        solver.set_rigid([RigidDof::Prescribed(0.0); 3]);
        let nq = solver.n_quadrature();
        Ok(AlignedModel {
            params,
            solver,
            xq: vec![0.0; 2 * nq],
            sigma: vec![0.0; 3 * nq],
            surface: SurfaceRule::new(res.k),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &AlignedParams {
        &self.params
    }

    /// The solver (for its fields after a [`AlignedModel::force`]).
    pub fn solver(&self) -> &StokesSolver {
        &self.solver
    }

    /// Largest allowed offset, `R - a` (exclusive).
    pub fn max_offset(&self) -> f64 {
        self.params.container_radius - self.params.object_radius
    }

    /// The map at offset `r_o`.
    pub fn map(&self, r_o: f64) -> Result<MobiusMap> {
        let d = self.params.direction;
        MobiusMap::new(
            self.params.object_radius,
            self.params.container_radius,
            [r_o * d[0], r_o * d[1]],
        )
    }

    /// Solve at offset `r_o` (in `[0, R - a)`) and return the force on the
    /// held object.
    pub fn force(&mut self, r_o: f64) -> Result<WallForce> {
        if !(r_o.is_finite() && r_o >= 0.0 && r_o < self.max_offset()) {
            return Err(AlignedError::Invalid(format!(
                "offset r_o = {r_o} must lie in [0, {})",
                self.max_offset()
            )));
        }
        let map = self.map(r_o)?;
        let (alpha, state) = (self.params.alpha, self.params.state);
        self.solver.set_position(map.x_o)?;
        self.solver.quadrature_points_into(&mut self.xq);
        for (x, s) in self.xq.chunks_exact(2).zip(self.sigma.chunks_exact_mut(3)) {
            let d = map.director_tensor([x[0], x[1]], state);
            for c in 0..3 {
                s[c] = alpha * d[c];
            }
        }
        self.solver.assemble_and_solve(&Forcing {
            beta: 0.0,
            s: None,
            sigma_f: Some(&self.sigma),
            body: None,
        })?;
        let loads = self.solver.loads();
        let e = map.e;
        let along = |f: Vec2| f[0] * e[0] + f[1] * e[1];
        let t = loads.total();
        let [pressure, viscous, active] = self.surface_forces(&map).map(along);
        let total = along([t[0], t[1]]);
        Ok(WallForce {
            r_o,
            pressure,
            viscous,
            active,
            total,
            surface_mismatch: pressure + viscous + active - total,
            transverse: -t[0] * e[1] + t[1] * e[0],
            loads,
        })
    }

    /// Pressure, viscous and active forces on the object from the traces of
    /// the last solve on its surface: `int -p n`, `int 2E n`, `int alpha D n`
    /// (`D` exact from the map).
    fn surface_forces(&self, map: &MobiusMap) -> [Vec2; 3] {
        let s = &self.solver;
        let mesh = s.mesh();
        let (k, n_r) = (mesh.k, mesh.n_r);
        let (n_pang, n_prad) = s.pressure_grid();
        let (u, p) = (s.velocity(), s.pressure());
        let rule = &self.surface;
        let (alpha, state) = (self.params.alpha, self.params.state);
        let mut out = [[0.0; 2]; 3];
        let mut rec = [0.0; crate::fem::GEOM_STRIDE];
        for et in 0..mesh.n_theta {
            let e = et * n_r;
            for (q, (&eta, &wq)) in rule.eta.iter().zip(&rule.w).enumerate() {
                let mp = mesh.map(map.x_o, e, -1.0, eta);
                geometry_record(&mut rec, mp.x, mp.jac, 1.0);
                let ds = wq * mp.jac[0][1].hypot(mp.jac[1][1]);
                let n = [
                    (mp.x[0] - map.x_o[0]) / map.a,
                    (mp.x[1] - map.x_o[1]) / map.a,
                ];
                // velocity gradient G[c][d] = du_c/dx_d at xi = -1
                let mut g = [[0.0; 2]; 2];
                for j in 0..=k {
                    let (va, da) = (rule.phi_a[q * (k + 1) + j], rule.dphi_a[q * (k + 1) + j]);
                    for i in 0..=k {
                        // d/dxi and d/deta of phi_i(xi) phi_j(eta) at xi = -1
                        let dxi = rule.dphi_r[i] * va;
                        let deta = if i == 0 { da } else { 0.0 };
                        let gx = rec[2] * dxi + rec[4] * deta;
                        let gy = rec[3] * dxi + rec[5] * deta;
                        let node = mesh.global_node(e, i, j);
                        for (c, row) in g.iter_mut().enumerate() {
                            row[0] += u[2 * node + c] * gx;
                            row[1] += u[2 * node + c] * gy;
                        }
                    }
                }
                let mut pq = 0.0;
                for j in 0..k {
                    let ap = (et * (k - 1) + j) % n_pang;
                    pq += rule.psi_a[q * k + j] * p[ap * n_prad];
                }
                let d = map.director_tensor(mp.x, state);
                let e12 = 0.5 * (g[0][1] + g[1][0]);
                let visc = [
                    2.0 * (g[0][0] * n[0] + e12 * n[1]),
                    2.0 * (e12 * n[0] + g[1][1] * n[1]),
                ];
                let act = [
                    alpha * (d[0] * n[0] + d[1] * n[1]),
                    alpha * (d[1] * n[0] + d[2] * n[1]),
                ];
                for c in 0..2 {
                    out[0][c] -= ds * pq * n[c];
                    out[1][c] += ds * visc[c];
                    out[2][c] += ds * act[c];
                }
            }
        }
        out
    }

    /// The force at each offset.
    pub fn force_curve(&mut self, offsets: &[f64]) -> Result<Vec<WallForce>> {
        offsets.iter().map(|&r| self.force(r)).collect()
    }

    /// Every zero of the total in a force curve (sorted by `r_o`), located by
    /// Brent's method between the bracketing offsets to `tol` in `r_o`, with
    /// its slope by a central difference of step `100 tol`.
    pub fn equilibria(&mut self, curve: &[WallForce], tol: f64) -> Result<Vec<Equilibrium>> {
        let mut out = Vec::new();
        for pair in curve.windows(2) {
            let (lo, hi) = (&pair[0], &pair[1]);
            if lo.total == 0.0 {
                out.push(self.classify(lo.r_o, 0, tol)?);
                continue;
            }
            if lo.total.signum() == hi.total.signum() || hi.total == 0.0 {
                continue;
            }
            let mut evals = 0;
            let r = brent(
                |r| {
                    evals += 1;
                    self.force(r).map(|f| f.total)
                },
                (lo.r_o, lo.total),
                (hi.r_o, hi.total),
                tol,
            )?;
            out.push(self.classify(r, evals, tol)?);
        }
        if let Some(last) = curve.last()
            && last.total == 0.0
        {
            out.push(self.classify(last.r_o, 0, tol)?);
        }
        Ok(out)
    }

    fn classify(&mut self, r_eq: f64, evaluations: usize, tol: f64) -> Result<Equilibrium> {
        let h = (100.0 * tol).min(0.25 * (self.max_offset() - r_eq));
        let lo = (r_eq - h).max(0.0);
        let f1 = self.force(r_eq + h)?.total;
        let f0 = self.force(lo)?.total;
        let slope = (f1 - f0) / (r_eq + h - lo);
        Ok(Equilibrium {
            r_eq,
            slope,
            stable: slope < 0.0,
            evaluations: evaluations + 2,
        })
    }
}

/// Brent's method (inverse quadratic interpolation, secant and bisection) for
/// a zero of `f` between `a` and `b`, given `f(a)` and `f(b)` of opposite
/// signs; stops when the bracket is narrower than `tol`.
fn brent<F>(mut f: F, a: (f64, f64), b: (f64, f64), tol: f64) -> Result<f64>
where
    F: FnMut(f64) -> Result<f64>,
{
    let ((mut a, mut fa), (mut b, mut fb)) = (a, b);
    if fa.abs() < fb.abs() {
        std::mem::swap(&mut a, &mut b);
        std::mem::swap(&mut fa, &mut fb);
    }
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..100 {
        if fb == 0.0 {
            return Ok(b);
        }
        if fb.signum() == fc.signum() {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * tol;
        let m = 0.5 * (c - b);
        if m.abs() <= tol1 {
            return Ok(b);
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q) = if a == c {
                (2.0 * m * s, 1.0 - s)
            } else {
                let q = fa / fc;
                let r = fb / fc;
                (
                    s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0)),
                    (q - 1.0) * (r - 1.0) * (s - 1.0),
                )
            };
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tol1 * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol1 { d } else { tol1.copysign(m) };
        fb = f(b)?;
    }
    Ok(b)
}

#[cfg(test)]
mod tests {
    use super::brent;

    #[test]
    fn brent_finds_a_cubic_root() {
        let mut n = 0;
        let r = brent(
            |x| {
                n += 1;
                Ok(x * x * x - 2.0 * x - 5.0)
            },
            (2.0, -1.0),
            (3.0, 16.0),
            1e-12,
        )
        .unwrap();
        assert!((r - 2.094_551_481_542_326_5).abs() < 1e-11, "{r}");
        assert!(n < 12, "{n} evaluations");
    }
}
