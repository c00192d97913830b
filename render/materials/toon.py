"""``ToonMaterial``: cartoon shading, a ramp of colour bands indexed by the light intensity."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .. import settings
from ..colors import parse_color, parse_ramp
from ..errors import RenderError
from ..gl.programs import set_uniform
from ..gl.units import BASE_COLOR_UNIT, RAMP_UNIT
from .base import Frame, Material
from .textures import ramp_texture

if TYPE_CHECKING:
    import moderngl

DEFAULT_TOON_COLOR = "#e0a040"


def _ramp_setting(name: str, value: Any) -> Any:
    """A ramp (colours shadow first, or a ramp image), or None; checked, kept as given."""
    if value is not None:
        try:
            parse_ramp(value)
        except RenderError as exc:
            raise settings.SettingError(f"{name}: {exc}") from None
    return value


class ToonMaterial(Material):
    """Cartoon shading (a 2-texel ramp per material indexed by per-vertex lighting).

    Parameters
    ----------
    color : colour or None
        The material colour, overriding the mesh's own (default: the mesh's
        base-colour texture and colours, else gold).
    ramp : colours, a ramp image or None
        Band colours shadow first (as an image reads, left to right), or an
        image whose middle row runs from shadow
        (left) to lit (right); None makes a ramp from ``color`` and ``shadow``.
    threshold : float
        For 2-band ramps: the light intensity where lit turns into shadow.
    shadow : float
        Brightness of the shadow band relative to the lit colour.
    per_pixel : bool
        Light per pixel instead of per vertex: shadow edges follow smooth
        curves instead of the triangles.
    """

    name = "toon"

    color = settings.color(optional=True)
    ramp = settings.Checked(_ramp_setting)
    threshold = settings.number(0.0, 1.0, low_open=True, high_open=True)
    shadow = settings.number(0.0, 1.0)
    per_pixel = settings.flag()

    def __init__(self, color: Any = None, ramp: Any = None, threshold: float = 0.5,
                 shadow: float = 0.55, per_pixel: bool = False) -> None:
        self.color = color
        self.ramp = ramp
        self.threshold = threshold
        self.shadow = shadow
        self.per_pixel = per_pixel
        self._ramp_tex: moderngl.Texture | None = None
        self._ramp_key: bytes | None = None

    def textured(self, frame: Frame) -> bool:
        """Whether the mesh's base-colour texture colours the bands (no --color or --ramp)."""
        return (self.color is None and self.ramp is None and frame.base_texture is not None
                and frame.mesh.uv is not None)

    def program(self, frame: Frame) -> moderngl.Program:
        per_pixel, textured = bool(self.per_pixel), self.textured(frame)
        return frame.program(("toon", per_pixel, textured), "toon",
                             {"PER_PIXEL": int(per_pixel), "BASE_TEXTURE": int(textured)})

    def ramp_colors(self, mesh_colors: np.ndarray | None,
                    textured: bool = False) -> tuple[np.ndarray, bool]:
        """(ramp colours shadow first, whether the mesh's colours tint it).

        With ``textured`` (the mesh's base-colour texture shows), the bands are
        grey and the texture (and the mesh's colours, if any) tints them.
        """
        if self.ramp is not None:
            return parse_ramp(self.ramp), False
        shadow = float(self.shadow)
        if self.color is None and (mesh_colors is not None or textured):
            grey = np.array([[round(255 * shadow)] * 3, [255, 255, 255]], dtype=np.uint8)
            return grey, True
        lit = np.array(parse_color(self.color if self.color is not None else DEFAULT_TOON_COLOR),
                       dtype=np.float64)
        return np.stack([lit * shadow, lit]).round().astype(np.uint8), False

    def apply(self, program: moderngl.Program, frame: Frame) -> None:
        textured = self.textured(frame)
        ramp, use_vertex = self.ramp_colors(frame.mesh.colors, textured)
        if textured:
            assert frame.base_texture is not None
            frame.base_texture.use(location=BASE_COLOR_UNIT)
            set_uniform(program, "u_base_color", BASE_COLOR_UNIT)
        key = ramp.tobytes()
        if self._ramp_key != key:
            if self._ramp_tex is not None:
                self._ramp_tex.release()
            # Shadow first, as the texture coordinate (the light intensity) runs.
            self._ramp_tex = ramp_texture(frame.ctx, ramp)
            self._ramp_key = key
        assert self._ramp_tex is not None
        self._ramp_tex.use(location=RAMP_UNIT)
        set_uniform(program, "u_ramp", RAMP_UNIT)
        set_uniform(program, "u_bands", len(ramp))
        set_uniform(program, "u_threshold", float(self.threshold))
        set_uniform(program, "u_use_vertex_color", 1.0 if use_vertex else 0.0)

    def release(self) -> None:
        if self._ramp_tex is not None:
            self._ramp_tex.release()
            self._ramp_tex = None
            self._ramp_key = None
