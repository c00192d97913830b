"""A corrupt cache never crashes a later run (issue 25, 4, and "a corrupt-cache test").

What tamgen caches on disk today: the data cache (``threshold-*``, ``surface-*``
and ``model-*`` entries, ``.npz``), and, when the kernels built with the package
cannot be used (no compiler at installation, a kernel edited since, or
``TAMGEN_JIT=1``), numba's compiled kernels with the digest written beside each
file.  32 flipped bytes inside an ``.nbc`` used to give a segfault (exit 139) or
an LLVM abort on every later run, until ``tamgen cache clear``.

The fixture fills a cache of its own: the generator's and the threshold
derivation's kernels compiled by numba (``TAMGEN_JIT=1``, as a machine without
the built kernels runs), and the data entries of a threshold export and a
``render --uv surface``.  The tests flip random bytes in every one of those
files (index, machine code, digest and data entry alike) and check that the
next runs succeed with the same bytes out, and that a folder in place of a cache
file is repaired.  ``make test`` corrupts the generator kernels' machine code
(inside an intact file: the case that crashed, rc 139 without the digests), puts
a file that is no numba cache at all in place of each of the threshold kernels'
files, and corrupts every data entry, at once;
``TAMGEN_FUZZ_SCALE=N`` (N > 1) also compiles the previewer's kernels (surface
coordinates, lines) with numba, corrupts index and digest files too, and each file
on its own.  The same cache, compiled once, is what the JIT's own checks read:
its kernels' bytes against the committed checksum, and their machine code for
fused multiply-adds (they were test_determinism.py's, each compiling afresh).
"""

from __future__ import annotations

import os
import random
import shutil
import struct
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from tamgen import jit

SCALE = int(os.environ.get("TAMGEN_FUZZ_SCALE", "1"))
TAMGEN = [sys.executable, "-m", "tamgen.cli"]
GENERATE = ["generate", "--preset", "ink", "--size", "32", "--min-size", "8",
            "--candidates", "4", "--seed", "5", "-q"]


def _tamgen(argv, xdg: Path, compiled: bool) -> subprocess.CompletedProcess:
    """``tamgen ARGV`` with the cache ``xdg``; ``compiled``: numba's kernels, not the built."""
    env = dict(os.environ, XDG_CACHE_HOME=str(xdg))
    env.pop("TAMGEN_JIT", None)
    if compiled:
        env["TAMGEN_JIT"] = "1"
    return subprocess.run([*TAMGEN, *map(str, argv)], capture_output=True, text=True,
                          env=env, timeout=1800)


def _tree(path: Path):
    if path.is_file():
        return path.read_bytes()
    return {p.relative_to(path).as_posix(): p.read_bytes()
            for p in sorted(path.rglob("*")) if p.is_file()}


def _runs(root: Path, pack: Path) -> list[tuple[list, Path, bool]]:
    """What the tests run: (argv, output, with numba's kernels)."""
    render = ["render", "goblet", "--tam", pack, "--uv", "surface", "--size", "96x96", "-q",
              "-o"]
    return [([*GENERATE, "-o"], root / "pack.out", True),
            (["export", pack, "-f", "threshold", "-q", "-o"], root / "threshold.out", True),
            ([*render], root / "frame.png", SCALE > 1)]


def _run_all(xdg: Path, pack: Path, root: Path) -> dict[str, object]:
    outputs = {}
    for argv, out, compiled in _runs(root, pack):
        if out.exists():
            shutil.rmtree(out) if out.is_dir() else out.unlink()
        done = _tamgen([*argv, out], xdg, compiled)
        assert done.returncode == 0, (argv, done.returncode, done.stderr[-2000:])
        outputs[out.name] = _tree(out)
    return outputs


@pytest.fixture(scope="module")
def warm_cache(tmp_path_factory):
    """A cache of its own, filled by the runs; what they wrote."""
    root = tmp_path_factory.mktemp("warm")
    xdg = root / "xdg"
    # The runs' first, generate, writes the pack the next ones read (and compiles the
    # generator's kernels into the empty cache).
    pack = root / "pack.out"
    reference = _run_all(xdg, pack, root)
    kernels = _kernel_files(xdg)
    # The generator's kernels and the threshold derivation's, each with its digest.
    assert {p.name.split(".")[0] for p in kernels} >= {"kernels", "threshold_kernels"}
    assert any(p.suffix == ".nbc" for p in kernels) and any(p.suffix == ".nbi" for p in kernels)
    assert all(Path(str(p) + ".sha256").is_file() for p in kernels)
    kinds = {p.name.split("-")[0] for p in _data_files(xdg)}
    assert kinds >= {"threshold", "surface", "model"}, kinds
    return {"xdg": xdg, "pack": pack, "outputs": reference}


def _kernel_files(xdg: Path) -> list[Path]:
    return sorted(p for p in (xdg / "tamgen" / "kernels").rglob("*")
                  if p.name.endswith((".nbi", ".nbc")))


def _data_files(xdg: Path) -> list[Path]:
    return sorted((xdg / "tamgen").glob("*.npz"))


def _every_file(xdg: Path) -> list[Path]:
    kernels = _kernel_files(xdg)
    return kernels + [Path(str(p) + ".sha256") for p in kernels] + _data_files(xdg)


def _flip(path: Path, rng: random.Random, n: int = 32) -> None:
    """Flip ``n`` random bytes anywhere in ``path`` (header, body or end)."""
    data = bytearray(path.read_bytes())
    for i in rng.sample(range(len(data)), min(n, len(data))):
        data[i] ^= rng.randrange(1, 256)
    path.write_bytes(bytes(data))


def _elf(data: bytes) -> tuple[int, int, int, int]:
    """(start, section header offset, entry size, count) of the ELF object file in a
    numba ``.nbc`` file: a pickle holding the kernel's object file as it is."""
    elf = data.find(b"\x7fELF")
    assert elf >= 0 and data[elf + 4] == 2 and data[elf + 5] == 1  # 64-bit, little-endian
    (shoff,) = struct.unpack_from("<Q", data, elf + 0x28)
    entsize, count = struct.unpack_from("<HH", data, elf + 0x3A)
    return elf, shoff, entsize, count


def _machine_code(data: bytes) -> list[int]:
    """Offsets of the machine code inside a numba ``.nbc`` file: the ELF object's
    executable sections (``SHF_EXECINSTR``), the instructions numba links and runs
    as they are.
    """
    elf, shoff, entsize, count = _elf(data)
    offsets: list[int] = []
    for k in range(count):
        _, _, flags, _, start, size = struct.unpack_from("<IIQQQQ", data,
                                                          elf + shoff + k * entsize)
        if flags & 0x4:
            offsets.extend(range(elf + start, elf + start + size))
    assert offsets
    return offsets


def _flip_machine_code(path: Path, rng: random.Random, n: int = 32) -> None:
    """Flip ``n`` random bytes of the instructions in ``path``, the rest left whole.

    What crashed every later run: bytes flipped elsewhere mostly make numba's
    unpickling or LLVM's linking fail, and numba recompiles; flipped instructions
    behind an intact index and object file are linked and run (a segfault, rc 139).
    """
    data = bytearray(path.read_bytes())
    for i in rng.sample(_machine_code(bytes(data)), n):
        data[i] ^= rng.randrange(1, 256)
    path.write_bytes(bytes(data))


def _copy(warm_cache, tmp_path: Path) -> Path:
    xdg = tmp_path / "xdg"
    shutil.copytree(warm_cache["xdg"], xdg)
    return xdg


def _check_whole_again(xdg: Path) -> None:
    """Every kernel file matches its digest again, and every data entry reads."""
    for folder in {p.parent for p in _kernel_files(xdg)}:
        assert jit.verify_cache(folder) == [], folder
    for path in _data_files(xdg):
        with zipfile.ZipFile(path) as entry:
            assert entry.testzip() is None, path


def test_flipped_bytes_in_compiled_kernels_and_data_entries_never_crash_a_later_run(
        warm_cache, tmp_path):
    # Every kernel's files and every data entry corrupt at once: the generator's
    # kernels' machine code flipped (inside intact files: what crashed), the
    # threshold derivation's files each replaced by something that is no numba
    # cache at all.  One later run compiles both afresh.
    xdg = _copy(warm_cache, tmp_path)
    rng = random.Random(25)
    for path in _kernel_files(xdg):
        if path.name.startswith("threshold_kernels."):
            path.write_bytes(b"not a numba cache")
        elif path.suffix == ".nbc":
            _flip_machine_code(path, rng)
    for path in _data_files(xdg):
        _flip(path, rng)
    assert _run_all(xdg, warm_cache["pack"], tmp_path) == warm_cache["outputs"]
    _check_whole_again(xdg)
    assert all(p.is_file() for p in _kernel_files(xdg))  # recompiled, not dropped


@pytest.mark.skipif(SCALE < 2, reason="another compile of every kernel: TAMGEN_FUZZ_SCALE=2")
def test_flipped_bytes_in_every_cache_file_never_crash_a_later_run(warm_cache, tmp_path):
    # Index files and digests too, anywhere in each file.
    xdg = _copy(warm_cache, tmp_path)
    rng = random.Random(27)
    for path in _every_file(xdg):
        _flip(path, rng)
    assert _run_all(xdg, warm_cache["pack"], tmp_path) == warm_cache["outputs"]
    _check_whole_again(xdg)


@pytest.mark.skipif(SCALE < 2, reason="a run per cache file: TAMGEN_FUZZ_SCALE=2 or more")
def test_flipped_bytes_in_any_one_cache_file_never_crash_a_later_run(warm_cache, tmp_path):
    rng = random.Random(26)
    for i, name in enumerate(p.relative_to(warm_cache["xdg"])
                             for p in _every_file(warm_cache["xdg"])):
        xdg = _copy(warm_cache, tmp_path / str(i))
        (_flip_machine_code if name.suffix == ".nbc" else _flip)(xdg / name, rng)
        assert _run_all(xdg, warm_cache["pack"], tmp_path / str(i)) == warm_cache["outputs"]
        _check_whole_again(xdg)


def test_a_folder_in_place_of_a_cache_file_is_repaired(warm_cache, tmp_path):
    xdg = _copy(warm_cache, tmp_path)
    index = next(p for p in _kernel_files(xdg) if p.suffix == ".nbi")
    entries = [next(p for p in _data_files(xdg) if p.name.startswith(kind))
               for kind in ("threshold", "surface")]
    for path in (index, *entries):
        path.unlink()
        (path / "junk").mkdir(parents=True)
    assert _run_all(xdg, warm_cache["pack"], tmp_path) == warm_cache["outputs"]
    assert all(p.is_file() for p in (index, *entries))  # repaired, not recomputed every run
    _check_whole_again(xdg)


# ------------------------------------------------------------- the JIT's kernels


def test_the_jits_kernels_give_the_bytes_of_the_built_ones(warm_cache, tmp_path):
    """What a machine runs that could not build the kernels at installation (no C
    compiler), and what TAMGEN_JIT=1 asks for: numba's kernels, compiled into
    $XDG_CACHE_HOME/tamgen/kernels (the fixture's first run, from an empty cache),
    give the committed checksum's bytes, the built kernels' bytes."""
    from test_determinism import _WRITE, CHECKSUMS, pack_checksum

    from tamgen.generator import GENERATOR_VERSION

    xdg = _copy(warm_cache, tmp_path)
    out = tmp_path / "pack"
    env = dict(os.environ, XDG_CACHE_HOME=str(xdg), TAMGEN_JIT="1")
    subprocess.run([sys.executable, "-c", _WRITE, str(out)], check=True, env=env,
                   timeout=1800)
    assert pack_checksum(out) == CHECKSUMS[GENERATOR_VERSION]["pencil"]
    # Nothing is compiled into the installed package.
    assert not list(Path(jit.__file__).parent.rglob("*.nbi"))


@pytest.mark.skipif(shutil.which("objdump") is None, reason="needs objdump (binutils)")
def test_the_jits_kernels_fuse_no_multiply_adds(warm_cache, tmp_path):
    """A fused multiply-add rounds once where a multiply and an add round twice: a
    kernel compiled with one (fastmath) would place strokes differently on CPUs with
    and without FMA.  The machine code numba compiled for this CPU, as its cache
    holds it (the object file inside each ``.nbc``), disassembled."""
    from test_determinism import _FMA

    checked = set()
    for path in _kernel_files(warm_cache["xdg"]):
        if path.suffix != ".nbc":
            continue
        data = path.read_bytes()
        elf, shoff, entsize, count = _elf(data)
        obj = tmp_path / (path.name + ".o")
        obj.write_bytes(data[elf:elf + shoff + entsize * count])
        asm = subprocess.run(["objdump", "-d", "--no-show-raw-insn", str(obj)],
                             capture_output=True, text=True, check=True).stdout
        assert "ret" in asm and not _FMA.search(asm), path.name
        checked.add(path.name.split(".")[0])
    assert checked >= {"kernels", "threshold_kernels"}, checked
