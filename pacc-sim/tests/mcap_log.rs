//! The run log read back with the `mcap` crate's reader: channels, schemas, message counts,
//! metadata and decoded values (JSON, and protobuf with Foxglove's own message types), for
//! finished, dropped, panicking and non-finite runs.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

use foxglove::messages::{FrameTransforms, JointStates, SceneUpdate};
use pacc_sim::log::{
    Body, BodyPose, Encoding, FixedFrame, LogError, LogMetadata, LogOptions, LogTarget, Part,
    RobotModel, RunLogger, Shape, StepRecord, SupportKind, SupportPolygon, SupportShape, Topic,
};
use prost::Message as _;
use serde_json::Value;

const DT_S: f64 = 0.002;
const SCENARIO_TOML: &str = "gait = \"crawl\"\npayload_kg = 2.0\n";

fn out_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}.mcap"))
}

/// Scalar channels every 2nd frame, scene every 10th, compressed.
const OPTIONS: LogOptions = LogOptions {
    scalar_every_n: 2,
    scene_every_n: 10,
    compress: true,
};

fn metadata() -> LogMetadata {
    LogMetadata::new("synthetic_walk", SCENARIO_TOML, 42)
}

/// A walking-like frame at tick `k`: every field depends on `k` so that a decoded value
/// identifies the frame it came from. The MPC "solves" every 5th tick.
// `u64::is_multiple_of` needs Rust 1.87; the workspace supports 1.75.
#[allow(unknown_lints, clippy::manual_is_multiple_of)]
fn frame_at(k: u64) -> StepRecord {
    let t = k as f64 * DT_S;
    let phase = 2.0 * std::f64::consts::PI * 0.5 * t;
    let half_yaw = 0.01 * phase.sin();
    let x = 0.1 * t;
    let mut f = StepRecord {
        time_s: t,
        base_pos_w_m: [x, 0.002 * phase.cos(), 0.35 + 0.003 * phase.sin()],
        base_quat_wxyz: [half_yaw.cos(), 0.0, 0.0, half_yaw.sin()],
        base_linvel_w_mps: [0.1 + 0.01 * phase.cos(), 0.0, 0.0],
        base_angvel_b_radps: [0.0, 0.02 * phase.sin(), 0.01 * phase.cos()],
        com_pos_w_m: [x + 0.02, 0.0, 0.33],
        arm_q_rad: [
            0.02 * phase.sin(),
            0.1 + 0.01 * phase.cos(),
            -0.05 * phase.sin(),
        ],
        arm_dq_radps: [0.03 * phase.cos(), -0.01 * phase.sin(), -0.08 * phase.cos()],
        hook_force_estimate_w_n: [0.5 * phase.sin(), 0.2, -19.0],
        hook_force_w_n: [0.6 * phase.sin(), 0.25, -19.6],
        hook_pos_w_m: [x + 0.56, 0.0, 0.40],
        payload_pos_w_m: [x + 0.56, 0.0, 0.36],
        zmp_w_m: Some([x + 0.03, 0.01 * phase.sin()]),
        zmp_estimate_w_m: Some([x + 0.035, 0.012 * phase.sin()]),
        zmp_margin_m: Some(0.05 + 0.01 * phase.cos()),
        support_kind: SupportShape(SupportKind::Polygon),
        support_polygon_w_m: SupportPolygon::new(&[
            [x + 0.2399, 0.134],
            [x - 0.2399, 0.134],
            [x - 0.2399, -0.134],
        ]),
        mpc_failures_total: k / 1000,
        has_events: true,
        push_force_w_n: if (40..60).contains(&k) {
            [0.0, 50.0, 0.0]
        } else {
            [0.0; 3]
        },
        payload_mass_kg: 2.0,
        event_active: (40..60).contains(&k),
        ..StepRecord::default()
    };
    for j in 0..12 {
        let s = (phase + j as f64).sin();
        f.joint_q_rad[j] = [0.0, 0.9, -1.8][j % 3] + 0.1 * s;
        f.joint_dq_radps[j] = 0.6 * (phase + j as f64).cos();
        f.joint_tau_nm[j] = 5.0 * s + j as f64;
    }
    for leg in 0..4 {
        let sx = if leg < 2 { 0.2399 } else { -0.2399 };
        let sy = if leg % 2 == 0 { 0.134 } else { -0.134 };
        let foot = [x + sx, sy, 0.0265];
        f.feet_pos_w_m[leg] = foot;
        f.contact[leg] = (k / 250 + leg as u64) % 4 != 0;
        f.contact_planned[leg] = f.contact[leg];
        f.grf_w_n[leg] = [1.0, 0.5, 110.0 + 5.0 * phase.sin()];
        f.grf_mpc_w_n[leg] = [0.9, 0.4, 108.0];
    }
    if k % 5 == 0 {
        f.mpc_solved = true;
        f.mpc_solve_time_us = 800.0 + k as f64;
        f.mpc_iterations = 9 + (k % 3) as u32;
        f.mpc_status = "solved";
    }
    f
}

fn write_run(name: &str, n_frames: u64, options: LogOptions) -> (PathBuf, RunLogger) {
    let path = out_path(name);
    let mut logger = RunLogger::create_with_options(&path, &metadata(), options).unwrap();
    for k in 0..n_frames {
        logger.log(&frame_at(k)).unwrap();
    }
    (path, logger)
}

/// A protobuf message as read: (log time ns, publish time ns, sequence, bytes).
type Raw = (u64, u64, u32, Vec<u8>);

/// Everything read back from a file.
struct ReadBack {
    summary: mcap::Summary,
    /// Per JSON topic, the messages as (log time ns, publish time ns, sequence, JSON).
    messages: BTreeMap<String, Vec<(u64, u64, u32, Value)>>,
    /// Per protobuf topic, the messages as (log time ns, publish time ns, sequence, bytes).
    protobuf: BTreeMap<String, Vec<Raw>>,
    metadata: BTreeMap<String, BTreeMap<String, String>>,
}

fn topic_of(name: &str) -> Topic {
    Topic::ALL.into_iter().find(|t| t.name() == name).unwrap()
}

fn read_back(path: &PathBuf) -> ReadBack {
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .expect("summary parses")
        .expect("the file has a summary section");
    let mut messages: BTreeMap<String, Vec<_>> = BTreeMap::new();
    let mut protobuf: BTreeMap<String, Vec<_>> = BTreeMap::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.expect("message parses");
        let (log, publish, sequence) = (message.log_time, message.publish_time, message.sequence);
        let topic = message.channel.topic.clone();
        if topic_of(&topic).encoding() == Encoding::Protobuf {
            let data = message.data.to_vec();
            protobuf
                .entry(topic)
                .or_default()
                .push((log, publish, sequence, data));
        } else {
            let value: Value = serde_json::from_slice(&message.data).expect("message is JSON");
            messages
                .entry(topic)
                .or_default()
                .push((log, publish, sequence, value));
        }
    }
    let metadata = summary
        .metadata_indexes
        .iter()
        .map(|index| {
            let record = mcap::read::metadata(&bytes, index).unwrap();
            (record.name, record.metadata)
        })
        .collect();
    ReadBack {
        summary,
        messages,
        protobuf,
        metadata,
    }
}

fn count(read: &ReadBack, topic: Topic) -> usize {
    read.messages
        .get(topic.name())
        .map(Vec::len)
        .or_else(|| read.protobuf.get(topic.name()).map(Vec::len))
        .unwrap_or(0)
}

/// The protobuf message of `topic` at `log_time_ns`, decoded as `T`.
fn decoded_at<T: prost::Message + Default>(read: &ReadBack, topic: Topic, log_time_ns: u64) -> T {
    let data = &read.protobuf[topic.name()]
        .iter()
        .find(|m| m.0 == log_time_ns)
        .unwrap_or_else(|| panic!("no {} message at {log_time_ns} ns", topic.name()))
        .3;
    T::decode(data.as_slice()).expect("message decodes with Foxglove's type")
}

fn message_at(read: &ReadBack, topic: Topic, log_time_ns: u64) -> &Value {
    &read.messages[topic.name()]
        .iter()
        .find(|m| m.0 == log_time_ns)
        .unwrap_or_else(|| panic!("no {} message at {log_time_ns} ns", topic.name()))
        .3
}

fn assert_close(value: &Value, expected: f64) {
    let got = value
        .as_f64()
        .unwrap_or_else(|| panic!("{value} is not a number"));
    assert!(
        (got - expected).abs() <= 1e-12 * expected.abs().max(1.0),
        "{got} != {expected}"
    );
}

fn assert_counts(read: &ReadBack, expected: &[(Topic, usize)]) {
    let stats = read.summary.stats.as_ref().expect("statistics record");
    for &(topic, n) in expected {
        assert_eq!(count(read, topic), n, "{} messages read", topic.name());
        let channel_id = read
            .summary
            .channels
            .values()
            .find(|c| c.topic == topic.name())
            .unwrap()
            .id;
        assert_eq!(
            stats
                .channel_message_counts
                .get(&channel_id)
                .copied()
                .unwrap_or(0),
            n as u64,
            "{} messages in the statistics",
            topic.name()
        );
    }
}

/// Whether `schema` admits the JSON scalar `value` (type, `enum` or `oneOf` of constants).
fn admits_scalar(schema: &Value, value: &Value) -> bool {
    if let Some(one_of) = schema.get("oneOf") {
        return one_of
            .as_array()
            .unwrap()
            .iter()
            .any(|v| v["const"] == *value);
    }
    if let Some(options) = schema.get("enum") {
        return options.as_array().unwrap().contains(value);
    }
    let kind = match value {
        Value::Null => "null",
        Value::Bool(_) => "boolean",
        Value::Number(n) if n.is_u64() || n.is_i64() => "integer",
        Value::Number(_) => "number",
        Value::String(_) => "string",
        _ => unreachable!("not a scalar"),
    };
    let allowed: Vec<&str> = match &schema["type"] {
        Value::String(t) => vec![t.as_str()],
        Value::Array(ts) => ts.iter().map(|t| t.as_str().unwrap()).collect(),
        other => panic!("schema without a type: {other}"),
    };
    allowed.contains(&kind) || (kind == "integer" && allowed.contains(&"number"))
}

/// Check that `value` has exactly the fields its JSON Schema lists, recursively, with admitted
/// scalar types and array lengths: the message structs and the schemas describe the same data.
fn assert_matches_schema(value: &Value, schema: &Value, path: &str) {
    if let Some(any_of) = schema.get("anyOf") {
        let branch = any_of
            .as_array()
            .unwrap()
            .iter()
            .find(|b| value.is_null() == (b["type"] == "null"))
            .unwrap_or_else(|| panic!("{path}: no anyOf branch for {value}"));
        return assert_matches_schema(value, branch, path);
    }
    match value {
        Value::Object(fields) => {
            let properties = schema["properties"]
                .as_object()
                .unwrap_or_else(|| panic!("{path}: an object where the schema has none"));
            let got: BTreeSet<&String> = fields.keys().collect();
            let listed: BTreeSet<&String> = properties.keys().collect();
            assert_eq!(got, listed, "{path}: fields differ from the schema");
            for (key, field) in fields {
                assert_matches_schema(field, &properties[key], &format!("{path}.{key}"));
            }
        }
        Value::Array(items) => {
            assert!(
                schema["type"] == "array",
                "{path}: an array where the schema has none"
            );
            let len = items.len() as u64;
            if let Some(min) = schema.get("minItems") {
                assert!(len >= min.as_u64().unwrap(), "{path}: {len} items");
            }
            if let Some(max) = schema.get("maxItems") {
                assert!(len <= max.as_u64().unwrap(), "{path}: {len} items");
            }
            for (i, item) in items.iter().enumerate() {
                assert_matches_schema(item, &schema["items"], &format!("{path}[{i}]"));
            }
        }
        scalar => assert!(
            admits_scalar(schema, scalar),
            "{path}: {scalar} not admitted by {schema}"
        ),
    }
}

/// Every message of `read` matches its channel's schema, except on the channels `skip` selects.
fn assert_messages_match_schemas(read: &ReadBack) {
    for channel in read.summary.channels.values() {
        if topic_of(&channel.topic).encoding() == Encoding::Protobuf {
            continue;
        }
        let schema: Value = serde_json::from_slice(&channel.schema.as_ref().unwrap().data).unwrap();
        for (log_time, _, _, message) in &read.messages[&channel.topic] {
            assert_matches_schema(message, &schema, &format!("{}@{log_time}", channel.topic));
        }
    }
}

/// 100 frames: scalar channels (and `/disturbance`) at every 2nd (50), scene every 10th (10), MPC every 5th (20),
/// the robot once.
const EXPECTED_100: [(Topic, usize); 11] = [
    (Topic::Tf, 10),
    (Topic::Robot, 1),
    (Topic::Scene, 10),
    (Topic::JointStates, 50),
    (Topic::Base, 50),
    (Topic::Arm, 50),
    (Topic::HookForce, 50),
    (Topic::Zmp, 50),
    (Topic::Contacts, 50),
    (Topic::Mpc, 20),
    (Topic::Disturbance, 50),
];

#[test]
fn finished_log_reads_back_with_channels_schemas_counts_metadata_and_values() {
    // Kept under the target directory for the Python checker (python/check_mcap.py).
    let (path, logger) = write_run("mcap_log_roundtrip", 100, OPTIONS);
    let stats = logger.finish().unwrap();
    for (topic, n) in EXPECTED_100 {
        assert_eq!(stats.messages(topic), n as u64, "{}", topic.name());
    }
    assert_eq!(stats.total_messages(), 391);
    assert_eq!(
        stats.file_size_bytes,
        std::fs::metadata(&path).unwrap().len()
    );

    let read = read_back(&path);
    assert_counts(&read, &EXPECTED_100);

    // Channels and schemas.
    let mut topics: Vec<&str> = read
        .summary
        .channels
        .values()
        .map(|c| c.topic.as_str())
        .collect();
    topics.sort_unstable();
    let mut expected_topics: Vec<&str> = Topic::ALL.iter().map(|t| t.name()).collect();
    expected_topics.sort_unstable();
    assert_eq!(topics, expected_topics);
    for channel in read.summary.channels.values() {
        let topic = Topic::ALL
            .into_iter()
            .find(|t| t.name() == channel.topic)
            .unwrap();
        let schema = channel.schema.as_ref().expect("channel has a schema");
        assert_eq!(schema.name, topic.schema_name());
        match topic.encoding() {
            Encoding::Json => {
                assert_eq!(channel.message_encoding, "json");
                assert_eq!(schema.encoding, "jsonschema");
                let schema_json: Value = serde_json::from_slice(&schema.data).unwrap();
                assert_eq!(schema_json["title"], topic.schema_name());
            }
            Encoding::Protobuf => {
                assert_eq!(channel.message_encoding, "protobuf");
                assert_eq!(schema.encoding, "protobuf");
                assert_defines_message(&schema.data, &schema.name);
            }
        }
    }
    assert_eq!(
        read.summary
            .channels
            .values()
            .find(|c| c.topic == "/scene")
            .unwrap()
            .schema
            .as_ref()
            .unwrap()
            .name,
        "foxglove.SceneUpdate"
    );
    for chunk in &read.summary.chunk_indexes {
        assert_eq!(chunk.compression, "zstd");
    }

    assert_messages_match_schemas(&read);

    // Metadata.
    let scenario = &read.metadata["scenario"];
    assert_eq!(scenario["name"], "synthetic_walk");
    assert_eq!(scenario["toml"], SCENARIO_TOML);
    assert_eq!(scenario["seed"], "42");
    let software = &read.metadata["software"];
    assert_eq!(software["name"], "pacc-sim");
    assert_eq!(software["version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(
        software["log_format"],
        pacc_sim::log::LOG_FORMAT.to_string()
    );

    // Times and sequences.
    for messages in read.messages.values() {
        for (i, (log_time, publish_time, sequence, value)) in messages.iter().enumerate() {
            assert_eq!(log_time, publish_time);
            assert_eq!(*sequence as usize, i);
            if let Some(t) = value.get("time_s") {
                assert_close(t, *log_time as f64 * 1e-9);
            }
        }
    }
    for messages in read.protobuf.values() {
        for (i, (log_time, publish_time, sequence, _)) in messages.iter().enumerate() {
            assert_eq!(log_time, publish_time);
            assert_eq!(*sequence as usize, i);
        }
    }
    let joint_times: Vec<u64> = read.protobuf["/joint_states"].iter().map(|m| m.0).collect();
    assert_eq!(joint_times[..3], [0, 4_000_000, 8_000_000]);

    // Decoded values equal what was written (tick 42, t = 84 ms).
    let written = frame_at(42);
    let joints: JointStates = decoded_at(&read, Topic::JointStates, 84_000_000);
    assert_eq!(joints.timestamp.unwrap().nsec(), 84_000_000);
    assert_eq!(joints.joints.len(), 15);
    for j in 0..12 {
        assert_eq!(joints.joints[j].position, Some(written.joint_q_rad[j]));
        assert_eq!(joints.joints[j].effort, Some(written.joint_tau_nm[j]));
    }
    assert_eq!(joints.joints[13].name, "arm_joint2");
    assert_eq!(joints.joints[13].position, Some(written.arm_q_rad[1]));
    let zmp = message_at(&read, Topic::Zmp, 84_000_000);
    assert_eq!(zmp["support_kind"], "polygon");
    assert_eq!(zmp["support_polygon_w_m"].as_array().unwrap().len(), 3);
    assert_close(&zmp["zmp_margin_m"], written.zmp_margin_m.unwrap());
    let ee = message_at(&read, Topic::HookForce, 84_000_000);
    let f = written.hook_force_w_n;
    assert_close(&ee["hook_force_xy_n"], f[0].hypot(f[1]));
    let mpc = message_at(&read, Topic::Mpc, 90_000_000);
    assert_eq!(mpc["mpc_status"], "solved");
    assert_eq!(mpc["mpc_iterations"], 9);
    assert_close(&mpc["mpc_solve_time_us"], 845.0);

    // The 3D view at tick 40 (t = 80 ms): without a robot model, the trunk frame only.
    let written = frame_at(40);
    let tf: FrameTransforms = decoded_at(&read, Topic::Tf, 80_000_000);
    let tf = &tf.transforms[0];
    assert_eq!(tf.parent_frame_id, "world");
    assert_eq!(tf.child_frame_id, "trunk");
    assert_eq!(tf.timestamp.unwrap().nsec(), 80_000_000);
    // The 3D view is written at single precision.
    let single = |x: f64| x as f32 as f64;
    assert_eq!(tf.translation.unwrap().x, single(written.base_pos_w_m[0]));
    assert_eq!(tf.rotation.unwrap().w, single(written.base_quat_wxyz[0]));
    assert_eq!(tf.rotation.unwrap().z, single(written.base_quat_wxyz[3]));
    let scene: SceneUpdate = decoded_at(&read, Topic::Scene, 80_000_000);
    let ids: Vec<&str> = scene.entities.iter().map(|e| e.id.as_str()).collect();
    assert_eq!(ids, ["contacts", "support", "zmp", "hook_force"]);
    let zmp = scene.entities[2].spheres[0].pose.unwrap().position.unwrap();
    assert_eq!(zmp.x, single(written.zmp_w_m.unwrap()[0]));
    let stance = written.contact.iter().filter(|c| **c).count();
    assert_eq!(scene.entities[0].spheres.len(), stance);
    let robot: SceneUpdate = decoded_at(&read, Topic::Robot, 0);
    assert!(robot.entities.is_empty(), "no robot model given");
}

/// The schema data is a protobuf `FileDescriptorSet` that defines `name` (`package.Message`).
fn assert_defines_message(data: &[u8], name: &str) {
    let set = prost_types::FileDescriptorSet::decode(data).expect("a FileDescriptorSet");
    let (package, message) = name.rsplit_once('.').unwrap();
    assert!(
        set.file
            .iter()
            .any(|f| f.package() == package && f.message_type.iter().any(|m| m.name() == message)),
        "{name} not defined by its schema"
    );
}

/// A two-body robot: a trunk box and a leg capsule with a foot frame.
fn small_robot() -> RobotModel {
    RobotModel {
        bodies: vec![
            Body {
                name: "trunk".into(),
                parent: None,
            },
            Body {
                name: "leg".into(),
                parent: Some(0),
            },
        ],
        fixed_frames: vec![FixedFrame {
            name: "foot".into(),
            body: 1,
            pose_b: BodyPose {
                pos_m: [0.0, 0.0, -0.2],
                ..BodyPose::IDENTITY
            },
        }],
        parts: vec![
            Part {
                body: 0,
                pose_b: BodyPose::IDENTITY,
                shape: Shape::Box {
                    half_sizes_m: [0.2, 0.1, 0.05],
                },
                rgba: [0.5, 0.5, 0.5, 1.0],
            },
            Part {
                body: 1,
                pose_b: BodyPose::IDENTITY,
                shape: Shape::Capsule {
                    radius_m: 0.02,
                    half_length_m: 0.1,
                },
                rgba: [0.9, 0.5, 0.1, 1.0],
            },
        ],
        ..RobotModel::default()
    }
}

#[test]
fn robot_model_is_drawn_once_and_every_body_gets_a_frame() {
    let path = out_path("mcap_log_robot");
    let target = LogTarget {
        mcap_path: Some(path.clone()),
        live: None,
    };
    let mut logger = RunLogger::open(&target, &metadata(), OPTIONS, small_robot()).unwrap();
    let wrong = logger.log_with_bodies(&frame_at(0), &[BodyPose::IDENTITY]);
    assert!(matches!(
        wrong,
        Err(LogError::InvalidFrame {
            field: "bodies_w",
            ..
        })
    ));
    for k in 0..30 {
        let x = 0.001 * k as f64;
        let trunk = BodyPose {
            pos_m: [x, 0.0, 0.35],
            ..BodyPose::IDENTITY
        };
        let leg = BodyPose {
            pos_m: [x + 0.2, 0.1, 0.35],
            ..BodyPose::IDENTITY
        };
        logger.log_with_bodies(&frame_at(k), &[trunk, leg]).unwrap();
    }
    let stats = logger.finish().unwrap();
    assert_eq!(stats.messages(Topic::Robot), 1);
    let read = read_back(&path);
    let robot: SceneUpdate = decoded_at(&read, Topic::Robot, 0);
    assert_eq!(robot.entities.len(), 2);
    assert!(robot
        .entities
        .iter()
        .all(|e| e.frame_locked && e.lifetime.is_none()));
    assert_eq!(robot.entities[0].frame_id, "trunk");
    assert_eq!(robot.entities[0].cubes.len(), 1);
    // A capsule: a cylinder and two end spheres.
    assert_eq!(robot.entities[1].cylinders.len(), 1);
    assert_eq!(robot.entities[1].spheres.len(), 2);
    let tf: FrameTransforms = decoded_at(&read, Topic::Tf, 40_000_000);
    let pairs: Vec<(&str, &str)> = tf
        .transforms
        .iter()
        .map(|t| (t.parent_frame_id.as_str(), t.child_frame_id.as_str()))
        .collect();
    assert_eq!(
        pairs,
        [("world", "trunk"), ("trunk", "leg"), ("leg", "foot")]
    );
    let leg = tf.transforms[1].translation.unwrap();
    assert!(
        (leg.x - 0.2).abs() < 1e-7 && (leg.y - 0.1).abs() < 1e-7,
        "{leg:?}"
    );
    assert!((tf.transforms[0].translation.unwrap().x - 0.02).abs() < 1e-7);
}

#[test]
fn dropped_logger_leaves_a_complete_file() {
    let (path, logger) = write_run("mcap_log_dropped", 37, OPTIONS);
    drop(logger);
    let read = read_back(&path);
    // Frames 0..37: scalar at even frames (19), scene at 0, 10, 20, 30 (4), MPC at 0, 5, .., 35.
    assert_counts(
        &read,
        &[
            (Topic::JointStates, 19),
            (Topic::Robot, 1),
            (Topic::Scene, 4),
            (Topic::Tf, 4),
            (Topic::Mpc, 8),
        ],
    );
    assert!(read.metadata.contains_key("scenario"));
}

#[test]
fn panic_during_a_run_leaves_a_complete_file() {
    let path = out_path("mcap_log_panic");
    let result = std::panic::catch_unwind(|| {
        let mut logger = RunLogger::create_with_options(&path, &metadata(), OPTIONS).unwrap();
        for k in 0..25 {
            logger.log(&frame_at(k)).unwrap();
        }
        panic!("simulated failure mid-run");
    });
    assert!(result.is_err());
    let read = read_back(&path);
    assert_counts(
        &read,
        &[(Topic::Base, 13), (Topic::Scene, 3), (Topic::Mpc, 5)],
    );
}

#[test]
fn non_finite_frames_are_written_as_null_and_stay_readable() {
    let path = out_path("mcap_log_nan");
    let mut logger = RunLogger::create_with_options(&path, &metadata(), OPTIONS).unwrap();
    logger.log(&frame_at(0)).unwrap();
    for k in 1..20 {
        let mut frame = frame_at(k);
        frame.base_pos_w_m = [f64::NAN; 3];
        frame.base_quat_wxyz = [f64::NAN; 4];
        frame.base_rpy_rad = [f64::NAN; 3];
        frame.joint_q_rad = [f64::NAN; 12];
        frame.joint_tau_nm = [f64::INFINITY; 12];
        frame.hook_force_w_n = [f64::NEG_INFINITY, 0.0, f64::NAN];
        frame.zmp_w_m = Some([f64::NAN, f64::NAN]);
        frame.zmp_margin_m = Some(f64::NAN);
        frame.mpc_solve_time_us = f64::NAN;
        logger.log(&frame).unwrap();
    }
    let stats = logger.finish().unwrap();
    assert_eq!(stats.messages(Topic::JointStates), 10);

    let read = read_back(&path);
    assert_counts(
        &read,
        &[(Topic::JointStates, 10), (Topic::Scene, 2), (Topic::Mpc, 4)],
    );
    // The project schemas admit null numbers.
    assert_messages_match_schemas(&read);
    let joints: JointStates = decoded_at(&read, Topic::JointStates, 4_000_000);
    assert!(joints.joints[0].position.unwrap().is_nan());
    assert_eq!(joints.joints[11].effort, Some(f64::INFINITY));
    assert_eq!(
        joints.joints[0].velocity,
        Some(frame_at(2).joint_dq_radps[0])
    );
    let base = message_at(&read, Topic::Base, 4_000_000);
    assert!(base["base_rpy_rad"][1].is_null());
    let zmp = message_at(&read, Topic::Zmp, 4_000_000);
    assert!(zmp["zmp_w_m"][0].is_null());
    assert!(zmp["zmp_margin_m"].is_null());
    let ee = message_at(&read, Topic::HookForce, 4_000_000);
    assert!(ee["hook_force_w_n"][0].is_null());
    assert!(ee["hook_force_xy_n"].is_null());
    let scene: SceneUpdate = decoded_at(&read, Topic::Scene, 20_000_000);
    // Non-finite force: only the estimated force gets an arrow; a NaN ZMP is written as NaN.
    assert_eq!(scene.entities[3].arrows.len(), 1);
    let zmp = scene.entities[2].spheres[0].pose.unwrap().position.unwrap();
    assert!(zmp.x.is_nan());
    assert!(message_at(&read, Topic::Mpc, 10_000_000)["mpc_solve_time_us"].is_null());
}

#[test]
fn invalid_frames_are_rejected_and_not_counted() {
    let path = out_path("mcap_log_invalid_frame");
    let mut logger = RunLogger::create(&path, &metadata()).unwrap();
    for bad_time in [f64::NAN, -0.002, f64::INFINITY] {
        let frame = StepRecord {
            time_s: bad_time,
            ..StepRecord::default()
        };
        match logger.log(&frame) {
            Err(LogError::InvalidFrame { field, .. }) => assert_eq!(field, "time_s"),
            other => panic!("time {bad_time}: expected InvalidFrame, got {other:?}"),
        }
    }
    let frame = StepRecord {
        support_polygon_w_m: SupportPolygon {
            count: 5,
            ..SupportPolygon::default()
        },
        ..StepRecord::default()
    };
    let error = logger.log(&frame).unwrap_err();
    assert_eq!(
        error.to_string(),
        "run log frame field `support_polygon_w_m.count` = 5 is out of range (allowed: 0..=4)"
    );
    assert_eq!(logger.frames(), 0);
    logger.log(&frame_at(0)).unwrap();
    assert_eq!(logger.frames(), 1);
    assert_eq!(logger.finish().unwrap().messages(Topic::JointStates), 1);
}

#[test]
fn default_rates_at_500_hz_are_100_hz_scalar_and_50_hz_scene() {
    let path = out_path("mcap_log_default_rates");
    let mut logger = RunLogger::create(&path, &metadata()).unwrap();
    for k in 0..500 {
        logger.log(&frame_at(k)).unwrap();
    }
    let stats = logger.finish().unwrap();
    assert_eq!(stats.messages(Topic::Base), 100);
    assert_eq!(stats.messages(Topic::Contacts), 100);
    assert_eq!(stats.messages(Topic::Tf), 50);
    assert_eq!(stats.messages(Topic::Scene), 50);
    assert_eq!(stats.messages(Topic::Mpc), 100);
    assert_counts(&read_back(&path), &[(Topic::Zmp, 100), (Topic::Scene, 50)]);
}

#[test]
fn zero_decimation_is_rejected_before_the_file_is_created() {
    let path = out_path("mcap_log_bad_options");
    let _ = std::fs::remove_file(&path);
    let options = LogOptions {
        scalar_every_n: 0,
        ..LogOptions::default()
    };
    let error = RunLogger::create_with_options(&path, &metadata(), options).unwrap_err();
    assert!(matches!(
        error,
        LogError::InvalidOption {
            field: "scalar_every_n",
            ..
        }
    ));
    assert!(!path.exists());
}

#[test]
fn uncompressed_log_reads_back_the_same() {
    let options = LogOptions {
        compress: false,
        ..OPTIONS
    };
    let (path, logger) = write_run("mcap_log_uncompressed", 100, options);
    logger.finish().unwrap();
    let read = read_back(&path);
    assert_counts(&read, &EXPECTED_100);
    assert!(!read.summary.chunk_indexes.is_empty());
    for chunk in &read.summary.chunk_indexes {
        assert_eq!(chunk.compression, "");
    }
    let joints: JointStates = decoded_at(&read, Topic::JointStates, 84_000_000);
    assert_eq!(joints.joints[4].position, Some(frame_at(42).joint_q_rad[4]));
}

/// Size and write time of a 60 s run at 500 Hz for several decimations (prints a table; run
/// with `cargo test -p pacc-runner --release --test mcap_log -- --ignored --nocapture`).
#[test]
#[ignore = "measurement, prints file sizes"]
fn measure_size_of_a_60_s_run() {
    let n_frames = 30_000;
    println!("scalar_every_n scene_every_n compress  size_MB  write_s");
    for (scalar_every_n, scene_every_n, compress) in [
        (1, 1, true),
        (1, 10, true),
        (2, 10, true),
        (2, 10, false),
        (5, 10, true),
        (1, 25, true),
    ] {
        let options = LogOptions {
            scalar_every_n,
            scene_every_n,
            compress,
        };
        let start = std::time::Instant::now();
        let (_, logger) = write_run("mcap_log_size", n_frames, options);
        let stats = logger.finish().unwrap();
        let seconds = start.elapsed().as_secs_f64();
        println!(
            "{scalar_every_n:>14} {scene_every_n:>13} {compress:>8} {:>8.2} {seconds:>8.2}",
            stats.file_size_bytes as f64 / 1e6
        );
    }
}
