//! The Parquet tables: `object`, `defects`, `tracks`, `events` (written by
//! `track`) and `summary` (written by `analyze`).
//!
//! Each table is a Rust row type; [`write_table`] and [`read_table`] move
//! rows to and from Parquet (zstd), with key-value metadata ([`TableMeta`]:
//! schema version, the run's resolved scenario, the source MCAP's SHA-256).
//! Files are written to a temporary name and renamed, so a crash never
//! leaves half a table where a good one was.

use crate::SCHEMA_VERSION;
use crate::staged::Staged;
use arrow_array::{
    Array, ArrayRef, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray, UInt32Array,
    UInt64Array,
};
use arrow_schema::{DataType, Field, Schema};
use std::collections::HashMap;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Errors writing or reading a table.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    /// The file could not be opened, read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Not a readable Parquet file.
    #[error("{path}: not a readable Parquet table ({message})")]
    Parquet {
        /// The file.
        path: PathBuf,
        /// Details.
        message: String,
    },
    /// The table could not be written (a full disk, say); the file it
    /// would have replaced is as it was.
    #[error("{path}: writing the table failed, the old file is untouched ({message})")]
    Write {
        /// The file.
        path: PathBuf,
        /// Details.
        message: String,
    },
    /// A Parquet file whose columns do not match the table.
    #[error("{path}: not a `{table}` table: {message}")]
    Mismatch {
        /// The file.
        path: PathBuf,
        /// The table expected.
        table: &'static str,
        /// What differs.
        message: String,
    },
}

/// Key-value metadata every table carries.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TableMeta {
    /// Schema version of the writer.
    pub schema_version: u32,
    /// The run's resolved scenario (TOML), or empty.
    pub run_config: String,
    /// SHA-256 of the source file (the MCAP for `track` tables).
    pub source_hash: String,
    /// Anything else (`writer`, `source_path`, ...).
    pub extra: Vec<(String, String)>,
}

impl TableMeta {
    /// Metadata of the current schema version.
    pub fn new(run_config: impl Into<String>, source_hash: impl Into<String>) -> Self {
        Self {
            schema_version: SCHEMA_VERSION,
            run_config: run_config.into(),
            source_hash: source_hash.into(),
            extra: Vec::new(),
        }
    }

    fn to_map(&self) -> HashMap<String, String> {
        let mut m: HashMap<String, String> = self.extra.iter().cloned().collect();
        m.insert(
            "activenem.schema_version".into(),
            self.schema_version.to_string(),
        );
        m.insert("activenem.run_config".into(), self.run_config.clone());
        m.insert("activenem.source_hash".into(), self.source_hash.clone());
        m
    }

    fn from_map<'a>(entries: impl IntoIterator<Item = (&'a String, &'a String)>) -> Self {
        let m: HashMap<String, String> = entries
            .into_iter()
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        let mut extra: Vec<(String, String)> = m
            .iter()
            .filter(|(k, _)| k.as_str() != "ARROW:schema" && !k.starts_with("activenem."))
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        extra.sort();
        Self {
            schema_version: m
                .get("activenem.schema_version")
                .and_then(|v| v.parse().ok())
                .unwrap_or(0),
            run_config: m.get("activenem.run_config").cloned().unwrap_or_default(),
            source_hash: m.get("activenem.source_hash").cloned().unwrap_or_default(),
            extra,
        }
    }
}

/// A Rust type stored as one Arrow column.
pub trait ColumnType: Sized {
    /// The Arrow type.
    fn data_type() -> DataType;
    /// Whether the column may hold nulls.
    fn nullable() -> bool {
        false
    }
    /// Builds the column.
    fn to_array(values: Vec<Self>) -> ArrayRef;
    /// Reads the column back; `None` if the array has another type or
    /// nulls where none are allowed.
    fn from_array(array: &dyn Array) -> Option<Vec<Self>>;
    /// The column of `n` rows a table without it reads as: all null for a
    /// nullable column (a column added to the schema since the table was
    /// written), None (an error) otherwise.
    fn missing(_n: usize) -> Option<Vec<Self>> {
        None
    }
}

macro_rules! column_type {
    ($t:ty, $arrow:ident, $dt:expr) => {
        impl ColumnType for $t {
            fn data_type() -> DataType {
                $dt
            }
            fn to_array(values: Vec<Self>) -> ArrayRef {
                Arc::new($arrow::from(values))
            }
            fn from_array(array: &dyn Array) -> Option<Vec<Self>> {
                let a = array.as_any().downcast_ref::<$arrow>()?;
                (a.null_count() == 0).then(|| a.iter().map(|v| v.unwrap().into()).collect())
            }
        }
        impl ColumnType for Option<$t> {
            fn data_type() -> DataType {
                $dt
            }
            fn nullable() -> bool {
                true
            }
            fn to_array(values: Vec<Self>) -> ArrayRef {
                Arc::new($arrow::from(values))
            }
            fn from_array(array: &dyn Array) -> Option<Vec<Self>> {
                let a = array.as_any().downcast_ref::<$arrow>()?;
                Some(a.iter().map(|v| v.map(Into::into)).collect())
            }
            fn missing(n: usize) -> Option<Vec<Self>> {
                Some(vec![None; n])
            }
        }
    };
}

column_type!(f64, Float64Array, DataType::Float64);
column_type!(u64, UInt64Array, DataType::UInt64);
column_type!(i64, Int64Array, DataType::Int64);
column_type!(u32, UInt32Array, DataType::UInt32);
column_type!(bool, BooleanArray, DataType::Boolean);

impl ColumnType for String {
    fn data_type() -> DataType {
        DataType::Utf8
    }
    fn to_array(values: Vec<Self>) -> ArrayRef {
        Arc::new(StringArray::from(values))
    }
    fn from_array(array: &dyn Array) -> Option<Vec<Self>> {
        let a = array.as_any().downcast_ref::<StringArray>()?;
        (a.null_count() == 0).then(|| a.iter().map(|v| v.unwrap().to_string()).collect())
    }
}

impl ColumnType for Option<String> {
    fn data_type() -> DataType {
        DataType::Utf8
    }
    fn nullable() -> bool {
        true
    }
    fn to_array(values: Vec<Self>) -> ArrayRef {
        Arc::new(StringArray::from(values))
    }
    fn from_array(array: &dyn Array) -> Option<Vec<Self>> {
        let a = array.as_any().downcast_ref::<StringArray>()?;
        Some(a.iter().map(|v| v.map(str::to_string)).collect())
    }
    fn missing(n: usize) -> Option<Vec<Self>> {
        Some(vec![None; n])
    }
}

/// A row type of one of our tables.
pub trait TableRow: Sized {
    /// Table name (`object`, `defects`, ...), also the file stem.
    const NAME: &'static str;
    /// The Arrow schema (without metadata).
    fn schema() -> Schema;
    /// Rows to a record batch.
    fn to_batch(rows: &[Self]) -> RecordBatch;
    /// A record batch back to rows; `Err` names the first column that does
    /// not fit.
    fn from_batch(batch: &RecordBatch) -> Result<Vec<Self>, String>;
}

macro_rules! table {
    ($(#[$meta:meta])* $name:ident, $table:literal, { $($(#[$fmeta:meta])* $field:ident : $ty:ty),* $(,)? }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq)]
        pub struct $name {
            $($(#[$fmeta])* pub $field: $ty,)*
        }

        impl TableRow for $name {
            const NAME: &'static str = $table;
            fn schema() -> Schema {
                Schema::new(vec![
                    $(Field::new(stringify!($field), <$ty as ColumnType>::data_type(), <$ty as ColumnType>::nullable()),)*
                ])
            }
            fn to_batch(rows: &[Self]) -> RecordBatch {
                let columns: Vec<ArrayRef> = vec![
                    $(<$ty as ColumnType>::to_array(rows.iter().map(|r| r.$field.clone()).collect()),)*
                ];
                RecordBatch::try_new(Arc::new(Self::schema()), columns)
                    .expect("columns match the schema by construction")
            }
            fn from_batch(batch: &RecordBatch) -> Result<Vec<Self>, String> {
                $(
                    let $field: Vec<$ty> = match batch.column_by_name(stringify!($field)) {
                        // a nullable column added since the table was written
                        None => <$ty as ColumnType>::missing(batch.num_rows()).ok_or_else(|| {
                            format!(
                                "column `{}` is missing (a table written by an older activenem: \
                                 run `activenem track` or `activenem analyze` again)",
                                stringify!($field)
                            )
                        })?,
                        Some(col) => <$ty as ColumnType>::from_array(col.as_ref()).ok_or_else(|| {
                            format!(
                                "column `{}` has type {}{}, expected {}",
                                stringify!($field),
                                col.data_type(),
                                if col.null_count() > 0 { " with nulls" } else { "" },
                                <$ty as ColumnType>::data_type()
                            )
                        })?
                    };
                )*
                let n = batch.num_rows();
                $(let mut $field = $field.into_iter();)*
                Ok((0..n)
                    .map(|_| $name { $($field: $field.next().expect("column length is the row count"),)* })
                    .collect())
            }
        }
    };
}

table!(
    /// One row per recorded frame: the object and the charges.
    ObjectRow, "object", {
    /// Frame index in the recording.
    frame: u64,
    /// Simulated time.
    t: f64,
    /// Object centre x.
    x: f64,
    /// Object centre y.
    y: f64,
    /// Distance of the object centre from the container centre.
    r: f64,
    /// Object velocity x.
    u_x: f64,
    /// Object velocity y.
    u_y: f64,
    /// Object angular velocity.
    omega: f64,
    /// Nematic charge of the object (winding along its surface).
    m_o: f64,
    /// Nematic charge of the container wall.
    m_wall: f64,
    /// Largest lam1 over the nodes (1/2 at a defect core).
    lam1_max: f64,
    /// Smallest lam1 over the nodes (1/2 everywhere means isotropic).
    lam1_min: f64,
    /// Largest fluid speed over the nodes; NaN when u was not recorded.
    u_max: f64,
    /// Number of +1/2 defects.
    n_plus: u32,
    /// Number of -1/2 defects.
    n_minus: u32,
    /// Number of cells of any other nonzero charge (should be 0).
    n_other: u32,
    /// Force the fluid exerts on the object (the sum of its pressure,
    /// viscous and active parts, from the `/object` message nearest the
    /// frame), x; null without `/object` messages.
    f_x: Option<f64>,
    /// The same, y.
    f_y: Option<f64>,
});

table!(
    /// One row per defect per observation: per frame, and per in-situ
    /// observation (`/defects`, every `run.defect_every` steps) between
    /// frames when the recording has them.
    DefectRow, "defects", {
    /// Frame index; null for an in-situ observation between frames.
    frame: Option<u64>,
    /// Simulated time.
    t: f64,
    /// Track the defect belongs to.
    track_id: i64,
    /// Charge, +0.5 or -0.5.
    charge: f64,
    /// Core position x.
    x: f64,
    /// Core position y.
    y: f64,
    /// lam1 at the core.
    lam1: f64,
    /// Orientation of a +1/2 defect's comet head (radians), null for -1/2.
    orientation: Option<f64>,
    /// Whether the core is a zero of the element polynomial's D - I/2
    /// found by Newton inside its sub-cell; false: Newton did not converge
    /// there and the core is placed at the sub-cell's centre.
    core_converged: bool,
    /// The solver step of the observation (null in tables written before
    /// it was recorded).
    step: Option<u64>,
});

table!(
    /// One row per track (a defect followed over frames).
    TrackRow, "tracks", {
    /// Track id.
    id: i64,
    /// Charge.
    charge: f64,
    /// Time of its first observation.
    birth_t: f64,
    /// The first frame it is seen in; null if it is seen only between
    /// frames (in-situ observations).
    birth_frame: Option<u64>,
    /// How it was born: pair_formation, object_emission, wall_emission, initial.
    birth_kind: String,
    /// Time of its last observation, null if alive at the end.
    death_t: Option<f64>,
    /// The last frame it is seen in, null if alive at the end or seen only
    /// between frames.
    death_frame: Option<u64>,
    /// How it died: pair_annihilation, object_absorption, wall_absorption; null if alive.
    death_kind: Option<String>,
});

table!(
    /// One row per birth or death event.
    EventRow, "events", {
    /// Time of the observation where the event is first seen (a frame, or
    /// an in-situ observation between frames).
    t: f64,
    /// The first frame at or after it (whose field shows its outcome);
    /// null for an event after the last frame.
    frame: Option<u64>,
    /// pair_formation, pair_annihilation, object_emission, object_absorption,
    /// wall_emission, wall_absorption, gap_transfer, unbalanced.
    kind: String,
    /// bulk, object or wall.
    place: String,
    /// First track involved.
    track_a: Option<i64>,
    /// Second track involved (pairs).
    track_b: Option<i64>,
    /// Position x.
    x: f64,
    /// Position y.
    y: f64,
    /// Change of m_o.
    dm_o: f64,
    /// Change of m_wall.
    dm_wall: f64,
    /// Whether charge is conserved in the event.
    balanced: bool,
    /// The motion the explanation needs within the interval: the defect's
    /// distance from the boundary it left or reached, or the distance
    /// between a pair's two; null for a gap transfer and an unbalanced row.
    travel: Option<f64>,
    /// Why an unbalanced row is not explained; null when balanced.
    why: Option<String>,
    /// The time of the observation before `t`: the event happened in
    /// `(t_before, t]` (null in tables written before it was recorded).
    t_before: Option<f64>,
});

table!(
    /// One row per analysed run (or window of a continuation run).
    SummaryRow, "summary", {
    /// Run name or folder.
    run: String,
    /// Container description.
    container: String,
    /// alpha (at the window, for ramps).
    alpha: f64,
    /// beta.
    beta: f64,
    /// zeta.
    zeta: f64,
    /// d_T.
    d_t: f64,
    /// d_R.
    d_r: f64,
    /// Initial object centre x.
    x0: f64,
    /// Initial object centre y.
    y0: f64,
    /// Outcome: fixed_point, limit_cycle, precessing, quiescent, isotropic, chaotic, transient.
    label: String,
    /// Start of the window the label was decided on.
    window_start: f64,
    /// End of that window.
    window_end: f64,
    /// Period of a limit cycle.
    period: Option<f64>,
    /// Its standard deviation over cycles.
    period_std: Option<f64>,
    /// Amplitude r_o^max of a limit cycle.
    amplitude: Option<f64>,
    /// Its standard deviation.
    amplitude_std: Option<f64>,
    /// Equilibrium radius of a fixed point.
    r_eq: Option<f64>,
    /// Drift of r_eq over the window.
    r_eq_drift: Option<f64>,
    /// Object charge at the end.
    m_o: Option<f64>,
    /// Time the outcome settled.
    settle_time: Option<f64>,
    /// Defect events per cycle.
    events_per_cycle: Option<f64>,
    /// The tolerances met, as text.
    evidence: String,
});

table!(
    /// One row per number `activenem validate` compares with the paper.
    ValidationRow, "validation", {
    /// The check's id (`data/reference/paper.json`, `checks`).
    id: String,
    /// What is compared.
    quantity: String,
    /// The run (or computation) it is read from.
    case_id: String,
    /// The paper's value.
    paper: f64,
    /// This code's value; null when the run did not reach it.
    ours: Option<f64>,
    /// Its uncertainty (spread over cycles, drift), when there is one.
    uncertainty: Option<f64>,
    /// The largest |ours - paper| that passes (`within`), or the least
    /// that does not fail (`beyond`).
    tolerance: f64,
    /// `within` (passes when |ours - paper| <= tolerance) or `beyond`
    /// (passes when it is larger: the paper says the value is not its
    /// number, as for an unsteady force).
    compare: String,
    /// pass, fail, differs (fails, with a known reason), missing.
    status: String,
    /// The known reason of a difference, or why a value is missing.
    note: Option<String>,
    /// The sentence or figure of the paper the value comes from.
    source: String,
});

table!(
    /// One row per run and observable of `activenem study precision`: a
    /// rung of a family of choices, its cost and its error against the
    /// study's reference run.
    PrecisionRow, "precision", {
    /// The family the rung belongs to (`mesh`, `k`, `k-mesh`, `dt`,
    /// `closure`, `remedy`, `reference`).
    family: String,
    /// The rung's setting within its family (`32 x 6`, `k = 4`, ...).
    rung: String,
    /// The run folder's name (rungs with the same settings share a run).
    run: String,
    /// Element order.
    k: u32,
    /// Elements around the object.
    n_theta: u32,
    /// Elements along each ray.
    n_r: u32,
    /// Time step.
    dt: f64,
    /// The closure (`physics.closure`).
    closure: String,
    /// The defect regime's remedy: `scene` (as the scene sets it), `no
    /// projection` (dips and negative nodes stop the run), `no clustering`
    /// (rays not clustered).
    remedy: String,
    /// The run's state: done, failed, pending, running, interrupted.
    state: String,
    /// How a failed run failed (lam1 guard, NaN, contact, ...).
    failure: Option<String>,
    /// Simulated time reached (a failed run: the time it failed at).
    t_reached: Option<f64>,
    /// CPU seconds of the simulation.
    sim_cpu_s: Option<f64>,
    /// Wall seconds of the whole task (simulation, tracking, analysis).
    wall_s: Option<f64>,
    /// The observable (`activenem_analyze::validation::observe_run`).
    observable: String,
    /// Its value in this run; null when the run did not reach it.
    value: Option<f64>,
    /// Its value in the reference run.
    reference: Option<f64>,
    /// |value - reference|.
    error: Option<f64>,
});

table!(
    /// One row per run of `activenem study stability`: a value of the
    /// mapped parameter, a time step, and how the run ended.
    StabilityRow, "stability", {
    /// The scenario key the map spans.
    key: String,
    /// Its value in this run, as given.
    value: String,
    /// The value as a number, when it is one.
    x: Option<f64>,
    /// The time step.
    dt: f64,
    /// The time the run had to reach.
    t_end: f64,
    /// The run's state: done, failed, pending, running, interrupted.
    state: String,
    /// How a failed run failed (lam1 guard, NaN, contact, ...; `invalid
    /// scenario` when the scenario rules reject the combination).
    failure: Option<String>,
    /// Simulated time reached (a failed run: the time it failed at).
    t_reached: Option<f64>,
    /// CPU seconds of the simulation.
    sim_cpu_s: Option<f64>,
});

/// The file name of a table in a run folder: `<name>.parquet`.
pub fn table_path<R: TableRow>(dir: &Path) -> PathBuf {
    dir.join(format!("{}.parquet", R::NAME))
}

/// Writes rows to `path` (zstd Parquet), atomically.
pub fn write_table<R: TableRow>(
    path: &Path,
    rows: &[R],
    meta: &TableMeta,
) -> Result<(), TableError> {
    let mut staged = Staged::new();
    write_table_staged(&mut staged, path, rows, meta)?;
    staged
        .commit()
        .map_err(|(path, source)| TableError::Io { path, source })
}

/// Writes the table to `path`'s temporary name in `staged`: it replaces
/// `path` when the set is committed, together with the set's other files
/// (a failure part way leaves every table as it was and removes the
/// temporary files).
pub fn write_table_staged<R: TableRow>(
    staged: &mut Staged,
    path: &Path,
    rows: &[R],
    meta: &TableMeta,
) -> Result<(), TableError> {
    let batch = R::to_batch(rows);
    let schema = Arc::new(R::schema().with_metadata(meta.to_map()));
    let batch = batch
        .with_schema(schema.clone())
        .expect("same fields, metadata added");
    let io = |e: std::io::Error| TableError::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let pq = |e: parquet::errors::ParquetError| TableError::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let tmp = staged.stage(path);
    let file = File::create(&tmp).map_err(io)?;
    let props = parquet::file::properties::WriterProperties::builder()
        .set_compression(parquet::basic::Compression::ZSTD(Default::default()))
        .build();
    let mut writer = parquet::arrow::ArrowWriter::try_new(file, schema, Some(props)).map_err(pq)?;
    writer.write(&batch).map_err(pq)?;
    let file = writer.into_inner().map_err(pq)?;
    file.sync_all().map_err(io)?;
    Ok(())
}

/// Opens a Parquet file for reading by record batches, after checking that
/// every column chunk the footer names lies inside the file.
///
/// The parquet crate asserts (panics) on a negative chunk offset or length
/// when it plans the reads, and a corrupt or hostile footer can hold one;
/// here it is an error naming the row group, the column and the range.
/// Every reader of Parquet in the workspace opens its files through this.
pub fn open_parquet(
    file: File,
) -> Result<parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder<File>, String> {
    let len = file.metadata().map_err(|e| e.to_string())?.len();
    let builder = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file)
        .map_err(|e| e.to_string())?;
    for (g, group) in builder.metadata().row_groups().iter().enumerate() {
        for (c, chunk) in group.columns().iter().enumerate() {
            let start = chunk
                .dictionary_page_offset()
                .unwrap_or(chunk.data_page_offset());
            let size = chunk.compressed_size();
            let inside = u64::try_from(start)
                .ok()
                .zip(u64::try_from(size).ok())
                .and_then(|(s, n)| s.checked_add(n))
                .is_some_and(|end| end <= len);
            if !inside {
                return Err(format!(
                    "row group {g}, column {c}: the footer puts the column chunk at offset {start}, length {size}, outside the file's 0..{len} bytes"
                ));
            }
        }
    }
    Ok(builder)
}

/// Reads a table written by [`write_table`] (or any Parquet file with the
/// same columns); a table of a newer schema version than this build's is
/// an error, not a guess.
pub fn read_table<R: TableRow>(path: &Path) -> Result<(Vec<R>, TableMeta), TableError> {
    let file = File::open(path).map_err(|source| TableError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let pq = |e: parquet::errors::ParquetError| TableError::Parquet {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let builder = open_parquet(file).map_err(|message| TableError::Parquet {
        path: path.to_path_buf(),
        message,
    })?;
    let meta = TableMeta::from_map(builder.schema().metadata().iter());
    if meta.schema_version > SCHEMA_VERSION {
        return Err(TableError::Mismatch {
            path: path.to_path_buf(),
            table: R::NAME,
            message: format!(
                "written with schema version {}, and this build reads versions up to {SCHEMA_VERSION} (a newer activenem wrote it)",
                meta.schema_version
            ),
        });
    }
    let reader = builder.build().map_err(pq)?;
    let mut rows = Vec::new();
    for batch in reader {
        let batch = batch.map_err(|e| TableError::Parquet {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        rows.extend(
            R::from_batch(&batch).map_err(|message| TableError::Mismatch {
                path: path.to_path_buf(),
                table: R::NAME,
                message,
            })?,
        );
    }
    Ok((rows, meta))
}
