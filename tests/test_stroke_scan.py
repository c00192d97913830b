"""Stroke images from the real world (issue 24, part 2): scans and photos on grey paper.

``generate --stroke scan.png`` levels the paper to white, drops its grain and
specks, crops the stroke to its ink, warns where the image or the width it
asks for cannot be drawn as it is, and writes the cleaned stroke into the pack.
"""

from __future__ import annotations

import numpy as np
import pytest
from cli_run import run as cli_run
from PIL import Image

import tamgen
from tamgen.stroke_image import clean, read_stroke_image


def run(capsys, *args):
    code, out, err = cli_run(list(args), capsys)
    return int(code or 0), out, err


def scan(path, paper: float, noise: float, size=(900, 200), seed: int = 0) -> tuple:
    """A lens-shaped stroke scanned on grey paper; returns the ink's bounding box (w, h)."""
    rng = np.random.default_rng(seed)
    w, h = size
    x = np.linspace(-1.4, 1.4, w)[None, :]
    y = np.linspace(-1, 1, h)[:, None] * (h / 60)
    ink = np.clip((0.9 * np.clip(1 - x * x, 0, None) - np.abs(y)) * 20, 0, 1)
    grey = rng.normal(paper, noise, (h, w)) * (1 - 0.9 * ink)
    Image.fromarray(np.clip(np.rint(grey), 0, 255).astype(np.uint8)).save(path)
    rows, cols = np.flatnonzero(ink.max(axis=1) > 0), np.flatnonzero(ink.max(axis=0) > 0)
    return cols[-1] - cols[0] + 1, rows[-1] - rows[0] + 1


@pytest.mark.parametrize("paper, noise", [(222, 6), (246, 3)])
def test_a_stroke_scanned_on_grey_paper_makes_a_pack_that_passes(capsys, tmp_path, paper,
                                                                  noise):
    ink_w, ink_h = scan(tmp_path / "scan.png", paper, noise)
    out = tmp_path / "mine"
    code, _, err = run(capsys, "generate", "--stroke", str(tmp_path / "scan.png"), "--size",
                       "64", "--min-size", "16", "--candidates", "24", "-o", str(out))
    assert code == 0, err
    assert "levelled to white" in err and "cropped from 900x200" in err
    # The stroke is cropped to its ink (plus at most a pixel of grain around it).
    with Image.open(out / "stroke.png") as im:
        w, h = im.size
        stroke = np.asarray(im, dtype=np.float64)
    assert w <= ink_w + 2 and h <= ink_h + 2, ((w, h), (ink_w, ink_h))
    assert (stroke == 255).mean() > 0.2  # the paper around the lens is white, not grey
    # The tiles are strokes on white paper, not grey rectangles.
    lightest = np.asarray(Image.open(out / "tone0_mip0.png"))
    assert (lightest == 255).mean() > 0.5
    code, _, err = run(capsys, "inspect", str(out))
    assert code == 0, err


def test_the_old_loader_took_the_paper_for_ink(tmp_path):
    """What the user met before: grey paper read as ink, the whole image kept."""
    scan(tmp_path / "scan.png", 222, 6)
    grey = np.asarray(Image.open(tmp_path / "scan.png"), dtype=np.float64)
    old = 1.0 - grey / 255.0
    old[old < 0.02] = 0.0
    assert (old > 0).mean() > 0.99  # every pixel of paper was ink
    assert read_stroke_image(tmp_path / "scan.png").cover.shape[1] < 700


def test_cleaning_is_idempotent_and_leaves_clean_strokes_as_they_were(tmp_path):
    scan(tmp_path / "scan.png", 222, 6)
    first = read_stroke_image(tmp_path / "scan.png").cover
    # The pack's stroke.png reads back as exactly the coverage drawn with.
    from tamgen.stroke_image import coverage_png

    again = read_stroke_image("stroke.png", data=coverage_png(first))
    assert again.paper == 255 and np.array_equal(again.cover, first)
    # A dark stroke on pure white is read as it always was.
    white = np.full((40, 200), 255.0)
    white[15:25, 20:180] = np.rint(np.linspace(0, 250, 160))[None, :]  # an 8-bit image
    cover = clean(white, "w").cover
    expected = 1.0 - white / 255.0
    expected[expected < 0.02] = 0.0
    rows, cols = np.flatnonzero(expected.max(1) > 0), np.flatnonzero(expected.max(0) > 0)
    assert np.array_equal(cover, expected[rows[0]:rows[-1] + 1, cols[0]:cols[-1] + 1])


def test_specks_of_dust_do_not_widen_the_crop():
    grey = np.full((100, 400), 240.0)
    grey[45:55, 100:300] = 20.0  # the stroke
    grey[5, 5] = grey[90, 390] = grey[8, 380] = 30.0  # dust
    cover = clean(grey, "dusty").cover
    assert cover.shape == (10, 200)


def test_threshold_option(capsys, tmp_path):
    scan(tmp_path / "scan.png", 222, 6)
    soft = read_stroke_image(tmp_path / "scan.png", threshold=0.1).cover
    hard = read_stroke_image(tmp_path / "scan.png", threshold=0.6).cover
    assert hard.shape[1] < soft.shape[1]  # the faint tips count as paper
    code, _, err = run(capsys, "generate", "--stroke-threshold", "0.3", "-o",
                       str(tmp_path / "x"))
    assert code == 2 and "--stroke-threshold only applies to a stroke image" in err
    code, _, err = run(capsys, "generate", "--stroke", str(tmp_path / "scan.png"),
                       "--stroke-threshold", "0.99", "-o", str(tmp_path / "y"))
    assert code == 2 and "blank" in err and "--stroke-threshold" in err
    assert not (tmp_path / "y").exists()


def test_warns_when_the_width_is_clamped(capsys, tmp_path):
    Image.fromarray(np.pad(np.zeros((120, 200), np.uint8), 10, constant_values=255)).save(
        tmp_path / "blob.png")
    code, _, err = run(capsys, "generate", "--stroke", str(tmp_path / "blob.png"), "--size",
                       "256", "--min-size", "128", "--candidates", "8", "--tones", "2", "-q",
                       "-o", str(tmp_path / "p"))
    assert code == 0, err
    assert "warning" in err and "clamped to 32 px" in err  # -q never hides a warning
    assert tamgen.load_pack(tmp_path / "p").manifest["params"]["width"] == 32.0


def test_warns_when_the_background_is_not_paper(capsys, tmp_path):
    rng = np.random.default_rng(1)
    dark = rng.normal(60, 8, (80, 300))
    dark[30:50, 20:280] = 240  # a light stroke on dark paper
    Image.fromarray(np.clip(dark, 0, 255).astype(np.uint8)).save(tmp_path / "dark.png")
    _, _, err = run(capsys, "generate", "--stroke", str(tmp_path / "dark.png"), "--size",
                       "32", "--min-size", "32", "--candidates", "8", "-o",
                       str(tmp_path / "p"))
    assert "warning" in err and "does not look like paper" in err
