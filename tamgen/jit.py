"""Compiling a module's numba kernels once, cached on disk under XDG.

A kernel module (:mod:`tamgen.kernels`, :mod:`tamgen.render.chain_kernels`)
writes its kernels as plain Python and calls :func:`compile_module` at the end:
every kernel is compiled for fixed signatures on first import and cached under
``$XDG_CACHE_HOME/tamgen/kernels/<key>`` (default ``~/.cache/tamgen``), never
inside the installed package.  The key hashes the module's source (and any
other source it inlines) with the numba and Python versions, so a changed
kernel is recompiled; a cache that fails to load is deleted and rebuilt.

No ``fastmath``: LLVM neither reorders sums nor fuses multiply-adds, so the
kernels give the same bits on any x86-64 CPU.
"""

from __future__ import annotations

import hashlib
import shutil
import sys
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path


def cache_dir(sources: Iterable[str | Path]) -> Path:
    """Where kernels compiled from ``sources`` are cached, keyed by them and the toolchain."""
    import numba

    from . import cache

    digest = hashlib.sha256()
    for source in sources:
        digest.update(Path(source).read_bytes())
    digest.update(f"{numba.__version__} {sys.version}".encode())
    return cache.kernels_dir() / digest.hexdigest()[:16]


def _compile(module_name: str, python: Mapping[str, Callable],
             signatures: Mapping[str, str | list[str]], inline: Mapping[str, Callable],
             shared: Mapping[str, Callable], directory: Path) -> None:
    import numba

    module = sys.modules[module_name]
    saved = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = str(directory)
    try:
        # Helpers are inlined into each kernel, so the kernels' cache holds them too.
        for name, function in inline.items():
            setattr(module, name, numba.njit(inline="always")(function))
        # Compiled once, for the types the kernels call them with, and linked into each
        # kernel (and its cache): far quicker to compile than inlined copies.
        for name, function in shared.items():
            setattr(module, name, numba.njit(nogil=True)(function))
        for name, signature in signatures.items():
            setattr(module, name.lstrip("_"),
                    numba.njit(signature, cache=True, nogil=True)(python[name]))
    finally:
        numba.config.CACHE_DIR = saved


def compile_module(module_name: str, python: Mapping[str, Callable],
                   signatures: Mapping[str, str | list[str]], inline: Mapping[str, Callable],
                   sources: Iterable[str | Path],
                   shared: Mapping[str, Callable] | None = None) -> None:
    """Compile a module's kernels, from the on-disk cache when it holds them.

    Parameters
    ----------
    module_name : str
        The kernel module (``__name__``); each kernel ``_name`` in ``signatures``
        becomes its attribute ``name``, and every helper in ``inline`` replaces
        the module's attribute of that name, so kernels calling it inline it.
    python : mapping of str to function
        The plain-Python kernels, by name.
    signatures : mapping of str to signature(s)
        The numba signature(s) each kernel is compiled for.
    inline : mapping of str to function
        Helpers compiled to be inlined (``inline="always"``), by module attribute.
    sources : iterable of path
        Source files the kernels are compiled from (the cache key).
    shared : mapping of str to function, optional
        Helpers the kernels call without inlining them, by module attribute:
        each is compiled once however many kernels and call sites use it, which
        keeps a cold compile short.
    """
    shared = dict(shared or {})
    sources = list(sources)
    directory = cache_dir(sources)
    try:
        _compile(module_name, python, signatures, inline, shared, directory)
    except Exception:
        # A cache another version left half-written, or corrupt: rebuild it once.
        shutil.rmtree(directory, ignore_errors=True)
        _compile(module_name, python, signatures, inline, shared, directory)
