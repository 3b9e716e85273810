//! The O-grid: how its nodes and elements are numbered, and the resolutions
//! every stage accepts.
//!
//! The fluid region between the object and the container is covered by
//! `n_theta` x `n_r` curved quadrilaterals of order `k`: `n_theta` around the
//! object, `n_r` along each ray from the object surface to the wall. Nodes sit
//! at the Gauss-Lobatto-Legendre points of each element
//! ([`crate::element`]), so there are
//!
//! * `n_ang = n_theta * k` angular node positions (periodic, counterclockwise),
//! * `n_rad = n_r * k + 1` radial node positions (0 on the object surface,
//!   `n_rad - 1` on the container wall),
//!
//! and the node at angular index `a`, radial index `r` has the global index
//! `a * n_rad + r` (ray-major). Element `(e_theta, e_r)` has index
//! `e_theta * n_r + e_r`; its local node `(i, j)` (i radial, outward; j
//! angular, counterclockwise) has local index `j * (k + 1) + i`, so the map
//! from the reference square is positively oriented. The solver's mesh, the
//! recorded topology and the tracker all number through [`OGrid`].

/// An element order and element counts, checked against the ranges every
/// stage accepts ([`Resolution::validate`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Resolution {
    /// Element order k.
    pub k: usize,
    /// Elements around the object.
    pub n_theta: usize,
    /// Elements along each ray.
    pub n_r: usize,
}

/// A resolution outside the accepted ranges.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ResolutionError {
    /// Which count: `k`, `n_theta` or `n_r`.
    pub name: &'static str,
    /// Its value.
    pub value: usize,
    /// The allowed range.
    pub allowed: std::ops::RangeInclusive<usize>,
}

impl std::fmt::Display for ResolutionError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} = {} is outside the allowed range {}..={}",
            self.name,
            self.value,
            self.allowed.start(),
            self.allowed.end()
        )
    }
}

impl std::error::Error for ResolutionError {}

impl Resolution {
    /// Element orders: from quadratic (the pressure is Q_(k-1), so k = 1
    /// would leave it piecewise constant, not inf-sup stable with Q_1) to
    /// the largest the Stokes solver is sized and tested for (its
    /// manufactured-solution convergence test runs k = 2..=7).
    pub const K: std::ops::RangeInclusive<usize> = 2..=7;
    /// Nodes of one element at the largest order, `(k + 1)^2`: the size of
    /// a kernel's per-element stack buffers.
    pub const MAX_ELEMENT_NODES: usize = (*Self::K.end() + 1) * (*Self::K.end() + 1);
    /// Elements around the object: at least 4 (the ray layouts need a
    /// quadrant each), at most 1024.
    pub const N_THETA: std::ops::RangeInclusive<usize> = 4..=1024;
    /// Elements along a ray.
    pub const N_R: std::ops::RangeInclusive<usize> = 1..=256;
    /// Nodes of the grid, `n_theta k (n_r k + 1)`: a run takes about 20 kB
    /// per node at k = 3 (measured peak memory of `activenem sim`: 363 MB
    /// at 18,816 nodes, 1.5 GB at 74,496), more at higher k, so 400,000
    /// nodes is about 8 GB; larger grids would abort on allocation.
    pub const NODES: std::ops::RangeInclusive<usize> = 1..=400_000;

    /// A resolution (unchecked: see [`Resolution::validate`]).
    pub const fn new(k: usize, n_theta: usize, n_r: usize) -> Self {
        Self { k, n_theta, n_r }
    }

    /// Checks every count against its range, naming the first outside,
    /// then the number of nodes they make.
    pub fn validate(&self) -> Result<(), ResolutionError> {
        let nodes = self
            .n_theta
            .saturating_mul(self.k)
            .saturating_mul(self.n_r.saturating_mul(self.k).saturating_add(1));
        for (name, value, allowed) in [
            ("k", self.k, Self::K),
            ("n_theta", self.n_theta, Self::N_THETA),
            ("n_r", self.n_r, Self::N_R),
            ("nodes (n_theta k (n_r k + 1))", nodes, Self::NODES),
        ] {
            if !allowed.contains(&value) {
                return Err(ResolutionError {
                    name,
                    value,
                    allowed,
                });
            }
        }
        Ok(())
    }

    /// The O-grid numbering of this resolution.
    pub const fn grid(&self) -> OGrid {
        OGrid {
            k: self.k,
            n_theta: self.n_theta,
            n_r: self.n_r,
        }
    }
}

/// The O-grid's numbering (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OGrid {
    /// Element order k.
    pub k: usize,
    /// Elements around the object.
    pub n_theta: usize,
    /// Elements along each ray.
    pub n_r: usize,
}

impl OGrid {
    /// Angular node positions, `n_theta * k`.
    pub const fn n_ang(&self) -> usize {
        self.n_theta * self.k
    }

    /// Radial node positions, `n_r * k + 1`.
    pub const fn n_rad(&self) -> usize {
        self.n_r * self.k + 1
    }

    /// Number of nodes.
    pub const fn n_nodes(&self) -> usize {
        self.n_ang() * self.n_rad()
    }

    /// Number of elements.
    pub const fn n_elements(&self) -> usize {
        self.n_theta * self.n_r
    }

    /// Nodes per element, `(k + 1)^2`.
    pub const fn nodes_per_element(&self) -> usize {
        (self.k + 1) * (self.k + 1)
    }

    /// The node at angular index `a` (taken modulo `n_ang`) and radial
    /// index `r`.
    pub const fn node(&self, a: usize, r: usize) -> usize {
        (a % self.n_ang()) * self.n_rad() + r
    }

    /// The global node of local node `(i, j)` (i radial, j angular) of
    /// element `e`.
    pub const fn global_node(&self, e: usize, i: usize, j: usize) -> usize {
        let (et, er) = (e / self.n_r, e % self.n_r);
        self.node(et * self.k + j, er * self.k + i)
    }

    /// Every element's nodes in local order `j (k + 1) + i`, element after
    /// element.
    pub fn connectivity(&self) -> Vec<u32> {
        let k1 = self.k + 1;
        let mut out = Vec::with_capacity(self.n_elements() * k1 * k1);
        for e in 0..self.n_elements() {
            for j in 0..k1 {
                for i in 0..k1 {
                    out.push(self.global_node(e, i, j) as u32);
                }
            }
        }
        out
    }

    /// The object-surface nodes, counterclockwise.
    pub fn object_loop(&self) -> Vec<u32> {
        (0..self.n_ang()).map(|a| self.node(a, 0) as u32).collect()
    }

    /// The container-wall nodes, counterclockwise.
    pub fn wall_loop(&self) -> Vec<u32> {
        let r = self.n_rad() - 1;
        (0..self.n_ang()).map(|a| self.node(a, r) as u32).collect()
    }
}

#[cfg(test)]
#[allow(clippy::identity_op)]
mod tests {
    use super::*;

    #[test]
    fn the_numbering_is_ray_major_and_wraps_around() {
        let g = Resolution::new(3, 8, 2).grid();
        assert_eq!((g.n_ang(), g.n_rad(), g.n_nodes()), (24, 7, 168));
        // element (e_theta = 1, e_r = 1), local (i = 2, j = 1)
        assert_eq!(g.global_node(1 * 2 + 1, 2, 1), (3 + 1) * 7 + (3 + 2));
        // the last angular element's j = k column wraps to a = 0
        assert_eq!(g.global_node(7 * 2, 0, 3), 0);
        assert_eq!(g.object_loop()[5], 5 * 7);
        assert_eq!(g.wall_loop()[5], 5 * 7 + 6);
        // every node is used, and shared nodes only along element edges
        let conn = g.connectivity();
        assert_eq!(conn.len(), 16 * 16);
        let mut used = vec![0u32; g.n_nodes()];
        conn.iter().for_each(|&i| used[i as usize] += 1);
        assert!(used.iter().all(|&u| (1..=4).contains(&u)));
    }

    #[test]
    fn resolutions_outside_the_ranges_are_named() {
        assert!(Resolution::new(3, 24, 4).validate().is_ok());
        let e = Resolution::new(8, 24, 4).validate().unwrap_err();
        assert_eq!(e.to_string(), "k = 8 is outside the allowed range 2..=7");
        assert_eq!(Resolution::new(1, 24, 4).validate().unwrap_err().name, "k");
        assert_eq!(
            Resolution::new(3, 3, 4).validate().unwrap_err().name,
            "n_theta"
        );
        assert_eq!(
            Resolution::new(3, 24, 0).validate().unwrap_err().name,
            "n_r"
        );
        // inside every count's range, but 9,443,328 nodes
        let e = Resolution::new(6, 1024, 256).validate().unwrap_err();
        assert_eq!(e.value, 9_443_328);
        assert!(e.to_string().contains("nodes"), "{e}");
        // the paper's resolution and a fine one pass
        assert!(Resolution::new(3, 32, 4).validate().is_ok());
        assert!(Resolution::new(3, 256, 32).validate().is_ok());
    }
}
