//! The domain primitives of activenem, each defined once, with no
//! dependencies: every other crate (the scenario schema, the solver, the
//! tracker, the analysis and the CLI) uses these and defines none of its
//! own.
//!
//! - [`geometry`]: the container wall ([`geometry::Container`]): ray
//!   queries with exact derivatives, normals, curvature, signed distance,
//!   its text form (`circle:2`, ...) and its validity check.
//! - [`element`]: the reference element: Gauss and Gauss-Lobatto-Legendre
//!   points and weights, the Lagrange basis on them.
//! - [`ogrid`]: how the O-grid's nodes and elements are numbered
//!   ([`ogrid::OGrid`]), and the one [`ogrid::Resolution`] with the ranges
//!   every stage accepts.
//! - [`tensor`]: the orientation tensor's smaller eigenvalue, order and
//!   director angle.

pub mod element;
pub mod geometry;
pub mod ogrid;
pub mod tensor;
