"""Options every writing command shares, so that ``--force`` and ``-q`` mean one thing."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import click

QUIET_HELP = "No progress bar or summary (warnings still go to stderr)."
FORCE_HELP = "Replace an existing output, if tamgen wrote it (or it is empty)."


def quiet_option(help: str = QUIET_HELP) -> Callable[[Any], Any]:
    """``-q/--quiet``: silences progress and summaries, never a warning.

    The value also reaches :func:`tamgen.messages.notice` (a first-run
    compile's notice), which no command passes it to.
    """
    return click.option("-q", "--quiet", is_flag=True, help=help, callback=_record_quiet)


def _record_quiet(ctx: click.Context, param: click.Parameter, value: bool) -> bool:
    from ..messages import set_quiet

    set_quiet(value)
    return value


def force_option() -> Callable[[Any], Any]:
    """``--force``: replace an output only if tamgen wrote it (see tamgen.ownership)."""
    return click.option("--force", is_flag=True, help=FORCE_HELP)
