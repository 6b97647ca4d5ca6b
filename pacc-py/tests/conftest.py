"""Shared fixtures of the pacc Python tests."""

import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture
def root() -> pathlib.Path:
    """The workspace root (scenarios/, docs/results/)."""
    return ROOT


@pytest.fixture
def trot_2s() -> dict:
    """A short trot with 2 kg on the damped arm: 1 s standing, 2 s walking at 0.1 m/s."""
    return {
        "name": "py_trot",
        "gait": "trot",
        "payload_kg": 2.0,
        "duration_s": 3.0,
        "transient_s": 2.0,
        "command": {"forward_mps": 0.1},
    }
