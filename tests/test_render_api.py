"""The Python API the demo gallery uses: ``tamgen.render.Scene`` and the bundled models."""

from __future__ import annotations

import numpy as np
import pytest
from test_render_helpers import assert_not_blank, synthetic_pack


def test_scene_api_round_trip(tmp_path):
    from tamgen.render import Scene
    from tamgen.render.mesh.models import list_models, load_model

    import tamgen

    scene = Scene(width=120, height=90)
    pack_dir = tamgen.write_pack(synthetic_pack(size=32, n_levels=3), tmp_path / "p")
    scene.set_pack(pack_dir)                  # a folder
    scene.set_pack(tamgen.load_pack(pack_dir))  # or a Pack
    scene.set_mesh(load_model(list_models()[0]))
    scene.mode = "sketch"
    scene.light = (-45.0, 30.0)
    scene.rotation = (30.0, 10.0)
    scene.zoom = 1.2
    scene.silhouettes, scene.creases, scene.line_width = True, 60.0, 1.5
    scene.line_color, scene.background = "darkred", "#fafaf0"
    img = scene.render()
    assert img.shape == (90, 120, 3) and img.dtype == np.uint8
    assert_not_blank(img)
    assert tuple(img[0, 0]) == (0xFA, 0xFA, 0xF0)
    scene.mode, scene.ramp, scene.color = "toon", None, "teal"
    assert_not_blank(scene.render())
    scene.resize(64, 48)
    assert scene.render().shape == (48, 64, 3)
    scene.release()


def test_one_shared_offscreen_context():
    from tamgen.render import Scene

    a, b = Scene(width=32, height=32), Scene(width=32, height=32)
    assert a.ctx is b.ctx
    a.release()
    b.release()


def test_bad_settings_raise_tamgen_errors():
    from tamgen.render import Scene

    import tamgen

    scene = Scene(width=32, height=32)
    scene.set_mesh("cross")
    # Refused where the mistake is made, not at the next render() (tests/test_api_errors.py).
    with pytest.raises(tamgen.TamgenError, match=r"Scene\.mode must be one of"):
        scene.mode = "watercolour"
    with pytest.raises(tamgen.TamgenError, match="light must be two numbers"):
        scene.light = (1.0,)
    with pytest.raises(tamgen.TamgenError, match="unknown colour"):
        scene.line_color = "nocolour"
    assert scene.render().shape == (32, 32, 3)  # the scene is unharmed
    scene.release()
