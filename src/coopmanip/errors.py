"""One exception hierarchy for the package: catch :class:`CoopmanipError` to catch them all."""

from __future__ import annotations


class CoopmanipError(Exception):
    """Base class of every error this package raises on purpose."""


class ConfigError(CoopmanipError, ValueError):
    """A user-given value is invalid. The message names the field, the value and what is allowed."""

    def __init__(self, field: str, value: object, allowed: str) -> None:
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field} = {value!r} is invalid: {allowed}")

    def __reduce__(self) -> tuple:
        # (so that one raised in a worker process reaches the parent as itself, not as a
        # BrokenProcessPool: the default pickling calls __init__ with the message alone)
        return (type(self), (self.field, self.value, self.allowed))


class ModelError(CoopmanipError):
    """A robot model cannot be built (missing URDF, frame, unsupported joint type...)."""


class IKError(CoopmanipError):
    """Inverse kinematics could not place an arm's grasp frame on its grasp point."""


class DivergenceError(CoopmanipError):
    """A simulation left its valid region (non-finite or unbounded state, solver warning).

    A diverged run is never scored. ``time_s`` is the simulated time at which it was detected
    and ``where`` names the offending quantity.
    """

    def __init__(self, time_s: float, where: str, detail: str = "") -> None:
        self.time_s = time_s
        self.where = where
        self.detail = detail
        msg = f"simulation diverged at t = {time_s:.4f} s: {where}"
        super().__init__(msg + (f" ({detail})" if detail else ""))


class SavedFileError(CoopmanipError):
    """A saved file cannot be used: missing, cut, corrupted, foreign, without what its reader
    needs, or inconsistent with the files beside it (the message names the file and the fault)."""


class IncompleteError(CoopmanipError):
    """The work asked for could not be finished or there is nothing finished to report (exit
    code 4); whatever was finished is kept."""


#: the command line's exit codes (coopmanip.cli.main)
EXIT_OK, EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_INCOMPLETE = 0, 2, 3, 4
#: coopmanip agents: the team stopped on a lost agent (held by the drivers, not scored)
EXIT_TEAM_STOPPED = 5
