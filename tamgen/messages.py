"""What a command tells its user about its work ("wrote X"), in one place.

Every command reports what it wrote on **stderr**, never stdout: stdout is kept
for data a user pipes or parses (``inspect --json``, ``models``), so that
``tamgen render ... | something`` or ``tamgen inspect --json p > r.json`` never
mixes a status line into the data. ``-q/--quiet`` silences these messages and
progress bars; it never silences a warning (:func:`warn`).

A :func:`notice` is for slow work deep inside a command that the user did not
ask for (a first-run compile); the running command's ``--quiet`` reaches it
through :func:`set_quiet`, which the shared ``-q`` option calls.
"""

from __future__ import annotations

import os
import time

import click

from .progress import end_bar_line, on_terminal

_quiet = False
# When this module was first imported: the start of the clock where /proc is missing.
_IMPORTED = time.monotonic()


def waited() -> float:
    """Seconds since this process started: what a command's user has waited so far.

    A summary line reports this ("wrote p: ..., 1.3 s"), not the time of its main
    step, which would leave out the imports and a first run's kernel compile.  On
    Linux the process's start comes from /proc (10 ms steps); elsewhere the clock
    starts when tamgen's messages were first imported, early in any command.
    """
    try:
        with open("/proc/self/stat", "rb") as stat, open("/proc/uptime", "rb") as uptime:
            # The process name (field 2) may hold spaces: fields are counted after it.
            started = int(stat.read().rsplit(b")", 1)[1].split()[19])
            since_boot = float(uptime.read().split()[0])
        return max(0.0, since_boot - started / os.sysconf("SC_CLK_TCK"))
    except (OSError, ValueError, IndexError, AttributeError):
        return time.monotonic() - _IMPORTED


def say(text: str, quiet: bool = False) -> None:
    """Report what was done (``wrote mypack: ...``) on stderr, unless ``quiet``."""
    if not quiet:
        click.echo(text, err=True)


def warn(text: str) -> None:
    """A warning: always on stderr, whatever ``--quiet``."""
    click.echo(f"tamgen: warning: {text}", err=True)


def set_quiet(value: bool) -> None:
    """Record the running command's ``-q/--quiet`` for :func:`notice`."""
    global _quiet
    _quiet = bool(value)


def is_quiet() -> bool:
    """Whether the running command was given ``-q/--quiet``."""
    return _quiet


def notice(text: str) -> None:
    """A one-off notice on stderr about a wait the user did not ask for.

    Shown only on a terminal, like the progress bars (a log or a pipe gets
    nothing), and never under ``--quiet``.
    """
    if not _quiet and on_terminal():
        # An open progress bar's line is ended first, or the notice runs on after it.
        click.echo(f"{end_bar_line()}tamgen: {text}", err=True)
