//! Many run folders to `summary.parquet`, `report.md` and `plots/`.

use crate::classify::{RunAnalysis, analyze_series};
use crate::error::AnalyzeError;
use crate::params::AnalyzeParams;
use crate::plot::run::run_figures;
use crate::read::{RunTables, read_run};
use crate::report::write_report;
use crate::study::{dependence_charts, varying_parameters};
use activenem_schemas::scenario::Scenario;
use activenem_schemas::staged::Staged;
use activenem_schemas::tables::{SummaryRow, TableMeta, write_table_staged};
use std::path::{Path, PathBuf};

/// One analysed run folder.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// Name used in the summary and the plot files (the folder name).
    pub name: String,
    /// The tables read.
    pub tables: RunTables,
    /// One analysis per window (one for a run without ramps).
    pub analyses: Vec<RunAnalysis>,
    /// The figures drawn for it.
    pub plots: Vec<PathBuf>,
}

/// What [`analyze_runs`] produced.
#[derive(Debug, Clone)]
pub struct AnalyzeReport {
    /// The summary rows (one per run, or per window of a continuation run).
    pub rows: Vec<SummaryRow>,
    /// Per-run details.
    pub runs: Vec<RunResult>,
    /// The parameters that vary across the rows.
    pub varying: Vec<&'static str>,
    /// `summary.parquet`.
    pub summary_path: PathBuf,
    /// `report.md`.
    pub report_path: PathBuf,
    /// The parameter-dependence charts.
    pub study_plots: Vec<PathBuf>,
}

/// The windows a continuation run is analysed in: before the ramps, the
/// ramp span cut into `n` equal windows, after the ramps (each only if it
/// holds data). `None` without ramps.
pub fn ramp_windows(scenario: &Scenario, t0: f64, t1: f64, n: usize) -> Option<Vec<(f64, f64)>> {
    let r = &scenario.physics.ramp;
    let spans: Vec<(f64, f64)> = [r.alpha, r.zeta, r.d_t]
        .iter()
        .flatten()
        .map(|r| (r.t_start, r.t_end))
        .collect();
    if spans.is_empty() {
        return None;
    }
    let rs = spans
        .iter()
        .map(|s| s.0)
        .fold(f64::INFINITY, f64::min)
        .max(t0);
    let re = spans
        .iter()
        .map(|s| s.1)
        .fold(f64::NEG_INFINITY, f64::max)
        .min(t1);
    let mut w = Vec::new();
    if rs > t0 {
        w.push((t0, rs));
    }
    if re > rs {
        let n = n.max(1);
        for k in 0..n {
            let a = rs + (re - rs) * k as f64 / n as f64;
            let b = rs + (re - rs) * (k + 1) as f64 / n as f64;
            w.push((a, b));
        }
    }
    if t1 > re.max(rs) {
        w.push((re.max(rs), t1));
    }
    Some(w)
}

/// The summary row of one analysis; parameters at time `t_param`.
pub fn summary_row(
    run: &str,
    scenario: Option<&Scenario>,
    a: &RunAnalysis,
    t_param: f64,
) -> SummaryRow {
    let (container, alpha, beta, zeta, d_t, d_r, x0, y0) = match scenario {
        Some(sc) => {
            let at = sc.physics.at(t_param);
            (
                sc.container().describe(),
                at.alpha,
                sc.physics.beta,
                at.zeta,
                at.d_t,
                sc.physics.d_r,
                sc.geometry.object_centre[0],
                sc.geometry.object_centre[1],
            )
        }
        None => {
            let nan = f64::NAN;
            ("unknown".to_string(), nan, nan, nan, nan, nan, nan, nan)
        }
    };
    SummaryRow {
        run: run.to_string(),
        container,
        alpha,
        beta,
        zeta,
        d_t,
        d_r,
        x0,
        y0,
        label: a.label.as_str().to_string(),
        window_start: a.window_start,
        window_end: a.window_end,
        period: a.period,
        period_std: a.period_std,
        amplitude: a.amplitude,
        amplitude_std: a.amplitude_std,
        r_eq: a.r_eq,
        r_eq_drift: a.r_eq_drift,
        m_o: a.m_o,
        settle_time: a.settle_time,
        events_per_cycle: a.events_per_cycle,
        evidence: a.evidence.clone(),
    }
}

/// File-name-safe version of a run name.
fn safe(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> AnalyzeError + '_ {
    move |source| AnalyzeError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Reads the run folders, analyses each (in windows for continuation runs),
/// and writes `out_dir/summary.parquet` (schemas' `summary` table),
/// `out_dir/report.md` and `out_dir/plots/*.svg|png` (per-run figures and,
/// when a parameter varies, its dependence charts).
pub fn analyze_runs(
    run_dirs: &[PathBuf],
    out_dir: &Path,
    params: &AnalyzeParams,
) -> Result<AnalyzeReport, AnalyzeError> {
    if run_dirs.is_empty() {
        return Err(AnalyzeError::NoRuns);
    }
    let tables: Vec<RunTables> = run_dirs
        .iter()
        .map(|d| read_run(d))
        .collect::<Result<_, _>>()?;
    let plots_dir = out_dir.join("plots");
    std::fs::create_dir_all(&plots_dir).map_err(io_err(&plots_dir))?;

    let mut names: Vec<String> = Vec::new();
    for (i, t) in tables.iter().enumerate() {
        let base = t
            .dir
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .filter(|s| !s.is_empty())
            .unwrap_or_else(|| format!("run{i}"));
        let mut name = base.clone();
        let mut k = 2;
        while names.contains(&name) {
            name = format!("{base}_{k}");
            k += 1;
        }
        names.push(name);
    }

    let mut rows = Vec::new();
    let mut runs = Vec::new();
    for (tables, name) in tables.into_iter().zip(names) {
        let s = &tables.series;
        let (t0, t1) = (s.t[0], s.t[s.len() - 1]);
        let event_times: Vec<f64> = tables.events.iter().map(|e| e.t).collect();
        let windows = tables
            .scenario
            .as_ref()
            .and_then(|sc| ramp_windows(sc, t0, t1, params.ramp_windows));
        let mut analyses = Vec::new();
        match &windows {
            None => {
                let a = analyze_series(s, &event_times, None, params);
                rows.push(summary_row(&name, tables.scenario.as_ref(), &a, t1));
                analyses.push(a);
            }
            Some(ws) => {
                for &(a0, a1) in ws {
                    let part = s.slice_time(a0, a1);
                    let a = analyze_series(&part, &event_times, Some((a0, a1)), params);
                    let label = format!("{name}@{a0:.6}-{a1:.6}");
                    rows.push(summary_row(
                        &label,
                        tables.scenario.as_ref(),
                        &a,
                        0.5 * (a0 + a1),
                    ));
                    analyses.push(a);
                }
            }
        }
        let mut plots = Vec::new();
        if params.plots {
            let container = tables.scenario.as_ref().map(|sc| sc.container());
            let object_radius = tables.scenario.as_ref().map(|sc| sc.geometry.object_radius);
            // Continuation runs: the last window's analysis in the captions.
            let last = analyses.last().expect("at least one window");
            plots = run_figures(
                &name,
                s,
                &tables.events,
                container.as_ref(),
                object_radius,
                last,
                &plots_dir.join(safe(&name)),
            )?;
        }
        runs.push(RunResult {
            name,
            tables,
            analyses,
            plots,
        });
    }

    let varying = varying_parameters(&rows);
    let mut study_plots = Vec::new();
    if params.plots {
        for p in varying
            .iter()
            .filter(|p| ["alpha", "zeta", "d_t"].contains(p))
        {
            study_plots.extend(dependence_charts(&rows, p, &plots_dir)?);
        }
    }

    let summary_path = out_dir.join("summary.parquet");
    let run_config = if runs.len() == 1 {
        runs[0].tables.run_config.clone()
    } else {
        String::new()
    };
    let mut meta = TableMeta::new(run_config, "");
    meta.extra
        .push(("writer".into(), "activenem-analyze".into()));
    meta.extra.push((
        "runs".into(),
        run_dirs
            .iter()
            .map(|d| d.display().to_string())
            .collect::<Vec<_>>()
            .join("\n"),
    ));
    // the summary and the report replace the old ones together
    let mut staged = Staged::new();
    write_table_staged(&mut staged, &summary_path, &rows, &meta)?;

    let report = AnalyzeReport {
        rows,
        runs,
        varying,
        summary_path,
        report_path: out_dir.join("report.md"),
        study_plots,
    };
    let text = write_report(&report, out_dir, params);
    staged
        .write(&report.report_path, text.as_bytes())
        .map_err(io_err(&report.report_path))?;
    staged
        .commit()
        .map_err(|(path, source)| AnalyzeError::Io { path, source })?;
    Ok(report)
}
