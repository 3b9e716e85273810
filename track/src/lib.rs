//! Defect tracking: director field, winding numbers, defect cores, linking over
//! frames, event classification. Depends on `activenem-schemas`, never on the solver.
//!
//! The entry point is [`track_recording`], which reads `run.mcap` and writes
//! the `object`, `defects`, `tracks` and `events` tables. The pieces:
//!
//! * [`director`]: director angle, lam1, wrapped increments in half-units;
//! * [`edges`]: the windings of the element polynomial along every edge;
//! * [`detect`]: charges of every sub-cell, of the object and of the wall,
//!   and the charge identity `sum of cells = m_wall - m_o`; a field that
//!   is isotropic at every node (no director) has none of these;
//! * [`cores`]: defect cores by Newton's method in the element interpolant,
//!   lam1 there and the orientation of `+1/2` defects;
//! * [`observe`]: the defects of one field as a `/defects` message (the
//!   simulation records them while it runs; `track` makes them from frames);
//! * [`assign`], [`link`]: gated minimum-distance assignment into tracks;
//! * [`events`]: classification of births and deaths, with charge balance;
//! * [`pipeline`]: the tables; [`bench`]: the frame rate; [`synth`]:
//!   synthetic fields with known answers.

pub mod assign;
pub mod bench;
pub mod cores;
pub mod detect;
pub mod director;
pub mod edges;
pub mod error;
pub mod events;
pub mod geometry;
pub mod link;
pub mod observe;
pub mod params;
pub mod pipeline;
pub mod synth;

pub use detect::{Charges, DIRECTOR_GAP_MIN, Defect, FrameAnalyzer, FrameDefects, FrameError};
pub use error::TrackError;
pub use observe::DefectObserver;
pub use params::TrackParams;
pub use pipeline::{
    FrameTracker, TrackOutput, TrackSummary, track_frames, track_frames_until, track_recording,
    track_recording_until,
};
