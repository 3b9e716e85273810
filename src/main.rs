//! The `activenem` command line.
fn main() {}
