"""A study's tables and a run's log as DataFrames."""

import pytest

import pacc

pd = pytest.importorskip("pandas")


def test_study_tables(root):
    runs = pacc.read_runs(root / "docs" / "results" / "study")
    for column in ("name", "gait", "payload_kg", "arm", "outcome", "seed", "a13_rad",
                   "zmp_margin_mean_m", "pct_time_margin_near_boundary"):
        assert column in runs.columns, column
    assert len(runs) == 96
    assert set(runs["gait"]) == {"bdc", "cdc", "cc", "trot"}
    assert runs["payload_kg"].dtype.kind in "if"
    table = pacc.read_table(root / "docs" / "results" / "study" / "table.csv")
    for column in ("gait", "payload_kg", "arm", "n_completed", "n_not_completed",
                   "a13_rad_mean", "a13_rad_std", "zmp_margin_mean_m_mean"):
        assert column in table.columns, column
    assert len(table) == 32


def test_run_log(tmp_path):
    pytest.importorskip("mcap")
    scenario = {"name": "log", "gait": "cdc", "payload_kg": 1.0, "duration_s": 1.2, "transient_s": 0.5}
    summary = pacc.run(scenario, out_dir=tmp_path)
    assert summary["outcome"] == "completed"
    log = tmp_path / "log" / "run.mcap"
    zmp = pacc.read_log(log, "/zmp")
    assert zmp.index.name == "time_s"
    assert "zmp_margin_m" in zmp.columns
    assert 100 <= len(zmp) <= 130  # 1.2 s at 100 Hz
    arm = pacc.read_log(log, "/arm")
    assert any(c.startswith("q_rad[") or c.startswith("arm_q_rad[") for c in arm.columns), list(arm.columns)
    channels = pacc.log_channels(log)
    assert channels["/zmp"] == len(zmp)
    with pytest.raises(ValueError, match="/tf"):
        pacc.read_log(log, "/tf")
