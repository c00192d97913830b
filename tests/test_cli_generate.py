"""`tamgen generate/inspect/bake` as a user runs them, bad input included."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

import tamgen
from tamgen import pack as pack_module
from tamgen.cli import main

SMALL = ["--size", "64", "--min-size", "8", "--candidates", "32", "--quiet"]


def run(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def assert_one_line_error(err):
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("tamgen: error: ")
    assert "Traceback" not in err


def test_generate_inspect_bake_round_trip(tmp_path, capsys):
    out = tmp_path / "mypack"
    code, _, _ = run(["generate", "--preset", "ink", "--seed", "4", *SMALL, "-o", str(out)],
                     capsys)
    assert code == 0
    assert (out / "manifest.json").exists() and (out / "contact.png").exists()
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["seed"] == 4 and manifest["preset"] == "ink"
    assert manifest["params"]["candidates"] == 32
    assert len(manifest["measured"]) == 6 and len(manifest["measured"][0]) == 4

    code, text, _ = run(["inspect", str(out)], capsys)
    assert code == 0, text
    assert "OK" in text and "re-bake from strokes.json is identical" in text

    code, text, _ = run(["inspect", str(out), "--json"], capsys)
    report = json.loads(text)
    assert code == 0 and report["ok"] and report["nesting_tones"]["total"] == 0

    baked = tmp_path / "baked"
    code, _, _ = run(["bake", str(out), "-o", str(baked), "--quiet"], capsys)
    assert code == 0
    for name in sorted(p.name for p in out.glob("tone*_mip*.png")):
        assert (baked / name).read_bytes() == (out / name).read_bytes(), name


def test_set_overrides_any_preset_field(tmp_path, capsys):
    out = tmp_path / "p"
    code, _, err = run(["generate", *SMALL, "--tones", "3", "--set", "width=2.5",
                        "--set", 'hatching=[{"from_tone": 0, "angles": [10]}]', "-o", str(out)],
                       capsys)
    assert code == 0, err
    strokes = json.loads((out / "strokes.json").read_text())["strokes"]
    assert {s["width"] for s in strokes} == {2.5}
    assert all(abs(((s["angle"] - 10 + 90) % 180) - 90) < 20 for s in strokes)


def test_inspect_fails_a_pack_that_breaks_nesting(small_pack_dir, capsys):
    # Swap two tones: darker before lighter.
    a, b = small_pack_dir / "tone1_mip0.png", small_pack_dir / "tone4_mip0.png"
    da, db = a.read_bytes(), b.read_bytes()
    a.write_bytes(db)
    b.write_bytes(da)
    code, text, _ = run(["inspect", str(small_pack_dir)], capsys)
    assert code == 1
    assert "FAIL" in text and "nesting across tones" in text


def test_inspect_fails_a_pack_that_misses_its_targets(small_pack_dir, capsys):
    img = np.asarray(Image.open(small_pack_dir / "tone2_mip1.png")).copy()
    Image.fromarray(np.full_like(img, 255)).save(small_pack_dir / "tone2_mip1.png")
    code, text, _ = run(["inspect", str(small_pack_dir)], capsys)
    assert code == 1 and "tone 2 level 1" in text


def test_inspect_fails_a_clipped_tile(tmp_path, capsys):
    pack = tamgen.load_pack(tamgen.write_pack(
        tamgen.generate("ink", seed=1, overrides={"size": 128, "min_size": 32,
                                                   "candidates": 32}), tmp_path / "p"))
    # Cut each image from a tile twice as large: strokes stop at the edge.
    big = tamgen.generate("ink", seed=1, overrides={"size": 256, "min_size": 64,
                                                     "candidates": 32})
    pack.images = [[col[m][:pack.sizes[m], :pack.sizes[m]] for m in range(pack.n_levels)]
                   for col in big.images]
    pack.strokes = None
    clipped = tamgen.write_pack(pack, tmp_path / "clipped")
    code, text, _ = run(["inspect", str(clipped)], capsys)
    assert code == 1 and "does not wrap" in text


def test_hand_made_pack_of_pngs_loads(tmp_path, capsys):
    folder = tmp_path / "hand"
    folder.mkdir()
    rng = np.random.default_rng(0)
    for t in range(3):
        for m, size in enumerate((32, 16, 8)):
            img = np.where(rng.random((size, size)) < 0.2 * (t + 1), 40, 255).astype(np.uint8)
            Image.fromarray(img).save(folder / f"tone{t}_mip{m}.png")
    pack = tamgen.load_pack(folder)
    assert pack.n_tones == 3 and pack.sizes == [32, 16, 8] and pack.strokes is None
    _, text, _ = run(["inspect", str(folder)], capsys)
    assert "not checked" in text


@pytest.mark.parametrize("argv,needle", [
    (["generate", "--size", "100", "-o", "X"], "size"),
    (["generate", "--size", "4096", "-o", "X"], "size"),
    (["generate", "--min-size", "6", "-o", "X"], "min_size"),
    (["generate", "--targets", "0.5,0.3", "-o", "X"], "targets"),
    (["generate", "--targets", "a,b", "-o", "X"], "targets"),
    (["generate", "--tones", "3", "--targets", "0.2,0.4", "-o", "X"], "--tones or --targets"),
    (["generate", "--set", "bogus=1", "-o", "X"], "bogus"),
    (["generate", "--set", "width", "-o", "X"], "KEY=VALUE"),
    (["generate", "--set", "width=\"wide\"", "-o", "X"], "width"),
    (["generate", "--preset", "crayon", "-o", "X"], "crayon"),
    (["generate", "--stroke", "no-such.png", "-o", "X"], "no-such.png"),
    (["generate"], "--output"),
    (["bake", "PACK", "--size", "33", "-o", "Y"], None),
])
def test_usage_mistakes_exit_2_with_one_line(tmp_path, monkeypatch, capsys, argv, needle):
    monkeypatch.chdir(tmp_path)
    if argv[0] == "bake":
        tamgen.write_pack(tamgen.generate("ink", overrides={"size": 32, "min_size": 8,
                                                             "candidates": 8}), "PACK")
    code, _, err = run(argv, capsys)
    assert code == 2
    assert_one_line_error(err)
    if needle:
        assert needle in err
    assert not (tmp_path / "X").exists() and not (tmp_path / "Y").exists()


def test_failures_exit_1_with_one_line(tmp_path, small_pack_dir, capsys):
    missing = tmp_path / "nothing"
    code, _, err = run(["inspect", str(missing)], capsys)
    assert code == 2 and "does not exist" in err  # named but not there: a usage mistake
    assert_one_line_error(err)

    corrupt = tmp_path / "corrupt"
    corrupt.mkdir()
    for m in range(2):
        (corrupt / f"tone0_mip{m}.png").write_bytes(b"not a png")
    code, _, err = run(["inspect", str(corrupt)], capsys)
    assert code == 1 and "not a readable PNG" in err
    assert_one_line_error(err)

    (small_pack_dir / "tone3_mip2.png").unlink()
    code, _, err = run(["inspect", str(small_pack_dir)], capsys)
    assert code == 1 and "tone3_mip2.png is missing" in err
    assert_one_line_error(err)

    hand = tmp_path / "hand"
    hand.mkdir()
    Image.fromarray(np.full((16, 16), 255, np.uint8)).save(hand / "tone0_mip0.png")
    code, _, err = run(["bake", str(hand), "-o", str(tmp_path / "b")], capsys)
    assert code == 1 and "re-baked" in err
    assert_one_line_error(err)


def test_existing_output_is_refused_without_force(tmp_path, capsys):
    out = tmp_path / "p"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    code, _, err = run(["generate", *SMALL, "-o", str(out)], capsys)
    assert code == 1 and "--force" in err
    assert_one_line_error(err)
    assert (out / "keep.txt").read_text() == "mine"
    # --force replaces only what tamgen wrote: a user's folder stays (tests/test_force_safety.py).
    code, _, err = run(["generate", *SMALL, "-o", str(out), "--force"], capsys)
    assert code == 1 and "keep.txt" in err
    assert (out / "keep.txt").read_text() == "mine"
    (out / "keep.txt").unlink()
    code, _, _ = run(["generate", *SMALL, "-o", str(out), "--force"], capsys)
    assert code == 0 and (out / "manifest.json").exists()
    code, _, _ = run(["generate", *SMALL, "--seed", "2", "-o", str(out), "--force"], capsys)
    assert code == 0 and json.loads((out / "manifest.json").read_text())["seed"] == 2


def test_a_failed_write_leaves_nothing_half_written(tmp_path, monkeypatch):
    pack = tamgen.generate("ink", overrides={"size": 32, "min_size": 8, "candidates": 8})
    calls = {"n": 0}
    real = pack_module._png_bytes  # each image is encoded, then written

    def failing(array):
        calls["n"] += 1
        if calls["n"] == 5:
            raise OSError("disk full")
        return real(array)

    monkeypatch.setattr(pack_module, "_png_bytes", failing)
    with pytest.raises(OSError):
        tamgen.write_pack(pack, tmp_path / "p")
    assert list(tmp_path.iterdir()) == []

    # Replacing an existing pack that fails midway keeps the old one intact.
    monkeypatch.setattr(pack_module, "_png_bytes", real)
    tamgen.write_pack(pack, tmp_path / "p")
    before = sorted((p.name, p.read_bytes()) for p in (tmp_path / "p").iterdir())
    calls["n"] = 0
    monkeypatch.setattr(pack_module, "_png_bytes", failing)
    with pytest.raises(OSError):
        tamgen.write_pack(pack, tmp_path / "p", force=True)
    assert sorted((p.name, p.read_bytes()) for p in (tmp_path / "p").iterdir()) == before
    assert [p.name for p in tmp_path.iterdir()] == ["p"]


def test_bundled_packs_pass_inspect(capsys):
    for name in ("pencil", "ink"):
        path = tamgen.bundled_pack_path(name)
        if not (path / "manifest.json").exists():
            pytest.fail(f"bundled pack {name} is missing; run `make packs`")
        code, text, _ = run(["inspect", name], capsys)
        assert code == 0, text
        report = tamgen.inspect_pack(tamgen.load_pack(path))
        assert report["evenness"]["mean"] <= 0.030
        assert report["tone"]["max_error"] <= 0.02
        assert report["seams"]["max"] <= 2.0


def _stroke_image(path, height, length, tall=False):
    stroke = np.full((height + 8, length + 8), 255, np.uint8)
    stroke[4:4 + height, 4:4 + length] = 20
    Image.fromarray(stroke.T.copy() if tall else stroke).save(path)
    return path


def test_a_stroke_image_keeps_its_aspect_ratio_unless_a_width_is_set(tmp_path, capsys):
    # 6 x 60 px of ink: 1:10; at 64 px with lengths 0.3-1.0 the mean stroke is
    # 0.65 * 64 px long, so 4.16 px wide.
    thin = _stroke_image(tmp_path / "thin.png", 6, 60)
    fat = _stroke_image(tmp_path / "fat.png", 12, 60, tall=True)  # 1:5, drawn upright

    def widths(*args):
        out = tmp_path / f"p{len(list(tmp_path.iterdir()))}"
        code, _, err = run(["generate", *SMALL, "--tones", "2", *args, "-o", str(out)], capsys)
        assert code == 0, err
        strokes = json.loads((out / "strokes.json").read_text())["strokes"]
        manifest = json.loads((out / "manifest.json").read_text())
        assert {s["width"] for s in strokes} == {manifest["params"]["width"]}
        return manifest["params"]["width"]

    assert widths("--stroke", str(thin)) == pytest.approx(0.1 * 0.65 * 64, abs=1e-3)
    assert widths("--stroke", str(fat)) == pytest.approx(0.2 * 0.65 * 64, abs=1e-3)
    assert widths("--stroke", str(fat), "--set", "width=1.5") == 1.5
    # The Python API derives it the same way.
    pack = tamgen.generate("ink", overrides={"size": 64, "candidates": 16, "tones": 2,
                                             "style": "image", "stroke_image": str(thin)})
    assert pack.manifest["params"]["width"] == pytest.approx(4.16, abs=1e-3)

    code, text, _ = run(["generate", "--help"], capsys)
    assert code == 0
    assert "aspect" in text and "--set width=PX" in " ".join(text.split())


_SLOW_START = """
import sys, time
time.sleep(1.5)  # a slow start (imports, a first run's compile) the user waits through
from tamgen.cli import main
main(sys.argv[1:])
"""


def test_the_summary_reports_the_time_the_user_waited(tmp_path):
    # It once timed only generate() itself: "0.4 s" after a 12 s first run.
    argv = ["generate", "--size", "32", "--min-size", "8", "--candidates", "4",
            "-o", str(tmp_path / "p")]
    result = subprocess.run([sys.executable, "-c", _SLOW_START, *argv], capture_output=True,
                            text=True, cwd=tmp_path,
                            env={**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache")})
    assert result.returncode == 0, result.stderr[-2000:]
    seconds = float(re.search(r"strokes, (\d+\.\d) s;", result.stderr).group(1))
    assert seconds >= 1.5, result.stderr
