//! The coupled step: closure at the quadrature points, the Stokes solve for
//! the velocity and the free object, the explicit D right-hand side, the
//! implicit diffusion solve, and the object's SBDF2 position update.
//!
//! One call of [`Stepper::solve_flow`] computes everything at the current
//! time level `n` (velocity, rigid velocities, forces); [`Stepper::advance`]
//! then moves `D` and the object to level `n + 1`. Nothing allocates after
//! construction.

pub mod checkpoint;
pub mod sbdf2;
mod solver;

pub use solver::{DReuse, SolverParams};

use crate::closure::{ClosureError, ModelClosure};
use crate::geometry::Vec2;
use crate::linalg::extrapolate;
use crate::mesh::Mesh;
use crate::nematic::{
    DOperator, Dips, NODE_LAM1_TOL, NematicParams, POINT_LAM1_TOL, QuadFields, QuadGeometry,
    active_stress, closure_at_quadrature, lam1_of, lam1_range, point_rhs, project_onto_physical,
};
use crate::stokes::{Forcing, ObjectLoads, RigidDof, StokesError, StokesSolver};
use std::time::Instant;

/// Nodes a step projected back onto the physical set
/// ([`SolverParams::node_dip_limit`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeProjections {
    /// Node values projected.
    pub count: u64,
    /// Smallest lam1 before projection (`+inf` if none).
    pub deepest: f64,
}

impl Default for NodeProjections {
    fn default() -> Self {
        Self {
            count: 0,
            deepest: f64::INFINITY,
        }
    }
}

/// Projects every node with `-limit <= lam1 < -1e-12` (below the nodal
/// guard's rounding tolerance [`NODE_LAM1_TOL`]) onto the physical set:
/// `D - I/2` scaled to radius 1/2 (lam1 = 0, the same director). Nodes
/// further below are left for the nodal guard. A bound-preserving step
/// that acts only where the discrete solution leaves the set (each frame's
/// diagnostics count the projected nodes).
pub fn project_nodes(d11: &mut [f64], d12: &mut [f64], limit: f64, stats: &mut NodeProjections) {
    for (a, b) in d11.iter_mut().zip(d12.iter_mut()) {
        let lam1 = lam1_of(*a, *b);
        if lam1 < NODE_LAM1_TOL && lam1 >= -limit {
            (*a, *b) = project_onto_physical(*a, *b);
            stats.count += 1;
            stats.deepest = stats.deepest.min(lam1);
        }
    }
}

/// Why a step failed.
#[derive(Debug, thiserror::Error)]
pub enum StepError {
    /// The closure rejected the D interpolated to a quadrature point (lam1
    /// left [0, 1/2] beyond rounding, or NaN), with where the point is.
    #[error(
        "closure: {error} at the quadrature point (x, y) = ({x:.4}, {y:.4}), {from_object:.2e} from the object's surface and {from_wall:.2e} from the container wall"
    )]
    Closure {
        /// What the closure said.
        error: ClosureError,
        /// Where the point is.
        x: f64,
        /// Where the point is.
        y: f64,
        /// Distance from the object's surface.
        from_object: f64,
        /// Distance from the container wall (along the ray from the
        /// object centre).
        from_wall: f64,
    },
    /// The Stokes solve failed.
    #[error("Stokes: {0}")]
    Stokes(#[from] StokesError),
    /// The D solve failed.
    #[error("{0}")]
    Operator(#[from] crate::nematic::OperatorError),
    /// The object came closer to the wall than allowed.
    #[error(
        "the object reached the wall: gap {gap:.3e} < minimum {min_gap:.3e} at x_o = ({x:.6}, {y:.6})"
    )]
    Contact {
        /// The gap.
        gap: f64,
        /// The minimum allowed.
        min_gap: f64,
        /// Object centre x.
        x: f64,
        /// Object centre y.
        y: f64,
    },
    /// A nodal D left the physical range.
    #[error(
        "lam1 = {lam1:.3e} at the node (x, y) = ({x:.4}, {y:.4}), {from_object:.2e} from the object's surface and {from_wall:.2e} from the container wall, is outside [0, 1/2]: the discrete D left the physical set (a finer mesh where the node is, or a smaller dt)"
    )]
    Unphysical {
        /// The offending lam1.
        lam1: f64,
        /// Where the node is.
        x: f64,
        /// Where the node is.
        y: f64,
        /// Distance from the object's surface.
        from_object: f64,
        /// Distance from the container wall (along the ray from the
        /// object centre).
        from_wall: f64,
    },
    /// A state vector has the wrong length.
    #[error("state {name} has length {got}, expected {want}")]
    Length {
        /// Which array.
        name: &'static str,
        /// Its length.
        got: usize,
        /// Expected.
        want: usize,
    },
}

impl StepError {
    /// How the step failed, as a short name for tables and charts:
    /// `lam1 guard (node)`, `lam1 guard (quadrature point)`, `NaN`,
    /// `closure`, `Stokes solver`, `D solver`, `contact` or `internal`.
    pub fn mode(&self) -> &'static str {
        match self {
            StepError::Closure { error, .. } => match error {
                ClosureError::NonFinite { .. } | ClosureError::NonFiniteValue { .. } => "NaN",
                ClosureError::NegativeLam1 { .. } | ClosureError::Lam1AboveHalf { .. } => {
                    "lam1 guard (quadrature point)"
                }
                _ => "closure",
            },
            StepError::Unphysical { lam1, .. } if lam1.is_nan() => "NaN",
            StepError::Unphysical { .. } => "lam1 guard (node)",
            StepError::Stokes(_) => "Stokes solver",
            StepError::Operator(_) => "D solver",
            StepError::Contact { .. } => "contact",
            StepError::Length { .. } => "internal",
        }
    }
}

/// Physical parameters at one time (ramps already applied).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepParams {
    /// Active stress alpha.
    pub alpha: f64,
    /// Stress coupling beta.
    pub beta: f64,
    /// Steric alignment zeta.
    pub zeta: f64,
    /// Translational diffusion d_T.
    pub d_t: f64,
    /// Rotational diffusion d_R.
    pub d_r: f64,
}

/// The whole time-dependent state: what a checkpoint must hold.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Time of level n.
    pub t: f64,
    /// Step index of level n.
    pub step: u64,
    /// Object centre at level n.
    pub x_o: Vec2,
    /// Object centre at level n - 1 (valid if `has_prev`).
    pub x_o_prev: Vec2,
    /// Object velocity at level n - 1.
    pub u_prev: Vec2,
    /// D11 then D12 at the nodes, level n.
    pub d: Vec<f64>,
    /// D11 then D12 at the nodes, level n - 1.
    pub d_prev: Vec<f64>,
    /// The load vector b at level n - 1.
    pub b_prev: Vec<f64>,
    /// Closure warm starts at the quadrature points.
    pub b_warm: Vec<f64>,
    /// Whether level n - 1 exists (false before the first step).
    pub has_prev: bool,
}

/// What the flow solve at level n produced.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FlowOutput {
    /// Object velocity.
    pub u: Vec2,
    /// Object angular velocity.
    pub omega: f64,
    /// Forces and torques by part.
    pub loads: ObjectLoads,
    /// lam1 range over the nodes.
    pub lam1_min: f64,
    /// lam1 range over the nodes.
    pub lam1_max: f64,
    /// Smallest lam1 of the interpolated D over the quadrature points
    /// (below 0 where it dips between physical nodes).
    pub lam1_min_quadrature: f64,
    /// Quadrature points whose D the closure took at its projection onto
    /// the physical set ([`crate::nematic::Dips::Project`]).
    pub projected_points: u32,
    /// Mean and max Newton iterations of the closure.
    pub newton_mean: f64,
    /// Max Newton iterations.
    pub newton_max: u32,
    /// Relative residual of the Stokes solve.
    pub stokes_residual: f64,
    /// Gap between object and wall.
    pub gap: f64,
}

/// Wall seconds spent in each part of the step, summed since the stepper
/// was made or [`Stepper::reset_timings`] was called. Reading the clock
/// costs ~20 ns per part, nothing next to the parts.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepTimings {
    /// Steps (`advance` calls) timed.
    pub steps: u64,
    /// Bingham closure at every quadrature point and the active stress.
    pub closure: f64,
    /// Stokes: exact geometry at the quadrature points for the new x_o.
    pub stokes_geometry: f64,
    /// Stokes: the element data at the quadrature points (and, when the
    /// step factors, the element matrices, ring-0 reduction and scatter).
    pub stokes_assembly: f64,
    /// Stokes: numeric factorization (the steps that factor).
    pub stokes_factor: f64,
    /// Stokes: GMRES with the matrix-free operator and the older
    /// factorization, or the triangular solves and refinement after a new
    /// one; loads and post-processing.
    pub stokes_solve: f64,
    /// D: velocity and its gradient at the quadrature points, the explicit
    /// right-hand side and its load vector.
    pub explicit: f64,
    /// D: geometry at level n + 1.
    pub d_geometry: f64,
    /// D: mass and stiffness assembly at level n + 1.
    pub d_assembly: f64,
    /// D: numeric Cholesky factorization of `c M + d_T K`.
    pub d_factor: f64,
    /// D: SBDF2 right-hand side and the two solves.
    pub d_solve: f64,
    /// Stokes solves that factored (the others reused an older
    /// factorization with GMRES); a count, not seconds.
    pub stokes_refactors: f64,
    /// GMRES iterations of the Stokes solves; a count, not seconds.
    pub gmres_iterations: f64,
    /// PCG iterations of the D solves (zero on the steps that factor); a
    /// count, not seconds.
    pub d_iterations: f64,
    /// D solves that factored; a count, not seconds.
    pub d_refactors: f64,
}

impl StepTimings {
    /// Every part divided by the number of steps: seconds per step.
    pub fn per_step(&self) -> StepTimings {
        let f = 1.0 / self.steps.max(1) as f64;
        StepTimings {
            steps: 1,
            closure: self.closure * f,
            stokes_geometry: self.stokes_geometry * f,
            stokes_assembly: self.stokes_assembly * f,
            stokes_factor: self.stokes_factor * f,
            stokes_solve: self.stokes_solve * f,
            explicit: self.explicit * f,
            d_geometry: self.d_geometry * f,
            d_assembly: self.d_assembly * f,
            d_factor: self.d_factor * f,
            d_solve: self.d_solve * f,
            stokes_refactors: self.stokes_refactors * f,
            gmres_iterations: self.gmres_iterations * f,
            d_iterations: self.d_iterations * f,
            d_refactors: self.d_refactors * f,
        }
    }

    /// Sum of every part (seconds; not the counts).
    pub fn total(&self) -> f64 {
        self.closure
            + self.stokes_geometry
            + self.stokes_assembly
            + self.stokes_factor
            + self.stokes_solve
            + self.explicit
            + self.d_geometry
            + self.d_assembly
            + self.d_factor
            + self.d_solve
    }
}

/// Seconds since `t0`, resetting `t0` to now.
fn lap(t0: &mut Instant) -> f64 {
    let now = Instant::now();
    let s = now.duration_since(*t0).as_secs_f64();
    *t0 = now;
    s
}

/// The coupled solver. See the module docs.
pub struct Stepper {
    mesh: Mesh,
    closure: ModelClosure,
    /// The Stokes solver (exposed for its velocity and pressure).
    pub stokes: StokesSolver,
    op: DOperator,
    geom: QuadGeometry,
    geom_next: QuadGeometry,
    fields: QuadFields,
    sigma: Vec<f64>,
    uq: Vec<f64>,
    gradq: Vec<f64>,
    f: Vec<f64>,
    b_now: Vec<f64>,
    rhs: Vec<f64>,
    /// `M`'s argument of the BDF right-hand side, both components.
    comb: Vec<f64>,
    scratch: Vec<f64>,
    /// The state at level n.
    pub state: State,
    flow: Option<FlowOutput>,
    dt: f64,
    min_gap: f64,
    dips: Dips,
    node_dip_limit: f64,
    /// Nodes projected back onto the physical set, and the smallest lam1
    /// before projection, since the last [`Stepper::take_node_projections`].
    node_projections: NodeProjections,
    timings: StepTimings,
    /// What the Stokes preconditioner was factored from.
    pre: PreconditionerSource,
    /// A restored checkpoint's flow solution for the current level.
    pending: Option<StokesMemory>,
    /// What the held Cholesky factorization of the D system was factored
    /// from, and its age in solves (`None`: the next D solve factors).
    d_pre: Option<DPreconditioner>,
    /// Reuse of an older D factorization by PCG (`None`: factor every step).
    d_reuse: Option<DReuse>,
    /// The PCG guess and solution of the D system, both components.
    d_guess: Vec<f64>,
    /// D at level n - 2, for the PCG's quadratic start; solver memory, not
    /// part of the SBDF2 state.
    d_older: OlderLevel,
    /// The closure's `b` one level before the state's `b_warm`, for the
    /// linear extrapolation that warm-starts the closure.
    b_older: OlderLevel,
    /// `M comb` on the new mesh, both components.
    mcomb: Vec<f64>,
}

/// A vector of solver memory one level older than the state's (the starts
/// of the D PCG and the closure extrapolate from it), valid once that level
/// exists; checkpoints keep it so a resumed run starts exactly the same.
#[derive(Debug, Clone)]
struct OlderLevel {
    values: Vec<f64>,
    valid: bool,
}

impl OlderLevel {
    fn new(n: usize) -> Self {
        Self {
            values: vec![0.0; n],
            valid: false,
        }
    }

    fn get(&self) -> Option<&[f64]> {
        self.valid.then_some(&self.values[..])
    }

    /// Takes `v` (a checkpoint's `name`), valid if the level exists.
    fn restore(&mut self, name: &'static str, v: &[f64], valid: bool) -> Result<(), StepError> {
        if v.len() != self.values.len() {
            return Err(StepError::Length {
                name,
                got: v.len(),
                want: self.values.len(),
            });
        }
        self.values.copy_from_slice(v);
        self.valid = valid;
        Ok(())
    }
}

/// The input of the D system's preconditioning factorization: the object
/// centre of its mesh, `c` and `d` of `c M + d K`, and how many solves it
/// has preconditioned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DPreconditioner {
    /// Object centre of the factored mesh.
    pub x_o: Vec2,
    /// The mass coefficient (`1.5 / dt` in SBDF2, `1 / dt` at the start).
    pub c: f64,
    /// The diffusion coefficient `d_T`.
    pub d: f64,
    /// Solves since the factorization.
    pub age: u64,
}

/// The input of the Stokes matrix the preconditioning factorization was
/// built from: assembling it again gives the same factorization bit for bit.
#[derive(Debug, Clone, PartialEq)]
pub struct PreconditionerSource {
    /// `S` at the quadrature points.
    pub s: Vec<f64>,
    /// Object centre.
    pub x_o: Vec2,
    /// beta.
    pub beta: f64,
}

/// What a checkpoint keeps of the Stokes solver so a resumed run solves
/// exactly as the uninterrupted one: the last solution (the flow at the
/// checkpoint's level and the next GMRES start) and the preconditioner.
#[derive(Debug, Clone, PartialEq)]
pub struct StokesMemory {
    /// The last solution (velocity, rigid, pressure unknowns).
    pub solution: Vec<f64>,
    /// The one before it, if any.
    pub previous: Option<Vec<f64>>,
    /// The one before that, if any.
    pub older: Option<Vec<f64>>,
    /// Its relative residual.
    pub residual: f64,
    /// Its GMRES iterations.
    pub iterations: usize,
    /// The preconditioner and its age in solves, if one is held.
    pub preconditioner: Option<(PreconditionerSource, u64)>,
}

impl std::fmt::Debug for Stepper {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Stepper")
            .field("t", &self.state.t)
            .field("step", &self.state.step)
            .field("x_o", &self.state.x_o)
            .finish()
    }
}

impl Stepper {
    /// Sets up the solver on `mesh` at object centre `x_o` with nodal `D`
    /// (`d = [D11 | D12]`), time step `dt`, the rigid DOFs, the smallest
    /// gap to the wall a step may leave, and the solver settings.
    pub fn new(
        mesh: Mesh,
        x_o: Vec2,
        d: Vec<f64>,
        dt: f64,
        rigid: [RigidDof; 3],
        min_gap: f64,
        solver: &SolverParams,
    ) -> Result<Self, StepError> {
        let nq = mesh.k + 3;
        let mut stokes = StokesSolver::new(mesh.clone(), Some(nq), x_o)?;
        stokes.set_rigid(rigid);
        stokes.set_reuse(solver.stokes_reuse);
        stokes.set_factorization(solver.stokes_factorization);
        let op = DOperator::with_factorization(&mesh, nq, solver.d_factorization)?;
        let n = op.n();
        if d.len() != 2 * n {
            return Err(StepError::Length {
                name: "d",
                got: d.len(),
                want: 2 * n,
            });
        }
        let nqt = mesh.n_elements() * nq * nq;
        let mut geom = QuadGeometry::new(&mesh, nq);
        geom.update(&mesh, x_o);
        let geom_next = geom.clone();
        let n_el = mesh.n_elements();
        let nb = op.tab.nb();
        Ok(Self {
            closure: ModelClosure::of(solver.model, solver.closure),
            stokes,
            op,
            geom,
            geom_next,
            fields: QuadFields::new(nqt, 1.0),
            sigma: vec![0.0; 3 * nqt],
            uq: vec![0.0; 2 * nqt],
            gradq: vec![0.0; 4 * nqt],
            f: vec![0.0; 2 * nqt],
            b_now: vec![0.0; 2 * n],
            rhs: vec![0.0; 2 * n],
            comb: vec![0.0; 2 * n],
            scratch: vec![0.0; n_el * 2 * nb],
            state: State {
                t: 0.0,
                step: 0,
                x_o,
                x_o_prev: x_o,
                u_prev: [0.0; 2],
                d_prev: d.clone(),
                d,
                b_prev: vec![0.0; 2 * n],
                b_warm: vec![1.0; nqt],
                has_prev: false,
            },
            flow: None,
            dt,
            min_gap,
            dips: solver.dips,
            node_dip_limit: solver.node_dip_limit,
            node_projections: NodeProjections::default(),
            timings: StepTimings::default(),
            pre: PreconditionerSource {
                s: vec![0.0; 5 * nqt],
                x_o,
                beta: 0.0,
            },
            pending: None,
            d_pre: None,
            d_reuse: solver.d_reuse,
            d_guess: vec![0.0; 2 * n],
            d_older: OlderLevel::new(2 * n),
            b_older: OlderLevel::new(nqt),
            mcomb: vec![0.0; 2 * n],
            mesh,
        })
    }

    /// The mesh.
    pub fn mesh(&self) -> &Mesh {
        &self.mesh
    }

    /// Distances of the point `(x, y)` from the object's surface and from
    /// the wall (along the ray from the object centre), for error messages.
    fn distances(&self, x: f64, y: f64) -> (f64, f64) {
        let x_o = self.state.x_o;
        let (dx, dy) = (x - x_o[0], y - x_o[1]);
        let rho = dx.hypot(dy);
        let wall = self.mesh.container.ray_distance(x_o, [dx / rho, dy / rho]);
        (rho - self.mesh.radius, wall - rho)
    }

    /// The node projections since the last call, and resets them.
    pub fn take_node_projections(&mut self) -> NodeProjections {
        std::mem::take(&mut self.node_projections)
    }

    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.op.n()
    }

    /// Time step.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Where the wall time of the steps went (see [`StepTimings`]).
    pub fn timings(&self) -> StepTimings {
        self.timings
    }

    /// Starts the timings from zero.
    pub fn reset_timings(&mut self) {
        self.timings = StepTimings::default();
    }

    /// Replaces the state (resume from a checkpoint).
    pub fn set_state(&mut self, state: State) -> Result<(), StepError> {
        let n = self.op.n();
        let nqt = self.fields.b.len();
        for (name, got, want) in [
            ("d", state.d.len(), 2 * n),
            ("d_prev", state.d_prev.len(), 2 * n),
            ("b_prev", state.b_prev.len(), 2 * n),
            ("b_warm", state.b_warm.len(), nqt),
        ] {
            if got != want {
                return Err(StepError::Length { name, got, want });
            }
        }
        self.geom.update(&self.mesh, state.x_o);
        self.state = state;
        self.flow = None;
        self.pending = None;
        // without a restored memory the next solves factor afresh
        self.stokes.forget_memory();
        self.d_pre = None;
        self.d_older.valid = false;
        self.b_older.valid = false;
        Ok(())
    }

    /// What a checkpoint at the current level keeps of the Stokes solver
    /// (`None` before the first flow solve).
    pub fn stokes_memory(&self) -> Option<StokesMemory> {
        self.flow?;
        Some(StokesMemory {
            solution: self.stokes.solution().to_vec(),
            previous: self.stokes.previous_solution().map(<[f64]>::to_vec),
            older: self.stokes.older_solution().map(<[f64]>::to_vec),
            residual: self.stokes.relative_residual(),
            iterations: self.stokes.last_iterations(),
            preconditioner: self
                .stokes
                .preconditioner_age()
                .map(|age| (self.pre.clone(), age)),
        })
    }

    /// Restores the Stokes memory of a checkpoint (after
    /// [`Stepper::set_state`]): factors the preconditioner again from its
    /// source, and makes the next flow solve take the saved solution.
    pub fn restore_stokes_memory(&mut self, m: StokesMemory) -> Result<(), StepError> {
        if m.solution.len() != self.stokes.n_dofs() {
            return Err(StepError::Length {
                name: "stokes solution",
                got: m.solution.len(),
                want: self.stokes.n_dofs(),
            });
        }
        if let Some((src, age)) = &m.preconditioner {
            if src.s.len() != self.pre.s.len() {
                return Err(StepError::Length {
                    name: "preconditioner S",
                    got: src.s.len(),
                    want: self.pre.s.len(),
                });
            }
            self.stokes.set_position(src.x_o)?;
            self.stokes.assemble(&Forcing {
                beta: src.beta,
                s: Some(&src.s),
                sigma_f: None,
                body: None,
            })?;
            self.stokes.adopt_preconditioner(*age)?;
            self.pre = src.clone();
        }
        self.pending = Some(m);
        Ok(())
    }

    /// Solves for the flow at level n (closure, Stokes); idempotent until
    /// [`Stepper::advance`].
    pub fn solve_flow(&mut self, p: &StepParams) -> Result<FlowOutput, StepError> {
        if let Some(f) = self.flow {
            return Ok(f);
        }
        let n = self.op.n();
        let (d11, d12) = self.state.d.split_at(n);
        let (lam1_min, lam1_max) = lam1_range(d11, d12);
        if lam1_min.is_nan() || lam1_min < NODE_LAM1_TOL || !lam1_max.is_finite() {
            // the worst node (NaN first), for the message
            let lam = |g: usize| lam1_of(d11[g], d12[g]);
            let g = (0..n)
                .min_by(|&a, &b| {
                    let (la, lb) = (lam(a), lam(b));
                    lb.is_nan().cmp(&la.is_nan()).then(la.total_cmp(&lb))
                })
                .unwrap_or(0);
            // (allocates, on the way out of the run only)
            let x_o = self.state.x_o;
            let (xs, ys) = self.mesh.node_positions(x_o);
            let (x, y) = (xs[g], ys[g]);
            let (from_object, from_wall) = self.distances(x, y);
            return Err(StepError::Unphysical {
                lam1: lam(g),
                x,
                y,
                from_object,
                from_wall,
            });
        }
        let mut t0 = Instant::now();
        // Warm start: b extrapolated linearly from the last two levels
        // (2 b^(n-1) - b^(n-2)), so Halley's first step is already below its
        // tolerance at most points; a start that is not positive and finite
        // falls back to the cold guess inside the closure.
        match self.b_older.get() {
            Some(older) => extrapolate(&mut self.fields.b, &[&self.state.b_warm, older]),
            None => extrapolate(&mut self.fields.b, &[&self.state.b_warm]),
        }
        closure_at_quadrature(
            &self.closure,
            &self.op.tab,
            &self.geom.records,
            &self.op.elements,
            d11,
            d12,
            self.dips,
            &mut self.fields,
        )
        .map_err(|f| {
            let (from_object, from_wall) = self.distances(f.x, f.y);
            StepError::Closure {
                error: f.error,
                x: f.x,
                y: f.y,
                from_object,
                from_wall,
            }
        })?;
        active_stress(&self.fields, p.alpha, p.beta, p.zeta, &mut self.sigma);
        self.timings.closure += lap(&mut t0);
        // The stepper's geometry at level n is the one Stokes needs (same
        // x_o, same Gauss points): copy it rather than evaluate it again.
        self.stokes
            .set_position_with_geometry(self.state.x_o, &self.geom.records)?;
        self.timings.stokes_geometry += lap(&mut t0);
        self.stokes.assemble(&Forcing {
            beta: p.beta,
            s: Some(&self.fields.s),
            sigma_f: Some(&self.sigma),
            body: None,
        })?;
        self.timings.stokes_assembly += lap(&mut t0);
        if let Some(m) = self.pending.take() {
            // the flow of a restored checkpoint: its solution, not a new one
            self.stokes.accept_solution(
                &m.solution,
                m.previous.as_deref(),
                m.older.as_deref(),
                m.residual,
                m.iterations,
            )?;
        } else {
            self.stokes.solve()?;
            if self.stokes.refactored() {
                self.timings.stokes_refactors += 1.0;
                self.pre.s.copy_from_slice(&self.fields.s);
                self.pre.x_o = self.state.x_o;
                self.pre.beta = p.beta;
            }
        }
        let total = lap(&mut t0);
        let fs = self.stokes.factor_seconds().min(total);
        self.timings.stokes_factor += fs;
        self.timings.stokes_solve += total - fs;
        self.timings.gmres_iterations += self.stokes.last_iterations() as f64;
        let [ux, uy, omega] = self.stokes.rigid_velocity();
        let iters = &self.fields.iters;
        let lq = &self.fields.lam1;
        let lam1_min_quadrature = lq.iter().copied().fold(f64::INFINITY, f64::min);
        let projected_points = if self.dips == Dips::Project {
            lq.iter().filter(|&&l| l < POINT_LAM1_TOL).count() as u32
        } else {
            0
        };
        let out = FlowOutput {
            u: [ux, uy],
            omega,
            loads: self.stokes.loads(),
            lam1_min,
            lam1_max,
            lam1_min_quadrature,
            projected_points,
            newton_mean: iters.iter().map(|&i| i as f64).sum::<f64>() / iters.len() as f64,
            newton_max: iters.iter().copied().max().unwrap_or(0),
            stokes_residual: self.stokes.relative_residual(),
            gap: self.mesh.container.gap(self.state.x_o, self.mesh.radius),
        };
        self.flow = Some(out);
        Ok(out)
    }

    /// Advances D and the object from level n to n + 1 (calls
    /// [`Stepper::solve_flow`] first if needed). `p_next` supplies d_T at
    /// the new level (ramps).
    pub fn advance(&mut self, p: &StepParams, d_t_next: f64) -> Result<(), StepError> {
        let flow = self.solve_flow(p)?;
        let nqt = self.fields.b.len();
        // explicit right-hand side at level n
        let mut t0 = Instant::now();
        self.stokes
            .fields_at_quadrature(Some(&mut self.uq), None, Some(&mut self.gradq));
        let np = NematicParams {
            zeta: p.zeta,
            d_r: p.d_r,
        };
        let fl = &self.fields;
        for q in 0..nqt {
            let w = self.geom.mesh_velocity(q, flow.u);
            let a = [self.uq[2 * q] - w[0], self.uq[2 * q + 1] - w[1]];
            let r = point_rhs(
                fl.d[2 * q],
                fl.d[2 * q + 1],
                &fl.grad_d[4 * q..4 * q + 4],
                a,
                &self.gradq[4 * q..4 * q + 4],
                &fl.s[5 * q..5 * q + 5],
                fl.dd_minus_sd[2 * q],
                fl.dd_minus_sd[2 * q + 1],
                &np,
            );
            self.f[2 * q] = r[0];
            self.f[2 * q + 1] = r[1];
        }
        self.op
            .load_vector(&self.geom, &self.f, &mut self.scratch, &mut self.b_now);
        self.timings.explicit += lap(&mut t0);

        // object position at level n + 1 (SBDF2, BDF1 start)
        let dt = self.dt;
        let st = &self.state;
        let hp = st.has_prev;
        let x_next = [0, 1]
            .map(|c| sbdf2::position(st.x_o[c], st.x_o_prev[c], flow.u[c], st.u_prev[c], dt, hp));
        let gap = self.mesh.container.gap(x_next, self.mesh.radius);
        if gap.is_nan() || gap < self.min_gap {
            return Err(StepError::Contact {
                gap,
                min_gap: self.min_gap,
                x: x_next[0],
                y: x_next[1],
            });
        }

        // implicit diffusion on the mesh at level n + 1
        self.geom_next.update(&self.mesh, x_next);
        self.timings.d_geometry += lap(&mut t0);
        // rhs = M^(n+1) (2 D^n - D^(n-1) / 2) / dt + 2 b^n - b^(n-1)
        // (BDF1 start: M^(n+1) D^n / dt + b^n): here the explicit part and
        // `comb`, the argument of M^(n+1).
        let c0 = sbdf2::mass_coefficient(hp);
        for (((c, &dn), &dp), (r, (&bn, &bp))) in self
            .comb
            .iter_mut()
            .zip(&st.d)
            .zip(&st.d_prev)
            .zip(self.rhs.iter_mut().zip(self.b_now.iter().zip(&st.b_prev)))
        {
            *c = sbdf2::mass_argument(dn, dp, dt, hp);
            *r = sbdf2::extrapolated(bn, bp, hp);
        }
        self.solve_d(x_next, c0 / dt, d_t_next, &mut t0)?;
        self.timings.steps += 1;

        // shift levels
        let st = &mut self.state;
        std::mem::swap(&mut self.d_older.values, &mut st.d_prev);
        self.d_older.valid = st.has_prev;
        std::mem::swap(&mut st.d_prev, &mut st.d);
        st.d.copy_from_slice(&self.rhs);
        if self.node_dip_limit > 0.0 {
            let (d11, d12) = st.d.split_at_mut(self.op.n());
            project_nodes(d11, d12, self.node_dip_limit, &mut self.node_projections);
        }
        std::mem::swap(&mut st.b_prev, &mut self.b_now);
        st.x_o_prev = st.x_o;
        st.x_o = x_next;
        st.u_prev = flow.u;
        std::mem::swap(&mut self.b_older.values, &mut st.b_warm);
        self.b_older.valid = st.has_prev;
        st.b_warm.copy_from_slice(&self.fields.b);
        st.has_prev = true;
        st.step += 1;
        st.t = st.step as f64 * dt;
        std::mem::swap(&mut self.geom, &mut self.geom_next);
        self.flow = None;
        Ok(())
    }

    /// Solves the D system of the step into `self.rhs` (its explicit part
    /// on entry), with `comb` the argument of the mass matrix: by PCG
    /// preconditioned with the held factorization when that may be reused
    /// and converges, otherwise assembling and factoring on the new mesh.
    fn solve_d(&mut self, x_next: Vec2, c: f64, d: f64, t0: &mut Instant) -> Result<(), StepError> {
        let reuse = self
            .d_reuse
            .filter(|r| matches!(self.d_pre, Some(p) if p.age < r.max_age && p.c == c));
        if let Some(r) = reuse {
            // rhs += M^(n+1) comb, without the matrix
            let (mc, guess) = (&mut self.mcomb, &mut self.d_guess);
            self.op.apply_two(&self.geom_next, 1.0, 0.0, &self.comb, mc);
            for (r, &m) in self.rhs.iter_mut().zip(mc.iter()) {
                *r += m;
            }
            // guess: the extrapolation 3 (D^n - D^(n-1)) + D^(n-2) (or
            // 2 D^n - D^(n-1), or D^n). Quadratic instead of linear took
            // PCG from 2.92 to 2.34 iterations per step (`activenem bench step`).
            let st = &self.state;
            match (st.has_prev, self.d_older.get()) {
                (true, Some(older)) => extrapolate(guess, &[&st.d, &st.d_prev, older]),
                (true, None) => extrapolate(guess, &[&st.d, &st.d_prev]),
                (false, _) => extrapolate(guess, &[&st.d]),
            }
            let done = self.op.solve_two_pcg(
                &self.geom_next,
                c,
                d,
                &self.rhs,
                guess,
                r.tol,
                r.max_iterations,
            )?;
            if let Some(its) = done {
                self.timings.d_iterations += its as f64;
                self.rhs.copy_from_slice(&self.d_guess);
                if let Some(p) = &mut self.d_pre {
                    p.age += 1;
                }
                self.timings.d_solve += lap(t0);
                return Ok(());
            }
            // not converged: factor on the new mesh (the rhs is complete)
            self.timings.d_solve += lap(t0);
            self.op.assemble(&self.geom_next);
            self.timings.d_assembly += lap(t0);
        } else {
            self.op.assemble(&self.geom_next);
            self.timings.d_assembly += lap(t0);
            self.op.mass_mul_add_two(&self.comb, &mut self.rhs);
            self.timings.d_solve += lap(t0);
        }
        self.op.factor(c, d)?;
        self.timings.d_refactors += 1.0;
        self.d_pre = Some(DPreconditioner {
            x_o: x_next,
            c,
            d,
            age: 0,
        });
        self.timings.d_factor += lap(t0);
        self.op.solve_two(&mut self.rhs)?;
        self.timings.d_solve += lap(t0);
        Ok(())
    }

    /// D at level n - 2, the third level of the D PCG's start (for a
    /// checkpoint; `None` before the third level).
    pub fn d_older(&self) -> Option<&[f64]> {
        self.d_older.get()
    }

    /// Restores level n - 2 of D from a checkpoint (after
    /// [`Stepper::set_state`]), so the resumed run starts its PCG exactly as
    /// the uninterrupted one.
    pub fn restore_d_older(&mut self, d_older: &[f64]) -> Result<(), StepError> {
        self.d_older
            .restore("d_older", d_older, self.state.has_prev)
    }

    /// The closure's `b` one level before the state's `b_warm`, the second
    /// level of the closure's warm start (for a checkpoint; `None` before it
    /// exists).
    pub fn b_older(&self) -> Option<&[f64]> {
        self.b_older.get()
    }

    /// Restores [`Stepper::b_older`] from a checkpoint (after
    /// [`Stepper::set_state`]), so the resumed run warm-starts its closure
    /// exactly as the uninterrupted one.
    pub fn restore_b_older(&mut self, b_older: &[f64]) -> Result<(), StepError> {
        self.b_older
            .restore("b_older", b_older, self.state.has_prev)
    }

    /// What the D system's held factorization was factored from (for a
    /// checkpoint; `None` when none is held).
    pub fn d_preconditioner(&self) -> Option<DPreconditioner> {
        self.d_pre
    }

    /// Factors the D system's preconditioner again from a checkpoint's
    /// record (after [`Stepper::set_state`]), so the resumed run solves
    /// exactly as the uninterrupted one.
    pub fn restore_d_preconditioner(&mut self, p: DPreconditioner) -> Result<(), StepError> {
        self.geom_next.update(&self.mesh, p.x_o);
        self.op.assemble(&self.geom_next);
        self.op.factor(p.c, p.d)?;
        self.d_pre = Some(p);
        Ok(())
    }

    /// Sets the D system's reuse of older factorizations (`None`: factor
    /// every step).
    pub fn set_d_reuse(&mut self, reuse: Option<DReuse>) {
        self.d_reuse = reuse;
        if reuse.is_none() {
            self.d_pre = None;
        }
    }
}
