"""Previewer frame times on this machine's OpenGL (llvmpipe on CPU-only boxes).

Prints one JSON object per line.  Every shaded case is timed against a plain
per-vertex Lambert baseline (no lines) of the same mesh in the same run and
the same 1024x768, 4x multisampled framebuffer, the cases taking turns frame
by frame; a frame is timed up to the pixels being read back, so the GPU (or
llvmpipe) work is really done.  Silhouette extraction alone (the per-frame
CPU walk of the edge table: the culled compiled walk against numpy's brute
force, and the once-per-mesh cluster build) is timed separately, and so is mesh preparation
(topology, orientation and normal splitting) against the edge-table build.
The line pass alone (chaining, the GPU depth probe, cleaning, GL packing) is
timed compiled against the same runs computed through numpy (``line-pass``).

Each frame is timed twice: wall clock (``ms_per_frame``) and the process's
CPU time (``cpu_ms_per_frame``, llvmpipe's threads included), whose ratio
stays meaningful when other work shares the cores.

"forced-trilinear" cases set the minification filter to LINEAR_MIPMAP_LINEAR
whatever the scene would choose (the level-0 shortcut of SketchMaterial.tam_filter
off); "minified" cases draw strokes at 0.7 of their size, so GL really blends
two of the pack's levels at every pixel.

Deriving the threshold map (``tamgen.threshold``) of 256, 512 and 1024 px
packs is timed too, against one pass over every texel of the same pack
(``Pack.measured``) as the baseline.

    python benchmarks/bench_render.py [--frames N] [--quick]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

WIDTH, HEIGHT = 1024, 768


CASES = {
    # name: (mode, silhouettes, force trilinear, sketch tone, stroke scale, texture coords)
    "lambert": ("lambert", False, False, None, 1.0, "screen"),
    "threshold+silhouettes": ("sketch", True, False, "threshold", 1.0, "screen"),
    "blend+silhouettes": ("sketch", True, False, "blend", 1.0, "screen"),
    "toon+silhouettes": ("toon", True, False, None, 1.0, "screen"),
    # The same sketch frames with the level-0 shortcut off (see Scene._tam_filter).
    "threshold+silhouettes+forced-trilinear": ("sketch", True, True, "threshold", 1.0, "screen"),
    "blend+silhouettes+forced-trilinear": ("sketch", True, True, "blend", 1.0, "screen"),
    # The shading alone, without the line pass (its cost is the same in every mode).
    "lambert+silhouettes": ("lambert", True, False, None, 1.0, "screen"),
    "threshold+forced-trilinear": ("sketch", False, True, "threshold", 1.0, "screen"),
    "blend+forced-trilinear": ("sketch", False, True, "blend", 1.0, "screen"),
    # Strokes at 0.7 of their size: trilinear really blends two levels everywhere.
    "threshold+silhouettes+minified": ("sketch", True, False, "threshold", 0.7, "screen"),
    "blend+silhouettes+minified": ("sketch", True, False, "blend", 0.7, "screen"),
    # Lapped surface coordinates (each face drawn once, one trilinear fetch per pixel),
    # with the line pass and without it (the surface shading alone).
    "surface-threshold+silhouettes": ("sketch", True, False, "threshold", 1.0, "surface"),
    "surface-blend+silhouettes": ("sketch", True, False, "blend", 1.0, "surface"),
    "surface-threshold": ("sketch", False, False, "threshold", 1.0, "surface"),
    # The surface quality setting (anisotropic filtering, the tone blended between
    # steps) against the default on this renderer (SketchMaterial.surface_quality).
    "surface-threshold+silhouettes+quality": ("sketch", True, False, "threshold", 1.0,
                                              "surface"),
    # Toon lit per pixel (shadow edges follow smooth curves, not the triangles).
    "toon+silhouettes+per-pixel": ("toon", True, False, None, 1.0, "screen"),
}
PER_PIXEL_CASES = {"toon+silhouettes+per-pixel"}
QUALITY_CASES = {"surface-threshold+silhouettes+quality"}


def time_cases(scene, frames: int) -> dict[str, tuple[float, float]]:
    """Median (wall, CPU) milliseconds per frame of every case, the model turning.

    The cases take turns frame by frame, so that a busy machine slows all of
    them alike and the ratios to the baseline stay fair.
    """
    import moderngl

    def setup(name: str) -> None:
        mode, silhouettes, trilinear, tone, stroke_scale, uv = CASES[name]
        scene.mode, scene.silhouettes, scene.stroke_scale = mode, silhouettes, stroke_scale
        scene.uv = uv
        scene.per_pixel = name in PER_PIXEL_CASES
        if tone is not None:
            scene.tone = tone
        sketch = scene.sketch
        sketch.surface_quality = "quality" if name in QUALITY_CASES else "auto"
        sketch.__dict__.pop("tam_filter", None)
        if trilinear:
            # Minification trilinear; magnification as the material picks it.
            sketch.tam_filter = lambda s, w, h: (moderngl.LINEAR_MIPMAP_LINEAR,
                                                 sketch.tam_mag_filter(s, w, h))

    for name in CASES:
        setup(name)
        scene.render()  # compile shaders, upload, warm caches
    yaw0, pitch = scene.rotation
    times: dict[str, list[float]] = {name: [] for name in CASES}
    cpu: dict[str, list[float]] = {name: [] for name in CASES}
    for i in range(frames):
        for name in CASES:
            setup(name)
            scene.rotation = (yaw0 + 7.0 * i, pitch)
            t0, c0 = time.perf_counter(), time.process_time()
            scene.render()  # ends with a framebuffer read: the frame is finished
            times[name].append(time.perf_counter() - t0)
            cpu[name].append(time.process_time() - c0)
    setup("lambert")
    scene.rotation = (yaw0, pitch)
    return {name: (1000.0 * statistics.median(times[name]), 1000.0 * statistics.median(cpu[name]))
            for name in CASES}


def bench_mesh(scene, label: str, mesh, frames: int) -> list[dict]:
    data = scene.set_mesh(mesh)
    ms = time_cases(scene, frames)
    baseline, baseline_cpu = ms.pop("lambert")
    rows = []
    for name, (value, value_cpu) in ms.items():
        rows.append({"case": f"{name}/{label}", "faces": data.n_faces,
                     "width": WIDTH, "height": HEIGHT, "ms_per_frame": round(value, 2),
                     "baseline_ms_per_frame": round(baseline, 2),
                     "ratio": round(value / baseline, 2), "fps": round(1000.0 / value, 1),
                     "cpu_ms_per_frame": round(value_cpu, 2),
                     "baseline_cpu_ms_per_frame": round(baseline_cpu, 2),
                     "cpu_ratio": round(value_cpu / baseline_cpu, 2)})
    rows.append(bench_silhouettes(scene.edges, label, data.n_faces, frames))
    return rows


def bench_silhouettes(et, label: str, n_faces: int, frames: int) -> dict:
    """Silhouette extraction alone: the culled compiled walk against numpy's brute force.

    Both plus gathering the end points, the two taking turns view by view
    (median wall milliseconds); the cluster build (once per mesh) is timed
    apart, on a fresh build.  ``walk`` says which of the two
    ``EdgeTable.silhouettes`` uses for this mesh from the second frame on;
    ``clusters_tested_per_face`` is the median share of clusters the bound
    left undecided.  The brute force grows linearly with faces and pairs; the
    compiled walk with the clusters and cluster pairs (a 64th of the faces) plus
    the faces of the undecided clusters, a share that shrinks as the mesh gets
    finer; the build is linear too (a radix sort and counting sorts).
    """
    from tamgen.render.lines.edges import COMPILED_WALK_FACES
    from tamgen.render.lines.silhouette_kernels import build_clusters

    t0, c0 = time.perf_counter(), time.process_time()
    clusters = build_clusters(et.points, et.edges, et.pair_edge, et.pair_a, et.pair_b,
                              et.face_normals, et.face_offsets)
    build_ms = 1000.0 * (time.perf_counter() - t0)
    build_cpu_ms = 1000.0 * (time.process_time() - c0)
    times: dict[str, list[float]] = {"compiled": [], "numpy": []}
    tested = []
    for i in range(max(frames, 20)):
        a = math.radians(7.0 * i)
        eye = np.array([4.0 * math.sin(a), 1.0, 4.0 * math.cos(a)])
        for name, walk in (("compiled", clusters.silhouettes), ("numpy", et.silhouettes_reference)):
            t0 = time.perf_counter()
            seg = et.segments(walk(eye))
            times[name].append(time.perf_counter() - t0)
        tested.append(float(np.mean(clusters.states(eye) == 0)))
    ms = {name: 1000.0 * statistics.median(v) for name, v in times.items()}
    return {"case": f"silhouette-extraction/{label}", "faces": n_faces,
            "edges": et.n_edges, "silhouette_edges": len(seg),
            "ms_per_frame": round(ms["compiled"], 3),
            "baseline_ms_per_frame": round(ms["numpy"], 3),
            "baseline": "numpy brute force (EdgeTable.silhouettes_reference)",
            "ratio": round(ms["compiled"] / ms["numpy"], 3),
            "walk": "compiled" if n_faces >= COMPILED_WALK_FACES else "numpy",
            "clusters": clusters.n_clusters,
            "clusters_tested_per_face": round(statistics.median(tested), 3),
            "cluster_build_ms": round(build_ms, 1), "cluster_build_cpu_ms": round(build_cpu_ms, 1),
            "load": [round(v, 2) for v in os.getloadavg()]}


def bench_line_pass(scene, label: str, frames: int) -> dict:
    """The per-frame line pass alone, compiled against its numpy statement.

    After a frame is drawn and finished (so no rasterising is waited for), the
    frame's silhouettes are chained, tested against the depth by the GPU probe,
    cleaned and packed for GL: :func:`chains.frame_lines` (the previewer's
    compiled path) against :func:`chains.frame_runs_reference` plus
    :func:`chains.gl_instances` (the same runs through numpy: the baseline).
    Median wall and CPU milliseconds over ``frames`` views.
    """
    from tamgen.render import camera
    from tamgen.render.lines import chains

    et = scene.edges
    scene.mode, scene.silhouettes = "lambert", True
    yaw0, pitch = scene.rotation
    wall: dict[str, list[float]] = {"compiled": [], "numpy": []}
    cpu: dict[str, list[float]] = {"compiled": [], "numpy": []}
    edges = runs = 0
    for i in range(frames):
        scene.rotation = (yaw0 + 7.0 * i, pitch)
        scene.draw()
        scene.ctx.finish()
        mv, proj, eye, _ = camera.view_setup(scene.width, scene.height, *scene.rotation,
                                             float(scene.zoom))
        sets = scene.line_sets(eye)
        probe = scene.depth_probe()
        width = float(scene.line_width)

        def compiled_pass(sets=sets, mv=mv, proj=proj, probe=probe, width=width):
            return chains.frame_lines(et.points, et.edges, sets, mv, proj, probe, width).runs

        def numpy_pass(sets=sets, mv=mv, proj=proj, probe=probe, width=width):
            found = chains.frame_runs_reference(et.points, et.edges, sets, mv, proj, probe, width)
            chains.gl_instances([r for per in found.values() for r in per], scene.height)
            return found

        for name, work in (("compiled", compiled_pass), ("numpy", numpy_pass)):
            t0, c0 = time.perf_counter(), time.process_time()
            found = work()
            wall[name].append(time.perf_counter() - t0)
            cpu[name].append(time.process_time() - c0)
        edges += sum(len(ids) for ids in sets.values())
        runs += sum(len(per) for per in found.values())
    scene.rotation = (yaw0, pitch)
    ms = {name: 1000.0 * statistics.median(v) for name, v in wall.items()}
    cpu_ms = {name: 1000.0 * statistics.median(v) for name, v in cpu.items()}
    return {"case": f"line-pass/{label}", "faces": scene.mesh.n_faces,
            "line_edges": round(edges / frames), "runs": round(runs / frames),
            "ms_per_frame": round(ms["compiled"], 3),
            "cpu_ms_per_frame": round(cpu_ms["compiled"], 3),
            "baseline_ms_per_frame": round(ms["numpy"], 3),
            "baseline_cpu_ms_per_frame": round(cpu_ms["numpy"], 3),
            "baseline": "the same runs through numpy (chains.frame_runs_reference)",
            "ratio": round(ms["compiled"] / ms["numpy"], 3),
            "cpu_ratio": round(cpu_ms["compiled"] / cpu_ms["numpy"], 3)}


def bench_preparation(label: str, mesh, repeats: int) -> dict:
    """Mesh preparation on the CPU, median CPU milliseconds over ``repeats``.

    CPU time (``time.process_time``; the work is single-threaded numpy and
    scipy) rather than wall time, so that other processes on a shared machine
    do not inflate it.

    ``prepare`` reads the trimesh into MeshData (welded topology, orientation,
    smooth normals); ``split`` splits the normals at the default smoothing
    angle (what the scene uploads); ``edge_table`` is the silhouette edge
    table every mesh has always needed: the baseline.  ``trimesh_normals`` is
    the smooth-normal computation ``prepare`` used to delegate to trimesh.
    """
    from tamgen.render.lines.edges import build_edge_table
    from tamgen.render.mesh.meshes import prepare
    from tamgen.render.mesh.normals import DEFAULT_SMOOTH_ANGLE, shading_mesh

    parts: dict[str, list[float]] = {"prepare": [], "split": [], "edge_table": [],
                                     "trimesh_normals": []}
    for _ in range(repeats):
        copy = mesh.copy()
        t0 = time.process_time()
        data = prepare(copy, label)
        t1 = time.process_time()
        split = shading_mesh(data, DEFAULT_SMOOTH_ANGLE)
        t2 = time.process_time()
        build_edge_table(data.positions, data.faces)
        t3 = time.process_time()
        fresh = mesh.copy()
        t4 = time.process_time()
        fresh.vertex_normals  # noqa: B018 (computed on access)
        t5 = time.process_time()
        for key, dt in zip(parts, (t1 - t0, t2 - t1, t3 - t2, t5 - t4), strict=True):
            parts[key].append(dt)
    ms = {key: round(1000.0 * statistics.median(v), 1) for key, v in parts.items()}
    return {"case": f"mesh-preparation/{label}", "faces": data.n_faces,
            "vertices": len(data.positions), "split_vertices": len(split.positions),
            "prepare_cpu_ms": ms["prepare"], "split_cpu_ms": ms["split"],
            "trimesh_normals_cpu_ms": ms["trimesh_normals"],
            "baseline_cpu_ms": ms["edge_table"],
            "ratio": round((ms["prepare"] + ms["split"]) / max(ms["edge_table"], 1e-3), 2)}
def bench_threshold_derivation(repeats: int = 3) -> list[dict]:
    """Threshold-map derivation of baked 256/512/1024 px packs, against Pack.measured."""
    import tamgen
    from tamgen.bundled import resolve_pack
    from tamgen.threshold import derive_threshold

    rows = []
    for name in ("pencil", "ink"):
        pack = tamgen.load_pack(resolve_pack(name))
        derive_threshold(pack)  # imports scipy once, outside the timing
        for size in (256, 512, 1024):
            sized = pack if size == pack.sizes[0] else tamgen.bake(pack, size=size)
            texels = sum(s * s for s in sized.sizes) * sized.n_tones

            def best(work) -> tuple[float, float]:
                wall, cpu = [], []
                for _ in range(repeats):
                    t0, c0 = time.perf_counter(), time.process_time()
                    work()
                    wall.append(time.perf_counter() - t0)
                    cpu.append(time.process_time() - c0)
                return 1000.0 * min(wall), 1000.0 * min(cpu)

            ms, cpu_ms = best(lambda p=sized: derive_threshold(p))
            base, _ = best(sized.measured)
            rows.append({"case": f"threshold-derivation/{name}-{size}", "size": size,
                         "tones": sized.n_tones, "levels": sized.n_levels, "texels": texels,
                         "ms": round(ms, 1), "cpu_ms": round(cpu_ms, 1),
                         "baseline_ms": round(base, 1),
                         "baseline": "Pack.measured (one pass over every texel)",
                         "ratio": round(ms / base, 2),
                         "ms_per_mtexel": round(ms / (texels / 1e6), 1)})
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=30, help="timed frames per case")
    parser.add_argument("--quick", action="store_true", help="skip the 1M-face mesh")
    args = parser.parse_args()

    from tamgen.render import Scene
    from tamgen.render.gl.context import offscreen_context
    from tamgen.render.mesh.shapes import torus

    ctx = offscreen_context()
    info = {"case": "machine", "renderer": ctx.info.get("GL_RENDERER"),
            "gl_version": ctx.info.get("GL_VERSION"), "samples": None,
            "load": [round(v, 2) for v in os.getloadavg()]}
    scene = Scene(width=WIDTH, height=HEIGHT)
    # Frames a person waits on, one after another: tamgen view's (the auto surface
    # quality is speed on a software rasteriser there; a still image takes quality).
    scene.interactive = True
    info["samples"] = scene._ensure_targets()["samples"]
    print(json.dumps(info), flush=True)
    scene.set_pack("pencil")
    meshes = [("goblet", "goblet"), ("torus-100k", torus(250, 200))]
    if not args.quick:
        meshes.append(("torus-1m", torus(1000, 500)))
    from tamgen.render.mesh.models import load_model

    for label, mesh in meshes:
        trimesh_mesh = load_model(mesh) if isinstance(mesh, str) else mesh
        print(json.dumps(bench_preparation(label, trimesh_mesh, 3 if "1m" in label else 5)),
              flush=True)
        # Every mesh gets at least --frames frames per case (ten 1M-face frames
        # moved the ratios by +-0.15 from run to run), the goblet three times as
        # many: its frames are cheap, and its ratios still moved by +-0.1.
        frames = 3 * args.frames if label == "goblet" else args.frames
        for row in bench_mesh(scene, label, mesh, frames):
            print(json.dumps(row), flush=True)
        print(json.dumps(bench_line_pass(scene, label, frames)), flush=True)
    for row in bench_threshold_derivation():
        print(json.dumps(row), flush=True)
    print(json.dumps({"case": "load", "load": [round(v, 2) for v in os.getloadavg()]}),
          flush=True)


if __name__ == "__main__":
    main()
