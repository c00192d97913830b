"""SVG draws a user's own brush (issue 18): a tapered, lens-shaped stroke image stays one.

A pack made with ``--stroke`` exports (``export --format svg``) and renders
(``render -o x.svg``) each stroke as its stroke image's traced ink contours,
laid along the stroke as the raster lays the image.  Rasterised, the SVG has
the PNG's tone and the PNG's stroke ends: the ink near a stroke's tips against
the ink at its middle, read along every stroke of the pack from both images
(a flat-ended rectangle has as much ink at its ends as in its middle).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from PIL import Image
from scipy import ndimage
from test_svg import SVG_NS, grey, rasterise  # skips without resvg-py

import tamgen


def lens_brush(path, width: int = 480, height: int = 48) -> None:
    """A lens-shaped brush: pointed ends, fuller near its start, a soft edge, a dense
    middle and some grain."""
    x = np.linspace(-1, 1, width)[None, :]
    y = np.linspace(-1, 1, height)[:, None]
    half = 0.85 * (1 - x * x) ** 0.8 * (1 - 0.25 * x)
    ink = np.clip((1 - np.abs(y) / np.maximum(half, 1e-6)) * 3, 0, 1) * (0.75 + 0.25 * (1 - x * x))
    ink *= 1 - 0.15 * np.random.default_rng(1).random(ink.shape)
    Image.fromarray(np.rint(255 * (1 - ink)).astype(np.uint8)).save(path)


def brush_pack_and_tiles(tmp, draw_brush=lens_brush):
    """(folder, SVG tiles folder): a 128 px pack drawn with the brush ``draw_brush``
    paints (folder ``mybrush``, no --name) and its ``export --format svg``."""
    from tamgen.export import export_pack

    draw_brush(tmp / "brush.png")
    pack = tamgen.generate(preset="pencil", seed=3, overrides={
        "style": "image", "stroke_image": str(tmp / "brush.png"), "size": 128,
        "min_size": 32})
    folder = tamgen.write_pack(pack, tmp / "mybrush")
    out = tmp / "tiles"
    export_pack(folder, out, "svg")
    return folder, out


@pytest.fixture(scope="module")
def brush_pack(tmp_path_factory):
    """A pack drawn with the brush and its SVG tiles."""
    folder, out = brush_pack_and_tiles(tmp_path_factory.mktemp("brush"))
    return tamgen.load_pack(folder), out


def end_to_middle(image: np.ndarray, picks, size: int, wrap: bool) -> np.ndarray:
    """Per (stroke, centre in image pixels): the ink within 20% of the length from either
    tip over the ink of its middle 40%, read across twice the stroke's width
    (``image`` grey, 1 = paper; the stroke ``s.length * size`` pixels long)."""
    dark = 1.0 - image
    out = []
    for s, (cx, cy) in picks:
        length, width = s.length * size, s.width
        a = np.radians(s.angle)
        c, si = np.cos(a), np.sin(a)
        u = np.linspace(-0.5, 0.5, 41)[:, None] * length
        v = np.linspace(-1.0, 1.0, 17)[None, :] * width
        x, y = cx + u * c - v * si, cy + u * si + v * c
        ink = ndimage.map_coordinates(dark, [y - 0.5, x - 0.5], order=1,
                                      mode="grid-wrap" if wrap else "constant").sum(axis=1)
        along = np.abs(np.linspace(-1, 1, 41))
        middle = ink[along <= 0.4].mean()
        out.append(ink[along >= 0.8].mean() / max(middle, 1e-9))
    return np.array(out)


def test_tiles_trace_the_brush_with_its_tone_and_its_ends(brush_pack):
    """Every tile: the PNG's mean tone (within 0.005) and the same strokes (correlation
    above 0.93); along the lightest tone's strokes the tips hold as little ink against
    the middle as the PNG's (rectangles: about 3x as much)."""
    pack, out = brush_pack
    size = pack.sizes[0]
    for t in range(pack.n_tones):
        svg = rasterise((out / f"tone{t}_mip0.svg").read_text(), size, size)
        png = pack.images[t][0] / 255.0
        assert abs(svg.mean() - png.mean()) < 0.005, (t, svg.mean(), png.mean())
        assert np.corrcoef(svg.ravel(), png.ravel())[0, 1] > 0.93, t
    strokes = [s for s in tamgen.vector.hatching.pack_strokes(pack) if s.tone == 0]
    svg = rasterise((out / "tone0_mip0.svg").read_text(), size, size)
    png = pack.images[0][0] / 255.0

    picks = [(s, (s.x * size, s.y * size)) for s in strokes]
    ends_svg = end_to_middle(svg, picks, size, wrap=True)
    ends_png = end_to_middle(png, picks, size, wrap=True)
    assert len(strokes) >= 8
    assert np.median(ends_png) < 0.5  # the brush is pointed
    assert abs(np.median(ends_svg) - np.median(ends_png)) < 0.08, (ends_svg, ends_png)
    assert np.median(np.abs(ends_svg - ends_png)) < 0.1, (ends_svg, ends_png)


def test_tile_titles_name_the_pack_and_what_they_hold(brush_pack):
    _, out = brush_pack
    title = ET.fromstring((out / "tone2_mip0.svg").read_text()).find(SVG_NS + "title").text
    assert title.startswith("mybrush tone 2 level 0"), title
    assert "tones 0-2 of 6" in title and "stroke image" in title, title
    title = ET.fromstring((out / "layers_mip1.svg").read_text()).find(SVG_NS + "title").text
    assert title.startswith("mybrush level 1") and "layer per tone" in title, title


def lit_at_tone(pack, t: int) -> float:
    """The light elevation (from the viewer) at which a face-on plane draws tone ``t``."""
    from tamgen.tone_map import ToneMap

    tones = ToneMap.from_pack(pack).tones
    d = tones[t] + 0.01 * (tones[t + 1] - tones[t])  # every stroke of tone t, none beyond
    return float(np.degrees(np.arccos(1.0 - d / tones[-1])))


@pytest.mark.parametrize("tone", ["blend", "threshold"])
@pytest.mark.parametrize("uv", ["screen", "surface"])
def test_a_rendered_drawing_traces_the_brush(brush_pack, uv, tone):
    """A face-on plane lit to exactly tone 1: the SVG has the PNG's tone and strokes, and
    (screen UVs, where the strokes' places are known) the PNG's ends.  In threshold
    mode too: the threshold map shows the pack's own images, so the SVG's strokes
    keep their own ink (not solid and thinned, as for the old map)."""
    from surface_meshes import plane
    from tamgen.render import Scene
    from tamgen.render.mesh.meshes import prepare
    from tamgen.render.svg import render_svg

    pack, _ = brush_pack
    with Scene(320, 320) as scene:
        scene.set_mesh(prepare(plane(), name="plane"))
        scene.set_pack(pack.path)
        scene.rotation, scene.ambient, scene.silhouettes = (0.0, 0.0), 0.0, False
        scene.light = (0.0, lit_at_tone(pack, 1))
        scene.tone, scene.uv = tone, uv
        png = grey(scene.render())
        drawing = render_svg(scene)
    svg = rasterise(drawing.svg, 320, 320)
    title = ET.fromstring(drawing.svg).find(SVG_NS + "title").text
    assert "mybrush" in title, title
    on = png < 0.999
    box = ndimage.binary_erosion(ndimage.binary_fill_holes(
        ndimage.binary_closing(on, iterations=8)), iterations=6)
    assert box.mean() > 0.2
    assert abs(svg[box].mean() - png[box].mean()) < 0.01, (svg[box].mean(), png[box].mean())
    # Rectangles: 0.73 (screen), 0.74 (surface); threshold strokes solid and thinned: 0.89,
    # 0.85.  Surface SVG strokes end at the patch borders the PNG blends across.
    assert np.corrcoef(svg[box], png[box])[0, 1] > (0.97 if uv == "screen" else 0.9)
    if uv != "screen":
        return
    # Screen UVs at stroke scale 1: the tile repeats from the frame's centre, one
    # texel per pixel.  Every tone-0 and tone-1 stroke wholly on the plane, read.
    size = pack.sizes[0]
    picks = []
    ys, xs = np.nonzero(box)
    for s in tamgen.vector.hatching.pack_strokes(pack):
        if s.tone > 1:
            continue
        reach = 0.5 * s.length * size + s.width
        for i in range(-2, 2):
            for j in range(-2, 2):
                cx, cy = 160 + (s.x + i) * size, 160 + (s.y + j) * size
                if (xs.min() + reach < cx < xs.max() - reach
                        and ys.min() + reach < cy < ys.max() - reach):
                    picks.append((s, (cx, cy)))
    assert len(picks) >= 8
    ends_svg = end_to_middle(svg, picks, size, False)
    ends_png = end_to_middle(png, picks, size, False)
    assert np.median(ends_png) < 0.5
    assert abs(np.median(ends_svg) - np.median(ends_png)) < 0.08, (ends_svg, ends_png)


@pytest.mark.parametrize("uv", ["screen", "surface"])
def test_a_wide_brush_stays_on_the_model(brush_pack, uv):
    """A stroke is cut where its centreline leaves the model; a wide brush's sides would
    reach past the silhouette (1.2% of the goblet's ink, spikes along its outline),
    where the PNG draws nothing.  They are drawn in onto the model."""
    from tamgen.render import Scene
    from tamgen.render.svg import render_svg
    from tamgen.render.svg.frame_buffers import read_frame_buffers

    pack, _ = brush_pack
    with Scene(512, 384) as scene:
        scene.set_mesh("goblet")
        scene.set_pack(pack.path)
        scene.rotation, scene.light, scene.silhouettes, scene.uv = (20.0, 15.0), (30.0, 30.0), \
            False, uv
        png = grey(scene.render())
        svg = rasterise(render_svg(scene).svg, 512, 384)
        model = np.isfinite(read_frame_buffers(scene).tone)
    off = ~ndimage.binary_dilation(model, iterations=1)
    ink = 1.0 - svg
    assert ink[off].sum() < 0.0005 * ink.sum(), ink[off].sum() / ink.sum()
    assert abs(svg[model].mean() - png[model].mean()) < 0.04
