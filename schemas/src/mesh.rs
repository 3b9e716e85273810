//! The recorded O-grid topology: the numbering of
//! [`activenem_ground::ogrid`] (the module docs there), as written to and
//! read from a recording.

use crate::proto;
use activenem_ground::ogrid::{OGrid, Resolution};

/// Connectivity of an O-grid; see the module docs for the numbering.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshTopology {
    /// Element order k.
    pub order: u32,
    /// Elements around the object.
    pub n_theta: u32,
    /// Elements along each ray.
    pub n_r: u32,
    /// (k+1)^2 node indices per element, in local order.
    pub elements: Vec<u32>,
    /// Object-surface nodes, counterclockwise.
    pub object_loop: Vec<u32>,
    /// Container-wall nodes, counterclockwise.
    pub wall_loop: Vec<u32>,
}

/// A topology that does not describe an O-grid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TopologyError {
    /// Sizes out of range.
    #[error("mesh topology: {0}")]
    Invalid(String),
}

impl MeshTopology {
    /// The O-grid of order `k` with `n_theta` x `n_r` elements.
    pub fn o_grid(k: u32, n_theta: u32, n_r: u32) -> Self {
        let g = Resolution::new(k as usize, n_theta as usize, n_r as usize).grid();
        Self {
            order: k,
            n_theta,
            n_r,
            elements: g.connectivity(),
            object_loop: g.object_loop(),
            wall_loop: g.wall_loop(),
        }
    }

    /// The numbering this topology claims to follow.
    pub fn grid(&self) -> OGrid {
        Resolution::new(
            self.order as usize,
            self.n_theta as usize,
            self.n_r as usize,
        )
        .grid()
    }

    /// Angular node positions `n_theta * k`.
    pub fn n_ang(&self) -> usize {
        (self.n_theta * self.order) as usize
    }

    /// Radial node positions `n_r * k + 1`.
    pub fn n_rad(&self) -> usize {
        (self.n_r * self.order + 1) as usize
    }

    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.n_ang() * self.n_rad()
    }

    /// Number of elements.
    pub fn n_elements(&self) -> usize {
        (self.n_theta * self.n_r) as usize
    }

    /// Nodes per element, (k+1)^2.
    pub fn nodes_per_element(&self) -> usize {
        ((self.order + 1) * (self.order + 1)) as usize
    }

    /// The node indices of element `e`, in local order.
    pub fn element(&self, e: usize) -> &[u32] {
        let n = self.nodes_per_element();
        &self.elements[e * n..(e + 1) * n]
    }

    /// Checks sizes and indices, as a reader must before trusting a file.
    pub fn check(&self) -> Result<(), TopologyError> {
        let bad = |m: String| Err(TopologyError::Invalid(m));
        let res = Resolution::new(
            self.order as usize,
            self.n_theta as usize,
            self.n_r as usize,
        );
        if let Err(e) = res.validate() {
            return bad(e.to_string());
        }
        if self.elements.len() != self.n_elements() * self.nodes_per_element() {
            return bad(format!(
                "{} element entries, expected {}",
                self.elements.len(),
                self.n_elements() * self.nodes_per_element()
            ));
        }
        let n = self.n_nodes() as u32;
        if let Some(bad_index) = self
            .elements
            .iter()
            .chain(&self.object_loop)
            .chain(&self.wall_loop)
            .find(|&&i| i >= n)
        {
            return bad(format!("node index {bad_index} >= node count {n}"));
        }
        if self.object_loop.len() != self.n_ang() || self.wall_loop.len() != self.n_ang() {
            return bad("object or wall loop has the wrong length".into());
        }
        Ok(())
    }

    /// The recorded message, with the container description and object radius.
    pub fn to_proto(&self, container: &str, object_radius: f64) -> proto::MeshTopology {
        proto::MeshTopology {
            order: self.order,
            n_theta: self.n_theta,
            n_r: self.n_r,
            n_nodes: self.n_nodes() as u32,
            elements: self.elements.clone(),
            object_loop: self.object_loop.clone(),
            wall_loop: self.wall_loop.clone(),
            container: container.to_string(),
            object_radius,
        }
    }

    /// Reads a recorded message, checking it.
    pub fn from_proto(m: &proto::MeshTopology) -> Result<Self, TopologyError> {
        let t = Self {
            order: m.order,
            n_theta: m.n_theta,
            n_r: m.n_r,
            elements: m.elements.clone(),
            object_loop: m.object_loop.clone(),
            wall_loop: m.wall_loop.clone(),
        };
        t.check()?;
        if m.n_nodes as usize != t.n_nodes() {
            return Err(TopologyError::Invalid(format!(
                "n_nodes {} but the grid has {}",
                m.n_nodes,
                t.n_nodes()
            )));
        }
        Ok(t)
    }
}

#[cfg(test)]
#[allow(clippy::identity_op)]
mod tests {
    use super::*;

    #[test]
    fn o_grid_numbering() {
        let t = MeshTopology::o_grid(3, 8, 2);
        t.check().unwrap();
        assert_eq!(t.n_ang(), 24);
        assert_eq!(t.n_rad(), 7);
        assert_eq!(t.n_nodes(), 168);
        // element (e_theta = 1, e_r = 1), local (i = 2, j = 1)
        let e = t.element(1 * 2 + 1);
        assert_eq!(e[1 * 4 + 2], (3 + 1) * 7 + (3 + 2));
        // the last angular element wraps to a = 0
        let last = t.element(7 * 2);
        assert_eq!(last[3 * 4], 0);
        assert_eq!(t.object_loop[5], 5 * 7);
        assert_eq!(t.wall_loop[5], 5 * 7 + 6);
        // every node is used
        let mut used = vec![false; t.n_nodes()];
        t.elements.iter().for_each(|&i| used[i as usize] = true);
        assert!(used.iter().all(|&u| u));
    }

    #[test]
    fn proto_round_trip_and_check() {
        let t = MeshTopology::o_grid(4, 6, 3);
        let m = t.to_proto("circle:2", 1.0);
        assert_eq!(MeshTopology::from_proto(&m).unwrap(), t);
        let mut broken = m.clone();
        broken.elements[3] = 10_000;
        assert!(MeshTopology::from_proto(&broken).is_err());
        let mut short = m;
        short.elements.pop();
        assert!(MeshTopology::from_proto(&short).is_err());
    }
}
