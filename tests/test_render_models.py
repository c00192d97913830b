"""The bundled procedural models, and the Catmull–Clark subdivision behind cc-cube."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from tamgen.render.mesh.models import list_models, load_model
from test_render_helpers import assert_not_blank


@pytest.mark.parametrize("name", ["goblet", "x29", "fractal", "cc-cube", "cross", "vw",
                                  "spring"])
def test_models_are_closed_consistent_and_small(name):
    import trimesh
    from tamgen.render.mesh.models import load_model

    mesh = load_model(name)
    assert 2000 <= len(mesh.faces) <= 10000
    welded = trimesh.Trimesh(mesh.vertices, mesh.faces, process=True)
    # The vehicles are assemblies of closed parts: check each part.
    for part in welded.split(only_watertight=False):
        assert part.is_watertight and part.is_winding_consistent
        assert part.volume > 0  # outward normals, so silhouettes and lighting agree


def _silhouette_from(name: str, rotation: tuple[float, float]) -> np.ndarray:
    """Where the model covers a toon frame (flat colour, no lines), as a bool mask."""
    from tamgen.render import Scene

    with_lines = Scene(width=200, height=200)
    with_lines.set_mesh(name)
    with_lines.mode, with_lines.silhouettes = "toon", False
    with_lines.rotation, with_lines.color, with_lines.background = rotation, "#000000", "#ffffff"
    img = with_lines.render()
    with_lines.release()
    return img[..., 0] < 128


def test_x29_has_forward_swept_wings_canards_and_one_fin():
    from tamgen.render.mesh.meshes import resolve_mesh

    mesh = resolve_mesh("x29")
    p = mesh.positions  # nose at +x, span along z, y up
    span = np.abs(p[:, 2]).max()
    tips = p[np.abs(p[:, 2]) > 0.9 * span]
    roots = p[(np.abs(p[:, 2]) > 0.25 * span) & (np.abs(p[:, 2]) < 0.35 * span) & (p[:, 0] < 0.1)]
    # Forward sweep: the wing tips sit ahead of the middle of the wing roots.
    assert tips[:, 0].mean() > roots[:, 0].mean() + 0.1
    # Canards: a second, smaller lifting surface ahead of the wings.
    ahead = p[(p[:, 0] > tips[:, 0].max() + 0.05) & (np.abs(p[:, 2]) > 0.3 * span)]
    assert len(ahead) > 20 and np.abs(ahead[:, 2]).max() < 0.8 * span
    # One fin: the only tall part stands on the centre line, at the tail.
    tall = p[p[:, 1] > 0.6 * p[:, 1].max()]
    assert np.abs(tall[:, 2]).max() < 0.05 and tall[:, 0].max() < -0.3
    # From above the jet is far wider (wings) than from the front it is tall.
    top = _silhouette_from("x29", (0.0, 90.0))
    assert top.sum() > 2.5 * _silhouette_from("x29", (90.0, 0.0)).sum()


def test_vw_has_a_round_body_fenders_and_four_wheels():
    from tamgen.render.mesh.meshes import resolve_mesh

    mesh = resolve_mesh("vw")
    p = mesh.positions  # front at +x, y up
    length = np.ptp(p[:, 0])
    assert 2.0 < length / np.ptp(p[:, 2]) < 3.2 and 1.8 < length / np.ptp(p[:, 1]) < 3.2
    # Seen from the side: a domed roof (highest near the middle, low at both ends)
    # and four wheels, each a ring of pixels at the bottom of the outline.
    side = _silhouette_from("vw", (0.0, 0.0))
    cols = np.nonzero(side.any(axis=0))[0]
    top = np.array([np.nonzero(side[:, c])[0].min() for c in cols])
    third = len(cols) // 3
    assert top[third:2 * third].mean() + 15 < min(top[:third // 2].mean(),
                                                  top[-third // 2:].mean())
    import trimesh

    parts = trimesh.Trimesh(mesh.positions, mesh.faces, process=True).split(
        only_watertight=False)
    # Tyres: parts that are rings around the z axis (their centre is empty).
    tyres = [q for q in parts if q.euler_number == 0]
    assert len(tyres) == 4


@pytest.mark.parametrize("name", ["x29", "vw"])
def test_vehicles_have_creases_where_the_real_ones_do(name):
    import trimesh
    from tamgen.render.lines.edges import build_edge_table
    from tamgen.render.mesh.meshes import resolve_mesh
    from tamgen.render.mesh.models import load_model

    # Wing, canard and fin edges; running boards, bumpers, tyre and hub-cap rims:
    # the previewer's crease line set finds them...
    data = resolve_mesh(name)
    assert len(build_edge_table(data.positions, data.faces).creases(40.0)) > 100
    # ...and the normals are split there, so flat parts do not shade as one gradient,
    # while the rounded bodies stay smooth (most edges stay shallow).
    mesh = load_model(name)
    welded = trimesh.Trimesh(mesh.vertices, mesh.faces, process=True)
    assert len(mesh.vertices) > len(welded.vertices)
    assert np.median(np.degrees(welded.face_adjacency_angles)) < 15


def test_goblet_is_about_3k_triangles_and_a_surface_of_revolution():
    from tamgen.render.mesh.models import load_model

    mesh = load_model("goblet")
    assert 2500 <= len(mesh.faces) <= 3500
    v = mesh.vertices
    # Every vertex is one of the profile's (radius, height) points turned about y.
    profile = np.unique(np.round(np.c_[np.hypot(v[:, 0], v[:, 2]), v[:, 1]], 6), axis=0)
    assert len(profile) <= 48 < len(v) / 20


def test_load_model_returns_copies():
    from tamgen.render.mesh.models import load_model

    a = load_model("cross")
    a.vertices[:] = 0.0
    assert np.ptp(load_model("cross").vertices) > 1.0


def test_catmull_clark_on_a_cube():
    from tamgen.render.mesh.shapes import catmull_clark

    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    quads = np.array([[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1],
                      [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]])
    v, q = catmull_clark(corners, quads)
    assert len(v) == 8 + 12 + 6 and len(q) == 24
    # Face points are face centres; edge points average ends and face points;
    # an original corner (valence 3) moves to (F + 2R + 0 P) / 3 = 5/9 of the way... :
    # F = mean of 3 face centres = (2/3, 2/3, 2/3), R = mean of 3 edge mids = (2/3,...),
    # so the new corner is (2/3 + 4/3) / 3 = 5/9 in each coordinate.
    assert np.allclose(np.abs(v[:8]), 5.0 / 9.0)
    assert np.allclose(np.abs(v[8:20]).max(axis=1), 0.75)  # edge points: (1 + 1 + 0 + 1)/4
    assert np.allclose(np.sort(np.abs(v[20:]), axis=1), [[0, 0, 1]] * 6)
    # The model: the cube as 2 x 2 quads a face (24), three steps → 24 * 4^3 quads,
    # two triangles each; the limit is a rounded cube: corners well out beyond
    # the face centres, yet no sharp edges left.
    from tamgen.render.mesh.models import load_model

    cc = load_model("cc-cube")
    assert len(cc.faces) == 2 * 24 * 4 ** 3
    r = np.linalg.norm(cc.vertices, axis=1)
    assert 0.15 < (r.max() - r.min()) / r.max() < 0.4
    assert cc.face_adjacency_angles.max() < np.radians(20)
    assert np.allclose(np.ptp(cc.vertices, axis=0), np.ptp(cc.vertices[:, 0]))


def test_every_model_renders_in_both_modes():
    from tamgen.render import Scene
    from tamgen.render.mesh.models import list_models
    from test_render_helpers import synthetic_pack

    import tamgen

    sc = Scene(width=96, height=96)
    sc.set_pack(tamgen.Pack(images=synthetic_pack(size=32, n_levels=3).images))
    for name in list_models():
        sc.set_mesh(name)
        for mode in ("sketch", "toon"):
            sc.mode = mode
            assert_not_blank(sc.render())
        assert sc.last_line_count > 10
    sc.release()


def test_fractal_has_many_silhouette_edges():
    from tamgen.render import Scene

    sc = Scene(width=64, height=64)
    sc.set_mesh("fractal")
    sc.rotation = (20.0, 30.0)
    many = len(sc.silhouette_edges())
    sc.set_mesh("cc-cube")
    assert many > 5 * len(sc.silhouette_edges())
    sc.release()


_WARM_MODEL = """
import sys
from tamgen.render.mesh.meshes import bundled_model
mesh = bundled_model(sys.argv[1])
print(len(mesh.faces), "trimesh" in sys.modules, "scipy" in sys.modules)
"""


def test_a_bundled_model_is_prepared_once_then_read_without_trimesh(tmp_path, monkeypatch):
    from dataclasses import fields

    from tamgen.render.mesh.meshes import bundled_model, prepare

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    for name in list_models():
        fresh = prepare(load_model(name), name=name)
        for mesh in (bundled_model(name), bundled_model(name)):  # built, then cached
            for f in fields(fresh):
                want, got = getattr(fresh, f.name), getattr(mesh, f.name)
                if f.name == "topology":
                    for g in fields(want):
                        assert np.array_equal(getattr(want, g.name), getattr(got, g.name))
                elif isinstance(want, np.ndarray):
                    assert want.dtype == got.dtype and np.array_equal(want, got), f.name
                else:
                    assert want == got, f.name
    # A later process draws it without importing trimesh (a second) or scipy.
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path)}
    result = subprocess.run([sys.executable, "-c", _WARM_MODEL, "goblet"], env=env,
                            capture_output=True, text=True, check=True)
    faces, trimesh_loaded, scipy_loaded = result.stdout.split()
    assert int(faces) == len(load_model("goblet").faces)
    assert (trimesh_loaded, scipy_loaded) == ("False", "False")
