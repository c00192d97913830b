"""SIGKILL at random points never costs an output (issue 25, "a kill test").

Each run is killed at a random moment of ``generate``, ``export`` (web and
zip), ``batch`` and ``demo``.  Then, as the next run would first do
(:func:`tamgen.atomic.recover_leftovers`), the target holds either the old or
the new output, whole; no temporary folder is left beside it; nothing named
``tamgen-*`` is left in the system temp folder.

The runs are forks of this process (the kernels are already loaded, so a run
takes a fraction of a second); ``TAMGEN_FUZZ_SCALE=N`` makes N times as many.
"""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

import tamgen
from tamgen.atomic import recover_leftovers
from tamgen.cli import main
from tamgen.ownership import owned_by_tamgen

SCALE = int(os.environ.get("TAMGEN_FUZZ_SCALE", "1"))
RUNS = 6 * SCALE
TINY = ["--size", "64", "--min-size", "8", "--candidates", "8", "-q"]


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if ".tmp-" in p.name or ".old-" in p.name)


def _tree(path: Path):
    if path.is_file():
        return path.read_bytes()
    return {p.relative_to(path).as_posix(): p.read_bytes()
            for p in sorted(path.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module", autouse=True)
def _warm(tmp_path_factory):
    """Run each command once in this process, so that every fork starts warm (its kernels
    and modules loaded)."""
    import tamgen.batch

    root = tmp_path_factory.mktemp("warm")
    pack = tamgen.write_pack(tamgen.generate("ink", seed=1, overrides={
        "size": 32, "min_size": 8, "candidates": 4}), root / "pack")
    for fmt in ("web", "zip"):
        with pytest.raises(SystemExit):
            main(["export", str(pack), "-f", fmt, "-q", "-o", str(root / fmt)])
    assert tamgen.batch


def _fork(argv: list[str], systmp: Path) -> int:
    """``tamgen ARGV`` in a forked child; returns its pid."""
    pid = os.fork()
    if pid == 0:  # the child: never return into pytest
        code = 99
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, 1)
            os.dup2(devnull, 2)
            os.environ["TMPDIR"] = str(systmp)
            tempfile.tempdir = str(systmp)
            main([str(a) for a in argv])
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else 1
        finally:
            os._exit(code)
    return pid


def _timed(argv, systmp) -> float:
    start = time.perf_counter()
    pid = _fork(argv, systmp)
    _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0, argv
    return time.perf_counter() - start


def _kill_at(argv, systmp, delay) -> None:
    pid = _fork(argv, systmp)
    time.sleep(delay)
    os.kill(pid, signal.SIGKILL)
    os.waitpid(pid, 0)


@pytest.fixture
def systmp(tmp_path):
    folder = tmp_path / "systmp"
    folder.mkdir()
    yield folder
    assert [p.name for p in folder.iterdir() if p.name.startswith("tamgen-")] == []


def _check_after_kill(target: Path, allowed: list, systmp: Path) -> object:
    recover_leftovers(target, quiet=True)
    assert leftovers(target.parent) == []
    assert [p.name for p in systmp.iterdir() if p.name.startswith("tamgen-")] == []
    if not target.exists():
        return None
    assert owned_by_tamgen(target)
    now = _tree(target)
    assert any(now == a for a in allowed), f"{target} holds neither the old nor the new output"
    return now


def test_killed_generate_leaves_the_old_or_the_new_pack(tmp_path, systmp):
    rng = random.Random(251)
    target = tmp_path / "pack"
    outputs = {}
    for seed in (1, 2):
        path = tmp_path / f"ref{seed}"
        _timed(["generate", *TINY, "--seed", seed, "-o", path], systmp)
        outputs[seed] = _tree(path)
    duration = _timed(["generate", *TINY, "--seed", 1, "-o", target], systmp)
    for run in range(RUNS):
        seed = 2 - run % 2
        _kill_at(["generate", *TINY, "--seed", seed, "-o", target, "--force"], systmp,
                 rng.uniform(0.0, duration * 1.2))
        _check_after_kill(target, list(outputs.values()), systmp)
        if not target.exists():  # killed before it wrote anything: start again from a pack
            _timed(["generate", *TINY, "--seed", 1, "-o", target], systmp)


@pytest.mark.parametrize("fmt", ["zip", "web"])
def test_killed_export_leaves_the_old_or_the_new_export(tmp_path, systmp, fmt):
    rng = random.Random(252)
    packs = [tamgen.write_pack(tamgen.generate(preset, seed=3, overrides={
        "size": 32, "min_size": 8, "candidates": 4}), tmp_path / preset)
        for preset in ("pencil", "ink")]
    suffix = ".zip" if fmt == "zip" else ""
    outputs = []
    for i, pack in enumerate(packs):
        _timed(["export", pack, "-f", fmt, "-q", "-o", tmp_path / f"ref{i}{suffix}"], systmp)
        outputs.append(_tree(tmp_path / f"ref{i}{suffix}"))
    target = tmp_path / f"out{suffix}"
    duration = _timed(["export", packs[0], "-f", fmt, "-q", "-o", target], systmp)
    for run in range(RUNS):
        _kill_at(["export", packs[(run + 1) % 2], "-f", fmt, "-q", "-o", target, "--force"],
                 systmp, rng.uniform(0.0, duration * 1.2))
        _check_after_kill(target, outputs, systmp)
        if not target.exists():
            _timed(["export", packs[0], "-f", fmt, "-q", "-o", target], systmp)


def test_killed_batch_leaves_whole_packs_and_the_next_run_finishes(tmp_path, systmp):
    rng = random.Random(253)
    spec = tmp_path / "spec.toml"
    spec.write_text('[defaults]\nset = { size = 64, min_size = 8, candidates = 8 }\n'
                    '[[packs]]\nname = "p"\nseed = { from = 1, to = 3 }\n')
    target = tmp_path / "batch"
    argv = ["batch", spec, "-j", "1", "-q", "-o", target]
    duration = _timed(argv, systmp)
    reference = {name: _tree(target / name) for name in ("p-seed1", "p-seed2", "p-seed3")}
    for _ in range(RUNS):
        _kill_at([*argv, "--force"], systmp, rng.uniform(0.0, duration * 1.2))
        for name in ("index.json", "index.png", *reference):
            recover_leftovers(target / name, quiet=True)
        for name, tree in reference.items():
            _check_after_kill(target / name, [tree], systmp)
    # The next run finishes what the kills left, and leaves nothing behind.
    assert _timed(argv, systmp) >= 0
    assert leftovers(target) == []
    index = json.loads((target / "index.json").read_text())
    assert index["ok"] == 3 and all(_tree(target / n) == t for n, t in reference.items())


@pytest.mark.skipif(SCALE < 2, reason="a gallery takes a minute: TAMGEN_FUZZ_SCALE=2 or more")
def test_killed_demo_leaves_the_old_gallery_or_the_new(tmp_path, systmp):
    rng = random.Random(254)
    target = tmp_path / "gallery"
    env = dict(os.environ, TMPDIR=str(systmp))
    argv = [sys.executable, "-m", "tamgen.cli", "demo", "--size", "64x48", "-q", "-o",
            str(target)]
    start = time.perf_counter()
    subprocess.run(argv, check=True, env=env, capture_output=True)
    duration = time.perf_counter() - start
    for _ in range(SCALE):
        proc = subprocess.Popen([*argv, "--force"], env=env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        time.sleep(rng.uniform(0.0, duration * 1.2))
        proc.kill()
        proc.wait()
        recover_leftovers(target, quiet=True)
        assert leftovers(tmp_path) == []
        assert target.exists() and owned_by_tamgen(target)
        assert (target / "index.html").is_file() and (target / "overview.png").is_file()
