"""`bake --size` keeps every level's tone, runs the levels down to the pack's
minimum size, keeps nesting, and is deterministic (issue 12, item 3)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from cli_run import run

import tamgen
from tamgen.baking import bake
from tamgen.quality import inspect_pack

TOLERANCE = 0.02


@pytest.fixture(scope="module")
def pack256():
    return tamgen.generate("pencil", seed=5, overrides={"size": 256, "candidates": 32,
                                                        "tones": 4})


def worst_tone_error(pack, targets):
    return max(abs(v - targets[t]) for t, row in enumerate(pack.measured()) for v in row)


@pytest.mark.parametrize("size,sizes", [(1024, [1024, 512, 256, 128, 64, 32, 16, 8]),
                                        (128, [128, 64, 32, 16, 8]),
                                        (32, [32, 16, 8])])
def test_every_level_keeps_its_tone_at_another_size(pack256, size, sizes):
    baked = bake(pack256, size=size)
    assert baked.sizes == sizes
    assert worst_tone_error(baked, pack256.targets) <= TOLERANCE
    report = inspect_pack(baked)
    assert report["ok"], report["problems"]
    assert report["nesting_tones"]["total"] == 0
    assert report["nesting_levels"]["ok"] is True  # its strokes.json re-bakes it exactly
    # The tile scaled: strokes are as wide, relative to the tile, as they were.
    widths = {round(s["width"], 6) for s in baked.strokes}
    assert widths == {round(1.6 * size / 256, 6)}
    assert baked.manifest["params"]["size"] == size
    assert baked.manifest["params"]["min_size"] == 8


def test_the_bundled_pencil_pack_at_512_px():
    source = tamgen.load_pack(tamgen.bundled_pack_path("pencil"))
    baked = bake(source, size=512)
    assert baked.sizes == [512, 256, 128, 64, 32, 16, 8]
    assert worst_tone_error(baked, source.targets) <= TOLERANCE
    # Most strokes are the pack's own: re-fitting trims and tops up, it does not redraw.
    assert abs(len(baked.strokes) - len(source.strokes)) < 0.1 * len(source.strokes)


def test_rebaking_is_deterministic(pack256):
    a, b = bake(pack256, size=128), bake(pack256, size=128)
    assert a.strokes == b.strokes
    assert all(np.array_equal(a.images[t][m], b.images[t][m])
               for t in range(a.n_tones) for m in range(a.n_levels))


def test_keep_width_keeps_the_levels_the_pack_has_and_adds_finer_ones(pack256):
    bigger = bake(pack256, size=512, mode="keep-width")
    assert bigger.sizes == [512, 256, 128, 64, 32, 16, 8]
    assert {s["width"] for s in bigger.strokes} == {1.6}
    for t in range(pack256.n_tones):
        for m in range(pack256.n_levels):
            assert np.array_equal(bigger.images[t][m + 1], pack256.images[t][m]), (t, m)
    assert worst_tone_error(bigger, pack256.targets) <= TOLERANCE
    assert inspect_pack(bigger)["ok"]

    smaller = bake(pack256, size=64, mode="keep-width")
    assert smaller.sizes == [64, 32, 16, 8]
    for t in range(pack256.n_tones):
        for m in range(4):
            assert np.array_equal(smaller.images[t][m], pack256.images[t][m + 2]), (t, m)


def test_quiet_silences_progress_but_never_a_warning(tmp_path, pack256, capsys):
    src = tamgen.write_pack(pack256, tmp_path / "src")
    code, out, err = run(["bake", str(src), "--size", "128", "-q", "-o",
                          str(tmp_path / "a")], capsys)
    assert code == 0 and out == "" and err == ""
    code, out, err = run(["bake", str(src), "--size", "64", "--keep-width", "-q", "-o",
                          str(tmp_path / "b")], capsys)
    assert code == 0 and out == "" and err == ""
    assert tamgen.load_pack(tmp_path / "b").sizes == [64, 32, 16, 8]

    # A pack whose recorded targets no longer match its strokes cannot keep them:
    # the warning shows even with -q.
    manifest = json.loads((src / "manifest.json").read_text())
    manifest["targets"] = [min(0.99, v + 0.1) for v in manifest["targets"]]
    (src / "manifest.json").write_text(json.dumps(manifest))
    code, out, err = run(["bake", str(src), "--size", "128", "-q", "-o",
                          str(tmp_path / "c")], capsys)
    assert code == 0 and out == ""
    assert err.startswith("tamgen: warning: at 128 px some levels are off their target")
