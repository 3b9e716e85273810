//! Field snapshots as the paper draws them: the fluid coloured by the
//! nematic order S = lam2 - lam1 (1 aligned, 0 isotropic: a defect core is
//! a dark spot), the director as short segments, streamlines as contours of
//! the streamfunction, the +1/2 defects as red comets along their
//! orientation and the -1/2 as blue triangles, the object and the wall,
//! and on the object's surface the tractions as the paper draws them (its
//! Figs. 4, 7 and 13): red the active deviatoric traction
//! `alpha (D - I/2) . n`, green the hydrodynamic `(-p I + 2E) . n`, with a
//! blue arrow from the centre along the object's velocity.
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
    /// The surface tractions and the object's velocity, or None to leave
    /// them out (also left out when the frame holds no tractions).
    pub surface: Option<Surface>,
    /// A square window `(centre, half width)` to draw instead of the whole
    /// container, with a ring around its centre (an event's place).
    pub zoom: Option<((f64, f64), f64)>,
}

/// What the arrows on the object show, and their common scales (one per
/// figure, so that the panels of a montage or a movie compare).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    /// The active stress coefficient alpha at the frame's time.
    pub alpha: f64,
    /// The object's velocity `(U_x, U_y)` at the frame's time.
    pub velocity: (f64, f64),
    /// Arrow length (model length units) per unit traction.
    pub traction_scale: f64,
    /// Arrow length (model length units) per unit speed.
    pub speed_scale: f64,
}

/// The active deviatoric traction `alpha (D - I/2) . n` and the recorded
/// hydrodynamic traction at each object-surface node of `f`, as
/// `(position, active, hydrodynamic)`, or None if the frame holds no
/// tractions on the mesh's surface nodes.
pub fn surface_tractions(
    t: &MeshTopology,
    f: &proto::Frame,
    alpha: f64,
) -> Option<Vec<[(f64, f64); 3]>> {
    let na = t.object_loop.len();
    if f.traction_x.len() != na || f.traction_y.len() != na || f.x.len() != t.n_nodes() {
        return None;
    }
    let mut out = Vec::with_capacity(na);
    for (a, &g) in t.object_loop.iter().enumerate() {
        let g = g as usize;
        let (x, y) = (f.x[g], f.y[g]);
        let (dx, dy) = (x - f.x_o, y - f.y_o);
        let r = dx.hypot(dy);
        let n = (dx / r, dy / r);
        let (d11, d12) = (f.d11[g] - 0.5, f.d12[g]);
        // D - I/2 = [[d11 - 1/2, d12], [d12, 1/2 - d11]]
        let active = (
            alpha * (d11 * n.0 + d12 * n.1),
            alpha * (d12 * n.0 - d11 * n.1),
        );
        out.push([(x, y), active, (f.traction_x[a], f.traction_y[a])]);
    }
    Some(out)
}

/// The longest traction arrow drawn (model length units): longer ones are
/// cut to it and barred across the tip.
pub const ARROW_CAP: f64 = 0.5;

/// An arrow from `from` by `(dx, dy)` with a head a quarter of its length.
fn arrow(from: (f64, f64), d: (f64, f64), c: RGBColor, w: u32) -> Vec<PathElement<(f64, f64)>> {
    let to = (from.0 + d.0, from.1 + d.1);
    let (l, ang) = (d.0.hypot(d.1), d.1.atan2(d.0));
    let h = 0.28 * l;
    let mut v = vec![PathElement::new(vec![from, to], c.stroke_width(w))];
    for s in [0.45f64, -0.45] {
        let b = ang + std::f64::consts::PI + s;
        v.push(PathElement::new(
            vec![to, (to.0 + h * b.cos(), to.1 + h * b.sin())],
            c.stroke_width(w),
        ));
    }
    v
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
        let whole = f.x.iter().chain(&f.y).map(|v| v.abs()).fold(0.0, f64::max) * 1.03;
        let ((cx, cy), ext) = self.zoom.unwrap_or(((0.0, 0.0), whole));
        // equal scales on both axes: the plotting area is the field area
        // less the caption (about 30 pixels) and the margins
        // a line under the field says what the arrows on the object are
        let legend = self.surface.as_ref().and_then(|sf| {
            surface_tractions(t, f, sf.alpha).map(|_| {
                // what an arrow of unit length stands for, to 3 figures
                let unit = |scale: f64| {
                    let v = if scale > 0.0 { 1.0 / scale } else { 0.0 };
                    if v == 0.0 || v >= 0.01 {
                        format!("{v:.3}")
                    } else {
                        format!("{v:.2e}")
                    }
                };
                [
                    format!(
                        "arrows on the object: red alpha (D - I/2).n, green (-p I + 2E).n, \
                         length 1 = {}, barred where cut at {ARROW_CAP};",
                        unit(sf.traction_scale)
                    ),
                    format!(
                        "blue the object's velocity, length 1 = {}",
                        unit(sf.speed_scale)
                    ),
                ]
            })
        });
        let below = if legend.is_some() { 34 } else { 0 };
        let (fw, fh) = field.dim_in_pixel();
        let (pw, ph) = (
            f64::from(fw.saturating_sub(20)).max(1.0),
            f64::from(fh.saturating_sub(50 + below)).max(1.0),
        );
        let (ex, ey) = if pw > ph {
            (ext * pw / ph, ext)
        } else {
            (ext, ext * ph / pw)
        };
        let mut chart = ChartBuilder::on(&field)
            .caption(&self.title, ("sans-serif", 20))
            .margin(10)
            .margin_bottom(10 + below)
            .build_cartesian_2d(cx - ex..cx + ex, cy - ey..cy + ey)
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
        // it), so that clustered rays do not crowd it; in a window, at the
        // nodes
        let h = 2.0 * ext / 32.0;
        let outline =
            |lp: &[u32]| -> Vec<(f64, f64)> { lp.iter().map(|&i| node(i as usize)).collect() };
        let (wall, object) = (outline(&t.wall_loop), outline(&t.object_loop));
        let mut segments = Vec::new();
        if self.zoom.is_some() {
            // a window shows the director at every node in it: the data
            let l = ext / 30.0;
            for i in 0..n {
                let (px, py) = (f.x[i], f.y[i]);
                if (px - cx).abs() > ext || (py - cy).abs() > ext {
                    continue;
                }
                let th = director_angle(f.d11[i], f.d12[i]);
                let (dx, dy) = (l * th.cos(), l * th.sin());
                segments.push(PathElement::new(
                    vec![(px - dx, py - dy), (px + dx, py + dy)],
                    BLACK.stroke_width(1),
                ));
            }
        }
        for iy in 0..if self.zoom.is_some() { 0 } else { 32 } {
            for ix in 0..32 {
                let (px, py) = (
                    cx - ext + h * (ix as f64 + 0.5),
                    cy - ext + h * (iy as f64 + 0.5),
                );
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
        // the tractions on the object, at the surface nodes nearest 36
        // evenly spaced angles (the rays may cluster), and the object's
        // velocity
        if let Some(sf) = &self.surface
            && let Some(tr) = surface_tractions(t, f, sf.alpha)
        {
            let angle = |p: &[(f64, f64); 3]| (p[0].1 - f.y_o).atan2(p[0].0 - f.x_o);
            let mut picks: Vec<usize> = (0..36)
                .filter_map(|k| {
                    let target = std::f64::consts::TAU * k as f64 / 36.0;
                    (0..tr.len()).min_by(|&a, &b| {
                        let off = |i: usize| {
                            let d = (angle(&tr[i]) - target).rem_euclid(std::f64::consts::TAU);
                            d.min(std::f64::consts::TAU - d)
                        };
                        off(a).total_cmp(&off(b))
                    })
                })
                .collect();
            picks.dedup();
            for p in picks.iter().map(|&i| &tr[i]) {
                for (v, c) in [(p[1], RGBColor(214, 39, 40)), (p[2], RGBColor(44, 160, 44))] {
                    let mut d = (v.0 * sf.traction_scale, v.1 * sf.traction_scale);
                    let len = d.0.hypot(d.1);
                    if len > ARROW_CAP {
                        // cut to the cap, with a bar across its tip
                        d = (d.0 * ARROW_CAP / len, d.1 * ARROW_CAP / len);
                        let tip = (p[0].0 + d.0, p[0].1 + d.1);
                        let b = (-d.1 * 0.25, d.0 * 0.25);
                        chart
                            .draw_series(std::iter::once(PathElement::new(
                                vec![(tip.0 - b.0, tip.1 - b.1), (tip.0 + b.0, tip.1 + b.1)],
                                c.stroke_width(2),
                            )))
                            .map_err(s)?;
                    }
                    if len > 1e-3 * ext {
                        chart.draw_series(arrow(p[0], d, c, 2)).map_err(s)?;
                    }
                }
            }
            let d = (
                sf.velocity.0 * sf.speed_scale,
                sf.velocity.1 * sf.speed_scale,
            );
            if d.0.hypot(d.1) > 1e-3 * ext {
                chart
                    .draw_series(arrow((f.x_o, f.y_o), d, RGBColor(31, 119, 180), 3))
                    .map_err(s)?;
            }
        }
        // the defects
        let comet = 0.08 * ext;
        let shown = |d: &&DefectRow| {
            self.zoom
                .is_none_or(|((zx, zy), w)| (d.x - zx).abs() <= w && (d.y - zy).abs() <= w)
        };
        for d in self.defects.iter().filter(shown) {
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
        if let Some(lines) = &legend {
            let size = if fw < 700 { 10 } else { 13 };
            for (k, text) in lines.iter().enumerate() {
                field
                    .draw(&Text::new(
                        text.clone(),
                        (10, fh.saturating_sub(below + 2) as i32 + 15 * k as i32),
                        ("sans-serif", size),
                    ))
                    .map_err(s)?;
            }
        }
        if let Some((c, w)) = self.zoom {
            let ring: Vec<(f64, f64)> = (0..=48)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / 48.0;
                    (c.0 + 0.3 * w * a.cos(), c.1 + 0.3 * w * a.sin())
                })
                .collect();
            chart
                .draw_series(std::iter::once(PathElement::new(
                    ring,
                    RGBColor(255, 127, 14).stroke_width(2),
                )))
                .map_err(s)?;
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

/// Several snapshots side by side, `columns` to a row.
pub struct Montage<'a> {
    /// The panels, in order.
    pub panels: Vec<FieldSnapshot<'a>>,
    /// Panels per row (at most; fewer panels make one shorter row).
    pub columns: usize,
}

impl Figure for Montage<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(s)?;
        let cols = self.panels.len().clamp(1, self.columns.max(1));
        let rows = self.panels.len().div_ceil(cols);
        for (p, area) in self.panels.iter().zip(root.split_evenly((rows, cols))) {
            p.draw(&area)?;
        }
        Ok(())
    }
}

/// Draws a montage to `<stem>.svg` and `<stem>.png`; returns both paths.
pub fn save_montage(m: &Montage, stem: &Path) -> Result<Vec<PathBuf>, AnalyzeError> {
    let cols = m.panels.len().clamp(1, m.columns.max(1)) as u32;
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

    /// A radial director on the object (`D = n n`) gives the active
    /// deviatoric traction `alpha (n n - I/2) . n = alpha n / 2`, a
    /// tangential one (`D = t t`) `-alpha n / 2`; the recorded hydrodynamic
    /// traction is passed through; a frame without tractions gives none.
    #[test]
    fn active_traction_of_radial_and_tangential_directors() {
        let t = MeshTopology::o_grid(2, 8, 1);
        let (na, nr) = (t.n_ang(), t.n_rad());
        let mut f = proto::Frame {
            x_o: 0.2,
            y_o: -0.1,
            ..Default::default()
        };
        let n_of = |a: usize| {
            let th = std::f64::consts::TAU * a as f64 / na as f64;
            (th.cos(), th.sin())
        };
        for a in 0..na {
            for r in 0..nr {
                let n = n_of(a);
                let rad = 1.0 + r as f64 / (nr - 1) as f64;
                f.x.push(f.x_o + rad * n.0);
                f.y.push(f.y_o + rad * n.1);
            }
        }
        assert!(surface_tractions(&t, &f, 4.8).is_none());
        f.traction_x = (0..na).map(|a| a as f64).collect();
        f.traction_y = (0..na).map(|a| -(a as f64)).collect();
        for (sign, alpha) in [(1.0, 4.8), (-1.0, 3.0)] {
            f.d11.clear();
            f.d12.clear();
            for a in 0..na {
                let n = n_of(a);
                // D = n n (radial) or t t with t = (-n_y, n_x)
                let v = if sign > 0.0 { n } else { (-n.1, n.0) };
                for _ in 0..nr {
                    f.d11.push(v.0 * v.0);
                    f.d12.push(v.0 * v.1);
                }
            }
            let tr = surface_tractions(&t, &f, alpha).unwrap();
            assert_eq!(tr.len(), na);
            for (a, p) in tr.iter().enumerate() {
                let n = n_of(a);
                let want = (sign * alpha * n.0 / 2.0, sign * alpha * n.1 / 2.0);
                assert!((p[1].0 - want.0).abs() < 1e-12 && (p[1].1 - want.1).abs() < 1e-12);
                assert_eq!(p[2], (a as f64, -(a as f64)));
            }
        }
    }
}
