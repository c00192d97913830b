"""Write outputs so that nothing is ever half-written, and ``force`` replaces only tamgen's own.

Everything is written into a temporary sibling of the target and renamed
into place at the end. An existing target is replaced only with ``force``, and
only when it holds nothing but what tamgen wrote (see :mod:`tamgen.ownership`):
a folder written by :func:`atomic_dir` carries a record of its files, so a
user's file added inside it, or any folder tamgen did not write, is refused
with one line instead of deleted.

A temporary name carries the writing process's id (``.NAME.tmp-PID-XXXXXXXX``,
``.NAME.old-PID-XXXXXXXX``), so a later run can tell the leftovers of a run that
was killed (SIGKILL, a power cut) from those of a run still going:
:func:`recover_leftovers`, called by :func:`check_target`, puts back an output
that a kill between the folder swap's two renames left aside, removes the rest,
and says so.  A write that fails (a full disk, a read-only folder) ends in one
line naming the output and the fix (:func:`write_failure`), with nothing written.

Every writer of an output goes through these three::

    target = check_target(out, force)          # early: refuse before the slow work
    with atomic_dir(out, force, kind="pack") as tmp:   # a folder
        ...write files into tmp...
    with atomic_file(out, force) as tmp:       # a single file (embed the signature,
        ...write tmp...                        # see tamgen.ownership.png_info)
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

from .errors import (
    InputNotFoundError,
    NotOwnedError,
    OutputExistsError,
    ParameterError,
    TamgenError,
)
from .ownership import not_owned_reason, owned_by_tamgen, seal_file, write_record

__all__ = ["atomic_dir", "atomic_file", "check_target", "owned_by_tamgen", "recover_leftovers",
           "temp_prefix", "write_failure"]

# A temporary sibling: ".NAME.tmp-PID-" or ".NAME.old-PID-" and tempfile's random part.
_LEFTOVER_RE = re.compile(r"\.(?P<name>.+)\.(?P<kind>tmp|old)-(?:(?P<pid>\d+)-)?[a-z0-9_]{8}"
                          r"(?:\.[^./]*)?")
# The errors that mean the place cannot take the output (rather than a bug).
_SPACE = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)


def write_failure(exc: OSError, out: str | os.PathLike) -> TamgenError:
    """The one line a failed write ends in: what could not be written, why, and the fix.

    Shared by every writer (export, generate, bake, render, demo, batch).
    """
    reason = exc.strerror or str(exc)
    if exc.errno in _SPACE:
        fix = "free some space or choose another output"
    elif exc.errno in (errno.EROFS, errno.EACCES, errno.EPERM):
        fix = "choose an output in a folder you can write to"
    else:
        fix = "choose another output"
    return TamgenError(f"could not write {out} ({reason}); nothing was written, {fix}")


def temp_prefix(target: Path, kind: str) -> str:
    """The start of a temporary sibling's name: ``.NAME.tmp-PID-`` (or ``old``)."""
    return f".{target.name}.{kind}-{os.getpid()}-"


def _alive(pid: int) -> bool:
    from .signals import process_alive

    # This very process: a write in progress, never a leftover.
    return pid == os.getpid() or process_alive(pid)


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()


def recover_leftovers(target: str | os.PathLike, quiet: bool = False) -> list[str]:
    """Clean up after a run that was killed while writing ``target``; say what was done.

    A kill between the folder swap's two renames leaves ``target`` missing, the
    previous output in ``.NAME.old-*/x`` and the new one in ``.NAME.tmp-*``: the
    previous output is moved back.  Every other temporary sibling of ``target``
    that a dead process left is removed.  Those of a process still running
    (another tamgen writing the same output) are left alone.

    Returns
    -------
    list of str
        What was done, one phrase each (also printed as a warning unless ``quiet``).
    """
    target = Path(target)
    parent = Path(os.path.abspath(target)).parent
    try:
        names = [e.name for e in os.scandir(parent)
                 if e.name.startswith((f".{target.name}.tmp-", f".{target.name}.old-"))]
    except OSError:
        return []
    done: list[str] = []
    for name in sorted(names, key=lambda n: ".old-" not in n):  # an old output first
        match = _LEFTOVER_RE.fullmatch(name)
        if match is None or match["name"] != target.name:
            continue
        if match["pid"] is not None and _alive(int(match["pid"])):
            continue
        leftover = parent / name
        moved_aside = leftover / "x"
        if (match["kind"] == "old" and os.path.lexists(moved_aside)
                and not os.path.lexists(target)):
            try:
                os.rename(moved_aside, target)
                done.append(f"put back {target}, which an interrupted run had moved aside")
            except OSError:
                continue
        _remove(leftover)
        if not os.path.lexists(leftover):
            done.append(f"removed {name}, left by an interrupted run")
    if done and not quiet:
        from .messages import warn

        warn("; ".join(done))
    return done


def _holds_cwd(target: Path) -> bool:
    absolute = Path(os.path.abspath(target))
    cwd = Path(os.getcwd())
    return absolute == cwd or absolute in cwd.parents


def check_target(target: str | os.PathLike, force: bool, folder: bool | None = None) -> Path:
    """Refuse ``target`` unless it is new, or ``force`` and tamgen's own; return it as a Path.

    Parameters
    ----------
    target : path-like
        The output to write.
    force : bool
        Whether an existing output may be replaced (only if tamgen wrote it).
    folder : bool, optional
        True when the output is a folder, False when it is a file: an existing
        output of the other kind is refused, whatever ``force``.

    Raises
    ------
    ParameterError
        ``target`` is the current folder or holds it (it cannot be swapped out).
    OutputExistsError
        ``target`` exists and ``force`` is False.
    NotOwnedError
        ``force`` is True but ``target`` holds something tamgen did not write.
    TamgenError
        The folder ``target`` goes into does not exist.
    """
    target = Path(target)
    recover_leftovers(target)
    if _holds_cwd(target):
        raise ParameterError(f"the output {target} is the folder you are in (or holds it); "
                             "tamgen writes a new folder and moves it into place, so name a "
                             "new one, e.g. mypack")
    if folder is True and target.exists() and not target.is_dir():
        raise TamgenError(f"{target} is a file, and the output is a folder; choose another "
                          "output name")
    if folder is False and target.is_dir():
        raise TamgenError(f"{target} is a folder; give a file name for the output")
    if target.exists() or target.is_symlink():
        if not force:
            raise OutputExistsError(f"{target} already exists; choose another output, or "
                                    "replace it with --force (force=True in Python)")
        reason = not_owned_reason(target)
        if reason is not None:
            fix = ("move those files out" if target.is_dir() and not target.is_symlink()
                   else "move it aside")
            raise NotOwnedError(f"{target} {reason}; --force (force=True) replaces only tamgen's "
                                f"own output, so {fix} or choose another output")
    parent = Path(os.path.abspath(target)).parent
    if not parent.is_dir():
        shown = target.parent if str(target.parent) not in ("", ".") else parent
        if parent.exists():
            raise TamgenError(f"{shown} is a file, not a folder; give an output inside a folder")
        raise InputNotFoundError(f"the folder {shown} does not exist; create it first")
    return target


def _replace(tmp: Path, target: Path) -> None:
    if target.is_dir() and not target.is_symlink():
        # Move the old tree aside first so that a failure leaves either the old
        # or the new tree in place, never a mix.
        old = Path(tempfile.mkdtemp(prefix=temp_prefix(target, "old"), dir=target.parent))
        os.rename(target, old / "x")
        try:
            os.rename(tmp, target)
        except BaseException:
            os.rename(old / "x", target)
            raise
        finally:
            shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(tmp, target)


def _recheck(target: Path, force: bool, folder: bool) -> None:
    # The slow work ran after check_target: look again right before replacing.
    if target.exists() or target.is_symlink():
        check_target(target, force, folder=folder)


@contextlib.contextmanager
def atomic_dir(target: str | os.PathLike, force: bool = False,
               kind: str = "output") -> Iterator[Path]:
    """Yield a temporary folder beside ``target``; record its files and rename it into place.

    Parameters
    ----------
    target : path-like
        The folder to create.
    force : bool
        Replace an existing ``target``, if it is empty or holds only what tamgen wrote.
    kind : str
        What the folder is (``"pack"``, ``"gallery"``, ...), kept in its record.

    Raises
    ------
    OutputExistsError, NotOwnedError, ParameterError, TamgenError
        As :func:`check_target`, before anything is written.
    """
    target = check_target(target, force, folder=True)
    parent = Path(os.path.abspath(target)).parent
    tmp = _created(lambda: Path(tempfile.mkdtemp(prefix=temp_prefix(target, "tmp"), dir=parent)),
                   target)
    try:
        yield tmp
        write_record(tmp, kind)
        os.chmod(tmp, 0o755)
        _recheck(target, force, True)
        _replace(tmp, target)
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        if _is_write_failure(exc, tmp):
            raise write_failure(exc, target) from None
        raise
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


@contextlib.contextmanager
def atomic_file(target: str | os.PathLike, force: bool = False) -> Iterator[Path]:
    """Yield a temporary file path beside ``target``; rename it into place on success.

    ``force`` replaces an existing ``target`` only if tamgen wrote it unchanged
    since: the writer embeds :data:`tamgen.ownership.SIGNATURE` in the file's
    metadata, and the digest of the finished file is sealed into it here.
    """
    target = check_target(target, force, folder=False)
    parent = Path(os.path.abspath(target)).parent

    def create() -> Path:
        fd, name = tempfile.mkstemp(prefix=temp_prefix(target, "tmp"), suffix=target.suffix,
                                    dir=parent)
        os.close(fd)
        return Path(name)

    tmp = _created(create, target)
    try:
        yield tmp
        seal_file(tmp)
        os.chmod(tmp, 0o644)
        _recheck(target, force, False)
        os.replace(tmp, target)
    except OSError as exc:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        if _is_write_failure(exc, tmp):
            raise write_failure(exc, target) from None
        raise
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise


def _created(create: Callable[[], Path], target: Path) -> Path:
    """The temporary sibling ``create`` makes, with no moment at which a signal leaves it.

    A Ctrl-C, SIGTERM or SIGHUP that landed after the folder existed but before the
    writer's clean-up was in place left it behind (the kill tests caught it): the
    signal is held while it is made, and if one came, the new sibling is removed
    before the interrupt goes on.
    """
    from .signals import interrupts_held

    made: list[Path] = []
    try:
        with interrupts_held():
            made.append(create())
    except OSError as exc:
        raise write_failure(exc, target) from None
    except BaseException:
        for path in made:
            _remove(path)
        raise
    return made[0]


def _is_write_failure(exc: OSError, tmp: Path) -> bool:
    """Whether ``exc`` is the place refusing the output (full, read-only) while writing ``tmp``.

    Other errors (a mesh that cannot be read inside the block) keep their own message.
    """
    if exc.errno in (*_SPACE, errno.EROFS, errno.EIO):
        return True
    if exc.errno in (errno.EACCES, errno.EPERM):
        written = {exc.filename, getattr(exc, "filename2", None)}
        return any(isinstance(f, (str, os.PathLike)) and
                   os.path.abspath(f).startswith(os.path.abspath(tmp)) for f in written)
    return False
