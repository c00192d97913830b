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


def unicode_text(ctx: click.Context, param: click.Parameter, value: str | None) -> str | None:
    """A text option kept in a file (``--name``): refused when it is not Unicode text.

    Bytes of a command line that are not UTF-8 come in as lone surrogates, which
    no UTF-8 file can hold: the manifest's write failed after the whole pack was made.
    """
    if value is not None:
        try:
            value.encode("utf-8")
        except UnicodeEncodeError:
            shown = value.encode("utf-8", "surrogateescape").decode("utf-8", "backslashreplace")
            raise click.BadParameter(f'"{shown}" is not UTF-8 text; give the name in UTF-8',
                                     ctx=ctx, param=param) from None
    return value


def parse_smooth_angle(ctx: click.Context, param: click.Parameter,
                       value: str | None) -> float | None:
    """``--smooth-angle DEG`` (render, view, export): degrees 0..180, or None for the default."""
    if value is None:
        return None
    from tamgen.render.mesh.normals import check_smooth_angle

    try:
        return check_smooth_angle(value)
    except ValueError as exc:
        raise click.BadParameter(str(exc)) from None
