"""The mip levels of one tone column as they are drawn.

Generation and re-baking both draw through :class:`LevelStack`, stroke by
stroke in id order, so a re-bake at the pack's own size repeats every
floating-point operation of the generator and reproduces it bit for bit.
"""

from __future__ import annotations

import numpy as np

from .strokes import Stroke, composite, paper_tooth, rasterize


class LevelStack:
    """Paper (1 = white) of every level of a column, finest first.

    Parameters
    ----------
    sizes : list of int
        Edge of every level, finest first.
    seed : int
        Seed of the paper's tooth.
    grain : float
        How much the tooth shows through pencil strokes.
    stroke_image : ndarray, optional
        Coverage of a user's stroke image, for image strokes.
    width_scale : float
        Multiplies every stroke's width (re-baking at another size).
    """

    def __init__(self, sizes: list[int], seed: int, grain: float = 0.0,
                 stroke_image: np.ndarray | None = None, width_scale: float = 1.0):
        self.sizes = list(sizes)
        # One buffer, every level a view of it: the score-field kernels take it whole.
        self.buffer = np.ones(sum(s * s for s in self.sizes), dtype=np.float64)
        starts = np.cumsum([0] + [s * s for s in self.sizes])
        self.papers = [self.buffer[a:a + s * s].reshape(s, s)
                       for a, s in zip(starts, self.sizes)]
        self.grain = float(grain)
        self.tooth = [paper_tooth(seed, s) for s in self.sizes] if grain > 0 else None
        self.stroke_image = stroke_image
        self.width_scale = float(width_scale)

    @classmethod
    def for_params(cls, params, sizes: list[int], seed: int,
                   stroke_image: np.ndarray | None = None,
                   width_scale: float = 1.0) -> LevelStack:
        """The stack a pack with ``params`` is drawn on (only pencil shows paper grain)."""
        grain = params.grain if params.style == "pencil" else 0.0
        return cls(sizes, seed, grain=grain, stroke_image=stroke_image, width_scale=width_scale)

    def stamp(self, stroke: Stroke, level: int) -> tuple[np.ndarray, np.ndarray]:
        """Pixels and coverage of ``stroke`` at ``level``, without drawing it."""
        if self.width_scale != 1.0:
            stroke = Stroke.from_json(stroke.to_json())
            stroke.width *= self.width_scale
        tooth = None if self.tooth is None else self.tooth[level]
        return rasterize(stroke, self.sizes[level], tooth=tooth, grain=self.grain,
                         image=self.stroke_image)

    def draw(self, stroke: Stroke, levels: range | None = None) -> None:
        """Draw ``stroke`` into its level and every finer level (of ``levels``, if given)."""
        for level in range(min(stroke.level, len(self.sizes) - 1), -1, -1):
            if levels is None or level in levels:
                flat, cover = self.stamp(stroke, level)
                composite(self.papers[level], flat, cover)

    def draw_stamps(self, stamps: list[tuple[np.ndarray, np.ndarray]]) -> None:
        """Draw stamps made by :meth:`stamp`, ``stamps[i]`` into level ``i``.

        The same arithmetic as :meth:`draw`, which re-baking uses.
        """
        for level in range(len(stamps) - 1, -1, -1):
            composite(self.papers[level], *stamps[level])

    def darkness(self, level: int) -> float:
        """Mean darkness of ``level`` (summed in a fixed order, the same on every CPU)."""
        from . import kernels

        paper = self.papers[level]
        return 1.0 - kernels.sum(paper.reshape(-1)) / paper.size

    def snapshot(self) -> list[np.ndarray]:
        """The column as 8-bit images (255 = paper), finest first."""
        return [to_uint8(p) for p in self.papers]


def to_uint8(paper: np.ndarray) -> np.ndarray:
    """Quantise paper to 8 bits.  Monotone, so a darker float image stays darker."""
    from . import kernels

    out = np.empty(paper.shape, dtype=np.uint8)
    kernels.to_uint8(np.ascontiguousarray(paper, dtype=np.float64).reshape(-1), out.reshape(-1))
    return out
