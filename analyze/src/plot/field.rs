//! Field snapshots as the paper draws them: the fluid coloured by the
//! nematic order S = lam2 - lam1 (1 aligned, 0 isotropic: a defect core is
//! a dark spot), the director as short segments, streamlines as contours of
//! the streamfunction, the +1/2 defects as red comets along their
//! orientation and the -1/2 as blue triangles, the object and the wall.
//!
//! The streamfunction is integrated along each ray of the O-grid from the
//! wall, where psi = 0 (no flux through it): psi(P) = int (u_x dy - u_y dx)
//! from the wall node to P along the ray's nodes (trapezoids). For a
//! divergence-free u this does not depend on the path, so its contours are
//! the lab-frame streamlines; they are drawn by marching squares on the
//! cells between neighbouring nodes.

use super::{Figure, register_fonts, s, save, time_colour};
use crate::error::AnalyzeError;
use activenem_ground::tensor::{director_angle, order};
use activenem_schemas::mesh::MeshTopology;
use activenem_schemas::proto;
use activenem_schemas::staged::Staged;
use activenem_schemas::tables::DefectRow;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// One frame's field, ready to draw.
pub struct FieldSnapshot<'a> {
    /// The mesh numbering.
    pub topology: &'a MeshTopology,
    /// The frame (node positions, D, and u if recorded).
    pub frame: &'a proto::Frame,
    /// The defects seen in this frame (from the `defects` table).
    pub defects: Vec<DefectRow>,
    /// The title.
    pub title: String,
}

/// The streamfunction at every node (zero on the wall), or None without a
/// recorded velocity.
pub fn streamfunction(t: &MeshTopology, f: &proto::Frame) -> Option<Vec<f64>> {
    let n = t.n_nodes();
    if f.u_x.len() != n || f.u_y.len() != n || f.x.len() != n || f.y.len() != n {
        return None;
    }
    let (na, nr) = (t.n_ang(), t.n_rad());
    let mut psi = vec![0.0; n];
    for a in 0..na {
        // radial index nr - 1 is the wall
        for r in (0..nr - 1).rev() {
            let (p, q) = (a * nr + r, a * nr + r + 1);
            let (dx, dy) = (f.x[p] - f.x[q], f.y[p] - f.y[q]);
            let ux = 0.5 * (f.u_x[p] + f.u_x[q]);
            let uy = 0.5 * (f.u_y[p] + f.u_y[q]);
            psi[p] = psi[q] + ux * dy - uy * dx;
        }
    }
    Some(psi)
}

/// Whether (x, y) is inside the closed polygon `p` (crossing count).
fn inside(p: &[(f64, f64)], x: f64, y: f64) -> bool {
    let mut odd = false;
    for k in 0..p.len() {
        let (a, b) = (p[k], p[(k + 1) % p.len()]);
        if (a.1 > y) != (b.1 > y) && x < a.0 + (y - a.1) * (b.0 - a.0) / (b.1 - a.1) {
            odd = !odd;
        }
    }
    odd
}

/// Segments of the level `level` of `v` over the cells of the grid
/// (marching squares; a saddle cell joins its crossings in edge order).
fn contour(t: &MeshTopology, f: &proto::Frame, v: &[f64], level: f64) -> Vec<[(f64, f64); 2]> {
    let (na, nr) = (t.n_ang(), t.n_rad());
    let mut out = Vec::new();
    for a in 0..na {
        let a1 = (a + 1) % na;
        for r in 0..nr - 1 {
            let c = [a * nr + r, a1 * nr + r, a1 * nr + r + 1, a * nr + r + 1];
            let mut hits = Vec::with_capacity(4);
            for k in 0..4 {
                let (p, q) = (c[k], c[(k + 1) % 4]);
                let (vp, vq) = (v[p] - level, v[q] - level);
                if (vp < 0.0) != (vq < 0.0) {
                    let w = vp / (vp - vq);
                    hits.push((
                        f.x[p] + w * (f.x[q] - f.x[p]),
                        f.y[p] + w * (f.y[q] - f.y[p]),
                    ));
                }
            }
            for pair in hits.chunks_exact(2) {
                out.push([pair[0], pair[1]]);
            }
        }
    }
    out
}

impl Figure for FieldSnapshot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (t, f) = (self.topology, self.frame);
        let n = t.n_nodes();
        if f.x.len() != n || f.d11.len() != n || f.d12.len() != n {
            return Err(format!(
                "the frame at t = {} does not hold positions and D on the mesh's {n} nodes",
                f.t
            ));
        }
        root.fill(&WHITE).map_err(s)?;
        let (w, _) = root.dim_in_pixel();
        let (field, bar) = root.split_horizontally(w.saturating_sub(90));
        let ext = f.x.iter().chain(&f.y).map(|v| v.abs()).fold(0.0, f64::max) * 1.03;
        // equal scales on both axes: the plotting area is the field area
        // less the caption (about 30 pixels) and the margins
        let (fw, fh) = field.dim_in_pixel();
        let (pw, ph) = (
            f64::from(fw.saturating_sub(20)).max(1.0),
            f64::from(fh.saturating_sub(50)).max(1.0),
        );
        let (ex, ey) = if pw > ph {
            (ext * pw / ph, ext)
        } else {
            (ext, ext * ph / pw)
        };
        let mut chart = ChartBuilder::on(&field)
            .caption(&self.title, ("sans-serif", 20))
            .margin(10)
            .build_cartesian_2d(-ex..ex, -ey..ey)
            .map_err(s)?;
        let (na, nr) = (t.n_ang(), t.n_rad());
        let node = |i: usize| (f.x[i], f.y[i]);
        let s_at = |i: usize| order(f.d11[i], f.d12[i]);
        // the fluid, cell by cell, coloured by the mean order of its corners
        chart
            .draw_series((0..na).flat_map(|a| {
                let a1 = (a + 1) % na;
                (0..nr - 1).map(move |r| {
                    let c = [a * nr + r, a1 * nr + r, a1 * nr + r + 1, a * nr + r + 1];
                    let mean = c.iter().map(|&i| s_at(i)).sum::<f64>() / 4.0;
                    Polygon::new(
                        c.iter().map(|&i| node(i)).collect::<Vec<_>>(),
                        time_colour(mean).filled(),
                    )
                })
            }))
            .map_err(s)?;
        // streamlines
        if let Some(psi) = streamfunction(t, f) {
            let (lo, hi) = psi
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
                    (l.min(v), h.max(v))
                });
            if hi - lo > 1e-12 {
                let levels = 14;
                for k in 1..levels {
                    let level = lo + (hi - lo) * k as f64 / levels as f64;
                    chart
                        .draw_series(contour(t, f, &psi, level).into_iter().map(|seg| {
                            PathElement::new(seg.to_vec(), RGBColor(250, 250, 250).stroke_width(1))
                        }))
                        .map_err(s)?;
                }
            }
        }
        // the director on a square lattice of 32 points across (the node of
        // the mesh nearest each lattice point within half a spacing gives
        // it), so that clustered rays do not crowd it
        let h = 2.0 * ext / 32.0;
        let outline =
            |lp: &[u32]| -> Vec<(f64, f64)> { lp.iter().map(|&i| node(i as usize)).collect() };
        let (wall, object) = (outline(&t.wall_loop), outline(&t.object_loop));
        let mut segments = Vec::new();
        for iy in 0..32 {
            for ix in 0..32 {
                let (px, py) = (-ext + h * (ix as f64 + 0.5), -ext + h * (iy as f64 + 0.5));
                if !inside(&wall, px, py) || inside(&object, px, py) {
                    continue;
                }
                let (mut best, mut bd) = (0, f64::INFINITY);
                for i in 0..n {
                    let d = (f.x[i] - px).powi(2) + (f.y[i] - py).powi(2);
                    if d < bd {
                        (best, bd) = (i, d);
                    }
                }
                if bd > 0.25 * h * h {
                    continue;
                }
                let th = director_angle(f.d11[best], f.d12[best]);
                let (dx, dy) = (0.4 * h * th.cos(), 0.4 * h * th.sin());
                segments.push(PathElement::new(
                    vec![(px - dx, py - dy), (px + dx, py + dy)],
                    BLACK.stroke_width(1),
                ));
            }
        }
        chart.draw_series(segments).map_err(s)?;
        // the object and the wall
        for lp in [&t.object_loop, &t.wall_loop] {
            let mut pts: Vec<(f64, f64)> = lp.iter().map(|&i| node(i as usize)).collect();
            if let Some(&p0) = pts.first() {
                pts.push(p0);
            }
            chart
                .draw_series(std::iter::once(PathElement::new(
                    pts,
                    BLACK.stroke_width(2),
                )))
                .map_err(s)?;
        }
        // the defects
        let comet = 0.08 * ext;
        for d in &self.defects {
            if d.charge > 0.0 {
                if let Some(o) = d.orientation {
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            vec![(d.x, d.y), (d.x - comet * o.cos(), d.y - comet * o.sin())],
                            RGBColor(214, 39, 40).stroke_width(3),
                        )))
                        .map_err(s)?;
                }
                chart
                    .draw_series([
                        Circle::new((d.x, d.y), 8, WHITE.filled()),
                        Circle::new((d.x, d.y), 6, RGBColor(214, 39, 40).filled()),
                    ])
                    .map_err(s)?;
            } else {
                chart
                    .draw_series([
                        TriangleMarker::new((d.x, d.y), 10, WHITE.filled()),
                        TriangleMarker::new((d.x, d.y), 7, RGBColor(31, 119, 180).filled()),
                    ])
                    .map_err(s)?;
            }
        }
        // the colour bar of the order
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(60)
            .margin_bottom(60)
            .margin_right(40)
            .y_label_area_size(0)
            .right_y_label_area_size(36)
            .caption("S", ("sans-serif", 16))
            .build_cartesian_2d(0.0..1.0, 0.0..1.0)
            .map_err(s)?;
        cb.configure_mesh()
            .disable_x_mesh()
            .disable_y_mesh()
            .disable_x_axis()
            .y_labels(6)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(s)?;
        cb.draw_series((0..100).map(|k| {
            let (a, b) = (k as f64 / 100.0, (k + 1) as f64 / 100.0);
            Rectangle::new([(0.0, a), (1.0, b)], time_colour(a).filled())
        }))
        .map_err(s)?;
        Ok(())
    }
}

/// Draws `snap` to `<stem>.svg` and `<stem>.png`; returns both paths.
pub fn save_snapshot(snap: &FieldSnapshot, stem: &Path) -> Result<Vec<PathBuf>, AnalyzeError> {
    save(snap, stem, (900, 820))
}

/// Several snapshots side by side, three to a row.
pub struct Montage<'a> {
    /// The panels, in order.
    pub panels: Vec<FieldSnapshot<'a>>,
}

impl Figure for Montage<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(s)?;
        let cols = self.panels.len().clamp(1, 3);
        let rows = self.panels.len().div_ceil(cols);
        for (p, area) in self.panels.iter().zip(root.split_evenly((rows, cols))) {
            p.draw(&area)?;
        }
        Ok(())
    }
}

/// Draws a montage to `<stem>.svg` and `<stem>.png`; returns both paths.
pub fn save_montage(m: &Montage, stem: &Path) -> Result<Vec<PathBuf>, AnalyzeError> {
    let cols = m.panels.len().clamp(1, 3) as u32;
    let rows = m.panels.len().div_ceil(cols as usize).max(1) as u32;
    save(m, stem, (cols * 560, rows * 520))
}

/// Writes `frames` as an animated GIF at `path` (looping, `delay_ms`
/// milliseconds per frame, 720 x 660 pixels), replacing an old file only
/// once complete.
pub fn save_movie(
    frames: &[FieldSnapshot],
    path: &Path,
    delay_ms: u32,
) -> Result<PathBuf, AnalyzeError> {
    register_fonts();
    let err = |message: String| AnalyzeError::Plot {
        path: path.to_path_buf(),
        message,
    };
    let mut staged = Staged::new();
    let tmp = staged.stage(path);
    {
        let root = BitMapBackend::gif(&tmp, (720, 660), delay_ms)
            .map_err(|e| err(e.to_string()))?
            .into_drawing_area();
        for f in frames {
            f.draw(&root).map_err(err)?;
            root.present().map_err(|e| err(e.to_string()))?;
        }
    }
    staged.commit().map_err(|(_, e)| err(e.to_string()))?;
    Ok(path.to_path_buf())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rigid rotation u = omega (-y, x) about the origin has psi =
    /// -omega r^2 / 2 + c: the integrated streamfunction matches it to the
    /// trapezoids' error on an annulus of nodes.
    #[test]
    fn streamfunction_of_a_rigid_rotation() {
        let t = MeshTopology::o_grid(2, 16, 4);
        let (na, nr) = (t.n_ang(), t.n_rad());
        let mut f = proto::Frame::default();
        for a in 0..na {
            for r in 0..nr {
                let th = std::f64::consts::TAU * a as f64 / na as f64;
                let rad = 1.0 + r as f64 / (nr - 1) as f64;
                f.x.push(rad * th.cos());
                f.y.push(rad * th.sin());
            }
        }
        let omega = 0.3;
        f.u_x = f.y.iter().map(|y| -omega * y).collect();
        f.u_y = f.x.iter().map(|x| omega * x).collect();
        let psi = streamfunction(&t, &f).unwrap();
        for (i, p) in psi.iter().enumerate() {
            let r2 = f.x[i] * f.x[i] + f.y[i] * f.y[i];
            let exact = -0.5 * omega * (r2 - 4.0);
            // the midpoint rule along straight rays is exact for a linear
            // integrand: u_x dy - u_y dx = -omega r dr
            assert!((p - exact).abs() < 1e-12, "node {i}: {p} against {exact}");
        }
    }
}
