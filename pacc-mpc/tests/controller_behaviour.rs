//! Known-answer tests of the `Controller` on made-up (open-loop) states.

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use pacc_gait::GaitParams;
use pacc_mpc::arm::ArmParams;
use pacc_mpc::mpc::MpcConfigError;
use pacc_mpc::RangeError;
use pacc_mpc::{
    Command, Controller, ControllerConfig, ControllerError, RobotParams, RobotState, GRAVITY_MPS2,
};

const DT_S: f64 = 0.002;

/// Standing at the nominal height with the feet on the ground at z = 0.
fn standing_state() -> RobotState {
    RobotState::standing(&RobotParams::aliengo_with_arm()).unwrap()
}

fn controller(config: ControllerConfig) -> Controller {
    Controller::new(RobotParams::aliengo_with_arm(), config).unwrap()
}

fn no_wrench() -> ControllerConfig {
    let mut config = ControllerConfig::default();
    config.arm_wrench.enabled = false;
    config
}

#[test]
fn non_finite_state_is_an_error_naming_the_field() {
    let mut c = controller(ControllerConfig::default());
    let mut state = standing_state();
    state.joint_dq_radps[7] = f64::NAN;
    let err = c.tick(DT_S, &state, &Command::stand()).unwrap_err();
    assert!(
        matches!(
            err,
            ControllerError::NonFiniteState {
                field: "joint_dq_radps",
                index: 7,
                ..
            }
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("joint_dq_radps[7]"), "{err}");

    let mut state = standing_state();
    state.base_quat_w = UnitQuaternion::new_unchecked(Quaternion::new(f64::NAN, 0.0, 0.0, 0.0));
    let err = c.tick(DT_S, &state, &Command::stand()).unwrap_err();
    assert!(
        matches!(
            err,
            ControllerError::NonFiniteState {
                field: "base_quat_w",
                index: 0,
                ..
            }
        ),
        "{err:?}"
    );

    let mut state = standing_state();
    state.arm_q_rad[2] = f64::INFINITY;
    let err = c.tick(DT_S, &state, &Command::stand()).unwrap_err();
    assert!(
        matches!(
            err,
            ControllerError::NonFiniteState {
                field: "arm_q_rad",
                index: 2,
                ..
            }
        ),
        "{err:?}"
    );

    let mut command = Command::walk_forward(0.1);
    command.yaw_rate_radps = f64::NAN;
    let err = c.tick(DT_S, &standing_state(), &command).unwrap_err();
    assert!(
        matches!(
            err,
            ControllerError::NonFiniteCommand {
                field: "yaw_rate_radps",
                ..
            }
        ),
        "{err:?}"
    );

    let err = c
        .tick(0.0, &standing_state(), &Command::stand())
        .unwrap_err();
    assert!(
        matches!(err, ControllerError::InvalidTimeStep { .. }),
        "{err:?}"
    );
    // Nothing ran: no MPC solve happened on the rejected ticks.
    assert_eq!(c.mpc_stats().solves, 0);
    // And a good tick afterwards works.
    assert!(c.tick(DT_S, &standing_state(), &Command::stand()).is_ok());
}

fn field_of(err: ControllerError) -> &'static str {
    match err {
        ControllerError::InvalidParam(RangeError { field, .. }) => field,
        ControllerError::Mpc(MpcConfigError::OutOfRange(RangeError { field, .. })) => field,
        ControllerError::Mpc(MpcConfigError::Setting(e)) | ControllerError::Setting(e) => e.key,
        ControllerError::Mpc(MpcConfigError::InertiaNotPositiveDefinite { .. }) => {
            "inertia (not positive definite)"
        }
        ControllerError::Leg(e) => e.field,
        ControllerError::Arm(e) => e.field,
        other => panic!("unexpected error {other:?}"),
    }
}

#[test]
fn bad_configuration_is_rejected() {
    let build = |robot: RobotParams, config: ControllerConfig| {
        field_of(Controller::new(robot, config).unwrap_err())
    };
    let robot = RobotParams::aliengo_with_arm;
    let config = ControllerConfig::default;

    assert_eq!(
        build(
            RobotParams {
                mass_kg: -1.0,
                ..robot()
            },
            config()
        ),
        "srbd.mass_kg"
    );
    let not_pd = Matrix3::from_diagonal(&Vector3::new(0.3, -1.0, 1.0));
    assert_eq!(
        build(
            RobotParams {
                inertia_b_kgm2: not_pd,
                ..robot()
            },
            config()
        ),
        "inertia (not positive definite)"
    );
    assert_eq!(
        build(
            RobotParams {
                nominal_trunk_height_m: 0.0,
                ..robot()
            },
            config()
        ),
        "robot.nominal_trunk_height_m"
    );
    let mut legs = robot();
    legs.legs.thigh_length_m = -0.25;
    assert_eq!(build(legs, config()), "thigh_length_m");
    let mut arm = robot();
    arm.arm.as_mut().unwrap().damping_nms_per_rad[1] = -1.0;
    assert_eq!(build(arm, config()), "damping_nms_per_rad");

    let mut horizon = config();
    horizon.mpc.horizon_steps = 0;
    assert_eq!(build(robot(), horizon), "horizon_steps");
    let mut mu = config();
    mu.mpc.forces.friction_coefficient = 0.0;
    assert_eq!(build(robot(), mu), "friction_coefficient");
    assert_eq!(
        build(
            robot(),
            ControllerConfig {
                mpc_period_ticks: 0,
                ..config()
            }
        ),
        "mpc_period_ticks"
    );
    assert_eq!(
        build(
            robot(),
            ControllerConfig {
                torque_limit_ratio: 1.5,
                ..config()
            }
        ),
        "torque_limit_ratio"
    );
    let mut swing = config();
    swing.swing.height_m = f64::NAN;
    assert_eq!(build(robot(), swing), "height_m");
    assert_eq!(
        build(
            robot(),
            ControllerConfig {
                stand_time_s: -1.0,
                ..config()
            }
        ),
        "stand_time_s"
    );
    let mut swing = config();
    swing.swing.height_m = -0.1;
    let err = Controller::new(robot(), swing).unwrap_err();
    assert!(err.to_string().contains("height_m"), "{err}");
}

#[test]
fn standing_forces_carry_the_weight() {
    let mut c = controller(no_wrench());
    let state = standing_state();
    for _ in 0..10 {
        c.tick(DT_S, &state, &Command::stand()).unwrap();
    }
    let t = c.telemetry();
    let total: Vector3<f64> = t.grf_w_n.iter().sum();
    let weight = RobotParams::aliengo_with_arm().mass_kg * GRAVITY_MPS2;
    // At rest and at (almost) the nominal height the MPC carries m g, within 3 %
    // (it also corrects the 1.3 cm height error).
    assert!(
        (total.z - weight).abs() < 0.03 * weight,
        "{total} vs {weight}"
    );
    assert!(total.xy().norm() < 0.02 * weight, "{total}");
    assert!(t.contact.iter().all(|c| *c));
}

/// The arm with its spring reference set so that `q` is the static pose holding `payload_kg`.
fn arm_holding(payload_kg: f64, q: &[f64; 3]) -> ArmParams {
    ArmParams::pacc_default().with_spring_ref_holding(payload_kg, q)
}

#[test]
fn payload_seen_through_the_arm_loads_the_front_legs() {
    let q = [0.0, 0.3, -0.3];
    let robot = RobotParams {
        arm: Some(arm_holding(2.0, &q)),
        ..RobotParams::aliengo_with_arm()
    };
    let mut with = Controller::new(robot.clone(), ControllerConfig::default()).unwrap();
    let mut without = Controller::new(robot.clone(), no_wrench()).unwrap();
    let mut state = standing_state();
    state.arm_q_rad = q;
    for _ in 0..10 {
        with.tick(DT_S, &state, &Command::stand()).unwrap();
        without.tick(DT_S, &state, &Command::stand()).unwrap();
    }
    let w = with.telemetry();
    assert!(
        (w.wrench.hook_force_w_n - Vector3::new(0.0, 0.0, -2.0 * GRAVITY_MPS2)).norm()
            < 0.01 * 2.0 * GRAVITY_MPS2,
        "{}",
        w.wrench.hook_force_w_n
    );
    assert!(w.wrench_used);
    let fz = |t: &pacc_mpc::Telemetry| t.grf_w_n.map(|f| f.z);
    let (fw, fo) = (fz(w), fz(without.telemetry()));
    let extra: f64 = fw.iter().sum::<f64>() - fo.iter().sum::<f64>();
    assert!(
        (extra - 2.0 * GRAVITY_MPS2).abs() < 0.03 * 2.0 * GRAVITY_MPS2,
        "extra {extra}"
    );
    // The hook is ~0.55 m ahead of the CoM: the front legs take more than the whole extra load
    // and the hind legs are unloaded (static moment balance).
    let front_extra = fw[0] + fw[1] - fo[0] - fo[1];
    let hind_extra = fw[2] + fw[3] - fo[2] - fo[3];
    assert!(front_extra > 2.0 * GRAVITY_MPS2, "front {front_extra}");
    assert!(hind_extra < 0.0, "hind {hind_extra}");
}

#[test]
fn gait_starts_after_the_stand_time_and_only_when_walking() {
    let config = ControllerConfig {
        stand_time_s: 0.3,
        ..no_wrench()
    };
    let mut walking = controller(config.clone());
    let mut standing = controller(config);
    let state = standing_state();
    let mut first_liftoff_s = None;
    for tick in 1..=1500 {
        walking
            .tick(DT_S, &state, &Command::walk_forward(0.1))
            .unwrap();
        standing.tick(DT_S, &state, &Command::stand()).unwrap();
        assert!(standing.telemetry().contact.iter().all(|c| *c));
        if first_liftoff_s.is_none() && walking.telemetry().contact.iter().any(|c| !*c) {
            first_liftoff_s = Some(tick as f64 * DT_S);
        }
    }
    let t = first_liftoff_s.expect("the gait started");
    assert!(t > 0.3, "first lift-off at {t} s");
}

#[test]
fn swing_legs_get_no_force_and_follow_the_curve_from_liftoff() {
    let config = ControllerConfig {
        stand_time_s: 0.0,
        gait: GaitParams::bdc(),
        ..no_wrench()
    };
    let mut c = controller(config);
    let state = standing_state();
    let command = Command::walk_forward(0.1);
    let mut swings_seen = 0;
    let mut was_stance = [true; 4];
    for _ in 0..2000 {
        c.tick(DT_S, &state, &command).unwrap();
        let t = *c.telemetry();
        assert!(t.contact.iter().filter(|s| **s).count() >= 3);
        for (leg, &in_stance) in t.contact.iter().enumerate() {
            if in_stance {
                assert!(t.swing_targets_w[leg].is_none());
                assert!(t.grf_w_n[leg].z >= -1e-6);
            } else {
                assert_eq!(
                    t.grf_w_n[leg],
                    Vector3::zeros(),
                    "swing leg {leg} has a force"
                );
                let target = t.swing_targets_w[leg].expect("swing target");
                if was_stance[leg] {
                    swings_seen += 1;
                    // At lift-off the curve starts at the measured foot.
                    assert!(
                        (target.pos_w - t.foot_pos_w_m[leg]).norm() < 1e-3,
                        "leg {leg}: {} vs {}",
                        target.pos_w,
                        t.foot_pos_w_m[leg]
                    );
                }
            }
        }
        was_stance = t.contact;
    }
    assert!(swings_seen >= 4, "{swings_seen}");
}

#[test]
fn foothold_is_the_raibert_point_ahead_of_the_hip() {
    let mut config = ControllerConfig {
        stand_time_s: 0.0,
        ..no_wrench()
    };
    config.footholds.centre = pacc_mpc::FootholdCentre::Trunk;
    let gait = config.gait.clone();
    let mut c = controller(config);
    let state = standing_state();
    let v = 0.1;
    for _ in 0..5000 {
        c.tick(DT_S, &state, &Command::walk_forward(v)).unwrap();
        let t = *c.telemetry();
        if let Some(leg) = (0..4).find(|&l| !t.contact[l]) {
            let phase = c.gait().leg_phase(pacc_gait::Leg::ALL[leg]);
            // Hip where it will be at touchdown, half a stance ahead at v, and the capture-point
            // feedback sqrt(z / g) (v_meas - v) with the robot at rest; lateral under the thigh.
            let hip = RobotParams::aliengo_with_arm().legs.hip_pos_b_m[leg];
            let expected_x =
                hip.x + v * phase.time_remaining_s + 0.5 * gait.stance_duration_s() * v
                    - (0.35f64 / GRAVITY_MPS2).sqrt() * v;
            let expected_y = hip.y + if leg % 2 == 0 { 0.083 } else { -0.083 };
            let foothold = t.footholds_w_m[leg];
            if phase.phase < 0.8 {
                assert!(
                    (foothold.x - expected_x).abs() < 1e-9,
                    "leg {leg}: {} vs {expected_x}",
                    foothold.x
                );
                assert!((foothold.y - expected_y).abs() < 1e-9);
                // Ground at 0 (feet resting at the foot radius), foot centre at the radius.
                assert!((foothold.z - 0.0265).abs() < 1e-4, "{}", foothold.z);
                return;
            }
        }
    }
    panic!("no swing seen");
}

#[test]
fn forced_solver_failure_degrades_and_is_counted() {
    let mut config = no_wrench();
    config.mpc.max_iterations = 1;
    let mut c = controller(config);
    let state = standing_state();
    for _ in 0..40 {
        let torques = c.tick(DT_S, &state, &Command::stand()).unwrap();
        assert!(torques.iter().all(|t| t.is_finite()));
    }
    let stats = c.mpc_stats();
    assert!(stats.solves >= 4, "{} solves", stats.solves);
    assert_eq!(stats.failures, stats.solves);
    // The fallback plan still holds the robot up.
    let fz: f64 = c.telemetry().grf_w_n.iter().map(|f| f.z).sum();
    assert!(
        fz > 0.5 * RobotParams::aliengo_with_arm().mass_kg * GRAVITY_MPS2,
        "{fz}"
    );
}

#[test]
fn torques_are_clamped_to_the_limit_ratio() {
    let mut c = controller(ControllerConfig {
        torque_limit_ratio: 0.1,
        ..no_wrench()
    });
    let torques = c.tick(DT_S, &standing_state(), &Command::stand()).unwrap();
    let limits = RobotParams::aliengo_with_arm().legs.torque_limit_nm;
    for (j, tau) in torques.iter().enumerate() {
        assert!(tau.abs() <= 0.1 * limits[j % 3] + 1e-12, "joint {j}: {tau}");
    }
    // 256 N over four legs needs ~ 15 N m at the knee: 10 % of 44.4 N m clamps it.
    assert!(c.telemetry().torque_clamped.iter().all(|c| *c));
}

#[test]
fn controller_is_send() {
    fn assert_send<T: Send>(_: &T) {}
    assert_send(&controller(ControllerConfig::default()));
}

#[test]
fn loaded_com_footholds_move_with_the_payload() {
    // Same swing, trunk-centred and loaded-CoM-centred: the footholds differ by the loaded CoM
    // (robot CoM and the 2 kg at the hook) relative to the trunk origin.
    let q = [0.0, 0.3, -0.3];
    let robot = RobotParams {
        arm: Some(arm_holding(2.0, &q)),
        ..RobotParams::aliengo_with_arm()
    };
    let mut state = standing_state();
    state.arm_q_rad = q;
    let config = |centre| {
        let mut config = ControllerConfig {
            stand_time_s: 0.0,
            ..ControllerConfig::default()
        };
        config.footholds.centre = centre;
        config
    };
    let mut trunk =
        Controller::new(robot.clone(), config(pacc_mpc::FootholdCentre::Trunk)).unwrap();
    let mut loaded =
        Controller::new(robot.clone(), config(pacc_mpc::FootholdCentre::LoadedCom)).unwrap();
    for _ in 0..3000 {
        trunk
            .tick(DT_S, &state, &Command::walk_forward(0.1))
            .unwrap();
        loaded
            .tick(DT_S, &state, &Command::walk_forward(0.1))
            .unwrap();
        let (t, l) = (trunk.telemetry(), loaded.telemetry());
        if let Some(leg) = (0..4).find(|&leg| !t.contact[leg]) {
            let hook = l.wrench.hook_pos_w_m;
            let m = robot.mass_kg;
            let loaded_com = (l.com_pos_w_m * m + hook * 2.0) / (m + 2.0);
            let shift = loaded_com - state.base_pos_w_m;
            let d = l.footholds_w_m[leg] - t.footholds_w_m[leg];
            assert!(
                (d.x - shift.x).abs() < 2e-3 && (d.y - shift.y).abs() < 2e-3,
                "leg {leg}: {d} vs {shift}"
            );
            assert!(shift.x > 0.05, "{shift}");
            return;
        }
    }
    panic!("no swing seen");
}

#[test]
fn clearing_walk_stops_the_gait_on_four_feet() {
    let mut c = controller(ControllerConfig {
        stand_time_s: 0.0,
        ..no_wrench()
    });
    let state = standing_state();
    // Walk until some leg is in the air, then command standing.
    let mut ticks = 0;
    while c.telemetry().contact.iter().all(|s| *s) {
        c.tick(DT_S, &state, &Command::walk_forward(0.1)).unwrap();
        ticks += 1;
        assert!(ticks < 5000, "no lift-off");
    }
    let swing_s = c.config().gait.swing_duration_s();
    let stop_ticks = (swing_s / DT_S).ceil() as usize + 1;
    for _ in 0..stop_ticks {
        c.tick(DT_S, &state, &Command::stand()).unwrap();
    }
    // The swinging leg has landed and no other leg lifted off.
    assert!(c.telemetry().contact.iter().all(|s| *s));
    assert_eq!(c.gait().mode(), pacc_gait::GaitMode::Standing);
    for _ in 0..1000 {
        c.tick(DT_S, &state, &Command::stand()).unwrap();
        assert!(c.telemetry().contact.iter().all(|s| *s));
    }
    assert_eq!(c.telemetry().com_vel_ref_w_mps, Vector3::zeros());
}

#[test]
fn wrench_low_pass_follows_a_step_with_its_time_constant() {
    let q = [0.0, 0.3, -0.3];
    let robot = RobotParams {
        arm: Some(arm_holding(2.0, &q)),
        ..RobotParams::aliengo_with_arm()
    };
    let tau_s = 0.02;
    let mut config = ControllerConfig::default();
    config.arm_wrench.filter_time_constant_s = tau_s;
    let mut c = Controller::new(robot, config).unwrap();
    let mut state = standing_state();
    state.arm_q_rad = q;
    c.tick(DT_S, &state, &Command::stand()).unwrap();
    let f0 = c.telemetry().hook_force_filtered_w_n;
    assert!((c.telemetry().payload_mass_estimate_kg - 2.0).abs() < 0.02);
    // The arm deflects further: the raw estimate steps, the filtered one moves by
    // dt / (tau + dt) of the step per tick.
    state.arm_q_rad = [0.0, 0.5, -0.3];
    c.tick(DT_S, &state, &Command::stand()).unwrap();
    let f1_raw = c.telemetry().wrench.hook_force_w_n;
    let f1 = c.telemetry().hook_force_filtered_w_n;
    let alpha = DT_S / (tau_s + DT_S);
    assert!((f1 - (f0 + (f1_raw - f0) * alpha)).norm() < 1e-9);
    assert!(
        (f1_raw - f0).norm() > 1.0,
        "the step is visible: {f0} -> {f1_raw}"
    );
    // After 10 time constants the filter has converged.
    for _ in 0..(10.0 * tau_s / DT_S) as usize {
        c.tick(DT_S, &state, &Command::stand()).unwrap();
    }
    let t = c.telemetry();
    assert!(
        (t.hook_force_filtered_w_n - t.wrench.hook_force_w_n).norm()
            < 1e-3 * t.wrench.hook_force_w_n.norm()
    );
}

#[test]
fn velocity_integral_raises_the_mpc_reference_while_the_robot_lags() {
    // Open loop: the robot never moves, so the error stays 0.1 m/s and the correction grows
    // at gain * 0.1 m/s per second until the clamp.
    let config = ControllerConfig {
        stand_time_s: 0.0,
        ..no_wrench()
    };
    let (gain, limit) = (
        config.velocity_integral.gain_per_s,
        config.velocity_integral.limit_mps,
    );
    let mut c = controller(config);
    let state = standing_state();
    let ticks = 500;
    for _ in 0..ticks {
        c.tick(DT_S, &state, &Command::walk_forward(0.1)).unwrap();
    }
    let t = c.telemetry();
    let expected = 0.1 + gain * 0.1 * (ticks as f64 * DT_S);
    assert!(
        (t.mpc_vel_ref_w_mps.x - expected).abs() < 1e-9,
        "{} vs {expected}",
        t.mpc_vel_ref_w_mps.x
    );
    assert_eq!(t.com_vel_ref_w_mps.x, 0.1);
    for _ in 0..10_000 {
        c.tick(DT_S, &state, &Command::walk_forward(0.1)).unwrap();
    }
    assert!((c.telemetry().mpc_vel_ref_w_mps.x - (0.1 + limit)).abs() < 1e-12);
    // Standing resets it.
    while c.gait().mode() != pacc_gait::GaitMode::Standing {
        c.tick(DT_S, &state, &Command::stand()).unwrap();
    }
    c.tick(DT_S, &state, &Command::stand()).unwrap();
    assert_eq!(c.telemetry().mpc_vel_ref_w_mps, Vector3::zeros());
}

#[test]
fn a_force_cap_that_cannot_carry_the_robot_is_refused() {
    // A 60 kg robot trotting with Aliengo's 256 N cap: two feet give 512 N against 589 N.
    let robot = RobotParams {
        mass_kg: 60.0,
        ..RobotParams::aliengo_with_arm()
    };
    let trot = ControllerConfig {
        gait: pacc_gait::GaitParams::trot(),
        ..ControllerConfig::default()
    };
    let err = Controller::new(robot.clone(), trot.clone()).unwrap_err();
    assert!(
        matches!(
            err,
            ControllerError::CannotCarryWeight {
                min_stance_feet: 2,
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("f_max_n = 256 N"), "{err}");
    // The robot-derived configuration raises the cap to m g and is accepted.
    let mut derived = ControllerConfig::for_robot(&robot, pacc_mpc::ControllerProfile::Robust);
    derived.gait = pacc_gait::GaitParams::trot();
    assert!((derived.mpc.forces.max_normal_n - 60.0 * GRAVITY_MPS2).abs() < 1e-9);
    assert!(Controller::new(robot, derived).is_ok());
}

#[test]
fn for_robot_keeps_the_aliengo_values_of_the_profiles() {
    let robot = RobotParams::aliengo_with_arm();
    for profile in pacc_mpc::ControllerProfile::ALL {
        let named = profile.config();
        let derived = ControllerConfig::for_robot(&robot, profile);
        assert!(
            (derived.mpc.forces.max_normal_n - named.mpc.forces.max_normal_n).abs() < 1.0,
            "{profile:?}"
        );
        let d = &derived.footholds;
        assert!((d.lateral_offset_m - named.footholds.lateral_offset_m).abs() < 1e-12);
        assert_eq!(d.foot_radius_m, named.footholds.foot_radius_m);
        assert!((d.velocity_clip_m - named.footholds.velocity_clip_m).abs() < 1e-12);
        let ff = derived.swing.feedforward_mass_kg;
        assert!((ff - named.swing.feedforward_mass_kg).abs() < 0.02, "{ff}");
    }
}

#[test]
fn a_robot_without_an_arm_gets_no_payload_wrench() {
    let robot = RobotParams {
        arm: None,
        ..RobotParams::aliengo_with_arm()
    };
    let mut state = RobotState::standing(&robot).unwrap();
    state.arm_q_rad = [0.3, 0.2, 0.1]; // ignored without an arm
    let mut c = Controller::new(robot, ControllerConfig::default()).unwrap();
    c.tick(0.002, &state, &Command::stand()).unwrap();
    assert_eq!(c.wrench_estimate().hook_force_w_n, Vector3::zeros());
    assert!(c.arm_estimator().is_none());
    let fz: f64 = c.telemetry().grf_w_n.iter().map(|f| f.z).sum();
    let weight = c.robot_params().mass_kg * GRAVITY_MPS2;
    assert!((fz - weight).abs() < 0.02 * weight, "{fz} vs {weight}");
}

/// A configuration changed between ticks takes effect at once, keeps the solve count and
/// re-solves the rebuilt MPC; a refused change (the gait, an out-of-range value) changes
/// nothing.
#[test]
fn reconfigure_between_ticks() {
    let mut c = controller(ControllerConfig::pacc());
    for _ in 0..10 {
        c.tick(DT_S, &standing_state(), &Command::stand()).unwrap();
    }
    let solves = c.mpc_stats().solves;
    assert!(solves > 0);

    let mut longer = c.config().clone();
    longer.mpc.horizon_steps = 12;
    longer.swing.height_m = 0.1;
    c.reconfigure(longer).unwrap();
    assert_eq!(c.config().mpc.horizon_steps, 12);
    assert_eq!(c.config().swing.height_m, 0.1);
    assert_eq!(c.mpc_stats().solves, solves, "the count carries over");
    c.tick(DT_S, &standing_state(), &Command::stand()).unwrap();
    assert!(
        c.telemetry().mpc_solved,
        "the rebuilt MPC solves at the next tick"
    );
    assert_eq!(c.mpc_stats().solves, solves + 1);
    assert_eq!(c.contact_plan().len(), 12);

    let before = c.config().clone();
    let mut trot = before.clone();
    trot.gait = GaitParams::trot();
    let err = c.reconfigure(trot).unwrap_err();
    assert!(
        matches!(err, ControllerError::NotChangeable { setting: "gait" }),
        "{err:?}"
    );
    let mut bad = before.clone();
    bad.mpc.forces.friction_coefficient = -1.0;
    assert!(c.reconfigure(bad).is_err());
    assert_eq!(c.config(), &before);
}
