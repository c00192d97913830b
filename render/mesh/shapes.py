"""The bundled models' shapes: surfaces of revolution, tubes, boxes, subdivision, terrain.

Generated in code so that no download is ever needed; each builder returns a
closed, consistently wound trimesh.  The registry that names them is
:mod:`.models`; the vehicles (a jet and a car) are :mod:`.vehicles`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from tamgen.signals import import_holding_interrupts

if TYPE_CHECKING:
    import trimesh


# --------------------------------------------------------------------------- helpers

def _mesh(vertices: np.ndarray, faces: np.ndarray,
          normals: np.ndarray | None = None) -> trimesh.Trimesh:
    trimesh = import_holding_interrupts("trimesh")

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

def goblet() -> trimesh.Trimesh:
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


# The spring's helix: turns, radius of the coil, radius of the wire, rise per radian.
SPRING_TURNS, SPRING_RADIUS, SPRING_WIRE, SPRING_PITCH = 5.0, 1.0, 0.22, 0.12


def spring_frame(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The spring wire's centre line at angles ``t`` (0 .. 2 pi turns) and its frame there:
    (centre, unit tangent, unit inward (towards the coil's axis), binormal), each (n, 3)."""
    big_r, pitch = SPRING_RADIUS, SPRING_PITCH
    rise = pitch * (2.0 * np.pi * SPRING_TURNS)   # as pitch * t at the last t
    centre = np.stack([big_r * np.cos(t), pitch * t - rise / 2, big_r * np.sin(t)], -1)
    tangent = np.stack([-big_r * np.sin(t), np.full_like(t, pitch), big_r * np.cos(t)], -1)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    inward = np.stack([-np.cos(t), np.zeros_like(t), -np.sin(t)], -1)
    return centre, tangent, inward, np.cross(tangent, inward)


def spring() -> trimesh.Trimesh:
    n_along, n_around, tube_r = 240, 12, SPRING_WIRE
    t = np.linspace(0.0, 2.0 * np.pi * SPRING_TURNS, n_along)
    centre, _, inward, binormal = spring_frame(t)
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


def cross() -> trimesh.Trimesh:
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


def cc_cube() -> trimesh.Trimesh:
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


def fractal() -> trimesh.Trimesh:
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
    trimesh = import_holding_interrupts("trimesh")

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
    trimesh = import_holding_interrupts("trimesh")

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
