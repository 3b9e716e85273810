//! Unit tests of the solver's pieces, each alone: the closure and its
//! alternatives, the homogeneous dynamics, the container geometry, the mesh,
//! the SBDF2 scheme on ODEs with exact solutions, the nodal projection onto
//! the physical set.

mod closure_alternatives;
mod closure_bingham;
mod closure_homogeneous;
mod closure_quadrature;
mod failure_modes;
mod geometry;
mod mesh;
mod positivity;
mod sbdf2;
