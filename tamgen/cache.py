"""tamgen's on-disk cache of derived data (surface direction fields and coordinates,
and the generator's compiled kernels).

Entries live under ``$XDG_CACHE_HOME/tamgen`` (``~/.cache/tamgen`` when the
variable is unset or not an absolute path, as the XDG base directory spec
says), one ``.npz`` file per entry, named by a SHA-256 of everything the
entry depends on: the input arrays' bytes, the parameters and the version of
the code that computed it.  A changed mesh, parameter or algorithm therefore
gets a new key and never reads a stale entry.  Every entry also stores its
own key and is written to a temporary sibling and renamed into place, so a
torn, truncated or foreign file is detected on load, reported as a miss and
recomputed, never trusted.

Only the few lines of XDG logic that Linux needs are here (no platformdirs):
other platforms get the same ``~/.cache/tamgen`` unless ``XDG_CACHE_HOME``
says otherwise.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

SUFFIX = ".npz"
_KEY_FIELD = "__cache_key__"


def cache_dir() -> Path:
    """The folder tamgen caches into: ``$XDG_CACHE_HOME/tamgen`` or ``~/.cache/tamgen``."""
    base = os.environ.get("XDG_CACHE_HOME", "")
    root = Path(base) if base and os.path.isabs(base) else Path.home() / ".cache"
    return root / "tamgen"


def cache_key(kind: str, version: str, arrays: Mapping[str, np.ndarray],
              params: Mapping[str, Any]) -> str:
    """A content key: SHA-256 of ``kind``, ``version``, the arrays' bytes and ``params``.

    Parameters
    ----------
    kind : str
        What is cached (also the first part of the file name), e.g. ``surface``.
    version : str
        Version of the code computing the entry; bump it when results change.
    arrays : mapping of str to ndarray
        Input arrays; their dtype, shape and bytes all enter the key.
    params : mapping
        JSON-serialisable parameters.
    """
    h = hashlib.sha256()
    h.update(f"{kind}\0{version}\0".encode())
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}:{a.dtype.str}:{a.shape}\0".encode())
        h.update(a.data)
    h.update(json.dumps(params, sort_keys=True, default=str).encode())
    return f"{kind}-{h.hexdigest()[:40]}"


def kernels_dir() -> Path:
    """Where numba caches the generator's compiled kernels (:mod:`tamgen.kernels`)."""
    return cache_dir() / "kernels"


def entry_path(key: str) -> Path:
    return cache_dir() / f"{key}{SUFFIX}"


def load(key: str) -> dict[str, np.ndarray] | None:
    """The arrays stored under ``key``, or None when absent, corrupt or not this key's.

    A corrupt entry is deleted so that the recomputed one replaces it.
    """
    path = entry_path(key)
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            if _KEY_FIELD not in data.files or str(data[_KEY_FIELD]) != key:
                raise ValueError("key mismatch")
            return {name: data[name] for name in data.files if name != _KEY_FIELD}
    except Exception:  # a corrupt file can raise anything from zipfile's, zlib's or numpy's parsers
        with contextlib.suppress(OSError):
            path.unlink()
        return None


def store(key: str, arrays: Mapping[str, np.ndarray]) -> Path | None:
    """Write ``arrays`` under ``key`` atomically; None (and no error) if the cache is unwritable.

    A cache is an optimisation: a read-only home or a full disk must not stop a render.
    """
    folder = cache_dir()
    tmp = None
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{key}.tmp-", suffix=SUFFIX, dir=folder)
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **{_KEY_FIELD: np.array(key)}, **arrays)
        path = entry_path(key)
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path, ignore_errors=True)  # a folder in its place: never a hit again
        os.replace(tmp, path)
        return path
    except OSError:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        return None


def entries() -> list[Path]:
    """Every cache entry file (and leftover temporary file) tamgen wrote, compiled
    kernels included."""
    folder = cache_dir()
    if not folder.is_dir():
        return []
    kernels = kernels_dir()
    compiled = [p for p in kernels.rglob("*") if p.is_file()] if kernels.is_dir() else []
    return sorted([p for p in folder.iterdir() if p.is_file() and p.name.endswith(SUFFIX)]
                  + compiled)


def clear() -> tuple[int, int]:
    """Delete every entry tamgen wrote; return (files removed, bytes freed).

    Only ``*.npz`` files directly in the cache folder and the compiled kernels
    under ``kernels/`` are removed: anything else someone put there is left alone.
    """
    count = size = 0
    for path in entries():
        with contextlib.suppress(OSError):
            n = path.stat().st_size
            path.unlink()
            count += 1
            size += n
    kernels = kernels_dir()
    if kernels.is_dir():
        for folder in sorted((p for p in kernels.rglob("*") if p.is_dir()), reverse=True):
            with contextlib.suppress(OSError):
                folder.rmdir()
    for folder in (kernels, cache_dir()):
        with contextlib.suppress(OSError):
            folder.rmdir()  # only succeeds when nothing else is left
    return count, size


def info() -> dict[str, Any]:
    """Where the cache is, how many entries it holds and their total size in bytes."""
    files = entries()
    total = 0
    for p in files:
        with contextlib.suppress(OSError):
            total += p.stat().st_size
    return {"path": str(cache_dir()), "entries": len(files), "bytes": total}


def human_size(n: int) -> str:
    for unit in ("bytes", "KB", "MB", "GB"):
        if n < 1024 or unit == "GB":
            return f"{n} {unit}" if unit == "bytes" else f"{n:.1f} {unit}"
        n /= 1024.0
    return f"{n:.1f} GB"


__all__ = ["cache_dir", "cache_key", "clear", "entries", "info", "kernels_dir", "load",
           "store"]
