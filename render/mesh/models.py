"""Bundled procedural models, generated in code so that no download is ever needed.

Each model is a closed, consistently wound triangle mesh of a few thousand
triangles, like the models of the seed system (its goblet had 3,100).
Models are built once per process and cached; callers get copies.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from ..errors import MeshError

if TYPE_CHECKING:
    import trimesh


# --------------------------------------------------------------------------- helpers

def _mesh(vertices: np.ndarray, faces: np.ndarray,
          normals: np.ndarray | None = None) -> trimesh.Trimesh:
    import trimesh

    if normals is None:
        # Merge and smooth: the models are smooth surfaces unless normals are given.
        mesh = trimesh.Trimesh(vertices=vertices, faces=faces, process=True)
        mesh.update_faces(mesh.nondegenerate_faces())
        mesh.remove_unreferenced_vertices()
        return mesh
    # Flat-shaded pieces keep their own vertices so the normals stay sharp.
    return trimesh.Trimesh(vertices=vertices, faces=faces, vertex_normals=normals,
                           process=False)


def _chaikin(points: np.ndarray, rounds: int) -> np.ndarray:
    """Corner-cutting of an open polyline (end points kept)."""
    for _ in range(rounds):
        a, b = points[:-1], points[1:]
        cut = np.empty((2 * len(a), points.shape[1]))
        cut[0::2] = 0.75 * a + 0.25 * b
        cut[1::2] = 0.25 * a + 0.75 * b
        points = np.vstack([points[:1], cut, points[-1:]])
    return points


def _resample(points: np.ndarray, n: int) -> np.ndarray:
    """``n`` points evenly spaced by arc length along a polyline."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(t, s, points[:, k]) for k in range(points.shape[1])], axis=1)


def _revolve(profile: np.ndarray, n_seg: int) -> tuple[np.ndarray, np.ndarray]:
    """Surface of revolution about +y of a (r, y) profile; r == 0 ends become poles."""
    angles = np.linspace(0.0, 2.0 * np.pi, n_seg, endpoint=False)
    r, y = profile[:, 0], profile[:, 1]
    verts = np.stack([r[:, None] * np.cos(angles)[None, :],
                      np.broadcast_to(y[:, None], (len(r), n_seg)),
                      -r[:, None] * np.sin(angles)[None, :]], axis=-1).reshape(-1, 3)
    rows = len(profile)
    i, j = np.meshgrid(np.arange(rows - 1), np.arange(n_seg), indexing="ij")
    a = i * n_seg + j
    b = i * n_seg + (j + 1) % n_seg
    c = a + n_seg
    d = b + n_seg
    # Winding chosen so that the profile traversed bottom -> outside -> top -> inside
    # gives outward normals.
    faces = np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3),
                            np.stack([a, d, c], -1).reshape(-1, 3)])
    return verts, faces


# --------------------------------------------------------------------------- models

def _goblet() -> trimesh.Trimesh:
    # (r, y): underside of the foot, foot, stem with a knop, bowl, lip, inside of the bowl.
    outline = np.array([
        [0.00, -1.00], [0.50, -1.00], [0.56, -0.98], [0.55, -0.93], [0.30, -0.88],
        [0.10, -0.80], [0.07, -0.55], [0.07, -0.30], [0.12, -0.24], [0.07, -0.18],
        [0.08, -0.05], [0.30, 0.08], [0.48, 0.35], [0.54, 0.70], [0.55, 0.92],
        [0.53, 0.95], [0.50, 0.92], [0.49, 0.70], [0.43, 0.38], [0.26, 0.15],
        [0.00, 0.10],
    ])
    profile = _resample(_chaikin(outline, 3), 48)
    profile[0, 0] = profile[-1, 0] = 0.0
    verts, faces = _revolve(profile, 32)
    return _mesh(verts, faces)


def _spring() -> trimesh.Trimesh:
    turns, n_along, n_around = 5.0, 240, 12
    big_r, tube_r, pitch = 1.0, 0.22, 0.12
    t = np.linspace(0.0, 2.0 * np.pi * turns, n_along)
    centre = np.stack([big_r * np.cos(t), pitch * t - pitch * t[-1] / 2, big_r * np.sin(t)], -1)
    tangent = np.stack([-big_r * np.sin(t), np.full_like(t, pitch), big_r * np.cos(t)], -1)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    inward = np.stack([-np.cos(t), np.zeros_like(t), -np.sin(t)], -1)
    binormal = np.cross(tangent, inward)
    phi = np.linspace(0.0, 2.0 * np.pi, n_around, endpoint=False)
    ring = (np.cos(phi)[None, :, None] * inward[:, None, :]
            + np.sin(phi)[None, :, None] * binormal[:, None, :])
    verts = (centre[:, None, :] + tube_r * ring).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n_along - 1), np.arange(n_around), indexing="ij")
    a = i * n_around + j
    b = i * n_around + (j + 1) % n_around
    c, d = a + n_around, b + n_around
    faces = [np.stack([a, d, c], -1).reshape(-1, 3), np.stack([a, b, d], -1).reshape(-1, 3)]
    # End caps: fans to the centre of the first and last ring.
    n = len(verts)
    verts = np.vstack([verts, centre[:1], centre[-1:]])
    k = np.arange(n_around)
    faces.append(np.stack([np.full(n_around, n), (k + 1) % n_around, k], -1))
    last = (n_along - 1) * n_around
    faces.append(np.stack([np.full(n_around, n + 1), last + k, last + (k + 1) % n_around], -1))
    return _mesh(verts, np.concatenate(faces))


def _cross() -> trimesh.Trimesh:
    """A 3D cross: a centre cube with an arm two cubes long along each axis."""
    cells = {(0, 0, 0)}
    for axis in range(3):
        for sign in (-1, 1):
            for step in (1, 2):
                c = [0, 0, 0]
                c[axis] = sign * step
                cells.add(tuple(c))
    sub = 5  # each cube face is split so per-vertex lighting has vertices to work with
    g = np.linspace(0.0, 1.0, sub + 1)
    gu, gv = np.meshgrid(g, g, indexing="ij")
    verts, normals, faces = [], [], []
    for cell in sorted(cells):
        for axis in range(3):
            for sign in (-1, 1):
                nb = list(cell)
                nb[axis] += sign
                if tuple(nb) in cells:
                    continue
                u_ax, v_ax = (axis + 1) % 3, (axis + 2) % 3
                if sign < 0:
                    u_ax, v_ax = v_ax, u_ax  # keep the winding outward
                p = np.zeros((*gu.shape, 3))
                p[..., axis] = cell[axis] + 0.5 * sign
                p[..., u_ax] = cell[u_ax] - 0.5 + gu
                p[..., v_ax] = cell[v_ax] - 0.5 + gv
                base = sum(len(v) for v in verts)
                verts.append(p.reshape(-1, 3))
                nrm = np.zeros(3)
                nrm[axis] = sign
                normals.append(np.tile(nrm, (p.shape[0] * p.shape[1], 1)))
                i, j = np.meshgrid(np.arange(sub), np.arange(sub), indexing="ij")
                a = base + i * (sub + 1) + j
                b, c, d = a + (sub + 1), a + 1, a + sub + 2
                faces.append(np.stack([a, b, d], -1).reshape(-1, 3))
                faces.append(np.stack([a, d, c], -1).reshape(-1, 3))
    return _mesh(np.vstack(verts), np.vstack(faces), np.vstack(normals))


def catmull_clark(vertices: np.ndarray, quads: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One step of Catmull–Clark subdivision of a closed quad mesh.

    Parameters
    ----------
    vertices : ndarray (V, 3)
    quads : ndarray of int (F, 4)
        Consistently wound quads; every edge shared by exactly two of them.

    Returns
    -------
    vertices, quads
        The refined mesh: ``V + E + F`` vertices and ``4 F`` quads.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    quads = np.asarray(quads, dtype=np.int64)
    n_v, n_f = len(vertices), len(quads)
    face_pts = vertices[quads].mean(axis=1)
    directed = np.stack([quads, np.roll(quads, -1, axis=1)], axis=-1).reshape(-1, 2)
    edges, edge_of = np.unique(np.sort(directed, axis=1), axis=0, return_inverse=True)
    edge_of = edge_of.ravel()
    n_e = len(edges)
    face_of = np.repeat(np.arange(n_f), 4)
    if np.any(np.bincount(edge_of, minlength=n_e) != 2):
        raise ValueError("catmull_clark needs a closed manifold quad mesh")
    face_sum = np.zeros((n_e, 3))
    np.add.at(face_sum, edge_of, face_pts[face_of])
    edge_pts = (vertices[edges[:, 0]] + vertices[edges[:, 1]] + face_sum) / 4.0
    # Vertex points: (F + 2R + (n - 3) P) / n with F the mean of the adjacent
    # face points, R the mean of the adjacent edge midpoints, n the valence.
    valence = np.bincount(edges.ravel(), minlength=n_v).astype(np.float64)
    mids = (vertices[edges[:, 0]] + vertices[edges[:, 1]]) / 2.0
    r_sum = np.zeros((n_v, 3))
    np.add.at(r_sum, edges[:, 0], mids)
    np.add.at(r_sum, edges[:, 1], mids)
    f_sum = np.zeros((n_v, 3))
    np.add.at(f_sum, quads.ravel(), np.repeat(face_pts, 4, axis=0))
    f_count = np.bincount(quads.ravel(), minlength=n_v).astype(np.float64)
    n = valence[:, None]
    new_v = (f_sum / f_count[:, None] + 2.0 * r_sum / n + (n - 3.0) * vertices) / n
    out_v = np.vstack([new_v, edge_pts, face_pts])
    e = edge_of.reshape(n_f, 4)
    f = np.arange(n_f)
    new_q = [np.stack([quads[:, k], n_v + e[:, k], n_v + n_e + f, n_v + e[:, (k + 3) % 4]], -1)
             for k in range(4)]
    return out_v, np.concatenate(new_q)


def _split_cube(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The cube [-1, 1]^3 as a closed, outward-wound mesh of ``6 n^2`` flat quads."""
    g = np.linspace(-1.0, 1.0, n + 1)
    verts, quads, index = [], [], {}

    def vid(p: tuple[float, float, float]) -> int:
        key = tuple(round(c, 9) for c in p)
        if key not in index:
            index[key] = len(verts)
            verts.append(key)
        return index[key]

    for axis in range(3):
        for sign in (-1.0, 1.0):
            u_ax, v_ax = (axis + 1) % 3, (axis + 2) % 3
            if sign < 0:
                u_ax, v_ax = v_ax, u_ax  # keep the winding outward
            for i in range(n):
                for j in range(n):
                    corners = []
                    for di, dj in ((0, 0), (1, 0), (1, 1), (0, 1)):
                        p = [0.0, 0.0, 0.0]
                        p[axis], p[u_ax], p[v_ax] = sign, g[i + di], g[j + dj]
                        corners.append(vid((p[0], p[1], p[2])))
                    quads.append(corners)
    return np.array(verts, dtype=np.float64), np.array(quads, dtype=np.int64)


def _cc_cube() -> trimesh.Trimesh:
    """A cube refined by Catmull–Clark subdivision.

    The control mesh is the cube with each face split into 2 x 2 flat quads:
    the same cube, but with control points in the middle of its faces and
    edges, so the limit is a recognisably rounded cube rather than the
    near-sphere the 8-corner cube converges to.
    """
    verts, quads = _split_cube(2)
    for _ in range(3):
        verts, quads = catmull_clark(verts, quads)
    tris = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    return _mesh(verts, tris)


def _fractal() -> trimesh.Trimesh:
    """A block of fractal (1/f^beta) terrain: many small silhouettes when lit from the side."""
    n = 64
    rng = np.random.default_rng(20010801)
    fx = np.fft.fftfreq(n)[:, None]
    fy = np.fft.rfftfreq(n)[None, :]
    f = np.sqrt(fx ** 2 + fy ** 2)
    f[0, 0] = 1.0
    spectrum = (rng.normal(size=f.shape) + 1j * rng.normal(size=f.shape)) / f ** 1.45
    spectrum[0, 0] = 0.0
    field = np.fft.irfft2(spectrum, s=(n, n))
    field = np.pad(field, ((0, 1), (0, 1)), mode="wrap")  # (n+1)^2 grid points
    field = (field - field.min()) / np.ptp(field)
    size = n + 1
    xs = np.linspace(-1.0, 1.0, size)
    gx, gz = np.meshgrid(xs, xs, indexing="ij")
    top = np.stack([gx, 0.45 * field, gz], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    a = i * size + j
    b, c, d = a + size, a + 1, a + size + 1
    faces = [np.stack([a, c, d], -1).reshape(-1, 3), np.stack([a, d, b], -1).reshape(-1, 3)]
    # The border ring of the grid, in order.
    ring = np.concatenate([np.arange(0, size - 1) * size,                      # x up, z=-1
                           (size - 1) * size + np.arange(0, size - 1),         # z up, x=+1
                           (size - 1) * size + (size - 1) - np.arange(0, size - 1) * size,
                           (size - 1) - np.arange(0, size - 1)])                # back to 0
    base_y = -0.35
    import trimesh

    top_normals = np.asarray(trimesh.Trimesh(top, np.concatenate(faces), process=False)
                             .vertex_normals)
    # The skirt and the bottom are flat pieces with their own vertices, so the
    # terrain's smooth normals do not bleed onto the walls.
    m = len(ring)
    k = np.arange(m)
    up_a, up_b = top[ring], top[ring[(k + 1) % m]]
    lo_a, lo_b = up_a.copy(), up_b.copy()
    lo_a[:, 1] = lo_b[:, 1] = base_y
    wall = np.stack([up_a, up_b, lo_b, lo_a], axis=1).reshape(-1, 3)
    side = np.cross(up_b - up_a, [0.0, 1.0, 0.0])
    side /= np.linalg.norm(side, axis=1, keepdims=True)
    wall_n = np.repeat(side, 4, axis=0)
    q = len(top) + 4 * k
    wall_f = np.concatenate([np.stack([q, q + 2, q + 3], -1), np.stack([q, q + 1, q + 2], -1)])
    bottom = np.vstack([lo_a, [[0.0, base_y, 0.0]]])
    b0 = len(top) + len(wall)
    bottom_f = np.stack([np.full(m, b0 + m), b0 + k, b0 + (k + 1) % m], -1)
    verts = np.vstack([top, wall, bottom])
    normals = np.vstack([top_normals, wall_n, np.tile([0.0, -1.0, 0.0], (m + 1, 1))])
    all_faces = np.concatenate([*faces, wall_f, bottom_f])
    return _mesh(verts, all_faces, normals)


def torus(n_major: int, n_minor: int, major: float = 1.0, minor: float = 0.35):
    """A closed torus of ``2 * n_major * n_minor`` triangles, as a trimesh.

    Not a bundled model: a mesh of any size for tests and benchmarks of
    large meshes (``torus(1000, 500)`` has a million triangles).
    """
    import trimesh

    u = np.linspace(0.0, 2.0 * np.pi, n_major, endpoint=False)
    v = np.linspace(0.0, 2.0 * np.pi, n_minor, endpoint=False)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    verts = np.stack([(major + minor * np.cos(vv)) * np.cos(uu), minor * np.sin(vv),
                      (major + minor * np.cos(vv)) * np.sin(uu)], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n_major), np.arange(n_minor), indexing="ij")
    a = i * n_minor + j
    b = ((i + 1) % n_major) * n_minor + j
    c = i * n_minor + (j + 1) % n_minor
    d = ((i + 1) % n_major) * n_minor + (j + 1) % n_minor
    faces = np.concatenate([np.stack([a, c, d], -1).reshape(-1, 3),
                            np.stack([a, d, b], -1).reshape(-1, 3)])
    return trimesh.Trimesh(verts, faces, process=False)


# --------------------------------------------------------------------------- vehicles
# The seed's X29 and VW Beetle files cannot ship, so both are built from parts:
# lofted cross-sections and swept profiles, each part closed and consistently
# wound, the parts overlapping where the real ones join.  Normals are split at
# edges sharper than ``_CREASE_DEG`` so wing edges, fins and wheel rims read as
# creases while the rounded bodies stay smooth.

_CREASE_DEG = 35.0


def _loft(rings: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Closed tube through ``rings`` (S, N, 3), each end capped by a fan to its centre."""
    s, n, _ = rings.shape
    verts = rings.reshape(-1, 3)
    i, j = np.meshgrid(np.arange(s - 1), np.arange(n), indexing="ij")
    a = i * n + j
    b = i * n + (j + 1) % n
    c, d = a + n, b + n
    faces = [np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)]
    k = np.arange(n)
    first, last = len(verts), len(verts) + 1
    verts = np.vstack([verts, rings[0].mean(axis=0), rings[-1].mean(axis=0)])
    faces.append(np.stack([np.full(n, first), (k + 1) % n, k], -1))
    faces.append(np.stack([np.full(n, last), (s - 1) * n + k, (s - 1) * n + (k + 1) % n], -1))
    return verts, np.concatenate(faces)


def _part(verts: np.ndarray, faces: np.ndarray) -> trimesh.Trimesh:
    """A closed part, merged and wound outward."""
    import trimesh

    mesh = trimesh.Trimesh(vertices=verts, faces=faces, process=True)
    mesh.update_faces(mesh.nondegenerate_faces())
    mesh.remove_unreferenced_vertices()
    mesh.fix_normals()
    return mesh


def _assemble(parts: list[trimesh.Trimesh]) -> trimesh.Trimesh:
    """Concatenate parts and split their normals at creases."""
    import trimesh

    whole = trimesh.util.concatenate(parts)
    return trimesh.graph.smooth_shade(whole, angle=np.radians(_CREASE_DEG), facet_minarea=None)


def _superellipse(n: int, power: float) -> np.ndarray:
    """``n`` points (cos, sin)-like around a superellipse |x|^p + |y|^p = 1, from +x."""
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    c, s = np.cos(t), np.sin(t)
    e = 2.0 / power
    return np.stack([np.sign(c) * np.abs(c) ** e, np.sign(s) * np.abs(s) ** e], -1)


def _airfoil(n: int, thickness: float) -> np.ndarray:
    """A symmetric NACA 4-digit section as a closed ring of ``2n - 2`` (x, y) points.

    x runs from the leading edge (0) to the trailing edge (1); cosine spacing
    puts points where the curvature is.
    """
    x = 0.5 * (1.0 - np.cos(np.linspace(0.0, np.pi, n)))
    y = 5.0 * thickness * (0.2969 * np.sqrt(x) - 0.1260 * x - 0.3516 * x ** 2
                           + 0.2843 * x ** 3 - 0.1036 * x ** 4)
    y[-1] = 0.0  # a closed, sharp trailing edge
    upper = np.stack([x, y], -1)
    lower = np.stack([x[-2:0:-1], -y[-2:0:-1]], -1)
    return np.vstack([upper, lower])


def _surface(root: tuple[float, float, float], tip: tuple[float, float, float],
             root_chord: float, tip_chord: float, thickness: float, *,
             vertical: bool = False, stations: int = 6, n: int = 14) -> trimesh.Trimesh:
    """A wing, canard or fin: an airfoil lofted from root to tip leading edges.

    Chords run along -x (nose at +x).  A horizontal surface spans along z, a
    vertical one along y.
    """
    section = _airfoil(n, thickness)
    root_p, tip_p = np.asarray(root, float), np.asarray(tip, float)
    rings = []
    for t in np.linspace(0.0, 1.0, stations):
        le = (1.0 - t) * root_p + t * tip_p
        chord = (1.0 - t) * root_chord + t * tip_chord
        ring = np.zeros((len(section), 3))
        ring[:, 0] = le[0] - chord * section[:, 0]
        if vertical:
            ring[:, 1] = le[1]
            ring[:, 2] = le[2] + chord * section[:, 1]
        else:
            ring[:, 1] = le[1] + chord * section[:, 1]
            ring[:, 2] = le[2]
        rings.append(ring)
    return _part(*_loft(np.array(rings)))


def _mirror_z(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    verts = np.asarray(mesh.vertices) * [1.0, 1.0, -1.0]
    return _part(verts, np.asarray(mesh.faces)[:, ::-1])


def _x29() -> trimesh.Trimesh:
    """Grumman X-29: forward-swept wings, canards ahead of them, one tail fin.

    Metres, nose at +x, y up.  The fuselage is lofted from superelliptic
    sections (round at the nose, boxy where the side intakes widen it).
    """
    # station x, half-width, half-height, centre height
    body = np.array([
        [7.40, 0.00, 0.00, 0.05], [7.20, 0.10, 0.09, 0.05], [6.80, 0.24, 0.21, 0.06],
        [6.20, 0.38, 0.33, 0.08], [5.40, 0.50, 0.44, 0.10], [4.50, 0.58, 0.52, 0.12],
        [3.60, 0.70, 0.58, 0.12], [2.60, 0.92, 0.62, 0.10], [1.60, 1.00, 0.64, 0.08],
        [0.40, 1.00, 0.64, 0.06], [-1.00, 0.98, 0.62, 0.04], [-2.60, 0.90, 0.58, 0.02],
        [-4.20, 0.74, 0.54, 0.02], [-5.60, 0.60, 0.50, 0.04], [-6.80, 0.50, 0.46, 0.06],
        [-7.30, 0.46, 0.44, 0.06],
    ])
    xs = np.linspace(body[0, 0], body[-1, 0], 40)
    half_w, half_h, centre = (np.interp(-xs, -body[:, 0], body[:, k]) for k in (1, 2, 3))
    half_w, half_h = np.maximum(half_w, 1e-3), np.maximum(half_h, 1e-3)
    power = np.interp(xs, [-7.3, -2.0, 2.6, 5.0, 7.4], [2.6, 3.2, 3.4, 2.2, 2.0])
    rings = []
    for x, w, h, c, p in zip(xs, half_w, half_h, centre, power, strict=True):
        ring = _superellipse(24, p)
        rings.append(np.stack([np.full(24, x), c + h * ring[:, 1], w * ring[:, 0]], -1))
    fuselage = _part(*_loft(np.array(rings)))

    # Bubble canopy: a stretched half-ellipsoid sitting on the forward fuselage.
    canopy = _ellipsoid(centre=(4.3, 0.52, 0.0), radii=(1.7, 0.42, 0.42), n_u=20, n_v=10)

    wing_r = _surface(root=(-0.6, 0.02, 0.9), tip=(0.7, 0.06, 4.15),
                      root_chord=3.4, tip_chord=1.1, thickness=0.05)
    canard_r = _surface(root=(2.9, 0.08, 0.9), tip=(1.9, 0.08, 2.6),
                        root_chord=1.7, tip_chord=0.75, thickness=0.06, stations=3)
    fin = _surface(root=(-3.9, 0.45, 0.0), tip=(-6.2, 2.9, 0.0), root_chord=2.9,
                   tip_chord=1.1, thickness=0.06, vertical=True, stations=5)
    # Strakes along the rear fuselage, ending in the X-29's strake flaps.
    strake_r = _surface(root=(-4.2, -0.05, 0.7), tip=(-4.6, -0.05, 1.25),
                        root_chord=3.0, tip_chord=2.5, thickness=0.05, stations=2)
    parts = [fuselage, canopy, wing_r, _mirror_z(wing_r), canard_r, _mirror_z(canard_r),
             fin, strake_r, _mirror_z(strake_r)]
    return _assemble(parts)


def _ellipsoid(centre: tuple[float, float, float], radii: tuple[float, float, float],
               n_u: int, n_v: int, power: float = 2.0) -> trimesh.Trimesh:
    """A (super)ellipsoid as latitude rings about x, capped at both ends of x."""
    cx, cy, cz = centre
    ax, ay, az = radii
    lat = np.linspace(-np.pi / 2, np.pi / 2, n_v + 2)[1:-1]
    ring = _superellipse(n_u, power)
    rings = []
    for phi in lat:
        s, c = np.sin(phi), np.cos(phi)
        e = 2.0 / power
        x = np.sign(s) * np.abs(s) ** e
        r = np.abs(c) ** e
        rings.append(np.stack([np.full(n_u, cx + ax * x), cy + ay * r * ring[:, 1],
                               cz + az * r * ring[:, 0]], -1))
    return _part(*_loft(np.array(rings)))


def _vw() -> trimesh.Trimesh:
    """Volkswagen Beetle: round body, four separate fenders, wheels, running boards.

    Metres, front at +x, y up.
    """
    # The body's side profile: (x, roof height, floor height, half-width).
    profile = np.array([
        [2.05, 0.62, 0.42, 0.40], [1.95, 0.78, 0.36, 0.56], [1.70, 0.88, 0.32, 0.64],
        [1.30, 0.96, 0.30, 0.68], [0.80, 1.04, 0.30, 0.70], [0.55, 1.18, 0.30, 0.72],
        [0.30, 1.38, 0.30, 0.74], [0.00, 1.48, 0.30, 0.75], [-0.40, 1.50, 0.30, 0.75],
        [-0.80, 1.44, 0.30, 0.75], [-1.20, 1.30, 0.30, 0.74], [-1.55, 1.10, 0.32, 0.71],
        [-1.85, 0.86, 0.36, 0.64], [-2.02, 0.62, 0.42, 0.52], [-2.08, 0.48, 0.46, 0.40],
    ])
    xs = np.linspace(profile[0, 0], profile[-1, 0], 44)
    roof, floor, half_w = (np.interp(-xs, -profile[:, 0], profile[:, k]) for k in (1, 2, 3))
    n = 28
    ring = _superellipse(n, 2.6)
    rings = []
    for x, top, bottom, w in zip(xs, roof, floor, half_w, strict=True):
        c, h = (top + bottom) / 2.0, (top - bottom) / 2.0
        y = c + h * ring[:, 1]
        # Tumblehome: the glasshouse narrows towards the roof.
        narrowing = 1.0 - 0.22 * np.clip((y - 0.85) / 0.65, 0.0, 1.0)
        rings.append(np.stack([np.full(n, x), y, w * narrowing * ring[:, 0]], -1))
    shell = _part(*_loft(np.array(rings)))

    wheelbase, track, wheel_r = 2.40, 1.30, 0.33
    parts = [shell]
    for axle_x, front in ((wheelbase / 2, True), (-wheelbase / 2, False)):
        for side in (1.0, -1.0):
            hub = np.array([axle_x, wheel_r, side * track / 2])
            parts.extend(_wheel(hub, wheel_r, side))
            parts.append(_fender(hub, wheel_r, side, front))
            if front:
                # Headlight pods on top of the front fenders.
                parts.append(_ellipsoid(centre=(axle_x + 0.48, 0.66, side * 0.63),
                                        radii=(0.12, 0.09, 0.09), n_u=14, n_v=6))
    # Running boards between the fenders, with sharp edges.
    for side in (1.0, -1.0):
        parts.append(_box(lo=(-0.85, 0.24, side * 0.62 - 0.14),
                          hi=(0.85, 0.29, side * 0.62 + 0.14)))
    # Bumpers: thin bars across the front and back.
    for x in (2.12, -2.14):
        parts.append(_box(lo=(x - 0.05, 0.36, -0.74), hi=(x + 0.05, 0.44, 0.74)))
    return _assemble(parts)


def _box(lo: tuple[float, float, float], hi: tuple[float, float, float]) -> trimesh.Trimesh:
    import trimesh

    lo_a, hi_a = np.asarray(lo, float), np.asarray(hi, float)
    box = trimesh.creation.box(extents=hi_a - lo_a)
    box.apply_translation((lo_a + hi_a) / 2.0)
    return box


def _wheel(hub: np.ndarray, radius: float, side: float) -> list[trimesh.Trimesh]:
    """A tyre (a fat torus) and a domed hub cap facing outward."""
    tyre_minor = 0.11
    ring = torus(28, 10, major=radius - tyre_minor, minor=tyre_minor)
    # torus() turns about y; the tyre's axis is z (it rolls along x), a little fat.
    tyre_v = np.asarray(ring.vertices)[:, [0, 2, 1]] * [1.0, 1.0, 1.15] + hub
    tyre_f = np.asarray(ring.faces)
    tyre = _part(tyre_v, tyre_f)
    cap_c = hub + np.array([0.0, 0.0, side * 0.06])
    cap = _ellipsoid(centre=(0.0, 0.0, 0.0), radii=(0.07, 0.2, 0.2), n_u=18, n_v=6)
    # The ellipsoid's long axis is x: turn it so the dome faces out along z.
    cap_v = np.asarray(cap.vertices)[:, [2, 1, 0]] + cap_c
    cap = _part(cap_v, np.asarray(cap.faces)[:, ::-1])
    return [tyre, cap]


def _fender(hub: np.ndarray, radius: float, side: float, front: bool) -> trimesh.Trimesh:
    """A wing over one wheel: a rounded section swept along an arch, stretched into
    the Beetle's teardrop (long forward on the front wheels, back on the rear)."""
    arch_r = radius + 0.08
    theta = np.linspace(np.radians(-4.0), np.radians(184.0), 22)
    if not front:
        theta = theta[::-1]
    path = np.stack([hub[0] + arch_r * np.cos(theta), hub[1] + arch_r * np.sin(theta),
                     np.full_like(theta, hub[2])], -1)
    # Stretch the outer end of the arch into the long teardrop tail.
    tail = np.clip(np.cos(theta) * (1.0 if front else -1.0), 0.0, None)
    path[:, 0] += (0.30 * tail ** 2) * (1.0 if front else -1.0)
    path[:, 1] -= 0.06 * tail
    n = 16
    section = _superellipse(n, 2.4)
    rings = []
    for p, t in zip(path, theta, strict=True):
        radial = np.array([np.cos(t), np.sin(t), 0.0])
        # Thickest over the top of the wheel, thinning towards both ends.
        swell = 0.55 + 0.45 * np.sin(np.clip(t, 0.0, np.pi))
        depth, width = 0.11 * swell + 0.03, 0.17 * swell + 0.05
        centre = p + radial * depth * 0.6 + [0.0, 0.0, side * 0.02 * swell]
        ring = (centre + np.outer(section[:, 1] * depth, radial)
                + np.outer(section[:, 0] * width, [0.0, 0.0, 1.0]))
        rings.append(ring)
    return _part(*_loft(np.array(rings)))


# In the seed system's gallery order.
_MODELS: dict[str, tuple[Callable[[], trimesh.Trimesh], str]] = {
    "goblet": (_goblet, "a goblet, surface of revolution (about 3k triangles)"),
    "x29": (_x29, "a jet with forward-swept wings, canards and one tail fin"),
    "fractal": (_fractal, "a block of fractal terrain with many silhouette edges"),
    "cc-cube": (_cc_cube, "a cube (2x2 quads a face) refined by three steps of Catmull-Clark"),
    "cross": (_cross, "a 3D cross: six square arms around a cube, flat faces"),
    "vw": (_vw, "a Beetle-shaped car: round body, four fenders, wheels, running boards"),
    "spring": (_spring, "a helical tube with capped ends"),
}


def list_models() -> list[str]:
    """Names of the bundled models, in display order.

    Returns
    -------
    list of str
    """
    return list(_MODELS)


def describe_model(name: str) -> str:
    """One line describing the bundled model ``name``."""
    return _MODELS[name][1]


@functools.cache
def _cached(name: str) -> trimesh.Trimesh:
    return _MODELS[name][0]()


def load_model(name: str) -> trimesh.Trimesh:
    """A bundled model as a new trimesh object.

    Parameters
    ----------
    name : str
        One of :func:`list_models`.

    Returns
    -------
    trimesh.Trimesh
        A copy; changing it does not change later calls.

    Raises
    ------
    MeshError
        For an unknown name, listing the known ones.
    """
    if name not in _MODELS:
        raise MeshError(f"unknown model {name!r}; choose one of {', '.join(_MODELS)} "
                        "or give a mesh file")
    model = _cached(name)
    copy = model.copy()
    if "vertex_normals" in model._cache.cache:
        # trimesh keeps given normals only in its cache, which copy() drops;
        # the models that give normals (flat pieces, smooth terrain) mean them.
        copy.vertex_normals = np.array(model.vertex_normals)
    return copy
