"""The embeddable controller alone: state in, torques out."""

import numpy as np
import pytest

import pacc

SMALL_ROBOT = {
    "mass_kg": 12.0,
    "inertia_b_kgm2": np.diag([0.05, 0.2, 0.22]),
    "com_offset_b_m": [0.0, 0.0, 0.0],
    "hip_pos_b_m": [[0.19, 0.045, 0.0], [0.19, -0.045, 0.0], [-0.19, 0.045, 0.0], [-0.19, -0.045, 0.0]],
    "thigh_offset_m": 0.06,
    "thigh_length_m": 0.21,
    "calf_length_m": 0.21,
    "foot_radius_m": 0.02,
    "torque_limit_nm": [17.0, 17.0, 24.0],
    "thigh_calf_mass_kg": [0.4, 0.15],
    "nominal_trunk_height_m": 0.28,
}


def test_standing_state_gives_finite_torques_that_carry_the_robot():
    c = pacc.Controller()
    state = c.standing_state()
    tau = c.tick(0.002, state, walk=False)
    assert tau.shape == (12,) and np.all(np.isfinite(tau))
    assert c.mpc_solved and c.mpc_solves == 1 and c.mpc_failures == 0
    # Standing: the thigh and calf joints work against gravity, the four legs alike.
    calf = tau[2::3]
    assert np.all(np.abs(calf) > 1.0), tau
    assert np.ptp(np.abs(calf)) < 0.5 * np.abs(calf).mean(), tau


def test_arm_aware_profile_stands_with_the_payload_it_is_told():
    c = pacc.Controller(profile="arm_aware", gait="bdc", payload_kg=2.0)
    state = c.standing_state()
    tau = c.tick(0.002, state, walk=False)
    assert tau.shape == (12,) and np.all(np.isfinite(tau))
    assert c.mpc_solved and c.mpc_failures == 0


def test_another_robot_with_its_own_parameters():
    c = pacc.Controller(SMALL_ROBOT, profile="pacc", gait="cdc")
    assert c.mass_kg == 12.0
    state = c.standing_state()
    for _ in range(50):
        tau = c.tick(0.002, state, forward_mps=0.1)
    assert np.all(np.isfinite(tau)) and np.all(np.abs(tau[2::3]) <= 24.0 + 1e-9)
    assert c.contact.shape == (4,)


def test_bad_input_names_the_field():
    c = pacc.Controller()
    state = c.standing_state()
    state["joint_dq_radps"] = np.full(12, np.nan)
    with pytest.raises(pacc.ControllerError, match="joint_dq_radps"):
        c.tick(0.002, state)
    with pytest.raises(KeyError, match="base_vel"):
        c.tick(0.002, dict(c.standing_state(), base_vel=[0, 0, 0]))
    with pytest.raises(ValueError, match="joint_q_rad"):
        c.tick(0.002, dict(c.standing_state(), joint_q_rad=[0.0] * 11))
    weak = dict(SMALL_ROBOT, mass_kg=-1.0)
    with pytest.raises(pacc.ControllerError, match="mass"):
        pacc.Controller(weak)
    with pytest.raises(pacc.ControllerError, match="unknown profile"):
        pacc.Controller(profile="fast")
    # The arm-aware profile makes its arm model from the robot's arm and the payload.
    with pytest.raises(pacc.ControllerError, match="needs payload_kg"):
        pacc.Controller(profile="arm_aware")
    with pytest.raises(pacc.ControllerError, match="needs a robot with an arm"):
        pacc.Controller(SMALL_ROBOT, profile="arm_aware", payload_kg=2.0)
