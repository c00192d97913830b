"""Conforming refinement of long edges, so faces are small against the lapped patches.

Surface coordinates carry two patch layers per face and blend them with a
per-corner distance difference; a face much larger than a patch (a fan of
long triangles at a goblet's pole, a cube face made of two triangles) would
need more layers than that.  Every edge longer than ``max_edge`` is split at
its midpoint, and each face is re-triangulated by how many of its edges were
split (1 -> 2, 3 or 4 triangles), so neighbours always agree on the new
vertices (no T-junctions); this repeats until no edge is too long.  Vertex
attributes (normals, UVs, colours) are interpolated at the midpoints.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .data import MeshData

MAX_FACES = 4_000_000  # refinement stops before growing a mesh beyond this


def _split_once(faces: np.ndarray, arrays: dict[str, np.ndarray], max_edge: float
                ) -> tuple[np.ndarray, dict[str, np.ndarray]] | None:
    pos = arrays["positions"]
    n_vert = len(pos)
    corner_edges = np.stack([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]], axis=1)
    lo = corner_edges.min(axis=2).astype(np.int64)
    hi = corner_edges.max(axis=2).astype(np.int64)
    key = lo * n_vert + hi                                        # (F, 3)
    uniq, inverse = np.unique(key.ravel(), return_inverse=True)
    a, b = uniq // n_vert, uniq % n_vert
    length = np.linalg.norm(pos[a].astype(np.float64) - pos[b], axis=1)
    split = length > max_edge
    if not split.any():
        return None
    mid_id = np.full(len(uniq), -1, dtype=np.int64)
    mid_id[split] = n_vert + np.arange(int(split.sum()))
    out = {}
    for name, arr in arrays.items():
        mid = 0.5 * (arr[a[split]].astype(np.float64) + arr[b[split]])
        if name == "normals":
            n = np.linalg.norm(mid, axis=1, keepdims=True)
            mid = np.divide(mid, n, out=np.tile([0.0, 0.0, 1.0], (len(mid), 1)), where=n > 1e-12)
        out[name] = np.concatenate([arr, mid.astype(arr.dtype)])
    mids = mid_id[inverse].reshape(-1, 3)                        # (F, 3): -1 = not split
    bits = mids >= 0
    count = bits.sum(axis=1)
    new_faces = [faces[count == 0]]

    def rolled(sel: np.ndarray, roll: np.ndarray) -> tuple[np.ndarray, ...]:
        idx = (np.arange(3)[None, :] + roll[:, None]) % 3
        v = np.take_along_axis(faces[sel], idx, axis=1)
        m = np.take_along_axis(mids[sel], idx, axis=1)
        return v[:, 0], v[:, 1], v[:, 2], m[:, 0], m[:, 1], m[:, 2]

    one = count == 1
    if one.any():  # split edge first: (a, m0, c), (m0, b, c)
        va, vb, vc, m0, _, _ = rolled(one, np.argmax(bits[one], axis=1))
        new_faces += [np.stack([va, m0, vc], 1), np.stack([m0, vb, vc], 1)]
    two = count == 2
    if two.any():  # unsplit edge last: (m0, b, m1), (a, m0, m1), (a, m1, c)
        va, vb, vc, m0, m1, _ = rolled(two, (np.argmin(bits[two], axis=1) + 1) % 3)
        new_faces += [np.stack([m0, vb, m1], 1), np.stack([va, m0, m1], 1),
                      np.stack([va, m1, vc], 1)]
    three = count == 3
    if three.any():
        va, vb, vc, m0, m1, m2 = rolled(three, np.zeros(int(three.sum()), dtype=np.int64))
        new_faces += [np.stack([va, m0, m2], 1), np.stack([m0, vb, m1], 1),
                      np.stack([m2, m1, vc], 1), np.stack([m0, m1, m2], 1)]
    return np.concatenate(new_faces).astype(faces.dtype), out


def refine(data: MeshData, max_edge: float) -> MeshData:
    """``data`` with every edge at most ``max_edge`` long (the same object if none is longer).

    Parameters
    ----------
    data : MeshData
        Not modified.
    max_edge : float
        Longest edge wanted, in model units.
    """
    arrays = {"positions": data.positions, "normals": data.normals}
    if data.uv is not None:
        arrays["uv"] = data.uv
    if data.colors is not None:
        arrays["colors"] = data.colors
    given = getattr(data, "normals_given", None)
    if given is not None:  # a midpoint's normal is the file's when both ends' are
        arrays["normals_given"] = given.astype(np.float32)
    faces = data.faces
    changed = False
    for _ in range(16):
        if 4 * len(faces) > MAX_FACES:
            break
        step = _split_once(faces, arrays, max_edge)
        if step is None:
            break
        faces, arrays = step
        changed = True
    if not changed:
        return data
    given = arrays.get("normals_given")
    return dataclasses.replace(
        data, positions=np.ascontiguousarray(arrays["positions"], np.float32),
        normals=np.ascontiguousarray(arrays["normals"], np.float32),
        faces=np.ascontiguousarray(faces, np.uint32), uv=arrays.get("uv"),
        colors=arrays.get("colors"), topology=None,
        normals_given=None if given is None else given >= 1.0)


__all__ = ["refine"]
