//! Defect observations: what the detector finds in one field, as the
//! `/defects` message ([`proto::DefectObservation`]). The simulation makes
//! them while it runs (every `run.defect_every` steps, through
//! [`DefectObserver`]), `track` makes the same from each frame, and
//! [`crate::pipeline::FrameTracker`] links both kinds in step order.

use crate::detect::{FrameAnalyzer, FrameDefects, FrameError};
use crate::geometry::distance_to_loop;
use activenem_schemas::field::FieldView;
use activenem_schemas::mesh::MeshTopology;
use activenem_schemas::proto;

/// Finds the defects of fields on one mesh, reusing its buffers and its
/// message from field to field.
#[derive(Debug, Clone)]
pub struct DefectObserver {
    analyzer: FrameAnalyzer,
    core_tolerance: f64,
    msg: proto::DefectObservation,
}

impl DefectObserver {
    /// An observer of fields on `topology` whose cores are found to
    /// `core_tolerance` on `|D - I/2|`.
    pub fn new(topology: MeshTopology, core_tolerance: f64) -> Self {
        let mut analyzer = FrameAnalyzer::new(topology);
        analyzer.set_core_tolerance(core_tolerance);
        Self {
            analyzer,
            core_tolerance,
            msg: proto::DefectObservation::default(),
        }
    }

    /// The mesh.
    pub fn topology(&self) -> &MeshTopology {
        self.analyzer.topology()
    }

    /// The detector's full result for the last field observed.
    pub fn result(&self) -> &FrameDefects {
        self.analyzer.result()
    }

    /// The defects of the field `f`.
    pub fn observe(&mut self, f: &FieldView<'_>) -> Result<&proto::DefectObservation, FrameError> {
        let (x, y) = (f.x, f.y);
        self.analyzer.analyze(x, y, f.d11, f.d12)?;
        let (found, topo) = (self.analyzer.result(), self.analyzer.topology());
        let ch = found.charges;
        let m = &mut self.msg;
        m.t = f.t;
        m.step = f.step;
        m.x_o = f.x_o.0;
        m.y_o = f.x_o.1;
        m.half_o = ch.half_o;
        m.half_wall = ch.half_wall;
        m.n_plus = ch.n_plus;
        m.n_minus = ch.n_minus;
        m.n_other = ch.n_other;
        m.identity_holds = ch.identity_holds();
        m.isotropic = ch.isotropic;
        m.lam1_min = found.lam1_min;
        m.lam1_max = found.lam1_max;
        m.core_tolerance = self.core_tolerance;
        m.defects.clear();
        m.defects.extend(found.defects.iter().map(|d| {
            let (cx, cy) = (d.core.x, d.core.y);
            proto::ObservedDefect {
                half_charge: d.half_charge,
                x: cx,
                y: cy,
                lam1: d.core.lam1,
                orientation: d.orientation().unwrap_or(f64::NAN),
                converged: d.core.refined,
                d_object: distance_to_loop(cx, cy, &topo.object_loop, x, y),
                d_wall: distance_to_loop(cx, cy, &topo.wall_loop, x, y),
            }
        }));
        Ok(&self.msg)
    }
}
