//! Record types shared by every activenem stage: the scenario (run config),
//! the mesh topology, the messages recorded in `run.mcap` ([`recording`]),
//! the Parquet tables ([`tables`]) and the field of one step
//! ([`field::FieldView`]).
//!
//! Stages talk to each other only through these types and the files they
//! describe, so a run recorded today can be tracked and analysed again with a
//! better tracker next year.

pub mod field;
pub mod mesh;
pub mod recording;
pub mod scenario;
pub mod staged;
pub mod tables;

/// Version of the recorded data contracts (MCAP messages and Parquet tables).
/// Readers accept files up to this version.
pub const SCHEMA_VERSION: u32 = 1;

/// Protobuf messages recorded in `run.mcap` (generated from
/// `proto/activenem.proto`; see that file for every field's meaning).
#[allow(missing_docs)]
pub mod proto {
    include!(concat!(env!("OUT_DIR"), "/activenem.v1.rs"));
}
