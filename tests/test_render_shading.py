"""Sketch and Lambert shading, rendered through EGL and checked on the pixels."""

from __future__ import annotations

import numpy as np
import pytest
from test_render_helpers import (
    assert_not_blank,
    constant_pack,
    luminance,
    sphere,
    synthetic_pack,
)

SIZE = 192


@pytest.fixture(scope="module")
def scene():
    from tamgen.render import Scene

    sc = Scene(width=SIZE, height=SIZE)
    sc.set_mesh(sphere())
    sc.set_pack(synthetic_pack())
    sc.rotation = (0.0, 0.0)
    sc.background = "#ff0000"
    yield sc
    sc.release()


BACKGROUND = (255, 0, 0)  # not paper: lit surfaces reach paper white


def _halves(img: np.ndarray, background=BACKGROUND) -> tuple[float, float]:
    lum = luminance(img)
    mask = (np.abs(img.astype(int) - np.asarray(background)) > 0).any(axis=2)
    _, xs = np.nonzero(mask)
    cx = xs.mean()
    left = mask & (np.arange(img.shape[1])[None, :] < cx - 10)
    right = mask & (np.arange(img.shape[1])[None, :] > cx + 10)
    return float(lum[left].mean()), float(lum[right].mean())


@pytest.mark.parametrize("mode", ["sketch", "lambert"])
@pytest.mark.parametrize("per_pixel", [False, True])
def test_lit_side_is_lighter_and_follows_the_light(scene, mode, per_pixel):
    scene.mode, scene.per_pixel, scene.silhouettes = mode, per_pixel, False
    scene.light = (60.0, 10.0)  # from the viewer's right
    right_lit = scene.render()
    assert_not_blank(right_lit)
    left, right = _halves(right_lit)
    margin = 25 if mode == "sketch" else 40  # hatching leaves paper between strokes
    assert right > left + margin, (left, right)
    scene.light = (-60.0, 10.0)  # moved to the left: the sides swap
    left2, right2 = _halves(scene.render())
    assert left2 > right2 + margin, (left2, right2)
    scene.per_pixel = False


def test_elevation_lights_the_top(scene):
    scene.mode, scene.silhouettes = "sketch", False
    scene.light = (0.0, 80.0)
    img = luminance(scene.render())
    top, bottom = img[SIZE // 4: SIZE // 2 - 10], img[SIZE // 2 + 10: 3 * SIZE // 4]
    assert top.mean() > bottom.mean() + 30


def test_tones_blend_smoothly_without_binary_jumps(scene):
    # A pack of flat greys turns the TAM into a pure tone read-out: with
    # per-vertex weights interpolated across faces, brightness across the
    # sphere changes in small steps, never in a jump of a whole tone.
    greys = [255, 204, 153, 102, 51, 0]
    scene.set_pack(constant_pack([[g] * 3 for g in greys]))
    scene.mode, scene.silhouettes, scene.tone = "sketch", False, "blend"
    scene.light, scene.background = (90.0, 0.0), "#ff0000"
    frame = scene.render()
    scene.background = "#ff0000"
    inside_mask = ~(frame == (255, 0, 0)).all(axis=2)[SIZE // 2]
    cols = np.flatnonzero(inside_mask)
    row = luminance(frame)[SIZE // 2]
    inside = row[cols.min() + 3: cols.max() - 2]
    steps = np.abs(np.diff(inside))
    assert inside.max() - inside.min() > 150  # the row spans most tones
    assert steps.max() < 51 * 0.75, steps.max()  # no whole-tone jump between pixels
    assert len(np.unique(np.round(inside))) > 12  # many in-between values, not 6 bands
    scene.set_pack(synthetic_pack())
    scene.tone = "threshold"


def _period(img: np.ndarray) -> float:
    """Dominant horizontal period (pixels) of the hatching in the frame's centre."""
    lum = luminance(img)[SIZE // 2 - 24: SIZE // 2 + 24, SIZE // 2 - 32: SIZE // 2 + 32]
    lum = lum - lum.mean(axis=1, keepdims=True)
    spec = np.abs(np.fft.rfft(lum, axis=1)).mean(axis=0)
    spec[0] = 0.0
    k = int(np.argmax(spec))
    return lum.shape[1] / k


def test_strokes_keep_their_screen_size_when_zooming(scene):
    # Vertical stripes with an 8-pixel period in every tone and level.
    size = 32
    stripes = np.where((np.arange(size) // 4) % 2 == 0, 40, 255).astype(np.uint8)
    levels = []
    for m in range(3):
        s = size >> m
        levels.append(np.tile(stripes[:: 1 << m][:s], (s, 1)))
    import tamgen

    scene.set_pack(tamgen.Pack(images=[levels] * 3))
    # Blend, unlit: the darkest tone everywhere, a pure read-out of the stripes.
    scene.mode, scene.silhouettes, scene.light = "sketch", False, (180.0, 0.0)
    scene.tone, scene.ambient = "blend", 0.0
    periods = {}
    for zoom in (1.0, 1.8):
        scene.zoom = zoom
        periods[zoom] = _period(scene.render())
    scene.zoom = 1.0
    assert periods[1.0] == pytest.approx(8.0, rel=0.1)
    assert periods[1.8] == pytest.approx(periods[1.0], rel=0.1)
    # stroke_scale does change the on-screen size, so the measurement can tell.
    scene.stroke_scale = 2.0
    assert _period(scene.render()) == pytest.approx(16.0, rel=0.15)
    scene.stroke_scale = 1.0
    scene.set_pack(synthetic_pack())
    scene.tone, scene.ambient = "threshold", 0.1


def test_paper_and_ink_colours(scene):
    scene.mode, scene.silhouettes = "sketch", False
    scene.set_pack(constant_pack([[255] * 3, [0] * 3]))
    scene.paper, scene.ink = "#ffeecc", "navy"
    scene.ambient = 1.0  # fully lit everywhere: pure paper
    img = scene.render()
    assert (img[SIZE // 2, SIZE // 2] == (255, 238, 204)).all()
    scene.ambient, scene.light = 0.0, (180.0, 0.0)  # lit from behind: pure ink in front
    img = scene.render()
    assert (img[SIZE // 2, SIZE // 2] == (0, 0, 128)).all()
    scene.paper, scene.ink, scene.ambient = "#ffffff", "#000000", 0.1
    scene.set_pack(synthetic_pack())


@pytest.mark.parametrize("n_tones", [2, 3, 9])
def test_packs_with_any_number_of_tones(n_tones):
    from tamgen.render import Scene

    sc = Scene(width=128, height=128)
    sc.set_mesh(sphere(2))
    sc.set_pack(synthetic_pack(n_tones=n_tones, size=32, n_levels=3))
    sc.silhouettes, sc.rotation = False, (0.0, 0.0)
    sc.light = (60.0, 10.0)
    img = sc.render()
    assert_not_blank(img)
    lum = luminance(img)
    assert lum[40:88, 84:104].mean() > lum[40:88, 24:44].mean() + 40
    sc.release()


def test_mesh_uv_option_uses_the_mesh_coordinates():
    import trimesh
    from tamgen.render import Scene
    from tamgen.render.errors import RenderError

    plane = trimesh.Trimesh(vertices=[[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]],
                            faces=[[0, 1, 2], [0, 2, 3]], process=False)
    plane.visual = trimesh.visual.TextureVisuals(uv=[[0, 0], [1, 0], [1, 1], [0, 1]])
    size = 32
    stripes = np.where((np.arange(size) // 4) % 2 == 0, 40, 255).astype(np.uint8)
    import tamgen

    levels = [np.tile(stripes[:: 1 << m][: size >> m], (size >> m, 1)) for m in range(3)]
    sc = Scene(width=SIZE, height=SIZE)
    sc.set_mesh(plane)
    sc.set_pack(tamgen.Pack(images=[levels] * 2))
    sc.mode, sc.silhouettes, sc.rotation = "sketch", False, (0, 0)
    # Blend, unlit: the darkest tone everywhere, a pure read-out of the stripes.
    sc.tone, sc.light, sc.ambient = "blend", (180.0, 0.0), 0.0
    sc.uv, sc.uv_repeat = "mesh", 2.0
    near = _period(sc.render())
    sc.zoom = 0.5
    far = _period(sc.render())
    # Attached to the surface, the strokes shrink with the model (unlike screen UVs).
    assert far == pytest.approx(near / 2, rel=0.2)
    sc.set_mesh(sphere(1))
    with pytest.raises(RenderError, match="no texture coordinates"):
        sc.render()
    sc.release()
