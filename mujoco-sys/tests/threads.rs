//! One shared model, one state per thread: results are identical and deterministic.

mod common;

use std::sync::Arc;
use std::thread;

use common::*;
use mujoco_sys::{Data, Model};

fn assert_send_sync<T: Send + Sync>() {}
fn assert_send<T: Send>() {}

fn run_episode(model: Arc<Model>, steps: usize) -> Vec<f64> {
    let scene = Scene::new(&model);
    let mut data = Data::new(model).unwrap();
    data.reset_to_keyframe(scene.stand);
    for _ in 0..steps {
        leg_pd(&mut data, &scene, 300.0, 4.0);
        data.step();
    }
    data.check_divergence().unwrap();
    data.qpos().to_vec()
}

#[test]
fn shared_model_and_per_thread_data_are_deterministic() {
    assert_send_sync::<Model>();
    assert_send::<Data>();
    let (mut model, scene) = load();
    set_payload(&mut model, &scene, 2.0);
    let model = Arc::new(model);
    let reference = run_episode(Arc::clone(&model), 500);
    let handles: Vec<_> = (0..2)
        .map(|_| {
            let m = Arc::clone(&model);
            thread::spawn(move || run_episode(m, 500))
        })
        .collect();
    for h in handles {
        assert_eq!(h.join().unwrap(), reference);
    }
    // Loading concurrently is serialised and gives identical models.
    let loaders: Vec<_> = (0..2)
        .map(|_| thread::spawn(|| Model::from_xml_path(SCENE).unwrap()))
        .collect();
    for l in loaders {
        assert_eq!(l.join().unwrap().nq(), 22);
    }
}

#[test]
fn data_outlives_its_model_handle_and_copies_are_independent() {
    let (model, scene) = load();
    let mut data = Data::new(Arc::new(model)).unwrap(); // the only Arc is inside `data`
    data.reset_to_keyframe(scene.stand);
    data.step();
    let mut copy = data.try_clone().unwrap();
    assert_eq!(copy.qpos(), data.qpos());
    copy.step();
    assert_ne!(copy.time_s(), data.time_s());
    data.step();
    assert_eq!(
        copy.qpos(),
        data.qpos(),
        "same state and model give the same next state"
    );
}

#[test]
fn model_copy_is_independent_of_the_original() {
    let (mut model, scene) = load();
    let copy = model.try_clone().unwrap();
    set_payload(&mut model, &scene, 5.0);
    assert_eq!(copy.body_mass_kg(scene.payload), 0.0);
    assert_eq!(model.body_mass_kg(scene.payload), 5.0);
}
