"""Silhouette, boundary and crease edges: the edge table and the drawn lines."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage
from test_render_helpers import assert_not_blank, sphere

SIZE = 192
RED = (255, 0, 0)
CYAN = (0, 255, 255)


def _scene(mesh, **kw):
    from tamgen.render import Scene

    sc = Scene(width=SIZE, height=SIZE, samples=0)
    sc.set_mesh(mesh)
    sc.mode, sc.rotation, sc.light = "toon", (0.0, 0.0), (40.0, 30.0)
    sc.ramp = ["#808080", "#c0c0c0"]
    sc.line_color, sc.background = RED, CYAN
    for k, v in kw.items():
        setattr(sc, k, v)
    return sc


def _is(img, rgb):
    return (img == rgb).all(axis=2)


@pytest.mark.parametrize("mode", ["toon", "sketch"])
def test_silhouette_pixels_lie_on_the_outline(mode):
    from test_render_helpers import synthetic_pack

    sc = _scene(sphere(), mode=mode, line_width=2.0)
    if mode == "sketch":
        sc.set_pack(synthetic_pack())
        sc.ink = "#202020"
    sc.silhouettes = False
    plain = sc.render()
    mask = ~_is(plain, CYAN)
    sc.silhouettes = True
    lined = sc.render()
    assert_not_blank(lined)
    lines = _is(lined, RED)
    outline = mask & ~ndimage.binary_erosion(mask)
    near_outline = ndimage.binary_dilation(outline, iterations=2)
    assert lines.sum() > 100
    assert (lines & ~near_outline).sum() == 0  # no line pixel away from the outline
    covered = (outline & ndimage.binary_dilation(lines, iterations=1)).mean(
        where=outline)
    assert covered > 0.95  # and the whole outline is drawn
    sc.release()


def test_hidden_silhouettes_stay_hidden():
    import trimesh

    # A small sphere in front of a big one: the big one's silhouette passes
    # behind the small one and must not show through it.
    front = trimesh.creation.icosphere(subdivisions=3, radius=0.5)
    front.apply_translation((0.0, 0.0, 1.5))
    back = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    back.apply_translation((0.9, 0.0, 0.0))
    front.visual.vertex_colors = np.tile([0, 255, 0, 255], (len(front.vertices), 1))
    back.visual.vertex_colors = np.tile([0, 0, 255, 255], (len(back.vertices), 1))
    sc = _scene(trimesh.util.concatenate([front, back]), ramp=None, shadow=1.0)
    sc.silhouettes = False
    plain = sc.render()
    green = _is(plain, (0, 255, 0))
    assert green.sum() > 500
    # The back sphere's outline does cross the front sphere's disc on screen.
    sc.silhouettes = True
    lined = sc.render()
    interior = ndimage.binary_erosion(green, iterations=4)
    assert _is(lined, RED)[interior].sum() == 0
    # ... while the depth test is what hides it: lines drawn without it do show.
    et = sc.edges
    from tamgen.render import camera

    mv, proj, eye, _ = camera.view_setup(SIZE, SIZE, 0.0, 0.0, 1.0)
    ends = et.points[et.edges[et.silhouettes(eye)]].reshape(-1, 3)
    clip = np.c_[ends, np.ones(len(ends))] @ (proj @ mv).T
    px = ((clip[:, :2] / clip[:, 3:] * 0.5 + 0.5) * SIZE).astype(int)
    rows, cols = SIZE - 1 - px[:, 1], px[:, 0]
    ok = (rows >= 0) & (rows < SIZE) & (cols >= 0) & (cols < SIZE)
    assert interior[rows[ok], cols[ok]].sum() > 3
    sc.release()


def test_silhouette_edges_of_a_sphere_are_on_the_tangent_cone():
    from tamgen.render.lines.edges import build_edge_table

    mesh = sphere(4)
    et = build_edge_table(mesh.vertices, mesh.faces)
    eye = np.array([0.0, 0.0, 4.0])
    sil = et.silhouettes(eye)
    assert 80 < len(sil) < 2000
    pts = et.points[et.edges[sil]].reshape(-1, 3)
    # A point p of the unit sphere is on the silhouette from e when p . e = 1.
    assert np.abs(pts @ eye - 1.0).max() < 0.15
    # Perspective-correct: from nearer, the silhouette circle is smaller.
    near = et.points[et.edges[et.silhouettes(np.array([0.0, 0.0, 1.5]))]]
    assert np.abs(near[..., 2]).mean() > np.abs(pts[:, 2]).mean() + 0.3


def test_edge_table_keeps_boundary_and_non_manifold_edges():
    from tamgen.render.lines.edges import build_edge_table

    # Three triangles on one edge (non-manifold), one of them duplicated, one
    # degenerate; split vertices that must be welded.
    v = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -1, 0], [0.5, 0, 1],
                  [1, 0, 0], [2, 2, 2]], float)
    f = np.array([[0, 1, 2], [1, 0, 3], [0, 5, 4], [0, 1, 2], [6, 6, 0]])
    et = build_edge_table(v, f)
    assert et.non_manifold
    keys = {tuple(sorted(e)) for e in et.edges.tolist()}
    assert len(keys) == et.n_edges == 7  # the shared edge + 3 rims of 2 edges
    # The duplicate face closes its twin's rim; the other two rims stay open.
    assert len(et.boundary) == 4
    # Facing from above: face 0 front, face 1 back → the shared edge is a silhouette.
    sil = et.silhouettes(np.array([0.2, 0.3, 5.0]))
    shared = [i for i, e in enumerate(et.edges.tolist())
              if {tuple(et.points[j]) for j in e} == {(0, 0, 0), (1, 0, 0)}]
    assert list(sil) == shared


def test_boundaries_and_creases_are_extra_line_sets():
    import trimesh

    box = trimesh.creation.box()
    sc = _scene(box, rotation=(30.0, 25.0), silhouettes=False)
    sc.creases = None
    assert sc.render() is not None and sc.last_line_count == 0
    sc.creases = 60.0
    img = sc.render()
    assert sc.last_line_count == 12  # a cube's 12 sharp edges (diagonals are flat)
    assert _is(img, RED).sum() > 200
    sc.creases = None
    # An open box (top removed) has 4 boundary edges.
    top = np.flatnonzero(box.face_normals[:, 1] > 0.9)
    open_box = trimesh.Trimesh(box.vertices, np.delete(box.faces, top, axis=0))
    sc.set_mesh(open_box)
    sc.boundaries = True
    sc.render()
    assert sc.last_line_count == 4
    sc.release()


def test_line_width_and_depth_scaled_width():
    sc = _scene(sphere(), line_width=1.0)
    thin = _is(sc.render(), RED).sum()
    sc.line_width = 4.0
    thick = _is(sc.render(), RED).sum()
    assert thick > 2.0 * thin
    sc.depth_scaled_lines = True
    sc.zoom = 0.5  # farther away: depth-scaled lines get thinner than uniform ones
    scaled = _is(sc.render(), RED).sum()
    sc.depth_scaled_lines = False
    uniform = _is(sc.render(), RED).sum()
    assert scaled < 0.8 * uniform
    sc.release()
