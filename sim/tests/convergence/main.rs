//! Convergence tests: the Stokes discretisation against a manufactured
//! solution, exponential in k.

mod stokes_mms;
