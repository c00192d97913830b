"""Print, large frames and compositing (issue 24, part 1), as a user runs `tamgen render`.

One scale for the whole drawing (``--scale``, ``--dpi`` with a paper size), a
transparent background, the compositing passes, turntables as PNG sequences,
and a plotter SVG that keeps the PNG's tone.  (Peak memory of large SVG frames
is measured in benchmarks/bench_print.py.)
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from cli_run import run as cli_run
from PIL import Image
from scipy import ndimage
from skimage.morphology import skeletonize


def run(capsys, *args):
    code, out, err = cli_run(list(args), capsys)
    return int(code or 0), out, err


def grey(path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("L"), dtype=np.float64) / 255.0


SIZE = "320x240"
VIEW = ["goblet", "--size", SIZE, "--rotate", "20,15", "--light", "30,30"]


@pytest.fixture(scope="module")
def scaled(tmp_path_factory):
    """The goblet at 1x and at --scale 4, drawing and lines alone (white ink), as PNGs."""
    import contextlib
    import io

    from tamgen.cli import main

    tmp = tmp_path_factory.mktemp("scale")
    out = {}
    for name, extra in (("x1", []), ("x4", ["--scale", "4"]),
                        ("x1-lines", ["--ink", "white"]),
                        ("x4-lines", ["--ink", "white", "--scale", "4"])):
        path = tmp / f"{name}.png"
        with contextlib.redirect_stderr(io.StringIO()), pytest.raises(SystemExit) as exc:
            main(["render", *VIEW, *extra, "-o", str(path), "-q"])
        assert not exc.value.code
        out[name] = path
    return out


def test_a_4x_frame_is_the_1x_drawing_at_4x_the_detail(scaled):
    x1, x4 = grey(scaled["x1"]), grey(scaled["x4"])
    assert x4.shape == (960, 1280) and x1.shape == (240, 320)
    model = x1 < 0.999
    # The same darkness (the issue: within 0.03).
    assert abs(x1.mean() - x4.mean()) < 0.03, (1 - x1.mean(), 1 - x4.mean())
    # The same drawing: shrunk back to 1x it lines up with the 1x frame, stroke for stroke.
    small = x4.reshape(240, 4, 320, 4).mean(axis=(1, 3))
    blur = 1.5
    a, b = ndimage.gaussian_filter(x1, blur)[model], ndimage.gaussian_filter(small, blur)[model]
    assert np.corrcoef(a, b)[0, 1] > 0.65  # the 1x frame against one without --scale: 0.3
    # Not a magnified texture: at 4x the strokes have crisp edges, a step from one pixel
    # to the next where the 1x frame magnified 4x ramps over four.  (Not "few grey
    # pixels": pencil strokes are grey with grain, and the previewer draws them so.)
    inside = ndimage.binary_erosion(ndimage.zoom(model, 4, order=0), iterations=8)

    def sharpness(img):
        return np.abs(np.diff(img, axis=1))[inside[:, 1:]].mean()

    magnified = ndimage.zoom(x1, 4, order=1)
    assert sharpness(x4) > 2.0 * sharpness(magnified), (sharpness(x4), sharpness(magnified))


def line_width(image: np.ndarray) -> float:
    lines = image < 0.5
    return lines.sum() / max(skeletonize(lines).sum(), 1)


def test_a_4x_frame_has_4x_wide_outlines(scaled):
    w1, w4 = line_width(grey(scaled["x1-lines"])), line_width(grey(scaled["x4-lines"]))
    assert 3.4 < w4 / w1 < 4.6, (w1, w4)


def test_dpi_fills_the_paper_and_tags_the_png(capsys, tmp_path):
    out = tmp_path / "a5.png"
    code, _, err = run(capsys, "render", *VIEW, "--paper", "A5", "--dpi", "100",
                       "--margin", "5", "-o", str(out), "-q")
    assert code == 0, err
    with Image.open(out) as im:
        # A5 turned landscape for a landscape frame: 210 x 148 mm at 100 dpi.
        assert im.size == (827, 583)
        assert round(im.info["dpi"][0]) == 100
        page = np.asarray(im.convert("L"), dtype=np.float64) / 255
    ink = np.argwhere(page < 0.5)
    # Centred, inside the 5 mm (20 px) margin, and filling it one way.
    assert ink[:, 0].min() >= 19 and ink[:, 1].min() >= 19
    assert ink[:, 0].max() <= 583 - 20 and ink[:, 1].max() <= 827 - 20
    assert abs((ink[:, 1].min() + ink[:, 1].max()) / 2 - 827 / 2) < 30


@pytest.mark.parametrize("args, words", [
    (["--dpi", "300"], "--dpi 300 needs a paper size"),
    (["--paper", "A4", "--dpi", "300", "--scale", "2"], "give one"),
    (["--scale", "40"], "16"),  # click's range
    (["--size", "4096x4096", "--scale", "4"], "more than 8192 pixels"),
    (["--paper", "A4"], "--dpi"),  # a paper size for a PNG
])
def test_bad_scales_are_usage_mistakes(capsys, tmp_path, args, words):
    out = tmp_path / "x.png"
    code, _, err = run(capsys, "render", "goblet", *args, "-o", str(out))
    assert code == 2 and words in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


def test_transparent_background_writes_alpha(capsys, tmp_path):
    opaque, clear = tmp_path / "o.png", tmp_path / "t.png"
    for path, extra in ((opaque, []), (clear, ["--background", "transparent"])):
        code, _, err = run(capsys, "render", *VIEW, *extra, "-o", str(path), "-q")
        assert code == 0, err
    rgba = np.asarray(Image.open(clear))
    rgb = np.asarray(Image.open(opaque))
    assert rgba.shape == (240, 320, 4) and rgb.shape == (240, 320, 3)
    alpha = rgba[:, :, 3]
    assert alpha[0, 0] == 0 and (alpha == 0).mean() > 0.5
    solid = alpha == 255
    assert solid.mean() > 0.1
    # The model's pixels are the opaque frame's.
    assert np.abs(rgba[solid][:, :3].astype(int) - rgb[solid].astype(int)).max() <= 1


def test_passes_are_aligned_images_to_composite(capsys, tmp_path):
    out = tmp_path / "g.png"
    code, _, err = run(capsys, "render", *VIEW, "--passes", "-o", str(out))
    assert code == 0, err
    names = {p.name for p in tmp_path.iterdir()}
    assert names == {"g.png", "g.hatching.png", "g.lines.png", "g.toon.png", "g.depth.png"}
    for name in names:
        assert "g.png" in err and name in err  # the summary names every file
    hatching = np.asarray(Image.open(tmp_path / "g.hatching.png"))
    lines = np.asarray(Image.open(tmp_path / "g.lines.png"))
    toon = np.asarray(Image.open(tmp_path / "g.toon.png"))
    depth = np.asarray(Image.open(tmp_path / "g.depth.png"))
    assert hatching.shape == lines.shape == toon.shape == (240, 320, 4)
    assert depth.shape == (240, 320) and depth.dtype == np.uint16
    model = toon[:, :, 3] > 0
    # The same silhouette in every pass; the hatching is ink inside it, paper left clear.
    assert (model == (depth < 65535)).mean() > 0.99
    assert not (hatching[:, :, 3] > 0)[~model].any()
    inked = hatching[:, :, 3][model]
    assert 0.2 < (inked == 0).mean() < 0.9 and (inked > 128).mean() > 0.05
    assert (hatching[:, :, :3][hatching[:, :, 3] > 0] == 0).all()  # black ink
    # Over the toon pass, the toon colour shows between the strokes.
    a = hatching[:, :, 3:] / 255.0
    over = hatching[:, :, :3] * a + toon[:, :, :3] * (1 - a)
    clear = model & (hatching[:, :, 3] == 0)
    assert np.abs(over[clear] - toon[:, :, :3][clear]).max() == 0
    # Lines alone: a thin outline, and no hatching in it.
    drawn = lines[:, :, 3] > 0
    assert 0.005 < drawn.mean() < 0.1 and (lines[drawn][:, :3] < 60).all()
    # Hatching, then lines, over white paper is the PNG.
    paper = np.full((240, 320, 3), 255.0)
    for layer in (hatching, lines):
        a = layer[:, :, 3:] / 255.0
        paper = layer[:, :, :3] * a + paper * (1 - a)
    png = np.asarray(Image.open(out)).astype(np.float64)
    assert np.abs(paper - png).mean() < 1.0
    # Across the round cup, its middle faces the camera: nearer (darker) than its sides.
    rows = np.flatnonzero(model.any(axis=1))
    row = rows[0] + (rows[-1] - rows[0]) // 4
    cols = np.flatnonzero(model[row])
    middle = depth[row, (cols[0] + cols[-1]) // 2]
    assert middle < depth[row, cols[0] + 2] and middle < depth[row, cols[-1] - 2]
    assert "black" in Image.open(tmp_path / "g.depth.png").info.get("tamgen:depth", "")


def test_passes_only_with_a_png(capsys, tmp_path):
    code, _, err = run(capsys, "render", "goblet", "--passes", "-o", str(tmp_path / "x.svg"))
    assert code == 2 and "--passes only applies to a .png output" in err


def test_turntable_as_a_png_sequence(capsys, tmp_path):
    out = tmp_path / "spin"
    args = ["render", "goblet", "--size", "64x48", "--turntable", "3", "-o", str(out)]
    code, _, err = run(capsys, *args, "--background", "transparent")
    assert code == 0, err
    frames = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
    assert frames == ["frame-000.png", "frame-001.png", "frame-002.png"]
    first = np.asarray(Image.open(out / "frame-000.png"))
    assert first.shape == (48, 64, 4) and first[0, 0, 3] == 0
    assert not np.array_equal(first, np.asarray(Image.open(out / "frame-001.png")))
    # The folder is tamgen's: --force replaces it, but not once it holds a user's file.
    code, _, err = run(capsys, *args, "--force", "-q")
    assert code == 0, err
    (out / "notes.txt").write_text("mine")
    code, _, err = run(capsys, *args, "--force")
    assert code != 0 and "notes.txt" in err
    assert (out / "notes.txt").exists()


def plotter_and_png_darkness(pack, uv: str) -> tuple[float, float]:
    """The goblet's mean darkness over the model in the PNG and in its --plotter SVG."""
    from tamgen.render import Scene
    from tamgen.render.svg import render_svg
    from tamgen.render.svg.frame_buffers import read_frame_buffers
    from test_svg import rasterise

    with Scene(512, 384) as scene:
        scene.set_mesh("goblet")
        scene.set_pack(pack)
        scene.uv = uv
        png = scene.render().mean(axis=2) / 255
        model = np.isfinite(read_frame_buffers(scene).tone)
        drawing = render_svg(scene, plotter=True)
    svg = rasterise(drawing.svg, 512, 384)
    return 1 - png[model].mean(), 1 - svg[model].mean()


@pytest.mark.parametrize("uv", ["screen", "surface"])
def test_plotter_keeps_the_pngs_tone(uv):
    dark_png, dark_svg = plotter_and_png_darkness("pencil", uv)
    assert dark_png > 0.2
    assert abs(dark_png - dark_svg) < 0.05, (dark_png, dark_svg)  # 0.25 darker before


@pytest.mark.parametrize("uv", ["screen", "surface"])
def test_plotter_keeps_the_pngs_tone_with_a_users_brush(tmp_path, uv):
    """A pack drawn with a stroke image (``generate --stroke``, here an 8 px lens brush):
    one 2 px pen line per stroke laid 0.30 against the PNG's 0.40, however many strokes
    it kept; a brush wider than the pen is filled with lines side by side, as many as
    the ink the raster lays over the stroke (the image's mean coverage) asks for."""
    from test_svg_brush import lens_brush

    import tamgen

    lens_brush(tmp_path / "brush.png")
    pack = tamgen.generate(preset="pencil", seed=3, overrides={
        "style": "image", "stroke_image": str(tmp_path / "brush.png"), "size": 128,
        "min_size": 32})
    dark_png, dark_svg = plotter_and_png_darkness(
        tamgen.write_pack(pack, tmp_path / "mybrush"), uv)
    assert dark_png > 0.2
    assert abs(dark_png - dark_svg) < 0.05, (dark_png, dark_svg)


def test_svg_summary_prints_plain_numbers(capsys, tmp_path):
    code, _, err = run(capsys, "render", "goblet", "--size", "256x192", "-o",
                       str(tmp_path / "g.svg"))
    assert code == 0, err
    assert "e+" not in err and re.search(r"pen-up travel \d+(\.\d)? mm -> \d+(\.\d)? mm", err)


def test_a_scaled_svg_keeps_the_1x_page(capsys, tmp_path):
    """At --scale 4 the SVG is the 1x drawing's page with 4x the detail, not 4x the paper."""
    import xml.etree.ElementTree as ET

    pages = []
    for name, extra in (("a", []), ("b", ["--scale", "4"])):
        code, _, err = run(capsys, "render", "goblet", "--size", "200x150", *extra, "-o",
                           str(tmp_path / f"{name}.svg"), "-q")
        assert code == 0, err
        root = ET.fromstring((tmp_path / f"{name}.svg").read_text())
        pages.append((root.get("width"), root.get("height")))
    assert pages[0] == pages[1]
