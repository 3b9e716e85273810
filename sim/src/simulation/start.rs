//! The start of a run from a recorded frame (`initial.from`, `initial.at`).

use super::{SimError, Simulation, mesh_of};
use crate::nematic::RecordedD;
use activenem_schemas::recording::Recording;
use activenem_schemas::scenario::Scenario;
use std::path::Path;

/// The frame of `s.initial.from` at `s.initial.at` (within 1e-6; default
/// the last frame), with the mesh it was recorded on. Errors name the key.
pub fn recorded_start(s: &Scenario) -> Result<RecordedD, SimError> {
    let path = Path::new(&s.initial.from);
    let key = |e: &dyn std::fmt::Display| {
        SimError::Setup(format!("initial.from = {}: {e}", path.display()))
    };
    let rec = Recording::open(path).map_err(|e| key(&e))?;
    let source = Scenario::from_toml_str(&rec.config.scenario_toml, &[])
        .map_err(|e| key(&format!("the scenario recorded there: {e}")))?;
    let mesh = mesh_of(&source).map_err(|e| key(&e))?;
    let (mut chosen, mut first, mut last) = (None, f64::NAN, f64::NAN);
    for f in rec.frames() {
        let f = f.map_err(|e| key(&e))?;
        if first.is_nan() {
            first = f.t;
        }
        last = f.t;
        match s.initial.at {
            Some(at) if (f.t - at).abs() <= 1e-6 * at.abs().max(1.0) => {
                chosen = Some(f);
                break;
            }
            Some(_) => {}
            None => chosen = Some(f),
        }
    }
    let f = chosen.ok_or_else(|| match s.initial.at {
        Some(at) => SimError::Setup(format!(
            "initial.at = {at}: {} has no frame there (its frames run from t = {first} to {last})",
            path.display()
        )),
        None => key(&"no frame to start from"),
    })?;
    Ok(RecordedD {
        mesh,
        x_o: [f.x_o, f.y_o],
        d11: f.d11,
        d12: f.d12,
    })
}

impl Simulation {
    /// Sets up a run of `s` from its initial condition: the pattern of
    /// `initial.state`, or the recorded frame of `initial.from`
    /// ([`Simulation::new_from`]; the count of projected values is
    /// dropped).
    pub fn from_scenario(s: Scenario) -> Result<Self, SimError> {
        if s.initial.from.is_empty() {
            Simulation::new(s)
        } else {
            let source = recorded_start(&s)?;
            Ok(Simulation::new_from(s, &source)?.0)
        }
    }
}
