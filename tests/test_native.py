"""The kernels compiled with the package: built for every kernel module, loaded without
numba, checked like the JIT's, never used when older than their source."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest
from native_modules import ROOT, built_kernel_modules
from source_copy import source_copy

from tamgen import kernels, native

# Where setup.py finds each package's source (pyproject.toml's package-dir).
PACKAGE_DIRS = {"tamgen": ROOT / "tamgen", "tamgen.render": ROOT / "render"}


def _module_name(path: Path) -> str:
    for package, folder in sorted(PACKAGE_DIRS.items(), key=lambda item: -len(item[0])):
        if folder in path.parents:
            rest = path.relative_to(folder).with_suffix("").parts
            return ".".join((package, *rest))
    raise AssertionError(path)


def test_every_kernel_module_is_built_with_the_package():
    calls = {_module_name(path) for folder in PACKAGE_DIRS.values()
             for path in folder.rglob("*.py")
             if path.name != "jit.py" and re.search(r"compile_kernels\(",
                                                     path.read_text(encoding="utf-8"))}
    assert calls == set(built_kernel_modules())


def test_the_kernels_load_without_numba_or_a_compile(tmp_path):
    code = "\n".join([
        "import importlib, sys",
        f"modules = [importlib.import_module(m) for m in {built_kernel_modules()!r}]",
        "assert 'numba' not in sys.modules, 'numba was imported'",
        "from tamgen.native_build import kernel_spec",
        "for m in modules:",
        "    for name in kernel_spec(m.__name__).kernels:",
        "        f = getattr(m, name)",
        "        assert f.__code__.co_filename.startswith('<kernel'), (m.__name__, name, f)",
        "print('ok')",
    ])
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path)}
    env.pop(native.FORCE_JIT, None)
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            env=env, cwd=tmp_path)
    assert result.returncode == 0, (
        "the kernels were not built with the package (a C and C++ compiler and `make` "
        "build them): " + result.stderr[-2000:])
    assert result.stdout.strip() == "ok" and not list(tmp_path.rglob("*.nbi"))


@pytest.mark.skipif(native.jit_forced(), reason="TAMGEN_JIT is set: the JIT's kernels")
def test_a_wrong_array_is_a_type_error_as_with_the_jit():
    # The compiled functions read an array's memory as their signature says; the
    # loaded kernels check first, or a float32 array would be read past its end.
    rng = np.random.default_rng(0)
    image = rng.random((32, 64))
    assert kernels.box_deviation(image, 4) > 0
    assert kernels.box_deviation((image * 255).astype(np.uint8), 4) > 0  # 2nd signature
    read_only = image.copy()
    read_only.flags.writeable = False
    for wrong in (image.astype(np.float32), image[:, ::2], image[0], read_only,
                  image.tolist(), None):
        with pytest.raises(TypeError, match="kernel box_deviation takes"):
            kernels.box_deviation(wrong, 4)
    paper = rng.random(64)
    before = paper.copy()
    with pytest.raises(TypeError):
        kernels.composite(paper, np.arange(4), np.full(4, 0.5, np.float32))
    assert np.array_equal(paper, before)  # nothing ran


def test_an_extension_older_than_its_source_is_not_used(tmp_path):
    source = tmp_path / "kernels.py"
    source.write_text("# an edited kernel\n")
    module = types.ModuleType("tamgen.kernels")  # its extension exists, built from another source
    assert native.load(module, (source,), {"gain": (None, "float64(float64[::1])")}) \
        == native.STALE
    assert not hasattr(module, "gain")


def test_tamgen_jit_asks_for_the_jit(monkeypatch):
    monkeypatch.setenv(native.FORCE_JIT, "1")
    module = types.ModuleType("tamgen.kernels")
    sources = (Path(kernels.__file__), Path(kernels.detmath.__file__))
    gain = {"gain": (None, kernels._SIGNATURES["_gain"])}
    assert native.load(module, sources, gain) == "TAMGEN_JIT is set"
    assert not hasattr(module, "gain")
    monkeypatch.setenv(native.FORCE_JIT, "0")
    assert native.load(module, sources, gain) is None
    assert module.gain(np.zeros(2), np.zeros(1, np.int64), np.ones(1)) == 0.0


def test_array_arguments_are_read_from_the_signature():
    assert native.array_arguments("float64(float64[:, ::1], int64)") == \
        ((0, "float64", 2, True),)
    assert native.array_arguments(
        "Tuple((int64[::1], float64[::1], boolean))(float64, uint8[:, :, ::1], boolean[:])") \
        == ((1, "uint8", 3, True), (2, "boolean", 1, False))


def test_a_machine_without_a_c_compiler_gets_a_note_and_a_working_build(tmp_path):
    tree = source_copy(tmp_path / "tree", built_kernels=False)
    env = {**os.environ, "CC": "false", "CXX": "false"}
    result = subprocess.run([sys.executable, "setup.py", "-q", "build_ext", "--inplace"],
                            cwd=tree, capture_output=True, text=True, env=env)
    assert result.returncode == 0, result.stderr[-3000:]
    assert "Traceback" not in result.stderr, result.stderr[-3000:]
    assert "note: tamgen: no working C compiler" in result.stderr
    assert "compiles them with numba on first use" in result.stderr
    assert not list(tree.rglob("_*_native.*"))
