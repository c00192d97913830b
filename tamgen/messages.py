"""What a command tells its user about its work ("wrote X"), in one place.

Every command reports what it wrote on **stderr**, never stdout: stdout is kept
for data a user pipes or parses (``inspect --json``, ``models``), so that
``tamgen render ... | something`` or ``tamgen inspect --json p > r.json`` never
mixes a status line into the data. ``-q/--quiet`` silences these messages and
progress bars; it never silences a warning (:func:`warn`).
"""

from __future__ import annotations

import click


def say(text: str, quiet: bool = False) -> None:
    """Report what was done (``wrote mypack: ...``) on stderr, unless ``quiet``."""
    if not quiet:
        click.echo(text, err=True)


def warn(text: str) -> None:
    """A warning: always on stderr, whatever ``--quiet``."""
    click.echo(f"tamgen: warning: {text}", err=True)
