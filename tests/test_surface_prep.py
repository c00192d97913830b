"""Surface preprocessing internals users rely on: the multigrid solve, seed coverage,
creases, and the compiled per-face loops agreeing with their definitions."""

from __future__ import annotations

import numpy as np
import pytest
from surface_meshes import cylinder


def _laplacian_system(n_side: int, seed: int = 0):
    """A screened grid Laplacian (n_side^2 unknowns), its positions and 3 right-hand sides."""
    import scipy.sparse as sp

    g = np.arange(n_side * n_side).reshape(n_side, n_side)
    i = np.concatenate([g[:, :-1].ravel(), g[:-1, :].ravel()])
    j = np.concatenate([g[:, 1:].ravel(), g[1:, :].ravel()])
    n = n_side * n_side
    w = np.ones(len(i))
    off = sp.coo_matrix((np.concatenate([-w, -w]), (np.concatenate([i, j]),
                                                    np.concatenate([j, i]))), shape=(n, n))
    deg = np.bincount(i, minlength=n) + np.bincount(j, minlength=n)
    h = 1.0 / n_side
    matrix = (off + sp.diags(deg + 1e-3 * h * h)).tocsr()
    ys, xs = np.divmod(np.arange(n), n_side)
    pos = np.stack([xs * h, ys * h, np.zeros(n)], axis=1)
    rhs = np.random.default_rng(seed).normal(size=(n, 3))
    return matrix, pos, h, rhs


def test_multigrid_cg_matches_a_direct_solve_in_few_iterations():
    from scipy.sparse.linalg import spsolve
    from tamgen.render.surface.sparse_solve import Multigrid, conjugate_gradient

    matrix, pos, h, rhs = _laplacian_system(90)
    exact = np.stack([spsolve(matrix.tocsc(), rhs[:, k]) for k in range(3)], axis=1)
    mg = Multigrid(matrix, pos, h)
    calls = []

    def counted(r):
        calls.append(1)
        return mg(r)

    x = conjugate_gradient(matrix, rhs, np.zeros_like(rhs), tol=1e-8, maxiter=200,
                           precondition=counted)
    assert np.abs(x - exact).max() <= 1e-5 * np.abs(exact).max()
    assert len(mg.levels) >= 2
    # Jacobi CG needs hundreds of iterations here (cond ~ 1e7); the V-cycle a few dozen.
    assert len(calls) < 40


def test_multigrid_never_merges_groups():
    """Two copies of one system in different groups are solved as two independent systems."""
    import scipy.sparse as sp
    from tamgen.render.surface.sparse_solve import Multigrid, conjugate_gradient

    matrix, pos, h, rhs = _laplacian_system(40)
    n = matrix.shape[0]
    both = sp.block_diag([matrix, 2.0 * matrix]).tocsr()
    mg = Multigrid(both, np.concatenate([pos, pos]), h, group=np.repeat([0, 1], n))
    p = mg.levels[0].prolong.tocoo()  # no coarse unknown takes from both copies
    first = np.zeros(p.shape[1], bool)
    second = np.zeros(p.shape[1], bool)
    first[p.col[p.row < n]] = True
    second[p.col[p.row >= n]] = True
    assert not (first & second).any()
    b = np.concatenate([rhs, rhs])
    x = conjugate_gradient(both, b, np.zeros_like(b), tol=1e-8, maxiter=200, precondition=mg)
    assert np.allclose(x[:n], 2.0 * x[n:], rtol=1e-5, atol=1e-8)


def test_every_vertex_is_covered_by_a_seed():
    """Seeding stops only when every vertex is within its reach of a seed (it used to stop
    after a fixed number of rounds with much of the surface uncovered)."""
    from scipy.sparse.csgraph import dijkstra
    from tamgen.render.mesh.meshes import resolve_mesh
    from tamgen.render.surface import lapped
    from tamgen.render.surface.direction_field import direction_field
    from tamgen.render.surface.mapping import MAX_EDGE, refine, weld

    data = refine(resolve_mesh("spring"), MAX_EDGE)
    pos, faces, nrm, _ = weld(data.positions, data.faces, data.normals)
    field = direction_field(pos, nrm, faces)
    radius = lapped.PATCH_RADIUS
    stretch = np.minimum(1.0 + radius * field.curvature, lapped.curve_stretch(radius))
    graph, _ = lapped._vertex_graph(pos, nrm, faces, stretch, field.directions.astype(float),
                                    lapped._TURN_COST * radius)
    used = np.zeros(len(pos), bool)
    used[faces.ravel()] = True
    seeds = lapped._grow_seeds(graph, pos, np.ones(len(pos)), np.random.default_rng(0),
                               radius, used)
    dist = dijkstra(graph, directed=False, indices=seeds, min_only=True)
    assert np.all(dist[used] <= lapped._COVER * radius + 1e-9)
    assert len(np.unique(seeds)) == len(seeds)


def test_field_running_around_a_tube_does_not_count_as_turning():
    """The turn cost measures the field's turn within the surface: circles around a
    cylinder are straight in its unrolled plane, so they add nothing."""
    from tamgen.render.mesh.meshes import resolve_mesh
    from tamgen.render.surface import lapped
    from tamgen.render.surface.mapping import weld

    data = resolve_mesh(cylinder(sections=64, rings=8))
    pos, faces, nrm, _ = weld(data.positions, data.faces, data.normals)
    around = np.cross([0.0, 1.0, 0.0], nrm)
    around /= np.linalg.norm(around, axis=1, keepdims=True)
    ones = np.ones(len(pos))
    plain, edges = lapped._vertex_graph(pos, nrm, faces, ones, around, 0.0)
    turned, _ = lapped._vertex_graph(pos, nrm, faces, ones, around, 1.0)
    extra = np.asarray(turned[edges[:, 0], edges[:, 1]] - plain[edges[:, 0], edges[:, 1]])
    assert np.abs(extra).max() < 1e-3


def test_a_crease_is_not_read_as_curvature():
    """A cube's edges are creases: fitted with each face's own corner normals split
    there, no vertex shows curvature; with the normals averaged across the crease, as
    the mesh and welding leave them, every edge would look like a tight cylinder."""
    import trimesh
    from tamgen.render.mesh.meshes import resolve_mesh
    from tamgen.render.mesh.refine import refine
    from tamgen.render.surface.kernels import curvature_tensors
    from tamgen.render.surface.mapping import MAX_EDGE, crease_normals, weld

    data = refine(resolve_mesh(trimesh.creation.box()), MAX_EDGE)
    pos, faces, nrm, _ = weld(data.positions, data.faces, data.normals)
    split, _ = curvature_tensors(pos, nrm, faces, crease_normals(data))
    averaged, _ = curvature_tensors(pos, nrm, faces)
    assert np.abs(split).max() < 1e-6
    assert np.abs(averaged).max() > 1.0


@pytest.mark.parametrize("model", ["goblet", "spring"])
def test_compiled_curvature_matches_the_per_face_fit(model):
    """The compiled loop gives Rusinkiewicz's fit as written with numpy (to rounding)."""
    from tamgen.render.mesh.meshes import resolve_mesh
    from tamgen.render.surface.direction_field import face_geometry
    from tamgen.render.surface.kernels import curvature_tensors
    from tamgen.render.surface.mapping import weld

    data = resolve_mesh(model)
    pos, faces, nrm, _ = weld(data.positions, data.faces, data.normals)
    tensor, varea = curvature_tensors(pos, nrm, faces)
    fn, area = face_geometry(pos, faces)
    ok = area > 1e-14
    f, p, nv = faces[ok], pos[faces[ok]], nrm[faces[ok]]
    edges = np.stack([p[:, 2] - p[:, 1], p[:, 0] - p[:, 2], p[:, 1] - p[:, 0]], axis=1)
    dn = np.stack([nv[:, 2] - nv[:, 1], nv[:, 0] - nv[:, 2], nv[:, 1] - nv[:, 0]], axis=1)
    u = edges[:, 2] / np.linalg.norm(edges[:, 2], axis=1, keepdims=True)
    v = np.cross(fn[ok], u)
    eu, ev = (np.einsum("fki,fi->fk", edges, a) for a in (u, v))
    du, dv = (np.einsum("fki,fi->fk", dn, a) for a in (u, v))
    rows = np.concatenate([np.stack([eu, ev, 0 * eu], -1), np.stack([0 * eu, eu, ev], -1)], 1)
    efg = np.stack([np.linalg.lstsq(r, b, rcond=None)[0]
                    for r, b in zip(rows, np.concatenate([du, dv], 1), strict=True)])
    uu, vv = u[:, :, None] * u[:, None, :], v[:, :, None] * v[:, None, :]
    uv = u[:, :, None] * v[:, None, :]
    face_s = (efg[:, 0, None, None] * uu + efg[:, 2, None, None] * vv
              + efg[:, 1, None, None] * (uv + uv.transpose(0, 2, 1)))
    acc = np.zeros((len(pos), 3, 3))
    wsum = np.zeros(len(pos))
    for k in range(3):
        np.add.at(acc, f[:, k], face_s * (area[ok] / 3.0)[:, None, None])
        np.add.at(wsum, f[:, k], area[ok] / 3.0)
    acc /= np.maximum(wsum, 1e-30)[:, None, None]
    proj = np.eye(3) - nrm[:, :, None] * nrm[:, None, :]
    expect = proj @ acc @ proj
    assert np.abs(tensor - expect).max() <= 1e-6 * np.abs(expect).max()
    assert np.allclose(varea, np.bincount(faces.ravel(), np.repeat(area / 3.0, 3),
                                          minlength=len(pos)))


def test_multigrid_with_many_tiny_groups_solves_them_directly():
    """Thousands of two-unknown groups (a mesh of many tiny patches) cannot be gathered
    into voxels: the hierarchy stops there and solves that level directly (it used to
    grow the voxels for ever)."""
    import scipy.sparse as sp
    from tamgen.render.surface.sparse_solve import Multigrid, conjugate_gradient

    n_groups = 3000
    block = sp.csr_matrix(np.array([[2.0, -1.0], [-1.0, 2.0]]))
    matrix = sp.block_diag([block] * n_groups).tocsr()
    pos = np.repeat(np.random.default_rng(0).uniform(size=(n_groups, 3)), 2, axis=0)
    mg = Multigrid(matrix, pos, 1e-3, group=np.repeat(np.arange(n_groups), 2))
    rhs = np.ones((2 * n_groups, 1))
    x = conjugate_gradient(matrix, rhs, np.zeros_like(rhs), tol=1e-10, precondition=mg)
    assert np.allclose(x, 1.0)


def _chart_stretch(smap) -> tuple[np.ndarray, np.ndarray]:
    """|grad u| and |grad v| of every face's first layer (1 = the texture at its scale)."""
    mesh = smap.mesh
    p = mesh.positions[mesh.faces].astype(np.float64)
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    n = np.cross(e1, e2)
    twice_area = np.linalg.norm(n, axis=1)
    n /= twice_area[:, None]

    def grad(values):
        d1, d2 = values[:, 1] - values[:, 0], values[:, 2] - values[:, 0]
        return (np.cross(e2, n) * d1[:, None] + np.cross(n, e1) * d2[:, None]) / twice_area[:, None]

    uv = smap.uv[:, :, 0, :].astype(np.float64)
    return np.linalg.norm(grad(uv[..., 0]), axis=1), np.linalg.norm(grad(uv[..., 1]), axis=1)


@pytest.mark.parametrize("model", ["spring", "goblet", "cc-cube"])
def test_no_patch_wraps_around_a_tube_or_folds(model):
    """Patches are large where the surface is flat and small where it curves: every
    chart keeps the texture at its scale (a patch that wrapped around the spring's tube
    squeezed its strokes to a sixth of their length: 0.8 model units of radius with
    distances stretched at most 4x there)."""
    from tamgen.render.surface import surface_map

    smap = surface_map(model, use_cache=False)
    gu, gv = _chart_stretch(smap)
    for g in (gu, gv):
        lo, hi = np.quantile(g, [0.01, 0.99])
        assert lo > 0.75 and hi < 1.35, (lo, hi)
