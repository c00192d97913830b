"""The glTF asset of a pack on a mesh: the mesh as sketch shading draws it, the pack, the options.

Layout of the ``.glb`` (the vendor extension :data:`EXTENSION`, listed in
``extensionsUsed`` only, so that any viewer shows the mesh with the plain
fallback material and ignores the rest):

* one mesh, in the previewer's model space (centred, inside the unit
  sphere, ``--up`` turned to +Y, as glTF has it), one primitive per number
  of patch layers that can show on its faces (1, 2, 3), each with its own
  material (``extensions.TAMGEN_hatching.surface_layers``): the triangles
  and vertices :func:`tamgen.render.surface.draw.surface_vertices` gives the
  previewer, normals split by the smoothing angle;
* per vertex: ``POSITION``, ``NORMAL``, the mesh's own UVs as ``TEXCOORD_0``
  (when it has them), ``COLOR_0`` (when it has colours), each layer's
  surface coordinates as the next ``TEXCOORD_n`` (in TAM tiles, glTF's
  convention: v down the image), ``_TAMGEN_DISTANCE`` (per layer, the
  frayed distance beyond the nearest patch that the previewer compares per
  pixel: the nearest layer shows, with a handover ``border_soft`` wide) and
  ``_TAMGEN_WEIGHTS`` (a soft cross-fade of the layers summing to 1, for an
  engine that blends them instead);
* every level of the pack as a PNG image in Praun's packed-rgb layout
  (tone t = channel ``"rgb"[t % 3]`` of image ``t // 3``): the mip chain is
  the pack's own, never to be regenerated;
* the threshold map (Webb et al. 2002: when each stroke turns on between two
  tones), per level and tone interval a PNG of each texel's stroke number and
  the strokes' span tables as little-endian uint16 views (what the previewer
  and the web viewer sample, see :mod:`tamgen.threshold`), and the measured tones.

With ``uv="mesh"`` the mesh's own UVs are the hatching coordinates and the
asset has one primitive, drawn with the smoothing angle's normals.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tamgen import __version__
from tamgen.ownership import SIGNATURE
from tamgen.pack import Pack

from ..errors import RenderError
from ..mesh.data import MeshData
from .glb import ELEMENT_ARRAY_BUFFER, GlbBuilder

EXTENSION = "TAMGEN_hatching"
EXTENSION_VERSION = 1
UV_MODES = ("surface", "mesh")
GENERATOR = f"tamgen {__version__}"
DEFAULT_UV_REPEAT = 4.0  # Scene.uv_repeat
FALLBACK_COLOR = [0.8, 0.8, 0.8, 1.0]


@dataclass(frozen=True)
class GltfOptions:
    """What shaped the asset (``tamgen export --format gltf`` options).

    Attributes
    ----------
    uv : {"surface", "mesh"}
    direction : "curvature", "along" or (x, y, z)
    tiles : float or None
        TAM tiles across the model's diameter; None: one texel about one
        pixel at zoom 1 and 1024x768 (the previewer's default).
    smooth_angle : float or None
    up : str
    uv_repeat : float
        ``uv="mesh"``: tile repeats per unit of UV.
    """

    uv: str = "surface"
    direction: Any = "curvature"
    tiles: float | None = None
    smooth_angle: float | None = None
    up: str = "y"
    uv_repeat: float = DEFAULT_UV_REPEAT


@dataclass
class GltfAsset:
    """A built asset: the ``.glb`` bytes and what a user should know about it."""

    data: bytes
    faces: int
    vertices: int
    source_faces: int
    notes: list[str] = field(default_factory=list)
    primitives: list[dict[str, int]] = field(default_factory=list)


def _f32(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype="<f4")


def _unit_normals(n: np.ndarray) -> np.ndarray:
    """float32 normals of unit length to float32 precision (the validator checks them)."""
    n = np.asarray(n, np.float64)
    length = np.linalg.norm(n, axis=1, keepdims=True)
    out = np.divide(n, length, out=np.tile([0.0, 1.0, 0.0], (len(n), 1)), where=length > 1e-12)
    return _f32(out)


def _gltf_uv(uv: np.ndarray) -> np.ndarray:
    """GL texture coordinates (t up the image) in glTF's convention (v down)."""
    out = np.array(uv, dtype=np.float64)
    out[:, 1] = 1.0 - out[:, 1]
    return _f32(out)


def _pack_images(b: GlbBuilder, pack: Pack, tick: Any) -> list[list[int]]:
    from tamgen.export.manifest import png_bytes
    from tamgen.export.packed_rgb import n_images, pack_level

    images = []
    for k in range(n_images(pack.n_tones)):
        row = []
        for m in range(pack.n_levels):
            row.append(b.image(png_bytes(pack_level(pack, k, m)),
                               f"{pack.name} tones {3 * k}-{min(3 * k + 2, pack.n_tones - 1)} "
                               f"level {m}"))
            tick(1)
        images.append(row)
    return images


def _thresholds(b: GlbBuilder, pack: Pack) -> list[list[dict[str, int]]] | None:
    from tamgen.errors import PackError
    from tamgen.export.manifest import png_bytes
    from tamgen.threshold import cached_threshold, span_tables

    try:
        tmap = cached_threshold(pack)
    except PackError:
        return None  # tones that do not nest have no threshold map: blend only
    levels = []
    for m, spans in enumerate(tmap.spans):
        intervals = []
        for k in range(spans.shape[0]):
            index, start, end = span_tables(spans[k])
            rgb = np.stack([index >> 8, index & 0xFF, np.zeros_like(index)], axis=-1)
            intervals.append({
                "index": b.image(png_bytes(rgb.astype(np.uint8)),
                                 f"{pack.name} threshold interval {k} level {m}"),
                "start": b.view(start.astype("<u2").tobytes()),
                "end": b.view(end.astype("<u2").tobytes())})
        levels.append(intervals)
    return levels


def pack_record(b: GlbBuilder, pack: Pack, tick: Any) -> dict[str, Any]:
    """The extension's ``pack``: images, threshold views and tones, stored in ``b``."""
    from tamgen.tone_map import ToneMap, measured_tones

    measured = [float(v) for v in measured_tones(pack)]
    thresholds = _thresholds(b, pack)
    return {
        "name": pack.name,
        "tones": pack.n_tones,
        "sizes": [int(s) for s in pack.sizes],
        "layout": "packed-rgb: tone t is channel 'rgb'[t % 3] of images[t // 3]; "
                  "images[k][m] is level m (the mip chain, never regenerated); texel 1 = "
                  "paper, 0 = ink, linear data (no sRGB decode); REPEAT, "
                  "LINEAR_MIPMAP_LINEAR",
        "images": _pack_images(b, pack, tick),
        "measured": measured,
        "tone_map": list(ToneMap(tuple(measured)).tones),
        "thresholds": thresholds,
        "threshold_format": None if thresholds is None else (
            "thresholds[m][k]: level m, interval k (tone k-1, or paper, to tone k). "
            "index: an image whose R and G are the high and low byte of each texel's "
            "stroke number (top row first); start, end: bufferViews of uint16 "
            "little-endian tables, the stroke's span of the interval (x 65535). At "
            "fraction f of the interval the texel shows mix(tone k-1, tone k, "
            "clamp((f - start) / (end - start), 0, 1)); see tamgen.threshold"),
    }


def _direction_json(direction: Any) -> Any:
    return direction if isinstance(direction, str) else [float(v) for v in direction]


def build_asset(pack: Pack, mesh: MeshData, options: GltfOptions, *,
                progress: Any = None) -> GltfAsset:
    """The ``.glb`` of ``pack`` on the prepared ``mesh`` (see the module docstring).

    Parameters
    ----------
    pack : Pack
    mesh : MeshData
        Prepared as the previewer prepares it (read, centred, turned by ``options.up``).
    options : GltfOptions
    progress : callable, optional
        Called with step counts: :data:`tamgen.render.surface.STAGES` for the
        surface map, then one per image.

    Raises
    ------
    RenderError
        The mesh has no faces, or ``uv="mesh"`` and the mesh has no UVs.
    """
    from ..mesh.normals import shading_mesh

    tick = progress or (lambda n: None)
    if options.uv not in UV_MODES:
        raise RenderError(f"unknown uv mode {options.uv!r}; choose surface or mesh")
    if mesh.n_faces == 0:
        raise RenderError(f"{mesh.name} has no faces; a glTF asset needs a triangle mesh")
    p = np.asarray(mesh.positions, np.float64)[np.asarray(mesh.faces, np.int64)]
    if not (np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1) > 1e-12).any():
        raise RenderError(f"every face of {mesh.name} is degenerate (no area: its corners lie "
                          "on a line or a point), so it has no surface to hatch; give a mesh "
                          "with real faces")
    closed = bool(mesh.topology is not None and mesh.topology.closed)
    b = GlbBuilder()
    notes: list[str] = []
    ext: dict[str, Any] = {"version": EXTENSION_VERSION, "uv": options.uv}
    opts: dict[str, Any] = {"up": options.up, "smooth_angle": options.smooth_angle}
    has_uv = mesh.uv is not None
    if options.uv == "surface":
        primitives, surface, extra_notes = _surface_primitives(b, pack, mesh, options, tick)
        notes += extra_notes
        ext["surface"] = surface
        opts.update(direction=_direction_json(surface.pop("direction")),
                    tiles=surface["tiles"], tiles_default=options.tiles is None,
                    hatch_angle=surface["hatch_angle"], seed=0)
        if options.tiles is None:
            from ..surface.mapping import REFERENCE_FRAME

            # The frame the default tiles put one texel on about one pixel of: a viewer
            # scales them to its own (tam-gltf.js), as the previewer does.
            opts["tiles_frame"] = list(REFERENCE_FRAME)
        n_vertices, n_faces, source = surface.pop("n_vertices"), surface.pop("n_faces"), \
            mesh.n_faces
    else:
        if not has_uv:
            raise RenderError(f"{mesh.name} has no texture coordinates; export it with "
                              "--uv surface (lapped coordinates) instead")
        drawn = shading_mesh(mesh, options.smooth_angle)
        attributes = {
            "POSITION": b.accessor(_f32(drawn.positions), bounds=True),
            "NORMAL": b.accessor(_unit_normals(drawn.normals)),
            "TEXCOORD_0": b.accessor(_gltf_uv(drawn.uv)),
        }
        if drawn.colors is not None:
            attributes["COLOR_0"] = b.accessor(_f32(drawn.colors))
        primitives = [{"attributes": attributes, "layers": 0,
                       "indices": _indices(b, drawn.faces.reshape(-1), len(drawn.positions))}]
        opts["uv_repeat"] = float(options.uv_repeat)
        n_vertices, n_faces, source = len(drawn.positions), drawn.n_faces, mesh.n_faces
        tick(6)
    ext["options"] = opts
    ext["pack"] = pack_record(b, pack, tick)
    ext["mesh"] = {"name": mesh.name, "closed": closed, "source_faces": int(source),
                   "faces": int(n_faces), "vertices": int(n_vertices),
                   "space": "the previewer's model space: centred, scaled into the unit "
                            "sphere, the --up axis turned to +Y"}
    materials, gl_primitives = [], []
    for prim in primitives:
        material = {
            "name": f"{pack.name} hatching" + (f" ({prim['layers']} layers)"
                                               if prim["layers"] else ""),
            "pbrMetallicRoughness": {"baseColorFactor": FALLBACK_COLOR, "metallicFactor": 0.0,
                                     "roughnessFactor": 1.0},
            "doubleSided": not closed,
            "extensions": {EXTENSION: {"surface_layers": prim["layers"]}},
        }
        materials.append(material)
        gl_primitives.append({"attributes": prim["attributes"], "indices": prim["indices"],
                              "material": len(materials) - 1, "mode": 4})
    document = {
        # The mark's blank digest is filled in once the file is written (atomic_file
        # seals it), so `--force` replaces the file only while it is unchanged.
        "asset": {"version": "2.0", "generator": GENERATOR, "extras": {"written_by": SIGNATURE}},
        "extensionsUsed": [EXTENSION],
        "extensions": {EXTENSION: ext},
        "scene": 0,
        "scenes": [{"name": mesh.name, "nodes": [0]}],
        "nodes": [{"name": mesh.name, "mesh": 0}],
        "meshes": [{"name": mesh.name, "primitives": gl_primitives}],
        "materials": materials,
    }
    return GltfAsset(data=b.glb(document), faces=int(n_faces), vertices=int(n_vertices),
                     source_faces=int(source), notes=notes,
                     primitives=[{"layers": p["layers"], "triangles": p["triangles"]}
                                 for p in primitives if "triangles" in p])


def _proper(tri: np.ndarray) -> np.ndarray:
    """Triangles (n, 3) with three distinct vertices."""
    return (tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 0] != tri[:, 2])


def _indices(b: GlbBuilder, index: np.ndarray, n_vertices: int) -> int:
    kind = "<u2" if n_vertices < 65536 else "<u4"
    tri = np.asarray(index).reshape(-1, 3)
    index = tri[_proper(tri)].reshape(-1)
    return b.accessor(np.ascontiguousarray(index, dtype=kind), target=ELEMENT_ARRAY_BUFFER)


def _surface_primitives(b: GlbBuilder, pack: Pack, mesh: MeshData, options: GltfOptions,
                        tick: Any) -> tuple[list[dict[str, Any]], dict[str, Any], list[str]]:
    from ..mesh.normals import shading_mesh
    from ..surface.direction_field import DEFAULT_DIRECTION, parse_direction
    from ..surface.draw import surface_vertices
    from ..surface.lapped import LAYERS
    from ..surface.layers import BORDER_SOFT
    from ..surface.mapping import default_tiles, first_hatch_angle, hatch_rotation, surface_map

    notes = []
    spec = parse_direction(options.direction)
    smap = surface_map(mesh, spec, progress=tick)
    if not smap.estimated:
        axis = ",".join(f"{v:g}" for v in DEFAULT_DIRECTION)
        notes.append(f"note: the curvature of {mesh.name} cannot be estimated (flat, "
                     f"degenerate or too few faces); strokes follow the fixed direction {axis}")
    # The shading normals of the mesh the coordinates refer to, as Scene.surface_map takes them.
    shaded = shading_mesh(smap.mesh, options.smooth_angle)
    corner_normals = shaded.normals[shaded.faces.reshape(-1)]
    weights = smap.layer_weights()

    def soft_weights(face: np.ndarray, layer_order: np.ndarray, counts: np.ndarray
                     ) -> dict[str, np.ndarray]:
        w = np.take_along_axis(weights[face], np.repeat(layer_order[:, None, :], 3, axis=1),
                               axis=2)                                     # (T, 3, L)
        w = np.where(np.arange(LAYERS)[None, None, :] >= counts[:, None, None], 0.0, w)
        total = w.sum(axis=-1, keepdims=True)
        w = np.where(total > 0, w / np.where(total > 0, total, 1.0), [1.0, 0.0, 0.0])
        return {"weights": w.reshape(-1, LAYERS)}

    verts = surface_vertices(smap, corner_normals, extra=soft_weights)
    tiles = default_tiles(pack.sizes[0]) if options.tiles is None else float(options.tiles)
    if not (math.isfinite(tiles) and tiles > 0):
        raise RenderError(f"tiles {options.tiles} must be a positive number")
    angle = first_hatch_angle(pack)
    to_tiles = 0.5 * tiles * hatch_rotation(angle)
    c = verts.columns
    attributes = {"POSITION": b.accessor(_f32(c["in_position"]), bounds=True),
                  "NORMAL": b.accessor(_unit_normals(c["in_normal"]))}
    slot = 0
    if mesh.uv is not None and smap.mesh.uv is not None:
        attributes["TEXCOORD_0"] = b.accessor(_gltf_uv(c["in_uv"]))
        slot = 1
    if smap.mesh.colors is not None:
        attributes["COLOR_0"] = b.accessor(_f32(c["in_color"]))
    layer_names = []
    for k in range(LAYERS):
        st = c[f"in_uv{k}"].astype(np.float64) @ to_tiles.T
        st[:, 1] = -st[:, 1]  # glTF's v runs down the image: the tiles repeat, so v = -t
        name = f"TEXCOORD_{slot + k}"
        attributes[name] = b.accessor(_f32(st))
        layer_names.append(name)
    attributes["_TAMGEN_DISTANCE"] = b.accessor(_f32(c["in_distance"]))
    attributes["_TAMGEN_WEIGHTS"] = b.accessor(_f32(c["weights"]))
    n_vertices = verts.n_vertices
    kind = "<u2" if n_vertices < 65536 else "<u4"
    # Triangles whose corners are one vertex draw nothing (zero-area faces of a
    # scan): left out, as glTF's validator asks.
    groups, kept = [], []
    for layers, first, count in verts.groups:
        tri = verts.index[first:first + count].reshape(-1, 3)
        tri = tri[_proper(tri)]
        if len(tri):
            groups.append((layers, sum(len(k) for k in kept), 3 * len(tri)))
            kept.append(tri.reshape(-1))
    index = np.ascontiguousarray(np.concatenate(kept) if kept else np.zeros(0), dtype=kind)
    view = b.view(index.tobytes(), ELEMENT_ARRAY_BUFFER)
    primitives = []
    for layers, first, count in groups:
        acc = b.accessor(index[first:first + count], view=view, offset=first * index.itemsize,
                         count=count, target=None)
        primitives.append({"attributes": attributes, "indices": acc, "layers": layers,
                           "triangles": count // 3})
    if not primitives:
        raise RenderError(f"{mesh.name} has no faces to draw; a glTF asset needs triangles")
    surface = {
        "layers": layer_names,
        "distance": "_TAMGEN_DISTANCE",
        "weights": "_TAMGEN_WEIGHTS",
        "border_soft": BORDER_SOFT,
        "coordinates": "TAM tiles, glTF convention (v down the image); layer k of a "
                       "primitive with surface_layers L is read for k < L only",
        "tiles": tiles,
        "hatch_angle": angle,
        "estimated": bool(smap.estimated),
        "patches": smap.n_patches,
        "direction": spec,
        "n_vertices": n_vertices,
        "n_faces": len(index) // 3,
    }
    return primitives, surface, notes


__all__ = ["EXTENSION", "GENERATOR", "UV_MODES", "GltfAsset", "GltfOptions", "build_asset"]
