"""The Python API fails where the mistake is made, in Python's terms (issue 12, item 13)."""

from __future__ import annotations

import shutil

import pytest
from tamgen.render import Scene

import tamgen


@pytest.fixture
def scene():
    s = Scene(width=32, height=24)
    yield s
    s.release()


def test_an_unknown_mode_fails_on_assignment_naming_the_allowed_values(scene):
    with pytest.raises(ValueError) as exc:
        scene.mode = "cartoon"
    message = str(exc.value)
    assert "cartoon" in message
    # 'lambert' is a documented mode (Scene's docstring, the README), so it is listed.
    for mode in ("'sketch'", "'toon'", "'lambert'"):
        assert mode in message
    assert scene.mode == "sketch"  # unchanged
    assert "lambert" in Scene.__doc__


@pytest.mark.parametrize("attribute,value,words", [
    ("uv", "sphere", ["'screen'", "'mesh'"]),
    ("tone", "dither", ["'threshold'", "'blend'"]),
    ("light", "left", ["two numbers"]),
    ("rotation", (1.0, 2.0, 3.0), ["two numbers"]),
    ("zoom", 0, ["> 0"]),
    ("line_width", -1.0, ["> 0"]),
    ("ambient", 1.5, [">= 0", "<= 1"]),
    ("threshold", 1.0, ["< 1"]),
    ("creases", 200, ["<= 180"]),
    ("paper", "nocolour", ["unknown colour"]),
    ("color", "nocolour", ["unknown colour"]),
])
def test_bad_settings_fail_on_assignment(scene, attribute, value, words):
    before = getattr(scene, attribute)
    with pytest.raises(ValueError) as exc:
        setattr(scene, attribute, value)
    assert isinstance(exc.value, tamgen.TamgenError)  # the CLI prints it in one line
    message = str(exc.value)
    assert f"Scene.{attribute}" in message
    for word in words:
        assert word in message, message
    assert "--" not in message  # API terms, not command-line flags
    assert getattr(scene, attribute) == before


def test_good_settings_are_kept(scene):
    scene.mode, scene.light, scene.creases, scene.background = "toon", [10, 20], None, None
    assert scene.light == (10.0, 20.0) and scene.creases is None
    scene.color = (200, 100, 50)
    assert scene.render().shape == (24, 32, 3)


def test_render_after_release_is_a_clear_runtime_error():
    s = Scene(width=16, height=16)
    s.render()
    s.release()
    for call in (s.render, lambda: s.set_mesh("cross"), lambda: s.set_pack("pencil")):
        with pytest.raises(RuntimeError, match="released"):
            call()


def test_scene_is_a_context_manager():
    with Scene(width=16, height=16) as s:
        image = s.render()
    assert image.shape == (16, 16, 3)
    with pytest.raises(RuntimeError, match="released"):
        s.render()


def test_load_pack_accepts_bundled_names(tmp_path, monkeypatch):
    for name in ("pencil", "ink"):
        pack = tamgen.load_pack(name)
        assert pack.n_tones == 6 and pack.path == tamgen.bundled_pack_path(name)
    # A folder of that name where the user is wins, as on the command line.
    monkeypatch.chdir(tmp_path)
    shutil.copytree(tamgen.bundled_pack_path("ink"), tmp_path / "pencil")
    assert tamgen.load_pack("pencil").manifest["preset"] == "ink"


def test_parameter_errors_name_the_keyword_not_a_flag():
    with pytest.raises(tamgen.TamgenError) as exc:
        tamgen.generate("pencil", overrides={"widht": 2.0})
    message = str(exc.value)
    assert "'widht'" in message and "did you mean 'width'" in message
    assert "--" not in message
    with pytest.raises(tamgen.TamgenError) as exc:
        tamgen.generate("pencil", overrides={"length_range": 0.5})
    assert "length_range" in str(exc.value) and "--" not in str(exc.value)
    with pytest.raises(tamgen.TamgenError) as exc:
        tamgen.generate("pencil", overrides={"style": "image"})
    assert "stroke_image" in str(exc.value)


def test_replacing_without_force_names_the_keyword(tmp_path):
    pack = tamgen.generate("ink", overrides={"size": 32, "min_size": 8, "candidates": 4})
    tamgen.write_pack(pack, tmp_path / "p")
    with pytest.raises(tamgen.OutputExistsError, match="force=True"):
        tamgen.write_pack(pack, tmp_path / "p")
    tamgen.write_pack(pack, tmp_path / "p", force=True)
