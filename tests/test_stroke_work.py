"""A strokes.json whose redrawing would take hours is refused before drawing (issue 25, 2).

Every stroke of a crafted list may be within bounds (as wide as the tile, two
tiles long) and still the list as a whole kept ``inspect`` busy 81 s, ``bake``
75 s and ``export -f svg`` 177 s with 2000 such strokes, where a pack may hold
two million.  The drawing work is estimated first (:mod:`tamgen.work`) and above
the limit the command ends in one line, naming ``TAMGEN_WORK_LIMIT``.
"""

from __future__ import annotations

import json
import re
import shutil
import time

import pytest
from cli_run import one_line, run

import tamgen
from tamgen.baking import load_strokes, pack_params
from tamgen.bundled import bundled_pack_path
from tamgen.strokes import Stroke, rasterize
from tamgen.work import DEFAULT_LIMIT, ENV, STAMP_OVERHEAD, WorkLimitError, stroke_work


def _crafted(tmp_path, n, width=256.0, length=2.0):
    """The bundled pencil pack with ``n`` strokes as wide as its tile and two tiles long."""
    crafted = tmp_path / f"crafted{n}"
    shutil.copytree(bundled_pack_path("pencil"), crafted)
    doc = json.loads((crafted / "strokes.json").read_text())
    first = doc["strokes"][0]
    tones = json.loads((crafted / "manifest.json").read_text())["tones"]
    doc["strokes"] = [{**first, "id": i, "tone": i * tones // n, "level": 5, "width": width,
                       "length": length, "x": (i * 0.37) % 1, "y": (i * 0.61) % 1,
                       "angle": (i * 7.3) % 180} for i in range(n)]
    (crafted / "strokes.json").write_text(json.dumps(doc))
    return crafted


@pytest.fixture(scope="module")
def crafted(tmp_path_factory):
    return _crafted(tmp_path_factory.mktemp("work"), 2000)


@pytest.mark.parametrize("command", ["inspect", "bake", "svg", "threshold"])
def test_a_crafted_stroke_list_is_refused_in_one_line_at_once(crafted, tmp_path, capsys,
                                                               monkeypatch, command):
    monkeypatch.delenv(ENV, raising=False)
    out = tmp_path / "out"
    argv = {"inspect": ["inspect", crafted],
            "bake": ["bake", crafted, "-o", out, "-q"],
            "svg": ["export", crafted, "-f", "svg", "-o", out, "-q"],
            "threshold": ["export", crafted, "-f", "threshold", "-o", out, "-q"]}[command]
    start = time.perf_counter()
    code, _, err = run(argv, capsys)
    elapsed = time.perf_counter() - start
    assert code == 1
    line = one_line(err)
    assert "2000 strokes" in line and f"{ENV}=" in line and "(or off)" in line
    # Drawing it took 75-177 s; the refusal is the pack's read and an estimate.
    assert elapsed < 5, elapsed
    assert not out.exists()


def test_a_bake_at_a_larger_size_counts_the_larger_drawing(tmp_path, capsys, monkeypatch):
    # 200 crafted strokes pass at 256 px (1.6e8 units); scaled to 2048 px they are 64x that.
    monkeypatch.delenv(ENV, raising=False)
    pack = tamgen.load_pack(_crafted(tmp_path, 200))
    params = pack_params(pack)
    assert len(load_strokes(pack, pack.n_tones, pack.n_levels)) == 200
    with pytest.raises(WorkLimitError, match="at 2048 px"):
        load_strokes(pack, pack.n_tones, pack.n_levels, params.level_sizes(2048), 8.0)


@pytest.mark.parametrize("name", ["pencil", "ink"])
def test_the_bundled_packs_pass_at_every_size(name, monkeypatch):
    monkeypatch.delenv(ENV, raising=False)
    pack = tamgen.load_pack(bundled_pack_path(name))
    params = pack_params(pack)
    strokes = [Stroke.from_json(s) for s in pack.strokes]
    for size in (32, 64, 128, 256, 512, 1024, 2048):
        factor = size / params.size
        load_strokes(pack, pack.n_tones, pack.n_levels, params.level_sizes(size), factor)
        # With room to spare (the pencil preset generated at 2048 px estimates 7.2e7).
        assert stroke_work(strokes, params.level_sizes(size), factor) < DEFAULT_LIMIT / 10


def test_a_generated_light_stroke_pack_bakes(tmp_path, capsys, monkeypatch):
    # Strokes of 1% darkness up to 0.9 tone: thousands of strokes, each redrawn per level.
    monkeypatch.delenv(ENV, raising=False)
    pack = tamgen.generate("pencil", seed=2, overrides={
        "size": 32, "min_size": 8, "candidates": 4, "darkness_range": [0.01, 0.01]})
    assert len(pack.strokes) > 3000
    source = tamgen.write_pack(pack, tmp_path / "light")
    code, _, err = run(["bake", source, "-o", tmp_path / "baked", "-q"], capsys)
    assert code == 0, err
    assert (tmp_path / "baked" / "tone0_mip0.png").read_bytes() == \
        (source / "tone0_mip0.png").read_bytes()


def test_the_variable_lifts_the_limit_to_what_the_message_says(tmp_path, capsys, monkeypatch):
    source = _crafted(tmp_path, 20, width=64.0, length=1.0)
    monkeypatch.setenv(ENV, "1M")
    code, _, err = run(["bake", source, "-o", tmp_path / "a", "-q"], capsys)
    assert code == 1 and not (tmp_path / "a").exists()
    suggested = re.search(rf"{ENV}=(\S+) \(or off\)", one_line(err)).group(1)
    for setting in (suggested, "off"):
        monkeypatch.setenv(ENV, setting)
        out = tmp_path / f"b{setting}"
        code, _, err = run(["bake", source, "-o", out, "-q"], capsys)
        assert code == 0, err
        assert (out / "strokes.json").exists()


def test_a_limit_that_is_not_an_amount_is_one_line(crafted, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv(ENV, "lots")
    code, _, err = run(["bake", crafted, "-o", tmp_path / "out", "-q"], capsys)
    assert code == 1
    assert f"{ENV}='lots'" in one_line(err)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("angle,bend,wobble", [(0.0, 0.0, 0.0), (33.0, 0.02, 0.3),
                                               (80.0, 0.3, 2.0), (135.0, -0.05, 0.0)])
@pytest.mark.parametrize("width", [1.6, 12.0])
def test_the_estimate_is_the_rasterisers_window(angle, bend, wobble, width):
    # The pixels a stroke keeps lie in the window the estimate counts, and the window
    # is not much more than the band the stroke sweeps (it bounds work, not merely ink).
    stroke = Stroke(id=0, tone=0, level=0, x=0.4, y=0.6, angle=angle, length=0.5,
                    width=width, bend=bend, wobble=(wobble, 1.5, 0.3), taper=0.0)
    flat, _ = rasterize(stroke, 256)
    window = stroke_work([stroke], [256]) - STAMP_OVERHEAD
    assert len(flat) <= window <= 4 * (0.5 * 256 + 4) * (width + 4) * (1 + 4 * abs(bend) * 16
                                                                         + 2 * wobble)


def test_an_svg_export_counts_the_tiles_it_writes(tmp_path, capsys, monkeypatch):
    # Tile (t, m) holds every stroke of tones 0..t: bundled pencil's strokes are 7.5e6
    # units to draw and 9.3e6 to write as SVG tiles, so a limit between the two lets
    # bake through and stops the SVG export before its first file.
    source = bundled_pack_path("pencil")
    monkeypatch.setenv(ENV, "8M")
    code, _, err = run(["bake", source, "-o", tmp_path / "baked", "-q"], capsys)
    assert code == 0, err
    out = tmp_path / "svg"
    code, _, err = run(["export", source, "-f", "svg", "-o", out, "-q"], capsys)
    assert code == 1
    line = one_line(err)
    assert "SVG tiles" in line and f"{ENV}=" in line
    assert not out.exists() and [p.name for p in tmp_path.iterdir()] == ["baked"]
