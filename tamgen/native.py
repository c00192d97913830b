"""Load the kernels compiled when the package was built, so no command waits for a compiler.

``pip install`` (and ``make``, through it) compiles each kernel module's numba
kernels ahead of time into an extension module beside it
(:mod:`tamgen.native_build`, run by ``setup.py``): ``tamgen/kernels.py`` gets
``tamgen/_kernels_native.*.so``.  A command then loads its kernels in
milliseconds, without importing numba and without compiling anything on the
user's first run.

Each extension records the key of the source it was built from
(:func:`source_key`: the kernel module's source files and the build recipe).  One
whose key does not match (a kernel edited in a development tree since the last
build), or that is missing (a machine without a C compiler at installation, a
numba without :mod:`numba.pycc`), is not used: :func:`tamgen.jit.compile_kernels`
compiles the kernels with numba on first use instead and caches them under XDG.
``TAMGEN_JIT=1`` in the environment asks for that path on purpose.

An extension's functions trust their arguments; the loaded kernels check them
first (:func:`_guarded`), so a wrong array is a TypeError, as with the JIT, and never
a read out of bounds.  This module imports only the standard library (and numpy,
which the kernel modules import anyway).
"""

from __future__ import annotations

import hashlib
import importlib
import os
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from types import ModuleType
from typing import Any

# Why an extension is not used, when it is older than the kernels' source.
STALE = "the kernels built with the package are older than their source: reinstall to rebuild"
# Set (to anything but "" or "0") to compile the kernels with numba on this machine
# instead of loading the ones built with the package.
FORCE_JIT = "TAMGEN_JIT"


def native_name(module_name: str) -> str:
    """The extension built from kernel module ``module_name``: ``a.b`` -> ``a._b_native``."""
    package, _, leaf = module_name.rpartition(".")
    return f"{package}._{leaf}_native" if package else f"_{leaf}_native"


def source_key(sources: Iterable[str | Path]) -> int:
    """A 60-bit key of the kernels' source files (what an extension was built from)."""
    digest = hashlib.sha256()
    # The build's recipe (the CPU level, the flags) is part of what an extension is.
    for source in (*sources, Path(__file__).with_name("native_build.py")):
        digest.update(Path(source).read_bytes())
    return int(digest.hexdigest()[:15], 16)


def jit_forced() -> bool:
    """Whether ``TAMGEN_JIT`` asks for numba's JIT instead of the built kernels."""
    return os.environ.get(FORCE_JIT, "") not in ("", "0")


def variant_name(name: str, index: int) -> str:
    """The exported name of a kernel's ``index``-th signature, when it has several."""
    return f"{name}__{index}"


def _signatures(signature: Any) -> list[Any]:
    return list(signature) if isinstance(signature, (list, tuple)) else [signature]


def _split_top(text: str) -> list[str]:
    """``text`` split at the commas outside brackets and parentheses."""
    parts, depth, start = [], 0, 0
    for i, char in enumerate(text):
        if char in "([":
            depth += 1
        elif char in ")]":
            depth -= 1
        elif char == "," and depth == 0:
            parts.append(text[start:i].strip())
            start = i + 1
    tail = text[start:].strip()
    return [*parts, tail] if tail else parts


def array_arguments(signature: str) -> tuple[tuple[int, str, int, bool], ...]:
    """The array arguments of a numba signature string: (position, dtype, ndim, C-contiguous).

    ``"float64(float64[:, ::1], int64)"`` -> ``((0, "float64", 2, True),)``.
    """
    found = []
    for position, argument in enumerate(_split_top(_arguments(signature))):
        if "[" in argument:
            dtype, _, dims = argument.partition("[")
            axes = [axis.strip() for axis in dims.rstrip("]").split(",")]
            found.append((position, dtype.strip(), len(axes), axes[-1] == "::1"))
    return tuple(found)


def _guarded(name: str, variants: list[tuple[Callable[..., Any], Any]]) -> Callable[..., Any]:
    """A compiled kernel that checks its array arguments first, as numba's dispatcher does.

    An extension's functions take an array's memory as the signature says, unchecked:
    a float32 array where float64 is expected is read past its end, a strided one as
    if it were contiguous.  The JIT raises TypeError for an array of another dtype,
    number of dimensions or layout, or a read-only one; so does this, and with several
    signatures it calls the first that fits.  The checks are generated as straight-line
    code per kernel: a call costs about a microsecond more than the bare function.
    """
    import numpy as np

    arity = len(_split_top(_arguments(str(variants[0][1]))))
    params = ", ".join(f"a{i}" for i in range(arity))
    scope: dict[str, Any] = {"ndarray": np.ndarray, "mismatch": _mismatch, "name": name,
                             "signatures": [sig for _, sig in variants]}
    lines = [f"def {name}({params}):"]
    for v, (function, sig) in enumerate(variants):
        scope[f"f{v}"] = function
        tests = []
        for position, dtype, ndim, contiguous in array_arguments(str(sig)):
            scope[f"d{v}_{position}"] = np.dtype("bool" if dtype == "boolean" else dtype)
            a = f"a{position}"
            tests.append(f"isinstance({a}, ndarray) and ({a}.dtype is d{v}_{position} "
                         f"or {a}.dtype == d{v}_{position}) and {a}.ndim == {ndim} "
                         f"and (g := {a}.flags).writeable"
                         + (" and g.c_contiguous" if contiguous else ""))
        condition = " and ".join(f"({t})" for t in tests) or "True"
        lines += [f"    if {condition}:", f"        return f{v}({params})"]
    packed = params + ("," if arity == 1 else "")
    lines.append(f"    raise TypeError(mismatch(name, signatures, ({packed})))")
    exec(compile("\n".join(lines), f"<kernel {name}>", "exec"), scope)
    kernel = scope[name]
    kernel.__doc__ = f"The compiled kernel {name}: {'; '.join(str(s) for _, s in variants)}."
    return kernel


def _arguments(signature: str) -> str:
    """The text between the parentheses of a signature's argument list."""
    depth = 0
    for i in range(len(signature) - 1, -1, -1):
        depth += {")": 1, "(": -1}.get(signature[i], 0)
        if depth == 0:
            return signature[i + 1:-1]
    raise ValueError(f"not a signature: {signature!r}")


def _mismatch(name: str, signatures: list[Any], args: tuple[Any, ...]) -> str:
    def describe(a: Any) -> str:
        if hasattr(a, "dtype") and hasattr(a, "flags"):
            layout = "C" if a.flags.c_contiguous else "strided"
            writeable = "" if a.flags.writeable else " read-only"
            return f"{a.dtype}[{a.ndim}d, {layout}{writeable}]"
        return type(a).__name__
    given = ", ".join(describe(a) for a in args)
    return (f"kernel {name} takes {' or '.join(map(str, signatures))} "
            f"(contiguous, writeable arrays), not ({given})")


def load(module: ModuleType, sources: Iterable[str | Path],
         kernels: Mapping[str, tuple[Callable[..., Any], Any]]) -> str | None:
    """Set ``module``'s kernels from its built extension; None if done, else why not.

    The reason ("not built with the package", ...) completes the notice of the JIT
    compile that follows.
    """
    if jit_forced():
        return f"{FORCE_JIT} is set"
    try:
        native = importlib.import_module(native_name(module.__name__))
    except ImportError:
        return "not built with the package"
    try:
        built_from = native.source_key()
    except Exception:
        return "built by another version"
    if built_from != source_key(sources):
        return STALE
    functions = {}
    for name, (_, signature) in kernels.items():
        signatures = _signatures(signature)
        exported = [name] if len(signatures) == 1 else \
            [variant_name(name, i) for i in range(len(signatures))]
        functions[name] = _guarded(name, [(getattr(native, e), sig)
                                          for e, sig in zip(exported, signatures)])
    for name, function in functions.items():
        setattr(module, name, function)
    return None


__all__ = ["FORCE_JIT", "STALE", "array_arguments", "jit_forced", "load", "native_name",
           "source_key", "variant_name"]
