"""Compiled inner loops of the generator: scoring, score-field upkeep, rasterising.

Placing one stroke used to cost a few thousand small numpy calls; these numba
kernels do the same work in a handful of calls: generating takes 6.5 times less
CPU at 256 and 1024 px and 10 times less at 2048 px than the numpy version did
(``benchmarks/bench_generate.py`` measures it).

They are compiled for fixed signatures when this module is first imported and
cached under ``$XDG_CACHE_HOME/tamgen/kernels/<key>`` (default
``~/.cache/tamgen``), never inside the installed package (:mod:`tamgen.jit`,
shared with the surface preprocessing's kernels).  The key hashes the
source of this module and of :mod:`tamgen.detmath`, and the numba and Python
versions, so a changed kernel is recompiled; a cache that fails to load is
deleted and rebuilt.

Determinism: no ``fastmath``, so LLVM neither reorders sums nor fuses
multiply-adds, and every loop runs in a fixed order.  The only
transcendentals are :mod:`tamgen.detmath`'s, built from exactly rounded
operations, so the kernels give the same bits on any x86-64 CPU.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from . import detmath

STYLE_CODES = {"pencil": 0, "ink": 1, "image": 2}


def cache_dir() -> Path:
    """Where the compiled kernels are cached, keyed by their source and toolchain."""
    from .jit import kernel_cache_dir

    return kernel_cache_dir((__file__, detmath.__file__))


# -- kernels (plain Python, compiled below) -----------------------------------

# The finest field is the finest active level's paper over its size: it is read from the
# paper (times 1 / r, the same bits as a stored copy) instead of being kept, which saves
# a full-size array and its upkeep.  Fields 1 .. live in ``buf`` at ``off[j]``; ``base0``
# is where the finest level's paper starts in ``papers``.

def _down(src, top, r2, weight, scale):
    """Box filter of the four finer pixels from ``top`` (each times ``scale``), weighted."""
    value = 0.25 * (((src[top] * scale + src[top + r2] * scale) + src[top + 1] * scale)
                    + src[top + r2 + 1] * scale)
    if weight != 1.0:
        value = value * weight
    return value


def _finer(buf, off, res, lvl, papers, poff, j):
    """Where the field finer than ``j`` lives: (array, offset, scale)."""
    if j == 1:
        return papers, poff[lvl[0]], 1.0 / res[0]
    return buf, off[j - 1], 1.0


def _field_pixel(src, below, scale, papers, paper, inv, weight, r, row, col):
    """A pixel of a field: ``weight * down2(finer) + paper / r`` (``paper < 0``: none)."""
    value = _down(src, below + 4 * row * r + 2 * col, 2 * r, weight, scale)
    if paper >= 0:
        value = value + papers[paper + row * r + col] * inv
    return value


def _build(buf, off, res, lvl, papers, poff, weight, first):
    """Fields ``first ..`` (from 1) from the papers."""
    for j in range(max(first, 1), len(res)):
        r = res[j]
        base = off[j]
        inv = 1.0 / r
        paper = poff[lvl[j]] if lvl[j] >= 0 else -1
        src, below, scale = _finer(buf, off, res, lvl, papers, poff, j)
        for row in range(r):
            for col in range(r):
                buf[base + row * r + col] = _field_pixel(src, below, scale, papers, paper, inv,
                                                         weight, r, row, col)


def _update(buf, off, res, lvl, papers, poff, weight, idx, start, marks):
    """Recompute the field pixels over the pixels ``idx[start[l]:start[l+1]]`` of level ``l``.

    The same arithmetic as :func:`_build`, so the fields stay bit-identical to a
    rebuild.  ``marks`` (zeros, one per pixel of ``buf``) is left as it was found.
    """
    cap = len(idx)
    changed = np.empty(cap, np.int64)
    parents = np.empty(cap, np.int64)
    # The finest field changed where the stroke touched its level.
    n = 0
    for i in range(start[lvl[0]], start[lvl[0] + 1]):
        changed[n] = idx[i]
        n += 1
    for j in range(1, len(res)):
        r = res[j]
        base = off[j]
        level = lvl[j]
        inv = 1.0 / r
        paper = poff[level] if level >= 0 else -1
        src, below, scale = _finer(buf, off, res, lvl, papers, poff, j)
        shift = _log2(r)
        m = 0
        # Parents of the pixels that changed one resolution up ...
        for i in range(n):
            child = changed[i]
            p = ((child >> (shift + 2)) << shift) + ((child & (2 * r - 1)) >> 1)
            if marks[base + p] == 0:
                marks[base + p] = 1
                parents[m] = p
                m += 1
        # ... and the pixels the stroke touched at this resolution's level.
        if level >= 0:
            for i in range(start[level], start[level + 1]):
                p = idx[i]
                if marks[base + p] == 0:
                    marks[base + p] = 1
                    parents[m] = p
                    m += 1
        for i in range(m):
            p = parents[i]
            marks[base + p] = 0
            buf[base + p] = _field_pixel(src, below, scale, papers, paper, inv, weight, r,
                                         p >> shift, p & (r - 1))
        changed, parents = parents, changed
        n = m


def _log2(r):
    shift = 0
    while (1 << (shift + 1)) <= r:
        shift += 1
    return shift


def _mean_along(src, base, r, scale, frac, n, x, y, dx, dy):
    """Mean of an ``r`` x ``r`` field (``src[base:]`` times ``scale``) at ``n`` points
    along an axis."""
    mask = r - 1
    size = float(r)
    acc = 0.0
    for t in range(n):
        px = int(math.floor((x + frac[t] * dx) * size)) & mask
        py = int(math.floor((y + frac[t] * dy) * size)) & mask
        acc += src[base + py * r + px] * scale
    return acc / n


def _mean_field(buf, off, res, papers, base0, j, frac, n, x, y, dx, dy):
    """Mean of field ``j`` along an axis (field 0 read from the paper)."""
    if j == 0:
        return _mean_along(papers, base0, res[0], 1.0 / res[0], frac, n, x, y, dx, dy)
    return _mean_along(buf, off[j], res[j], 1.0, frac, n, x, y, dx, dy)


def _sample_fractions(res, dx, dy, max_samples):
    """Where along the axis each resolution samples: ``frac[j, :counts[j]]``."""
    longest = 0.0
    for i in range(len(dx)):
        longest = max(longest, math.sqrt(dx[i] * dx[i] + dy[i] * dy[i]))
    frac = np.empty((len(res), max(max_samples, 2)))
    counts = np.empty(len(res), np.int64)
    for j in range(len(res)):
        n = int(min(max_samples, max(2.0, math.ceil(longest * res[j]))))
        counts[j] = n
        for t in range(n):
            frac[j, t] = (t + 0.5) / n - 0.5
    return frac, counts


def _score(buf, off, res, papers, base0, x, y, dx, dy, max_samples):
    """Sum over resolutions, coarsest first, of the mean field along each candidate's axis."""
    frac, counts = _sample_fractions(res, dx, dy, max_samples)
    total = np.zeros(len(x))
    # A field at a time, for every candidate, keeps one field in cache.
    for j in range(len(res) - 1, -1, -1):
        for i in range(len(x)):
            total[i] += _mean_field(buf, off, res, papers, base0, j, frac[j], counts[j], x[i],
                                    y[i], dx[i], dy[i])
    return total


def _best(buf, off, res, papers, base0, x, y, dx, dy, max_samples, bounds, fine):
    """The index of the highest :func:`_score` (the first of equals), computed sparingly.

    The ``fine`` finest fields are the large ones, out of cache.  Every candidate
    is scored on the others first; then, best first, each takes the fine fields
    only while it can still win: ``bounds[j]`` bounds the sum of fields ``0 .. j``
    (paper is at most white), and a candidate whose partial score plus that bound
    falls short of the best complete score is dropped.  The margin dwarfs any
    rounding, so the answer is exactly the argmax of :func:`_score`.
    """
    k = len(x)
    frac, counts = _sample_fractions(res, dx, dy, max_samples)
    fine = min(fine, len(res))
    partial = np.zeros(k)
    for j in range(len(res) - 1, fine - 1, -1):
        for i in range(k):
            partial[i] += _mean_field(buf, off, res, papers, base0, j, frac[j], counts[j],
                                      x[i], y[i], dx[i], dy[i])
    margin = 1e-9
    best = -np.inf
    full = np.full(k, -np.inf)
    for i in np.argsort(-partial, kind="mergesort"):
        if fine > 0 and partial[i] + bounds[fine - 1] + margin < best:
            break
        acc = partial[i]
        for j in range(fine - 1, -1, -1):
            if acc + bounds[j] + margin < best:
                acc = -np.inf
                break
            acc += _mean_field(buf, off, res, papers, base0, j, frac[j], counts[j], x[i], y[i],
                               dx[i], dy[i])
        full[i] = acc
        best = max(best, acc)
    for i in range(k):
        if full[i] == best:
            return i
    return 0


def _normal(u1, u2):
    """A standard normal draw by Box-Muller from two uniforms in [0, 1)."""
    return math.sqrt(-2.0 * _log(1.0 - u1)) * _sin_cos(detmath.TWO_PI * u2)[1]


def _candidates(u, angles, jitter, lmin, lmax):
    """``k`` candidate strokes from ``6 k`` uniforms: centre, angle, length, axis vector.

    ``u`` holds, ``k`` each: x, y, the hatching angle's pick, two for the
    angle's jitter, the length.
    """
    k = len(u) // 6
    out = np.empty((6, k))
    n_angles = len(angles)
    for i in range(k):
        pick = min(int(math.floor(u[2 * k + i] * n_angles)), n_angles - 1)
        angle = angles[pick] + jitter * _normal(u[3 * k + i], u[4 * k + i])
        length = lmin + (lmax - lmin) * u[5 * k + i]
        s, c = _sin_cos(angle * detmath.DEG)
        out[0, i] = u[i]
        out[1, i] = u[k + i]
        out[2, i] = angle
        out[3, i] = length
        out[4, i] = length * c
        out[5, i] = length * s
    return out


def _sum(a):
    """Sum in a fixed order (eight interleaved partial sums), fast and CPU-independent."""
    acc = np.zeros(8)
    n = len(a) // 8 * 8
    for i in range(0, n, 8):
        for lane in range(8):
            acc[lane] += a[i + lane]
    total = ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]))
    for i in range(n, len(a)):
        total += a[i]
    return total


def _blur_wrap(a, weights):
    """Separable blur of a square image with wrap-around, taps ``-w+1 .. w-1``."""
    size = a.shape[0]
    reach = len(weights) - 1
    rows = np.empty_like(a)
    for y in range(size):
        for x in range(size):
            acc = weights[0] * a[y, x]
            for d in range(1, reach + 1):
                acc += weights[d] * (a[y, (x - d) % size] + a[y, (x + d) % size])
            rows[y, x] = acc
    out = np.empty_like(a)
    for y in range(size):
        for x in range(size):
            acc = weights[0] * rows[y, x]
            for d in range(1, reach + 1):
                acc += weights[d] * (rows[(y - d) % size, x] + rows[(y + d) % size, x])
            out[y, x] = acc
    return out


def _box_deviation(a, w):
    """Standard deviation of the ``w`` x ``w`` box mean of ``a``, wrapping around.

    Running sums, rows then columns; on 8-bit images (whole numbers) every box
    sum is exact.
    """
    h, n = a.shape
    rows = np.empty((h, n))
    for y in range(h):
        acc = 0.0
        for x in range(w):
            acc += float(a[y, x % n])
        for x in range(n):
            rows[y, x] = acc
            acc += float(a[y, (x + w) % n]) - float(a[y, x])
    box = np.empty((h, n))
    col = np.empty(n)
    col[:] = 0.0
    for y in range(w):
        for x in range(n):
            col[x] += rows[y % h, x]
    for y in range(h):
        for x in range(n):
            box[y, x] = col[x]
            col[x] += rows[(y + w) % h, x] - rows[y, x]
    scale = 1.0 / (w * w)
    total = 0.0
    for y in range(h):
        for x in range(n):
            total += box[y, x]
    mean = total / (h * n)
    spread = 0.0
    for y in range(h):
        for x in range(n):
            d = box[y, x] - mean
            spread += d * d
    return math.sqrt(spread / (h * n)) * scale


def _to_uint8(paper, out):
    """Paper quantised to 8 bits, ``rint(clip(p, 0, 1) * 255)``: monotone."""
    for i in range(len(paper)):
        out[i] = np.uint8(np.rint(min(max(paper[i], 0.0), 1.0) * 255.0))


def _overlap(centre, half_width):
    """Length of [centre - hw, centre + hw] inside the pixel [-0.5, 0.5]: box-filtered AA."""
    return min(max(min(centre + half_width, 0.5) - max(centre - half_width, -0.5), 0.0), 1.0)


def _sample_image(image, row, col):
    """Bilinear lookup in ``image`` at a fractional pixel position; zero outside."""
    h, w = image.shape
    if row < 0 or row > h - 1 or col < 0 or col > w - 1:
        return 0.0
    r0 = min(int(math.floor(row)), h - 2 if h > 1 else 0)
    q0 = min(int(math.floor(col)), w - 2 if w > 1 else 0)
    fr = row - r0
    fq = col - q0
    r1 = min(r0 + 1, h - 1)
    q1 = min(q0 + 1, w - 1)
    top = image[r0, q0] * (1 - fq) + image[r0, q1] * fq
    bottom = image[r1, q0] * (1 - fq) + image[r1, q1] * fq
    return top * (1 - fr) + bottom * fr


def _stroke_frame(minor, b, d_major, ca, cb, flip, inv_half, bend_px, wobble_amp,
                  wobble_rate, wobble_phase):
    """A pixel's position along the stroke (``u``), off its arc (``dv``) and ``u / half``."""
    d_minor = minor + 0.5 - b
    u = d_major * ca + d_minor * cb
    v = flip * (d_minor * ca - d_major * cb)
    along = min(max(u * inv_half, -1.0), 1.0)
    offset = bend_px * (1.0 - along * along) \
        + wobble_amp * _sin_cos(wobble_rate * u + wobble_phase)[0]
    return u, v - offset, along


def _rasterize(x, y, angle, length, width, style, darkness, taper, slope, curve, bend,
               wobble_amp, wobble_cycles, wobble_phase, size, tooth, grain, image, slack):
    s, c = _sin_cos(angle * detmath.DEG)
    length_px = length * size
    half = 0.5 * length_px
    half_width = 0.5 * width
    bend_px = bend * length_px
    cx, cy = x * size, y * size
    x_major = abs(c) >= abs(s)
    # (major, minor) axes: x and y, or swapped for a steep stroke.
    if x_major:
        a, b, ca, cb = cx, cy, c, s
    else:
        a, b, ca, cb = cy, cx, s, c
    # Each major column is searched in a window around the stroke's centreline at the
    # arc's offset (found by two fixed-point steps: the arc's slope is small), as wide as
    # the band at the centreline's steepest tilt.  A strongly bent stroke takes a window
    # around the straight axis instead, wide enough for the whole arc.
    inv_length = 1.0 / max(length_px, 1e-9)
    # Coverage is zero past half_width + 0.5 off the arc; 0.25 more for the centre estimate.
    band = half_width + 0.75 + abs(wobble_amp) + slack
    reach = band + abs(bend_px)
    tilt = 4.0 * abs(bend) + detmath.TWO_PI * abs(wobble_amp) * wobble_cycles * inv_length
    follow = tilt <= 0.5
    lo = int(math.floor(a - half * abs(ca) - reach))
    hi = int(math.ceil(a + half * abs(ca) + reach))
    if follow:
        across = band / max(abs(ca) * (1.0 - 0.5 * tilt * tilt) - abs(cb) * tilt, 0.25) + 1.0
    else:
        across = reach / abs(ca) + 1.0
    n_minor = int(math.ceil(2.0 * across)) + 1
    n_major = hi - lo + 1
    slope_minor = cb / ca
    normal_minor = ca if x_major else -ca  # minor component of the normal (-s, c)
    normal_major = -cb if x_major else cb
    flats = np.empty(n_major * n_minor, np.int64)
    covers = np.empty(n_major * n_minor)
    mask = size - 1
    count = 0
    inv_half = 1.0 / half if half > 0 else 0.0
    inv_taper = 1.0 / max(taper, 1e-6)
    wobble_rate = detmath.TWO_PI * wobble_cycles * inv_length
    # A pencil lifts off towards its ends; ink keeps its pressure (times 1 + 0, exactly).
    lift, lift_shape = (0.55, 0.45) if style == 0 else (1.0, 0.0)
    # In (major, minor) offsets from the centre, u = d_major ca + d_minor cb and
    # v = +-(d_minor ca - d_major cb): the same bits as x and y offsets would give.
    flip = 1.0 if x_major else -1.0
    d_majors = np.empty(n_major)
    firsts = np.empty(n_major, np.int64)
    inv_ca = 1.0 / ca
    arc = bend_px if follow else 0.0
    for i in range(n_major):
        d_major = (lo + i) + 0.5 - a
        # Only where the window goes depends on this, not any pixel's coverage.
        u0 = d_major * inv_ca
        off0 = 0.0
        for _ in range(3):
            along0 = min(max(u0 * inv_half, -1.0), 1.0)
            off0 = arc * (1.0 - along0 * along0)
            u0 = (d_major - off0 * normal_major) * inv_ca
        centre = b + (d_major - off0 * normal_major) * slope_minor + off0 * normal_minor
        d_majors[i] = d_major
        firsts[i] = int(math.floor(centre - across))
    # Coverage of every pixel of the window, a row of the window (one step across
    # the stroke, all along it) at a time: long branch-free loops the compiler vectorises.
    grid = np.empty((n_minor, n_major))
    for jm in range(n_minor):
        row_cover = grid[jm]
        if style == 2:
            for i in range(n_major):
                u, dv, along = _stroke_frame(firsts[i] + jm, b, d_majors[i], ca, cb, flip,
                                             inv_half, bend_px, wobble_amp, wobble_rate,
                                             wobble_phase)
                rows = (dv / max(width, 1e-9) + 0.5) * (image.shape[0] - 1)
                cols = (u * inv_length + 0.5) * (image.shape[1] - 1)
                row_cover[i] = _sample_image(image, rows, cols) * darkness
        else:
            for i in range(n_major):
                u, dv, along = _stroke_frame(firsts[i] + jm, b, d_majors[i], ca, cb, flip,
                                             inv_half, bend_px, wobble_amp, wobble_rate,
                                             wobble_phase)
                # Ends narrow to a point over the taper fraction of the half-length.
                end = min(max((1.0 - math.fabs(along)) * inv_taper, 0.0), 1.0)
                shape = math.sqrt(end)
                press = min(max(1.0 + slope * along - curve * along * along, 0.3), 1.0) \
                    * (lift + lift_shape * shape)
                row_cover[i] = _overlap(dv, half_width * shape) * _overlap(u, half) \
                    * (press * darkness)
    # Kept pixels in column order (major, then minor): the order tone gains are summed in.
    # Branch-free: every pixel is written, the count only moves past kept ones.  The
    # rasteriser's caller passes grain 0 (times 1, exactly) and a 1 x 1 tooth unless grained.
    tooth_mask = tooth.shape[0] - 1
    for i in range(n_major):
        major = (lo + i) & mask
        for jm in range(n_minor):
            cover = grid[jm, i]
            minor = (firsts[i] + jm) & mask
            row = minor if x_major else major
            col = major if x_major else minor
            flats[count] = row * size + col
            covers[count] = cover * (1.0 - grain * (1.0 - tooth[row & tooth_mask,
                                                               col & tooth_mask]))
            count += cover > 1e-4
    wrapped = n_major > size or n_minor > size
    return flats[:count].copy(), covers[:count].copy(), wrapped


def _gain(paper, flat, cover):
    """Sum of ``paper[flat] * cover`` in index order."""
    acc = 0.0
    for i in range(len(flat)):
        acc += paper[flat[i]] * cover[i]
    return acc


def _composite(paper, flat, cover):
    for i in range(len(flat)):
        paper[flat[i]] *= 1.0 - cover[i]


# -- compilation ---------------------------------------------------------------

_F1 = "float64[::1]"
_I1 = "int64[::1]"
_F2 = "float64[:, ::1]"
_SIGNATURES = {
    "_build": f"void({_F1}, {_I1}, {_I1}, {_I1}, {_F1}, {_I1}, float64, int64)",
    "_update": f"void({_F1}, {_I1}, {_I1}, {_I1}, {_F1}, {_I1}, float64, {_I1}, {_I1}, "
               "uint8[::1])",
    "_score": f"{_F1}({_F1}, {_I1}, {_I1}, {_F1}, int64, {_F1}, {_F1}, {_F1}, {_F1}, int64)",
    "_best": f"int64({_F1}, {_I1}, {_I1}, {_F1}, int64, {_F1}, {_F1}, {_F1}, {_F1}, int64, "
             f"{_F1}, int64)",
    "_candidates": f"{_F2}({_F1}, {_F1}, float64, float64, float64)",
    "_normal": "float64(float64, float64)",
    "_rasterize": f"Tuple(({_I1}, {_F1}, boolean))(" + ", ".join(["float64"] * 5)
                  + ", int64, " + ", ".join(["float64"] * 8)
                  + f", int64, {_F2}, float64, {_F2}, float64)",
    "_gain": f"float64({_F1}, {_I1}, {_F1})",
    "_composite": f"void({_F1}, {_I1}, {_F1})",
    "_sum": f"float64({_F1})",
    "_blur_wrap": f"{_F2}({_F2}, {_F1})",
    "_box_deviation": [f"float64({_F2}, int64)", "float64(uint8[:, ::1], int64)"],
    "_to_uint8": f"void({_F1}, uint8[::1])",
}
_HELPERS = ("_mean_along", "_mean_field", "_sample_fractions", "_down", "_finer", "_field_pixel",
            "_log2", "_overlap", "_sample_image", "_stroke_frame")


_PYTHON = {name: globals()[name] for name in (*_SIGNATURES, *_HELPERS)}
_sin_cos = detmath.sin_cos
_log = detmath.log


def _load() -> None:
    from .jit import compile_kernels

    # _normal is both a kernel of its own and inlined into _candidates.
    inline = {"_sin_cos": detmath.sin_cos, "_log": detmath.log,
              **{name: _PYTHON[name] for name in _HELPERS}, "_normal": _PYTHON["_normal"]}
    compile_kernels(sys.modules[__name__], (__file__, detmath.__file__),
                    {name.lstrip("_"): (_PYTHON[name], signature)
                     for name, signature in _SIGNATURES.items()}, inline,
                    label="the stroke generator")


_load()
