"""Surface coordinates for hatching: the direction field plus lapped patches, cached.

:func:`surface_map` is the public entry point: it returns a mesh's line
field and its lapped-texture coordinates (two layers per face corner),
computing them once per mesh and parameters and caching them on disk (see
:mod:`tamgen.cache`).  How a map is drawn (its vertex columns, GPU buffers and
sampling settings) is :mod:`.draw`'s.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import camera
from ..mesh.data import MeshData
from ..mesh.meshes import resolve_mesh
from ..mesh.refine import refine
from .direction_field import direction_field, edge_list, face_geometry, parse_direction
from .lapped import BLEND_WIDTH, LAYERS, PATCH_RADIUS, lapped_coordinates

# Bump when the field or the patches change, so cached entries are recomputed.
SURFACE_VERSION = "22"
# Longest edge the patches work on; longer ones are split (render/mesh/refine.py).
# 0.4 / 3 (the patch radius this was tuned at; patches are larger on flat parts
# and 0.1 on curved ones): a face still meets at most the three patches it
# carries (faces wanting a fourth were as few as at a quarter on the goblet,
# cc-cube, vw and x29), a frayed border still bends every face or two, and
# meshes whose edges are already that short are drawn as they are (a quarter
# split the goblet's 2944 faces into 4352, and every face costs llvmpipe its
# setup and its partly covered pixel blocks: about 0.08x of a Lambert frame).
MAX_EDGE = 0.4 / 3.0
REFERENCE_FRAME = (1024, 768)
STAGES = 6  # progress steps reported by surface_map


@dataclass(frozen=True)
class SurfaceMap:
    """A mesh's hatching direction field and lapped-texture surface coordinates.

    Attributes
    ----------
    mesh : MeshData
        The mesh the arrays refer to: the given one, or a refinement of it
        when some of its edges were long against the patches (see
        :mod:`tamgen.render.mesh.refine`; an exporter writes this mesh).
    directions : ndarray, float32 (V, 3)
        Unit tangent line field per vertex of ``mesh`` (sign meaningless).
    reliability : ndarray, float32 (V,)
        How much each vertex's curvature estimate was trusted (0..1).
    uv : ndarray, float32 (F, 3, 3, 2)
        ``uv[face, corner, layer]`` in model units: u along the field, v
        across it.  Each face carries the three patches it may show (most
        weight first); the previewer shows, per pixel, the nearest one
        (see :mod:`tamgen.render.surface.layers`).
    distance : ndarray, float32 (F, 3, 3)
        Per corner and layer, the distance beyond the corner's nearest patch
        (model units, capped at ``3 * blend_width``).
    patch : ndarray, int32 (F, 3)
        Patch of each face's layers (an unused layer repeats layer 0's).
    estimated : bool
        False when there was no surface to estimate a field on (every face
        degenerate) and the fixed default direction was used instead.
    direction : "curvature", "along" or (x, y, z)
    blend_width : float
    from_cache : bool
    drawn : tuple or None
        ``(distance, frayed, order, count)``: what :meth:`drawn_layers` gives, kept
        with the ``distance`` it was made from (a map made by ``dataclasses.replace``
        with other distances makes its own).
    """

    mesh: MeshData
    directions: np.ndarray
    reliability: np.ndarray
    uv: np.ndarray
    distance: np.ndarray
    patch: np.ndarray
    estimated: bool
    direction: Any
    blend_width: float = BLEND_WIDTH
    from_cache: bool = False
    drawn: Any = dataclasses.field(default=None, compare=False, repr=False)

    def drawn_layers(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """What the previewer draws: the frayed distances (F, 3, 3) it compares per pixel,
        and each face's layers reordered so those that can show come first (F, 3),
        with their count (F,) (see :mod:`render.surface.layers`)."""
        from .layers import fray, visible_layers

        if self.drawn is not None and self.drawn[0] is self.distance:
            return self.drawn[1], self.drawn[2], self.drawn[3]
        frayed = fray(self.distance, self.patch, self.mesh.positions[self.mesh.faces])
        order, count = visible_layers(frayed, self.patch)
        return frayed, order, count

    @property
    def n_patches(self) -> int:
        return int(self.patch.max()) + 1 if self.patch.size else 0

    def layer_weights(self) -> np.ndarray:
        """Per-corner weights (F, 3, 3) of the layers, summing to 1: a soft blend
        falling to 0 at ``2 * blend_width`` beyond the nearest patch, for an
        exporter that cross-fades the layers.  (The previewer does not: it shows
        each pixel's nearest patch, with hard frayed borders that keep strokes
        crisp; see :mod:`tamgen.render.surface.layers`.)"""
        r = self.distance - self.distance.min(axis=-1, keepdims=True)
        t = np.clip(1.0 - r / (2.0 * self.blend_width), 0.0, 1.0)
        w = t * t * (3.0 - 2.0 * t)
        return w / w.sum(axis=-1, keepdims=True)

    def tile_uv(self, tiles: float, hatch_angle: float = 0.0) -> np.ndarray:
        """Texture coordinates (F, 3, 2, 2) in TAM tiles, as the previewer samples them.

        Parameters
        ----------
        tiles : float
            TAM tiles across the model's bounding-sphere diameter (2 model units).
        hatch_angle : float
            The pack's first hatch angle in degrees (counter-clockwise from +x,
            y down in the tile image); the field maps onto it.
        """
        rot = hatch_rotation(hatch_angle)
        return (0.5 * float(tiles)) * np.einsum("ij,...j->...i", rot, self.uv)


def hatch_rotation(angle_deg: float) -> np.ndarray:
    """The 2x2 map from (field, perpendicular) to GL texture axes for a hatch angle.

    A stroke at ``angle`` runs along ``(cos a, sin a)`` in image pixels with y
    down; GL's t axis points up the image, so that is ``(cos a, -sin a)`` in
    (s, t).  The field axis goes there, the perpendicular 90 degrees further.
    """
    a = math.radians(float(angle_deg))
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, s], [-s, c]])


def first_hatch_angle(pack: Any) -> float:
    """The angle of a pack's first hatching layer (0 for hand-made packs without one)."""
    params = getattr(pack, "manifest", {}).get("params", {}) if pack is not None else {}
    try:
        return float(params["hatching"][0]["angles"][0])
    except (KeyError, IndexError, TypeError, ValueError):
        return 0.0


def default_tiles(tile_px: int, frame: tuple[float, float] | None = None,
                  zoom: float = 1.0) -> float:
    """Tiles across the model that make one texel about one pixel in ``frame`` at ``zoom``.

    Parameters
    ----------
    tile_px : int
        The pack's finest level, in texels.
    frame : (width, height), optional
        The frame drawn, in pixels (:data:`REFERENCE_FRAME`, 1024x768, by default:
        an asset's coordinates, whose frame is the engine's).  A larger frame gets
        more tiles, so its strokes keep the pack's width in pixels, as screen
        hatching's do, instead of being magnified into blurred bands.
    zoom : float, optional
        A still's camera zoom: above 1 the tiles grow with it, so that a close-up
        keeps the pack's pixel width too (magnified, the finest level turned into
        blurred bands and grey blocks); below 1 they stay and the pack's coarser
        levels take over, as its mip chain is made for.  Frames a person zooms
        through pass 1, so that the strokes stay on the surface as it zooms.
    """
    w, h = REFERENCE_FRAME if frame is None else frame
    d = camera.camera_distance(w, h, 1.0)
    f = 1.0 / math.tan(math.radians(camera.FOV_Y_DEG) / 2.0)
    px_per_unit = 0.5 * h * f / d  # at the model's centre, facing the viewer, at zoom 1
    return 2.0 * px_per_unit * max(1.0, float(zoom)) / float(tile_px)


def weld(positions: np.ndarray, faces: np.ndarray, normals: np.ndarray
         ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One vertex per position: (positions, faces, normals, original -> welded index)."""
    pos = np.ascontiguousarray(positions, dtype=np.float32) + np.float32(0.0)  # -0 is 0
    # Equal positions have equal bits: sort the rows' bit patterns (5x faster than
    # np.unique(axis=0)); the order is the bits', a fixed one.
    bits = pos.view(np.uint32)
    order = np.lexsort((bits[:, 2], bits[:, 1], bits[:, 0]))
    sorted_bits = bits[order]
    first = np.ones(len(pos), dtype=bool)
    first[1:] = np.any(sorted_bits[1:] != sorted_bits[:-1], axis=1)
    inverse = np.empty(len(pos), dtype=np.int64)
    inverse[order] = np.cumsum(first) - 1
    uniq = pos[order[first]]
    n = len(uniq)
    acc = np.zeros((n, 3))
    for k in range(3):
        acc[:, k] = np.bincount(inverse, weights=normals[:, k], minlength=n)
    length = np.linalg.norm(acc, axis=1, keepdims=True)
    welded_faces = inverse[np.asarray(faces, dtype=np.int64)]
    fallback = np.zeros((n, 3))
    p = uniq.astype(np.float64)
    fn = np.cross(p[welded_faces[:, 1]] - p[welded_faces[:, 0]],
                  p[welded_faces[:, 2]] - p[welded_faces[:, 0]])
    for k in range(3):
        fallback[:, k] = np.bincount(welded_faces.ravel(), weights=np.repeat(fn[:, k], 3),
                                     minlength=n)
    use_fb = length[:, 0] < 1e-6
    acc[use_fb] = fallback[use_fb]
    length = np.linalg.norm(acc, axis=1, keepdims=True)
    nrm = np.divide(acc, length, out=np.tile([0.0, 0.0, 1.0], (n, 1)), where=length > 1e-20)
    return p, welded_faces, nrm, inverse


_MESH_ARRAYS = ("positions", "normals", "faces", "uv", "colors", "normals_given")


def crease_normals(data: MeshData) -> np.ndarray:
    """Each face's corner normals (F, 3, 3) with the vertices split along creases.

    Creases are edges sharper than the previewer's default smooth angle; the
    normals are the faces' angle-weighted ones around each fan of faces, or
    a file's own where it gives them.  The curvature fit uses these so that a
    crease (a box's edge, a scan's sharp rim) does not read as a tight
    cylinder whose direction then spreads over the flat faces around it: on a
    cube whose 8 corners share averaged normals (an STL), those normals, and
    the ones refinement interpolates from them, bend across every face.
    """
    from ..mesh.normals import DEFAULT_SMOOTH_ANGLE, build_topology, split_normals

    topo = data.topology if data.topology is not None else \
        build_topology(data.positions, data.faces)
    split = split_normals(data.faces, topo, DEFAULT_SMOOTH_ANGLE, data.normals,
                          getattr(data, "normals_given", None))
    return split.normals[split.faces]


def field_normals(faces: np.ndarray, corner_normals: np.ndarray, normals: np.ndarray
                  ) -> np.ndarray:
    """One normal per (welded) vertex that respects creases (V, 3): the corner normal
    of its largest fan of faces (the faces a crease does not cut it from).

    Inside a flat face of a box that is the face's own normal, while the file's
    averaged vertex normals (an STL's), interpolated over the face by refinement,
    tilt across all of it: projected onto those tilted planes, a direction fans
    out from the face's centre.  Where no crease passes, it is the vertex's
    normal.  ``normals`` (V, 3) fills vertices no face uses.
    """
    n_vert = len(normals)
    p_faces = np.asarray(faces, np.int64)
    cn = np.asarray(corner_normals, np.float64).reshape(-1, 3)
    vert = p_faces.reshape(-1)
    # Corners of one fan share their normal: group corners by (vertex, normal).
    bits = np.round(cn * 1024.0).astype(np.int64)
    order = np.lexsort((bits[:, 2], bits[:, 1], bits[:, 0], vert))
    key = np.column_stack([vert[order], bits[order]])
    start = np.ones(len(order), bool)
    start[1:] = np.any(key[1:] != key[:-1], axis=1)
    group = np.cumsum(start) - 1
    count = np.bincount(group)
    first = order[start]
    g_vert = vert[first]
    # Per vertex the fan with the most corners (the first such group: a fixed order).
    best = np.full(n_vert, -1, np.int64)
    rank = np.lexsort((np.arange(len(count)), -count, g_vert))
    keep = np.ones(len(rank), bool)
    keep[1:] = g_vert[rank[1:]] != g_vert[rank[:-1]]
    best[g_vert[rank[keep]]] = rank[keep]
    out = np.asarray(normals, np.float64).copy()
    has = best >= 0
    chosen = cn[first[best[has]]]
    length = np.linalg.norm(chosen, axis=1, keepdims=True)
    out[has] = np.where(length > 1e-12, chosen / np.maximum(length, 1e-30), out[has])
    return out


def chart_turn(smap: SurfaceMap, symmetry: int = 4
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """How far each face's shown chart turns from the field: a measure of the patches.

    Parameters
    ----------
    smap : SurfaceMap
    symmetry : int
        The field's: 4 (a cross field, the default direction's) folds turns to
        0..45 degrees, 2 (a line field) to 0..90.

    Returns
    -------
    turn : ndarray float64 (F,)
        Per face of ``smap.mesh``, the degrees between the u axis of the layer the
        previewer shows most of the face (its first drawn layer) and the face's
        field as the patch fit takes it (:func:`.lapped.face_field`).
    trusted : ndarray bool (F,)
        Faces whose field is their own: every corner from the face's side of any
        crease, the corners agreeing (to 0.9) and the face not degenerate.  Elsewhere
        the field says less and a chart may rightly leave it.
    own : ndarray int (F,)
        How many of each face's corners are from its side of any crease (0..3).
    """
    from .lapped import face_field

    data = smap.mesh
    pos, faces, nrm, _ = weld(data.positions, data.faces, data.normals)
    nrm = field_normals(faces, crease_normals(data), nrm)
    p = pos[faces].astype(np.float64)
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    normal, area = face_geometry(np.asarray(pos, np.float64), faces)
    # smap.directions is the welded field gathered back to the mesh's vertices.
    field_dir = np.zeros((len(pos), 3))
    field_dir[faces.reshape(-1)] = np.asarray(smap.directions, np.float64)[data.faces.reshape(-1)]
    fdir, agree, own_corner = face_field(pos, nrm, faces, normal, field_dir, symmetry)
    _, order, _ = smap.drawn_layers()
    uv = np.asarray(smap.uv, np.float64)[np.arange(len(faces)), :, order[:, 0], 0]
    grad_u = ((uv[:, 1] - uv[:, 0])[:, None] * np.cross(e2, normal)
              + (uv[:, 2] - uv[:, 0])[:, None] * np.cross(normal, e1)) \
        / np.maximum(2.0 * area, 1e-30)[:, None]
    across = np.cross(normal, fdir)
    angle = np.arctan2(np.einsum("fi,fi->f", grad_u, across), np.einsum("fi,fi->f", grad_u, fdir))
    period = 2.0 * np.pi / symmetry
    turn = np.degrees(np.abs((angle + 0.5 * period) % period - 0.5 * period))
    own = own_corner.sum(axis=1)
    trusted = (own == 3) & (agree > 0.9) & (area > 0.5e-12)
    return turn, trusted, own


# Peak memory of surface coordinates per face of the refined mesh: the growth of
# `tamgen render --uv surface`'s peak RSS from 100k to 400k faces (2.3-2.5 KB a face,
# the coordinates, their draw arrays and their upload); 5.24M faces took 12.3 GB.
SURFACE_BYTES_PER_FACE = 2600


def _compute(data: MeshData, spec: Any, seed: int,
             tick: Callable[[int], None]) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """(the map's arrays, its compact cache entry: render/surface/store.py)."""
    from tamgen.memory import check_memory

    from . import store as surface_store
    from .layers import visible_layers

    def check(n_faces: int) -> None:
        check_memory(f"surface coordinates for {n_faces:,} faces",
                     n_faces * SURFACE_BYTES_PER_FACE,
                     "simplify the mesh (fewer faces), or use --uv screen")

    check(len(data.faces))  # refinement only adds faces: refuse before it, too
    fine = refine(data, MAX_EDGE)
    check(len(fine.faces))
    pos, faces, nrm, inverse = weld(fine.positions, fine.faces, fine.normals)
    tick(1)
    edges = edge_list(faces)
    corners = crease_normals(fine)
    nrm = field_normals(faces, corners, nrm)
    field = direction_field(pos, nrm, faces, spec, edges=edges, corner_normals=corners)
    tick(1)
    lapped = lapped_coordinates(pos, nrm, faces, field.directions, field.curvature,
                                seed=seed, radius=PATCH_RADIUS, progress=tick, edges=edges,
                                symmetry=field.symmetry)
    mesh = {f"mesh_{k}": getattr(fine, k) for k in _MESH_ARRAYS
            if fine is not data and getattr(fine, k) is not None}
    full = {
        **mesh,
        "directions": field.directions[inverse],
        "reliability": field.reliability[inverse],
        "uv": lapped.uv,
        "distance": lapped.distance,
        "patch": lapped.patch,
        "estimated": np.array(field.estimated),
    }
    # The drawn arrays as a cache hit rebuilds them, so a first render and a later one
    # draw the same bits.
    entry, arrays = surface_store.pack(full, fine.faces, lapped.unknown_key,
                                       lapped.unknown_uv, lapped.unknown_distance,
                                       3.0 * BLEND_WIDTH, inverse, pos)
    order, count = visible_layers(arrays["drawn"], arrays["patch"])
    surface_store.set_layers(entry, order, count)
    arrays.update(order=order, count=count)
    return arrays, entry


def surface_map(mesh: Any, direction: str | Sequence[float] = "curvature", *, seed: int = 0,
                use_cache: bool = True,
                progress: Callable[[int], None] | None = None) -> SurfaceMap:
    """A mesh's hatching direction field and lapped-texture surface coordinates.

    Parameters
    ----------
    mesh : MeshData, trimesh.Trimesh, path or model name
        As :meth:`Scene.set_mesh` takes; not modified.  Arrays refer to the
        prepared (centred, unit-sphere) mesh's vertices and faces.
    direction : "curvature", "along", (x, y, z) or "X,Y,Z"
        The principal curvature directions, strokes across the form (around a tube)
        or along it, or a fixed model-space direction.
    seed : int
        Seed of the random patch placement.
    use_cache : bool
        Read and write the on-disk cache (``$XDG_CACHE_HOME/tamgen``).
    progress : callable, optional
        Called with a step count; :data:`STAGES` steps in all.

    Returns
    -------
    SurfaceMap
    """
    from tamgen import cache

    data = mesh if isinstance(mesh, MeshData) else resolve_mesh(mesh)
    spec = parse_direction(direction)
    tick = progress or (lambda n: None)
    params = {"direction": spec if isinstance(spec, str) else list(spec), "seed": int(seed),
              "radius": PATCH_RADIUS, "blend": BLEND_WIDTH, "max_edge": MAX_EDGE}
    key = cache.cache_key("surface", SURFACE_VERSION,
                          {"positions": data.positions, "faces": data.faces,
                           "normals": data.normals}, params)
    arrays = _load(key, data) if use_cache else None
    hit = arrays is not None
    if arrays is None:
        arrays, entry = _compute(data, spec, int(seed), tick)
        if use_cache:
            cache.store(key, entry)
    else:
        tick(STAGES)
    distance = arrays["distance"]
    return SurfaceMap(mesh=_mesh_of(arrays, data), directions=arrays["directions"],
                      reliability=arrays["reliability"],
                      uv=arrays["uv"], distance=distance, patch=arrays["patch"],
                      estimated=bool(arrays["estimated"]), direction=spec, from_cache=hit,
                      drawn=(distance, arrays["drawn"], arrays["order"], arrays["count"]))


def _load(key: str, data: MeshData) -> dict[str, np.ndarray] | None:
    """The map's arrays from the cache entry ``key``, or None (absent, corrupt, foreign)."""
    from tamgen import cache

    from . import store as surface_store

    entry = cache.load(key)
    if entry is None:
        return None
    try:
        if str(entry["format"]) != surface_store.FORMAT:
            return None
        mesh = _mesh_of(entry, data)
        arrays = surface_store.unpack(entry, mesh.faces, mesh.positions)
    except (KeyError, ValueError, TypeError, IndexError):
        return None
    return arrays if _valid(arrays, data) else None


def _mesh_of(arrays: dict[str, np.ndarray], data: MeshData) -> MeshData:
    """The (refined) mesh an entry's arrays refer to."""
    if "mesh_faces" not in arrays:
        return data
    return dataclasses.replace(data, topology=None,
                               **{k: arrays.get(f"mesh_{k}") for k in _MESH_ARRAYS})


def _valid(arrays: dict[str, np.ndarray], data: MeshData) -> bool:
    """An entry that has every array in the right shape and finite values."""
    try:
        mesh = _mesh_of(arrays, data)
    except TypeError:
        return False
    n_v, n_f = len(mesh.positions), len(mesh.faces)
    if mesh is not data and (mesh.normals.shape != (n_v, 3) or mesh.faces.shape != (n_f, 3)
                             or int(mesh.faces.max(initial=0)) >= n_v):
        return False
    shapes = {"directions": (n_v, 3), "reliability": (n_v,), "uv": (n_f, 3, LAYERS, 2),
              "distance": (n_f, 3, LAYERS), "drawn": (n_f, 3, LAYERS), "patch": (n_f, LAYERS),
              "order": (n_f, LAYERS), "count": (n_f,), "estimated": ()}
    try:
        return all(arrays[k].shape == s for k, s in shapes.items()) and \
            bool(np.isfinite(arrays["uv"]).all()) and \
            bool(np.isfinite(arrays["drawn"]).all()) and \
            bool(((arrays["count"] >= 1) & (arrays["count"] <= LAYERS)).all()) and \
            bool((np.sort(arrays["order"], axis=1) == np.arange(LAYERS)).all())
    except KeyError:
        return False


__all__ = ["MAX_EDGE", "STAGES", "SurfaceMap", "chart_turn", "crease_normals", "default_tiles",
           "field_normals", "first_hatch_angle", "hatch_rotation", "surface_map", "weld"]
