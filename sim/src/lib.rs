//! The solver: containers, the moving O-grid, spectral elements, the Bingham
//! closure, the Stokes solve with a rigid object, and the D time stepping.
//!
//! Numerical kernels here never touch files or the command line.

pub mod closure;
pub use closure::homogeneous;
