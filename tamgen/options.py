"""Options every writing command shares, so that ``--force`` and ``-q`` mean one thing."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import click

QUIET_HELP = "No progress bar or summary (warnings still go to stderr)."
FORCE_HELP = "Replace an existing output, if tamgen wrote it (or it is empty)."


def quiet_option(help: str = QUIET_HELP) -> Callable[[Any], Any]:
    """``-q/--quiet``: silences progress and summaries, never a warning."""
    return click.option("-q", "--quiet", is_flag=True, help=help)


def force_option() -> Callable[[Any], Any]:
    """``--force``: replace an output only if tamgen wrote it (see tamgen.ownership)."""
    return click.option("--force", is_flag=True, help=FORCE_HELP)
