"""The web viewer's surface mode (``tamgen export --format web --uv surface``) in Chromium.

The export carries each mesh's lapped surface coordinates (the previewer's own
arrays); the page opens with them, switches between screen and surface
coordinates, and at 1024x768 draws what ``tamgen render --uv surface`` draws
(outline included) within the issue's figures: mean grey-level difference at
most 0.05 of full scale, at most 2% of pixels off by more than 32.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from cli_run import run
from headless_chromium import Browser, find_chromium, pages_programs
from tamgen.render import web
from test_gltf_browser import MAX_MEAN, MAX_OFF, figures

import tamgen
from tamgen.bundled import bundled_pack_path

pytestmark = pytest.mark.skipif(find_chromium() is None,
                                reason="no chromium executable (apt-get install chromium)")

W, H = 1024, 768
LIGHT, ROTATE = (35.0, 30.0), (20.0, 15.0)


@pytest.fixture(scope="module")
def browser():
    with Browser(W, H) as b:
        yield b


def open_viewer(browser, folder, query: str = ""):
    page = browser.new_page()
    page.goto((folder / "index.html").as_uri() + "?ui=0&" + query)
    page.wait_for("window.tamViewer && (tamViewer.ready || tamViewer.error)", timeout=180)
    assert page.evaluate("tamViewer.error") is None
    return page


def settle(page) -> np.ndarray:
    page.wait_for("new Promise(r => requestAnimationFrame(() => requestAnimationFrame("
                  "() => r(true))))")
    return page.screenshot()


def previewer(model: str, uv: str, size: tuple[int, int] = (W, H)) -> np.ndarray:
    from tamgen.render import Scene

    with Scene(*size) as scene:
        scene.interactive = True  # the page's auto quality: a viewer a person turns
        scene.set_mesh(model)
        scene.set_pack("pencil")
        scene.uv, scene.light, scene.rotation = uv, LIGHT, ROTATE
        with pages_programs():
            return scene.render()


@pytest.mark.parametrize("model", ["goblet", "spring"])
def test_surface_mode_matches_the_previewer(browser, tmp_path, capsys, model):
    out = tmp_path / "web"
    code, _, err = run(["export", "pencil", "-f", "web", "--uv", "surface", "--mesh", model,
                        "-o", out], capsys)
    assert code == 0, err
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["meshes"][0]["surface"]["triangles"] >= manifest["meshes"][0]["triangles"]
    page = open_viewer(browser, out, f"light={LIGHT[0]},{LIGHT[1]}&rotate={ROTATE[0]},"
                                     f"{ROTATE[1]}")
    assert page.evaluate("tamViewer.drawn.uv") == "surface"
    shot = settle(page)
    mean, off = figures(shot, previewer(model, "surface"))
    print(f"web viewer surface {model}: mean grey difference {mean:.4f}, "
          f"pixels off by > 32: {off:.4%}")
    assert mean <= MAX_MEAN and off <= MAX_OFF, (mean, off)
    # The U key (as in `tamgen view`) switches to screen coordinates and back.
    page.key("u")
    page.wait_for("tamViewer.drawn.uv === 'screen'")
    screen = settle(page)
    mean, off = figures(screen, previewer(model, "screen"))
    assert mean <= MAX_MEAN and off <= MAX_OFF, ("screen", mean, off)
    assert (np.abs(screen.astype(int) - shot.astype(int)).max(axis=2) > 64).mean() > 0.02
    page.evaluate("document.querySelector('input[name=uv][value=surface]').click()")
    page.wait_for("tamViewer.drawn.uv === 'surface'")
    assert page.console_errors() == []


def test_a_larger_canvas_takes_the_previewers_tiles_for_its_frame(tmp_path, capsys):
    """The previewer puts one texel on about one pixel of the frame it draws, so a
    larger frame gets more tiles; the page scales the record's tiles (for 1024x768)
    to its canvas the same way.  With the record's tiles as they were, a 1280x960
    canvas drew the strokes magnified 1.25x, and the two pictures parted."""
    out = tmp_path / "web"
    code, _, err = run(["export", "pencil", "-f", "web", "--uv", "surface", "--mesh",
                        "goblet", "-o", out], capsys)
    assert code == 0, err
    size = (1280, 960)
    with Browser(*size) as big:
        page = open_viewer(big, out, f"light={LIGHT[0]},{LIGHT[1]}&rotate={ROTATE[0]},"
                                     f"{ROTATE[1]}")
        assert page.evaluate("tamViewer.drawn.uv") == "surface"
        shot = settle(page)
        assert page.console_errors() == []
    mean, off = figures(shot, previewer("goblet", "surface", size))
    print(f"web viewer surface goblet at {size}: mean grey difference {mean:.4f}, "
          f"pixels off by > 32: {off:.4%}")
    assert mean <= MAX_MEAN and off <= MAX_OFF, (mean, off)


def test_without_surface_coordinates_the_switch_is_off(browser, tmp_path):
    pencil = tamgen.load_pack(bundled_pack_path("pencil"))
    out = web.export_web(pencil, tmp_path / "web")
    page = open_viewer(browser, out, "uv=surface")
    assert page.evaluate("tamViewer.drawn.uv") == "screen"
    assert page.evaluate("document.querySelector('input[name=uv][value=surface]').disabled")
    assert "--uv surface" in page.evaluate("document.getElementById('surface-label').title")


def test_gallery_viewer_shows_the_surface_column(browser, tmp_path):
    from tamgen.render.mesh.models import list_models

    models = list_models()
    folder = web.write_viewer(tmp_path / "viewer",
                              [tamgen.load_pack(bundled_pack_path("pencil"))], models)
    page = open_viewer(browser, folder, "uv=surface")
    for i, model in enumerate(models):
        page.evaluate(f"tamViewer.set({{model: {i}, surface: true}})")
        page.wait_for(f"tamViewer.drawn.model === {i} && tamViewer.drawn.uv === 'surface'")
        img = settle(page)
        assert (img.astype(float).mean(axis=2) < 250).mean() > 0.01, model
    assert page.console_errors() == []
