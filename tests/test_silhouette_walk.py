"""The culled, compiled silhouette walk gives the numpy brute force's edges, bit for bit.

Clusters are built small (8 faces) as well as at the default size, so that
small meshes have many clusters the bound decides and many it does not; the
eyes include the hard cases: on face planes, at vertices, inside the mesh,
very near and very far, and eyes the bound must refuse (overflowing, NaN).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

SIZES = (8, 64)


def _table(vertices, faces):
    from tamgen.render.lines.edges import build_edge_table

    return build_edge_table(np.asarray(vertices, float), np.asarray(faces, np.int64))


def _clusters(et, size):
    from tamgen.render.lines.silhouette_kernels import build_clusters

    return build_clusters(et.points, et.edges, et.pair_edge, et.pair_a, et.pair_b,
                          et.face_normals, et.face_offsets, size)


def _eyes(et, seed, n_random=40, n_planes=40):
    """Random eyes around the mesh, and eyes on or a hair off face planes and at vertices."""
    rng = np.random.default_rng(seed)
    lo, hi = et.points.min(axis=0), et.points.max(axis=0)
    centre, radius = 0.5 * (lo + hi), 0.5 * float(np.linalg.norm(hi - lo))
    eyes = [centre, np.zeros(3)]
    for _ in range(n_random):
        d = rng.normal(size=3)
        eyes.append(centre + d / np.linalg.norm(d) * radius * rng.choice([0.05, 0.5, 1.02, 3, 50]))
    eyes += list(et.points[rng.choice(len(et.points), 8)])  # on several planes at once
    n = et.face_normals.astype(np.float64)
    for f in rng.choice(len(n), n_planes):
        unit = n[f] / np.linalg.norm(n[f])
        on_plane = unit * et.face_offsets[f] / np.linalg.norm(n[f])
        tangent = np.cross(unit, rng.normal(size=3))
        base = on_plane + tangent * rng.uniform(0.0, 3.0) * radius
        for off in (0.0, 1e-7, -1e-7, 1e-5 * radius, -1e-3 * radius):
            eyes.append(base + off * unit)
    return [np.asarray(e, np.float64) for e in eyes]


def _assert_same(et, eyes, sizes=SIZES):
    decided = 0
    for size in sizes:
        clusters = _clusters(et, size)
        for eye in eyes:
            want = et.silhouettes_reference(eye)
            got, state = clusters._walk(eye)
            assert got.dtype == np.int64
            np.testing.assert_array_equal(got, want, err_msg=f"eye {eye!r}, clusters of {size}")
            decided += int(np.count_nonzero(state))
    return decided


def _assert_bounds_hold(clusters, eyes):
    """Every cluster the bound decides has all its faces decided that way by float32."""
    for eye in eyes:
        e = np.asarray(eye, np.float32)
        n = clusters.normals
        with np.errstate(over="ignore", invalid="ignore"):
            front = (n[0] * e[0] + n[1] * e[1]) + n[2] * e[2] > clusters.offsets
        state = clusters.states(eye)
        cluster_of = np.repeat(np.arange(clusters.n_clusters), np.diff(clusters.face_start))
        sure = state[cluster_of]
        assert not np.any(front & (sure < 0)), f"a face culled as back faces {eye!r}"
        assert not np.any(~front & (sure > 0)), f"a face culled as front faces away from {eye!r}"


@pytest.mark.parametrize("name", ["goblet", "x29", "fractal", "cc-cube", "cross", "vw", "spring"])
def test_bundled_models(name):
    from tamgen.render.mesh.meshes import prepare
    from tamgen.render.mesh.models import load_model

    data = prepare(load_model(name), name)
    et = _table(data.positions, data.faces)
    eyes = _eyes(et, seed=11)
    assert _assert_same(et, eyes) > 0  # the bound did cull: the comparison means something
    _assert_bounds_hold(_clusters(et, 8), eyes)


def test_cube_and_torus():
    import trimesh
    from tamgen.render.mesh.shapes import torus

    box = trimesh.creation.box()
    et = _table(box.vertices, box.faces)
    _assert_same(et, _eyes(et, seed=1))
    ring = torus(60, 30)
    et = _table(ring.vertices, ring.faces)
    # Inside the tube, in the hole, and the random eyes.
    eyes = [np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.1, 0.0]), *_eyes(et, seed=2)]
    assert _assert_same(et, eyes) > 0
    _assert_bounds_hold(_clusters(et, 8), eyes)


def _sheet(n, seed, angle=0.0):
    """A bumpy n x n grid in a half-plane through the z axis, rotated by ``angle``."""
    rng = np.random.default_rng(seed)
    u, v = np.meshgrid(np.linspace(0.0, 1.0, n), np.linspace(-0.5, 0.5, n), indexing="ij")
    bump = 0.05 * rng.normal(size=u.shape) * (u > 0)  # the spine u = 0 stays straight
    local = np.stack([u, bump, v], axis=-1).reshape(-1, 3)
    c, s = np.cos(angle), np.sin(angle)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    idx = np.arange(n * n).reshape(n, n)
    a, b, c2, d = idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]
    faces = np.concatenate([np.stack([a, b, c2], -1).reshape(-1, 3),
                            np.stack([a, c2, d], -1).reshape(-1, 3)])
    return local @ rot.T, faces


def _concatenate(parts):
    verts, faces, base = [], [], 0
    for v, f in parts:
        verts.append(v)
        faces.append(f + base)
        base += len(v)
    return np.concatenate(verts), np.concatenate(faces)


def test_non_manifold_mesh():
    # Five bumpy pages sharing one spine (edges of five faces), and a sheet glued
    # to its own reversed copy (every inner edge has four faces).
    pages = [_sheet(14, seed=k, angle=2.0 * np.pi * k / 5) for k in range(5)]
    v, f = _sheet(12, seed=9)
    two_sided = (v + np.array([0.0, 0.0, 2.0]), np.concatenate([f, f[:, ::-1]]))
    et = _table(*_concatenate([*pages, two_sided]))
    assert et.non_manifold
    eyes = _eyes(et, seed=3)
    assert _assert_same(et, eyes) > 0
    _assert_bounds_hold(_clusters(et, 8), eyes)


def test_open_mesh_with_boundaries():
    from tamgen.render.mesh.shapes import torus

    v, f = _sheet(30, seed=4)
    ring = torus(40, 20)
    keep = ring.vertices[ring.faces].mean(axis=1)[:, 2] > -0.1  # a torus cut open
    et = _table(*_concatenate([(v, f), (ring.vertices + 3.0, ring.faces[keep])]))
    assert len(et.boundary) > 50
    eyes = _eyes(et, seed=5)
    assert _assert_same(et, eyes) > 0
    _assert_bounds_hold(_clusters(et, 8), eyes)


def test_degenerate_faces():
    v, f = _sheet(20, seed=6)
    rng = np.random.default_rng(7)
    f = f.copy()
    collapsed = rng.choice(len(f), 30, replace=False)
    f[collapsed, 2] = f[collapsed, 0]  # two corners on one vertex
    # Zero-area faces (three collinear points) and slivers so thin that their float32
    # normal is below what the bound covers (always tested one by one).
    line = np.array([[5.0, 0.0, 0.0], [6.0, 0.0, 0.0], [7.0, 0.0, 0.0]])
    sliver = np.array([[5.0, 1.0, 0.0], [6.0, 1.0, 0.0], [5.5, 1.0, 1e-31], [5.5, 1.0, -1e-31]])
    verts = np.concatenate([v, line, sliver])
    n = len(v)
    extra = np.array([[n, n + 1, n + 2], [n + 2, n + 1, n], [n + 3, n + 4, n + 5],
                      [n + 4, n + 3, n + 6]])
    et = _table(verts, np.concatenate([f, extra]))
    clusters = _clusters(et, 8)
    assert clusters.exact.any()  # the slivers' clusters
    eyes = [*_eyes(et, seed=8), np.array([5.5, 1.0, 0.0]), np.array([5.5, 2.0, 3.0])]
    assert _assert_same(et, eyes) > 0
    _assert_bounds_hold(clusters, eyes)


def test_planes_the_bound_does_not_cover_and_eyes_it_refuses():
    from tamgen.render.mesh.shapes import torus

    ring = torus(30, 16)
    et = _table(ring.vertices, ring.faces)
    rng = np.random.default_rng(9)
    normals, offsets = et.face_normals.copy(), et.face_offsets.copy()
    picks = rng.choice(len(offsets), 12, replace=False)
    normals[picks[:3]] = 0.0
    normals[picks[3:6]] = np.nan
    offsets[picks[6:9]] = np.inf
    normals[picks[9:]] *= 1e30  # huge planes: the overflow guard
    odd = dataclasses.replace(et, face_normals=normals, face_offsets=offsets)
    clusters = _clusters(odd, 8)
    assert clusters.exact.sum() >= 9
    eyes = [*_eyes(et, seed=10), np.array([1e8, 2e8, -3e8]), np.array([3e38, 0.0, 1.0]),
            np.array([np.nan, 0.0, 0.0]), np.array([np.inf, 1.0, 0.0])]
    _assert_same(odd, eyes)
    _assert_bounds_hold(clusters, eyes)


def test_every_face_decided_as_numpy_decides_it():
    """With the bound off, every face is tested by the compiled expression: on and a
    hair off the face planes its float32 decision is numpy's (a face decided
    otherwise would flip each of its pairs)."""
    from tamgen.render.mesh.meshes import prepare
    from tamgen.render.mesh.models import load_model

    data = prepare(load_model("spring"), "spring")
    et = _table(data.positions, data.faces)
    clusters = _clusters(et, 64)
    unbounded = dataclasses.replace(clusters, exact=np.ones_like(clusters.exact))
    for eye in _eyes(et, seed=12, n_random=10, n_planes=200):
        np.testing.assert_array_equal(unbounded.silhouettes(eye), et.silhouettes_reference(eye))
        assert not unbounded.states(eye).any()


def test_a_distant_eye_tests_few_faces_one_by_one():
    from tamgen.render.mesh.shapes import torus

    ring = torus(250, 200)
    et = _table(ring.vertices, ring.faces)
    clusters = et.silhouette_clusters()
    for eye in ([0.0, 1.0, 4.0], [3.0, -2.0, 1.0]):
        state = clusters.states(np.array(eye))
        # The silhouette crosses a few clusters; the bound decides most of the others.
        assert np.mean(state == 0) < 0.4
        assert (state > 0).any() and (state < 0).any()


def test_edge_table_walk_is_the_reference_call_after_call():
    from tamgen.render.lines.edges import COMPILED_WALK_FACES
    from tamgen.render.mesh.shapes import torus

    ring = torus(160, 80)
    assert len(ring.faces) >= COMPILED_WALK_FACES  # so that the compiled walk is used
    et = _table(ring.vertices, ring.faces)
    for i in range(4):  # the first walk is numpy's, the later ones compiled
        a = np.radians(37.0 * i)
        eye = np.array([3.0 * np.sin(a), 1.0, 3.0 * np.cos(a)])
        np.testing.assert_array_equal(et.silhouettes(eye), et.silhouettes_reference(eye))


def test_building_clusters_is_deterministic_and_leaves_inputs_alone():
    from tamgen.render.mesh.shapes import torus

    ring = torus(40, 20)
    et = _table(ring.vertices, ring.faces)
    fields = [f.name for f in dataclasses.fields(et)
              if isinstance(getattr(et, f.name), np.ndarray)]
    before = {name: getattr(et, name).copy() for name in fields}
    for name in fields:
        getattr(et, name).flags.writeable = False
    first, second = _clusters(et, 16), _clusters(et, 16)
    for name in fields:
        np.testing.assert_array_equal(getattr(et, name), before[name])
    for f in dataclasses.fields(first):
        np.testing.assert_array_equal(getattr(first, f.name), getattr(second, f.name))


def test_meshes_with_few_or_no_neighbouring_faces():
    # Loose triangles (no pair at all: no clusters) and a single hinge.
    loose = (np.r_[np.eye(3), np.eye(3) + 5.0], [[0, 1, 2], [3, 4, 5]])
    hinge = (np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]]), [[0, 1, 2], [0, 3, 1]])
    for (v, f), n_clusters in ((loose, 0), (hinge, 1)):
        et = _table(v, f)
        clusters = _clusters(et, 8)
        assert clusters.n_clusters == n_clusters
        eyes = [np.array(e) for e in ([0, 0, 5.0], [0, -5, 0.0], [1, 1, 1.0], [2, -3, 4.0])]
        assert sum(len(et.silhouettes_reference(e)) for e in eyes) == (0 if n_clusters == 0 else 2)
        _assert_same(et, eyes)
