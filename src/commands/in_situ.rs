//! In-situ defect tracking: the tracker's detector, run by the simulation
//! every `run.defect_every` steps, its observations recorded on `/defects`
//! (the solver does not depend on the tracker: this glue does).

use activenem_schemas::field::FieldView;
use activenem_schemas::mesh::MeshTopology;
use activenem_schemas::proto;
use activenem_sim::simulation::Observer;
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
    fn observe(&mut self, p: &FieldView<'_>) -> Result<&proto::DefectObservation, String> {
        self.0.observe(p).map_err(|e| {
            format!(
                "in-situ defect detection at t = {} (step {}): {e}",
                p.t, p.step
            )
        })
    }
}
