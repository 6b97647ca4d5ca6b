//! A run log read back for drawing: the robot's shapes (`/robot`), its frames over time
//! (`/tf`), the ZMP, its margin and the support polygon (`/zmp`), the hook force
//! (`/hook_force`) and the hook's position (`/arm`).
//!
//! Samples are held: the value drawn at time t is the last one logged at or before t.

use super::RenderError;
use foxglove::messages::{Color, FrameTransforms, Pose, SceneUpdate};
use pacc_sim::log::{compose, BodyPose, TRUNK_FRAME, WORLD_FRAME};
use pacc_sim::output::read::{read_capped, Links};
use prost::Message as _;
use serde::Deserialize;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Largest log read (bytes): an hour-long run is a few hundred megabytes.
const MAX_LOG_BYTES: u64 = 4 << 30;

/// Channels the drawing needs, with what each gives.
pub const NEEDED_CHANNELS: [(&str, &str); 5] = [
    ("/robot", "the robot's shapes"),
    ("/tf", "the bodies' poses"),
    ("/zmp", "the ZMP, its margin and the support polygon"),
    ("/hook_force", "the hook force"),
    ("/arm", "the hook's position"),
];

/// A drawn part of the robot: its surface sampled as points, in its own frame.
#[derive(Debug, Clone)]
pub struct Solid {
    /// Index of the frame it is attached to in [`RunLog::frames`].
    pub frame: usize,
    /// Pose in that frame.
    pub pose_f: BodyPose,
    /// Points on its surface in its own frame (m): the convex hull of their projection is its
    /// silhouette.
    pub points_m: Vec<[f64; 3]>,
    /// Colour: red, green, blue.
    pub rgb: [u8; 3],
}

/// One `/tf` message: the pose of every frame in its parent frame, by frame index.
#[derive(Debug, Clone)]
struct TfSample {
    time_s: f64,
    local: Vec<Option<BodyPose>>,
}

/// One `/zmp` message.
#[derive(Debug, Clone, PartialEq)]
pub struct ZmpSample {
    /// Log time (s).
    pub time_s: f64,
    /// ZMP on the ground, world frame (m); `None` when undefined.
    pub zmp_w_m: Option<[f64; 2]>,
    /// Signed distance of the ZMP to the support boundary (m), > 0 inside; `None` when the
    /// support is not a polygon.
    pub zmp_margin_m: Option<f64>,
    /// Support polygon vertices on the ground, world frame (m).
    pub support_polygon_w_m: Vec<[f64; 2]>,
}

/// Hook position and the force on the robot at the hook at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HookSample {
    /// Log time (s).
    pub time_s: f64,
    /// Hook position, world frame (m) (NaN before the first `/arm` message).
    pub hook_pos_w_m: [f64; 3],
    /// Force on the robot at the hook in the simulator, world frame (N).
    pub hook_force_w_n: [f64; 3],
}

/// What the drawing reads of a run log.
#[derive(Debug, Clone)]
pub struct RunLog {
    /// The file read.
    pub path: PathBuf,
    /// Run name (the `scenario` metadata record's `name`, else the folder's name).
    pub name: String,
    /// One line about the run from its scenario: gait, payload, arm preset.
    pub description: String,
    /// Frame ids of `/tf`.
    pub frames: Vec<String>,
    /// Parent of each frame (index into `frames`); `None` for a child of the world.
    parents: Vec<Option<usize>>,
    /// Index of the trunk frame (the camera follows it).
    trunk: Option<usize>,
    /// The robot's parts.
    pub solids: Vec<Solid>,
    tf: Vec<TfSample>,
    zmp: Vec<ZmpSample>,
    arm: Vec<(f64, [f64; 3])>,
    hook_force: Vec<(f64, [f64; 3])>,
    /// Pushes of the run's events on the trunk (`/disturbance`, in runs with events).
    push_force: Vec<(f64, [f64; 3])>,
    /// First and last log time of `/tf` (s): the times the robot can be drawn at.
    pub range_s: (f64, f64),
}

#[derive(Deserialize)]
struct ZmpMsg {
    time_s: f64,
    zmp_w_m: Option<[Option<f64>; 2]>,
    zmp_margin_m: Option<f64>,
    support_polygon_w_m: Vec<[Option<f64>; 2]>,
}

#[derive(Deserialize)]
struct ArmMsg {
    time_s: f64,
    hook_pos_w_m: [Option<f64>; 3],
}

#[derive(Deserialize)]
struct DisturbanceMsg {
    time_s: f64,
    push_force_w_n: [Option<f64>; 3],
}

#[derive(Deserialize)]
struct HookForceMsg {
    time_s: f64,
    hook_force_w_n: [Option<f64>; 3],
}

/// JSON `null` (the log's non-finite number) as NaN.
fn nan<const N: usize>(v: [Option<f64>; N]) -> [f64; N] {
    v.map(|x| x.unwrap_or(f64::NAN))
}

fn body_pose(p: &Option<Pose>) -> BodyPose {
    let p = p.unwrap_or_default();
    let (t, q) = (
        p.position.unwrap_or_default(),
        p.orientation.unwrap_or_default(),
    );
    BodyPose {
        pos_m: [t.x, t.y, t.z],
        quat_wxyz: [q.w, q.x, q.y, q.z],
    }
}

fn rgb(c: &Option<Color>) -> [u8; 3] {
    let c = c.unwrap_or_default();
    [c.r, c.g, c.b].map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)
}

fn alpha(c: &Option<Color>) -> f64 {
    c.map_or(1.0, |c| c.a)
}

/// Points on a box of these full sizes: its 8 corners.
fn box_points(size: [f64; 3]) -> Vec<[f64; 3]> {
    let mut out = Vec::with_capacity(8);
    for sx in [-0.5, 0.5] {
        for sy in [-0.5, 0.5] {
            for sz in [-0.5, 0.5] {
                out.push([sx * size[0], sy * size[1], sz * size[2]]);
            }
        }
    }
    out
}

/// Points on the rims of a cylinder along z of these full sizes (diameters x, y, length z).
fn cylinder_points(size: [f64; 3]) -> Vec<[f64; 3]> {
    const N: usize = 16;
    let mut out = Vec::with_capacity(2 * N);
    for z in [-0.5 * size[2], 0.5 * size[2]] {
        for k in 0..N {
            let a = std::f64::consts::TAU * k as f64 / N as f64;
            out.push([0.5 * size[0] * a.cos(), 0.5 * size[1] * a.sin(), z]);
        }
    }
    out
}

/// Points on an ellipsoid of these diameters (a latitude-longitude net).
fn ellipsoid_points(size: [f64; 3]) -> Vec<[f64; 3]> {
    const LAT: usize = 7;
    const LON: usize = 16;
    let mut out = Vec::with_capacity(LAT * LON + 2);
    out.push([0.0, 0.0, 0.5 * size[2]]);
    out.push([0.0, 0.0, -0.5 * size[2]]);
    for i in 1..=LAT {
        let polar = std::f64::consts::PI * i as f64 / (LAT + 1) as f64;
        for k in 0..LON {
            let a = std::f64::consts::TAU * k as f64 / LON as f64;
            out.push([
                0.5 * size[0] * polar.sin() * a.cos(),
                0.5 * size[1] * polar.sin() * a.sin(),
                0.5 * size[2] * polar.cos(),
            ]);
        }
    }
    out
}

/// The last sample at or before `t_s` (the first one before the first sample).
fn held<T>(samples: &[T], t_s: f64, time: impl Fn(&T) -> f64) -> Option<&T> {
    // A nanosecond of slack: frame times are sums of 1/fps steps.
    let i = samples.partition_point(|s| time(s) <= t_s + 1e-9);
    samples.get(i.saturating_sub(1))
}

/// The scenario's gait, payload and arm preset as one line (empty when unreadable).
fn describe(scenario_toml: &str) -> String {
    let Ok(table) = toml::from_str::<toml::Table>(scenario_toml) else {
        return String::new();
    };
    let gait = table.get("gait").and_then(|v| v.as_str()).unwrap_or("?");
    let payload = table
        .get("payload_kg")
        .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)));
    let preset = table
        .get("arm")
        .and_then(|a| a.get("preset"))
        .and_then(|v| v.as_str())
        .unwrap_or("damped");
    let arm = match preset {
        "damped" => "D",
        "underdamped" => "UD",
        other => other,
    };
    let payload = payload.map_or("?".to_string(), |p| format!("{p} kg"));
    format!("{gait}, {payload}, arm {arm}")
}

impl RunLog {
    /// Reads the log of a run: `path` is a run's output folder holding `run.mcap`, or the
    /// `.mcap` file itself.
    ///
    /// Refused ([`RenderError::Refused`]) when the file cannot be read or lacks one of
    /// [`NEEDED_CHANNELS`] (the message names them).
    pub fn read(path: &Path) -> Result<RunLog, RenderError> {
        let file = if path.is_dir() {
            let f = path.join(pacc_sim::output::files::LOG_FILE);
            if !f.exists() {
                return Err(RenderError::Refused(format!(
                    "{}: the folder holds no {} (a run with --no-mcap or output.mcap = false \
                     writes none)",
                    path.display(),
                    pacc_sim::output::files::LOG_FILE
                )));
            }
            f
        } else {
            path.to_path_buf()
        };
        let refused =
            |message: String| RenderError::Refused(format!("{}: {message}", file.display()));
        let bytes = read_capped(&file, MAX_LOG_BYTES, Links::Follow)
            .map_err(|e| RenderError::Refused(e.to_string()))?;
        let mut log = RunLog {
            name: String::new(),
            description: String::new(),
            path: file.clone(),
            frames: Vec::new(),
            parents: Vec::new(),
            trunk: None,
            solids: Vec::new(),
            tf: Vec::new(),
            zmp: Vec::new(),
            arm: Vec::new(),
            hook_force: Vec::new(),
            push_force: Vec::new(),
            range_s: (0.0, 0.0),
        };
        // The metadata records sit outside the chunks: read them without a summary section,
        // so that a log cut short by a kill is read as far as it goes.
        let reader = mcap::read::LinearReader::new(&bytes)
            .map_err(|e| refused(format!("not an MCAP file: {e}")))?;
        for record in reader {
            let Ok(record) = record else { break };
            if let mcap::records::Record::Metadata(m) = record {
                if m.name == "scenario" {
                    log.name = m.metadata.get("name").cloned().unwrap_or_default();
                    log.description = describe(m.metadata.get("toml").map_or("", String::as_str));
                }
            }
        }
        if log.name.is_empty() {
            let folder = if path.is_dir() {
                path
            } else {
                file.parent().unwrap_or(path)
            };
            log.name = folder
                .file_name()
                .map_or("run".into(), |n| n.to_string_lossy().into_owned());
        }
        let mut robot: Option<SceneUpdate> = None;
        let mut index: HashMap<String, usize> = HashMap::new();
        let mut seen = [false; NEEDED_CHANNELS.len()];
        let stream = mcap::MessageStream::new(&bytes)
            .map_err(|e| refused(format!("not an MCAP file: {e}")))?;
        for message in stream {
            // A log cut short (a killed run) is read up to its last whole chunk.
            let Ok(message) = message else { break };
            let topic = message.channel.topic.as_str();
            if let Some(k) = NEEDED_CHANNELS.iter().position(|(t, _)| *t == topic) {
                seen[k] = true;
            }
            let json = |what: &str, e: serde_json::Error| {
                refused(format!(
                    "{topic}: a message is not the {what} this program reads ({e}); logs of \
                     format 1 (before the fields named their frame and unit) cannot be drawn"
                ))
            };
            match topic {
                "/robot" if robot.is_none() => {
                    robot = Some(
                        SceneUpdate::decode(&message.data[..])
                            .map_err(|e| refused(format!("/robot: {e}")))?,
                    );
                }
                "/tf" => {
                    let tf = FrameTransforms::decode(&message.data[..])
                        .map_err(|e| refused(format!("/tf: {e}")))?;
                    let mut local = vec![None; log.frames.len()];
                    let mut pending = Vec::with_capacity(tf.transforms.len());
                    for t in tf.transforms {
                        let pose = body_pose(&Some(Pose {
                            position: t.translation,
                            orientation: t.rotation,
                        }));
                        let child = *index.entry(t.child_frame_id.clone()).or_insert_with(|| {
                            log.frames.push(t.child_frame_id.clone());
                            log.parents.push(None);
                            log.frames.len() - 1
                        });
                        pending.push((child, t.parent_frame_id, pose));
                    }
                    local.resize(log.frames.len(), None);
                    for (child, parent, pose) in pending {
                        log.parents[child] = if parent == WORLD_FRAME {
                            None
                        } else {
                            index.get(&parent).copied()
                        };
                        local[child] = Some(pose);
                    }
                    log.tf.push(TfSample {
                        time_s: message.log_time as f64 * 1e-9,
                        local,
                    });
                }
                "/zmp" => {
                    let m: ZmpMsg =
                        serde_json::from_slice(&message.data).map_err(|e| json("pacc.Zmp", e))?;
                    log.zmp.push(ZmpSample {
                        time_s: m.time_s,
                        zmp_w_m: m
                            .zmp_w_m
                            .map(nan)
                            .filter(|p| p.iter().all(|x| x.is_finite())),
                        zmp_margin_m: m.zmp_margin_m,
                        support_polygon_w_m: m
                            .support_polygon_w_m
                            .into_iter()
                            .map(nan)
                            .filter(|p| p.iter().all(|x| x.is_finite()))
                            .collect(),
                    });
                }
                "/arm" => {
                    let m: ArmMsg =
                        serde_json::from_slice(&message.data).map_err(|e| json("pacc.Arm", e))?;
                    log.arm.push((m.time_s, nan(m.hook_pos_w_m)));
                }
                "/hook_force" => {
                    let m: HookForceMsg = serde_json::from_slice(&message.data)
                        .map_err(|e| json("pacc.HookForce", e))?;
                    log.hook_force.push((m.time_s, nan(m.hook_force_w_n)));
                }
                "/disturbance" => {
                    let m: DisturbanceMsg = serde_json::from_slice(&message.data)
                        .map_err(|e| json("pacc.Disturbance", e))?;
                    log.push_force.push((m.time_s, nan(m.push_force_w_n)));
                }
                _ => {}
            }
        }
        let missing: Vec<String> = NEEDED_CHANNELS
            .iter()
            .zip(seen)
            .filter(|(_, s)| !s)
            .map(|((t, what), _)| format!("{t} ({what})"))
            .collect();
        if !missing.is_empty() {
            return Err(refused(format!(
                "the log lacks the channel(s) {} that the video is drawn from; pacc-runner's \
                 run logs have them",
                missing.join(", ")
            )));
        }
        for samples in [&mut log.arm, &mut log.hook_force, &mut log.push_force] {
            samples.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        log.zmp.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        log.tf.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        log.range_s = (
            log.tf.first().map_or(0.0, |s| s.time_s),
            log.tf.last().map_or(0.0, |s| s.time_s),
        );
        log.trunk = index.get(TRUNK_FRAME).copied();
        let robot = robot.expect("checked above");
        for entity in &robot.entities {
            let Some(&frame) = index.get(&entity.frame_id) else {
                return Err(refused(format!(
                    "/robot draws on frame {:?}, which /tf never moves",
                    entity.frame_id
                )));
            };
            let mut push = |pose: &Option<Pose>, color: &Option<Color>, points: Vec<[f64; 3]>| {
                // Invisible geoms (collision-only) are not drawn.
                if alpha(color) > 0.05 {
                    log.solids.push(Solid {
                        frame,
                        pose_f: body_pose(pose),
                        points_m: points,
                        rgb: rgb(color),
                    });
                }
            };
            let size = |s: &Option<foxglove::messages::Vector3>| {
                let s = s.unwrap_or_default();
                [s.x, s.y, s.z]
            };
            for c in &entity.cubes {
                push(&c.pose, &c.color, box_points(size(&c.size)));
            }
            for c in &entity.cylinders {
                push(&c.pose, &c.color, cylinder_points(size(&c.size)));
            }
            for s in &entity.spheres {
                push(&s.pose, &s.color, ellipsoid_points(size(&s.size)));
            }
        }
        Ok(log)
    }

    /// The world pose of every frame at `t_s` (`None` for a frame not yet on `/tf`).
    pub fn frames_w(&self, t_s: f64) -> Vec<Option<BodyPose>> {
        let Some(sample) = held(&self.tf, t_s, |s| s.time_s) else {
            return vec![None; self.frames.len()];
        };
        let mut out: Vec<Option<Option<BodyPose>>> = vec![None; self.frames.len()];
        fn resolve(
            i: usize,
            parents: &[Option<usize>],
            local: &[Option<BodyPose>],
            out: &mut [Option<Option<BodyPose>>],
            depth: usize,
        ) -> Option<BodyPose> {
            if let Some(done) = out[i] {
                return done;
            }
            // A cycle in a damaged log ends here.
            let pose = if depth > parents.len() {
                None
            } else {
                local
                    .get(i)
                    .copied()
                    .flatten()
                    .and_then(|l| match parents[i] {
                        None => Some(l),
                        Some(p) => {
                            resolve(p, parents, local, out, depth + 1).map(|pw| compose(&pw, &l))
                        }
                    })
            };
            out[i] = Some(pose);
            pose
        }
        (0..self.frames.len())
            .map(|i| resolve(i, &self.parents, &sample.local, &mut out, 0))
            .collect()
    }

    /// The trunk's world position at `t_s` (the first frame's when there is no trunk frame).
    pub fn trunk_w_m(&self, frames_w: &[Option<BodyPose>]) -> [f64; 3] {
        self.trunk
            .and_then(|i| frames_w[i])
            .or_else(|| frames_w.iter().flatten().next().copied())
            .map_or([0.0; 3], |p| p.pos_m)
    }

    /// The ZMP sample held at `t_s`.
    pub fn zmp_at(&self, t_s: f64) -> Option<&ZmpSample> {
        held(&self.zmp, t_s, |s| s.time_s)
    }

    /// Hook position and hook force held at `t_s`.
    pub fn hook_at(&self, t_s: f64) -> HookSample {
        HookSample {
            time_s: t_s,
            hook_pos_w_m: held(&self.arm, t_s, |s| s.0).map_or([f64::NAN; 3], |s| s.1),
            hook_force_w_n: held(&self.hook_force, t_s, |s| s.0).map_or([f64::NAN; 3], |s| s.1),
        }
    }

    /// The push of an event on the trunk held at `t_s`, world frame, N (zero without one).
    pub fn push_at(&self, t_s: f64) -> [f64; 3] {
        held(&self.push_force, t_s, |s| s.0).map_or([0.0; 3], |s| s.1)
    }

    /// The world points of every solid at `t_s`, in [`RunLog::solids`]' order (empty for a
    /// solid whose frame is not on `/tf` yet).
    pub fn solid_points_w(&self, frames_w: &[Option<BodyPose>]) -> Vec<Vec<[f64; 3]>> {
        self.solids
            .iter()
            .map(|s| match frames_w[s.frame] {
                None => Vec::new(),
                Some(fw) => {
                    let pw = compose(&fw, &s.pose_f);
                    s.points_m
                        .iter()
                        .map(|p| {
                            compose(
                                &pw,
                                &BodyPose {
                                    pos_m: *p,
                                    ..BodyPose::IDENTITY
                                },
                            )
                            .pos_m
                        })
                        .collect()
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn held_takes_the_last_sample_at_or_before() {
        let s = [0.0, 0.1, 0.2];
        assert_eq!(held(&s, 0.15, |x| *x), Some(&0.1));
        assert_eq!(held(&s, 0.2, |x| *x), Some(&0.2));
        assert_eq!(held(&s, -1.0, |x| *x), Some(&0.0));
        assert_eq!(held(&s, 9.0, |x| *x), Some(&0.2));
        assert_eq!(held::<f64>(&[], 1.0, |x| *x), None);
    }

    #[test]
    fn description_names_gait_payload_and_arm() {
        let d = describe("gait = \"cdc\"\npayload_kg = 2.0\n[arm]\npreset = \"underdamped\"\n");
        assert_eq!(d, "cdc, 2 kg, arm UD");
        assert_eq!(
            describe("gait = \"trot\"\npayload_kg = 5\n"),
            "trot, 5 kg, arm D"
        );
        assert_eq!(describe("not toml ["), "");
    }
}
