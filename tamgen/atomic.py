"""Write outputs so that nothing is ever half-written, and ``force`` replaces only tamgen's own.

Everything is written into a temporary sibling of the target and renamed
into place at the end. An existing target is replaced only with ``force``, and
only when it holds nothing but what tamgen wrote (see :mod:`tamgen.ownership`):
a folder written by :func:`atomic_dir` carries a record of its files, so a
user's file added inside it, or any folder tamgen did not write, is refused
with one line instead of deleted.

Every writer of an output goes through these three::

    target = check_target(out, force)          # early: refuse before the slow work
    with atomic_dir(out, force, kind="pack") as tmp:   # a folder
        ...write files into tmp...
    with atomic_file(out, force) as tmp:       # a single file (embed the signature,
        ...write tmp...                        # see tamgen.ownership.png_info)
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from .errors import (
    InputNotFoundError,
    NotOwnedError,
    OutputExistsError,
    ParameterError,
    TamgenError,
)
from .ownership import not_owned_reason, owned_by_tamgen, write_record

__all__ = ["atomic_dir", "atomic_file", "check_target", "owned_by_tamgen"]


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
            raise NotOwnedError(f"{target} {reason}; --force (force=True) replaces only tamgen's "
                                "own output, "
                                "so move those files out or choose another output")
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
        old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old-", dir=target.parent))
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
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.tmp-", dir=parent))
    try:
        yield tmp
        write_record(tmp, kind)
        os.chmod(tmp, 0o755)
        _recheck(target, force, True)
        _replace(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


@contextlib.contextmanager
def atomic_file(target: str | os.PathLike, force: bool = False) -> Iterator[Path]:
    """Yield a temporary file path beside ``target``; rename it into place on success.

    ``force`` replaces an existing ``target`` only if tamgen wrote it: the writer
    embeds :data:`tamgen.ownership.SIGNATURE` in the file's metadata.
    """
    target = check_target(target, force, folder=False)
    parent = Path(os.path.abspath(target)).parent
    fd, name = tempfile.mkstemp(prefix=f".{target.name}.tmp-", suffix=target.suffix, dir=parent)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o644)
        _recheck(target, force, False)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise
