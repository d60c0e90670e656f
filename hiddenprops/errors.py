"""The project's exceptions.

Every error a user can cause with their input is a :class:`HiddenPropsError`; the CLI prints its
message on one line and exits non-zero, without a traceback.  Messages name the file and the problem.
"""


class HiddenPropsError(Exception):
    """Base class of all hiddenprops errors."""


class ParameterError(HiddenPropsError, ValueError):
    """A parameter or option has an invalid value."""


class RecordingError(HiddenPropsError):
    """A recording (recording.toml, F/T log, audio file) cannot be read or makes no sense."""


class CalibrationError(HiddenPropsError):
    """A calibration file is missing, malformed, or lacks a needed key."""


class PlannerError(HiddenPropsError):
    """A planner cannot be found, loaded or run."""


class PlannerOutputError(PlannerError):
    """A planner's answer cannot be parsed into legal actions."""


class SensorTimeoutError(HiddenPropsError, TimeoutError):
    """A live sensor did not answer in time."""


def first_line(exc: BaseException) -> str:
    """The first line of an exception's message, or its type name when it has none (for
    one-line errors that wrap a library's exception)."""
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__
