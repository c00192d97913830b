"""The build of the compiled kernels (run by ``setup.py``; :mod:`tamgen.native` loads them).

Each kernel module's numba kernels are compiled ahead of time with numba's
compiler, :mod:`numba.pycc`, into one extension module beside it.  This file is
the recipe: its bytes are part of every extension's source key
(:func:`tamgen.native.source_key`), so a change here rebuilds them all.

* The kernels, and the helpers they call, are the ones :func:`tamgen.jit.compile_kernels`
  is given, compiled the same way: helpers inlined or compiled once and linked, no
  ``fastmath``, so the same IEEE operations in the same order as the JIT's code.
* The CPU level is fixed, ``x86-64-v2`` on x86-64 (SSE4.2, the level of every x86-64
  CPU since about 2009; no FMA instructions at all), so that a wheel runs on any
  machine of its kind and gives the same bits there.  The lowest level,
  ``x86-64``, has no rounding instructions: the generator ran 2.4 times slower there.
* The wrappers release the GIL while a kernel runs, as the JIT's ``nogil=True``
  kernels do (baking draws levels on two threads).

Reading a kernel module's kernels (:func:`kernel_spec`) imports it while
:func:`collecting` is open: :func:`tamgen.jit.compile_kernels` then records what it
was given instead of compiling, so a build needs numba and numpy and nothing else.
"""

from __future__ import annotations

import importlib
import os
import platform
from collections.abc import Callable, Iterable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

from .native import native_name, source_key, variant_name


@dataclass
class KernelSpec:
    """What :func:`tamgen.jit.compile_kernels` was asked to compile, kept for the build."""

    module: ModuleType
    sources: tuple[Path, ...]
    kernels: dict[str, tuple[Callable[..., Any], Any]]
    inline: dict[str, Callable[..., Any]] = field(default_factory=dict)
    shared: dict[str, Callable[..., Any]] = field(default_factory=dict)


# Every kernel module's spec, recorded when it is imported; a build reads them.
_specs: dict[str, KernelSpec] = {}
_collecting = False


def collect(module: ModuleType, sources: Iterable[str | Path],
            kernels: Mapping[str, tuple[Callable[..., Any], Any]],
            inline: Mapping[str, Callable[..., Any]] | None,
            shared: Mapping[str, Callable[..., Any]] | None) -> bool:
    """Record a kernel module's spec; True if a build is reading them (then nothing compiles)."""
    _specs[module.__name__] = KernelSpec(module, tuple(Path(s) for s in sources), dict(kernels),
                                         dict(inline or {}), dict(shared or {}))
    return _collecting


@contextmanager
def collecting() -> Iterator[None]:
    """While open, importing a kernel module records its kernels without compiling them."""
    global _collecting
    saved, _collecting = _collecting, True
    try:
        yield
    finally:
        _collecting = saved


def kernel_spec(module_name: str) -> KernelSpec:
    """The kernels of ``module_name`` (imported without compiling, if it was not yet)."""
    if module_name not in _specs:
        with collecting():
            importlib.import_module(module_name)
    return _specs[module_name]


def target_cpu() -> str:
    """The CPU level the extensions are built for (see the module's docstring)."""
    machine = platform.machine().lower()
    return "x86-64-v2" if machine in ("x86_64", "amd64") else ""


def make_compiler(spec: KernelSpec) -> Any:
    """A :class:`numba.pycc.CC` exporting ``spec``'s kernels and its source key.

    The helpers are compiled into the module as :func:`tamgen.jit.compile_kernels`
    compiles them for the JIT (inlined, or compiled once and linked), so the kernels
    are the same code either way.
    """
    import warnings

    import numba

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # pycc's pending-deprecation notice
        from numba.pycc import CC

    module = spec.module
    for name, func in spec.inline.items():
        setattr(module, name, numba.njit(inline="always")(func))
    for name, func in spec.shared.items():
        setattr(module, name, numba.njit(nogil=True)(func))
    leaf = native_name(module.__name__).rpartition(".")[2]
    cc = CC(leaf, source_module=module.__name__)
    cc.target_cpu = target_cpu()
    cc.verbose = False
    for name, (func, signature) in spec.kernels.items():
        signatures = signature if isinstance(signature, (list, tuple)) else [signature]
        for i, sig in enumerate(signatures):
            cc.export(name if len(signatures) == 1 else variant_name(name, i), sig)(func)
    key = source_key(spec.sources)

    def built_from() -> int:
        return key

    cc.export("source_key", "int64()")(built_from)
    return cc


@contextmanager
def releasing_the_gil() -> Iterator[None]:
    """pycc's wrappers release the GIL while a kernel runs, like the JIT's ``nogil``."""
    from numba.pycc import compiler

    original = compiler.Flags

    class Flags(original):  # type: ignore[misc, valid-type]
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            self.release_gil = True

    compiler.Flags = Flags
    try:
        yield
    finally:
        compiler.Flags = original


def compile_objects(module_name: str, build_temp: str) -> tuple[list[str], dict[str, Any]]:
    """The object file of one kernel module's kernels, and the settings to link it with.

    The slow half of a build (LLVM), run in a worker process per kernel module by
    ``setup.py``; the extension's C runtime is compiled and linked by setuptools.
    """
    spec = kernel_spec(module_name)
    with releasing_the_gil():
        cc = make_compiler(spec)
        ext = cc.distutils_extension()
        os.makedirs(build_temp, exist_ok=True)
        objects, _ = cc._compile_object_files(build_temp)
    link = {key: getattr(ext, key) for key in (
        "sources", "include_dirs", "define_macros", "libraries", "library_dirs",
        "extra_compile_args", "extra_link_args")}
    return objects, link




__all__ = ["KernelSpec", "collect", "collecting", "compile_objects", "kernel_spec",
           "make_compiler", "target_cpu"]
