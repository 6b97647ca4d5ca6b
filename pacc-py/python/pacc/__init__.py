"""pacc: a Unitree Aliengo carrying a payload through a passive 3-DoF spring-damper arm.

The simulation library and the embeddable controller of the `pacc` Rust workspace, from
Python:

- :func:`load_scenario`, :func:`run`: scenario files (or dicts with the same keys), validated
  as the ``pacc-runner`` CLI validates them, run to a summary dict;
- :class:`Episode`: one MuJoCo episode stepped from Python, its state, torques, ZMP margin and
  controller settings;
- :class:`Controller`: the controller alone (state in, 12 joint torques out) for your own
  simulator;
- :func:`read_runs`, :func:`read_table`, :func:`read_log`: a study's tables and a run's MCAP
  log as pandas DataFrames (pandas and mcap are optional and imported when used).

Errors are :class:`PaccError` subclasses carrying the CLI's messages. Units and frames are
in the names: ``_w`` world, ``_b`` trunk (body) frame, ``_m``, ``_mps``, ``_rad``, ``_radps``,
``_nm``, ``_n``, ``_s``.
"""

from ._errors import ControllerError, OutputError, PaccError, ScenarioError
from ._pacc import Controller, Episode, __version__, load_scenario, run
from .tables import LOG_CHANNELS, log_channels, read_log, read_runs, read_table

__all__ = [
    "Controller",
    "ControllerError",
    "Episode",
    "OutputError",
    "PaccError",
    "ScenarioError",
    "__version__",
    "LOG_CHANNELS",
    "load_scenario",
    "log_channels",
    "read_log",
    "read_runs",
    "read_table",
    "run",
]
