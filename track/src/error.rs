//! Errors of the tracker.

use crate::detect::FrameError;
use activenem_schemas::recording::RecordingError;
use activenem_schemas::tables::TableError;
use std::path::PathBuf;

/// Why tracking a recording failed.
#[derive(Debug, thiserror::Error)]
pub enum TrackError {
    /// The recording could not be read (missing, corrupt, foreign, too new).
    #[error(transparent)]
    Recording(#[from] RecordingError),
    /// A table could not be written.
    #[error(transparent)]
    Table(#[from] TableError),
    /// The recording has no mesh topology, so its fields cannot be read.
    #[error("{path}: the recording has no /mesh/topology message; cannot track defects")]
    NoTopology {
        /// The recording.
        path: PathBuf,
    },
    /// A frame that does not fit the mesh or holds non-finite values.
    #[error("{path}: frame {index}: {source}")]
    Frame {
        /// The recording.
        path: PathBuf,
        /// Frame index.
        index: usize,
        /// What is wrong.
        source: FrameError,
    },
    /// An in-situ defect observation (`/defects`) out of time order.
    #[error("{path}: in-situ defect observation {index} (/defects): {source}")]
    Observation {
        /// The recording.
        path: PathBuf,
        /// Its index among the recording's observations.
        index: usize,
        /// What is wrong.
        source: FrameError,
    },
    /// Stopped by Ctrl-C or SIGTERM before the tables were written.
    #[error("{path}: interrupted at frame {index}; no table was written or replaced")]
    Interrupted {
        /// The recording.
        path: PathBuf,
        /// The frame reached.
        index: usize,
    },
    /// Invalid parameters.
    #[error("invalid tracking parameters: {0}")]
    Params(String),
    /// The output folder could not be created.
    #[error("{path}: {source}")]
    Io {
        /// The folder.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}
