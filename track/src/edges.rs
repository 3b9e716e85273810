//! Windings of the element polynomial: the wrapped increments of the
//! director along every sub-cell edge, sampled on the interpolant the solver
//! evolves rather than read off the two end nodes.
//!
//! A sub-cell edge lies on a node line of its element (`xi = xi_i` or
//! `eta = eta_j`), where the tensor-product interpolant reduces to the 1-D
//! Lagrange interpolant of the `k + 1` nodes on that line:
//! `f(xi_i, eta) = sum_j f_ij l_j(eta)`. The two elements that share an
//! element edge hold the same nodes on it, so an edge's samples depend on the
//! edge alone and every edge is counted once, from its lower to its higher
//! node index (negated for the other direction). The cells' charges then
//! telescope exactly as the nodal ones do: `sum of cells = m_wall - m_o`.
//!
//! Along an edge, `D11` and `D12` are interpolated at [`SAMPLES`] - 1
//! interior points evenly spaced in the reference coordinate, and an interval
//! whose director turns by more than pi/4 is bisected (to [`MAX_DEPTH`]
//! levels), so that no true increment reaches pi/2 and the wrapped sum is the
//! winding of the polynomial. By the argument principle a sub-cell of charge
//! `+-1/2` then holds a zero of the polynomial `Q = D - I/2`: the nodal
//! angles alone can show a winding where the polynomial has none (test
//! `a_nodal_winding_without_a_zero_is_not_a_defect`).

use crate::director::{director_angle, wrap_count, wrapped_increment};
use activenem_ground::element::Lagrange1d;
use activenem_schemas::mesh::MeshTopology;
use std::collections::HashMap;
use std::f64::consts::FRAC_PI_4;

/// Sub-intervals per edge before any bisection.
pub const SAMPLES: usize = 2;

/// Bisection levels at most, for an interval over which the director turns
/// by more than pi/4.
pub const MAX_DEPTH: u32 = 12;

/// One edge between neighbouring nodes of a node line.
#[derive(Debug, Clone, Copy)]
struct Edge {
    /// Index of the line's first node in `lines` (k + 1 nodes).
    line: u32,
    /// The segment: nodes `s` and `s + 1` of the line.
    seg: u16,
    /// Whether node `s` has the lower global index (the canonical
    /// direction runs from it).
    forward: bool,
}

/// The edges of a mesh and their windings in the latest frame.
#[derive(Debug, Clone)]
pub struct EdgeWindings {
    k: usize,
    basis: Lagrange1d,
    lines: Vec<u32>,
    edges: Vec<Edge>,
    index: HashMap<(u32, u32), u32>,
    /// Per element, per sub-cell `(i, j)` (index `j k + i`), its four edges
    /// in loop order with the sign of the loop's direction.
    cells: Vec<[(u32, i8); 4]>,
    /// Basis values at each segment's interior samples:
    /// `[(seg * (SAMPLES - 1) + s) * (k + 1) + basis]`, in the segment's
    /// increasing reference coordinate.
    tab: Vec<f64>,
    /// Each edge's count in its canonical direction, this frame.
    counts: Vec<i32>,
    val: Vec<f64>,
    der: Vec<f64>,
}

impl EdgeWindings {
    /// The edges of `topology`.
    pub fn new(topology: &MeshTopology) -> Self {
        let k = topology.order as usize;
        let np = k + 1;
        let per = topology.nodes_per_element();
        let basis = Lagrange1d::gll(k);
        let mut lines = Vec::new();
        let mut edges = Vec::new();
        let mut index: HashMap<(u32, u32), u32> = HashMap::new();
        let mut cells = Vec::with_capacity(topology.elements.len() / per * k * k);
        let mut add = |line: &[u32], s: usize, lines: &mut Vec<u32>| -> (u32, i8) {
            let (p, q) = (line[s], line[s + 1]);
            let key = (p.min(q), p.max(q));
            let id = *index.entry(key).or_insert_with(|| {
                let start = lines.len() as u32;
                lines.extend_from_slice(line);
                edges.push(Edge {
                    line: start,
                    seg: s as u16,
                    forward: p < q,
                });
                (edges.len() - 1) as u32
            });
            (id, if p < q { 1 } else { -1 })
        };
        let mut radial = vec![0u32; np];
        let mut angular = vec![0u32; np];
        for nodes in topology.elements.chunks_exact(per) {
            for j in 0..k {
                for i in 0..k {
                    // the loop (i, j) -> (i+1, j) -> (i+1, j+1) -> (i, j+1)
                    for (r, v) in radial.iter_mut().enumerate() {
                        *v = nodes[j * np + r];
                    }
                    let e0 = add(&radial, i, &mut lines);
                    for (a, v) in angular.iter_mut().enumerate() {
                        *v = nodes[a * np + i + 1];
                    }
                    let e1 = add(&angular, j, &mut lines);
                    for (r, v) in radial.iter_mut().enumerate() {
                        *v = nodes[(j + 1) * np + r];
                    }
                    let e2 = add(&radial, i, &mut lines);
                    for (a, v) in angular.iter_mut().enumerate() {
                        *v = nodes[a * np + i];
                    }
                    let e3 = add(&angular, j, &mut lines);
                    // e2 and e3 are walked backwards: (i+1, j+1) -> (i, j+1)
                    // and (i, j+1) -> (i, j)
                    cells.push([e0, e1, (e2.0, -e2.1), (e3.0, -e3.1)]);
                }
            }
        }
        let mut tab = vec![0.0; k * (SAMPLES - 1) * np];
        let mut der = vec![0.0; np];
        for s in 0..k {
            let (a, b) = (basis.nodes[s], basis.nodes[s + 1]);
            for m in 1..SAMPLES {
                let x = a + (b - a) * m as f64 / SAMPLES as f64;
                let o = (s * (SAMPLES - 1) + m - 1) * np;
                basis.eval(x, &mut tab[o..o + np], &mut der);
            }
        }
        let n_edges = edges.len();
        Self {
            k,
            basis,
            lines,
            edges,
            index,
            cells,
            tab,
            counts: vec![0; n_edges],
            val: vec![0.0; np],
            der,
        }
    }

    /// The director angle of the interpolant at reference coordinate `x` of
    /// the line starting at `lines[start]`.
    fn angle_at(&mut self, start: usize, x: f64, d11: &[f64], d12: &[f64]) -> f64 {
        self.basis.eval(x, &mut self.val, &mut self.der);
        let (mut a, mut b) = (0.0, 0.0);
        for (r, &w) in self.val.iter().enumerate() {
            let g = self.lines[start + r] as usize;
            a += w * d11[g];
            b += w * d12[g];
        }
        director_angle(a, b)
    }

    /// The wrap count from `(xa, ta)` to `(xb, tb)` along a line, bisected
    /// while the increment exceeds pi/4.
    fn count_between(
        &mut self,
        start: usize,
        (xa, ta): (f64, f64),
        (xb, tb): (f64, f64),
        depth: u32,
        (d11, d12): (&[f64], &[f64]),
    ) -> i32 {
        if depth >= MAX_DEPTH || wrapped_increment(ta, tb).abs() <= FRAC_PI_4 {
            return wrap_count(ta, tb);
        }
        let xm = 0.5 * (xa + xb);
        let tm = self.angle_at(start, xm, d11, d12);
        self.count_between(start, (xa, ta), (xm, tm), depth + 1, (d11, d12))
            + self.count_between(start, (xm, tm), (xb, tb), depth + 1, (d11, d12))
    }

    /// Counts every edge of the frame with nodal angles `theta` and nodal
    /// `D11`, `D12`.
    pub fn update(&mut self, theta: &[f64], d11: &[f64], d12: &[f64]) {
        let np = self.k + 1;
        let mut samples = [(0.0f64, 0.0f64); SAMPLES + 1];
        for e in 0..self.edges.len() {
            let Edge { line, seg, forward } = self.edges[e];
            let (start, s) = (line as usize, seg as usize);
            let (a, b) = (self.basis.nodes[s], self.basis.nodes[s + 1]);
            samples[0] = (a, theta[self.lines[start + s] as usize]);
            samples[SAMPLES] = (b, theta[self.lines[start + s + 1] as usize]);
            for (m, sample) in samples.iter_mut().enumerate().take(SAMPLES).skip(1) {
                let o = (s * (SAMPLES - 1) + m - 1) * np;
                let (mut u, mut v) = (0.0, 0.0);
                for r in 0..np {
                    let g = self.lines[start + r] as usize;
                    u += self.tab[o + r] * d11[g];
                    v += self.tab[o + r] * d12[g];
                }
                *sample = (
                    a + (b - a) * m as f64 / SAMPLES as f64,
                    director_angle(u, v),
                );
            }
            if !forward {
                samples.reverse();
            }
            let mut c = 0;
            for w in 0..SAMPLES {
                c += self.count_between(start, samples[w], samples[w + 1], 0, (d11, d12));
            }
            self.counts[e] = c;
        }
    }

    /// The charge of sub-cell `(i, j)` of element `e` in half-units, from
    /// the last [`EdgeWindings::update`].
    pub fn cell_half_charge(&self, e: usize, i: usize, j: usize) -> i32 {
        let c = &self.cells[(e * self.k + j) * self.k + i];
        -c.iter()
            .map(|&(id, sign)| i32::from(sign) * self.counts[id as usize])
            .sum::<i32>()
    }

    /// The charge of a closed loop of neighbouring nodes (each consecutive
    /// pair an edge of the mesh, the last joined to the first), in
    /// half-units; None if a pair is not an edge.
    pub fn loop_half_charge(&self, nodes: &[u32]) -> Option<i32> {
        let n = nodes.len();
        let mut sum = 0;
        for i in 0..n {
            let (p, q) = (nodes[i], nodes[(i + 1) % n]);
            let id = *self.index.get(&(p.min(q), p.max(q)))?;
            let c = self.counts[id as usize];
            sum += if p < q { c } else { -c };
        }
        Some(-sum)
    }
}
