//! What is drawn, as plain Rust values: triangles, colours, segments, polylines.
//!
//! Nothing here depends on Rerun, so it is built and tested by a plain
//! `cargo test --workspace`; [`crate::rrd`] (feature `rerun`) only hands these
//! values to the SDK.
//!
//! Conventions: positions are `[x, y, 0]` in `f32` (the viewer's type), the
//! container is centred at the origin, and colours are `[r, g, b, a]`.

use activenem_schemas::mesh::MeshTopology;
use activenem_schemas::proto;
use std::f64::consts::PI;

/// A vertex position in the viewer's plane `z = 0`.
pub type Vec3 = [f32; 3];

/// An RGBA colour.
pub type Rgba = [u8; 4];

pub use activenem_ground::tensor::{director_angle, lam1};

/// The paper's lam1 colour map: black at 0 to green at 0.5 (clamped).
pub fn lam1_colour(l: f64) -> Rgba {
    let s = if l.is_finite() {
        (l / 0.5).clamp(0.0, 1.0)
    } else {
        0.0
    };
    [0, (255.0 * s).round() as u8, 0, 255]
}

/// A cyclic colour map for the director angle: the hue turns once as the
/// angle turns by pi (the director has no head), so `theta` and
/// `theta + pi` get the same colour.
pub fn angle_colour(theta: f64) -> Rgba {
    let h = (theta / PI).rem_euclid(1.0) * 6.0; // hue sector in [0, 6)
    let x = 1.0 - (h % 2.0 - 1.0).abs();
    let (r, g, b) = match h as u32 {
        0 => (1.0, x, 0.0),
        1 => (x, 1.0, 0.0),
        2 => (0.0, 1.0, x),
        3 => (0.0, x, 1.0),
        4 => (x, 0.0, 1.0),
        _ => (1.0, 0.0, x),
    };
    let c = |v: f64| (255.0 * v).round() as u8;
    [c(r), c(g), c(b), 255]
}

/// The fluid mesh as triangles: each order-`k` element is split into its
/// `k x k` GLL sub-cells and each sub-cell into two triangles, counterclockwise
/// (the element map is positively oriented, see [`MeshTopology`]). Vertices
/// are the mesh nodes, so a frame's node coordinates are the vertex positions.
pub fn triangles(topology: &MeshTopology) -> Vec<[u32; 3]> {
    let k = topology.order as usize;
    let mut out = Vec::with_capacity(topology.n_elements() * k * k * 2);
    for e in 0..topology.n_elements() {
        let el = topology.element(e);
        let local = |i: usize, j: usize| el[j * (k + 1) + i];
        for j in 0..k {
            for i in 0..k {
                let (a, b, c, d) = (
                    local(i, j),
                    local(i + 1, j),
                    local(i + 1, j + 1),
                    local(i, j + 1),
                );
                out.push([a, b, c]);
                out.push([a, c, d]);
            }
        }
    }
    out
}

/// Every `stride`-th node in both the angular and radial directions (the
/// object surface and the wall are always included), for director segments.
pub fn decimated_nodes(topology: &MeshTopology, stride: usize) -> Vec<u32> {
    let stride = stride.max(1);
    let (n_ang, n_rad) = (topology.n_ang(), topology.n_rad());
    let mut radial: Vec<usize> = (0..n_rad).step_by(stride).collect();
    if radial.last() != Some(&(n_rad - 1)) {
        radial.push(n_rad - 1);
    }
    (0..n_ang)
        .step_by(stride)
        .flat_map(|a| radial.iter().map(move |&r| (a * n_rad + r) as u32))
        .collect()
}

/// Checks that a frame has one value per node in every field drawn.
pub fn check_frame(topology: &MeshTopology, frame: &proto::Frame) -> Result<(), String> {
    let n = topology.n_nodes();
    for (name, len) in [
        ("x", frame.x.len()),
        ("y", frame.y.len()),
        ("d11", frame.d11.len()),
        ("d12", frame.d12.len()),
    ] {
        if len != n {
            return Err(format!(
                "field {name} has {len} values, the mesh has {n} nodes"
            ));
        }
    }
    Ok(())
}

/// What one recorded frame looks like: vertex positions and colours of the
/// fluid mesh, director segments, the object outline and the largest lam1.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameScene {
    /// Simulated time.
    pub t: f64,
    /// Object centre.
    pub centre: [f64; 2],
    /// One position per node.
    pub positions: Vec<Vec3>,
    /// lam1 colour per node.
    pub lam1_colours: Vec<Rgba>,
    /// Director-angle colour per node.
    pub angle_colours: Vec<Rgba>,
    /// Director segments (headless, centred on decimated nodes).
    pub director: Vec<[Vec3; 2]>,
    /// Object surface, closed.
    pub object_outline: Vec<Vec3>,
    /// Container wall as the mesh's outer nodes, closed.
    pub wall_outline: Vec<Vec3>,
    /// Largest lam1 over the nodes.
    pub lam1_max: f64,
}

/// Builds a frame's scene. `director_nodes` are the nodes that get a
/// segment (see [`decimated_nodes`]) of length `segment`. The frame must
/// have passed [`check_frame`].
pub fn frame_scene(
    topology: &MeshTopology,
    frame: &proto::Frame,
    director_nodes: &[u32],
    segment: f64,
) -> FrameScene {
    let pos = |i: usize| [frame.x[i] as f32, frame.y[i] as f32, 0.0];
    let positions: Vec<Vec3> = (0..topology.n_nodes()).map(pos).collect();
    let mut lam1_max = f64::NEG_INFINITY;
    let mut lam1_colours = Vec::with_capacity(positions.len());
    let mut angle_colours = Vec::with_capacity(positions.len());
    for (&a, &b) in frame.d11.iter().zip(&frame.d12) {
        let l = lam1(a, b);
        lam1_max = lam1_max.max(l);
        lam1_colours.push(lam1_colour(l));
        angle_colours.push(angle_colour(director_angle(a, b)));
    }
    let director = director_nodes
        .iter()
        .map(|&n| {
            let n = n as usize;
            let th = director_angle(frame.d11[n], frame.d12[n]);
            let (dx, dy) = (0.5 * segment * th.cos(), 0.5 * segment * th.sin());
            let (x, y) = (frame.x[n], frame.y[n]);
            [
                [(x - dx) as f32, (y - dy) as f32, 0.0],
                [(x + dx) as f32, (y + dy) as f32, 0.0],
            ]
        })
        .collect();
    let closed = |lp: &[u32]| -> Vec<Vec3> {
        lp.iter()
            .chain(lp.first())
            .map(|&i| positions[i as usize])
            .collect()
    };
    FrameScene {
        t: frame.t,
        centre: [frame.x_o, frame.y_o],
        object_outline: closed(&topology.object_loop),
        wall_outline: closed(&topology.wall_loop),
        positions,
        lam1_colours,
        angle_colours,
        director,
        lam1_max,
    }
}

/// A default director segment length: 0.8 of the mean spacing of the
/// decimated nodes along the object surface, from the first frame.
pub fn default_segment(topology: &MeshTopology, frame: &proto::Frame, stride: usize) -> f64 {
    let lp = &topology.object_loop;
    let mut perimeter = 0.0;
    for w in 0..lp.len() {
        let (p, q) = (lp[w] as usize, lp[(w + 1) % lp.len()] as usize);
        perimeter += (frame.x[q] - frame.x[p]).hypot(frame.y[q] - frame.y[p]);
    }
    0.8 * perimeter / lp.len().max(1) as f64 * stride.max(1) as f64
}

/// At most `max` points of a growing polyline, evenly strided, always ending
/// at its last point.
pub fn thinned<T: Copy>(points: &[T], max: usize) -> Vec<T> {
    let max = max.max(2);
    if points.len() <= max {
        return points.to_vec();
    }
    let stride = points.len().div_ceil(max - 1);
    let mut out: Vec<T> = points.iter().step_by(stride).copied().collect();
    if !(points.len() - 1).is_multiple_of(stride) {
        out.push(points[points.len() - 1]);
    }
    out
}

/// For each time in `times` (sorted or not), the index of the last frame at
/// or before it (`frame_times` sorted ascending), or 0 before the first.
pub fn frame_index_at(frame_times: &[f64], t: f64) -> usize {
    frame_times.partition_point(|&ft| ft <= t).saturating_sub(1)
}

/// One sample of the time series: the object's distance from the container
/// centre and its speed, from an object state.
pub fn object_series(o: &proto::ObjectState) -> (f64, f64) {
    (o.x_o.hypot(o.y_o), o.u_x.hypot(o.u_y))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangles_cover_each_element_once_counterclockwise() {
        let t = MeshTopology::o_grid(3, 8, 2);
        let tris = triangles(&t);
        assert_eq!(tris.len(), 8 * 2 * 9 * 2);
        // positions of an annulus O-grid: node (a, r) at angle a, radius 1 + r
        let (n_ang, n_rad) = (t.n_ang(), t.n_rad());
        let p = |n: u32| {
            let (a, r) = (n as usize / n_rad, n as usize % n_rad);
            let phi = 2.0 * PI * a as f64 / n_ang as f64;
            let rho = 1.0 + r as f64 / (n_rad - 1) as f64;
            (rho * phi.cos(), rho * phi.sin())
        };
        let mut area = 0.0;
        for tri in &tris {
            let (a, b, c) = (p(tri[0]), p(tri[1]), p(tri[2]));
            let twice = (b.0 - a.0) * (c.1 - a.1) - (c.0 - a.0) * (b.1 - a.1);
            assert!(twice > 0.0, "triangle {tri:?} is clockwise");
            area += 0.5 * twice;
        }
        // the polygonal annulus between radii 1 and 2 with 24 sides
        let polygon = |r: f64| 0.5 * n_ang as f64 * r * r * (2.0 * PI / n_ang as f64).sin();
        assert!(
            (area - (polygon(2.0) - polygon(1.0))).abs() < 1e-9,
            "{area}"
        );
    }

    #[test]
    fn colour_maps() {
        assert_eq!(lam1_colour(0.0), [0, 0, 0, 255]);
        assert_eq!(lam1_colour(0.5), [0, 255, 0, 255]);
        assert_eq!(lam1_colour(0.7), [0, 255, 0, 255]);
        assert_eq!(lam1_colour(f64::NAN), [0, 0, 0, 255]);
        assert_eq!(angle_colour(0.0), [255, 0, 0, 255]);
        // headless: theta and theta + pi look the same
        for th in [-1.5, -0.3, 0.2, 1.0, 1.5] {
            assert_eq!(angle_colour(th), angle_colour(th + PI));
        }
        assert_ne!(angle_colour(0.0), angle_colour(PI / 2.0));
    }

    #[test]
    fn decimation_keeps_surface_and_wall() {
        let t = MeshTopology::o_grid(3, 8, 2); // 24 x 7 nodes
        let d = decimated_nodes(&t, 2);
        assert_eq!(d.len(), 12 * 4); // a = 0, 2, .., 22; r = 0, 2, 4, 6
        assert!(d.contains(&(2 * 7 + 6)));
        assert_eq!(decimated_nodes(&t, 1).len(), t.n_nodes());
    }

    #[test]
    fn thinning_and_frame_lookup() {
        let v: Vec<u32> = (0..10).collect();
        assert_eq!(thinned(&v, 20), v);
        let th = thinned(&v, 4);
        assert!(
            th.len() <= 5 && th[0] == 0 && *th.last().unwrap() == 9,
            "{th:?}"
        );
        let ft = [0.0, 1.0, 2.0];
        assert_eq!(frame_index_at(&ft, -1.0), 0);
        assert_eq!(frame_index_at(&ft, 0.0), 0);
        assert_eq!(frame_index_at(&ft, 1.5), 1);
        assert_eq!(frame_index_at(&ft, 9.0), 2);
    }

    #[test]
    fn frame_scene_of_a_uniform_field() {
        let t = MeshTopology::o_grid(2, 6, 1);
        let n = t.n_nodes();
        // D = lam2 e_x e_x + lam1 e_y e_y with lam1 = 0.1: angle 0
        let frame = proto::Frame {
            t: 3.0,
            x: (0..n).map(|i| i as f64).collect(),
            y: vec![0.5; n],
            d11: vec![0.9; n],
            d12: vec![0.0; n],
            ..Default::default()
        };
        check_frame(&t, &frame).unwrap();
        let s = frame_scene(&t, &frame, &[0, 5], 0.2);
        assert!((s.lam1_max - 0.1).abs() < 1e-12);
        assert_eq!(s.positions.len(), n);
        assert_eq!(s.director.len(), 2);
        assert!((s.director[1][1][0] - 5.1).abs() < 1e-6);
        assert_eq!(s.object_outline.len(), t.n_ang() + 1);
        assert_eq!(s.object_outline[0], s.object_outline[t.n_ang()]);
        let short = proto::Frame {
            d12: vec![0.0; n - 1],
            ..frame
        };
        assert!(check_frame(&t, &short).unwrap_err().contains("d12"));
    }
}
