//! Output writers: MCAP (the recording), in-memory (tests).

use activenem_schemas::proto;
use activenem_schemas::recording::RecordingWriter;
use std::sync::{Arc, Mutex};

/// Receives every record of a run. Errors are strings for the user.
pub trait Writer: Send {
    /// A frame (fields at one time).
    fn frame(&mut self, f: &proto::Frame) -> Result<(), String>;
    /// The object state.
    fn object(&mut self, o: &proto::ObjectState) -> Result<(), String>;
    /// Solver diagnostics.
    fn diagnostics(&mut self, d: &proto::Diagnostics) -> Result<(), String>;
    /// A checkpoint (a durable point for writers that persist).
    fn checkpoint(&mut self, c: &proto::Checkpoint) -> Result<(), String>;
    /// The run ended (normally or not): close files.
    fn finish(&mut self) -> Result<(), String>;
}

/// Writes `run.mcap` through [`RecordingWriter`].
pub struct McapWriter {
    inner: Option<RecordingWriter>,
}

impl McapWriter {
    /// Wraps a recording writer that already holds the config and topology.
    pub fn new(w: RecordingWriter) -> Self {
        Self { inner: Some(w) }
    }

    fn w(&mut self) -> Result<&mut RecordingWriter, String> {
        self.inner
            .as_mut()
            .ok_or_else(|| "the recording is already closed".to_string())
    }
}

impl Writer for McapWriter {
    fn frame(&mut self, f: &proto::Frame) -> Result<(), String> {
        self.w()?.write_frame(f).map_err(|e| e.to_string())
    }
    fn object(&mut self, o: &proto::ObjectState) -> Result<(), String> {
        self.w()?.write_object(o).map_err(|e| e.to_string())
    }
    fn diagnostics(&mut self, d: &proto::Diagnostics) -> Result<(), String> {
        self.w()?.write_diagnostics(d).map_err(|e| e.to_string())
    }
    fn checkpoint(&mut self, c: &proto::Checkpoint) -> Result<(), String> {
        self.w()?.write_checkpoint(c).map_err(|e| e.to_string())
    }
    fn finish(&mut self) -> Result<(), String> {
        match self.inner.take() {
            Some(w) => w.finish().map_err(|e| e.to_string()),
            None => Ok(()),
        }
    }
}

/// Everything a [`MemoryWriter`] received.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Recorded {
    /// Frames.
    pub frames: Vec<proto::Frame>,
    /// Object states.
    pub objects: Vec<proto::ObjectState>,
    /// Diagnostics.
    pub diagnostics: Vec<proto::Diagnostics>,
    /// Checkpoints.
    pub checkpoints: Vec<proto::Checkpoint>,
    /// Whether `finish` was called.
    pub finished: bool,
}

/// Keeps every record in memory (for tests); clone the handle to read it.
#[derive(Debug, Clone, Default)]
pub struct MemoryWriter {
    /// The shared store.
    pub store: Arc<Mutex<Recorded>>,
}

impl MemoryWriter {
    fn with<T>(&self, f: impl FnOnce(&mut Recorded) -> T) -> Result<T, String> {
        self.store
            .lock()
            .map(|mut g| f(&mut g))
            .map_err(|_| "memory writer poisoned".to_string())
    }
}

impl Writer for MemoryWriter {
    fn frame(&mut self, f: &proto::Frame) -> Result<(), String> {
        self.with(|r| r.frames.push(f.clone()))
    }
    fn object(&mut self, o: &proto::ObjectState) -> Result<(), String> {
        self.with(|r| r.objects.push(*o))
    }
    fn diagnostics(&mut self, d: &proto::Diagnostics) -> Result<(), String> {
        self.with(|r| r.diagnostics.push(*d))
    }
    fn checkpoint(&mut self, c: &proto::Checkpoint) -> Result<(), String> {
        self.with(|r| r.checkpoints.push(c.clone()))
    }
    fn finish(&mut self) -> Result<(), String> {
        self.with(|r| r.finished = true)
    }
}
