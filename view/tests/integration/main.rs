//! Integration tests of the Rerun replay: inputs always, the replay with the
//! feature `rerun`.

mod common;
mod inputs;
mod replay;
