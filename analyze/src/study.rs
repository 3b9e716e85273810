//! Parameter studies across runs (or across the windows of a continuation
//! run): which parameter varies, and how r_eq, amplitude and period depend
//! on it.

use crate::error::AnalyzeError;
use crate::plot::{ErrorSeries, dependence_chart};
use activenem_schemas::tables::SummaryRow;
use std::path::{Path, PathBuf};

/// The parameters a study can vary, as SummaryRow field names.
pub const PARAMETERS: [&str; 5] = ["alpha", "zeta", "d_t", "beta", "d_r"];

/// The value of parameter `name` (one of [`PARAMETERS`]) in a row.
pub fn parameter(row: &SummaryRow, name: &str) -> f64 {
    match name {
        "alpha" => row.alpha,
        "zeta" => row.zeta,
        "d_t" => row.d_t,
        "beta" => row.beta,
        "d_r" => row.d_r,
        _ => f64::NAN,
    }
}

/// How a parameter is written in text and on axes.
pub fn display_name(name: &str) -> &str {
    match name {
        "alpha" => "alpha",
        "zeta" => "zeta",
        "d_t" => "d_T",
        "beta" => "beta",
        "d_r" => "d_R",
        other => other,
    }
}

/// Distinct finite values (relative tolerance 1e-9), sorted.
pub fn distinct(values: impl IntoIterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-300));
    v
}

/// The parameters (of [`PARAMETERS`]) that take more than one value across
/// the rows.
pub fn varying_parameters(rows: &[SummaryRow]) -> Vec<&'static str> {
    PARAMETERS
        .iter()
        .copied()
        .filter(|p| distinct(rows.iter().map(|r| parameter(r, p))).len() > 1)
        .collect()
}

/// The rows sorted by parameter `name` (ties by run name).
pub fn sorted_by<'a>(rows: &'a [SummaryRow], name: &str) -> Vec<&'a SummaryRow> {
    let mut v: Vec<&SummaryRow> = rows.iter().collect();
    v.sort_by(|a, b| {
        parameter(a, name)
            .total_cmp(&parameter(b, name))
            .then_with(|| a.run.cmp(&b.run))
    });
    v
}

/// Points `(value, y, error)` of the rows labelled `label`.
fn points(
    rows: &[&SummaryRow],
    name: &str,
    label: &str,
    y: impl Fn(&SummaryRow) -> Option<(f64, f64)>,
) -> Vec<(f64, f64, f64)> {
    rows.iter()
        .filter(|r| r.label == label)
        .filter_map(|r| y(r).map(|(v, e)| (parameter(r, name), v, e)))
        .collect()
}

/// The labels of a periodic outcome, whose runs have a period and an
/// amplitude: a limit cycle through the centre and one that misses it.
pub const PERIODIC: [&str; 2] = ["limit_cycle", "precessing"];

/// The charts of one varying parameter: `r_eq_vs_<p>`, `amplitude_vs_<p>`,
/// `period_vs_<p>` (each only when some run has the quantity). Returns the
/// files.
pub fn dependence_charts(
    rows: &[SummaryRow],
    name: &str,
    dir: &Path,
) -> Result<Vec<PathBuf>, AnalyzeError> {
    let sorted = sorted_by(rows, name);
    let pname = display_name(name);
    let mut out = Vec::new();
    let fixed: Vec<ErrorSeries> = vec![(
        "fixed_point (bar: |drift|)".into(),
        points(&sorted, name, "fixed_point", |r| {
            r.r_eq.map(|v| (v, r.r_eq_drift.unwrap_or(0.0).abs()))
        }),
    )];
    if !fixed[0].1.is_empty() {
        out.extend(dependence_chart(
            &fixed,
            pname,
            "r_eq",
            &format!("equilibrium radius r_eq against {pname}"),
            &dir.join(format!("r_eq_vs_{name}")),
        )?);
    }
    let periodic = |f: &dyn Fn(&SummaryRow) -> Option<(f64, f64)>| -> Vec<ErrorSeries> {
        PERIODIC
            .iter()
            .map(|l| {
                (
                    format!("{l} (bar: std over cycles)"),
                    points(&sorted, name, l, f),
                )
            })
            .filter(|(_, p)| !p.is_empty())
            .collect()
    };
    let amp = periodic(&|r| r.amplitude.map(|v| (v, r.amplitude_std.unwrap_or(0.0))));
    if !amp.is_empty() {
        out.extend(dependence_chart(
            &amp,
            pname,
            "amplitude r_o^max",
            &format!("oscillation amplitude against {pname}"),
            &dir.join(format!("amplitude_vs_{name}")),
        )?);
    }
    let per = periodic(&|r| r.period.map(|v| (v, r.period_std.unwrap_or(0.0))));
    if !per.is_empty() {
        out.extend(dependence_chart(
            &per,
            pname,
            "period T",
            &format!("oscillation period against {pname}"),
            &dir.join(format!("period_vs_{name}")),
        )?);
    }
    Ok(out)
}
