"""Meshes for the surface-coordinate tests, built with numpy (fixed, no randomness)."""

from __future__ import annotations

import numpy as np


def grid_faces(rows: int, cols: int, wrap: bool = False) -> np.ndarray:
    """Triangles of a (rows + 1) x (cols [+ 1]) vertex grid; ``wrap`` closes the columns."""
    width = cols if wrap else cols + 1
    idx = np.arange((rows + 1) * width).reshape(rows + 1, width)
    nxt = np.roll(idx, -1, axis=1) if wrap else idx[:, 1:]
    cur = idx if wrap else idx[:, :-1]
    a, b = cur[:-1].ravel(), nxt[:-1].ravel()
    c, d = nxt[1:].ravel(), cur[1:].ravel()
    return np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])


def cylinder(sections: int = 128, rings: int = 32, radius: float = 0.5, height: float = 1.5,
             with_uv: bool = False):
    """An open tube about the y axis; with UVs u = around (4 repeats), v = up."""
    import trimesh

    theta = np.arange(sections) * 2.0 * np.pi / sections
    ys = np.linspace(-height / 2, height / 2, rings + 1)
    t, y = np.meshgrid(theta, ys)
    verts = np.stack([radius * np.sin(t), y, radius * np.cos(t)], axis=-1).reshape(-1, 3)
    faces = grid_faces(rings, sections, wrap=True)
    if not with_uv:
        return trimesh.Trimesh(verts, faces, process=False)
    # A seam column so the UVs can wrap: duplicate the first column at 2 pi.
    theta = np.arange(sections + 1) * 2.0 * np.pi / sections
    t, y = np.meshgrid(theta, ys)
    verts = np.stack([radius * np.sin(t), y, radius * np.cos(t)], axis=-1).reshape(-1, 3)
    faces = grid_faces(rings, sections)
    # One tile per ~0.75 model units, like the surface default at 256 px.
    uv = np.stack([t / (2 * np.pi) * 4.0, (y + height / 2) / 0.75], axis=-1).reshape(-1, 2)
    visual = trimesh.visual.TextureVisuals(uv=uv)
    return trimesh.Trimesh(verts, faces, visual=visual, process=False)


def plane(n: int = 40):
    """A square in the xy plane facing +z, n x n quads."""
    import trimesh

    g = np.linspace(-1.0, 1.0, n + 1)
    x, y = np.meshgrid(g, g)
    verts = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], axis=1)
    return trimesh.Trimesh(verts, grid_faces(n, n), process=False)


def messy_scan():
    """Several components, a hole, a non-manifold fin edge and a zero-area face."""
    import trimesh

    parts = []
    a = trimesh.creation.icosphere(subdivisions=3, radius=0.4)
    keep = np.ones(len(a.faces), bool)
    keep[:12] = False                     # a hole
    a = trimesh.Trimesh(a.vertices - [0.5, 0, 0], a.faces[keep], process=False)
    parts.append(a)
    parts.append(trimesh.Trimesh(trimesh.creation.box().vertices * 0.3 + [0.6, 0, 0],
                                 trimesh.creation.box().faces, process=False))
    for k in range(20):                   # many tiny components
        t = trimesh.creation.icosphere(subdivisions=1, radius=0.03)
        parts.append(trimesh.Trimesh(t.vertices + np.array([-0.9 + 0.09 * k, 0.7, 0.0]), t.faces,
                                     process=False))
    # Three triangles sharing one edge (non-manifold), plus a zero-area face.
    fin_v = np.array([[0, -0.6, 0], [0, -0.2, 0], [0.3, -0.4, 0], [-0.3, -0.4, 0],
                      [0, -0.4, 0.3], [0.1, -0.6, 0], [0.1, -0.6, 0]], float)
    fin_f = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4], [0, 5, 6]])
    parts.append(trimesh.Trimesh(fin_v, fin_f, process=False))
    return parts
