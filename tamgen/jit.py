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
recompiled; a cache that fails to load is deleted and rebuilt once.  No
``fastmath`` either way: LLVM neither reorders sums nor fuses multiply-adds, so a
kernel gives the same bits on every run, compiled ahead of time or here.
"""

from __future__ import annotations

import hashlib
import shutil
import sys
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


__all__ = ["compile_kernels", "compile_uncached", "is_cached", "kernel_cache_dir"]
