//! Reading a run folder's tables with polars (lazy scans of the Parquet
//! files), checking that they are the tables `track` writes and belong to
//! one run. Every error names the file.

use crate::error::AnalyzeError;
use crate::series::{Event, RunSeries};
use activenem_schemas::scenario::Scenario;
use polars::prelude::*;
use std::fs::File;
use std::path::{Path, PathBuf};

/// Everything the analysis takes from one run folder.
#[derive(Debug, Clone)]
pub struct RunTables {
    /// The run folder.
    pub dir: PathBuf,
    /// The object table as arrays, sorted by time.
    pub series: RunSeries,
    /// The events, sorted by time.
    pub events: Vec<Event>,
    /// Number of events per (kind, place), sorted by kind and place.
    pub event_counts: Vec<(String, String, u64)>,
    /// Number of tracks per birth kind, sorted.
    pub tracks_by_birth: Vec<(String, u64)>,
    /// Number of rows of the defects table.
    pub defect_rows: u64,
    /// The resolved scenario stored in the object table (empty if none).
    pub run_config: String,
    /// The scenario parsed from it (`None` when none was stored).
    pub scenario: Option<Scenario>,
}

/// Key-value metadata and row count of a Parquet file.
struct FileInfo {
    run_config: String,
    source_hash: String,
    rows: u64,
}

fn file_info(path: &Path) -> Result<FileInfo, AnalyzeError> {
    if !path.is_file() {
        return Err(AnalyzeError::Missing {
            path: path.to_path_buf(),
        });
    }
    let file = File::open(path).map_err(|e| AnalyzeError::Unreadable {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    // arrow-rs keeps the table's key-value metadata inside the encoded
    // Arrow schema, which polars does not expose: read it with the parquet
    // crate (footer only, no rows).
    let builder = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file)
        .map_err(|e| AnalyzeError::Unreadable {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
    let kv = builder.schema().metadata();
    let get = |k: &str| kv.get(k).cloned().unwrap_or_default();
    let info = FileInfo {
        run_config: get("activenem.run_config"),
        source_hash: get("activenem.source_hash"),
        rows: builder.metadata().file_metadata().num_rows().max(0) as u64,
    };
    Ok(info)
}

/// Which kind of column a table needs.
#[derive(Clone, Copy)]
enum Kind {
    Number,
    Text,
}

/// A lazy scan of `path`, after checking it has `columns` of the right kinds.
fn scan(
    path: &Path,
    table: &'static str,
    columns: &[(&str, Kind)],
) -> Result<LazyFrame, AnalyzeError> {
    let unreadable = |e: PolarsError| AnalyzeError::Unreadable {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let pl_path = PlRefPath::try_from_path(path).map_err(unreadable)?;
    let args = ScanArgsParquet {
        glob: false,
        ..Default::default()
    };
    let mut lf = LazyFrame::scan_parquet(pl_path, args).map_err(unreadable)?;
    let schema = lf.collect_schema().map_err(unreadable)?;
    for (name, kind) in columns {
        let Some(dt) = schema.get(name) else {
            return Err(AnalyzeError::Mismatch {
                path: path.to_path_buf(),
                table,
                message: format!("column `{name}` is missing"),
            });
        };
        let fits = match kind {
            Kind::Number => dt.is_primitive_numeric(),
            Kind::Text => matches!(dt, DataType::String),
        };
        if !fits {
            return Err(AnalyzeError::Mismatch {
                path: path.to_path_buf(),
                table,
                message: format!(
                    "column `{name}` has type {dt}, expected {}",
                    match kind {
                        Kind::Number => "a number",
                        Kind::Text => "text",
                    }
                ),
            });
        }
    }
    Ok(lf)
}

fn collect(lf: LazyFrame, path: &Path) -> Result<DataFrame, AnalyzeError> {
    lf.collect().map_err(|e| AnalyzeError::Unreadable {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

fn f64_column(df: &DataFrame, name: &str, path: &Path) -> Result<Vec<f64>, AnalyzeError> {
    let err = |e: PolarsError| AnalyzeError::Unreadable {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let c = df.column(name).map_err(err)?;
    Ok(c.f64()
        .map_err(err)?
        .iter()
        .map(|v| v.unwrap_or(f64::NAN))
        .collect())
}

fn str_column(df: &DataFrame, name: &str, path: &Path) -> Result<Vec<String>, AnalyzeError> {
    let err = |e: PolarsError| AnalyzeError::Unreadable {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let c = df.column(name).map_err(err)?;
    Ok(c.str()
        .map_err(err)?
        .iter()
        .map(|v| v.unwrap_or("").to_string())
        .collect())
}

fn u64_column(df: &DataFrame, name: &str, path: &Path) -> Result<Vec<u64>, AnalyzeError> {
    let err = |e: PolarsError| AnalyzeError::Unreadable {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let c = df
        .column(name)
        .map_err(err)?
        .cast(&DataType::UInt64)
        .map_err(err)?;
    Ok(c.u64()
        .map_err(err)?
        .iter()
        .map(|v| v.unwrap_or(0))
        .collect())
}

const OBJECT_COLUMNS: [&str; 11] = [
    "t", "x", "y", "u_x", "u_y", "m_o", "lam1_min", "lam1_max", "u_max", "n_plus", "n_minus",
];

/// Reads a run folder: `object.parquet` (required, non-empty),
/// `events.parquet`, `tracks.parquet` and `defects.parquet` (required,
/// possibly empty), all from the same run.
pub fn read_run(dir: &Path) -> Result<RunTables, AnalyzeError> {
    let obj_path = dir.join("object.parquet");
    let ev_path = dir.join("events.parquet");
    let tr_path = dir.join("tracks.parquet");
    let de_path = dir.join("defects.parquet");
    let obj_info = file_info(&obj_path)?;
    if obj_info.rows == 0 {
        return Err(AnalyzeError::Empty {
            path: obj_path,
            table: "object",
        });
    }
    for other in [&ev_path, &tr_path, &de_path] {
        let info = file_info(other)?;
        let differs = |a: &str, b: &str| !a.is_empty() && !b.is_empty() && a != b;
        if differs(&info.source_hash, &obj_info.source_hash) {
            return Err(AnalyzeError::MismatchedRun {
                path: other.clone(),
                other: obj_path,
                message: format!(
                    "source hash {} differs from {}",
                    info.source_hash, obj_info.source_hash
                ),
            });
        }
        if differs(&info.run_config, &obj_info.run_config) {
            return Err(AnalyzeError::MismatchedRun {
                path: other.clone(),
                other: obj_path,
                message: "the stored run configs differ".into(),
            });
        }
    }

    // Object table.
    let cols: Vec<(&str, Kind)> = OBJECT_COLUMNS.iter().map(|c| (*c, Kind::Number)).collect();
    let lf = scan(&obj_path, "object", &cols)?;
    let df = collect(
        lf.select(
            OBJECT_COLUMNS
                .iter()
                .map(|c| col(*c).cast(DataType::Float64))
                .collect::<Vec<_>>(),
        )
        .sort(["t"], SortMultipleOptions::default()),
        &obj_path,
    )?;
    let get = |name: &str| f64_column(&df, name, &obj_path);
    let series = RunSeries {
        t: get("t")?,
        x: get("x")?,
        y: get("y")?,
        u_x: get("u_x")?,
        u_y: get("u_y")?,
        m_o: get("m_o")?,
        lam1_min: get("lam1_min")?,
        lam1_max: get("lam1_max")?,
        u_max: get("u_max")?,
        n_plus: get("n_plus")?,
        n_minus: get("n_minus")?,
    };
    if series.is_empty() {
        return Err(AnalyzeError::Empty {
            path: obj_path,
            table: "object",
        });
    }
    if let Some(i) = (0..series.len())
        .find(|&i| !(series.t[i].is_finite() && series.x[i].is_finite() && series.y[i].is_finite()))
    {
        return Err(AnalyzeError::Mismatch {
            path: obj_path,
            table: "object",
            message: format!("row {i} has a non-finite t, x or y"),
        });
    }

    // Events: the rows, and counts per kind and place.
    let lf = scan(
        &ev_path,
        "events",
        &[
            ("t", Kind::Number),
            ("kind", Kind::Text),
            ("place", Kind::Text),
        ],
    )?;
    let df = collect(
        lf.clone()
            .select([col("t").cast(DataType::Float64), col("kind"), col("place")])
            .sort(["t"], SortMultipleOptions::default()),
        &ev_path,
    )?;
    let (et, ek, ep) = (
        f64_column(&df, "t", &ev_path)?,
        str_column(&df, "kind", &ev_path)?,
        str_column(&df, "place", &ev_path)?,
    );
    let events: Vec<Event> = (0..et.len())
        .map(|i| Event {
            t: et[i],
            kind: ek[i].clone(),
            place: ep[i].clone(),
        })
        .collect();
    let (t0, t1) = (series.t[0], series.t[series.len() - 1]);
    let tol = 1e-9 * (1.0 + (t1 - t0).abs());
    if let Some(e) = events
        .iter()
        .find(|e| !(e.t >= t0 - tol && e.t <= t1 + tol))
    {
        return Err(AnalyzeError::MismatchedRun {
            path: ev_path,
            other: obj_path,
            message: format!(
                "an event at t = {} lies outside the object table's t in [{t0}, {t1}]",
                e.t
            ),
        });
    }
    let df = collect(
        lf.group_by([col("kind"), col("place")])
            .agg([len().alias("n")])
            .sort(["kind", "place"], SortMultipleOptions::default()),
        &ev_path,
    )?;
    let (k, pl, nn) = (
        str_column(&df, "kind", &ev_path)?,
        str_column(&df, "place", &ev_path)?,
        u64_column(&df, "n", &ev_path)?,
    );
    let event_counts = (0..k.len())
        .map(|i| (k[i].clone(), pl[i].clone(), nn[i]))
        .collect();

    // Tracks: counts per birth kind.
    let lf = scan(
        &tr_path,
        "tracks",
        &[("id", Kind::Number), ("birth_kind", Kind::Text)],
    )?;
    let df = collect(
        lf.group_by([col("birth_kind")])
            .agg([len().alias("n")])
            .sort(["birth_kind"], SortMultipleOptions::default()),
        &tr_path,
    )?;
    let (bk, bn) = (
        str_column(&df, "birth_kind", &tr_path)?,
        u64_column(&df, "n", &tr_path)?,
    );
    let tracks_by_birth = bk.into_iter().zip(bn).collect();

    // Defects: checked and counted.
    let lf = scan(
        &de_path,
        "defects",
        &[
            ("t", Kind::Number),
            ("track_id", Kind::Number),
            ("charge", Kind::Number),
            ("x", Kind::Number),
            ("y", Kind::Number),
        ],
    )?;
    let df = collect(lf.select([len().alias("n")]), &de_path)?;
    let defect_rows = u64_column(&df, "n", &de_path)?
        .first()
        .copied()
        .unwrap_or(0);

    let scenario = if obj_info.run_config.trim().is_empty() {
        None
    } else {
        Some(
            Scenario::from_toml_str(&obj_info.run_config, &[]).map_err(|e| {
                AnalyzeError::BadConfig {
                    path: obj_path.clone(),
                    message: e.to_string(),
                }
            })?,
        )
    };
    Ok(RunTables {
        dir: dir.to_path_buf(),
        series,
        events,
        event_counts,
        tracks_by_birth,
        defect_rows,
        run_config: obj_info.run_config,
        scenario,
    })
}
