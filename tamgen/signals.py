"""Signals that end a command: SIGTERM and SIGHUP end it as Ctrl-C does.

Ctrl-C raises KeyboardInterrupt wherever the command is, and every writer
cleans up on the way out (:mod:`tamgen.atomic` removes its temporary folder).
A ``kill`` (SIGTERM) or a closed terminal (SIGHUP) used to end the process at
once and leave those folders behind; :func:`interrupts_from_signals` makes them
raise :class:`Interrupted`, a KeyboardInterrupt, so the same clean-up runs and
the command exits with 128 + the signal's number (143, 129), as a shell expects.

:func:`interrupt_of` finds the interrupt behind an error that wraps it: numba's
dispatcher turns a Ctrl-C that lands inside a compiled kernel into
``SystemError: CPUDispatcher(...) returned a result with an exception set``.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import signal
import sys
import threading
from collections.abc import Iterator
from types import ModuleType

# The signals that end a command cleanly, besides SIGINT (Ctrl-C).
ENDING = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name))


class Interrupted(KeyboardInterrupt):
    """A command ended by a signal other than Ctrl-C (SIGTERM, SIGHUP).

    Attributes
    ----------
    signum : int
        The signal's number; the command exits with ``128 + signum``.
    """

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def exit_code(interrupt: KeyboardInterrupt) -> int:
    """128 + the signal's number: 130 for Ctrl-C, 143 for SIGTERM, 129 for SIGHUP."""
    return 128 + getattr(interrupt, "signum", signal.SIGINT)


def describe(interrupt: KeyboardInterrupt) -> str:
    """What ended the command, for its last line."""
    signum = getattr(interrupt, "signum", signal.SIGINT)
    if signum == getattr(signal, "SIGTERM", None):
        return "terminated (SIGTERM)"
    if signum == getattr(signal, "SIGHUP", None):
        return "hung up (SIGHUP)"
    return "interrupted"


def interrupt_of(exc: BaseException | None) -> KeyboardInterrupt | None:
    """The KeyboardInterrupt ``exc`` is, or that caused it (``__cause__``, ``__context__``)."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


def process_alive(pid: int) -> bool:
    """Whether the process ``pid`` is still running (a zombie, killed but not yet
    reaped by its parent, is not)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # someone else's process
    except (OverflowError, ValueError):
        return False
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            # "pid (name) state ...": the name may hold spaces and parentheses.
            return fh.read().rpartition(b")")[2].split()[:1] != [b"Z"]
    except OSError:
        return True  # no /proc here: kill's answer stands


def _install(handler, signums, keep_ignored: bool = False) -> dict:
    """Set ``handler`` for ``signums`` (those that can be set here); the handlers it
    replaced, for :func:`_restore`.  With ``keep_ignored``, an ignored signal stays so."""
    previous = {}
    for signum in signums:
        with contextlib.suppress(OSError, ValueError, TypeError):
            if keep_ignored and signal.getsignal(signum) in (signal.SIG_IGN, None):
                continue
            previous[signum] = signal.signal(signum, handler)
    return previous


def _restore(previous: dict) -> None:
    for signum, old in previous.items():
        with contextlib.suppress(OSError, ValueError, TypeError):
            signal.signal(signum, old)


@contextlib.contextmanager
def interrupts_from_signals() -> Iterator[None]:
    """Within the block, SIGTERM and SIGHUP raise :class:`Interrupted` (main thread only).

    Only the first such signal raises: a second one during the clean-up it
    started is ignored, so the clean-up finishes (SIGKILL still ends it).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    raised = []

    def handler(signum, frame):
        if not raised:
            raised.append(signum)
            raise Interrupted(signum)

    previous = _install(handler, ENDING)
    try:
        yield
    finally:
        _restore(previous)


@contextlib.contextmanager
def interrupts_held() -> Iterator[None]:
    """Within the block, Ctrl-C, SIGTERM and SIGHUP wait; the first is delivered after it.

    For code that swallows ``KeyboardInterrupt``: trimesh imports its optional
    dependencies under ``except BaseException``, so a Ctrl-C during its import
    (0.6-0.9 s into ``tamgen render``) was caught there and the render went on to
    exit 0.  The held signal is raised again once the block ends, so whatever
    handler was in place before (KeyboardInterrupt, :class:`Interrupted`, the
    default) sees it as if it had just arrived.  Main thread only; a signal that
    was ignored stays ignored.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []

    def hold(signum, frame):
        pending.append(signum)

    previous = _install(hold, (signal.SIGINT, *ENDING), keep_ignored=True)
    try:
        yield
    finally:
        _restore(previous)
        if pending:
            signal.raise_signal(pending[0])


def import_holding_interrupts(name: str) -> ModuleType:
    """``import name`` with :func:`interrupts_held`: for a module whose import swallows
    Ctrl-C (trimesh).  Already imported, it is returned at once."""
    module = sys.modules.get(name)
    if module is not None:
        return module
    with interrupts_held():
        return importlib.import_module(name)


__all__ = ["ENDING", "Interrupted", "describe", "exit_code", "import_holding_interrupts",
           "interrupt_of", "interrupts_from_signals", "interrupts_held", "process_alive"]
