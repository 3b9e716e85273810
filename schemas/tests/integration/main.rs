//! Integration tests of the data contract: scenarios, recordings, tables, and
//! what Python's mcap and pyarrow read back.

mod interop;
mod recording;
mod scenario;
mod tables;
