//! Errors of the analysis stage. Every error about a table names its file.

use std::path::PathBuf;

/// Errors reading run tables, analysing them or writing the results.
#[derive(Debug, thiserror::Error)]
pub enum AnalyzeError {
    /// No run folders were given.
    #[error("no run folders given")]
    NoRuns,
    /// A table a run folder must hold is absent.
    #[error(
        "{path}: missing (a run folder holds object, defects, tracks and events .parquet, as `track` writes them)"
    )]
    Missing {
        /// The file expected.
        path: PathBuf,
    },
    /// The file exists but is not a readable Parquet file (empty, truncated, corrupt).
    #[error("{path}: not a readable Parquet table ({message})")]
    Unreadable {
        /// The file.
        path: PathBuf,
        /// Details from the reader.
        message: String,
    },
    /// A Parquet file whose columns do not match the table it should hold.
    #[error("{path}: not a `{table}` table: {message}")]
    Mismatch {
        /// The file.
        path: PathBuf,
        /// The table expected.
        table: &'static str,
        /// What differs.
        message: String,
    },
    /// A table with no rows where rows are needed.
    #[error("{path}: the `{table}` table has no rows")]
    Empty {
        /// The file.
        path: PathBuf,
        /// The table.
        table: &'static str,
    },
    /// Tables of one run folder that come from different runs.
    #[error("{path}: does not belong with {other}: {message}")]
    MismatchedRun {
        /// The file that disagrees.
        path: PathBuf,
        /// The file it was compared with.
        other: PathBuf,
        /// What differs.
        message: String,
    },
    /// The run config stored in a table does not parse as a scenario.
    #[error("{path}: the stored run config is not a valid scenario: {message}")]
    BadConfig {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// An output file or folder could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Writing the summary table failed.
    #[error(transparent)]
    Table(#[from] activenem_schemas::tables::TableError),
    /// A validation check names an observable there is no reader for.
    #[error("{0}")]
    Observable(String),
    /// A plot could not be drawn or saved.
    #[error("{path}: plotting failed: {message}")]
    Plot {
        /// The image file.
        path: PathBuf,
        /// Details from the plotting backend.
        message: String,
    },
}
