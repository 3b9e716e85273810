//! A `Simulation`: the coupled stepper, a clock, stop criteria and
//! pluggable writers, each on its own [`Schedule`] (after Oceananigans'
//! `Simulation` and output writers).
//!
//! Schedules are counted in steps (`round(interval / dt)`), so outputs fall
//! on exact step indices and a resumed run writes exactly what an
//! uninterrupted one would. Within step `n` the order is: solve the flow at
//! level `n`; write the frame, object state and diagnostics due at `n`; write
//! the checkpoint due at `n` (the state at level `n`); check the stop
//! criteria; advance to `n + 1`.

pub mod bench;
mod start;
mod writers;

pub use start::recorded_start;
pub use writers::{McapWriter, MemoryWriter, Observer, Recorded, Schedule, Writer, run_config};

use crate::geometry::Vec2;
use crate::mesh::Mesh;
use crate::nematic::{InitialField, RecordedD, initial_d, transfer_d};
use crate::step::checkpoint::Checkpointed;
use crate::step::{FlowOutput, SolverParams, StepError, StepParams, Stepper};
use crate::stokes::RigidDof;
use activenem_schemas::field::FieldView;
use activenem_schemas::mesh::MeshTopology;
use activenem_schemas::proto;
use activenem_schemas::scenario::{Dof, Field, InitialState, Scenario};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Why a simulation ended abnormally.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The scenario cannot be set up (mesh, solver).
    #[error("setting up the run: {0}")]
    Setup(String),
    /// A step failed (guard tripped): the recording is closed and readable
    /// up to this point.
    #[error("at t = {t:.4} (step {step}): {error}")]
    Step {
        /// Time of the failed step.
        t: f64,
        /// Step index.
        step: u64,
        /// What failed (in the message, not also chained as the source, so
        /// it is printed once).
        error: StepError,
    },
    /// A writer failed.
    #[error("writing output: {0}")]
    Write(String),
    /// A checkpoint does not fit this scenario.
    #[error("checkpoint: {0}")]
    Checkpoint(String),
}

impl SimError {
    /// How the run failed, as a short name ([`StepError::mode`] for a
    /// failed step; `setup`, `output` or `checkpoint` otherwise).
    pub fn mode(&self) -> &'static str {
        match self {
            SimError::Setup(_) => "setup",
            SimError::Step { error, .. } => error.mode(),
            SimError::Write(_) => "output",
            SimError::Checkpoint(_) => "checkpoint",
        }
    }

    /// The simulated time of a failed step.
    pub fn t(&self) -> Option<f64> {
        match self {
            SimError::Step { t, .. } => Some(*t),
            _ => None,
        }
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    /// Reached `run.t_end`.
    EndTime,
    /// The object settled (`run.stop.settle_speed` over `settle_window`).
    Settled,
    /// The wall-clock limit was reached.
    WallTime,
    /// Interrupted (Ctrl-C); a checkpoint was written.
    Interrupted,
}

/// Progress reported after every step.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    /// Simulated time.
    pub t: f64,
    /// Final simulated time.
    pub t_end: f64,
    /// Steps taken so far in this process.
    pub steps: u64,
    /// Wall seconds so far.
    pub wall: f64,
    /// The latest flow output.
    pub flow: FlowOutput,
}

/// The coupled solver with its clock, schedules and writers.
pub struct Simulation {
    /// The scenario being run.
    pub scenario: Scenario,
    /// The coupled stepper.
    pub stepper: Stepper,
    writers: Vec<Box<dyn Writer>>,
    end_step: u64,
    interrupt: Arc<AtomicBool>,
    record_u: bool,
    record_p: bool,
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("scenario", &self.scenario.name)
            .field("stepper", &self.stepper)
            .finish()
    }
}

/// The mesh a scenario asks for.
pub fn mesh_of(s: &Scenario) -> Result<Mesh, SimError> {
    let d = &s.discretisation;
    Mesh::new(
        s.container(),
        s.geometry.object_radius,
        d.k as usize,
        d.n_theta as usize,
        d.n_r as usize,
        d.grading,
    )
    .and_then(|m| m.with_ray_clustering(d.ray_clustering))
    .and_then(|m| m.with_contact_clustering(d.contact_clustering))
    .map_err(|e| SimError::Setup(e.to_string()))
}

/// The physical parameters at time `t` (ramps applied).
pub fn params_at(s: &Scenario, t: f64) -> StepParams {
    let at = s.physics.at(t);
    StepParams {
        alpha: at.alpha,
        beta: s.physics.beta,
        zeta: at.zeta,
        d_t: at.d_t,
        d_r: s.physics.d_r,
    }
}

/// The stepper's field at its current level, borrowed.
fn probe_of(stepper: &Stepper) -> FieldView<'_> {
    let n = stepper.n_nodes();
    let (x, y) = stepper.stokes.node_positions();
    let st = &stepper.state;
    FieldView {
        t: st.t,
        step: st.step,
        x_o: (st.x_o[0], st.x_o[1]),
        x,
        y,
        d11: &st.d[..n],
        d12: &st.d[n..2 * n],
    }
}

impl Simulation {
    /// Sets up a run of `scenario` from the pattern of `initial.state`
    /// (refused when `initial.from` is set: see
    /// [`Simulation::from_scenario`]).
    pub fn new(scenario: Scenario) -> Result<Self, SimError> {
        if !scenario.initial.from.is_empty() {
            return Err(SimError::Setup(format!(
                "initial.from = {}: a recorded start (Simulation::from_scenario or new_from)",
                scenario.initial.from
            )));
        }
        let mesh = mesh_of(&scenario)?;
        let x_o = scenario.geometry.object_centre;
        let (x, y) = mesh.node_positions(x_o);
        let n = x.len();
        let mut d = vec![0.0; 2 * n];
        let (d11, d12) = d.split_at_mut(n);
        let i = &scenario.initial;
        let field = match i.state {
            InitialState::Uniform => InitialField::Uniform(i.angle),
            InitialState::Radial => InitialField::Radial,
            InitialState::Circumferential => InitialField::Circumferential,
            InitialState::PlusHalf => InitialField::PlusHalf,
            InitialState::MinusHalf => InitialField::MinusHalf,
            InitialState::Random => InitialField::Random(i.seed),
        };
        initial_d(
            field,
            i.lam1,
            i.noise,
            i.seed,
            &x,
            &y,
            x_o,
            scenario.geometry.object_radius,
            d11,
            d12,
        );
        Self::with_state(scenario, mesh, x_o, d)
    }

    /// Sets up a run of `scenario` from a recorded D (`initial.from`):
    /// `geometry.object_centre` becomes the recording's, and D is carried
    /// onto this run's mesh ([`transfer_d`]: copied on the same mesh,
    /// interpolated otherwise). Also returns how many interpolated values
    /// were projected onto the physical set.
    pub fn new_from(mut scenario: Scenario, source: &RecordedD) -> Result<(Self, usize), SimError> {
        scenario.geometry.object_centre = source.x_o;
        let mesh = mesh_of(&scenario)?;
        if mesh.container != source.mesh.container || mesh.radius != source.mesh.radius {
            return Err(SimError::Setup(format!(
                "initial.from: the recording's container {:?} with an object of radius {} is not \
                 this scenario's {:?} with radius {}",
                source.mesh.container, source.mesh.radius, mesh.container, mesh.radius
            )));
        }
        let n = mesh.n_nodes();
        let mut d = vec![0.0; 2 * n];
        let (d11, d12) = d.split_at_mut(n);
        let projected = transfer_d(source, &mesh, d11, d12)
            .map_err(|e| SimError::Setup(format!("initial.from: {e}")))?;
        let x_o = source.x_o;
        Ok((Self::with_state(scenario, mesh, x_o, d)?, projected))
    }

    /// A run of `scenario` on `mesh` from object centre `x_o` and nodal D
    /// `d` (`D11` then `D12`).
    fn with_state(
        scenario: Scenario,
        mesh: Mesh,
        x_o: Vec2,
        d: Vec<f64>,
    ) -> Result<Self, SimError> {
        let rigid = scenario.object.dofs().map(|dof| match dof {
            Dof::Free => RigidDof::Free,
            Dof::Prescribed(v) => RigidDof::Prescribed(v),
        });
        let dt = scenario.discretisation.dt;
        let solver = SolverParams {
            model: scenario.physics.closure,
            ..SolverParams::from(&scenario.discretisation.solver)
        };
        let stepper = Stepper::new(mesh, x_o, d, dt, rigid, scenario.run.stop.min_gap, &solver)
            .map_err(|e| SimError::Setup(e.to_string()))?;
        let r = &scenario.run;
        Ok(Self {
            end_step: writers::steps_of(r.t_end, dt),
            record_u: scenario.output.fields.contains(&Field::U),
            record_p: scenario.output.fields.contains(&Field::P),
            scenario,
            stepper,
            writers: Vec::new(),
            interrupt: Arc::new(AtomicBool::new(false)),
        })
    }

    /// The topology of the run's mesh, as recorded on `/mesh/topology`
    /// (the numbering of `activenem_ground::ogrid`).
    pub fn topology(&self) -> MeshTopology {
        let m = self.stepper.mesh();
        MeshTopology::o_grid(m.k as u32, m.n_theta as u32, m.n_r as u32)
    }

    /// Adds a writer; it receives the records its [`Writer::schedule`]
    /// asks for.
    pub fn add_writer(&mut self, w: Box<dyn Writer>) {
        self.writers.push(w);
    }

    /// A flag that, once set (e.g. by a Ctrl-C handler), ends the run after
    /// the current step with a checkpoint.
    pub fn interrupt_flag(&self) -> Arc<AtomicBool> {
        self.interrupt.clone()
    }

    /// Polls `flag` (for instance the process's Ctrl-C flag, shared with
    /// the stages after this one) instead of the simulation's own.
    pub fn set_interrupt_flag(&mut self, flag: Arc<AtomicBool>) {
        self.interrupt = flag;
    }

    /// The checkpoint message of the current state: every part of the
    /// stepper, each written by itself ([`crate::step::checkpoint`]).
    pub fn checkpoint(&self) -> proto::Checkpoint {
        let st = &self.stepper.state;
        let mut c = proto::Checkpoint {
            t: st.t,
            step: st.step,
            dt: self.stepper.dt(),
            arrays: Vec::new(),
            scalars: Vec::new(),
        };
        self.stepper.save(&mut c);
        c
    }

    /// Restores the state of a checkpoint written by [`Simulation::checkpoint`].
    pub fn restore(&mut self, c: &proto::Checkpoint) -> Result<(), SimError> {
        if c.dt.to_bits() != self.stepper.dt().to_bits() {
            return Err(SimError::Checkpoint(format!(
                "written with dt = {}, the scenario has dt = {}",
                c.dt,
                self.stepper.dt()
            )));
        }
        // the clock is step * dt: a time that is not (NaN, or edited) is a
        // damaged checkpoint, not a state to continue from
        let t = c.step as f64 * c.dt;
        if !c.t.is_finite() || (c.t - t).abs() > 1e-9 * t.abs().max(1.0) {
            return Err(SimError::Checkpoint(format!(
                "its time t = {} is not step {} x dt {} = {t}",
                c.t, c.step, c.dt
            )));
        }
        self.stepper.restore(c).map_err(SimError::Checkpoint)
    }

    fn frame(&self) -> proto::Frame {
        let st = &self.stepper.state;
        let n = self.stepper.n_nodes();
        let (x, y) = self.stepper.stokes.node_positions();
        let u = self.stepper.stokes.velocity();
        let (u_x, u_y) = if self.record_u {
            (
                u.iter().step_by(2).copied().collect(),
                u.iter().skip(1).step_by(2).copied().collect(),
            )
        } else {
            (Vec::new(), Vec::new())
        };
        let traction = self.stepper.stokes.surface_tractions();
        proto::Frame {
            t: st.t,
            step: st.step,
            x_o: st.x_o[0],
            y_o: st.x_o[1],
            x: x.to_vec(),
            y: y.to_vec(),
            d11: st.d[..n].to_vec(),
            d12: st.d[n..].to_vec(),
            u_x,
            u_y,
            p: if self.record_p {
                self.stepper.stokes.pressure_at_velocity_nodes()
            } else {
                Vec::new()
            },
            traction_x: traction.iter().step_by(2).copied().collect(),
            traction_y: traction.iter().skip(1).step_by(2).copied().collect(),
        }
    }

    fn object_state(&self, f: &FlowOutput) -> proto::ObjectState {
        let st = &self.stepper.state;
        let l = &f.loads;
        proto::ObjectState {
            t: st.t,
            step: st.step,
            x_o: st.x_o[0],
            y_o: st.x_o[1],
            u_x: f.u[0],
            u_y: f.u[1],
            omega: f.omega,
            force_pressure_x: l.pressure[0],
            force_pressure_y: l.pressure[1],
            force_viscous_x: l.viscous[0],
            force_viscous_y: l.viscous[1],
            force_active_x: l.active[0],
            force_active_y: l.active[1],
            torque_pressure: l.pressure[2],
            torque_viscous: l.viscous[2],
            torque_active: l.active[2],
        }
    }

    /// Whether any writer's schedule is `due`.
    fn any_due(&self, due: impl Fn(&Schedule) -> bool) -> bool {
        self.writers.iter().any(|w| due(&w.schedule()))
    }

    /// Calls `f` on every writer whose schedule is `due`.
    fn each_due(
        &mut self,
        due: impl Fn(&Schedule) -> bool,
        mut f: impl FnMut(&mut dyn Writer) -> Result<(), String>,
    ) -> Result<(), SimError> {
        for w in &mut self.writers {
            if due(&w.schedule()) {
                f(w.as_mut()).map_err(SimError::Write)?;
            }
        }
        Ok(())
    }

    /// Runs to the end (or a stop criterion), calling `progress` after every
    /// step. Writers are finished in every case, so what was written stays
    /// readable; a failed step returns its error after that.
    ///
    /// The steps run on a rayon worker thread (the caller's thread if it is
    /// one, as in `activenem`): a parallel loop started there runs on it and
    /// the other workers, instead of putting the calling thread to sleep and
    /// waking it at every loop (measured with `perf stat` over 1,000 steps
    /// of the default scene: 260 context switches per step from the main
    /// thread, 6 from a worker, and 4.6 against 4.1 s).
    pub fn run(&mut self, mut progress: impl FnMut(&Progress) + Send) -> Result<Ending, SimError> {
        let result = rayon::scope(|_| self.run_inner(&mut progress));
        let finish: Result<(), SimError> = self
            .writers
            .iter_mut()
            .try_for_each(|w| w.finish().map_err(SimError::Write));
        let ending = result?;
        finish?;
        Ok(ending)
    }

    fn run_inner(&mut self, progress: &mut impl FnMut(&Progress)) -> Result<Ending, SimError> {
        let start = Instant::now();
        let stop = self.scenario.run.stop.clone();
        let dt = self.stepper.dt();
        let t_end = self.scenario.run.t_end;
        let mut slow_since: Option<f64> = None;
        let mut steps = 0u64;
        let mut last_wall = start.elapsed().as_secs_f64();
        let mut last_frame_step = self.stepper.state.step;
        // the worst quadrature dip and the projections since the last frame
        let (mut dip_min, mut projected) = (f64::INFINITY, 0u64);
        loop {
            let step = self.stepper.state.step;
            let t = self.stepper.state.t;
            let p = params_at(&self.scenario, t);
            let flow = self
                .stepper
                .solve_flow(&p)
                .map_err(|error| SimError::Step { t, step, error })?;
            dip_min = dip_min.min(flow.lam1_min_quadrature);
            projected += u64::from(flow.projected_points);
            let frames = |s: &Schedule| step.is_multiple_of(s.frame_every);
            if self.any_due(frames) {
                let frame = self.frame();
                let wall_now = start.elapsed().as_secs_f64();
                let np = self.stepper.take_node_projections();
                let diag = proto::Diagnostics {
                    t,
                    step,
                    lam1_min: flow.lam1_min,
                    lam1_max: flow.lam1_max,
                    newton_iterations_max: flow.newton_max,
                    newton_iterations_mean: flow.newton_mean,
                    stokes_residual: flow.stokes_residual,
                    wall_seconds_per_step: if steps > 0 {
                        (wall_now - last_wall) / (step - last_frame_step).max(1) as f64
                    } else {
                        0.0
                    },
                    gap: flow.gap,
                    lam1_min_quadrature: dip_min,
                    projected_points: projected,
                    projected_nodes: np.count,
                    lam1_min_projected: if np.count > 0 { np.deepest } else { 0.0 },
                };
                (dip_min, projected) = (f64::INFINITY, 0);
                last_wall = wall_now;
                last_frame_step = step;
                self.each_due(frames, |w| w.frame(&frame))?;
                self.each_due(frames, |w| w.diagnostics(&diag))?;
            }
            let probes = |s: &Schedule| s.probe_due(step);
            if self.any_due(probes) {
                let probe = probe_of(&self.stepper);
                for w in &mut self.writers {
                    if w.schedule().probe_due(step) {
                        w.probe(&probe).map_err(SimError::Write)?;
                    }
                }
            }
            let objects = |s: &Schedule| step.is_multiple_of(s.object_every);
            if self.any_due(objects) {
                let o = self.object_state(&flow);
                self.each_due(objects, |w| w.object(&o))?;
            }
            let interrupted = self.interrupt.load(Ordering::Relaxed);
            let at_end = step >= self.end_step;
            let speed = flow.u[0].hypot(flow.u[1]);
            let settled = if stop.settle_speed > 0.0 && speed < stop.settle_speed {
                let since = *slow_since.get_or_insert(t);
                t - since >= stop.settle_window
            } else {
                slow_since = None;
                false
            };
            let out_of_time =
                stop.wall_time > 0.0 && start.elapsed().as_secs_f64() >= stop.wall_time;
            let ending = if at_end {
                Some(Ending::EndTime)
            } else if settled {
                Some(Ending::Settled)
            } else if out_of_time {
                Some(Ending::WallTime)
            } else if interrupted {
                Some(Ending::Interrupted)
            } else {
                None
            };
            // a run's last step always gets a checkpoint
            let last = ending.is_some();
            let checkpoints = |s: &Schedule| last || step.is_multiple_of(s.checkpoint_every);
            if self.any_due(checkpoints) {
                let c = self.checkpoint();
                self.each_due(checkpoints, |w| w.checkpoint(&c))?;
            }
            if let Some(e) = ending {
                return Ok(e);
            }
            let d_t_next = params_at(&self.scenario, t + dt).d_t;
            self.stepper
                .advance(&p, d_t_next)
                .map_err(|error| SimError::Step { t, step, error })?;
            steps += 1;
            progress(&Progress {
                t: self.stepper.state.t,
                t_end,
                steps,
                wall: start.elapsed().as_secs_f64(),
                flow,
            });
        }
    }
}
