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

The entries' total size is limited (:func:`size_limit`: 2 GB unless
``$TAMGEN_CACHE_LIMIT`` says otherwise, e.g. ``500MB``, ``4G`` or ``0`` for
none): every store evicts the least recently used entries beyond it (a hit
marks its entry used).  Compiled kernels are not entries: they are never
evicted, only cleared.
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

from .limits import OFF, parse_bytes

SUFFIX = ".npz"
_KEY_FIELD = "__cache_key__"
# 2 GB: sixty surface maps of a million faces (about 31 MB each), or thousands of
# smaller ones and packs' threshold maps (about 1 MB at 256 px, 13 MB at 1024 px).
DEFAULT_LIMIT = 2 * 1024**3
LIMIT_VARIABLE = "TAMGEN_CACHE_LIMIT"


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
            arrays = {name: data[name] for name in data.files if name != _KEY_FIELD}
        touch(path)
        return arrays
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
    except OSError:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        return None
    evict(keep=path)
    return path if path.exists() else None


def touch(path: Path) -> None:
    """Mark an entry used now (its modification time is its last use)."""
    with contextlib.suppress(OSError):
        os.utime(path)


def parse_size(text: str) -> int:
    """Bytes from ``text`` such as ``2G``, ``500MB``, ``1.5GB``, ``2GiB`` or ``1e9``
    (:func:`tamgen.limits.parse_bytes`); 0 for ``0``, ``off`` or ``none`` (no limit).

    Raises
    ------
    ValueError
        With the expected form in the message.
    """
    if str(text).strip().lower() in OFF:
        return 0
    try:
        return parse_bytes(text)
    except ValueError:
        raise ValueError(f"cache size {text!r} is not a size like 500MB, 2G or off "
                         "(no limit)") from None


def size_limit() -> int | None:
    """The entries' size limit in bytes: ``$TAMGEN_CACHE_LIMIT`` or :data:`DEFAULT_LIMIT`;
    None for no limit (``0``, ``off``).  A value that is not a size is ignored with the
    default (``tamgen cache info`` says so): a render never fails on its cache."""
    text = os.environ.get(LIMIT_VARIABLE, "")
    try:
        limit = parse_size(text) if text.strip() else DEFAULT_LIMIT
    except ValueError:
        limit = DEFAULT_LIMIT
    return limit or None


def data_entries() -> list[Path]:
    """The cache's entries (``*.npz`` files in its folder; not the compiled kernels)."""
    folder = cache_dir()
    if not folder.is_dir():
        return []
    return sorted(p for p in folder.iterdir() if p.is_file() and p.name.endswith(SUFFIX)
                  and not p.name.startswith("."))


def evict(limit: int | None = None, keep: Path | None = None) -> list[Path]:
    """Delete the least recently used entries until the entries fit ``limit``.

    Parameters
    ----------
    limit : int, optional
        Bytes; :func:`size_limit` when omitted (None there: nothing is evicted).
    keep : Path, optional
        An entry to evict last (the one just stored).

    Returns
    -------
    list of Path
        The entries deleted.
    """
    limit = size_limit() if limit is None else limit
    if not limit:
        return []
    sized = []
    for path in data_entries():
        with contextlib.suppress(OSError):
            st = path.stat()
            sized.append((path != keep, st.st_mtime_ns, path.name, path, st.st_size))
    total = sum(item[4] for item in sized)
    removed = []
    # Oldest use first; the entry just stored last of all.
    for _, _, _, path, size in sorted(sized, key=lambda item: (not item[0], item[1], item[2])):
        if total <= limit:
            break
        with contextlib.suppress(OSError):
            path.unlink()
            removed.append(path)
            total -= size
    return removed


def listing() -> list[dict[str, Any]]:
    """Every entry, most recently used first: ``kind`` (``surface``, ``threshold``, ...),
    ``key``, ``bytes``, ``used`` (seconds since the epoch) and ``path``."""
    rows = []
    for path in data_entries():
        with contextlib.suppress(OSError):
            st = path.stat()
            key = path.name[:-len(SUFFIX)]
            rows.append({"kind": key.split("-", 1)[0], "key": key, "bytes": st.st_size,
                         "used": st.st_mtime, "path": str(path)})
    return sorted(rows, key=lambda r: (-r["used"], r["key"]))


def kernels_bytes() -> int:
    """The compiled kernels' size on disk."""
    kernels = kernels_dir()
    total = 0
    if kernels.is_dir():
        for p in kernels.rglob("*"):
            with contextlib.suppress(OSError):
                if p.is_file():
                    total += p.stat().st_size
    return total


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
    """Where the cache is, what it holds and its size.

    Returns
    -------
    dict
        ``path``; ``entries`` and ``bytes``: every file tamgen wrote (entries and
        compiled kernels); ``kinds``: per kind of entry its ``entries`` and ``bytes``
        (``kernels`` for the compiled kernels); ``limit``: the entries' size limit in
        bytes (None: none).
    """
    files = entries()
    total = 0
    for p in files:
        with contextlib.suppress(OSError):
            total += p.stat().st_size
    kinds: dict[str, dict[str, int]] = {}
    for row in listing():
        kind = kinds.setdefault(row["kind"], {"entries": 0, "bytes": 0})
        kind["entries"] += 1
        kind["bytes"] += row["bytes"]
    kernel_files = len(files) - sum(k["entries"] for k in kinds.values())
    if kernel_files > 0:
        kinds["kernels"] = {"entries": kernel_files, "bytes": kernels_bytes()}
    return {"path": str(cache_dir()), "entries": len(files), "bytes": total, "kinds": kinds,
            "limit": size_limit()}


def human_size(n: int) -> str:
    for unit in ("bytes", "KB", "MB", "GB"):
        if n < 1024 or unit == "GB":
            return f"{n} {unit}" if unit == "bytes" else f"{n:.1f} {unit}"
        n /= 1024.0
    return f"{n:.1f} GB"


__all__ = ["DEFAULT_LIMIT", "LIMIT_VARIABLE", "cache_dir", "cache_key", "clear",
           "data_entries", "entries", "evict", "info", "kernels_dir", "listing", "load",
           "parse_size", "size_limit", "store", "touch"]
