"""``--force`` replaces a single file only while it is what tamgen wrote (issue 25, 3).

A file used to count as tamgen's by its mark alone, so an SVG the user
annotated, a tamgen zip the user added notes to and an edited PNG that kept its
text chunks were all replaced; so were an empty file, a FIFO and a device node.
Now every single file records the digest of its own content in its mark, and
only a regular file that still matches it is tamgen's.
"""

from __future__ import annotations

import os
import stat
import zipfile

import numpy as np
import pytest
from cli_run import one_line, run
from conftest import SMALL
from PIL import Image, PngImagePlugin

import tamgen
from tamgen.ownership import LEGACY_SIGNATURE, not_owned_reason, owned_by_tamgen, png_info

RENDER = ["render", "--size", "32x24", "-q"]


@pytest.fixture(scope="module")
def pack_dir(tmp_path_factory):
    pack = tamgen.generate("ink", seed=1, overrides={**SMALL, "size": 32})
    return tamgen.write_pack(pack, tmp_path_factory.mktemp("p") / "pack")


def _write(kind, out, pack_dir, capsys, force=False):
    argv = {"png": [*RENDER, "--tam", pack_dir, "-o", out],
            "gif": [*RENDER, "--tam", pack_dir, "--turntable", "2", "-o", out],
            "svg": [*RENDER, "--tam", pack_dir, "-o", out],
            "zip": ["export", pack_dir, "-f", "zip", "-o", out, "-q"]}[kind]
    return run([*argv, *(["--force"] if force else [])], capsys)


@pytest.mark.parametrize("kind", ["png", "gif", "svg", "zip"])
def test_an_unchanged_file_is_replaced_and_an_edited_one_is_not(tmp_path, capsys, pack_dir,
                                                                 kind):
    out = tmp_path / f"out.{kind}"
    assert _write(kind, out, pack_dir, capsys)[0] == 0
    assert owned_by_tamgen(out), not_owned_reason(out)
    code, _, err = _write(kind, out, pack_dir, capsys, force=True)
    assert code == 0, err
    assert owned_by_tamgen(out)  # the replacement is sealed too

    # The user's edit keeps tamgen's mark (the tools keep metadata), but not its digest.
    if kind == "svg":
        text = out.read_text()
        out.write_text(text.replace("</svg>", "<!-- my annotation --></svg>"))
    elif kind == "zip":
        with zipfile.ZipFile(out, "a") as zf:
            zf.writestr("notes.txt", "the client liked seed 3")
    elif kind == "png":
        with Image.open(out) as im:
            edited = im.copy()
            text = im.text
        edited.putpixel((0, 0), (255, 0, 0))
        info = PngImagePlugin.PngInfo()
        for key, value in text.items():
            info.add_text(key, value)
        edited.save(out, pnginfo=info)
        with Image.open(out) as im:
            assert im.text == text  # the mark came along
    else:
        data = bytearray(out.read_bytes())
        data[-2] ^= 0xFF  # a changed last frame byte
        out.write_bytes(bytes(data))
    before = out.read_bytes()
    code, _, err = _write(kind, out, pack_dir, capsys, force=True)
    assert code == 1
    line = one_line(err)
    assert "changed since tamgen wrote it" in line and "move it aside" in line
    assert "those files" not in line  # (a folder's words)
    assert out.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == [out.name]


def test_sealed_files_are_still_deterministic(tmp_path, capsys, pack_dir):
    a, b = tmp_path / "a.zip", tmp_path / "b.zip"
    assert _write("zip", a, pack_dir, capsys)[0] == 0
    assert _write("zip", b, pack_dir, capsys)[0] == 0
    assert a.read_bytes() == b.read_bytes()
    with zipfile.ZipFile(a) as zf:
        assert zf.comment.startswith(b"tamgen sha256=") and len(zf.comment) == 14 + 64
        assert zf.testzip() is None


@pytest.mark.parametrize("special", ["empty", "fifo", "device"])
def test_only_a_regular_file_with_content_can_be_tamgens(tmp_path, capsys, pack_dir, special):
    out = tmp_path / "out.png"
    if special == "empty":
        out.touch()
    elif special == "fifo":
        os.mkfifo(out)
    else:
        try:
            os.mknod(out, 0o600 | stat.S_IFCHR, os.makedev(1, 3))  # /dev/null's numbers
        except PermissionError:
            pytest.skip("creating a device node needs root")
    code, _, err = _write("png", out, pack_dir, capsys, force=True)
    assert code == 1
    line = one_line(err)
    assert ("empty" if special == "empty" else "not a regular file") in line
    kind = os.lstat(out).st_mode
    assert {"empty": stat.S_ISREG, "fifo": stat.S_ISFIFO, "device": stat.S_ISCHR}[special](kind)
    assert [p.name for p in tmp_path.iterdir()] == ["out.png"]


def test_a_file_from_an_older_tamgen_is_not_replaced_blindly(tmp_path):
    # Its bare mark cannot tell an edit from the original.
    old = tmp_path / "old.png"
    info = PngImagePlugin.PngInfo()
    info.add_text("Software", LEGACY_SIGNATURE)
    Image.fromarray(np.zeros((4, 4), np.uint8)).save(old, pnginfo=info)
    assert "older tamgen" in not_owned_reason(old)
    # A blank mark (never sealed) is not tamgen's either.
    blank = tmp_path / "blank.png"
    Image.fromarray(np.zeros((4, 4), np.uint8)).save(blank, pnginfo=png_info())
    assert not owned_by_tamgen(blank)
