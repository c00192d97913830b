"""Previewer frame times on this machine's OpenGL (llvmpipe on CPU-only boxes).

Prints one JSON object per line.  Every shaded case is timed against a plain
per-vertex Lambert baseline (no lines) of the same mesh in the same run and
the same 1024x768, 4x multisampled framebuffer, the cases taking turns frame
by frame; a frame is timed up to the pixels being read back, so the GPU (or
llvmpipe) work is really done.  Silhouette extraction alone (the per-frame
CPU walk of the edge table) is timed separately.

    python benchmarks/bench_render.py [--frames N] [--quick]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

WIDTH, HEIGHT = 1024, 768


CASES = {
    # name: (mode, silhouettes, force trilinear, texture coordinates)
    "lambert": ("lambert", False, False, "screen"),
    "sketch+silhouettes": ("sketch", True, False, "screen"),
    "toon+silhouettes": ("toon", True, False, "screen"),
    # The same sketch frame with the level-0 shortcut off (see Scene._tam_filter).
    "sketch+silhouettes+forced-trilinear": ("sketch", True, True, "screen"),
    # Lapped surface coordinates: two patch layers, trilinear + 16x anisotropic.
    "sketch-surface+silhouettes": ("sketch", True, False, "surface"),
}


def time_cases(scene, frames: int) -> dict[str, float]:
    """Median milliseconds per frame of every case, the model turning.

    The cases take turns frame by frame, so that a busy machine slows all of
    them alike and the ratios to the baseline stay fair.
    """
    import moderngl

    def setup(name: str) -> None:
        mode, silhouettes, trilinear, uv = CASES[name]
        scene.mode, scene.silhouettes, scene.uv = mode, silhouettes, uv
        scene.__dict__.pop("_tam_filter", None)
        if trilinear:
            scene._tam_filter = lambda s: (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)

    for name in CASES:
        setup(name)
        scene.render()  # compile shaders, upload, warm caches
    yaw0, pitch = scene.rotation
    times: dict[str, list[float]] = {name: [] for name in CASES}
    for i in range(frames):
        for name in CASES:
            setup(name)
            scene.rotation = (yaw0 + 7.0 * i, pitch)
            t0 = time.perf_counter()
            scene.render()  # ends with a framebuffer read: the frame is finished
            times[name].append(time.perf_counter() - t0)
    setup("lambert")
    scene.rotation = (yaw0, pitch)
    return {name: 1000.0 * statistics.median(v) for name, v in times.items()}


def bench_mesh(scene, label: str, mesh, frames: int) -> list[dict]:
    data = scene.set_mesh(mesh)
    ms = time_cases(scene, frames)
    baseline = ms.pop("lambert")
    rows = []
    for name, value in ms.items():
        rows.append({"case": f"{name}/{label}", "faces": data.n_faces,
                     "width": WIDTH, "height": HEIGHT, "ms_per_frame": round(value, 2),
                     "baseline_ms_per_frame": round(baseline, 2),
                     "ratio": round(value / baseline, 2), "fps": round(1000.0 / value, 1)})
    # Silhouette extraction alone: the brute-force walk plus gathering end points.
    et = scene.edges
    times = []
    for i in range(max(frames, 20)):
        a = math.radians(7.0 * i)
        eye = np.array([4.0 * math.sin(a), 1.0, 4.0 * math.cos(a)])
        t0 = time.perf_counter()
        seg = et.segments(et.silhouettes(eye))
        times.append(time.perf_counter() - t0)
    rows.append({"case": f"silhouette-extraction/{label}", "faces": data.n_faces,
                 "edges": et.n_edges, "silhouette_edges": len(seg),
                 "ms_per_frame": round(1000.0 * statistics.median(times), 3),
                 "baseline_ms_per_frame": None})
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=30, help="timed frames per case")
    parser.add_argument("--quick", action="store_true", help="skip the 1M-face mesh")
    args = parser.parse_args()

    from tamgen.render import Scene
    from tamgen.render.context import offscreen_context
    from tamgen.render.models import torus

    ctx = offscreen_context()
    info = {"case": "machine", "renderer": ctx.info.get("GL_RENDERER"),
            "gl_version": ctx.info.get("GL_VERSION"), "samples": None}
    scene = Scene(width=WIDTH, height=HEIGHT)
    info["samples"] = scene._ensure_targets()["samples"]
    print(json.dumps(info), flush=True)
    scene.set_pack("pencil")
    meshes = [("goblet", "goblet"), ("torus-100k", torus(250, 200))]
    if not args.quick:
        meshes.append(("torus-1m", torus(1000, 500)))
    for label, mesh in meshes:
        frames = args.frames if "1m" not in label else max(5, args.frames // 3)
        for row in bench_mesh(scene, label, mesh, frames):
            print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
