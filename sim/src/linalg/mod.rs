//! General linear algebra, independent of the equations: restarted GMRES
//! with a right preconditioner and the dot product the solvers share
//! ([`krylov`]), and the sparse direct factorizations on faer (LU, LDL^T
//! with fixed signs, a fill-reducing order computed once and the permuted
//! lower triangle gathered in place, supernodal triangular solves:
//! [`sparse`]). The Stokes solver and the D operator both build on these.

// Dense index loops are the clearest form for the Hessenberg updates.
#![allow(clippy::needless_range_loop)]

pub(crate) mod krylov;
pub(crate) mod sparse;

pub(crate) use krylov::{Gmres, dot};
pub use sparse::LinearSolver;
pub(crate) use sparse::{LdltState, LuState, PermutedLower};
