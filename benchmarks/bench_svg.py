"""SVG drawing cost against the PNG render of the same frame, and how it grows with the mesh.

Prints one JSON object per line: for each mesh (the goblet, a 100k-face
torus) at 1024x768, the median seconds of the PNG render (the baseline:
the same scene, frame and lines, read back as pixels) and of the SVG drawing
(the frame, the tone pass, clipping the pack's strokes, ordering, writing
the text), with the drawing's path count, file size, line-set edge count and
pen-up travel in the generated and the optimised order; then the pack export
to SVG against the packed-rgb export of the same pack.  The goblet is
drawn once more with surface coordinates (``--uv surface``) against the
surface-mode PNG.  The SVG's stages are
timed once more on their own.  A pack drawn with a user's stroke image (a
tapered, lens-shaped brush, ``generate --stroke``) is drawn and exported too:
its strokes are the image's traced contours (tamgen/vector/brush.py), so its
files are larger; tracing the image, once per pack, is timed against
loading it.

    python benchmarks/bench_svg.py [--repeats N]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

WIDTH, HEIGHT = 1024, 768


def median_seconds(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def bench_mesh(label: str, mesh, repeats: int, uv: str = "screen", pack="pencil") -> dict:
    from tamgen.render import Scene
    from tamgen.render.svg import render_svg

    scene = Scene(WIDTH, HEIGHT)
    scene.set_mesh(mesh)
    scene.set_pack(pack)
    scene.uv = uv
    scene.rotation = (20.0, 15.0)
    scene.render()  # with --uv surface: the surface coordinates, computed or cached
    render_svg(scene)  # warm: shaders, strokes, caches
    png_s = median_seconds(scene.render, repeats)
    drawing = None

    def draw():
        nonlocal drawing
        drawing = render_svg(scene)

    svg_s = median_seconds(draw, repeats)
    plotter = render_svg(scene, plotter=True)
    stats = drawing.stats
    row = {
        "case": f"svg-{label}", "uv": uv, "faces": scene.mesh.n_faces, "size": f"{WIDTH}x{HEIGHT}",
        "png_render_s": round(png_s, 3), "svg_s": round(svg_s, 3),
        "svg_over_png": round(svg_s / png_s, 2), "budget_s": 3.0,
        "line_edges": scene.last_line_count,
        "paths": stats["paths"], "hatching_paths": stats["hatching_paths"],
        "line_paths": stats["line_paths"], "bytes": stats["bytes"],
        "travel_before_mm": stats["travel_before_mm"], "travel_after_mm": stats["travel_after_mm"],
        "plotter_bytes": plotter.stats["bytes"],
        "plotter_travel_before_mm": plotter.stats["travel_before_mm"],
        "plotter_travel_after_mm": plotter.stats["travel_after_mm"],
    }
    scene.release()
    return row


def bench_stages(repeats: int) -> dict:
    """Where the goblet's SVG time goes."""
    from tamgen.render import Scene
    from tamgen.render.svg import drawing
    from tamgen.render.svg.frame_buffers import read_frame_buffers

    scene = Scene(WIDTH, HEIGHT)
    scene.set_mesh("goblet")
    scene.set_pack("pencil")
    scene.rotation = (20.0, 15.0)
    scene.draw()
    frame = read_frame_buffers(scene)
    row = {"case": "svg-goblet-stages",
           "frame_draw_s": median_seconds(scene.draw, repeats),
           "tone_pass_s": median_seconds(lambda: read_frame_buffers(scene), repeats),
           "hatching_s": median_seconds(lambda: drawing._hatching(scene, frame, False), repeats)}
    scene.release()
    return {k: round(v, 3) if isinstance(v, float) else v for k, v in row.items()}


def bench_export(repeats: int, pack="pencil", label: str = "pencil") -> dict:
    from tamgen.export import export_pack

    sizes = {}

    def export(fmt: str):
        with tempfile.TemporaryDirectory() as tmp:
            export_pack(pack, Path(tmp) / "out", fmt)
            sizes[fmt] = sum(f.stat().st_size for f in (Path(tmp) / "out").iterdir())

    rgb = median_seconds(lambda: export("packed-rgb"), repeats)
    svg = median_seconds(lambda: export("svg"), repeats)
    return {"case": f"export-{label}", "packed_rgb_s": round(rgb, 3), "svg_s": round(svg, 3),
            "svg_over_packed_rgb": round(svg / rgb, 2), "svg_bytes": sizes["svg"]}


def lens_brush_pack(folder: Path) -> Path:
    """A 256 px pack drawn with a tapered, lens-shaped brush with a soft edge and grain."""
    import numpy as np
    from PIL import Image

    import tamgen

    x = np.linspace(-1, 1, 480)[None, :]
    y = np.linspace(-1, 1, 48)[:, None]
    half = 0.85 * (1 - x * x) ** 0.8 * (1 - 0.25 * x)
    ink = np.clip((1 - np.abs(y) / np.maximum(half, 1e-6)) * 3, 0, 1) * (0.75 + 0.25 * (1 - x * x))
    ink *= 1 - 0.15 * np.random.default_rng(1).random(ink.shape)
    Image.fromarray(np.rint(255 * (1 - ink)).astype(np.uint8)).save(folder / "brush.png")
    pack = tamgen.generate(preset="pencil", seed=3, overrides={
        "style": "image", "stroke_image": str(folder / "brush.png")})
    return tamgen.write_pack(pack, folder / "lens-brush")


def bench_trace(pack_dir: Path, repeats: int) -> dict:
    """Tracing the pack's stroke image (once per pack) against loading it."""
    import tamgen
    from tamgen.baking import pack_stroke_image
    from tamgen.vector import brush

    pack = tamgen.load_pack(pack_dir)
    load = median_seconds(lambda: pack_stroke_image(pack), repeats)

    def trace():
        brush._CACHE.clear()
        return brush.pack_brush(pack)

    traced = median_seconds(trace, repeats)
    found = trace()
    return {"case": "trace-lens-brush", "image": list(pack_stroke_image(pack).shape),
            "load_s": round(load, 4), "trace_s": round(traced, 4),
            "points_per_stroke": sum(len(b.points) for b in found.bands),
            "bands": len(found.bands)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="timed runs per case")
    args = parser.parse_args()

    from tamgen.render.gl.context import offscreen_context
    from tamgen.render.mesh.shapes import torus

    ctx = offscreen_context()
    print(json.dumps({"case": "machine", "renderer": ctx.info.get("GL_RENDERER"),
                      "cpus": os.cpu_count(),
                      "load_avg_1m": round(os.getloadavg()[0], 2)}), flush=True)
    for label, mesh in (("goblet", "goblet"), ("torus-100k", torus(250, 200))):
        print(json.dumps(bench_mesh(label, mesh, args.repeats)), flush=True)
    # Surface coordinates: the strokes mapped through the lapped patches (the
    # baseline is the surface-mode PNG of the same frame).
    print(json.dumps(bench_mesh("goblet-surface", "goblet", args.repeats, uv="surface")),
          flush=True)
    print(json.dumps(bench_stages(args.repeats)), flush=True)
    print(json.dumps(bench_export(max(1, args.repeats // 2))), flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        brush_pack = lens_brush_pack(Path(tmp))
        print(json.dumps(bench_trace(brush_pack, args.repeats)), flush=True)
        for uv in ("screen", "surface"):
            print(json.dumps(bench_mesh(f"goblet-lens-brush-{uv}", "goblet", args.repeats,
                                        uv=uv, pack=brush_pack)), flush=True)
        print(json.dumps(bench_export(max(1, args.repeats // 2), brush_pack, "lens-brush")),
              flush=True)
    print(json.dumps({"case": "machine-after",
                      "load_avg_1m": round(os.getloadavg()[0], 2)}), flush=True)


if __name__ == "__main__":
    main()
