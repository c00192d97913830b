"""tamgen author's page in a real browser: headless Chromium over CDP, WebGL2 on SwiftShader.

A control changed on the page makes a new pack, redraws the model and the
tone plot; uploads are used; undo brings back the earlier pack byte for byte
(read back from the page's own textures); Save and every export format
write what the command line would.  Skipped only where no Chromium exists.
"""

from __future__ import annotations

import hashlib
import json
import shlex
import time
from pathlib import Path

import numpy as np
import pytest
from headless_chromium import Browser, find_chromium, pages_programs

import tamgen
from tamgen.author.server import start_in_thread
from tamgen.author.session import Session
from tamgen.cli import main

pytestmark = pytest.mark.skipif(find_chromium() is None,
                                reason="no chromium executable (apt-get install chromium)")

W, H = 1280, 800
START = {"controls": {"preset": "pencil", "seed": 0, "values": {}}, "mesh": "model-goblet"}


@pytest.fixture(scope="module")
def browser():
    with Browser(W, H) as b:
        yield b


@pytest.fixture(scope="module")
def out(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("author-out")


@pytest.fixture(scope="module")
def server(out):
    session = Session(out)
    # Warm, as `tamgen author` is before it prints the address: the kernels loaded and
    # the first pack made.
    session.make(session.request(START["controls"]))
    srv = start_in_thread(session, start=START)
    yield srv
    srv.shutdown()
    srv.server_close()
    session.close()


def open_page(browser, server):
    page = browser.new_page()
    page.goto(server.url)
    page.wait_for("window.tamAuthor && ((tamAuthor.ready && tamAuthor.figures) || "
                  "tamAuthor.error)", timeout=300)
    assert page.evaluate("tamAuthor.error") is None
    settle(page)
    return page


def settle(page) -> np.ndarray:
    page.wait_for("new Promise(r => requestAnimationFrame(() => requestAnimationFrame("
                  "() => r(true))))")
    return page.screenshot()


def shown(page) -> dict:
    return page.evaluate("tamAuthor.shown")


def wait_drawn(page, old_key: str | None = None, timeout: float = 120) -> dict:
    """Wait until a pack other than ``old_key`` is drawn and its figures are in."""
    page.wait_for(f"""tamAuthor.shown && tamAuthor.shown.key !== {json.dumps(old_key)}
                      && tamAuthor.drawnKey === tamAuthor.shown.key && tamAuthor.figures
                      && tamAuthor.figures.key === tamAuthor.shown.key""", timeout=timeout)
    return shown(page)


def set_control(page, element_id: str, value) -> None:
    page.evaluate(f"""(() => {{ const e = document.getElementById({json.dumps(element_id)});
        e.value = {json.dumps(str(value))};
        e.dispatchEvent(new Event('input')); e.dispatchEvent(new Event('change')); }})()""")


def set_number(page, field: str, index: int, value) -> None:
    page.evaluate(f"""(() => {{
        const e = document.querySelectorAll("[data-field='{field}'] input[type=number]")[{index}];
        e.value = {json.dumps(str(value))}; e.dispatchEvent(new Event('change')); }})()""")


def upload(page, selector: str, path: Path) -> None:
    root = page.call("DOM.getDocument")["root"]["nodeId"]
    node = page.call("DOM.querySelector", {"nodeId": root, "selector": selector})["nodeId"]
    page.call("DOM.setFileInputFiles", {"nodeId": node, "files": [str(path)]})


def model_area(img: np.ndarray) -> np.ndarray:
    """The stage between the two panels."""
    return img[:, 300:W - 340]


def changed(a: np.ndarray, b: np.ndarray) -> float:
    return float((np.abs(model_area(a).astype(int) - model_area(b).astype(int)).max(axis=2)
                  > 64).mean())


def texture_digests(page, textures: int, levels: int) -> list[str]:
    """SHA-256 of every level of pack slot 0 as the page's GPU holds it (numpy row order)."""
    return page.evaluate(f"""Promise.all([...Array({textures * levels}).keys()].map(i =>
        tamViewer.readLevel(0, Math.floor(i / {levels}), i % {levels})
          .then(a => crypto.subtle.digest('SHA-256', new Uint8Array(a)))
          .then(h => [...new Uint8Array(h)].map(x => x.toString(16).padStart(2, '0')).join(''))
    ))""", timeout=120)


def cli_pack(command: str, folder: Path) -> tamgen.Pack:
    args = shlex.split(command)
    with pytest.raises(SystemExit) as done:
        main([*args[1:-2], "-o", str(folder), "-q"])
    assert done.value.code == 0
    return tamgen.load_pack(folder)


def digests_of(pack: tamgen.Pack) -> list[str]:
    from tamgen.export.packed_rgb import n_images, pack_level

    return [hashlib.sha256(np.ascontiguousarray(pack_level(pack, k, m)).tobytes()).hexdigest()
            for k in range(n_images(pack.n_tones)) for m in range(pack.n_levels)]


def network_refusals_only(errors: list[str]) -> list[str]:
    """Console errors other than the browser noting a refused request (4xx)."""
    return [e for e in errors if "the server responded with a status of 4" not in e]


# ----------------------------------------------------------------- live


def test_a_slider_change_makes_a_new_pack_and_redraws_model_and_plot(browser, server):
    page = open_page(browser, server)
    first = shown(page)
    before = page.screenshot()
    plot_before = page.evaluate("document.getElementById('plot').toDataURL()")
    set_control(page, "c-width", 3.5)
    after_head = wait_drawn(page, first["key"])
    assert "--set width=3.5" in after_head["command"]
    after = settle(page)
    assert changed(before, after) > 0.02
    # The tone plot follows: it shows the new pack's figures.
    plotted = page.evaluate("tamAuthor.plotted")
    figures = page.evaluate("tamAuthor.figures")
    assert plotted["measured"] == figures["measured"]
    assert page.evaluate("document.getElementById('plot').toDataURL()") != plot_before
    # A darker darkest target moves the targets the plot draws, and the measured tones.
    set_number(page, "tone_range", 1, 0.6)
    head = wait_drawn(page, after_head["key"])
    plotted = page.evaluate("tamAuthor.plotted")
    assert plotted["targets"][-1] == pytest.approx(0.6)
    assert abs(plotted["measured"][-1][0] - 0.6) < 0.02
    assert head["levels"][-1][0] == pytest.approx(plotted["measured"][-1][0])
    rows = page.evaluate("document.querySelectorAll('#figures tr').length")
    assert rows == 1 + head["tones"]
    assert page.console_errors() == []


def test_a_bad_value_shows_the_command_lines_message_and_keeps_the_pack(browser, server):
    page = open_page(browser, server)
    key = shown(page)["key"]
    set_number(page, "width", 0, 40)
    page.wait_for("tamAuthor.error")
    assert page.evaluate("tamAuthor.error") == "width: 40.0 px is out of range; use 0.1 to 32 px"
    assert page.evaluate("document.querySelector(\"[data-field='width'] .field-error\")"
                         ".textContent").startswith("width: 40.0 px")
    assert shown(page)["key"] == key
    assert network_refusals_only(page.console_errors()) == []


def test_a_level_off_its_tone_is_warned_about(browser, server):
    page = open_page(browser, server)
    key = shown(page)["key"]
    # Letting a level run past its target puts the coarse levels, where one stroke
    # is a large share of the tile, off their tones.
    set_number(page, "overshoot", 0, 0.05)
    wait_drawn(page, key)
    warnings = page.evaluate("[...document.querySelectorAll('#warnings li')]"
                             ".map(li => li.textContent)")
    assert warnings and warnings[0].startswith("tone 0 at 8 px is 0.13"), warnings
    assert page.evaluate("document.querySelectorAll('#figures td.off').length") > 0
    assert page.console_errors() == []


def test_undo_restores_the_earlier_pack_byte_for_byte(browser, server, tmp_path):
    page = open_page(browser, server)
    first = shown(page)
    textures, levels = (first["tones"] + 2) // 3, len(first["sizes"])
    original = texture_digests(page, textures, levels)
    set_control(page, "c-grain", 0.9)
    second = wait_drawn(page, first["key"])
    assert texture_digests(page, textures, levels) != original
    # (.then: the promise's value is the whole pack, which the browser would serialise)
    page.evaluate("tamAuthor.undo().then(() => true)")
    back = wait_drawn(page, second["key"])
    assert back["key"] == first["key"]
    assert texture_digests(page, textures, levels) == original
    # ... and they are the very pack the copied command line makes.
    assert digests_of(cli_pack(first["command"], tmp_path / "cli")) == original
    page.evaluate("tamAuthor.redo().then(() => true)")
    assert wait_drawn(page, first["key"])["key"] == second["key"]
    assert page.console_errors() == []


def test_two_packs_side_by_side(browser, server):
    page = open_page(browser, server)
    first = shown(page)
    set_control(page, "c-candidates", 8)
    wait_drawn(page, first["key"])
    n = page.evaluate("tamAuthor.history.length")
    page.evaluate(f"tamAuthor.compare({n - 2})")
    page.wait_for("tamViewer.drawn.compare === 1")
    img = model_area(settle(page))
    half = img.shape[1] // 2
    left, right = img[:, :half], img[:, half:2 * half]
    assert (left.mean(axis=2) < 128).mean() > 0.02 and (right.mean(axis=2) < 128).mean() > 0.02
    assert (np.abs(left.astype(int) - right.astype(int)).max(axis=2) > 64).mean() > 0.02
    assert "candidates=8" not in page.evaluate("document.getElementById('label-right')"
                                                ".textContent")
    page.evaluate("tamAuthor.compare(null)")
    page.wait_for("tamViewer.drawn.compare === null")
    assert page.console_errors() == []


# ----------------------------------------------------------------- uploads


def stroke_png(path: Path, width: int = 600, height: int = 30) -> Path:
    from PIL import Image

    yy, xx = np.mgrid[0:height, 0:width]
    ink = np.abs(yy - height / 2) < height * (0.15 + 0.3 * np.sin(np.pi * xx / width))
    Image.fromarray(np.where(ink, 20, 255).astype(np.uint8)).save(path)
    return path


def test_an_uploaded_stroke_image_and_mesh_are_used(browser, server, tmp_path):
    import trimesh

    page = open_page(browser, server)
    first = shown(page)
    before = page.screenshot()
    upload(page, "#stroke-file", stroke_png(tmp_path / "pen.png"))
    head = wait_drawn(page, first["key"])
    assert "--stroke pen.png" in head["command"]
    assert 'stroke_image = "pen.png"' in head["batch"]
    expected = tamgen.params.width_from_stroke_image(str(tmp_path / "pen.png"), [0.3, 1.0], 256)
    assert head["width"] == pytest.approx(expected)
    assert changed(before, settle(page)) > 0.02
    # The copied command line, run beside the image, makes this very pack.
    cli = cli_pack(head["command"].replace("pen.png", str(tmp_path / "pen.png")),
                   tmp_path / "cli")
    textures, levels = (head["tones"] + 2) // 3, len(head["sizes"])
    assert texture_digests(page, textures, levels) == digests_of(cli)

    torus = trimesh.creation.torus(major_radius=1.0, minor_radius=0.35)
    torus.export(tmp_path / "ring.obj")
    with_goblet = settle(page)
    upload(page, "#mesh-file", tmp_path / "ring.obj")
    page.wait_for("tamAuthor.meshId && tamAuthor.meshId.startsWith('upload-')")
    page.wait_for("tamViewer.drawn && tamViewer.frames > 0")
    time.sleep(0.5)
    ring = settle(page)
    assert changed(with_goblet, ring) > 0.05
    assert "ring.obj" in page.evaluate("document.getElementById('author-model').selectedOptions[0]"
                                       ".textContent")
    assert page.console_errors() == []


def test_oversized_and_corrupt_uploads_are_one_message(browser, server, tmp_path):
    page = open_page(browser, server)
    key = shown(page)["key"]
    big = tmp_path / "huge.png"
    big.write_bytes(b"\x89PNG\r\n\x1a\n" + b"\0" * (17 << 20))
    upload(page, "#stroke-file", big)
    page.wait_for("tamAuthor.error")
    assert "limit is 16 MB" in page.evaluate("document.getElementById('error').textContent")
    bad = tmp_path / "broken.glb"
    bad.write_bytes(b"glTF\x02\x00\x00\x00garbage")
    upload(page, "#mesh-file", bad)
    page.wait_for("tamAuthor.error && tamAuthor.error.indexOf('broken.glb') >= 0")
    text = page.evaluate("document.getElementById('error').textContent")
    assert text.startswith("cannot read mesh 'broken.glb'") and "\n" not in text
    # The server goes on: the next change is generated and drawn.
    set_control(page, "c-wobble", 1.0)
    wait_drawn(page, key)
    assert page.evaluate("tamAuthor.error") is None
    assert network_refusals_only(page.console_errors()) == []


# ----------------------------------------------------------------- out


def test_save_writes_a_pack_inspect_passes_and_export_writes_every_format(browser, server, out):
    from tamgen.export import FORMATS as CORE_FORMATS
    from tamgen.export import IMAGE_FORMATS, SCENE_FORMATS, read_packed_rgb

    FORMATS = [*CORE_FORMATS, *SCENE_FORMATS]

    page = open_page(browser, server)
    set_control(page, "c-size", 128)
    head = wait_drawn(page, None)
    page.wait_for("tamAuthor.shown.sizes[0] === 128")
    head = wait_drawn(page, None)
    set_control(page, "save-name", "saved")
    reply = page.evaluate("tamAuthor.save()", timeout=120)
    assert reply["ok"], reply
    with pytest.raises(SystemExit) as done:
        main(["inspect", str(out / "saved"), "-q"])
    assert done.value.code == 0
    saved = tamgen.load_pack(out / "saved")
    assert saved.sizes[0] == 128
    for fmt in FORMATS:
        reply = page.evaluate(f"tamAuthor.exportAs('{fmt}')", timeout=300)
        assert reply is not None, page.evaluate("tamAuthor.messages")
        path = Path(reply["path"])
        assert path.exists(), fmt
        if fmt == "packed-rgb":
            images = read_packed_rgb(path)
            assert all(np.array_equal(a, b) for ca, cb in zip(images, saved.images)
                       for a, b in zip(ca, cb))
    assert {p.name for p in out.iterdir()} >= {f"saved-{f}" + (".zip" if f == "zip" else "")
                                               for f in FORMATS}
    assert set(IMAGE_FORMATS) <= set(FORMATS)
    assert head["command"].startswith("tamgen generate --preset pencil --seed 0 --size 128")
    assert page.console_errors() == []


# ----------------------------------------------------------------- surface UVs


def test_surface_uvs_draw_what_the_previewer_draws(server):
    """Sketch on the surface (lapped patches along the goblet's curvature), threshold
    and blend tone: the page's frame against ``tamgen render --uv surface``'s, drawn
    with the page's programs (headless_chromium.pages_programs)."""
    from tamgen.render import Scene

    left, right = 290, 330  # the two panels: the canvas is 640 x 480
    with Browser(left + 640 + right, 480) as b:
        page = open_page(b, server)
        head = shown(page)
        assert page.evaluate("tamAuthor.setUV('surface')", timeout=600) == "surface"
        pack = cli_pack(head["command"], Path(server.session._private) / "surface-ref")
        for tone in ("threshold", "blend"):
            page.evaluate(f"tamViewer.set({{tone: '{tone}'}})")
            page.wait_for(f"tamViewer.drawn.tone === '{tone}'")
            shot = settle(page)[:, left:left + 640]
            scene = Scene(width=640, height=480)
            scene.interactive = True  # the page's auto quality: a viewer a person turns
            scene.set_mesh("goblet")
            scene.set_pack(pack)
            scene.mode, scene.uv, scene.tone = "sketch", "surface", tone
            scene.light, scene.rotation = (30.0, 30.0), (0.0, 15.0)
            with pages_programs():
                ref = scene.render()
            scene.release()
            diff = np.abs(shot.astype(int) - ref.astype(int)).max(axis=2)
            assert diff.mean() < 0.5, (tone, diff.mean())
            assert (diff > 32).mean() < 0.003, (tone, (diff > 32).mean())
        assert page.console_errors() == []


def test_a_large_pack_shows_progress_and_the_next_change_cancels_it(browser, server):
    page = open_page(browser, server)
    key = shown(page)["key"]
    set_control(page, "c-size", 2048)
    # The bar appears and fills while the server generates.
    page.wait_for("document.getElementById('bar').className === 'shown' && "
                  "parseFloat(document.getElementById('bar-fill').style.width) > 0", timeout=120)
    assert page.evaluate("document.getElementById('status').textContent").startswith(
        "generating")
    assert server.session.progress()["running"]
    set_control(page, "c-size", 64)
    head = wait_drawn(page, key, timeout=300)
    assert head["sizes"][0] == 64
    assert not server.session.progress()["running"]  # the 2048 px pack was dropped, not finished
    assert all(m.pack.sizes[0] != 2048 for m in server.session._packs.values())
    assert page.console_errors() == []


def tube_obj(path: Path, n: int = 24, m: int = 12) -> Path:
    """An open tube with texture coordinates (u around, v along)."""
    lines = []
    for j in range(m + 1):
        for i in range(n + 1):
            a = 2 * np.pi * i / n
            lines.append(f"v {np.cos(a):.5f} {-1 + 2 * j / m:.5f} {np.sin(a):.5f}")
    lines += [f"vt {i / n:.5f} {j / m:.5f}" for j in range(m + 1) for i in range(n + 1)]
    for j in range(m):
        for i in range(n):
            a = j * (n + 1) + i + 1
            b, c, d = a + 1, a + n + 1, a + n + 2
            lines += [f"f {a}/{a} {c}/{c} {b}/{b}", f"f {b}/{b} {c}/{c} {d}/{d}"]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_mesh_uvs_of_an_uploaded_model(browser, server, tmp_path):
    page = open_page(browser, server)
    upload(page, "#mesh-file", tube_obj(tmp_path / "tube.obj"))
    page.wait_for("tamAuthor.meshId && tamAuthor.meshId.startsWith('upload-') && "
                  "!document.querySelector('input[name=uv][value=mesh]').disabled", timeout=120)
    time.sleep(0.5)
    screen = settle(page)
    frames = page.evaluate("tamViewer.frames")
    page.evaluate("tamAuthor.setUV('mesh')")
    assert page.evaluate("tamViewer.state.meshUV") is True
    page.wait_for(f"tamViewer.frames > {frames}")
    mesh = settle(page)
    # The tile now follows the tube's own coordinates: the hatching changes.
    assert changed(screen, mesh) > 0.02
    assert (model_area(mesh).mean(axis=2) < 128).mean() > 0.01
    assert page.console_errors() == []
