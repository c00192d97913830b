"""Every command behaves alike (issue 12, items 7-12, 18, 19), driven through the real CLI."""

from __future__ import annotations

import importlib
import json
import os
import re
import shutil
import subprocess
import sys

import click
import numpy as np
import pytest
from cli_run import one_line, run
from PIL import Image

import tamgen
from tamgen.cli import COMMANDS, main

SMALL = ["--size", "32", "--min-size", "8", "--candidates", "8"]


def command(name: str) -> click.Command:
    module, attr = COMMANDS[name][0].split(":")
    return getattr(importlib.import_module(module), attr)


@pytest.fixture(scope="module")
def pack_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("p") / "pack"
    with pytest.raises(SystemExit) as exc:
        main(["generate", "--preset", "ink", *SMALL, "-q", "-o", str(out)])
    assert exc.value.code == 0
    return out


# ------------------------------------------------------------------ 7, 8: options

def leaf_commands(name: str) -> list[tuple[str, click.Command]]:
    """A command, or every sub-command of a group (``cache info``, ``cache clear``)."""
    cmd = command(name)
    if isinstance(cmd, click.Group):
        return [(f"{name} {sub}", cmd.commands[sub]) for sub in cmd.commands]
    return [(name, cmd)]


@pytest.mark.parametrize("name", list(COMMANDS))
def test_every_command_takes_q_and_quiet(name):
    for path, cmd in leaf_commands(name):
        opts = {o for p in cmd.params if isinstance(p, click.Option) for o in p.opts}
        assert {"-q", "--quiet"} <= opts, path


@pytest.mark.parametrize("name", list(COMMANDS))
def test_every_option_has_help_and_shows_its_default(name):
    for path, cmd in leaf_commands(name):
        ctx = click.Context(cmd, info_name=path)
        for param in cmd.params:
            if not isinstance(param, click.Option):
                continue
            assert param.help, f"{path} {param.opts[0]} has no help"
            if param.is_flag or param.required or param.multiple:
                continue
            record = param.get_help_record(ctx)
            assert record is not None and "[default:" in record[1], \
                f"{path} {param.opts[0]} shows no default: {record}"


def test_top_level_help_cuts_nothing_short(capsys):
    code, out, _ = run(["--help"], capsys)
    assert code == 0
    listing = out[out.index("Commands:"):]
    assert "..." not in listing and "…" not in listing
    flat = " ".join(listing.split())
    for name in COMMANDS:
        first = command(name).get_short_help_str(limit=10_000)
        assert " ".join(first.split()) in flat, name


_IMPORTS = """
import sys
from tamgen.cli import main
try:
    main(sys.argv[1:])
except SystemExit as exc:
    assert exc.code == 0, exc.code
print("IMPORTED=" + ",".join(sorted(m for m in ("numba", "moderngl", "skimage", "numpy")
                                   if m in sys.modules)))
"""


@pytest.mark.parametrize("argv, allowed", [(["--help"], ""), (["models", "-q"], "numpy"),
                                           (["models"], "numpy")])
def test_help_and_models_import_no_heavy_package(tmp_path, argv, allowed):
    # A command imports only what it uses: --help not even numpy, the model list no
    # compiler, no OpenGL and no scikit-image.
    result = subprocess.run([sys.executable, "-c", _IMPORTS, *argv], capture_output=True,
                            text=True, cwd=tmp_path,
                            env={**os.environ, "XDG_CACHE_HOME": str(tmp_path)})
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.strip().splitlines()[-1] == f"IMPORTED={allowed}"


_PNG_RENDER_IMPORTS = """
import sys
from tamgen.cli import main
try:
    main(sys.argv[1:])
except SystemExit as exc:
    assert exc.code == 0, exc.code
print("IMPORTED=" + ",".join(sorted(m for m in (
    "urllib.request", "xml.sax.saxutils", "tamgen.render.surface.mapping", "numba",
    "skimage") if m in sys.modules)))
"""


def test_a_png_render_imports_no_svg_or_surface_machinery(tmp_path):
    # A PNG render loads what it draws with: not the SVG writer's XML escaping (which
    # brings urllib's HTTP client), not the --uv surface mapping, no compiler: 0.1 s
    # or more of every warm render.  (A first render also prepares the bundled model
    # with trimesh and scipy; with this session's cache it may or may not be the first.)
    argv = ["render", "goblet", "--size", "64x48", "-q", "-o", str(tmp_path / "r.png")]
    result = subprocess.run([sys.executable, "-c", _PNG_RENDER_IMPORTS, *argv],
                            capture_output=True, text=True, cwd=tmp_path)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.strip().splitlines()[-1] == "IMPORTED="


def test_quiet_prints_nothing_for_every_writer(capsys, tmp_path, pack_dir):
    runs = [
        ["generate", *SMALL, "-q", "-o", tmp_path / "g"],
        ["bake", pack_dir, "-q", "-o", tmp_path / "b"],
        ["export", pack_dir, "-f", "dds", "-q", "-o", tmp_path / "e"],
        ["render", "--size", "32x32", "--tam", pack_dir, "-q", "-o", tmp_path / "r.png"],
        ["inspect", pack_dir, "-q"],
    ]
    for argv in runs:
        code, out, err = run(argv, capsys)
        assert code == 0, err
        assert out == "" and err == "", argv
    code, out, _ = run(["models", "-q"], capsys)
    from tamgen.render.mesh.models import list_models

    assert code == 0 and out.split() == list_models()


# ------------------------------------------------------------------ 9: one stream

def test_wrote_x_goes_to_stderr_for_every_command(capsys, tmp_path, pack_dir):
    runs = {
        "generate": ["generate", *SMALL, "-o", tmp_path / "g"],
        "bake": ["bake", pack_dir, "-o", tmp_path / "b"],
        "export": ["export", pack_dir, "-f", "array", "-o", tmp_path / "e"],
        "render": ["render", "--size", "32x32", "--tam", pack_dir, "-o", tmp_path / "r.png"],
    }
    for name, argv in runs.items():
        code, out, err = run(argv, capsys)
        assert code == 0, err
        assert out == "", f"{name} wrote {out!r} to stdout"
        assert str(argv[argv.index("-o") + 1]) in err, name
    # stdout is for data.
    code, out, _ = run(["inspect", pack_dir, "--json"], capsys)
    assert code == 0 and json.loads(out)["ok"]


# ------------------------------------------------------------------ 10: one line

def test_export_without_format_is_one_line(capsys, pack_dir, tmp_path):
    code, _, err = run(["export", pack_dir, "-o", tmp_path / "x"], capsys)
    assert code == 2
    line = one_line(err)
    assert "--format" in line and "packed-rgb" in line and "zip" in line


def test_bare_tamgen_shows_the_help_not_an_error(capsys):
    code, out, err = run([], capsys)
    assert code == 0 and err == ""
    assert "Commands:" in out and "generate" in out


def test_ctrl_c_exits_130_in_one_line(capsys, tmp_path, monkeypatch):
    import tamgen.generator

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(tamgen.generator, "generate", interrupted)
    code, _, err = run(["generate", *SMALL, "-o", tmp_path / "p"], capsys)
    assert code == 130
    assert [line for line in err.splitlines() if line.strip()] == ["tamgen: interrupted"]
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ 11: messages

def test_a_missing_ramp_image_is_not_called_a_colour(capsys, tmp_path):
    code, _, err = run(["render", "--mode", "toon", "--ramp", "missing.png", "-o",
                        tmp_path / "x.png"], capsys)
    assert code == 2
    line = one_line(err)
    assert "missing.png does not exist" in line and "colour" not in line.split(";")[0]


def test_view_reports_a_missing_mesh_before_the_display(capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    code, _, err = run(["view", "missing.obj"], capsys)
    assert code != 0
    line = one_line(err)
    assert "missing.obj" in line and "display" not in line.lower()


def test_a_missing_or_unreadable_stroke_image_both_exit_2(capsys, tmp_path):
    code, _, err = run(["generate", "--stroke", tmp_path / "none.png", "-o", tmp_path / "a"],
                       capsys)
    assert code == 2 and "none.png" in one_line(err)
    broken = tmp_path / "broken.png"
    broken.write_bytes(b"not a png at all")
    code, _, err = run(["generate", "--stroke", broken, "-o", tmp_path / "b"], capsys)
    assert code == 2 and "broken.png" in one_line(err)
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


# ------------------------------------------------------------------ 12: nothing ignored

@pytest.mark.parametrize("extra", [["--orbit", "light"], ["--fps", "10"]])
def test_turntable_options_without_turntable_are_refused(capsys, tmp_path, extra):
    code, _, err = run(["render", *extra, "-o", tmp_path / "x.png"], capsys)
    assert code == 2
    line = one_line(err)
    assert extra[0] in line and "--turntable" in line
    assert not (tmp_path / "x.png").exists()


def test_zip_export_gets_its_suffix(capsys, tmp_path, pack_dir):
    code, _, err = run(["export", pack_dir, "-f", "zip", "-o", tmp_path / "mypack"], capsys)
    assert code == 0, err
    assert (tmp_path / "mypack.zip").is_file() and not (tmp_path / "mypack").exists()
    assert "mypack.zip" in err
    from tamgen.export import read_zip

    assert read_zip(tmp_path / "mypack.zip").n_tones == 6


def test_pack_bytes_do_not_depend_on_the_folder_name(capsys, tmp_path):
    for folder in ("first", "second"):
        assert run(["generate", *SMALL, "--seed", "3", "-q", "-o", tmp_path / folder],
                   capsys)[0] == 0

    def files(folder: str) -> dict[str, bytes]:
        return {p.name: p.read_bytes() for p in (tmp_path / folder).iterdir()}

    assert files("first") == files("second")
    assert json.loads((tmp_path / "first" / "manifest.json").read_text())["name"] == "pencil"
    assert run(["generate", *SMALL, "--name", "my-hatch", "-q", "-o", tmp_path / "n"],
               capsys)[0] == 0
    assert tamgen.load_pack(tmp_path / "n").name == "my-hatch"
    assert run(["bake", tmp_path / "n", "-q", "-o", tmp_path / "n2"], capsys)[0] == 0
    assert tamgen.load_pack(tmp_path / "n2").name == "my-hatch"


# ------------------------------------------------------------------ 18: one tone

@pytest.mark.parametrize("tone", ["threshold", "blend"])
def test_a_one_tone_pack_renders_from_paper_to_its_tone(capsys, tmp_path, tone):
    pack = tmp_path / "one"
    code, _, err = run(["generate", "--tones", "1", "--size", "64", "--candidates", "16", "-q",
                        "-o", pack], capsys)
    assert code == 0, err
    out = tmp_path / "one.png"
    code, _, err = run(["render", "cc-cube", "--tam", pack, "--tone", tone, "--size", "160x120",
                        "--light=-90,0", "--rotate", "0,0", "--no-silhouettes", "-q",
                        "-o", out], capsys)
    assert code == 0, err
    grey = np.asarray(Image.open(out).convert("L"), dtype=np.float64)
    model = grey < 254
    assert model.mean() > 0.1  # something was drawn
    # Lit from the left: the left of the model is near paper, the right carries the tone.
    cols = np.flatnonzero(model.any(axis=0))
    left = grey[:, cols[0]:cols[0] + len(cols) // 4]
    right = grey[:, cols[-1] - len(cols) // 4:cols[-1]]
    assert left.mean() > right.mean() + 20
    assert (right < 128).mean() > 0.02  # real strokes, not a grey wash


# ------------------------------------------------------------------ 19: inspect's seams

@pytest.mark.parametrize("name", ["pencil", "ink"])
def test_inspect_seam_column_and_summary_agree(capsys, name):
    code, out, _ = run(["inspect", name], capsys)
    assert code == 0
    column = [float(v) for row in re.findall(r"(\d\.\d\d)/(\d\.\d\d)", out) for v in row]
    summary = float(re.search(r"worst seam (\d\.\d\d) \((\d+)\.\.(\d+) px", out).group(1))
    assert max(column) == summary
    assert "seam r/c: worst of rows / columns over levels" in out



@pytest.mark.skipif(shutil.which("xvfb-run") is None, reason="Xvfb is not installed")
def test_view_quiet_drops_status_lines_but_keeps_the_requested_frame_rate(tmp_path, pack_dir):
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    base = [shutil.which("xvfb-run"), "-a", "-s", "-screen 0 640x480x24", sys.executable,
            "-m", "tamgen.cli", "view", "cross", "--tam", str(pack_dir), "--size", "160x120",
            "--frames", "2"]
    loud = subprocess.run(base, capture_output=True, text=True, timeout=120, env=env)
    quiet = subprocess.run([*base, "-q"], capture_output=True, text=True, timeout=120, env=env)
    assert loud.returncode == 0 and quiet.returncode == 0, quiet.stderr
    assert "tamgen view: cross" in loud.stderr
    assert "tamgen view:" not in quiet.stderr
    assert "2 frames in" in quiet.stdout
