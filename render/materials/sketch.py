"""``SketchMaterial``: pen-and-ink or pencil hatching with a tonal art map.

Light becomes darkness through the pack's measured tones (:mod:`tamgen.tone_map`);
the pack's levels are the texture's own mip chain, so strokes keep their pixel
width.  Texture coordinates are screen-space (planar, scaled with depth), the
mesh's own UVs, or lapped-texture surface coordinates along a direction field
(:mod:`tamgen.render.surface`).  The tone is drawn with the pack's threshold
map (Webb et al. 2002, one fetch per pixel) or Praun's blend of the two
bracketing tones.
"""

from __future__ import annotations

import math
import os
from typing import TYPE_CHECKING, Any

from tamgen.tone_map import DEFAULT_TONE, TONE_MODES, ToneMap, measured_tones

from .. import settings
from ..errors import RenderError
from ..gl.programs import build_program, set_uniform
from ..gl.units import BASE_COLOR_UNIT, TAM_UNIT0
from ..surface import SURFACE_QUALITIES
from ..surface.direction_field import direction_setting
from .base import Frame, Material, unit_rgb
from .textures import PackTextures, upload_pack, upload_thresholds

if TYPE_CHECKING:
    from collections.abc import Callable

    import moderngl

    from tamgen.pack import Pack

    from ..gl.program_set import ProgramSet
    from ..mesh.data import MeshData
    from ..surface.draw import SurfaceDraw
    from ..surface.mapping import SurfaceMap

UV_MODES = ("screen", "mesh", "surface")


class SketchMaterial(Material):
    """Hatching with a pack (the scene's ``sketch`` mode).

    Parameters
    ----------
    pack : tamgen.Pack, path-like, str or None
        A loaded pack, a pack folder or a bundled pack's name; None draws with
        the bundled ``pencil`` pack.
    uv : {"screen", "mesh", "surface"}
        Screen-space planar texture coordinates, the mesh's own UVs, or
        lapped-texture surface coordinates along a direction field (computed
        once per mesh and cached on disk).
    tone : {"threshold", "blend"}
        One fetch of the pack's threshold map per pixel (Webb et al. 2002:
        continuous tone, crisp strokes) or Praun's blend of the two bracketing tones.
    contrast : float
        Exponent on the light intensity before it becomes darkness (1 = linear;
        above 1 for darker shadows).
    texture_tone : bool
        The mesh's vertex colours and base-colour texture darken the tone by
        their luminance, per pixel.
    per_pixel : bool
        Light per pixel instead of per vertex.
    stroke_scale : float
        Screen UVs: on-screen pixels per texel of the pack's finest level.
    uv_repeat : float
        Mesh UVs: tile repeats per unit of UV.
    direction : "curvature", "along" or (x, y, z)
        Surface UVs: strokes follow the principal direction of largest
        curvature (across the form: around a tube), of least (``"along"``: along
        a tube, a cable, a stem), or a fixed model-space direction
        (``(0, 1, 0)`` = vertical).
    tiles : float or None
        Surface UVs: TAM tiles across the model's bounding-sphere diameter;
        None makes one texel about one pixel in the frame drawn (a larger frame,
        more tiles: strokes keep the pack's pixel width), at zoom 1 and, in a
        still (not :attr:`Scene.interactive`), at a zoom above 1 too.  Frames of
        an animation that zooms in take fixed tiles, so that the strokes stay
        on the surface.
    surface_quality : {"auto", "speed", "quality"}
        Surface UVs: ``quality`` reconstructs the pack's texels with a cubic
        (strokes keep their width and grain), filters surfaces seen at a grazing
        angle anisotropically (16x) and blends patch layers across their borders;
        ``speed`` reads the level the strokes' width asks for bilinearly,
        point-sampled along them, one layer per pixel.  ``auto`` (the default) is
        ``quality``, except ``speed`` for an interactive scene
        (:attr:`tamgen.render.Scene.interactive`) on a software rasteriser such
        as llvmpipe, where ``quality`` costs about twice the frame (see
        :func:`tamgen.render.surface.draw.resolve_quality`).
    """

    name = "sketch"

    uv = settings.choice(UV_MODES)
    tone = settings.choice(TONE_MODES)
    contrast = settings.number(0.0, low_open=True)
    texture_tone = settings.flag()
    per_pixel = settings.flag()
    stroke_scale = settings.number(0.0, low_open=True)
    uv_repeat = settings.number(0.0, low_open=True)
    direction = settings.Checked(direction_setting)
    tiles = settings.number(0.0, low_open=True, optional=True)
    surface_quality = settings.choice(SURFACE_QUALITIES)

    def __init__(self, pack: Pack | str | os.PathLike | None = None, *, uv: str = "screen",
                 tone: str = DEFAULT_TONE, contrast: float = 1.0, texture_tone: bool = True,
                 per_pixel: bool = False, stroke_scale: float = 1.0, uv_repeat: float = 4.0,
                 direction: Any = "curvature", tiles: float | None = None,
                 surface_quality: str = "auto") -> None:
        self.uv = uv
        self.tone = tone
        self.contrast = contrast
        self.texture_tone = texture_tone
        self.per_pixel = per_pixel
        self.stroke_scale = stroke_scale
        self.uv_repeat = uv_repeat
        self.direction = direction
        self.tiles = tiles
        self.surface_quality = surface_quality
        self._pack: Pack | None = None
        self._tones: tuple[float, ...] = ()
        self._textures: PackTextures | None = None
        self._thresholds: moderngl.Texture | None = None
        self._surface: SurfaceDraw | None = None
        if pack is not None:
            self.set_pack(pack)

    # ----------------------------------------------------------------- the pack

    @property
    def pack(self) -> Pack | None:
        """The pack the material draws with, or None (the bundled pencil pack is used)."""
        return self._pack

    def set_pack(self, pack: Pack | str | os.PathLike,
                 ctx: moderngl.Context | None = None) -> Pack:
        """Draw with ``pack`` (a Pack, a pack folder or a bundled pack's name).

        With ``ctx`` the pack is uploaded at once, so a pack the previewer
        cannot draw fails here; otherwise on the next frame.
        """
        from tamgen.pack import Pack as PackType

        if not isinstance(pack, PackType):
            from tamgen.bundled import resolve_pack
            from tamgen.pack import load_pack

            pack = load_pack(resolve_pack(str(pack)))
        textures = upload_pack(ctx, pack) if ctx is not None else None
        self._release_pack()
        self._pack, self._textures = pack, textures
        self._tones = tuple(measured_tones(pack))  # once, not every frame
        return pack

    @property
    def textures(self) -> PackTextures | None:
        """The pack's GPU textures, once uploaded (for inspection and tests)."""
        return self._textures

    def prepare(self, frame: Frame) -> None:
        if self._pack is None:
            self.set_pack("pencil")
        if self._textures is None:
            assert self._pack is not None
            self._textures = upload_pack(frame.ctx, self._pack)

    def _threshold_texture(self, ctx: moderngl.Context) -> moderngl.Texture:
        """The pack's threshold map on the GPU, derived or cached, on first use."""
        if self._thresholds is None:
            from tamgen.threshold import cached_threshold

            assert self._pack is not None
            self._thresholds = upload_thresholds(ctx, cached_threshold(self._pack))
        return self._thresholds

    # ----------------------------------------------------------------- surface UVs

    def surface_map(self, mesh: MeshData, ctx: moderngl.Context,
                    shaded_normals: Callable[[MeshData], Any], notes: list[str],
                    progress: Any = None) -> SurfaceMap:
        """``mesh``'s direction field and surface coordinates for :attr:`direction`.

        Computed on first use (or read from the on-disk cache) and kept until
        the mesh or the direction changes.  ``shaded_normals(m)`` gives the
        shading normals of the mesh the coordinates refer to, split as the
        other modes draw them, per face corner.
        """
        from ..surface.direction_field import DEFAULT_DIRECTION, parse_direction
        from ..surface.draw import SurfaceDraw
        from ..surface.mapping import surface_map

        spec = parse_direction(self.direction)
        if self._surface is None or self._surface.map.direction != spec:
            smap = surface_map(mesh, spec, progress=progress)
            self._release_surface()
            self._surface = SurfaceDraw(ctx, smap, shaded_normals(smap.mesh))
            if not smap.estimated:
                axis = ",".join(f"{v:g}" for v in DEFAULT_DIRECTION)
                notes.append(f"note: the curvature of {mesh.name} cannot be "
                             "estimated (flat, degenerate or too few faces); strokes "
                             f"follow the fixed direction {axis}")
        return self._surface.map

    @property
    def surface(self) -> SurfaceDraw | None:
        """The surface coordinates on the GPU, once made (for inspection and tests)."""
        return self._surface

    def mesh_changed(self) -> None:
        self._release_surface()

    # ----------------------------------------------------------------- drawing

    def program(self, frame: Frame) -> moderngl.Program | ProgramSet:
        assert self._textures is not None
        mesh_uv = self.uv == "mesh"
        if mesh_uv and frame.mesh.uv is None:
            raise RenderError(f"{frame.mesh.name} has no texture coordinates for --uv mesh; "
                              "use --uv screen or --uv surface (in Python: scene.uv = "
                              "'screen')")
        modulate = self.modulation(frame.mesh, frame.base_texture)
        surface_uv = self.uv == "surface"
        # Back-side tones only for meshes whose back faces can show.
        two_sided = frame.two_sided
        exact = self.threshold_reads_one_texel(frame.width, frame.height, frame.zoom)
        n_tones = self._textures.n_tones
        quality = self._surface_quality(frame) if surface_uv else None
        key = ("sketch", n_tones, bool(self.per_pixel), mesh_uv, self.tone, modulate,
               surface_uv, two_sided, exact, quality)
        if key not in frame.programs:
            defines = {"TAM_TONES": n_tones, "PER_PIXEL": int(bool(self.per_pixel)),
                       "MESH_UV": int(mesh_uv), "TONE_THRESHOLD": int(self.tone == "threshold"),
                       "MODULATE": modulate, "SURFACE_UV": int(surface_uv),
                       "TWO_SIDED": int(two_sided), "THRESHOLD_EXACT": int(exact)}
            if surface_uv:
                from ..surface.draw import surface_anisotropy, surface_programs

                aniso = surface_anisotropy(frame.ctx, quality) > 1.0
                frame.programs[key] = surface_programs(
                    frame.ctx, defines, quality=quality,
                    anisotropic=aniso)
            else:
                frame.programs[key] = build_program(frame.ctx, "sketch", defines)
        return frame.programs[key]

    def apply(self, program: Any, frame: Frame) -> None:
        tex = self._textures
        assert tex is not None
        scale = float(self.stroke_scale) * self.depth_scale(frame.zoom)
        filt = self.tam_filter(scale, frame.width, frame.height)
        # Surfaces seen at a grazing angle are sampled anisotropically (in the quality setting).
        aniso = 1.0
        quality = self._surface_quality(frame) if self.uv == "surface" else None
        if quality is not None:
            from ..surface.draw import surface_anisotropy

            aniso = surface_anisotropy(frame.ctx, quality)
        # The anisotropic programs choose their level for the textures' own filter
        # (shaders/surface_sampling.glsl surfaceSharpTaps).
        set_uniform(program, "u_anisotropy", aniso)
        tone_map = ToneMap(self._tones, float(self.contrast))
        for name, value in tone_map.uniforms().items():
            set_uniform(program, name, value)
        if frame.base_texture is not None:
            frame.base_texture.use(location=BASE_COLOR_UNIT)
            set_uniform(program, "u_base_color", BASE_COLOR_UNIT)
        if self.tone == "threshold":
            thresholds = self._threshold_texture(frame.ctx)
            if quality is not None:
                # The quality setting: trilinear, or the nearest level (speed); the blend
                # tone's textures stay trilinear (its fetches are per tone texture anyway).
                from ..surface.draw import surface_filter

                tfilt = surface_filter(quality, frame.ctx)
            else:
                tfilt = filt
            if thresholds.filter != tfilt:
                thresholds.filter = tfilt
            if thresholds.anisotropy != aniso:
                thresholds.anisotropy = aniso
            thresholds.use(location=TAM_UNIT0)
            set_uniform(program, "u_thresholds", TAM_UNIT0)
        set_uniform(program, "u_tam_max_level", float(tex.n_levels - 1))
        for k, t in enumerate(tex.textures if self.tone == "blend" else ()):
            if t.filter != filt:
                t.filter = filt
            if t.anisotropy != aniso:
                t.anisotropy = aniso
            t.use(location=TAM_UNIT0 + k)
        if "u_tam" in program:
            member = program["u_tam"]
            units = [TAM_UNIT0 + k for k in range(len(tex.textures))]
            # The driver may shrink the array to the samplers actually used.
            n = member.array_length
            member.value = units[:n] if n > 1 else units[0]
        set_uniform(program, "u_viewport", (float(frame.width), float(frame.height)))
        set_uniform(program, "u_tile_px", tex.tile_px * scale)
        # Scale about the model's centre on screen (the view centre), so that
        # zooming shrinks the hatching with the model instead of sliding it.
        set_uniform(program, "u_uv_origin", (0.5 * frame.width, 0.5 * frame.height))
        set_uniform(program, "u_uv_repeat", float(self.uv_repeat))
        if self.uv == "surface":
            # A still's close-up keeps the pack's pixel width; frames a person zooms
            # through keep their tiles, so the strokes stay on the surface.
            zoom = 1.0 if frame.interactive else float(frame.zoom)
            self._surface_uniforms(program, tex.tile_px, (frame.width, frame.height), zoom)
        set_uniform(program, "u_paper", unit_rgb(frame.paper))
        set_uniform(program, "u_ink", unit_rgb(frame.ink))

    def draw(self, program: Any, frame: Frame) -> None:
        if self.uv != "surface":
            super().draw(program, frame)
            return
        assert self._surface is not None, "the scene makes the surface map before drawing"
        self._surface.render(program)

    def _surface_quality(self, frame: Frame) -> str:
        from ..surface.draw import resolve_quality

        return resolve_quality(self.surface_quality, frame.ctx, frame.interactive)

    def _surface_uniforms(self, program: Any, tile_px: int, frame: tuple[int, int],
                          zoom: float) -> None:
        from ..surface.lapped import BLEND_WIDTH
        from ..surface.mapping import default_tiles, first_hatch_angle

        tiles = default_tiles(tile_px, frame, zoom) if self.tiles is None else float(self.tiles)
        angle = math.radians(first_hatch_angle(self._pack))
        set_uniform(program, "u_uv_scale", 0.5 * tiles)  # the model's diameter is 2 units
        set_uniform(program, "u_hatch_axis", (math.cos(angle), math.sin(angle)))
        set_uniform(program, "u_blend", BLEND_WIDTH)

    def modulation(self, mesh: MeshData | None, base_texture: Any) -> int:
        """MODULATE define: 0 off, 1 vertex colours, 2 vertex colours and base-colour texture."""
        if not self.texture_tone or mesh is None:
            return 0
        if base_texture is not None and mesh.uv is not None:
            return 2
        return 1 if mesh.colors is not None else 0

    def depth_scale(self, zoom: float) -> float:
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
        return min(1.0, float(zoom))

    def tam_filter(self, scale: float, width: int, height: int) -> tuple[int, int]:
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

        mag = self.tam_mag_filter(scale, width, height)
        if self.uv == "screen" and scale >= 1.0:
            return (moderngl.LINEAR, mag)
        return (moderngl.LINEAR_MIPMAP_LINEAR, mag)

    def threshold_reads_one_texel(self, width: int, height: int, zoom: float) -> bool:
        """Whether every pixel reads exactly one texel centre of level 0 (see tam_mag_filter).

        There one fetch of the threshold map is exact; elsewhere the shader filters
        the thresholded results (tamSampleThresholdFiltered), since thresholding
        filtered thresholds would shift the tone.
        """
        import moderngl

        scale = float(self.stroke_scale) * self.depth_scale(zoom)
        return self.tam_mag_filter(scale, width, height) == moderngl.NEAREST

    def tam_mag_filter(self, scale: float, width: int, height: int) -> int:
        """NEAREST where every pixel samples a texel centre of level 0, else LINEAR.

        At ``scale == 1`` with screen coordinates centred on an even frame, pixel
        ``i`` reads texel ``i - width / 2`` at its centre, where LINEAR returns
        that texel alone: NEAREST gives the same pixels (tested) with a quarter
        of the texel reads, about a tenth of a frame on llvmpipe.
        """
        import moderngl

        centred = width % 2 == 0 and height % 2 == 0
        if self.uv == "screen" and scale == 1.0 and centred:
            return moderngl.NEAREST
        return moderngl.LINEAR

    # ----------------------------------------------------------------- releasing

    def _release_surface(self) -> None:
        if self._surface is not None:
            self._surface.release()
            self._surface = None

    def _release_pack(self) -> None:
        if self._textures is not None:
            self._textures.release()
            self._textures = None
        if self._thresholds is not None:
            self._thresholds.release()
            self._thresholds = None

    def release(self) -> None:
        self._release_surface()
        self._release_pack()
