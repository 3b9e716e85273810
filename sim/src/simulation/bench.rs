//! `activenem bench step`: wall time per full time step against resolution,
//! split into its parts ([`StepTimings`]), and the largest stable time step.
//!
//! The step bench runs the scenario's own initial condition for `warmup`
//! steps (the first ones pay the symbolic analyses), then times `steps`
//! steps. The output cost is that of building a frame, object and
//! diagnostics message and writing them through the real MCAP writer (into
//! a temporary file), amortised over the scenario's output interval; that
//! of in-situ defect detection is the observer's time on the last state,
//! amortised over `run.defect_every`.

use super::{McapWriter, Observer, SimError, Simulation, Writer, params_at};
use crate::step::{StepError, StepTimings};
use activenem_schemas::proto;
use activenem_schemas::scenario::Scenario;
use std::time::Instant;

/// One row of the step bench.
#[derive(Debug, Clone, Copy)]
pub struct StepBenchRow {
    /// Polynomial order.
    pub k: usize,
    /// Elements around the object.
    pub n_theta: usize,
    /// Elements across the gap.
    pub n_r: usize,
    /// Velocity (= D) nodes.
    pub nodes: usize,
    /// Stokes unknowns (velocity, rigid, pressure).
    pub stokes_dofs: usize,
    /// Unknowns of the whole step: Stokes plus D11 and D12.
    pub total_dofs: usize,
    /// Timed steps.
    pub steps: u64,
    /// Mean wall seconds of each part per step.
    pub parts: StepTimings,
    /// Output seconds per step (frame + object + diagnostics through the
    /// MCAP writer, amortised over the output interval).
    pub output: f64,
    /// Wall seconds per step measured around the whole loop (parts +
    /// bookkeeping), without output.
    pub wall: f64,
    /// In-situ defect detection seconds per step (the observer's time
    /// amortised over `run.defect_every`; 0 without an observer or with
    /// `run.defect_every = 0`).
    pub probe: f64,
}

impl StepBenchRow {
    /// Per-step wall seconds including output and in-situ detection.
    pub fn per_step(&self) -> f64 {
        self.wall + self.output + self.probe
    }
}

/// Times `steps` steps of `scenario` after `warmup` untimed ones, and
/// `observer` (if any) on the state reached.
pub fn bench_step(
    scenario: &Scenario,
    warmup: u64,
    steps: u64,
    observer: Option<&mut dyn Observer>,
) -> Result<StepBenchRow, SimError> {
    let mut sim = Simulation::new(scenario.clone())?;
    let dt = sim.stepper.dt();
    let advance = |sim: &mut Simulation| -> Result<(), SimError> {
        let t = sim.stepper.state.t;
        let step = sim.stepper.state.step;
        let p = params_at(&sim.scenario, t);
        let d_t = params_at(&sim.scenario, t + dt).d_t;
        sim.stepper
            .advance(&p, d_t)
            .map_err(|error| SimError::Step { t, step, error })
    };
    for _ in 0..warmup {
        advance(&mut sim)?;
    }
    sim.stepper.reset_timings();
    let start = Instant::now();
    for _ in 0..steps {
        advance(&mut sim)?;
    }
    let wall = start.elapsed().as_secs_f64() / steps.max(1) as f64;
    let parts = sim.stepper.timings().per_step();

    // Output: the real writer into a temporary file.
    let path = std::env::temp_dir().join(format!(
        "activenem-bench-step-{}-{}.mcap",
        std::process::id(),
        sim.stepper.n_nodes()
    ));
    let mut writer = McapWriter::create(&path, &sim).map_err(SimError::Write)?;
    let flow = sim
        .stepper
        .solve_flow(&params_at(&sim.scenario, sim.stepper.state.t))
        .map_err(|error| SimError::Step {
            t: sim.stepper.state.t,
            step: sim.stepper.state.step,
            error,
        })?;
    let reps = 20;
    let start = Instant::now();
    for _ in 0..reps {
        let frame = sim.frame();
        let o = sim.object_state(&flow);
        writer.frame(&frame).map_err(SimError::Write)?;
        writer.object(&o).map_err(SimError::Write)?;
        writer
            .diagnostics(&proto::Diagnostics::default())
            .map_err(SimError::Write)?;
    }
    writer.finish().map_err(SimError::Write)?;
    let per_frame = start.elapsed().as_secs_f64() / reps as f64;
    let _ = std::fs::remove_file(&path);
    let schedule = super::Schedule::of(&sim.scenario);
    let output = per_frame / schedule.frame_every as f64;
    let probe = match observer {
        Some(obs) if schedule.probe_every > 0 => {
            let p = super::probe_of(&sim.stepper);
            obs.observe(&p).map_err(SimError::Write)?;
            let reps = 50;
            let start = Instant::now();
            for _ in 0..reps {
                obs.observe(&p).map_err(SimError::Write)?;
            }
            start.elapsed().as_secs_f64() / reps as f64 / schedule.probe_every as f64
        }
        _ => 0.0,
    };

    let n = sim.stepper.n_nodes();
    let stokes_dofs = sim.stepper.stokes.n_dofs();
    let d = &scenario.discretisation;
    Ok(StepBenchRow {
        k: d.k as usize,
        n_theta: d.n_theta as usize,
        n_r: d.n_r as usize,
        nodes: n,
        stokes_dofs,
        total_dofs: stokes_dofs + 2 * n,
        steps,
        parts,
        output,
        wall,
        probe,
    })
}

/// Result of one stability trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Trial {
    /// Ran to the end with lam1 in range.
    Stable,
    /// Stopped: lam1 left [0, 1/2], a non-finite value, or a failed solve.
    Unstable,
}

/// Runs `scenario` with time step `dt` to `t_end` and says whether it stayed
/// physical (the guards of the stepper decide). Other errors are returned.
pub fn stability_trial(scenario: &Scenario, dt: f64, t_end: f64) -> Result<Trial, SimError> {
    let mut s = scenario.clone();
    s.discretisation.dt = dt;
    let mut sim = Simulation::new(s)?;
    let steps = (t_end / dt).ceil() as u64;
    for _ in 0..steps {
        let t = sim.stepper.state.t;
        let p = params_at(&sim.scenario, t);
        let d_t = params_at(&sim.scenario, t + dt).d_t;
        match sim.stepper.advance(&p, d_t) {
            Ok(()) => {}
            Err(StepError::Unphysical { .. })
            | Err(StepError::Closure { .. })
            | Err(StepError::Operator(_))
            | Err(StepError::Stokes(_)) => return Ok(Trial::Unstable),
            Err(error) => {
                return Err(SimError::Step {
                    t,
                    step: sim.stepper.state.step,
                    error,
                });
            }
        }
        let d = &sim.stepper.state.d;
        if d.iter().any(|v| !v.is_finite()) {
            return Ok(Trial::Unstable);
        }
    }
    // One more flow solve checks lam1 at the last level.
    let p = params_at(&sim.scenario, sim.stepper.state.t);
    match sim.stepper.solve_flow(&p) {
        Ok(_) => Ok(Trial::Stable),
        Err(_) => Ok(Trial::Unstable),
    }
}

/// The largest stable dt of `scenario` over `t_end` time units, by
/// bisection on a logarithmic scale between `lo` (must be stable) and `hi`
/// (must be unstable) to a relative width `rel`. Returns `(stable, unstable)`
/// bounds; an error if `lo` is unstable, `(hi, hi)` if `hi` is stable.
pub fn largest_stable_dt(
    scenario: &Scenario,
    t_end: f64,
    lo: f64,
    hi: f64,
    rel: f64,
) -> Result<(f64, f64), SimError> {
    if stability_trial(scenario, lo, t_end)? == Trial::Unstable {
        return Err(SimError::Setup(format!(
            "dt = {lo} is already unstable over t = {t_end}"
        )));
    }
    if stability_trial(scenario, hi, t_end)? == Trial::Stable {
        return Ok((hi, hi));
    }
    let (mut a, mut b) = (lo, hi);
    while b / a > 1.0 + rel {
        let m = (a * b).sqrt();
        match stability_trial(scenario, m, t_end)? {
            Trial::Stable => a = m,
            Trial::Unstable => b = m,
        }
    }
    Ok((a, b))
}
