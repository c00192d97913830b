"""SVG output: `tamgen render -o x.svg` and `tamgen export --format svg`, rasterised for real.

The SVGs are rasterised with resvg (the ``resvg-py`` wheel, self-contained)
and compared with the PNG the previewer renders from the same view.
"""

from __future__ import annotations

import io
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from cli_run import run as cli_run
from PIL import Image
from scipy import ndimage

import tamgen

resvg_py = pytest.importorskip("resvg_py", reason="resvg-py (a dev extra) is not installed")

SVG_NS = "{http://www.w3.org/2000/svg}"
INK_NS = "{http://www.inkscape.org/namespaces/inkscape}"


def rasterise(svg: str, width: int, height: int) -> np.ndarray:
    """Grey 0..1 (1 = paper) of ``svg`` at ``width`` x ``height`` pixels, on white."""
    png = resvg_py.svg_to_bytes(svg_string=svg, width=width, height=height,
                                background="#ffffff", dpi=96)
    return np.asarray(Image.open(io.BytesIO(bytes(png))).convert("L"), dtype=np.float64) / 255


def run(capsys, *args: str) -> tuple[int, str, str]:
    code, out, err = cli_run(args, capsys)
    return int(code or 0), out, err


@pytest.fixture(scope="module")
def goblet():
    from tamgen.render import Scene

    sc = Scene(1024, 768)
    sc.set_mesh("goblet")
    sc.set_pack("pencil")
    sc.rotation, sc.light = (20.0, 15.0), (30.0, 30.0)
    yield sc
    sc.release()


def grey(image: np.ndarray) -> np.ndarray:
    return image.astype(np.float64).mean(axis=2) / 255


def check_svg_matches_png(scene, min_darkness: float):
    """The scene's SVG, rasterised: the PNG's mean darkness over the model within 0.05,
    nothing drawn off the model (clipped in geometry, not hidden by fills)."""
    from tamgen.render.svg import render_svg
    from tamgen.render.svg.frame_buffers import read_frame_buffers

    png = grey(scene.render())
    drawing = render_svg(scene)
    svg = rasterise(drawing.svg, scene.width, scene.height)
    model = np.isfinite(read_frame_buffers(scene).tone)
    assert model.mean() > 0.1
    dark_png, dark_svg = 1 - png[model].mean(), 1 - svg[model].mean()
    assert dark_png > min_darkness
    assert abs(dark_png - dark_svg) < 0.05, (dark_png, dark_svg)
    off = ~ndimage.binary_dilation(model, iterations=3)
    assert (svg[off] > 0.9).mean() > 0.999
    assert drawing.stats["hatching_paths"] > 500 and drawing.stats["line_paths"] >= 1
    return drawing


def test_goblet_svg_matches_the_png(goblet):
    drawing = check_svg_matches_png(goblet, 0.3)
    assert drawing.stats["travel_after_mm"] < 0.5 * drawing.stats["travel_before_mm"]


def test_goblet_outline_matches_the_png(goblet):
    check_outline_matches_png(goblet)


def check_outline_matches_png(goblet):
    """With white ink the frame is lines only: 90% of the PNG's line pixels have SVG ink
    within 2 px, and the SVG has no line the PNG lacks."""
    from tamgen.render.svg import render_svg

    goblet.ink = "white"
    try:
        png_lines = grey(goblet.render()) < 0.5
        svg_lines = rasterise(render_svg(goblet).svg, goblet.width, goblet.height) < 0.5
    finally:
        goblet.ink = "black"
    assert png_lines.sum() > 1000
    near_svg = ndimage.binary_dilation(svg_lines, iterations=2)
    assert near_svg[png_lines].mean() >= 0.9
    near_png = ndimage.binary_dilation(png_lines, iterations=2)
    assert near_png[svg_lines].mean() >= 0.9


def test_document_is_plain_svg_with_layers_and_units(goblet):
    from tamgen.render.svg import render_svg

    text = render_svg(goblet, paper="A4").svg
    root = ET.fromstring(text)  # valid XML
    assert root.get("width") == "297mm" and root.get("height") == "210mm"  # landscape frame
    assert root.get("viewBox") == "0 0 29700 21000"
    for banned in ("image", "clipPath", "mask", "rect", "pattern"):
        assert not list(root.iter(SVG_NS + banned)), banned
    labels = [g.get(INK_NS + "label") for g in root.iter(SVG_NS + "g")
              if g.get(INK_NS + "groupmode") == "layer"]
    assert labels == [f"tone {t}" for t in range(6)] + ["silhouettes"]
    # Every path lies on the paper inside the 10 mm margin.
    coords = []
    for p in root.iter(SVG_NS + "path"):
        coords.extend(float(v) for v in p.get("d").replace("M", " ").replace("L", " ")
                      .replace("Z", " ").split())
    xy = np.array(coords).reshape(-1, 2) / 100
    assert xy[:, 0].min() >= 9.9 and xy[:, 0].max() <= 297 - 9.9
    assert xy[:, 1].min() >= 9.9 and xy[:, 1].max() <= 210 - 9.9


def test_plotter_writes_centrelines_at_one_width(goblet):
    from tamgen.render.svg import render_svg

    root = ET.fromstring(render_svg(goblet, plotter=True).svg)
    layers = [g for g in root.iter(SVG_NS + "g") if g.get(INK_NS + "groupmode") == "layer"]
    assert {g.get("fill") for g in layers} == {"none"}
    assert len({g.get("stroke-width") for g in layers}) == 1
    paths = list(root.iter(SVG_NS + "path"))
    assert paths and not any("Z" in p.get("d") or p.get("fill-opacity") for p in paths)


def test_same_input_same_bytes(goblet):
    from tamgen.render.svg import render_svg

    assert render_svg(goblet).svg == render_svg(goblet).svg


def test_render_cli_writes_svg(capsys, tmp_path):
    out = tmp_path / "goblet.svg"
    code, _, err = run(capsys, "render", "goblet", "--size", "320x240", "--paper", "A4",
                       "--margin", "15", "-o", str(out))
    assert code == 0, err
    assert "wrote" in err and "pen-up travel" in err
    root = ET.fromstring(out.read_text())
    assert root.get("width") == "297mm"


@pytest.mark.parametrize("args, words", [
    (["--mode", "toon"], "sketch mode only"),
    (["--paper", "B7"], "paper size"),
    (["--paper", "A4", "--margin", "150"], "leaves no room"),
    (["--paper", "A4", "--margin=-3"], "zero or more"),
    (["--uv", "mesh"], "screen or surface coordinates"),
])
def test_render_svg_bad_input_one_line_nothing_written(capsys, tmp_path, args, words):
    out = tmp_path / "x.svg"
    code, _, err = run(capsys, "render", "goblet", "--size", "64x48", "-o", str(out), *args)
    assert code != 0
    assert words in err and len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_paper_size_with_png_is_refused(capsys, tmp_path):
    code, _, err = run(capsys, "render", "goblet", "--paper", "A4", "-o", str(tmp_path / "x.png"))
    assert code == 2 and "for .svg output" in err
    assert list(tmp_path.iterdir()) == []


VPYPE = shutil.which("vpype", path=str(Path(sys.executable).parent)) or shutil.which("vpype")


@pytest.mark.skipif(VPYPE is None, reason="vpype is not installed (pip install vpype)")
def test_vpype_reads_the_drawing(tmp_path, goblet):
    from tamgen.render.svg import render_svg

    path = tmp_path / "drawing.svg"
    path.write_text(render_svg(goblet, paper="A4", plotter=True).svg)
    exe = VPYPE
    result = subprocess.run([exe, "read", str(path), "stat"], capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stderr
    assert "Layer 1" in result.stdout or "layer" in result.stdout.lower()
    assert "Total" in result.stdout or "total" in result.stdout.lower()


# ------------------------------------------------------------------ export

@pytest.fixture(scope="module")
def pencil_export(tmp_path_factory):
    from tamgen.export import export_pack

    out = tmp_path_factory.mktemp("svg") / "pencil-svg"
    export_pack("pencil", out, "svg")
    return out


def test_export_round_trip_tone3(pencil_export):
    pack = tamgen.load_pack(tamgen.bundled.resolve_pack("pencil"))
    for t, m in ((3, 0), (0, 0), (5, 1), (2, 3)):
        size = pack.sizes[m]
        svg = rasterise((pencil_export / f"tone{t}_mip{m}.svg").read_text(), size, size)
        png = pack.images[t][m] / 255
        assert abs(svg.mean() - png.mean()) < 0.03, (t, m, svg.mean(), png.mean())


def test_export_tiles_seamlessly(pencil_export):
    """Across the wrap edge the SVG tile continues like its own interior, as the PNG does."""
    svg = rasterise((pencil_export / "tone3_mip0.svg").read_text(), 256, 256)
    wrap_cols = np.abs(svg[:, 0] - svg[:, -1]).mean()
    wrap_rows = np.abs(svg[0] - svg[-1]).mean()
    interior = np.abs(np.diff(svg, axis=1)).mean()
    assert wrap_cols < 1.5 * interior and wrap_rows < 1.5 * interior
    # Strokes were cut at the edge, not dropped: the border is as dark as the middle.
    border = np.r_[svg[:, :4].ravel(), svg[:, -4:].ravel()]
    assert abs(border.mean() - svg.mean()) < 0.05


def test_export_layers_and_manifest(pencil_export):
    from tamgen.export import read_manifest

    manifest = read_manifest(pencil_export, expect="svg")
    assert manifest["files"][3][0] == "tone3_mip0.svg"
    assert manifest["layers"][0] == "layers_mip0.svg"
    root = ET.fromstring((pencil_export / "layers_mip0.svg").read_text())
    layers = [g for g in root.iter(SVG_NS + "g") if g.get(INK_NS + "groupmode") == "layer"]
    assert [g.get(INK_NS + "label") for g in layers] == [f"tone {t}" for t in range(6)]
    # Showing layers 0..3 draws tone 3: the same paths as tone3_mip0.svg.
    tile = ET.fromstring((pencil_export / "tone3_mip0.svg").read_text())
    shown = sorted(p.get("d") for g in layers[:4] for p in g.iter(SVG_NS + "path"))
    assert shown == sorted(p.get("d") for p in tile.iter(SVG_NS + "path"))


def test_export_svg_needs_strokes(capsys, tmp_path, pencil_small):
    from test_render_helpers import synthetic_pack

    src = tamgen.write_pack(synthetic_pack(size=32, n_levels=2), tmp_path / "hand")
    code, _, err = run(capsys, "export", str(src), "--format", "svg", "-o", str(tmp_path / "o"))
    assert code == 1 and "strokes.json" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_export_svg_cli_summary_deterministic_and_untouched_pack(capsys, tmp_path,
                                                                 small_pack_dir):
    pack = tamgen.load_pack(small_pack_dir)
    before = [[img.copy() for img in lv] for lv in pack.images]
    outs = []
    for tag in ("a", "b"):
        out = tmp_path / tag
        code, stdout, stderr = run(capsys, "export", str(small_pack_dir), "--format", "svg",
                                   "-o", str(out))
        assert code == 0 and stdout == "", stdout  # "wrote X" goes to stderr
        assert len(stderr.strip().splitlines()) == 1 and "svg" in stderr
        outs.append(out)
    names = sorted(p.name for p in outs[0].iterdir())
    assert f"tone{pack.n_tones - 1}_mip{pack.n_levels - 1}.svg" in names
    for name in names:
        assert (outs[0] / name).read_bytes() == (outs[1] / name).read_bytes(), name
    from tamgen.export import export_pack

    export_pack(pack, tmp_path / "c", "svg")
    assert all(np.array_equal(pack.images[t][m], before[t][m])
               for t in range(pack.n_tones) for m in range(pack.n_levels))


def test_export_svg_failure_mid_write_leaves_nothing(capsys, tmp_path, monkeypatch,
                                                     small_pack_dir):
    import errno
    import os

    from tamgen.export import svg as svg_format

    real, calls = svg_format.write_text, {"n": 0}

    def failing(path, text):
        calls["n"] += 1
        if calls["n"] == 2:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(path, text)

    monkeypatch.setattr(svg_format, "write_text", failing)
    out = tmp_path / "out"
    before = sorted(p.name for p in tmp_path.iterdir())
    code, stdout, stderr = run(capsys, "export", str(small_pack_dir), "--format", "svg",
                               "-o", str(out))
    assert code == 1 and stdout == "" and "No space left" in stderr
    assert len(stderr.strip().splitlines()) == 1
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == before


@pytest.mark.parametrize("zoom, tone, level", [(0.5, "threshold", 1), (0.3, "blend", 2)])
def test_a_farther_model_draws_the_coarser_level_like_the_png(goblet, zoom, tone, level):
    from tamgen.render.svg import render_svg
    from tamgen.render.svg.frame_buffers import read_frame_buffers

    goblet.zoom, goblet.tone = zoom, tone
    try:
        png = grey(goblet.render())
        drawing = render_svg(goblet)
        model = np.isfinite(read_frame_buffers(goblet).tone)
    finally:
        goblet.zoom, goblet.tone = 1.0, "threshold"
    assert drawing.stats["level"] == level
    svg = rasterise(drawing.svg, 1024, 768)
    assert abs((1 - png[model].mean()) - (1 - svg[model].mean())) < 0.05


def test_export_of_a_stroke_image_pack_keeps_its_tones(capsys, tmp_path):
    from PIL import ImageDraw

    stroke = Image.new("L", (200, 40), 255)
    ImageDraw.Draw(stroke).line((10, 20, 190, 18), fill=0, width=8)
    stroke.save(tmp_path / "stroke.png")
    pack_dir = tmp_path / "imgpack"
    code, _, err = run(capsys, "generate", "--stroke", str(tmp_path / "stroke.png"), "--size",
                       "64", "--min-size", "16", "--seed", "2", "-o", str(pack_dir), "-q")
    assert code == 0, err
    code, _, err = run(capsys, "export", str(pack_dir), "--format", "svg", "-o",
                       str(tmp_path / "out"), "-q")
    assert code == 0, err
    pack = tamgen.load_pack(pack_dir)
    for t in range(pack.n_tones):
        svg = rasterise((tmp_path / "out" / f"tone{t}_mip0.svg").read_text(), 64, 64)
        assert abs(svg.mean() - pack.images[t][0].mean() / 255) < 0.03, t


def test_depth_scaled_lines_keep_their_widths(goblet):
    from tamgen.render.svg import render_svg

    goblet.depth_scaled_lines, goblet.zoom = True, 0.5
    try:
        root = ET.fromstring(render_svg(goblet).svg)
    finally:
        goblet.depth_scaled_lines, goblet.zoom = False, 1.0
    (layer,) = [g for g in root.iter(SVG_NS + "g") if g.get(INK_NS + "label") == "silhouettes"]
    nominal = float(layer.get("stroke-width"))
    widths = [float(p.get("stroke-width")) for p in layer.iter(SVG_NS + "path")]
    # Twice as far as the reference distance: about half the nominal width, as in the PNG.
    assert widths and all(0.4 * nominal < w < 0.6 * nominal for w in widths), (nominal, widths)
