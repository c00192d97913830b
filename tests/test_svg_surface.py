"""SVG output with surface coordinates (``-o x.svg --uv surface``), rasterised for real.

The strokes are mapped onto the surface through the lapped patches; these
tests compare the rasterised SVG with the surface-mode PNG of the same view,
read the hatch paths' directions from the document, and turn the model.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from cli_run import run as cli_run
from surface_meshes import cylinder
from test_surface import phase_shift
from test_svg import (
    INK_NS,
    SVG_NS,
    check_outline_matches_png,
    check_svg_matches_png,
    grey,
    rasterise,  # test_svg skips the module without resvg-py
)


@pytest.fixture(scope="module")
def goblet():
    from tamgen.render import Scene

    sc = Scene(1024, 768)
    sc.set_mesh("goblet")
    sc.set_pack("pencil")
    sc.uv = "surface"
    sc.rotation, sc.light = (20.0, 15.0), (30.0, 30.0)
    yield sc
    sc.release()


@pytest.fixture(scope="module")
def tube():
    from tamgen.render import Scene
    from tamgen.render.mesh.meshes import prepare

    sc = Scene(512, 384)
    sc.set_pack("pencil")
    sc.set_mesh(prepare(cylinder(), name="cylinder"))
    sc.uv, sc.direction = "surface", (0, 1, 0)
    sc.light = (0.0, 55.0)  # lit from above: light tones, the first hatching layer
    sc.silhouettes = False
    yield sc
    sc.release()


def test_goblet_surface_svg_matches_the_png(goblet):
    check_svg_matches_png(goblet, 0.2)


def test_goblet_surface_outline_matches_the_png(goblet):
    check_outline_matches_png(goblet)


def hatch_segments(svg: str) -> np.ndarray:
    """Every hatching centreline's segments as (n, 4) x0 y0 x1 y1 (plotter output)."""
    root = ET.fromstring(svg)
    out = []
    for g in root.iter(f"{SVG_NS}g"):
        if not g.get(f"{INK_NS}label", "").startswith("tone "):
            continue
        for p in g.iter(f"{SVG_NS}path"):
            xy = np.array(re.findall(r"-?\d+", p.get("d")), dtype=np.float64).reshape(-1, 2)
            out.append(np.c_[xy[:-1], xy[1:]])
    return np.concatenate(out) if out else np.zeros((0, 4))


def test_strokes_follow_the_surface_direction(tube):
    """On a tube hatched along its axis, the hatch paths run vertically, not at the
    pack's screen angle; most of their length within 15 degrees of vertical."""
    from tamgen.render.svg import render_svg

    tube.rotation = (0.0, 0.0)
    seg = hatch_segments(render_svg(tube, plotter=True).svg)
    d = seg[:, 2:] - seg[:, :2]
    length = np.hypot(d[:, 0], d[:, 1])
    assert length.sum() > 0
    off_vertical = np.degrees(np.arctan2(np.abs(d[:, 0]), np.abs(d[:, 1])))
    share = length[off_vertical <= 15.0].sum() / length.sum()
    assert share >= 0.8, share


def test_strokes_move_with_a_turning_surface(tube):
    """Turned 5 degrees, the SVG's strokes move as the surface-mode PNG's do (not fixed
    to the screen): the same phase shift in the middle of the tube."""
    from tamgen.render.svg import render_svg

    shifts = {}
    for what in ("png", "svg"):
        windows = []
        for yaw in (0.0, 5.0):
            tube.rotation = (yaw, 0.0)
            img = (grey(tube.render()) if what == "png"
                   else rasterise(render_svg(tube).svg, 512, 384))
            cy, cx = img.shape[0] // 2, img.shape[1] // 2
            windows.append(img[cy - 48:cy + 48, cx - 48:cx + 48])
        shifts[what] = phase_shift(*windows)
    tube.rotation = (0.0, 0.0)
    reference = shifts["png"][1]
    assert abs(reference) > 8.0, shifts
    assert abs(shifts["svg"][1] - reference) <= 0.25 * abs(reference), shifts


def test_surface_svg_is_deterministic_and_cli_writes_it(capsys, tmp_path):
    out = tmp_path / "tube.svg"
    code, _, err = cli_run(["render", "goblet", "--uv", "surface", "--size", "256x192",
                            "-q", "-o", str(out)], capsys)
    assert int(code or 0) == 0, err
    first = out.read_bytes()
    assert b"<path" in first and b"clipPath" not in first
    code, _, err = cli_run(["render", "goblet", "--uv", "surface", "--size", "256x192",
                            "-q", "--force", "-o", str(out)], capsys)
    assert int(code or 0) == 0, err
    assert out.read_bytes() == first


def test_tube_at_a_pitch_draws_the_pngs_tone_at_every_tone():
    """Issue 18's defect: the surface SVG of a tube at pitch 10 was off the PNG by 0.03-0.055
    overall and up to 0.1 in a band of tones.  The PNG was off: the old threshold map,
    fetched filtered on surfaces, blended thresholds before the ramp (lighter light
    tones, darker dark ones; the SVG followed the tone map, as blend mode does).
    With the new threshold map the two agree overall and in every band of tones."""
    from scipy import ndimage
    from tamgen.render import Scene
    from tamgen.render.mesh.meshes import prepare
    from tamgen.render.svg import render_svg
    from tamgen.render.svg.frame_buffers import read_frame_buffers

    with Scene(1024, 768) as sc:
        sc.set_pack("pencil")
        sc.set_mesh(prepare(cylinder(), name="cylinder"))
        sc.uv, sc.direction, sc.silhouettes = "surface", (0, 1, 0), False
        sc.rotation, sc.light, sc.tone = (20.0, 10.0), (30.0, 30.0), "threshold"
        png = grey(sc.render())
        svg = rasterise(render_svg(sc).svg, 1024, 768)
        tone = read_frame_buffers(sc).tone
    model = np.isfinite(tone) & ~ndimage.binary_dilation(~np.isfinite(tone), iterations=4)
    assert abs(svg[model].mean() - png[model].mean()) < 0.01, (svg[model].mean(),
                                                               png[model].mean())
    bands = 0
    for lo in np.arange(-1.0, 5.0, 0.5):
        band = model & (tone >= lo) & (tone < lo + 0.5)
        if band.sum() >= 5000:
            bands += 1
            assert abs(svg[band].mean() - png[band].mean()) < 0.03, (lo, svg[band].mean(),
                                                                     png[band].mean())
    assert bands >= 6
