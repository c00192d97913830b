"""Surface coordinates: preprocessing cost, cache reuse, and swimming in motion.

Prints one JSON object per line.

* ``kernels``: the one-time cost, per process, of importing numba and loading
  the surface preprocessing's compiled kernels from their cache (compiling
  them first when the cache is empty), timed before any preprocessing.
* ``preprocess/<mesh>``: direction field + lapped patches (``surface_map``
  with the cache off; wall and CPU time, the CPU time being what a loaded
  machine does not stretch) on tori of 10k, 100k and 1M triangles, against the
  baseline of preparing the same mesh for drawing (centring, normals, the
  silhouette edge table) in the same run; ``cache_reuse_s`` is the same call
  answered from the on-disk cache (a private XDG_CACHE_HOME), against the
  baseline of hashing the mesh's arrays for its key.  ``us_per_face`` and
  ``per_face_growth`` (against the previous, 10x smaller mesh) show how the
  cost grows: 1.0 is linear.  Every row carries the 1-minute load average.
* ``render/torus-1m`` (``--render``): the whole ``tamgen render MESH`` command a
  user waits for, on a million-face torus read from a PLY file, cold and warm,
  with ``--uv surface`` against ``--uv screen`` (the baseline) in the same run:
  wall and CPU time (the child process's, llvmpipe's threads included), the
  warm surface render over the warm screen one, and the surface cache entry's
  bytes per face.  Warm runs alternate, the fastest of each kept.
* ``swimming/<mesh>``: frames t and t+1 of the model turning 2 degrees; every
  pixel of frame t+1 is reprojected into frame t with the known motion (its
  depth, unprojected with frame t+1's camera, projected with frame t's) and
  compared with what frame t shows there.  Hatching glued to the surface
  matches (only the light's change of tone remains); screen-space hatching
  does not (the shower door).  Mean absolute difference in 0..1.

    python benchmarks/bench_surface.py [--quick] [--preprocess-only] [--render]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

SIZES = {"torus-10k": (100, 50), "torus-100k": (250, 200), "torus-1m": (1000, 500)}


def _load() -> float:
    return round(os.getloadavg()[0], 2)


def bench_preprocess(label: str, n_major: int, n_minor: int) -> dict:
    from tamgen.render.lines.edges import build_edge_table
    from tamgen.render.mesh.meshes import resolve_mesh
    from tamgen.render.mesh.shapes import torus
    from tamgen.render.surface.mapping import surface_map

    from tamgen import cache

    mesh = torus(n_major, n_minor)
    t0 = time.perf_counter()
    data = resolve_mesh(mesh)
    build_edge_table(data.positions, data.faces)
    baseline = time.perf_counter() - t0
    t0, c0 = time.perf_counter(), time.process_time()
    smap = surface_map(data, use_cache=False)
    compute, compute_cpu = time.perf_counter() - t0, time.process_time() - c0
    surface_map(data)  # writes the cache entry
    t0 = time.perf_counter()
    again = surface_map(data)
    reuse = time.perf_counter() - t0
    assert again.from_cache
    t0 = time.perf_counter()
    cache.cache_key("surface", "bench", {"positions": data.positions, "faces": data.faces,
                                         "normals": data.normals}, {})
    hashing = time.perf_counter() - t0
    return {"case": f"preprocess/{label}", "faces": data.n_faces,
            "refined_faces": int(len(smap.mesh.faces)),
            "patches": smap.n_patches, "preprocess_s": round(compute, 3),
            "preprocess_cpu_s": round(compute_cpu, 3),
            "cache_reuse_s": round(reuse, 3), "baseline_prepare_mesh_s": round(baseline, 3),
            "ratio": round(compute / baseline, 2),
            "baseline_hash_mesh_s": round(hashing, 3),
            "reuse_over_hash": round(reuse / max(hashing, 1e-9), 2),
            "us_per_face": round(1e6 * compute / data.n_faces, 2), "load_avg_1min": _load()}


def _command(args: list[str], env: dict[str, str]) -> tuple[float, float]:
    """(wall s, CPU s) of one ``tamgen`` command in its own process."""
    import resource

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    tamgen = str(Path(sys.executable).with_name("tamgen"))   # the installed command
    done = subprocess.run([tamgen, *args], env=env, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"tamgen {' '.join(args)} failed: {done.stderr.strip()[-500:]}")
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def bench_render_command(n_major: int = 1000, n_minor: int = 500, warm_runs: int = 2) -> dict:
    """``tamgen render torus.ply --uv surface`` cold and warm against ``--uv screen``."""
    from tamgen.render.mesh.shapes import torus

    folder = Path(tempfile.mkdtemp(prefix="tamgen-bench-render-"))
    mesh = folder / "torus.ply"
    torus(n_major, n_minor).export(mesh)
    env = dict(os.environ, XDG_CACHE_HOME=str(folder / "cache"))
    row: dict = {"case": f"render/torus-{2 * n_major * n_minor // 1000}k",
                 "faces": 2 * n_major * n_minor, "load_avg_1min_start": _load()}

    def run(uv: str) -> tuple[float, float]:
        return _command(["render", str(mesh), "--uv", uv, "-q", "--force", "-o",
                         str(folder / f"{uv}.png")], env)

    for uv in ("screen", "surface"):  # cold: the first of each (the mesh's caches too)
        wall, cpu = run(uv)
        row[f"cold_{uv}_s"], row[f"cold_{uv}_cpu_s"] = round(wall, 2), round(cpu, 2)
    warm: dict[str, list[tuple[float, float]]] = {"screen": [], "surface": []}
    for _ in range(warm_runs):
        for uv in ("screen", "surface"):
            warm[uv].append(run(uv))
    for uv, runs in warm.items():
        wall, cpu = min(runs)
        row[f"warm_{uv}_s"], row[f"warm_{uv}_cpu_s"] = round(wall, 2), round(cpu, 2)
    row["warm_surface_over_screen"] = round(row["warm_surface_s"] / row["warm_screen_s"], 2)
    row["warm_surface_over_screen_cpu"] = round(
        row["warm_surface_cpu_s"] / row["warm_screen_cpu_s"], 2)
    entries = [p for p in (folder / "cache").rglob("*") if p.is_file() and "surface" in p.name]
    if entries:
        size = max(p.stat().st_size for p in entries)
        row["surface_entry_mb"] = round(size / 1e6, 1)
        row["surface_entry_bytes_per_face"] = round(size / row["faces"], 1)
    row["load_avg_1min_end"] = _load()
    return row


def bench_kernels() -> dict:
    """Import numba and the surface kernels (compiled or read from their cache)."""
    t0 = time.perf_counter()
    import numba  # noqa: F401

    numba_s = time.perf_counter() - t0
    t0 = time.perf_counter()

    cold = time.perf_counter() - t0
    # A second process finds them compiled in the cache, as every run after the first does.
    probe = ("import time; t = time.perf_counter(); import tamgen.render.surface.kernels; "
             "print(time.perf_counter() - t)")
    warm = float(subprocess.run([sys.executable, "-c", probe], check=True, capture_output=True,
                                text=True).stdout)
    return {"case": "kernels", "import_numba_s": round(numba_s, 3),
            "compile_kernels_first_run_s": round(cold, 3),
            "load_kernels_from_cache_s": round(warm, 3), "load_avg_1min": _load()}


def _frame(scene, yaw: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(grey image 0..1, window depth 0..1, inverse of proj @ mv) for the model at ``yaw``."""
    from tamgen.render import camera

    scene.rotation = (yaw, scene.rotation[1])
    targets = scene.draw()
    scene.ctx.copy_framebuffer(targets["resolve"], targets["fbo"])
    h, w = scene.height, scene.width
    img = np.frombuffer(targets["resolve"].read(components=3), np.uint8).reshape(h, w, 3)
    depth = np.frombuffer(targets["depth"].read(alignment=4), np.float32).reshape(h, w)
    mv, proj, _, _ = camera.view_setup(w, h, *scene.rotation, float(scene.zoom))
    return img[..., 0].astype(float) / 255.0, depth, proj @ mv


def swimming(scene, step_deg: float = 2.0) -> float:
    """Mean |frame t+1 - frame t reprojected| over pixels the model covers in both."""
    yaw = scene.rotation[0]
    img0, depth0, m0 = _frame(scene, yaw)
    img1, depth1, m1 = _frame(scene, yaw + step_deg)
    scene.rotation = (yaw, scene.rotation[1])
    h, w = img1.shape
    ys, xs = np.nonzero(depth1 < 1.0)
    ndc = np.stack([(xs + 0.5) / w * 2 - 1, (ys + 0.5) / h * 2 - 1,
                    depth1[ys, xs] * 2 - 1, np.ones(len(xs))])
    model = np.linalg.inv(m1) @ ndc
    clip0 = m0 @ (model / model[3])
    p0 = clip0[:3] / clip0[3]
    x0 = (p0[0] + 1) / 2 * w - 0.5
    y0 = (p0[1] + 1) / 2 * h - 0.5
    inside = (x0 >= 0) & (x0 < w - 1) & (y0 >= 0) & (y0 < h - 1)
    xi, yi = np.round(x0[inside]).astype(int), np.round(y0[inside]).astype(int)
    # Visible in frame t too (not hidden behind another part of the model).
    visible = np.abs(depth0[yi, xi] * 2 - 1 - p0[2][inside]) < 2e-3
    fx, fy = x0[inside][visible], y0[inside][visible]
    x_lo, y_lo = np.floor(fx).astype(int), np.floor(fy).astype(int)
    ax, ay = fx - x_lo, fy - y_lo
    sample = (img0[y_lo, x_lo] * (1 - ax) * (1 - ay) + img0[y_lo, x_lo + 1] * ax * (1 - ay)
              + img0[y_lo + 1, x_lo] * (1 - ax) * ay + img0[y_lo + 1, x_lo + 1] * ax * ay)
    target = img1[ys[inside][visible], xs[inside][visible]]
    return float(np.mean(np.abs(sample - target)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="skip the 1M-face mesh")
    parser.add_argument("--preprocess-only", action="store_true",
                        help="skip the swimming measurement (no GL context)")
    parser.add_argument("--render", action="store_true",
                        help="only the whole tamgen render command on a 1M-face mesh")
    args = parser.parse_args()
    if args.render:
        print(json.dumps({"case": "machine", "cpus": os.cpu_count(),
                          "load_avg_1min": _load()}), flush=True)
        print(json.dumps(bench_render_command()), flush=True)
        return
    os.environ["XDG_CACHE_HOME"] = tempfile.mkdtemp(prefix="tamgen-bench-cache-")

    kernels = bench_kernels()  # first: nothing has imported numba yet
    print(json.dumps({"case": "machine", "cpus": os.cpu_count(),
                      "load_avg_1min": _load()}), flush=True)
    print(json.dumps(kernels), flush=True)
    previous = None
    for label, (a, b) in SIZES.items():
        if args.quick and label == "torus-1m":
            continue
        row = bench_preprocess(label, a, b)
        if previous is not None:
            row["per_face_growth"] = round(row["us_per_face"] / previous["us_per_face"], 2)
        previous = row
        print(json.dumps(row), flush=True)
    if args.preprocess_only:
        return

    from tamgen.render import Scene
    from tamgen.render.gl.context import offscreen_context

    ctx = offscreen_context()
    print(json.dumps({"case": "renderer", "renderer": ctx.info.get("GL_RENDERER")}), flush=True)
    # Single-sampled, so the depth buffer reads back as one value per pixel.
    scene = Scene(width=512, height=384, samples=0)
    scene.set_pack("pencil")
    scene.silhouettes = False
    for model in ("spring", "cc-cube"):
        scene.set_mesh(model)
        scene.rotation, scene.light = (20.0, 15.0), (35.0, 30.0)
        row = {"case": f"swimming/{model}", "step_deg": 2.0}
        for uv in ("screen", "surface"):
            scene.uv = uv
            row[f"mismatch_{uv}"] = round(swimming(scene), 4)
        scene.uv = "screen"
        scene.mode = "lambert"  # the baseline: shading alone, no hatching
        row["mismatch_lambert_baseline"] = round(swimming(scene), 4)
        row["load_avg_1min"] = _load()
        scene.mode = "sketch"
        print(json.dumps(row), flush=True)
    scene.release()


if __name__ == "__main__":
    main()
