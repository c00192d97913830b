"""Tone reproduction through a pack's measured tones.

The light intensity ``I`` (0 = unlit, 1 = fully lit) asks for the darkness

    D(I) = (1 - I ** contrast) * darkest measured tone,

and a tone is indexed by its measured darkness rather than its number: the
index interpolates between the two measured tones that bracket ``D``, with
blank paper (darkness 0) as tone -1 below the lightest.  A fully lit surface
is paper white, a pack with uneven ``--targets`` renders the darkness asked
for, and the blend of the two bracketing tones has mean darkness ``D``.

This module holds the numbers (the CPU reference) and the uniforms that
``shaders/tone_map.glsl`` reads, for the previewer and the exported snippets
(so it is core: the exports use it without the previewer).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import TamgenError

if TYPE_CHECKING:
    from tamgen.pack import Pack

GLSL_NAME = "tone_map.glsl"
# Sketch tone modes: Webb et al.'s threshold map, or Praun's blend of two tones.
TONE_MODES = ("threshold", "blend")
DEFAULT_TONE = "threshold"


def measured_tones(pack: Pack) -> np.ndarray:
    """Mean darkness of every tone at the pack's finest level, lightest first (float64)."""
    return np.array([float(pack.darkness(t, 0).mean()) for t in range(pack.n_tones)])


@dataclass(frozen=True)
class ToneMap:
    """Light intensity to darkness to tone index, through measured tones.

    Parameters
    ----------
    tones : tuple of float
        Measured darkness of every tone, lightest first; made non-decreasing.
    contrast : float
        Exponent on the light intensity (1 = linear; above 1 darkens shadows
        and mid-tones while highlights stay paper white).
    """

    tones: tuple[float, ...]
    contrast: float = 1.0

    def __post_init__(self) -> None:
        if not self.tones:
            raise TamgenError("a tone map needs at least one measured tone")
        if not (np.isfinite(self.contrast) and self.contrast > 0.0):
            raise TamgenError(f"contrast {self.contrast} must be a positive number (1 = linear)")
        tones = np.maximum.accumulate(np.clip(np.asarray(self.tones, np.float64), 0.0, 1.0))
        object.__setattr__(self, "tones", tuple(float(v) for v in tones))

    @classmethod
    def from_pack(cls, pack: Pack, contrast: float = 1.0) -> ToneMap:
        """The tone map of ``pack`` (its measured tones at the finest level)."""
        return cls(tuple(measured_tones(pack)), float(contrast))

    @property
    def darkest(self) -> float:
        return self.tones[-1]

    def darkness(self, intensity: np.ndarray | float) -> np.ndarray:
        """The darkness to draw at light ``intensity`` (as ``tamDarkness``)."""
        lit = np.clip(np.asarray(intensity, np.float64), 0.0, 1.0) ** self.contrast
        return (1.0 - lit) * self.darkest

    def tone_index(self, darkness: np.ndarray | float) -> np.ndarray:
        """Darkness to a tone index in [-1, N-1], -1 = paper (as ``tamToneIndex``)."""
        d = np.asarray(darkness, np.float64)
        index = np.full(d.shape, -1.0)
        below = 0.0
        for above in self.tones:
            index += np.clip((d - below) / max(above - below, 1e-6), 0.0, 1.0)
            below = above
        return index

    def uniforms(self) -> dict[str, Any]:
        """Values of the ``shaders/tone_map.glsl`` uniforms."""
        return {"u_tam_tones": self.tones, "u_tam_contrast": float(self.contrast)}
