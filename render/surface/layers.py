"""Which of a face's lapped patch layers can show, and the frayed borders between them.

Every face carries three patch layers (render/surface/lapped.py) with per-corner
distances beyond the nearest patch, and the sketch shader shows, at each
pixel, the layer with the least interpolated distance, handing over to the
next across a ramp of at most ``BORDER_SOFT`` in distance (about 1.5 px;
shaders/surface_sampling.glsl).

:func:`fray` adds a smooth per-patch noise to those distances before they are
drawn, at the scale of a face or two: the Dijkstra distances along a regular
grid of faces (the goblet's) put borders on long straight runs of faces,
which read as seams; frayed, a border wanders like the edge of a splotch.  It
is evaluated once, on the CPU, at the corners, so the shader pays nothing.

:func:`visible_layers` then finds, exactly, the layers that can show on each
face: one can only if somewhere on the face its distance is less than half
a handover (``LAYER_MARGIN``) beyond every other layer's.  The distances are
linear on a face, so the least of the largest difference is found at a corner
or where two differences cross on an edge.  Each face's layers are ordered
so those come first, and the scene draws the faces grouped by that count
with the program compiled for it: a face inside one patch costs one fetch
and no choice at all, and a layer the test drops has no weight anywhere on
its face, so dropping it changes no pixel.
"""

from __future__ import annotations

import numpy as np

FRAY_AMPLITUDE = 0.03    # model units (the mesh fills the unit sphere), about 10 px at zoom 1
FRAY_WAVELENGTH = 0.2    # model units: a border bends every face or two of a refined mesh
_FRAY_WAVES = 4
_FRAY_SEED = 7
# Widest handover between two layers, in distance (model units): about 1.5 px
# at zoom 1, narrower (harder) when zoomed out far.
BORDER_SOFT = 0.006
# A layer this much further than another everywhere on a face has no weight on it.
LAYER_MARGIN = 0.5 * BORDER_SOFT + 1e-6
_ABSENT = 1e3          # distance given to a layer that repeats another's patch


def fray(distance: np.ndarray, patch: np.ndarray, corners: np.ndarray,
         amplitude: float = FRAY_AMPLITUDE, wavelength: float = FRAY_WAVELENGTH
         ) -> np.ndarray:
    """The distances with a smooth noise of each layer's patch added (a new array).

    Parameters
    ----------
    distance : ndarray (F, 3, L)
        Per corner and layer, the distance beyond the nearest patch; not modified.
    patch : ndarray int (F, L)
        Each layer's patch.
    corners : ndarray (F, 3, 3)
        The corners' positions: a patch's noise is a function of the position,
        so every face sharing a corner gives the patch the same distance there.
    amplitude, wavelength : float
        Model units.

    Returns
    -------
    ndarray float64 (F, 3, L)
    """
    n_patch = int(patch.max()) + 1 if patch.size else 0
    waves, phases = _fray_waves(n_patch, wavelength)
    p = np.asarray(corners, dtype=np.float64)                           # (F, 3, 3)
    out = np.array(distance, dtype=np.float64)                          # a copy
    for layer in range(patch.shape[1]):
        out[:, :, layer] += amplitude * _fray_noise(p, patch[:, layer], waves, phases)
    return out


def fray_unknowns(unknown_key: np.ndarray, positions: np.ndarray, n_patch: int,
                  amplitude: float = FRAY_AMPLITUDE, wavelength: float = FRAY_WAVELENGTH
                  ) -> np.ndarray:
    """:func:`fray`'s shift (float32 (U,)) of every patch at every vertex it covers.

    ``unknown_key`` is ``patch * V + vertex`` (see :class:`render.lapped.LappedCoordinates`),
    ``positions`` the V vertices, ``n_patch`` the map's patch count (the noise of a
    patch depends on it).  Added to a corner's distance, it is what :func:`fray` gives
    there, to float32's precision.
    """
    key = np.asarray(unknown_key, np.int64)
    n_vert = len(positions)
    waves, phases = _fray_waves(int(n_patch), wavelength)
    p = np.asarray(positions, np.float64)[key % n_vert][:, None, :]     # (U, 1, 3)
    noise = _fray_noise(p, key // n_vert, waves, phases)[:, 0]
    return (amplitude * noise).astype(np.float32)


def _fray_waves(n_patch: int, wavelength: float) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(_FRAY_SEED)
    waves = rng.normal(size=(n_patch, _FRAY_WAVES, 3))
    waves *= (2.0 * np.pi / wavelength) / np.linalg.norm(waves, axis=2, keepdims=True)
    phases = rng.uniform(0.0, 2.0 * np.pi, size=(n_patch, _FRAY_WAVES))
    return waves, phases


def _fray_noise(p: np.ndarray, patch: np.ndarray, waves: np.ndarray, phases: np.ndarray
                ) -> np.ndarray:
    """The clipped noise (N, C) of patch ``patch`` (N,) at the points ``p`` (N, C, 3).

    The three coordinates' products summed by hand: an einsum over (F, 3, L, K, 3)
    took 6 of a 1M-face mesh's 10 s here."""
    w = waves[patch]                                                    # (N, K, 3)
    arg = phases[patch][:, None, :] + p[:, :, 0, None] * w[:, None, :, 0]
    arg += p[:, :, 1, None] * w[:, None, :, 1]
    arg += p[:, :, 2, None] * w[:, None, :, 2]                          # (N, C, K)
    noise = np.sin(arg).sum(axis=-1) / np.sqrt(0.5 * _FRAY_WAVES)      # about unit spread
    return np.clip(noise, -2.0, 2.0)


def _least_excess(d: np.ndarray, k: int, others: list[int]) -> np.ndarray:
    """Per face, the minimum over the triangle of ``max_j (d_k - d_j)`` (F,).

    ``d`` is (F, 3 corners, L) and linear over each face, so the maximum of
    the differences is convex and piecewise linear: its minimum lies at a
    corner or where two of the differences are equal on an edge.
    """
    g = np.stack([d[:, :, k] - d[:, :, j] for j in others], axis=-1)   # (F, 3, J)
    candidates = [g[:, c].max(axis=-1) for c in range(3)]
    if len(others) == 2:
        for a, b in ((0, 1), (1, 2), (2, 0)):
            ea = g[:, a, 0] - g[:, a, 1]
            eb = g[:, b, 0] - g[:, b, 1]
            den = ea - eb
            safe = np.where(den != 0.0, den, 1.0)
            t = np.where(den != 0.0, ea / safe, -1.0)
            inside = (t > 0.0) & (t < 1.0)
            t = np.clip(t, 0.0, 1.0)[:, None]
            crossing = ((1.0 - t) * g[:, a] + t * g[:, b]).max(axis=-1)
            candidates.append(np.where(inside, crossing, np.inf))
    return np.min(np.stack(candidates, axis=-1), axis=-1)


def visible_layers(distance: np.ndarray, patch: np.ndarray,
                   margin: float = LAYER_MARGIN) -> tuple[np.ndarray, np.ndarray]:
    """Each face's layers reordered so those that can show come first, and their count.

    Parameters
    ----------
    distance : ndarray (F, 3, L)
        Per corner and layer, the distance beyond the corner's nearest patch
        (:attr:`tamgen.render.surface.SurfaceMap.distance`); not modified.
    patch : ndarray (F, L)
        Each layer's patch; a layer repeating an earlier layer's patch is
        unused (it never shows).
    margin : float
        A layer further than this beyond another layer at every point of a
        face cannot show on it (model units).

    Returns
    -------
    order : ndarray int64 (F, L)
        ``order[f]`` lists face ``f``'s layers, those that can show first (by
        patch number), then the others.
    count : ndarray int64 (F,)
        How many can show, 1..L.
    """
    d = np.asarray(distance, dtype=np.float64)
    patch = np.asarray(patch)
    n_face, n_layers = patch.shape
    unused = np.zeros((n_face, n_layers), dtype=bool)
    for k in range(1, n_layers):
        unused[:, k] = (patch[:, :k] == patch[:, k:k + 1]).any(axis=1)
    d = np.where(unused[:, None, :], _ABSENT, d)
    can_show = np.zeros((n_face, n_layers), dtype=bool)
    can_show[:, 0] = n_layers == 1
    for k in range(n_layers if n_layers > 1 else 0):
        others = [j for j in range(n_layers) if j != k]
        can_show[:, k] = _least_excess(d, k, others) < margin
    can_show &= ~unused
    # Some layer always shows: the nearest at the face's centre if the test
    # found none (it cannot, barring NaNs; kept so a face is never blank).
    none = ~can_show.any(axis=1)
    if none.any():
        nearest = d[none].mean(axis=1).argmin(axis=1)
        can_show[np.flatnonzero(none), nearest] = True
    # Shown layers first, by patch: neighbouring faces showing the same patches then
    # list them alike, so their shared corners can share one vertex (render/surface/mapping.py).
    key = np.where(can_show, patch.astype(np.int64), np.iinfo(np.int64).max)
    order = np.lexsort((np.arange(n_layers)[None, :].repeat(n_face, 0), key), axis=1)
    return order, can_show.sum(axis=1)


__all__ = ["BORDER_SOFT", "FRAY_AMPLITUDE", "FRAY_WAVELENGTH", "LAYER_MARGIN", "fray",
           "fray_unknowns", "visible_layers"]
