"""Turntables: a full orbit of the model or the light, as an animated GIF or a PNG sequence."""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

import numpy as np


def turntable_frames(scene: Any, n: int, orbit: str = "model",
                     progress: Callable[[int], None] | None = None,
                     alpha: bool = False) -> list[np.ndarray]:
    """``n`` frames of a full orbit, starting from the scene's current view.

    Parameters
    ----------
    scene : tamgen.render.Scene
        The scene to render; its rotation and light are restored afterwards.
    n : int
        Number of frames.
    orbit : {"model", "light"}
        Spin the model about its vertical axis, or swing the light's azimuth.
    progress : callable, optional
        Called with 1 after every frame.
    alpha : bool
        RGBA frames (``scene.render(alpha=True)``: a transparent background).
    """
    if orbit not in ("model", "light"):
        raise ValueError(f"orbit must be 'model' or 'light', not {orbit!r}")
    rotation, light = scene.rotation, scene.light
    yaw0, pitch = rotation
    az0, el = light
    frames = []
    try:
        for i in range(n):
            step = 360.0 * i / n
            if orbit == "model":
                scene.rotation = (yaw0 + step, pitch)
            else:
                scene.light = (az0 + step, el)
            frames.append(scene.render(alpha=alpha))
            if progress is not None:
                progress(1)
    finally:
        scene.rotation, scene.light = rotation, light
    return frames


def save_gif(frames: list[np.ndarray], path: str | os.PathLike, fps: float = 20.0) -> None:
    """Write RGB frames as a looping animated GIF (256 colours, median cut)."""
    from PIL import Image

    from tamgen.ownership import SIGNATURE

    pics = [Image.fromarray(f, mode="RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT)
            for f in frames]
    pics[0].save(path, format="GIF", save_all=True, append_images=pics[1:],
                 duration=round(1000.0 / fps), loop=0, comment=SIGNATURE)
