//! The shipped Foxglove layout (`assets/foxglove_layout.json`) refers only to channels and
//! fields that the run log has: every plotted path names a JSON channel and a field path its
//! schema lists, every panel of the layout tree is configured, the 3D view follows a frame
//! the log publishes.

use pacc_sim::log::{json_schema, Encoding, Topic, TRUNK_FRAME};
use serde_json::Value;

fn layout() -> Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../assets/foxglove_layout.json"
    );
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).expect("the layout is JSON")
}

/// The schema of `field` (`a.b[2].c`) under `schema`, following objects and arrays.
fn field_schema<'a>(schema: &'a Value, field: &str) -> Option<&'a Value> {
    let mut current = schema;
    for part in field.split('.') {
        let (name, indices) = part.split_once('[').map_or((part, ""), |(n, i)| (n, i));
        current = current.get("properties")?.get(name)?;
        for _ in indices.matches(']') {
            current = current.get("items")?;
        }
    }
    Some(current)
}

/// Panel ids of a layout tree.
fn leaves(node: &Value, out: &mut Vec<String>) {
    match node {
        Value::String(id) => out.push(id.clone()),
        Value::Object(split) => {
            leaves(&split["first"], out);
            leaves(&split["second"], out);
        }
        other => panic!("unexpected layout node {other}"),
    }
}

#[test]
fn plotted_paths_exist_in_the_log_schemas() {
    let layout = layout();
    let configs = layout["configById"].as_object().unwrap();
    let mut plotted = 0;
    for (id, config) in configs {
        let Some(paths) = config.get("paths") else {
            continue;
        };
        for path in paths.as_array().unwrap() {
            let value = path["value"].as_str().unwrap();
            let (topic_name, field) = value.split_once('.').unwrap();
            let topic = Topic::ALL
                .into_iter()
                .find(|t| t.name() == topic_name)
                .unwrap_or_else(|| panic!("{id}: {topic_name} is not a channel of the log"));
            assert_eq!(topic.encoding(), Encoding::Json, "{id}: {value}");
            let schema = json_schema(topic);
            let leaf = field_schema(&schema, field).unwrap_or_else(|| {
                panic!("{id}: {value}: no such field in {}", topic.schema_name())
            });
            let kind = leaf["type"].to_string();
            assert!(
                kind.contains("number"),
                "{id}: {value} is not a number ({kind})"
            );
            plotted += 1;
        }
    }
    assert!(plotted >= 8, "{plotted} plotted paths");
}

#[test]
fn every_panel_is_configured_and_the_3d_view_follows_the_trunk() {
    let layout = layout();
    let mut ids = Vec::new();
    leaves(&layout["layout"], &mut ids);
    let configs = layout["configById"].as_object().unwrap();
    for id in &ids {
        assert!(configs.contains_key(id), "{id} has no configuration");
    }
    assert_eq!(ids.len(), configs.len());
    let three_d = ids
        .iter()
        .find(|id| id.starts_with("3D!"))
        .expect("a 3D panel");
    let config = &configs[three_d];
    assert_eq!(config["followTf"], TRUNK_FRAME);
    for topic in [Topic::Robot, Topic::Scene] {
        assert_eq!(
            config["topics"][topic.name()]["visible"],
            true,
            "{}",
            topic.name()
        );
    }
    // Plots of margin, arm joints, forces, MPC timing and disturbance events.
    for needle in [
        "/zmp.zmp_margin_m",
        "/arm.arm_q_rad",
        "/hook_force.",
        "/mpc.mpc_solve_time_us",
        "/disturbance.push_force_w_n",
    ] {
        assert!(
            layout.to_string().contains(needle),
            "no plot of {needle} in the layout"
        );
    }
}

/// The 3D panel's options sit where Foxglove's 3D panel reads them (its `RendererConfig`):
/// the known top-level keys only; `transforms` a map from `frame:<id>` to per-frame settings;
/// the frame-axis options under `scene.transforms`, with their documented names (`axisScale`,
/// not `axisSize`). An option at the wrong place is silently ignored by Foxglove.
#[test]
fn the_3d_panel_options_are_where_foxglove_reads_them() {
    const TOP: [&str; 10] = [
        "cameraState",
        "followMode",
        "followTf",
        "scene",
        "transforms",
        "topics",
        "layers",
        "publish",
        "imageMode",
        "followOffset",
    ];
    const SCENE: [&str; 8] = [
        "enableStats",
        "backgroundColor",
        "labelScaleFactor",
        "ignoreColladaUpAxis",
        "meshUpAxis",
        "transforms",
        "syncCamera",
        "topicsVisible",
    ];
    const SCENE_TRANSFORMS: [&str; 7] = [
        "editable",
        "showLabel",
        "labelSize",
        "axisScale",
        "lineWidth",
        "lineColor",
        "enablePreloading",
    ];
    let layout = layout();
    let configs = layout["configById"].as_object().unwrap();
    let (id, config) = configs
        .iter()
        .find(|(id, _)| id.starts_with("3D!"))
        .expect("a 3D panel");
    let keys = |v: &Value| -> Vec<String> { v.as_object().unwrap().keys().cloned().collect() };
    for key in keys(config) {
        assert!(TOP.contains(&key.as_str()), "{id}: unknown option {key}");
    }
    for key in keys(&config["scene"]) {
        assert!(
            SCENE.contains(&key.as_str()),
            "{id}: unknown scene option {key}"
        );
    }
    let frame_axes = &config["scene"]["transforms"];
    for key in keys(frame_axes) {
        assert!(
            SCENE_TRANSFORMS.contains(&key.as_str()),
            "{id}: unknown scene.transforms option {key}"
        );
    }
    assert!(frame_axes["axisScale"].as_f64().is_some_and(|s| s > 0.0));
    for (frame, settings) in config["transforms"].as_object().unwrap() {
        assert!(
            frame.starts_with("frame:"),
            "{id}: transforms.{frame} is not a frame"
        );
        assert!(settings.is_object(), "{id}: transforms.{frame}");
    }
}
