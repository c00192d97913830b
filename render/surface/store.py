"""A surface map's cache entry, kept compact: values per patch and vertex, not per face corner.

A map's arrays are per face, corner and layer (:class:`render.surface.SurfaceMap`:
texture coordinates, distances), but every value belongs to one patch at one
vertex: each face corner repeats its vertex's.  So the entry holds each
(patch, vertex) once, the fit's unknowns, and per face only the patches of its
layers and which of them can show; the corner arrays are gathered back from
the unknowns when the entry is read (a million faces: 0.3 s, the unknowns found
by a compiled lookup).  A corner value that is not its unknown's (a face beside a crease gives its
crease corners its own corners' distances, :func:`render.lapped._crease_layers`)
is kept as an exception; a layer repeating another's patch shows nothing and
holds the distance cap.

Bytes per face, for F faces, V ~ F / 2 welded vertices and U ~ 0.65 F unknowns:
layer patches 6 (int16; 12 past 32767 patches), shown layers 1, unknowns
U / F x 20 (key 8, (u, v) 8, distance 4), the field V / F x 16, the weld
V / F x 4: about 30 (a million-face torus: 29 MB; the goblet, whose patches
overlap more, 1.1 unknowns per face: 42), against about 130 for the corner
arrays (a 1.3M-face mesh's entry was 168 MB).  The fraying is recomputed from
the vertices' positions.  A refined mesh (render/mesh/refine.py) is kept too.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .layers import fray_unknowns

FORMAT = "compact-1"
# Corner keys from which the compiled lookup is worth loading the kernels for (a
# 100k-face mesh's 900k); below, numpy's binary search of the sorted table.
_COMPILED_LOOKUP_KEYS = 900_000
_KEPT = ("directions", "reliability", "estimated")


def pack(full: dict[str, np.ndarray], faces: np.ndarray, unknown_key: np.ndarray,
         unknown_uv: np.ndarray, unknown_distance: np.ndarray, cap: float,
         weld_inverse: np.ndarray, positions: np.ndarray
         ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """The cache entry of a computed map (without its shown layers: :func:`set_layers`),
    and the arrays :func:`unpack` gives back from it (so a first use and a cache hit
    draw the same bits).

    Parameters
    ----------
    full : dict
        ``uv`` (F, 3, L, 2), ``distance`` (F, 3, L), ``patch`` (F, L), the per-vertex
        ``directions`` and ``reliability``, ``estimated`` and any ``mesh_*`` arrays of
        a refined mesh; not modified.
    faces : ndarray (F, 3)
        The map's mesh's faces.
    unknown_key, unknown_uv, unknown_distance : ndarray (U,), (U, 2), (U,)
        The fit's unknowns (see :class:`render.lapped.LappedCoordinates`).
    cap : float
        The distance a layer repeating another's patch holds.
    weld_inverse : ndarray (V_mesh,)
        The welded vertex of every vertex of the map's mesh.
    positions : ndarray (V_welded, 3)
        The welded vertices' positions (the fraying is a function of them).

    Raises
    ------
    ValueError
        If the texture coordinates are not one per patch and vertex.
    """
    patch = full["patch"]
    n_patch = int(patch.max()) + 1 if patch.size else 0
    small = np.int16 if n_patch < np.iinfo(np.int16).max else np.int32
    entry = {k: v for k, v in full.items() if k.startswith("mesh_") or k in _KEPT}
    entry.update({
        "format": np.array(FORMAT),
        "patch": patch.astype(small),
        "weld_inverse": np.asarray(weld_inverse).astype(np.int32),
        "n_welded": np.array(len(positions), np.int64),
        "cap": np.array(cap, np.float32),
        "unknown_key": np.asarray(unknown_key, np.int64),
        "unknown_uv": np.asarray(unknown_uv, np.float32),
        "unknown_distance": np.asarray(unknown_distance, np.float32),
    })
    rebuilt = _gather(entry, faces, positions)
    if not np.array_equal(rebuilt["uv"], full["uv"]):
        raise ValueError("surface map: texture coordinates are not per patch and vertex")
    want = np.asarray(full["distance"], np.float32).reshape(-1)
    fix = np.flatnonzero(rebuilt["distance"].reshape(-1) != want)
    entry["distance_fix_at"] = fix.astype(np.int64)
    entry["distance_fix"] = want[fix]
    return entry, _finish(entry, rebuilt)


def set_layers(entry: dict[str, np.ndarray], order: np.ndarray, count: np.ndarray) -> None:
    """Store the layers that can show on each face (:func:`render.surface.layers.visible_layers`):
    2 bits per order slot and the count in the top bits of one byte per face."""
    code = np.asarray(count).astype(np.uint8) << 6
    for k in range(order.shape[1]):
        code |= (np.asarray(order[:, k]).astype(np.uint8) & 3) << (2 * k)
    entry["layers"] = code


def unpack(entry: dict[str, np.ndarray], faces: np.ndarray, positions: np.ndarray
           ) -> dict[str, np.ndarray]:
    """A cache entry's arrays for the map's mesh (``faces``, ``positions``): the corner
    arrays ``uv``, ``distance``, ``drawn`` (with the fraying), ``patch``, and ``order``
    and ``count`` when the entry has them, with the per-vertex arrays as stored.

    Raises
    ------
    ValueError, KeyError
        For an entry that does not fit ``faces`` (a corrupt or foreign one).
    """
    welded = np.zeros((int(entry["n_welded"]), 3))
    welded[entry["weld_inverse"]] = positions
    return _finish(entry, _gather(entry, faces, welded))


def _finish(entry: dict[str, np.ndarray], out: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The gathered corner arrays with the exceptions, the fraying and the shown layers."""
    flat = out["distance"].reshape(-1)
    flat[entry["distance_fix_at"]] = entry["distance_fix"]
    out["drawn"] = out["distance"] + out.pop("noise")
    if "layers" in entry:
        code = entry["layers"]
        n_layers = out["patch"].shape[1]
        out["order"] = np.stack([(code >> (2 * k)) & 3 for k in range(n_layers)],
                                axis=1).astype(np.int64)
        out["count"] = (code >> 6).astype(np.int64)
    out.update({k: v for k, v in entry.items() if k.startswith("mesh_") or k in _KEPT})
    return out


def _gather(entry: dict[str, Any], faces: np.ndarray, welded_positions: np.ndarray
            ) -> dict[str, np.ndarray]:
    """Every face corner's values from its (patch, welded vertex) unknown; the fraying
    is computed from the welded vertices' positions (a function of them)."""
    patch = entry["patch"].astype(np.int64)
    welded = entry["weld_inverse"].astype(np.int64)[np.asarray(faces, np.int64)]   # (F, 3)
    keys = (patch[:, None, :] * int(entry["n_welded"]) + welded[:, :, None]).reshape(-1)
    table = entry["unknown_key"]
    if len(table) == 0:
        raise ValueError("surface cache entry: no unknowns")
    if len(keys) >= _COMPILED_LOOKUP_KEYS:
        from .kernels import lookup_keys

        at, missing = lookup_keys(table, keys)
    else:
        at = np.minimum(np.searchsorted(table, keys), len(table) - 1)
        missing = int(np.count_nonzero(table[at] != keys))
    if missing:
        raise ValueError("surface cache entry: a face corner has no unknown")
    at = at.reshape(len(patch), 3, patch.shape[1])
    distance = entry["unknown_distance"][at]
    # A layer repeating an earlier layer's patch shows nothing: it holds the cap.
    for k in range(1, patch.shape[1]):
        dup = (patch[:, :k] == patch[:, k:k + 1]).any(axis=1)
        distance[dup, :, k] = entry["cap"]
    n_patch = int(patch.max()) + 1 if patch.size else 0
    noise = fray_unknowns(table, welded_positions, n_patch)
    return {"uv": entry["unknown_uv"][at], "distance": distance,
            "noise": noise[at], "patch": patch.astype(np.int32)}


__all__ = ["FORMAT", "pack", "set_layers", "unpack"]
