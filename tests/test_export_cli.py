"""``tamgen export`` on the command line: one summary line, or one error line, nothing written."""

from __future__ import annotations

import errno
import os
import zipfile
from pathlib import Path

import numpy as np
import pytest
from tamgen.render.web import export as web

import tamgen
import tamgen.bundled
from tamgen.cli import main
from tamgen.export import (
    FORMATS,
    IMAGE_FORMATS,
    SCENE_FORMATS,
    array,
    dds,
    packed_rgb,
    read_dds,
    threshold,
)


def tiny_pack(n_tones: int = 4, seed: int = 3) -> tamgen.Pack:
    """Nested random tones, levels 32 -> 8 px drawn independently."""
    rng = np.random.default_rng(seed)
    # One random field per level, thresholded deeper for darker tones: nested.
    fields = {s: rng.random((s, s)) for s in (32, 16, 8)}
    images = []
    for t in range(n_tones):
        levels = []
        for s in (32, 16, 8):
            coverage = (t + 1) / (n_tones + 1)
            ink = fields[s] < coverage
            levels.append(np.where(ink, 40, 255).astype(np.uint8))
        images.append(levels)
    return tamgen.Pack(images=images)


@pytest.fixture
def pack_dir(tmp_path: Path) -> Path:
    return tamgen.write_pack(tiny_pack(), tmp_path / "pack")


def run(argv: list[str], capsys) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    captured = capsys.readouterr()
    return exc.value.code, captured.out, captured.err


def assert_one_error_line(err: str, *words: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("tamgen: error: "), err
    assert "Traceback" not in err
    for word in words:
        assert word in lines[0], lines[0]


def snapshot(root: Path) -> dict[str, bytes]:
    """Every file under ``root`` (or ``root`` itself) with its bytes."""
    if root.is_file():
        return {root.name: root.read_bytes()}
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*"))
            if p.is_file()}


def out_for(tmp_path: Path, fmt: str) -> Path:
    return tmp_path / ("out.zip" if fmt == "zip" else "out")


@pytest.mark.parametrize("fmt", [*IMAGE_FORMATS, *SCENE_FORMATS, "threshold"])  # svg: test_svg.py
def test_export_prints_one_summary_line(tmp_path, pack_dir, capsys, fmt):
    out = out_for(tmp_path, fmt)
    code, stdout, stderr = run(["export", str(pack_dir), "--format", fmt, "-o", str(out)],
                               capsys)
    assert code == 0, stderr
    assert stdout == ""  # "wrote X" goes to stderr, as for every command
    lines = stderr.strip().splitlines()
    assert len(lines) == 1
    assert fmt in lines[0] and str(out) in lines[0] and "4 tones" in lines[0]
    assert out.exists()


def test_unknown_format_is_a_usage_error(tmp_path, pack_dir, capsys):
    out = tmp_path / "out"
    code, _, stderr = run(["export", str(pack_dir), "--format", "ktx", "-o", str(out)], capsys)
    assert code == 2
    assert_one_error_line(stderr, "ktx", "packed-rgb")
    assert not out.exists()


@pytest.mark.parametrize("damage", ["missing", "incomplete", "corrupt", "not-a-folder"])
def test_a_pack_that_fails_to_load_is_one_line(tmp_path, pack_dir, capsys, damage):
    target = pack_dir
    if damage == "missing":
        target = tmp_path / "no-such-pack"
    elif damage == "incomplete":
        (pack_dir / "tone2_mip1.png").unlink()
    elif damage == "corrupt":
        (pack_dir / "tone0_mip0.png").write_bytes(b"not a png")
    else:
        target = tmp_path / "file.txt"
        target.write_text("hello")
    out = tmp_path / "out"
    code, _, stderr = run(["export", str(target), "--format", "dds", "-o", str(out)], capsys)
    assert code == (2 if damage == "missing" else 1)  # named but not there: a usage mistake
    assert_one_error_line(stderr)
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out")]


def test_a_bundled_pack_not_generated_yet_is_one_line(tmp_path, capsys, monkeypatch):
    empty = tmp_path / "tams" / "pencil"
    empty.mkdir(parents=True)
    monkeypatch.setattr(tamgen.bundled, "bundled_pack_path", lambda name: empty)
    monkeypatch.chdir(tmp_path)
    code, _, stderr = run(["export", "pencil", "--format", "zip", "-o", "p.zip"], capsys)
    assert code == 1
    assert_one_error_line(stderr, "tamgen generate")
    assert not (tmp_path / "p.zip").exists()


@pytest.mark.parametrize("fmt", [*FORMATS, *SCENE_FORMATS])
def test_existing_output_is_refused_and_untouched(tmp_path, pack_dir, capsys, fmt):
    out = out_for(tmp_path, fmt)
    if fmt == "zip":
        out.write_bytes(b"precious")
    else:
        out.mkdir()
        (out / "precious.txt").write_text("keep me")
    before = snapshot(out)
    code, _, stderr = run(["export", str(pack_dir), "--format", fmt, "-o", str(out)], capsys)
    assert code == 1
    assert_one_error_line(stderr, "already exists", "--force")
    assert snapshot(out) == before


def test_force_replaces_the_output(tmp_path, pack_dir, capsys):
    out = tmp_path / "out"
    run(["export", str(pack_dir), "-f", "array", "-o", str(out), "--quiet"], capsys)
    assert (out / "tam_array_mip0.png").exists()
    code, stdout, stderr = run(["export", str(pack_dir), "-f", "dds", "-o", str(out), "--force",
                                "--quiet"], capsys)
    assert code == 0, stderr
    assert stdout == "" and stderr == ""  # --quiet: no bar, no summary
    assert not (out / "tam_array_mip0.png").exists()
    assert len(read_dds(out)) == 4


def _fail_on_second_call(real):
    calls = {"n": 0}

    def wrapper(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 2:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(*args, **kwargs)

    return wrapper


def _break_writer(monkeypatch, fmt: str) -> None:
    """Make the writer of ``fmt`` fail with a full disk after its first file."""
    if fmt == "packed-rgb":
        monkeypatch.setattr(packed_rgb, "write_png", _fail_on_second_call(packed_rgb.write_png))
    elif fmt == "array":
        monkeypatch.setattr(array, "write_png", _fail_on_second_call(array.write_png))
    elif fmt == "dds":
        real = dds.encode_dds
        calls = {"n": 0}

        def encode(levels):
            calls["n"] += 1
            if calls["n"] == 2:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            return real(levels)

        monkeypatch.setattr(dds, "encode_dds", encode)
    elif fmt == "web":
        monkeypatch.setattr(web, "png_bytes", _fail_on_second_call(web.png_bytes))
    elif fmt == "threshold":
        monkeypatch.setattr(threshold, "encode_rgba16",
                            _fail_on_second_call(threshold.encode_rgba16))
    else:
        monkeypatch.setattr(zipfile.ZipFile, "writestr",
                            _fail_on_second_call(zipfile.ZipFile.writestr))


@pytest.mark.parametrize("fmt", [*IMAGE_FORMATS, *SCENE_FORMATS, "threshold"])  # svg: test_svg.py
def test_failure_mid_write_leaves_nothing_behind(tmp_path, pack_dir, capsys, monkeypatch, fmt):
    _break_writer(monkeypatch, fmt)
    out = out_for(tmp_path, fmt)
    before = sorted(p.name for p in tmp_path.iterdir())
    code, stdout, stderr = run(["export", str(pack_dir), "--format", fmt, "-o", str(out)],
                               capsys)
    assert code == 1
    assert_one_error_line(stderr, str(out), "No space left")
    assert stdout == ""
    assert not out.exists()
    # No temporary sibling either.
    assert sorted(p.name for p in tmp_path.iterdir()) == before


@pytest.mark.parametrize("fmt", ["array", "zip"])
def test_failure_mid_write_with_force_keeps_the_old_output(tmp_path, pack_dir, capsys,
                                                           monkeypatch, fmt):
    out = out_for(tmp_path, fmt)
    run(["export", str(pack_dir), "--format", fmt, "-o", str(out)], capsys)
    before = snapshot(out)
    _break_writer(monkeypatch, fmt)
    code, _, stderr = run(["export", str(pack_dir), "--format", fmt, "-o", str(out), "--force"],
                          capsys)
    assert code == 1
    assert_one_error_line(stderr, "No space left")
    assert snapshot(out) == before


def test_output_in_a_missing_folder_is_one_line(tmp_path, pack_dir, capsys):
    out = tmp_path / "no" / "such" / "out.zip"
    code, _, stderr = run(["export", str(pack_dir), "-f", "zip", "-o", str(out)], capsys)
    assert code == 2  # a folder that is not there: a usage mistake
    assert_one_error_line(stderr, "does not exist", "create it")
    assert not (tmp_path / "no").exists()
