"""Episodes run and stepped from Python: walking, state arrays, controller settings."""

import math
import os
import subprocess

import numpy as np
import pytest

import pacc


def test_run_walks_at_the_commanded_velocity(trot_2s):
    summary = pacc.run(trot_2s)
    assert summary["outcome"] == "completed", summary["outcome_detail"]
    assert summary["sim_time_s"] == pytest.approx(3.0)
    v = summary["mean_forward_velocity_mps"]
    assert abs(v - 0.1) < 0.04, v
    assert summary["scenario"]["gait"] == "trot"


def test_run_writes_the_run_folder_only_when_asked(trot_2s, tmp_path):
    summary = pacc.run(dict(trot_2s, duration_s=1.5, transient_s=1.0), out_dir=tmp_path, mcap=False)
    assert summary["outcome"] == "completed"
    assert (tmp_path / "py_trot" / "summary.json").is_file()
    assert not (tmp_path / "py_trot" / "run.mcap").exists()


def test_stepped_episode_state_and_torques(trot_2s):
    ep = pacc.Episode(trot_2s)
    assert ep.zmp_margin_m is None and ep.record() is None
    assert ep.step() is None
    tau = ep.torques_nm
    assert tau.shape == (12,) and tau.dtype == np.float64
    assert np.all(np.isfinite(tau))
    assert ep.joint_q_rad.shape == (12,)
    assert ep.base_pos_w_m.shape == (3,) and ep.base_quat_wxyz.shape == (4,)
    assert ep.arm_q_rad.shape == (3,)
    assert ep.time_s == pytest.approx(ep.timestep_s)
    assert ep.step(499) is None  # 1 s: still standing
    margin = ep.zmp_margin_m
    assert margin is not None and 0.0 < margin < 0.3
    record = ep.record()
    assert record["zmp_margin_m"] == margin
    assert record["feet_pos_w_m"].shape == (4, 3) and record["contact"].all()
    assert 0.3 < record["base_pos_w_m"][2] < 0.45
    assert record["support_kind"] == "polygon" and record["support_polygon_w_m"].shape == (4, 2)
    assert record["time_s"] == pytest.approx(ep.time_s - ep.timestep_s)
    outcome = ep.run_to_end()
    assert outcome == "completed" and ep.step() == "completed"
    summary = ep.finish()
    assert summary["outcome"] == "completed"
    assert abs(summary["mean_forward_velocity_mps"] - 0.1) < 0.04
    with pytest.raises(RuntimeError):
        ep.step()


def test_controller_setting_changes_between_steps(trot_2s):
    ep = pacc.Episode(trot_2s)
    ep.step(100)
    before = ep.controller_settings()
    assert before["swing"]["height_m"] == pytest.approx(0.07)
    ep.set_controller("swing.height_m", 0.09)
    ep.set_controller({"mpc": {"horizon_steps": 15}})
    after = ep.controller_settings()
    assert after["swing"]["height_m"] == pytest.approx(0.09)
    assert after["mpc"]["horizon_steps"] == 15
    assert ep.step(400) is None
    summary = ep.finish()
    assert summary["controller_config"]["swing"]["height_m"] == pytest.approx(0.09)


def test_out_of_range_setting_raises_the_cli_message(root, tmp_path):
    text = (root / "scenarios" / "trot_2kg.toml").read_text().replace("duration_s = 60.0", "duration_s = 2.0")
    text = text.replace("transient_s = 10.0", "transient_s = 1.0")
    good = tmp_path / "good" / "trot_2kg.toml"
    bad = tmp_path / "bad" / "trot_2kg.toml"
    for path, extra in ((good, ""), (bad, "\n[controller.support]\nmargin_m = 0.5\n")):
        path.parent.mkdir()
        path.write_text(text + extra)
    ep = pacc.Episode(good)
    ep.step(10)
    with pytest.raises(pacc.ScenarioError) as e:
        ep.set_controller("support.margin_m", 0.5)
    assert e.value.key == "controller.support.margin_m" and e.value.file == str(good)
    assert "expected [0, 0.2]" in str(e.value)
    # The message of the same file with that value in it, as the CLI reads it.
    with pytest.raises(pacc.ScenarioError) as file_error:
        pacc.load_scenario(bad)
    assert str(e.value) == str(file_error.value).replace(str(bad), str(good))
    runner = os.environ.get("PACC_RUNNER")
    if runner:
        cli = subprocess.run([runner, str(bad), "--no-mcap", "--out", str(tmp_path / "out")],
                             capture_output=True, text=True)
        assert cli.returncode == 2
        assert cli.stderr.strip() == f"error: {file_error.value}"
    assert ep.controller_settings()["support"]["margin_m"] == pytest.approx(0.02)
    with pytest.raises(pacc.ControllerError, match="`gait` cannot change"):
        ep.set_controller("gait.frequency_hz", 2.0)
    with pytest.raises(pacc.ScenarioError, match="apex_m"):
        ep.set_controller("swing.apex_m", 0.1)
    assert ep.step(10) is None


def test_wrong_scenario_key_names_the_key(trot_2s):
    with pytest.raises(pacc.ScenarioError, match="payload_kilos") as e:
        pacc.run(dict(trot_2s, payload_kilos=2.0))
    assert isinstance(e.value, ValueError) and isinstance(e.value, pacc.PaccError)
    assert str(e.value).startswith("scenario dict: ")
    with pytest.raises(pacc.ScenarioError) as e:
        pacc.load_scenario(dict(trot_2s, arm={"k_nm_per_rad": [10, 10, 10, -5]}))
    assert "arm.k_nm_per_rad" in str(e.value)
    with pytest.raises(pacc.ScenarioError, match="No such file"):
        pacc.load_scenario("no/such/scenario.toml")


def test_load_scenario_fills_defaults(root):
    with pytest.warns(UserWarning, match="transient_s lowered from 10 s to 2 s"):
        s = pacc.load_scenario(root / "scenarios" / "cdc_2kg.toml", duration_s=4.0, seed=7)
    assert s["gait"] == "cdc" and s["seed"] == 7 and s["duration_s"] == 4.0
    assert s["transient_s"] == 2.0  # halved for the shortened run, as the CLI does
    assert s["arm"]["preset"] == "damped"
    assert math.isclose(s["sim"]["timestep_s"], 0.002)
