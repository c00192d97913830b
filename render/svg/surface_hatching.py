"""The pack's strokes mapped onto the surface through its lapped patches (``--uv surface``).

In surface mode the sketch shader samples the pack in each face's patch
layers (render/surface/mapping.py): texture coordinates per corner, up to three layers per
face blended per pixel.  Here the same strokes are laid out periodically in
each visible patch's texture space and carried onto the frame through every
face's texture-to-screen affine map (barycentric), so they bend, shrink and
foreshorten with the surface as the texture does.

A stroke is sampled along its axis in texture space; each sample is located
in the face of its patch that holds it, mapped to the frame and kept where
that patch is the one drawn at the pixel (render/svg/patch_buffers.py: the
layer with the most weight, on the visible face) and where the tone
reaches the stroke's tone.  Runs of kept samples are the pieces, so a stroke
crossing many faces of its patch stays one path.  Each patch takes the pack
level its texel-to-pixel ratio selects, as the GPU's anisotropic mip
selection does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from tamgen.vector import hatching
from tamgen.vector.brush import BrushTrace, pack_brush

if TYPE_CHECKING:
    from tamgen.render.scene import Scene
    from tamgen.render.svg.frame_buffers import FrameBuffers

STEP_TEXELS = 0.75  # axis samples this far apart, in texels of the patch's level (~ pixels)
COARSE_STEP_TEXELS = 4.0  # first look at which strokes show at all
MAX_ANISOTROPY = 16.0  # as the sketch shader samples surfaces


@dataclass(frozen=True)
class PatchFaces:
    """Visible (face, layer) entries in texture space, with their maps to the frame.

    Attributes
    ----------
    patch : ndarray int64 (E,)
    tri : ndarray (E, 3, 2)
        The face's corners in the layer's texture coordinates (tiles, y down).
    to_frame : ndarray (E, 2, 3)
        Affine map from tiles to frame pixels: ``A @ (x, y, 1)``.
    to_bary : ndarray (E, 2, 3)
        Affine map from tiles to barycentrics 1 and 2 (0 is what they leave).
    """

    patch: np.ndarray
    tri: np.ndarray
    to_frame: np.ndarray
    to_bary: np.ndarray


def patch_faces(tex: np.ndarray, screen: np.ndarray, faces: np.ndarray, layers: np.ndarray,
                patch: np.ndarray) -> PatchFaces:
    """Entries of ``faces`` in ``layers``: texture triangles and their affine maps.

    ``tex`` is (F, 3, 2, 2) corner texture coordinates per layer, ``screen`` (F, 3, 2)
    corner frame positions.
    """
    q = tex[faces, :, layers, :]  # (E, 3, 2)
    p = screen[faces]  # (E, 3, 2)
    m = np.stack([q[:, 1] - q[:, 0], q[:, 2] - q[:, 0]], axis=2)  # columns: edges
    det = m[:, 0, 0] * m[:, 1, 1] - m[:, 0, 1] * m[:, 1, 0]
    ok = np.abs(det) > 1e-14
    det = np.where(ok, det, 1.0)
    inv = np.stack([np.stack([m[:, 1, 1], -m[:, 0, 1]], 1),
                    np.stack([-m[:, 1, 0], m[:, 0, 0]], 1)], 1) / det[:, None, None]
    to_bary = np.concatenate([inv, -(inv @ q[:, 0, :, None])], axis=2)
    e = np.stack([p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]], axis=2)
    a = e @ inv
    to_frame = np.concatenate([a, p[:, 0, :, None] - a @ q[:, 0, :, None]], axis=2)
    keep = ok & np.isfinite(to_frame).all(axis=(1, 2))
    return PatchFaces(patch=patch[faces, layers][keep], tri=q[keep],
                      to_frame=to_frame[keep], to_bary=to_bary[keep])


class Locator:
    """Finds, for points in a patch's texture space, the entry of that patch holding them."""

    def __init__(self, entries: PatchFaces) -> None:
        self.entries = entries
        lo, hi = entries.tri.min(axis=1), entries.tri.max(axis=1)
        # Cells half a typical face across: few faces to test per point, few cells per face.
        self.cell = 0.5 * float(np.median((hi - lo).max(axis=1))) if len(lo) else 1.0
        self.cell = max(self.cell, 1e-6)
        c0 = np.floor(lo / self.cell).astype(np.int64)
        c1 = np.floor(hi / self.cell).astype(np.int64)
        nx, ny = c1[:, 0] - c0[:, 0] + 1, c1[:, 1] - c0[:, 1] + 1
        count = nx * ny
        entry = np.repeat(np.arange(len(lo)), count)
        j = np.arange(len(entry)) - np.repeat(np.r_[0, np.cumsum(count)[:-1]], count)
        cx = c0[entry, 0] + j % nx[entry]
        cy = c0[entry, 1] + j // nx[entry]
        keys = self._key(entries.patch[entry], cx, cy)
        order = np.argsort(keys, kind="stable")
        self.keys, self.entry = keys[order], entry[order]

    @staticmethod
    def _key(patch: np.ndarray, cx: np.ndarray, cy: np.ndarray) -> np.ndarray:
        k = np.int64(1 << 21)
        return (patch * k + (cx + (1 << 20))) * k + (cy + (1 << 20))

    def locate(self, patch: np.ndarray, pts: np.ndarray) -> np.ndarray:
        """The entry holding each point (n, 2) of ``patch``, -1 where none does."""
        c = np.floor(pts / self.cell).astype(np.int64)
        key = self._key(patch, c[:, 0], c[:, 1])
        lo = np.searchsorted(self.keys, key, "left")
        n = np.searchsorted(self.keys, key, "right") - lo
        point = np.repeat(np.arange(len(pts)), n)
        j = np.arange(len(point)) - np.repeat(np.r_[0, np.cumsum(n)[:-1]], n)
        cand = self.entry[lo[point] + j]
        m = self.entries.to_bary[cand]
        x, y = pts[point, 0], pts[point, 1]
        b1 = m[:, 0, 0] * x + m[:, 0, 1] * y + m[:, 0, 2]
        b2 = m[:, 1, 0] * x + m[:, 1, 1] * y + m[:, 1, 2]
        inside = (b1 >= -1e-9) & (b2 >= -1e-9) & (b1 + b2 <= 1.0 + 1e-9)
        found = np.full(len(pts), -1, dtype=np.int64)
        # Faces of a patch meet only along edges: any face holding the point will do
        # (the last one listed, so the answer is the same on every run).
        found[point[inside]] = cand[inside]
        return found

    def to_frame(self, entry: np.ndarray, pts: np.ndarray) -> np.ndarray:
        """Points (n, 2) in tiles through each one's ``entry`` map, to frame pixels."""
        m = self.entries.to_frame[entry]
        return m[:, :, 0] * pts[:, :1] + m[:, :, 1] * pts[:, 1:2] + m[:, :, 2]


def patch_levels(entries: PatchFaces, size0: int, n_levels: int) -> dict[int, int]:
    """The pack level each patch is drawn from: its faces' median mip choice.

    GL's anisotropic selection takes the level of the footprint's minor axis
    (up to the anisotropy limit): level-0 texels per pixel along it.
    """
    a = entries.to_frame[:, :, :2] / float(size0)  # frame pixels per level-0 texel
    sv = np.linalg.svd(a, compute_uv=False)  # (E, 2), largest first
    with np.errstate(divide="ignore"):
        px_per_texel = np.minimum(sv[:, 0], MAX_ANISOTROPY * sv[:, 1])
        lod = -np.log2(np.maximum(px_per_texel, 1e-12))
    out = {}
    order = np.argsort(entries.patch, kind="stable")
    patches, starts = np.unique(entries.patch[order], return_index=True)
    for p, group in zip(patches.tolist(), np.split(order, starts[1:])):
        m = float(np.median(lod[group]))
        out[p] = int(min(max(math.floor(m + 0.5), 0), n_levels - 1))
    return out


def surface_hatching(scene: Scene, frame: FrameBuffers, plotter: bool
                     ) -> tuple[int, list[hatching.ToneShapes]]:
    """The level most of the surface is drawn from and, per tone, its shapes, opacities, ink.

    Parameters
    ----------
    scene : Scene
        In sketch mode with ``uv == "surface"``, its mesh and pack set.
    frame : FrameBuffers
        The frame's tone (render/svg/frame_buffers.py).
    plotter : bool
        Centrelines instead of filled outlines.
    """
    from tamgen.render import camera
    from tamgen.render.surface.mapping import default_tiles, first_hatch_angle
    from tamgen.render.svg.patch_buffers import dominant_patch

    pack = scene.pack
    assert pack is not None
    out = [hatching.ToneShapes() for _ in range(pack.n_tones)]
    smap = scene.surface_map()
    mesh = smap.mesh  # refined where its edges were long against the patches
    face_px, patch_px = dominant_patch(scene, smap)
    covered = np.isfinite(frame.tone) & (patch_px >= 0)
    if not covered.any():
        return 0, out
    size0 = pack.sizes[0]
    tiles = default_tiles(size0, (frame.width, frame.height), float(scene.zoom)) \
        if scene.tiles is None else float(scene.tiles)
    tex = smap.tile_uv(tiles, first_hatch_angle(pack)).astype(np.float64)
    tex[..., 1] *= -1.0  # GL's t runs up the tile image; strokes are laid out y down
    screen = camera.to_window(mesh.positions, frame.mv, frame.proj, frame.width,
                              frame.height)[:, :2][np.asarray(mesh.faces)]
    # Entries: every layer of a visible face whose patch is drawn somewhere.
    faces = np.unique(face_px[face_px >= 0])
    drawn = np.zeros(smap.n_patches, dtype=bool)
    drawn[np.unique(patch_px[covered])] = True
    n_layers = smap.patch.shape[1]
    f2 = np.repeat(faces, n_layers)
    layer = np.tile(np.arange(n_layers), len(faces))
    patch_fl = smap.patch[f2, layer]
    # An unused layer repeats an earlier one's patch: list each (face, patch) once.
    repeat = np.zeros(len(f2), dtype=bool)
    for k in range(1, n_layers):
        for j in range(k):
            repeat |= (layer == k) & (patch_fl == smap.patch[f2, j])
    sel = drawn[patch_fl] & ~repeat
    entries = patch_faces(tex, screen, f2[sel], layer[sel], smap.patch.astype(np.int64))
    if len(entries.patch) == 0:
        return 0, out
    locator = Locator(entries)
    levels = patch_levels(entries, size0, pack.n_levels)
    max_tone = int(math.ceil(float(np.nanmax(frame.tone[covered]))))
    # Each stroke at its own ink in both tone modes (see drawing._hatching).
    batch, patch_of, size_of = _place(pack, entries, levels, max_tone)
    if batch is None:
        return 0, out

    # Strokes darker than anything their patch shows never show.
    tone_max = np.full(smap.n_patches, -np.inf)
    np.maximum.at(tone_max, patch_px[covered], frame.tone[covered])
    batch, patch_of, size_of = _take(batch, patch_of, size_of, np.flatnonzero(
        hatching.tone_threshold(batch) <= tone_max[patch_of]))

    def kept(row: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Samples located on their patch, drawn there, and where the tone reaches them."""
        x, y = batch.axis(row, u)
        pts = np.stack([x, y], axis=1) / size_of[row, None]
        entry = locator.locate(patch_of[row], pts)
        keep = entry >= 0
        xy = np.full((len(row), 2), -1.0)
        xy[keep] = locator.to_frame(entry[keep], pts[keep])
        ix, iy = np.floor(xy[:, 0]).astype(np.int64), np.floor(xy[:, 1]).astype(np.int64)
        keep &= (ix >= 0) & (ix < frame.width) & (iy >= 0) & (iy < frame.height)
        ix, iy = np.where(keep, ix, 0), np.where(keep, iy, 0)
        keep &= patch_px[iy, ix] == patch_of[row]
        with np.errstate(invalid="ignore"):
            keep &= frame.tone[iy, ix] >= hatching.tone_threshold(batch)[row]
        return keep

    # A coarse pass finds the strokes that show at all; only those are cut finely.
    # The fine pass covers each stroke from one coarse step before its first kept
    # sample to one after its last.
    row, u, span = hatching.axis_samples(batch, COARSE_STEP_TEXELS)
    keep = kept(row, u)
    lo = np.full(len(batch), np.inf)
    hi = np.full(len(batch), -np.inf)
    np.minimum.at(lo, row[keep], u[keep])
    np.maximum.at(hi, row[keep], u[keep])
    shows = np.flatnonzero(np.isfinite(lo))
    lo = np.maximum(lo[shows] - span[shows], -batch.half[shows])
    hi = np.minimum(hi[shows] + span[shows], batch.half[shows])
    batch, patch_of, size_of = _take(batch, patch_of, size_of, shows)
    row, u, span = hatching.axis_samples(batch, STEP_TEXELS, lo, hi)
    keep = kept(row, u)
    pieces = hatching.kept_runs(row, u, span, keep, 1.0)
    if len(pieces.row) == 0:
        return max(levels.values(), key=list(levels.values()).count), out

    # The trace at the finest level drawn, about a pixel per texel (as patch_levels picks).
    brush = pack_brush(pack, float(np.max(batch.length)), float(np.max(2.0 * batch.hw)))
    def on_model(pts: np.ndarray) -> np.ndarray:
        """Frame points on the model.  (Not "where the stroke's patch is drawn": across a
        patch border the PNG's frayed edge lets sides through, and cutting them there
        would thin every stroke along it.)"""
        ix, iy = np.floor(pts[:, 0]).astype(np.int64), np.floor(pts[:, 1]).astype(np.int64)
        on = (ix >= 0) & (ix < frame.width) & (iy >= 0) & (iy < frame.height)
        on[on] = covered[iy[on], ix[on]]
        return on

    shapes, rows, alphas, inks = _shapes(batch, pieces, locator, patch_of, size_of, plotter,
                                         brush, on_model)
    for shape, r, a, i in zip(shapes, rows.tolist(), alphas.tolist(), inks.tolist()):
        out[int(batch.tone[r])].add(shape, float(a), float(i))
    counts = np.bincount(np.array(list(levels.values())), minlength=pack.n_levels)
    return int(np.argmax(counts)), out


def _take(batch: hatching.StrokeBatch, patch_of: np.ndarray, size_of: np.ndarray,
          index: np.ndarray) -> tuple[hatching.StrokeBatch, np.ndarray, np.ndarray]:
    return batch.take(index), patch_of[index], size_of[index]


def _place(pack, entries: PatchFaces, levels: dict[int, int], max_tone: int,
           opaque: bool = False) -> tuple[hatching.StrokeBatch | None, np.ndarray, np.ndarray]:
    """Each patch's strokes tiled over its texture-space extent (level texels, y down).

    Returns the batch and, per row, its patch and its level's size in texels.
    """
    strokes = hatching.pack_strokes(pack)
    lo_all, hi_all = entries.tri.min(axis=1), entries.tri.max(axis=1)
    order = np.argsort(entries.patch, kind="stable")
    patches, starts = np.unique(entries.patch[order], return_index=True)
    groups = dict(zip(patches.tolist(), np.split(order, starts[1:])))
    batches, patch_rows, size_rows = [], [], []
    for level in sorted(set(levels.values())):
        chosen = hatching.level_strokes(strokes, level, max_tone)
        if not chosen:
            continue
        size = pack.sizes[level]
        reach_tiles = (max(s.length for s in chosen) * 0.5 + 0.05)
        offsets, owner, boxes = [], [], []
        for p in (p for p, lv in levels.items() if lv == level):
            lo, hi = lo_all[groups[p]].min(axis=0), hi_all[groups[p]].max(axis=0)
            i0, j0 = np.floor(lo - reach_tiles).astype(int) - 1
            i1, j1 = np.ceil(hi + reach_tiles).astype(int)
            grid = np.mgrid[i0:i1 + 1, j0:j1 + 1].reshape(2, -1).T
            offsets.append(grid)
            owner.append(np.full(len(grid), p))
            boxes.append(np.tile(np.r_[lo, hi], (len(grid), 1)))
        off = np.concatenate(offsets)
        own, box = np.concatenate(owner), np.concatenate(boxes)
        # Which strokes of which repeat come near their patch (tiles), before placing.
        xy = np.array([(s.x, s.y) for s in chosen])
        r = np.array([0.5 * s.length for s in chosen]) + 0.05
        cx = xy[None, :, 0] + off[:, None, 0]
        cy = xy[None, :, 1] + off[:, None, 1]
        near = ((cx + r >= box[:, None, 0]) & (cx - r <= box[:, None, 2])
                & (cy + r >= box[:, None, 1]) & (cy - r <= box[:, None, 3]))
        at, stroke = np.nonzero(near)
        b = hatching.place(chosen, size, float(size), (0.0, 0.0), off,
                           hatching.ink_factor(pack, level), opaque=opaque,
                           pairs=(stroke, at))
        batches.append(b)
        patch_rows.append(own[at])
        size_rows.append(np.full(len(b), float(size)))
    if not batches:
        return None, np.zeros(0, np.int64), np.zeros(0)
    return (hatching.StrokeBatch.concat(batches), np.concatenate(patch_rows),
            np.concatenate(size_rows))


def _shapes(batch: hatching.StrokeBatch, pieces: hatching.Pieces, locator: Locator,
            patch_of: np.ndarray, size_of: np.ndarray, plotter: bool,
            brush: BrushTrace | None = None, on_model=None
            ) -> tuple[list[np.ndarray], np.ndarray, np.ndarray, np.ndarray]:
    """Pieces as frame-pixel filled outlines, the stroke row and opacity of each, and the
    ink the raster lays for the piece (frame pixels squared) where a plotter's pen lines
    are drawn along them (zero for filled outlines, which carry their own).

    ``brush`` is the pack's traced stroke image, for image strokes
    (:func:`tamgen.vector.hatching.filled_shapes`); ``on_model(points)`` tells
    frame points on the model, and outline vertices off it are drawn in towards
    their centreline (:func:`tamgen.vector.hatching.pull_inside`).
    """
    if plotter:
        piece, u, n_pts = hatching.piece_params(batch, pieces)
        owner = pieces.row
    else:
        # Each outline vertex hangs off the centreline point at its u: it goes
        # through the map of the face that holds that point.
        filled = hatching.filled_shapes(batch, pieces, brush)
        piece = np.repeat(np.arange(len(filled.counts)), filled.counts)
        u, n_pts = filled.u, filled.counts
        owner = pieces.row[filled.piece]
    row = owner[piece]
    x, y = batch.axis(row, u)
    size = size_of[row, None]
    centre = np.stack([x, y], axis=1) / size
    entry = locator.locate(patch_of[row], centre)
    # A piece's end lies up to half a sample past its last kept one, possibly off
    # its patch's visible faces: it takes the map of its nearest located point.
    bounds = np.cumsum(n_pts)
    first = np.r_[0, bounds[:-1]][piece]
    last = (bounds - 1)[piece]
    idx = np.arange(len(entry))
    ahead = np.maximum.accumulate(np.where(entry >= 0, idx, -1))
    behind = np.minimum.accumulate(np.where(entry >= 0, idx, len(idx))[::-1])[::-1]
    use = np.where(ahead >= first, ahead, np.where(behind <= last, behind, -1))
    located = use >= 0
    entry = np.where(located, entry[np.maximum(use, 0)], -1)
    whole = np.bincount(piece, weights=~located, minlength=len(n_pts)) == 0
    e = np.maximum(entry, 0)
    if plotter:
        # The outlines (each face's map is affine, so their sides' midpoints are the
        # mapped centreline): render_svg lays pen lines along them.
        alpha = batch.alpha[owner]
        _, left, right, _ = hatching.outline_sides(batch, pieces)
        shapes = hatching.closed_outlines(locator.to_frame(e, left / size),
                                          locator.to_frame(e, right / size), n_pts)
        ink = np.array([hatching.polygon_area(o) for o in shapes]) \
            * hatching.outline_ink(batch, owner, brush)
    else:
        xy = locator.to_frame(e, filled.xy / size)
        if on_model is not None:
            xy = hatching.pull_inside(xy, locator.to_frame(e, centre),
                                      lambda pts, _: on_model(pts))
        shapes = filled.polygons(xy)
        alpha = filled.alpha
        ink = np.zeros(len(alpha))
    keep = np.flatnonzero(whole)
    return [shapes[k] for k in keep.tolist()], owner[keep], alpha[keep], ink[keep]
