"""A study's tables and a run's MCAP log as pandas DataFrames.

pandas (and, for logs, the ``mcap`` package) are optional: they are imported when a reader
is called, and a clear ``ImportError`` says what to install when they are missing.
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, List, Union

PathLike = Union[str, "os.PathLike[str]"]

#: The JSON time-series channels of a run log (``run.mcap``).
LOG_CHANNELS = ("/base", "/arm", "/hook_force", "/zmp", "/contacts", "/mpc")


def _pandas() -> Any:
    try:
        import pandas
    except ImportError as e:
        raise ImportError(
            "pacc's table and log readers need pandas: pip install pandas"
        ) from e
    return pandas


def _unguard(value: Any) -> Any:
    """A text field as written before the study's CSV writer guarded it.

    The writer puts a leading ``'`` before a text field that a spreadsheet would take for a
    formula (``=``, ``+``, ``-``, ``@``, tab, CR) and before one that starts with ``'``.
    """
    if isinstance(value, str) and value.startswith("'"):
        return value[1:]
    return value


def _csv(path: PathLike, default_name: str) -> Any:
    pd = _pandas()
    path = os.fspath(path)
    if os.path.isdir(path):
        path = os.path.join(path, default_name)
    # Text columns stay text (a run name like "1e3" is not a number); empty fields are NaN.
    frame = pd.read_csv(path, keep_default_na=False, na_values=[""])
    for column in frame.columns:
        if frame[column].dtype == object:
            frame[column] = frame[column].map(_unguard)
    return frame


def read_runs(path: PathLike) -> Any:
    """A study's ``runs.csv`` (one row a run) as a DataFrame.

    ``path`` is the study folder (``pacc-runner sweep --out``) or the CSV file itself.
    Columns: ``name``, ``gait``, ``payload_kg``, ``arm``, the springs and dampers
    (``k1_nm_per_rad`` .. ``d3_nms_per_rad``), the grid's columns, ``controller``,
    ``repetition``, ``seed``, ``outcome``, ``outcome_detail``, ``sim_time_s``,
    ``wall_time_s`` and every metric (``rms_q1_rad``, ``a13_rad``, ``zmp_margin_mean_m``, ...).
    Empty fields are NaN; text fields are as the runs wrote them (the CSV's spreadsheet guard
    removed).
    """
    return _csv(path, "runs.csv")


def read_table(path: PathLike) -> Any:
    """A study's ``table.csv`` (one row a condition) as a DataFrame.

    ``path`` is the study folder or the CSV file. Columns: the condition (``gait``,
    ``payload_kg``, ``arm``, springs, dampers, grid, ``controller``), ``n_completed``,
    ``n_not_completed`` and, for every metric, ``<metric>_mean``, ``_std``, ``_min``, ``_max``
    over the completed repetitions.
    """
    return _csv(path, "table.csv")


def _flatten(prefix: str, value: Any, row: Dict[str, Any]) -> None:
    """Puts `value` into `row`: objects as ``prefix.key``, arrays as ``prefix[i]``."""
    if isinstance(value, dict):
        for k, v in value.items():
            _flatten(f"{prefix}.{k}" if prefix else k, v, row)
    elif isinstance(value, list):
        for i, v in enumerate(value):
            _flatten(f"{prefix}[{i}]", v, row)
    else:
        row[prefix] = float("nan") if value is None else value


def read_log(path: PathLike, channel: str = "/zmp") -> Any:
    """One JSON time-series channel of a run log (``run.mcap``) as a DataFrame.

    ``channel`` is one of ``/base``, ``/arm``, ``/hook_force``, ``/zmp``, ``/contacts``,
    ``/mpc`` (README: Outputs). One row a message, in log order; the index is ``time_s``.
    Fields keep their names (``zmp_margin_m``, ``arm_q_rad``, ...); arrays become one column
    an element (``arm_q_rad[0]``, ``support_w_m[2][1]``), nested objects ``outer.inner``;
    ``null`` (a value undefined at that step) becomes NaN. Needs the ``mcap`` package
    (``pip install mcap``).
    """
    pd = _pandas()
    try:
        from mcap.reader import make_reader
    except ImportError as e:
        raise ImportError("pacc.read_log needs the mcap package: pip install mcap") from e
    if channel not in LOG_CHANNELS:
        raise ValueError(
            f"channel {channel!r} is not a JSON time series of the log, expected one of "
            + ", ".join(LOG_CHANNELS)
        )
    rows: List[Dict[str, Any]] = []
    with open(os.fspath(path), "rb") as stream:
        reader = make_reader(stream)
        for _schema, _channel, message in reader.iter_messages(topics=[channel]):
            row: Dict[str, Any] = {}
            _flatten("", json.loads(message.data), row)
            rows.append(row)
    frame = pd.DataFrame(rows)
    if "time_s" in frame.columns:
        frame = frame.set_index("time_s")
    return frame


def log_channels(path: PathLike) -> Dict[str, int]:
    """The channels of a run log and their message counts (from its summary section)."""
    try:
        from mcap.reader import make_reader
    except ImportError as e:
        raise ImportError("pacc.log_channels needs the mcap package: pip install mcap") from e
    with open(os.fspath(path), "rb") as stream:
        summary = make_reader(stream).get_summary()
    if summary is None or summary.statistics is None:
        return {}
    counts = summary.statistics.channel_message_counts
    return {summary.channels[cid].topic: n for cid, n in counts.items()}


__all__ = ["LOG_CHANNELS", "log_channels", "read_log", "read_runs", "read_table"]

