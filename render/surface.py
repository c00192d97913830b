"""Surface coordinates for hatching: the direction field plus lapped patches, cached.

:func:`surface_map` is the public entry point: it returns a mesh's line
field and its lapped-texture coordinates (two layers per face corner),
computing them once per mesh and parameters and caching them on disk (see
:mod:`tamgen.cache`).  :class:`SurfaceDraw` holds the GPU buffers the
sketch shader's ``SURFACE_UV`` path reads.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from . import camera
from .direction_field import direction_field, parse_direction
from .lapped import BLEND_WIDTH, PATCH_RADIUS, lapped_coordinates
from .meshes import MeshData, resolve_mesh

if TYPE_CHECKING:
    import moderngl

# Bump when the field or the patches change, so cached entries are recomputed.
SURFACE_VERSION = "1"
REFERENCE_FRAME = (1024, 768)
STAGES = 6  # progress steps reported by surface_map


@dataclass(frozen=True)
class SurfaceMap:
    """A mesh's hatching direction field and lapped-texture surface coordinates.

    Attributes
    ----------
    directions : ndarray, float32 (V, 3)
        Unit tangent line field per vertex of the mesh (sign meaningless).
    reliability : ndarray, float32 (V,)
        How much each vertex's curvature estimate was trusted (0..1).
    uv : ndarray, float32 (F, 3, 2, 2)
        ``uv[face, corner, layer]`` in model units: u along the field, v
        across it.  Layer 0 is the face's nearest patch, layer 1 the
        runner-up it blends into at patch borders.
    delta : ndarray, float32 (F, 3)
        Per corner, distance to layer 0's patch minus distance to layer 1's:
        layer 0's weight is ``smoothstep(blend_width, -blend_width, delta)``.
    patch : ndarray, int32 (F, 2)
        Patch of each face's two layers.
    estimated : bool
        False when the curvature could not be estimated and the fixed default
        direction was used instead.
    direction : "curvature" or (x, y, z)
    blend_width : float
    from_cache : bool
    """

    directions: np.ndarray
    reliability: np.ndarray
    uv: np.ndarray
    delta: np.ndarray
    patch: np.ndarray
    estimated: bool
    direction: Any
    blend_width: float = BLEND_WIDTH
    from_cache: bool = False

    @property
    def n_patches(self) -> int:
        return int(self.patch.max()) + 1 if self.patch.size else 0

    def layer_weights(self) -> np.ndarray:
        """Per-corner weight (F, 3) of layer 0 (the shader evaluates it per pixel)."""
        t = np.clip((self.blend_width - self.delta) / (2.0 * self.blend_width), 0.0, 1.0)
        return t * t * (3.0 - 2.0 * t)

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


def default_tiles(tile_px: int) -> float:
    """Tiles across the model that make one texel about one pixel at zoom 1 and 1024x768."""
    w, h = REFERENCE_FRAME
    d = camera.camera_distance(w, h, 1.0)
    f = 1.0 / math.tan(math.radians(camera.FOV_Y_DEG) / 2.0)
    px_per_unit = 0.5 * h * f / d  # at the model's centre, facing the viewer
    return 2.0 * px_per_unit / float(tile_px)


def weld(positions: np.ndarray, faces: np.ndarray, normals: np.ndarray
         ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One vertex per position: (positions, faces, normals, original -> welded index)."""
    pos = np.ascontiguousarray(positions, dtype=np.float32)
    uniq, inverse = np.unique(pos, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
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


def _compute(data: MeshData, spec: Any, seed: int,
             tick: Callable[[int], None]) -> dict[str, np.ndarray]:
    pos, faces, nrm, inverse = weld(data.positions, data.faces, data.normals)
    tick(1)
    field = direction_field(pos, nrm, faces, spec)
    tick(1)
    lapped = lapped_coordinates(pos, nrm, faces, field.directions, field.curvature,
                                seed=seed, radius=PATCH_RADIUS, progress=tick)
    return {
        "directions": field.directions[inverse],
        "reliability": field.reliability[inverse],
        "uv": lapped.uv,
        "delta": lapped.delta,
        "patch": lapped.patch,
        "estimated": np.array(field.estimated),
    }


def surface_map(mesh: Any, direction: str | Sequence[float] = "curvature", *, seed: int = 0,
                use_cache: bool = True,
                progress: Callable[[int], None] | None = None) -> SurfaceMap:
    """A mesh's hatching direction field and lapped-texture surface coordinates.

    Parameters
    ----------
    mesh : MeshData, trimesh.Trimesh, path or model name
        As :meth:`Scene.set_mesh` takes; not modified.  Arrays refer to the
        prepared (centred, unit-sphere) mesh's vertices and faces.
    direction : "curvature" or (x, y, z) or "X,Y,Z"
        Principal curvature directions, or a fixed model-space direction.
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
    params = {"direction": spec if spec == "curvature" else list(spec), "seed": int(seed),
              "radius": PATCH_RADIUS, "blend": BLEND_WIDTH}
    key = cache.cache_key("surface", SURFACE_VERSION,
                          {"positions": data.positions, "faces": data.faces,
                           "normals": data.normals}, params)
    arrays = cache.load(key) if use_cache else None
    hit = arrays is not None and _valid(arrays, data)
    if not hit:
        arrays = _compute(data, spec, int(seed), tick)
        if use_cache:
            cache.store(key, arrays)
    else:
        tick(STAGES)
    assert arrays is not None
    return SurfaceMap(directions=arrays["directions"], reliability=arrays["reliability"],
                      uv=arrays["uv"], delta=arrays["delta"], patch=arrays["patch"],
                      estimated=bool(arrays["estimated"]), direction=spec, from_cache=hit)


def _valid(arrays: dict[str, np.ndarray], data: MeshData) -> bool:
    """An entry that has every array in the right shape and finite values."""
    n_v, n_f = len(data.positions), data.n_faces
    shapes = {"directions": (n_v, 3), "reliability": (n_v,), "uv": (n_f, 3, 2, 2),
              "delta": (n_f, 3), "patch": (n_f, 2), "estimated": ()}
    try:
        return all(arrays[k].shape == s for k, s in shapes.items()) and \
            bool(np.isfinite(arrays["uv"]).all()) and bool(np.isfinite(arrays["delta"]).all())
    except KeyError:
        return False


class SurfaceDraw:
    """GPU vertex buffers of a mesh drawn with surface coordinates (one vertex per corner)."""

    def __init__(self, ctx: moderngl.Context, data: MeshData, smap: SurfaceMap,
                 corner_normals: np.ndarray | None = None) -> None:
        self.ctx = ctx
        self.map = smap
        corners = data.faces.reshape(-1)
        n = len(corners)
        if corner_normals is None:  # else the shading normals of every corner, split or not
            corner_normals = data.normals[corners]
        uv = data.uv if data.uv is not None else np.zeros((len(data.positions), 2), np.float32)
        colors = data.colors if data.colors is not None else \
            np.ones((len(data.positions), 3), np.float32)
        arrays = {
            "in_position": (data.positions[corners], "3f"),
            "in_normal": (corner_normals, "3f"),
            "in_uv": (uv[corners], "2f"),          # base-colour texture modulation
            "in_color": (colors[corners], "3f"),
            "in_uv0": (smap.uv[:, :, 0, :].reshape(n, 2), "2f"),
            "in_uv1": (smap.uv[:, :, 1, :].reshape(n, 2), "2f"),
            "in_delta": (smap.delta.reshape(n), "1f"),
        }
        self._buffers = {name: (ctx.buffer(np.ascontiguousarray(a, np.float32).tobytes()), fmt)
                         for name, (a, fmt) in arrays.items()}
        self._vaos: dict[int, moderngl.VertexArray] = {}
        self.n_vertices = n

    def render(self, prog: moderngl.Program) -> None:
        import moderngl

        vao = self._vaos.get(prog.glo)
        if vao is None:
            content = [(buf, fmt, name) for name, (buf, fmt) in self._buffers.items()
                       if name in prog]
            vao = self.ctx.vertex_array(prog, content)
            self._vaos[prog.glo] = vao
        vao.render(moderngl.TRIANGLES, vertices=self.n_vertices)

    def release(self) -> None:
        for vao in self._vaos.values():
            vao.release()
        self._vaos.clear()
        for buf, _ in self._buffers.values():
            buf.release()
        self._buffers = {}


__all__ = ["STAGES", "SurfaceDraw", "SurfaceMap", "default_tiles", "first_hatch_angle",
           "hatch_rotation", "surface_map"]
