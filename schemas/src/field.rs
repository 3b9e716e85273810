//! The field at one step, borrowed: what the solver hands its probes while
//! it runs and what the tracker reads, from the solver's state or from a
//! recorded frame. Nothing is copied.

use crate::proto;

/// Time, object centre, node coordinates and D at the nodes of one step.
#[derive(Debug, Clone, Copy)]
pub struct FieldView<'a> {
    /// Simulated time.
    pub t: f64,
    /// Step index.
    pub step: u64,
    /// Object centre.
    pub x_o: (f64, f64),
    /// Node coordinates x (the mesh moves with the object).
    pub x: &'a [f64],
    /// Node coordinates y.
    pub y: &'a [f64],
    /// D11 at the nodes.
    pub d11: &'a [f64],
    /// D12 at the nodes.
    pub d12: &'a [f64],
}

impl<'a> FieldView<'a> {
    /// The field of a recorded frame.
    pub fn of_frame(f: &'a proto::Frame) -> Self {
        Self {
            t: f.t,
            step: f.step,
            x_o: (f.x_o, f.y_o),
            x: &f.x,
            y: &f.y,
            d11: &f.d11,
            d12: &f.d12,
        }
    }
}
