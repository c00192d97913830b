"""A per-vertex tangent line field for hatching: curvature directions or a fixed axis.

``curvature`` (the default) follows Rusinkiewicz, "Estimating curvatures and
their derivatives on triangle meshes" (3DPVT 2004): every face fits its
second fundamental form to the change of the vertex normals along its three
edges (least squares in the face's own frame); the per-face tensors are
accumulated at the vertices with area weights and projected onto each
vertex's tangent plane.  The strokes follow the principal direction of
*largest* absolute curvature: the direction in which the surface bends away,
around a cylinder rather than along it.  That is cross-contour hatching,
which is how artists usually hatch a form ("across the form"): the strokes'
own curvature on screen then shows the shape, while strokes along the axis
of a cylinder would be straight lines that say nothing about its roundness.

The estimate is only trusted where the two curvatures differ clearly: a
vertex's reliability is ``a^2 / (a^2 + s^2)`` with ``a = | |k1| - |k2| |``
and ``s`` a noise level (a quarter of the mesh's median curvature, at least
0.05 in unit-sphere units), so umbilic and flat regions (a sphere, a cube
face) count for nothing.  The principal directions are then smoothed as a
*cross* field (4-RoSy, after Hertzmann and Zorin, "Illustrating smooth
surfaces", SIGGRAPH 2000): directions modulo a quarter turn, each cross
``{d, n x d}`` held as the quartic ``(d . u)^4 + ((n x d) . u)^4`` by its
nine degree-4 spherical-harmonic coefficients (averaging these is averaging
in quadrupled-angle form), and a screened
Poisson problem

    (W + mu L + eps A (1 - r)) T = W T_curv + eps A (1 - r) T_default

blends the reliable crosses into their neighbourhood (``L`` a
length-weighted graph Laplacian, ``A`` vertex areas, ``r`` the reliability,
``W = A r``), solved by CG with a multigrid preconditioner
(:mod:`tamgen.render.surface.sparse_solve`).  Far from anything reliable, the ``eps`` term
hands over to the fixed default direction's cross; it does not pull
reliable vertices.  Each face is fitted with its own corner normals split at
creases, so an edge is not mistaken for a tight cylinder.

Why a cross and not a line: around a box's face the rounded edges all say
"across the edge", which is vertical on the top and bottom edges and
horizontal on the side ones.  A line field cannot agree with all four; it
put singularities in the faces (a starburst on the top, an X-shaped seam
with swirls on the front).  Crosses agree all round (a grid), and the
singularities a closed surface must have go to the rounded corners (eight
of a quarter turn each), where they do not show.  The cross is then combed
into the strokes' line (:func:`comb_cross`): one direction per face of a
box, around a cylinder; the patches follow the cross from their seeds, so
the combing's quarter-turn switches fall between patches and read as a
hatcher changing direction on a new plane (:mod:`tamgen.render.surface.lapped`).

``direction=(x, y, z)`` skips the curvature and projects that model-space
direction onto each tangent plane (with a perpendicular axis taking over
where the surface faces along it).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import RenderError
from .sparse_solve import Multigrid, conjugate_gradient

DEFAULT_DIRECTION = (0.0, 1.0, 0.0)
_NOISE_FLOOR = 0.05       # curvature noise floor (unit-sphere units: a unit sphere has 1)
_SMOOTH_LENGTH = 0.1      # how far reliable directions are averaged (model units)
_FILL_LENGTH = 0.15       # how far they reach into unreliable regions before the default
_RELIABLE = 0.5           # reliability above which a vertex counts as estimated
# Rounds of turning the combing's islands (_fold_islands): each turns the islands
# with no island beside them; a second takes those that waited.
_ISLAND_ROUNDS = 3
_FACING = 0.25            # sin^2 of the normal's angle to the default below which
                          # the combing takes a horizontal arm (30 degrees)


@dataclass(frozen=True)
class DirectionField:
    """A unit tangent line field per vertex.

    Attributes
    ----------
    directions : ndarray, float32 (V, 3)
        Unit vectors in each vertex's tangent plane; the sign carries no meaning.
    reliability : ndarray, float32 (V,)
        How much the curvature estimate at each vertex was trusted (0..1);
        zeros for a fixed direction.
    curvature : ndarray, float32 (V,)
        Largest absolute principal curvature (also for a fixed direction: it
        sizes the patches).
    estimated : bool
        False when no vertex had a reliable curvature estimate (a plane, a
        single triangle, degenerate faces), so the fixed default was used.
    symmetry : int
        4 when ``directions`` is one arm of a cross field (the curvature's:
        the strokes may turn a quarter turn between patches, see
        :mod:`tamgen.render.surface.lapped`); 2 for a line field (a fixed direction).
    """

    directions: np.ndarray
    reliability: np.ndarray
    curvature: np.ndarray
    estimated: bool
    symmetry: int = 2


# The direction settings that follow the surface's curvature: across the form (the
# direction of largest curvature, around a tube) or along it (of least curvature).
CURVATURE_DIRECTIONS = ("curvature", "along")


def parse_direction(value: str | Sequence[float] | None) -> str | tuple[float, float, float]:
    """``"curvature"``, ``"along"`` or a non-zero 3-vector from a string like ``0,1,0`` or
    a sequence.

    Raises
    ------
    RenderError
        For anything else, with the fix in the message.
    """
    if value is None:
        return "curvature"
    if isinstance(value, str):
        text = value.strip().lower()
        if text in CURVATURE_DIRECTIONS:
            return text
        parts = text.replace(" ", "").split(",")
    else:
        parts = list(value)
    try:
        vec = tuple(float(p) for p in parts)
    except (TypeError, ValueError):
        vec = ()
    if len(vec) != 3 or not all(np.isfinite(vec)):
        raise RenderError(f"direction {value!r} is not 'curvature', 'along' or three numbers "
                          "X,Y,Z (e.g. 0,1,0 for vertical)")
    if float(np.linalg.norm(vec)) < 1e-9:
        raise RenderError("direction 0,0,0 has no direction; give a non-zero X,Y,Z "
                          "(e.g. 0,1,0), 'curvature' or 'along'")
    return vec  # type: ignore[return-value]


def direction_setting(name: str, value: Any) -> str | tuple[float, float, float]:
    """The check of a ``direction`` setting: a bad value fails where it is assigned."""
    from ..settings import SettingError

    try:
        return parse_direction(value)
    except RenderError as exc:
        raise SettingError(f"{name}: {exc}") from None


def face_geometry(positions: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(unit face normals (F, 3), face areas (F,)); degenerate faces get normal 0."""
    p = positions[faces]
    cross = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    length = np.linalg.norm(cross, axis=1)
    normals = np.divide(cross, length[:, None], out=np.zeros_like(cross),
                        where=length[:, None] > 1e-20)
    return normals, 0.5 * length


def tangent_frames(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents (t1, t2) per normal, each (n, 3)."""
    axis = np.zeros_like(normals)
    pick = np.argmin(np.abs(normals), axis=1)
    axis[np.arange(len(normals)), pick] = 1.0
    t1 = axis - normals * np.sum(axis * normals, axis=1, keepdims=True)
    t1 /= np.maximum(np.linalg.norm(t1, axis=1, keepdims=True), 1e-30)
    return t1, np.cross(normals, t1)


def principal_axis(tensors: np.ndarray, t1: np.ndarray, t2: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Major axis of the symmetric (n, 3, 3) tensors restricted to the planes (t1, t2).

    Returns
    -------
    axis : ndarray (n, 3)
        Unit vector along the larger eigenvalue (a line: sign arbitrary).
    gap : ndarray (n,)
        Difference of the two eigenvalues (0 when isotropic).
    """
    a = np.einsum("ni,nij,nj->n", t1, tensors, t1)
    b = np.einsum("ni,nij,nj->n", t1, tensors, t2)
    c = np.einsum("ni,nij,nj->n", t2, tensors, t2)
    phi = 0.5 * np.arctan2(2.0 * b, a - c)
    axis = np.cos(phi)[:, None] * t1 + np.sin(phi)[:, None] * t2
    return axis, np.hypot(a - c, 2.0 * b)


def _vertex_areas(faces: np.ndarray, areas: np.ndarray, n: int) -> np.ndarray:
    return np.bincount(faces.ravel(), weights=np.repeat(areas / 3.0, 3), minlength=n)


def _default_tensors(normals: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """``g g^T`` of the direction projected onto each tangent plane, plus a weak
    perpendicular axis so that faces looking along the direction still get one."""
    g = direction / np.linalg.norm(direction)
    h = np.cross(g, np.eye(3)[int(np.argmin(np.abs(g)))])
    h /= np.linalg.norm(h)
    gp = g - normals * (normals @ g)[:, None]
    hp = h - normals * (normals @ h)[:, None]
    return gp[:, :, None] * gp[:, None, :] + 1e-3 * hp[:, :, None] * hp[:, None, :]


def edge_list(faces: np.ndarray) -> np.ndarray:
    """Unique undirected edges (E, 2) of a triangle list, sorted."""
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]).astype(np.int64)
    e.sort(axis=1)
    n = int(e.max()) + 1 if len(e) else 1
    # A 1-D key, sorted and deduplicated by hand: far faster than rows, and than
    # np.unique's hashing path (3.4 s against 0.1 s for 3M keys).
    key = np.sort(e[:, 0] * n + e[:, 1])
    key = key[np.concatenate([[True], key[1:] != key[:-1]])] if len(key) else key
    return np.stack([key // n, key % n], axis=1)


def mean_edge_length(positions: np.ndarray, edges: np.ndarray) -> float:
    """Mean length of the edges (E, 2): the spacing of the mesh's vertices."""
    if len(edges) == 0:
        return 1.0
    return float(np.mean(np.linalg.norm(positions[edges[:, 0]] - positions[edges[:, 1]], axis=1)))


def smoothing_matrix(positions: np.ndarray, edges: np.ndarray, areas: np.ndarray):
    """Graph Laplacian with weights ``(A_i + A_j) / (2 |e|^2)`` (a discrete Dirichlet energy)."""
    import scipy.sparse as sp

    n = len(positions)
    length2 = np.sum((positions[edges[:, 0]] - positions[edges[:, 1]]) ** 2, axis=1)
    w = 0.5 * (areas[edges[:, 0]] + areas[edges[:, 1]]) / np.maximum(length2, 1e-18)
    w = np.where(length2 > 1e-18, w, 0.0)
    i, j = edges[:, 0], edges[:, 1]
    off = sp.coo_matrix((np.concatenate([-w, -w]), (np.concatenate([i, j]),
                                                    np.concatenate([j, i]))), shape=(n, n))
    diag = np.bincount(i, weights=w, minlength=n) + np.bincount(j, weights=w, minlength=n)
    return (off + sp.diags(diag)).tocsr()


def direction_field(positions: np.ndarray, normals: np.ndarray, faces: np.ndarray,
                    direction: str | Sequence[float] = "curvature",
                    edges: np.ndarray | None = None,
                    corner_normals: np.ndarray | None = None) -> DirectionField:
    """The hatching line field of a (welded) mesh.

    Parameters
    ----------
    positions, normals : ndarray (V, 3)
        Vertex positions and unit normals; not modified.
    faces : ndarray (F, 3) of int
    direction : "curvature", "along" or (x, y, z)
        Principal curvature directions (smoothed), the strokes' line combed onto the
        direction of largest curvature (across the form: around a tube) or of least
        (along it: along a tube, a cable, a stem); or a fixed model-space direction
        projected onto the tangent planes.
    edges : ndarray (E, 2), optional
        The mesh's unique edges (:func:`edge_list`), when the caller has them.
    corner_normals : ndarray (F, 3, 3), optional
        Each face's corner normals before welding (split at creases), so that
        a crease does not read as curvature (see :func:`curvature_tensors`).

    Returns
    -------
    DirectionField
    """
    spec = parse_direction(direction)
    pos = np.asarray(positions, dtype=np.float64)
    nrm = np.asarray(normals, dtype=np.float64)
    fcs = np.asarray(faces, dtype=np.int64)
    t1, t2 = tangent_frames(nrm)
    n = len(pos)
    # Compiled kernels load numba: only a surface preprocess pays for that.
    from .kernels import curvature_tensors

    shape_op, areas = curvature_tensors(pos, nrm, fcs, corner_normals)
    # Eigen-decomposition in the tangent plane: the principal curvatures k1 >= k2.
    a = np.einsum("ni,nij,nj->n", t1, shape_op, t1)
    b = np.einsum("ni,nij,nj->n", t1, shape_op, t2)
    c = np.einsum("ni,nij,nj->n", t2, shape_op, t2)
    mean, half_gap = 0.5 * (a + c), 0.5 * np.hypot(a - c, 2.0 * b)
    k1, k2 = mean + half_gap, mean - half_gap
    if spec not in CURVATURE_DIRECTIONS:
        # The curvature still sizes the patches (small on thin stems and tubes, see
        # render/surface/lapped.py), whatever direction the strokes take.
        axis, _ = principal_axis(_default_tensors(nrm, np.asarray(spec, float)), t1, t2)
        kmax = np.nan_to_num(np.maximum(np.abs(k1), np.abs(k2)))
        return DirectionField(axis.astype(np.float32), np.zeros(n, np.float32),
                              kmax.astype(np.float32), True)

    default = _default_tensors(nrm, np.asarray(DEFAULT_DIRECTION, float))
    fallback, _ = principal_axis(default, t1, t2)
    phi = 0.5 * np.arctan2(2.0 * b, a - c)
    # The direction of largest |k|: k1's where the mean curvature is >= 0, else k2's.
    phi = np.where(mean >= 0.0, phi, phi + 0.5 * np.pi)
    d = np.cos(phi)[:, None] * t1 + np.sin(phi)[:, None] * t2
    aniso = np.abs(np.abs(k1) - np.abs(k2))
    kmax = np.maximum(np.abs(k1), np.abs(k2))
    used = areas > 0
    typical = float(np.median(kmax[used])) if used.any() else 0.0
    noise = max(_NOISE_FLOOR, 0.25 * typical)
    reliability = np.where(used & np.isfinite(aniso), aniso**2 / (aniso**2 + noise**2), 0.0)
    if not used.any():
        # Every face degenerate: no surface to estimate anything on.
        return DirectionField(fallback.astype(np.float32), reliability.astype(np.float32),
                              np.nan_to_num(kmax).astype(np.float32), False)

    import scipy.sparse as sp

    if edges is None:
        edges = edge_list(fcs)
    lap = smoothing_matrix(pos, edges, areas)
    mu = _SMOOTH_LENGTH**2
    eps = (_SMOOTH_LENGTH / _FILL_LENGTH) ** 2
    data_w = areas * reliability
    # The default only screens what the curvature does not say: a reliable vertex
    # is not pulled towards it.
    fill_w = eps * areas * (1.0 - reliability)
    matrix = (sp.diags(data_w + fill_w + 1e-12) + mu * lap).tocsr()
    curv_c = cross_tensors(d, np.cross(nrm, d))
    default_c = default_crosses(nrm, t1, t2, fallback, _unreliable_pieces(reliability, edges))
    rhs = data_w[:, None] * curv_c + fill_w[:, None] * default_c
    x0 = reliability[:, None] * curv_c + (1 - reliability)[:, None] * default_c
    precondition = Multigrid(matrix, pos, mean_edge_length(pos, edges))
    smooth = conjugate_gradient(matrix, rhs, x0, tol=1e-3, maxiter=300, precondition=precondition)
    angle, strength = cross_angle(smooth, t1, t2)
    cross = np.cos(angle)[:, None] * t1 + np.sin(angle)[:, None] * t2
    cross = np.where((strength > 1e-9)[:, None], cross, fallback)
    # Comb the cross into the strokes' line (see comb_cross): the patches start
    # from it at their seeds and avoid crossing its switches.  "along" combs it onto
    # the other principal direction: the same cross, the other arm.
    prefer = d if spec == "curvature" else np.cross(nrm, d)
    lines = comb_cross(cross, nrm, pos, t1, t2, prefer, data_w, edges, areas)
    return DirectionField(lines.astype(np.float32), reliability.astype(np.float32),
                          np.nan_to_num(kmax).astype(np.float32), True, symmetry=4)


def default_crosses(normals: np.ndarray, t1: np.ndarray, t2: np.ndarray,
                    vertical: np.ndarray, cubic: np.ndarray) -> np.ndarray:
    """The cross field that fills what the curvature leaves unsaid (n, 9).

    On a piece of the mesh whose curvature is reliable somewhere (``cubic``
    False): the vertical projected onto each tangent plane (the cross of that
    direction and its perpendicular), as before: beyond the reach of the
    curvature a wall is hatched vertically, and a shallow cone facing up (a
    goblet's foot) radially, in step with the rings its rim says.

    On a piece whose curvature says nothing anywhere (``cubic`` True: a sphere,
    a box, a plane): the model's axes as one cubic frame (the quartic
    ``x^4 + y^4 + z^4``, the same nine coefficients everywhere).  On a plane
    facing along an axis it is that plane's two axes (a box's faces: vertical
    and horizontal on the sides, the two horizontals on top, where the
    projected vertical is no direction at all), and since it is one constant,
    smoothing costs it nothing: on a sphere it is the smoothest cross field
    there is, with eight quarter-turn singularities where a cube's corners are,
    rather than the projected vertical's two full turns at the poles, where
    every stroke converged.  A plane facing a cube corner, (1, 1, 1), cuts that
    frame into a three-fold star with no cross in it; there the vertical takes
    over.
    """
    vertical_c = cross_tensors(vertical, np.cross(normals, vertical))
    if not np.any(cubic):
        return vertical_c
    eye = np.eye(3)
    cube = (harmonics4(eye[:1]) + harmonics4(eye[1:2]) + harmonics4(eye[2:])).reshape(1, 9)
    cube_c = np.repeat(cube, len(normals), axis=0)
    _, strength = cross_angle(cube_c, t1, t2)
    _, full = cross_angle(cube_c[:1], np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]]))
    w = np.clip(strength / max(float(full[0]), 1e-30) / 0.5, 0.0, 1.0) ** 2
    w = np.where(cubic, w, 0.0)
    return w[:, None] * cube_c + (1.0 - w)[:, None] * vertical_c


def _unreliable_pieces(reliability: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Per vertex: whether its connected piece of the mesh has no reliable vertex."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    n = len(reliability)
    graph = sp.coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    _, piece = connected_components(graph, directed=False)
    reliable = np.bincount(piece, weights=(reliability > _RELIABLE).astype(float)) > 0
    return ~reliable[piece]


def harmonics4(u: np.ndarray) -> np.ndarray:
    """The 9 real spherical harmonics of degree 4 at the unit vectors ``u`` (n, 9).

    By the addition theorem ``sum_m Y_m(a) Y_m(u) = 9 / (4 pi) P_4(a . u)``: the
    coefficients of a direction are the degree-4 part of the quartic ``(a . u)^4``.
    """
    x, y, z = u[:, 0], u[:, 1], u[:, 2]
    x2, y2, z2 = x * x, y * y, z * z
    r2 = x2 + y2 + z2
    k = 1.0 / np.sqrt(np.pi)
    return np.stack([
        0.75 * np.sqrt(35.0) * k * x * y * (x2 - y2),
        0.75 * np.sqrt(17.5) * k * (3.0 * x2 - y2) * y * z,
        0.75 * np.sqrt(5.0) * k * x * y * (7.0 * z2 - r2),
        0.75 * np.sqrt(2.5) * k * y * z * (7.0 * z2 - 3.0 * r2),
        0.1875 * k * (35.0 * z2 * z2 - 30.0 * z2 * r2 + 3.0 * r2 * r2),
        0.75 * np.sqrt(2.5) * k * x * z * (7.0 * z2 - 3.0 * r2),
        0.375 * np.sqrt(5.0) * k * (x2 - y2) * (7.0 * z2 - r2),
        0.75 * np.sqrt(17.5) * k * (x2 - 3.0 * y2) * x * z,
        0.1875 * np.sqrt(35.0) * k * (x2 * (x2 - 3.0 * y2) - y2 * (3.0 * x2 - y2)),
    ], axis=1)


def cross_tensors(d: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The cross {d, p} (two perpendicular unit tangents, signs and order free) as the
    quartic ``(d . u)^4 + (p . u)^4``, kept by its degree-4 harmonic coefficients
    ``Y(d) + Y(p)`` (n, 9): quarter turns about the normal leave it unchanged, so
    averaging these averages crosses (quadrupled-angle form).  The quartic's
    degree-0 and degree-2 parts are dropped: they depend only on the normal and,
    on a tangent plane, have no quadrupled-angle term (9 columns to smooth, not 15)."""
    return harmonics4(d) + harmonics4(p)


def cross_angle(tensors: np.ndarray, t1: np.ndarray, t2: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """The cross of (n, 9) degree-4 harmonic coefficients in the planes (t1, t2).

    The function ``sum_m T_m Y_m(u)`` along ``u = cos(a) t1 + sin(a) t2`` is a
    trigonometric polynomial of degree 4 in ``a``; its ``4 a`` harmonic,
    ``s cos(4 (a - angle))``, says where the cross's arms are.  It is read off
    8 samples over half a turn (exact for that degree).

    Returns
    -------
    angle : ndarray (n,)
        Angle of one arm from ``t1`` towards ``t2`` (the others at quarter turns).
    strength : ndarray (n,)
        The harmonic's amplitude ``s`` (0 for no cross).
    """
    c4 = np.zeros(len(tensors))
    s4 = np.zeros(len(tensors))
    for k in range(8):
        a = k * np.pi / 8.0
        f = np.einsum("nq,nq->n", tensors, harmonics4(np.cos(a) * t1 + np.sin(a) * t2))
        c4 += f * np.cos(4.0 * a) / 4.0
        s4 += f * np.sin(4.0 * a) / 4.0
    return 0.25 * np.arctan2(s4, c4), np.hypot(c4, s4)


def comb_cross(cross: np.ndarray, normals: np.ndarray, positions: np.ndarray,
               t1: np.ndarray, t2: np.ndarray, curvature_dir: np.ndarray,
               weight: np.ndarray, edges: np.ndarray, areas: np.ndarray) -> np.ndarray:
    """One arm of the cross per vertex: the line the strokes take (a global combing).

    A cross field has no preferred arm; the strokes need one.  First every
    vertex takes the arm nearest the fixed default direction (vertical)
    projected onto its tangent plane, or, where the surface faces along it
    (within 30 degrees), the arm nearest a horizontal one: uniform over a flat
    or gently curved face, so each face of a box gets one direction (an area
    facing along the default whose crosses are polar, a disc, is combed by the
    radial direction instead, see :func:`_comb_facing_polar`; arms
    chosen by the curvature where it is reliable gave a box's faces
    horizontal strokes near their side edges and vertical ones near the top
    and bottom, meeting along the diagonals).  The arms so chosen switch by a
    quarter turn along a few curves (where the default turns 45 degrees
    against the cross, and around the cross's singularities, which a line
    cannot follow); those curves cut the surface into regions, and a region
    turns as a whole to its other arm when its reliable curvature votes for
    that (the area-and-reliability weighted sum of ``cos^2 - sin^2`` of the
    angle between the arm and the direction of largest curvature): a
    cylinder standing upright is then hatched around, across the form, not
    along its axis.  Turning a whole region never adds a switch.

    Parameters
    ----------
    cross : ndarray (V, 3)
        One arm of each vertex's cross (the other is ``normals x cross``).
    normals, positions, t1, t2 : ndarray (V, 3)
        Unit normals, positions and tangent frames.
    curvature_dir : ndarray (V, 3)
        The principal direction the strokes take where the curvature is reliable:
        of largest curvature (across the form), or of least (``direction="along"``).
    weight : ndarray (V,)
        How much each vertex's curvature counts (area times reliability).
    edges : ndarray (E, 2)
    areas : ndarray (V,)
        Each vertex's share of the surface: regions smaller than the field's own
        scale then take their neighbours' arm (:func:`_fold_islands`).
    """
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    g = np.asarray(DEFAULT_DIRECTION, float)
    h = np.cross(g, np.eye(3)[int(np.argmin(np.abs(g)))])
    gp = g - normals * (normals @ g)[:, None]
    hp = h - normals * (normals @ h)[:, None]
    # |gp|^2 = sin^2 of the normal's angle to g: below sin^2(30 deg) h's arm wins.
    prefer_t = gp[:, :, None] * gp[:, None, :] + _FACING * hp[:, :, None] * hp[:, None, :]
    prefer, _ = principal_axis(prefer_t, t1, t2)
    lines = nearest_arm(cross, normals, prefer)
    i, j = edges[:, 0], edges[:, 1]
    n = len(lines)
    lines = _comb_facing_polar(lines, cross, normals, positions, np.sum(gp * gp, axis=1)
                               < _FACING, i, j)
    other = np.cross(normals, lines)
    same = _same_arm(lines, other, i, j)
    graph = sp.coo_matrix((np.ones(int(same.sum())), (i[same], j[same])), shape=(n, n))
    _, region = connected_components(graph, directed=False)
    vote = weight * (np.einsum("ij,ij->i", lines, curvature_dir) ** 2
                     - np.einsum("ij,ij->i", other, curvature_dir) ** 2)
    turn = np.bincount(region, weights=vote) < 0.0
    lines = np.where(turn[region][:, None], other, lines)
    return _fold_islands(lines, normals, areas, i, j)


def _fold_islands(lines: np.ndarray, normals: np.ndarray, areas: np.ndarray, i: np.ndarray,
                  j: np.ndarray) -> np.ndarray:
    """Turn to their other arm the combed regions smaller than the field's own scale.

    A region of a vertex or two, ringed by switches, is no hatching direction of its
    own but a vertex the combing could not decide: the centre of a polar combing
    (:func:`_comb_facing_polar`: the radial direction vanishes there), or a cross
    that lies exactly between the default's arms.  A patch seeded on it takes its
    arm, so one such vertex in the middle of the vw's running board turned a whole
    patch of the flat board a quarter turn.  A region whose area is below a disc of
    radius :data:`_SMOOTH_LENGTH` (how far the field is averaged: anything smaller is
    below its resolution) and whose every neighbouring region is larger turns: its
    switches all go, and none is added (every edge leaving a region is a switch).
    Islands beside islands (a rough terrain's) are left as they are, so that two
    neighbours never turn at once and swap their switch.
    """
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    n = len(lines)
    least = np.pi * _SMOOTH_LENGTH**2
    for _ in range(_ISLAND_ROUNDS):
        other = np.cross(normals, lines)
        same = _same_arm(lines, other, i, j)
        if same.all():
            break
        graph = sp.coo_matrix((np.ones(int(same.sum())), (i[same], j[same])), shape=(n, n))
        count, region = connected_components(graph, directed=False)
        small = np.bincount(region, weights=areas, minlength=count) < least
        ri, rj = region[i[~same]], region[j[~same]]
        # A small region beside another small one waits.
        waits = np.zeros(count, bool)
        np.logical_or.at(waits, ri, small[rj])
        np.logical_or.at(waits, rj, small[ri])
        bordered = np.zeros(count, bool)
        bordered[ri] = bordered[rj] = True
        fold = small & bordered & ~waits
        if not fold.any():
            break
        lines = np.where(fold[region][:, None], other, lines)
    return lines


def _same_arm(lines: np.ndarray, other: np.ndarray, i: np.ndarray, j: np.ndarray
              ) -> np.ndarray:
    """Whether the edges (i, j) join vertices on the same arm (no quarter-turn switch)."""
    return np.abs(np.einsum("ij,ij->i", lines[i], lines[j])) >= \
        np.abs(np.einsum("ij,ij->i", lines[i], other[j]))


def _comb_facing_polar(lines: np.ndarray, cross: np.ndarray, normals: np.ndarray,
                       positions: np.ndarray, facing: np.ndarray, i: np.ndarray,
                       j: np.ndarray) -> np.ndarray:
    """Re-comb each connected area facing along the default by the radial direction
    from its centre where that switches arms along fewer edges than the fixed one.

    A box's top has a grid of crosses, which one fixed horizontal combs without a
    switch; a disc facing up (a goblet's foot, a lid) has a polar one, which a fixed
    horizontal cuts into four quadrants, radial strokes in two and rings in the
    other two.  Combed by the radial direction it has no switch at all.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    n = len(lines)
    inside = facing[i] & facing[j]
    if not inside.any():
        return lines
    graph = coo_matrix((np.ones(int(inside.sum())), (i[inside], j[inside])), shape=(n, n))
    _, area = connected_components(graph, directed=False)
    area = np.where(facing, area, -1)
    count = np.bincount(area[facing], minlength=n)
    centre = np.stack([np.bincount(area[facing], weights=positions[facing, k], minlength=n)
                       for k in range(3)], axis=1) / np.maximum(count, 1)[:, None]
    radial = positions - centre[np.maximum(area, 0)]
    radial -= normals * np.einsum("ij,ij->i", radial, normals)[:, None]
    polar = np.where(facing[:, None], nearest_arm(cross, normals, radial), lines)
    # Switches inside each area (and along its border), fixed against polar.
    touch = facing[i] | facing[j]
    owner = np.where(facing[i], area[i], area[j])[touch]
    fixed_switch = np.bincount(owner, weights=~_same_arm(lines, np.cross(normals, lines),
                                                         i, j)[touch], minlength=n)
    polar_switch = np.bincount(owner, weights=~_same_arm(polar, np.cross(normals, polar),
                                                         i, j)[touch], minlength=n)
    use_polar = polar_switch < fixed_switch
    return np.where((facing & use_polar[np.maximum(area, 0)])[:, None], polar, lines)


def nearest_arm(cross: np.ndarray, normals: np.ndarray, prefer: np.ndarray) -> np.ndarray:
    """The arm of each cross (one arm ``cross``, the other ``normals x cross``) whose
    line is nearest ``prefer`` (n, 3; a line, sign free)."""
    other = np.cross(normals, cross)
    along = np.abs(np.einsum("ij,ij->i", cross, prefer))
    across = np.abs(np.einsum("ij,ij->i", other, prefer))
    return np.where((across > along)[:, None], other, cross)


def face_indices(positions: np.ndarray, faces: np.ndarray, directions: np.ndarray,
                 symmetry: int = 4) -> np.ndarray:
    """Index of a ``symmetry``-fold direction field around every face (F,).

    The corners' directions are projected onto the face's plane and the turn
    from corner to corner, reduced modulo ``2 pi / symmetry``, is summed round
    the face: a multiple of ``2 pi / symmetry``.  Non-zero at a singularity
    (``+1/4``: three quadrants of a cross field meet; ``+1``: a pole the
    strokes converge to or circle), zero elsewhere.
    """
    pos = np.asarray(positions, np.float64)
    fcs = np.asarray(faces, np.int64)
    fn, _ = face_geometry(pos, fcs)
    e = pos[fcs[:, 1]] - pos[fcs[:, 0]]
    t1 = e / np.maximum(np.linalg.norm(e, axis=1, keepdims=True), 1e-30)
    t2 = np.cross(fn, t1)
    d = np.asarray(directions, np.float64)[fcs]                    # (F, 3, 3)
    angle = np.arctan2(np.einsum("fki,fi->fk", d, t2), np.einsum("fki,fi->fk", d, t1))
    period = 2.0 * np.pi / symmetry
    turn = np.roll(angle, -1, axis=1) - angle
    turn = (turn + 0.5 * period) % period - 0.5 * period
    return np.rint(turn.sum(axis=1) / period) / symmetry


def singularities(smap: Any) -> dict[str, Any]:
    """A surface map's field singularities: count, total index and where they are.

    Parameters
    ----------
    smap : render.surface.SurfaceMap

    Returns
    -------
    dict
        ``count``, ``total_index`` (2 for a closed genus-0 surface),
        ``indices`` (sorted, at most 16) and ``positions`` (model units, at
        most 16: face centres).
    """
    mesh = smap.mesh
    index = face_indices(mesh.positions, mesh.faces, smap.directions, 4)
    where = np.flatnonzero(index != 0)
    centres = mesh.positions[mesh.faces[where]].astype(np.float64).mean(axis=1)
    return {"count": int(len(where)), "total_index": float(index.sum()),
            "indices": sorted(float(v) for v in index[where][:16]),
            "positions": [[round(float(c), 3) for c in p] for p in centres[:16]]}


__all__ = ["CURVATURE_DIRECTIONS", "DEFAULT_DIRECTION", "DirectionField", "direction_field",
           "face_indices", "parse_direction", "singularities"]
