"""A pack or a batch spec names only its own files: no name reads or writes outside.

A crafted ``manifest.json`` used to say ``"stroke_image": "../payload.png"``
(or an absolute path); ``tamgen bake`` then copied that file over the user's
file of the same name beside the output, and ``inspect``, the SVG export and
``render -o x.svg`` read any image on disk through it.
"""

from __future__ import annotations

import json
import os
import shutil

import numpy as np
import pytest
from cli_run import one_line, run
from conftest import SMALL
from PIL import Image

import tamgen
from tamgen.errors import PackError


@pytest.fixture(scope="module")
def image_pack_dir(tmp_path_factory):
    """A small pack drawn with a user's stroke image (it carries stroke.png)."""
    root = tmp_path_factory.mktemp("image-pack")
    pen = root / "pen.png"
    stroke = np.full((12, 80), 255, np.uint8)
    stroke[3:9, 2:78] = 30
    Image.fromarray(stroke).save(pen)
    pack = tamgen.generate("pencil", seed=2, overrides={**SMALL, "style": "image",
                                                         "stroke_image": str(pen)})
    return tamgen.write_pack(pack, root / "pack")


def _crafted(image_pack_dir, tmp_path, *, top=None, params=None):
    """A copy of the image pack in tmp_path/evil whose manifest names other files."""
    evil = tmp_path / "evil"
    shutil.copytree(image_pack_dir, evil)
    (evil / ".tamgen-written.json").unlink(missing_ok=True)
    manifest = json.loads((evil / "manifest.json").read_text())
    if top is not None:
        manifest["stroke_image"] = top
    if params is not None:
        manifest["params"]["stroke_image"] = params
    (evil / "manifest.json").write_text(json.dumps(manifest))
    return evil


def _victim(tmp_path, name="payload.png"):
    """A file of the user's beside the pack, and a payload image an attacker would plant."""
    victim = tmp_path / name
    victim.write_bytes(b"the user's own file\n")
    return victim


@pytest.mark.parametrize("where", ["top", "params", "both"])
def test_bake_of_a_pack_naming_a_file_outside_writes_nothing_outside(
        image_pack_dir, tmp_path, capsys, where):
    victim = _victim(tmp_path, ".profile")
    name = "../.profile"
    evil = _crafted(image_pack_dir, tmp_path,
                    top=name if where in ("top", "both") else None,
                    params=name if where in ("params", "both") else None)
    before = sorted(p.name for p in tmp_path.iterdir())
    code, _, err = run(["bake", evil, "-o", tmp_path / "baked"], capsys)
    assert code == 1
    line = one_line(err)
    assert "stroke_image" in line and "stroke.png" in line
    assert victim.read_bytes() == b"the user's own file\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # no output, no temp left


def test_an_absolute_stroke_image_is_refused_everywhere_it_is_read(image_pack_dir, tmp_path,
                                                                    capsys):
    outside = tmp_path / "secret.png"
    Image.fromarray(np.zeros((8, 40), np.uint8)).save(outside)
    evil = _crafted(image_pack_dir, tmp_path, top=str(outside), params=str(outside))
    for argv in (["inspect", evil],
                 ["bake", evil, "-o", tmp_path / "b"],
                 ["export", evil, "--format", "svg", "-o", tmp_path / "svg"],
                 ["export", evil, "--format", "zip", "-o", tmp_path / "z.zip"],
                 ["render", "goblet", "--tam", evil, "--size", "64x48",
                  "-o", tmp_path / "x.svg"]):
        code, _, err = run(argv, capsys)
        assert code != 0, argv
        assert "is not" in one_line(err) or "names no other file" in one_line(err)
    assert not (tmp_path / "b").exists() and not (tmp_path / "svg").exists()
    assert not (tmp_path / "z.zip").exists() and not (tmp_path / "x.svg").exists()


def test_load_pack_refuses_names_that_leave_the_folder(image_pack_dir, tmp_path):
    for bad in ("../x.png", "/etc/passwd", "sub/stroke.png", "..", "C:stroke.png"):
        evil = _crafted(image_pack_dir, tmp_path / bad.replace("/", "_").replace(":", "_"),
                        top=bad)
        with pytest.raises(PackError, match="stroke_image"):
            tamgen.load_pack(evil)


def test_a_stroke_image_that_links_out_of_the_pack_is_refused(image_pack_dir, tmp_path):
    evil = _crafted(image_pack_dir, tmp_path)
    outside = tmp_path / "private.png"
    shutil.copy(evil / "stroke.png", outside)
    (evil / "stroke.png").unlink()
    os.symlink(outside, evil / "stroke.png")
    with pytest.raises(PackError, match="outside the pack"):
        tamgen.load_pack(evil)


def test_a_tone_image_that_links_out_of_the_pack_is_refused(small_pack_dir, tmp_path):
    outside = tmp_path / "holiday.png"
    shutil.copy(small_pack_dir / "tone0_mip0.png", outside)
    (small_pack_dir / "tone0_mip0.png").unlink()
    os.symlink(outside, small_pack_dir / "tone0_mip0.png")
    with pytest.raises(PackError, match="outside the pack"):
        tamgen.load_pack(small_pack_dir)


@pytest.mark.parametrize("name", ["manifest.json", "strokes.json"])
def test_a_pack_document_that_links_out_of_the_pack_is_not_read(small_pack_dir, tmp_path,
                                                                capsys, name):
    # The images were checked, the manifest and the stroke list were read through any link.
    outside = tmp_path / f"elsewhere-{name}"
    shutil.move(small_pack_dir / name, outside)
    os.symlink(outside, small_pack_dir / name)
    with pytest.raises(PackError, match="outside the pack"):
        tamgen.load_pack(small_pack_dir)
    code, _, err = run(["inspect", small_pack_dir], capsys)
    assert code == 1 and f"{name} is a link to" in one_line(err)


def test_a_link_inside_the_pack_to_its_own_file_still_loads(small_pack_dir):
    os.replace(small_pack_dir / "tone0_mip1.png", small_pack_dir / "real.png")
    os.symlink("real.png", small_pack_dir / "tone0_mip1.png")
    assert tamgen.load_pack(small_pack_dir).n_tones == 6


def test_a_fifo_in_place_of_an_image_is_refused_not_read(small_pack_dir):
    (small_pack_dir / "tone1_mip0.png").unlink()
    os.mkfifo(small_pack_dir / "tone1_mip0.png")
    with pytest.raises(PackError, match="not a regular file"):
        tamgen.load_pack(small_pack_dir)  # reading it would block forever


def test_write_pack_writes_attachments_only_under_plain_names(pencil_small, tmp_path):
    import copy

    pack = copy.copy(pencil_small)
    pack.attachments = {"../escaped.png": b"x"}
    with pytest.raises(PackError, match="plain file name"):
        tamgen.write_pack(pack, tmp_path / "out")
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_baked_image_pack_carries_its_stroke_and_round_trips(image_pack_dir, tmp_path):
    pack = tamgen.load_pack(image_pack_dir)
    assert pack.attachments["stroke.png"] == (image_pack_dir / "stroke.png").read_bytes()
    baked = tamgen.write_pack(tamgen.bake(pack, size=128), tmp_path / "baked")
    assert (baked / "stroke.png").read_bytes() == (image_pack_dir / "stroke.png").read_bytes()
    again = tamgen.load_pack(baked)
    assert again.manifest["stroke_image"] == "stroke.png"
    assert tamgen.inspect_pack(again)["ok"]


SPEC = '[[packs]]\nname = "mine"\nset = {{ size = 32, min_size = 8, candidates = 4, ' \
       'stroke_image = {image} }}\n'


@pytest.mark.parametrize("image", ['"../pen.png"', '"ABS"', '"~/pen.png"', '"sub/../../pen.png"',
                                   '{ values = ["pen.png", "../pen.png"] }'])
def test_a_batch_spec_reads_no_stroke_image_outside_its_folder(tmp_path, capsys, image):
    outside = tmp_path / "pen.png"
    stroke = np.full((10, 60), 255, np.uint8)
    stroke[3:7, 2:58] = 20
    Image.fromarray(stroke).save(outside)
    folder = tmp_path / "specs"
    folder.mkdir()
    shutil.copy(outside, folder / "pen.png")
    spec = folder / "spec.toml"
    spec.write_text(SPEC.format(image=image.replace("ABS", str(outside))))
    code, _, err = run(["batch", spec, "-o", tmp_path / "out", "-q"], capsys)
    assert code == 2
    assert "outside the spec's folder" in one_line(err)
    assert not (tmp_path / "out").exists()


def test_a_batch_spec_stroke_image_linking_out_is_refused(tmp_path, capsys):
    outside = tmp_path / "pen.png"
    Image.fromarray(np.zeros((10, 60), np.uint8)).save(outside)
    folder = tmp_path / "specs"
    folder.mkdir()
    os.symlink(outside, folder / "pen.png")
    spec = folder / "spec.toml"
    spec.write_text(SPEC.format(image='"pen.png"'))
    code, _, err = run(["batch", spec, "-o", tmp_path / "out", "-q"], capsys)
    assert code == 2
    assert "leads outside the spec's folder" in one_line(err)


def test_a_batch_spec_stroke_image_in_a_subfolder_works(tmp_path, capsys):
    folder = tmp_path / "specs"
    (folder / "strokes").mkdir(parents=True)
    stroke = np.full((10, 60), 255, np.uint8)
    stroke[3:7, 2:58] = 20
    Image.fromarray(stroke).save(folder / "strokes" / "pen.png")
    spec = folder / "spec.toml"
    spec.write_text(SPEC.format(image='"strokes/pen.png"'))
    code, _, err = run(["batch", spec, "-o", tmp_path / "out", "-q", "-j", "1"], capsys)
    assert code == 0, err
    assert (tmp_path / "out" / "mine" / "stroke.png").exists()
