//! `run.mcap`: writing and reading a recorded run.
//!
//! The file is MCAP, chunked and zstd-compressed (lz4 and uncompressed
//! chunks written by other tools are read too), with protobuf messages whose
//! schema (the encoded `FileDescriptorSet` of `proto/activenem.proto`) is
//! embedded, so any MCAP tool decodes it without this code. Topics are listed
//! in [`Topic`]. The resolved scenario is also written as the metadata record
//! `activenem` (keys `scenario_toml`, `code_version`, `schema_version`).
//!
//! A writer that is killed leaves a file without its summary; the reader then
//! recovers every complete chunk, says so in [`Recording::warnings`], and
//! sets [`Recording::truncated`]. [`RecordingWriter::flush`] closes the
//! current chunk, so everything written before it survives a crash.

use crate::SCHEMA_VERSION;
use crate::mesh::MeshTopology;
use crate::proto;
use mcap::read::Options;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// The encoded protobuf descriptor set embedded as every channel's schema.
pub const DESCRIPTOR_SET: &[u8] =
    include_bytes!(concat!(env!("OUT_DIR"), "/activenem_descriptor.bin"));

/// The MCAP profile string of our files.
pub const PROFILE: &str = "activenem";

/// The recorded topics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Topic {
    /// `/run/config`: [`proto::RunConfig`], once.
    Config,
    /// `/mesh/topology`: [`proto::MeshTopology`], once.
    Topology,
    /// `/frame`: [`proto::Frame`], every output interval.
    Frame,
    /// `/object`: [`proto::ObjectState`], every few steps.
    Object,
    /// `/diagnostics`: [`proto::Diagnostics`], every output interval.
    Diagnostics,
    /// `/checkpoint`: [`proto::Checkpoint`], every checkpoint interval.
    Checkpoint,
    /// `/defects`: [`proto::DefectObservation`], every `run.defect_every`
    /// steps (none when it is 0, and in recordings made before it existed).
    Defects,
}

impl Topic {
    /// Every topic, in channel order.
    pub const ALL: [Topic; 7] = [
        Topic::Config,
        Topic::Topology,
        Topic::Frame,
        Topic::Object,
        Topic::Diagnostics,
        Topic::Checkpoint,
        Topic::Defects,
    ];

    /// The topic name.
    pub fn name(self) -> &'static str {
        match self {
            Topic::Config => "/run/config",
            Topic::Topology => "/mesh/topology",
            Topic::Frame => "/frame",
            Topic::Object => "/object",
            Topic::Diagnostics => "/diagnostics",
            Topic::Checkpoint => "/checkpoint",
            Topic::Defects => "/defects",
        }
    }

    /// The fully qualified protobuf message name of the topic's schema.
    pub fn schema_name(self) -> &'static str {
        match self {
            Topic::Config => "activenem.v1.RunConfig",
            Topic::Topology => "activenem.v1.MeshTopology",
            Topic::Frame => "activenem.v1.Frame",
            Topic::Object => "activenem.v1.ObjectState",
            Topic::Diagnostics => "activenem.v1.Diagnostics",
            Topic::Checkpoint => "activenem.v1.Checkpoint",
            Topic::Defects => "activenem.v1.DefectObservation",
        }
    }

    fn from_name(name: &str) -> Option<Topic> {
        Topic::ALL.into_iter().find(|t| t.name() == name)
    }
}

/// Errors writing or reading a recording.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// The file could not be opened, read or written.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error (in the message, not chained as a source, so an
        /// error report does not print it twice).
        error: std::io::Error,
    },
    /// The MCAP layer failed.
    #[error("{path}: MCAP error: {message}")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// What the MCAP library said.
        message: String,
    },
    /// Not an MCAP file at all, or damaged before its first complete chunk.
    #[error("{path}: not a readable MCAP file ({message})")]
    NotMcap {
        /// The file.
        path: PathBuf,
        /// Details.
        message: String,
    },
    /// An MCAP file, but not one of ours.
    #[error("{path}: an MCAP file, but not an activenem recording: {message}")]
    Foreign {
        /// The file.
        path: PathBuf,
        /// Details.
        message: String,
    },
    /// One of our messages failed to decode.
    #[error("{path}: message {index} on {topic} does not decode: {message}")]
    Decode {
        /// The file.
        path: PathBuf,
        /// Topic name.
        topic: &'static str,
        /// Index of the message on that topic.
        index: usize,
        /// The decoder's message.
        message: String,
    },
    /// A recording written by a newer schema.
    #[error(
        "{path}: schema version {found}, this build reads up to {SCHEMA_VERSION}; upgrade activenem"
    )]
    Version {
        /// The file.
        path: PathBuf,
        /// The version found in the file.
        found: u32,
    },
}

/// Simulated time to an MCAP log time (nanoseconds of simulated time).
pub fn log_time(t: f64) -> u64 {
    if t.is_finite() && t > 0.0 {
        (t * 1e9).round() as u64
    } else {
        0
    }
}

/// Writes a recording. Create it with [`RecordingWriter::create`], which
/// writes the config; then the topology, frames and the rest; then
/// [`RecordingWriter::finish`].
pub struct RecordingWriter {
    writer: mcap::Writer<BufWriter<File>>,
    channels: BTreeMap<Topic, u16>,
    sequence: u32,
    buffer: Vec<u8>,
    path: PathBuf,
}

impl RecordingWriter {
    /// Creates `path` (replacing any file there) and writes the config, both
    /// as the `/run/config` message and as the `activenem` metadata record.
    pub fn create(path: &Path, config: &proto::RunConfig) -> Result<Self, RecordingError> {
        let file = File::create(path).map_err(|error| RecordingError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        let mcap_err = |e: mcap::McapError| RecordingError::Mcap {
            path: path.to_path_buf(),
            message: with_causes(&e),
        };
        let mut writer = mcap::WriteOptions::new()
            .profile(PROFILE)
            .library(format!("activenem {}", env!("CARGO_PKG_VERSION")))
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(1 << 20))
            .create(BufWriter::new(file))
            .map_err(mcap_err)?;
        let mut channels = BTreeMap::new();
        for topic in Topic::ALL {
            let schema = writer
                .add_schema(topic.schema_name(), "protobuf", DESCRIPTOR_SET)
                .map_err(mcap_err)?;
            let channel = writer
                .add_channel(schema, topic.name(), "protobuf", &BTreeMap::new())
                .map_err(mcap_err)?;
            channels.insert(topic, channel);
        }
        let metadata = mcap::records::Metadata {
            name: "activenem".into(),
            metadata: BTreeMap::from([
                ("scenario_toml".to_string(), config.scenario_toml.clone()),
                ("code_version".to_string(), config.code_version.clone()),
                (
                    "schema_version".to_string(),
                    config.schema_version.to_string(),
                ),
            ]),
        };
        writer.write_metadata(&metadata).map_err(mcap_err)?;
        let mut this = Self {
            writer,
            channels,
            sequence: 0,
            buffer: Vec::new(),
            path: path.to_path_buf(),
        };
        this.write(Topic::Config, 0.0, config)?;
        Ok(this)
    }

    fn mcap_err(&self, e: mcap::McapError) -> RecordingError {
        RecordingError::Mcap {
            path: self.path.clone(),
            message: with_causes(&e),
        }
    }

    /// Writes one message on `topic` at simulated time `t`.
    pub fn write<M: prost::Message>(
        &mut self,
        topic: Topic,
        t: f64,
        msg: &M,
    ) -> Result<(), RecordingError> {
        self.buffer.clear();
        msg.encode(&mut self.buffer)
            .expect("a Vec grows to fit any message");
        let header = mcap::records::MessageHeader {
            channel_id: self.channels[&topic],
            sequence: self.sequence,
            log_time: log_time(t),
            publish_time: log_time(t),
        };
        self.sequence = self.sequence.wrapping_add(1);
        self.writer
            .write_to_known_channel(&header, &self.buffer)
            .map_err(|e| self.mcap_err(e))
    }

    /// Writes the mesh topology.
    pub fn write_topology(&mut self, m: &proto::MeshTopology) -> Result<(), RecordingError> {
        self.write(Topic::Topology, 0.0, m)
    }

    /// Writes a frame.
    pub fn write_frame(&mut self, f: &proto::Frame) -> Result<(), RecordingError> {
        self.write(Topic::Frame, f.t, f)
    }

    /// Writes an object state.
    pub fn write_object(&mut self, o: &proto::ObjectState) -> Result<(), RecordingError> {
        self.write(Topic::Object, o.t, o)
    }

    /// Writes diagnostics.
    pub fn write_diagnostics(&mut self, d: &proto::Diagnostics) -> Result<(), RecordingError> {
        self.write(Topic::Diagnostics, d.t, d)
    }

    /// Writes a defect observation.
    pub fn write_defects(&mut self, d: &proto::DefectObservation) -> Result<(), RecordingError> {
        self.write(Topic::Defects, d.t, d)
    }

    /// Writes a checkpoint and flushes, so it survives a crash.
    pub fn write_checkpoint(&mut self, c: &proto::Checkpoint) -> Result<(), RecordingError> {
        self.write(Topic::Checkpoint, c.t, c)?;
        self.flush()
    }

    /// Closes the current chunk and flushes it to disk: a durable point.
    pub fn flush(&mut self) -> Result<(), RecordingError> {
        self.writer.flush().map_err(|e| self.mcap_err(e))
    }

    /// Writes the summary and footer and closes the file.
    pub fn finish(mut self) -> Result<(), RecordingError> {
        self.writer.finish().map_err(|e| self.mcap_err(e))?;
        Ok(())
    }
}

/// Everything in a recording but the frames, which [`Recording::frames`]
/// decodes lazily.
#[derive(Debug)]
pub struct Recording {
    /// The file read.
    pub path: PathBuf,
    /// SHA-256 of the whole file, hex.
    pub sha256: String,
    /// The run config.
    pub config: proto::RunConfig,
    /// The mesh topology, if recorded.
    pub topology: Option<proto::MeshTopology>,
    /// Every object state.
    pub objects: Vec<proto::ObjectState>,
    /// Every diagnostics record.
    pub diagnostics: Vec<proto::Diagnostics>,
    /// Every in-situ defect observation (`/defects`), in file order.
    pub observations: Vec<proto::DefectObservation>,
    /// The last complete checkpoint.
    pub last_checkpoint: Option<proto::Checkpoint>,
    /// Number of frames.
    pub n_frames: usize,
    /// True if the file ends before its summary (the writer was killed).
    pub truncated: bool,
    /// What was recovered and what was lost, for the user.
    pub warnings: Vec<String>,
    bytes: Vec<u8>,
    options: enumset::EnumSet<Options>,
}

fn decode<M: prost::Message + Default>(
    path: &Path,
    topic: Topic,
    index: usize,
    data: &[u8],
) -> Result<M, RecordingError> {
    M::decode(data).map_err(|e| RecordingError::Decode {
        path: path.to_path_buf(),
        topic: topic.name(),
        index,
        message: e.to_string(),
    })
}

impl Recording {
    /// Reads `path`. A truncated file is read up to its last complete chunk
    /// with a warning; a foreign or corrupt file is an error.
    pub fn open(path: &Path) -> Result<Self, RecordingError> {
        let bytes = std::fs::read(path).map_err(|error| RecordingError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        Self::from_bytes(path, bytes)
    }

    /// Reads a recording already in memory (`path` is used in messages).
    pub fn from_bytes(path: &Path, bytes: Vec<u8>) -> Result<Self, RecordingError> {
        if bytes.len() < 8 || &bytes[..8] != mcap::MAGIC {
            return Err(RecordingError::NotMcap {
                path: path.to_path_buf(),
                message: "it does not start with the MCAP magic bytes".into(),
            });
        }
        let sha256 = hex(&Sha256::digest(&bytes));
        let mut warnings = Vec::new();
        let mut bytes = bytes;
        let mut damage = None;
        if let Some((cut, why)) = first_implausible_record(&bytes) {
            warnings.push(format!(
                "{}: damaged record at byte {cut} ({why}); reading only what precedes it",
                path.display()
            ));
            bytes.truncate(cut);
            damage = Some(format!("damaged record at byte {cut}: {why}"));
        }
        // A complete file reads strictly; otherwise fall back to a lenient scan.
        let strict_error = match scan(&bytes, enumset::EnumSet::empty(), |_, _| Ok(())) {
            Ok(()) => None,
            Err(ScanError::Foreign(topics)) => {
                return Err(RecordingError::Foreign {
                    path: path.to_path_buf(),
                    message: format!(
                        "no {} message (topics found: {topics})",
                        Topic::Config.name()
                    ),
                });
            }
            Err(e) => Some(e),
        };
        let (options, truncated) = match &strict_error {
            None => (enumset::EnumSet::empty(), false),
            Some(e) => {
                warnings.push(format!(
                    "{}: the file is incomplete or damaged ({e}); reading every complete chunk",
                    path.display()
                ));
                (enumset::EnumSet::only(Options::IgnoreEndMagic), true)
            }
        };
        let mut config = None;
        let mut topology = None;
        let mut objects = Vec::new();
        let mut diagnostics = Vec::new();
        let mut observations = Vec::new();
        let mut last_checkpoint = None;
        let mut n_frames = 0;
        let mut counts = BTreeMap::<Topic, usize>::new();
        let mut foreign_topics = Vec::new();
        let lenient = scan(&bytes, options, |topic, data| {
            let Some(topic) = topic else {
                return Ok(());
            };
            let count = counts.entry(topic).or_insert(0);
            let index = *count;
            *count += 1;
            match topic {
                Topic::Config => {
                    config = Some(decode::<proto::RunConfig>(path, topic, index, data)?)
                }
                Topic::Topology => {
                    topology = Some(decode::<proto::MeshTopology>(path, topic, index, data)?)
                }
                Topic::Frame => n_frames += 1,
                Topic::Object => objects.push(decode(path, topic, index, data)?),
                Topic::Diagnostics => diagnostics.push(decode(path, topic, index, data)?),
                Topic::Checkpoint => last_checkpoint = Some(decode(path, topic, index, data)?),
                Topic::Defects => observations.push(decode(path, topic, index, data)?),
            }
            Ok(())
        });
        match lenient {
            Ok(()) => {}
            Err(ScanError::Decode(e)) => return Err(e),
            Err(ScanError::Mcap(e)) if truncated => {
                warnings.push(format!("{}: reading stopped at: {e}", path.display()));
            }
            Err(ScanError::Mcap(e)) => {
                return Err(RecordingError::NotMcap {
                    path: path.to_path_buf(),
                    message: e,
                });
            }
            Err(ScanError::Foreign(t)) => foreign_topics.push(t),
        }
        let config = config.ok_or_else(|| {
            if counts.is_empty() && truncated {
                RecordingError::NotMcap {
                    path: path.to_path_buf(),
                    // the first damage says more than what the reader
                    // made of the bytes before it
                    message: damage.clone().unwrap_or_else(|| {
                        strict_error
                            .as_ref()
                            .map_or("no complete chunk".into(), ToString::to_string)
                    }),
                }
            } else {
                RecordingError::Foreign {
                    path: path.to_path_buf(),
                    message: format!(
                        "no {} message{}",
                        Topic::Config.name(),
                        if foreign_topics.is_empty() {
                            String::new()
                        } else {
                            format!(" (topics found: {})", foreign_topics.join(", "))
                        }
                    ),
                }
            }
        })?;
        if config.schema_version > SCHEMA_VERSION {
            return Err(RecordingError::Version {
                path: path.to_path_buf(),
                found: config.schema_version,
            });
        }
        if let Some(t) = &topology {
            MeshTopology::from_proto(t).map_err(|e| RecordingError::Decode {
                path: path.to_path_buf(),
                topic: Topic::Topology.name(),
                index: 0,
                message: e.to_string(),
            })?;
        }
        if truncated {
            warnings.push(format!(
                "{}: recovered {n_frames} frames, {} object states, {} checkpoints",
                path.display(),
                objects.len(),
                counts.get(&Topic::Checkpoint).copied().unwrap_or(0)
            ));
        }
        Ok(Self {
            path: path.to_path_buf(),
            sha256,
            config,
            topology,
            objects,
            diagnostics,
            observations,
            last_checkpoint,
            n_frames,
            truncated,
            warnings,
            bytes,
            options,
        })
    }

    /// The mesh topology, checked.
    pub fn mesh(&self) -> Option<MeshTopology> {
        self.topology
            .as_ref()
            .and_then(|t| MeshTopology::from_proto(t).ok())
    }

    /// Decodes the frames one by one, in file order.
    pub fn frames(&self) -> impl Iterator<Item = Result<proto::Frame, RecordingError>> + '_ {
        let stream = mcap::MessageStream::new_with_options(&self.bytes, self.options);
        let mut index = 0usize;
        let path = self.path.clone();
        stream
            .into_iter()
            .flatten()
            .map_while(Result::ok)
            .filter_map(move |m| {
                if m.channel.topic != Topic::Frame.name() {
                    return None;
                }
                let r = decode::<proto::Frame>(&path, Topic::Frame, index, &m.data);
                index += 1;
                Some(r)
            })
    }
}

/// The messages of an MCAP file (`bytes`) written again with another
/// chunk compression (`None`: uncompressed), channels, schemas and times
/// kept: what another MCAP tool writing the same run produces. The tests
/// and the fuzz suite read such files back.
pub fn rewritten(bytes: &[u8], compression: Option<mcap::Compression>) -> Result<Vec<u8>, String> {
    let e = |e: mcap::McapError| with_causes(&e);
    let mut out = std::io::Cursor::new(Vec::new());
    let mut w = mcap::WriteOptions::new()
        .profile(PROFILE)
        .compression(compression)
        .create(&mut out)
        .map_err(e)?;
    let mut channels = BTreeMap::new();
    for m in mcap::MessageStream::new(bytes).map_err(e)? {
        let m = m.map_err(e)?;
        let id = match channels.get(&m.channel.id) {
            Some(&id) => id,
            None => {
                let schema = match &m.channel.schema {
                    Some(s) => w.add_schema(&s.name, &s.encoding, &s.data).map_err(e)?,
                    None => 0,
                };
                let id = w
                    .add_channel(
                        schema,
                        &m.channel.topic,
                        &m.channel.message_encoding,
                        &m.channel.metadata,
                    )
                    .map_err(e)?;
                channels.insert(m.channel.id, id);
                id
            }
        };
        let header = mcap::records::MessageHeader {
            channel_id: id,
            sequence: m.sequence,
            log_time: m.log_time,
            publish_time: m.publish_time,
        };
        w.write_to_known_channel(&header, &m.data).map_err(e)?;
    }
    w.finish().map_err(e)?;
    drop(w);
    Ok(out.into_inner())
}

/// An error's message followed by its causes (the mcap crate's I/O errors
/// keep "No space left on device" in the source, not in the message).
fn with_causes(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let more = c.to_string();
        if !text.contains(&more) {
            text.push_str(": ");
            text.push_str(&more);
        }
        cause = c.source();
    }
    text
}

enum ScanError {
    Mcap(String),
    Decode(RecordingError),
    Foreign(String),
}

impl std::fmt::Display for ScanError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ScanError::Mcap(m) => f.write_str(m),
            ScanError::Decode(e) => write!(f, "{e}"),
            ScanError::Foreign(t) => write!(f, "foreign topic {t}"),
        }
    }
}

/// Streams every message, calling `visit` with our topic (or `None` for a
/// foreign one). Stops at the first MCAP error.
fn scan(
    bytes: &[u8],
    options: enumset::EnumSet<Options>,
    mut visit: impl FnMut(Option<Topic>, &[u8]) -> Result<(), RecordingError>,
) -> Result<(), ScanError> {
    let stream = mcap::MessageStream::new_with_options(bytes, options)
        .map_err(|e| ScanError::Mcap(e.to_string()))?;
    let mut foreign = Vec::new();
    let mut ours = 0usize;
    for message in stream {
        let message = message.map_err(|e| ScanError::Mcap(e.to_string()))?;
        let topic = Topic::from_name(&message.channel.topic);
        if topic.is_none() && !foreign.contains(&message.channel.topic) {
            foreign.push(message.channel.topic.clone());
        }
        if topic.is_some() {
            ours += 1;
        }
        visit(topic, &message.data).map_err(ScanError::Decode)?;
    }
    if ours == 0 && !foreign.is_empty() {
        return Err(ScanError::Foreign(foreign.join(", ")));
    }
    Ok(())
}

/// Walks the top-level records and returns the offset of the first chunk
/// whose declared sizes are implausible (a corrupt length would make the
/// decompressor try to allocate exabytes and abort the process), with why.
fn first_implausible_record(bytes: &[u8]) -> Option<(usize, String)> {
    const CHUNK: u8 = 0x06;
    const MAX_UNCOMPRESSED: u64 = 1 << 30;
    let u64_at = |at: usize| -> Option<u64> {
        Some(u64::from_le_bytes(bytes.get(at..at + 8)?.try_into().ok()?))
    };
    let mut pos = mcap::MAGIC.len();
    while pos + 9 <= bytes.len() {
        let op = bytes[pos];
        let len = u64_at(pos + 1)?;
        let body = pos + 9;
        // Checked against the bytes that remain: a length past the end of
        // the file (a cut last record, or a corrupt one such as u64::MAX)
        // never reaches the MCAP reader, which trusts it.
        let remaining = bytes.len() - body;
        let Some(end) = usize::try_from(len)
            .ok()
            .filter(|&l| l <= remaining)
            .map(|l| body + l)
        else {
            return Some((
                pos,
                format!("a record declares {len} bytes where {remaining} remain"),
            ));
        };
        if op == CHUNK
            && end <= bytes.len()
            && let Err(why) = check_chunk(&bytes[body..end], MAX_UNCOMPRESSED)
        {
            return Some((pos, why));
        }
        pos = end;
    }
    None
}

/// Decompresses one chunk body and checks its CRC and the framing of the
/// records inside, so the MCAP reader never sees a corrupt length.
fn check_chunk(body: &[u8], max_uncompressed: u64) -> Result<(), String> {
    let short = || "the chunk header is cut short".to_string();
    let u64_at = |at: usize| -> Result<u64, String> {
        Ok(u64::from_le_bytes(
            body.get(at..at + 8)
                .ok_or_else(short)?
                .try_into()
                .expect("8 bytes"),
        ))
    };
    let u32_at = |at: usize| -> Result<u32, String> {
        Ok(u32::from_le_bytes(
            body.get(at..at + 4)
                .ok_or_else(short)?
                .try_into()
                .expect("4 bytes"),
        ))
    };
    let uncompressed_size = u64_at(16)?;
    let crc = u32_at(24)?;
    let name_len = u32_at(28)? as usize;
    let name = body.get(32..32 + name_len).ok_or_else(short)?;
    let records_len = usize::try_from(u64_at(32 + name_len)?).map_err(|_| short())?;
    let start = 40 + name_len;
    let records = body
        .get(start..start.checked_add(records_len).ok_or_else(short)?)
        .ok_or_else(short)?;
    if uncompressed_size > max_uncompressed {
        return Err(format!(
            "a chunk declares {uncompressed_size} uncompressed bytes"
        ));
    }
    let data = match name {
        b"" => records.to_vec(),
        b"zstd" => zstd::bulk::decompress(records, uncompressed_size as usize)
            .map_err(|e| format!("zstd: {e}"))?,
        b"lz4" => {
            // LZ4 frames, as other MCAP writers may choose; read at most one
            // byte past the declared size (which is then refused below)
            use std::io::Read as _;
            let mut data = Vec::new();
            lz4::Decoder::new(records)
                .and_then(|d| d.take(uncompressed_size + 1).read_to_end(&mut data))
                .map_err(|e| format!("lz4: {e}"))?;
            data
        }
        other => {
            return Err(format!(
                "unsupported chunk compression {:?} (zstd, lz4 and none are read)",
                String::from_utf8_lossy(other)
            ));
        }
    };
    if data.len() as u64 != uncompressed_size {
        return Err(format!(
            "a chunk decompresses to {} bytes, not the {uncompressed_size} it declares",
            data.len()
        ));
    }
    if crc != 0 && crc32fast::hash(&data) != crc {
        return Err("a chunk fails its CRC".into());
    }
    let mut pos = 0usize;
    while pos < data.len() {
        let len = data
            .get(pos + 1..pos + 9)
            .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")))
            .ok_or("a record inside a chunk is cut short")?;
        pos = usize::try_from(len)
            .ok()
            .and_then(|l| (pos + 9).checked_add(l))
            .filter(|&end| end <= data.len())
            .ok_or("a record inside a chunk overruns it")?;
    }
    Ok(())
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// SHA-256 of a file, hex: the `source_hash` the tables carry.
pub fn file_sha256(path: &Path) -> Result<String, RecordingError> {
    let bytes = std::fs::read(path).map_err(|error| RecordingError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    Ok(hex(&Sha256::digest(&bytes)))
}
