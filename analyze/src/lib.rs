//! Analysis of tracked runs: outcome labels, periods, amplitudes, fixed points,
//! parameter studies and plots. Depends on `activenem-schemas`, never on the solver.
//!
//! - [`classify::analyze_series`]: the per-run analysis, a pure function on
//!   arrays ([`series::RunSeries`]).
//! - [`read::read_run`]: a run folder's tables through the parquet crate's Arrow reader.
//! - [`analyze_runs`]: many run folders to `summary.parquet`, `report.md`
//!   and `plots/`, with the parameter study across them.
//! - [`paper::fixed_point_headlines`]: a run's headline numbers beside the
//!   paper's (`data/reference/paper.json`).
//! - [`validation`]: the table of `activenem validate` (the paper's
//!   numbers beside the runs').
//! - [`plot`]: the figures, and generic charts other stages call
//!   ([`plot::work_precision_chart`], [`plot::line_chart`]).

pub mod classify;
pub mod error;
pub mod paper;
pub mod params;
pub mod plot;
pub mod read;
pub mod report;
pub mod run;
pub mod series;
pub mod signal;
pub mod study;
pub mod validation;

pub use classify::{Outcome, RunAnalysis, analyze_series};
pub use error::AnalyzeError;
pub use params::AnalyzeParams;
pub use plot::{
    StabilityPoint, WorkPrecisionAxes, WorkPrecisionPoint, line_chart, stability_map,
    work_precision_chart, work_precision_chart_with,
};
pub use run::{AnalyzeReport, analyze_runs};
pub use series::{Event, RunSeries};
