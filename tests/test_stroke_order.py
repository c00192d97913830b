"""The order in which a threshold map's strokes appear between two tones.

Every prefix of the order is a tone the renderer shows on a flat face, so it
must be spread evenly over the tile, not clumped.
"""

from __future__ import annotations

import hashlib
import itertools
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

# Tone indices between the pack's tones (a quarter, a half, three quarters of the way).
TONES = [t + f for t in range(5) for f in (0.25, 0.5, 0.75)]


def _unevenness(tmap: threshold.ThresholdMap) -> float:
    """Mean spread of the finest level after a 10-texel blur, between the tones."""
    from scipy import ndimage

    layers = tmap.layers(0)
    return float(np.mean([ndimage.gaussian_filter(threshold.render_level(layers, tone), 10,
                                                  mode="wrap").std() for tone in TONES]))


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
    for level in tmap.spans:
        digest.update(level.tobytes())
    return digest.hexdigest()


_DERIVE = """
import hashlib, sys
import tamgen
from tamgen.bundled import resolve_pack
from tamgen.threshold import derive_threshold
tmap = derive_threshold(tamgen.bake(tamgen.load_pack(resolve_pack("pencil")), size=512))
digest = hashlib.sha256()
for level in tmap.spans:
    digest.update(level.tobytes())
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
    """EvenOrder, noting how many strokes each interval has."""

    counts: ClassVar[list[int]] = []

    def tone(self, labels, n):
        _CountingOrder.counts.append(n)
        return super().tone(labels, n)


def test_strokes_found_in_the_images_stay_whole_across_the_wrap_and_older_ink(monkeypatch):
    """A pack without strokes.json: each new stroke turns on as one piece, and
    parallel strokes whose faint edges touch stay two."""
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
            _paint(tones[t], rows, edges, 0.15)  # anti-aliased edges, faint
        new = np.zeros((size, size), dtype=bool)
        new[np.ix_(rows, cores + edges)] = True
        truth[new & (tones[0] == 255)] = k
    tones[2] = np.minimum(tones[2], tones[0])
    tones[1] = np.minimum(tones[1], tones[0])
    monkeypatch.setattr(threshold, "EvenOrder", _CountingOrder)
    monkeypatch.setattr(_CountingOrder, "counts", [])
    spans, counts, from_strokes = threshold.derive_level(tones)
    assert counts == [1, len(strokes), 0] and not any(from_strokes)
    assert _CountingOrder.counts == [1, len(strokes)]
    # Interval 1 (tone 0 to tone 1): every stroke, edges and the part across the
    # older stroke included, has one span; the spans tile the interval.
    seen = []
    for k in range(1, len(strokes) + 1):
        mine = spans[1][truth == k]
        assert (mine == mine[0]).all(), list(strokes)[k - 1]
        seen.append(tuple(int(v) for v in mine[0]))
    crossing = spans[1][np.ix_(range(30, 32), [10])]
    assert (crossing == np.array(seen[0])).all()
    seen.sort()
    assert seen[0][0] == 0 and seen[-1][1] == threshold.UNORM16
    assert all(a[1] == b[0] for a, b in itertools.pairwise(seen))


def test_strokes_of_a_generated_pack_come_from_its_strokes_json():
    # Crossing and touching strokes of one tone stay apart: one span per stroke of
    # strokes.json that the tone adds at the level.
    for name in ("pencil", "ink"):
        pack = tamgen.load_pack(resolve_pack(name))
        tmap = threshold.derive_threshold(pack)
        assert tmap.source == "strokes"
        for m in (0, 2):
            drawn = [sum(1 for s in pack.strokes if s["tone"] == k and s["level"] >= m)
                     for k in range(pack.n_tones)]
            assert tmap.strokes[m] == drawn, (name, m)


def test_a_pack_whose_images_left_its_strokes_behind_is_read_from_the_images():
    pack = tamgen.load_pack(resolve_pack("ink"))
    images = [list(levels) for levels in pack.images]
    for t in range(3, pack.n_tones):  # a hand-drawn blot from tone 3 on, in no stroke
        images[t][0] = images[t][0].copy()
        images[t][0][100:140, 100:140] = 0
    edited = tamgen.Pack(images=images, manifest=dict(pack.manifest), strokes=pack.strokes)
    tmap = threshold.derive_threshold(edited)
    assert tmap.source == "mixed"
    layers = tmap.layers(0)
    for t in range(pack.n_tones):  # every tone still drawn exactly
        drawn = threshold.render_level(layers, float(t))
        assert np.abs(drawn - images[t][0] / 255.0).max() < 1e-6, t
