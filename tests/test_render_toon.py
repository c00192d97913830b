"""Cartoon shading (Lake et al. 2000): exact ramp colours, threshold, bands, colours."""

from __future__ import annotations

import numpy as np
import pytest
from test_render_helpers import assert_not_blank, sphere

SIZE = 160
BACKGROUND = (255, 255, 255)
LINE = (255, 0, 0)


@pytest.fixture(scope="module")
def scene():
    from tamgen.render import Scene

    # No multisampling: every pixel must then be exactly one of the colours.
    sc = Scene(width=SIZE, height=SIZE, samples=0)
    sc.set_mesh(sphere())
    sc.mode, sc.rotation, sc.light = "toon", (0.0, 0.0), (60.0, 20.0)
    sc.line_color = LINE
    yield sc
    sc.release()


def _colors(img: np.ndarray) -> set[tuple[int, int, int]]:
    return {tuple(int(v) for v in c) for c in np.unique(img.reshape(-1, 3), axis=0)}


def test_only_ramp_colours_and_line_colour(scene):
    scene.ramp = ["#112244", "#3366cc"]  # shadow, lit
    img = scene.render()
    assert_not_blank(img)
    found = _colors(img)
    assert found <= {(0x33, 0x66, 0xCC), (0x11, 0x22, 0x44), LINE, BACKGROUND}, found
    assert {(0x33, 0x66, 0xCC), (0x11, 0x22, 0x44), LINE} <= found
    scene.ramp = None


def test_multisampled_toon_is_still_banded():
    from tamgen.render import Scene

    sc = Scene(width=SIZE, height=SIZE)  # 4x MSAA: edges blend, bands must not
    sc.set_mesh(sphere())
    sc.mode, sc.rotation, sc.light, sc.silhouettes = "toon", (0, 0), (60.0, 20.0), False
    sc.ramp = ["#112244", "#3366cc"]
    img = sc.render()
    ramp = np.array([[0x33, 0x66, 0xCC], [0x11, 0x22, 0x44]])
    inside = ~(img == 255).all(axis=2)
    exact = (img[:, :, None, :] == ramp[None, None]).all(axis=3).any(axis=2)
    assert exact[inside].mean() > 0.97  # only triangle edges across the band blend
    sc.release()


def test_threshold_moves_the_shadow_boundary(scene):
    scene.ramp, scene.silhouettes = ["black", "white"], False
    lit = {}
    for threshold in (0.2, 0.5, 0.8):
        scene.threshold = threshold
        img = scene.render()
        lit[threshold] = (img == 255).all(axis=2).sum()  # white ramp = background
    scene.threshold, scene.ramp, scene.silhouettes = 0.5, None, True
    # White pixels = background + lit band; a higher threshold shrinks the lit band.
    assert lit[0.2] > lit[0.5] > lit[0.8]


def test_n_band_ramp_shows_every_band(scene):
    bands = ["#402000", "#804000", "#c08000", "#ffd000"]
    scene.ramp, scene.silhouettes = ",".join(bands), False
    scene.light = (90.0, 0.0)
    img = scene.render()
    from tamgen.render.colors import parse_color

    assert _colors(img) == {parse_color(c) for c in bands} | {BACKGROUND}
    scene.ramp, scene.silhouettes, scene.light = None, True, (60.0, 20.0)


def test_ramp_image(scene, tmp_path):
    from PIL import Image

    strip = np.array([[[20, 20, 60], [200, 40, 40], [250, 230, 200]]], np.uint8)  # shadow..lit
    Image.fromarray(strip).save(tmp_path / "ramp.png")
    scene.ramp, scene.silhouettes = str(tmp_path / "ramp.png"), False
    found = _colors(scene.render())
    assert found == {(20, 20, 60), (200, 40, 40), (250, 230, 200), BACKGROUND}
    scene.ramp, scene.silhouettes = None, True


def test_material_colour_from_the_command_line_and_from_the_mesh(scene):
    scene.silhouettes, scene.shadow = False, 0.5
    scene.color = "#80c040"
    assert _colors(scene.render()) == {(0x80, 0xC0, 0x40), (0x40, 0x60, 0x20), BACKGROUND}
    scene.color = None
    mesh = sphere()
    mesh.visual.vertex_colors = np.tile([200, 100, 50, 255], (len(mesh.vertices), 1))
    scene.set_mesh(mesh)
    found = _colors(scene.render())
    assert (200, 100, 50) in found and (100, 50, 25) in found
    scene.set_mesh(sphere())
    scene.silhouettes, scene.shadow = True, 0.55


def test_glb_scene_keeps_each_material_colour(tmp_path):
    import trimesh
    from tamgen.render import Scene

    a = trimesh.creation.box(extents=(1, 1, 1))
    a.apply_translation((-0.8, 0, 0))
    a.visual = trimesh.visual.TextureVisuals(
        material=trimesh.visual.material.PBRMaterial(baseColorFactor=[255, 0, 0, 255]))
    b = trimesh.creation.box(extents=(1, 1, 1))
    b.apply_translation((0.8, 0, 0))
    b.visual = trimesh.visual.TextureVisuals(
        material=trimesh.visual.material.PBRMaterial(baseColorFactor=[0, 0, 255, 255]))
    path = tmp_path / "two.glb"
    trimesh.Scene([a, b]).export(path)
    sc = Scene(width=SIZE, height=SIZE, samples=0)
    sc.set_mesh(str(path))
    sc.mode, sc.silhouettes, sc.rotation, sc.light = "toon", False, (0, 0), (0, 0)
    img = sc.render()
    left, right = img[SIZE // 2, SIZE // 4], img[SIZE // 2, 3 * SIZE // 4]
    assert left[0] > 200 and left[2] < 30, left
    assert right[2] > 200 and right[0] < 30, right
    sc.release()


def test_face_colours_stay_exact(tmp_path):
    import trimesh
    from tamgen.render import Scene

    box = trimesh.creation.box()
    colours = np.tile([50, 50, 50, 255], (len(box.faces), 1))
    front = box.face_normals[:, 2] > 0.9
    colours[front] = [250, 40, 40, 255]
    box.visual.face_colors = colours
    path = tmp_path / "box.ply"
    box.export(path)
    sc = Scene(width=SIZE, height=SIZE, samples=0)
    sc.set_mesh(str(path))
    sc.mode, sc.silhouettes, sc.rotation, sc.light, sc.shadow = "toon", False, (0, 0), (0, 0), 1
    img = sc.render()
    # The front face is exactly its colour, not blended with its neighbours'.
    assert tuple(img[SIZE // 2, SIZE // 2]) == (250, 40, 40)
    assert len(sc.edges.boundary) == 0  # the split vertices are re-welded for edges
    sc.release()
