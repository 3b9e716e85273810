//! The figures of one run: r_o(t) coloured by time, the trajectory inside
//! the container, m_o(t) with the defect counts, and the event raster.

use super::{Figure, padded_range, palette, s, save, time_colour};
use crate::classify::RunAnalysis;
use crate::error::AnalyzeError;
use crate::series::{Event, RunSeries};
use activenem_schemas::scenario::Container;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// At most this many points per curve (evenly strided).
const MAX_POINTS: usize = 4000;

fn stride(n: usize) -> usize {
    n.div_ceil(MAX_POINTS).max(1)
}

/// The container outline: `n + 1` wall points along rays from the centre
/// (closed: the last repeats the first).
pub fn container_outline(shape: &Container, n: usize) -> Vec<(f64, f64)> {
    (0..=n)
        .map(|k| {
            let th = std::f64::consts::TAU * k as f64 / n as f64;
            let e = [th.cos(), th.sin()];
            let r = shape.ray_distance([0.0, 0.0], e);
            (r * e[0], r * e[1])
        })
        .collect()
}

struct RadiusFigure<'a> {
    series: &'a RunSeries,
    title: String,
    analysis: &'a RunAnalysis,
}

impl Figure for RadiusFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(s)?;
        let t = &self.series.t;
        let r = self.series.r();
        let (t0, t1) = padded_range(t.iter().copied(), 0.0);
        let (_, r1) = padded_range(r.iter().copied(), 0.05);
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 22))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(70)
            .build_cartesian_2d(t0..t1, 0.0..r1.max(1e-3))
            .map_err(s)?;
        chart
            .configure_mesh()
            .x_desc("t")
            .y_desc("r_o")
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(s)?;
        // The window the label was decided on, shaded.
        let a = self.analysis;
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(a.window_start, 0.0), (a.window_end, r1.max(1e-3))],
                RGBColor(232, 232, 232).filled(),
            )))
            .map_err(s)?;
        let st = stride(t.len());
        let idx: Vec<usize> = (0..t.len()).step_by(st).chain([t.len() - 1]).collect();
        let span = (t1 - t0).max(1e-300);
        chart
            .draw_series(idx.windows(2).map(|w| {
                let c = time_colour((t[w[0]] - t0) / span);
                PathElement::new(
                    vec![(t[w[0]], r[w[0]]), (t[w[1]], r[w[1]])],
                    c.stroke_width(2),
                )
            }))
            .map_err(s)?;
        if let Some(req) = a.r_eq {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(t0, req), (t1, req)],
                    RED.stroke_width(1),
                )))
                .map_err(s)?
                .label(format!("r_eq = {req:.4}"))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED));
        }
        if let Some(amp) = a.amplitude {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(t0, amp), (t1, amp)],
                    RED.stroke_width(1),
                )))
                .map_err(s)?
                .label(format!("amplitude = {amp:.4}"))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED));
        }
        if a.r_eq.is_some() || a.amplitude.is_some() {
            super::legend(&mut chart, SeriesLabelPosition::MiddleRight)?;
        }
        Ok(())
    }
}

struct TrajectoryFigure<'a> {
    series: &'a RunSeries,
    outline: Option<Vec<(f64, f64)>>,
    object_radius: Option<f64>,
    title: String,
}

impl Figure for TrajectoryFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(s)?;
        let (x, y) = (&self.series.x, &self.series.y);
        let ext = match &self.outline {
            Some(o) => o
                .iter()
                .map(|p| p.0.abs().max(p.1.abs()))
                .fold(0.0, f64::max),
            None => x.iter().chain(y).map(|v| v.abs()).fold(0.0, f64::max),
        };
        let e = (ext * 1.08).max(1e-3);
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 22))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(60)
            .build_cartesian_2d(-e..e, -e..e)
            .map_err(s)?;
        chart
            .configure_mesh()
            .x_desc("x_o")
            .y_desc("y_o")
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(s)?;
        if let Some(o) = &self.outline {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    o.clone(),
                    BLACK.stroke_width(1),
                )))
                .map_err(s)?;
        }
        let t = &self.series.t;
        let n = t.len();
        let (t0, t1) = (t[0], t[n - 1]);
        let span = (t1 - t0).max(1e-300);
        let idx: Vec<usize> = (0..n).step_by(stride(n)).chain([n - 1]).collect();
        chart
            .draw_series(idx.windows(2).map(|w| {
                let c = time_colour((t[w[0]] - t0) / span);
                PathElement::new(
                    vec![(x[w[0]], y[w[0]]), (x[w[1]], y[w[1]])],
                    c.stroke_width(2),
                )
            }))
            .map_err(s)?;
        // The object at the end, as its outline.
        if let Some(a) = self.object_radius {
            let (cx, cy) = (x[n - 1], y[n - 1]);
            let circle: Vec<(f64, f64)> = (0..=120)
                .map(|k| {
                    let th = std::f64::consts::TAU * k as f64 / 120.0;
                    (cx + a * th.cos(), cy + a * th.sin())
                })
                .collect();
            chart
                .draw_series(std::iter::once(PathElement::new(
                    circle,
                    RGBColor(150, 150, 150).stroke_width(1),
                )))
                .map_err(s)?;
        }
        chart
            .draw_series(std::iter::once(Circle::new(
                (x[n - 1], y[n - 1]),
                4,
                RED.filled(),
            )))
            .map_err(s)?;
        Ok(())
    }
}

struct ChargeFigure<'a> {
    series: &'a RunSeries,
    title: String,
}

impl Figure for ChargeFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(s)?;
        let root = root.titled(&self.title, ("sans-serif", 22)).map_err(s)?;
        let panels = root.split_evenly((2, 1));
        let t = &self.series.t;
        let n = t.len();
        let (t0, t1) = padded_range(t.iter().copied(), 0.0);
        let idx: Vec<usize> = (0..n).step_by(stride(n)).chain([n - 1]).collect();
        let pick = |v: &Vec<f64>| idx.iter().map(|&i| (t[i], v[i])).collect::<Vec<_>>();
        type Curve<'b> = (&'b str, &'b Vec<f64>);
        let groups: [(&str, Vec<Curve>); 2] = [
            ("m_o", vec![("m_o", &self.series.m_o)]),
            (
                "defects",
                vec![
                    ("+1/2", &self.series.n_plus),
                    ("-1/2", &self.series.n_minus),
                ],
            ),
        ];
        for (panel, (y_label, curves)) in panels.iter().zip(groups.iter()) {
            // m_o: at least [-1, 1]; counts: from 0 to at least 1.
            let extra: [f64; 2] = if *y_label == "m_o" {
                [-1.0, 1.0]
            } else {
                [0.0, 1.0]
            };
            let (y0, y1) = padded_range(
                curves
                    .iter()
                    .flat_map(|(_, v)| v.iter().copied())
                    .chain(extra),
                0.1,
            );
            let mut chart = ChartBuilder::on(panel)
                .margin(10)
                .x_label_area_size(36)
                .y_label_area_size(60)
                .build_cartesian_2d(t0..t1, y0..y1)
                .map_err(s)?;
            chart
                .configure_mesh()
                .x_desc("t")
                .y_desc(*y_label)
                .label_style(("sans-serif", 13))
                .draw()
                .map_err(s)?;
            for (i, (label, v)) in curves.iter().enumerate() {
                let c = palette(i);
                // charges and counts hold between frames: a step plot, each
                // segment drawn alone (a thick polyline's miter joins spike
                // far past the data where a count flips up and back)
                let pts = pick(v);
                let steps = pts.windows(2).flat_map(|w| {
                    let (a, b) = (w[0], w[1]);
                    [
                        PathElement::new(vec![a, (b.0, a.1)], c.stroke_width(2)),
                        PathElement::new(vec![(b.0, a.1), b], c.stroke_width(2)),
                    ]
                });
                chart
                    .draw_series(steps)
                    .map_err(s)?
                    .label(*label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                    });
            }
            chart
                .configure_series_labels()
                .label_font(("sans-serif", 13))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(s)?;
        }
        Ok(())
    }
}

/// Rows of the event raster: (class, place).
pub const RASTER_ROWS: [&str; 9] = [
    "formation, bulk",
    "formation, object",
    "formation, wall",
    "annihilation, bulk",
    "absorption, object",
    "absorption, wall",
    "across the gap",
    "unbalanced",
    "other",
];

/// The raster row of an event: formation (pair formation, emission),
/// annihilation or absorption, by place.
pub fn raster_row(e: &Event) -> usize {
    let class = if e.kind.ends_with("formation") || e.kind.ends_with("emission") {
        "formation"
    } else if e.kind.ends_with("annihilation") {
        "annihilation"
    } else if e.kind.ends_with("absorption") {
        "absorption"
    } else if e.kind == "gap_transfer" {
        return 6;
    } else if e.kind == "unbalanced" {
        return 7;
    } else {
        return 8;
    };
    let name = format!("{class}, {}", e.place);
    RASTER_ROWS.iter().position(|r| *r == name).unwrap_or(8)
}

struct EventFigure<'a> {
    events: &'a [Event],
    t_range: (f64, f64),
    title: String,
}

impl Figure for EventFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(s)?;
        let n = RASTER_ROWS.len();
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 22))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(150)
            .build_cartesian_2d(self.t_range.0..self.t_range.1, (0..n - 1).into_segmented())
            .map_err(s)?;
        chart
            .configure_mesh()
            .x_desc("t")
            .y_labels(n)
            .y_label_formatter(&|v| match v {
                SegmentValue::CenterOf(i) => RASTER_ROWS.get(*i).copied().unwrap_or("").into(),
                _ => String::new(),
            })
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(s)?;
        chart
            .draw_series(self.events.iter().filter(|e| e.t.is_finite()).map(|e| {
                let row = raster_row(e);
                Circle::new((e.t, SegmentValue::CenterOf(row)), 3, palette(row).filled())
            }))
            .map_err(s)?;
        Ok(())
    }
}

/// Draws the four figures of a run as `<stem>_r.svg|png`,
/// `<stem>_trajectory`, `<stem>_charges`, `<stem>_events`; returns the files.
pub fn run_figures(
    name: &str,
    series: &RunSeries,
    events: &[Event],
    container: Option<&Container>,
    object_radius: Option<f64>,
    analysis: &RunAnalysis,
    stem: &Path,
) -> Result<Vec<PathBuf>, AnalyzeError> {
    if series.is_empty() {
        return Ok(Vec::new());
    }
    let sub = |suffix: &str| {
        let mut s = stem.as_os_str().to_os_string();
        s.push(suffix);
        PathBuf::from(s)
    };
    let mut out = Vec::new();
    out.extend(save(
        &RadiusFigure {
            series,
            title: format!("{name}: r_o(t), {} (colour: time)", analysis.label),
            analysis,
        },
        &sub("_r"),
        (1000, 500),
    )?);
    out.extend(save(
        &TrajectoryFigure {
            series,
            outline: container.map(|c| container_outline(c, 360)),
            object_radius,
            title: format!("{name}: trajectory (colour: time)"),
        },
        &sub("_trajectory"),
        (700, 720),
    )?);
    out.extend(save(
        &ChargeFigure {
            series,
            title: format!("{name}: object charge and defects"),
        },
        &sub("_charges"),
        (1000, 650),
    )?);
    let (t0, t1) = padded_range(series.t.iter().copied(), 0.0);
    out.extend(save(
        &EventFigure {
            events,
            t_range: (t0, t1),
            title: format!("{name}: defect events ({})", events.len()),
        },
        &sub("_events"),
        (1000, 450),
    )?);
    Ok(out)
}
