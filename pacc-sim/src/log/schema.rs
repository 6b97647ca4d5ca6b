//! Schemas of the channels.
//!
//! The 3D-view channels use the protobuf schemas (`FileDescriptorSet`s) of Foxglove's
//! well-known types as the `foxglove` crate ships them: nothing of them is written here. The
//! project schemas (`pacc.*`) are JSON Schemas of the time series; numbers are nullable because
//! non-finite values (a diverging run) are written as `null`.

use std::borrow::Cow;

use foxglove::messages::{FrameTransforms, JointStates, SceneUpdate};
use foxglove::{Encode, Schema};
use serde_json::{json, Map, Value};

use super::channel::Topic;

/// The schema of a channel, as written to the file and advertised to live-view clients.
pub fn channel_schema(topic: Topic) -> Schema {
    let well_known = match topic {
        Topic::Tf => FrameTransforms::get_schema(),
        Topic::Robot | Topic::Scene => SceneUpdate::get_schema(),
        Topic::JointStates => JointStates::get_schema(),
        _ => None,
    };
    well_known.unwrap_or_else(|| Schema {
        name: topic.schema_name().to_owned(),
        encoding: topic.encoding().schema_encoding().to_owned(),
        data: Cow::Owned(json_schema(topic).to_string().into_bytes()),
    })
}

/// The JSON Schema of a project channel (`Value::Null` for the Foxglove channels).
pub fn json_schema(topic: Topic) -> Value {
    match topic {
        Topic::Tf | Topic::Robot | Topic::Scene | Topic::JointStates => Value::Null,
        Topic::Base => project::base(),
        Topic::Arm => project::arm(),
        Topic::EeForce => project::ee_force(),
        Topic::Zmp => project::zmp(),
        Topic::Contacts => project::contacts(),
        Topic::Mpc => project::mpc(),
    }
}

fn object(title: &str, description: &str, properties: Value) -> Value {
    json!({
        "title": title,
        "description": description,
        "type": "object",
        "properties": properties,
    })
}

fn typed(kind: &str, description: &str) -> Value {
    json!({ "type": kind, "description": description })
}

/// Schemas of the project's time-series channels.
mod project {
    use super::*;

    const LEGS: &str = "legs FL, FR, RL, RR";

    fn number(description: &str) -> Value {
        json!({ "type": ["number", "null"], "description": description })
    }

    fn fixed(len: usize, items: Value, description: &str) -> Value {
        json!({
            "type": "array",
            "items": items,
            "minItems": len,
            "maxItems": len,
            "description": description,
        })
    }

    fn numbers(len: usize, description: &str) -> Value {
        fixed(len, json!({ "type": ["number", "null"] }), description)
    }

    fn nullable(inner: Value) -> Value {
        json!({ "anyOf": [inner, { "type": "null" }] })
    }

    /// An object schema whose listed properties are all required.
    fn record(title: &str, description: &str, properties: &[(&str, Value)]) -> Value {
        let mut props = Map::new();
        props.insert("time_s".into(), typed("number", "Simulation time (s)"));
        for (name, schema) in properties {
            props.insert((*name).into(), schema.clone());
        }
        let required: Vec<Value> = props.keys().map(|k| Value::from(k.as_str())).collect();
        let mut schema = object(title, description, Value::Object(props));
        schema["required"] = Value::Array(required);
        schema
    }

    pub fn base() -> Value {
        record(
            "pacc.Base",
            "Trunk pose and twist and the robot's centre of mass (payload excluded)",
            &[
                ("base_pos_w", numbers(3, "Trunk origin, world frame (m)")),
                (
                    "base_quat_wxyz",
                    numbers(4, "Trunk orientation, world from body, (w, x, y, z)"),
                ),
                (
                    "base_rpy_rad",
                    numbers(
                        3,
                        "Roll, pitch, yaw (rad), Z-Y-X Euler angles of base_quat_wxyz",
                    ),
                ),
                (
                    "base_linvel_w",
                    numbers(3, "Trunk linear velocity, world frame (m/s)"),
                ),
                (
                    "base_angvel_b",
                    numbers(3, "Trunk angular velocity, body frame (rad/s)"),
                ),
                (
                    "com_w",
                    numbers(
                        3,
                        "Robot centre of mass without the payload, world frame (m)",
                    ),
                ),
            ],
        )
    }

    pub fn arm() -> Value {
        record(
            "pacc.Arm",
            "Passive arm joint states, hook and payload positions",
            &[
                (
                    "arm_q_rad",
                    numbers(3, "Arm joint positions (rad): joint 1 (yaw), 2, 3 (pitch)"),
                ),
                ("arm_dq_radps", numbers(3, "Arm joint velocities (rad/s)")),
                ("hook_pos_w", numbers(3, "Hook position, world frame (m)")),
                (
                    "payload_pos_w",
                    numbers(3, "Payload centre of mass, world frame (m)"),
                ),
            ],
        )
    }

    pub fn ee_force() -> Value {
        record(
            "pacc.EeForce",
            "Force on the robot at the hook: controller estimate and simulator ground truth",
            &[
                (
                    "ee_force_est_w",
                    numbers(3, "Estimated force, world frame (N)"),
                ),
                ("ee_force_true_w", numbers(3, "True force, world frame (N)")),
                (
                    "ee_force_est_xy_n",
                    number("Horizontal magnitude of the estimate (N)"),
                ),
                (
                    "ee_force_true_xy_n",
                    number("Horizontal magnitude of the true force (N)"),
                ),
            ],
        )
    }

    pub fn zmp() -> Value {
        let point2 = fixed(2, json!({ "type": ["number", "null"] }), "Ground point (m)");
        record(
            "pacc.Zmp",
            "ZMP (ground truth and controller estimate), ZMP margin and support polygon",
            &[
                (
                    "zmp_w",
                    nullable(numbers(
                        2,
                        "ZMP from the simulator's ground truth, world frame (m)",
                    )),
                ),
                (
                    "zmp_est_w",
                    nullable(numbers(
                        2,
                        "ZMP from the controller's estimates, world frame (m)",
                    )),
                ),
                (
                    "zmp_margin_m",
                    number("Signed distance from zmp_w to the support boundary (m), > 0 inside"),
                ),
                (
                    "support_kind",
                    json!({ "enum": ["none", "point", "line", "polygon"], "description": "Shape of the support region" }),
                ),
                (
                    "support_polygon_w",
                    json!({
                        "type": "array",
                        "items": point2,
                        "maxItems": 4,
                        "description": "Support polygon vertices on the ground, world frame (m)",
                    }),
                ),
            ],
        )
    }

    pub fn contacts() -> Value {
        let flags = |description: &str| fixed(4, json!({ "type": "boolean" }), description);
        let vectors = |description: &str| fixed(4, numbers(3, "(x, y, z)"), description);
        record(
            "pacc.Contacts",
            "Foot contacts, foot positions and ground reaction forces",
            &[
                (
                    "contact_true",
                    flags(&format!("Feet in contact in the simulator, {LEGS}")),
                ),
                (
                    "contact_planned",
                    flags(&format!("Feet planned in stance, {LEGS}")),
                ),
                (
                    "feet_pos_w",
                    vectors(&format!("Foot centres, world frame (m), {LEGS}")),
                ),
                (
                    "grf_true_w",
                    vectors(&format!(
                        "Ground reaction forces in the simulator, world frame (N), {LEGS}"
                    )),
                ),
                (
                    "grf_mpc_w",
                    vectors(&format!(
                        "Ground reaction forces from the MPC, world frame (N), {LEGS}"
                    )),
                ),
            ],
        )
    }

    pub fn mpc() -> Value {
        record(
            "pacc.Mpc",
            "Statistics of one MPC solve",
            &[
                ("solve_time_us", number("Wall-clock solve time (us)")),
                (
                    "iterations",
                    json!({ "type": "integer", "minimum": 0, "description": "Solver iterations" }),
                ),
                ("status", typed("string", "Solver status")),
                (
                    "failures_total",
                    json!({ "type": "integer", "minimum": 0, "description": "Failed solves since the start of the run" }),
                ),
            ],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::log::channel::Encoding;

    #[test]
    fn schema_names_and_encodings_match_the_topics() {
        for topic in Topic::ALL {
            let schema = channel_schema(topic);
            assert_eq!(schema.name, topic.schema_name(), "{topic:?}");
            assert_eq!(
                schema.encoding,
                topic.encoding().schema_encoding(),
                "{topic:?}"
            );
            assert!(!schema.data.is_empty(), "{topic:?}");
            if topic.encoding() == Encoding::Json {
                assert_eq!(
                    json_schema(topic)["title"],
                    topic.schema_name(),
                    "{topic:?}"
                );
            }
        }
    }

    #[test]
    fn project_schemas_require_time() {
        for topic in Topic::ALL {
            if topic.encoding() == Encoding::Json {
                let required = json_schema(topic)["required"].as_array().unwrap().clone();
                assert!(required.contains(&Value::from("time_s")), "{topic:?}");
            }
        }
    }
}
