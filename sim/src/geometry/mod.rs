//! The container geometry of [`activenem_ground::geometry`], re-exported
//! where the solver's modules look for it.

pub use activenem_ground::geometry::{Container, GeometryError, RayHit, Vec2, norm, unit};
