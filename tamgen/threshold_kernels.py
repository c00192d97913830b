"""Compiled loops of threshold-map derivation (:mod:`tamgen.threshold`, :mod:`tamgen.stroke_order`).

Per interval between two tones of a level:

* :func:`interval_labels`: the strokes the darker tone adds, found from the
  images alone (packs without strokes.json): cores grown through the older
  ink they cross, components on the torus, the remaining changed texels
  joined to the nearest stroke through changed texels;
* :func:`attach`: that last step alone, for the texels the strokes of
  strokes.json leave uncovered;
* :func:`texel_spans`: every texel's stroke span, unchanged texels taking
  their neighbour's;
* :func:`order_tone`: the strokes' footprints and the rounds that order them
  (:class:`tamgen.stroke_order.EvenOrder`): the blurred ink is blurred once
  and then grows by each placed stroke's blurred footprint; the round's
  candidates (the best quarter) are the head of one stable sort of the
  waiting strokes' scores; "no better candidate within reach" is a stamp on
  the cells around each candidate's footprint.

Compiled for fixed signatures on first use and cached under
``$XDG_CACHE_HOME/tamgen/kernels`` (:mod:`tamgen.jit`).  Determinism: no
``fastmath``, every loop in a fixed order, ties broken by index, so the same
images give the same bits.
"""

from __future__ import annotations

import sys

import numpy as np

from . import jit

# -- helpers (compiled once, called by the kernels) -------------------------------


def _dark(value):
    """Darkness of a uint8 texel in float32, as numpy computes ``1 - v / 255`` in float32."""
    return np.float32(1.0) - np.float32(value) / np.float32(255.0)


def _find(parent, i):
    """Root of ``i`` (path halving)."""
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


def _union(parent, a, b):
    """Join the sets of ``a`` and ``b``; the root stays the smallest index of the set."""
    ra = _find(parent, a)
    rb = _find(parent, b)
    if ra < rb:
        parent[rb] = ra
    elif rb < ra:
        parent[ra] = rb


def _wrap(i, size):
    """``i % size`` for ``-size <= i < 2 size``, without a division."""
    if i < 0:
        return i + size
    if i >= size:
        return i - size
    return i


def _is(kind, r, c, lo, hi):
    return lo <= kind[r, c] <= hi


def _torus_components(kind, lo, hi, labels, offset):
    """8-connected components, on a torus, of the texels with ``lo <= kind <= hi``.

    Writes ``offset + k`` into ``labels`` at every texel of component ``k``
    (1-based), components numbered in raster order of their first texel, and
    returns their count.  One raster scan gives provisional labels from the
    texels above and to the left (the usual decision tree: the texel above
    touches the three others), unions join the labels that meet, then the
    texels across the wrap; a last scan numbers the components.
    """
    size = kind.shape[0]
    parent = np.empty(size * size + 1, np.int64)
    fresh = 0
    for r in range(size):
        for c in range(size):
            if not _is(kind, r, c, lo, hi):
                continue
            up = r > 0
            if up and _is(kind, r - 1, c, lo, hi):
                label = labels[r - 1, c]
            else:
                west = c > 0 and _is(kind, r, c - 1, lo, hi)
                north_west = up and c > 0 and _is(kind, r - 1, c - 1, lo, hi)
                if up and c + 1 < size and _is(kind, r - 1, c + 1, lo, hi):
                    label = labels[r - 1, c + 1]
                    if west:
                        _union(parent, label, labels[r, c - 1])
                    elif north_west:
                        _union(parent, label, labels[r - 1, c - 1])
                elif north_west:
                    label = labels[r - 1, c - 1]
                elif west:
                    label = labels[r, c - 1]
                else:
                    fresh += 1
                    parent[fresh] = fresh
                    label = fresh
            labels[r, c] = label
    # Across the wrap: the first row with the last, the first column with the last.
    last = size - 1
    for i in range(size):
        for d in range(-1, 2):
            j = _wrap(i + d, size)
            if _is(kind, 0, i, lo, hi) and _is(kind, last, j, lo, hi):
                _union(parent, labels[0, i], labels[last, j])
            if _is(kind, i, 0, lo, hi) and _is(kind, j, last, lo, hi):
                _union(parent, labels[i, 0], labels[j, last])
    number = np.zeros(fresh + 1, np.int64)
    count = 0
    for r in range(size):
        for c in range(size):
            if _is(kind, r, c, lo, hi):
                root = _find(parent, labels[r, c])
                if number[root] == 0:
                    count += 1
                    number[root] = count
                labels[r, c] = offset + number[root]
    return count


def _blur_wrap(src, grid, weights, tmp, out):
    """Separable wrap-around correlation of the (grid, grid) ``src`` with ``weights``.

    Along columns, then along rows; each output a sum over ``weights`` in order.
    The wrap is resolved once per row (and through a padded copy of each row),
    not per term, and the inner loops run along a row, so they vectorise.
    """
    taps = len(weights)
    radius = (taps - 1) // 2
    for r in range(grid):
        row = r * grid
        for c in range(grid):
            tmp[row + c] = 0.0
        for j in range(taps):
            other = ((r + j - radius) % grid) * grid
            wj = weights[j]
            for c in range(grid):
                tmp[row + c] += wj * src[other + c]
    padded = np.empty(grid + 2 * radius)
    for r in range(grid):
        row = r * grid
        for k in range(grid + 2 * radius):
            padded[k] = tmp[row + (k - radius) % grid]
        for c in range(grid):
            out[row + c] = 0.0
        for j in range(taps):
            wj = weights[j]
            for c in range(grid):
                out[row + c] += wj * padded[c + j]


# -- kernels -----------------------------------------------------------------------


# What a texel is to the strokes of one interval (_interval_labels).
_UNCHANGED = 0  # the same in both tones, paper or ink
_OLDER = 1      # unchanged ink of the lighter tone, which a new stroke may cross
_CHANGED = 2    # darker in the darker tone, but mostly the lighter tone's ink (an
                # overlap) or too faint to be a stroke's core (an edge, a tail)
_GROWN = 4      # older ink a core grew into
_CORE = 5       # darker by at least core_share of its darkness and by core_min
_GROWING = 6    # older ink a core grows into during the current step


def _attach_impl(labels, changed, n):
    """Label every changed texel; returns the new stroke count.

    A changed texel without a label takes the label of the labelled texel that
    reaches it first through changed texels (8-connected, on the torus;
    breadth first from the labelled texels in raster order, neighbours in a
    fixed order), so a stroke's faint edge and tapered tail turn on with it.
    Changed texels no label reaches become strokes of their own: their
    8-connected components, numbered after the ``n`` strokes.
    """
    size = labels.shape[0]
    texels = size * size
    flat = labels.reshape(texels)
    queue = np.empty(texels, np.int64)
    tail = 0
    for p in range(texels):
        if flat[p] > 0:
            queue[tail] = p
            tail += 1
    head = 0
    while head < tail:
        p = queue[head]
        head += 1
        r, c = p // size, p % size
        for dr in range(-1, 2):
            rr = _wrap(r + dr, size)
            for dc in range(-1, 2):
                cc = _wrap(c + dc, size)
                if changed[rr, cc] and labels[rr, cc] == 0:
                    labels[rr, cc] = flat[p]
                    queue[tail] = rr * size + cc
                    tail += 1
    kind = np.zeros((size, size), np.uint8)
    strays = 0
    for r in range(size):
        for c in range(size):
            if changed[r, c] and labels[r, c] == 0:
                kind[r, c] = 1
                strays += 1
    if strays:
        n += _torus_components(kind, 1, 1, labels, n)
    return n


def _interval_labels(prev, cur, faint, core_share, core_min, reach):
    """The strokes the darker tone ``cur`` adds to ``prev``, from the images alone.

    Cores (texels darker by at least ``core_share`` of their darkness in
    ``cur`` and by ``core_min``) grow ``reach`` texels through the lighter
    tone's unchanged ink, so pieces of one stroke cut by an older stroke they
    cross stay one; their components on the torus are the strokes.  The other
    changed texels (edges, tails, overlaps on older ink) join the nearest
    stroke through changed texels (:func:`_attach`).
    Returns (labels 1..n, 0 on unchanged texels; n).
    """
    size = prev.shape[0]
    kind = np.zeros((size, size), np.uint8)
    changed = np.zeros((size, size), np.bool_)
    for r in range(size):
        for c in range(size):
            before = _dark(prev[r, c])
            after = _dark(cur[r, c])
            if cur[r, c] < prev[r, c]:
                changed[r, c] = True
                gain = after - before
                if gain >= core_share * after and gain >= core_min:
                    kind[r, c] = _CORE
                else:
                    kind[r, c] = _CHANGED
            elif before > faint:
                kind[r, c] = _OLDER
    for _ in range(reach):
        for r in range(size):
            for c in range(size):
                if kind[r, c] == _GROWN or kind[r, c] == _CORE:
                    for dr in range(-1, 2):
                        rr = _wrap(r + dr, size)
                        for dc in range(-1, 2):
                            cc = _wrap(c + dc, size)
                            if kind[rr, cc] == _OLDER:
                                kind[rr, cc] = _GROWING
        for r in range(size):
            for c in range(size):
                if kind[r, c] == _GROWING:
                    kind[r, c] = _GROWN
    labels = np.zeros((size, size), np.int64)
    n = _torus_components(kind, _GROWN, _CORE, labels, 0)
    for r in range(size):
        for c in range(size):
            if kind[r, c] == _GROWN:
                labels[r, c] = 0
    n = _attach_impl(labels, changed, n)
    return labels, n


def _attach(labels, changed, n):
    """:func:`_attach_impl` as a kernel of its own (for strokes found from strokes.json)."""
    return _attach_impl(labels, changed, n)


def _stamp_label(labels, best, flat, cover, k):
    """Label ``k`` wherever the stamp covers a texel more than every stroke before it."""
    for i in range(len(flat)):
        p = flat[i]
        if cover[i] > best[p]:
            best[p] = cover[i]
            labels[p] = k


def _texel_spans(labels, gain, start, end):
    """Every texel's (start, end): its stroke's, or for an unchanged texel the span of
    the 8-neighbour (on the torus) that changes most (ties: the first in raster order
    of the offsets), or (0, 0) where none changes."""
    size = labels.shape[0]
    out = np.zeros((size, size, 2), np.uint16)
    for r in range(size):
        for c in range(size):
            k = labels[r, c]
            if k == 0:
                best = -1.0
                for dr in range(-1, 2):
                    rr = _wrap(r + dr, size)
                    for dc in range(-1, 2):
                        cc = _wrap(c + dc, size)
                        j = labels[rr, cc]
                        if j > 0 and gain[rr, cc] > best:
                            best = gain[rr, cc]
                            k = j
            if k > 0:
                out[r, c, 0] = start[k]
                out[r, c, 1] = end[k]
    return out


def _order_tone(labels, n, cell, ink, covered, grid, weights, reach, share):
    """Order of one tone's strokes ``1..n`` (``position / n``; index 0 unused).

    ``covered`` (per cell, the ink of earlier tones) is what the strokes are
    placed around; this tone's ink is added to it in place.  Per round: score
    every waiting stroke by the mean blurred ink (older ink and the strokes
    placed so far) under it, and place at once every stroke among the best
    ``share`` with no better one within ``reach`` cells of its footprint.
    """
    texels = labels.shape[0] * labels.shape[1]
    cells = grid * grid
    flat = labels.reshape(texels)
    older = covered.copy()
    # Texels grouped by stroke, raster order within a stroke (a counting sort).
    start = np.zeros(n + 1, np.int64)
    for p in range(texels):
        if flat[p] > 0:
            covered[cell[p]] += ink[p]
            start[flat[p]] += 1
    order = np.zeros(n + 1)
    if n == 0:
        return order
    for s in range(n):
        start[s + 1] += start[s]
    member = np.empty(start[n], np.int64)
    fill = start[:n].copy()
    for p in range(texels):
        k = flat[p]
        if k > 0:
            member[fill[k - 1]] = p
            fill[k - 1] += 1
    # Footprints: per stroke, its cells (ascending) and its ink in each.
    sums = np.zeros(cells)
    touched = np.zeros(cells, np.bool_)
    foot_start = np.zeros(n + 1, np.int64)
    foot_cell = np.empty(start[n], np.int64)
    foot_ink = np.empty(start[n])
    total = np.empty(n)
    m = 0
    for s in range(n):
        first = m
        for i in range(start[s], start[s + 1]):
            c = cell[member[i]]
            if not touched[c]:
                touched[c] = True
                foot_cell[m] = c
                m += 1
            sums[c] += ink[member[i]]
        # Ascending cells; a footprint is a few dozen cells: an insertion sort.
        for j in range(first + 1, m):
            c = foot_cell[j]
            q = j - 1
            while q >= first and foot_cell[q] > c:
                foot_cell[q + 1] = foot_cell[q]
                q -= 1
            foot_cell[q + 1] = c
        whole = 0.0
        for j in range(first, m):
            c = foot_cell[j]
            foot_ink[j] = sums[c]
            whole += sums[c]
            sums[c] = 0.0
            touched[c] = False
        total[s] = whole if whole > 0.0 else 1.0
        foot_start[s + 1] = m
    # Rounds.  The blurred ink starts as the blur of the older ink; each stroke
    # placed adds its own blurred footprint (a few dozen cells), far cheaper
    # than blurring the whole grid again every round.
    taps = len(weights)
    radius = (taps - 1) // 2
    wrapped = np.empty(grid + 2 * radius, np.int64)  # wrapped[k + radius] = k mod grid
    for k in range(grid + 2 * radius):
        wrapped[k] = (k - radius) % grid
    near = np.empty(2 * reach + 1, np.int64)
    blurred = np.empty(cells)
    _blur_wrap(older, grid, weights, np.empty(cells), blurred)
    position = np.zeros(n)
    waiting = np.ones(n, np.bool_)
    ids = np.empty(n, np.int64)
    score = np.empty(n)
    # claimed[c] == round: a better candidate of this round lies within reach of c.
    claimed = np.full(cells, -1, np.int64)
    placed = 0
    rounds = 0
    while placed < n:
        w = 0
        for s in range(n):
            if waiting[s]:
                acc = 0.0
                for j in range(foot_start[s], foot_start[s + 1]):
                    acc += foot_ink[j] * blurred[foot_cell[j]]
                ids[w] = s
                score[w] = acc / total[s]
                w += 1
        # Only the best `limit` waiting strokes can go, and only they can stop one
        # another: the first `limit` in (score, stroke number) order.
        limit = min(max(1, int(share * (n - placed))), w)
        by_score = np.argsort(score[:w], kind="mergesort")[:limit]
        # Best first, a stroke goes when no better candidate lies within reach of it.
        chosen = 0
        for i in range(limit):
            s = ids[by_score[i]]
            free = True
            for j in range(foot_start[s], foot_start[s + 1]):
                if claimed[foot_cell[j]] == rounds:
                    free = False
                    break
            for j in range(foot_start[s], foot_start[s + 1]):
                row, col = foot_cell[j] // grid, foot_cell[j] % grid
                for d in range(2 * reach + 1):
                    near[d] = wrapped[col + radius - reach + d]
                for dr in range(-reach, reach + 1):
                    base = wrapped[row + radius + dr] * grid
                    for d in range(2 * reach + 1):
                        claimed[base + near[d]] = rounds
            if free:
                position[s] = (placed + chosen) / n
                chosen += 1
                waiting[s] = False
                for j in range(foot_start[s], foot_start[s + 1]):
                    row, col = foot_cell[j] // grid, foot_cell[j] % grid
                    value = foot_ink[j]
                    for a in range(taps):
                        base = wrapped[row + a] * grid
                        weight = value * weights[a]
                        for b in range(taps):
                            blurred[base + wrapped[col + b]] += weight * weights[b]
        placed += chosen
        rounds += 1
    order[1:] = position
    return order


# -- compilation -------------------------------------------------------------------

_I1 = "int64[::1]"
_I2 = "int64[:, ::1]"
_F1 = "float64[::1]"
_B2 = "boolean[:, ::1]"
_U2 = "uint8[:, ::1]"
_SIGNATURES = {
    "_interval_labels": f"Tuple(({_I2}, int64))({_U2}, {_U2}, float32, float32, float32, int64)",
    "_attach": f"int64({_I2}, {_B2}, int64)",
    "_stamp_label": f"void({_I1}, {_F1}, {_I1}, {_F1}, int64)",
    "_texel_spans": f"uint16[:, :, ::1]({_I2}, float64[:, ::1], uint16[::1], uint16[::1])",
    "_order_tone": f"{_F1}({_I2}, int64, {_I1}, {_F1}, {_F1}, int64, {_F1}, int64, float64)",
}
# Small helpers inlined into their callers; the larger ones compiled once and linked.
_INLINE = ("_dark", "_wrap", "_is", "_find", "_union")
_SHARED = ("_torus_components", "_blur_wrap", "_attach_impl")
_PYTHON = {name: globals()[name] for name in (*_SIGNATURES, *_INLINE, *_SHARED)}

jit.compile_kernels(sys.modules[__name__], (__file__, jit.__file__),
                    {name.lstrip("_"): (_PYTHON[name], signature)
                     for name, signature in _SIGNATURES.items()},
                    inline={name: _PYTHON[name] for name in _INLINE},
                    shared={name: _PYTHON[name] for name in _SHARED},
                    label="the threshold-map derivation")
