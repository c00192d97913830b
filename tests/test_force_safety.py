"""``--force`` replaces only what tamgen wrote, and ``-o .`` is refused cleanly (issue 12, 1-2).

Every writer (generate, bake, export in every format, demo, render) is driven
through the real command line.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from cli_run import one_line, run
from PIL import Image

import tamgen
from tamgen.cli import main
from tamgen.ownership import RECORD_NAME, not_owned_reason, owned_by_tamgen

SMALL = ["--size", "32", "--min-size", "8", "--candidates", "8", "-q"]


def tree(root: Path) -> dict[str, bytes]:
    return {p.relative_to(root).as_posix(): p.read_bytes()
            for p in sorted(root.rglob("*")) if p.is_file()}


def leftovers(folder: Path) -> list[str]:
    return [p.name for p in folder.iterdir() if ".tmp-" in p.name or ".old-" in p.name]


@pytest.fixture
def precious(tmp_path):
    folder = tmp_path / "precious"
    folder.mkdir()
    (folder / "thesis.txt").write_text("four years of work")
    return folder


@pytest.fixture(scope="module")
def pack_dir(tmp_path_factory):
    path = tmp_path_factory.mktemp("src") / "pack"
    code = None
    with pytest.raises(SystemExit) as exc:
        main(["generate", "--preset", "ink", *SMALL, "-o", str(path)])
    code = exc.value.code
    assert code == 0
    return path


WRITERS = {
    "generate": lambda pack, out: ["generate", *SMALL, "-o", out, "--force"],
    "bake": lambda pack, out: ["bake", pack, "-o", out, "--force", "-q"],
    "export packed-rgb": lambda pack, out: ["export", pack, "-f", "packed-rgb", "-o", out,
                                            "--force", "-q"],
    "export array": lambda pack, out: ["export", pack, "-f", "array", "-o", out, "--force",
                                       "-q"],
    "export dds": lambda pack, out: ["export", pack, "-f", "dds", "-o", out, "--force", "-q"],
    "demo": lambda pack, out: ["demo", "-o", out, "--force", "-q", "--size", "64x48"],
}


@pytest.mark.parametrize("writer", list(WRITERS))
def test_force_never_deletes_a_users_folder(capsys, pack_dir, precious, writer):
    before = tree(precious)
    code, _, err = run(WRITERS[writer](pack_dir, precious), capsys)
    assert code == 1
    line = one_line(err)
    assert "thesis.txt" in line and "did not write" in line and "choose another output" in line
    assert tree(precious) == before
    assert leftovers(precious.parent) == []


@pytest.mark.parametrize("argv", [
    ["export", "{pack}", "-f", "zip", "-o", "{out}", "--force", "-q"],
    ["render", "--size", "32x32", "--tam", "{pack}", "-o", "{out}", "--force", "-q"],
])
def test_force_never_overwrites_a_users_file(capsys, tmp_path, pack_dir, argv):
    is_zip = "zip" in argv
    out = tmp_path / ("holiday.zip" if is_zip else "holiday.png")
    if is_zip:
        import zipfile

        with zipfile.ZipFile(out, "w") as zf:
            zf.writestr("photos/a.txt", "mine")
    else:
        Image.fromarray(np.zeros((8, 8, 3), np.uint8)).save(out)
    before = out.read_bytes()
    code, _, err = run([a.format(pack=pack_dir, out=out) for a in argv], capsys)
    assert code == 1
    assert "was not written by tamgen" in one_line(err)
    assert out.read_bytes() == before
    assert leftovers(tmp_path) == []


def test_a_users_file_inside_a_pack_is_never_deleted(capsys, tmp_path):
    out = tmp_path / "mypack"
    assert run(["generate", *SMALL, "-o", out], capsys)[0] == 0
    assert (out / RECORD_NAME).exists()
    (out / "notes.md").write_text("which seed looked best")
    (out / "sub").mkdir()
    (out / "sub" / "sketch.png").write_bytes(b"mine")
    code, _, err = run(["generate", *SMALL, "-o", out, "--force"], capsys)
    assert code == 1
    line = one_line(err)
    assert "notes.md" in line and "sub/sketch.png" in line
    assert (out / "notes.md").read_text() == "which seed looked best"
    assert (out / "sub" / "sketch.png").read_bytes() == b"mine"


def test_a_file_edited_after_tamgen_wrote_it_is_the_users(capsys, tmp_path):
    out = tmp_path / "mypack"
    assert run(["generate", *SMALL, "-o", out], capsys)[0] == 0
    manifest = json.loads((out / "manifest.json").read_text())
    manifest["my_note"] = "tuned by hand"
    (out / "manifest.json").write_text(json.dumps(manifest))
    code, _, err = run(["generate", *SMALL, "-o", out, "--force"], capsys)
    assert code == 1 and "manifest.json (changed since tamgen wrote it)" in one_line(err)
    assert "tuned by hand" in (out / "manifest.json").read_text()


def test_force_replaces_tamgens_own_output_and_empty_folders(capsys, tmp_path, pack_dir):
    pack = tmp_path / "p"
    assert run(["generate", *SMALL, "-o", pack], capsys)[0] == 0
    assert run(["generate", *SMALL, "--seed", "5", "-o", pack, "--force"], capsys)[0] == 0
    assert json.loads((pack / "manifest.json").read_text())["seed"] == 5
    assert run(["bake", pack_dir, "-o", pack, "--force", "-q"], capsys)[0] == 0
    for fmt in ("packed-rgb", "array", "dds"):
        out = tmp_path / fmt
        out.mkdir()  # an empty folder is fine
        for _ in range(2):
            code, _, err = run(["export", pack_dir, "-f", fmt, "-o", out, "--force", "-q"],
                               capsys)
            assert code == 0, err
    archive = tmp_path / "p.zip"
    for _ in range(2):
        assert run(["export", pack_dir, "-f", "zip", "-o", archive, "--force", "-q"],
                   capsys)[0] == 0
    picture = tmp_path / "r.png"
    turntable = tmp_path / "r.gif"
    for _ in range(2):
        assert run(["render", "--size", "32x32", "--tam", pack_dir, "-o", picture, "--force",
                    "-q"], capsys)[0] == 0
        assert run(["render", "--size", "32x32", "--tam", pack_dir, "--turntable", "2",
                    "-o", turntable, "--force", "-q"], capsys)[0] == 0
    assert leftovers(tmp_path) == []


def test_packs_written_before_the_record_are_still_replaceable(capsys, tmp_path):
    # The committed packs under tams/ carry no record: `make packs` must still replace them.
    for name in ("pencil", "ink"):
        copy = tmp_path / name
        shutil.copytree(tamgen.bundled_pack_path(name), copy,
                        ignore=shutil.ignore_patterns(RECORD_NAME))
        assert owned_by_tamgen(copy), not_owned_reason(copy)
        code, _, err = run(["generate", "--preset", name, *SMALL, "-o", copy, "--force"],
                           capsys)
        assert code == 0, err
    # ... but not once a user's file sits among them.
    old = tmp_path / "old"
    shutil.copytree(tamgen.bundled_pack_path("pencil"), old,
                    ignore=shutil.ignore_patterns(RECORD_NAME))
    (old / "thesis.txt").write_text("mine")
    assert not owned_by_tamgen(old)
    assert "thesis.txt" in not_owned_reason(old)


def test_an_old_gallery_and_export_are_still_replaceable(capsys, tmp_path, pack_dir):
    export = tmp_path / "e"
    assert run(["export", pack_dir, "-f", "packed-rgb", "-o", export, "-q"], capsys)[0] == 0
    (export / RECORD_NAME).unlink()  # as an older tamgen wrote it
    assert owned_by_tamgen(export)
    gallery = tmp_path / "g"
    gallery.mkdir()
    (gallery / "index.html").write_text('<title>tamgen demo gallery</title>'
                                        '<img src="a.png"><a href="overview.png">')
    (gallery / "a.png").write_bytes(b"x")
    (gallery / "overview.png").write_bytes(b"x")
    assert owned_by_tamgen(gallery)
    (gallery / "thesis.txt").write_text("mine")
    assert not owned_by_tamgen(gallery)


def test_a_symlink_is_not_replaced(capsys, tmp_path, precious):
    link = tmp_path / "link"
    os.symlink(precious, link)
    code, _, err = run(["generate", *SMALL, "-o", link, "--force"], capsys)
    assert code == 1 and "symbolic link" in one_line(err)
    assert (precious / "thesis.txt").exists() and link.is_symlink()


@pytest.mark.parametrize("output", [".", "..", "./"])
@pytest.mark.parametrize("force", [False, True])
def test_writing_into_the_current_folder_is_refused_and_leaves_nothing(capsys, tmp_path,
                                                                       monkeypatch, output,
                                                                       force):
    sub = tmp_path / "sub"
    sub.mkdir()
    monkeypatch.chdir(sub)
    code, _, err = run(["generate", *SMALL, "-o", output] + (["--force"] if force else []),
                       capsys)
    assert code == 2
    assert "folder you are in" in one_line(err)
    assert list(sub.iterdir()) == [] and sorted(p.name for p in tmp_path.iterdir()) == ["sub"]


def test_export_over_a_file_says_what_is_wrong(capsys, tmp_path, pack_dir):
    a_file = tmp_path / "a-file"
    a_file.write_text("x")
    code, _, err = run(["export", pack_dir, "-f", "dds", "-o", a_file, "--force"], capsys)
    assert code == 1
    line = one_line(err)
    assert "is a file" in line and "space" not in line
    code, _, err = run(["render", "-o", a_file / "a.png"], capsys)
    assert code == 1
    line = one_line(err)
    assert "a-file is a file" in line and "does not exist" not in line


def test_force_replaces_tamgens_svg_but_not_a_users(capsys, tmp_path, pack_dir):
    drawing = tmp_path / "d.svg"
    argv = ["render", "--size", "48x32", "--tam", pack_dir, "-o", drawing, "--force", "-q"]
    for _ in range(2):
        code, _, err = run(argv, capsys)
        assert code == 0, err
    mine = tmp_path / "mine.svg"
    mine.write_text('<svg xmlns="http://www.w3.org/2000/svg"><title>my logo</title></svg>')
    code, _, err = run([*argv[:-3], mine, "--force", "-q"], capsys)
    assert code == 1 and "was not written by tamgen" in one_line(err)
    assert "my logo" in mine.read_text()


def test_a_big_foreign_tree_is_refused_at_its_first_files(tmp_path, monkeypatch):
    import tamgen.ownership as ownership

    home = tmp_path / "home"
    for d in range(20):
        (home / f"d{d:02}").mkdir(parents=True)
        for f in range(20):
            (home / f"d{d:02}" / f"f{f:02}.txt").write_text("mine")
    seen = []
    real = ownership._entries

    def counting(folder):
        for entry in real(folder):
            seen.append(entry)
            yield entry

    monkeypatch.setattr(ownership, "_entries", counting)
    reason = not_owned_reason(home)
    assert reason.startswith("holds files tamgen did not write: d00/f00.txt, d00/f01.txt, ")
    assert reason.endswith(" and more")
    assert len(seen) <= 4  # stopped early: never read the whole tree
