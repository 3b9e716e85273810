//! D carried from a recorded mesh onto another: a run that starts from a
//! recorded state (`initial.from`) at a different resolution.
//!
//! Each node of the new mesh is located in the recorded one
//! ([`Mesh::locate`]: the same container and object centre, so the same
//! fluid) and D there is the recorded element's tensor-product polynomial
//! on its GLL nodes, the interpolant the solver evolved. Between nodes that
//! polynomial can dip below the physical set (lam1 < 0 across a steep
//! feature); such values are projected onto it, as the solver does at its
//! nodes, and counted. On the same mesh the recorded nodal values are
//! copied, bit for bit.

use crate::geometry::Vec2;
use crate::mesh::Mesh;
use crate::nematic::{lam1_of, project_onto_physical};
use activenem_ground::element::Lagrange1d;

/// A recorded D field with the mesh and object centre it lives on.
#[derive(Debug, Clone)]
pub struct RecordedD {
    /// The recording's mesh.
    pub mesh: Mesh,
    /// The object centre of the recorded frame.
    pub x_o: Vec2,
    /// `D11` at the recorded mesh's nodes.
    pub d11: Vec<f64>,
    /// `D12` at the recorded mesh's nodes.
    pub d12: Vec<f64>,
}

/// D of `source` at the nodes of `target` (placed for the source's object
/// centre), into `d11`, `d12`; returns how many values were projected onto
/// the physical set. Errors name a node outside the recorded fluid or a
/// recorded field of the wrong length.
pub fn transfer_d(
    source: &RecordedD,
    target: &Mesh,
    d11: &mut [f64],
    d12: &mut [f64],
) -> Result<usize, String> {
    let n_src = source.mesh.n_nodes();
    if source.d11.len() != n_src || source.d12.len() != n_src {
        return Err(format!(
            "the recorded D has {} and {} values, its mesh {n_src} nodes",
            source.d11.len(),
            source.d12.len()
        ));
    }
    if *target == source.mesh {
        d11.copy_from_slice(&source.d11);
        d12.copy_from_slice(&source.d12);
        return Ok(0);
    }
    let k = source.mesh.k;
    let basis = Lagrange1d::gll(k);
    let (mut va, mut vb, mut der) = (vec![0.0; k + 1], vec![0.0; k + 1], vec![0.0; k + 1]);
    let (x, y) = target.node_positions(source.x_o);
    let mut projected = 0;
    for (g, (&px, &py)) in x.iter().zip(&y).enumerate() {
        let (e, xi, eta) = source.mesh.locate(source.x_o, [px, py]).ok_or_else(|| {
            format!("node {g} at ({px:.6}, {py:.6}) is outside the recorded mesh's fluid")
        })?;
        basis.eval(xi, &mut va, &mut der);
        basis.eval(eta, &mut vb, &mut der);
        let (mut a, mut b) = (0.0, 0.0);
        for (j, wj) in vb.iter().enumerate() {
            for (i, wi) in va.iter().enumerate() {
                let n = source.mesh.global_node(e, i, j);
                a += wi * wj * source.d11[n];
                b += wi * wj * source.d12[n];
            }
        }
        if lam1_of(a, b) < 0.0 {
            (a, b) = project_onto_physical(a, b);
            projected += 1;
        }
        d11[g] = a;
        d12[g] = b;
    }
    Ok(projected)
}
