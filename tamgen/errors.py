"""Errors that reach a user as one line, with no traceback."""

from __future__ import annotations


class TamgenError(Exception):
    """A failure a user can act on: the message names the problem and the fix.

    The command line prints ``tamgen: error: <message>`` and exits with 1.
    """


class PackError(TamgenError):
    """A pack folder is missing, incomplete or inconsistent."""


class OutputExistsError(TamgenError):
    """An output already exists and ``force`` was not given."""


class ParameterError(TamgenError):
    """A generator parameter is out of range or unknown: a usage mistake (exit 2)."""

    exit_code = 2


class NotOwnedError(OutputExistsError):
    """``force`` was given, but the output holds something tamgen did not write."""
