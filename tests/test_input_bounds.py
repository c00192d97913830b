"""Every count, size and parameter anyone can hand tamgen is bounded before use (issue 25, 2, 5).

A crafted manifest (``"tones": 1e9``) made ``inspect`` grow past 4 GB; a
30000 x 30000 PNG of 874 KB gave PIL's DecompressionBombError traceback;
``--set candidates=1000000000`` raised MemoryError; JSON or TOML nested 100,000
deep a RecursionError.  Each now ends in one line, fast, with nothing written.
"""

from __future__ import annotations

import json
import os
import shutil
import struct
import time
import zlib

import numpy as np
import pytest
from cli_run import one_line, run
from conftest import SMALL
from PIL import Image

import tamgen
from tamgen.errors import PackError, ParameterError

TINY = ["--size", "32", "--min-size", "8", "--candidates", "4", "-q"]
DEEP = 100_000


def bomb_png(path, side=30_000):
    """A PNG whose header claims ``side`` x ``side`` greyscale pixels, in a few hundred bytes."""
    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))

    rows = zlib.compress(b"\0" * (side + 1) * 64)  # the first rows; the rest is missing
    path.write_bytes(b"\x89PNG\r\n\x1a\n"
                     + chunk(b"IHDR", struct.pack(">IIBBBBB", side, side, 8, 0, 0, 0, 0))
                     + chunk(b"IDAT", rows) + chunk(b"IEND", b""))
    return path


@pytest.fixture(scope="module")
def pack_dir(tmp_path_factory):
    pack = tamgen.generate("pencil", seed=4, overrides={**SMALL, "size": 32})
    return tamgen.write_pack(pack, tmp_path_factory.mktemp("pack") / "pack")


def _edited(pack_dir, tmp_path, edit):
    """A copy of the pack whose manifest ``edit`` changed."""
    copy = tmp_path / "crafted"
    shutil.copytree(pack_dir, copy)
    manifest = json.loads((copy / "manifest.json").read_text())
    edit(manifest)
    (copy / "manifest.json").write_text(json.dumps(manifest))
    return copy


def _set(key, value):
    def edit(manifest):
        target = manifest
        *path, last = key.split(".")
        for part in path:
            target = target[part]
        target[last] = value
    return edit


BAD_MANIFESTS = {
    "tones 1e9": (_set("tones", 10 ** 9), "tones"),
    "tones 2**62": (_set("tones", 2 ** 62), "tones"),
    "tones six": (_set("tones", "six"), "tones"),
    "tones null": (_set("tones", None), "tones"),
    "tones [6]": (_set("tones", [6]), "tones"),
    "sizes 5": (_set("sizes", 5), "sizes"),
    "sizes huge": (_set("sizes", [2 ** 40, 2 ** 39]), "sizes"),
    "targets string": (_set("targets", "0.1,0.2"), "targets"),
    "targets NaN": (_set("targets", [float("nan")] * 6), "targets"),
    "seed seven": (_set("seed", "seven"), "seed"),
    "params.size big": (_set("params.size", "big"), "params"),
    "params.size 2**30": (_set("params.size", 2 ** 30), "size"),
    "params.candidates 1e9": (_set("params.candidates", 10 ** 9), "candidates"),
    "format_version '1'": (_set("format_version", "1"), "format_version"),
}


@pytest.mark.parametrize("case", list(BAD_MANIFESTS))
@pytest.mark.parametrize("command", ["inspect", "export", "bake"])
def test_a_crafted_manifest_ends_in_one_line_at_once(pack_dir, tmp_path, capsys, case, command):
    edit, word = BAD_MANIFESTS[case]
    crafted = _edited(pack_dir, tmp_path, edit)
    out = tmp_path / "out"
    argv = {"inspect": ["inspect", crafted],
            "export": ["export", crafted, "-f", "packed-rgb", "-o", out, "-q"],
            "bake": ["bake", crafted, "--size", "64", "-o", out, "-q"]}[command]
    start = time.perf_counter()
    code, _, err = run(argv, capsys)
    assert code == 1
    line = one_line(err)
    assert word in line and "manifest.json" in line
    assert time.perf_counter() - start < 10
    assert not out.exists()


def test_the_version_message_says_what_is_wrong(pack_dir, tmp_path):
    crafted = _edited(pack_dir, tmp_path, _set("format_version", "1"))
    with pytest.raises(PackError) as exc:
        tamgen.load_pack(crafted)
    # Not "uses pack format version 1, this tamgen reads version 1".
    assert "'1'" in str(exc.value) and "not a whole number" in str(exc.value)


def test_a_hand_made_pack_with_a_huge_tone_number_is_refused_first(pack_dir, tmp_path):
    crafted = tmp_path / "hand"
    crafted.mkdir()
    shutil.copy(pack_dir / "tone0_mip0.png", crafted / "tone0_mip0.png")
    shutil.copy(pack_dir / "tone0_mip0.png", crafted / "tone999999999_mip0.png")
    with pytest.raises(PackError, match="at most 64 tones"):
        tamgen.load_pack(crafted)


@pytest.mark.parametrize("where", ["manifest", "strokes"])
def test_deeply_nested_pack_files_are_refused(pack_dir, tmp_path, capsys, where):
    crafted = tmp_path / "deep"
    shutil.copytree(pack_dir, crafted)
    name = "manifest.json" if where == "manifest" else "strokes.json"
    (crafted / name).write_text('{"format": "tamgen-pack", "x": ' + "[" * DEEP + "]" * DEEP + "}")
    code, _, err = run(["inspect", crafted], capsys)
    assert code == 1
    assert "deep" in one_line(err) and name in one_line(err)


def test_a_stroke_that_cannot_be_drawn_is_refused_by_bake(pack_dir, tmp_path, capsys):
    crafted = tmp_path / "strokes"
    shutil.copytree(pack_dir, crafted)
    data = json.loads((crafted / "strokes.json").read_text())
    data["strokes"][0]["width"] = 1e12  # one stroke covering the whole tile a million times
    (crafted / "strokes.json").write_text(json.dumps(data))
    code, _, err = run(["bake", crafted, "-o", tmp_path / "out", "-q"], capsys)
    assert code == 1 and "width" in one_line(err)


def test_a_tone_image_bomb_is_refused_before_decoding(pack_dir, tmp_path, capsys):
    crafted = tmp_path / "bomb"
    shutil.copytree(pack_dir, crafted)
    bomb_png(crafted / "tone2_mip0.png")
    for argv in (["inspect", crafted], ["export", crafted, "-f", "dds", "-o", tmp_path / "o"]):
        code, _, err = run(argv, capsys)
        assert code == 1
        assert "30000x30000" in one_line(err) and "32x32" in one_line(err)


def test_a_stroke_image_bomb_is_refused_in_one_line(tmp_path, capsys):
    bomb = bomb_png(tmp_path / "pen.png")
    code, _, err = run(["generate", *TINY, "--stroke", bomb, "-o", tmp_path / "p"], capsys)
    assert code == 2
    assert "30000x30000" in one_line(err) and "crop" in one_line(err)
    spec = tmp_path / "spec.toml"
    spec.write_text('[[packs]]\nname = "a"\nset = { size = 32, stroke_image = "pen.png" }\n')
    code, _, err = run(["batch", spec, "-o", tmp_path / "b", "-q"], capsys)
    assert code == 2 and "30000x30000" in one_line(err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pen.png", "spec.toml"]


def test_a_packs_own_stroke_image_bomb_is_refused_by_bake(tmp_path, capsys):
    pen = tmp_path / "pen.png"
    stroke = np.full((12, 80), 255, np.uint8)
    stroke[3:9, 2:78] = 30
    Image.fromarray(stroke).save(pen)
    pack = tamgen.generate("pencil", seed=2, overrides={**SMALL, "size": 32, "style": "image",
                                                         "stroke_image": str(pen)})
    folder = tamgen.write_pack(pack, tmp_path / "pack")
    bomb_png(folder / "stroke.png")
    code, _, err = run(["bake", folder, "-o", tmp_path / "out", "-q"], capsys)
    assert code == 1 and "30000x30000" in one_line(err)


@pytest.mark.parametrize("setting,word", [
    ("candidates=1000000000", "candidates"),
    ("candidates_dark=1000000000", "candidates_dark"),
    ("angle_jitter=1e308", "angle_jitter"),
    ("bend=1e308", "bend"),
    ("wobble=Infinity", "wobble"),
    ("pressure=NaN", "pressure"),
    ("length_range=[1e-300,1e-300]", "length_range"),
    ("width=0.1", "length_range"),  # light strokes at 2048 px: 2.5 million to fill a level
    ("targets=[0.1,NaN]", "targets"),
    ("targets=\"0.1\"", "targets"),
    ("hatching=" + "[" * DEEP + "]" * DEEP, "deep"),
    ("hatching=[{\"from_tone\": 0, \"angles\": [1e400]}]", "hatching"),
    ("tone_range=[0.1,Infinity]", "tone_range"),
])
def test_crafted_parameters_end_in_one_line_at_once(tmp_path, capsys, setting, word):
    extra = (["--set", "darkness_range=[0.01,0.01]", "--set", "size=2048"]
             if setting.startswith("width") else [])
    start = time.perf_counter()
    code, _, err = run(["generate", "-q", "--set", setting, *extra, "-o", tmp_path / "p"],
                       capsys)
    assert code == 2
    assert word in one_line(err)
    assert time.perf_counter() - start < 10
    assert not (tmp_path / "p").exists()


def test_the_size_message_is_right_for_a_power_of_two(tmp_path, capsys):
    code, _, err = run(["generate", *TINY, "--size", "4096", "-o", tmp_path / "p"], capsys)
    assert code == 2
    line = one_line(err)
    assert "4096 is out of range" in line and "not a power of two" not in line
    code, _, err = run(["generate", *TINY, "--size", "300", "-o", tmp_path / "p"], capsys)
    assert "300 is not a power of two" in one_line(err)


def test_bakes_size_message_is_right_for_a_power_of_two(pack_dir, tmp_path, capsys):
    # bake said "size: 4096 is not a power of two from 32 to 2048".
    code, _, err = run(["bake", pack_dir, "--size", "4096", "-q", "-o", tmp_path / "b"], capsys)
    assert code == 2
    line = one_line(err)
    assert "4096 is out of range" in line and "not a power of two" not in line
    assert "'--size'" in line
    code, _, err = run(["bake", pack_dir, "--size", "300", "-q", "-o", tmp_path / "b"], capsys)
    assert code == 2 and "300 is not a power of two" in one_line(err)
    assert not (tmp_path / "b").exists()
    with pytest.raises(ParameterError, match="size: 4096 is out of range"):
        tamgen.bake(pack_dir, size=4096)
    assert tamgen.bake(pack_dir, size=64.0).sizes[0] == 64  # a whole float is still a size


def _with_text(data: dict, document: str, text: str) -> dict:
    """``data`` carrying ``text`` where tamgen writes it back: the pack's name, a stroke's
    extra data."""
    if document == "manifest.json":
        return {**data, "name": text}
    strokes = [dict(s) for s in data["strokes"]]
    strokes[0]["extra"] = {"note": text}
    return {**data, "strokes": strokes}


@pytest.mark.parametrize("document", ["manifest.json", "strokes.json"])
def test_half_a_surrogate_pair_in_a_pack_document_is_one_line(pack_dir, tmp_path, capsys,
                                                              document):
    # JSON may escape half a UTF-16 pair on its own ("\ud800"): such a name loaded,
    # and every write of the pack after it (bake, export) ended in a UnicodeEncodeError
    # traceback.
    crafted = tmp_path / "crafted"
    shutil.copytree(pack_dir, crafted)
    (crafted / ".tamgen-written.json").unlink()
    data = json.loads((crafted / document).read_text())
    (crafted / document).write_text(json.dumps(_with_text(data, document, "mine\ud800")))
    assert "mine\\ud800" in (crafted / document).read_text()
    for argv in (["inspect", crafted], ["bake", crafted, "-q", "-o", tmp_path / "b"],
                 ["export", crafted, "-f", "zip", "-q", "-o", tmp_path / "z.zip"]):
        code, _, err = run(argv, capsys)
        assert code == 1, argv
        line = one_line(err)
        assert document in line and "not valid Unicode" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["crafted"]
    # A whole pair is a character like any other.
    (crafted / document).write_text(json.dumps(_with_text(data, document, "mine \U0001f58b")))
    assert run(["bake", crafted, "-q", "-o", tmp_path / "b"], capsys)[0] == 0


@pytest.mark.parametrize("suffix", [".json", ".toml"])
def test_a_deeply_nested_batch_spec_is_refused(tmp_path, capsys, suffix):
    spec = tmp_path / f"spec{suffix}"
    if suffix == ".json":
        spec.write_text('{"packs": ' + "[" * DEEP + "]" * DEEP + "}")
    else:
        spec.write_text("packs = " + "[" * DEEP + "]" * DEEP + "\n")
    code, _, err = run(["batch", spec, "-o", tmp_path / "out"], capsys)
    assert code == 2
    assert "deep" in one_line(err)
    assert not (tmp_path / "out").exists()


def test_a_record_nested_deeply_makes_force_refuse_not_crash(pack_dir, tmp_path, capsys):
    out = tmp_path / "p"
    shutil.copytree(pack_dir, out)
    (out / ".tamgen-written.json").write_text("[" * DEEP + "]" * DEEP)
    code, _, err = run(["generate", *TINY, "-o", out, "--force"], capsys)
    assert code == 1 and "did not write" in one_line(err)


DEGENERATE_OBJ = "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\nf 1 1 4\nf 4 4 4\n"


@pytest.mark.parametrize("argv", [
    ["render", "--size", "32x24", "-q", "-o", "OUT.png"],
    ["render", "--size", "32x24", "--uv", "surface", "-q", "-o", "OUT.png"],
    ["render", "--size", "32x24", "-q", "-o", "OUT.svg"],
])
def test_a_mesh_of_degenerate_triangles_only_is_one_line(tmp_path, capsys, argv):
    mesh = tmp_path / "flat.obj"
    mesh.write_text(DEGENERATE_OBJ)
    out = str(tmp_path / "out")
    code, _, err = run([argv[0], mesh, *[a.replace("OUT", out) for a in argv[1:]]], capsys)
    assert code != 0
    assert "no triangle with an area" in one_line(err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["flat.obj"]


def test_a_junk_mesh_is_named_as_such(tmp_path, capsys):
    junk = tmp_path / "junk.stl"
    junk.write_bytes(bytes(range(256)) * 3)
    code, _, err = run(["render", junk, "--size", "32x24", "-q", "-o", tmp_path / "r.png"],
                       capsys)
    assert code != 0
    assert "charset_normalizer" not in one_line(err) and "junk.stl" in one_line(err)


def test_control_characters_never_make_an_svg_malformed(tmp_path, capsys):
    import xml.dom.minidom

    mesh = tmp_path / "bad\x01\x1bname.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n")
    out = tmp_path / "d.svg"
    code, _, err = run(["render", mesh, "--size", "48x36", "-q", "-o", out], capsys)
    assert code == 0, err
    xml.dom.minidom.parseString(out.read_bytes())  # well-formed


def test_names_that_are_not_utf8_never_break_a_write(tmp_path, capsys):
    # A command line's or a file name's bytes that are not UTF-8 come in as lone
    # surrogates: `generate --name` failed on the manifest after the whole pack was
    # made, and a web export's page of such a mesh or hand-made pack in a traceback.
    bad = os.fsdecode(b"bad\xffname")
    code, _, err = run(["generate", *TINY, "--name", bad, "-o", tmp_path / "p"], capsys)
    assert code == 2
    line = one_line(err)
    assert "'--name'" in line and "not UTF-8 text" in line and "bad\\xffname" in line
    assert not (tmp_path / "p").exists()
    mesh = tmp_path / f"{bad}.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n")
    hand = tmp_path / bad
    hand.mkdir()
    for image in tamgen.bundled_pack_path("pencil").glob("tone*_mip*.png"):
        shutil.copy(image, hand / image.name)
    for pack, argv in (("pencil", ["--mesh", mesh]), (hand, [])):
        out = tmp_path / "web"
        code, _, err = run(["export", pack, "-f", "web", *argv, "-q", "-o", out], capsys)
        assert code == 0, err
        assert "bad\\xffname" in (out / "index.html").read_text(encoding="utf-8")
        shutil.rmtree(out)


_ONE_PACK = '[[packs]]\nname = "{name}"\nset = {{ size = 32, min_size = 8, candidates = 4 }}\n'


@pytest.mark.parametrize("length", [300, 5000])
def test_a_batch_name_too_long_for_a_folder_is_refused_at_the_spec(tmp_path, capsys, length):
    # 300 bytes failed at write time ("File name too long"), 5000 (> PATH_MAX) in a
    # traceback from the folder check.
    spec = tmp_path / "spec.toml"
    spec.write_text(_ONE_PACK.format(name="a" * length))
    code, _, err = run(["batch", spec, "-o", tmp_path / "out", "-q"], capsys)
    line = one_line(err)
    assert code == 2 and f"{length} bytes is too long" in line and len(line) < 300
    assert not (tmp_path / "out").exists()


def test_batch_paths_longer_than_the_system_allows_are_refused_up_front(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text(_ONE_PACK.format(name="p"))
    deep = tmp_path.joinpath(*["d"] * 2100)  # longer than PATH_MAX
    code, _, err = run(["batch", spec, "-o", deep / "out", "-q"], capsys)
    assert code == 1 and "too long for this system" in one_line(err)
    # A folder that fits, but whose packs' files would not.
    near = tmp_path / ("n" * 200) / ("n" * 200)
    shallow = near
    while len(str(shallow)) < 3990:
        shallow = shallow / ("n" * 200)
    os.makedirs(shallow.parent)
    code, _, err = run(["batch", spec, "-o", shallow, "-q"], capsys)
    assert code == 1 and "longer than this system's" in one_line(err)
    assert not shallow.exists()


@pytest.mark.parametrize("below", [False, True])
def test_a_batch_folder_in_a_symlink_loop_is_one_line(tmp_path, capsys, below):
    spec = tmp_path / "spec.toml"
    spec.write_text(_ONE_PACK.format(name="p"))
    (tmp_path / "a").symlink_to("b")
    (tmp_path / "b").symlink_to("a")
    out = tmp_path / "a" / "out" if below else tmp_path / "a"
    code, _, err = run(["batch", spec, "-o", out, "-q"], capsys)
    assert code == 1 and "symbolic links (a link loop)" in one_line(err)
