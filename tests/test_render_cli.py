"""``tamgen render`` / ``models``: outputs, and one clear line for every bad input."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image
from test_render_helpers import synthetic_pack

import tamgen
from tamgen.cli import main


def run(capsys, *args: str) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exc:
        main(list(args))
    out, err = capsys.readouterr()
    return int(exc.value.code or 0), out, err


@pytest.fixture(scope="module")
def pack_dir(tmp_path_factory):
    return tamgen.write_pack(synthetic_pack(size=32, n_levels=3),
                             tmp_path_factory.mktemp("p") / "pack")


def test_render_png(capsys, tmp_path, pack_dir):
    out = tmp_path / "goblet.png"
    code, _, err = run(capsys, "render", "--tam", str(pack_dir), "--size", "96x64",
                       "--light=-90,20", "-o", str(out), "-q")
    assert code == 0, err
    img = np.asarray(Image.open(out))
    assert img.shape == (64, 96, 3)
    assert 5 < (img < 250).any(axis=2).mean() * 100 < 90  # a drawing on paper


def test_render_toon_with_options(capsys, tmp_path):
    out = tmp_path / "spring.png"
    code, _, err = run(capsys, "render", "spring", "--mode", "toon", "--size", "64x64",
                       "--ramp", "#604000,gold", "--line-color", "navy", "--creases", "45",
                       "--line-width", "3", "--background", "#eeeeee", "--rotate", "30,10",
                       "-o", str(out), "-q")
    assert code == 0, err
    colours = {tuple(c) for c in np.asarray(Image.open(out)).reshape(-1, 3)}
    assert (255, 215, 0) in colours and (0x60, 0x40, 0) in colours


def test_turntable_gif(capsys, tmp_path, pack_dir):
    out = tmp_path / "turn.gif"
    code, _, err = run(capsys, "render", "cc-cube", "--tam", str(pack_dir), "--size", "48x48",
                       "--turntable", "4", "--orbit", "light", "-o", str(out), "--quiet")
    assert code == 0, err
    with Image.open(out) as gif:
        assert gif.n_frames == 4
        frames = []
        for i in range(4):
            gif.seek(i)
            frames.append(np.asarray(gif.convert("L"), dtype=float))
    assert np.abs(frames[0] - frames[2]).mean() > 1.0  # the light really moved


def test_a_blank_frame_is_written_with_a_warning(capsys, tmp_path, pack_dir):
    """At --zoom 50 the camera is inside the goblet and nothing shows: the PNG is
    written (it is what was asked for), and one line says why it is blank; a frame
    with the model in it says nothing of the kind."""
    out = tmp_path / "inside.png"
    code, _, err = run(capsys, "render", "--tam", str(pack_dir), "--size", "96x64",
                       "--zoom", "50", "-o", str(out), "-q")
    assert code == 0, err
    assert (np.asarray(Image.open(out)) == 255).all()
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "nothing of goblet is in the frame at --zoom 50" in lines[0]
    assert "smaller --zoom" in lines[0]
    code, _, err = run(capsys, "render", "--tam", str(pack_dir), "--size", "96x64",
                       "-o", str(tmp_path / "seen.png"), "-q")
    assert code == 0 and "nothing of" not in err, err
    # A turntable every frame of which is blank says so once.
    code, _, err = run(capsys, "render", "--tam", str(pack_dir), "--size", "96x64",
                       "--zoom", "50", "--turntable", "2", "-o", str(tmp_path / "t.gif"), "-q")
    assert code == 0 and err.count("nothing of goblet is in the frame") == 1, err


def test_models_lists_every_model(capsys):
    code, out, _ = run(capsys, "models")
    assert code == 0
    names = [line.split()[0] for line in out.splitlines()]
    assert names == ["goblet", "x29", "fractal", "cc-cube", "cross", "vw", "spring"]


@pytest.fixture()
def bad_inputs(tmp_path, pack_dir):
    corrupt = tmp_path / "corrupt.glb"
    corrupt.write_bytes(b"glTF\x02\x00\x00\x00" + bytes(range(100)))
    empty = tmp_path / "empty.stl"
    empty.write_bytes(b"")
    incomplete = tmp_path / "incomplete"
    incomplete.mkdir()
    (incomplete / "tone0_mip0.png").write_bytes(
        (pack_dir / "tone0_mip0.png").read_bytes())
    (incomplete / "tone2_mip0.png").write_bytes(
        (pack_dir / "tone2_mip0.png").read_bytes())
    existing = tmp_path / "exists.png"
    existing.write_bytes(b"keep me")
    out = str(tmp_path / "out.png")
    return {
        # Exit 2: the command line names something that is not there (a usage mistake).
        "missing mesh": (["render", str(tmp_path / "nope.obj"), "-o", out], 2, "does not exist"),
        "corrupt mesh": (["render", str(corrupt), "-o", out], 1, "cannot read mesh"),
        "empty mesh": (["render", str(empty), "-o", out], 1, "empty"),
        "unknown model": (["render", "teapot", "-o", out], 2, "unknown model 'teapot'"),
        "missing pack": (["render", "--tam", str(tmp_path / "nopack"), "-o", out], 2,
                         "does not exist"),
        "bad pack": (["render", "--tam", str(incomplete), "-o", out], 1, "incomplete"),
        "bad size": (["render", "--size", "big", "-o", out], 2, "WIDTHxHEIGHT"),
        "tiny size": (["render", "--size", "4x4", "-o", out], 2, "outside 16..8192"),
        "bad light": (["render", "--light", "north", "-o", out], 2, "AZ,EL"),
        "light too high": (["render", "--light", "0,95", "-o", out], 2, "elevation"),
        "bad colour": (["render", "--line-color", "blurple", "-o", out], 2, "unknown colour"),
        "short ramp": (["render", "--ramp", "red", "-o", out], 2, "at least 2 colours"),
        "existing output": (["render", "-o", str(existing)], 1, "already exists"),
        "gif without turntable": (["render", "-o", str(tmp_path / "a.gif")], 2, ".png"),
        "png turntable": (["render", "--turntable", "3", "-o", out], 2, ".gif"),
        "output folder missing": (["render", "-o", str(tmp_path / "no" / "a.png")], 2,
                                  "does not exist"),
    }


CASES = ["missing mesh", "corrupt mesh", "empty mesh", "unknown model", "missing pack",
         "bad pack", "bad size", "tiny size", "bad light", "light too high", "bad colour",
         "short ramp", "existing output", "gif without turntable", "png turntable",
         "output folder missing"]


@pytest.mark.parametrize("case", CASES)
def test_bad_input_is_one_line_and_a_non_zero_exit(capsys, bad_inputs, case):
    args, want_code, match = bad_inputs[case]
    code, _, err = run(capsys, *args, "--size", "32x32") if "size" not in case \
        else run(capsys, *args)
    assert code == want_code, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("tamgen: error: ")
    assert match in lines[0]
    assert "Traceback" not in err


def test_existing_output_is_kept_and_force_replaces_it(capsys, tmp_path, pack_dir):
    out = tmp_path / "x.png"
    out.write_bytes(b"keep me")
    code, _, _ = run(capsys, "render", "--size", "32x32", "--tam", str(pack_dir), "-o", str(out))
    assert code == 1 and out.read_bytes() == b"keep me"
    # Not even with --force: tamgen did not write it.
    code, _, _ = run(capsys, "render", "--size", "32x32", "--tam", str(pack_dir), "-o", str(out),
                     "--force")
    assert code == 1 and out.read_bytes() == b"keep me"
    out.unlink()
    assert run(capsys, "render", "--size", "16x16", "--tam", str(pack_dir), "-o", str(out),
               "-q")[0] == 0
    code, _, err = run(capsys, "render", "--size", "32x32", "--tam", str(pack_dir),
                       "-o", str(out), "--force", "-q")
    assert code == 0, err
    assert Image.open(out).size == (32, 32)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.png"]  # no temporary left


def test_no_gl_is_one_clear_line(capsys, tmp_path, monkeypatch):
    import tamgen.render.gl.context as context

    monkeypatch.setattr(context, "_offscreen", None)
    monkeypatch.setenv("TAMGEN_GL_BACKEND", "no-such-backend")
    code, _, err = run(capsys, "render", "--mode", "toon", "--size", "32x32",
                       "-o", str(tmp_path / "a.png"))
    assert code == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "OpenGL 3.3" in lines[0] and "install" in lines[0]


def test_help_states_the_conventions(capsys):
    code, out, _ = run(capsys, "render", "--help")
    text = " ".join(out.split())
    assert code == 0
    assert "azimuth 0 = light from the viewer" in text
    assert "+90 = from the viewer's right" in text
    assert "#RRGGBB or a CSS name" in text
    code, out, _ = run(capsys, "view", "--help")
    assert "--frames" in out and "screenshot" in out


def test_a_missing_file_with_an_unknown_suffix_is_not_called_a_model(capsys, tmp_path):
    code, _, err = run(capsys, "render", str(tmp_path / "scan.xyz"), "-o",
                       str(tmp_path / "a.png"))
    assert code == 2 and "does not exist" in err and "unknown model" not in err


def test_render_up_option_and_its_help(tmp_path, capsys):
    import trimesh

    stl = tmp_path / "cone.stl"
    trimesh.creation.cone(radius=0.4, height=2.0).export(stl)
    out = tmp_path / "cone.png"
    code, _, err = run(capsys, "render", str(stl), "--up", "z", "--mode", "toon",
                       "--rotate", "0,0", "--size", "64x64", "-o", str(out))
    assert code == 0, err
    ink = np.asarray(Image.open(out).convert("L")) < 200
    rows, cols = np.nonzero(ink)
    assert np.ptp(rows) > 2 * np.ptp(cols)
    code, _, err = run(capsys, "render", "--up", "w", "-o", str(out))
    assert code == 2 and "--up" in err
    code, help_text, _ = run(capsys, "render", "--help")
    assert code == 0 and "glTF" in help_text and "--up z" in " ".join(help_text.split())
