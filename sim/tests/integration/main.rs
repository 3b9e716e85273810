//! Integration tests: the Stokes solver with the object, the coupled nematic
//! stepper, whole simulations (restart, reuse, writers), the sharply aligned
//! model, and the long validations (`--ignored`).

mod aligned;
mod defect_regime;
mod nematic;
mod simulation;
mod stokes;
mod stokes_bench;
mod validation;
