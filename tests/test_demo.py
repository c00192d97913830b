"""`tamgen demo` renders the seed's full gallery, really, through EGL."""

from __future__ import annotations

import itertools
import re

import numpy as np
import pytest
from PIL import Image

from tamgen.cli import main
from tamgen.cli.demo import TURNTABLE_FRAMES, TURNTABLE_MODEL, VIEWS


@pytest.fixture(scope="module")
def gallery(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo") / "gallery"
    with pytest.raises(SystemExit) as exc:
        main(["demo", "-o", str(out), "--size", "256x192", "--quiet"])
    assert exc.value.code == 0
    return out


def test_gallery_has_every_model_in_every_view(gallery):
    from tamgen.render.mesh.models import list_models

    models = list_models()
    # The seed's seven: goblet, X29, fractal, Catmull-Clark cube, cross, VW, spring.
    assert models == ["goblet", "x29", "fractal", "cc-cube", "cross", "vw", "spring"]
    for model in models:
        for view in VIEWS:
            path = gallery / f"{model}-{view.key}.png"
            img = np.asarray(Image.open(path).convert("L"), dtype=np.float64)
            assert img.shape == (192, 256)
            # Neither blank nor black: a drawn model on paper.
            assert 20 < img.mean() < 250 and img.std() > 10, path.name
    page = (gallery / "index.html").read_text()
    linked = set(re.findall(r'src="([^"]+)"', page))
    assert {p.name for p in gallery.glob("*.png") if p.name != "overview.png"} <= linked
    assert "light moved to the left" in page


def test_views_differ_as_their_captions_say(gallery):
    def grey(name):
        return np.asarray(Image.open(gallery / name).convert("L"), dtype=np.float64)

    lit, left = grey("cc-cube-sketch.png"), grey("cc-cube-sketch-light-left.png")
    half = lit.shape[1] // 2
    # With the light moved to the left the left half gets lighter relative to the right.
    assert (left[:, :half].mean() - left[:, half:].mean()) > (
        lit[:, :half].mean() - lit[:, half:].mean()) + 5
    assert not np.array_equal(grey("goblet-toon.png"), grey("goblet-toon-rotated.png"))


def test_turntable_contact_sheets_and_overview(gallery):
    with Image.open(gallery / f"turntable-{TURNTABLE_MODEL}.gif") as gif:
        assert gif.n_frames == TURNTABLE_FRAMES
        frames = []
        for k in range(gif.n_frames):
            gif.seek(k)
            frames.append(np.asarray(gif.convert("L"), dtype=np.int16))
    # The turntable visibly turns: consecutive frames differ over a good share of the
    # model (the goblet's changed at most 588 of 172,800 pixels).
    changed = [np.mean(np.abs(a - b) > 40) for a, b in itertools.pairwise(frames)]
    assert min(changed) > 0.01, min(changed)
    for pack in ("pencil", "ink"):
        assert (gallery / f"contact-{pack}.png").stat().st_size > 10_000
    with Image.open(gallery / "overview.png") as overview:
        assert overview.width > 6 * 200 and overview.height > 5 * 150


def test_existing_gallery_is_refused_without_force(gallery, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["demo", "-o", str(gallery), "--quiet"])
    assert exc.value.code == 1
    assert "--force" in capsys.readouterr().err


def test_gallery_embeds_the_live_viewer_with_every_model_and_pack(gallery):
    import json

    from tamgen.render.mesh.models import list_models

    from tamgen.bundled import BUNDLED_PACKS

    page = (gallery / "index.html").read_text()
    assert '<iframe src="viewer/index.html"' in page
    manifest = json.loads((gallery / "viewer" / "manifest.json").read_text())
    assert [m["name"] for m in manifest["meshes"]] == list_models()
    assert [p["name"] for p in manifest["packs"]] == list(BUNDLED_PACKS)


def test_the_gallerys_toon_is_lit_per_pixel(gallery):
    """Per vertex, the shadow edge climbs the goblet's foot in stair steps (issue 24)."""
    from tamgen.render import Scene

    view = next(v for v in VIEWS if v.key == "toon-light-left")
    shown = np.asarray(Image.open(gallery / f"goblet-{view.key}.png").convert("RGB"))
    drawn = {}
    with Scene(256, 192) as scene:
        scene.set_pack("pencil")
        scene.set_mesh("goblet")
        scene.mode, scene.light, scene.rotation = "toon", view.light, view.rotation
        for per_pixel in (False, True):
            scene.per_pixel = per_pixel
            drawn[per_pixel] = scene.render()
    assert not np.array_equal(drawn[False], drawn[True])
    assert np.abs(shown.astype(int) - drawn[True]).max() <= 1
    assert all(v.per_pixel for v in VIEWS if v.mode == "toon")
