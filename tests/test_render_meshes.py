"""Reading meshes: formats, scenes, messy scans, normals, normalisation, big meshes."""

from __future__ import annotations

import numpy as np
import pytest
from test_render_helpers import assert_not_blank, sphere


@pytest.mark.parametrize("suffix", [".obj", ".ply", ".stl", ".off", ".glb"])
def test_every_format_loads_centred_and_scaled(tmp_path, suffix):
    from tamgen.render.mesh.meshes import resolve_mesh

    mesh = sphere(2)
    mesh.apply_scale(7.0)
    mesh.apply_translation((100.0, -5.0, 3.0))
    path = tmp_path / f"ball{suffix}"
    mesh.export(path)
    data = resolve_mesh(str(path))
    assert data.n_faces == len(mesh.faces)
    radius = np.linalg.norm(data.positions, axis=1)
    assert radius.max() == pytest.approx(1.0, abs=1e-4)
    assert np.abs(data.positions.mean(axis=0)).max() < 0.05
    assert np.allclose(np.linalg.norm(data.normals, axis=1), 1.0, atol=1e-4)
    # Outward smooth normals even where the file has none (STL, OFF).
    assert (np.einsum("ij,ij->i", data.normals, data.positions) > 0.9).all()


def test_gltf_scene_is_concatenated_with_its_transforms(tmp_path):
    import trimesh
    from tamgen.render.mesh.meshes import resolve_mesh

    a, b = sphere(1), sphere(1)
    scene = trimesh.Scene()
    scene.add_geometry(a, transform=trimesh.transformations.translation_matrix((-3, 0, 0)))
    scene.add_geometry(b, transform=trimesh.transformations.translation_matrix((3, 0, 0)))
    path = tmp_path / "pair.gltf"
    scene.export(path)
    data = resolve_mesh(str(path))
    assert data.n_faces == 2 * len(a.faces)
    xs = data.positions[:, 0]
    assert xs.min() == pytest.approx(-1.0, abs=0.01) and xs.max() == pytest.approx(1.0, abs=0.01)
    assert (xs < -0.3).sum() == (xs > 0.3).sum()


def test_messy_scan_renders(tmp_path):
    """Several components, a hole, a non-manifold fin, degenerate and duplicate faces."""
    import trimesh
    from tamgen.render import Scene

    ball = sphere(3)
    holed = trimesh.Trimesh(ball.vertices, ball.faces[20:], process=False)  # a hole
    other = sphere(2)
    other.apply_translation((2.5, 0, 0))
    fin_v = np.array([[0, 0, 0], [1.2, 0, 0], [0.6, 1.2, 0], [0.6, -1.2, 0.3], [0.6, 0.5, 1]])
    fin = trimesh.Trimesh(fin_v, [[0, 1, 2], [1, 0, 3], [0, 1, 4]], process=False)
    parts = trimesh.util.concatenate([holed, other, fin])
    faces = np.vstack([parts.faces, parts.faces[:10], [[0, 0, 1], [5, 5, 5]]])
    messy = trimesh.Trimesh(parts.vertices, faces, process=False)
    path = tmp_path / "scan.ply"
    messy.export(path)
    sc = Scene(width=128, height=96)
    data = sc.set_mesh(str(path))
    assert sc.edges.non_manifold and len(sc.edges.boundary) > 0
    assert data.n_faces >= len(parts.faces)
    sc.mode = "toon"
    sc.boundaries, sc.creases = True, 50.0
    assert_not_blank(sc.render())
    sc.release()


def test_callers_mesh_is_not_modified():
    from tamgen.render import Scene

    mesh = sphere(2)
    mesh.apply_scale(5.0)
    before_v, before_f = mesh.vertices.copy(), mesh.faces.copy()
    sc = Scene(width=64, height=64)
    sc.set_mesh(mesh)
    sc.mode = "toon"
    sc.render()
    assert np.array_equal(mesh.vertices, before_v) and np.array_equal(mesh.faces, before_f)
    sc.release()


def test_a_million_faces():
    from tamgen.render import Scene
    from tamgen.render.mesh.shapes import torus as make_torus

    torus = make_torus(1000, 500, minor=0.3)  # 1,000,000 triangles
    sc = Scene(width=96, height=96)
    sc.set_mesh(torus)
    assert sc.mesh.n_faces == 1_000_000
    assert len(sc.edges.boundary) == 0 and not sc.edges.non_manifold
    sc.mode, sc.rotation = "toon", (0.0, 40.0)
    assert_not_blank(sc.render())
    assert sc.last_line_count > 1000
    sc.release()


@pytest.mark.parametrize("content, match", [
    (b"", "is empty"),
    (b"this is not a mesh at all \x00\x01\x02", "cannot read mesh|no faces|no triangle"),
    (b"v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no faces|no triangle"),
])
def test_unreadable_empty_and_faceless_files(tmp_path, content, match):
    from tamgen.render.errors import MeshError
    from tamgen.render.mesh.meshes import resolve_mesh

    path = tmp_path / "bad.obj"
    path.write_bytes(content)
    with pytest.raises(MeshError, match=match):
        resolve_mesh(str(path))


def test_corrupt_binary_file(tmp_path):
    from tamgen.render.errors import MeshError
    from tamgen.render.mesh.meshes import resolve_mesh

    path = tmp_path / "broken.glb"
    path.write_bytes(b"glTF\x02\x00\x00\x00" + bytes(range(200)))
    with pytest.raises(MeshError, match="cannot read mesh"):
        resolve_mesh(str(path))


def _cone_z_up():
    import trimesh

    return trimesh.creation.cone(radius=0.4, height=2.0, sections=32)  # tip at +z


def test_up_turns_a_z_up_scan_upright():
    from tamgen.render import Scene

    sc = Scene(width=96, height=96)
    sc.mode, sc.rotation = "toon", (0.0, 0.0)
    sc.set_mesh(_cone_z_up())
    lying = sc.render()[..., 0] < 200
    sc.up = "z"
    standing = sc.render()[..., 0] < 200
    rows, cols = np.nonzero(standing)
    assert np.ptp(rows) > 2 * np.ptp(cols)  # tall and narrow now
    # The tip (narrowest rows) is at the top of the frame: +z became up.
    width = standing.sum(axis=1)
    drawn = np.nonzero(width)[0]
    assert width[drawn[:5]].mean() < width[drawn[-5:]].mean()
    # Without --up the cone points at the viewer: a round outline, not a tall one.
    assert np.ptp(np.nonzero(lying)[0]) < 1.2 * np.ptp(np.nonzero(lying)[1])
    sc.up = "-z"
    width = (sc.render()[..., 0] < 200).sum(axis=1)
    drawn = np.nonzero(width)[0]
    assert width[drawn[:5]].mean() > width[drawn[-5:]].mean()  # tip at the bottom now
    sc.release()


def test_up_keeps_the_mesh_a_proper_rotation():
    from tamgen.render.mesh.meshes import UP_AXES, orient, resolve_mesh

    data = resolve_mesh(_cone_z_up())
    for up in UP_AXES:
        turned = orient(data, up)
        assert turned.positions is not data.positions or up == "y"
        # Lengths and the triangle winding's sense (signed volume) are unchanged.
        assert np.allclose(np.linalg.norm(turned.positions, axis=1),
                           np.linalg.norm(data.positions, axis=1), atol=1e-6)
        tri = turned.positions[turned.faces.astype(np.int64)]
        ref = data.positions[data.faces.astype(np.int64)]
        vol = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum()
        ref_vol = np.einsum("ij,ij->i", ref[:, 0], np.cross(ref[:, 1], ref[:, 2])).sum()
        assert np.isclose(vol, ref_vol, rtol=1e-4)
    assert np.array_equal(data.positions, resolve_mesh(_cone_z_up()).positions)  # no aliasing


def test_up_refuses_what_is_not_an_axis():
    from tamgen.render import Scene

    sc = Scene(width=16, height=16)
    with pytest.raises(ValueError, match="up must be one of y, z, x"):
        sc.up = "north"
    assert sc.up == "y"
    sc.release()
