"""Compiled per-frame line work: chaining, sampling, cutting, cleaning, GL packing.

:mod:`tamgen.render.lines.chains` states what a frame's lines are in numpy: readable, but a
few hundred small array calls per frame (several milliseconds on the goblet,
more than llvmpipe needs to draw the lines).  These numba kernels do the same
work in four calls with the same arithmetic in the same order (numpy's
pairwise sums included), so they give the very runs the numpy functions give
(tests/test_render_chains.py checks it bit for bit on several models).  The
one change of method: neighbour queries use a uniform grid of the resampled
points instead of a k-d tree (same points found: a k-d tree's ball query is
also ``distance <= radius``).

Data travel flat: all runs' points in one ``(n, 4)`` array, run ``k`` being
``points[start[k]:start[k + 1]]``.

Compiled once per source version and cached under XDG (:mod:`tamgen.jit`).
Determinism: no ``fastmath`` and every loop in a fixed order.

Why one file of some 800 lines: the four kernels share the compiled helpers
at the top (numba inlines a helper into each kernel that calls it, so the
helpers must be importable by every kernel's module), and they are compiled,
cached and versioned as one unit, keyed by this file's text (one first-run
compile and one notice for the line pass).  Split, each part would carry or
import the same helpers and the line pass would compile in several pieces.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from tamgen import jit

# -- helpers (compiled once, called by the kernels) -------------------------------


def _block_sum(a, lo, n):
    """numpy's pairwise summation of ``a[lo:lo + n]`` for ``n <= 128`` (one block)."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[lo + i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    full = n - n % 8
    while i < full:
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


def _pairwise_sum(a, lo, n):
    """``a[lo:lo + n].sum()`` exactly as numpy adds it (blocks of 128, halved at multiples of 8)."""
    if n <= 128:
        return _block_sum(a, lo, n)
    # numpy recurses; inlined helpers cannot, so walk the same tree with a stack.
    s_lo = np.empty(64, np.int64)
    s_n = np.empty(64, np.int64)
    s_state = np.empty(64, np.int64)
    values = np.empty(64)
    sp = 0
    vp = 0
    s_lo[0] = lo
    s_n[0] = n
    s_state[0] = 0
    while sp >= 0:
        m = s_n[sp]
        if m <= 128:
            values[vp] = _block_sum(a, s_lo[sp], m)
            vp += 1
            sp -= 1
            continue
        half = m // 2
        half -= half % 8
        state = s_state[sp]
        s_state[sp] = state + 1
        if state == 0:
            s_lo[sp + 1] = s_lo[sp]
            s_n[sp + 1] = half
            s_state[sp + 1] = 0
            sp += 1
        elif state == 1:
            s_lo[sp + 1] = s_lo[sp] + half
            s_n[sp + 1] = m - half
            s_state[sp + 1] = 0
            sp += 1
        else:
            values[vp - 2] = values[vp - 2] + values[vp - 1]
            vp -= 1
            sp -= 1
    return values[0]


def _polyline_length(points, lo, hi, scratch):
    """:attr:`.chains.Run.length` of ``points[lo:hi]``: numpy's sum of the segments."""
    n = hi - lo - 1
    for i in range(n):
        scratch[i] = math.hypot(points[lo + i + 1, 0] - points[lo + i, 0],
                                points[lo + i + 1, 1] - points[lo + i, 1])
    return _pairwise_sum(scratch, 0, n)


def _resample(points, start, sel, step):
    """:func:`.chains.resample_runs` of the runs ``sel``: (xy, owner slot, arc, first).

    The arc lengths come, as there, from one running sum over all the runs
    concatenated.
    """
    q = len(sel)
    total_pts = 0
    for s in range(q):
        total_pts += start[sel[s] + 1] - start[sel[s]]
    pts = np.empty((total_pts, 2))
    pstart = np.empty(q + 1, np.int64)
    pstart[0] = 0
    for s in range(q):
        k = sel[s]
        base = pstart[s]
        for i in range(start[k + 1] - start[k]):
            pts[base + i, 0] = points[start[k] + i, 0]
            pts[base + i, 1] = points[start[k] + i, 1]
        pstart[s + 1] = base + start[k + 1] - start[k]
    n_seg = max(total_pts - 1, 0)
    seg_len = np.zeros(n_seg)
    for s in range(q):
        for i in range(pstart[s], pstart[s + 1] - 1):
            seg_len[i] = math.hypot(pts[i + 1, 0] - pts[i, 0], pts[i + 1, 1] - pts[i, 1])
    cum = np.empty(total_pts)
    cum[0] = 0.0
    for i in range(n_seg):
        cum[i + 1] = cum[i] + seg_len[i]
    count = np.empty(q, np.int64)
    first = np.empty(q + 1, np.int64)
    first[0] = 0
    for s in range(q):
        total = cum[pstart[s + 1] - 1] - cum[pstart[s]]
        c = np.int64(math.floor(total / step)) + 1
        if total - (c - 1) * step > 1e-9:
            c += 1
        count[s] = c
        first[s + 1] = first[s] + c
    n = first[q]
    xy = np.empty((n, 2))
    owner = np.empty(n, np.int64)
    arc = np.empty(n)
    for s in range(q):
        lo_pt = pstart[s]
        hi_pt = pstart[s + 1] - 2
        base = cum[lo_pt]
        total = cum[pstart[s + 1] - 1] - base
        at = lo_pt
        for j in range(count[s]):
            i = first[s] + j
            a = min(j * step, total)
            if j == count[s] - 1:
                a = total
            where = base + a
            # The last point at or before ``where`` (searchsorted, walked: where only grows).
            while at + 1 < total_pts and cum[at + 1] <= where:
                at += 1
            seg = min(max(at, lo_pt), max(hi_pt, lo_pt))
            length = seg_len[min(seg, n_seg - 1)] if n_seg > 0 else 0.0
            t = min(max((where - cum[seg]) / max(length, 1e-12), 0.0), 1.0)
            nxt = min(seg + 1, total_pts - 1)
            xy[i, 0] = pts[seg, 0] + t * (pts[nxt, 0] - pts[seg, 0])
            xy[i, 1] = pts[seg, 1] + t * (pts[nxt, 1] - pts[seg, 1])
            owner[i] = s
            arc[i] = a
    return xy, owner, arc, first


def _hash(cx, cy, mask):
    return ((cx * 73856093) ^ (cy * 19349663)) & mask


def _grid(xy, cell):
    """Points bucketed by grid cell in a hash table (linear probing).

    Returns (cell x, cell y, filled, slot start, point order, mask): the points in
    slot ``h``'s cell are ``order[start[h]:start[h + 1]]``.
    """
    n = len(xy)
    size = 16
    while size < 2 * n:
        size *= 2
    mask = size - 1
    cell_x = np.zeros(size, np.int64)
    cell_y = np.zeros(size, np.int64)
    filled = np.zeros(size, np.bool_)
    count = np.zeros(size + 1, np.int64)
    slot = np.empty(n, np.int64)
    for i in range(n):
        cx = np.int64(math.floor(xy[i, 0] / cell))
        cy = np.int64(math.floor(xy[i, 1] / cell))
        h = _hash(cx, cy, mask)
        while filled[h] and (cell_x[h] != cx or cell_y[h] != cy):
            h = (h + 1) & mask
        filled[h] = True
        cell_x[h] = cx
        cell_y[h] = cy
        count[h + 1] += 1
        slot[i] = h
    for h in range(size):
        count[h + 1] += count[h]
    order = np.empty(n, np.int64)
    fill = count[:size].copy()
    for i in range(n):
        order[fill[slot[i]]] = i
        fill[slot[i]] += 1
    return cell_x, cell_y, filled, count, order, mask


def _touches(px, py, radius, k, own_arc, gap, gxy, gowner, garc, grid, cell):
    """Another grid run than ``k``, or a part of ``k`` farther than ``gap`` along it,
    passes within ``radius`` (at most ``cell``) of (px, py)."""
    cell_x, cell_y, filled, start, order, mask = grid
    cx = np.int64(math.floor(px / cell))
    cy = np.int64(math.floor(py / cell))
    r2 = radius * radius
    for dx in range(-1, 2):
        for dy in range(-1, 2):
            h = _hash(cx + dx, cy + dy, mask)
            while filled[h] and (cell_x[h] != cx + dx or cell_y[h] != cy + dy):
                h = (h + 1) & mask
            if not filled[h]:
                continue
            for j in range(start[h], start[h + 1]):
                p = order[j]
                ex = px - gxy[p, 0]
                ey = py - gxy[p, 1]
                if ex * ex + ey * ey <= r2:
                    if gowner[p] != k or abs(garc[p] - own_arc) > gap:
                        return True
    return False


def _point_at(points, lo, hi, s, col, cum):
    """Column ``col`` of the point at arc length ``s`` along ``points[lo:hi]`` (``cum``: its
    running arc lengths), as :func:`.chains._cut` interpolates it."""
    n = hi - lo
    # searchsorted(cum[:n], s, side="right") - 1, by bisection.
    a, b = 0, n
    while a < b:
        mid = (a + b) // 2
        if cum[mid] <= s:
            a = mid + 1
        else:
            b = mid
    i = min(max(a - 1, 0), n - 2)
    t = (s - cum[i]) / max(cum[i + 1] - cum[i], 1e-12)
    return points[lo + i, col] + t * (points[lo + i + 1, col] - points[lo + i, col])


def _running_arc(points, lo, hi, cum):
    """``cum[:hi - lo]``: arc length at every point of ``points[lo:hi]`` (a running sum)."""
    cum[0] = 0.0
    for i in range(hi - lo - 1):
        cum[i + 1] = cum[i] + math.hypot(points[lo + i + 1, 0] - points[lo + i, 0],
                                         points[lo + i + 1, 1] - points[lo + i, 1])


# -- kernels -------------------------------------------------------------------


def _chain_samples(edges, set_start, window, step):
    """Chains of every line set and their visibility test samples.

    :func:`.chains.chain_edges` on each set ``edges[set_start[s]:set_start[s + 1]]``
    (vertex indices into ``window``, numbered in the order of the mesh's own), chains
    through a vertex with a NaN window row dropped, then the samples of
    :func:`.chains.visible_runs` along the rest.

    Returns
    -------
    samples : (m, 4) window x, y, z, w of every sample
    normals : (m, 2) the line's unit normal at each sample
    probe : float32 (m, 5) samples x, y, z and normals, for the GPU probe
    is_vertex : bool (m,) the sample is a chain vertex
    chain_start : (c + 1,) chain ``i``'s samples are ``chain_start[i]:chain_start[i + 1]``
    chain_closed : bool (c,)
    chain_set : (c,) the line set of each chain
    """
    n_edges = len(edges)
    n_verts = len(window)
    n_sets = len(set_start) - 1
    deg = np.zeros(n_verts, np.int64)
    vstart = np.zeros(n_verts + 1, np.int64)
    cursor = np.zeros(n_verts, np.int64)
    adj_edge = np.empty(2 * n_edges, np.int64)
    adj_other = np.empty(2 * n_edges, np.int64)
    used = np.zeros(n_edges, np.bool_)
    path = np.empty(2 * n_edges + 2, np.int64)
    paths = np.empty(2 * n_edges + 2, np.int64)  # every chain's vertices, one after another
    path_start = np.zeros(n_edges + 1, np.int64)
    path_closed = np.zeros(n_edges, np.bool_)
    path_set = np.zeros(n_edges, np.int64)
    n_paths = 0
    verts = np.empty(n_verts, np.int64)
    for s in range(n_sets):
        lo, hi = set_start[s], set_start[s + 1]
        for i in range(lo, hi):
            deg[edges[i, 0]] += 1
            deg[edges[i, 1]] += 1
        n_touched = 0  # the set's vertices, lowest first
        for v in range(n_verts):
            if deg[v] > 0:
                verts[n_touched] = v
                n_touched += 1
        # Adjacency slots of each vertex, in the order of its half-edges (edge, then side).
        at = 0
        for j in range(n_touched):
            v = verts[j]
            vstart[v] = at
            cursor[v] = at
            at += deg[v]
        for i in range(lo, hi):
            for side in range(2):
                v = edges[i, side]
                adj_edge[cursor[v]] = i
                adj_other[cursor[v]] = edges[i, 1 - side]
                cursor[v] += 1
        # Open chains from every end or junction, lowest vertex first; then loops.
        for phase in range(2):
            for item in range(n_touched if phase == 0 else hi - lo):
                if phase == 0:
                    v = verts[item]
                    if deg[v] == 2:
                        continue
                    k_lo, k_hi = vstart[v], vstart[v] + deg[v]
                else:
                    edge = lo + item
                    if used[edge - lo]:
                        continue
                    v = edges[edge, 0]
                    k_lo = vstart[v] if adj_edge[vstart[v]] == edge else vstart[v] + 1
                    k_hi = k_lo + 1
                for k0 in range(k_lo, k_hi):
                    if used[adj_edge[k0] - lo]:
                        continue
                    # Walk the chain leaving v through slot k0.
                    length = 1
                    path[0] = v
                    k = k0
                    while True:
                        edge = adj_edge[k]
                        used[edge - lo] = True
                        w = adj_other[k]
                        path[length] = w
                        length += 1
                        if deg[w] != 2:
                            break
                        a = vstart[w]
                        k = a + 1 if adj_edge[a] == edge else a
                        if used[adj_edge[k] - lo]:
                            break  # back at the start of a loop
                    base = path_start[n_paths]
                    for j in range(length):
                        paths[base + j] = path[j]
                    path_start[n_paths + 1] = base + length
                    path_closed[n_paths] = phase == 1 and path[0] == path[length - 1]
                    path_set[n_paths] = s
                    n_paths += 1
        for j in range(n_touched):
            deg[verts[j]] = 0
        for i in range(hi - lo):
            used[i] = False
    # Chains through a vertex behind the eye are dropped; count the samples of the rest.
    keep = np.zeros(n_paths, np.bool_)
    n_samples = 0
    n_kept = 0
    for c in range(n_paths):
        ok = True
        for j in range(path_start[c], path_start[c + 1]):
            v = paths[j]
            for col in range(4):
                if math.isnan(window[v, col]):
                    ok = False
        keep[c] = ok
        if not ok:
            continue
        n_kept += 1
        for j in range(path_start[c], path_start[c + 1] - 1):
            a, b = paths[j], paths[j + 1]
            length = math.hypot(window[b, 0] - window[a, 0], window[b, 1] - window[a, 1])
            n_samples += max(np.int64(math.ceil(length / step)), 1)
        n_samples += 1
    samples = np.empty((n_samples, 4))
    normals = np.empty((n_samples, 2))
    probe = np.empty((n_samples, 5), np.float32)
    is_vertex = np.zeros(n_samples, np.bool_)
    chain_start = np.empty(n_kept + 1, np.int64)
    chain_closed = np.empty(n_kept, np.bool_)
    chain_set = np.empty(n_kept, np.int64)
    chain_start[0] = 0
    m = 0
    kept = 0
    for c in range(n_paths):
        if not keep[c]:
            continue
        nx, ny = 0.0, 0.0
        for j in range(path_start[c], path_start[c + 1] - 1):
            a, b = paths[j], paths[j + 1]
            d0 = window[b, 0] - window[a, 0]
            d1 = window[b, 1] - window[a, 1]
            d2 = window[b, 2] - window[a, 2]
            length = math.hypot(d0, d1)
            n = max(np.int64(math.ceil(length / step)), 1)
            norm = max(length, 1e-9)
            nx, ny = -d1 / norm, d0 / norm
            w0, w1 = window[a, 3], window[b, 3]
            for i in range(n):
                t = i / n
                samples[m, 0] = window[a, 0] + t * d0
                samples[m, 1] = window[a, 1] + t * d1
                samples[m, 2] = window[a, 2] + t * d2
                # Perspective: 1/w is what is linear on screen.
                samples[m, 3] = 1.0 / (1.0 / w0 + t * (1.0 / w1 - 1.0 / w0))
                normals[m, 0] = nx
                normals[m, 1] = ny
                is_vertex[m] = i == 0
                m += 1
        last = paths[path_start[c + 1] - 1]
        for col in range(4):
            samples[m, col] = window[last, col]
        normals[m, 0] = nx
        normals[m, 1] = ny
        is_vertex[m] = True
        m += 1
        chain_start[kept + 1] = m
        chain_closed[kept] = path_closed[c]
        chain_set[kept] = path_set[c]
        kept += 1
    for i in range(n_samples):
        for col in range(3):
            probe[i, col] = samples[i, col]
        probe[i, 3] = normals[i, 0]
        probe[i, 4] = normals[i, 1]
    return samples, normals, probe, is_vertex, chain_start, chain_closed, chain_set


def _emit_run(samples, is_vertex, index, n_index, is_closed, c, points, start, closed, chain,
              n_runs, n_pts):
    """Append the run through the chain vertices among ``samples[index[:n_index]]`` (its two
    ends kept), as :func:`.chains._run` makes it; returns the new point count."""
    for j in range(n_index):
        q = index[j]
        if is_vertex[q] or j == 0 or j == n_index - 1:
            for col in range(4):
                points[n_pts, col] = samples[q, col]
            n_pts += 1
    closed[n_runs] = is_closed
    chain[n_runs] = c
    start[n_runs + 1] = n_pts
    return n_pts


def _visible_runs(samples, is_vertex, chain_start, chain_closed, visible):
    """:func:`.chains.visible_runs`'s runs from the samples' visibility.

    Returns
    -------
    points : (n, 4)
    start : (r + 1,)
    closed : bool (r,)
    chain : (r,) the chain each run lies on
    """
    n_chains = len(chain_start) - 1
    m = len(samples)
    points = np.empty((m, 4))
    start = np.empty(m + 1, np.int64)
    closed = np.empty(m, np.bool_)
    chain = np.empty(m, np.int64)
    span_a = np.empty(m, np.int64)
    span_b = np.empty(m, np.int64)
    index = np.empty(m, np.int64)
    start[0] = 0
    n_runs = 0
    n_pts = 0
    for c in range(n_chains):
        lo, hi = chain_start[c], chain_start[c + 1]
        n_spans = 0
        i = lo
        while i < hi:
            if visible[i]:
                j = i
                while j + 1 < hi and visible[j + 1]:
                    j += 1
                span_a[n_spans] = i
                span_b[n_spans] = j + 1
                n_spans += 1
                i = j + 1
            else:
                i += 1
        first_span, last_span = 0, n_spans
        if chain_closed[c] and n_spans > 1 and span_a[0] == lo and span_b[n_spans - 1] == hi:
            # A loop's seam is not a visibility change: join its first and last runs.
            n_index = 0
            for j in range(span_a[n_spans - 1], span_b[n_spans - 1]):
                index[n_index] = j
                n_index += 1
            for j in range(span_a[0] + 1, span_b[0]):
                index[n_index] = j
                n_index += 1
            first_span, last_span = 1, n_spans - 1
            if n_index >= 2:
                n_pts = _emit_run(samples, is_vertex, index, n_index, False, c, points, start,
                                  closed, chain, n_runs, n_pts)
                n_runs += 1
        whole = (chain_closed[c] and last_span - first_span == 1
                 and span_a[first_span] == lo and span_b[first_span] == hi)
        for sp in range(first_span, last_span):
            if span_b[sp] - span_a[sp] < 2:
                continue
            n_index = 0
            for j in range(span_a[sp], span_b[sp]):
                index[n_index] = j
                n_index += 1
            n_pts = _emit_run(samples, is_vertex, index, n_index, whole, c, points, start,
                              closed, chain, n_runs, n_pts)
            n_runs += 1
    return (points[:n_pts].copy(), start[:n_runs + 1].copy(), closed[:n_runs].copy(),
            chain[:n_runs].copy())


def _clean(points, start, closed, lw, line_width, spur_cos, spur_widths, tail_widths,
           joint_widths, min_run_widths):
    """:func:`.chains.clean_runs_keep_slots` then :func:`.chains.cap_joints`.

    ``lw`` is the clamped width the cleaning thresholds use, ``line_width`` the one
    the caps extend by.  Returns (points, start, closed, alive): one slot per input
    run, ``alive`` False where a run was dropped.
    """
    n_runs = len(start) - 1
    longest = 1
    for k in range(n_runs):
        longest = max(longest, start[k + 1] - start[k])
    scratch = np.empty(longest + 4)  # a trimmed run has up to two points more
    cos_turn = np.empty(max(longest, 2))
    # 1. Zigzag spurs, run by run (_remove_spurs, only on runs that have one).
    work = np.empty((len(points), 4))
    wstart = np.empty(n_runs + 1, np.int64)
    wstart[0] = 0
    seg_len = np.empty(max(longest, 2))
    unit = np.empty((max(longest, 2), 2))
    tips = np.empty(max(longest, 2), np.int64)
    taken = np.zeros(max(longest, 2), np.bool_)
    drop = np.zeros(max(longest, 2), np.bool_)
    buf = np.empty((max(longest, 2), 4))
    for k in range(n_runs):
        lo, hi = start[k], start[k + 1]
        n = hi - lo
        for i in range(n):
            for col in range(4):
                buf[i, col] = points[lo + i, col]
        while n > 2:
            for i in range(n - 1):
                d0 = buf[i + 1, 0] - buf[i, 0]
                d1 = buf[i + 1, 1] - buf[i, 1]
                seg_len[i] = math.hypot(d0, d1)
                norm = max(seg_len[i], 1e-12)
                unit[i, 0] = d0 / norm
                unit[i, 1] = d1 / norm
            n_tips = 0
            for i in range(n - 2):
                cos_turn[i] = unit[i, 0] * unit[i + 1, 0] + unit[i, 1] * unit[i + 1, 1]
                short = min(seg_len[i], seg_len[i + 1]) < spur_widths * lw
                if cos_turn[i] < spur_cos and short:
                    tips[n_tips] = i + 1
                    n_tips += 1
            if n_tips == 0:
                break
            # Drop non-adjacent tips this round (the worst first), then look again.
            # A stable insertion sort of the tips by their turn's cosine (few tips).
            for j in range(1, n_tips):
                tip = tips[j]
                q = j - 1
                while q >= 0 and cos_turn[tips[q] - 1] > cos_turn[tip - 1]:
                    tips[q + 1] = tips[q]
                    q -= 1
                tips[q + 1] = tip
            for j in range(n_tips):
                i = tips[j]
                if not taken[i - 1] and not taken[i + 1]:
                    taken[i] = True
                    drop[i] = True
            kept = 0
            for i in range(n):
                if not drop[i]:
                    for col in range(4):
                        buf[kept, col] = buf[i, col]
                    kept += 1
            for i in range(n):
                taken[i] = False
                drop[i] = False
            n = kept
        base = wstart[k]
        for i in range(n):
            for col in range(4):
                work[base + i, col] = buf[i, col]
        wstart[k + 1] = base + n
    # 2. Tails past T-junctions (_trim_tails).
    joint = joint_widths * lw
    tail = tail_widths * lw
    lengths = np.empty(n_runs)
    for k in range(n_runs):
        lengths[k] = _polyline_length(work, wstart[k], wstart[k + 1], scratch)
    alive = np.ones(n_runs, np.bool_)
    # Trimmed runs' bounds (lo, hi arc lengths); -1: untouched.
    cut_lo = np.empty(n_runs)
    cut_hi = np.empty(n_runs)
    all_runs = np.empty(n_runs, np.int64)
    for k in range(n_runs):
        cut_lo[k] = -1.0
        cut_hi[k] = -1.0
        all_runs[k] = k
    xy, owner, arc, first = _resample(work, wstart, all_runs, 0.5)
    n_solid = 0
    for k in range(n_runs):
        if lengths[k] >= tail:
            n_solid += 1
    if n_solid > 0:
        in_grid = np.empty(len(xy), np.int64)
        n_in = 0
        for i in range(len(xy)):
            if lengths[owner[i]] >= tail:
                in_grid[n_in] = i
                n_in += 1
        gxy = np.empty((n_in, 2))
        gowner = np.empty(n_in, np.int64)
        garc = np.empty(n_in)
        for j in range(n_in):
            gxy[j, 0] = xy[in_grid[j], 0]
            gxy[j, 1] = xy[in_grid[j], 1]
            gowner[j] = owner[in_grid[j]]
            garc[j] = arc[in_grid[j]]
        grid = _grid(gxy, joint)
        marks = np.empty((2 * n_runs, 2))
        n_marks = 0
        for k in range(n_runs):
            if not (lengths[k] >= tail) or closed[k]:
                continue
            for end in range(2):
                e = first[k] if end == 0 else first[k + 1] - 1
                ex, ey = xy[e, 0], xy[e, 1]
                end_arc = 0.0 if end == 0 else lengths[k]
                if _touches(ex, ey, joint, k, end_arc, 3 * joint, gxy, gowner, garc, grid,
                            joint):
                    continue
                # A free end: the farthest contact within a tail of it is the cut.
                best = -1.0
                best_arc = 0.0
                total = lengths[k]
                reach = min(tail, 0.5 * total)
                for i in range(first[k], first[k + 1]):
                    from_end = arc[i] if end == 0 else total - arc[i]
                    if not (from_end > joint and from_end <= reach):
                        continue
                    if not math.hypot(xy[i, 0] - ex, xy[i, 1] - ey) <= tail:
                        continue
                    if from_end > best and _touches(xy[i, 0], xy[i, 1], 0.5 * joint, k, arc[i],
                                                    2 * tail, gxy, gowner, garc, grid, joint):
                        best = from_end
                        best_arc = arc[i]
                if best < 0.0:
                    continue
                if cut_lo[k] < 0.0:
                    cut_lo[k] = 0.0
                    cut_hi[k] = lengths[k]
                if end == 0:
                    cut_lo[k] = best_arc
                else:
                    cut_hi[k] = best_arc
                _running_arc(work, wstart[k], wstart[k + 1], scratch)
                marks[n_marks, 0] = _point_at(work, wstart[k], wstart[k + 1], best_arc, 0,
                                              scratch)
                marks[n_marks, 1] = _point_at(work, wstart[k], wstart[k + 1], best_arc, 1,
                                              scratch)
                n_marks += 1
        # Specks shorter than a tail near a cut go with the tail.
        if n_marks > 0:
            for k in range(n_runs):
                if lengths[k] >= tail or closed[k]:
                    continue
                nearest = np.inf
                for i in range(first[k], first[k + 1]):
                    for j in range(n_marks):
                        dx = xy[i, 0] - marks[j, 0]
                        dy = xy[i, 1] - marks[j, 1]
                        nearest = min(nearest, math.sqrt(dx * dx + dy * dy))
                if nearest <= tail:
                    alive[k] = False
    # The trimmed runs (_cut), and the specks dropped (clean_runs_keep_slots).
    out_closed = closed.copy()
    capacity = 0
    for k in range(n_runs):
        capacity += wstart[k + 1] - wstart[k] + 2
    trimmed = np.empty((capacity, 4))
    tstart = np.empty(n_runs + 1, np.int64)
    tstart[0] = 0
    for k in range(n_runs):
        lo, hi = wstart[k], wstart[k + 1]
        base = tstart[k]
        n = 0
        if cut_lo[k] >= 0.0 and alive[k]:
            out_closed[k] = False
            _running_arc(work, lo, hi, scratch)
            a, b = cut_lo[k], cut_hi[k]
            for col in range(4):
                trimmed[base, col] = _point_at(work, lo, hi, a, col, scratch)
            n = 1
            for i in range(hi - lo):
                if scratch[i] > a and scratch[i] < b:
                    for col in range(4):
                        trimmed[base + n, col] = work[lo + i, col]
                    n += 1
            for col in range(4):
                trimmed[base + n, col] = _point_at(work, lo, hi, b, col, scratch)
            n += 1
        elif alive[k]:
            for i in range(hi - lo):
                for col in range(4):
                    trimmed[base + i, col] = work[lo + i, col]
            n = hi - lo
        tstart[k + 1] = base + n
        if alive[k]:
            alive[k] = n >= 2 and _polyline_length(trimmed, base, base + n,
                                                   scratch) >= min_run_widths * lw
    # 3. Caps: ends that meet another line reach half a width further (cap_joints).
    n_live = 0
    for k in range(n_runs):
        if alive[k]:
            n_live += 1
    if n_live >= 2:
        live = np.empty(n_live, np.int64)
        j = 0
        for k in range(n_runs):
            if alive[k]:
                live[j] = k
                j += 1
        cxy, cowner, carc, _ = _resample(trimmed, tstart, live, 0.5)
        reach = 0.5 * line_width + 0.5
        grid = _grid(cxy, reach)
        for slot in range(n_live):
            k = live[slot]
            if out_closed[k]:
                continue
            lo, hi = tstart[k], tstart[k + 1]
            for end in range(2):
                e = lo if end == 0 else hi - 1
                inner = lo + 1 if end == 0 else hi - 2
                if _touches(trimmed[e, 0], trimmed[e, 1], reach, slot, 0.0, np.inf, cxy, cowner,
                            carc, grid, reach):
                    d0 = trimmed[e, 0] - trimmed[inner, 0]
                    d1 = trimmed[e, 1] - trimmed[inner, 1]
                    norm = math.hypot(d0, d1)
                    if norm > 1e-9:
                        trimmed[e, 0] += d0 / norm * 0.5 * line_width
                        trimmed[e, 1] += d1 / norm * 0.5 * line_width
    return trimmed[:tstart[n_runs]].copy(), tstart, out_closed, alive


def _gl_instances(points, start, closed, alive, height):
    """:func:`.chains.gl_instances` of the live runs: (segments, 16) float32."""
    n_seg = 0
    for k in range(len(start) - 1):
        if alive[k]:
            n_seg += start[k + 1] - start[k] - 1
    out = np.empty((n_seg, 16), np.float32)
    row = 0
    for k in range(len(start) - 1):
        if not alive[k]:
            continue
        lo, hi = start[k], start[k + 1]
        n = hi - lo
        loop = closed[k] and n > 3
        for i in range(n - 1):
            p0, p1 = lo + i, lo + i + 1
            if i > 0:
                prev = p0 - 1
            else:
                prev = hi - 2 if loop else p0
            if i < n - 2:
                nxt = p1 + 1
            else:
                nxt = lo + 1 if loop else p1
            for slot, q in enumerate((prev, p0, p1, nxt)):
                out[row, 4 * slot] = points[q, 0]
                out[row, 4 * slot + 1] = height - points[q, 1]
                out[row, 4 * slot + 2] = points[q, 2]
                out[row, 4 * slot + 3] = points[q, 3]
            row += 1
    return out


# -- compilation -----------------------------------------------------------------

_F1 = "float64[::1]"
_F2 = "float64[:, ::1]"
_I1 = "int64[::1]"
_B1 = "boolean[::1]"
_SIGNATURES = {
    "_chain_samples": f"Tuple(({_F2}, {_F2}, float32[:, ::1], {_B1}, {_I1}, {_B1}, {_I1}))"
                      f"(int64[:, ::1], {_I1}, {_F2}, float64)",
    "_visible_runs": f"Tuple(({_F2}, {_I1}, {_B1}, {_I1}))({_F2}, {_B1}, {_I1}, {_B1}, {_B1})",
    "_clean": f"Tuple(({_F2}, {_I1}, {_B1}, {_B1}))({_F2}, {_I1}, {_B1}, "
              + ", ".join(["float64"] * 7) + ")",
    "_gl_instances": f"float32[:, ::1]({_F2}, {_I1}, {_B1}, {_B1}, float64)",
}
_HELPERS = ("_emit_run", "_block_sum", "_pairwise_sum", "_polyline_length", "_resample",
            "_hash", "_grid", "_touches", "_point_at", "_running_arc")
_PYTHON = {name: globals()[name] for name in (*_SIGNATURES, *_HELPERS)}

jit.compile_kernels(sys.modules[__name__], (__file__, jit.__file__),
                    {name.lstrip("_"): (_PYTHON[name], signature)
                     for name, signature in _SIGNATURES.items()},
                    shared={name: _PYTHON[name] for name in _HELPERS},
                    label="the line pass")
