"""Errors that reach a user as one line, with no traceback."""

from __future__ import annotations


class TamgenError(Exception):
    """A failure a user can act on: the message names the problem and the fix.

    The command line prints ``tamgen: error: <message>`` and exits with 1.

    One rule decides the exit code (README, "A tour of the command line"): **2,
    a usage mistake**, when the command line itself is wrong: an option, value,
    command, file or folder it names that is not there, or options that do not
    go together (nothing is read or written); **1, a failure**, when what it
    names is there but cannot be read or done (a broken mesh or pack, an output
    that exists, no OpenGL, a pack that fails ``inspect``).
    """


class UsageMistake(TamgenError):
    """The command line is wrong as written (exit 2); see :class:`TamgenError`."""

    exit_code = 2


class InputNotFoundError(UsageMistake):
    """A file, folder or name given as an input does not exist (exit 2)."""


class PackError(TamgenError):
    """A pack folder is missing, incomplete or inconsistent."""


class PackNotFoundError(PackError, InputNotFoundError):
    """The pack named does not exist, as a folder or a bundled pack (exit 2)."""


class OutputExistsError(TamgenError):
    """An output already exists and ``force`` was not given."""


class ParameterError(UsageMistake):
    """A generator parameter is out of range or unknown: a usage mistake (exit 2)."""


class NotOwnedError(OutputExistsError):
    """``force`` was given, but the output holds something tamgen did not write."""
