"""Set a kernel module's numba kernels: the ones built with the package, or compiled here.

Shared by the generator's kernels (:mod:`tamgen.kernels`), the threshold-map
derivation's (:mod:`tamgen.threshold_kernels`), the surface preprocessing's
(:mod:`tamgen.render.surface.kernels`), the line pass's
(:mod:`tamgen.render.lines.chain_kernels`) and the silhouette walk's.  Each kernel module
hands :func:`compile_kernels` its kernels and their fixed signatures when it is
first imported.

First choice: the extension module that ``pip install`` compiled from the same
source (:mod:`tamgen.native`), loaded in milliseconds without importing numba.
Without one (no C compiler at installation, a kernel edited since the build, or
``TAMGEN_JIT=1``), numba compiles the kernels on first use and caches them under
``$XDG_CACHE_HOME/tamgen/kernels/<key>`` (default ``~/.cache/tamgen``), never
inside the installed package.  The key hashes the source files the kernels
depend on and the numba and Python versions, so a changed kernel is
recompiled; a cache that fails to load is deleted and rebuilt once.

numba unpickles and links a cached kernel's machine code as it is: 32 flipped
bytes in an ``.nbc`` file crashed every later run (a segfault, an LLVM abort)
until the cache was cleared.  So on the JIT path every cache file gets its
SHA-256 written beside it (``NAME.sha256``) once compiled, and is checked before
numba may load it (:func:`verify_cache`): a file that does not match, has no
digest, or is a folder where a file belongs is removed, and numba compiles that
kernel again.  The extensions built with the package are package files, not
cache files, and are not checked.  No ``fastmath`` either way: LLVM neither
reorders sums nor fuses multiply-adds, so a kernel gives the same bits on every
run, compiled ahead of time or here.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
import sys
import tempfile
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from types import ModuleType
from typing import Any


def kernel_cache_dir(sources: Iterable[str | Path]) -> Path:
    """Where kernels built from ``sources`` are cached, keyed by their bytes and toolchain."""
    import numba

    from . import cache

    digest = hashlib.sha256()
    for source in sources:
        digest.update(Path(source).read_bytes())
    digest.update(f"{numba.__version__} {sys.version}".encode())
    return cache.kernels_dir() / digest.hexdigest()[:16]


def _compile(module: ModuleType, directory: Path, inline: Mapping[str, Callable[..., Any]],
             kernels: Mapping[str, tuple[Callable[..., Any], Any]],
             shared: Mapping[str, Callable[..., Any]]) -> None:
    import numba

    saved = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = str(directory)
    try:
        # Helpers are inlined into each kernel, so the kernels' cache holds them too.
        for name, func in inline.items():
            setattr(module, name, numba.njit(inline="always")(func))
        # Compiled once, for the types the kernels call them with, and linked into each
        # kernel (and its cache): far quicker to compile than an inlined copy per call site.
        for name, func in shared.items():
            setattr(module, name, numba.njit(nogil=True)(func))
        for name, (func, signature) in kernels.items():
            setattr(module, name, numba.njit(signature, cache=True, nogil=True)(func))
    finally:
        numba.config.CACHE_DIR = saved


def compile_kernels(module: ModuleType, sources: Iterable[str | Path],
                    kernels: Mapping[str, tuple[Callable[..., Any], Any]],
                    inline: Mapping[str, Callable[..., Any]] | None = None,
                    shared: Mapping[str, Callable[..., Any]] | None = None,
                    label: str | None = None) -> None:
    """Set ``kernels`` as attributes of ``module``: built with the package, or compiled.

    Parameters
    ----------
    module : module
        Where the compiled functions are set, under the names given; helpers the
        kernels call must be globals of the module the kernels are defined in.
    sources : iterable of paths
        The files whose content the kernels depend on (the cache key).
    kernels : mapping of name to (python function, signature)
        Signatures as numba takes them (a string or a list of strings).
    inline : mapping of name to python function, optional
        Helpers compiled with ``inline="always"`` and set first.
    shared : mapping of name to python function, optional
        Helpers the kernels call without inlining them: each is compiled once,
        however many kernels and call sites use it, which keeps a cold compile
        of large kernels short.
    label : str, optional
        What the kernels do, for the notice a cold compile prints ("the line
        pass"); the module's name by default.

    The kernels that ``pip install`` compiled from the same sources are loaded
    when there are any (:func:`tamgen.native.load`).  Otherwise numba compiles
    them, cached on disk: a compile that finds no cache (the first run on a
    machine, or after a kernel's source changed) takes seconds, and says so on a
    terminal (:func:`tamgen.messages.notice`), so the wait is not a silent stall.
    """
    from . import native, native_build

    sources = tuple(sources)
    if native_build.collect(module, sources, kernels, inline, shared):
        return  # a build is reading the kernels (setup.py), not running them
    why = native.load(module, sources, kernels)
    if why is None:
        return  # the kernels built with the package
    # Why a developer's tree compiles (its extensions are older than its kernels).
    aside = why if why == native.STALE else None
    directory = kernel_cache_dir(sources)
    helpers = dict(inline or {})
    called = dict(shared or {})
    what = label or module.__name__
    own = numba_cache_folder(directory, module)
    verify_cache(own)
    cold = not is_cached(directory)
    if cold:
        _announce(what, directory, aside)
    try:
        _compile(module, directory, helpers, kernels, called)
    except Exception:
        # A cache another version left half-written, or corrupt: rebuild it once
        # (announced, unless the cold start already was).
        shutil.rmtree(directory, ignore_errors=True)
        if not cold:
            _announce(what, directory, aside)
        _compile(module, directory, helpers, kernels, called)
    seal_cache(own)


# numba's cache files: an index per function and its compiled overloads.
_CACHE_SUFFIXES = (".nbi", ".nbc")
_DIGEST_SUFFIX = ".sha256"


def numba_cache_folder(directory: Path, module: ModuleType) -> Path:
    """The folder under ``directory`` where numba keeps ``module``'s kernels.

    numba files a function's cache under a folder named after (a hash of) the
    folder of its source, so two checkouts of the same source share the key
    ``directory`` but not this folder: each verifies only its own (another,
    older tamgen may keep its files without digests).
    """
    try:
        from numba.core.caching import _CacheLocator

        return directory / _CacheLocator.get_suitable_cache_subpath(module.__file__)
    except Exception:  # another numba: check the whole key folder
        return directory


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _recorded(path: Path) -> str | None:
    try:
        return Path(str(path) + _DIGEST_SUFFIX).read_text(encoding="ascii").strip()
    except (OSError, UnicodeDecodeError):
        return None


def verify_cache(directory: Path) -> list[Path]:
    """Remove every cache file under ``directory`` that numba must not load; return them.

    A file is kept only when it is a regular file whose SHA-256 matches the
    digest written beside it when it was compiled (:func:`seal_cache`).  A
    mismatch (a flipped byte, a torn write), a missing digest (a cache from
    before digests) or a folder in place of a file is removed, so numba compiles
    that kernel again instead of loading it.
    """
    removed: list[Path] = []
    if not directory.is_dir():
        return removed
    for path in sorted(directory.rglob("*")):
        if path.name.endswith(_DIGEST_SUFFIX):
            if not os.path.lexists(path.with_name(path.name[:-len(_DIGEST_SUFFIX)])):
                _discard(path)  # a digest whose file is gone
            continue
        if not path.name.endswith(_CACHE_SUFFIXES):
            continue
        try:
            ok = (path.is_file() and not path.is_symlink()
                  and _recorded(path) == _digest(path))
        except OSError:
            ok = False
        if not ok:
            _discard(path)
            _discard(Path(str(path) + _DIGEST_SUFFIX))
            removed.append(path)
    return removed


def seal_cache(directory: Path) -> None:
    """Write the digest of every cache file under ``directory`` that lacks a matching one.

    Called once the kernels are compiled or loaded: a file without a matching
    digest then is one numba has just written (they write to a temporary name
    and rename), never one it loaded, since :func:`verify_cache` ran first.
    An unwritable cache only costs the check on the next run.
    """
    if not directory.is_dir():
        return
    for path in directory.rglob("*"):
        if not path.name.endswith(_CACHE_SUFFIXES) or not path.is_file():
            continue
        tmp = None
        try:
            digest = _digest(path)
            if _recorded(path) == digest:
                continue
            side = Path(str(path) + _DIGEST_SUFFIX)
            fd, tmp = tempfile.mkstemp(prefix=f".{side.name}.", suffix=".tmp", dir=path.parent)
            with os.fdopen(fd, "w", encoding="ascii") as fh:
                fh.write(digest + "\n")
            os.replace(tmp, side)
        except OSError:
            if tmp is not None:
                with contextlib.suppress(OSError):
                    os.unlink(tmp)


def _discard(path: Path) -> None:
    with contextlib.suppress(OSError):
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        else:
            path.unlink()


def compile_uncached(module_name: str) -> dict[str, Any]:
    """A kernel module's kernels compiled afresh by numba, uncached, one per signature.

    numba's machine code can be inspected only for what it compiled in this process
    (``dispatcher.inspect_asm()``): the determinism tests look at it.  Returns
    ``{name: dispatcher}`` (``name__i`` for the i-th of several signatures).
    """
    import numba

    from . import native, native_build

    spec = native_build.kernel_spec(module_name)
    for name, func in spec.inline.items():
        setattr(spec.module, name, numba.njit(inline="always")(func))
    for name, func in spec.shared.items():
        setattr(spec.module, name, numba.njit(nogil=True)(func))
    fresh = {}
    for name, (func, signature) in spec.kernels.items():
        signatures = signature if isinstance(signature, (list, tuple)) else [signature]
        for i, sig in enumerate(signatures):
            key = name if len(signatures) == 1 else native.variant_name(name, i)
            fresh[key] = numba.njit(sig, nogil=True)(func)
    return fresh


def is_cached(directory: Path) -> bool:
    """Whether ``directory`` holds compiled kernels (numba's index files)."""
    return directory.is_dir() and any(directory.rglob("*.nbi"))


def _announce(what: str, directory: Path, aside: str | None = None) -> None:
    from .messages import notice

    notice(f"compiling {what} for this machine, once (a few seconds); "
           f"later runs load it from {directory.parent}" + (f" ({aside})" if aside else ""))


__all__ = ["compile_kernels", "compile_uncached", "is_cached", "kernel_cache_dir",
           "numba_cache_folder", "seal_cache", "verify_cache"]
