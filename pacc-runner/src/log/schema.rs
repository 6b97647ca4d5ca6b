//! JSON Schemas of the channels.
//!
//! The two Foxglove schemas (`foxglove.FrameTransforms`, `foxglove.SceneUpdate`) follow the
//! field definitions documented for Foxglove's well-known message schemas, so that Foxglove's
//! 3D panel renders the log. The project schemas (`pacc.*`) describe the time series; numbers are
//! nullable because non-finite values (a diverging run) are written as `null`.

use serde_json::{json, Map, Value};

use super::channel::Topic;

/// The JSON Schema of a channel, as a JSON value.
pub fn schema(topic: Topic) -> Value {
    match topic {
        Topic::Tf => foxglove::frame_transforms(),
        Topic::Scene => foxglove::scene_update(),
        Topic::Base => project::base(),
        Topic::Joints => project::joints(),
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

fn array_of(items: Value, description: &str) -> Value {
    json!({ "type": "array", "items": items, "description": description })
}

fn typed(kind: &str, description: &str) -> Value {
    json!({ "type": kind, "description": description })
}

/// Foxglove's well-known schemas (only the parts this log uses, complete for those types).
mod foxglove {
    use super::*;

    fn time(description: &str) -> Value {
        json!({
            "type": "object",
            "title": "time",
            "description": description,
            "properties": {
                "sec": { "type": "integer", "minimum": 0 },
                "nsec": { "type": "integer", "minimum": 0, "maximum": 999_999_999 },
            },
        })
    }

    fn duration(description: &str) -> Value {
        json!({
            "type": "object",
            "title": "duration",
            "description": description,
            "properties": {
                "sec": { "type": "integer" },
                "nsec": { "type": "integer", "minimum": 0, "maximum": 999_999_999 },
            },
        })
    }

    fn xyz(title: &str, description: &str) -> Value {
        object(
            title,
            description,
            json!({
                "x": typed("number", "x coordinate"),
                "y": typed("number", "y coordinate"),
                "z": typed("number", "z coordinate"),
            }),
        )
    }

    fn vector3(description: &str) -> Value {
        xyz("foxglove.Vector3", description)
    }

    fn point3(description: &str) -> Value {
        xyz("foxglove.Point3", description)
    }

    fn quaternion(description: &str) -> Value {
        object(
            "foxglove.Quaternion",
            description,
            json!({
                "x": typed("number", "x value"),
                "y": typed("number", "y value"),
                "z": typed("number", "z value"),
                "w": typed("number", "w value"),
            }),
        )
    }

    fn pose(description: &str) -> Value {
        object(
            "foxglove.Pose",
            description,
            json!({
                "position": vector3("Position in 3D space"),
                "orientation": quaternion("Orientation in 3D space"),
            }),
        )
    }

    fn color(description: &str) -> Value {
        object(
            "foxglove.Color",
            description,
            json!({
                "r": typed("number", "Red value between 0 and 1"),
                "g": typed("number", "Green value between 0 and 1"),
                "b": typed("number", "Blue value between 0 and 1"),
                "a": typed("number", "Alpha value between 0 and 1"),
            }),
        )
    }

    fn enumeration(title: &str, description: &str, values: &[(&str, u32, &str)]) -> Value {
        let one_of: Vec<Value> = values
            .iter()
            .map(
                |(name, value, text)| json!({ "title": name, "const": value, "description": text }),
            )
            .collect();
        json!({ "title": title, "description": description, "oneOf": one_of })
    }

    fn index_array(description: &str) -> Value {
        array_of(json!({ "type": "integer", "minimum": 0 }), description)
    }

    fn key_value_pair() -> Value {
        object(
            "foxglove.KeyValuePair",
            "A key with its associated value",
            json!({
                "key": typed("string", "Key"),
                "value": typed("string", "Value"),
            }),
        )
    }

    fn arrow() -> Value {
        object(
            "foxglove.ArrowPrimitive",
            "A primitive representing an arrow",
            json!({
                "pose": pose("Position of the arrow's tail and orientation of the arrow; identity points along +x"),
                "shaft_length": typed("number", "Length of the arrow shaft"),
                "shaft_diameter": typed("number", "Diameter of the arrow shaft"),
                "head_length": typed("number", "Length of the arrow head"),
                "head_diameter": typed("number", "Diameter of the arrow head"),
                "color": color("Color of the arrow"),
            }),
        )
    }

    fn sized(title: &str, description: &str, size_description: &str) -> Value {
        object(
            title,
            description,
            json!({
                "pose": pose("Position of the centre and orientation"),
                "size": vector3(size_description),
                "color": color("Color"),
            }),
        )
    }

    fn cylinder() -> Value {
        object(
            "foxglove.CylinderPrimitive",
            "A primitive representing a cylinder, elliptic cylinder, or truncated cone",
            json!({
                "pose": pose("Position of the centre and orientation; the flat faces are perpendicular to z"),
                "size": vector3("Size of the cylinder's bounding box"),
                "bottom_scale": typed("number", "0-1, ratio of the bottom face diameter (min z) to the bounding box"),
                "top_scale": typed("number", "0-1, ratio of the top face diameter (max z) to the bounding box"),
                "color": color("Color of the cylinder"),
            }),
        )
    }

    fn line() -> Value {
        object(
            "foxglove.LinePrimitive",
            "A primitive representing a series of points connected by lines",
            json!({
                "type": enumeration(
                    "foxglove.LineType",
                    "Drawing primitive to use for lines",
                    &[
                        ("LINE_STRIP", 0, "Connected line segments: 0-1, 1-2, ..., (n-1)-n"),
                        ("LINE_LOOP", 1, "Closed polygon: 0-1, 1-2, ..., (n-1)-n, n-0"),
                        ("LINE_LIST", 2, "Individual line segments: 0-1, 2-3, 4-5, ..."),
                    ],
                ),
                "pose": pose("Origin of lines relative to reference frame"),
                "thickness": typed("number", "Line thickness"),
                "scale_invariant": typed("boolean", "Whether thickness is in screen pixels (true) or world units (false)"),
                "points": array_of(point3("A point in 3D space"), "Points along the line"),
                "color": color("Solid color for the whole line"),
                "colors": array_of(color("A color in RGBA format"), "Per-point colors"),
                "indices": index_array("Indices into points and colors"),
            }),
        )
    }

    fn triangles() -> Value {
        object(
            "foxglove.TriangleListPrimitive",
            "A primitive representing a set of triangles or a surface tiled by triangles",
            json!({
                "pose": pose("Origin of triangles relative to reference frame"),
                "points": array_of(point3("A point in 3D space"), "Vertices, as a list of triples"),
                "color": color("Solid color for the whole shape"),
                "colors": array_of(color("A color in RGBA format"), "Per-vertex colors"),
                "indices": index_array("Indices into points and colors"),
            }),
        )
    }

    fn text() -> Value {
        object(
            "foxglove.TextPrimitive",
            "A primitive representing a text label",
            json!({
                "pose": pose("Position of the centre of the text box and orientation of the text"),
                "billboard": typed("boolean", "Whether the text always faces the camera"),
                "font_size": typed("number", "Font size (height of one line of text)"),
                "scale_invariant": typed("boolean", "Whether font_size is in screen pixels (true) or world units (false)"),
                "color": color("Color of the text"),
                "text": typed("string", "Text"),
            }),
        )
    }

    fn model() -> Value {
        object(
            "foxglove.ModelPrimitive",
            "A primitive representing a 3D model file loaded from an external URL or embedded data",
            json!({
                "pose": pose("Origin of model relative to reference frame"),
                "scale": vector3("Scale factor to apply to the model along each axis"),
                "color": color("Solid color to use for the whole model if override_color is true"),
                "override_color": typed("boolean", "Whether to use the color instead of the model's own"),
                "url": typed("string", "URL pointing to model file"),
                "media_type": typed("string", "MIME type of the model data"),
                "data": { "type": "string", "contentEncoding": "base64", "description": "Embedded model data" },
            }),
        )
    }

    fn scene_entity_deletion() -> Value {
        object(
            "foxglove.SceneEntityDeletion",
            "Command to remove previously published entities",
            json!({
                "timestamp": time("Only matching entities earlier than this timestamp are deleted"),
                "type": enumeration(
                    "foxglove.SceneEntityDeletionType",
                    "Type of deletion action to perform",
                    &[
                        ("MATCHING_ID", 0, "Delete the existing entity on the same topic that has the provided id"),
                        ("ALL", 1, "Delete all existing entities on the same topic"),
                    ],
                ),
                "id": typed("string", "Identifier which must match if type is MATCHING_ID"),
            }),
        )
    }

    fn scene_entity() -> Value {
        object(
            "foxglove.SceneEntity",
            "A visual element in a 3D scene, made of primitives sharing one frame of reference",
            json!({
                "timestamp": time("Timestamp of the entity"),
                "frame_id": typed("string", "Frame of reference"),
                "id": typed("string", "Identifier; replaces any prior entity on the same topic with the same id"),
                "lifetime": duration("Time after timestamp after which the entity is removed; zero keeps it until replaced"),
                "frame_locked": typed("boolean", "Whether the entity follows frame_id as it moves relative to the fixed frame"),
                "metadata": array_of(key_value_pair(), "Additional user-provided metadata"),
                "arrows": array_of(arrow(), "Arrow primitives"),
                "cubes": array_of(
                    sized("foxglove.CubePrimitive", "A primitive representing a cube or rectangular prism", "Size of the cube along each axis"),
                    "Cube primitives",
                ),
                "spheres": array_of(
                    sized("foxglove.SpherePrimitive", "A primitive representing a sphere or ellipsoid", "Size (diameter) of the sphere along each axis"),
                    "Sphere primitives",
                ),
                "cylinders": array_of(cylinder(), "Cylinder primitives"),
                "lines": array_of(line(), "Line primitives"),
                "triangles": array_of(triangles(), "Triangle list primitives"),
                "texts": array_of(text(), "Text primitives"),
                "models": array_of(model(), "Model primitives"),
            }),
        )
    }

    pub fn scene_update() -> Value {
        object(
            "foxglove.SceneUpdate",
            "An update to the entities displayed in a 3D scene",
            json!({
                "deletions": array_of(scene_entity_deletion(), "Scene entities to delete"),
                "entities": array_of(scene_entity(), "Scene entities to add or replace"),
            }),
        )
    }

    pub fn frame_transforms() -> Value {
        let transform = object(
            "foxglove.FrameTransform",
            "A transform between two reference frames in 3D space",
            json!({
                "timestamp": time("Timestamp of transform"),
                "parent_frame_id": typed("string", "Name of the parent frame"),
                "child_frame_id": typed("string", "Name of the child frame"),
                "translation": vector3("Translation component of the transform"),
                "rotation": quaternion("Rotation component of the transform"),
            }),
        );
        object(
            "foxglove.FrameTransforms",
            "An array of FrameTransform messages",
            json!({ "transforms": array_of(transform, "Array of transforms") }),
        )
    }
}

/// Schemas of the project's time-series channels.
mod project {
    use super::*;

    const LEGS: &str = "legs FL, FR, RL, RR";
    const JOINTS: &str = "FL, FR, RL, RR x hip, thigh, calf";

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

    pub fn joints() -> Value {
        record(
            "pacc.Joints",
            "Leg joint states and torques",
            &[
                (
                    "joint_q_rad",
                    numbers(12, &format!("Joint positions (rad), {JOINTS}")),
                ),
                (
                    "joint_dq_radps",
                    numbers(12, &format!("Joint velocities (rad/s), {JOINTS}")),
                ),
                (
                    "joint_tau_nm",
                    numbers(12, &format!("Joint torques (N m), {JOINTS}")),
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

    #[test]
    fn titles_are_the_schema_names() {
        for topic in Topic::ALL {
            assert_eq!(schema(topic)["title"], topic.schema_name(), "{topic:?}");
        }
    }

    #[test]
    fn scene_entity_lists_every_primitive_kind() {
        let entity = &schema(Topic::Scene)["properties"]["entities"]["items"]["properties"];
        for key in [
            "timestamp",
            "frame_id",
            "id",
            "lifetime",
            "frame_locked",
            "metadata",
            "arrows",
            "cubes",
            "spheres",
            "cylinders",
            "lines",
            "triangles",
            "texts",
            "models",
        ] {
            assert!(entity.get(key).is_some(), "SceneEntity.{key} missing");
        }
    }

    #[test]
    fn project_schemas_require_time() {
        for topic in &Topic::ALL[2..] {
            let required = schema(*topic)["required"].as_array().unwrap().clone();
            assert!(required.contains(&Value::from("time_s")), "{topic:?}");
        }
    }
}
