//! `report.md`: the numbers of every run, the evidence behind each label,
//! the parameter-dependence tables and links to the plots.

use crate::params::AnalyzeParams;
use crate::run::AnalyzeReport;
use crate::study::{display_name, distinct, parameter, sorted_by};
use activenem_schemas::tables::SummaryRow;
use std::fmt::Write;
use std::path::Path;

fn num(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.5}"),
        Some(_) => "NaN".into(),
        None => "–".into(),
    }
}

fn pm(v: Option<f64>, e: Option<f64>) -> String {
    match (v, e) {
        (Some(v), Some(e)) => format!("{v:.5} ± {e:.2e}"),
        (Some(v), None) => format!("{v:.5}"),
        _ => "–".into(),
    }
}

fn with_drift(v: Option<f64>, d: Option<f64>) -> String {
    match (v, d) {
        (Some(v), Some(d)) => format!("{v:.5} (drift {d:+.2e})"),
        (Some(v), None) => format!("{v:.5}"),
        _ => "–".into(),
    }
}

fn g(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        "?".into()
    }
}

fn link(path: &Path, out_dir: &Path) -> String {
    path.strip_prefix(out_dir)
        .unwrap_or(path)
        .to_string_lossy()
        .replace('\\', "/")
}

fn summary_table(out: &mut String, rows: &[&SummaryRow]) {
    let _ = writeln!(
        out,
        "| run | container | alpha | zeta | d_T | x0 | label | window | period T | amplitude r_o^max | r_eq (drift) | m_o | settled at | events / cycle |"
    );
    let _ = writeln!(
        out,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in rows {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | ({}, {}) | **{}** | [{:.4}, {:.4}] | {} | {} | {} | {} | {} | {} |",
            r.run,
            r.container,
            g(r.alpha),
            g(r.zeta),
            g(r.d_t),
            g(r.x0),
            g(r.y0),
            r.label,
            r.window_start,
            r.window_end,
            pm(r.period, r.period_std),
            pm(r.amplitude, r.amplitude_std),
            with_drift(r.r_eq, r.r_eq_drift),
            num(r.m_o),
            num(r.settle_time),
            num(r.events_per_cycle),
        );
    }
}

/// The text of `report.md`.
pub fn write_report(report: &AnalyzeReport, out_dir: &Path, params: &AnalyzeParams) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "# activenem analysis\n");
    let _ = writeln!(
        o,
        "{} run folder(s), {} summary row(s). Table: `summary.parquet`. Uncertainties are standard deviations over the settled cycles (period, amplitude) or the fitted drift of r_o over the window (r_eq).\n",
        report.runs.len(),
        report.rows.len()
    );
    let _ = writeln!(o, "## Outcomes\n");
    let all: Vec<&SummaryRow> = report.rows.iter().collect();
    summary_table(&mut o, &all);

    let _ = writeln!(o, "\n## Evidence\n");
    for r in &report.rows {
        let _ = writeln!(o, "- **{}** `{}`: {}", r.run, r.label, r.evidence);
    }
    let _ = writeln!(
        o,
        "\nTolerances: window = last {}, speed_tol {:.1e}, r_tol {:.1e}, period_tol {}, amplitude_tol {}, centre_tol {}, u_tol {:.1e}, iso_tol {}, min_cycles {}, settled_fraction {}, min_samples {}.",
        if params.window_length > 0.0 {
            format!("{} time units", params.window_length)
        } else {
            format!("{} of the run", params.window_fraction)
        },
        params.speed_tol,
        params.r_tol,
        params.period_tol,
        params.amplitude_tol,
        params.centre_tol,
        params.u_tol,
        params.iso_tol,
        params.min_cycles,
        params.settled_fraction,
        params.min_samples
    );

    let _ = writeln!(o, "\n## Runs\n");
    for run in &report.runs {
        let t = &run.tables;
        let _ = writeln!(o, "### {}\n", run.name);
        let _ = writeln!(
            o,
            "Folder `{}`; {} frames, t in [{}, {}]; {} defect rows; {} events.\n",
            t.dir.display(),
            t.series.len(),
            t.series.t[0],
            t.series.t[t.series.len() - 1],
            t.defect_rows,
            t.events.len()
        );
        if let Some(sc) = &t.scenario {
            let _ = writeln!(o, "Scenario `{}`: {}\n", sc.name, sc.description);
        }
        if !t.event_counts.is_empty() {
            let _ = writeln!(o, "| event kind | place | count |\n|---|---|---|");
            for (k, p, n) in &t.event_counts {
                let _ = writeln!(o, "| {k} | {p} | {n} |");
            }
            let _ = writeln!(o);
        }
        if !t.tracks_by_birth.is_empty() {
            let list: Vec<String> = t
                .tracks_by_birth
                .iter()
                .map(|(k, n)| format!("{k} {n}"))
                .collect();
            let _ = writeln!(o, "Tracks by birth: {}.\n", list.join(", "));
        }
        for p in run
            .plots
            .iter()
            .filter(|p| p.extension().is_some_and(|e| e == "png"))
        {
            let l = link(p, out_dir);
            let _ = writeln!(o, "![{l}]({l})");
        }
        let _ = writeln!(o);
    }

    let _ = writeln!(o, "## Parameter dependence\n");
    if report.varying.is_empty() {
        let _ = writeln!(o, "No parameter varies across the runs.");
    }
    for p in &report.varying {
        let pname = display_name(p);
        let others: Vec<&str> = report
            .varying
            .iter()
            .filter(|q| *q != p)
            .map(|q| display_name(q))
            .collect();
        let values = distinct(report.rows.iter().map(|r| parameter(r, p)));
        let _ = writeln!(
            o,
            "### against {pname}\n\n{} values from {} to {}{}.\n",
            values.len(),
            values[0],
            values[values.len() - 1],
            if others.is_empty() {
                String::new()
            } else {
                format!(
                    " (also varying: {}, so this is not a clean one-parameter study)",
                    others.join(", ")
                )
            }
        );
        let _ = writeln!(
            o,
            "| {pname} | run | label | r_eq (drift) | amplitude | period |\n|---|---|---|---|---|---|"
        );
        for r in sorted_by(&report.rows, p) {
            let _ = writeln!(
                o,
                "| {} | {} | {} | {} | {} | {} |",
                g(parameter(r, p)),
                r.run,
                r.label,
                with_drift(r.r_eq, r.r_eq_drift),
                pm(r.amplitude, r.amplitude_std),
                pm(r.period, r.period_std)
            );
        }
        let _ = writeln!(o);
        let stem = |q: &str| format!("plots/{q}_vs_{p}.png");
        for q in ["r_eq", "amplitude", "period"] {
            let f = stem(q);
            if report.study_plots.iter().any(|sp| link(sp, out_dir) == f) {
                let _ = writeln!(o, "![{f}]({f})");
            }
        }
        let _ = writeln!(o);
    }
    o
}
