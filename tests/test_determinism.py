"""Same seed and parameters, same bytes: across runs, processes and CPUs of this kind."""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import tamgen.render
from native_modules import built_kernel_modules

import tamgen
from tamgen import detmath, kernels
from tamgen.generator import GENERATOR_VERSION
from tamgen.strokes import Stroke, _fold, rasterize

# The content checksum of SMALL packs, by generator version.  When a change to the
# generator changes it, bump GENERATOR_VERSION (tamgen/generator.py), regenerate the
# bundled packs (`make packs`) and record the new checksum under the new version.
CHECKSUMS = {
    3: {
        "pencil": "d30c816172ebf0f192e29881abb5576157203b1971bba15d10619fac14c4b7d9",
        "ink": "df8bd37d3f5ed3227ca240d6fad0e4ca413c642bb46e3a8e2c99c24f79345959",
    },
}
SMALL = {"size": 64, "min_size": 8, "candidates": 32, "tones": 4}


def pack_checksum(folder: Path) -> str:
    """SHA-256 of a pack's pixels (decoded, so the PNG compressor's version does not
    matter), its strokes.json and its manifest without the package version."""
    pack = tamgen.load_pack(folder)
    digest = hashlib.sha256()
    for column in pack.images:
        for image in column:
            digest.update(np.ascontiguousarray(image).tobytes())
    digest.update((folder / "strokes.json").read_bytes())
    manifest = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
    manifest.pop("generator")
    digest.update(json.dumps(manifest, sort_keys=True).encode())
    return digest.hexdigest()


@pytest.mark.parametrize("preset", ["pencil", "ink"])
def test_a_small_pack_matches_the_committed_checksum(tmp_path, preset):
    out = tamgen.write_pack(tamgen.generate(preset, seed=7, overrides=SMALL), tmp_path / "p")
    manifest = json.loads((out / "manifest.json").read_text(encoding="utf-8"))
    assert manifest["generator_version"] == GENERATOR_VERSION
    expected = CHECKSUMS.get(GENERATOR_VERSION, {}).get(preset)
    assert pack_checksum(out) == expected, (
        "the generator's output changed: bump GENERATOR_VERSION in tamgen/generator.py, "
        "run `make packs` and record the new checksum in tests/test_determinism.py")


_WRITE = """
import sys, tamgen
pack = tamgen.generate("pencil", seed=7, overrides={"size": 64, "min_size": 8,
                                                    "candidates": 32, "tones": 4})
tamgen.write_pack(pack, sys.argv[1])
"""


def test_two_processes_write_identical_bytes(tmp_path):
    outs = []
    for i, hash_seed in enumerate(("1", "987")):
        out = tmp_path / f"p{i}"
        env = {**os.environ, "PYTHONHASHSEED": hash_seed}
        subprocess.run([sys.executable, "-c", _WRITE, str(out)], check=True, env=env)
        outs.append(out)
    names = sorted(p.name for p in outs[0].iterdir())
    assert names == sorted(p.name for p in outs[1].iterdir())
    for name in names:
        assert (outs[0] / name).read_bytes() == (outs[1] / name).read_bytes(), name


_FMA = re.compile(r"\bv?f(n?)m(add|sub)\w*")


# The JIT's kernels (a machine that could not build them): their bytes and their
# machine code are checked on the cache test_corrupt_cache.py compiles once.


@pytest.mark.skipif(shutil.which("objdump") is None, reason="needs objdump (binutils)")
def test_the_kernels_built_with_the_package_fuse_no_multiply_adds():
    # The same for what a command runs: the extensions setup.py compiled ahead of time.
    built = sorted(Path(tamgen.__file__).parent.glob("_*_native.*"))
    built += sorted(Path(tamgen.render.__file__).parent.rglob("_*_native.*"))
    assert len(built) == len(built_kernel_modules()), built
    for path in built:
        asm = subprocess.run(["objdump", "-d", "--no-show-raw-insn", str(path)],
                             capture_output=True, text=True, check=True).stdout
        assert "ret" in asm and not _FMA.search(asm), path.name


def test_deterministic_sine_cosine_and_log_are_accurate():
    x = np.linspace(-60.0, 60.0, 200_001)
    s, c = detmath.sin_cos(x)
    assert np.abs(s - np.sin(x)).max() < 1e-15 and np.abs(c - np.cos(x)).max() < 1e-15
    for v in np.random.default_rng(0).random(2000) + 1e-300:
        assert abs(detmath.log(float(v)) - math.log(v)) < 4e-15 * max(1.0, abs(math.log(v)))
    draws = np.array([kernels.normal(float(a), float(b))
                      for a, b in np.random.default_rng(1).random((20_000, 2))])
    assert abs(draws.mean()) < 0.03 and abs(draws.std() - 1.0) < 0.03


def test_compiled_geometry_matches_the_plain_python_formulas():
    # The kernels compile detmath's very expressions: same bits as numpy running them.
    rng = np.random.default_rng(2)
    u = rng.random(6 * 64)
    angles = np.array([40.0, 130.0, 85.0])
    x, y, angle, length, dx, dy = kernels.candidates(u, angles, 4.0, 0.3, 1.0)
    s, c = detmath.sin_cos_deg(angle)
    assert np.array_equal(dx, length * c) and np.array_equal(dy, length * s)
    assert np.array_equal(x, u[:64]) and np.array_equal(y, u[64:128])


def test_the_search_window_misses_no_pixel_of_a_bent_wobbly_stroke():
    rng = np.random.default_rng(4)
    blank = np.zeros((1, 1))
    for i in range(200):
        stroke = Stroke(id=0, tone=0, level=0, x=float(rng.random()), y=float(rng.random()),
                        angle=float(rng.uniform(0, 360)), length=float(rng.uniform(0.05, 1)),
                        width=float(rng.uniform(0.5, 4)), style=("pencil", "ink")[i % 2],
                        taper=float(rng.uniform(0.05, 0.4)),
                        bend=float(rng.normal(0, 0.05)),
                        wobble=(float(rng.uniform(0, 1)), float(rng.uniform(1, 3)), 1.0))
        size = int(rng.choice([16, 64, 256, 1024]))
        flat, cover = rasterize(stroke, size)
        wide = kernels.rasterize(stroke.x, stroke.y, stroke.angle, stroke.length, stroke.width,
                                 kernels.STYLE_CODES[stroke.style], 1.0, stroke.taper, 0.0,
                                 0.0, stroke.bend, *stroke.wobble, size, blank, 0.0, blank,
                                 40.0)
        wide_flat, wide_cover = _fold(*wide[:2]) if wide[2] else wide[:2]
        # A wider window may wrap where this one does not: compare pixel by pixel.
        mine, wide_order = np.argsort(flat), np.argsort(wide_flat)
        assert np.array_equal(flat[mine], wide_flat[wide_order]), i
        assert np.array_equal(cover[mine], wide_cover[wide_order]), i


def test_cache_clear_removes_the_compiled_kernels_and_nothing_else(tmp_path, monkeypatch):
    from tamgen import cache

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    compiled = tmp_path / "tamgen" / "kernels" / "0123abcd" / "tamgen_x"
    compiled.mkdir(parents=True)
    (compiled / "kernels._score-1.py311.nbi").write_bytes(b"index")
    (compiled / "kernels._score-1.py311.1.nbc").write_bytes(b"code")
    (tmp_path / "tamgen" / "notes.txt").write_text("mine")
    assert len(cache.entries()) == 2
    assert cache.clear() == (2, 9)
    assert not (tmp_path / "tamgen" / "kernels").exists()
    assert (tmp_path / "tamgen" / "notes.txt").read_text() == "mine"
