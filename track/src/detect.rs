//! Defect detection on one frame: director angles at the nodes, the winding
//! of every sub-cell, the object's and the wall's charges, and the cores.
//!
//! Each element of order `k` is cut into its `k x k` sub-cells, the
//! quadrilaterals between neighbouring GLL nodes, so that two defects in one
//! element are seen separately. Windings are those of the element polynomial
//! along each edge ([`crate::edges`]), not of the nodal angles alone. A
//! sub-cell's loop is
//! `(i, j) -> (i+1, j) -> (i+1, j+1) -> (i, j+1)` in local node indices, which
//! is counterclockwise because the element map is positively oriented (i
//! radial outward, j angular counterclockwise). Interior edges then cancel,
//! and what is left is the wall loop counterclockwise and the object loop
//! clockwise:
//!
//! ```text
//! sum over sub-cells of the charge = m_wall - m_o,
//! ```
//!
//! with `m_o` and `m_wall` the windings along `object_loop` and `wall_loop`
//! (both counterclockwise). Charges are counted in integer half-units (see
//! [`crate::director`]), so the identity is exact and is checked on every
//! frame.

use crate::cores::{Core, CoreFinder};
use crate::director::{director_angle, edge_count, lam1, loop_half_charge};
use crate::edges::EdgeWindings;
use activenem_schemas::mesh::MeshTopology;

/// A defect found in one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Defect {
    /// Charge in half-units: `+1` for `+1/2`, `-1` for `-1/2`.
    pub half_charge: i32,
    /// Element index.
    pub element: u32,
    /// Sub-cell radial index within the element.
    pub cell_i: u32,
    /// Sub-cell angular index within the element.
    pub cell_j: u32,
    /// The core.
    pub core: Core,
}

impl Defect {
    /// Charge as a number, `half_charge / 2`.
    pub fn charge(&self) -> f64 {
        0.5 * self.half_charge as f64
    }

    /// Orientation of a `+1/2` defect (see [`crate::cores`]), `None` otherwise.
    pub fn orientation(&self) -> Option<f64> {
        (self.half_charge == 1).then_some(self.core.div_q_angle)
    }
}

/// Charges of one frame, in half-units.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Charges {
    /// Winding along the object surface, counterclockwise.
    pub half_o: i32,
    /// Winding along the container wall, counterclockwise.
    pub half_wall: i32,
    /// Sum of every sub-cell's winding.
    pub half_cells: i32,
    /// Number of `+1/2` sub-cells.
    pub n_plus: u32,
    /// Number of `-1/2` sub-cells.
    pub n_minus: u32,
    /// Number of sub-cells with any other nonzero charge (should be 0).
    pub n_other: u32,
    /// Whether the frame has no director: D isotropic to within
    /// [`DIRECTOR_GAP_MIN`] at every node. Its windings are then rounding
    /// noise, so its charges are undefined and every count is 0.
    pub isotropic: bool,
}

impl Charges {
    /// `m_o`; NaN in a frame without a director.
    pub fn m_o(&self) -> f64 {
        charge(self.half_o, self.isotropic)
    }

    /// `m_wall`; NaN in a frame without a director.
    pub fn m_wall(&self) -> f64 {
        charge(self.half_wall, self.isotropic)
    }

    /// Whether `sum of cell charges = m_wall - m_o` holds; true in a frame
    /// without a director, which has no charges to check.
    pub fn identity_holds(&self) -> bool {
        self.half_cells == self.half_wall - self.half_o
    }
}

/// A frame that cannot be analysed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FrameError {
    /// An array has the wrong length.
    #[error("array `{name}` has {found} entries, the mesh has {expected} nodes")]
    Length {
        /// Which array.
        name: &'static str,
        /// Its length.
        found: usize,
        /// The node count.
        expected: usize,
    },
    /// A value is NaN or infinite.
    #[error("array `{name}` holds a non-finite value at node {node}")]
    NonFinite {
        /// Which array.
        name: &'static str,
        /// The node.
        node: usize,
    },
    /// D at a node is not an orientation tensor (an eigenvalue below 0).
    #[error(
        "D at node {node} has the eigenvalue lam1 = {lam1:.3e} < 0: not an orientation tensor (the solver never records one below -1e-12)"
    )]
    Unphysical {
        /// The node.
        node: usize,
        /// Its smaller eigenvalue.
        lam1: f64,
    },
    /// The frame's time is not after the previous frame's (or is NaN).
    #[error(
        "time t = {t} is not after the previous frame's t = {previous} (-inf before the first)"
    )]
    TimeNotIncreasing {
        /// This frame's time.
        t: f64,
        /// The previous frame's.
        previous: f64,
    },
}

/// lam1 below which a recorded D is refused (the solver's nodal guard stops
/// at -1e-12; the margin allows for other writers' rounding).
pub const LAM1_FLOOR: f64 = -1e-9;

/// A charge counted in half-units as a number: `half / 2`, NaN when the
/// field has no director (`isotropic`), whose windings are undefined.
pub fn charge(half: i32, isotropic: bool) -> f64 {
    if isotropic {
        f64::NAN
    } else {
        0.5 * f64::from(half)
    }
}

/// Eigenvalue gap `lam2 - lam1 = 1 - 2 lam1` below which, at every node, a
/// field has no director. There D is I/2 to the solver's accuracy and the
/// director angle is rounding noise: in the paper's isotropic regime (the
/// limit cycle's `zeta` ramped to 0.05, `lc_zeta_005` of the validation
/// suite) the nodal windings turn into spurious "defects" (up to 36, and
/// m_o = -4) once the largest gap over the nodes falls to 1.2e-12, while at
/// 3.6e-11 they are still all 0. The floor lies well above that noise and
/// far below any ordered field. It applies to the frame as a whole: a single
/// node at D = I/2 (a defect core on a node) keeps its neighbours' windings,
/// which the element polynomial gives. Test: `isotropic_field_has_no_charges`.
pub const DIRECTOR_GAP_MIN: f64 = 1e-9;

/// Everything found in one frame.
#[derive(Debug, Clone, Default)]
pub struct FrameDefects {
    /// The charges.
    pub charges: Charges,
    /// The `+-1/2` defects, in element and sub-cell order.
    pub defects: Vec<Defect>,
    /// Sub-cells of any other nonzero charge: (element, i, j, half-charge).
    pub other: Vec<(u32, u32, u32, i32)>,
    /// Largest lam1 over the nodes.
    pub lam1_max: f64,
    /// Smallest lam1 over the nodes.
    pub lam1_min: f64,
    /// Sub-cells whose winding through the nodal angles alone differs from
    /// the polynomial's (the nodal count would report these).
    pub nodal_disagreements: u32,
}

/// Analyses frames on one mesh, reusing its buffers from frame to frame.
#[derive(Debug, Clone)]
pub struct FrameAnalyzer {
    topology: MeshTopology,
    theta: Vec<f64>,
    finder: CoreFinder,
    edges: EdgeWindings,
    result: FrameDefects,
}

impl FrameAnalyzer {
    /// An analyser for frames on `topology` (which should pass
    /// [`MeshTopology::check`]).
    pub fn new(topology: MeshTopology) -> Self {
        let n = topology.n_nodes();
        let k = topology.order as usize;
        Self {
            theta: vec![0.0; n],
            finder: CoreFinder::new(k),
            edges: EdgeWindings::new(&topology),
            topology,
            result: FrameDefects::default(),
        }
    }

    /// Sets Newton's tolerance on `|D - I/2|` at cores.
    pub fn set_core_tolerance(&mut self, tolerance: f64) {
        self.finder.tolerance = tolerance;
    }

    /// The mesh.
    pub fn topology(&self) -> &MeshTopology {
        &self.topology
    }

    /// The director angles of the last analysed frame.
    pub fn theta(&self) -> &[f64] {
        &self.theta
    }

    /// The result of the last analysed frame.
    pub fn result(&self) -> &FrameDefects {
        &self.result
    }

    /// Analyses one frame given node coordinates and `D11`, `D12` at nodes.
    pub fn analyze(
        &mut self,
        x: &[f64],
        y: &[f64],
        d11: &[f64],
        d12: &[f64],
    ) -> Result<&FrameDefects, FrameError> {
        let n = self.topology.n_nodes();
        for (name, a) in [("x", x), ("y", y), ("d11", d11), ("d12", d12)] {
            if a.len() != n {
                return Err(FrameError::Length {
                    name,
                    found: a.len(),
                    expected: n,
                });
            }
            if let Some(node) = a.iter().position(|v| !v.is_finite()) {
                return Err(FrameError::NonFinite { name, node });
            }
        }
        let mut lam1_max = f64::NEG_INFINITY;
        let (mut lam1_min, mut worst) = (f64::INFINITY, 0);
        for (node, ((t, &a), &b)) in self.theta.iter_mut().zip(d11).zip(d12).enumerate() {
            *t = director_angle(a, b);
            let l = lam1(a, b);
            lam1_max = lam1_max.max(l);
            if l < lam1_min {
                (lam1_min, worst) = (l, node);
            }
        }
        if lam1_min < LAM1_FLOOR {
            return Err(FrameError::Unphysical {
                node: worst,
                lam1: lam1_min,
            });
        }
        let r = &mut self.result;
        r.defects.clear();
        r.other.clear();
        r.lam1_max = lam1_max;
        r.lam1_min = lam1_min;
        // no director anywhere (1 - 2 lam1_min is the largest gap)
        if 1.0 - 2.0 * lam1_min < DIRECTOR_GAP_MIN {
            r.charges = Charges {
                isotropic: true,
                ..Charges::default()
            };
            r.nodal_disagreements = 0;
            return Ok(&self.result);
        }
        let theta = &self.theta;
        self.edges.update(theta, d11, d12);
        // a checked topology's loops are chains of mesh edges; the nodal
        // count stands in for one that is not
        let along = |lp: &[u32]| {
            self.edges
                .loop_half_charge(lp)
                .unwrap_or_else(|| loop_half_charge(theta, lp))
        };
        let mut ch = Charges {
            half_o: along(&self.topology.object_loop),
            half_wall: along(&self.topology.wall_loop),
            ..Charges::default()
        };
        let mut disagreements = 0;
        let k = self.topology.order as usize;
        let np = k + 1;
        let per = self.topology.nodes_per_element();
        for (e, nodes) in self.topology.elements.chunks_exact(per).enumerate() {
            let mut loaded = false;
            for j in 0..k {
                for i in 0..k {
                    let n00 = nodes[j * np + i];
                    let n10 = nodes[j * np + i + 1];
                    let n11 = nodes[(j + 1) * np + i + 1];
                    let n01 = nodes[(j + 1) * np + i];
                    let nodal = -(edge_count(theta, n00, n10)
                        + edge_count(theta, n10, n11)
                        + edge_count(theta, n11, n01)
                        + edge_count(theta, n01, n00));
                    let h = self.edges.cell_half_charge(e, i, j);
                    disagreements += u32::from(nodal != h);
                    if h == 0 {
                        continue;
                    }
                    ch.half_cells += h;
                    if h.abs() != 1 {
                        ch.n_other += 1;
                        r.other.push((e as u32, i as u32, j as u32, h));
                        continue;
                    }
                    if h > 0 {
                        ch.n_plus += 1;
                    } else {
                        ch.n_minus += 1;
                    }
                    if !loaded {
                        self.finder.load(nodes, x, y, d11, d12);
                        loaded = true;
                    }
                    let core = self.finder.find(i, j);
                    r.defects.push(Defect {
                        half_charge: h,
                        element: e as u32,
                        cell_i: i as u32,
                        cell_j: j as u32,
                        core,
                    });
                }
            }
        }
        r.charges = ch;
        r.nodal_disagreements = disagreements;
        Ok(&self.result)
    }
}
