//! Draws the robot of a run log as Foxglove would place it: the `/robot` shapes on the `/tf`
//! frames at one instant, in a side view (x-z) and a top view (x-y), into a PNG. A check of the
//! 3D-view channels without Foxglove: every shape is composed through the frame chain of the
//! transforms in the file.
//!
//! ```text
//! cargo run --release -p pacc-runner --example render_robot -- out/cdc_2kg/run.mcap 20.0 robot.png
//! ```

use std::collections::HashMap;

use foxglove::messages::{FrameTransforms, Pose, SceneUpdate};
use pacc_metrics::support::convex_hull_ccw;
use pacc_sim::log::{compose, BodyPose, WORLD_FRAME};
use plotters::prelude::*;
use prost::Message as _;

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

/// World pose of `frame` through the parent chain of `tf`.
fn world_pose(frame: &str, tf: &HashMap<String, (String, BodyPose)>) -> Option<BodyPose> {
    if frame == WORLD_FRAME {
        return Some(BodyPose::IDENTITY);
    }
    let (parent, local) = tf.get(frame)?;
    Some(compose(&world_pose(parent, tf)?, local))
}

/// A drawn solid: centre pose in the world, full sizes along its own axes, colour.
struct Solid {
    pose_w: BodyPose,
    size: [f64; 3],
    round: bool,
    rgb: RGBColor,
}

impl Solid {
    /// The 8 corners of its bounding box in the world.
    fn corners(&self) -> Vec<[f64; 3]> {
        let mut out = Vec::with_capacity(8);
        for sx in [-0.5, 0.5] {
            for sy in [-0.5, 0.5] {
                for sz in [-0.5, 0.5] {
                    let local = BodyPose {
                        pos_m: [sx * self.size[0], sy * self.size[1], sz * self.size[2]],
                        ..BodyPose::IDENTITY
                    };
                    out.push(compose(&self.pose_w, &local).pos_m);
                }
            }
        }
        out
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, path, time_s, png] = args.as_slice() else {
        return Err("usage: render_robot RUN.mcap TIME_S OUT.png".into());
    };
    let at_ns = (time_s.parse::<f64>()? * 1e9) as u64;
    let bytes = std::fs::read(path)?;
    let mut robot = None;
    let mut tf: HashMap<String, (String, BodyPose)> = HashMap::new();
    for message in mcap::MessageStream::new(&bytes)? {
        let message = message?;
        match message.channel.topic.as_str() {
            "/robot" if robot.is_none() => robot = Some(SceneUpdate::decode(&message.data[..])?),
            "/tf" if message.log_time <= at_ns => {
                for t in FrameTransforms::decode(&message.data[..])?.transforms {
                    let pose = body_pose(&Some(Pose {
                        position: t.translation,
                        orientation: t.rotation,
                    }));
                    tf.insert(t.child_frame_id, (t.parent_frame_id, pose));
                }
            }
            _ => {}
        }
    }
    let robot = robot.ok_or("the log has no /robot message")?;
    let font = std::fs::read(pacc_runner::study::report::font_path()?)?;
    plotters::style::register_font("sans-serif", FontStyle::Normal, Box::leak(font.into()))
        .map_err(|_| "not a usable font")?;
    let mut solids = Vec::new();
    for entity in &robot.entities {
        let frame_w = world_pose(&entity.frame_id, &tf)
            .ok_or_else(|| format!("frame {} is not on /tf", entity.frame_id))?;
        let color = |c: &Option<foxglove::messages::Color>| {
            let c = c.unwrap_or_default();
            RGBColor(
                (c.r * 255.0) as u8,
                (c.g * 255.0) as u8,
                (c.b * 255.0) as u8,
            )
        };
        let mut push =
            |pose: &Option<Pose>, size: &Option<foxglove::messages::Vector3>, round, rgb| {
                let s = size.unwrap_or_default();
                solids.push(Solid {
                    pose_w: compose(&frame_w, &body_pose(pose)),
                    size: [s.x, s.y, s.z],
                    round,
                    rgb,
                });
            };
        for c in &entity.cubes {
            push(&c.pose, &c.size, false, color(&c.color));
        }
        for c in &entity.cylinders {
            push(&c.pose, &c.size, false, color(&c.color));
        }
        for s in &entity.spheres {
            push(&s.pose, &s.size, true, color(&s.color));
        }
    }
    let root = BitMapBackend::new(png, (1400, 700)).into_drawing_area();
    root.fill(&WHITE)?;
    let (side, top) = root.split_horizontally(700);
    let centre = tf.get("trunk").map_or([0.0; 3], |(_, p)| p.pos_m);
    for (area, axes, name) in [(&side, (0, 2), "side (x, z)"), (&top, (0, 1), "top (x, y)")] {
        let (a, b) = axes;
        let lo_b = if b == 2 { -0.05 } else { centre[b] - 0.55 };
        let mut chart = ChartBuilder::on(area)
            .caption(format!("{name} at t = {time_s} s"), ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(centre[a] - 0.55..centre[a] + 0.75, lo_b..lo_b + 1.1)?;
        chart.configure_mesh().light_line_style(WHITE).draw()?;
        for s in &solids {
            let pts: Vec<[f64; 2]> = s.corners().iter().map(|c| [c[a], c[b]]).collect();
            if s.round {
                let c = (s.pose_w.pos_m[a], s.pose_w.pos_m[b]);
                let (x0, _) = chart.backend_coord(&(c.0, c.1));
                let (x1, _) = chart.backend_coord(&(c.0 + 0.5 * s.size[0], c.1));
                chart.draw_series([Circle::new(c, (x1 - x0).max(1), s.rgb.filled())])?;
            } else {
                // The convex hull of the projected corners of the box.
                let hull: Vec<(f64, f64)> = convex_hull_ccw(&pts)
                    .into_iter()
                    .map(|[x, y]| (x, y))
                    .collect();
                chart.draw_series([Polygon::new(hull, s.rgb.mix(0.85).filled())])?;
            }
        }
    }
    root.present()?;
    println!("{png}: {} shapes on {} frames", solids.len(), tf.len());
    Ok(())
}
