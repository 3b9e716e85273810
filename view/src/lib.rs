//! Replay of recorded activenem runs in Rerun: `activenem view run.mcap
//! [--tables DIR] [--save run.rrd | --spawn]`.
//!
//! * [`input`]: opens a recording and, optionally, the track tables;
//! * [`scene`]: what is drawn, as plain Rust values (the fluid mesh split
//!   into GLL sub-cells, colour maps, director segments, outlines);
//! * `rrd` (feature `rerun`): logs a run to Rerun (a `.rrd` file or a
//!   spawned viewer) and reads a `.rrd` back with Rerun's own decoder.
//!
//! Without the feature the crate does not depend on Rerun at all, so the
//! workspace builds and tests without it (Rerun costs about 8 minutes cold).
//! Rerun brings its own arrow; we exchange data with it only as plain Rust
//! values, never as arrow arrays.

pub mod input;
#[cfg(feature = "rerun")]
pub mod rrd;
pub mod scene;

pub use input::{Run, Tables, ViewError};
