//! Integration tests of the tracker: detection on synthetic fields, sequences,
//! inputs, rate and determinism.

mod detection;
mod in_situ;
mod inputs;
mod rate_and_determinism;
mod regression;
mod sequences;
