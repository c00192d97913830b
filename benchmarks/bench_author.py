"""``tamgen author``: from a parameter change on the page to the new frame drawn.

Prints one JSON object per line.  A warm author server (in this process, as
``tamgen author`` runs it) and headless Chromium (SwiftShader WebGL2) at
1024x768 with the page open on the goblet; each change sets the stroke width
(its number box) to a new value (so every change is a new pack, never one from the
history), and the time runs in the page from the control's change event to
the frame showing the new pack, read back from the GPU (the page's own
``performance.now()``).  In the same run, for the same changes, the
generator's own time (``generate`` inside the server, wall clock and its
thread's CPU time: their ratio says how much the machine's load stretched
everything) is the baseline; the
server's whole share (parsing the controls, generating, the threshold map) and
the page's (receiving, uploading the textures, drawing) are given apart.
Sizes 256 (the target: median <= 0.6 s), 512 and 1024 px show how the cost
grows with the pack (about with its area).

    python benchmarks/bench_author.py [--changes N]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

WIDTH, HEIGHT = 1024, 768

CHANGE = """(async (value) => {
  const key = tamAuthor.shown.key, t0 = performance.now();
  const e = document.querySelector("[data-field='width'] input[type=number]");
  e.value = String(value); e.dispatchEvent(new Event('change'));
  await new Promise(r => { const tick = () => (tamAuthor.shown && tamAuthor.shown.key !== key
      && tamAuthor.drawnKey === tamAuthor.shown.key) ? r() : setTimeout(tick, 1); tick(); });
  const t1 = tamViewer.sync();
  return {ms: t1 - t0, generator_s: tamAuthor.shown.seconds,
          generator_cpu_s: tamAuthor.shown.cpu_seconds,
          server_s: tamAuthor.shown.server_seconds, sizes: tamAuthor.shown.sizes,
          received_ms: tamAuthor.times.received - t0, t1: t1 - t0};
})"""

# The same frame redrawn with the light moved: what drawing alone costs (SwiftShader).
REDRAW = """(async (azimuth) => {
  const frames = tamViewer.frames, t0 = performance.now();
  tamViewer.set({light: [azimuth, 30]});
  await new Promise(r => { const tick = () => tamViewer.frames > frames ? r()
      : setTimeout(tick, 1); tick(); });
  return tamViewer.sync() - t0;
})"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--changes", type=int, default=15, help="changes at 256 px (median)")
    parser.add_argument("--sizes", default="256,512,1024", help="pack sizes, e.g. 256")
    args = parser.parse_args()
    sizes = [int(v) for v in args.sizes.split(",")]

    from headless_chromium import Browser, find_chromium

    from tamgen.author.server import start_in_thread
    from tamgen.author.session import Session

    if find_chromium() is None:
        raise SystemExit("no chromium; apt-get install chromium")
    cases = [(size, max(3, args.changes * 256 * 256 // (size * size))) for size in sizes]
    width = 1.6
    for size, changes in cases:
        session = Session(None)
        start = {"controls": {"preset": "pencil", "seed": 0, "values": {"size": size}},
                 "mesh": "model-goblet"}
        server = start_in_thread(session, start=start)
        t_cold = time.perf_counter()
        try:
            with Browser(WIDTH, HEIGHT, gpu_compositing=True) as browser:
                page = browser.new_page()
                page.goto(server.url)
                page.wait_for("window.tamAuthor && tamAuthor.ready && tamAuthor.figures",
                              timeout=300)
                cold = time.perf_counter() - t_cold
                canvas = page.evaluate("[tamViewer.state && document.getElementById('view')"
                                       ".width, document.getElementById('view').height]")
                runs = []
                for _ in range(changes + 1):
                    width = round(width + 0.1, 1) if width < 4.0 else 1.0
                    runs.append(page.evaluate(f"{CHANGE}({width})", timeout=300))
                    time.sleep(0.3)  # figures and the tone strip settle between changes
                redraws = [page.evaluate(f"{REDRAW}({30 + 2 * i})") for i in range(8)]
                errors = page.console_errors()
                if errors:
                    raise SystemExit(f"console errors: {errors}")
        finally:
            server.shutdown()
            server.server_close()
            session.close()
        runs = runs[1:]  # the first change also compiles the page's remaining programs
        ms = [r["ms"] for r in runs]
        gen = [1000 * r["generator_s"] for r in runs]
        served = [1000 * r["server_s"] for r in runs]
        print(json.dumps({
            "bench": "author_change_to_frame", "mesh": "goblet", "size_px": size,
            "changes": len(runs), "median_ms": round(statistics.median(ms), 1),
            "p90_ms": round(sorted(ms)[int(0.9 * (len(ms) - 1))], 1),
            "generator_median_ms": round(statistics.median(gen), 1),
            "generator_cpu_median_ms": round(statistics.median(
                1000 * r["generator_cpu_s"] for r in runs), 1),
            "server_median_ms": round(statistics.median(served), 1),
            "page_share_median_ms": round(statistics.median(m - v for m, v in zip(ms, served)),
                                          1),
            "redraw_only_median_ms": round(statistics.median(redraws), 1),
            "received_to_drawn_median_ms": round(statistics.median(
                r["ms"] - r["received_ms"] for r in runs), 1),
            "runs_ms": [round(m, 1) for m in ms], "target_ms": 600 if size == 256 else None,
            "canvas": canvas, "window": f"{WIDTH}x{HEIGHT}", "cold_page_s": round(cold, 2),
            "browser": "headless chromium, SwiftShader WebGL2",
            "loadavg_1min": round(os.getloadavg()[0], 2), "cpus": os.cpu_count()}), flush=True)


if __name__ == "__main__":
    main()
