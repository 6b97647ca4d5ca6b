//! Prints `key=value` facts about an MJCF model and the mean wall time of one `mj_step`.
//!
//! ```text
//! cargo run --release --example model_info -- assets/aliengo_arm.xml
//! ```
//!
//! Always printed: `mujoco_version`, `nq`, `nv`, `nu`, `nbody`, `ngeom`, `nsensor`,
//! `timestep_s`, `total_mass_kg`, `step_us`. For the Aliengo-with-arm scene (bodies `trunk`,
//! `arm_link1`, `payload`, site `hook_site`, keyframe `stand`) also `robot_mass_kg` (without arm
//! and payload), `arm_mass_kg`, `payload_mass_kg` and `hook_pos_trunk_m` (hook site in the trunk
//! frame in the standing keyframe, as `x,y,z`). `step_us` is the mean over 5000 steps from the
//! standing keyframe (or qpos0) with zero control.

use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

use mujoco_sys::{Data, Model};

const TIMED_STEPS: usize = 5000;

fn hook_in_trunk_frame_m(data: &Data, model: &Model) -> Option<[f64; 3]> {
    let trunk = model.body("trunk").ok()?;
    let hook = model.site("hook_site").ok()?;
    let p_w = data.site_xpos_w_m(hook);
    let o_w = data.body_xpos_w_m(trunk);
    let r = data.body_xmat_w(trunk); // body -> world, row-major
    let d = [p_w[0] - o_w[0], p_w[1] - o_w[1], p_w[2] - o_w[2]];
    // trunk-frame coordinates = R^T d
    Some([0, 1, 2].map(|j| r[j] * d[0] + r[3 + j] * d[1] + r[6 + j] * d[2]))
}

fn run(path: &str) -> mujoco_sys::Result<()> {
    let model = Arc::new(Model::from_xml_path(path)?);
    if let Some(w) = model.load_warning() {
        println!("load_warning={w}");
    }
    println!("mujoco_version={}", mujoco_sys::library_version_string());
    println!("nq={}", model.nq());
    println!("nv={}", model.nv());
    println!("nu={}", model.nu());
    println!("nbody={}", model.nbody());
    println!("ngeom={}", model.ngeom());
    println!("nsensor={}", model.nsensor());
    println!("timestep_s={}", model.timestep_s());
    println!("total_mass_kg={:.6}", model.total_mass_kg());

    if let (Ok(trunk), Ok(arm), Ok(payload)) = (
        model.body("trunk"),
        model.body("arm_link1"),
        model.body("payload"),
    ) {
        let trunk_kg = model.body_subtree_mass_kg(trunk);
        let arm_kg = model.body_subtree_mass_kg(arm);
        let payload_kg = model.body_subtree_mass_kg(payload);
        println!("robot_mass_kg={:.6}", trunk_kg - arm_kg);
        println!("arm_mass_kg={:.6}", arm_kg - payload_kg);
        println!("payload_mass_kg={payload_kg:.6}");
    }

    let mut data = Data::new(Arc::clone(&model))?;
    if model.keyframe("stand").is_ok() {
        data.reset_to_keyframe_named("stand")?;
    }
    if let Some([x, y, z]) = hook_in_trunk_frame_m(&data, &model) {
        println!("hook_pos_trunk_m={x:.6},{y:.6},{z:.6}");
    }

    data.ctrl_mut().fill(0.0);
    let start = Instant::now();
    for _ in 0..TIMED_STEPS {
        data.step();
    }
    let elapsed = start.elapsed();
    data.check_divergence()?;
    println!(
        "step_us={:.2}",
        elapsed.as_secs_f64() * 1e6 / TIMED_STEPS as f64
    );
    Ok(())
}

fn main() -> ExitCode {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: model_info <model.xml>");
        return ExitCode::from(2);
    };
    match run(&path) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("model_info: {e}");
            ExitCode::FAILURE
        }
    }
}
