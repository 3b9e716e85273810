//! Figures, drawn with plotters into SVG and PNG side by side. The vendored
//! DejaVu Sans font is registered on first use (no system fonts needed).
//!
//! Generic charts other stages call: [`line_chart`] (force curves and the
//! like) and [`work_precision_chart`] (error against cost, log-log, one
//! series per method). The per-run figures are in [`run`], the
//! parameter-dependence chart is [`dependence_chart`].

pub mod field;
pub mod run;

use crate::error::AnalyzeError;
use activenem_schemas::staged::Staged;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../../fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Registers the vendored font as `sans-serif` (normal, bold, italic).
pub fn register_fonts() {
    REGISTER.call_once(|| {
        for style in [
            FontStyle::Normal,
            FontStyle::Bold,
            FontStyle::Italic,
            FontStyle::Oblique,
        ] {
            // The font is vendored and known to parse; a failure would only
            // leave text undrawn, never panic.
            let _ = plotters::style::register_font("sans-serif", style, FONT);
        }
    });
}

/// Series colours, fixed for determinism.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// The legend every chart draws: 14 px labels on a translucent white box
/// with a black border, at `position`.
pub(crate) fn legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), String>
where
    DB: DrawingBackend + 'a,
    CT: plotters::coord::CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(position)
        .label_font(("sans-serif", 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(s)
}

/// Colour of series `i`.
pub fn palette(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// A viridis-like colour for `s` in [0, 1] (time colouring).
pub fn time_colour(s: f64) -> RGBColor {
    const A: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let s = if s.is_finite() {
        s.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = s * (A.len() - 1) as f64;
    let i = (x.floor() as usize).min(A.len() - 2);
    let f = x - i as f64;
    let c = |a: f64, b: f64| (a + f * (b - a)).round() as u8;
    RGBColor(
        c(A[i].0, A[i + 1].0),
        c(A[i].1, A[i + 1].1),
        c(A[i].2, A[i + 1].2),
    )
}

/// A figure that can draw itself on any plotters backend.
pub trait Figure {
    /// Draws the figure; errors as text.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// `<stem>.<ext>` (the stem may contain dots).
fn with_ext(stem: &Path, ext: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_os_string();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

/// Draws `fig` to `<stem>.svg` and `<stem>.png`; returns both paths.
pub fn save(
    fig: &impl Figure,
    stem: &Path,
    size: (u32, u32),
) -> Result<Vec<PathBuf>, AnalyzeError> {
    register_fonts();
    let svg = with_ext(stem, "svg");
    let png = with_ext(stem, "png");
    let plot_err = |path: &Path, message: String| AnalyzeError::Plot {
        path: path.to_path_buf(),
        message,
    };
    // both images are drawn to temporary names and replace the old ones
    // only once both are complete
    let mut staged = Staged::new();
    {
        let tmp = staged.stage(&svg);
        let root = SVGBackend::new(&tmp, size).into_drawing_area();
        fig.draw(&root).map_err(|m| plot_err(&svg, m))?;
        root.present().map_err(|e| plot_err(&svg, e.to_string()))?;
    }
    {
        let tmp = staged.stage(&png);
        let root = BitMapBackend::new(&tmp, size).into_drawing_area();
        fig.draw(&root).map_err(|m| plot_err(&png, m))?;
        root.present().map_err(|e| plot_err(&png, e.to_string()))?;
    }
    staged
        .commit()
        .map_err(|(path, e)| plot_err(&path, e.to_string()))?;
    Ok(vec![svg, png])
}

/// Converts a plotters error to text.
pub(crate) fn s<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// A padded range covering the finite values (a unit range around a single
/// value, `[0, 1]` when there are none).
pub fn padded_range(values: impl IntoIterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.into_iter().filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * (1.0 + lo.abs()) {
        let d = 0.5 * lo.abs().max(1e-3);
        return (lo - d, hi + d);
    }
    let d = pad * (hi - lo);
    (lo - d, hi + d)
}

/// Lines, one per labelled series.
struct LineChart<'a> {
    series: &'a [(String, Vec<(f64, f64)>)],
    x_label: &'a str,
    y_label: &'a str,
    title: &'a str,
}

impl Figure for LineChart<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(s)?;
        let (x0, x1) = padded_range(
            self.series.iter().flat_map(|(_, v)| v.iter().map(|p| p.0)),
            0.02,
        );
        let (y0, y1) = padded_range(
            self.series.iter().flat_map(|(_, v)| v.iter().map(|p| p.1)),
            0.05,
        );
        let mut chart = ChartBuilder::on(root)
            .caption(self.title, ("sans-serif", 22))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(s)?;
        chart
            .configure_mesh()
            .x_desc(self.x_label)
            .y_desc(self.y_label)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(s)?;
        for (i, (label, pts)) in self.series.iter().enumerate() {
            let c = palette(i);
            let pts: Vec<(f64, f64)> = pts
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            chart
                .draw_series(LineSeries::new(pts, c.stroke_width(2)))
                .map_err(s)?
                .label(label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
        }
        if !self.series.is_empty() {
            legend(&mut chart, SeriesLabelPosition::MiddleRight)?;
        }
        Ok(())
    }
}

/// A line chart of labelled series (force curves and the like), saved as
/// `<path_stem>.svg` and `<path_stem>.png`; returns the files.
pub fn line_chart(
    series: &[(String, Vec<(f64, f64)>)],
    x_label: &str,
    y_label: &str,
    title: &str,
    path_stem: &Path,
) -> Result<Vec<PathBuf>, AnalyzeError> {
    save(
        &LineChart {
            series,
            x_label,
            y_label,
            title,
        },
        path_stem,
        (900, 600),
    )
}

/// One measurement of a work-precision study.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkPrecisionPoint {
    /// Method label (one series per label), e.g. `k=3 dt=0.02`.
    pub method: String,
    /// Cost: wall time per evaluation or step, seconds.
    pub cost: f64,
    /// Error of the observable.
    pub error: f64,
    /// For a run that failed: how (drawn as a cross at its cost along the
    /// top of the chart, with this label).
    pub failure: Option<String>,
}

/// Axis text and reference line of a work-precision chart.
#[derive(Debug, Clone, Copy)]
pub struct WorkPrecisionAxes<'a> {
    /// The cost axis, with its unit.
    pub cost: &'a str,
    /// The error axis, with its unit.
    pub error: &'a str,
    /// A tolerance, drawn as a dashed horizontal line.
    pub tolerance: Option<f64>,
}

impl Default for WorkPrecisionAxes<'_> {
    fn default() -> Self {
        Self {
            cost: "time per evaluation / step [s]",
            error: "error",
            tolerance: None,
        }
    }
}

struct WorkPrecision<'a> {
    rows: &'a [WorkPrecisionPoint],
    title: &'a str,
    axes: WorkPrecisionAxes<'a>,
}

impl Figure for WorkPrecision<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(s)?;
        let ok: Vec<&WorkPrecisionPoint> = self
            .rows
            .iter()
            .filter(|r| {
                r.failure.is_none()
                    && r.cost.is_finite()
                    && r.cost > 0.0
                    && r.error.is_finite()
                    && r.error > 0.0
            })
            .collect();
        let failed: Vec<&WorkPrecisionPoint> = self
            .rows
            .iter()
            .filter(|r| r.failure.is_some() && r.cost.is_finite() && r.cost > 0.0)
            .collect();
        let span = |v: Vec<f64>| {
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            if lo.is_finite() {
                (lo / 1.5, hi * 1.5)
            } else {
                (0.1, 10.0)
            }
        };
        let (x0, x1) = span(ok.iter().chain(&failed).map(|r| r.cost).collect());
        let (y0, y1) = span(
            ok.iter()
                .map(|r| r.error)
                .chain(self.axes.tolerance.filter(|t| *t > 0.0))
                .collect(),
        );
        // failed runs sit on a row of their own above the errors
        let y_fail = y1;
        let y1 = if failed.is_empty() { y1 } else { y1 * 4.0 };
        let mut chart = ChartBuilder::on(root)
            .caption(self.title, ("sans-serif", 22))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(80)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(s)?;
        chart
            .configure_mesh()
            .x_desc(self.axes.cost)
            .y_desc(self.axes.error)
            .label_style(("sans-serif", 14))
            .x_labels(8)
            .y_labels(8)
            .x_label_formatter(&|v| format!("{v:.0e}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()
            .map_err(s)?;
        let mut methods: Vec<&str> = Vec::new();
        for r in &ok {
            if !methods.contains(&r.method.as_str()) {
                methods.push(&r.method);
            }
        }
        for (i, m) in methods.iter().enumerate() {
            let c = palette(i);
            let mut pts: Vec<(f64, f64)> = ok
                .iter()
                .filter(|r| r.method == *m)
                .map(|r| (r.cost, r.error))
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
            chart
                .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                .map_err(s)?
                .label(*m)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
            chart
                .draw_series(pts.into_iter().map(|p| Circle::new(p, 4, c.filled())))
                .map_err(s)?;
        }
        if let Some(tol) = self.axes.tolerance.filter(|t| *t > 0.0) {
            let dashes = dashed((x0, x1), tol, 24);
            chart
                .draw_series(
                    dashes
                        .into_iter()
                        .map(|seg| PathElement::new(seg, BLACK.stroke_width(1))),
                )
                .map_err(s)?
                .label(format!("tolerance {tol:.0e}"))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        }
        for r in &failed {
            let i = methods
                .iter()
                .position(|m| *m == r.method)
                .unwrap_or(methods.len());
            let c = palette(i);
            chart
                .draw_series(std::iter::once(Cross::new(
                    (r.cost, y_fail),
                    7,
                    c.stroke_width(3),
                )))
                .map_err(s)?;
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("{}: {}", r.method, r.failure.as_deref().unwrap_or("failed")),
                    (r.cost, y_fail * 1.3),
                    ("sans-serif", 12).into_font().color(&c),
                )))
                .map_err(s)?;
        }
        if !methods.is_empty() {
            legend(&mut chart, SeriesLabelPosition::LowerLeft)?;
        }
        Ok(())
    }
}

/// A work-precision chart: error against time per evaluation or step,
/// log-log, one series per method label (points with positive finite cost
/// and error only). Saved as `<path_stem>.svg` and `.png`; returns the files.
pub fn work_precision_chart(
    rows: &[WorkPrecisionPoint],
    title: &str,
    path_stem: &Path,
) -> Result<Vec<PathBuf>, AnalyzeError> {
    work_precision_chart_with(rows, title, WorkPrecisionAxes::default(), path_stem)
}

/// [`work_precision_chart`] with its axis labels and an optional tolerance
/// line; runs with a `failure` are crosses along the top at their cost.
pub fn work_precision_chart_with(
    rows: &[WorkPrecisionPoint],
    title: &str,
    axes: WorkPrecisionAxes,
    path_stem: &Path,
) -> Result<Vec<PathBuf>, AnalyzeError> {
    save(&WorkPrecision { rows, title, axes }, path_stem, (900, 650))
}

/// A horizontal dashed line at `y` across the log-scaled `[x0, x1]`, as
/// `n` segments evenly spaced in log x.
fn dashed((x0, x1): (f64, f64), y: f64, n: usize) -> Vec<Vec<(f64, f64)>> {
    let (l0, l1) = (x0.ln(), x1.ln());
    let at = |i: f64| (l0 + (l1 - l0) * i / (2 * n) as f64).exp();
    (0..n)
        .map(|i| vec![(at((2 * i) as f64), y), (at((2 * i + 1) as f64), y)])
        .collect()
}

/// A labelled series of points with error bars `(x, y, error)`.
pub type ErrorSeries = (String, Vec<(f64, f64, f64)>);

struct Dependence<'a> {
    series: &'a [ErrorSeries],
    x_label: &'a str,
    y_label: &'a str,
    title: &'a str,
}

impl Figure for Dependence<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(s)?;
        let all = || self.series.iter().flat_map(|(_, v)| v.iter());
        let (x0, x1) = padded_range(all().map(|p| p.0), 0.08);
        let (y0, y1) = padded_range(
            all().flat_map(|p| {
                let e = if p.2.is_finite() { p.2.abs() } else { 0.0 };
                [p.1 - e, p.1 + e]
            }),
            0.12,
        );
        let mut chart = ChartBuilder::on(root)
            .caption(self.title, ("sans-serif", 22))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(s)?;
        chart
            .configure_mesh()
            .x_desc(self.x_label)
            .y_desc(self.y_label)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(s)?;
        let xw = 0.01 * (x1 - x0);
        for (i, (label, pts)) in self.series.iter().enumerate() {
            let c = palette(i);
            let mut pts: Vec<(f64, f64, f64)> = pts
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart
                .draw_series(LineSeries::new(
                    pts.iter().map(|p| (p.0, p.1)),
                    c.mix(0.5).stroke_width(1),
                ))
                .map_err(s)?;
            chart
                .draw_series(pts.iter().map(|p| Circle::new((p.0, p.1), 5, c.filled())))
                .map_err(s)?
                .label(label.as_str())
                .legend(move |(x, y)| Circle::new((x + 10, y), 5, c.filled()));
            let bars = pts
                .iter()
                .filter(|p| p.2.is_finite() && p.2 > 0.0)
                .flat_map(|p| {
                    let (lo, hi) = (p.1 - p.2.abs(), p.1 + p.2.abs());
                    [
                        PathElement::new(vec![(p.0, lo), (p.0, hi)], c.stroke_width(2)),
                        PathElement::new(vec![(p.0 - xw, lo), (p.0 + xw, lo)], c.stroke_width(2)),
                        PathElement::new(vec![(p.0 - xw, hi), (p.0 + xw, hi)], c.stroke_width(2)),
                    ]
                });
            chart.draw_series(bars).map_err(s)?;
        }
        if !self.series.is_empty() {
            legend(&mut chart, SeriesLabelPosition::MiddleRight)?;
        }
        Ok(())
    }
}

/// A parameter-dependence chart: points with error bars, one series per
/// label (e.g. per outcome). Saved as `<path_stem>.svg` and `.png`.
pub fn dependence_chart(
    series: &[ErrorSeries],
    x_label: &str,
    y_label: &str,
    title: &str,
    path_stem: &Path,
) -> Result<Vec<PathBuf>, AnalyzeError> {
    save(
        &Dependence {
            series,
            x_label,
            y_label,
            title,
        },
        path_stem,
        (900, 600),
    )
}

/// One run of a stability map: a parameter value, a time step and how the
/// run ended.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityPoint {
    /// The parameter's value.
    pub x: f64,
    /// The time step.
    pub dt: f64,
    /// `None` for a run that reached its end; how it failed otherwise.
    pub failure: Option<String>,
}

struct StabilityMap<'a> {
    points: &'a [StabilityPoint],
    x_label: &'a str,
    title: &'a str,
    categories: &'a [String],
}

impl Figure for StabilityMap<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(s)?;
        let pts: Vec<&StabilityPoint> = self
            .points
            .iter()
            .filter(|p| p.x.is_finite() && p.dt.is_finite() && p.dt > 0.0)
            .collect();
        let (x0, x1) = padded_range(pts.iter().map(|p| p.x), 0.08);
        let lo = pts.iter().map(|p| p.dt).fold(f64::INFINITY, f64::min);
        let hi = pts.iter().map(|p| p.dt).fold(f64::NEG_INFINITY, f64::max);
        // room below the smallest step for the legend
        let (y0, y1) = if lo.is_finite() {
            (lo / 5.0, hi * 1.6)
        } else {
            (0.01, 1.0)
        };
        let mut chart = ChartBuilder::on(root)
            .caption(self.title, ("sans-serif", 22))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
            .map_err(s)?;
        // values that are names sit at 0, 1, 2, ...: each tick says its name
        let names = self.categories;
        let x_formatter = |v: &f64| -> String {
            if names.is_empty() {
                return tick(*v);
            }
            let i = v.round();
            if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < names.len() {
                names[i as usize].clone()
            } else {
                String::new()
            }
        };
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(self.x_label)
            .y_desc("time step dt")
            .label_style(("sans-serif", 14))
            .y_labels(6)
            .y_label_formatter(&|v| format!("{v:.3}"))
            .x_label_formatter(&x_formatter);
        if !names.is_empty() {
            // one tick per whole number of the padded range, so each name
            // gets its own
            mesh.x_labels(((x1 - x0).ceil() as usize + 1).max(2));
        }
        mesh.draw().map_err(s)?;
        // the largest dt that ran through, per value, as a line
        let mut xs: Vec<f64> = pts.iter().map(|p| p.x).collect();
        xs.sort_by(f64::total_cmp);
        xs.dedup();
        let edge: Vec<(f64, f64)> = xs
            .iter()
            .filter_map(|&x| {
                pts.iter()
                    .filter(|p| p.x == x && p.failure.is_none())
                    .map(|p| p.dt)
                    .fold(None, |m: Option<f64>, d| Some(m.map_or(d, |m| m.max(d))))
                    .map(|d| (x, d))
            })
            .collect();
        let green = RGBColor(30, 140, 60);
        chart
            .draw_series(LineSeries::new(edge, green.mix(0.6).stroke_width(2)))
            .map_err(s)?
            .label("largest dt that ran through")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], green));
        chart
            .draw_series(
                pts.iter()
                    .filter(|p| p.failure.is_none())
                    .map(|p| Circle::new((p.x, p.dt), 6, green.filled())),
            )
            .map_err(s)?
            .label("ran to t_end")
            .legend(move |(x, y)| Circle::new((x + 10, y), 6, green.filled()));
        let mut modes: Vec<&str> = Vec::new();
        for p in &pts {
            if let Some(m) = p.failure.as_deref()
                && !modes.contains(&m)
            {
                modes.push(m);
            }
        }
        for (i, m) in modes.iter().enumerate() {
            // the palette without its green, which marks the runs through
            let c = palette([1, 3, 4, 5, 6, 0, 7][i % 7]);
            chart
                .draw_series(
                    pts.iter()
                        .filter(|p| p.failure.as_deref() == Some(*m))
                        .map(|p| Cross::new((p.x, p.dt), 7, c.stroke_width(3))),
                )
                .map_err(s)?
                .label(format!("stopped: {m}"))
                .legend(move |(x, y)| Cross::new((x + 10, y), 6, c.stroke_width(3)));
        }
        legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        Ok(())
    }
}

/// A tick label: `v` to 6 significant digits, trailing zeros dropped (so a
/// tick at 0.7 + 1e-16 reads 0.7).
fn tick(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let decimals = (5 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A stability map: each run at (parameter value, dt) as a dot when it ran
/// to its end and a cross coloured by how it failed, with the largest dt
/// that ran through per value; dt on a log axis. `categories`: the names of
/// values that are not numbers, placed at 0, 1, 2, ... and written at
/// their ticks (empty for a numeric parameter). Saved as
/// `<path_stem>.svg` and `.png`.
pub fn stability_map(
    points: &[StabilityPoint],
    x_label: &str,
    title: &str,
    categories: &[String],
    path_stem: &Path,
) -> Result<Vec<PathBuf>, AnalyzeError> {
    save(
        &StabilityMap {
            points,
            x_label,
            title,
            categories,
        },
        path_stem,
        (900, 650),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A parameter whose values are names is drawn one value per tick,
    /// each tick written with its name; a numeric one with numbers.
    #[test]
    fn a_stability_map_by_name_writes_each_name_at_its_tick() {
        let dir = tempfile::tempdir().unwrap();
        let pts = |n: usize| -> Vec<StabilityPoint> {
            (0..n)
                .flat_map(|i| {
                    [
                        StabilityPoint {
                            x: i as f64,
                            dt: 0.1,
                            failure: None,
                        },
                        StabilityPoint {
                            x: i as f64,
                            dt: 0.4,
                            failure: Some("lam1 guard (node)".into()),
                        },
                    ]
                })
                .collect()
        };
        let names = ["bingham".to_string(), "quadratic".to_string()];
        // the map's SVG as text
        let svg_of = |x_label: &str, categories: &[String], stem: &str| -> String {
            let files =
                stability_map(&pts(2), x_label, "map", categories, &dir.path().join(stem)).unwrap();
            let svg = files.iter().find(|p| p.extension().unwrap() == "svg");
            std::fs::read_to_string(svg.unwrap()).unwrap()
        };
        let svg = svg_of("physics.closure", &names, "named");
        // plotters writes each text's content on a line of its own
        let texts = |svg: &str, t: &str| svg.lines().filter(|l| l.trim() == t).count();
        for n in &names {
            assert_eq!(texts(&svg, n), 1, "{n}");
        }
        let svg = svg_of("k", &[], "numeric");
        assert_eq!(texts(&svg, "bingham"), 0);
        assert_eq!(tick(0.7000000000000001), "0.7");
        assert_eq!(tick(1.2000000000000002), "1.2");
        assert_eq!(tick(1e-3), "0.001");
        assert_eq!(tick(250.0), "250");
        assert_eq!(texts(&svg, "stopped: lam1 guard (node)"), 1);
    }
}
