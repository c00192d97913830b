"""Shading normals and orientation: smoothing angle, flat/smooth, winding repair.

STL and CAD exports share one vertex between faces that meet at a sharp edge,
so a smooth per-vertex normal there shades a cube as one gradient.  Here the
faces around every vertex are split into *smoothing fans*: two faces that
share an edge stay in one fan when the angle between their normals is at most
the smoothing angle; each fan gets its own vertex and its own normal (the
corner-angle weighted mean of its faces' normals, so the result does not
depend on how a face was triangulated).  The topology used is the mesh welded
by position, so UV seams and exploded face-colour meshes are split the same
way as shared vertices, and every new vertex keeps the attributes of the
vertex it was copied from.

Orientation: a closed, consistently wound shell with negative signed volume
is inside out (its winding says "outward" for the inside), and is flipped.
Open shells have no inside; their back faces are lit two-sided in the shaders
(``shaders/lighting.glsl``).

Everything is vectorised over corners (three per face): one weld, one sort of
the half-edges and scipy's connected components, computed once per mesh in a
:class:`Topology`; a new smoothing angle only re-runs the fan grouping.  Cost
grows as F log F (see ``benchmarks/bench_render.py``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .data import MeshData, Topology
from .weld import weld

# Blender's auto smooth ("Smooth by Angle") default, so meshes look as they did
# in the modeller.  Tessellated curved surfaces stay at or under it (a 12-sided
# cylinder turns exactly 30 deg per facet and stays smooth, since only edges
# sharper than the angle split; the bundled spring's tube turns 29 deg, the
# goblet's bowl 18 deg), while designed edges are well over it (a cube's 90 deg,
# a 45 deg chamfer, the goblet's lip and foot at 74-137 deg).
DEFAULT_SMOOTH_ANGLE = 30.0
_ANGLE_SLACK_DEG = 1e-3


def check_smooth_angle(angle: object) -> float:
    """``angle`` as a float, or a one-line ``ValueError`` when it is not 0..180 degrees."""
    try:
        value = float(angle)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"smooth angle {angle!r} is not a number of degrees") from None
    if not 0.0 <= value <= 180.0:
        raise ValueError(f"smooth angle {value:g} is outside 0..180 degrees "
                         "(0 = flat faces, 180 = smooth everywhere)")
    return value


def _components(n: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Connected-component label (0..k-1) of each of ``n`` nodes joined by pairs (a, b).

    Components are numbered by their smallest node, as scipy's
    ``connected_components`` numbers them (it visits nodes in order): the same
    labels, without importing scipy.sparse (a quarter of a second) on a render's
    way to its first frame.  Union by hooking, vectorised: every pair's larger
    root points to the smaller, then pointers are jumped until each node points
    at its root; a few rounds, each a few array operations, whatever the graph's
    shape.  Pointers only ever go to smaller nodes, so each component's root is
    its smallest node.
    """
    a = np.asarray(a, dtype=np.int64)
    b = np.asarray(b, dtype=np.int64)
    parent = np.arange(n, dtype=np.int64)
    while True:
        root_a, root_b = parent[a], parent[b]
        apart = root_a != root_b
        if not apart.any():
            break
        high = np.maximum(root_a[apart], root_b[apart])
        low = np.minimum(root_a[apart], root_b[apart])
        np.minimum.at(parent, high, low)
        while True:
            jumped = parent[parent]
            if np.array_equal(jumped, parent):
                break
            parent = jumped
    return np.unique(parent, return_inverse=True)[1].reshape(n)


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (N, 3) arrays (column arithmetic: ~10x np.cross here)."""
    out = np.empty_like(u)
    out[:, 0] = u[:, 1] * v[:, 2] - u[:, 2] * v[:, 1]
    out[:, 1] = u[:, 2] * v[:, 0] - u[:, 0] * v[:, 2]
    out[:, 2] = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
    return out


def _rows(table: np.ndarray, index: np.ndarray) -> np.ndarray:
    """``table[index]`` for an index array of any shape (np.take: several times faster)."""
    return np.take(table, index.ravel(), axis=0).reshape(*index.shape, *table.shape[1:])


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.einsum("ij,ij->i", u, v)


def _face_geometry(points: np.ndarray, tri: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit face normals and corner angles."""
    corners = _rows(points.astype(np.float64), tri)
    a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
    ab, bc, ca = b - a, c - b, a - c
    normal = _cross(ab, -ca)
    twice_area = np.sqrt(_dot(normal, normal))
    unit = normal / np.where(twice_area > 0, twice_area, 1.0)[:, None]
    # |e1 x e2| is twice the area at every corner, so one norm serves all three.
    angles = np.stack([np.arctan2(twice_area, -_dot(ab, ca)),
                       np.arctan2(twice_area, -_dot(bc, ab)),
                       np.arctan2(twice_area, -_dot(ca, bc))], axis=1)
    return unit, angles


def _pair_half_edges(tri: np.ndarray, n_points: int) -> tuple[np.ndarray, np.ndarray,
                                                              np.ndarray]:
    """(first, second, unpaired): see :class:`Topology`."""
    start = tri.ravel()
    end = tri[:, [1, 2, 0]].ravel()
    key = np.minimum(start, end) * np.int64(n_points) + np.maximum(start, end)
    order = np.argsort(key)
    key = key[order]
    starts = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    counts = np.diff(np.r_[starts, len(key)])
    two = starts[counts == 2]
    first, second = order[two], order[two + 1]
    consistent = start[first] == end[second]
    unpaired = np.r_[order[np.repeat(counts != 2, counts)], first[~consistent],
                     second[~consistent]]
    first, second = first[consistent], second[consistent]
    # The sort's tie order decided which of a pair came first: order each pair
    # by half-edge id so that results never depend on the sort.
    lo, hi = np.minimum(first, second), np.maximum(first, second)
    return lo, hi, np.sort(unpaired)


def _next_corner(half_edge: np.ndarray) -> np.ndarray:
    """The corner a half-edge ends at (the next corner of its face)."""
    return half_edge - half_edge % 3 + (half_edge % 3 + 1) % 3


def build_topology(positions: np.ndarray, faces: np.ndarray) -> Topology:
    """Weld ``positions`` and pair the half-edges of ``faces``.

    Parameters
    ----------
    positions : ndarray (V, 3)
        Not modified.
    faces : ndarray of int (F, 3)
        Not modified.

    Returns
    -------
    Topology
    """
    points, remap = weld(positions)
    tri = remap[np.asarray(faces, dtype=np.int64)]
    n_points = len(points)
    unit, angles = _face_geometry(points, tri)
    first, second, unpaired = _pair_half_edges(tri, n_points)
    shell = _components(n_points, np.r_[tri[:, 0], tri[:, 1]],
                        np.r_[tri[:, 1], tri[:, 2]])[tri[:, 0]].astype(np.int64)
    n_shells = int(shell.max()) + 1 if len(shell) else 0
    open_shell = np.zeros(n_shells, dtype=bool)
    open_shell[shell[unpaired // 3]] = True
    return Topology(n_points=n_points, tri=tri, unit=unit, angles=angles, first=first,
                    second=second, unpaired=unpaired, shell=shell, open_shell=open_shell)


@dataclass(frozen=True)
class Orientation:
    """The result of :func:`orient`.

    Attributes
    ----------
    faces : ndarray, int64 (F, 3)
        The faces, those of inside-out shells with their winding reversed.
    topology : Topology
        The topology of the new faces.
    flipped : ndarray of bool (F,)
        Which faces were reversed.
    inverted : int
        Closed shells that were inside out.
    """

    faces: np.ndarray
    topology: Topology
    flipped: np.ndarray
    inverted: int


def orient(positions: np.ndarray, faces: np.ndarray, topo: Topology) -> Orientation:
    """Flip every closed, consistently wound shell whose signed volume is negative.

    Parameters
    ----------
    positions : ndarray (V, 3)
        Not modified.
    faces : ndarray of int (F, 3)
        Not modified.
    topo : Topology
        Of ``positions`` and ``faces``.

    Returns
    -------
    Orientation
    """
    faces = np.asarray(faces, dtype=np.int64)
    p = np.asarray(positions, dtype=np.float64)
    p = p - p.mean(axis=0)  # about the centroid: large offsets do not cancel
    corners = _rows(p, faces)
    six_vol = _dot(corners[:, 0], _cross(corners[:, 1], corners[:, 2]))
    n_shells = len(topo.open_shell)
    volume = np.bincount(topo.shell, weights=six_vol, minlength=n_shells)
    extent = float(np.ptp(p, axis=0).max()) if len(p) else 0.0
    inverted = ~topo.open_shell & (volume < -1e-9 * extent ** 3)
    flipped = inverted[topo.shell]
    if not flipped.any():
        return Orientation(faces=faces.copy(), topology=topo, flipped=flipped, inverted=0)
    swap = [0, 2, 1]
    out = faces.copy()
    out[flipped] = out[flipped][:, swap]
    tri = topo.tri.copy()
    tri[flipped] = tri[flipped][:, swap]
    unit = np.where(flipped[:, None], -topo.unit, topo.unit)
    angles = np.where(flipped[:, None], topo.angles[:, swap], topo.angles)
    first, second, unpaired = _pair_half_edges(tri, topo.n_points)
    new = replace(topo, tri=tri, unit=unit, angles=angles, first=first, second=second,
                  unpaired=unpaired)
    return Orientation(faces=out, topology=new, flipped=flipped, inverted=int(inverted.sum()))


def vertex_normals(faces: np.ndarray, topo: Topology, n_vertices: int) -> np.ndarray:
    """Smooth unit normals of every vertex index (corner-angle weighted; not welded).

    Vertices used by no face with area get ``(0, 0, 0)``.
    """
    vertex = np.asarray(faces, dtype=np.int64).ravel()
    weighted = (topo.unit[:, None, :] * topo.angles[:, :, None]).reshape(-1, 3)
    summed = np.stack([np.bincount(vertex, weights=weighted[:, k], minlength=n_vertices)
                       for k in range(3)], axis=1)
    return _normalised(summed)


def _normalised(v: np.ndarray) -> np.ndarray:
    size = np.linalg.norm(v, axis=1, keepdims=True)
    return np.divide(v, size, out=np.zeros_like(v), where=size > 1e-12)


def agree_with_winding(faces: np.ndarray, topo: Topology, normals: np.ndarray,
                       given: np.ndarray) -> np.ndarray:
    """``normals`` negated on every shell where the given ones point against the winding.

    A file's normals and its winding can disagree (one of them was exported
    inverted).  Two-sided lighting picks the side by winding, so the normals
    are made to agree with it, shell by shell.  Returns a new array.
    """
    faces = np.asarray(faces, dtype=np.int64)
    n = np.asarray(normals, dtype=np.float64) * np.asarray(given, dtype=bool)[:, None]
    agreement = _dot(topo.unit, n[faces].sum(axis=1))
    against = np.bincount(topo.shell, weights=agreement,
                          minlength=len(topo.open_shell)) < 0.0
    out = np.array(normals, copy=True)
    if against.any():
        flip = np.zeros(len(out), dtype=bool)
        flip[faces[against[topo.shell]].ravel()] = True
        out[flip & given] *= -1.0
    return out


@dataclass(frozen=True)
class SplitNormals:
    """Vertices split along sharp edges.

    Attributes
    ----------
    source : ndarray, int64 (V2,)
        For every new vertex, the vertex it copies (gather positions, UVs and
        colours with it).
    faces : ndarray, int64 (F, 3)
        The faces, indexing the new vertices.
    normals : ndarray, float32 (V2, 3)
        Unit shading normals.
    """

    source: np.ndarray
    faces: np.ndarray
    normals: np.ndarray


def split_normals(faces: np.ndarray, topo: Topology, angle_deg: float,
                  normals: np.ndarray, keep: np.ndarray | None = None) -> SplitNormals:
    """Split vertices where faces meet at more than ``angle_deg`` and give each fan a normal.

    Parameters
    ----------
    faces : ndarray of int (F, 3)
        Not modified.
    topo : Topology
        Of the mesh's positions and ``faces``.
    angle_deg : float
        0..180: 0 gives every face its own normal (flat shading), 180 keeps
        every vertex smooth.  Edges with other than two faces, and edges
        where the two faces are wound against each other, are always sharp.
    normals : ndarray (V, 3)
        Per-vertex normals, used where ``keep`` says and for vertices whose
        faces all have zero area.
    keep : ndarray of bool (V,), optional
        Vertices whose normal is kept as it is and never split (a file's own).

    Returns
    -------
    SplitNormals
    """
    angle = check_smooth_angle(angle_deg)
    vertex = np.asarray(faces, dtype=np.int64).ravel()  # original vertex of every corner
    point = topo.tri.ravel()                             # welded point of every corner
    n_points, n_vertices = topo.n_points, len(normals)
    h1, h2 = topo.first, topo.second
    unit_a, unit_b = _rows(topo.unit, h1 // 3), _rows(topo.unit, h2 // 3)
    # A thousandth of a degree of slack (float32 positions tilt normals by
    # ~1e-5 deg): coplanar faces are 0 apart, a 12-sided cylinder's facets are
    # 30 apart whatever the rounding, and 180 joins every pair.
    limit = np.cos(np.radians(min(angle + _ANGLE_SLACK_DEG, 180.0)))
    smooth = _dot(unit_a, unit_b) >= limit - 1e-12
    has_area = topo.unit[:, 0] ** 2 + topo.unit[:, 1] ** 2 + topo.unit[:, 2] ** 2 > 0.5
    smooth &= has_area[h1 // 3] & has_area[h2 // 3]  # zero-area faces join nothing

    # Only points on an edge that does not join (sharp, boundary, non-manifold)
    # can have more than one fan; every other point is one fan, so the corner
    # grouping runs on the few corners around touched points.
    cut = np.r_[h1[~smooth], h2[~smooth], topo.unpaired]
    touched = np.zeros(n_points, dtype=bool)
    touched[point[cut]] = True
    touched[point[_next_corner(cut)]] = True
    fan = point.copy()
    at_touched = np.flatnonzero(touched[point])
    n_fans = n_points
    if len(at_touched):
        compact = np.full(len(point), -1, dtype=np.int64)
        compact[at_touched] = np.arange(len(at_touched))
        j1, j2 = h1[smooth], h2[smooth]
        # Across a consistent edge one half-edge's start is the other's end.
        a = np.r_[j1, _next_corner(j1)]
        b = np.r_[_next_corner(j2), j2]
        joins = touched[point[a]]
        labels = _components(len(at_touched), compact[a[joins]], compact[b[joins]])
        fan[at_touched] = n_points + labels
        n_fans += int(labels.max()) + 1
    weighted = (topo.unit[:, None, :] * topo.angles[:, :, None]).reshape(-1, 3)
    summed = np.stack([np.bincount(fan, weights=weighted[:, k], minlength=n_fans)
                       for k in range(3)], axis=1)

    # A vertex stays whole (one new vertex) unless its point is touched; a
    # file's kept normals never split.  Whole vertices come first, in order.
    point_of = np.zeros(n_vertices, dtype=np.int64)
    point_of[vertex] = point
    whole = ~touched[point_of]
    if keep is not None:
        whole |= np.asarray(keep, dtype=bool)
    used = np.zeros(n_vertices, dtype=bool)
    used[vertex] = True
    whole_ids = np.flatnonzero(whole & used)
    new_id = np.full(n_vertices, -1, dtype=np.int64)
    new_id[whole_ids] = np.arange(len(whole_ids))
    corner_id = new_id[vertex]
    parted = np.flatnonzero(corner_id < 0)
    key = fan[parted] * np.int64(max(n_vertices, 1)) + vertex[parted]
    _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    corner_id[parted] = len(whole_ids) + inverse.ravel()
    parted_src = vertex[parted[first]]
    source = np.r_[whole_ids, parted_src]

    result = np.concatenate([summed[point_of[whole_ids]], summed[fan[parted[first]]]])
    result = _normalised(result)
    given = np.asarray(normals, dtype=np.float64)[source]
    use_given = ~result.any(axis=1)  # zero-area fans
    if keep is not None:
        use_given |= np.asarray(keep, dtype=bool)[source]
    result[use_given] = _normalised(given[use_given])
    result[~result.any(axis=1)] = (0.0, 0.0, 1.0)  # nothing to go by: any unit vector
    return SplitNormals(source=source, faces=corner_id.reshape(-1, 3),
                        normals=np.ascontiguousarray(result, dtype=np.float32))


def shading_mesh(mesh: MeshData, smooth_angle: float | None = None) -> MeshData:
    """``mesh`` with its vertices split along edges sharper than ``smooth_angle``.

    Parameters
    ----------
    mesh : MeshData
        Not modified.
    smooth_angle : float or None
        Degrees, 0..180 (0 = flat, 180 = smooth); this replaces the normals
        a file carries.  ``None`` keeps a file's own normals and splits the
        rest at :data:`DEFAULT_SMOOTH_ANGLE`.

    Returns
    -------
    MeshData
        A new mesh whose positions, UVs and colours are gathered from the
        source vertices; ``mesh`` itself when nothing would change.
    """
    given = mesh.normals_given
    if smooth_angle is None:
        if given is not None and given.all():
            return mesh
        angle, keep = DEFAULT_SMOOTH_ANGLE, given
    else:
        angle, keep = check_smooth_angle(smooth_angle), None
    topo = mesh.topology
    if topo is None:
        topo = build_topology(mesh.positions, mesh.faces)
    split = split_normals(mesh.faces, topo, angle, mesh.normals, keep)
    src = split.source

    def gather(a: np.ndarray | None) -> np.ndarray | None:
        return None if a is None else np.ascontiguousarray(_rows(a, src))

    return replace(mesh, positions=gather(mesh.positions), normals=split.normals,
                   faces=np.ascontiguousarray(split.faces, dtype=np.uint32),
                   uv=gather(mesh.uv), colors=gather(mesh.colors), normals_given=None,
                   topology=None)
