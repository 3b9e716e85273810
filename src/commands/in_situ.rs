//! In-situ defect tracking: the tracker's detector, run by the simulation
//! every `run.defect_every` steps, its observations recorded on `/defects`
//! (the solver does not depend on the tracker: this glue does).

use activenem_schemas::mesh::MeshTopology;
use activenem_schemas::proto;
use activenem_sim::simulation::{Observer, Probe};
use activenem_track::{DefectObserver, TrackParams};

/// The detector of `activenem track` (its default core tolerance) on a
/// run's mesh.
pub struct InSitu(DefectObserver);

impl InSitu {
    /// An observer of fields on `topology` (`Simulation::topology`).
    pub fn new(topology: MeshTopology) -> Self {
        Self(DefectObserver::new(
            topology,
            TrackParams::default().core_tolerance,
        ))
    }
}

impl Observer for InSitu {
    fn observe(&mut self, p: &Probe<'_>) -> Result<&proto::DefectObservation, String> {
        self.0
            .observe(p.t, p.step, (p.x_o[0], p.x_o[1]), p.x, p.y, p.d11, p.d12)
            .map_err(|e| {
                format!(
                    "in-situ defect detection at t = {} (step {}): {e}",
                    p.t, p.step
                )
            })
    }
}
