//! The solver: containers, the moving O-grid, spectral elements, the Bingham
//! closure, the Stokes solve with a rigid object, the D time stepping, and the
//! sharply aligned reduced model.
//!
//! Numerical kernels here never touch files or the command line.

pub mod aligned;
pub mod closure;
pub mod fem;
pub mod geometry;
pub mod linalg;
pub mod mesh;
pub mod nematic;
pub mod simulation;
pub mod step;
pub mod stokes;

pub use closure::homogeneous;
