"""Compiled per-face loops of the surface preprocessing (numba, cached like the generator's).

Two loops dominated the direction field and the lapped patches at 1M faces
once the solves were fast, both because numpy had to build several (F, 3, 3)
or (F, 3, C) temporaries for what is a few dozen flops per face:

* :func:`curvature_tensors`: Rusinkiewicz's per-face second fundamental
  form, accumulated at the corners (5-8 s at 1M faces in numpy);
* :func:`face_layer_scores`: every face's candidate patch per colour and its
  weight there (about 4 s at 1M faces in numpy).

And two of a warm render's: :func:`dedup_rows`, the corners that share a vertex
(hashed rows in one pass; numpy's hash, sort and row check took 9 s of a
million-face mesh's warm render), and :func:`lookup_keys`, every face corner's
unknown in the cache entry's sorted table (a hash table built once: numpy's
binary search of 9M corner keys took 0.36 s of the same render).

Compiled for fixed signatures on first import and cached under
``$XDG_CACHE_HOME/tamgen/kernels`` by :mod:`tamgen.jit`; sequential loops in
a fixed order and no fastmath, so the same mesh gives the same bits.
"""

from __future__ import annotations

import math
import sys

import numpy as np

_DEGENERATE_AREA = 1e-14   # faces this small carry no curvature (model units^2)


def _solve3(m, b):
    """x with m x = b, 3x3 (Gaussian elimination, partial pivoting); overwrites m and b."""
    for col in range(3):
        piv = col
        for row in range(col + 1, 3):
            if abs(m[row, col]) > abs(m[piv, col]):
                piv = row
        if piv != col:
            for k in range(3):
                m[col, k], m[piv, k] = m[piv, k], m[col, k]
            b[col], b[piv] = b[piv], b[col]
        diag = m[col, col]
        if diag == 0.0:
            diag = 1e-300
        for row in range(col + 1, 3):
            factor = m[row, col] / diag
            for k in range(col, 3):
                m[row, k] -= factor * m[col, k]
            b[row] -= factor * b[col]
    x = np.zeros(3)
    for row in range(2, -1, -1):
        acc = b[row]
        for k in range(row + 1, 3):
            acc -= m[row, k] * x[k]
        diag = m[row, row]
        x[row] = acc / (diag if diag != 0.0 else 1e-300)
    return x


def _curvature(positions, normals, faces, corner_normals, tensor, varea):
    """Per-vertex shape operators into ``tensor`` (V, 3, 3) and vertex areas into ``varea``."""
    n_vert = positions.shape[0]
    wsum = np.zeros(n_vert)
    p = np.empty((3, 3))
    nv = np.empty((3, 3))
    edge = np.empty((3, 3))
    dn = np.empty((3, 3))
    u = np.empty(3)
    v = np.empty(3)
    fn = np.empty(3)
    ata = np.empty((3, 3))
    atb = np.empty(3)
    shape = np.empty((3, 3))
    for f in range(faces.shape[0]):
        for k in range(3):
            for i in range(3):
                p[k, i] = positions[faces[f, k], i]
                nv[k, i] = corner_normals[f, k, i]
        for i in range(3):
            edge[0, i] = p[2, i] - p[1, i]
            edge[1, i] = p[0, i] - p[2, i]
            edge[2, i] = p[1, i] - p[0, i]
            dn[0, i] = nv[2, i] - nv[1, i]
            dn[1, i] = nv[0, i] - nv[2, i]
            dn[2, i] = nv[1, i] - nv[0, i]
        a0, a1, a2 = p[1, 0] - p[0, 0], p[1, 1] - p[0, 1], p[1, 2] - p[0, 2]
        b0, b1, b2 = p[2, 0] - p[0, 0], p[2, 1] - p[0, 1], p[2, 2] - p[0, 2]
        c0, c1, c2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
        length = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
        area = 0.5 * length
        for k in range(3):
            varea[faces[f, k]] += area / 3.0
        if not area > _DEGENERATE_AREA:
            continue
        fn[0], fn[1], fn[2] = c0 / length, c1 / length, c2 / length
        e_len = math.sqrt(edge[2, 0] ** 2 + edge[2, 1] ** 2 + edge[2, 2] ** 2)
        for i in range(3):
            u[i] = edge[2, i] / e_len
        v[0] = fn[1] * u[2] - fn[2] * u[1]
        v[1] = fn[2] * u[0] - fn[0] * u[2]
        v[2] = fn[0] * u[1] - fn[1] * u[0]
        # Unknowns (e, f, g): rows  eu*e + ev*f = du  and  eu*f + ev*g = dv  per edge.
        s_uu = s_uv = s_vv = r0 = r1 = r2 = 0.0
        for k in range(3):
            eu = edge[k, 0] * u[0] + edge[k, 1] * u[1] + edge[k, 2] * u[2]
            ev = edge[k, 0] * v[0] + edge[k, 1] * v[1] + edge[k, 2] * v[2]
            du = dn[k, 0] * u[0] + dn[k, 1] * u[1] + dn[k, 2] * u[2]
            dv = dn[k, 0] * v[0] + dn[k, 1] * v[1] + dn[k, 2] * v[2]
            s_uu += eu * eu
            s_uv += eu * ev
            s_vv += ev * ev
            r0 += eu * du
            r1 += ev * du + eu * dv
            r2 += ev * dv
        ata[0, 0], ata[0, 1], ata[0, 2] = s_uu, s_uv, 0.0
        ata[1, 0], ata[1, 1], ata[1, 2] = s_uv, s_vv + s_uu, s_uv
        ata[2, 0], ata[2, 1], ata[2, 2] = 0.0, s_uv, s_vv
        reg = 1e-9 * (ata[0, 0] + ata[1, 1] + ata[2, 2])
        for k in range(3):
            ata[k, k] += reg
        atb[0], atb[1], atb[2] = r0, r1, r2
        efg = _solve3(ata, atb)
        w = area / 3.0
        for i in range(3):
            for j in range(3):
                shape[i, j] = (efg[0] * u[i] * u[j] + efg[2] * v[i] * v[j]
                               + efg[1] * (u[i] * v[j] + v[i] * u[j])) * w
        for k in range(3):
            vert = faces[f, k]
            wsum[vert] += w
            for i in range(3):
                for j in range(3):
                    tensor[vert, i, j] += shape[i, j]
    # Average, then project onto each vertex's tangent plane: P S P, P = I - n n^T.
    proj = np.empty((3, 3))
    tmp = np.empty((3, 3))
    for vert in range(n_vert):
        inv = 1.0 / max(wsum[vert], 1e-30)
        for i in range(3):
            for j in range(3):
                proj[i, j] = (1.0 if i == j else 0.0) - normals[vert, i] * normals[vert, j]
        for i in range(3):
            for j in range(3):
                acc = 0.0
                for k in range(3):
                    acc += tensor[vert, i, k] * inv * proj[k, j]
                tmp[i, j] = acc
        for i in range(3):
            for j in range(3):
                acc = 0.0
                for k in range(3):
                    acc += proj[i, k] * tmp[k, j]
                tensor[vert, i, j] = acc


def _layer_scores(rel, cand_p, faces, blend2, q_out, r_out, score_out):
    """Per face and colour: the colour's patch nearest a corner, its relative distance
    at each corner (inf where another patch of the colour is nearer) and its score."""
    n_col = rel.shape[1]
    for f in range(faces.shape[0]):
        for c in range(n_col):
            best = 0
            best_r = rel[faces[f, 0], c]
            for k in range(1, 3):
                r = rel[faces[f, k], c]
                if r < best_r:
                    best, best_r = k, r
            q = cand_p[faces[f, best], c]
            hats = 0.0
            closest = 1e9
            for k in range(3):
                vert = faces[f, k]
                r = rel[vert, c] if cand_p[vert, c] == q else np.inf
                r_out[f, k, c] = r
                hats += min(max(1.0 - r / blend2, 0.0), 1.0)
                if r < closest:
                    closest = r
            q_out[f, c] = q
            score_out[f, c] = hats - 1e-6 * min(closest, 1e3)


def _fit_terms(pair_face, pair_patch, faces, unk_index, fdir, fperp, face_gu, face_gv, grad,
               weight, cand_p, cand_turn, colour, directions, perpendicular, seed_dir,
               symmetry, rows, cols, vals, rhs, mass, area, corner_weight):
    """Every (face, patch) pair's share of its patch's normal equations."""
    for p in range(pair_face.shape[0]):
        f = pair_face[p]
        q = pair_patch[p]
        c = colour[q]
        # The field's arm in this patch: the path-oriented field of the corners that
        # speak for the face, else of any corner with a path (a face whose corners all
        # lie across creases: a rim's strip, a wall between two creased edges), else the
        # seed's.  The seed's field, far from the seed on a curved patch, may lie nearer
        # the other arm: such a face asked for the chart a quarter turn away and bent it
        # (the goblet's wall, up to 10 degrees below the rim).
        along = 0.0
        across = 0.0
        for own in range(2):
            for k in range(3):
                v = faces[f, k]
                if cand_p[v, c] == q and (corner_weight[f, k] > 0.0 or own == 1):
                    t = cand_turn[v, c]
                    cos_t = 1.0 if t == 0 else (-1.0 if t == 2 else 0.0)
                    sin_t = 1.0 if t == 1 else (-1.0 if t == 3 else 0.0)
                    for i in range(3):
                        o = cos_t * directions[v, i] + sin_t * perpendicular[v, i]
                        along += fdir[f, i] * o
                        across += fperp[f, i] * o
            if abs(along) + abs(across) > 1e-6:
                break
        if not abs(along) + abs(across) > 1e-6:
            along = (fdir[f, 0] * seed_dir[q, 0] + fdir[f, 1] * seed_dir[q, 1]
                     + fdir[f, 2] * seed_dir[q, 2])
            across = (fperp[f, 0] * seed_dir[q, 0] + fperp[f, 1] * seed_dir[q, 1]
                      + fperp[f, 2] * seed_dir[q, 2])
        if symmetry != 4:
            across = 0.0
        # The face's field turned to that arm: (grad . d, grad . (n x d)).
        if abs(along) >= abs(across):
            sign = 1.0 if along >= 0.0 else -1.0
            gu_s, gv_s, swap = sign, sign, False
        else:
            sign = 1.0 if across >= 0.0 else -1.0
            gu_s, gv_s, swap = sign, -sign, True
        w = weight[p]
        for k in range(3):
            a = unk_index[p, k]
            if swap:
                rhs[a, 0] += face_gv[f, k] * gu_s * w
                rhs[a, 1] += face_gu[f, k] * gv_s * w
            else:
                rhs[a, 0] += face_gu[f, k] * gu_s * w
                rhs[a, 1] += face_gv[f, k] * gv_s * w
            mass[a] += area[f] / 3.0
            for m in range(3):
                at = 9 * p + 3 * k + m
                rows[at] = a
                cols[at] = unk_index[p, m]
                vals[at] = (grad[f, k, 0] * grad[f, m, 0] + grad[f, k, 1] * grad[f, m, 1]
                            + grad[f, k, 2] * grad[f, m, 2]) * w


def _dedup_rows(bits, inverse, first):
    """Distinct rows of ``bits`` (n, k) in order of first appearance: ``first[:m]`` the
    row standing for each, ``inverse`` every row's index among them; returns m.
    Open addressing on a 64-bit FNV-1a hash of the row, rows compared word by word."""
    n, k = bits.shape
    size = 1
    while size < 2 * n:
        size *= 2
    mask = np.uint64(size - 1)
    table = np.full(size, -1, np.int64)
    count = 0
    for i in range(n):
        h = np.uint64(14695981039346656037)
        for j in range(k):
            h = (h ^ np.uint64(bits[i, j])) * np.uint64(1099511628211)
        slot = np.int64(h & mask)
        while True:
            r = table[slot]
            if r < 0:
                table[slot] = count
                first[count] = i
                inverse[i] = count
                count += 1
                break
            row = first[r]
            same = True
            for j in range(k):
                if bits[row, j] != bits[i, j]:
                    same = False
                    break
            if same:
                inverse[i] = r
                break
            slot = (slot + 1) & (size - 1)
    return count


def _lookup_keys(table, keys, out):
    """``out[i]``: the index of ``keys[i]`` in ``table`` (distinct non-negative int64s), or
    -1 where it is absent; returns how many are absent.  Open addressing with
    Fibonacci hashing (a table of at least twice ``table``'s length)."""
    n = table.shape[0]
    bits = 1
    while (1 << bits) < 2 * n:
        bits += 1
    size = 1 << bits
    mask = size - 1
    shift = np.uint64(64 - bits)
    mult = np.uint64(11400714819323198485)
    slots = np.full(size, -1, np.int64)
    for i in range(n):
        s = np.int64((np.uint64(table[i]) * mult) >> shift)
        while slots[s] >= 0:
            s = (s + 1) & mask
        slots[s] = i
    missing = 0
    for i in range(keys.shape[0]):
        key = keys[i]
        s = np.int64((np.uint64(key) * mult) >> shift)
        found = -1
        while True:
            j = slots[s]
            if j < 0:
                break
            if table[j] == key:
                found = j
                break
            s = (s + 1) & mask
        out[i] = found
        if found < 0:
            missing += 1
    return missing


_F2 = "float64[:, ::1]"
_I2 = "int64[:, ::1]"
_F3 = "float64[:, :, ::1]"
_KERNELS = {
    "_curvature_kernel": (_curvature,
                          f"void({_F2}, {_F2}, {_I2}, {_F3}, {_F3}, float64[::1])"),
    "_fit_kernel": (_fit_terms, "void(int64[::1], int64[::1], int64[:, ::1], int64[:, ::1], "
                                f"{_F2}, {_F2}, {_F2}, {_F2}, float64[:, :, ::1], "
                                f"float64[::1], int64[:, ::1], {_I2}, int64[::1], {_F2}, "
                                f"{_F2}, {_F2}, int64, "
                                "int64[::1], int64[::1], float64[::1], float64[:, ::1], "
                                f"float64[::1], float64[::1], {_F2})"),
    "_dedup_kernel": (_dedup_rows, "int64(uint32[:, ::1], int64[::1], int64[::1])"),
    "_lookup_kernel": (_lookup_keys, "int64(int64[::1], int64[::1], int64[::1])"),
    "_layer_kernel": (_layer_scores, f"void({_F2}, {_I2}, {_I2}, float64, {_I2}, "
                                     f"float64[:, :, ::1], {_F2})"),
}


def _load() -> None:
    from tamgen.jit import compile_kernels

    compile_kernels(sys.modules[__name__], (__file__,), _KERNELS, {"_solve3": _solve3},
                    label="the surface preprocessing")


_load()


def _input(a: np.ndarray, dtype: type) -> np.ndarray:
    """``a`` as the kernels take it: C-contiguous, writeable (a copy if a read-only view)."""
    return np.require(a, dtype, ("C", "W"))


def curvature_tensors(positions: np.ndarray, normals: np.ndarray, faces: np.ndarray,
                      corner_normals: np.ndarray | None = None
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Per-vertex shape operators (V, 3, 3) in model space and vertex areas (V,).

    Each face with area above 1e-14 solves, in its own frame (u along its
    third edge, v = n x u), for the second fundamental form ``[[e, f], [f, g]]``
    that best maps its three edge vectors onto the differences of the vertex
    normals along them (Rusinkiewicz 2004); the vertices average their faces'
    forms weighted by a third of each face's area, projected onto their own
    tangent planes.  Inputs are not modified.

    ``corner_normals`` (F, 3, 3), when given, are the normals each face's
    corners had before welding: at a crease they differ between the faces on
    either side, and fitting each face to its own keeps the crease from
    reading as a strongly curved strip (averaged across it, a box's edge or a
    goblet's rim looked like a tight cylinder, and its direction spread over
    the faces around it).
    """
    pos, nrm = _input(positions, np.float64), _input(normals, np.float64)
    fcs = _input(faces, np.int64)
    corners = nrm[fcs] if corner_normals is None else _input(corner_normals, np.float64)
    tensor = np.zeros((len(pos), 3, 3))
    varea = np.zeros(len(pos))
    _curvature_kernel(pos, nrm, fcs, corners, tensor, varea)  # noqa: F821 (compiled by _load)
    return tensor, varea


def face_layer_scores(rel: np.ndarray, cand_p: np.ndarray, faces: np.ndarray,
                      blend_width: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For every face and patch colour: (patch (F, C), relative distance at the corners
    (F, 3, C), score (F, C)).

    Parameters
    ----------
    rel : ndarray (V, C)
        Each vertex's distance to its nearest patch of each colour beyond its
        nearest patch overall (inf where no patch of the colour reaches).
    cand_p : ndarray (V, C) of int
        That patch (-1 where none).
    faces : ndarray (F, 3) of int
    blend_width : float
        Half-width of the soft border: a patch's weight at a corner falls from
        1 to 0 over ``2 * blend_width`` of relative distance.

    Per colour, the face's candidate is the colour's patch at the corner where
    it is nearest; the score is the sum of its hat weights at the three
    corners, less a tiny tie-break by its smallest distance.
    """
    n_face, n_col = len(faces), rel.shape[1]
    q = np.empty((n_face, n_col), np.int64)
    r = np.empty((n_face, 3, n_col))
    score = np.empty((n_face, n_col))
    _layer_kernel(_input(rel, np.float64), _input(cand_p, np.int64),  # noqa: F821 (compiled)
                  _input(faces, np.int64), 2.0 * float(blend_width), q, r, score)
    return q, r, score


def fit_terms(pair_face: np.ndarray, pair_patch: np.ndarray, faces: np.ndarray,
              unk_index: np.ndarray, n_unk: int, fdir: np.ndarray, fperp: np.ndarray,
              grad: np.ndarray, face_gu: np.ndarray, face_gv: np.ndarray, weight: np.ndarray,
              area: np.ndarray, orientation: tuple, directions: np.ndarray,
              perpendicular: np.ndarray, seed_dir: np.ndarray, symmetry: int = 2,
              corner_weight: np.ndarray | None = None
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The patch fit's normal equations, pair by pair (see :func:`.lapped._fit_patches`).

    Parameters
    ----------
    pair_face, pair_patch : ndarray (P,) of int
        The (face, patch) pairs.
    faces : ndarray (F, 3) of int
    unk_index : ndarray (P, 3) of int
        The unknown of each pair's corners (0..n_unk-1).
    n_unk : int
    fdir, fperp : ndarray (F, 3)
        The field's direction per face (sign-free; with ``symmetry`` 4 one arm of
        a cross) and its perpendicular in the face.
    grad : ndarray (F, 3, 3)
        Gradients of the three hat functions per face.
    face_gu, face_gv : ndarray (F, 3)
        Those gradients along ``fdir`` and along ``fperp``.
    weight : ndarray (P,)
        Each pair's weight (its face's area times trust, 0 for degenerate faces).
    area : ndarray (F,)
        Face areas (the pin's mass).
    orientation : (cand_p (V, C), cand_turn (V, C), colour (patches,))
        Each vertex's nearest patch of each colour, the quarter turns (0..3) of the
        field along its path there, and each patch's colour.
    directions, perpendicular : ndarray (V, 3)
        The field per vertex and its quarter turn ``n x d``.
    seed_dir : ndarray (patches, 3)
        The field at each patch's seed (the arm where no corner has a path).
    symmetry : int
        2: the face's field is only flipped; 4: it may be turned a quarter turn.
    corner_weight : ndarray (F, 3), optional
        0 for a corner whose field says nothing about its face (a crease corner
        whose normal is from the fan on the crease's other side), else 1.

    Returns
    -------
    rows, cols, vals : ndarray (9 P,)
        The stiffness ``weight * grad_i . grad_j`` as COO triplets (duplicates to sum).
    rhs : ndarray (n_unk, 2)
        ``sum weight * (grad . d, grad . (n x d))`` with ``d`` the face's field turned
        to the patch's arm.
    mass : ndarray (n_unk,)
        A third of the area of every pair's face, per unknown.
    """
    cand_p, cand_turn, colour = orientation
    n_pair = len(pair_face)
    rows = np.empty(9 * n_pair, np.int64)
    cols = np.empty(9 * n_pair, np.int64)
    vals = np.empty(9 * n_pair)
    rhs = np.zeros((n_unk, 2))
    mass = np.zeros(n_unk)
    if corner_weight is None:
        corner_weight = np.ones((len(faces), 3))
    _fit_kernel(_input(pair_face, np.int64), _input(pair_patch, np.int64),  # noqa: F821
                _input(faces, np.int64), _input(unk_index, np.int64), _input(fdir, np.float64),
                _input(fperp, np.float64), _input(face_gu, np.float64),
                _input(face_gv, np.float64), _input(grad, np.float64),
                _input(weight, np.float64), _input(cand_p, np.int64),
                _input(cand_turn, np.int64), _input(colour, np.int64),
                _input(directions, np.float64), _input(perpendicular, np.float64),
                _input(seed_dir, np.float64), int(symmetry),
                rows, cols, vals, rhs, mass, _input(area, np.float64),
                _input(corner_weight, np.float64))
    return rows, cols, vals, rhs, mass


def dedup_rows(bits: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct rows of a uint32 (n, k) array, in order of first appearance: (the
    index of the row standing for each (m,), every row's index among them (n,))."""
    b = _input(bits, np.uint32)
    inverse = np.empty(len(b), np.int64)
    first = np.empty(len(b), np.int64)
    m = _dedup_kernel(b, inverse, first)  # noqa: F821 (compiled by _load)
    return first[:m].copy(), inverse


def lookup_keys(table: np.ndarray, keys: np.ndarray) -> tuple[np.ndarray, int]:
    """Where each of ``keys`` is in ``table`` (distinct non-negative int64s): (the index
    in ``table`` of every key, -1 where absent (same shape as ``keys``), how many are
    absent).  Neither array is modified."""
    k = np.asarray(keys)
    out = np.empty(k.size, np.int64)
    missing = _lookup_kernel(_input(table, np.int64), _input(k.reshape(-1), np.int64),  # noqa: F821
                             out)
    return out.reshape(k.shape), int(missing)


__all__ = ["curvature_tensors", "dedup_rows", "face_layer_scores", "fit_terms", "lookup_keys"]
