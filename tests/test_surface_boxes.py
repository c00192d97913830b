"""Surface hatching on box-like shapes: one stroke direction per face, no starburst.

A rounded box's edges all say "across the edge": vertical on the top and
bottom edges of a face, horizontal on its side edges.  A line field cannot
agree with all four and put singularities in the faces (a starburst on the
top face, an X-shaped seam on the front); the cross field agrees all round.
"""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture(scope="module")
def cube_map():
    from tamgen.render.surface.mapping import surface_map

    return surface_map("cc-cube", use_cache=False)


def _face_regions(smap, axis: int, half: float = 0.4):
    """Faces of the map's mesh on the +axis face of the cube, within ``half`` of its centre."""
    mesh = smap.mesh
    centre = mesh.positions[mesh.faces].mean(axis=1)
    others = [k for k in range(3) if k != axis]
    return np.flatnonzero((centre[:, axis] > 0.5)
                          & (np.abs(centre[:, others[0]]) < half)
                          & (np.abs(centre[:, others[1]]) < half)), others


def _stroke_angles(smap, faces: np.ndarray, others: list[int]) -> np.ndarray:
    """Angle (radians) in the face's plane of the direction the strokes run (the
    gradient of layer 0's u) on each face, in the (others[0], others[1]) axes."""
    mesh = smap.mesh
    p = mesh.positions[mesh.faces[faces]].astype(float)         # (n, 3, 3)
    u = smap.uv[faces, :, 0, 0].astype(float)                  # (n, 3)
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    du1, du2 = u[:, 1] - u[:, 0], u[:, 2] - u[:, 0]
    # grad u in the face plane: solve [e1; e2] g = [du1; du2] in least squares.
    g = np.stack([np.linalg.lstsq(np.stack([a, b]), np.array([c, d]), rcond=None)[0]
                  for a, b, c, d in zip(e1, e2, du1, du2, strict=True)])
    return np.arctan2(g[:, others[1]], g[:, others[0]])


@pytest.mark.parametrize("axis", [1, 2], ids=["top", "front"])
def test_strokes_on_each_face_of_a_rounded_cube_run_one_way(cube_map, axis):
    """On the central part of the top and front faces every face's strokes are within
    15 degrees of one common line (the line field had a starburst on the top and
    vertical strokes meeting horizontal ones along an X on the front)."""
    faces, others = _face_regions(cube_map, axis)
    assert len(faces) > 50
    theta = _stroke_angles(cube_map, faces, others)
    mean_line = 0.5 * np.angle(np.exp(2j * theta).sum())
    off = np.abs((theta - mean_line + 0.5 * np.pi) % np.pi - 0.5 * np.pi)
    assert np.mean(off < np.radians(15.0)) > 0.95, np.degrees(np.quantile(off, [0.5, 0.9]))


def _line_index(smap, axis: int, radius: float) -> float:
    """Index of the map's line field around a loop about the +axis face's centre."""
    mesh = smap.mesh
    others = [k for k in range(3) if k != axis]
    pos = mesh.positions.astype(float)
    on_face = pos[:, axis] > 0.5
    t = np.linspace(0.0, 2.0 * np.pi, 73)[:-1]
    total = 0.0
    previous = None
    first = None
    for a in t:
        target = np.zeros(2)
        target[:] = radius * np.cos(a), radius * np.sin(a)
        d2 = np.sum((pos[:, others] - target) ** 2, axis=1) + np.where(on_face, 0.0, 1e9)
        v = int(np.argmin(d2))
        d = smap.directions[v]
        doubled = 2.0 * np.arctan2(d[others[1]], d[others[0]])
        if previous is None:
            first = doubled
        else:
            total += (doubled - previous + np.pi) % (2.0 * np.pi) - np.pi
        previous = doubled
    total += (first - previous + np.pi) % (2.0 * np.pi) - np.pi
    return total / (4.0 * np.pi)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_no_singularity_at_the_face_centres_of_a_rounded_cube(cube_map, axis):
    """The stroke line field turns by nothing around each face centre (the line
    field's starburst on the top face had index +1)."""
    assert abs(_line_index(cube_map, axis, 0.3)) < 0.25


def test_rendered_front_face_of_a_rounded_cube_is_hatched_one_way():
    """Read off the PNG: the structure tensor of 25 windows over the front face
    agrees on one stroke direction (within 15 degrees).  (The line field's X:
    horizontal strokes in the windows near the side edges, swirls between.)"""
    from tamgen.render import Scene

    s = Scene(width=512, height=384)
    try:
        s.set_pack("pencil")
        s.silhouettes = False
        s.set_mesh("cc-cube")
        s.uv = "surface"
        s.rotation, s.light, s.zoom = (0.0, 0.0), (0.0, 50.0), 1.3
        img = s.render()[..., 0].astype(float)
    finally:
        s.release()
    cy, cx = img.shape[0] // 2, img.shape[1] // 2
    angles = []
    for dy in (-100, -50, 0, 50, 100):
        for dx in (-100, -50, 0, 50, 100):
            w = img[cy + dy - 24:cy + dy + 24, cx + dx - 24:cx + dx + 24]
            assert w.std() > 10.0                      # hatched, not blank
            gy, gx = np.gradient(w)
            jxx, jyy, jxy = (gx * gx).sum(), (gy * gy).sum(), (gx * gy).sum()
            angles.append(0.5 * np.arctan2(2 * jxy, jxx - jyy) + 0.5 * np.pi)
    angles = np.asarray(angles)
    mean_line = 0.5 * np.angle(np.exp(2j * angles).sum())
    off = np.degrees(np.abs((angles - mean_line + 0.5 * np.pi) % np.pi - 0.5 * np.pi))
    assert off.max() <= 15.0, off.round(1)


def _face_centres_and_normals(smap) -> tuple[np.ndarray, np.ndarray]:
    """Each face's centre and unit normal, of the map's mesh."""
    p = smap.mesh.positions[smap.mesh.faces].astype(float)
    normal = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    return p.mean(axis=1), normal / np.linalg.norm(normal, axis=1, keepdims=True)


def test_a_disc_facing_up_is_hatched_in_rings_or_spokes_not_quadrants():
    """The goblet's foot faces up, along the default direction: its crosses are polar
    (rings and spokes).  Combed by one fixed horizontal it fell into four quadrants,
    rings in two and spokes in the other two; all round it is now one of them."""
    from tamgen.render.surface.mapping import surface_map

    smap = surface_map("goblet", use_cache=False)
    centre, normal = _face_centres_and_normals(smap)
    radius = np.hypot(centre[:, 0], centre[:, 2])
    foot = (normal[:, 1] > 0.95) & (centre[:, 1] < -0.6) & (radius > 0.25) & (radius < 0.5)
    faces = np.flatnonzero(foot)
    assert len(faces) > 100
    theta = _stroke_angles(smap, faces, [0, 2])
    spoke = np.arctan2(centre[faces, 2], centre[faces, 0])
    off = np.abs((theta - spoke + 0.5 * np.pi) % np.pi - 0.5 * np.pi)   # 0 spoke, pi/2 ring
    ring = np.mean(off > np.radians(75.0))
    spokes = np.mean(off < np.radians(15.0))
    assert max(ring, spokes) > 0.9, (ring, spokes)


def test_the_vw_running_boards_are_hatched_along_their_length():
    """Each running board's top is a flat strip facing up.  The combing takes the radial
    direction from each facing area's centre there, which vanishes at the centre
    vertex; that one vertex kept the other arm, a patch seeded on it took the arm, and
    the middle of a board was hatched across, a quarter turn from the rest.  Every
    face of both boards now runs within 15 degrees of the board's length."""
    from tamgen.render.surface.mapping import surface_map

    smap = surface_map("vw", use_cache=False)
    centre, normal = _face_centres_and_normals(smap)
    board = ((normal[:, 1] > 0.98) & (np.abs(centre[:, 1] + 0.196) < 0.01)
             & (np.abs(centre[:, 0]) < 0.3))
    for side in (-1.0, 1.0):
        faces = np.flatnonzero(board & (side * centre[:, 2] > 0.15))
        assert len(faces) > 30
        theta = _stroke_angles(smap, faces, [0, 2])
        off = np.degrees(np.abs((theta + 0.5 * np.pi) % np.pi - 0.5 * np.pi))  # 0: along x
        assert off.max() < 15.0, (side, np.sort(off)[-5:].round(1))


def _flat_face_angles(smap, axis: int, sign: float) -> np.ndarray:
    """Stroke angles (radians) on the faces of ``smap`` whose normal is +-``axis``, in
    the plane's other two axes, of each face's nearest layer."""
    _, n = _face_centres_and_normals(smap)
    faces = np.flatnonzero(sign * n[:, axis] > 0.99)
    others = [k for k in range(3) if k != axis]
    return _stroke_angles(smap, faces, others)


@pytest.mark.parametrize("axis,sign", [(1, 1.0), (2, 1.0), (0, -1.0)], ids=["top", "front", "left"])
def test_every_face_of_a_box_from_an_stl_is_hatched_one_way(tmp_path, axis, sign):
    """A 12-triangle box read from an STL (its 8 corners share averaged normals) gets one
    stroke direction per face.  Its curvature is zero everywhere, and the vertical
    projected onto the refined faces' tilted, interpolated normals fanned out from the
    top face's centre (a starburst); patches folded over the box's edges bent their
    strokes into arcs and chevrons."""
    import trimesh
    from tamgen.render.surface import surface_map

    path = tmp_path / "box.stl"
    trimesh.creation.box(extents=(1.0, 1.0, 1.0)).export(path)
    smap = surface_map(str(path), use_cache=False)
    assert smap.estimated
    theta = _flat_face_angles(smap, axis, sign)
    assert len(theta) > 100
    mean_line = 0.5 * np.angle(np.exp(2j * theta).sum())
    off = np.abs((theta - mean_line + 0.5 * np.pi) % np.pi - 0.5 * np.pi)
    assert np.mean(off < np.radians(15.0)) > 0.95, np.degrees(np.quantile(off, [0.5, 0.9]))
