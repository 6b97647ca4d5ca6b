//! [`RunLogger`]: writes [`LogFrame`]s to an MCAP file, one JSON message per channel and sample.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions};

use super::channel::{Topic, MESSAGE_ENCODING, SCHEMA_ENCODING};
use super::error::LogError;
use super::frame::{LogFrame, LogMetadata, MAX_SUPPORT_POINTS};
use super::{messages, scene, schema};

/// How much of the run is written.
///
/// Decimation counts calls to [`RunLogger::log`]: the frame of call `k` (from 0) is written to
/// the scalar channels when `k % scalar_every_n == 0` and to `/tf` and `/scene` when
/// `k % scene_every_n == 0`; `/mpc` gets every frame that carries a solve. With one frame per
/// 2 ms control tick the defaults give 250 Hz time series and a 50 Hz 3D view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LogOptions {
    /// Write the scalar channels every this many frames (>= 1).
    pub scalar_every_n: u32,
    /// Write `/tf` and `/scene` every this many frames (>= 1).
    pub scene_every_n: u32,
    /// Compress the chunks with zstd (`false`: uncompressed chunks).
    pub compress: bool,
}

impl Default for LogOptions {
    fn default() -> Self {
        Self {
            scalar_every_n: 5,
            scene_every_n: 10,
            compress: true,
        }
    }
}

impl LogOptions {
    /// Check every option's range.
    ///
    /// ```
    /// use pacc_runner::log::LogOptions;
    /// assert!(LogOptions::default().validate().is_ok());
    /// let bad = LogOptions { scene_every_n: 0, ..LogOptions::default() };
    /// assert!(bad.validate().unwrap_err().to_string().contains("scene_every_n"));
    /// ```
    pub fn validate(&self) -> Result<(), LogError> {
        for (field, value) in [
            ("scalar_every_n", self.scalar_every_n),
            ("scene_every_n", self.scene_every_n),
        ] {
            if value == 0 {
                return Err(LogError::InvalidOption {
                    field,
                    value: value.to_string(),
                    allowed: "an integer >= 1",
                });
            }
        }
        Ok(())
    }
}

/// What a finished log contains.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogStats {
    messages: [u64; Topic::COUNT],
    /// Size of the finished file (bytes).
    pub file_size_bytes: u64,
}

impl LogStats {
    /// Number of messages written on `topic`.
    pub fn messages(&self, topic: Topic) -> u64 {
        self.messages[topic.index()]
    }

    /// Number of messages on all channels.
    pub fn total_messages(&self) -> u64 {
        self.messages.iter().sum()
    }
}

/// Writes one run to an MCAP file.
///
/// The file is finished (summary, indexes and footer written) by [`RunLogger::finish`], or by
/// `Drop` when the logger goes out of scope early (an error return or a panic that unwinds), so
/// that a run that ends badly still leaves a complete, indexed file.
///
/// ```
/// use pacc_runner::log::{LogFrame, LogMetadata, RunLogger, Topic};
///
/// let path = std::env::temp_dir().join("pacc_run_logger_doc.mcap");
/// let meta = LogMetadata::new("doc", "duration_s = 1.0\n", 1);
/// let mut logger = RunLogger::create(&path, &meta)?;
/// for tick in 0..20 {
///     let frame = LogFrame { time_s: tick as f64 * 0.002, ..LogFrame::default() };
///     logger.log(&frame)?;
/// }
/// let stats = logger.finish()?;
/// assert_eq!(stats.messages(Topic::Joints), 4); // every 5th frame
/// assert_eq!(stats.messages(Topic::Scene), 2); // every 10th frame
/// # std::fs::remove_file(&path).unwrap();
/// # Ok::<(), pacc_runner::log::LogError>(())
/// ```
pub struct RunLogger {
    path: PathBuf,
    /// Present until the file is finished.
    writer: Option<mcap::Writer<BufWriter<File>>>,
    options: LogOptions,
    channel_ids: [u16; Topic::COUNT],
    messages: [u64; Topic::COUNT],
    frames: u64,
    /// Reused JSON buffer (no allocation per message once it has grown).
    buffer: Vec<u8>,
}

impl std::fmt::Debug for RunLogger {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunLogger")
            .field("path", &self.path)
            .field("options", &self.options)
            .field("frames", &self.frames)
            .field("messages", &self.messages)
            .finish_non_exhaustive()
    }
}

impl RunLogger {
    /// Create the file at `path` (replacing it) with the default [`LogOptions`].
    pub fn create(path: impl AsRef<Path>, metadata: &LogMetadata) -> Result<Self, LogError> {
        Self::create_with_options(path, metadata, LogOptions::default())
    }

    /// Create the file at `path` (replacing it): header, schemas, channels and the `scenario`
    /// and `software` metadata records. Nothing is created if `options` is out of range.
    pub fn create_with_options(
        path: impl AsRef<Path>,
        metadata: &LogMetadata,
        options: LogOptions,
    ) -> Result<Self, LogError> {
        options.validate()?;
        let path = path.as_ref().to_path_buf();
        let mcap_error = |action| {
            let path = path.clone();
            move |source| LogError::Mcap {
                path,
                action,
                source,
            }
        };
        let file = File::create(&path).map_err(|source| LogError::Io {
            path: path.clone(),
            action: "create the file",
            source,
        })?;
        let mut writer = WriteOptions::new()
            .compression(options.compress.then_some(Compression::Zstd))
            // Compress on the calling thread: no worker threads competing with the simulation.
            .compression_threads(0)
            .create(BufWriter::new(file))
            .map_err(mcap_error("write the header"))?;

        // Metadata first: records outside chunks close the open chunk, so this keeps the schema
        // and channel records in the first chunk with the messages.
        for record in metadata_records(metadata) {
            writer
                .write_metadata(&record)
                .map_err(mcap_error("write the metadata"))?;
        }
        let mut channel_ids = [0; Topic::COUNT];
        let no_channel_metadata = BTreeMap::new();
        for topic in Topic::ALL {
            let schema_text = schema::schema(topic).to_string();
            let schema_id = writer
                .add_schema(topic.schema_name(), SCHEMA_ENCODING, schema_text.as_bytes())
                .map_err(mcap_error("write a schema"))?;
            channel_ids[topic.index()] = writer
                .add_channel(
                    schema_id,
                    topic.name(),
                    MESSAGE_ENCODING,
                    &no_channel_metadata,
                )
                .map_err(mcap_error("write a channel"))?;
        }

        Ok(Self {
            path,
            writer: Some(writer),
            options,
            channel_ids,
            messages: [0; Topic::COUNT],
            frames: 0,
            buffer: Vec::with_capacity(16 * 1024),
        })
    }

    /// Path of the file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Number of frames passed to [`RunLogger::log`] so far (written or decimated away).
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Log one control tick (decimated as set by [`LogOptions`]).
    ///
    /// `time_s` must be finite and >= 0 and `support_count` at most 4; otherwise nothing is
    /// written and the frame does not count. Non-finite values elsewhere are written as `null`.
    pub fn log(&mut self, frame: &LogFrame) -> Result<(), LogError> {
        if !(frame.time_s.is_finite() && frame.time_s >= 0.0) {
            return Err(LogError::InvalidFrame {
                field: "time_s",
                value: frame.time_s.to_string(),
                allowed: "finite and >= 0 s",
            });
        }
        if frame.support_count > MAX_SUPPORT_POINTS {
            return Err(LogError::InvalidFrame {
                field: "support_count",
                value: frame.support_count.to_string(),
                allowed: "0..=4",
            });
        }
        // Saturates beyond ~584 years of simulated time.
        let log_time_ns = (frame.time_s * 1e9).round() as u64;
        let index = self.frames;
        self.frames += 1;

        if is_sampled(index, self.options.scalar_every_n) {
            self.write(Topic::Base, log_time_ns, &messages::Base::new(frame))?;
            self.write(Topic::Joints, log_time_ns, &messages::Joints::new(frame))?;
            self.write(Topic::Arm, log_time_ns, &messages::Arm::new(frame))?;
            self.write(Topic::EeForce, log_time_ns, &messages::EeForce::new(frame))?;
            self.write(Topic::Zmp, log_time_ns, &messages::Zmp::new(frame))?;
            self.write(
                Topic::Contacts,
                log_time_ns,
                &messages::Contacts::new(frame),
            )?;
        }
        if is_sampled(index, self.options.scene_every_n) {
            let stamp = scene::Stamp::from_ns(log_time_ns);
            self.write_with(Topic::Tf, log_time_ns, |out| {
                scene::write_tf(frame, stamp, out)
            })?;
            self.write_with(Topic::Scene, log_time_ns, |out| {
                scene::write_scene(frame, stamp, out)
            })?;
        }
        if let Some(solve) = &frame.mpc {
            self.write(Topic::Mpc, log_time_ns, &messages::Mpc::new(frame, solve))?;
        }
        Ok(())
    }

    /// Finish the file (summary, indexes, footer) and report what it contains.
    pub fn finish(mut self) -> Result<LogStats, LogError> {
        self.close()?;
        let file_size_bytes = std::fs::metadata(&self.path)
            .map_err(|source| LogError::Io {
                path: self.path.clone(),
                action: "read the file size",
                source,
            })?
            .len();
        Ok(LogStats {
            messages: self.messages,
            file_size_bytes,
        })
    }

    fn write<T: serde::Serialize>(
        &mut self,
        topic: Topic,
        log_time_ns: u64,
        message: &T,
    ) -> Result<(), LogError> {
        self.write_with(topic, log_time_ns, |out| {
            serde_json::to_writer(out, message)
        })
    }

    fn write_with(
        &mut self,
        topic: Topic,
        log_time_ns: u64,
        encode: impl FnOnce(&mut Vec<u8>) -> serde_json::Result<()>,
    ) -> Result<(), LogError> {
        self.buffer.clear();
        encode(&mut self.buffer).map_err(|source| LogError::Encode {
            topic: topic.name(),
            source,
        })?;
        let count = &mut self.messages[topic.index()];
        let header = MessageHeader {
            channel_id: self.channel_ids[topic.index()],
            sequence: *count as u32,
            log_time: log_time_ns,
            publish_time: log_time_ns,
        };
        let writer = self
            .writer
            .as_mut()
            .expect("the writer is present until the logger is finished");
        writer
            .write_to_known_channel(&header, &self.buffer)
            .map_err(|source| LogError::Mcap {
                path: self.path.clone(),
                action: "write a message",
                source,
            })?;
        *count += 1;
        Ok(())
    }

    /// Write the summary and footer and flush; does nothing if already closed.
    fn close(&mut self) -> Result<(), LogError> {
        let Some(mut writer) = self.writer.take() else {
            return Ok(());
        };
        writer.finish().map_err(|source| LogError::Mcap {
            path: self.path.clone(),
            action: "write the summary",
            source,
        })?;
        writer.into_inner().flush().map_err(|source| LogError::Io {
            path: self.path.clone(),
            action: "flush the file",
            source,
        })
    }
}

impl Drop for RunLogger {
    fn drop(&mut self) {
        // A run that stops early (error or unwinding panic) still leaves a complete file; there
        // is no caller left to report a failure to.
        let _ = self.close();
    }
}

/// Whether frame `index` is kept when keeping every `every_n`-th frame from frame 0.
// `u64::is_multiple_of` needs Rust 1.87; the workspace supports 1.75.
#[allow(unknown_lints, clippy::manual_is_multiple_of)]
fn is_sampled(index: u64, every_n: u32) -> bool {
    index % u64::from(every_n) == 0
}

/// The `scenario` and `software` metadata records.
fn metadata_records(metadata: &LogMetadata) -> [Metadata; 2] {
    let record = |name: &str, entries: &[(&str, &str)]| Metadata {
        name: name.to_owned(),
        metadata: entries
            .iter()
            .map(|(k, v)| ((*k).to_owned(), (*v).to_owned()))
            .collect(),
    };
    [
        record(
            "scenario",
            &[
                ("name", &metadata.scenario_name),
                ("toml", &metadata.scenario_toml),
                ("seed", &metadata.seed.to_string()),
            ],
        ),
        record(
            "software",
            &[
                ("name", &metadata.software_name),
                ("version", &metadata.software_version),
            ],
        ),
    ]
}
