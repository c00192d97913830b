"""A tamgen glTF asset in three.js: stock GLTFLoader + tam-gltf.js, in headless Chromium.

three.js comes from npm (the oldest release tam-material.js supports and the
newest), GLTFLoader from the same release.  At 1024x768 the page draws what
``tamgen render MODEL --uv surface`` draws (the previewer through llvmpipe;
the page through SwiftShader), without the outline (three.js users bring
their own): the issue's figures are a mean grey-level difference of at most
0.05 of full scale and at most 2% of pixels off by more than 32.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from headless_chromium import Browser, find_chromium, pages_programs
from npm_packages import npm_package
from tamgen.render import Scene, web
from test_web_browser import _Quiet

import tamgen
from tamgen.bundled import bundled_pack_path

pytestmark = pytest.mark.skipif(find_chromium() is None,
                                reason="no chromium executable (apt-get install chromium)")

W, H = 1024, 768
OLDEST, NEWEST = "0.160.0", "0.187.0"
MODELS = ("goblet", "spring")
LIGHT, ROTATE = (35.0, 30.0), (20.0, 15.0)
# The bar, and what the page reaches (SwiftShader against llvmpipe).
MAX_MEAN, MAX_OFF = 0.05, 0.02


@pytest.fixture(scope="module")
def browser():
    with Browser(W, H) as b:
        yield b


@pytest.fixture(scope="module")
def assets(tmp_path_factory) -> Path:
    """A web export (tam-gltf.js and its example page) plus each model's .glb."""
    from tamgen.render.gltf import write_glb

    folder = tmp_path_factory.mktemp("gltf-site") / "site"
    pencil = tamgen.load_pack(bundled_pack_path("pencil"))
    # --uv surface: the export then holds gltf-example.html and three.js's GLTFLoader.
    web.export_web(pencil, folder, web.WebContent(
        meshes=(web.export.default_mesh(),), surface=True, uv="surface"))
    for model in MODELS:
        write_glb(pencil, model, folder / f"{model}.glb")
    from surface_meshes import cylinder

    tube = folder.parent / "tube.obj"
    cylinder(with_uv=True).export(tube)
    write_glb(pencil, tube, folder / "tube-mesh.glb", uv="mesh")
    return folder


def site_with_three(assets: Path, tmp_path: Path, request, version: str) -> Path:
    """The export with three.js ``version`` from npm (its build and GLTFLoader) in three/."""
    package = npm_package(request.config.cache, "three", version)
    site = tmp_path / "site"
    shutil.copytree(assets, site)
    shutil.rmtree(site / "three")
    shutil.copytree(package / "build", site / "three")
    if not (site / "three" / "three.module.min.js").exists():
        # r180+ ship no minified build: serve the module under the import map's name.
        shutil.copyfile(site / "three" / "three.module.js", site / "three" / "three.module.min.js")
    jsm = package / "examples" / "jsm"
    addons = site / "three" / "addons"
    shutil.rmtree(addons, ignore_errors=True)
    (addons / "loaders").mkdir(parents=True)
    shutil.copyfile(jsm / "loaders" / "GLTFLoader.js", addons / "loaders" / "GLTFLoader.js")
    shutil.copytree(jsm / "utils", addons / "utils")  # r180+ also import SkeletonUtils.js
    return site


def open_page(browser, url: str):
    page = browser.new_page()
    page.goto(url)
    page.wait_for("window.tamGltf && (tamGltf.ready || tamGltf.error)", 180)
    assert page.evaluate("tamGltf.error") is None
    return page


def settle(page) -> np.ndarray:
    page.wait_for("new Promise(r => requestAnimationFrame(() => requestAnimationFrame("
                  "() => r(true))))")
    return page.screenshot()


def previewer(model: str, size: tuple[int, int] = (W, H), **settings) -> np.ndarray:
    from tamgen.render import Scene

    with Scene(*size) as scene:
        scene.interactive = True  # the page's auto quality: a viewer a person turns
        scene.set_mesh(model)
        scene.set_pack("pencil")
        scene.uv, scene.light, scene.rotation, scene.silhouettes = \
            "surface", LIGHT, ROTATE, False
        for key, value in settings.items():
            setattr(scene, key, value)
        with pages_programs():
            return scene.render()


def figures(shot: np.ndarray, ref: np.ndarray) -> tuple[float, float]:
    """(mean grey-level difference / 255, fraction of pixels off by more than 32)."""
    grey = np.abs(shot.astype(float).mean(axis=2) - ref.astype(float).mean(axis=2))
    off = np.abs(shot.astype(int) - ref.astype(int)).max(axis=2) > 32
    return float(grey.mean() / 255.0), float(off.mean())


def assert_drawn(img: np.ndarray) -> None:
    ink = img.astype(float).mean(axis=2) < 250
    assert ink.mean() > 0.05, "the model is missing"


@pytest.mark.parametrize("version", [OLDEST, NEWEST])
@pytest.mark.parametrize("model", MODELS)
def test_plugin_draws_what_the_previewer_draws(browser, assets, tmp_path, request, version,
                                               model):
    site = site_with_three(assets, tmp_path, request, version)
    with _Quiet(site) as server:
        page = open_page(browser, f"{server.url}gltf-example.html?glb={model}.glb&ui=0"
                                  f"&light={LIGHT[0]},{LIGHT[1]}&rotate={ROTATE[0]},{ROTATE[1]}")
        assert page.evaluate("tamGltf.three") == version.split(".")[1]
        # Every primitive got a tamgen material, one program per layer count.
        layers = page.evaluate("tamGltf.materials.map(m => m.defines.SURFACE_LAYERS)")
        assert sorted(set(layers)) == sorted(layers) and set(layers) <= {1, 2, 3}, layers
        shot = settle(page)
        assert_drawn(shot)
        mean, off = figures(shot, previewer(model))
        print(f"{model} three r{version.split('.')[1]}: mean grey difference {mean:.4f}, "
              f"pixels off by > 32: {off:.4%}")
        assert mean <= MAX_MEAN and off <= MAX_OFF, (mean, off)
        # Moving the light is a uniform: the frame changes.
        page.evaluate("tamGltf.setLight(-80, 10)")
        moved = settle(page)
        assert (np.abs(moved.astype(int) - shot.astype(int)).max(axis=2) > 64).mean() > 0.02
        assert page.console_errors() == [] or all("favicon" in e or "404" in e
                                                  for e in page.console_errors())


def test_the_quality_setting_draws_what_the_previewers_still_image_draws(browser, assets,
                                                                         tmp_path, request):
    """surfaceQuality "quality" (the cubic reconstruction, trilinear, layers blended) in
    GLSL ES against ``tamgen render``'s still frame, which takes quality everywhere."""
    site = site_with_three(assets, tmp_path, request, NEWEST)
    with _Quiet(site) as server:
        page = open_page(browser, f"{server.url}gltf-example.html?glb=goblet.glb&ui=0"
                                  f"&quality=quality&light={LIGHT[0]},{LIGHT[1]}"
                                  f"&rotate={ROTATE[0]},{ROTATE[1]}")
        assert set(page.evaluate("tamGltf.materials.map(m => m.defines.SURFACE_QUALITY)")) == {1}
        shot = settle(page)
        with Scene(W, H) as scene:
            scene.set_mesh("goblet")
            scene.set_pack("pencil")
            scene.uv, scene.light, scene.rotation, scene.silhouettes = \
                "surface", LIGHT, ROTATE, False
            assert scene.sketch.surface_quality == "auto" and not scene.interactive
            still = scene.render()
            scene.sketch.surface_quality = "speed"
            speed = scene.render()
        mean, off = figures(shot, still)
        print(f"goblet quality: mean grey difference {mean:.4f}, pixels off by > 32: "
              f"{off:.4%}; against speed {figures(shot, speed)[0]:.4f}")
        assert mean <= MAX_MEAN and off <= MAX_OFF, ("quality", mean, off)
        # The two settings differ by more than the two rasterisers do.
        assert figures(shot, speed)[0] > 2 * mean, (figures(shot, speed), mean)


def test_a_larger_canvas_scales_the_assets_default_tiles(assets, tmp_path, request):
    """An asset's default tiles put one texel on about one pixel of a 1024x768 frame.  On
    a 1280x960 canvas tam-gltf.js scales them by the canvas's height, as the previewer
    gives its larger frame more tiles, so the page draws what ``tamgen render`` draws at
    that size; with the asset's tiles as they are, the strokes are magnified 1.25x."""
    size = (1280, 960)
    site = site_with_three(assets, tmp_path, request, NEWEST)
    with Browser(*size) as big, _Quiet(site) as server:
        page = open_page(big, f"{server.url}gltf-example.html?glb=goblet.glb&ui=0"
                              f"&light={LIGHT[0]},{LIGHT[1]}&rotate={ROTATE[0]},{ROTATE[1]}")
        shot = settle(page)
        scales = page.evaluate("tamGltf.materials.map(m => m.uniforms.u_uv_scale.value)")
        # The same page with the asset's tiles unscaled.
        page.evaluate("tamGltf.materials.forEach(m => { m.tilesFrame = null; "
                      "m.uniforms.u_uv_scale.value = 1; })")
        page.evaluate(f"tamGltf.setLight({LIGHT[0]}, {LIGHT[1]})")
        unscaled = settle(page)
        assert page.console_errors() == [] or all("favicon" in e or "404" in e
                                                  for e in page.console_errors())
    assert scales and all(abs(s - 960 / 768) < 1e-6 for s in scales), scales
    ref = previewer("goblet", size)
    mean, off = figures(shot, ref)
    unscaled_mean, unscaled_off = figures(unscaled, ref)
    print(f"goblet glTF at {size}: mean grey difference {mean:.4f}, pixels off by > 32: "
          f"{off:.4%}; unscaled {unscaled_mean:.4f}, {unscaled_off:.4%}")
    assert mean <= MAX_MEAN and off <= MAX_OFF, (mean, off)
    assert unscaled_off > 4 * off, (unscaled_off, off)


def test_blend_tone_and_toon_match_the_previewer(browser, assets, tmp_path, request):
    site = site_with_three(assets, tmp_path, request, NEWEST)
    with _Quiet(site) as server:
        page = open_page(browser, f"{server.url}gltf-example.html?glb=goblet.glb&ui=0&tone=blend"
                                  f"&light={LIGHT[0]},{LIGHT[1]}&rotate={ROTATE[0]},{ROTATE[1]}")
        shot = settle(page)
        mean, off = figures(shot, previewer("goblet", tone="blend"))
        assert mean <= MAX_MEAN and off <= MAX_OFF, ("blend", mean, off)
        # Toon: TamToonMaterial on the same meshes, the previewer's ramp and threshold.
        page.evaluate(f"""import('./tam-material.js').then(({{TamToonMaterial}}) => {{
            tamGltf.model.traverse((o) => {{
                if (o.isMesh) o.material = new TamToonMaterial({{light: [{LIGHT[0]}, {LIGHT[1]}]}});
            }});
            tamGltf.setLight({LIGHT[0]}, {LIGHT[1]});
            return true;
        }})""")
        toon = settle(page)
        mean, off = figures(toon, previewer("goblet", mode="toon"))
        assert mean <= MAX_MEAN and off <= MAX_OFF, ("toon", mean, off)
        rgb = toon.astype(int)
        assert (rgb[:, :, 0] - rgb[:, :, 2] > 80).mean() > 0.05  # the orange toon colour


def test_any_viewer_shows_the_mesh_with_the_fallback_material(browser, assets, tmp_path,
                                                              request):
    """Stock GLTFLoader without the plugin: the mesh, in its plain material."""
    site = site_with_three(assets, tmp_path, request, NEWEST)
    (site / "plain.html").write_text("""<!doctype html><html><body style="margin:0">
<script type="importmap">{"imports": {"three": "./three/three.module.min.js",
                                      "three/addons/": "./three/addons/"}}</script>
<script type="module">
import * as THREE from "three";
import { GLTFLoader } from "three/addons/loaders/GLTFLoader.js";
const r = new THREE.WebGLRenderer({antialias: true});
r.setSize(innerWidth, innerHeight); r.setClearColor(0xffffff); document.body.append(r.domElement);
const scene = new THREE.Scene();
scene.add(new THREE.HemisphereLight(0xffffff, 0x444444, 3));
const cam = new THREE.PerspectiveCamera(30, innerWidth / innerHeight, 0.1, 20);
cam.position.z = 4.2;
new GLTFLoader().loadAsync("goblet.glb").then((g) => {
  scene.add(g.scene); r.render(scene, cam);
  const kinds = []; g.scene.traverse((o) => { if (o.isMesh) kinds.push(o.material.type); });
  window.tamGltf = {ready: true, error: null, kinds};
}, (e) => { window.tamGltf = {error: String(e)}; });
</script></body></html>""")
    with _Quiet(site) as server:
        page = open_page(browser, server.url + "plain.html")
        kinds = page.evaluate("tamGltf.kinds")
        assert kinds and set(kinds) == {"MeshStandardMaterial"}, kinds
        img = settle(page)
        assert_drawn(img)
        assert not [e for e in page.console_errors() if "favicon" not in e and "404" not in e]


def test_gltf_example_from_a_file_says_how_to_serve_it(browser, assets):
    page = browser.new_page()
    page.goto((assets / "gltf-example.html").as_uri())
    text = page.wait_for("window.tamGltf && tamGltf.error", 60)
    assert "python3 -m http.server" in text


def test_vendored_gltf_loader_is_the_npm_release(request):
    package = npm_package(request.config.cache, "three", web.export.THREE_VERSION)
    vendored = Path(web.export.__file__).parent / "assets" / "three" / "addons"
    for name in ("loaders/GLTFLoader.js", "utils/BufferGeometryUtils.js"):
        assert (vendored / name).read_bytes() == \
            (package / "examples" / "jsm" / name).read_bytes()


def test_mesh_uvs_through_the_plugin(browser, assets, tmp_path, request):
    """``--uv mesh``: the plugin samples the mesh's own UVs (TEXCOORD_0), strokes and all."""
    site = site_with_three(assets, tmp_path, request, OLDEST)
    with _Quiet(site) as server:
        page = open_page(browser, f"{server.url}gltf-example.html?glb=tube-mesh.glb&ui=0"
                                  "&light=70,10&rotate=0,20")
        assert page.evaluate("tamGltf.materials.map(m => m.uvMode)") == ["mesh"]
        img = settle(page)
        assert_drawn(img)
        g = img.astype(float).mean(axis=2)
        ink = g < 250
        step = np.abs(np.diff(g, axis=1))[ink[:, 1:] & ink[:, :-1]]
        # Strokes, not a flat grey: a flat tone has no steps at all.  (The old
        # threshold map drew this tube jagged and blotchy, 5.5 % of steps above
        # 100; the pack's own minified levels, as drawn now, 1.5 %, 17 % above 50.)
        assert (step > 50).mean() > 0.08, "no strokes"
