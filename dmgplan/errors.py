"""Exception hierarchy of dmgplan.

Every error the library raises on purpose derives from :class:`DmgplanError`. Two branches tell
a caller (the CLI, a batch script) what kind of failure it is:

- :class:`InputError` -- the user's input is wrong (file, option, config, CSV row). CLI exit 2.
- :class:`InfeasibleError` -- the input is fine but the problem has no solution (target
  unreachable, every plan exceeds a limit). CLI exit 1.

Messages say what was wrong and what to do, in one line.
"""

from __future__ import annotations

__all__ = ["ConfigError", "DmgFormatError", "DmgplanError", "DocumentError", "EmptyDmgError", "InfeasibleError",
           "InputError", "LimitExceededError", "LogFormatError", "MeshError", "UnreachableError"]


class DmgplanError(Exception):
    """Root of all dmgplan errors.

    Parameters
    ----------
    message : str
        What was wrong and what to do, in one line, in terms of the library's own parameters.
    param : str, optional
        The name of the parameter the error is about (``"units"``, ``"shard"``, ``"out"``, ...),
        so that a front end can name its own option for it (the CLI words it as a flag).
    """

    exit_code = 1

    def __init__(self, message: str = "", *, param: str | None = None):
        super().__init__(message)
        self.param = param


class InputError(DmgplanError, ValueError):
    """Bad input from the user: a file, an option, a config key, a CSV row (exit code 2)."""

    exit_code = 2


def mass_error(what: str, value, positive: bool = False) -> InputError:
    """The one wording of a bad mass, wherever it is given: ``"{what} must be a finite number >= 0 kg, got -1"``
    (``> 0`` with ``positive``)."""
    got = f"{value:g}" if isinstance(value, (int, float)) and not isinstance(value, bool) else repr(value)
    return InputError(f"{what} must be a finite number {'> 0' if positive else '>= 0'} kg, got {got}")


def check_mass(value, what: str, positive: bool = False) -> float:
    """``value`` as a float if it is a finite mass (kg) >= 0 (> 0 with ``positive``); else :func:`mass_error`."""
    import math

    try:
        v = float(value)
    except (TypeError, ValueError):
        raise mass_error(what, value, positive) from None
    if isinstance(value, bool) or not math.isfinite(v) or v < 0 or (positive and v == 0):
        raise mass_error(what, value, positive)
    return v


class MeshError(InputError):
    """A mesh file cannot be read or is unusable as a tray."""


class ConfigError(InputError):
    """A tray or gripper YAML file is invalid (wrong key, wrong type, missing file)."""


class DmgFormatError(InputError):
    """A DMG file (JSON or the authors' text format) is malformed or of an unknown version."""


class LogFormatError(InputError):
    """A force-torque log (CSV) is malformed."""


class DocumentError(InputError):
    """A dmgplan document does not validate (wrong schema, wrong structure, inconsistent content)."""


class InfeasibleError(DmgplanError):
    """The problem is well posed but has no solution (exit code 1)."""

    exit_code = 1


class EmptyDmgError(InfeasibleError):
    """The DMG has no node: the gripper cannot grasp the tray anywhere."""


class UnreachableError(InfeasibleError):
    """A target node cannot be reached by a gripper's in-hand path."""


class LimitExceededError(InfeasibleError):
    """Every plan found exceeds an arm's payload force or torque limit."""
