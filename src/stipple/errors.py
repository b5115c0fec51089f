"""Errors users see, each with the exit code the CLI returns for it.

Every failure that is the user's to fix (a bad flag, a broken file, no driver) is raised as one
of these; the CLI prints ``error: <message>`` and exits with ``exit_code``. Anything else that
escapes is a bug in stipple.
"""

from __future__ import annotations


class StippleError(Exception):
    """Base class: a one-line message meant for the user."""

    exit_code = 1


class UsageError(StippleError):
    """A flag or option value that cannot be used (bad size, unknown style, bad vector)."""

    exit_code = 2


class InputError(StippleError):
    """Input data that cannot be read or rendered (missing, unknown format, corrupt, empty)."""

    exit_code = 3


class GPUError(StippleError):
    """No usable OpenGL driver, or a request beyond what the driver can do."""

    exit_code = 4


class OutputError(StippleError):
    """The output file cannot be written (missing folder, no permission)."""

    exit_code = 5


class VolumeWarning(UserWarning):
    """Something about a volume the user should know, that does not stop the render
    (downsampling beyond the driver's 3D texture size, ranges that hold no voxel)."""
