"""The exceptions of pacc: every error the bindings raise is a `PaccError`.

Their messages are the ones the `pacc-runner` CLI prints after its `error: `.
"""


class PaccError(Exception):
    """Base class of every pacc error."""


class ScenarioError(PaccError, ValueError):
    """A scenario (file, dict or changed controller setting) that does not validate.

    The message names the file (or ``scenario dict``), the key, the value and what is
    allowed. ``file`` and ``key`` (dotted, e.g. ``controller.support.margin_m``; empty when
    the problem is not at one key) are attributes.
    """

    file: str = ""
    key: str = ""


class ControllerError(PaccError, ValueError):
    """The controller refused its configuration, robot, state or a change of a setting."""


class OutputError(PaccError, OSError):
    """A run folder or log that could not be prepared or written (the message names the
    path and the OS error), or a folder another process is writing (its pid)."""


for _cls in (PaccError, ScenarioError, ControllerError, OutputError):
    _cls.__module__ = "pacc"
del _cls
