//! Reading a run folder's tables with the parquet crate's Arrow reader,
//! checking that they are the tables `track` writes and belong to one run.
//! Every error names the file. The tables are small (one row per output
//! frame or event), so each is read whole and sorted here.

use crate::error::AnalyzeError;
use crate::series::{Event, RunSeries};
use activenem_schemas::scenario::Scenario;
use arrow_array::cast::AsArray;
use arrow_array::types::Float64Type;
use arrow_array::{Array, RecordBatch};
use arrow_cast::cast;
use arrow_schema::DataType;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::collections::BTreeMap;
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
    // The footer only, no rows. arrow-rs keeps the table's key-value
    // metadata inside the encoded Arrow schema.
    let builder = open(path)?;
    let kv = builder.schema().metadata();
    let get = |k: &str| kv.get(k).cloned().unwrap_or_default();
    let info = FileInfo {
        run_config: get("activenem.run_config"),
        source_hash: get("activenem.source_hash"),
        rows: builder.metadata().file_metadata().num_rows().max(0) as u64,
    };
    Ok(info)
}

/// A Parquet file opened for reading (the footer parsed).
fn open(path: &Path) -> Result<ParquetRecordBatchReaderBuilder<File>, AnalyzeError> {
    let unreadable = |message: String| AnalyzeError::Unreadable {
        path: path.to_path_buf(),
        message,
    };
    let file = File::open(path).map_err(|e| unreadable(e.to_string()))?;
    activenem_schemas::tables::open_parquet(file).map_err(unreadable)
}

/// Which kind of column a table needs.
#[derive(Clone, Copy)]
enum Kind {
    Number,
    Text,
}

/// One column read whole.
enum Column {
    Number(Vec<f64>),
    Text(Vec<String>),
}

/// A table's needed columns, read whole, by name.
struct Table {
    columns: BTreeMap<String, Column>,
    rows: usize,
}

impl Table {
    fn numbers(&self, name: &str) -> &[f64] {
        match self.columns.get(name) {
            Some(Column::Number(v)) => v,
            _ => &[],
        }
    }

    fn texts(&self, name: &str) -> &[String] {
        match self.columns.get(name) {
            Some(Column::Text(v)) => v,
            _ => &[],
        }
    }
}

/// Reads `columns` of `path` whole, after checking each exists with the
/// right kind (any integer or float type is a number; text may be plain or
/// dictionary-encoded). Numbers are cast to f64 (nulls become NaN), texts
/// to strings (nulls become empty).
fn read_table(
    path: &Path,
    table: &'static str,
    columns: &[(&str, Kind)],
) -> Result<Table, AnalyzeError> {
    let unreadable = |message: String| AnalyzeError::Unreadable {
        path: path.to_path_buf(),
        message,
    };
    let builder = open(path)?;
    let schema = builder.schema().clone();
    for (name, kind) in columns {
        let Ok(field) = schema.field_with_name(name) else {
            return Err(AnalyzeError::Mismatch {
                path: path.to_path_buf(),
                table,
                message: format!("column `{name}` is missing"),
            });
        };
        let dt = field.data_type();
        let text = |dt: &DataType| {
            matches!(
                dt,
                DataType::Utf8 | DataType::LargeUtf8 | DataType::Utf8View
            )
        };
        let fits = match kind {
            Kind::Number => dt.is_numeric(),
            Kind::Text => match dt {
                DataType::Dictionary(_, v) => text(v),
                other => text(other),
            },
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
    let reader = builder.build().map_err(|e| unreadable(e.to_string()))?;
    let mut out: BTreeMap<String, Column> = columns
        .iter()
        .map(|(name, kind)| {
            let c = match kind {
                Kind::Number => Column::Number(Vec::new()),
                Kind::Text => Column::Text(Vec::new()),
            };
            (name.to_string(), c)
        })
        .collect();
    let mut rows = 0;
    for batch in reader {
        let batch: RecordBatch = batch.map_err(|e| unreadable(e.to_string()))?;
        rows += batch.num_rows();
        for (name, _) in columns {
            let Some(array) = batch.column_by_name(name) else {
                return Err(unreadable(format!(
                    "column `{name}` is missing from a row group"
                )));
            };
            match out.get_mut(*name) {
                Some(Column::Number(v)) => {
                    let a =
                        cast(array, &DataType::Float64).map_err(|e| unreadable(e.to_string()))?;
                    let a = a.as_primitive::<Float64Type>();
                    v.extend(
                        (0..a.len()).map(|i| if a.is_null(i) { f64::NAN } else { a.value(i) }),
                    );
                }
                Some(Column::Text(v)) => {
                    let a = cast(array, &DataType::Utf8).map_err(|e| unreadable(e.to_string()))?;
                    let a = a.as_string::<i32>();
                    v.extend((0..a.len()).map(|i| {
                        if a.is_null(i) {
                            String::new()
                        } else {
                            a.value(i).to_string()
                        }
                    }));
                }
                None => {}
            }
        }
    }
    Ok(Table { columns: out, rows })
}

/// The permutation that sorts `t` ascending (stable; NaN last).
fn order_by(t: &[f64]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..t.len()).collect();
    idx.sort_by(|&a, &b| t[a].total_cmp(&t[b]));
    idx
}

/// `v` in the order `idx`.
fn permuted<T: Clone>(v: &[T], idx: &[usize]) -> Vec<T> {
    idx.iter().map(|&i| v[i].clone()).collect()
}

/// The number of rows per distinct key, sorted by key.
fn counts<K: Ord + Clone>(keys: impl Iterator<Item = K>) -> Vec<(K, u64)> {
    let mut m: BTreeMap<K, u64> = BTreeMap::new();
    for k in keys {
        *m.entry(k).or_default() += 1;
    }
    m.into_iter().collect()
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

    // Object table, sorted by time.
    let cols: Vec<(&str, Kind)> = OBJECT_COLUMNS.iter().map(|c| (*c, Kind::Number)).collect();
    let obj = read_table(&obj_path, "object", &cols)?;
    let idx = order_by(obj.numbers("t"));
    let get = |name: &str| permuted(obj.numbers(name), &idx);
    let series = RunSeries {
        t: get("t"),
        x: get("x"),
        y: get("y"),
        u_x: get("u_x"),
        u_y: get("u_y"),
        m_o: get("m_o"),
        lam1_min: get("lam1_min"),
        lam1_max: get("lam1_max"),
        u_max: get("u_max"),
        n_plus: get("n_plus"),
        n_minus: get("n_minus"),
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

    // Events: the rows sorted by time, and counts per kind and place.
    let ev = read_table(
        &ev_path,
        "events",
        &[
            ("t", Kind::Number),
            ("kind", Kind::Text),
            ("place", Kind::Text),
        ],
    )?;
    let (et, ek, ep) = (ev.numbers("t"), ev.texts("kind"), ev.texts("place"));
    let events: Vec<Event> = order_by(et)
        .into_iter()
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
    let event_counts = counts(ek.iter().cloned().zip(ep.iter().cloned()))
        .into_iter()
        .map(|((k, p), n)| (k, p, n))
        .collect();

    // Tracks: counts per birth kind.
    let tr = read_table(
        &tr_path,
        "tracks",
        &[("id", Kind::Number), ("birth_kind", Kind::Text)],
    )?;
    let tracks_by_birth = counts(tr.texts("birth_kind").iter().cloned());

    // Defects: checked and counted.
    let de = read_table(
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
    let defect_rows = de.rows as u64;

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
