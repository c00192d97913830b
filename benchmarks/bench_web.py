"""First frame of ``tamgen export --format web`` in headless Chromium (SwiftShader), and its size.

Prints one JSON object per line.  Each case is a cold start: a fresh
Chromium with a fresh profile opens the page from ``file://`` at 1024x768;
the time is the page's own ``performance.now()`` (milliseconds since
navigation began) when the first frame's pixels are read back, so the GPU
work is done.  The baseline, in the same run and taking turns with the
cases, is a blank WebGL2 page that creates its context, clears and reads
one pixel: the cost of WebGL2 itself on SwiftShader.  The cases are the
default export (pencil + goblet, 2.9k triangles), the goblet in surface
mode (``--uv surface``: lapped coordinates, the page opens with them) and the same pack on
bigger meshes (fractal 9k, a 100k-triangle torus), so the cost of data size
shows; the page size is reported too.

    python benchmarks/bench_web.py [--runs N]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

WIDTH, HEIGHT = 1024, 768

BLANK = """<!doctype html><canvas id=c width=1024 height=768></canvas><script>
const gl = document.getElementById('c').getContext('webgl2');
gl.clearColor(1, 1, 1, 1); gl.clear(gl.COLOR_BUFFER_BIT);
gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(4));
window.firstFrameMs = performance.now();
</script>"""


def first_frame(url: str, expression: str) -> float:
    from headless_chromium import Browser

    with Browser(WIDTH, HEIGHT, gpu_compositing=True) as browser:
        page = browser.new_page()
        page.goto(url)
        value = page.wait_for(expression, timeout=120)
        errors = page.console_errors()
        if errors:
            raise SystemExit(f"{url}: {errors}")
        return float(value)


def export(folder: Path, mesh, surface: bool = False) -> Path:
    from tamgen.render.web import export as web

    import tamgen
    from tamgen.bundled import bundled_pack_path

    pack = tamgen.load_pack(bundled_pack_path("pencil"))
    # What `tamgen export pencil --format web [--uv surface]` holds.
    content = web.WebContent(meshes=(mesh,), surface=surface, uv="surface" if surface else "screen")
    folder.parent.mkdir(parents=True, exist_ok=True)
    return web.export_web(pack, folder, content)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=3, help="cold starts per case (median)")
    args = parser.parse_args()

    from headless_chromium import find_chromium
    from tamgen.render.mesh.shapes import torus
    from tamgen.render.web import export as web

    if find_chromium() is None:
        raise SystemExit("no chromium; apt-get install chromium")
    tmp = Path(tempfile.mkdtemp(prefix="bench-web-"))
    (tmp / "blank.html").write_text(BLANK)
    cases = {"blank-webgl2 (baseline)": (tmp / "blank.html", "window.firstFrameMs", None)}
    for name, spec, surface in (("goblet", "goblet", False),
                                ("goblet surface (--uv surface)", "goblet", True),
                                ("fractal", "fractal", False),
                                ("torus-100k", torus(250, 200), False)):
        mesh = web.prepare_mesh(spec)
        folder = export(tmp / name.split()[0] / ("surface" if surface else "screen"), mesh,
                        surface)
        cases[f"page {name}"] = (folder / "index.html", "tamViewer.firstFrameMs",
                                 (folder, mesh.n_faces))
    times: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(args.runs):  # cases take turns, so machine load hits them alike
        for name, (path, expression, _) in cases.items():
            times[name].append(first_frame(path.as_uri() + "?ui=0", expression))
    base = statistics.median(times["blank-webgl2 (baseline)"])
    load = os.getloadavg()[0]
    for name, (_, _, extra) in cases.items():
        ms = statistics.median(times[name])
        row = {"bench": "web_first_frame", "case": name, "first_frame_ms": round(ms, 1),
               "runs_ms": [round(t, 1) for t in times[name]],
               "vs_baseline": round(ms / base, 2), "size": f"{WIDTH}x{HEIGHT}",
               "browser": "headless chromium, SwiftShader WebGL2", "loadavg_1min": round(load, 2)}
        if extra is not None:
            folder, faces = extra
            sizes = web.page_size(folder)
            row.update({"triangles": faces, "page_bytes": sizes["page"],
                        "folder_bytes": sizes["total"], "packs": ["pencil"]})
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
