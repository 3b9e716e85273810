//! The 3x3 resistance matrix of a held object.

use super::{Forcing, Result, RigidDof, StokesSolver};
use crate::geometry::{Container, Vec2};
use crate::mesh::Mesh;

/// Resistance matrix and the resolution it was computed at.
#[derive(Debug, Clone, PartialEq)]
pub struct Resistance {
    /// `matrix[i][j]`: force (i = 0, 1) or torque (i = 2) needed to move the
    /// object at unit `U_x` (j = 0), `U_y` (j = 1) or `Omega` (j = 2), viscosity
    /// 1 (stress `-p I + 2E`), torque about the object centre.
    pub matrix: [[f64; 3]; 3],
    /// Unknowns of the linear system.
    pub n_dofs: usize,
    /// Element order.
    pub k: usize,
    /// Elements around.
    pub n_theta: usize,
    /// Elements along each ray.
    pub n_r: usize,
    /// Largest relative residual of the three solves.
    pub residual: f64,
}

/// The resistance matrix of a circular object of radius `object_radius`
/// centred at `x_o` in `container` (passive fluid, wall at rest).
pub fn resistance_matrix(
    container: Container,
    object_radius: f64,
    x_o: Vec2,
    k: usize,
    n_theta: usize,
    n_r: usize,
    grading: f64,
) -> Result<Resistance> {
    let mesh = Mesh::new(container, object_radius, k, n_theta, n_r, grading)?;
    resistance_on(mesh, x_o)
}

/// The resistance matrix on a given mesh (any ray layout) at `x_o`.
pub fn resistance_on(mesh: Mesh, x_o: Vec2) -> Result<Resistance> {
    let (k, n_theta, n_r) = (mesh.k, mesh.n_theta, mesh.n_r);
    let mut s = StokesSolver::new(mesh, None, x_o)?;
    s.set_rigid([RigidDof::Prescribed(0.0); 3]);
    s.assemble(&Forcing::default())?;
    s.factor()?;
    let mut matrix = [[0.0; 3]; 3];
    let mut residual: f64 = 0.0;
    for j in 0..3 {
        let mut d = [RigidDof::Prescribed(0.0); 3];
        d[j] = RigidDof::Prescribed(1.0);
        s.set_rigid(d);
        s.solve()?;
        residual = residual.max(s.relative_residual());
        let t = s.loads().total();
        for i in 0..3 {
            matrix[i][j] = -t[i];
        }
    }
    Ok(Resistance {
        matrix,
        n_dofs: s.n_dofs(),
        k,
        n_theta,
        n_r,
        residual,
    })
}
