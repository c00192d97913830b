"""Which parts of a frame's line chains are visible, decided as the GL pass does.

The line pass (shaders/lines.frag) keeps a fragment when the line's depth,
pulled ``pull`` model units towards the eye, is no farther than the farthest
surface at the centre-line pixel and one pixel to either side across the
line.  Depth along a segment is linear in screen space, so the same test made
on the CPU every half pixel along each chain, against the same frame's depth
buffer, removes hidden parts in geometry with the PNG's visibility.  Visible
runs then lose the short hooks a contour makes as it turns away before it
disappears (render/chains.py).
"""

from __future__ import annotations

import numpy as np

from tamgen.render.chains import Chains, trim_hooks, true_runs
from tamgen.render.frame_buffers import FrameBuffers

LINE_PULL = 0.01  # as Scene._draw_lines sets u_pull
HOOK_WIDTHS = 3.0  # hooks up to this many line widths long are trimmed


def visible_runs(frame: FrameBuffers, points: np.ndarray, chains: Chains,
                 line_width: float, step: float = 0.5) -> list[np.ndarray]:
    """Visible pieces of ``chains`` as screen polylines (top-down pixels).

    Parameters
    ----------
    frame : FrameBuffers
        The frame's depth and camera.
    points : ndarray (V, 3)
        Model-space vertices the chains index.  Not modified.
    chains : Chains
    line_width : float
        Line width in pixels (hooks are measured in it).
    step : float
        Test spacing along the lines in pixels.

    Returns
    -------
    list of ndarray (n, 2)
        Each a polyline through the chain's own vertices, cut where it is hidden.
    """
    out: list[np.ndarray] = []
    depth = frame.depth
    h, w = depth.shape
    for path in chains.paths:
        xy, z = frame.project(points[path], pull=LINE_PULL)
        if np.isnan(z).any():
            continue  # an end behind the eye: the GL pass drops such lines too
        seg = np.diff(xy, axis=0)
        length = np.hypot(seg[:, 0], seg[:, 1])
        n = np.maximum(np.ceil(length / step).astype(np.int64), 1)
        # Samples: every segment's start and its interior steps, then the last vertex.
        seg_of = np.repeat(np.arange(len(seg)), n)
        first = np.r_[0, np.cumsum(n)[:-1]]
        t = (np.arange(len(seg_of)) - np.repeat(first, n)) / n[seg_of]
        sx = np.r_[xy[seg_of, 0] + t * seg[seg_of, 0], xy[-1, 0]]
        sy = np.r_[xy[seg_of, 1] + t * seg[seg_of, 1], xy[-1, 1]]
        sz = np.r_[z[seg_of] + t * np.diff(z)[seg_of], z[-1]]
        seg_of = np.r_[seg_of, len(seg) - 1]
        safe = np.maximum(length, 1e-9)
        nx, ny = -seg[:, 1] / safe, seg[:, 0] / safe
        farthest = np.zeros(len(sx))
        for k in (-1.0, 0.0, 1.0):
            ix = np.clip(np.floor(sx + k * nx[seg_of]).astype(np.int64), 0, w - 1)
            iy = np.clip(np.floor(sy + k * ny[seg_of]).astype(np.int64), 0, h - 1)
            farthest = np.maximum(farthest, depth[iy, ix])
        on_screen = (sx >= 0) & (sx < w) & (sy >= 0) & (sy < h)
        visible = (sz <= farthest) & on_screen
        is_vertex = np.zeros(len(sx), dtype=bool)
        is_vertex[first] = True
        is_vertex[-1] = True
        samples = np.stack([sx, sy], axis=1)
        for a, b in true_runs(visible).tolist():
            if b - a < 2:
                continue
            keep = is_vertex[a:b].copy()
            keep[0] = keep[-1] = True
            run = samples[a:b][keep]
            run = trim_hooks(run, HOOK_WIDTHS * line_width)
            if _length(run) >= 0.5 * line_width:
                out.append(run)
    return out


def _length(xy: np.ndarray) -> float:
    d = np.diff(xy, axis=0)
    return float(np.hypot(d[:, 0], d[:, 1]).sum())
