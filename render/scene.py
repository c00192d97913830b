"""``Scene``: a mesh, a camera, a light, a material and the line settings, rendered to pixels.

A scene is a composition, as in three.js: :attr:`Scene.camera` (a
:class:`~tamgen.render.camera.Camera`: rotation, zoom), :attr:`Scene.lighting`
(a :class:`~tamgen.render.camera.Lighting`: direction, ambient),
:attr:`Scene.material` (a :mod:`material <tamgen.render.materials>`: sketch,
toon or Lambert, each owning its settings, program and uniforms) and
:attr:`Scene.lines` (a :class:`~tamgen.render.lines.line_pass.Lines`:
silhouettes, creases, boundaries, their width and colour).  The scene owns the
mesh and its GPU buffers, the paper and ink colours and the frame's buffers.

A frame is two passes into a multisampled framebuffer: the mesh shaded by the
material, then the lines as screen-space quads, hidden-line tested against the
mesh's depth (:mod:`tamgen.render.lines`).
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

import numpy as np

from . import camera, settings
from .camera import Camera, Lighting
from .colors import ColorLike, parse_color
from .errors import RenderError
from .gl.context import flush, max_samples, offscreen_context
from .gl.programs import set_uniform
from .lines.edges import EdgeTable, build_edge_table
from .lines.line_pass import Lines
from .lines.visibility import GpuDepthProbe
from .materials import MATERIALS, Frame, Material, SketchMaterial
from .materials.base import unit_rgb
from .materials.textures import PackTextures, upload_base_color
from .mesh.data import MeshData
from .mesh.meshes import check_up, orient, resolve_mesh
from .mesh.normals import check_smooth_angle, shading_mesh

if TYPE_CHECKING:
    import moderngl

    from tamgen.pack import Pack

    from .lines import chains
    from .surface.mapping import SurfaceMap

MODES = tuple(MATERIALS)
UV_MODES = ("screen", "mesh", "surface")


class Scene:
    """A mesh, a camera, a light, a material and line settings that render to numpy images.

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
    camera : Camera
        ``rotation`` (yaw, pitch in degrees) and ``zoom`` (1 fits the model).
    lighting : Lighting
        ``direction`` (azimuth, elevation in degrees: azimuth 0 = from the
        viewer, +90 = from the viewer's right; elevation up from the
        horizontal) and ``ambient`` (light on faces turned away, 0..1).
    material : Material
        How the surface is shaded: a :class:`~tamgen.render.materials.SketchMaterial`
        (hatching with a pack), :class:`~tamgen.render.materials.ToonMaterial`
        or :class:`~tamgen.render.materials.LambertMaterial` (plain shading,
        the benchmark baseline).  Assign one, or switch with :attr:`mode`.
    mode : {"sketch", "toon", "lambert"}
        The current material's name; assigning a name switches to the
        scene's material of that kind, which keeps its settings.
    lines : Lines
        ``silhouettes``, ``creases`` (degrees or None), ``boundaries``,
        ``width`` (pixels), ``color``, ``depth_scaled``.
    up : {"y", "z", "x", "-y", "-z", "-x"}
        The model axis drawn pointing up (default ``"y"``, glTF's convention;
        scans and CAD files are often ``"z"``).
    smooth_angle : float or None
        Split normals at edges sharper than this many degrees: 0 = flat
        faces, 180 = smooth everywhere.  None (default) keeps the normals a
        mesh file carries and splits the rest at 30 degrees, Blender's auto
        smooth default.  Inside-out closed meshes are flipped on reading and
        faces seen from behind are lit from the viewer's side.
    paper, ink : colour
        The drawing's paper and ink (``#RRGGBB``, a CSS name or an (r, g, b) triple).
    background : colour, "transparent" or None
        The frame's background; None means the paper colour; ``"transparent"``
        leaves it clear (``render(alpha=True)`` gives its alpha; the RGB
        shows the paper there).
    interactive : bool
        Frames are drawn one after another for a person waiting on each
        (``tamgen view``'s window sets it).  On a software rasteriser the
        materials' ``auto`` settings then choose speed over quality (see
        :class:`~tamgen.render.materials.SketchMaterial`'s ``surface_quality``);
        default False: still images.
    last_line_count : int
        Read only: edges in the line sets of the last frame drawn.
    last_line_runs : dict of str to list of chains.Run
        Read only: the visible, chained and cleaned lines of each set
        (``silhouettes``, ``creases``, ``boundaries``) of the last frame, in
        window pixels: exactly what the line pass drew (the SVG writer's lines).
    notes : list of str
        Things a user should know, e.g. a fallback taken; the caller empties it.

    Shorthands: every setting of the parts can be read and assigned on the
    scene itself, as the command line's options name them: ``rotation`` and
    ``zoom`` (camera), ``light`` (= ``lighting.direction``) and ``ambient``,
    ``silhouettes``, ``creases``, ``boundaries``, ``line_width``, ``line_color``
    and ``depth_scaled_lines`` (lines), and each material's settings (``uv``,
    ``tone``, ``contrast``, ``direction``, ``tiles``, ``stroke_scale``,
    ``uv_repeat``, ``texture_tone``, ``per_pixel`` for sketch; ``color``,
    ``ramp``, ``threshold``, ``shadow``, ``per_pixel`` for toon), set on the
    scene's material of that kind.

    A value a setting cannot take raises ``ValueError`` where it is assigned.
    A Scene is a context manager: ``with Scene() as scene:`` releases it at the end.
    """

    paper, ink = settings.color(), settings.color()
    background = settings.background()
    # Checked where they are set, as every setting: a bad one fails here, not at render().
    smooth_angle = settings.number(0.0, 180.0, optional=True)
    width, height = settings.integer(1, 16384), settings.integer(1, 16384)
    camera = settings.instance(Camera)
    lighting = settings.instance(Lighting)
    lines = settings.instance(Lines)

    rotation = settings.PartSetting("camera", "rotation")
    zoom = settings.PartSetting("camera", "zoom")
    light = settings.PartSetting("lighting", "direction")
    ambient = settings.PartSetting("lighting", "ambient")
    silhouettes = settings.PartSetting("lines", "silhouettes")
    creases = settings.PartSetting("lines", "creases")
    boundaries = settings.PartSetting("lines", "boundaries")
    line_width = settings.PartSetting("lines", "width")
    line_color = settings.PartSetting("lines", "color")
    depth_scaled_lines = settings.PartSetting("lines", "depth_scaled")

    def __init__(self, width: int = 1024, height: int = 768, *, samples: int = 4,
                 ctx: moderngl.Context | None = None) -> None:
        self.ctx = ctx if ctx is not None else offscreen_context()
        self._wanted_samples = samples
        self.width, self.height = int(width), int(height)
        self._targets: dict[str, Any] | None = None
        self._programs: dict[tuple, Any] = {}
        self._vaos: dict[int, moderngl.VertexArray] = {}
        self._mesh: MeshData | None = None
        self._shaded: MeshData | None = None
        self._gpu_angle: float | None = None
        self._mesh_as_given: MeshData | None = None
        self._up = "y"
        self._gpu: dict[str, Any] = {}
        self._edges: EdgeTable | None = None
        self._base_tex: moderngl.Texture | None = None
        self._released = False
        self.last_line_count = 0
        self.last_line_runs: dict[str, list[chains.Run]] = {}
        self.notes: list[str] = []  # things a user should know, e.g. a fallback taken

        self.camera = Camera()
        self.lighting = Lighting()
        self.lines = Lines()
        self._materials: dict[str, Material] = {}
        self._material: Material = self.material_of("sketch")
        self.background: ColorLike | None = None
        self.paper: ColorLike = "#ffffff"
        self.ink: ColorLike = "#000000"
        self.smooth_angle: float | None = None
        self.interactive = False

    # ----------------------------------------------------------------- the parts

    @property
    def material(self) -> Material:
        """How the mesh is shaded (a sketch, toon or Lambert material)."""
        return self._material

    @material.setter
    def material(self, material: Material) -> None:
        if not isinstance(material, Material) or material.name not in MATERIALS:
            kinds = ", ".join(cls.__name__ for cls in MATERIALS.values())
            raise settings.SettingError(f"Scene.material must be a material ({kinds}), "
                                        f"not {material!r}")
        old = self._materials.get(material.name)
        if old is not None and old is not material:
            old.release()
        self._materials[material.name] = material
        self._material = material

    @property
    def mode(self) -> str:
        """The current material's name: ``"sketch"``, ``"toon"`` or ``"lambert"``."""
        return self._material.name

    @mode.setter
    def mode(self, value: str) -> None:
        if value not in MATERIALS:
            allowed = ", ".join(repr(v) for v in MATERIALS)
            raise settings.SettingError(f"Scene.mode must be one of {allowed}, not {value!r}")
        self._material = self.material_of(value)

    def material_of(self, kind: str) -> Material:
        """The scene's material of ``kind`` (made with its defaults on first use)."""
        material = self._materials.get(kind)
        if material is None:
            material = self._materials[kind] = MATERIALS[kind]()
        return material

    @property
    def sketch(self) -> SketchMaterial:
        """The scene's sketch material (the one ``mode = "sketch"`` draws with)."""
        material = self.material_of("sketch")
        assert isinstance(material, SketchMaterial)
        return material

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
        return data

    @property
    def shaded_mesh(self) -> MeshData | None:
        """The mesh as drawn: vertices split by :attr:`smooth_angle` (see render.mesh.normals)."""
        if self._mesh is None:
            return None
        return self._upload_mesh()

    @property
    def base_color_texture(self) -> moderngl.Texture | None:
        """The mesh's base-colour texture on the GPU (after the mesh is uploaded), or None."""
        return self._base_tex

    def _smooth_angle(self) -> float | None:
        angle = self.smooth_angle
        if angle is not None:
            try:
                angle = check_smooth_angle(angle)
            except ValueError as exc:
                raise RenderError(str(exc)) from None
        return angle

    def _upload_mesh(self) -> MeshData:
        """Upload the mesh split for the current smoothing angle, once per angle."""
        assert self._mesh is not None
        angle = self._smooth_angle()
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

    @property
    def pack(self) -> Pack | None:
        """The sketch material's pack, or None."""
        return self.sketch.pack

    def set_pack(self, pack: Pack | str | os.PathLike) -> Pack:
        """Use a tonal art map for sketch shading (``scene.sketch.set_pack``).

        Parameters
        ----------
        pack : tamgen.Pack, path-like or str
            A loaded pack, a pack folder, or the name of a bundled pack.

        Returns
        -------
        tamgen.Pack
        """
        self._check_alive()
        return self.sketch.set_pack(pack, self.ctx)

    def pack_textures(self) -> PackTextures | None:
        """The GPU textures of the sketch material's pack (for inspection and tests)."""
        return self.sketch.textures

    def surface_map(self, progress: Any = None) -> SurfaceMap:
        """The current mesh's direction field and surface coordinates for ``direction``.

        Computed on first use (or read from the on-disk cache) and kept until
        the mesh or the direction changes.  ``progress`` is called with step
        counts (:data:`tamgen.render.surface.STAGES` in all).
        """
        if self._mesh is None:
            self.set_mesh("goblet")
        assert self._mesh is not None
        mesh = self._mesh

        def corner_normals(surface_mesh: MeshData) -> np.ndarray:
            # The shading normals of the mesh the coordinates refer to, split by
            # the smoothing angle as the other modes draw them.
            shaded = self._upload_mesh()
            if surface_mesh is not mesh:
                shaded = shading_mesh(surface_mesh, self._gpu_angle)
            return shaded.normals[shaded.faces.reshape(-1)]

        return self.sketch.surface_map(mesh, self.ctx, corner_normals, self.notes, progress)

    def resize(self, width: int, height: int) -> None:
        """Change the frame size."""
        if (int(width), int(height)) != (self.width, self.height):
            self.width, self.height = int(width), int(height)
            self._release_targets()

    # ----------------------------------------------------------------- frame

    def view(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """(model-view, projection, eye in model space, eye distance) of the frame."""
        return self.camera.view(self.width, self.height)

    def silhouette_edges(self) -> np.ndarray:
        """Indices (into ``edges.edges``) of the silhouette edges of the current view."""
        if self._edges is None:
            raise RenderError("no mesh set; call set_mesh first")
        return self._edges.silhouettes(self.view()[2])

    def line_sets(self, eye: np.ndarray) -> dict[str, np.ndarray]:
        """Edge indices of every line set drawn this frame, seen from ``eye`` (see Lines.sets)."""
        assert self._edges is not None
        return self.lines.sets(self._edges, eye)

    def line_segments(self, eye: np.ndarray) -> np.ndarray:
        """End points (n, 6) of every edge to draw this frame, seen from ``eye``."""
        sets = self.line_sets(eye)
        if not sets:
            return np.zeros((0, 6), np.float32)
        assert self._edges is not None
        return self._edges.segments(np.sort(np.concatenate(list(sets.values()))))

    def depth_probe(self) -> GpuDepthProbe:
        """The GPU probe that tests line samples against the frame's depth, as the line pass."""
        return self.lines.depth_probe(self.ctx, self._ensure_targets(), self._programs)

    def render(self, alpha: bool = False) -> np.ndarray:
        """Draw one frame and read it back.

        Parameters
        ----------
        alpha : bool
            Also return the frame's alpha: 0 where a ``"transparent"``
            background shows, 255 where the model and lines are (edges in
            between, as multisampling covers them), colours unpremultiplied.

        Returns
        -------
        ndarray (height, width, 3) or (height, width, 4) uint8
            Top row first.
        """
        targets = self.draw()
        self.ctx.copy_framebuffer(targets["resolve"], targets["fbo"])
        data = targets["resolve"].read(components=4 if alpha else 3, alignment=1)
        img = np.frombuffer(data, dtype=np.uint8).reshape(self.height, self.width, -1)[::-1]
        if not alpha:
            return img.copy()
        # The background was cleared to the paper colour at alpha 0: take it back out.
        a = img[:, :, 3:].astype(np.float64) / 255.0
        bg = np.array(self._background_rgb(), dtype=np.float64)
        with np.errstate(invalid="ignore", divide="ignore"):
            rgb = np.where(a > 0, (img[:, :, :3] - (1.0 - a) * bg) / a, bg)
        out = np.empty_like(img)
        out[:, :, :3] = np.clip(np.rint(rgb), 0, 255).astype(np.uint8)
        out[:, :, 3] = img[:, :, 3]
        return out

    def _background_rgb(self) -> tuple[int, int, int]:
        """The colour the frame is cleared to (the paper's behind a transparent background)."""
        if self.background is None or self.background == "transparent":
            return parse_color(self.paper)
        return parse_color(self.background)

    def frame(self) -> Frame:
        """What the material is given to draw the current frame (the mesh uploaded first)."""
        if self._mesh is None:
            self.set_mesh("goblet")
        shaded = self._upload_mesh()
        assert self._mesh is not None
        return Frame(ctx=self.ctx, width=self.width, height=self.height,
                     zoom=float(self.camera.zoom), mesh=self._mesh, shaded=shaded,
                     smooth_angle=self._gpu_angle, paper=parse_color(self.paper),
                     ink=parse_color(self.ink), base_texture=self._base_tex,
                     programs=self._programs, vao=self._vao, notes=self.notes,
                     interactive=bool(self.interactive))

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
        frame = self.frame()
        material = self._material
        material.prepare(frame)
        if isinstance(material, SketchMaterial) and material.uv == "surface":
            self.surface_map()
        prog = material.program(frame)

        ctx = self.ctx
        targets = self._ensure_targets()
        w, h = self.width, self.height
        mv, proj, eye, _ = self.view()
        targets["fbo"].use()
        ctx.viewport = (0, 0, w, h)
        bg = unit_rgb(self._background_rgb())
        opaque = 0.0 if self.background == "transparent" else 1.0
        targets["fbo"].clear(bg[0], bg[1], bg[2], opaque, depth=1.0)
        if not frame.two_sided:
            # Closed, outward-wound shells never show a back face: skipping them
            # spares shading the hidden side wherever it is drawn first.
            ctx.enable_only(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
            ctx.front_face, ctx.cull_face = "ccw", "back"
        else:
            ctx.enable_only(moderngl.DEPTH_TEST)
        set_uniform(prog, "u_mv", camera.gl_matrix(mv))
        set_uniform(prog, "u_proj", camera.gl_matrix(proj))
        set_uniform(prog, "u_normal_matrix", camera.gl_matrix(mv[:3, :3]))
        set_uniform(prog, "u_light", tuple(self.lighting.vector()))
        set_uniform(prog, "u_ambient", float(self.lighting.ambient))
        material.apply(prog, frame)
        material.draw(prog, frame)

        edges = self._edges
        assert edges is not None
        if self.lines.any:
            flush(ctx)  # the mesh rasterises while the CPU finds and chains the lines
        sets = self.lines.sets(edges, eye)
        self.last_line_count = int(sum(len(ids) for ids in sets.values()))
        self.last_line_runs = {}
        if self.last_line_count:
            # Chained, cut to what the depth shows and cleaned of hooks (render/lines/chains.py).
            self.last_line_runs = self.lines.draw(ctx, edges, sets, mv, proj, targets,
                                                  self._programs, (w, h))
        if screen is not None:
            ctx.copy_framebuffer(screen, targets["fbo"])
        return targets

    # ----------------------------------------------------------------- internals

    def _vao(self, prog: moderngl.Program) -> moderngl.VertexArray:
        vao = self._vaos.get(prog.glo)
        if vao is None:
            content = [(buf, fmt, name) for name, (buf, fmt) in
                       ((k, v) for k, v in self._gpu.items() if k != "index") if name in prog]
            vao = self.ctx.vertex_array(prog, content, self._gpu["index"],
                                        index_element_size=4)
            self._vaos[prog.glo] = vao
        return vao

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
        for material in self._materials.values():
            material.mesh_changed()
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
        for material in self._materials.values():
            material.release()
        self.lines.release()
        for prog in self._programs.values():
            prog.release()
        self._programs.clear()


for _name, _shorthand in settings.material_shorthands(MATERIALS).items():
    _shorthand.__set_name__(Scene, _name)
    setattr(Scene, _name, _shorthand)
