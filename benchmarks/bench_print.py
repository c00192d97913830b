"""Print-sized output (issue 24): SVG memory as the frame grows, --scale, --plotter's tone.

Prints one JSON object per line:

* ``machine``: renderer, CPUs and the load average when the run starts (the
  machine is shared: figures taken under load are slower);
* ``svg-memory``: ``tamgen render goblet --size NxN -o x.svg`` at 2048, 4096
  and 8192 px a side, each in a fresh process: peak resident memory, wall and
  CPU seconds, the file's size and path count; beside it the PNG of the same
  frame (the baseline, same run).  The target: 8192^2 under 2 GB, and memory
  growing no faster than the file;
* ``scale``: the goblet at ``--size 1024x768`` drawn at ``--scale`` 1, 2 and
  4: its darkness over the frame and over the model, the outline's width in pixels (lines alone,
  white ink) and the command's wall seconds, cold (the pack re-baked at the
  larger size) and warm (read back from the cache).  The target: within 0.03
  of the 1x darkness, the outline S times as wide;
* ``plotter``: pencil, ink and a pack drawn with a user's stroke image (an 8 px
  lens brush, wider than the 2 px pen: ``generate --stroke``) on the goblet,
  screen and surface coordinates: the PNG's darkness over the model against
  the filled SVG's and the plotter SVG's, rasterised (target: within 0.05).

    python benchmarks/bench_print.py [--sizes 2048,4096,8192] [--skip-memory]
                                     [--only memory,scale,plotter]
"""

from __future__ import annotations

import argparse
import io
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
TAMGEN = [sys.executable, "-m", "tamgen.cli"]


def load() -> list[float]:
    return [round(v, 2) for v in os.getloadavg()]


def measured_run(args: list[str], cache: Path | None = None) -> dict:
    """Run ``tamgen ARGS`` in a fresh process: wall and CPU seconds, peak memory (MB).

    With ``cache``, the process caches there (XDG_CACHE_HOME) instead of the user's cache.
    """
    env = dict(os.environ)
    if cache is not None:
        env["XDG_CACHE_HOME"] = str(cache)
    t0 = time.perf_counter()
    proc = subprocess.Popen(TAMGEN + args, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env=env)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    err = proc.stderr.read().decode()
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode:
        raise SystemExit(f"tamgen {' '.join(args)} failed: {err}")
    return {"wall_s": round(wall, 1), "cpu_s": round(usage.ru_utime + usage.ru_stime, 1),
            "peak_mb": round(usage.ru_maxrss / 1024), "stderr": err.strip()}


def bench_memory(sizes: list[int], tmp: Path) -> None:
    for n in sizes:
        svg = tmp / f"g{n}.svg"
        png = tmp / f"g{n}.png"
        s = measured_run(["render", "goblet", "--size", f"{n}x{n}", "-o", str(svg), "--force"])
        p = measured_run(["render", "goblet", "--size", f"{n}x{n}", "-o", str(png), "--force",
                          "-q"])
        paths = s["stderr"].split("(")[-1].split(" paths")[0] if "paths" in s["stderr"] else ""
        print(json.dumps({
            "case": "svg-memory", "size": f"{n}x{n}", "svg_peak_mb": s["peak_mb"],
            "svg_wall_s": s["wall_s"], "svg_cpu_s": s["cpu_s"],
            "svg_mb": round(svg.stat().st_size / 1e6, 1), "paths": paths,
            "png_peak_mb": p["peak_mb"], "png_wall_s": p["wall_s"], "png_cpu_s": p["cpu_s"],
            "target_peak_mb": 2000 if n == 8192 else None, "load": load()}), flush=True)
        svg.unlink()
        png.unlink()


def grey(path: Path) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(path).convert("L"), dtype=np.float64) / 255.0


def outline_width(image: np.ndarray) -> float:
    from skimage.morphology import skeletonize

    lines = image < 0.5
    return float(lines.sum() / max(skeletonize(lines).sum(), 1))


def filled(mask: np.ndarray) -> np.ndarray:
    """Each row's span from its first to its last marked pixel (the goblet: convex rows)."""
    out = np.zeros_like(mask)
    for y in np.flatnonzero(mask.any(axis=1)):
        xs = np.flatnonzero(mask[y])
        out[y, xs[0]:xs[-1] + 1] = True
    return out


def bench_scale(tmp: Path) -> None:
    base = ["render", "goblet", "--size", "1024x768", "--force", "-q"]
    ref_dark = ref_width = ref_model = ref_model_dark = None
    for s in (1, 2, 4):
        extra = [] if s == 1 else ["--scale", str(s)]
        cache = tmp / f"cache-{s}"  # cold: nothing baked or derived yet
        cold = measured_run(base + extra + ["-o", str(tmp / "s.png")], cache)
        warm = measured_run(base + extra + ["-o", str(tmp / "s.png")], cache)
        lines = measured_run(base + extra + ["--ink", "white", "-o", str(tmp / "l.png")], cache)
        img = grey(tmp / "s.png")
        dark = 1.0 - float(img.mean())
        width = outline_width(grey(tmp / "l.png"))
        # Over the model alone (the 1x frame's filled silhouette), the S x frame
        # averaged back onto the 1x pixels: what the eye compares.
        small = img.reshape(768, s, 1024, s).mean(axis=(1, 3))
        if s == 1:
            ref_model = filled(img < 0.999)
        model_dark = 1.0 - float(small[ref_model].mean())
        if s == 1:
            ref_dark, ref_width, ref_model_dark = dark, width, model_dark
        print(json.dumps({
            "case": "scale", "scale": s, "frame": f"{img.shape[1]}x{img.shape[0]}",
            "darkness": round(dark, 4), "darkness_vs_1x": round(dark - ref_dark, 4),
            "model_darkness": round(model_dark, 4),
            "model_darkness_vs_1x": round(model_dark - ref_model_dark, 4),
            "outline_px": round(width, 2), "outline_vs_1x": round(width / ref_width, 2),
            "cold_wall_s": cold["wall_s"], "warm_wall_s": warm["wall_s"],
            "warm_cpu_s": warm["cpu_s"], "lines_run_peak_mb": lines["peak_mb"],
            "load": load()}), flush=True)


def bench_plotter(tmp: Path) -> None:
    import resvg_py
    from PIL import Image
    from tamgen.render import Scene
    from tamgen.render.svg import render_svg
    from tamgen.render.svg.frame_buffers import read_frame_buffers

    def raster(svg: str, w: int, h: int) -> np.ndarray:
        png = resvg_py.svg_to_bytes(svg_string=svg, width=w, height=h, background="#ffffff",
                                    dpi=96)
        return np.asarray(Image.open(io.BytesIO(bytes(png))).convert("L"), float) / 255

    from bench_svg import lens_brush_pack  # benchmarks/ is the script's folder

    packs = {"pencil": "pencil", "ink": "ink", "lens-brush": lens_brush_pack(tmp)}
    for label, pack in packs.items():
        for uv in ("screen", "surface"):
            with Scene(1024, 768) as scene:
                scene.set_mesh("goblet")
                scene.set_pack(pack)
                scene.uv = uv
                png = scene.render().mean(axis=2) / 255
                model = np.isfinite(read_frame_buffers(scene).tone)
                fill = render_svg(scene)
                plot = render_svg(scene, plotter=True)
            d_png = 1 - png[model].mean()
            d_fill = 1 - raster(fill.svg, 1024, 768)[model].mean()
            d_plot = 1 - raster(plot.svg, 1024, 768)[model].mean()
            print(json.dumps({
                "case": "plotter", "pack": label, "uv": uv, "png_darkness": round(d_png, 3),
                "svg_darkness": round(d_fill, 3), "plotter_darkness": round(d_plot, 3),
                "plotter_vs_png": round(d_plot - d_png, 3),
                "svg_paths": fill.stats["hatching_paths"],
                "plotter_paths": plot.stats["hatching_paths"], "target": 0.05,
                "load": load()}), flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="2048,4096,8192",
                        help="SVG frame sizes to measure memory at")
    parser.add_argument("--skip-memory", action="store_true")
    parser.add_argument("--only", default="memory,scale,plotter",
                        help="the cases to run, comma-separated")
    args = parser.parse_args()
    only = set(args.only.split(","))

    from tamgen.render.gl.context import offscreen_context

    ctx = offscreen_context()
    print(json.dumps({"case": "machine", "renderer": ctx.info.get("GL_RENDERER"),
                      "cpus": os.cpu_count(), "load": load(),
                      "self_peak_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
                                            / 1024)}), flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        if "memory" in only and not args.skip_memory:
            bench_memory([int(v) for v in args.sizes.split(",")], Path(tmp))
        if "scale" in only:
            bench_scale(Path(tmp))
        if "plotter" in only:
            bench_plotter(Path(tmp))


if __name__ == "__main__":
    main()
