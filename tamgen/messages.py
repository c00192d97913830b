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

import click

from .progress import end_bar_line, on_terminal

_quiet = False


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
