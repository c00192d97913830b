"""The web export in a real browser: headless Chromium, WebGL2 on SwiftShader (CPU).

Every shader in shaders/ compiles as GLSL ES 3.00; the page opens from
file:// with no network, draws what the previewer draws, turns under the
mouse, switches mode and pack; a browser without WebGL2 gets a message.
Skipped, with the reason, only where no Chromium can be found
(``.ci/run`` installs Debian's ``chromium``).
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest
from headless_chromium import Browser, find_chromium
from tamgen.render.camera import camera_distance
from tamgen.render.web import export as web
from tamgen.render.web import glsl_es

import tamgen
from tamgen.bundled import bundled_pack_path

pytestmark = pytest.mark.skipif(find_chromium() is None,
                                reason="no chromium executable (apt-get install chromium)")

W, H = 640, 480


@pytest.fixture(scope="module")
def browser():
    with Browser(W, H) as b:
        yield b


@pytest.fixture(scope="module")
def export_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("web") / "pencil-web"
    pencil = tamgen.load_pack(bundled_pack_path("pencil"))
    content = web.web_content(None, ("ink",))  # the goblet, + ink
    web.export_web(pencil, out, content)
    return out


def open_viewer(browser, export_dir: Path, query: str = ""):
    page = browser.new_page()
    page.goto((export_dir / "index.html").as_uri() + "?ui=0&" + query)
    page.wait_for("window.tamViewer && (tamViewer.ready || tamViewer.error)", timeout=120)
    assert page.evaluate("tamViewer.error") is None
    return page


def settle(page, frames: int | None = None) -> np.ndarray:
    """Wait until the frame asked for is drawn, then screenshot."""
    page.wait_for("new Promise(r => requestAnimationFrame(() => requestAnimationFrame("
                  "() => r(true))))")
    return page.screenshot()


def grey(img: np.ndarray) -> np.ndarray:
    return img.astype(np.float64).mean(axis=2)


def model_mask(img: np.ndarray) -> np.ndarray:
    """Pixels that are not the white paper around the model."""
    return grey(img) < 250


def filled(mask: np.ndarray) -> np.ndarray:
    """Each row's span from its first to its last marked pixel: the model's area,
    white paper between strokes included (the models here are convex across rows)."""
    out = np.zeros_like(mask)
    for y in np.flatnonzero(mask.any(axis=1)):
        xs = np.flatnonzero(mask[y])
        out[y, xs[0]:xs[-1] + 1] = True
    return out


# ----------------------------------------------------------------- shaders


def _variants(name: str) -> list[dict[str, int]]:
    """Every combination of the program's switches (at 6 tones), and the extremes of
    the switches at other tone counts."""
    flags = glsl_es.flag_defines(name)
    uses_tones = any("TAM_TONES" in glsl_es.es_source(name, s) for s in glsl_es.STAGES)
    out = [dict(zip(flags, values)) for values in itertools.product(*flags.values())]
    if uses_tones:
        for d in out:
            d["TAM_TONES"] = 6
        for n in (2, 3, 7, 24):
            out.append({**{k: v[0] for k, v in flags.items()}, "TAM_TONES": n})
            out.append({**{k: v[-1] for k, v in flags.items()}, "TAM_TONES": n})
    return out


COMPILE_PAGE = """<!doctype html><canvas id=c width=8 height=8></canvas><script>
function build(vs, fs) {
  const gl = document.getElementById('c').getContext('webgl2');
  if (!gl) return 'no webgl2';
  const p = gl.createProgram(); let log = '';
  for (const [src, type] of [[vs, gl.VERTEX_SHADER], [fs, gl.FRAGMENT_SHADER]]) {
    const s = gl.createShader(type); gl.shaderSource(s, src); gl.compileShader(s);
    if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) log += gl.getShaderInfoLog(s);
    gl.attachShader(p, s);
  }
  gl.linkProgram(p);
  if (!gl.getProgramParameter(p, gl.LINK_STATUS)) log += gl.getProgramInfoLog(p);
  return log || 'ok';
}
</script>"""


def test_every_shader_in_shaders_compiles_as_glsl_es(browser, tmp_path):
    page_path = tmp_path / "compile.html"
    page_path.write_text(COMPILE_PAGE)
    page = browser.new_page()
    page.goto(page_path.as_uri())
    results = {}
    for name in glsl_es.program_names():
        for defines in _variants(name):
            vs = glsl_es.es_source(name, "vert", defines)
            fs = glsl_es.es_source(name, "frag", defines)
            results[f"{name} {defines}"] = page.evaluate(
                f"build({json.dumps(vs)}, {json.dumps(fs)})")
    failed = {k: v for k, v in results.items() if v != "ok"}
    assert not failed, failed
    assert len(results) >= 3 + 2 * 3 * 2 * 2
    assert page.console_errors() == []


# ----------------------------------------------------------------- the page


def assert_matches_previewer(shot: np.ndarray, mode: str, tone: str, light, rotation,
                             silhouettes: bool = True) -> None:
    from tamgen.render import Scene

    scene = Scene(width=W, height=H)
    scene.set_mesh("goblet")
    scene.set_pack("pencil")
    scene.mode, scene.light, scene.rotation, scene.tone = mode, light, rotation, tone
    scene.silhouettes = silhouettes
    ref = scene.render()
    scene.release()
    diff = np.abs(shot.astype(int) - ref.astype(int)).max(axis=2)
    # Same shaders, camera and lines: SwiftShader and llvmpipe differ only in
    # rasterisation and filtering rounding, on a few hundred edge pixels.
    assert diff.mean() < 0.5, (mode, tone, diff.mean())
    assert (diff > 32).mean() < 0.003, (mode, tone, (diff > 32).mean())


def test_sketch_matches_the_previewer(browser, export_dir):
    views = [("sketch", "threshold", (35.0, 30.0), (20.0, 15.0)),
             ("sketch", "blend", (-75.0, 25.0), (20.0, 15.0)),
             ("toon", "threshold", (-75.0, 25.0), (110.0, 35.0))]
    for mode, tone, light, rot in views:
        page = open_viewer(browser, export_dir, f"mode={mode}&light={light[0]},{light[1]}"
                                                f"&rotate={rot[0]},{rot[1]}&tone={tone}")
        assert_matches_previewer(settle(page), mode, tone, light, rot)
        assert page.console_errors() == []


def test_model_strokes_light_and_outline(browser, export_dir):
    # Light from the viewer's right: the right half of the goblet's cup is lighter.
    page = open_viewer(browser, export_dir, "light=70,10&rotate=0,0")
    img = settle(page)
    mask = filled(model_mask(img))
    assert mask.mean() > 0.08, "the model is not visible"
    ys, xs = np.nonzero(mask)
    cx = int(np.median(xs))
    band = slice(int(np.percentile(ys, 15)), int(np.percentile(ys, 35)))  # the cup
    g = grey(img)
    left = g[band, :cx][mask[band, :cx]].mean()
    right = g[band, cx:][mask[band, cx:]].mean()
    assert right > left + 20, (left, right)
    # Strokes: hatching is lines on paper, not a flat grey: neighbouring pixels
    # inside the model differ a lot (smooth shading would differ by a level or two).
    both = mask[:, 1:] & mask[:, :-1]
    step = np.abs(np.diff(g, axis=1))[both]
    assert (step > 100).mean() > 0.05, (step > 100).mean()
    # Outline: turning silhouettes off removes dark pixels along the model's rim.
    page.evaluate("tamViewer.set({silhouettes: false})")
    bare = settle(page)
    removed = (grey(bare) - g) > 100
    assert removed.sum() > 500, removed.sum()
    assert page.evaluate("tamViewer.lastLineCount") == 0
    assert page.console_errors() == []


def test_mouse_drag_turns_the_model_and_moves_the_light(browser, export_dir):
    page = open_viewer(browser, export_dir)
    before = settle(page)
    # (The goblet is round: tipping it shows, turning it about its axis barely.)
    page.drag(W / 2, H / 2, W / 2 + 40, H / 2 + 60)
    rotate = page.evaluate("tamViewer.state.rotate")
    assert rotate == pytest.approx([20.0, 45.0])  # 0.5 degrees per pixel, like `tamgen view`
    after = settle(page)
    assert (np.abs(after.astype(int) - before.astype(int)).max(axis=2) > 64).mean() > 0.05
    light = page.evaluate("tamViewer.state.light")
    page.drag(W / 2, H / 2, W / 2 - 100, H / 2, button="right")
    assert page.evaluate("tamViewer.state.light") == pytest.approx([light[0] - 50, light[1]])
    page.wheel(W / 2, H / 2, 100)
    assert page.evaluate("tamViewer.state.zoom") < 1.0
    assert page.console_errors() == []


def test_mode_and_pack_switches(browser, export_dir):
    page = open_viewer(browser, export_dir)
    sketch = settle(page)
    page.key("t")
    assert page.evaluate("tamViewer.state.mode") == "toon"
    toon = settle(page)
    # Cartoon shading is the orange material colour, sketch is black on white.
    rgb = toon.astype(int)
    orange = (rgb[:, :, 0] - rgb[:, :, 2] > 80)
    assert orange.mean() > 0.05
    assert (sketch.astype(int)[:, :, 0] - sketch.astype(int)[:, :, 2] > 80).mean() == 0
    page.key("t")
    page.key("h")  # tone, as in `tamgen view`: the blend of tones, not the threshold map
    assert page.evaluate("tamViewer.state.tone") == "blend"
    page.wait_for("tamViewer.drawn.tone === 'blend'")
    blend = settle(page)
    # Both draw the pack's tones; between them the blend fades strokes in as grey.
    assert (np.abs(blend.astype(int) - sketch.astype(int)).max(axis=2) > 32).mean() > 0.005
    assert_matches_previewer(blend, "sketch", "blend", (30.0, 30.0), (0.0, 15.0))
    page.key("p")
    assert page.evaluate("tamViewer.state.pack") == 1
    # Not a frame count: the blend switch above drew the fourth frame, and the ink pack
    # is decoded before it is drawn (later on a loaded machine).
    page.wait_for("tamViewer.drawn.pack === 1")
    ink = settle(page)
    assert (np.abs(ink.astype(int) - sketch.astype(int)).max(axis=2) > 64).mean() > 0.02
    # The panel's own switches are there for people without a keyboard.
    names = page.evaluate("[...document.querySelectorAll('#pack option')].map(o => o.text)")
    assert names == ["pencil (6 tones)", "ink (6 tones)"]
    assert page.console_errors() == []


def test_mip_chain_is_the_packs_own_levels(browser, export_dir):
    from tamgen.export.packed_rgb import n_images, pack_level

    page = open_viewer(browser, export_dir)
    for index, name in enumerate(("pencil", "ink")):
        pack = tamgen.load_pack(bundled_pack_path(name))
        for k in range(n_images(pack.n_tones)):
            for m in range(pack.n_levels):
                texels = page.evaluate(f"tamViewer.readLevel({index}, {k}, {m})")
                size = pack.sizes[m]
                got = np.array(texels, dtype=np.uint8).reshape(size, size, 3)
                assert np.array_equal(got, pack_level(pack, k, m)), (name, k, m)
    assert page.console_errors() == []


def test_without_webgl2_the_page_says_so(tmp_path, export_dir):
    with Browser(W, H, extra_args=("--disable-webgl", "--disable-3d-apis")) as b:
        page = b.new_page()
        page.goto((export_dir / "index.html").as_uri())
        text = page.wait_for("tamViewer.error")
        assert "needs WebGL2" in text
        shown = page.evaluate("getComputedStyle(document.getElementById('message')).display")
        assert shown == "flex"
        assert "needs WebGL2" in page.evaluate("document.body.innerText")


# ----------------------------------------------------------------- three.js


def three_build(cache, version: str) -> Path:
    """three.js ``version``'s build folder, from the npm registry, cached between runs."""
    import shutil
    import subprocess
    import tarfile

    folder = Path(cache.mkdir(f"three-{version}"))
    if (folder / "three.module.js").exists():
        return folder
    npm = shutil.which("npm")
    if npm is None:
        pytest.skip("npm is not installed; it fetches the three.js versions under test")
    done = subprocess.run([npm, "pack", f"three@{version}", "--pack-destination", str(folder),
                           "--silent"], capture_output=True, text=True, timeout=600)
    tgz = folder / f"three-{version}.tgz"
    if done.returncode != 0 or not tgz.exists():
        pytest.skip(f"npm could not fetch three@{version}: {done.stderr.strip()[:200]}")
    with tarfile.open(tgz) as tar:
        for member in tar.getmembers():
            name = member.name.removeprefix("package/")
            if name in ("build/three.module.js", "build/three.module.min.js",
                        "build/three.core.js", "build/three.core.min.js"):
                data = tar.extractfile(member)
                assert data is not None
                (folder / Path(name).name).write_bytes(data.read())
    tgz.unlink()
    return folder


class _Quiet:
    """A static file server for the export folder (ES modules need http)."""

    def __init__(self, root: Path) -> None:
        import functools
        import threading
        from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer

        class Handler(SimpleHTTPRequestHandler):
            def log_message(self, *args):
                pass

            def do_GET(self):
                if self.path == "/favicon.ico":  # not part of the page
                    self.send_response(204)
                    self.end_headers()
                    return
                super().do_GET()

        self.server = ThreadingHTTPServer(("127.0.0.1", 0),
                                          functools.partial(Handler, directory=str(root)))
        threading.Thread(target=self.server.serve_forever, daemon=True).start()
        self.url = f"http://127.0.0.1:{self.server.server_address[1]}/"

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.server.shutdown()
        self.server.server_close()


def test_vendored_three_is_the_npm_release(request):
    npm_build = three_build(request.config.cache, web.THREE_VERSION)
    vendored = (Path(web.__file__).parent / "assets" / "three" / "three.module.min.js")
    assert vendored.read_bytes() == (npm_build / "three.module.min.js").read_bytes()


@pytest.mark.parametrize("version", ["0.160.0", web.THREE_VERSION, "0.187.0"])
def test_tam_material_in_three(browser, export_dir, tmp_path, request, version):
    import shutil

    build = three_build(request.config.cache, version)
    site = tmp_path / "site"
    shutil.copytree(export_dir, site)
    shutil.rmtree(site / "three")
    shutil.copytree(build, site / "three")  # r171+ split the build into two files
    if not (site / "three" / "three.module.min.js").exists():
        # r180+ ship no minified build: serve the module under the import map's name.
        shutil.copyfile(build / "three.module.js", site / "three" / "three.module.min.js")
    with _Quiet(site) as server:
        page = browser.new_page()
        page.goto(server.url + "three-example.html?light=70,10")
        page.wait_for("window.tamExample && (tamExample.ready || tamExample.error)", 120)
        assert page.evaluate("tamExample.error") is None
        assert page.evaluate("tamExample.three") == version.split(".")[1]
        img = settle(page)
        g = grey(img)
        ink = model_mask(img)
        ink[:110, :] = False  # the caption
        mask = np.zeros_like(ink)
        for half in (slice(0, W // 2), slice(W // 2, W)):
            mask[:, half] = filled(ink[:, half])
            part = mask[:, half]
            assert part.mean() > 0.05, "an object is missing"
            step = np.abs(np.diff(g[:, half], axis=1))[part[:, 1:] & part[:, :-1]]
            # Edges of strokes (pencil's own greys, not only black), not a flat tone.
            assert (step > 64).mean() > 0.05, "no strokes"
        # Light from the right: the right half of the left object is lighter.
        _ys, xs = np.nonzero(mask[:, : W // 2])
        cx = int(np.median(xs))
        left = g[:, :cx][mask[:, :cx]].mean()
        right = g[:, cx:W // 2][mask[:, cx:W // 2]].mean()
        assert right > left + 15, (left, right)
        # Moving the light (uniform) and dragging (the view) both change the frame.
        page.evaluate("tamExample.setLight(-90, 0)")
        lit_left = settle(page)
        assert (np.abs(lit_left.astype(int) - img.astype(int)).max(axis=2) > 64).mean() > 0.03
        page.drag(W / 2, H / 2 + 60, W / 2 + 60, H / 2 + 120)
        dragged = settle(page)
        assert (np.abs(dragged.astype(int) - lit_left.astype(int)).max(axis=2) > 64).mean() > 0.03
        # Framed as the previewer frames it, the material draws what the previewer
        # draws (no outline: three.js users bring their own).
        distance = camera_distance(W, H, 1.0)
        page.evaluate(f"""(() => {{
            const [goblet, knot] = tamExample.scene.children;
            knot.visible = false;
            goblet.position.x = 0;
            goblet.rotation.set(15 * Math.PI / 180, 20 * Math.PI / 180, 0);
            goblet.material.referenceDistance = null;
            document.getElementById('note').style.display = 'none';
            tamExample.camera.position.z = {distance!r};
            tamExample.setLight(35, 30);
        }})()""")
        shot = settle(page)
        assert_matches_previewer(shot, "sketch", "threshold", (35.0, 30.0), (20.0, 15.0),
                                 silhouettes=False)
        assert page.console_errors() == []


def test_three_example_from_a_file_says_how_to_serve_it(browser, export_dir):
    page = browser.new_page()
    page.goto((export_dir / "three-example.html").as_uri())
    text = page.wait_for("window.tamExample && tamExample.error", 60)
    assert "python3 -m http.server" in text
    assert "python3 -m http.server" in page.evaluate("document.body.innerText")


def test_gallery_viewer_draws_every_model_with_every_pack(browser, tmp_path):
    from tamgen.render.mesh.models import list_models

    from tamgen.bundled import BUNDLED_PACKS

    models = list_models()
    folder = web.write_viewer(tmp_path / "viewer",
                              [tamgen.load_pack(bundled_pack_path(p)) for p in BUNDLED_PACKS],
                              models)
    page = open_viewer(browser, folder)
    options = page.evaluate("[...document.querySelectorAll('#model option')].map(o => o.text)")
    assert [o.split(" (")[0] for o in options] == models
    for pack in range(len(BUNDLED_PACKS)):
        for i, model in enumerate(models):
            for mode in ("sketch", "toon"):
                page.evaluate(f"tamViewer.set({{model: {i}, pack: {pack}, mode: '{mode}'}})")
                page.wait_for(f"tamViewer.drawn.model === {i} && tamViewer.drawn.pack === {pack}"
                              f" && tamViewer.drawn.mode === '{mode}'")
                img = settle(page)
                assert model_mask(img).mean() > 0.01, (model, pack, mode)
                assert page.evaluate("tamViewer.lastLineCount") > 0, model
    assert page.console_errors() == []


def test_the_panel_sits_beside_the_model(browser, export_dir):
    """Issue 24: the control panel covered the model; now the canvas starts beside it."""
    page = browser.new_page()
    page.goto((export_dir / "index.html").as_uri())
    page.wait_for("window.tamViewer && (tamViewer.ready || tamViewer.error)", timeout=120)
    panel = page.evaluate("(() => { const r = document.getElementById('panel')"
                          ".getBoundingClientRect(); return [r.left, r.right, r.bottom]; })()")
    view = page.evaluate("(() => { const r = document.getElementById('view')"
                         ".getBoundingClientRect(); return [r.left, r.width]; })()")
    assert view[0] >= panel[1] and view[0] + view[1] <= W + 1, (panel, view)
    img = settle(page)
    model = model_mask(img[:, int(panel[1]) + 4:])
    assert model.mean() > 0.05  # the model is drawn in the canvas beside the panel
    # Hidden (I), the panel gives the whole window back to the model.
    page.key("i")
    page.wait_for("document.getElementById('view').getBoundingClientRect().left === 0")
    assert page.console_errors() == []


def test_a_pack_that_does_not_nest_shows_blend_on_the_page(browser, tmp_path):
    pencil = tamgen.load_pack(bundled_pack_path("pencil"))
    images = [list(levels) for levels in pencil.images]
    images[3][1] = images[0][1].copy()  # tone 3 lighter than tone 2 at level 1
    broken = tamgen.Pack(images=images, manifest=dict(pencil.manifest))
    out = tmp_path / "web"
    web.export_web(broken, out)
    page = browser.new_page()
    page.goto((out / "index.html").as_uri())
    page.wait_for("window.tamViewer && (tamViewer.ready || tamViewer.error)", timeout=120)
    assert page.evaluate("tamViewer.drawn.tone") == "blend"
    radios = page.evaluate("[...document.querySelectorAll('input[name=tone]')]"
                           ".map(r => [r.value, r.checked, r.disabled])")
    # What is drawn is what is selected; the button that cannot work is off, and says why.
    assert radios == [["threshold", False, True], ["blend", True, False]]
    assert "do not nest" in page.evaluate(
        "document.querySelector('input[value=threshold]').parentNode.title")
