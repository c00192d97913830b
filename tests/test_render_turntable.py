"""Turntables orbit the model or the light a full turn and leave the scene as it was."""

from __future__ import annotations

import numpy as np
from PIL import Image
from tamgen.render import Scene
from tamgen.render.app.turntable import save_gif, turntable_frames


def test_light_orbit_moves_the_light_and_restores_the_scene(tmp_path):
    scene = Scene(width=96, height=72, samples=0)
    scene.set_mesh("cc-cube")
    scene.mode, scene.silhouettes, scene.threshold = "toon", False, 0.15
    scene.light, scene.rotation = (0.0, 0.0), (0.0, 0.0)
    frames = turntable_frames(scene, 4, "light")
    assert scene.light == (0.0, 0.0) and scene.rotation == (0.0, 0.0)
    lum = [f.astype(float).mean(axis=2) for f in frames]
    half = 48
    # Light from the right (frame 1, +90), then from the left (frame 3, 270 = -90).
    assert lum[1][:, half:].mean() > lum[3][:, half:].mean() + 8
    assert lum[3][:, :half].mean() > lum[1][:, :half].mean() + 8
    save_gif(frames, tmp_path / "t.gif", fps=10)
    with Image.open(tmp_path / "t.gif") as gif:
        assert gif.n_frames == 4
        assert not np.array_equal(np.asarray(gif.convert("L")), np.full((72, 96), 255))
    scene.release()
