"""SVG draws a user's own brush (issue 18): a tapered, lens-shaped stroke image stays one.

``export --format svg`` and ``render -o x.svg`` of a pack made with ``--stroke``
write each stroke as the outline of its traced image (taper, width profile,
the ink's centre), not as a flat-ended rectangle of constant width.
"""

from __future__ import annotations

import itertools
import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from PIL import Image
from test_svg import SVG_NS, grey, rasterise  # skips without resvg-py
from test_svg_brush import brush_pack_and_tiles

import tamgen


def lens_brush(path, width: int = 400, height: int = 48) -> None:
    """A lens-shaped brush, pointed at both ends, a little denser in the middle."""
    x = np.linspace(-1, 1, width)[None, :]
    y = np.linspace(-1, 1, height)[:, None]
    half = 0.95 * (1 - x * x)
    ink = np.clip((half - np.abs(y)) * 12, 0, 1) * (0.8 + 0.2 * np.cos(1.5 * x))
    Image.fromarray(np.rint(255 * (1 - ink)).astype(np.uint8)).save(path)


@pytest.fixture(scope="module")
def lens_pack(tmp_path_factory):
    """A pack drawn with this file's brush (folder ``mybrush``) and its SVG tiles."""
    return brush_pack_and_tiles(tmp_path_factory.mktemp("lens"), lens_brush)


def outline_points(d: str) -> np.ndarray:
    return np.array(re.findall(r"-?\d+", d), dtype=np.float64).reshape(-1, 2) / 100.0


def end_to_middle_width(poly: np.ndarray) -> float:
    """Width of an outline near its two ends over its widest width (along its long axis)."""
    centred = poly - poly.mean(axis=0)
    axis = np.linalg.svd(centred, full_matrices=False)[2][0]
    along = centred @ axis
    across = centred @ np.array([-axis[1], axis[0]])
    bins = np.linspace(along.min(), along.max(), 11)
    widths = []
    for a, b in itertools.pairwise(bins):
        sel = (along >= a) & (along <= b)
        widths.append(np.ptp(across[sel]) if sel.sum() >= 2 else 0.0)
    return max(widths[0], widths[-1]) / max(max(widths), 1e-9)


def test_tiles_trace_the_brush_not_rectangles(lens_pack):
    """Whole strokes of the tile (not cut at its edge) are pointed, as the brush is."""
    _, out = lens_pack
    root = ET.fromstring((out / "tone1_mip0.svg").read_text())
    polys = [outline_points(p.get("d")) for p in root.iter(SVG_NS + "path")]
    inside = [p for p in polys if p.min() > 0.5 and p.max() < 127.5]
    assert len(inside) >= 5
    ratios = [end_to_middle_width(p) for p in inside]
    # A rectangle's ends are as wide as its middle (1.0); the lens's are points.
    assert np.median(ratios) < 0.4, ratios


def test_tiles_look_like_the_pack_images(lens_pack):
    pack_dir, out = lens_pack
    pack = tamgen.load_pack(pack_dir)
    for t in range(pack.n_tones):
        size = pack.sizes[0]
        svg = rasterise((out / f"tone{t}_mip0.svg").read_text(), size, size)
        png = pack.images[t][0] / 255.0
        assert abs(svg.mean() - png.mean()) < 0.015, t
        # Same strokes in the same places with the same shapes (rectangles: about 0.75).
        assert np.corrcoef(svg.ravel(), png.ravel())[0, 1] > 0.9, t


def test_tile_titles_name_the_pack_not_pencil(lens_pack):
    _, out = lens_pack
    title = ET.fromstring((out / "tone0_mip0.svg").read_text()).find(SVG_NS + "title").text
    assert title.startswith("mybrush tone 0 level 0"), title


def test_a_rendered_drawing_traces_the_brush(lens_pack):
    """A frame's SVG with the brush pack: the PNG's darkness, its strokes' shapes."""
    from surface_meshes import plane
    from tamgen.render import Scene
    from tamgen.render.mesh.meshes import prepare
    from tamgen.render.svg import render_svg

    pack_dir, _ = lens_pack
    with Scene(256, 256) as scene:
        scene.set_mesh(prepare(plane(), name="plane"))
        scene.set_pack(pack_dir)
        scene.rotation, scene.light, scene.ambient = (0.0, 0.0), (0.0, 40.0), 0.0
        scene.tone, scene.silhouettes = "blend", False
        png = grey(scene.render())
        drawing = render_svg(scene)
    svg = rasterise(drawing.svg, 256, 256)
    assert abs(svg.mean() - png.mean()) < 0.02, (svg.mean(), png.mean())
    assert np.corrcoef(svg.ravel(), png.ravel())[0, 1] > 0.85
    root = ET.fromstring(drawing.svg)
    polys = [outline_points(p.get("d")) for g in root.iter(SVG_NS + "g")
             if g.get("{http://www.inkscape.org/namespaces/inkscape}label", "").startswith("tone")
             for p in g.iter(SVG_NS + "path")]
    assert len(polys) > 20
    assert np.median([end_to_middle_width(p) for p in polys]) < 0.5
