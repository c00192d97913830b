"""The order in which a threshold map's strokes appear between two tones.

Every prefix of the order is a tone the renderer shows on a flat face, so it
must be spread evenly over the tile, not clumped.
"""

from __future__ import annotations

import numpy as np
import pytest

import tamgen
from tamgen import threshold
from tamgen.bundled import resolve_pack
from tamgen.stroke_order import EvenOrder

DARKNESSES = np.linspace(0.12, 0.78, 23)


def _unevenness(tmap: threshold.ThresholdMap) -> float:
    """Mean spread of the finest level after a 10-texel blur, over many darknesses."""
    from scipy import ndimage

    h, ink = tmap.levels[0], tmap.ink[0]
    return float(np.mean([ndimage.gaussian_filter(threshold.render_level(h, ink, d), 10,
                                                  mode="wrap").std() for d in DARKNESSES]))


class _RandomOrder(EvenOrder):
    """The same strokes in a seeded random order: what an order that ignores space gives."""

    def tone(self, labels, n):
        super().tone(labels, n)  # keeps the coverage bookkeeping
        order = np.zeros(n + 1)
        order[1:] = np.random.default_rng(n).permutation(n) / max(n, 1)
        return order


@pytest.mark.parametrize("name", ["pencil", "ink"])
def test_strokes_between_tones_fill_the_gaps_evenly(name, monkeypatch):
    pack = tamgen.load_pack(resolve_pack(name))
    even = _unevenness(threshold.derive_threshold(pack))
    monkeypatch.setattr(threshold, "EvenOrder", _RandomOrder)
    shuffled = _unevenness(threshold.derive_threshold(pack))
    # Measured: pencil 0.027 against 0.038 shuffled, ink 0.023 against 0.033.
    assert even <= 0.8 * shuffled, (even, shuffled)


def test_the_order_is_a_deterministic_permutation_filling_around_older_ink():
    size = 64
    labels = np.zeros((size, size), dtype=np.int64)
    # Eight short horizontal strokes, two of them beside an older stroke.
    rows = [4, 12, 20, 28, 36, 44, 52, 60]
    for k, r in enumerate(rows, start=1):
        labels[r, 8:56] = k
    older = np.zeros((size, size), dtype=bool)
    older[2:7, 8:56] = True  # thick old ink around the stroke on row 4
    ink = np.where((labels > 0) | older, 0.9, 0.0)
    first = EvenOrder(ink)
    first.tone(np.where(older, 1, 0), 1)
    order = first.tone(labels, len(rows))
    again = EvenOrder(ink)
    again.tone(np.where(older, 1, 0), 1)
    assert np.array_equal(order, again.tone(labels, len(rows)))
    positions = np.sort(order[1:])
    assert np.allclose(positions, np.arange(len(rows)) / len(rows))
    # The stroke lying in the old ink comes last, its two neighbours just before it,
    # and the first lies clear of the blur's reach (4 texels here) of it.
    by_order = [rows[k] for k in np.argsort(order[1:])]
    assert by_order[-1] == 4 and set(by_order[-3:-1]) == {12, 60}
    assert min(abs(by_order[0] - 4), 64 - abs(by_order[0] - 4)) >= 16
