"""The passes an illustrator composites (``render --passes``), each its own aligned image.

* ``hatching``: the sketch shading with no lines: the ink alone, its coverage in
  the alpha channel, so that it goes over the toon colour (or any other) as
  strokes on it, and over the paper colour gives the main image back;
* ``lines``: the lines alone (the surface hides those behind it but draws
  nothing, :class:`~tamgen.render.materials.HoldoutMaterial`), RGBA;
* ``toon``: the toon colour with no lines, RGBA;
* ``depth``: the distance from the camera, 16-bit grey, the model's nearest
  point black and its farthest (and the background) white; the distances
  are kept in the PNG's ``tamgen:depth`` text.

Every pass is the same camera, frame and scale as the main image, so they
line up pixel for pixel; the scene's settings are put back afterwards.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

PASSES = ("hatching", "lines", "toon", "depth")


def pass_paths(out: Path) -> dict[str, Path]:
    """Where each pass of the image ``out`` goes: ``NAME.<pass>.png`` beside it."""
    return {name: out.with_name(f"{out.stem}.{name}.png") for name in PASSES}


def render_passes(scene: Any) -> dict[str, tuple[np.ndarray, dict[str, str]]]:
    """Each pass's image and its PNG text (see the module doc); the scene is restored.

    The scene needs a pack (the hatching pass draws with it).
    """
    saved = (scene.mode, scene.background, scene.lines.silhouettes, scene.lines.creases,
             scene.lines.boundaries)
    out: dict[str, tuple[np.ndarray, dict[str, str]]] = {}
    try:
        scene.background = "transparent"
        scene.lines.silhouettes, scene.lines.creases, scene.lines.boundaries = False, None, False
        for name, mode in (("hatching", "sketch"), ("toon", "toon")):
            scene.mode = mode
            out[name] = (scene.render(alpha=True), {})
        out["hatching"] = (ink_layer(out["hatching"][0], scene.paper, scene.ink), {})
        scene.mode = "holdout"
        scene.lines.silhouettes, scene.lines.creases, scene.lines.boundaries = saved[2:]
        out["lines"] = (scene.render(alpha=True), {})
        scene.mode = "sketch"
        out["depth"] = depth_pass(scene)
    finally:
        scene.mode, scene.background = saved[0], saved[1]
        scene.lines.silhouettes, scene.lines.creases, scene.lines.boundaries = saved[2:]
    return {name: out[name] for name in PASSES}


def ink_layer(rgba: np.ndarray, paper: Any, ink: Any) -> np.ndarray:
    """The sketch frame ``rgba`` (paper and ink mixed) as ink whose alpha is its coverage.

    The shader draws ``mix(ink, paper, p)``: the coverage ``1 - p`` comes back as
    the colour's distance from paper towards ink (least squares over the three
    channels), times the model's own alpha (its antialiased outline).  Not modified.
    """
    from ..colors import parse_color

    paper_rgb = np.asarray(parse_color(paper), dtype=np.float64)
    ink_rgb = np.asarray(parse_color(ink), dtype=np.float64)
    span = paper_rgb - ink_rgb
    if not span.any():  # ink the colour of the paper: nothing shows
        return np.zeros_like(rgba)
    colour = rgba[:, :, :3].astype(np.float64)  # unpremultiplied (Scene.render)
    a = rgba[:, :, 3].astype(np.float64) / 255.0
    cover = ((paper_rgb - colour) * span).sum(axis=2) / (span * span).sum()
    alpha = np.clip(cover, 0.0, 1.0) * a
    out = np.empty_like(rgba)
    out[:, :, :3] = np.rint(ink_rgb).astype(np.uint8)
    out[:, :, 3] = np.rint(alpha * 255.0).astype(np.uint8)
    return out


def depth_pass(scene: Any) -> tuple[np.ndarray, dict[str, str]]:
    """The frame's camera distance as 16-bit grey (near black), and the range it spans."""
    from ..svg.frame_buffers import read_frame_buffers

    frame = read_frame_buffers(scene)
    z = frame.depth.astype(np.float64)
    p = frame.proj
    # Window depth back to the eye distance: ndc = 2 z - 1, w = p23 / (ndc + p22) (GL).
    with np.errstate(divide="ignore", invalid="ignore"):
        distance = -p[2, 3] / (-(2.0 * z - 1.0) - p[2, 2])
    model = np.isfinite(frame.tone) & (z < 1.0)
    if not model.any():
        return np.full(z.shape, 65535, dtype=np.uint16), {"tamgen:depth": "empty frame"}
    near, far = float(distance[model].min()), float(distance[model].max())
    span = max(far - near, 1e-9)
    value = np.where(model, (distance - near) / span, 1.0)
    grey = np.rint(np.clip(value, 0.0, 1.0) * 65535.0).astype(np.uint16)
    text = (f"distance from the camera in model units (the model fits a unit sphere): "
            f"black {near:.6g}, white {far:.6g} and the background")
    return grey, {"tamgen:depth": text}
