"""Type stubs of pacc (the native module pacc._pacc and the Python readers)."""

import os
from typing import Any, Dict, Literal, Mapping, Optional, Union

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = Union[str, "os.PathLike[str]"]
#: A scenario: a path to a TOML file or a dict with the file's keys (tables as dicts).
ScenarioSource = Union[PathLike, Mapping[str, Any]]
Outcome = Literal[
    "completed", "fell", "diverged", "payload_on_floor", "controller_error", "interrupted"
]
FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

class PaccError(Exception):
    """Base class of every pacc error."""

class ScenarioError(PaccError, ValueError):
    """A scenario that does not validate; the message is the CLI's (file, key, value, range)."""

    file: str
    key: str

class ControllerError(PaccError, ValueError):
    """The controller refused its configuration, robot, state or a change of a setting."""

class OutputError(PaccError, OSError):
    """A run folder or log that could not be prepared or written."""

def load_scenario(
    scenario: ScenarioSource, *, duration_s: Optional[float] = None, seed: Optional[int] = None
) -> Dict[str, Any]:
    """Reads and validates a scenario; returns it with every default filled in."""

def run(
    scenario: ScenarioSource,
    *,
    out_dir: Optional[PathLike] = None,
    duration_s: Optional[float] = None,
    seed: Optional[int] = None,
    mcap: bool = True,
) -> Dict[str, Any]:
    """Runs one headless episode to its end; returns its summary (``summary.json``) as a dict.

    With ``out_dir``, writes ``<out_dir>/<name>/summary.json`` and ``run.mcap``; without it
    nothing is written.
    """

class Episode:
    """One closed-loop MuJoCo episode stepped from Python (one physics step per step)."""

    def __init__(
        self,
        scenario: ScenarioSource,
        *,
        out_dir: Optional[PathLike] = None,
        duration_s: Optional[float] = None,
        seed: Optional[int] = None,
        mcap: bool = True,
    ) -> None: ...
    def step(self, steps: int = 1) -> Optional[Outcome]:
        """Advances `steps` physics steps; `None` while running, else the outcome."""
    def run_to_end(self) -> Outcome:
        """Runs to the end; returns the outcome."""
    @property
    def outcome(self) -> Optional[Outcome]:
        """The outcome once ended, else `None`."""
    @property
    def outcome_detail(self) -> str:
        """Why the episode ended, in words."""
    @property
    def time_s(self) -> float:
        """Simulated time, s."""
    @property
    def timestep_s(self) -> float:
        """Physics step, s."""
    @property
    def scenario(self) -> Dict[str, Any]:
        """The scenario as run, every default filled in."""
    @property
    def torques_nm(self) -> FloatArray:
        """Joint torques of the last step, N m, shape (12,), FL, FR, RL, RR x hip, thigh, calf."""
    @property
    def base_pos_w_m(self) -> FloatArray:
        """Trunk origin, world, m, (3,)."""
    @property
    def base_quat_wxyz(self) -> FloatArray:
        """Trunk orientation (trunk to world), w, x, y, z, (4,)."""
    @property
    def base_rpy_rad(self) -> FloatArray:
        """Roll, pitch, yaw (ZYX), rad, (3,)."""
    @property
    def base_linvel_w_mps(self) -> FloatArray:
        """Trunk origin velocity, world, m/s, (3,)."""
    @property
    def base_angvel_b_radps(self) -> FloatArray:
        """Trunk angular velocity, trunk frame, rad/s, (3,)."""
    @property
    def joint_q_rad(self) -> FloatArray:
        """Leg joint angles, rad, (12,)."""
    @property
    def joint_dq_radps(self) -> FloatArray:
        """Leg joint rates, rad/s, (12,)."""
    @property
    def arm_q_rad(self) -> FloatArray:
        """Arm joint angles (yaw, pitch, pitch), rad, (3,)."""
    @property
    def arm_dq_radps(self) -> FloatArray:
        """Arm joint rates, rad/s, (3,)."""
    @property
    def zmp_margin_m(self) -> Optional[float]:
        """Signed ZMP margin to the support polygon, m (positive inside); `None` if undefined."""
    def record(self) -> Optional[Dict[str, Any]]:
        """The last step's record: truth, ZMP, support, margins, CoP, the controller's part."""
    def controller_settings(self) -> Dict[str, Any]:
        """The resolved ``[controller]`` table the controller runs with now."""
    def set_controller(self, key: Union[str, Mapping[str, Any]], value: Any = None) -> None:
        """Changes ``[controller]`` settings between steps (dotted key and value, or a dict)."""
    def finish(self) -> Dict[str, Any]:
        """Ends the episode, writes its files (with ``out_dir``), returns the summary."""

class Controller:
    """The embeddable controller without MuJoCo: state in, 12 joint torques out."""

    def __init__(
        self,
        robot: Optional[Mapping[str, Any]] = None,
        *,
        profile: Literal["pacc", "pacc_upstream", "robust", "arm_aware"] = "pacc",
        gait: str = "trot",
        payload_kg: Optional[float] = None,
    ) -> None:
        """`payload_kg` (the payload the arm carries, kg) is needed by `arm_aware` only: its arm
        model is made from the robot's arm, every link a point mass."""
    def standing_state(self) -> Dict[str, Any]:
        """A standing state at rest for this robot, with the keys `tick` takes."""
    def tick(
        self,
        dt_s: float,
        state: Mapping[str, Any],
        *,
        forward_mps: float = 0.0,
        lateral_mps: float = 0.0,
        yaw_rate_radps: float = 0.0,
        walk: bool = True,
    ) -> FloatArray:
        """One control tick; returns the 12 joint torques, N m."""
    @property
    def contact(self) -> BoolArray:
        """Scheduled contact per leg (FL, FR, RL, RR)."""
    @property
    def mpc_solved(self) -> bool:
        """Whether the last tick solved the MPC."""
    @property
    def mpc_solves(self) -> int:
        """MPC solves so far."""
    @property
    def mpc_failures(self) -> int:
        """Failed MPC solves so far."""
    @property
    def mpc_solve_time_s(self) -> float:
        """Wall time of the last MPC solve, s."""
    @property
    def mass_kg(self) -> float:
        """Robot mass without the payload, kg."""

LOG_CHANNELS: tuple[str, ...]

def read_runs(path: PathLike) -> Any:
    """A study's ``runs.csv`` as a pandas DataFrame (folder or file)."""

def read_table(path: PathLike) -> Any:
    """A study's ``table.csv`` as a pandas DataFrame (folder or file)."""

def read_log(path: PathLike, channel: str = "/zmp") -> Any:
    """One JSON time-series channel of ``run.mcap`` as a pandas DataFrame indexed by ``time_s``."""

def log_channels(path: PathLike) -> Dict[str, int]:
    """The channels of a run log and their message counts."""
