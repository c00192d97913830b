"""Welding: vertices that coincide become one, so split corners share their connectivity.

Meshes from files often duplicate a corner for every face or UV seam that
meets there; the edge table (silhouettes, creases) and the shading normals'
topology both need the welded points.
"""

from __future__ import annotations

import numpy as np


def weld(positions: np.ndarray, tolerance: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """Merge vertices closer than ``tolerance`` (on a grid); return (points, index map)."""
    q = np.round(np.asarray(positions, dtype=np.float64) / tolerance).astype(np.int64)
    q -= q.min(axis=0)
    span = q.max(axis=0) + 1
    if np.prod(span.astype(np.float64)) < 2.0 ** 62:
        # One int64 key per vertex: a 1-D unique is far faster than unique(axis=0).
        key = (q[:, 0] * span[1] + q[:, 1]) * span[2] + q[:, 2]
        _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    else:
        _, first, inverse = np.unique(q, axis=0, return_index=True, return_inverse=True)
    return np.asarray(positions, dtype=np.float32)[first], inverse.ravel()
