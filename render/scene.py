"""``Scene``: one mesh, one pack, a camera and a light, rendered to pixels.

A frame is two passes into a multisampled framebuffer: the shaded mesh
(sketch, toon or plain Lambert), then the edge lines as screen-space quads,
hidden-line tested against the mesh's depth.  Silhouettes are found on the
CPU each frame by a brute-force walk of the mesh's edge table and chained
into polylines with mitred joints (render/chains.py).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from tamgen.threshold import DEFAULT_RAMP
from tamgen.tone_map import DEFAULT_TONE, TONE_MODES, ToneMap, measured_tones

from . import camera, settings
from .colors import RGB, ColorLike, parse_color, parse_ramp
from .errors import RenderError
from .gl.context import flush, max_samples, offscreen_context
from .gl.program_set import ProgramSet
from .gl.programs import build_program
from .lines import chains
from .lines.edges import EdgeTable, build_edge_table
from .lines.visibility import GpuDepthProbe, build_probe_program
from .materials.textures import (
    PackTextures,
    ramp_texture,
    upload_base_color,
    upload_pack,
    upload_thresholds,
)
from .mesh.data import MeshData
from .mesh.meshes import check_up, orient, resolve_mesh
from .mesh.normals import check_smooth_angle, shading_mesh
from .surface.direction_field import direction_setting
from .surface.mapping import SurfaceDraw, SurfaceMap, surface_anisotropy, surface_programs

if TYPE_CHECKING:
    import moderngl

    from tamgen.pack import Pack

MODES = ("sketch", "toon", "lambert")
UV_MODES = ("screen", "mesh", "surface")
DEFAULT_TOON_COLOR = "#e0a040"
_TAM_UNIT0, _BASE_UNIT, _RAMP_UNIT, _DEPTH_UNIT = 0, 9, 10, 11
_CORNERS = np.array([[0, -1], [0, 1], [1, -1], [1, 1]], dtype=np.float32)


def _set(prog: moderngl.Program, name: str, value: Any) -> None:
    """Set a uniform if the compiled program kept it (drivers drop unused ones)."""
    if name in prog:
        member = prog[name]
        if isinstance(value, bytes):
            member.write(value)
        elif isinstance(value, tuple) and len(value) == 1 and member.array_length == 1:
            member.value = value[0]  # a one-element array (a one-tone pack) takes a scalar
        else:
            member.value = value


def _unit(rgb: RGB) -> tuple[float, float, float]:
    return rgb[0] / 255.0, rgb[1] / 255.0, rgb[2] / 255.0


class Scene:
    """A mesh, a pack, a camera and a light that render to numpy images.

    Parameters
    ----------
    width, height : int
        Frame size in pixels.
    samples : int
        Multisamples per pixel (clamped to what the driver allows; 0 = none).
    ctx : moderngl.Context, optional
        The context to draw with; the shared offscreen EGL context by default.

    Attributes
    ----------
    mode : {"sketch", "toon", "lambert"}
        Pen-and-ink/pencil hatching with the pack, cartoon shading, or plain
        Lambert shading (the benchmark baseline).
    light : (float, float)
        Light (azimuth, elevation) in degrees: azimuth 0 = from the viewer,
        +90 = from the viewer's right; elevation up from the horizontal.
    rotation : (float, float)
        Model (yaw, pitch) in degrees.
    up : {"y", "z", "x", "-y", "-z", "-x"}
        The model axis drawn pointing up (default ``"y"``, glTF's convention;
        scans and CAD files are often ``"z"``).
    zoom : float
        Camera zoom; 1 fits the model's bounding sphere in the frame.
    silhouettes, boundaries : bool
        Draw silhouette edges / open-boundary edges.
    creases : float or None
        Also draw edges whose dihedral angle exceeds this many degrees.
    line_width : float
        Line width in pixels.
    depth_scaled_lines : bool
        Thin lines with distance (Lake et al.) instead of a uniform width.
    line_color, background, paper, ink : colour
        ``#RRGGBB``, a CSS name or an (r, g, b) triple; ``background`` None
        means the paper colour.
    ambient : float
        Light intensity of surfaces turned away from the light (0..1).
    per_pixel : bool
        Sketch and toon: light per pixel instead of per vertex (toon shadow
        edges then follow smooth curves instead of triangle edges).
    smooth_angle : float or None
        Split normals at edges sharper than this many degrees: 0 = flat
        faces, 180 = smooth everywhere.  None (default) keeps the normals a
        mesh file carries and splits the rest at 30 degrees, Blender's auto
        smooth default.  Inside-out closed meshes are flipped on reading and
        faces seen from behind are lit from the viewer's side.
    uv : {"screen", "mesh"}
        Sketch: screen-space planar texture coordinates or the mesh's own UVs.
        Sketch: light per pixel instead of per vertex.
    tone : {"threshold", "blend"}
        Sketch: one fetch of the pack's threshold map per pixel (Webb et al.
        2002: continuous tone, crisp strokes) or Praun's blend of the two
        bracketing tones.
    contrast : float
        Sketch: exponent on the light intensity before it becomes darkness
        (1 = linear; above 1 for darker shadows).
    texture_tone : bool
        Sketch: the mesh's vertex colours and base-colour texture darken the
        tone by their luminance, per pixel.
    uv : {"screen", "mesh", "surface"}
        Sketch: screen-space planar texture coordinates, the mesh's own UVs, or
        lapped-texture surface coordinates along a direction field (computed
        once per mesh and cached on disk; see :meth:`surface_map`).
    direction : "curvature" or (x, y, z)
        Sketch, surface UVs: strokes follow the principal direction of largest
        curvature, or a fixed model-space direction (``(0, 1, 0)`` = vertical).
    tiles : float or None
        Sketch, surface UVs: TAM tiles across the model's bounding-sphere
        diameter; None makes one texel about one pixel at zoom 1 and 1024x768.
    stroke_scale : float
        Sketch, screen UVs: on-screen pixels per texel of the pack's finest level.
    uv_repeat : float
        Sketch, mesh UVs: tile repeats per unit of UV.
    ramp : colours or None
        Toon: colours lit first, a ramp image, or None for a ramp made from
        ``color`` (or the mesh's colours) and ``shadow``.
    color : colour or None
        Toon: the material colour, overriding the mesh's own.
    threshold : float
        Toon, 2-band ramps: light intensity where lit turns into shadow.
    shadow : float
        Toon: brightness of the shadow band relative to the lit colour.
    last_line_count : int
        Read only: edges in the line sets of the last frame drawn.
    last_line_runs : dict of str to list of chains.Run
        Read only: the visible, chained and cleaned lines of each set
        (``silhouettes``, ``creases``, ``boundaries``) of the last frame, in
        window pixels: exactly what the line pass drew (the SVG writer's lines).

    A value an attribute cannot take raises ``ValueError`` where it is assigned.
    A Scene is a context manager: ``with Scene() as scene:`` releases it at the end.
    """

    # Checked on assignment (render/settings.py), so a mistake fails where it is made.
    mode = settings.choice(MODES)
    uv = settings.choice(UV_MODES)
    direction = settings.Checked(direction_setting)
    tiles = settings.number(0.0, low_open=True, optional=True)
    tone = settings.choice(TONE_MODES)
    contrast = settings.number(0.0, low_open=True)
    light = settings.pair()
    rotation = settings.pair()
    zoom = settings.number(0.0, low_open=True)
    line_width = settings.number(0.0, low_open=True)
    stroke_scale = settings.number(0.0, low_open=True)
    ambient = settings.number(0.0, 1.0)
    threshold = settings.number(0.0, 1.0, low_open=True, high_open=True)
    creases = settings.number(0.0, 180.0, optional=True)
    line_color, paper, ink = settings.color(), settings.color(), settings.color()
    background, color = settings.color(optional=True), settings.color(optional=True)

    def __init__(self, width: int = 1024, height: int = 768, *, samples: int = 4,
                 ctx: moderngl.Context | None = None) -> None:
        self.ctx = ctx if ctx is not None else offscreen_context()
        self._wanted_samples = samples
        self.width, self.height = int(width), int(height)
        self._targets: dict[str, Any] | None = None
        self._programs: dict[tuple, moderngl.Program] = {}
        self._vaos: dict[int, moderngl.VertexArray] = {}
        self._mesh: MeshData | None = None
        self._shaded: MeshData | None = None
        self._gpu_angle: float | None = None
        self._mesh_as_given: MeshData | None = None
        self._up = "y"
        self._gpu: dict[str, Any] = {}
        self._edges: EdgeTable | None = None
        self._crease_cache: tuple[float, np.ndarray] | None = None
        self._pack: Pack | None = None
        self._pack_tex: PackTextures | None = None
        self._ramp_tex: moderngl.Texture | None = None
        self._ramp_key: Any = None
        self._threshold_tex: moderngl.Texture | None = None
        self._base_tex: moderngl.Texture | None = None
        self._pack_tones: tuple[float, ...] = ()
        self._lines: dict[str, Any] = {}
        self._released = False
        self._surface: SurfaceDraw | None = None
        self.last_line_count = 0
        self.last_line_runs: dict[str, list[chains.Run]] = {}
        self.notes: list[str] = []  # things a user should know, e.g. a fallback taken

        self.mode = "sketch"
        self.light: tuple[float, float] = (30.0, 30.0)
        self.rotation: tuple[float, float] = (0.0, 15.0)
        self.zoom = 1.0
        self.silhouettes = True
        self.boundaries = False
        self.creases: float | None = None
        self.line_width = 2.0
        self.depth_scaled_lines = False
        self.line_color: ColorLike = "#000000"
        self.background: ColorLike | None = None
        self.paper: ColorLike = "#ffffff"
        self.ink: ColorLike = "#000000"
        self.ambient = 0.1
        self.per_pixel = False
        self.smooth_angle: float | None = None
        self.tone = DEFAULT_TONE
        self.contrast = 1.0
        self.texture_tone = True
        self.uv = "screen"
        self.stroke_scale = 1.0
        self.uv_repeat = 4.0
        self.direction: Any = "curvature"
        self.tiles: float | None = None
        self.ramp: Any = None
        self.color: ColorLike | None = None
        self.threshold = 0.5
        self.shadow = 0.55

    # ----------------------------------------------------------------- inputs

    @property
    def mesh(self) -> MeshData | None:
        """The current mesh (normalised copy), or None."""
        return self._mesh

    @property
    def edges(self) -> EdgeTable | None:
        """The current mesh's edge table, or None."""
        return self._edges

    @property
    def up(self) -> str:
        """The model axis drawn pointing up: ``y`` (glTF's convention, the default),
        ``z`` (most scans and CAD files), ``x``, ``-y``, ``-z`` or ``-x``."""
        return self._up

    @up.setter
    def up(self, value: str) -> None:
        if check_up(value) == self._up:
            return
        self._up = value
        if self._mesh_as_given is not None:
            self.set_mesh(self._mesh_as_given)

    @property
    def pack(self) -> Pack | None:
        """The current pack, or None."""
        return self._pack

    def set_mesh(self, mesh: Any) -> MeshData:
        """Use a mesh: a trimesh object, a file path, a bundled model name or MeshData.

        Parameters
        ----------
        mesh : trimesh.Trimesh, trimesh.Scene, str, path-like or MeshData
            Not modified; it is copied, centred and scaled into the unit sphere,
            and turned so that its :attr:`up` axis points up.

        Returns
        -------
        MeshData
            The prepared copy.
        """
        self._check_alive()
        self._mesh_as_given = resolve_mesh(mesh)
        data = orient(self._mesh_as_given, self._up)
        self._release_mesh()
        self._mesh = data
        self._edges = build_edge_table(data.positions, data.faces)
        self._crease_cache = None
        return data

    @property
    def shaded_mesh(self) -> MeshData | None:
        """The mesh as drawn: vertices split by :attr:`smooth_angle` (see render.normals)."""
        if self._mesh is None:
            return None
        return self._upload_mesh()

    def _upload_mesh(self) -> MeshData:
        """Upload the mesh split for the current smoothing angle, once per angle."""
        assert self._mesh is not None
        angle = self.smooth_angle
        if angle is not None:
            try:
                angle = check_smooth_angle(angle)
            except ValueError as exc:
                raise RenderError(str(exc)) from None
        if self._gpu and self._gpu_angle == angle:
            return self._shaded
        data = shading_mesh(self._mesh, angle)
        self._release_mesh()
        ctx = self.ctx
        n = len(data.positions)
        colors = data.colors if data.colors is not None else np.ones((n, 3), np.float32)
        uv = data.uv if data.uv is not None else np.zeros((n, 2), np.float32)
        self._gpu = {
            "in_position": (ctx.buffer(data.positions.tobytes()), "3f"),
            "in_normal": (ctx.buffer(data.normals.tobytes()), "3f"),
            "in_uv": (ctx.buffer(np.ascontiguousarray(uv).tobytes()), "2f"),
            "in_color": (ctx.buffer(np.ascontiguousarray(colors).tobytes()), "3f"),
            "index": ctx.buffer(data.faces.tobytes()),
        }
        if data.base_color is not None:
            self._base_tex = upload_base_color(ctx, data.base_color)
        self._shaded, self._gpu_angle = data, angle
        return data

    def set_pack(self, pack: Pack | str | os.PathLike) -> Pack:
        """Use a tonal art map for sketch shading.

        Parameters
        ----------
        pack : tamgen.Pack, path-like or str
            A loaded pack, a pack folder, or the name of a bundled pack.

        Returns
        -------
        tamgen.Pack
        """
        from tamgen.pack import Pack as PackType

        self._check_alive()
        if not isinstance(pack, PackType):
            from tamgen.bundled import resolve_pack
            from tamgen.pack import load_pack

            pack = load_pack(resolve_pack(str(pack)))
        textures = upload_pack(self.ctx, pack)
        if self._pack_tex is not None:
            self._pack_tex.release()
        self._release_thresholds()
        self._pack, self._pack_tex = pack, textures
        self._pack_tones = tuple(measured_tones(pack))  # once, not every frame
        return pack

    def pack_textures(self) -> PackTextures | None:
        """The GPU textures of the current pack (for inspection and tests)."""
        return self._pack_tex

    def surface_map(self, progress: Any = None) -> SurfaceMap:
        """The current mesh's direction field and surface coordinates for ``direction``.

        Computed on first use (or read from the on-disk cache) and kept until
        the mesh or the direction changes.  ``progress`` is called with step
        counts (:data:`render.surface.STAGES` in all).
        """
        from .surface.direction_field import DEFAULT_DIRECTION, parse_direction
        from .surface.mapping import surface_map

        if self._mesh is None:
            self.set_mesh("goblet")
        assert self._mesh is not None
        spec = parse_direction(self.direction)
        if self._surface is None or self._surface.map.direction != spec:
            smap = surface_map(self._mesh, spec, progress=progress)
            if self._surface is not None:
                self._surface.release()
                self._surface = None
            # The shading normals of the mesh the coordinates refer to, split by
            # the smoothing angle as the other modes draw them.
            shaded = self._upload_mesh()
            if smap.mesh is not self._mesh:
                shaded = shading_mesh(smap.mesh, self._gpu_angle)
            self._surface = SurfaceDraw(self.ctx, smap, shaded.normals[shaded.faces.reshape(-1)])
            if not smap.estimated:
                axis = ",".join(f"{v:g}" for v in DEFAULT_DIRECTION)
                self.notes.append(f"note: the curvature of {self._mesh.name} cannot be "
                                  "estimated (flat, degenerate or too few faces); strokes "
                                  f"follow the fixed direction {axis}")
        return self._surface.map

    def resize(self, width: int, height: int) -> None:
        """Change the frame size."""
        if (int(width), int(height)) != (self.width, self.height):
            self.width, self.height = int(width), int(height)
            self._release_targets()

    # ----------------------------------------------------------------- frame

    def silhouette_edges(self) -> np.ndarray:
        """Indices (into ``edges.edges``) of the silhouette edges of the current view."""
        if self._edges is None:
            raise RenderError("no mesh set; call set_mesh first")
        _, _, eye, _ = camera.view_setup(self.width, self.height, *self._rotation(),
                                         float(self.zoom))
        return self._edges.silhouettes(eye)

    def line_sets(self, eye: np.ndarray) -> dict[str, np.ndarray]:
        """Edge indices of every line set drawn this frame, seen from ``eye``.

        Keys ``silhouettes``, ``creases``, ``boundaries`` (those switched on);
        an edge in several sets is kept only in the first of them.
        """
        et = self._edges
        assert et is not None
        sets: dict[str, np.ndarray] = {}
        if self.silhouettes:
            sets["silhouettes"] = et.silhouettes(eye)
        if self.creases is not None:
            angle = float(self.creases)
            if self._crease_cache is None or self._crease_cache[0] != angle:
                self._crease_cache = (angle, et.creases(angle))
            sets["creases"] = self._crease_cache[1]
        if self.boundaries and len(et.boundary):
            sets["boundaries"] = et.boundary
        seen = np.zeros(0, np.int64)
        for name, ids in sets.items():
            sets[name] = np.setdiff1d(ids, seen) if len(seen) else ids
            seen = np.union1d(seen, ids)
        return sets

    def line_segments(self, eye: np.ndarray) -> np.ndarray:
        """End points (n, 6) of every edge to draw this frame, seen from ``eye``."""
        sets = self.line_sets(eye)
        if not sets:
            return np.zeros((0, 6), np.float32)
        assert self._edges is not None
        return self._edges.segments(np.sort(np.concatenate(list(sets.values()))))

    def render(self) -> np.ndarray:
        """Draw one frame and read it back.

        Returns
        -------
        ndarray (height, width, 3) uint8
            Top row first.
        """
        targets = self.draw()
        self.ctx.copy_framebuffer(targets["resolve"], targets["fbo"])
        data = targets["resolve"].read(components=3, alignment=1)
        img = np.frombuffer(data, dtype=np.uint8).reshape(self.height, self.width, 3)
        return img[::-1].copy()

    def draw(self, screen: moderngl.Framebuffer | None = None) -> dict[str, Any]:
        """Draw one frame into the scene's multisampled framebuffer.

        Parameters
        ----------
        screen : moderngl.Framebuffer, optional
            Also resolve the frame into this framebuffer (a window's screen).

        Returns
        -------
        dict
            The scene's framebuffers (``fbo``, ``resolve``), for reading back.
        """
        import moderngl

        self._check_alive()
        if self._mesh is None:
            self.set_mesh("goblet")
        self._upload_mesh()
        if self.mode not in MODES:
            raise RenderError(f"unknown mode {self.mode!r}; choose one of {', '.join(MODES)}")
        ctx = self.ctx
        targets = self._ensure_targets()
        w, h = self.width, self.height
        zoom = float(self.zoom)
        if not zoom > 0.0:
            raise RenderError(f"zoom {self.zoom} must be positive")
        mv, proj, eye, _ = camera.view_setup(w, h, *self._rotation(), zoom)
        paper = parse_color(self.paper)
        background = parse_color(self.background) if self.background is not None else paper

        targets["fbo"].use()
        ctx.viewport = (0, 0, w, h)
        bg = _unit(background)
        targets["fbo"].clear(bg[0], bg[1], bg[2], 1.0, depth=1.0)
        topo = self._mesh.topology
        if topo is not None and topo.closed:
            # Closed, outward-wound shells never show a back face: skipping them
            # spares shading the hidden side wherever it is drawn first.
            ctx.enable_only(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
            ctx.front_face, ctx.cull_face = "ccw", "back"
        else:
            ctx.enable_only(moderngl.DEPTH_TEST)
        prog = self._mesh_program()
        _set(prog, "u_mv", camera.gl_matrix(mv))
        _set(prog, "u_proj", camera.gl_matrix(proj))
        _set(prog, "u_normal_matrix", camera.gl_matrix(mv[:3, :3]))
        az, el = self._pair(self.light, "light")
        _set(prog, "u_light", tuple(camera.light_direction(az, el)))
        ambient = float(self.ambient)
        if not 0.0 <= ambient <= 1.0:
            raise RenderError(f"ambient {ambient} is outside 0..1")
        _set(prog, "u_ambient", ambient)
        self._mode_uniforms(prog, paper)
        if self.mode == "sketch" and self.uv == "surface":
            self.surface_map()
            assert self._surface is not None
            self._surface.render(prog)
        else:
            self._vao(prog).render(moderngl.TRIANGLES)

        et = self._edges
        assert et is not None
        if self.silhouettes or self.creases is not None or self.boundaries:
            flush(ctx)  # the mesh rasterises while the CPU finds and chains the lines
        sets = self.line_sets(eye)
        self.last_line_count = int(sum(len(ids) for ids in sets.values()))
        self.last_line_runs = {}
        if self.last_line_count:
            # Chained, cut to what the depth shows and cleaned of hooks (render/chains.py).
            lines = chains.frame_lines(et.points, et.edges, sets, mv, proj,
                                       self._depth_probe(targets), float(self.line_width))
            self.last_line_runs = lines.runs
            if len(lines.instances):
                self._draw_lines(lines.instances)
        if screen is not None:
            ctx.copy_framebuffer(screen, targets["fbo"])
        return targets

    # ----------------------------------------------------------------- internals

    def _rotation(self) -> tuple[float, float]:
        return self._pair(self.rotation, "rotation")

    @staticmethod
    def _pair(value: Sequence[float], what: str) -> tuple[float, float]:
        try:
            a, b = (float(v) for v in value)
        except (TypeError, ValueError):
            raise RenderError(f"{what} must be two numbers, got {value!r}") from None
        return a, b

    def _mode_uniforms(self, prog: moderngl.Program, paper: RGB) -> None:
        if self.mode == "sketch":
            tex = self._pack_tex
            assert tex is not None
            scale = float(self.stroke_scale)
            if scale <= 0:
                raise RenderError(f"stroke scale {scale} must be positive")
            scale *= self.depth_scale()
            filt = self._tam_filter(scale)
            # Surfaces seen at a grazing angle are sampled anisotropically.
            aniso = surface_anisotropy(self.ctx) if self.uv == "surface" else 1.0
            tone_map = ToneMap(self._pack_tones, float(self.contrast))
            for name, value in tone_map.uniforms().items():
                _set(prog, name, value)
            if self._base_tex is not None:
                self._base_tex.use(location=_BASE_UNIT)
                _set(prog, "u_base_color", _BASE_UNIT)
            if self.tone == "threshold":
                thresholds = self._thresholds()
                if thresholds.filter != filt:
                    thresholds.filter = filt
                if thresholds.anisotropy != aniso:
                    thresholds.anisotropy = aniso
                thresholds.use(location=_TAM_UNIT0)
                _set(prog, "u_thresholds", _TAM_UNIT0)
                _set(prog, "u_tam_ramp", DEFAULT_RAMP)
                _set(prog, "u_tam_max_level", float(tex.n_levels - 1))
            for k, t in enumerate(tex.textures if self.tone == "blend" else ()):
                if t.filter != filt:
                    t.filter = filt
                if t.anisotropy != aniso:
                    t.anisotropy = aniso
                t.use(location=_TAM_UNIT0 + k)
            if "u_tam" in prog:
                member = prog["u_tam"]
                units = [_TAM_UNIT0 + k for k in range(len(tex.textures))]
                # The driver may shrink the array to the samplers actually used.
                n = member.array_length
                member.value = units[:n] if n > 1 else units[0]
            _set(prog, "u_viewport", (float(self.width), float(self.height)))
            _set(prog, "u_tile_px", tex.tile_px * scale)
            # Scale about the model's centre on screen (the view centre), so that
            # zooming shrinks the hatching with the model instead of sliding it.
            _set(prog, "u_uv_origin", (0.5 * self.width, 0.5 * self.height))
            _set(prog, "u_uv_repeat", float(self.uv_repeat))
            if self.uv == "surface":
                self._surface_uniforms(prog, tex.tile_px)
            _set(prog, "u_paper", _unit(paper))
            _set(prog, "u_ink", _unit(parse_color(self.ink)))
        elif self.mode == "toon":
            ramp, use_vertex = self._ramp_colors()
            key = ramp.tobytes()
            if self._ramp_key != key:
                if self._ramp_tex is not None:
                    self._ramp_tex.release()
                # Stored shadow first: the texture coordinate is the light intensity.
                self._ramp_tex = ramp_texture(self.ctx, ramp[::-1])
                self._ramp_key = key
            assert self._ramp_tex is not None
            self._ramp_tex.use(location=_RAMP_UNIT)
            _set(prog, "u_ramp", _RAMP_UNIT)
            _set(prog, "u_bands", len(ramp))
            threshold = float(self.threshold)
            if not 0.0 < threshold < 1.0:
                raise RenderError(f"toon threshold {threshold} must lie strictly between 0 and 1")
            _set(prog, "u_threshold", threshold)
            _set(prog, "u_use_vertex_color", 1.0 if use_vertex else 0.0)
        else:
            _set(prog, "u_paper", _unit(paper))
            _set(prog, "u_ink", _unit(parse_color(self.ink)))

    def _surface_uniforms(self, prog: moderngl.Program, tile_px: int) -> None:
        import math

        from .surface.lapped import BLEND_WIDTH
        from .surface.mapping import default_tiles, first_hatch_angle

        tiles = default_tiles(tile_px) if self.tiles is None else float(self.tiles)
        if not tiles > 0:
            raise RenderError(f"tiles {self.tiles} must be positive")
        angle = math.radians(first_hatch_angle(self._pack))
        _set(prog, "u_uv_scale", 0.5 * tiles)  # the model's diameter is 2 units
        _set(prog, "u_hatch_axis", (math.cos(angle), math.sin(angle)))
        _set(prog, "u_blend", BLEND_WIDTH)

    def depth_scale(self) -> float:
        """How much the screen-space hatching shrinks with the model's distance.

        Texture coordinates are planar in screen space and scaled with depth:
        the reference distance is where zoom 1 puts the model, and a model
        twice as far gets coordinates twice as dense, so GL samples the pack's
        next coarser level: strokes keep their pixel width and their spacing
        on screen while the model shrinks, as the seed's distance-scaled planar
        coordinates do.  Nearer than the reference the scale stays 1: the
        finest level is never magnified, so strokes never grow.
        """
        if self.uv != "screen":
            return 1.0
        # zoom is the inverse of the distance relative to the reference one.
        return min(1.0, float(self.zoom))

    def _tam_filter(self, scale: float) -> tuple[int, int]:
        """Trilinear, unless GL would provably sample level 0 at every pixel.

        Screen-space coordinates advance exactly ``1 / (tile * scale)`` per
        pixel, so GL's level of detail is ``log2(1 / scale)`` everywhere; at
        ``scale >= 1`` that is <= 0, i.e. magnification from level 0 whatever
        the minification filter.  There the mip machinery only costs time
        (about a tenth of a frame on llvmpipe), so plain LINEAR is used: the
        pixels are identical (tested).  Mesh UVs and smaller strokes get the
        trilinear filter over the pack's own levels.
        """
        import moderngl

        if self.uv == "screen" and scale >= 1.0:
            return (moderngl.LINEAR, self.tam_mag_filter(scale))
        return (moderngl.LINEAR_MIPMAP_LINEAR, self.tam_mag_filter(scale))

    def threshold_reads_one_texel(self) -> bool:
        """Whether every pixel reads exactly one texel centre of level 0 (see tam_mag_filter).

        There one fetch of the threshold map is exact; elsewhere the shader filters
        the thresholded results (tamSampleThresholdFiltered), since thresholding
        filtered thresholds would shift the tone.
        """
        import moderngl

        scale = float(self.stroke_scale) * self.depth_scale()
        return self.tam_mag_filter(scale) == moderngl.NEAREST

    def tam_mag_filter(self, scale: float) -> int:
        """NEAREST where every pixel samples a texel centre of level 0, else LINEAR.

        At ``scale == 1`` with screen coordinates centred on an even frame, pixel
        ``i`` reads texel ``i - width / 2`` at its centre, where LINEAR returns
        that texel alone: NEAREST gives the same pixels (tested) with a quarter
        of the texel reads, about a tenth of a frame on llvmpipe.
        """
        import moderngl

        centred = self.width % 2 == 0 and self.height % 2 == 0
        if self.uv == "screen" and scale == 1.0 and centred:
            return moderngl.NEAREST
        return moderngl.LINEAR

    def _ramp_colors(self) -> tuple[np.ndarray, bool]:
        """(ramp colours lit first, whether the mesh's colours tint it)."""
        if self.ramp is not None:
            return parse_ramp(self.ramp), False
        shadow = float(self.shadow)
        if self.color is None and self._mesh is not None and self._mesh.colors is not None:
            grey = np.array([[255, 255, 255], [round(255 * shadow)] * 3], dtype=np.uint8)
            return grey, True
        lit = np.array(parse_color(self.color if self.color is not None else DEFAULT_TOON_COLOR),
                       dtype=np.float64)
        return np.stack([lit, lit * shadow]).round().astype(np.uint8), False

    def _mesh_program(self) -> moderngl.Program | ProgramSet:
        if self.mode == "sketch":
            if self._pack_tex is None:
                self.set_pack("pencil")
            assert self._pack_tex is not None
            if self.uv not in UV_MODES:
                raise RenderError(f"unknown uv mode {self.uv!r}; choose screen, mesh or surface")
            mesh_uv = self.uv == "mesh"
            if mesh_uv and self._mesh is not None and self._mesh.uv is None:
                raise RenderError(f"{self._mesh.name} has no texture coordinates; "
                                  "use uv 'screen' (screen-space coordinates)")
            if self.tone not in TONE_MODES:
                raise RenderError(f"unknown tone mode {self.tone!r}; choose threshold or blend")
            modulate = self._modulation()
            surface_uv = self.uv == "surface"
            # Back-side tones only for meshes whose back faces can show.
            topo = self._mesh.topology if self._mesh is not None else None
            two_sided = topo is None or not topo.closed
            exact = self.threshold_reads_one_texel()
            key = ("sketch", self._pack_tex.n_tones, bool(self.per_pixel), mesh_uv, self.tone,
                   modulate, surface_uv, two_sided, exact)
            defines = {"TAM_TONES": self._pack_tex.n_tones, "PER_PIXEL": int(bool(self.per_pixel)),
                       "MESH_UV": int(mesh_uv), "TONE_THRESHOLD": int(self.tone == "threshold"),
                       "MODULATE": modulate, "SURFACE_UV": int(surface_uv),
                       "TWO_SIDED": int(two_sided), "THRESHOLD_EXACT": int(exact)}
        elif self.mode == "toon":
            key = ("toon", bool(self.per_pixel))
            defines = {"PER_PIXEL": int(bool(self.per_pixel))}
        else:
            key, defines = (self.mode,), {}
        if key not in self._programs:
            surface = self.mode == "sketch" and self.uv == "surface"
            self._programs[key] = surface_programs(self.ctx, defines) if surface else \
                build_program(self.ctx, key[0], defines)
        return self._programs[key]

    def tone_inputs(self) -> tuple[int, moderngl.Texture | None]:
        """(MODULATE define, base-colour texture): what a pass repeating the sketch tone needs."""
        return self._modulation(), self._base_tex

    def _modulation(self) -> int:
        """MODULATE define: 0 off, 1 vertex colours, 2 vertex colours and base-colour texture."""
        mesh = self._mesh
        if not self.texture_tone or mesh is None:
            return 0
        if self._base_tex is not None and mesh.uv is not None:
            return 2
        return 1 if mesh.colors is not None else 0

    def _thresholds(self) -> moderngl.Texture:
        """The current pack's threshold map on the GPU, derived or cached, on first use."""
        if self._threshold_tex is None:
            from tamgen.threshold import cached_threshold

            assert self._pack is not None
            self._threshold_tex = upload_thresholds(self.ctx, cached_threshold(self._pack))
        return self._threshold_tex

    def _release_thresholds(self) -> None:
        if self._threshold_tex is not None:
            self._threshold_tex.release()
            self._threshold_tex = None

    def _vao(self, prog: moderngl.Program) -> moderngl.VertexArray:
        vao = self._vaos.get(prog.glo)
        if vao is None:
            content = [(buf, fmt, name) for name, (buf, fmt) in
                       ((k, v) for k, v in self._gpu.items() if k != "index") if name in prog]
            vao = self.ctx.vertex_array(prog, content, self._gpu["index"],
                                        index_element_size=4)
            self._vaos[prog.glo] = vao
        return vao

    def _depth_probe(self, targets: dict[str, Any]) -> GpuDepthProbe:
        """The frame's depth for cutting line runs, tested where the samples are."""
        msaa = targets["samples"] > 0
        key = ("line_visibility", msaa)
        probe = self._lines.get("probe")
        if probe is None or probe.program is not self._programs.get(key):
            if probe is not None:
                probe.release()
            if key not in self._programs:
                self._programs[key] = build_probe_program(self.ctx, msaa)
            probe = self._lines["probe"] = GpuDepthProbe(self.ctx, targets["depth"],
                                                         self._programs[key])
        probe.use_depth(targets["depth"])
        return probe

    def _draw_lines(self, segments: np.ndarray) -> None:
        """Draw run segments, (n, 16) window ``prev, p0, p1, next`` (render/chains.py)."""
        import moderngl

        ctx = self.ctx
        targets = self._ensure_targets()
        msaa = targets["samples"] > 0
        key = ("lines", msaa)
        if key not in self._programs:
            self._programs[key] = build_program(ctx, "lines", {"MSAA": int(msaa)})
        prog = self._programs[key]
        lines = self._lines
        need = segments.nbytes
        if lines.get("prog") is not prog or lines["capacity"] < need:
            for name in ("vao", "inst"):
                if name in lines:
                    lines[name].release()
            capacity = max(need, 1 << 16, 2 * lines.get("capacity", 0))
            if "corners" not in lines:
                lines["corners"] = ctx.buffer(_CORNERS.tobytes())
            lines["inst"] = ctx.buffer(reserve=capacity, dynamic=True)
            lines["vao"] = ctx.vertex_array(prog, [
                (lines["corners"], "2f", "in_corner"),
                (lines["inst"], "4f 4f 4f 4f/i", "in_prev", "in_p0", "in_p1", "in_next"),
            ])
            lines["capacity"], lines["prog"] = capacity, prog
        lines["inst"].write(segments.tobytes())

        width = float(self.line_width)
        if width <= 0:
            raise RenderError(f"line width {width} must be positive")
        targets["lines"].use()
        ctx.enable_only(moderngl.NOTHING)  # the hidden-line test is in the shader
        targets["depth"].use(location=_DEPTH_UNIT)
        _set(prog, "u_depth", _DEPTH_UNIT)
        _set(prog, "u_viewport", (float(self.width), float(self.height)))
        _set(prog, "u_half_width", width / 2.0)
        # Nominal width at the distance where zoom 1 puts the model's centre.
        _set(prog, "u_ref_depth", camera.camera_distance(self.width, self.height, 1.0))
        _set(prog, "u_depth_scale", 1.0 if self.depth_scaled_lines else 0.0)
        _set(prog, "u_line_color", _unit(parse_color(self.line_color)))
        lines["vao"].render(moderngl.TRIANGLE_STRIP, vertices=4, instances=len(segments))

    def _ensure_targets(self) -> dict[str, Any]:
        if self._targets is not None:
            return self._targets
        ctx = self.ctx
        size = (self.width, self.height)
        if not (1 <= self.width <= 16384 and 1 <= self.height <= 16384):
            raise RenderError(f"frame size {self.width}x{self.height} is out of range")
        samples = max_samples(ctx, self._wanted_samples)
        color = ctx.renderbuffer(size, 4, samples=samples)
        depth = ctx.depth_texture(size, samples=samples)
        if samples == 0:
            depth.compare_func = ""  # read raw depth with texelFetch, not as a shadow map
        resolve_rb = ctx.renderbuffer(size, 4)
        self._targets = {
            "samples": samples,
            "color": color,
            "depth": depth,
            "fbo": ctx.framebuffer(color_attachments=[color], depth_attachment=depth),
            # Same colour buffer, no depth: the lines read the depth as a texture.
            "lines": ctx.framebuffer(color_attachments=[color]),
            "resolve_rb": resolve_rb,
            # Colour only: the line pass probes the multisampled depth on the GPU.
            "resolve": ctx.framebuffer(color_attachments=[resolve_rb]),
        }
        return self._targets

    def _release_targets(self) -> None:
        if self._targets is not None:
            for key in ("fbo", "lines", "resolve", "color", "depth", "resolve_rb"):
                self._targets[key].release()
            self._targets = None

    def _release_mesh(self) -> None:
        if self._surface is not None:
            self._surface.release()
            self._surface = None
        for vao in self._vaos.values():
            vao.release()
        self._vaos.clear()
        for name, value in self._gpu.items():
            (value if name == "index" else value[0]).release()
        self._gpu, self._shaded = {}, None
        if self._base_tex is not None:
            self._base_tex.release()
            self._base_tex = None

    def _check_alive(self) -> None:
        if self._released:
            raise RuntimeError("this Scene was released (its GPU objects are freed); "
                               "create a new Scene")

    def __enter__(self) -> Scene:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.release()

    def release(self) -> None:
        """Free the scene's GPU objects (the shared context stays); the scene is then unusable."""
        self._released = True
        self._release_mesh()
        self._release_targets()
        if self._pack_tex is not None:
            self._pack_tex.release()
            self._pack_tex = None
        self._release_thresholds()
        if self._ramp_tex is not None:
            self._ramp_tex.release()
            self._ramp_tex = None
        for name in ("vao", "inst", "corners", "probe"):
            if name in self._lines:
                self._lines[name].release()
        self._lines = {}
        for prog in self._programs.values():
            prog.release()
        self._programs.clear()
