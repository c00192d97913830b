"""One progress bar style for every long job (``--quiet`` turns it off).

This module owns what the terminal shows of a running command's progress:
whether stderr is a terminal at all, and whether a bar's line is open.
:mod:`tamgen.messages` prints through it, never the other way round.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator
from typing import Protocol

import click

# A bar's line is on screen without its newline (click redraws it in place).
_line_open = False


def on_terminal() -> bool:
    """Whether stderr is a terminal (notices and progress bars only show there)."""
    return sys.stderr.isatty()


class Progress(Protocol):
    def update(self, n_steps: int, current_item: object = None) -> None: ...


class _Drawn:
    """A click bar whose updates mark its line as open (see :func:`end_bar_line`)."""

    def __init__(self, bar: Progress) -> None:
        self._bar = bar

    def update(self, n_steps: int, current_item: object = None) -> None:
        global _line_open
        self._bar.update(n_steps, current_item)
        _line_open = True


class _Silent:
    def update(self, n_steps: int, current_item: object = None) -> None:
        pass


@contextlib.contextmanager
def progress_bar(length: int, label: str, quiet: bool = False) -> Iterator[Progress]:
    """A progress bar on stderr with ``length`` steps, or a silent stand-in.

    Parameters
    ----------
    length : int
        Number of steps the job will report through ``update``.
    label : str
        What the job is doing, shown before the bar.
    quiet : bool
        Show nothing (nothing is shown off a terminal either).
    """
    if quiet or not on_terminal():
        # Off a terminal a bar is only noise in a log; the command's summary says enough.
        yield _Silent()
        return
    global _line_open
    with click.progressbar(length=length, label=label, file=sys.stderr,
                           show_eta=True, show_percent=True, width=30) as bar:
        _line_open = True  # drawn at 0% on entering
        try:
            yield _Drawn(bar)
        finally:
            _line_open = False  # click ends the line on leaving


def end_bar_line() -> str:
    """What a line printed now must start with: a newline if a bar's line is open.

    The bar is drawn again on a line of its own at its next update.
    """
    global _line_open
    lead = "\n" if _line_open else ""
    _line_open = False
    return lead
