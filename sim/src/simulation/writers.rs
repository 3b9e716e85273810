//! Output writers: MCAP (the recording), in-memory (tests). Each writer
//! owns its [`Schedule`] (as Oceananigans' output writers do): the
//! simulation builds a record only when some writer is due for it, and
//! hands it to the writers that are.

use super::Simulation;
use activenem_schemas::SCHEMA_VERSION;
use activenem_schemas::field::FieldView;
use activenem_schemas::proto;
use activenem_schemas::recording::{Recording, RecordingWriter};
use activenem_schemas::scenario::Scenario;
use std::path::Path;
use std::sync::{Arc, Mutex};

/// When a writer takes each kind of record: every `n`-th step (step 0
/// included). A run's last step always gets a checkpoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Schedule {
    /// Steps between frames (and the diagnostics that go with them).
    pub frame_every: u64,
    /// Steps between object states.
    pub object_every: u64,
    /// Steps between checkpoints.
    pub checkpoint_every: u64,
    /// Steps between probes of the field ([`Writer::probe`]); 0: never.
    pub probe_every: u64,
}

/// Steps in `interval` of time (at least one).
pub(crate) fn steps_of(interval: f64, dt: f64) -> u64 {
    ((interval / dt).round() as u64).max(1)
}

impl Schedule {
    /// The run config's: frames every `run.output_interval`, object states
    /// every `run.object_every` steps, checkpoints every
    /// `run.checkpoint_interval`, probes every `run.defect_every` steps.
    pub fn of(s: &Scenario) -> Self {
        let (r, dt) = (&s.run, s.discretisation.dt);
        Self {
            frame_every: steps_of(r.output_interval, dt),
            object_every: u64::from(r.object_every),
            checkpoint_every: steps_of(r.checkpoint_interval, dt),
            probe_every: u64::from(r.defect_every),
        }
    }

    /// Whether a probe is due at `step`.
    pub fn probe_due(&self, step: u64) -> bool {
        self.probe_every > 0 && step.is_multiple_of(self.probe_every)
    }
}

/// Turns a probe of the field into the defect observation that
/// [`McapWriter`] records on `/defects` (implemented outside the solver, by
/// the tracker, so the solver does not depend on it). The observation is
/// borrowed from the observer, which reuses it from probe to probe.
pub trait Observer: Send {
    /// The defects of the field `p`.
    fn observe(&mut self, p: &FieldView<'_>) -> Result<&proto::DefectObservation, String>;
}

/// Receives the records of a run its [`Schedule`] asks for. Errors are
/// strings for the user.
pub trait Writer: Send {
    /// When this writer takes each kind of record.
    fn schedule(&self) -> Schedule;
    /// A frame (fields at one time).
    fn frame(&mut self, f: &proto::Frame) -> Result<(), String>;
    /// The object state.
    fn object(&mut self, o: &proto::ObjectState) -> Result<(), String>;
    /// Solver diagnostics.
    fn diagnostics(&mut self, d: &proto::Diagnostics) -> Result<(), String>;
    /// The field at a probe step ([`Schedule::probe_every`]); by default
    /// ignored.
    fn probe(&mut self, _p: &FieldView<'_>) -> Result<(), String> {
        Ok(())
    }
    /// A checkpoint (a durable point for writers that persist).
    fn checkpoint(&mut self, c: &proto::Checkpoint) -> Result<(), String>;
    /// The run ended (normally or not): close files.
    fn finish(&mut self) -> Result<(), String>;
}

/// Writes `run.mcap` through [`RecordingWriter`]; with an [`Observer`],
/// also the defects of every probe on `/defects`.
pub struct McapWriter {
    inner: Option<RecordingWriter>,
    schedule: Schedule,
    /// The schedule's `probe_every`, in effect once there is an observer.
    probe_every: u64,
    observer: Option<Box<dyn Observer>>,
}

/// The run config message of a scenario.
pub fn run_config(s: &Scenario) -> proto::RunConfig {
    proto::RunConfig {
        schema_version: SCHEMA_VERSION,
        code_version: env!("CARGO_PKG_VERSION").into(),
        scenario_toml: s.to_toml(),
        scenario_name: s.name.clone(),
    }
}

impl McapWriter {
    /// Wraps a recording writer that already holds the config and topology.
    pub fn new(w: RecordingWriter, schedule: Schedule) -> Self {
        Self {
            inner: Some(w),
            schedule: Schedule {
                probe_every: 0,
                ..schedule
            },
            probe_every: schedule.probe_every,
            observer: None,
        }
    }

    /// Records the observations of `observer` on `/defects`, at the probes
    /// of the schedule this writer was made with (`run.defect_every`).
    pub fn with_observer(mut self, observer: Box<dyn Observer>) -> Self {
        self.schedule.probe_every = self.probe_every;
        self.observer = Some(observer);
        self
    }

    /// Creates `path` with the header of `sim`'s run: its resolved scenario
    /// and the topology of its own mesh (the numbering of
    /// `activenem_ground::ogrid`, the container and the object radius the
    /// solver uses); records on the run config's schedule (with no probes
    /// until [`McapWriter::with_observer`]).
    pub fn create(path: &Path, sim: &Simulation) -> Result<Self, String> {
        let mesh = sim.stepper.mesh();
        let topology = sim.topology();
        let mut w =
            RecordingWriter::create(path, &run_config(&sim.scenario)).map_err(|e| e.to_string())?;
        w.write_topology(&topology.to_proto(&mesh.container.describe(), mesh.radius))
            .map_err(|e| e.to_string())?;
        Ok(Self::new(w, Schedule::of(&sim.scenario)))
    }

    /// Copies the records of `rec` before `step` (a resumed run's history
    /// up to its checkpoint), in order.
    pub fn replay(&mut self, rec: &Recording, step: u64) -> Result<(), String> {
        let w = self.w()?;
        for f in rec.frames() {
            let f = f.map_err(|e| e.to_string())?;
            if f.step < step {
                w.write_frame(&f).map_err(|e| e.to_string())?;
            }
        }
        for o in rec.objects.iter().filter(|o| o.step < step) {
            w.write_object(o).map_err(|e| e.to_string())?;
        }
        for d in rec.diagnostics.iter().filter(|d| d.step < step) {
            w.write_diagnostics(d).map_err(|e| e.to_string())?;
        }
        for d in rec.observations.iter().filter(|d| d.step < step) {
            w.write_defects(d).map_err(|e| e.to_string())?;
        }
        Ok(())
    }

    fn w(&mut self) -> Result<&mut RecordingWriter, String> {
        self.inner
            .as_mut()
            .ok_or_else(|| "the recording is already closed".to_string())
    }
}

impl Writer for McapWriter {
    fn schedule(&self) -> Schedule {
        self.schedule
    }
    fn frame(&mut self, f: &proto::Frame) -> Result<(), String> {
        self.w()?.write_frame(f).map_err(|e| e.to_string())
    }
    fn object(&mut self, o: &proto::ObjectState) -> Result<(), String> {
        self.w()?.write_object(o).map_err(|e| e.to_string())
    }
    fn diagnostics(&mut self, d: &proto::Diagnostics) -> Result<(), String> {
        self.w()?.write_diagnostics(d).map_err(|e| e.to_string())
    }
    fn probe(&mut self, p: &FieldView<'_>) -> Result<(), String> {
        let Some(observer) = self.observer.as_mut() else {
            return Ok(());
        };
        let o = observer.observe(p)?;
        self.inner
            .as_mut()
            .ok_or_else(|| "the recording is already closed".to_string())?
            .write_defects(o)
            .map_err(|e| e.to_string())
    }
    fn checkpoint(&mut self, c: &proto::Checkpoint) -> Result<(), String> {
        self.w()?.write_checkpoint(c).map_err(|e| e.to_string())
    }
    fn finish(&mut self) -> Result<(), String> {
        match self.inner.take() {
            Some(w) => w.finish().map_err(|e| e.to_string()),
            None => Ok(()),
        }
    }
}

/// Everything a [`MemoryWriter`] received.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Recorded {
    /// Frames.
    pub frames: Vec<proto::Frame>,
    /// Object states.
    pub objects: Vec<proto::ObjectState>,
    /// Diagnostics.
    pub diagnostics: Vec<proto::Diagnostics>,
    /// Checkpoints.
    pub checkpoints: Vec<proto::Checkpoint>,
    /// The steps of the probes.
    pub probes: Vec<u64>,
    /// Whether `finish` was called.
    pub finished: bool,
}

/// Keeps every record its schedule asks for in memory (for tests); clone
/// the handle to read it.
#[derive(Debug, Clone)]
pub struct MemoryWriter {
    /// The shared store.
    pub store: Arc<Mutex<Recorded>>,
    /// When it takes each kind of record.
    pub schedule: Schedule,
}

impl MemoryWriter {
    /// An empty store on `schedule`.
    pub fn new(schedule: Schedule) -> Self {
        Self {
            store: Arc::default(),
            schedule,
        }
    }

    fn with<T>(&self, f: impl FnOnce(&mut Recorded) -> T) -> Result<T, String> {
        self.store
            .lock()
            .map(|mut g| f(&mut g))
            .map_err(|_| "memory writer poisoned".to_string())
    }
}

impl Writer for MemoryWriter {
    fn schedule(&self) -> Schedule {
        self.schedule
    }
    fn frame(&mut self, f: &proto::Frame) -> Result<(), String> {
        self.with(|r| r.frames.push(f.clone()))
    }
    fn object(&mut self, o: &proto::ObjectState) -> Result<(), String> {
        self.with(|r| r.objects.push(*o))
    }
    fn diagnostics(&mut self, d: &proto::Diagnostics) -> Result<(), String> {
        self.with(|r| r.diagnostics.push(*d))
    }
    fn probe(&mut self, p: &FieldView<'_>) -> Result<(), String> {
        self.with(|r| r.probes.push(p.step))
    }
    fn checkpoint(&mut self, c: &proto::Checkpoint) -> Result<(), String> {
        self.with(|r| r.checkpoints.push(c.clone()))
    }
    fn finish(&mut self) -> Result<(), String> {
        self.with(|r| r.finished = true)
    }
}
