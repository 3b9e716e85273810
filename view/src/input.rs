//! What a replay reads: the recording and, optionally, the track tables.

use activenem_schemas::mesh::MeshTopology;
use activenem_schemas::recording::{Recording, RecordingError};
use activenem_schemas::tables::{
    DefectRow, EventRow, ObjectRow, TableError, TableRow, TrackRow, read_table, table_path,
};
use std::path::{Path, PathBuf};

/// Errors reading a run or writing its replay.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    /// The recording could not be read.
    #[error(transparent)]
    Recording(#[from] RecordingError),
    /// A table could not be read.
    #[error(transparent)]
    Table(#[from] TableError),
    /// The recording has no mesh topology, so there is nothing to draw.
    #[error("{path}: the recording has no mesh topology (/mesh/topology), nothing to draw")]
    NoTopology {
        /// The recording.
        path: PathBuf,
    },
    /// The recording has no frames.
    #[error("{path}: the recording has no frames (/frame), nothing to draw")]
    NoFrames {
        /// The recording.
        path: PathBuf,
    },
    /// A frame does not fit the mesh.
    #[error("{path}: frame {index}: {message}")]
    Frame {
        /// The recording.
        path: PathBuf,
        /// Frame index.
        index: usize,
        /// What does not fit.
        message: String,
    },
    /// `--tables DIR` holds none of the track tables.
    #[error(
        "{dir}: no track tables (object.parquet, defects.parquet, tracks.parquet, events.parquet); run `activenem track` first"
    )]
    NoTables {
        /// The folder.
        dir: PathBuf,
    },
    /// The Rerun SDK failed (opening the output, spawning the viewer, ...).
    #[error("rerun: {0}")]
    Rerun(String),
    /// The output file could not be written or read back.
    #[error("{path}: {message}")]
    Output {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

/// The track tables of a run; a table missing from the folder is empty and
/// named in [`Tables::missing`].
#[derive(Debug, Clone, Default)]
pub struct Tables {
    /// One row per frame (m_o, defect counts).
    pub object: Vec<ObjectRow>,
    /// One row per defect per frame.
    pub defects: Vec<DefectRow>,
    /// One row per track.
    pub tracks: Vec<TrackRow>,
    /// One row per event.
    pub events: Vec<EventRow>,
    /// Files that were not there.
    pub missing: Vec<PathBuf>,
    /// Whether the tables' `source_hash` differs from the recording's
    /// SHA-256 (tables of another run, or of an older recording).
    pub hash_mismatch: bool,
}

fn read_optional<R: TableRow>(
    dir: &Path,
    missing: &mut Vec<PathBuf>,
    hashes: &mut Vec<String>,
) -> Result<Vec<R>, TableError> {
    let path = table_path::<R>(dir);
    if !path.exists() {
        missing.push(path);
        return Ok(Vec::new());
    }
    let (rows, meta) = read_table::<R>(&path)?;
    hashes.push(meta.source_hash);
    Ok(rows)
}

impl Tables {
    /// Reads the tables `activenem track` wrote into `dir`. At least one
    /// must be there; a corrupt one is an error.
    pub fn read(dir: &Path, recording_sha256: &str) -> Result<Self, ViewError> {
        let mut missing = Vec::new();
        let mut hashes = Vec::new();
        let object = read_optional(dir, &mut missing, &mut hashes)?;
        let defects = read_optional(dir, &mut missing, &mut hashes)?;
        let tracks = read_optional(dir, &mut missing, &mut hashes)?;
        let events = read_optional(dir, &mut missing, &mut hashes)?;
        if missing.len() == 4 {
            return Err(ViewError::NoTables {
                dir: dir.to_path_buf(),
            });
        }
        let hash_mismatch = hashes
            .iter()
            .any(|h| !h.is_empty() && h != recording_sha256);
        Ok(Self {
            object,
            defects,
            tracks,
            events,
            missing,
            hash_mismatch,
        })
    }
}

/// A run opened for replay: its recording, mesh and tables.
#[derive(Debug)]
pub struct Run {
    /// The recording (frames are decoded lazily).
    pub recording: Recording,
    /// Its mesh topology, checked.
    pub mesh: MeshTopology,
    /// The track tables, if a folder was given.
    pub tables: Option<Tables>,
    /// Warnings for the user (truncated recording, missing tables, ...).
    pub warnings: Vec<String>,
}

impl Run {
    /// Opens `recording` and, if given, the tables in `tables_dir`.
    pub fn open(recording: &Path, tables_dir: Option<&Path>) -> Result<Self, ViewError> {
        let rec = Recording::open(recording)?;
        let mesh = rec.mesh().ok_or_else(|| ViewError::NoTopology {
            path: recording.to_path_buf(),
        })?;
        if rec.n_frames == 0 {
            return Err(ViewError::NoFrames {
                path: recording.to_path_buf(),
            });
        }
        let mut warnings = rec.warnings.clone();
        let tables = match tables_dir {
            None => None,
            Some(dir) => {
                let t = Tables::read(dir, &rec.sha256)?;
                for m in &t.missing {
                    warnings.push(format!("{}: not found, not shown", m.display()));
                }
                if t.hash_mismatch {
                    warnings.push(format!(
                        "{}: the tables were made from another recording (source_hash differs from {}'s SHA-256)",
                        dir.display(),
                        recording.display()
                    ));
                }
                Some(t)
            }
        };
        Ok(Self {
            recording: rec,
            mesh,
            tables,
            warnings,
        })
    }
}
