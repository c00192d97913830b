"""The order in which a threshold map's strokes appear between two tones.

Every prefix of the order is a tone the renderer shows on a flat face, so it
must be spread evenly over the tile, not clumped.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from typing import ClassVar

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


def _digest(tmap: threshold.ThresholdMap) -> str:
    digest = hashlib.sha256()
    for level, ink in zip(tmap.levels, tmap.ink):
        digest.update(level.tobytes())
        digest.update(ink.tobytes())
    return digest.hexdigest()


_DERIVE = """
import hashlib, sys
import tamgen
from tamgen.bundled import resolve_pack
from tamgen.threshold import derive_threshold
tmap = derive_threshold(tamgen.bake(tamgen.load_pack(resolve_pack("pencil")), size=512))
digest = hashlib.sha256()
for level, ink in zip(tmap.levels, tmap.ink):
    digest.update(level.tobytes())
    digest.update(ink.tobytes())
print(digest.hexdigest())
"""


def test_the_threshold_map_has_the_same_bytes_in_another_process():
    # 512 px: the stroke order's full 128-cell grid and thousands of strokes per tone.
    pack = tamgen.bake(tamgen.load_pack(resolve_pack("pencil")), size=512)
    here = _digest(threshold.derive_threshold(pack))
    assert _digest(threshold.derive_threshold(pack)) == here
    other = subprocess.run([sys.executable, "-c", _DERIVE], capture_output=True, text=True,
                           check=True, env=os.environ.copy())
    assert other.stdout.strip() == here


def _paint(img: np.ndarray, rows, cols, darkness: float) -> None:
    img[np.ix_(rows, cols)] = np.minimum(img[np.ix_(rows, cols)], round(255 * (1 - darkness)))


class _CountingOrder(EvenOrder):
    """EvenOrder, noting how many strokes each tone has."""

    counts: ClassVar[list[int]] = []

    def tone(self, labels, n):
        _CountingOrder.counts.append(n)
        return super().tone(labels, n)


def test_strokes_stay_whole_across_the_wrap_and_older_ink_and_parallel_strokes_stay_two(
        monkeypatch):
    """Each new stroke of a tone turns on as one piece, in one run of thresholds."""
    size = 64
    tones = np.full((3, size, size), 255, dtype=np.uint8)
    _paint(tones[0], range(30, 32), range(size), 1.0)  # an older stroke across the tile
    strokes = {
        "crosses the older stroke": (range(5, 56), [10], [9, 11]),
        "crosses the wrap": ([50], [*range(56, 64), *range(0, 5)], []),
        # Their faint edges touch (columns 42 and 43); their cores lie apart.
        "parallel, left": (range(5, 20), [40], [41, 42]),
        "parallel, right": (range(5, 20), [45], [43, 44]),
    }
    truth = np.zeros((size, size), dtype=np.int64)
    for k, (rows, cores, edges) in enumerate(strokes.values(), start=1):
        for t in (1, 2):
            _paint(tones[t], rows, cores, 1.0)
            # Anti-aliased edges: a third of their final darkness in tone 1.
            _paint(tones[t], rows, edges, 0.3 if t == 1 else 0.9)
        new = np.zeros((size, size), dtype=bool)
        new[np.ix_(rows, cores + edges)] = True
        truth[new & (tones[0] == 255)] = k
    tones[2] = np.minimum(tones[2], tones[0])
    tones[1] = np.minimum(tones[1], tones[0])
    monkeypatch.setattr(threshold, "EvenOrder", _CountingOrder)
    monkeypatch.setattr(_CountingOrder, "counts", [])
    thresholds, _ = threshold.derive_level(tones)
    assert _CountingOrder.counts == [1, len(strokes), 0]
    # In threshold order, the new texels go stroke by stroke: three changes of stroke.
    new = truth > 0
    by_threshold = truth[new][np.argsort(thresholds[new], kind="stable")]
    assert np.count_nonzero(np.diff(by_threshold)) == len(strokes) - 1, by_threshold
    # Within a stroke the core (darker) comes before its edge.
    for k in range(1, len(strokes) + 1):
        mine = truth == k
        order = np.argsort(thresholds[mine], kind="stable")
        dark = 255 - tones[2][mine][order].astype(int)
        assert np.all(np.diff(dark) <= 0), k
