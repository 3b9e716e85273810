//! Taylor-Hood `Q_k / Q_(k-1)` Stokes solve on the moving O-grid with a rigid
//! object.
//!
//! Weak form (MODEL.md): find `u`, `p` with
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
//! solutions, to the relative residual 1e-10; it factors afresh when the
//! factorization is too old or GMRES needs too many iterations. Either way
//! no buffer is allocated after the first solve.

// Dense index loops are the clearest form for the element kernels.
#![allow(clippy::needless_range_loop)]

mod bench;
mod krylov;
mod linsolve;
mod matfree;
mod resistance;

pub use bench::{BenchRow, bench_stokes, bench_stokes_default, sample_forcing};
pub(crate) use krylov::dot;
pub use linsolve::LinearSolver;
pub(crate) use linsolve::PermutedLower;
use linsolve::{LdltState, LuState};
use matfree::{BatchWork, MatrixFree};
pub use resistance::{Resistance, resistance_matrix};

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
/// `[F_x, F_y, T]`, exerted by the fluid on the object.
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
    gmres: Option<krylov::Gmres>,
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
    p_shift: f64,
    forcing_copy_beta: f64,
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
    /// Set up the solver for `mesh` with `nq` Gauss points per direction
    /// (`None`: `k + 3`), placed at object centre `x_o`. All rigid DOFs start
    /// free and the wall at rest.
    pub fn new(mesh: Mesh, nq: Option<usize>, x_o: Vec2) -> Result<Self> {
        let k = mesh.k;
        if !(2..=MAX_ORDER).contains(&k) {
            return Err(StokesError::Invalid(format!(
                "order k = {k} (need 2..={MAX_ORDER})"
            )));
        }
        let nq = nq.unwrap_or(k + 3);
        if nq < k + 1 {
            return Err(StokesError::Invalid(format!("nq = {nq} < k + 1")));
        }
        mesh.check_fit(x_o)?;
        let (qx, qw) = gauss_legendre(nq);
        let bv = Lagrange1d::gll(k);
        let bp = Lagrange1d::gll(k - 1);
        let tab_v = Tabulation::new(&bv, &qx);
        let tab_p = Tabulation::new(&bp, &qx);
        let batch = BatchWork::new(&tab_v, &tab_p, mesh.n_elements());
        let mut p_to_v = vec![0.0; (k + 1) * k];
        let mut scratch = vec![0.0; k];
        for (iv, &xv) in bv.nodes.iter().enumerate() {
            bp.eval(xv, &mut p_to_v[iv * k..(iv + 1) * k], &mut scratch);
        }
        let mut p1_at_q = vec![0.0; nq * k];
        for (q, &x) in qx.iter().enumerate() {
            bp.eval(x, &mut p1_at_q[q * k..(q + 1) * k], &mut scratch);
        }

        let n_el = mesh.n_elements();
        let (n_theta, n_r) = (mesh.n_theta, mesh.n_r);
        let n_ang = mesh.n_ang();
        let n_rad = mesh.n_rad();
        let n_pang = n_theta * (k - 1);
        let n_prad = n_r * (k - 1) + 1;
        let n_vel = 2 * n_ang * (n_rad - 2);
        let rigid_offset = n_vel;
        let p_offset = n_vel + 3;
        let n_unknowns = p_offset + n_pang * n_prad - 1;
        let k1 = k + 1;
        let nbv = k1 * k1;
        let nbp = k * k;
        let nfull = 2 * nbv + nbp;
        let nred0 = nfull - 2 * k1 + 3;

        let mut rigid_lever = vec![[0.0; 2]; n_theta * k1];
        levers_into(&mesh, x_o, &mut rigid_lever);

        // The full local layout of every element: where each velocity and
        // pressure DOF lives (also the matrix-free operator's map).
        let mut fmap = vec![Full::Zero; n_el * nfull];
        for e in 0..n_el {
            let (et, er) = (e / n_r, e % n_r);
            let fm = &mut fmap[e * nfull..(e + 1) * nfull];
            for j in 0..k1 {
                for i in 0..k1 {
                    let l = j * k1 + i;
                    let a = (et * k + j) % n_ang;
                    let r = er * k + i;
                    for c in 0..2 {
                        fm[2 * l + c] = if r == 0 {
                            Full::Rigid((et * k1 + j) as u32, c as u8)
                        } else if r == n_rad - 1 {
                            Full::Wall((2 * a + c) as u32)
                        } else {
                            Full::Unknown((2 * (a * (n_rad - 2) + r - 1) + c) as u32)
                        };
                    }
                }
            }
            for j in 0..k {
                for i in 0..k {
                    let gp = ((et * (k - 1) + j) % n_pang) * n_prad + er * (k - 1) + i;
                    fm[2 * nbv + j * k + i] = if gp == 0 {
                        Full::Zero
                    } else {
                        Full::Unknown((p_offset + gp - 1) as u32)
                    };
                }
            }
        }

        // Targets in reduced order, from the full layout: non-ring-0 the
        // full order; ring 0 the full order without the object velocity DOFs
        // (i = 0), then the 3 rigid DOFs.
        let mut targets = vec![Target::Fixed; n_el * nfull];
        for e in 0..n_el {
            let t = &mut targets[e * nfull..(e + 1) * nfull];
            let mut nt = 0;
            for f in &fmap[e * nfull..(e + 1) * nfull] {
                let target = match *f {
                    Full::Rigid(..) => continue, // replaced by rigid DOFs
                    Full::Unknown(g) => Target::Unknown(g),
                    Full::Wall(w) => Target::Wall(w),
                    Full::Zero => Target::Fixed,
                };
                t[nt] = target;
                nt += 1;
            }
            if e % n_r == 0 {
                for r in 0..3 {
                    t[nt + r] = Target::Unknown((rigid_offset + r) as u32);
                }
                debug_assert_eq!(nt + 3, nred0);
            } else {
                debug_assert_eq!(nt, nfull);
            }
        }

        // Sparsity pattern.
        let mut cols: Vec<Vec<usize>> = vec![Vec::new(); n_unknowns];
        for e in 0..n_el {
            let nr = if e % n_r == 0 { nred0 } else { nfull };
            let t = &targets[e * nfull..e * nfull + nr];
            for tb in t {
                if let Target::Unknown(gb) = *tb {
                    let col = &mut cols[gb as usize];
                    for ta in t {
                        if let Target::Unknown(ga) = *ta {
                            col.push(ga as usize);
                        }
                    }
                }
            }
        }
        for r in 0..3 {
            cols[rigid_offset + r].push(rigid_offset + r);
        }
        let mut col_ptr = Vec::with_capacity(n_unknowns + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for col in cols.iter_mut() {
            col.sort_unstable();
            col.dedup();
            row_idx.extend_from_slice(col);
            col_ptr.push(row_idx.len());
        }
        drop(cols);
        let find = |ga: usize, gb: usize| -> usize {
            let s = &row_idx[col_ptr[gb]..col_ptr[gb + 1]];
            col_ptr[gb] + s.binary_search(&ga).expect("entry in pattern")
        };
        let mut pos = vec![NO_POS; n_el * nfull * nfull];
        for e in 0..n_el {
            let nr = if e % n_r == 0 { nred0 } else { nfull };
            let t = &targets[e * nfull..e * nfull + nr];
            for (a, ta) in t.iter().enumerate() {
                if let Target::Unknown(ga) = *ta {
                    for (b, tb) in t.iter().enumerate() {
                        if let Target::Unknown(gb) = *tb {
                            pos[e * nfull * nfull + a * nr + b] =
                                find(ga as usize, gb as usize) as u32;
                        }
                    }
                }
            }
        }
        let diag_pos: Vec<usize> = (0..p_offset.min(n_unknowns)).map(|c| find(c, c)).collect();
        let mut rigid_rows: [Vec<usize>; 3] = Default::default();
        let mut rigid_diag = [0; 3];
        for (col, w) in col_ptr.windows(2).enumerate() {
            for p in w[0]..w[1] {
                let row = row_idx[p];
                if (rigid_offset..rigid_offset + 3).contains(&row) {
                    rigid_rows[row - rigid_offset].push(p);
                    if col == row {
                        rigid_diag[row - rigid_offset] = p;
                    }
                }
            }
        }
        let nnz = row_idx.len();
        let rigid_col_saved: [Vec<f64>; 3] = std::array::from_fn(|r| {
            let g = rigid_offset + r;
            vec![0.0; col_ptr[g + 1] - col_ptr[g]]
        });

        let n_nodes = mesh.n_nodes();
        let mut s = StokesSolver {
            k,
            nq,
            qx,
            qw,
            tab_v,
            tab_p,
            p_to_v,
            p1_at_q,
            x_o,
            geom: vec![0.0; n_el * nq * nq * GEOM_STRIDE],
            n_pang,
            n_prad,
            n_unknowns,
            rigid_offset,
            p_offset,
            nfull,
            nred0,
            targets,
            rigid_lever,
            fmap,
            edata: vec![0.0; n_el * data_len(k, nq)],
            batch,
            matrix_built: false,
            col_ptr,
            row_idx,
            values: vec![0.0; nnz],
            rhs: vec![0.0; n_unknowns],
            sol: vec![0.0; 3 * n_unknowns],
            sol_prev: vec![0.0; n_unknowns],
            sol_prev2: vec![0.0; n_unknowns],
            n_sols: 0,
            pos,
            elem: vec![0.0; n_el * (nfull * nfull + nfull)],
            kscratch: vec![0.0; N_GROUPS * kernel_scratch_len(k, nq)],
            per_group: n_el.div_ceil(N_GROUPS),
            ring0: vec![0.0; n_theta * (nred0 * nred0 + nred0)],
            rigid_rows,
            rigid_diag,
            diag_pos,
            lu: None,
            ldlt: None,
            threshold: faer::sparse::linalg::SupernodalThreshold::FORCE_SUPERNODAL,
            reuse: None,
            gmres: None,
            pre_age: None,
            refactored: false,
            last_iterations: 0,
            factor_seconds: 0.0,
            method: LinearSolver::Ldlt,
            factored_with: None,
            rigid_col_saved,
            ldlt_fallbacks: 0,
            last_residual: f64::NAN,
            rigid: [RigidDof::Free; 3],
            assembled_mask: None,
            wall: WallVelocity::Rotation(0.0),
            wall_values: vec![0.0; 2 * n_ang],
            node_x: vec![0.0; n_nodes],
            node_y: vec![0.0; n_nodes],
            u_nodes: vec![0.0; 2 * n_nodes],
            p_nodes: vec![0.0; n_pang * n_prad],
            rigid_vel: [0.0; 3],
            loads: ObjectLoads::default(),
            p_shift: 0.0,
            forcing_copy_beta: 0.0,
            refine_steps: 1,
            mesh,
        };
        s.set_position(x_o)?;
        Ok(s)
    }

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

    /// Assemble the system in place for the given forcing (no allocation).
    pub fn assemble(&mut self, forcing: &Forcing<'_>) -> Result<()> {
        let nqt = self.n_quadrature();
        for (name, v, w) in [
            ("S", forcing.s, 5),
            ("sigma_f", forcing.sigma_f, 3),
            ("body force", forcing.body, 2),
        ] {
            if let Some(v) = v
                && v.len() != w * nqt
            {
                return Err(StokesError::Length {
                    name,
                    got: v.len(),
                    want: w * nqt,
                });
            }
        }
        self.forcing_copy_beta = forcing.beta;
        let nq2 = self.nq * self.nq;
        let k = self.k;
        {
            let geom = &self.geom;
            let tv = &self.tab_v;
            let dl = data_len(k, self.nq);
            self.edata
                .par_chunks_mut(dl)
                .enumerate()
                .for_each(|(e, data)| {
                    let rng = e * nq2..(e + 1) * nq2;
                    prepare_kernel(
                        k,
                        tv,
                        &geom[rng.start * GEOM_STRIDE..rng.end * GEOM_STRIDE],
                        forcing.beta,
                        forcing.s.map(|s| &s[rng.start * 5..rng.end * 5]),
                        forcing.body.map(|s| &s[rng.start * 2..rng.end * 2]),
                        data,
                    );
                });
            if let Some(sg) = forcing.sigma_f {
                self.batch
                    .subtract_stress(geom, sg, &mut self.edata, dl, self.nfull);
            }
        }
        let mask = Some(std::array::from_fn(|r| self.rigid[r].is_free()));
        if mask != self.assembled_mask {
            // a factorization with other free DOFs cannot precondition
            self.pre_age = None;
        }
        self.assembled_mask = mask;
        self.factored_with = None;
        self.matrix_built = false;
        // The matrix is formed only when a factorization needs it: a solve
        // that reuses an older factorization applies the operator
        // matrix-free.
        if !self.can_reuse() {
            self.build_matrix();
        }
        Ok(())
    }

    /// Whether the next solve may reuse the held factorization.
    fn can_reuse(&self) -> bool {
        match (self.reuse, self.pre_age) {
            (Some(r), Some(age)) => age < r.max_age && self.ldlt.is_some(),
            _ => false,
        }
    }

    /// Element matrices from the prepared data, the ring-0 reduction to the
    /// rigid DOFs, the scatter into the global matrix and right-hand side,
    /// and the prescribed rigid DOFs.
    fn build_matrix(&mut self) {
        if self.matrix_built {
            return;
        }
        let nfull = self.nfull;
        let nq2 = self.nq * self.nq;
        let k = self.k;
        let stride = nfull * nfull + nfull;
        {
            let edata = &self.edata;
            let (geom, tv, tp) = (&self.geom, &self.tab_v, &self.tab_p);
            let dl = data_len(k, self.nq);
            let gl = nq2 * GEOM_STRIDE;
            let pg = self.per_group;
            let sl = kernel_scratch_len(k, self.nq);
            self.elem
                .par_chunks_mut(stride * pg)
                .zip(self.kscratch.par_chunks_mut(sl))
                .enumerate()
                .for_each(|(gi, (bufs, scratch))| {
                    for (el, buf) in bufs.chunks_mut(stride).enumerate() {
                        let e = gi * pg + el;
                        matrix_kernel(
                            k,
                            tv,
                            tp,
                            &geom[e * gl..(e + 1) * gl],
                            &edata[e * dl..(e + 1) * dl],
                            buf,
                            scratch,
                        );
                    }
                });
        }
        // Ring-0 reduction to the rigid DOFs.
        {
            let nred0 = self.nred0;
            let n_r = self.mesh.n_r;
            let elem = &self.elem;
            let lever = &self.rigid_lever;
            self.ring0
                .par_chunks_mut(nred0 * nred0 + nred0)
                .enumerate()
                .for_each(|(et, out)| {
                    let e = et * n_r;
                    reduce_ring0(
                        k,
                        &elem[e * stride..(e + 1) * stride],
                        &lever[et * (k + 1)..(et + 1) * (k + 1)],
                        out,
                    );
                });
        }
        // Sequential scatter.
        self.values.fill(0.0);
        self.rhs.fill(0.0);
        let n_r = self.mesh.n_r;
        for e in 0..self.mesh.n_elements() {
            let (nr, kmat, f) = if e % n_r == 0 {
                let et = e / n_r;
                let s = self.nred0 * self.nred0 + self.nred0;
                let b = &self.ring0[et * s..(et + 1) * s];
                let n2 = self.nred0 * self.nred0;
                (self.nred0, &b[..n2], &b[n2..])
            } else {
                let b = &self.elem[e * stride..(e + 1) * stride];
                (nfull, &b[..nfull * nfull], &b[nfull * nfull..])
            };
            let t = &self.targets[e * nfull..e * nfull + nr];
            let pos = &self.pos[e * nfull * nfull..e * nfull * nfull + nr * nr];
            // `pos` is NO_POS exactly where the column is not an unknown.
            let walls = t.iter().any(|x| matches!(x, Target::Wall(_)));
            for a in 0..nr {
                if let Target::Unknown(ga) = t[a] {
                    let krow = &kmat[a * nr..(a + 1) * nr];
                    for (&p, &kab) in pos[a * nr..(a + 1) * nr].iter().zip(krow) {
                        if p != NO_POS {
                            self.values[p as usize] += kab;
                        }
                    }
                    let mut r = f[a];
                    if walls {
                        for (tb, &kab) in t.iter().zip(krow) {
                            if let Target::Wall(w) = *tb {
                                r -= kab * self.wall_values[w as usize];
                            }
                        }
                    }
                    self.rhs[ga as usize] += r;
                }
            }
        }
        // Prescribed rigid DOFs: save the column (lifted to the right-hand
        // side at solve time), then make row and column those of the
        // identity, which keeps the matrix symmetric.
        for r in 0..3 {
            if !self.rigid[r].is_free() {
                let g = self.rigid_offset + r;
                let (c0, c1) = (self.col_ptr[g], self.col_ptr[g + 1]);
                self.rigid_col_saved[r].copy_from_slice(&self.values[c0..c1]);
                self.values[c0..c1].fill(0.0);
                for &p in &self.rigid_rows[r] {
                    self.values[p] = 0.0;
                }
                self.values[self.rigid_diag[r]] = 1.0;
            }
        }
        self.matrix_built = true;
    }

    /// Choose the sparse direct method (default [`LinearSolver::Ldlt`], which
    /// falls back to LU by itself if its residual check fails).
    pub fn set_linear_solver(&mut self, m: LinearSolver) {
        self.method = m;
        self.factored_with = None;
    }

    /// Times the LDL^T path failed its residual check and LU was used.
    pub fn ldlt_fallbacks(&self) -> usize {
        self.ldlt_fallbacks
    }

    /// Relative residual `|A x - b| / |b|` of the last solve (after
    /// refinement).
    pub fn relative_residual(&self) -> f64 {
        self.last_residual
    }

    fn factor_with(&mut self, m: LinearSolver) -> Result<()> {
        let n = self.n_unknowns;
        match m {
            LinearSolver::Lu => {
                if self.lu.is_none() {
                    self.lu = Some(
                        LuState::new(n, &self.col_ptr, &self.row_idx)
                            .map_err(StokesError::Factor)?,
                    );
                }
                let lu = self.lu.as_mut().expect("LU state");
                lu.factor(n, &self.col_ptr, &self.row_idx, &self.values)
                    .map_err(StokesError::Factor)?;
            }
            LinearSolver::Ldlt => {
                if self.ldlt.is_none() {
                    let signs: Vec<i8> = (0..n)
                        .map(|i| if i < self.p_offset { 1 } else { -1 })
                        .collect();
                    self.ldlt = Some(
                        LdltState::new(n, &self.col_ptr, &self.row_idx, signs, self.threshold)
                            .map_err(StokesError::Factor)?,
                    );
                }
                let scale = self
                    .diag_pos
                    .iter()
                    .fold(0.0f64, |m, &p| m.max(self.values[p].abs()));
                let st = self.ldlt.as_mut().expect("LDLT state");
                st.factor(&self.values, scale.max(1e-300))
                    .map_err(StokesError::Factor)?;
            }
        }
        self.factored_with = Some(m);
        Ok(())
    }

    /// Numeric factorization of the assembled matrix (symbolic analysis
    /// reused).
    pub fn factor(&mut self) -> Result<()> {
        if self.assembled_mask.is_none() {
            return Err(StokesError::NotAssembled);
        }
        self.build_matrix();
        match self.factor_with(self.method) {
            Ok(()) => Ok(()),
            Err(_) if self.method == LinearSolver::Ldlt => {
                self.ldlt_fallbacks += 1;
                self.factor_with(LinearSolver::Lu)
            }
            Err(e) => Err(e),
        }
    }

    fn solve_refined(&mut self, m: LinearSolver) -> f64 {
        let n = self.n_unknowns;
        let (x, rest) = self.sol.split_at_mut(n);
        let (b, d) = rest.split_at_mut(n);
        let d = &mut d[..n];
        x.copy_from_slice(b);
        let mut apply = |v: &mut [f64]| match m {
            LinearSolver::Lu => self.lu.as_mut().expect("LU").solve(v),
            LinearSolver::Ldlt => self.ldlt.as_mut().expect("LDLT").solve(v),
        };
        apply(x);
        let bn = b
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt()
            .max(f64::MIN_POSITIVE);
        let steps = self.refine_steps;
        let mut res = f64::INFINITY;
        for it in 0..=steps {
            // The matrix is exactly symmetric (see `matrix_kernel` and
            // `reduce_ring0`), so `A x` is computed as `A^T x`: one dot
            // product per stored column, no scattered writes.
            sym_matvec(&self.col_ptr, &self.row_idx, &self.values, x, d);
            for (dc, &bc) in d.iter_mut().zip(b.iter()) {
                *dc = bc - *dc;
            }
            res = d.iter().map(|v| v * v).sum::<f64>().sqrt() / bn;
            // The LDL^T solve alone leaves 5e-15..2e-14 at k = 2..4 (test
            // `the_ldlt_solve_needs_no_refinement`), which a refinement step
            // does not lower: refine only when a regularized pivot left more.
            if it == steps || res < REFINE_ABOVE {
                break;
            }
            apply(d);
            for (xi, di) in x.iter_mut().zip(d.iter()) {
                *xi += di;
            }
        }
        res
    }

    /// Solve with the current factorization and prescribed rigid values, then
    /// post-process (nodal velocity, shifted pressure, loads).
    pub fn solve(&mut self) -> Result<()> {
        let mask: [bool; 3] = std::array::from_fn(|r| self.rigid[r].is_free());
        if self.assembled_mask != Some(mask) {
            return Err(StokesError::NotAssembled);
        }
        self.factor_seconds = 0.0;
        if self.factored_with.is_none() && self.can_reuse() && self.solve_lagged() {
            self.postprocess();
            return Ok(());
        }
        self.build_matrix();
        let n = self.n_unknowns;
        {
            let b = &mut self.sol[n..2 * n];
            b.copy_from_slice(&self.rhs);
            for r in 0..3 {
                if let RigidDof::Prescribed(v) = self.rigid[r] {
                    let g = self.rigid_offset + r;
                    let c0 = self.col_ptr[g];
                    for p in c0..self.col_ptr[g + 1] {
                        let row = self.row_idx[p];
                        if row != g {
                            b[row] -= self.rigid_col_saved[r][p - c0] * v;
                        }
                    }
                }
            }
            for r in 0..3 {
                if let RigidDof::Prescribed(v) = self.rigid[r] {
                    b[self.rigid_offset + r] = v;
                }
            }
        }
        if self.n_sols > 0 {
            self.sol_prev2.copy_from_slice(&self.sol_prev);
            self.sol_prev.copy_from_slice(&self.sol[..n]);
        }
        self.n_sols = (self.n_sols + 1).min(3);
        let t0 = std::time::Instant::now();
        if self.factored_with.is_none() {
            self.factor()?;
        }
        self.factor_seconds = t0.elapsed().as_secs_f64();
        let m = self.factored_with.expect("factored");
        let mut res = self.solve_refined(m);
        if m == LinearSolver::Ldlt && (res.is_nan() || res >= 1e-10) {
            self.ldlt_fallbacks += 1;
            let t0 = std::time::Instant::now();
            self.factor_with(LinearSolver::Lu)?;
            self.factor_seconds += t0.elapsed().as_secs_f64();
            res = self.solve_refined(LinearSolver::Lu);
        }
        self.last_residual = res;
        self.refactored = true;
        self.last_iterations = 0;
        self.pre_age = match (self.reuse, self.factored_with) {
            (Some(_), Some(LinearSolver::Ldlt)) => Some(0),
            _ => None,
        };
        if self.sol[..n].iter().any(|v| !v.is_finite()) {
            return Err(StokesError::NonFinite);
        }
        self.postprocess();
        Ok(())
    }

    /// GMRES on the matrix-free operator, preconditioned by the last LDL^T
    /// factorization (of a nearby matrix) and started from the linear
    /// extrapolation of the last three solutions; `false` (and the solution
    /// untouched) when GMRES did not reach the tolerance within the allowed
    /// iterations, so the caller factors afresh.
    fn solve_lagged(&mut self) -> bool {
        let (Some(reuse), Some(age)) = (self.reuse, self.pre_age) else {
            return false;
        };
        let n = self.n_unknowns;
        let mut gm = self
            .gmres
            .take()
            .unwrap_or_else(|| krylov::Gmres::new(n, reuse.max_iterations));
        let prescribed: [Option<f64>; 3] = std::array::from_fn(|r| match self.rigid[r] {
            RigidDof::Prescribed(v) => Some(v),
            RigidDof::Free => None,
        });
        let ctx = MatrixFree {
            nfull: self.nfull,
            dl: data_len(self.k, self.nq),
            geom: &self.geom,
            edata: &self.edata,
            fmap: &self.fmap,
            lever: &self.rigid_lever,
            ro: self.rigid_offset,
            prescribed,
        };
        let (x, rest) = self.sol.split_at_mut(n);
        let (b, warm) = rest.split_at_mut(n);
        let warm = &mut warm[..n];
        // b = sum_e (f_e - K_e lift_e): walls and prescribed rigid values
        ctx.rhs(&mut self.batch, &self.wall_values, b);
        // start: the extrapolation of the last three solutions,
        // 3 x_n - 3 x_(n-1) + x_(n-2) (or of the last two, or x_n), kept in
        // `warm` until accepted. Quadratic instead of linear took GMRES
        // from 3.0 to 2.1 iterations per step (`activenem bench step`).
        match self.n_sols {
            3.. => {
                for (((w, &xn), &xp), &xq) in warm
                    .iter_mut()
                    .zip(x.iter())
                    .zip(&self.sol_prev)
                    .zip(&self.sol_prev2)
                {
                    *w = 3.0 * (xn - xp) + xq;
                }
            }
            2 => {
                for ((w, &xn), &xp) in warm.iter_mut().zip(x.iter()).zip(&self.sol_prev) {
                    *w = 2.0 * xn - xp;
                }
            }
            _ => warm.copy_from_slice(x),
        }
        let ldlt = self.ldlt.as_mut().expect("LDLT");
        let batch = &mut self.batch;
        let info = gm.solve(
            b,
            warm,
            reuse.tol,
            1,
            |v, out| ctx.apply(batch, v, out),
            |v| ldlt.solve(v),
        );
        self.gmres = Some(gm);
        let ok = info.converged && warm.iter().all(|v| v.is_finite());
        if ok {
            self.sol_prev2.copy_from_slice(&self.sol_prev);
            self.sol_prev.copy_from_slice(x);
            self.n_sols = (self.n_sols + 1).min(3);
            x.copy_from_slice(warm);
            self.last_residual = info.residual;
            self.last_iterations = info.iterations;
            self.refactored = false;
            self.pre_age = Some(age + 1);
        }
        ok
    }

    /// Reuse the last LDL^T factorization as a GMRES preconditioner for up
    /// to `max_age` later solves (`None`: factor every solve, the default).
    /// A solve that does not reach `tol` within `max_iterations` factors
    /// afresh, so the accuracy is that of `tol` in every case.
    pub fn set_reuse(&mut self, reuse: Option<Reuse>) {
        self.set_reuse_inner(reuse);
    }

    /// The LDL^T factorization's supernodal threshold (the next
    /// factorization analyses the matrix afresh under it).
    pub fn set_factorization(&mut self, threshold: faer::sparse::linalg::SupernodalThreshold) {
        if threshold != self.threshold {
            self.threshold = threshold;
            self.ldlt = None;
            self.pre_age = None;
        }
    }

    fn set_reuse_inner(&mut self, reuse: Option<Reuse>) {
        if reuse.map(|r| r.max_iterations) != self.reuse.map(|r| r.max_iterations) {
            self.gmres = None;
        }
        self.reuse = reuse;
        if reuse.is_none() {
            self.pre_age = None;
        }
    }

    /// Forget the solver's memory (the preconditioner and the last
    /// solutions): the next solve factors afresh and starts from nothing,
    /// as after construction. For a state set from elsewhere.
    pub fn forget_memory(&mut self) {
        self.pre_age = None;
        self.n_sols = 0;
    }

    /// Whether the last solve factored the matrix (otherwise it reused an
    /// older factorization with GMRES).
    pub fn refactored(&self) -> bool {
        self.refactored
    }

    /// Wall seconds the last [`StokesSolver::solve`] spent factoring (0 when
    /// it reused a factorization).
    pub fn factor_seconds(&self) -> f64 {
        self.factor_seconds
    }

    /// GMRES iterations of the last solve (0 for a direct one).
    pub fn last_iterations(&self) -> usize {
        self.last_iterations
    }

    /// Solves since the preconditioning factorization (`None`: none held).
    pub fn preconditioner_age(&self) -> Option<u64> {
        self.pre_age
    }

    /// The unknown vector of the last solve (velocity, rigid, pressure).
    pub fn solution(&self) -> &[f64] {
        &self.sol[..self.n_unknowns]
    }

    /// The unknown vector of the solve before the last, if there was one.
    pub fn previous_solution(&self) -> Option<&[f64]> {
        (self.n_sols >= 2).then_some(&self.sol_prev[..])
    }

    /// The unknown vector of the solve before that, if there was one.
    pub fn older_solution(&self) -> Option<&[f64]> {
        (self.n_sols >= 3).then_some(&self.sol_prev2[..])
    }

    /// Factor the assembled matrix and keep it as the preconditioner, as if
    /// it had been factored `age` solves ago (restoring a checkpoint).
    pub fn adopt_preconditioner(&mut self, age: u64) -> Result<()> {
        self.factor()?;
        if self.factored_with != Some(LinearSolver::Ldlt) {
            return Err(StokesError::Factor(
                "the preconditioner's LDL^T failed".into(),
            ));
        }
        self.pre_age = Some(age);
        Ok(())
    }

    /// Take `x` as the solution of the assembled system (a checkpoint's
    /// last solve; `previous` the one before and `older` the one before
    /// that, used only with `previous`), with the residual and iteration
    /// count it had, and post-process it.
    pub fn accept_solution(
        &mut self,
        x: &[f64],
        previous: Option<&[f64]>,
        older: Option<&[f64]>,
        residual: f64,
        iterations: usize,
    ) -> Result<()> {
        let n = self.n_unknowns;
        for (name, v) in [
            ("solution", Some(x)),
            ("previous solution", previous),
            ("older solution", older),
        ] {
            if let Some(v) = v
                && v.len() != n
            {
                return Err(StokesError::Length {
                    name,
                    got: v.len(),
                    want: n,
                });
            }
        }
        self.sol[..n].copy_from_slice(x);
        self.n_sols = 1;
        if let Some(p) = previous {
            self.sol_prev.copy_from_slice(p);
            self.n_sols = 2;
            if let Some(o) = older {
                self.sol_prev2.copy_from_slice(o);
                self.n_sols = 3;
            }
        }
        self.factor_seconds = 0.0;
        self.last_residual = residual;
        self.last_iterations = iterations;
        self.postprocess();
        Ok(())
    }

    /// Assemble, factor and solve in one call.
    pub fn assemble_and_solve(&mut self, forcing: &Forcing<'_>) -> Result<()> {
        self.assemble(forcing)?;
        self.factor()?;
        self.solve()
    }

    fn postprocess(&mut self) {
        let n_ang = self.mesh.n_ang();
        let n_rad = self.mesh.n_rad();
        self.rigid_vel = std::array::from_fn(|r| self.sol[self.rigid_offset + r]);
        let [ux, uy, om] = self.rigid_vel;
        for a in 0..n_ang {
            for r in 0..n_rad {
                let g = a * n_rad + r;
                let (vx, vy) = if r == 0 {
                    let dx = self.node_x[g] - self.x_o[0];
                    let dy = self.node_y[g] - self.x_o[1];
                    (ux - om * dy, uy + om * dx)
                } else if r == n_rad - 1 {
                    (self.wall_values[2 * a], self.wall_values[2 * a + 1])
                } else {
                    let i = 2 * (a * (n_rad - 2) + r - 1);
                    (self.sol[i], self.sol[i + 1])
                };
                self.u_nodes[2 * g] = vx;
                self.u_nodes[2 * g + 1] = vy;
            }
        }
        self.p_nodes[0] = 0.0;
        for gp in 1..self.p_nodes.len() {
            self.p_nodes[gp] = self.sol[self.p_offset + gp - 1];
        }
        // Loads from the weak-form residual, with the solver's pressure.
        self.loads = self.compute_loads();
        // Shift pressure to zero mean over the object surface (circle:
        // ds = a dphi, so the mean is the angular average).
        // (Elements of an aligned layout differ in angle: each weighs
        // d phi / d eta, and the mean is over 2 pi.)
        let k = self.k;
        let nq = self.nq;
        let uniform = self.mesh.layout == RayLayout::Uniform;
        let mut acc = 0.0;
        for et in 0..self.mesh.n_theta {
            let width = if uniform {
                1.0
            } else {
                self.mesh.angle_at(self.x_o, et, 0.0).1
            };
            for q in 0..nq {
                let mut p = 0.0;
                for j in 0..k {
                    let ap = (et * (k - 1) + j) % self.n_pang;
                    p += self.p1_at_q[q * k + j] * self.p_nodes[ap * self.n_prad];
                }
                acc += width * self.qw[q] * p;
            }
        }
        let mean = if uniform {
            acc / (2.0 * self.mesh.n_theta as f64)
        } else {
            acc / (2.0 * PI)
        };
        self.p_shift = mean;
        for p in self.p_nodes.iter_mut() {
            *p -= mean;
        }
    }

    fn gather_element(&self, e: usize, ue: &mut [f64], pe: &mut [f64]) {
        let k = self.k;
        let n_r = self.mesh.n_r;
        let (et, er) = (e / n_r, e % n_r);
        for j in 0..=k {
            for i in 0..=k {
                let g = self.mesh.global_node(e, i, j);
                let l = j * (k + 1) + i;
                ue[2 * l] = self.u_nodes[2 * g];
                ue[2 * l + 1] = self.u_nodes[2 * g + 1];
            }
        }
        for j in 0..k {
            for i in 0..k {
                let ap = (et * (k - 1) + j) % self.n_pang;
                let rp = er * (k - 1) + i;
                pe[j * k + i] = self.p_nodes[ap * self.n_prad + rp];
            }
        }
    }

    fn compute_loads(&self) -> ObjectLoads {
        // Forcing is needed for the active part: it was used at assembly and
        // is recomputed here from the element right-hand sides: the active
        // part of the rigid-mode residual is (beta S:E part) + (rhs part).
        // Only the object's ring of elements contributes, and in each only
        // the k + 1 object nodes (local i = 0, l = j (k + 1)) carry the
        // rigid modes: so per point the velocity gradient and pressure,
        // the stress, and sums over those k + 1 nodes alone (the rows of
        // K_e u_e the rigid modes test, their gradients).
        let k = self.k;
        let k1 = k + 1;
        let nbv = k1 * k1;
        let nbp = k * k;
        let nq2 = self.nq * self.nq;
        let nfull = self.nfull;
        let dl = data_len(k, self.nq);
        let mut loads = ObjectLoads::default();
        let mut ue = [0.0; 2 * MAX_NB];
        let mut pe = [0.0; MAX_NB];
        for et in 0..self.mesh.n_theta {
            let e = et * self.mesh.n_r;
            self.gather_element(e, &mut ue, &mut pe);
            let lever = &self.rigid_lever[et * k1..(et + 1) * k1];
            let data = &self.edata[e * dl..(e + 1) * dl];
            let f = &data[dl - nfull..];
            let dq = &data[..6 * nq2];
            let geom = &self.geom[e * nq2 * GEOM_STRIDE..(e + 1) * nq2 * GEOM_STRIDE];
            let mut visc = [0.0; 3];
            let mut pres = [0.0; 3];
            // (K_e u_e) at the object nodes' velocity rows, [j][c]
            let mut ku = [[0.0; 2]; MAX_ORDER + 1];
            for q in 0..nq2 {
                let g = &geom[q * GEOM_STRIDE..(q + 1) * GEOM_STRIDE];
                let (g2, g3, g4, g5, w) = (g[2], g[3], g[4], g[5], g[6]);
                let dxi = &self.tab_v.dxi[q * nbv..(q + 1) * nbv];
                let deta = &self.tab_v.deta[q * nbv..(q + 1) * nbv];
                let mut r = [0.0; 4];
                for ((u, &a), &b) in ue[..2 * nbv].chunks_exact(2).zip(dxi).zip(deta) {
                    r[0] += a * u[0];
                    r[1] += b * u[0];
                    r[2] += a * u[1];
                    r[3] += b * u[1];
                }
                let p: f64 = self.tab_p.val[q * nbp..(q + 1) * nbp]
                    .iter()
                    .zip(&pe[..nbp])
                    .map(|(a, b)| a * b)
                    .sum();
                let (t, _) = matfree::point_stress(g, &dq[6 * q..6 * q + 6], r, p);
                let gu = [
                    [g2 * r[0] + g4 * r[1], g3 * r[0] + g5 * r[1]],
                    [g2 * r[2] + g4 * r[3], g3 * r[2] + g5 * r[3]],
                ];
                let mut gv = [[[0.0; 2]; 2]; 3]; // grad of the rigid modes
                for (j, kj) in ku[..k1].iter_mut().enumerate() {
                    let l = j * k1;
                    let (a, b) = (dxi[l], deta[l]);
                    kj[0] += a * t[0] + b * t[1];
                    kj[1] += a * t[2] + b * t[3];
                    let gx = g2 * a + g4 * b;
                    let gy = g3 * a + g5 * b;
                    // translation modes
                    gv[0][0][0] += gx;
                    gv[0][0][1] += gy;
                    gv[1][1][0] += gx;
                    gv[1][1][1] += gy;
                    // rotation mode: values lever[j]
                    for c in 0..2 {
                        gv[2][c][0] += lever[j][c] * gx;
                        gv[2][c][1] += lever[j][c] * gy;
                    }
                }
                let eu = sym(gu);
                for r in 0..3 {
                    let ev = sym(gv[r]);
                    let ee = eu[0][0] * ev[0][0] + eu[1][1] * ev[1][1] + 2.0 * eu[0][1] * ev[0][1];
                    visc[r] -= w * 2.0 * ee;
                    pres[r] += w * p * (gv[r][0][0] + gv[r][1][1]);
                }
            }
            // Total rigid-mode residual from the element operator and rhs:
            // R = K u_e - f (velocity rows), tested with the rigid modes.
            // Active part = -(R + visc_residual + pres_residual) split:
            // R = -(visc + pres + active)  =>  active = -R - visc - pres.
            let mut res = [0.0; 3];
            for (j, kj) in ku[..k1].iter().enumerate() {
                let lo = j * k1;
                for c in 0..2 {
                    let rr = kj[c] - f[2 * lo + c];
                    let t = [
                        if c == 0 { 1.0 } else { 0.0 },
                        if c == 1 { 1.0 } else { 0.0 },
                        lever[j][c],
                    ];
                    for r in 0..3 {
                        res[r] += t[r] * rr;
                    }
                }
            }
            for r in 0..3 {
                loads.viscous[r] += visc[r];
                loads.pressure[r] += pres[r];
                loads.active[r] += -res[r] - visc[r] - pres[r];
            }
        }
        loads
    }

    /// Nodal velocities of the last solve, `[ux, uy]` per velocity node.
    pub fn velocity(&self) -> &[f64] {
        &self.u_nodes
    }

    /// Pressure at the pressure nodes (mean zero over the object surface).
    pub fn pressure(&self) -> &[f64] {
        &self.p_nodes
    }

    /// Pressure interpolated to the velocity nodes (computed on each call:
    /// only recorded frames need it, so the time step does not pay for it).
    pub fn pressure_at_velocity_nodes(&self) -> Vec<f64> {
        let k = self.k;
        let n_r = self.mesh.n_r;
        let mut p_at_v = vec![0.0; self.node_x.len()];
        for e in 0..self.mesh.n_elements() {
            let (et, er) = (e / n_r, e % n_r);
            for jv in 0..=k {
                for iv in 0..=k {
                    let mut p = 0.0;
                    for jp in 0..k {
                        for ip in 0..k {
                            let ap = (et * (k - 1) + jp) % self.n_pang;
                            let rp = er * (k - 1) + ip;
                            p += self.p_to_v[jv * k + jp]
                                * self.p_to_v[iv * k + ip]
                                * self.p_nodes[ap * self.n_prad + rp];
                        }
                    }
                    p_at_v[self.mesh.global_node(e, iv, jv)] = p;
                }
            }
        }
        p_at_v
    }

    /// The constant subtracted from the solver's (pinned) pressure.
    pub fn pressure_shift(&self) -> f64 {
        self.p_shift
    }

    /// Rigid velocities `(U_x, U_y, Omega)` of the last solve.
    pub fn rigid_velocity(&self) -> [f64; 3] {
        self.rigid_vel
    }

    /// Loads on the object from the weak-form residual of the rigid modes
    /// (using the solver's pinned pressure, for which the parts of a free
    /// DOF sum to zero to round-off after a direct solve, and to the
    /// tolerance after a GMRES one: 1e-8 of the active scale with
    /// [`Reuse::default`]). For a prescribed DOF the force needed to hold it
    /// is minus the total.
    pub fn loads(&self) -> ObjectLoads {
        self.loads
    }

    /// Current node positions.
    pub fn node_positions(&self) -> (&[f64], &[f64]) {
        (&self.node_x, &self.node_y)
    }

    /// Velocity, pressure and velocity gradient of the last solve at the
    /// quadrature points: `u` (2 per point), `p` (1), `grad` (4: `G11, G12,
    /// G21, G22`, `G_ij = du_i/dx_j`). Any output may be omitted.
    pub fn fields_at_quadrature(
        &mut self,
        u: Option<&mut [f64]>,
        p: Option<&mut [f64]>,
        grad: Option<&mut [f64]>,
    ) {
        let mut ue = [0.0; 2 * MAX_NB];
        let mut pe = [0.0; MAX_NB];
        for e in 0..self.mesh.n_elements() {
            self.gather_element(e, &mut ue, &mut pe);
            self.batch.set_element(e, &ue, &pe);
        }
        self.batch.fields(&self.geom, u, p, grad);
    }
}

/// The rotation mode's values at the object nodes, `a e_perp(phi)` at node
/// `j` of angular element `e_theta` (`[e_theta (k + 1) + j]`).
fn levers_into(mesh: &Mesh, x_o: Vec2, out: &mut [[f64; 2]]) {
    let k1 = mesh.k + 1;
    for et in 0..mesh.n_theta {
        for j in 0..k1 {
            let phi = mesh.angle_at(x_o, et, mesh.gll[j]).0;
            out[et * k1 + j] = [-mesh.radius * phi.sin(), mesh.radius * phi.cos()];
        }
    }
}

fn sym(g: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
    let o = 0.5 * (g[0][1] + g[1][0]);
    [[g[0][0], o], [o, g[1][1]]]
}

/// Length of an element's prepared data: the weighted viscosity `D`
/// (6 per point) and the right-hand side (`nfull`, last). The geometry at
/// the points (the mesh's records) and the reference tabulations complete
/// it. Keeping the per-element data this small (3.7 KB at k = 3 against
/// 14 KB with the physical gradients stored) lets the matrix-free operator
/// and the factorization share the L2 cache in GMRES.
fn data_len(k: usize, nq: usize) -> usize {
    let (nbv, nbp, nq2) = ((k + 1) * (k + 1), k * k, nq * nq);
    6 * nq2 + 2 * nbv + nbp
}

/// Physical gradients of the velocity basis at one point from the
/// reference ones and the geometry record `g` (`g_x = g2 d_xi + g4 d_eta`,
/// `g_y = g3 d_xi + g5 d_eta`).
#[inline(always)]
fn physical_gradients(g: &[f64], dxi: &[f64], deta: &[f64], lx: &mut [f64], ly: &mut [f64]) {
    for (((x, y), &a), &b) in lx.iter_mut().zip(ly.iter_mut()).zip(dxi).zip(deta) {
        *x = g[2] * a + g[4] * b;
        *y = g[3] * a + g[5] * b;
    }
}

/// First stage of the element kernel: at every point the weighted
/// viscosity `D = w (diag(2, 2, 1) + beta C)` in engineering-strain form
/// (`d00, d01, d02, d11, d12, d22`), and the element right-hand side's
/// body force part `int f . v` (local order velocity `2 l + c`, then
/// pressure; the stress part `-int sigma_f : grad v` follows for all
/// elements at once, [`matfree::BatchWork::subtract_stress`]). Both the
/// element matrix ([`matrix_kernel`]) and the
/// matrix-free operator ([`matfree`]) are built from it, with the
/// geometry records and the reference tabulations.
#[allow(clippy::too_many_arguments)]
fn prepare_kernel(
    k: usize,
    tv: &Tabulation,
    geom: &[f64],
    beta: f64,
    s: Option<&[f64]>,
    body: Option<&[f64]>,
    data: &mut [f64],
) {
    let nbv = (k + 1) * (k + 1);
    let nq2 = tv.nq * tv.nq;
    let (dq, f) = data.split_at_mut(6 * nq2);
    f.fill(0.0);
    for q in 0..nq2 {
        let g = &geom[q * GEOM_STRIDE..(q + 1) * GEOM_STRIDE];
        let w = g[6];
        let mut d = [[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 1.0]];
        if let Some(s) = s {
            let s = &s[q * 5..q * 5 + 5];
            let c = [[s[0], s[2], s[1]], [s[2], s[4], s[3]], [s[1], s[3], s[2]]];
            for a in 0..3 {
                for b in 0..3 {
                    d[a][b] += beta * c[a][b];
                }
            }
        }
        for a in 0..3 {
            for b in 0..3 {
                d[a][b] *= w;
            }
        }
        dq[6 * q..6 * q + 6]
            .copy_from_slice(&[d[0][0], d[0][1], d[0][2], d[1][1], d[1][2], d[2][2]]);
        if let Some(bf) = body {
            let bf = &bf[q * 2..q * 2 + 2];
            for l in 0..nbv {
                let v = w * tv.val[q * nbv + l];
                f[2 * l] += v * bf[0];
                f[2 * l + 1] += v * bf[1];
            }
        }
    }
}

/// Second stage: the full local matrix (row-major, `nfull x nfull`) and
/// rhs into `buf` from the prepared `data`.
///
/// The strain rows are `B(l, x) = (g_x, 0, g_y)` and `B(l, y) = (0, g_y,
/// g_x)`, so every velocity block is a sum of `g_a(l) C_ab g_b(m)` terms:
/// one GEMM `L R^T` with `L = [G_x | G_y]` (`nbv x 2 nq2`) and `R` the three
/// blocks `xx`, `yx`, `yy` stacked (`3 nbv x 2 nq2`), half the flops of
/// `B^T (D B)` with the zeros of `B` stored. `K_xy = K_yx^T`, and `K_xx`,
/// `K_yy` are copied from their lower triangles, so the local matrix is
/// exactly symmetric. The pressure coupling `-int psi_m g_c(l)` is the GEMM
/// `P G_c^T`.
#[allow(clippy::too_many_arguments)]
fn matrix_kernel(
    k: usize,
    tv: &Tabulation,
    tp: &Tabulation,
    geom: &[f64],
    data: &[f64],
    buf: &mut [f64],
    scratch: &mut [f64],
) {
    let nbv = (k + 1) * (k + 1);
    let nbp = k * k;
    let nv = 2 * nbv;
    let nfull = nv + nbp;
    let nq2 = tv.nq * tv.nq;
    let ncol = 2 * nq2;
    let r3 = 3 * nbv;
    let dq = &data[..6 * nq2];
    let (kmat, f) = buf.split_at_mut(nfull * nfull);
    f.copy_from_slice(&data[data.len() - nfull..]);
    let (rm, rest) = scratch.split_at_mut(r3 * ncol);
    let (kv, rest) = rest.split_at_mut(nbv * r3);
    let (bp, rest) = rest.split_at_mut(nbp * nv);
    let (lm, rest) = rest.split_at_mut(nbv * ncol);
    let pm = &mut rest[..nbp * nq2];
    // L = [G_x | G_y] (column q: the basis gradients at point q) and
    // P = -w psi
    {
        let (lxs, lys) = lm.split_at_mut(nq2 * nbv);
        for q in 0..nq2 {
            let g = &geom[q * GEOM_STRIDE..(q + 1) * GEOM_STRIDE];
            physical_gradients(
                g,
                &tv.dxi[q * nbv..(q + 1) * nbv],
                &tv.deta[q * nbv..(q + 1) * nbv],
                &mut lxs[q * nbv..(q + 1) * nbv],
                &mut lys[q * nbv..(q + 1) * nbv],
            );
            for (pq, &v) in pm[q * nbp..(q + 1) * nbp]
                .iter_mut()
                .zip(&tp.val[q * nbp..(q + 1) * nbp])
            {
                *pq = -g[6] * v;
            }
        }
    }
    let (lm, pm) = (&*lm, &*pm);
    for q in 0..nq2 {
        let d = &dq[6 * q..6 * q + 6];
        let (d00, d01, d02, d11, d12, d22) = (d[0], d[1], d[2], d[3], d[4], d[5]);
        let lx = &lm[q * nbv..(q + 1) * nbv];
        let ly = &lm[(nq2 + q) * nbv..(nq2 + q + 1) * nbv];
        let (lo, hi) = rm.split_at_mut(nq2 * r3);
        let rx = &mut lo[q * r3..(q + 1) * r3];
        let ry = &mut hi[q * r3..(q + 1) * r3];
        let (rx0, rx12) = rx.split_at_mut(nbv);
        let (rx1, rx2) = rx12.split_at_mut(nbv);
        let (ry0, ry12) = ry.split_at_mut(nbv);
        let (ry1, ry2) = ry12.split_at_mut(nbv);
        for l in 0..nbv {
            let (x, y) = (lx[l], ly[l]);
            // xx: g_x (D00 x + D02 y) + g_y (D20 x + D22 y)
            rx0[l] = d00 * x + d02 * y;
            ry0[l] = d02 * x + d22 * y;
            // yx (row y, column x): g_x (D20 x + D22 y) + g_y (D10 x + D12 y)
            rx1[l] = d02 * x + d22 * y;
            ry1[l] = d01 * x + d12 * y;
            // yy: g_x (D21 y + D22 x) + g_y (D11 y + D12 x)
            rx2[l] = d12 * y + d22 * x;
            ry2[l] = d11 * y + d12 * x;
        }
    }
    {
        let lhs = MatRef::from_column_major_slice(lm, nbv, ncol);
        let rhs = MatRef::from_column_major_slice(&*rm, r3, ncol);
        gemm(kv, lhs, rhs.transpose());
    }
    {
        let p = MatRef::from_column_major_slice(pm, nbp, nq2);
        let l = MatRef::from_column_major_slice(lm, nbv, ncol);
        let (bx, by) = bp.split_at_mut(nbp * nbv);
        gemm(bx, p, l.subcols(0, nq2).transpose());
        gemm(by, p, l.subcols(nq2, nq2).transpose());
    }
    // kv column-major nbv x 3 nbv: block b, entry (l, m) at l + nbv (b nbv + m).
    let kb = |b: usize, l: usize, m: usize| kv[l + nbv * (b * nbv + m)];
    for l in 0..nbv {
        let (rx, ry) = ((2 * l) * nfull, (2 * l + 1) * nfull);
        for m in 0..nbv {
            let (xx, yy) = if m <= l {
                (kb(0, l, m), kb(2, l, m))
            } else {
                (kb(0, m, l), kb(2, m, l))
            };
            kmat[rx + 2 * m] = xx;
            kmat[rx + 2 * m + 1] = kb(1, m, l);
            kmat[ry + 2 * m] = kb(1, l, m);
            kmat[ry + 2 * m + 1] = yy;
        }
        for m in 0..nbp {
            let (x, y) = (bp[m + nbp * l], bp[nbp * nbv + m + nbp * l]);
            kmat[rx + nv + m] = x;
            kmat[ry + nv + m] = y;
            let prow = (nv + m) * nfull;
            kmat[prow + 2 * l] = x;
            kmat[prow + 2 * l + 1] = y;
        }
    }
    for m in 0..nbp {
        let prow = (nv + m) * nfull;
        kmat[prow + nv..prow + nfull].fill(0.0);
    }
}

/// Scratch length per matrix-kernel invocation.
fn kernel_scratch_len(k: usize, nq: usize) -> usize {
    let nbv = (k + 1) * (k + 1);
    let nbp = k * k;
    let nq2 = nq * nq;
    3 * nbv * 2 * nq2 + 3 * nbv * nbv + 2 * nbp * nbv + nbv * 2 * nq2 + nbp * nq2
}

/// Elements are processed in this many contiguous groups, each with its own
/// scratch (results do not depend on the grouping).
const N_GROUPS: usize = 8;

/// Relative residual above which a solve is refined (see `solve_refined`).
const REFINE_ABOVE: f64 = 1e-12;

/// `out = A v` for the exactly symmetric `A` stored with both triangles in
/// CSC: `A v = A^T v`, one dot product per column (no scattered writes).
/// One thread: split over rayon it was slower (measured, 2 cores).
fn sym_matvec(cp: &[usize], ri: &[usize], vals: &[f64], v: &[f64], out: &mut [f64]) {
    for (c, oc) in out.iter_mut().enumerate() {
        let (p0, p1) = (cp[c], cp[c + 1]);
        let mut acc = 0.0;
        for (&r, &a) in ri[p0..p1].iter().zip(&vals[p0..p1]) {
            acc += a * v[r];
        }
        *oc = acc;
    }
}

/// Reduce a ring-0 element's full system to the layout of its targets:
/// object velocity DOFs (local nodes with `i = 0`) replaced by the rigid
/// DOFs at the end.
fn reduce_ring0(k: usize, full: &[f64], lever: &[[f64; 2]], out: &mut [f64]) {
    let k1 = k + 1;
    let nbv = k1 * k1;
    let nbp = k * k;
    let nfull = 2 * nbv + nbp;
    let nred = nfull - 2 * k1 + 3;
    let (km, f) = full.split_at(nfull * nfull);
    let (ko, fo) = out.split_at_mut(nred * nred);
    // kept full indices in order
    let mut keep = [0usize; 2 * MAX_NB + MAX_NB];
    let mut nk = 0;
    for l in 0..nbv {
        if l % k1 != 0 {
            keep[nk] = 2 * l;
            keep[nk + 1] = 2 * l + 1;
            nk += 2;
        }
    }
    for m in 0..nbp {
        keep[nk] = 2 * nbv + m;
        nk += 1;
    }
    debug_assert_eq!(nk + 3, nred);
    // object DOFs with their rigid coefficients
    let tcoef = |j: usize, c: usize| -> [f64; 3] {
        [
            if c == 0 { 1.0 } else { 0.0 },
            if c == 1 { 1.0 } else { 0.0 },
            lever[j][c],
        ]
    };
    // K T for the rigid columns, for every full row.
    // kt[row][r] = sum_o K[row][o] T[o][r]
    let mut kt = [[0.0; 3]; 2 * MAX_NB + MAX_NB];
    for (row, ktr) in kt.iter_mut().enumerate().take(nfull) {
        let mut acc = [0.0; 3];
        for j in 0..k1 {
            for c in 0..2 {
                let o = 2 * (j * k1) + c;
                let v = km[row * nfull + o];
                let t = tcoef(j, c);
                for r in 0..3 {
                    acc[r] += v * t[r];
                }
            }
        }
        *ktr = acc;
    }
    for a in 0..nk {
        let ra = keep[a];
        for b in 0..nk {
            ko[a * nred + b] = km[ra * nfull + keep[b]];
        }
        for r in 0..3 {
            ko[a * nred + nk + r] = kt[ra][r];
        }
        fo[a] = f[ra];
    }
    // rigid rows: T^T K
    for r in 0..3 {
        let mut fr = 0.0;
        let mut rowacc = [0.0; 2 * MAX_NB + MAX_NB];
        let mut rr = [0.0; 3];
        for j in 0..k1 {
            for c in 0..2 {
                let o = 2 * (j * k1) + c;
                let t = tcoef(j, c)[r];
                if t == 0.0 {
                    continue;
                }
                for (b, &kb) in keep[..nk].iter().enumerate() {
                    rowacc[b] += t * km[o * nfull + kb];
                }
                for s in 0..3 {
                    rr[s] += t * kt[o][s];
                }
                fr += t * f[o];
            }
        }
        ko[(nk + r) * nred..(nk + r) * nred + nk].copy_from_slice(&rowacc[..nk]);
        for s in 0..3 {
            ko[(nk + r) * nred + nk + s] = rr[s];
        }
        fo[nk + r] = fr;
    }
    // T^T K T is symmetric; make its rounding symmetric too.
    for r in 0..3 {
        for s in 0..r {
            let (i, j) = ((nk + r) * nred + nk + s, (nk + s) * nred + nk + r);
            let v = 0.5 * (ko[i] + ko[j]);
            ko[i] = v;
            ko[j] = v;
        }
    }
}
