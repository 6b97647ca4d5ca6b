//! [`RunLogger`]: writes [`StepRecord`]s to an MCAP file and/or the live view, one message per
//! channel and sample, each encoded once.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use foxglove::Encode;
use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions};

use super::channel::Topic;
use super::error::LogError;
use super::live::{LiveOptions, LiveServer};
use super::metadata::LogMetadata;
use super::robot::{BodyPose, RobotModel};
use super::{messages, scene, schema};
use crate::step::{json, StepRecord, MAX_SUPPORT_POINTS};

/// How much of the run is written.
///
/// Decimation counts calls to [`RunLogger::log`]: the frame of call `k` (from 0) is written to
/// the scalar channels when `k % scalar_every_n == 0` and to `/tf` and `/scene` when
/// `k % scene_every_n == 0`; `/mpc` gets every frame that carries a solve; `/robot` is written
/// once, with the first frame. With one frame per 2 ms physics step the defaults give 100 Hz
/// time series and a 50 Hz 3D view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LogOptions {
    /// Write the scalar channels (and `/joint_states`) every this many frames (>= 1).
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
    /// use pacc_sim::log::LogOptions;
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
    /// Size of the finished file (bytes; 0 without a file).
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

/// Where a run log goes: an MCAP file, the live view, both or neither.
#[derive(Debug, Clone, Default)]
pub struct LogTarget {
    /// MCAP file to create (replaced if it exists).
    pub mcap_path: Option<PathBuf>,
    /// Serve the channels live over Foxglove's WebSocket protocol.
    pub live: Option<LiveOptions>,
}

/// Writes one run to an MCAP file and/or serves it live.
///
/// The file is finished (summary, indexes and footer written) by [`RunLogger::finish`], or by
/// `Drop` when the logger goes out of scope early (an error return or a panic that unwinds), so
/// that a run that ends badly still leaves a complete, indexed file.
///
/// ```
/// use pacc_sim::log::{StepRecord, LogMetadata, RunLogger, Topic};
///
/// let path = std::env::temp_dir().join("pacc_run_logger_doc.mcap");
/// let meta = LogMetadata::new("doc", "duration_s = 1.0\n", 1);
/// let mut logger = RunLogger::create(&path, &meta)?;
/// for tick in 0..20 {
///     let frame = StepRecord { time_s: tick as f64 * 0.002, ..StepRecord::default() };
///     logger.log(&frame)?;
/// }
/// let stats = logger.finish()?;
/// assert_eq!(stats.messages(Topic::JointStates), 4); // every 5th frame
/// assert_eq!(stats.messages(Topic::Scene), 2); // every 10th frame
/// assert_eq!(stats.messages(Topic::Robot), 1); // once
/// # std::fs::remove_file(&path).unwrap();
/// # Ok::<(), pacc_sim::log::LogError>(())
/// ```
pub struct RunLogger {
    path: PathBuf,
    /// Present until the file is finished (absent when there is no file).
    writer: Option<mcap::Writer<BufWriter<File>>>,
    live: Option<LiveServer>,
    robot: RobotModel,
    /// `/robot`, encoded once.
    robot_message: Vec<u8>,
    options: LogOptions,
    channel_ids: [u16; Topic::COUNT],
    messages: [u64; Topic::COUNT],
    frames: u64,
    /// Reused encoding buffer (no allocation per message once it has grown).
    buffer: Vec<u8>,
}

impl std::fmt::Debug for RunLogger {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunLogger")
            .field("path", &self.path)
            .field("live", &self.live)
            .field("options", &self.options)
            .field("frames", &self.frames)
            .field("messages", &self.messages)
            .finish_non_exhaustive()
    }
}

impl RunLogger {
    /// Create the file at `path` (replacing it) with the default [`LogOptions`] and no robot
    /// model (`/tf` then holds the trunk only and `/robot` is empty).
    pub fn create(path: impl AsRef<Path>, metadata: &LogMetadata) -> Result<Self, LogError> {
        Self::create_with_options(path, metadata, LogOptions::default())
    }

    /// [`RunLogger::create`] with the given options.
    pub fn create_with_options(
        path: impl AsRef<Path>,
        metadata: &LogMetadata,
        options: LogOptions,
    ) -> Result<Self, LogError> {
        let target = LogTarget {
            mcap_path: Some(path.as_ref().to_path_buf()),
            live: None,
        };
        Self::open(&target, metadata, options, RobotModel::default())
    }

    /// Open the file (header, schemas, channels and the `scenario` and `software` metadata
    /// records) and/or start the live view, for a robot drawn as `robot`. Nothing is created
    /// if `options`, `robot` or the live options are out of range.
    pub fn open(
        target: &LogTarget,
        metadata: &LogMetadata,
        options: LogOptions,
        robot: RobotModel,
    ) -> Result<Self, LogError> {
        options.validate()?;
        robot.validate().map_err(|why| LogError::InvalidOption {
            field: "robot",
            value: why.to_string(),
            allowed: "bodies after their parents, parts on existing bodies, unique names",
        })?;
        if let Some(live) = &target.live {
            live.validate()?;
        }
        let path = target.mcap_path.clone().unwrap_or_default();
        let (writer, channel_ids) = match &target.mcap_path {
            Some(path) => {
                let (writer, ids) = create_file(path, metadata, options)?;
                (Some(writer), ids)
            }
            None => (None, [0; Topic::COUNT]),
        };
        let live = target.live.as_ref().map(LiveServer::start).transpose()?;
        let mut robot_message = Vec::new();
        encode_protobuf(
            &scene::robot_scene(&robot, scene::timestamp(0)),
            &mut robot_message,
        )
        .map_err(|source| LogError::Encode {
            topic: Topic::Robot.name(),
            source,
        })?;
        Ok(Self {
            path,
            writer,
            live,
            robot,
            robot_message,
            options,
            channel_ids,
            messages: [0; Topic::COUNT],
            frames: 0,
            buffer: Vec::with_capacity(16 * 1024),
        })
    }

    /// The live-view server, when the log is served live.
    pub fn live(&self) -> Option<&LiveServer> {
        self.live.as_ref()
    }

    /// Path of the file being written (empty without a file).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Number of frames passed to [`RunLogger::log`] so far (written or decimated away).
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Log one control tick without body poses (decimated as set by [`LogOptions`]): `/tf`
    /// then holds the trunk's pose from the frame only.
    pub fn log(&mut self, frame: &StepRecord) -> Result<(), LogError> {
        self.log_with_bodies(frame, &[])
    }

    /// Log one control tick with the world pose of every body of the robot model (same order
    /// as [`RobotModel::bodies`], or empty).
    ///
    /// `time_s` must be finite and >= 0, `support_polygon_w_m.count` at most 4 and `bodies_w` empty or as
    /// long as the model's body list; otherwise nothing is written and the frame does not
    /// count. Non-finite values elsewhere are written as `null` (JSON) or NaN (protobuf).
    pub fn log_with_bodies(
        &mut self,
        frame: &StepRecord,
        bodies_w: &[BodyPose],
    ) -> Result<(), LogError> {
        if !(frame.time_s.is_finite() && frame.time_s >= 0.0) {
            return Err(LogError::InvalidFrame {
                field: "time_s",
                value: frame.time_s.to_string(),
                allowed: "finite and >= 0 s",
            });
        }
        if frame.support_polygon_w_m.count > MAX_SUPPORT_POINTS {
            return Err(LogError::InvalidFrame {
                field: "support_polygon_w_m.count",
                value: frame.support_polygon_w_m.count.to_string(),
                allowed: "0..=4",
            });
        }
        if !bodies_w.is_empty() && bodies_w.len() != self.robot.bodies.len() {
            return Err(LogError::InvalidFrame {
                field: "bodies_w",
                value: format!("{} poses", bodies_w.len()),
                allowed: "none, or one per body of the robot model",
            });
        }
        // Saturates beyond ~584 years of simulated time.
        let log_time_ns = (frame.time_s * 1e9).round() as u64;
        let index = self.frames;
        self.frames += 1;
        let stamp = scene::timestamp(log_time_ns);

        if index == 0 {
            let robot = std::mem::take(&mut self.robot_message);
            let written = self.write_bytes(Topic::Robot, log_time_ns, &robot);
            self.robot_message = robot;
            written?;
        } else if self
            .live
            .as_ref()
            .is_some_and(LiveServer::take_robot_request)
        {
            // A new live subscriber: the kept robot again, to the live view only.
            if let Some(live) = &self.live {
                live.send(Topic::Robot, log_time_ns, &self.robot_message);
            }
        }
        if is_sampled(index, self.options.scalar_every_n) {
            let joints = messages::joint_states(&self.robot, frame, stamp);
            self.write_protobuf(Topic::JointStates, log_time_ns, &joints)?;
            self.write_json(Topic::Base, log_time_ns, &json::Base::new(frame))?;
            self.write_json(Topic::Arm, log_time_ns, &json::Arm::new(frame))?;
            self.write_json(Topic::HookForce, log_time_ns, &json::HookForce::new(frame))?;
            self.write_json(Topic::Zmp, log_time_ns, &json::Zmp::new(frame))?;
            self.write_json(Topic::Contacts, log_time_ns, &json::Contacts::new(frame))?;
            if frame.has_events {
                let message = json::Disturbance::new(frame);
                self.write_json(Topic::Disturbance, log_time_ns, &message)?;
            }
        }
        if is_sampled(index, self.options.scene_every_n) {
            if let Some(live) = &self.live {
                live.set_time(log_time_ns);
            }
            let tf = scene::frame_transforms(&self.robot, frame, bodies_w, stamp);
            self.write_protobuf(Topic::Tf, log_time_ns, &tf)?;
            self.write_protobuf(
                Topic::Scene,
                log_time_ns,
                &scene::dynamic_scene(frame, stamp),
            )?;
        }
        if frame.mpc_solved {
            self.write_json(Topic::Mpc, log_time_ns, &json::Mpc::new(frame))?;
        }
        Ok(())
    }

    /// Finish the file (summary, indexes, footer), stop the live view and report what was
    /// written.
    pub fn finish(mut self) -> Result<LogStats, LogError> {
        let has_file = self.writer.is_some();
        self.close()?;
        if !has_file {
            return Ok(LogStats {
                messages: self.messages,
                file_size_bytes: 0,
            });
        }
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

    fn write_json<T: serde::Serialize>(
        &mut self,
        topic: Topic,
        log_time_ns: u64,
        message: &T,
    ) -> Result<(), LogError> {
        self.write_with(topic, log_time_ns, |out| {
            serde_json::to_writer(out, message).map_err(Into::into)
        })
    }

    fn write_protobuf<T: Encode>(
        &mut self,
        topic: Topic,
        log_time_ns: u64,
        message: &T,
    ) -> Result<(), LogError>
    where
        T::Error: Send + Sync + 'static,
    {
        self.write_with(topic, log_time_ns, |out| encode_protobuf(message, out))
    }

    fn write_with(
        &mut self,
        topic: Topic,
        log_time_ns: u64,
        encode: impl FnOnce(&mut Vec<u8>) -> Result<(), BoxError>,
    ) -> Result<(), LogError> {
        let mut buffer = std::mem::take(&mut self.buffer);
        buffer.clear();
        let result = encode(&mut buffer)
            .map_err(|source| LogError::Encode {
                topic: topic.name(),
                source,
            })
            .and_then(|()| self.write_bytes(topic, log_time_ns, &buffer));
        self.buffer = buffer;
        result
    }

    /// Write one encoded message to the file and the live view.
    fn write_bytes(&mut self, topic: Topic, log_time_ns: u64, data: &[u8]) -> Result<(), LogError> {
        let count = &mut self.messages[topic.index()];
        if let Some(writer) = self.writer.as_mut() {
            let header = MessageHeader {
                channel_id: self.channel_ids[topic.index()],
                sequence: *count as u32,
                log_time: log_time_ns,
                publish_time: log_time_ns,
            };
            writer
                .write_to_known_channel(&header, data)
                .map_err(|source| LogError::Mcap {
                    path: self.path.clone(),
                    action: "write a message",
                    source,
                })?;
        }
        if let Some(live) = &self.live {
            live.send(topic, log_time_ns, data);
        }
        *count += 1;
        Ok(())
    }

    /// Write the summary and footer and flush; does nothing if already closed.
    fn close(&mut self) -> Result<(), LogError> {
        // Stop serving first: clients see the end of the run.
        self.live = None;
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

/// Version of the log's channels and fields, written as the `software` record's `log_format`:
/// 2 names every field with its frame and unit and the hook-force channel `/hook_force`
/// (`docs/foxglove.md`, "Log format"); logs without the key are format 1.
pub const LOG_FORMAT: u32 = 2;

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
                ("log_format", &LOG_FORMAT.to_string()),
            ],
        ),
    ]
}

type BoxError = Box<dyn std::error::Error + Send + Sync>;

fn encode_protobuf<T: Encode>(message: &T, out: &mut Vec<u8>) -> Result<(), BoxError>
where
    T::Error: Send + Sync + 'static,
{
    message.encode(out).map_err(|e| Box::new(e) as BoxError)
}

/// Create the file: header, metadata records, one schema and channel per topic.
fn create_file(
    path: &Path,
    metadata: &LogMetadata,
    options: LogOptions,
) -> Result<(mcap::Writer<BufWriter<File>>, [u16; Topic::COUNT]), LogError> {
    let mcap_error = |action| {
        move |source| LogError::Mcap {
            path: path.to_path_buf(),
            action,
            source,
        }
    };
    let file = File::create(path).map_err(|source| LogError::Io {
        path: path.to_path_buf(),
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
        let schema = schema::channel_schema(topic);
        let schema_id = writer
            .add_schema(&schema.name, &schema.encoding, &schema.data)
            .map_err(mcap_error("write a schema"))?;
        channel_ids[topic.index()] = writer
            .add_channel(
                schema_id,
                topic.name(),
                topic.encoding().message_encoding(),
                &no_channel_metadata,
            )
            .map_err(mcap_error("write a channel"))?;
    }
    Ok((writer, channel_ids))
}
