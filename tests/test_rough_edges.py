"""What a new user hit (issue 24, part 3): exit codes, messages, names, options.

Each test runs the command line as the user did and checks the one line
they get back and the exit code under one rule (tamgen/errors.py): 2 when the
command line is wrong as written (an option, value, command, file or folder
that is not there, options that do not go together), 1 when what it names is
there but cannot be read or done.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from cli_run import one_line
from cli_run import run as cli_run

import tamgen


def run(capsys, *args):
    code, out, err = cli_run(list(args), capsys)
    return int(code or 0), out, err


@pytest.fixture(scope="module")
def packs(tmp_path_factory):
    """Two small pencil packs written without --name (folders ``mypack`` and ``other``)."""
    from conftest import small_pack

    tmp = tmp_path_factory.mktemp("packs")
    return {name: tamgen.write_pack(small_pack("pencil", seed=seed, tones=3), tmp / name)
            for name, seed in (("mypack", 3), ("other", 4))}


# ------------------------------------------------------------------ exit codes (item 7)

def _cases(tmp, packs):
    broken = tmp / "broken.obj"
    broken.write_text("this is not a mesh\n")
    nan = tmp / "nan.obj"
    nan.write_text("v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n")
    no_manifest = tmp / "no_manifest"
    no_manifest.mkdir()
    for f in packs["mypack"].iterdir():
        if f.name.startswith("tone") or f.name == "strokes.json":
            (no_manifest / f.name).write_bytes(f.read_bytes())
    exists = tmp / "exists.png"
    exists.write_bytes(b"mine")
    out = str(tmp / "out.png")
    return [
        # 2: the command line is wrong as written.
        (["render", str(tmp / "nope.obj"), "-o", out], 2, "does not exist"),
        (["render", "teapot", "-o", out], 2, "unknown model"),
        (["generate", "--stroke", str(tmp / "nope.png"), "-o", str(tmp / "p")], 2,
         "does not exist"),
        (["render", "--tam", str(tmp / "nopack"), "-o", out], 2, "does not exist"),
        (["inspect", str(tmp / "nopack")], 2, "does not exist"),
        (["render", "--mode", "toon", "-o", str(tmp / "x.svg")], 2, "sketch mode only"),
        (["render", "--uv", "mesh", "-o", str(tmp / "x.svg")], 2, "--uv screen or --uv surface"),
        (["render", "--tone", "blend", "--mode", "toon", "-o", out], 2, "only applies"),
        (["render", "-o", str(tmp / "nofolder" / "x.png")], 2, "does not exist"),
        (["rendr", "goblet"], 2, "did you mean `tamgen render`"),
        # 1: what it names is there, but cannot be read or done.
        (["render", str(broken), "-o", out], 1, "holds no triangle mesh"),
        (["render", str(nan), "-o", out], 1, "NaN"),
        (["render", "-o", str(exists)], 1, "already exists"),
        (["bake", str(no_manifest), "--size", "32", "-o", str(tmp / "b")], 1, "manifest.json"),
        (["render", "--uv", "mesh", "-o", out], 1, "no texture coordinates"),
    ]


def test_one_exit_code_rule(capsys, tmp_path, packs):
    for args, want, words in _cases(tmp_path, packs):
        code, _, err = run(capsys, *args, *(["--size", "32x32"] if args[0] == "render" else []))
        assert code == want, (args, err)
        assert words in one_line(err), (args, err)
    assert (tmp_path / "exists.png").read_bytes() == b"mine"
    assert not (tmp_path / "out.png").exists() and not (tmp_path / "x.svg").exists()


def test_the_readme_states_the_rule():
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    text = " ".join(readme.split())
    assert "2 for a usage mistake" in text and "a file or folder it names that is not there" \
        in text


# ------------------------------------------------------------------ messages (item 8)

def test_a_preset_name_as_a_pack_says_how_to_make_that_preset(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, err = run(capsys, "render", "--tam", "crosshatch", "-o", "x.png")
    line = one_line(err)
    assert code == 2 and "tamgen generate --preset crosshatch -o crosshatch" in line
    assert "bundled: pencil, ink" in line


def test_a_zip_an_export_or_a_batch_given_as_a_pack_says_what_it_is(capsys, tmp_path, packs):
    zipped = tmp_path / "p.zip"
    assert run(capsys, "export", packs["mypack"], "-f", "zip", "-o", zipped, "-q")[0] == 0
    web = tmp_path / "web"
    assert run(capsys, "export", packs["mypack"], "-f", "packed-rgb", "-o", web, "-q")[0] == 0
    batch = tmp_path / "batch"
    batch.mkdir()
    for name in ("a", "b"):
        tamgen.write_pack(tamgen.load_pack(packs["mypack"]), batch / name)
    for target, words in ((zipped, "is a zip archive"), (web, "exported as packed-rgb"),
                          (batch, f"holds packs (a, b), not a pack's images; give one of "
                                  f"them, e.g. {batch / 'a'}")):
        code, _, err = run(capsys, "render", "--tam", target, "--size", "32x32", "-o",
                           tmp_path / "x.png")
        assert code == 1 and words in one_line(err), err
        assert "holds no tone" not in err


def test_a_pack_without_its_manifest_names_the_manifest(capsys, tmp_path, packs):
    copy = tmp_path / "copy"
    copy.mkdir()
    for f in packs["mypack"].iterdir():
        if f.name != "manifest.json" and not f.name.startswith("."):
            (copy / f.name).write_bytes(f.read_bytes())
    assert (copy / "strokes.json").exists()
    code, _, err = run(capsys, "bake", copy, "--size", "32", "-o", tmp_path / "b")
    line = one_line(err)
    assert code == 1 and "no manifest.json" in line and "strokes.json" not in line.split(";")[0]


def test_nan_and_huge_coordinates(capsys, tmp_path):
    nan = tmp_path / "nan.obj"
    nan.write_text("v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n")
    code, _, err = run(capsys, "render", nan, "--size", "32x32", "-o", tmp_path / "a.png")
    assert code == 1 and "NaN or infinite coordinate" in one_line(err)
    assert "no faces" not in err
    # A tetrahedron 1e30 across: drawn, with no numpy warning or site-packages path.
    huge = tmp_path / "huge.obj"
    huge.write_text("v 0 0 0\nv 1e30 0 0\nv 0 1e30 0\nv 0 0 1e30\n"
                    "f 1 3 2\nf 1 4 3\nf 1 2 4\nf 2 3 4\n")
    code, _, err = run(capsys, "render", huge, "--size", "48x48", "-o", tmp_path / "b.png", "-q")
    assert code == 0, err
    assert "RuntimeWarning" not in err and "site-packages" not in err and not err.strip()
    from PIL import Image

    assert (np.asarray(Image.open(tmp_path / "b.png").convert("L")) < 128).mean() > 0.02


@pytest.mark.parametrize("typo, meant", [("rendr", "render"), ("inspct", "inspect"),
                                         ("exprot", "export")])
def test_a_mistyped_command_gets_a_suggestion(capsys, typo, meant):
    code, _, err = run(capsys, typo)
    assert code == 2 and f"did you mean `tamgen {meant}`?" in one_line(err)


def test_missing_uvs_name_the_option(capsys, tmp_path):
    code, _, err = run(capsys, "render", "--uv", "mesh", "--size", "32x32", "-o",
                       tmp_path / "a.png")
    line = one_line(err)
    assert code == 1  # the mesh is there, it has no UVs: a failure, not a usage mistake
    assert "--uv screen" in line and "uv 'screen'" not in line.replace("scene.uv = 'screen'", "")


# ------------------------------------------------------------------ pack names (item 2)

def test_packs_are_called_by_their_folder(capsys, tmp_path, packs):
    # The manifest keeps the preset's name: the bytes do not depend on the folder.
    manifests = [json.loads((p / "manifest.json").read_text()) for p in packs.values()]
    assert {m["name"] for m in manifests} == {"pencil"}
    assert [tamgen.load_pack(p).name for p in packs.values()] == ["mypack", "other"]
    # Zips of two pencil packs unpack into their own folders.
    tops = []
    for name, folder in packs.items():
        out = tmp_path / f"{name}.zip"
        assert run(capsys, "export", folder, "-f", "zip", "-o", out, "-q")[0] == 0
        with zipfile.ZipFile(out) as zf:
            tops.append({n.split("/")[0] for n in zf.namelist()})
    assert tops == [{"mypack"}, {"other"}]
    # The web export's menu names each pack by its folder.
    web = tmp_path / "web"
    code, _, err = run(capsys, "export", packs["mypack"], "-f", "web", "--also",
                       packs["other"], "--also", "ink", "-o", web, "-q")
    assert code == 0, err
    data = (web / "tamgen-data.js").read_text()
    assert '"mypack"' in data and '"other"' in data and '"ink"' in data
    # An error names the folder.
    bad = tmp_path / "bad_nonest"
    tamgen.write_pack(tamgen.load_pack(packs["mypack"]), bad)
    (bad / "tone1_mip1.png").write_bytes((bad / "tone0_mip0.png").read_bytes())
    code, _, err = run(capsys, "export", bad, "-f", "dds", "-o", tmp_path / "d")
    assert "bad_nonest" in err and "pack pencil" not in err
    # --name still wins.
    named = tamgen.write_pack(tamgen.load_pack(packs["mypack"]), tmp_path / "n")
    manifest = json.loads((named / "manifest.json").read_text())
    manifest["name"] = "Graphite"
    (named / "manifest.json").write_text(json.dumps(manifest))
    assert tamgen.load_pack(named).name == "Graphite"


@pytest.mark.skipif(shutil.which("xvfb-run") is None, reason="Xvfb is not installed")
def test_view_names_the_folder(packs):
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    proc = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 640x480x24", sys.executable, "-m",
                           "tamgen.cli", "view", "cross", "--tam", str(packs["mypack"]),
                           "--size", "160x120", "--frames", "2"],
                          capture_output=True, text=True, timeout=120, env=env)
    assert proc.returncode == 0, proc.stderr
    assert "pack mypack;" in proc.stderr and "pack pencil" not in proc.stderr


# ------------------------------------------------------------------ ignored options (item 5)

@pytest.mark.parametrize("args, flag", [
    (["--plotter"], "--plotter"),
    (["--margin", "5"], "--margin"),
    (["--mode", "toon", "--tone", "blend"], "--tone"),
    (["--mode", "toon", "--uv", "surface"], "--uv"),
    (["--tiles", "4"], "--tiles"),
    (["--uv", "surface", "--stroke-scale", "2"], "--stroke-scale"),
    (["--ramp", "red,blue"], "--ramp"),
    (["--fps", "10"], "--fps"),
])
def test_an_option_that_changes_nothing_is_a_usage_mistake(capsys, tmp_path, args, flag):
    out = tmp_path / "x.png"
    code, _, err = run(capsys, "render", "--size", "32x32", *args, "-o", out)
    line = one_line(err)
    assert code == 2 and f"{flag} only applies to" in line and f"drop {flag}" in line
    assert not out.exists()


def test_a_repeated_tam_is_a_usage_mistake(capsys, tmp_path):
    code, _, err = run(capsys, "render", "--tam", "pencil", "--tam", "ink", "-o",
                       tmp_path / "x.png")
    assert code == 2 and "given 2 times (pencil, ink); give one pack" in one_line(err)


def test_the_same_options_where_they_apply_are_taken(capsys, tmp_path):
    for args in (["--mode", "toon", "--ramp", "red,blue"], ["--uv", "surface", "--tiles", "4"],
                 ["--tone", "blend", "--stroke-scale", "2"]):
        code, _, err = run(capsys, "render", "--size", "32x32", *args, "-o",
                           tmp_path / "x.png", "--force", "-q")
        assert code == 0, (args, err)


# ------------------------------------------------------------------ toon textures (item 1)

def _textured(tmp_path, kind: str):
    """A box whose front face shows a texture: left half red, right half blue."""
    import trimesh
    from PIL import Image

    texture = np.zeros((64, 64, 3), np.uint8)
    texture[:, :32], texture[:, 32:] = (220, 40, 40), (40, 60, 220)
    box = trimesh.creation.box()
    uv = np.c_[box.vertices[:, 0] + 0.5, box.vertices[:, 1] + 0.5]
    if kind == "glb":  # a PBR material with a baseColorTexture and no baseColorFactor
        material = trimesh.visual.material.PBRMaterial(baseColorTexture=Image.fromarray(texture))
    else:  # an OBJ with its MTL's map_Kd (trimesh writes Kd 0.4 beside it)
        material = trimesh.visual.material.SimpleMaterial(image=Image.fromarray(texture))
    box.visual = trimesh.visual.TextureVisuals(uv=uv, material=material)
    path = tmp_path / f"box.{kind}"
    box.export(path)
    return path


@pytest.mark.parametrize("kind", ["glb", "obj"])
def test_toon_shows_the_base_colour_texture(capsys, tmp_path, kind):
    from PIL import Image

    mesh = _textured(tmp_path, kind)
    out = tmp_path / "toon.png"
    code, _, err = run(capsys, "render", mesh, "--mode", "toon", "--rotate", "0,0", "--light",
                       "0,0", "--no-silhouettes", "--size", "200x200", "-o", out, "-q")
    assert code == 0, err
    image = np.asarray(Image.open(out).convert("RGB")).astype(int)
    left, right = image[100, 75], image[100, 125]  # the front face, fully lit
    assert np.abs(left - (220, 40, 40)).max() <= 12, left  # not trimesh's grey (102, 102, 102)
    assert np.abs(right - (40, 60, 220)).max() <= 12, right
    # --color still overrides the mesh's own colours.
    code, _, err = run(capsys, "render", mesh, "--mode", "toon", "--rotate", "0,0", "--light",
                       "0,0", "--color", "white", "--size", "200x200", "-o", out, "--force",
                       "-q")
    image = np.asarray(Image.open(out).convert("RGB")).astype(int)
    assert (image[100, 75] > 240).all() and (image[100, 125] > 240).all()


# ------------------------------------------------------------------ --ramp's order (item 6)

def test_a_colour_list_and_a_ramp_image_read_in_one_order(capsys, tmp_path):
    from PIL import Image

    strip = np.zeros((1, 2, 3), np.uint8)
    strip[0, 0], strip[0, 1] = (0, 0, 128), (135, 206, 235)  # navy (left), skyblue (right)
    Image.fromarray(strip).save(tmp_path / "ramp.png")
    images = []
    for ramp in ("navy,skyblue", str(tmp_path / "ramp.png")):
        out = tmp_path / f"t{len(images)}.png"
        code, _, err = run(capsys, "render", "--mode", "toon", "--ramp", ramp, "--light", "0,0",
                           "--rotate", "0,0", "--size", "96x96", "--no-silhouettes", "-o", out,
                           "-q")
        assert code == 0, err
        images.append(np.asarray(Image.open(out).convert("RGB")))
    assert np.array_equal(images[0], images[1])
    # Shadow first: lit from the viewer, the middle of the goblet's cup is the last colour.
    assert tuple(images[0][40, 48]) == (135, 206, 235), images[0][40, 48]


# ------------------------------------------------------------------ open meshes (item 12)

def test_an_open_mesh_is_outlined_where_it_ends_by_default(capsys, tmp_path):
    import trimesh
    from PIL import Image

    sphere = trimesh.creation.icosphere(subdivisions=3)
    bowl = sphere.submesh([np.flatnonzero(sphere.triangles_center[:, 1] > -0.2)], append=True)
    bowl.export(tmp_path / "bowl.obj")
    inked = {}
    for name, extra in (("default", []), ("off", ["--no-boundaries"])):
        out = tmp_path / f"{name}.png"
        code, _, err = run(capsys, "render", tmp_path / "bowl.obj", "--ink", "white", "--size",
                           "160x120", "--rotate", "20,30", *extra, "-o", out, "-q")
        assert code == 0, err
        inked[name] = (np.asarray(Image.open(out).convert("L")) < 128).sum()
    # The rim, where the shell is cut, is drawn as well as the silhouette.
    assert inked["default"] > 1.2 * inked["off"], inked
    # A closed mesh has no boundary: the default changes nothing there.
    from tamgen.render import Scene

    with Scene(64, 48) as scene:
        assert scene.boundaries
        scene.set_mesh("goblet")
        assert len(scene.edges.boundary) == 0


# ------------------------------------------------------------------ bake --size 64 (item 11)

def test_baking_strokes_below_a_pixel_is_warned(capsys, tmp_path):
    code, _, err = run(capsys, "bake", "pencil", "--size", "64", "-o", tmp_path / "a", "-q")
    assert code == 0, err
    assert "warning" in err and "0.4 px wide (from 1.6 px at 256 px)" in err
    assert "--keep-width" in err  # the fix, and -q never hides a warning
    for extra in (["--size", "128"], ["--size", "64", "--keep-width"]):
        code, _, err = run(capsys, "bake", "pencil", *extra, "-o", tmp_path / "b", "--force",
                           "-q")
        assert code == 0 and "warning" not in err, (extra, err)


# ------------------------------------------------------------------ the API (item 10)

@pytest.mark.parametrize("name, bad", [
    ("smooth_angle", 500), ("smooth_angle", "sharp"), ("width", 0), ("height", 2.5),
    ("width", float("nan")), ("camera", "front"), ("lighting", None), ("lines", 3),
    ("zoom", 0), ("line_width", -1), ("mode", "cartoon"), ("tone", "dither"),
    ("light", "north"), ("paper", "blurple"), ("creases", 500),
])
def test_a_scene_setting_is_checked_where_it_is_assigned(name, bad):
    from tamgen.render import Scene
    from tamgen.render.settings import SettingError

    with Scene(32, 32) as scene:
        before = getattr(scene, name)
        with pytest.raises(SettingError, match=name):
            setattr(scene, name, bad)
        assert getattr(scene, name) == before or before != before  # unchanged


def test_good_settings_still_render():
    from tamgen.render import Scene

    with Scene(32, 32) as scene:
        scene.smooth_angle, scene.width = 45, np.int64(40)
        assert scene.render().shape == (32, 40, 3)
        scene.smooth_angle = None
        assert scene.render().shape == (32, 40, 3)


# ------------------------------------------------------------------ the web export (item 9)

def test_web_export_warns_about_packs_that_do_not_nest_and_large_pages(capsys, tmp_path,
                                                                        packs, monkeypatch):
    from tamgen.render.web import export as web

    bad = tmp_path / "bad_nonest"
    tamgen.write_pack(tamgen.load_pack(packs["mypack"]), bad)
    (bad / "tone2_mip1.png").write_bytes((bad / "tone0_mip1.png").read_bytes())
    code, _, err = run(capsys, "export", bad, "-f", "web", "-o", tmp_path / "w", "-q")
    assert code == 0, err
    assert "warning: pack bad_nonest: tones 1 and 2 do not nest" in err and "blend only" in err
    # A page larger than the limit names what makes it large (a 2048 px pack: ~50 MB).
    monkeypatch.setattr(web, "SIZE_WARNING_BYTES", 500_000)
    code, _, err = run(capsys, "export", packs["mypack"], "-f", "web", "--also", "ink", "-o",
                       tmp_path / "w2", "-q")
    assert code == 0 and "MB (pack ink (256 px)" in err and "tamgen bake" in err, err
    monkeypatch.undo()
    code, _, err = run(capsys, "export", packs["mypack"], "-f", "web", "-o", tmp_path / "w3",
                       "-q")
    assert code == 0 and not err.strip(), err


# ------------------------------------------------------------------ 64 tones (item 3)

def test_more_tones_than_the_previewer_draws_are_warned_about(capsys, tmp_path):
    small = ["--size", "32", "--min-size", "32", "--candidates", "2", "-q"]
    code, _, err = run(capsys, "generate", "--tones", "30", *small, "-o", tmp_path / "a")
    assert code == 0, err
    assert "warning: 30 tones" in err and "at most 24 tones" in err and "--tones 24" in err
    assert tamgen.load_pack(tmp_path / "a").n_tones == 30  # written all the same
    # Rendered anyway, it is refused in one line that says what to do instead.
    code, _, err = run(capsys, "render", "goblet", "--tam", tmp_path / "a", "-o",
                       tmp_path / "a.png")
    line = one_line(err)
    assert code == 1 and "30 tones" in line and "--tones 24" in line and "--format web" in line
    assert not (tmp_path / "a.png").exists()
    code, _, err = run(capsys, "generate", "--tones", "24", *small, "-o", tmp_path / "b")
    assert code == 0 and "warning" not in err, err
