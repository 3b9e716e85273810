//! Scenario files: what to simulate, how finely, for how long, and what to record.
//!
//! A scenario is a TOML file with the sections `geometry`, `physics`, `object`,
//! `initial`, `discretisation`, `run` and `output` (every key is optional and
//! has the default shown in `data/scenarios/default.toml`). Reading one is
//! four steps, each of which names the offending key when it fails:
//!
//! 1. parse the TOML ([`ScenarioError::Syntax`]);
//! 2. apply `--set section.key=value` overrides ([`apply_override`]);
//! 3. reject unknown keys and NaN or infinite numbers ([`ScenarioError::UnknownKey`],
//!    [`ScenarioError::OutOfRange`]);
//! 4. deserialize with defaults and check every value's range
//!    ([`Scenario::validate`]).
//!
//! ```
//! use activenem_schemas::scenario::Scenario;
//! let s = Scenario::from_toml_str("[physics]\nalpha = 4.8\n", &["physics.zeta=1".into()]).unwrap();
//! assert_eq!(s.physics.alpha, 4.8);
//! assert_eq!(s.physics.zeta, 1.0);
//! ```

mod keys;
mod validate;

use serde::{Deserialize, Serialize};
use std::path::Path;

pub use activenem_ground::geometry::Container;

/// The embedded default scenario (`data/scenarios/default.toml`): what
/// `activenem run` with no arguments runs, and a sweep's base when it names
/// none.
pub const DEFAULT_SCENARIO: &str = include_str!("../../../data/scenarios/default.toml");
pub use validate::container_of;

/// Everything that can go wrong reading a scenario. Every message names the
/// key, the value and what is allowed.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario file {path}: {source}")]
    Io {
        /// The path given.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The text is not TOML.
    #[error("scenario is not valid TOML: {0}")]
    Syntax(String),
    /// A `--set` argument is malformed.
    #[error("--set {arg}: {reason}")]
    BadOverride {
        /// The argument as given.
        arg: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A key that no section has.
    #[error("unknown key `{key}`; the keys allowed in [{section}] are: {allowed}")]
    UnknownKey {
        /// Full dotted key.
        key: String,
        /// The section it was found in (empty for the top level).
        section: String,
        /// The keys that section takes.
        allowed: String,
    },
    /// A value of the wrong type.
    #[error("{key}: {message}")]
    Type {
        /// Full dotted key.
        key: String,
        /// The deserializer's message.
        message: String,
    },
    /// A value outside its allowed range (including NaN and infinities).
    #[error("{key} = {value} is not allowed: {reason} (allowed: {allowed})")]
    OutOfRange {
        /// Full dotted key.
        key: String,
        /// The offending value, as written.
        value: String,
        /// Why it is rejected.
        reason: String,
        /// The allowed range or set.
        allowed: String,
    },
}

/// The container's shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContainerKind {
    /// A circle of radius `geometry.radius`, centred at the origin.
    Circle,
    /// An ellipse with semi-axes `geometry.semi_axes = [a_x, a_y]`.
    Ellipse,
    /// A square of half-side `geometry.half_side` with corners rounded to
    /// radius `geometry.corner_radius`.
    RoundedSquare,
}

/// `[geometry]`: the container, the object and where it starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default = "Geometry::without_size", deny_unknown_fields)]
pub struct Geometry {
    /// Container kind: `circle`, `ellipse` or `rounded_square`.
    pub container: ContainerKind,
    /// Circle radius R (circle only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Ellipse semi-axes along x and y (ellipse only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub semi_axes: Option<[f64; 2]>,
    /// Half the side of the square (rounded square only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub half_side: Option<f64>,
    /// Corner radius of the rounded square (rounded square only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub corner_radius: Option<f64>,
    /// Object radius a (the paper's a = 1).
    pub object_radius: f64,
    /// Initial object centre x_o = [x, y].
    pub object_centre: [f64; 2],
}

impl Geometry {
    /// The default with no container size given: the sizes are filled in
    /// after parsing, for whichever kind the file chose.
    fn without_size() -> Self {
        Self {
            radius: None,
            ..Self::default()
        }
    }

    /// Fills in the size keys of the chosen container kind that were left
    /// out: circle R = 2; ellipse 2.2 x 1.8; square half-side 1.9 with
    /// corner radius 0.2 (the paper's containers).
    fn fill_container_defaults(&mut self) {
        match self.container {
            ContainerKind::Circle => {
                self.radius.get_or_insert(2.0);
            }
            ContainerKind::Ellipse => {
                self.semi_axes.get_or_insert([2.2, 1.8]);
            }
            ContainerKind::RoundedSquare => {
                self.half_side.get_or_insert(1.9);
                self.corner_radius.get_or_insert(0.2);
            }
        }
    }
}

impl Default for Geometry {
    fn default() -> Self {
        Self {
            container: ContainerKind::Circle,
            radius: Some(2.0),
            semi_axes: None,
            half_side: None,
            corner_radius: None,
            object_radius: 1.0,
            object_centre: [0.0, 0.0],
        }
    }
}

/// A linear ramp of one parameter in time: the value goes from its
/// `[physics]` value at `t_start` to `to` at `t_end`, and stays there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ramp {
    /// Value at `t_end` and after.
    pub to: f64,
    /// Time the ramp starts.
    pub t_start: f64,
    /// Time the ramp ends (> `t_start`).
    pub t_end: f64,
}

impl Ramp {
    /// The ramped value at time `t`, given the value `from` before the ramp.
    pub fn value(&self, from: f64, t: f64) -> f64 {
        if t <= self.t_start {
            from
        } else if t >= self.t_end {
            self.to
        } else {
            let s = (t - self.t_start) / (self.t_end - self.t_start);
            from + s * (self.to - from)
        }
    }
}

/// `[physics.ramp]`: optional ramps for continuation studies.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Ramps {
    /// Ramp of alpha.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alpha: Option<Ramp>,
    /// Ramp of zeta.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zeta: Option<Ramp>,
    /// Ramp of d_t.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub d_t: Option<Ramp>,
}

impl Ramps {
    fn is_empty(&self) -> bool {
        self.alpha.is_none() && self.zeta.is_none() && self.d_t.is_none()
    }
}

/// `[physics]`: the non-dimensional parameters of docs/model.md.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Physics {
    /// Active stress strength alpha (contractile > 0).
    pub alpha: f64,
    /// Stress coupling beta (the paper fixes 0.5).
    pub beta: f64,
    /// Steric alignment strength zeta.
    pub zeta: f64,
    /// Translational diffusion d_T.
    pub d_t: f64,
    /// Rotational diffusion d_R.
    pub d_r: f64,
    /// The closure of the fourth moment `S` (docs/model.md): the paper's
    /// exact Bingham closure, or an approximation of it.
    pub closure: ClosureModel,
    /// Optional linear ramps of alpha, zeta, d_t.
    #[serde(skip_serializing_if = "Ramps::is_empty")]
    pub ramp: Ramps,
}

impl Default for Physics {
    fn default() -> Self {
        Self {
            alpha: 5.0,
            beta: 0.5,
            zeta: 0.7,
            d_t: 0.01,
            d_r: 0.02,
            closure: ClosureModel::Bingham,
            ramp: Ramps::default(),
        }
    }
}

/// `physics.closure`: which closure gives `S` from `D` at the quadrature
/// points (`discretisation.solver.closure` is how the exact one is solved).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum ClosureModel {
    /// The exact Bingham closure (the paper's).
    #[default]
    #[serde(rename = "bingham")]
    Bingham,
    /// A degree-12 polynomial fit of it (eigenframe error below 5e-5).
    #[serde(rename = "fitted-12")]
    Fitted12,
    /// A degree-6 polynomial fit of it (eigenframe error below 4e-4).
    #[serde(rename = "fitted-6")]
    Fitted6,
    /// `S = D D`, exact only for a perfectly aligned D.
    #[serde(rename = "quadratic")]
    Quadratic,
}

impl ClosureModel {
    /// Every model, as `physics.closure` names them.
    pub const ALL: [ClosureModel; 4] = [
        ClosureModel::Bingham,
        ClosureModel::Fitted12,
        ClosureModel::Fitted6,
        ClosureModel::Quadratic,
    ];

    /// The name in a scenario file.
    pub fn name(self) -> &'static str {
        match self {
            ClosureModel::Bingham => "bingham",
            ClosureModel::Fitted12 => "fitted-12",
            ClosureModel::Fitted6 => "fitted-6",
            ClosureModel::Quadratic => "quadratic",
        }
    }
}

/// The values of the ramped parameters at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhysicsAt {
    /// alpha at that time.
    pub alpha: f64,
    /// zeta at that time.
    pub zeta: f64,
    /// d_t at that time.
    pub d_t: f64,
}

impl Physics {
    /// alpha, zeta and d_t at time `t` with the ramps applied.
    pub fn at(&self, t: f64) -> PhysicsAt {
        let ramp = |r: &Option<Ramp>, v: f64| r.map_or(v, |r| r.value(v, t));
        PhysicsAt {
            alpha: ramp(&self.ramp.alpha, self.alpha),
            zeta: ramp(&self.ramp.zeta, self.zeta),
            d_t: ramp(&self.ramp.d_t, self.d_t),
        }
    }
}

/// One rigid-body degree of freedom: free (force or torque balance decides
/// it) or prescribed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Dof {
    /// Determined by zero net force (or torque).
    Free,
    /// Held at this value.
    Prescribed(f64),
}

impl Serialize for Dof {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Dof::Free => s.serialize_str("free"),
            Dof::Prescribed(v) => s.serialize_f64(*v),
        }
    }
}

impl<'de> Deserialize<'de> for Dof {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Repr {
            Value(f64),
            Word(String),
        }
        match Repr::deserialize(d)? {
            Repr::Value(v) => Ok(Dof::Prescribed(v)),
            Repr::Word(w) if w == "free" => Ok(Dof::Free),
            Repr::Word(w) => Err(serde::de::Error::custom(format!(
                "expected \"free\" or a number, found \"{w}\""
            ))),
        }
    }
}

/// `[object]`: how the object moves. `fixed = true` prescribes all three
/// rigid velocities to zero.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObjectMotion {
    /// Shorthand for `u_x = u_y = omega = 0`.
    pub fixed: bool,
    /// Velocity along x: `"free"` or a prescribed value.
    pub u_x: Dof,
    /// Velocity along y: `"free"` or a prescribed value.
    pub u_y: Dof,
    /// Angular velocity (counterclockwise): `"free"` or a prescribed value.
    pub omega: Dof,
}

impl Default for ObjectMotion {
    fn default() -> Self {
        Self {
            fixed: false,
            u_x: Dof::Free,
            u_y: Dof::Free,
            omega: Dof::Free,
        }
    }
}

impl ObjectMotion {
    /// The three rigid DOFs `[U_x, U_y, Omega]` with `fixed` applied.
    pub fn dofs(&self) -> [Dof; 3] {
        if self.fixed {
            [Dof::Prescribed(0.0); 3]
        } else {
            [self.u_x, self.u_y, self.omega]
        }
    }
}

/// The initial orientation state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialState {
    /// Uniform director at `initial.angle`: m_o = 0.
    Uniform,
    /// Director pointing away from the object centre: m_o = +1.
    Radial,
    /// Director tangent to circles about the object centre: m_o = +1.
    Circumferential,
    /// A +1/2 structure about the object: m_o = +1/2.
    PlusHalf,
    /// A -1/2 structure about the object: m_o = -1/2.
    MinusHalf,
    /// A random director field from `initial.seed`.
    Random,
}

/// `[initial]`: the D field at t = 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Initial {
    /// Which director pattern.
    pub state: InitialState,
    /// The smaller eigenvalue lam1 of the initial D (0.5 is isotropic; the
    /// paper starts at 0.499, a weak perturbation).
    pub lam1: f64,
    /// Director angle of the uniform state (radians from the x axis).
    pub angle: f64,
    /// Seed of the random state and of `noise`.
    pub seed: u64,
    /// Amplitude (radians, 0..1) of a smooth random perturbation of the
    /// director angle added to the pattern (the random state's modes from
    /// `seed`, scaled so it never exceeds this). A uniform director with no
    /// anchoring is an exact steady state: without a perturbation nothing
    /// breaks its symmetry but rounding. Default 0.
    pub noise: f64,
    /// A recording to start from: D and the object's position of its frame
    /// at `initial.at` (interpolated onto this run's mesh when the
    /// resolution differs), in place of `state`, `lam1`, `angle` and
    /// `noise`; the container must be the recording's, and
    /// `geometry.object_centre` is set to the frame's. The run's clock
    /// starts at 0. A relative path is taken from the scenario file's
    /// folder (from the current directory when `--set` gives it) and
    /// recorded absolute. Default: none.
    #[serde(skip_serializing_if = "String::is_empty")]
    pub from: String,
    /// The time of the frame of `initial.from` to start from (model time;
    /// a frame must be recorded within 1e-6 of it). Default: the last
    /// frame.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub at: Option<f64>,
}

impl Default for Initial {
    fn default() -> Self {
        Self {
            state: InitialState::Radial,
            lam1: 0.499,
            angle: 0.0,
            seed: 1,
            noise: 0.0,
            from: String::new(),
            at: None,
        }
    }
}

/// `[discretisation]`: element order, mesh and time step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Discretisation {
    /// Element order k of the Q_k velocity and D (pressure Q_(k-1)).
    pub k: u32,
    /// Number of elements around the object.
    pub n_theta: u32,
    /// Number of elements along each ray from object to wall.
    pub n_r: u32,
    /// Ratio of the largest to the smallest element along a ray (1 = uniform;
    /// elements cluster symmetrically toward both walls).
    pub grading: f64,
    /// Ray clustering toward the far side of an off-centre object (circle
    /// and ellipse; 0 = rays at uniform angles): the far side gets
    /// `(1 + beta) / (1 - beta)` times the near side's ray density,
    /// `beta = ray_clustering |x_o| / (container extent - object radius)`.
    pub ray_clustering: f64,
    /// Fraction of the rays gathered at the contact point, the wall point
    /// nearest the object, in a window that follows the lubrication layer
    /// `sqrt(2 a gap)` (circle only; 0 = none).
    pub contact_clustering: f64,
    /// Time step.
    pub dt: f64,
    /// `[discretisation.solver]`: how the discrete equations are solved.
    pub solver: SolverSettings,
}

impl Default for Discretisation {
    fn default() -> Self {
        Self {
            k: 3,
            n_theta: 24,
            n_r: 4,
            grading: 2.0,
            ray_clustering: 0.0,
            contact_clustering: 0.0,
            dt: 0.02,
            solver: SolverSettings::default(),
        }
    }
}

/// How the closure's per-point equation is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ClosureMethod {
    /// Halley's method (third order): 2 evaluations per point warm-started.
    Halley,
    /// Newton's method (second order): 3 evaluations per point warm-started.
    Newton,
}

/// Which sparse Cholesky / LDL^T factorization the direct solves use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Factorization {
    /// Supernodal for the Stokes system, simplicial for the D system (the
    /// faster of each, `activenem bench step`).
    Default,
    /// Supernodal for both.
    Supernodal,
    /// Simplicial for both.
    Simplicial,
    /// faer's own choice (a flop-ratio heuristic) for both.
    Auto,
}

/// `[discretisation.solver]`: the linear and nonlinear solvers. These change
/// results at their tolerances, so they are scenario parameters, validated
/// and recorded in the run config like every other key. The defaults are
/// the measured choices of `docs/numerics.md`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolverSettings {
    /// The closure's per-point solver.
    pub closure: ClosureMethod,
    /// Whether a Stokes factorization preconditions GMRES on later steps
    /// (false: a factorization every step).
    pub stokes_reuse: bool,
    /// Relative residual GMRES reaches on the Stokes system.
    pub stokes_tol: f64,
    /// Most Stokes solves one factorization preconditions.
    pub stokes_max_age: u32,
    /// Most GMRES iterations before the Stokes system is factored afresh.
    pub stokes_max_iterations: u32,
    /// Whether a D factorization preconditions PCG on later steps (false: a
    /// factorization every step).
    pub d_reuse: bool,
    /// Relative residual PCG reaches on the D system, per component.
    pub d_tol: f64,
    /// Most D solves one factorization preconditions.
    pub d_max_age: u32,
    /// Most PCG iterations before the D system is factored afresh.
    pub d_max_iterations: u32,
    /// The sparse direct factorizations.
    pub factorization: Factorization,
    /// What the closure does where the interpolated D dips below lam1 = 0
    /// between physical nodes.
    pub dips: DipTreatment,
    /// The largest lam1 deficit at a node that a step projects back onto
    /// the physical set (lam1 = 0, the same director); a node further
    /// below stops the run. 0: every negative node stops the run.
    pub node_dip_limit: f64,
}

/// What the closure does at a quadrature point where the interpolated D
/// has lam1 < 0 although every node of its element is physical (an
/// interpolant's dip, not a loss of positivity: that is the nodal guard's).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DipTreatment {
    /// Evaluate the closure at the nearest physical D (lam1 = 0, same
    /// director).
    Project,
    /// Stop the run with the point's position.
    Stop,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            closure: ClosureMethod::Halley,
            stokes_reuse: true,
            stokes_tol: 1e-8,
            stokes_max_age: 200,
            stokes_max_iterations: 10,
            d_reuse: true,
            d_tol: 1e-10,
            d_max_age: 200,
            d_max_iterations: 10,
            factorization: Factorization::Default,
            dips: DipTreatment::Project,
            node_dip_limit: 0.0,
        }
    }
}

/// `[run.stop]`: criteria that end a run early.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Stop {
    /// Stop once the object speed stays below this for `settle_window`
    /// (0 disables).
    pub settle_speed: f64,
    /// Time window of the settle test.
    pub settle_window: f64,
    /// Wall-clock limit in seconds (0 = none).
    pub wall_time: f64,
    /// Stop with an error when the gap between object and wall falls below
    /// this.
    pub min_gap: f64,
}

impl Default for Stop {
    fn default() -> Self {
        Self {
            settle_speed: 0.0,
            settle_window: 100.0,
            wall_time: 0.0,
            min_gap: 0.005,
        }
    }
}

/// The default `run.defect_every`: defects found every 5 steps (the cost
/// per step is in docs/performance.md, "In-situ defect tracking").
pub const DEFAULT_DEFECT_EVERY: u32 = 5;

/// `[run]`: how long and how often.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunControl {
    /// Final simulated time.
    pub t_end: f64,
    /// Simulated time between recorded frames.
    pub output_interval: f64,
    /// Simulated time between checkpoints.
    pub checkpoint_interval: f64,
    /// Record the object state every this many steps.
    pub object_every: u32,
    /// Find the defects in the field every this many steps while the run
    /// is going and record them on `/defects` (0: never; then `track`
    /// works from the frames alone; frames between observations are
    /// analysed by `track` and linked in order with them).
    pub defect_every: u32,
    /// Early stop criteria.
    pub stop: Stop,
}

impl Default for RunControl {
    fn default() -> Self {
        Self {
            t_end: 100.0,
            output_interval: 1.0,
            checkpoint_interval: 50.0,
            object_every: 1,
            defect_every: DEFAULT_DEFECT_EVERY,
            stop: Stop::default(),
        }
    }
}

/// A field that can be recorded in frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Field {
    /// The orientation tensor (D11, D12); tracking needs it.
    D,
    /// The velocity.
    U,
    /// The pressure.
    P,
}

/// `[output]`: what goes to `run.mcap`, and where.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Output {
    /// Fields recorded in each frame.
    pub fields: Vec<Field>,
    /// The folder that holds the run folders: a run goes to
    /// `<directory>/<name>` unless the command line's `-o` names the run
    /// folder itself.
    pub directory: String,
}

impl Scenario {
    /// The run folder when the command line names none:
    /// `<output.directory>/<name>`.
    pub fn run_folder(&self) -> std::path::PathBuf {
        std::path::Path::new(&self.output.directory).join(&self.name)
    }
}

impl Default for Output {
    fn default() -> Self {
        Self {
            fields: vec![Field::D, Field::U],
            directory: "out".into(),
        }
    }
}

/// A whole scenario. See the module docs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// Short name (used for run folders).
    pub name: String,
    /// One line on what the scene shows.
    pub description: String,
    /// Container, object, initial position.
    pub geometry: Geometry,
    /// Parameters.
    pub physics: Physics,
    /// Rigid-body motion.
    pub object: ObjectMotion,
    /// Initial D.
    pub initial: Initial,
    /// Resolution.
    pub discretisation: Discretisation,
    /// Duration and schedules.
    pub run: RunControl,
    /// Recording.
    pub output: Output,
}

/// Applies one `section.key=value` override to a parsed table. The value is
/// read as a TOML value (`4.8`, `[0.5, 0]`, `"ellipse"`, `true`); anything
/// that is not one is taken as a bare string (`ellipse`).
pub fn apply_override(table: &mut toml::Table, arg: &str) -> Result<(), ScenarioError> {
    let bad = |reason: &str| ScenarioError::BadOverride {
        arg: arg.to_string(),
        reason: reason.to_string(),
    };
    let (key, raw) = arg
        .split_once('=')
        .ok_or_else(|| bad("expected section.key=value"))?;
    let key = key.trim();
    let raw = raw.trim();
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(bad("the key is empty; expected section.key=value"));
    }
    let value = match format!("v = {raw}").parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").expect("parsed table has key v"),
        Err(_) => toml::Value::String(raw.to_string()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    let mut node = table;
    for (i, part) in parts[..parts.len() - 1].iter().enumerate() {
        let entry = node
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        node = entry.as_table_mut().ok_or_else(|| {
            bad(&format!(
                "`{}` is a value, not a section",
                parts[..=i].join(".")
            ))
        })?;
    }
    node.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

impl Scenario {
    /// Parses, overrides, checks keys and values, and validates.
    pub fn from_toml_str(text: &str, overrides: &[String]) -> Result<Self, ScenarioError> {
        let mut table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| ScenarioError::Syntax(e.to_string()))?;
        for o in overrides {
            apply_override(&mut table, o)?;
        }
        keys::check_keys(&table)?;
        let mut scenario: Scenario = serde_path_to_error::deserialize(toml::Value::Table(table))
            .map_err(|e| ScenarioError::Type {
                key: e.path().to_string(),
                message: e.inner().message().to_string(),
            })?;
        scenario.geometry.fill_container_defaults();
        scenario.validate()?;
        Ok(scenario)
    }

    /// Reads a scenario file; see [`Scenario::from_toml_str`].
    pub fn from_file(path: &Path, overrides: &[String]) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let mut s = Self::from_toml_str(&text, overrides)?;
        // a relative initial.from in the file is the file's folder's
        let from_set = overrides
            .iter()
            .any(|v| v.trim_start().starts_with("initial.from"));
        if let Some(dir) = path.parent()
            && !from_set
            && !s.initial.from.is_empty()
            && Path::new(&s.initial.from).is_relative()
        {
            s.initial.from = dir.join(&s.initial.from).to_string_lossy().into_owned();
        }
        Ok(s)
    }

    /// The resolved scenario as TOML, every key explicit.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scenario always serializes")
    }

    /// The container's shape and size.
    pub fn container(&self) -> Container {
        container_of(&self.geometry).expect("a validated scenario has a complete container")
    }
}
