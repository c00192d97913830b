"""Drawing a surface map: its vertex columns, GPU buffers and programs, and how it is sampled.

:func:`surface_vertices` lays a :class:`~.mapping.SurfaceMap` out as the sketch
shader's ``SURFACE_UV`` path reads it, on the CPU: what :class:`SurfaceDraw`
uploads and what the glTF asset and the web export write, so that they draw the
same vertices.  :func:`surface_programs` compiles the sketch program for each
layer count; :func:`resolve_quality`, :func:`surface_filter` and
:func:`surface_anisotropy` choose the sampling for a GL context;
:func:`chart_tangents` gives the speed setting's vertex stage the charts'
tangents it finds the level from (``VERTEX_LOD``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..gl.program_set import ProgramSet
from . import SURFACE_QUALITIES
from .lapped import LAYERS

if TYPE_CHECKING:
    import moderngl

    from .mapping import SurfaceMap

# The footprint along the strokes may be this many times the footprint across them
# before the level of detail follows it (shaders/surface_sampling.glsl).
MAX_ANISOTROPY = 4.0
# The speed setting's one-layer faces (most of a mesh) take that level's scale from
# the vertex stage and fetch at implicit derivatives (shaders/surface_uv.glsl
# SURFACE_VERTEX_LOD): on llvmpipe 3 ms less of a 100k-face frame than the same
# level found per pixel and fetched at explicit derivatives.
VERTEX_LOD = True

_SOFTWARE_RENDERERS = ("llvmpipe", "softpipe", "swrast", "lavapipe")


def software_renderer(ctx: Any) -> bool:
    """Whether ``ctx`` rasterises on the CPU (llvmpipe and its kin)."""
    renderer = str(ctx.info.get("GL_RENDERER", "")).lower()
    return any(name in renderer for name in _SOFTWARE_RENDERERS)


def resolve_quality(quality: str, ctx: Any, interactive: bool = False) -> str:
    """``auto``: ``quality``, except ``speed`` for interactive frames on a software rasteriser.

    ``quality`` filters anisotropically (16x) where the GPU offers it, else blends two
    of the pack's levels over the middle half of each octave only
    (shaders/surface_sampling.glsl surfaceSharpTaps), reconstructs each level's texels
    with a cubic (five fetches where one is bilinear: strokes keep their width and their
    grain, shaders/surface_sampling.glsl SURFACE_SHARP), and blends a face's patch
    layers across a 1.5 px handover.  ``speed`` samples the nearest level bilinearly and
    reads, per pixel, one layer: one texture fetch of four texels per pixel.  On a GPU
    both cost next to nothing.  On llvmpipe a ``quality`` frame of the goblet costs about
    twice a ``speed`` one (``benchmarks/bench_render.py``): nothing beside a still
    image's process, too much for a window that turns the model (``interactive``:
    ``tamgen view``), where ``auto`` takes ``speed``.
    """
    if quality not in SURFACE_QUALITIES:
        raise ValueError(f"surface quality {quality!r}: choose {', '.join(SURFACE_QUALITIES)}")
    if quality != "auto":
        return quality
    return "speed" if interactive and software_renderer(ctx) else "quality"


def surface_anisotropy(ctx: Any, quality: str = "auto") -> float:
    """Anisotropic filtering for surface coordinates: 16x (or the driver's most) in the
    ``quality`` setting on a GPU; none in ``speed``, nor on a software rasteriser, whose
    anisotropic sampler costs minutes per frame (llvmpipe: 9.4 s for the goblet at
    1024x768, 141 Lambert frames)."""
    if resolve_quality(quality, ctx) != "quality" or software_renderer(ctx):
        return 1.0
    return float(min(16.0, ctx.info.get("GL_MAX_TEXTURE_MAX_ANISOTROPY", 16.0) or 16.0))


def surface_filter(quality: str, ctx: Any) -> tuple[int, int]:
    """The minification and magnification filters of the threshold map on surface
    coordinates for ``quality`` (the blend tone's textures stay trilinear)."""
    import moderngl

    if resolve_quality(quality, ctx) == "speed":
        return (moderngl.LINEAR_MIPMAP_NEAREST, moderngl.LINEAR)
    return (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)


_HASH_MULTIPLIER = np.uint64(0x9E3779B97F4A7C15)


# Rows from which the compiled pass is worth loading numba for (about a second).
_COMPILED_DEDUP_ROWS = 300_000


def unique_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct rows of a float32 (n, k) array and each row's index among them.

    As ``np.unique(rows, axis=0, return_inverse=True)`` up to the order of the
    distinct rows (a fixed order: first appearance for big arrays, within equal
    hashes for small ones); -0.0 and 0.0 are one value.  Big arrays (a million-face
    mesh's 3M corners) go through one compiled hashing pass
    (:func:`tamgen.render.surface.kernels.dedup_rows`: under a second, against 9 s
    for the numpy hash, sort and row check below, and 36 s for np.unique, which
    sorts the rows themselves); small ones stay in numpy, so that a warm render of
    a small mesh does not load numba.  ``rows`` is not modified.
    """
    return _unique_rows_of_own(np.array(rows, np.float32, order="C"))


def _unique_rows_of_own(data: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`unique_rows` of a C-contiguous float32 array the caller gives up: its -0.0
    become 0.0 in place (no second copy of a big mesh's rows)."""
    data += np.float32(0.0)   # -0 is 0
    first, inverse = _distinct_rows(data.view(np.uint32))
    return data[first], inverse


def _distinct_rows(bits: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct rows of a C-contiguous uint32 (n, k) array: (the row standing for
    each (m,), every row's index among them (n,)), in the fixed order of
    :func:`unique_rows`."""
    if len(bits) >= _COMPILED_DEDUP_ROWS:
        from .kernels import dedup_rows

        return dedup_rows(bits)
    h = np.zeros(len(bits), np.uint64)
    with np.errstate(over="ignore"):
        for j in range(bits.shape[1]):
            h ^= bits[:, j].astype(np.uint64)
            h *= _HASH_MULTIPLIER
            h ^= h >> np.uint64(29)
    order = np.argsort(h, kind="stable")
    sorted_h = h[order]
    first = np.ones(len(bits), bool)
    first[1:] = sorted_h[1:] != sorted_h[:-1]
    group = np.cumsum(first) - 1
    rep = order[first]
    if not np.array_equal(bits[order], bits[rep][group]):   # a collision: sort the rows
        _, rep, inverse = np.unique(bits, axis=0, return_index=True, return_inverse=True)
        return rep, inverse.reshape(-1)
    inverse = np.empty(len(bits), np.int64)
    inverse[order] = group
    return rep, inverse


def _vertex_classes(*per_vertex: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """Vertices alike in every one of ``per_vertex`` (V, k) arrays (a mesh may repeat a
    vertex): (each vertex's class (V,), the vertex standing for each class, the arrays
    as float32 with -0.0 as 0.0, so that their bits are what the classes compare)."""
    values = [np.asarray(a, np.float32).reshape(len(per_vertex[0]), -1) + np.float32(0.0)
              for a in per_vertex]
    first, inverse = _distinct_rows(np.ascontiguousarray(np.hstack(values)).view(np.uint32))
    return inverse, first, values


@dataclass(frozen=True)
class SurfaceVertices:
    """A surface map as the sketch shader's ``SURFACE_UV`` path reads it, on the CPU.

    What :class:`SurfaceDraw` uploads and what an exporter writes (the glTF
    asset): one triangle per face, its layers reordered so that those which
    can show come first, faces grouped by that count.

    Attributes
    ----------
    columns : dict of str to ndarray float32 (n_vertices, k)
        ``in_position``, ``in_normal``, ``in_uv``, ``in_color``, ``in_uv0`` ..
        ``in_uv2`` (model units), ``in_distance`` (the frayed distances the
        shader compares), plus any extra columns asked for.  Layers a
        triangle's program never reads are zero.
    index : ndarray int64 (3 T,)
        The triangles, in group order.
    groups : list of (layers, first index, index count)
    corner_normals : ndarray (3 F, 3)
        The shading normal of every face corner, in the mesh's face order.
    face : ndarray int64 (T,)
        The face of every triangle, in group order.
    layer_order : ndarray int64 (T, L)
        Each triangle's layers, those that can show first.
    """

    columns: dict[str, np.ndarray]
    index: np.ndarray
    groups: list[tuple[int, int, int]]
    corner_normals: np.ndarray
    face: np.ndarray
    layer_order: np.ndarray

    @property
    def n_vertices(self) -> int:
        return len(next(iter(self.columns.values())))


def surface_vertices(smap: SurfaceMap, corner_normals: np.ndarray | None = None,
                     extra: Callable[[np.ndarray, np.ndarray, np.ndarray], dict[str, np.ndarray]]
                     | None = None, triangles: Callable[..., Any] | None = None
                     ) -> SurfaceVertices:
    """The vertex columns, index and draw groups of a surface map (see :class:`SurfaceVertices`).

    Parameters
    ----------
    smap : SurfaceMap
    corner_normals : ndarray (3 F, 3), optional
        The shading normals of every face corner (split by a smoothing angle);
        the mesh's vertex normals by default.
    extra : callable, optional
        ``extra(face, layer_order, counts)`` -> more per-corner columns
        ``{name: (3 T, k)}`` for triangles in draw order (an exporter's own);
        they take part in the sharing of vertices.
    triangles : callable, optional
        :meth:`SurfaceDraw.triangles`'s signature: how faces become triangles.
    """
    data = smap.mesh
    distance, order_, counts_ = smap.drawn_layers()
    if corner_normals is None:  # else the shading normals of every corner, split or not
        corner_normals = data.normals[data.faces.reshape(-1)]
    corner_normals = np.asarray(corner_normals).reshape(-1, 3)
    if triangles is None:
        face, bary, layer_order, counts = np.arange(len(counts_)), None, order_, counts_
    else:
        face, bary, layer_order, counts = triangles(distance, order_, counts_)
    order = np.argsort(counts, kind="stable")
    face, layer_order, counts = face[order], layer_order[order], counts[order]
    bary = None if bary is None else bary[order]
    n = 3 * len(face)

    def drawn(at_face_corners: np.ndarray) -> np.ndarray:
        """Values at each drawn triangle's face corners (T, 3, ...), at its corners (n, ...)."""
        if bary is not None:
            at_face_corners = np.einsum("tvc,tc...->tv...", bary, at_face_corners)
        return at_face_corners.reshape(n, *at_face_corners.shape[2:])

    corners = data.faces[face]                                          # (T, 3)
    uv = data.uv if data.uv is not None else np.zeros((len(data.positions), 2), np.float32)
    colors = data.colors if data.colors is not None else \
        np.ones((len(data.positions), 3), np.float32)
    # Each drawn triangle's layers at its three corners, gathered in one step
    # (broadcast indices: no repeated copy of the layer order, no copy of the
    # map's rows before picking from them).  A big mesh's corners are millions
    # of rows, and every array allocated here costs its page faults once more.
    at = (face[:, None, None], np.arange(3)[None, :, None], layer_order[:, None, :])
    layer_uv = drawn(smap.uv[at])                                       # (n, L, 2)
    layer_distance = drawn(distance[at])                                # (n, L)
    # Layers a triangle's program never reads are zeroed, so that corners which
    # agree on everything read can share one vertex (fewer vertices shaded).
    unused = np.repeat(np.arange(LAYERS) >= counts[:, None], 3, axis=0)   # (n, L)
    layer_uv[unused] = 0.0
    layer_distance[unused] = 0.0
    per_corner = {
        "in_normal": drawn(corner_normals.reshape(-1, 3, 3)[face]),
        **{f"in_uv{k}": layer_uv[:, k, :] for k in range(LAYERS)},
        "in_distance": layer_distance,
    }
    if extra is not None:
        per_corner.update(extra(face, layer_order, counts))
    # What a corner takes from its vertex alone (position, base-colour uv, colour)
    # enters the rows compared as one word, the vertex's class (vertices alike in
    # all three share one): a face corner's own row is then 13 words, not 20.
    # Interpolated corners (``bary``) carry their own values instead.
    per_vertex = {"in_position": data.positions, "in_uv": uv, "in_color": colors}
    if bary is None:
        vertex_class, vertex_rep, vertex_values = _vertex_classes(*per_vertex.values())
        key_columns = {"class": vertex_class[corners].reshape(n, 1)}
    else:
        key_columns = {name: drawn(a[corners]) for name, a in per_vertex.items()}
    columns = {**key_columns, **per_corner}
    widths = np.cumsum([0] + [int(np.asarray(a).reshape(n, -1).shape[1])
                              for a in columns.values()])
    # One row of every column a corner carries, written in place: the rows are
    # this function's own, so the sharing pass may normalise them where they are.
    rows = np.empty((n, int(widths[-1])), np.float32)
    bits = rows.view(np.uint32)
    for (name, a), lo, hi in zip(columns.items(), widths[:-1], widths[1:], strict=True):
        if name == "class":
            bits[:, lo] = a[:, 0]
        else:
            rows[:, lo:hi] = np.asarray(a).reshape(n, -1)
            rows[:, lo:hi] += np.float32(0.0)   # -0 is 0
    names = list(columns)
    del columns, key_columns, per_corner, layer_uv, layer_distance
    first, inverse = _distinct_rows(bits)
    unique = rows[first]
    shared = {name: np.ascontiguousarray(unique[:, a:b])
              for name, a, b in zip(names, widths[:-1], widths[1:], strict=True)}
    if bary is None:
        rep = vertex_rep[shared.pop("class").view(np.uint32)[:, 0]]
        shared.update({name: values[rep] for name, values in zip(per_vertex, vertex_values,
                                                                 strict=True)})
    first_names = ("in_position", "in_normal", "in_uv", "in_color")
    shared = {**{name: shared.pop(name) for name in first_names}, **shared}
    ends = np.searchsorted(counts, np.arange(1, LAYERS + 1), side="right")
    starts = np.concatenate([[0], ends[:-1]])
    groups = [(k + 1, 3 * int(a), 3 * int(b - a))
              for k, (a, b) in enumerate(zip(starts, ends, strict=True)) if b > a]
    return SurfaceVertices(columns=shared, index=inverse.reshape(-1).astype(np.int64),
                           groups=groups, corner_normals=corner_normals, face=face,
                           layer_order=layer_order)


class SurfaceDraw:
    """GPU vertex buffers of a mesh drawn with surface coordinates (one vertex per corner).

    Each face is drawn once.  Its layers are reordered so that those which
    can show on it come first (:func:`tamgen.render.surface.layers.visible_layers`),
    and faces are stored grouped by that count: one draw call per group, with
    the sketch program compiled for that many layers, each pixel showing the
    nearest patch with a 1.5 px handover (shaders/surface_sampling.glsl).  A
    face inside one patch costs one TAM fetch per pixel, a face a border
    crosses one per layer; there is no second pass over the same pixels.

    Attributes
    ----------
    groups : list of (layers, first index, index count)
        The draw calls, fewest layers first.
    corner_normals : ndarray (3 F, 3)
        The shading normal of every face corner, in the mesh's face order.
    n_vertices : int
        Vertices in the buffers: corners that agree on every attribute their
        program reads share one.
    """

    def __init__(self, ctx: moderngl.Context, smap: SurfaceMap,
                 corner_normals: np.ndarray | None = None) -> None:
        self.ctx = ctx
        self.map = smap
        verts = surface_vertices(smap, corner_normals, triangles=self.triangles)
        self.corner_normals = verts.corner_normals
        self._buffers = {
            name: (ctx.buffer(np.ascontiguousarray(column).tobytes()), f"{column.shape[1]}f")
            for name, column in verts.columns.items()}
        index = verts.index.astype(np.int32)
        self._index = ctx.buffer(index.tobytes())
        # What the speed setting's chart tangents are made from, on its first use.
        self._tangent_source: tuple[np.ndarray, ...] | None = (
            verts.columns["in_position"], verts.columns["in_uv0"], index)
        self.n_vertices = verts.n_vertices
        self._vaos: dict[int, moderngl.VertexArray] = {}
        self.groups = verts.groups

    def triangles(self, distance: np.ndarray, layer_order: np.ndarray, counts: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray, np.ndarray]:
        """The triangles drawn: one per face, with the layers that can show on it.

        Parameters
        ----------
        distance : ndarray (F, 3, L)
            The frayed distances the shader compares.
        layer_order, counts : ndarray (F, L), (F,)
            From :func:`tamgen.render.surface.layers.visible_layers`.

        Returns
        -------
        face : ndarray int (T,)
            The face each triangle lies in.
        bary : ndarray (T, 3, 3) or None
            Each triangle corner's barycentric coordinates in its face (None: the
            face's own corners); every attribute is interpolated with them.
        layer_order, counts : ndarray (T, L), (T,)
            The layers each triangle's program reads, and how many.

        Cutting border faces along their borders, so that a thin strip alone
        pays for two layers, measured slower on llvmpipe: the extra triangles'
        setup and partly covered pixel blocks cost more than the fetches saved
        (``benchmarks/bench_surface_split.py`` cuts them through this method).
        """
        return np.arange(len(counts)), None, layer_order, counts

    def render(self, programs: ProgramSet) -> None:
        """Draw every face once: one call per layer count, with that count's program.

        Parameters
        ----------
        programs : ProgramSet
            ``programs.programs[k]`` is the sketch program compiled with
            ``SURFACE_LAYERS = k + 1`` (see :func:`surface_programs`), its
            uniforms set.

        Faces go in layer-count order, not front to back: on a closed mesh
        the scene culls back faces (Scene.draw), or about half the hidden
        side would be shaded, one TAM fetch per pixel, before the near side
        covers it.
        """
        import moderngl

        from .layers import BORDER_SOFT

        if "u_border_soft" in programs:
            programs["u_border_soft"].value = BORDER_SOFT
        if "u_max_anisotropy" in programs:
            programs["u_max_anisotropy"].value = MAX_ANISOTROPY
        if "u_stroke_across" in programs and "u_hatch_axis" in programs:
            # The field runs along the first hatch angle, (cos a, -sin a) in GL's
            # tile axes (surface_uv.glsl); across it is (sin a, cos a).
            c, s = programs["u_hatch_axis"].value
            programs["u_stroke_across"].value = (s, c)
        for layers, first, count in self.groups:
            prog = programs.programs[layers - 1]
            if "in_du0" in prog and "in_du0" not in self._buffers:
                self._upload_tangents()
            vao = self._vaos.get(prog.glo)
            if vao is None:
                content = [(buf, fmt, name) for name, (buf, fmt) in self._buffers.items()
                           if name in prog]
                vao = self.ctx.vertex_array(prog, content, index_buffer=self._index,
                                            index_element_size=4)
                self._vaos[prog.glo] = vao
            vao.render(moderngl.TRIANGLES, vertices=count, first=first)

    def _upload_tangents(self) -> None:
        """The ``in_du0`` buffer (:func:`chart_tangents` of layer 0) the speed setting's
        one-layer faces read (shaders/surface_uv.glsl SURFACE_VERTEX_LOD)."""
        assert self._tangent_source is not None
        du = chart_tangents(*self._tangent_source)
        self._buffers["in_du0"] = (self.ctx.buffer(du.tobytes()), "3f")
        self._tangent_source = None

    def release(self) -> None:
        for vao in self._vaos.values():
            vao.release()
        self._vaos.clear()
        for buf, _ in self._buffers.values():
            buf.release()
        self._buffers = {}
        self._index.release()


def chart_tangents(positions: np.ndarray, uv: np.ndarray, index: np.ndarray) -> np.ndarray:
    """Per vertex, the tangent along u of its chart: dp/du in model units, float32 (V, 3).

    Each triangle (``index``, three vertices a triangle) maps its chart's (u, v)
    linearly onto its plane; its dp/du is averaged into its corners weighted by
    its area.  Corners share a vertex only where their coordinates agree
    (:func:`surface_vertices`), so a vertex averages the triangles of one chart.
    Degenerate triangles (no area, or no extent in uv) add nothing; a vertex with
    none has the zero vector.  Inputs are not modified.
    """
    tri = np.asarray(index, np.int64).reshape(-1, 3)
    p = np.asarray(positions, np.float64)[tri]                  # (T, 3, 3)
    t = np.asarray(uv, np.float64)[tri]                         # (T, 3, 2)
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    a, b = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
    det = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    area = 0.5 * np.linalg.norm(np.cross(e1, e2), axis=1)
    ok = (np.abs(det) > 1e-20) & (area > 0.0)
    # p - p0 = [e1 e2] [a b]^-1 (uv - uv0): the first column of the inverse is
    # (b_v, -a_v) / det.
    du = (e1 * b[:, 1:2] - e2 * a[:, 1:2]) / np.where(ok, det, 1.0)[:, None]
    weighted = np.where(ok, area, 0.0)[:, None] * du
    total = np.zeros((len(positions), 3))
    weight = np.bincount(tri.reshape(-1), weights=np.repeat(np.where(ok, area, 0.0), 3),
                         minlength=len(positions))
    for k in range(3):
        total[:, k] = np.bincount(tri.reshape(-1), weights=np.repeat(weighted[:, k], 3),
                                  minlength=len(positions))
    return (total / np.where(weight > 0.0, weight, 1.0)[:, None]).astype(np.float32)


def surface_programs(ctx: moderngl.Context, defines: dict[str, Any], *,
                     quality: str = "quality", anisotropic: bool = False) -> ProgramSet:
    """The sketch program compiled for faces blending 1, 2 and 3 patch layers.

    ``quality`` (see :func:`resolve_quality`): ``speed`` reads each pixel's nearest
    layer bilinearly, ``quality`` reconstructs it with a cubic and blends the layers
    across a narrow handover; ``anisotropic``:
    the textures are filtered anisotropically, so the level follows GL's own footprint.
    """
    from ..gl.programs import build_program

    speed = quality != "quality" and not anisotropic and VERTEX_LOD
    extra = {"SURFACE_QUALITY": int(quality == "quality"),
             "SURFACE_ANISOTROPIC": int(bool(anisotropic)),
             "SURFACE_VERTEX_LOD": int(speed)}
    return ProgramSet([build_program(ctx, "sketch", {**defines, **extra, "SURFACE_LAYERS": k})
                       for k in range(1, LAYERS + 1)])


__all__ = ["MAX_ANISOTROPY", "SurfaceDraw", "SurfaceVertices", "chart_tangents", "resolve_quality",
           "software_renderer", "surface_anisotropy", "surface_filter", "surface_programs",
           "surface_vertices", "unique_rows"]
