//! Taylor-Hood `Q_k / Q_(k-1)` Stokes solve on the moving O-grid with a rigid
//! object.
//!
//! Weak form (docs/model.md): find `u`, `p` with
//! `int (2E(u) + beta S:E(u)) : E(v) - int p div v = -int sigma_f : grad v
//! `+ int f . v` and `-int q div u = 0`. The object's boundary velocity
//! DOFs are replaced by its rigid DOFs `(U_x, U_y, Omega)`; each is free (zero
//! net force or torque, natural in the weak form) or prescribed. The container
//! wall carries a prescribed velocity (no slip by default).
//!
//! Quadrature data layout: element `e`, point `q = qj * nq + qi` (`qi`
//! radial, `qj` angular) is global point `e * nq^2 + q`. Per point: `S` as
//! 5 numbers `s1111, s1112, s1122, s1222, s2222`; `sigma_f` as 3 numbers
//! `s11, s12, s22`; a body force as 2 numbers.
//!
//! The sparsity pattern never changes for a mesh: it is analysed once
//! (AMD + symbolic LDL^T by default, or COLAMD + symbolic LU). Assembly
//! prepares per element the weighted viscosity and the right-hand side at
//! the quadrature points (rayon over elements); the
//! element matrices, their scatter into the global matrix (sequential,
//! through precomputed positions) and the numeric refactorization follow
//! only when a factorization is needed. By default every solve factors.
//! With [`StokesSolver::set_reuse`] (the time stepper's setting), a solve
//! instead runs GMRES on the matrix-free operator (batched over the
//! elements as GEMMs, see `matfree`), preconditioned by the last
//! factorization (of a nearby matrix: the object a little elsewhere, `S` a
//! little different) and started from the extrapolation of the last three
//! solutions, to the relative residual of [`Reuse::tol`] (1e-8 by
//! default, `discretisation.solver.stokes_tol`); it factors afresh when the
//! factorization is too old or GMRES needs too many iterations. Either way
//! no buffer is allocated after the first solve.
//!
//! The solver by concept: `dofs` (numbering, sparsity, workspaces),
//! `assembly` (element data and matrices), `kernels` (the element kernels),
//! `solve` (factorizations and the reuse policy), `post` (velocity,
//! pressure, loads and fields at the points after a solve), `matfree` (the
//! batched matrix-free operator); the sparse direct factorizations and
//! GMRES are the general ones of [`crate::linalg`].

// Dense index loops are the clearest form for the element kernels.
#![allow(clippy::needless_range_loop)]

mod assembly;
mod bench;
mod dofs;
mod kernels;
mod matfree;
mod post;
mod resistance;
mod solve;

use kernels::*;

pub use crate::linalg::LinearSolver;
use crate::linalg::{Gmres, LdltState, LuState};
pub use bench::{BenchRow, bench_stokes, bench_stokes_default, sample_forcing};
use matfree::{BatchWork, MatrixFree};
pub use resistance::{Resistance, resistance_matrix, resistance_on};

use crate::fem::{GEOM_STRIDE, Lagrange1d, Tabulation, gauss_legendre, gemm};
use crate::geometry::Vec2;
use crate::mesh::{Mesh, MeshError, RayLayout};

use faer::MatRef;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Errors from the Stokes solver.
#[derive(Debug, thiserror::Error)]
pub enum StokesError {
    /// Mesh construction or placement failed.
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// A parameter is out of range.
    #[error("invalid parameter: {0}")]
    Invalid(String),
    /// An input slice has the wrong length.
    #[error("{name} has length {got}, expected {want}")]
    Length {
        /// Which input.
        name: &'static str,
        /// Its length.
        got: usize,
        /// The expected length.
        want: usize,
    },
    /// The sparse factorization failed.
    #[error("sparse LU failed: {0}")]
    Factor(String),
    /// The solve produced a non-finite value.
    #[error("solve produced a non-finite value")]
    NonFinite,
    /// `solve` was called before `assemble`, or after changing which rigid
    /// DOFs are free.
    #[error("the system must be (re-)assembled before solving")]
    NotAssembled,
}

/// Reuse of an older LDL^T factorization as a GMRES preconditioner (see
/// [`StokesSolver::set_reuse`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reuse {
    /// Most solves one factorization preconditions.
    pub max_age: u64,
    /// Most GMRES iterations before factoring afresh.
    pub max_iterations: usize,
    /// Relative residual `|b - A x| / |b|` GMRES must reach.
    pub tol: f64,
}

impl Default for Reuse {
    /// 200 solves, 10 iterations, 1e-8: in the time stepper GMRES needs
    /// about 1.2 iterations per step in the fast transient (the `GMRES`
    /// column of `activenem bench step`, steps 20 to 320; 1.8 at 1e-10,
    /// 4.5 at 1e-13 with a linear start and a true-residual stop), and the
    /// quadratic start alone often meets it once the object slows down.
    /// Over the main job (t = 1000 of the default scene) r_o moved by 1.1e-9
    /// from 1e-10 to 1e-8 (by 4e-11 from 1e-13 to 1e-10), and over 300
    /// steps it stays within 1e-9 of a factorization at every step (test
    /// `reused_factorizations_follow_fresh_ones_at_every_step`), far below
    /// the time-discretisation error (2e-5 at dt = 0.1).
    fn default() -> Self {
        Self {
            max_age: 200,
            max_iterations: 10,
            tol: 1e-8,
        }
    }
}

/// Convenience result type.
pub type Result<T> = std::result::Result<T, StokesError>;

/// One rigid degree of freedom of the object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RigidDof {
    /// Free: its force (or torque) balance is imposed.
    Free,
    /// Prescribed velocity (or angular velocity).
    Prescribed(f64),
}

impl RigidDof {
    fn is_free(self) -> bool {
        matches!(self, RigidDof::Free)
    }
}

/// Prescribed velocity of the container wall.
#[derive(Debug, Clone, PartialEq)]
pub enum WallVelocity {
    /// Rigid rotation about the origin at rate `omega` (0: no slip).
    Rotation(f64),
    /// Explicit values at the wall nodes, `[ux, uy]` per wall node in
    /// `Mesh::wall_loop` order (length `2 n_ang`).
    Nodal(Vec<f64>),
}

/// Forcing and viscous anisotropy at the quadrature points.
#[derive(Debug, Clone, Copy, Default)]
pub struct Forcing<'a> {
    /// Coefficient of `S:E` in the viscous stress.
    pub beta: f64,
    /// `S` per quadrature point (5 each), or `None` for `S = 0`.
    pub s: Option<&'a [f64]>,
    /// `sigma_f` per quadrature point (3 each), or `None` for zero.
    pub sigma_f: Option<&'a [f64]>,
    /// Body force per quadrature point (2 each), or `None` for zero.
    pub body: Option<&'a [f64]>,
}

/// Force (x, y) and torque on the object split by origin; each entry is
/// `[F_x, F_y, T]`, exerted by the fluid on the object. The total is the
/// force on the object; the parts are the weak form's, tested with rigid
/// modes that fall to zero across the ring of elements on the object, so
/// each part also holds that ring's volume integral of its stress's
/// divergence and differs from the surface integral of its traction by an
/// amount that shrinks with the ring's thickness (the surface split is
/// [`StokesSolver::surface_tractions`]; test
/// `surface_tractions_add_up_to_the_loads`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ObjectLoads {
    /// Pressure part, `int p div V` for the rigid-mode test function `V`
    /// (the weak form of `-int p n`).
    pub pressure: [f64; 3],
    /// Viscous part, `-int 2E(u) : E(V)` (the weak form of `int 2E n`).
    pub viscous: [f64; 3],
    /// Active part: `-int (beta S:E(u) + sigma_f) : grad V + int f . V`.
    pub active: [f64; 3],
}

impl ObjectLoads {
    /// Sum of the three parts.
    pub fn total(&self) -> [f64; 3] {
        std::array::from_fn(|i| self.pressure[i] + self.viscous[i] + self.active[i])
    }
}

/// Target of a reduced element DOF.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Target {
    Unknown(u32),
    Wall(u32),
    Fixed,
}

/// Where a local DOF of the full element layout (velocity `2 l + c`, then
/// pressure) lives, for the matrix-free operator.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Full {
    /// Global unknown.
    Unknown(u32),
    /// Container wall velocity component (index into `wall_values`).
    Wall(u32),
    /// Object node: rigid motion with lever `rigid_lever[j]`, component c.
    Rigid(u32, u8),
    /// The pinned pressure.
    Zero,
}

const NO_POS: u32 = u32::MAX;
/// Largest supported order (stack scratch sizes).
pub const MAX_ORDER: usize = 7;
const MAX_NB: usize = (MAX_ORDER + 1) * (MAX_ORDER + 1);

/// The Stokes solver for one mesh topology.
pub struct StokesSolver {
    mesh: Mesh,
    k: usize,
    nq: usize,
    qx: Vec<f64>,
    qw: Vec<f64>,
    tab_v: Tabulation,
    tab_p: Tabulation,
    /// Pressure (GLL k-1) -> velocity (GLL k) nodes, 1-D, `[i_v * k + i_p]`.
    p_to_v: Vec<f64>,
    /// Pressure 1-D basis at Gauss points `[q * k + i]`.
    p1_at_q: Vec<f64>,
    x_o: Vec2,
    geom: Vec<f64>,
    // numbering
    n_pang: usize,
    n_prad: usize,
    n_unknowns: usize,
    rigid_offset: usize,
    p_offset: usize,
    nfull: usize,
    nred0: usize,
    targets: Vec<Target>, // per element, stride nfull (reduced order)
    // rigid transform for ring-0 elements: per angular element, per object
    // local node j, the (-sin, cos) * a lever.
    rigid_lever: Vec<[f64; 2]>,
    /// Full local layout of each element, `nfull` per element.
    fmap: Vec<Full>,
    /// Per-element data of the assembled forcing ([`prepare_kernel`]).
    edata: Vec<f64>,
    /// Work arrays of the batched matrix-free operator.
    batch: BatchWork,
    /// Whether `values`/`rhs` hold the matrix of the last assembly.
    matrix_built: bool,
    // linear system
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    values: Vec<f64>,
    rhs: Vec<f64>,
    sol: Vec<f64>,
    /// The solution before the last one (GMRES starts from the linear
    /// extrapolation of the two).
    sol_prev: Vec<f64>,
    /// The solution before `sol_prev`.
    sol_prev2: Vec<f64>,
    /// How many solutions `sol`, `sol_prev` and `sol_prev2` hold (0 to 3).
    n_sols: u8,
    pos: Vec<u32>,  // per element, stride nfull^2
    elem: Vec<f64>, // per element full matrix + rhs, stride nfull^2 + nfull
    kscratch: Vec<f64>,
    per_group: usize,
    ring0: Vec<f64>, // per angular element reduced matrix + rhs
    rigid_rows: [Vec<usize>; 3],
    rigid_diag: [usize; 3],
    /// Position in `values` of each velocity and rigid diagonal entry.
    diag_pos: Vec<usize>,
    lu: Option<LuState>,
    ldlt: Option<LdltState>,
    /// The LDL^T's supernodal threshold (supernodal by default: faer's
    /// heuristic picks the simplicial one, measured 4x slower here).
    threshold: faer::sparse::linalg::SupernodalThreshold,
    reuse: Option<Reuse>,
    gmres: Option<Gmres>,
    /// Solves since `ldlt` was factored, while it may precondition.
    pre_age: Option<u64>,
    refactored: bool,
    last_iterations: usize,
    factor_seconds: f64,
    method: LinearSolver,
    factored_with: Option<LinearSolver>,
    rigid_col_saved: [Vec<f64>; 3],
    ldlt_fallbacks: usize,
    last_residual: f64,
    // state
    rigid: [RigidDof; 3],
    assembled_mask: Option<[bool; 3]>,
    wall: WallVelocity,
    wall_values: Vec<f64>,
    node_x: Vec<f64>,
    node_y: Vec<f64>,
    // solution
    u_nodes: Vec<f64>,
    p_nodes: Vec<f64>,
    rigid_vel: [f64; 3],
    loads: ObjectLoads,
    refine_steps: usize,
}

impl std::fmt::Debug for StokesSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StokesSolver")
            .field("k", &self.k)
            .field("n_theta", &self.mesh.n_theta)
            .field("n_r", &self.mesh.n_r)
            .field("n_unknowns", &self.n_unknowns)
            .finish()
    }
}

impl StokesSolver {
    /// The mesh.
    pub fn mesh(&self) -> &Mesh {
        &self.mesh
    }

    /// Object centre.
    pub fn position(&self) -> Vec2 {
        self.x_o
    }

    /// Gauss points per direction.
    pub fn nq(&self) -> usize {
        self.nq
    }

    /// Number of quadrature points in the mesh.
    pub fn n_quadrature(&self) -> usize {
        self.mesh.n_elements() * self.nq * self.nq
    }

    /// Number of unknowns of the linear system (interior velocity DOFs,
    /// 3 rigid DOFs, pressure DOFs less the pinned one).
    pub fn n_dofs(&self) -> usize {
        self.n_unknowns
    }

    /// Nonzeros of the system matrix.
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Pressure node grid `(n_pang, n_prad)`; pressure node
    /// `a_p * n_prad + r_p`.
    pub fn pressure_grid(&self) -> (usize, usize) {
        (self.n_pang, self.n_prad)
    }

    /// Move the object: recompute the exact geometry at the quadrature points
    /// and the node positions (no allocation).
    pub fn set_position(&mut self, x_o: Vec2) -> Result<()> {
        self.mesh.check_fit(x_o)?;
        self.mesh
            .quadrature_geometry_into(x_o, &self.qx, &self.qw, &mut self.geom, None);
        self.moved_to(x_o);
        Ok(())
    }

    /// What moving the object changes besides the quadrature geometry.
    fn moved_to(&mut self, x_o: Vec2) {
        self.x_o = x_o;
        if self.mesh.layout != RayLayout::Uniform {
            // the object's nodes slide along its surface with the rays
            levers_into(&self.mesh, x_o, &mut self.rigid_lever);
        }
        let (nx, ny) = (&mut self.node_x, &mut self.node_y);
        self.mesh.node_positions_into(x_o, nx, ny);
        self.update_wall_values();
        self.factored_with = None;
    }

    /// Move the object, taking the quadrature geometry from a caller that
    /// already computed it for the same `x_o` with the same Gauss points
    /// (the D stepper's [`crate::nematic::QuadGeometry`] records): the
    /// result is bit for bit that of [`StokesSolver::set_position`], without
    /// evaluating the exact map twice.
    pub fn set_position_with_geometry(&mut self, x_o: Vec2, records: &[f64]) -> Result<()> {
        if records.len() != self.geom.len() {
            return Err(StokesError::Length {
                name: "geometry records",
                got: records.len(),
                want: self.geom.len(),
            });
        }
        self.mesh.check_fit(x_o)?;
        self.geom.copy_from_slice(records);
        self.moved_to(x_o);
        Ok(())
    }

    fn update_wall_values(&mut self) {
        let n_rad = self.mesh.n_rad();
        match &self.wall {
            WallVelocity::Rotation(om) => {
                for a in 0..self.mesh.n_ang() {
                    let g = a * n_rad + n_rad - 1;
                    self.wall_values[2 * a] = -om * self.node_y[g];
                    self.wall_values[2 * a + 1] = om * self.node_x[g];
                }
            }
            WallVelocity::Nodal(v) => self.wall_values.copy_from_slice(v),
        }
    }

    /// Set the wall velocity (applies at the next assembly).
    pub fn set_wall_velocity(&mut self, w: WallVelocity) -> Result<()> {
        if let WallVelocity::Nodal(v) = &w
            && v.len() != 2 * self.mesh.n_ang()
        {
            return Err(StokesError::Length {
                name: "wall velocity",
                got: v.len(),
                want: 2 * self.mesh.n_ang(),
            });
        }
        self.wall = w;
        self.update_wall_values();
        Ok(())
    }

    /// Most steps of iterative refinement after each solve (default 1; each
    /// costs one sparse matrix-vector product and one pair of triangular
    /// solves). A step is taken only while the relative residual is above
    /// 1e-12; the residual itself is always computed (it decides the LU
    /// fallback).
    pub fn set_refinement_steps(&mut self, n: usize) {
        self.refine_steps = n;
    }

    /// Choose free or prescribed for each rigid DOF `(U_x, U_y, Omega)`.
    /// Changing only prescribed values needs no re-assembly; changing which
    /// DOFs are free does.
    pub fn set_rigid(&mut self, dofs: [RigidDof; 3]) {
        self.rigid = dofs;
    }

    /// Quadrature point positions, `[x, y]` per point (length
    /// `2 n_quadrature`).
    pub fn quadrature_points_into(&self, out: &mut [f64]) {
        for (q, g) in self.geom.chunks(GEOM_STRIDE).enumerate() {
            out[2 * q] = g[0];
            out[2 * q + 1] = g[1];
        }
    }

    /// Quadrature point positions (allocating).
    pub fn quadrature_points(&self) -> Vec<f64> {
        let mut v = vec![0.0; 2 * self.n_quadrature()];
        self.quadrature_points_into(&mut v);
        v
    }

    /// Quadrature weights times Jacobian determinants (area elements).
    pub fn quadrature_weights(&self) -> Vec<f64> {
        self.geom.chunks(GEOM_STRIDE).map(|g| g[6]).collect()
    }
}
