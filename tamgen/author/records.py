"""What the author page is sent: a pack as raw texture levels, its figures, a mesh.

A pack travels as one binary body (no PNG or base64 on the way: at 256 px the
page uploads it to WebGL2 in milliseconds): a little-endian ``uint32`` header
length, the header (JSON), then the buffers it lists.  The levels are the
packed-RGB layout the web viewer draws (tones 3k..3k+2 in R, G, B of texture
k), rows bottom first as GL takes them, and the previewer's threshold map
(its 16-bit stroke spans per tone interval, :attr:`tamgen.threshold.ThresholdMap.spans`,
which the page combines with the levels as the previewer does), so the page
draws the pack exactly as ``tamgen export --format web`` would show it.
"""

from __future__ import annotations

import json
import struct
from typing import Any

import numpy as np

from ..pack import Pack, channel_image


def pack_body(pack: Pack, header: dict[str, Any], since: float | None = None) -> bytes:
    """The pack as the page reads it: header length, JSON header, raw level buffers.

    Parameters
    ----------
    pack : Pack
    header : dict
        Extra fields for the header (the pack's id, its command line, ...).
    since : float, optional
        A ``time.perf_counter()`` reading: the header's ``server_seconds`` is the
        time from it to the body being ready.
    """
    import time

    from tamgen.tone_map import measured_tones

    from ..errors import PackError
    from ..threshold import derive_threshold

    buffers: list[bytes] = []
    offset = 0

    def add(data: bytes) -> list[int]:
        # Every buffer starts 4-byte aligned: the page views 16-bit ones in place.
        nonlocal offset
        at = offset
        buffers.append(data + b"\0" * ((-len(data)) % 4))
        offset += len(buffers[-1])
        return [at, len(data)]

    n_textures = (pack.n_tones + 2) // 3
    rgb = [[add(np.ascontiguousarray(channel_image(pack, m, 3 * k, 3)[::-1]).tobytes())
            for m in range(pack.n_levels)] for k in range(n_textures)]
    try:
        tmap = derive_threshold(pack)
    except PackError:
        thresholds = None  # tones that do not nest: blend tone only
    else:
        thresholds = [add(np.ascontiguousarray(spans[:, ::-1]).astype("<u2").tobytes())
                      for spans in tmap.spans]
    head = {**header, "name": pack.name, "tones": pack.n_tones, "sizes": list(pack.sizes),
            "measured": [float(v) for v in measured_tones(pack)],
            "levels": [[float(v) for v in row] for row in pack.measured()],
            "targets": pack.targets, "rgb": rgb, "thresholds": thresholds}
    if since is not None:
        head["server_seconds"] = time.perf_counter() - since
    text = json.dumps(head, separators=(",", ":")).encode("utf-8")
    # The buffers start 4-byte aligned, so the page views them as Uint16Array in place.
    pad = (-(4 + len(text))) % 4
    text += b" " * pad
    return struct.pack("<I", len(text)) + text + b"".join(buffers)


def figures(pack: Pack, tolerance: float = 0.02) -> dict[str, Any]:
    """``inspect``'s figures of a pack, for the page's plot and table, and its warnings.

    The tone of every (tone, level) against its target, the seams and the
    evenness, computed by :mod:`tamgen.quality` itself; nesting across levels
    (a re-bake of every stroke) is left to Save, which runs the whole report.
    """
    from ..quality import (
        EVENNESS_GOAL,
        SEAM_LIMIT,
        SEAM_MIN_SIZE,
        _image_figures,
        tone_nesting_violations,
    )

    rows = [[_image_figures(pack.images[t][m]) for m in range(pack.n_levels)]
            for t in range(pack.n_tones)]
    measured = [[f[0] for f in row] for row in rows]
    targets = pack.targets
    judged = [m for m, s in enumerate(pack.sizes) if s >= SEAM_MIN_SIZE] or [0]
    seams = [[max(row[m][1], row[m][2]) for m in range(pack.n_levels)] for row in rows]
    even = [row[0][3] for row in rows]
    warnings = []
    worst = None
    if targets is not None and len(targets) == pack.n_tones:
        worst = max(abs(measured[t][m] - targets[t])
                    for t in range(pack.n_tones) for m in range(pack.n_levels))
        for t in range(pack.n_tones):
            for m in range(pack.n_levels):
                off = measured[t][m] - targets[t]
                if abs(off) > tolerance:
                    warnings.append(
                        f"tone {t} at {pack.sizes[m]} px is {measured[t][m]:.3f}, target "
                        f"{targets[t]:.3f} ({'darker' if off > 0 else 'lighter'} by "
                        f"{abs(off):.3f} > {tolerance})")
    worst_seam = max(seams[t][m] for t in range(pack.n_tones) for m in judged)
    if worst_seam > SEAM_LIMIT:
        warnings.append(f"a tile does not wrap: seam ratio {worst_seam:.2f} > {SEAM_LIMIT}")
    nesting = sum(map(sum, tone_nesting_violations(pack)))
    if nesting:
        warnings.append(f"{nesting} pixels are lighter in a darker tone (nesting across tones)")
    return {"sizes": list(pack.sizes), "targets": targets, "measured": measured,
            "tolerance": tolerance, "worst_error": worst, "seams": seams,
            "judged_levels": judged, "seam_limit": SEAM_LIMIT, "worst_seam": worst_seam,
            "evenness": even, "evenness_mean": float(np.mean(even)),
            "evenness_goal": EVENNESS_GOAL, "nesting_violations": nesting,
            "warnings": warnings}
