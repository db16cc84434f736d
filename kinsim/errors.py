"""Every exception kinsim raises, in one place.

Every user mistake raises a subclass of :class:`KinsimError`. Each carries the data that
explains it, and its message names the file (or argument), the field and what was
expected, so that the CLI can print it on one line and exit with status 2. Errors about an
argument of a Python call also derive from :class:`ValueError`, as Python users expect.
"""

from __future__ import annotations

from pathlib import Path


class KinsimError(Exception):
    """Root of every error kinsim raises for a mistake of its user."""


class FileFieldError(KinsimError):
    """A value in a file (model or scenario) is wrong.

    Attributes:
        path: The file, as given by the user.
        field: Dotted path of the offending field, e.g. ``joints[3].limits``; empty for
            file-level problems (unreadable file, TOML syntax).
        reason: What was expected, in words.
    """

    def __init__(self, path: str | Path, field: str, reason: str) -> None:
        self.path = str(path)
        self.field = field
        self.reason = reason
        where = f"{self.path}: {field}" if field else self.path
        super().__init__(f"{where}: {reason}")


class ModelFileError(FileFieldError):
    """A robot or linkage model file (TOML) is malformed or inconsistent."""


class ScenarioError(FileFieldError):
    """A scenario file (TOML) is malformed or inconsistent."""


class SweepError(FileFieldError):
    """A sweep file (TOML) is malformed, or one of its variants is not a valid scenario."""


class MeasurementError(FileFieldError):
    """A measurements file (CSV of joint readings and measured tool poses) is malformed, or
    its measurements cannot calibrate the robot (too few, all at one configuration).

    ``field`` names the line (``line 7``) or the column where one is to blame."""


class ParameterError(KinsimError, ValueError):
    """An argument or field of a kinsim object is out of range or of the wrong kind.

    Attributes:
        field: What is wrong, e.g. ``DHRow.alpha`` or ``SimSettings.timestep``.
        reason: What was expected, in words.
    """

    def __init__(self, field: str, reason: str) -> None:
        self.field = field
        self.reason = reason
        super().__init__(f"{field}: {reason}")


class SettingsError(ParameterError):
    """A physics setting (:class:`kinsim.physics.settings.SimSettings`, an obstacle) is
    out of range."""


class UsageError(KinsimError):
    """A command-line argument is malformed."""


class UnknownRobotError(KinsimError):
    """A robot name is neither a built-in model nor a readable model file.

    Attributes:
        name: The name or path that was asked for.
        known: The built-in model names.
        searched: Where a name was looked for, in words (empty for a path).
    """

    def __init__(self, name: str, known: list[str], searched: str = "") -> None:
        self.name = name
        self.known = known
        self.searched = searched
        super().__init__(
            f"{name}: no such robot; expected a built-in name ({', '.join(known)}) "
            "or the path of a model .toml file" + (f"; {searched}" if searched else "")
        )


class ShapeError(KinsimError, ValueError):
    """An array argument has the wrong shape (e.g. ``q`` of the wrong length).

    Attributes:
        argument: Name of the argument.
        expected: The expected shape, in words.
        got: The shape that was given.
    """

    def __init__(self, argument: str, expected: str, got: tuple[int, ...]) -> None:
        self.argument = argument
        self.expected = expected
        self.got = got
        super().__init__(f"{argument}: expected shape {expected}, got {got}")


class TargetError(KinsimError, ValueError):
    """An IK target or reference is not what IK takes (a finite rigid 4x4 transform)."""


class UnreachableError(KinsimError):
    """A target that had to be reached lies outside the workspace."""


class SimulationError(KinsimError):
    """The MuJoCo simulation diverged or warned.

    Attributes:
        time: Simulation time [s] at which the problem was detected.
        joint: Name of the joint most affected, or ``""`` if unknown.
        warning: MuJoCo's warning name (e.g. ``mjWARN_BADQACC``).
    """

    def __init__(self, message: str, time: float, joint: str = "", warning: str = "") -> None:
        self.time = time
        self.joint = joint
        self.warning = warning
        super().__init__(message)


class BuildCheckError(KinsimError):
    """A committed model file differs from what its table generates.

    Attributes:
        paths: The stale files.
    """

    def __init__(self, paths: list[Path]) -> None:
        self.paths = paths
        names = ", ".join(str(p) for p in paths)
        super().__init__(f"{names}: differs from what its table generates; run `kinsim build`")


class RecordingError(KinsimError):
    """A recording cannot be written, read or shown (missing file, not an .rrd, no viewer)."""


class RemoteError(KinsimError):
    """A run in a worker process (a parallel ``kinsim run``, a sweep) stopped on one of
    the errors above; the message is that error's (which may not cross processes)."""
