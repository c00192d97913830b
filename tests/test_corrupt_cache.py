"""A corrupt cache never crashes a later run (issue 25, 4).

numba loads a cached kernel's machine code as it finds it: 32 flipped bytes
inside an ``.nbc`` file used to give a segfault (exit 139) or an LLVM abort on
every later run, until ``tamgen cache clear``.  Now each cache file's digest is
checked before numba loads it; a file that fails is compiled afresh.  Data cache
entries (threshold maps, surface maps) are checked by their stored key and zip
CRCs, and a folder in place of any entry is replaced.

``make test`` corrupts a few seeded files; ``TAMGEN_FUZZ_SCALE=N`` (N > 1)
corrupts every kernel and data file.
"""

from __future__ import annotations

import os
import random
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import tamgen
from tamgen import cache, detmath, jit, kernels, threshold_kernels

SCALE = int(os.environ.get("TAMGEN_FUZZ_SCALE", "1"))
TAMGEN = [sys.executable, "-m", "tamgen.cli"]
GENERATE = ["generate", "--preset", "ink", "--size", "32", "--min-size", "8",
            "--candidates", "4", "--seed", "5", "-q"]


def _keys() -> list[str]:
    """The kernel cache folders `generate` and `export --format threshold` load, by name."""
    return [jit.kernel_cache_dir((kernels.__file__, detmath.__file__)).name,
            jit.kernel_cache_dir((threshold_kernels.__file__, jit.__file__)).name]


@pytest.fixture(scope="module")
def warm_cache(tmp_path_factory):
    """A copy of the compiled kernels, plus the data cache of one threshold export."""
    root = tmp_path_factory.mktemp("warm")
    pack = tamgen.write_pack(tamgen.generate("ink", seed=5, overrides={
        "size": 32, "min_size": 8, "candidates": 4}), root / "pack")
    xdg = root / "xdg"
    # The modules compiled when first imported, into whichever cache was set then
    # (this session's, or the one of the run that imported them at collection).
    homes = [cache.cache_dir(), Path.home() / ".cache" / "tamgen"]
    for key in _keys():
        found = [h / "kernels" / key for h in homes if jit.is_cached(h / "kernels" / key)]
        if found:
            shutil.copytree(found[0], xdg / "tamgen" / "kernels" / key)
    reference = _tamgen(["export", str(pack), "-f", "threshold", "-o", str(root / "t"), "-q"],
                        xdg)
    assert reference.returncode == 0, reference.stderr
    assert list((xdg / "tamgen").glob("threshold-*.npz"))
    return {"xdg": xdg, "pack": pack, "threshold": _tree(root / "t")}


def _tamgen(argv, xdg: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, XDG_CACHE_HOME=str(xdg))
    return subprocess.run([*TAMGEN, *argv], capture_output=True, text=True, env=env,
                          timeout=900)


def _tree(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def _flip(path: Path, rng: random.Random, n: int = 32) -> None:
    data = bytearray(path.read_bytes())
    middle = len(data) // 4
    for i in rng.sample(range(middle, len(data) - middle), min(n, len(data) // 2)):
        data[i] ^= rng.randrange(1, 256)
    path.write_bytes(bytes(data))


def _own(xdg: Path) -> list[Path]:
    """This checkout's kernel folders in the copied cache (others may share the key)."""
    out = []
    for module in (kernels, threshold_kernels):
        key = _keys()[module is threshold_kernels]
        out.append(jit.numba_cache_folder(xdg / "tamgen" / "kernels" / key, module))
    return out


def _files(xdg: Path) -> list[Path]:
    kernel_files = [p for folder in _own(xdg) for p in folder.iterdir()
                    if p.name.endswith((".nbi", ".nbc"))]
    return sorted(kernel_files + list((xdg / "tamgen").glob("*.npz")))


def _check_runs(xdg: Path, warm_cache, tmp_path: Path) -> None:
    done = _tamgen([*GENERATE, "-o", str(tmp_path / "p")], xdg)
    assert done.returncode == 0, done.stderr
    assert _tree(tmp_path / "p") == _tree(warm_cache["pack"])  # the same kernels, the same bytes
    done = _tamgen(["export", str(warm_cache["pack"]), "-f", "threshold", "-o",
                    str(tmp_path / "t"), "-q"], xdg)
    assert done.returncode == 0, done.stderr
    assert _tree(tmp_path / "t") == warm_cache["threshold"]


def test_flipped_bytes_in_cache_files_never_crash_a_later_run(warm_cache, tmp_path):
    xdg = tmp_path / "xdg"
    shutil.copytree(warm_cache["xdg"], xdg)
    rng = random.Random(25)
    files = _files(xdg)
    chosen = files if SCALE > 1 else rng.sample(files, 3) + [
        p for p in files if p.suffix == ".npz"][:1]
    for path in chosen:
        _flip(path, rng)
    _check_runs(xdg, warm_cache, tmp_path)
    # Every kernel file that was corrupt is whole again, and so is its digest.
    for path in chosen:
        if path.suffix != ".npz":
            assert path.is_file() and jit.verify_cache(path.parent) == []


def test_every_compiled_kernel_corrupt_at_once_is_rebuilt(warm_cache, tmp_path):
    # What crashed the old cache every time: 32 bytes flipped inside every .nbc.
    xdg = tmp_path / "xdg"
    shutil.copytree(warm_cache["xdg"], xdg)
    rng = random.Random(7)
    for path in _own(xdg)[0].glob("*.nbc"):
        _flip(path, rng)
    done = _tamgen([*GENERATE, "-o", str(tmp_path / "p")], xdg)
    assert done.returncode == 0, done.stderr
    assert _tree(tmp_path / "p") == _tree(warm_cache["pack"])


def test_a_folder_in_place_of_a_cache_file_is_repaired(warm_cache, tmp_path):
    xdg = tmp_path / "xdg"
    shutil.copytree(warm_cache["xdg"], xdg)
    index = sorted(_own(xdg)[0].glob("*.nbi"))[0]
    entry = sorted((xdg / "tamgen").glob("threshold-*.npz"))[0]
    for path in (index, entry):
        path.unlink()
        (path / "junk").mkdir(parents=True)
    _check_runs(xdg, warm_cache, tmp_path)
    assert index.is_file() and entry.is_file()  # repaired, not recomputed on every run
