"""Would cutting border faces along their patch borders make the surface frame cheaper?

In surface mode a face that a patch border crosses is drawn by the program that
fetches the TAM once per layer that can show on it, over the whole face, though
the handover between two layers is a ramp at most ``BORDER_SOFT`` wide
(render/surface/layers.py).  Distances and layer coordinates are affine on a
face, so a face can be cut along the two lines where the layers' distance
margin is ``+-LAYER_MARGIN``: the strip between them drawn with both layers,
the two sides with one each.  This script measures that on the goblet at
1024x768 against the Lambert frame, the cases taking turns frame by frame:

* ``whole``: the previewer's draw (each face once, grouped by layer count);
* ``cut``: two-layer faces cut into strip and sides (three-layer faces whole);
* ``cut-same-layers``: the same triangles, each drawn with its face's layer
  count: what the extra triangles cost without the fetches they save.

at zoom 1 and at zoom 0.1 (a few pixels: the triangles' setup alone).  The
cut triangles are timed only: their corners are not shared with the
neighbouring faces (T-junctions) and their tone comes from interpolated
normals, so their frame is not the previewer's to the last pixel.

    python benchmarks/bench_surface_split.py [--frames N] [--model NAME]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

WIDTH, HEIGHT = 1024, 768


def _clip(poly: list[np.ndarray], values: list[float], keep_above: bool
          ) -> tuple[list[np.ndarray], list[float]]:
    """Sutherland-Hodgman: the part of a convex polygon where ``value >= 0`` (or ``<= 0``)."""
    sign = 1.0 if keep_above else -1.0
    out_p, out_v = [], []
    for i, (p, v) in enumerate(zip(poly, values, strict=True)):
        q, w = poly[(i + 1) % len(poly)], values[(i + 1) % len(poly)]
        if sign * v >= 0.0:
            out_p.append(p)
            out_v.append(v)
        if v * w < 0.0:
            u = v / (v - w)
            out_p.append(p + u * (q - p))
            out_v.append(0.0)
    return out_p, out_v


def _pieces(g: np.ndarray, margin: float) -> tuple[list, list, list]:
    """Barycentric triangles of a face where ``g <= -margin``, ``|g| < margin``, ``g >= margin``."""
    corners = [np.eye(3)[i] for i in range(3)]

    def region(lo: float | None, hi: float | None) -> list:
        poly, values = corners, [float(x) for x in g]
        if lo is not None:
            poly, shifted = _clip(poly, [v - lo for v in values], keep_above=True)
            values = [v + lo for v in shifted]
        if hi is not None and len(poly) >= 3:
            poly, shifted = _clip(poly, [v - hi for v in values], keep_above=False)
            values = [v + hi for v in shifted]
        return [np.stack([poly[0], poly[i], poly[i + 1]]) for i in range(1, len(poly) - 1)]

    return region(None, -margin), region(-margin, margin), region(margin, None)


def cut_draw(same_layers: bool):
    """A SurfaceDraw subclass whose two-layer faces are drawn as strip and sides."""
    from tamgen.render.surface.draw import SurfaceDraw
    from tamgen.render.surface.layers import LAYER_MARGIN

    class CutDraw(SurfaceDraw):
        def triangles(self, distance, layer_order, counts):
            face, bary, order, count = [], [], [], []
            swapped = layer_order[:, [1, 0, 2]]
            for f in range(len(counts)):
                if counts[f] != 2:
                    face.append(f)
                    bary.append(np.eye(3))
                    order.append(layer_order[f])
                    count.append(counts[f])
                    continue
                d = np.take_along_axis(distance[f], layer_order[f][None, :], axis=1)
                near0, strip, near1 = _pieces(d[:, 0] - d[:, 1], LAYER_MARGIN)
                for tris, layers, n in ((near0, layer_order[f], 1), (strip, layer_order[f], 2),
                                        (near1, swapped[f], 1)):
                    for tri in tris:
                        face.append(f)
                        bary.append(tri)
                        order.append(layers)
                        count.append(2 if same_layers else n)
            return (np.array(face), np.stack(bary), np.stack(order), np.array(count))

    return CutDraw


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=30, help="timed frames per case")
    parser.add_argument("--model", default="goblet")
    args = parser.parse_args()

    from tamgen.render import Scene

    scene = Scene(width=WIDTH, height=HEIGHT)
    print(json.dumps({"case": "machine", "renderer": scene.ctx.info.get("GL_RENDERER"),
                      "load": [round(v, 2) for v in os.getloadavg()]}), flush=True)
    scene.set_pack("pencil")
    scene.set_mesh(args.model)
    scene.uv, scene.tone, scene.silhouettes = "surface", "threshold", False
    scene.mode = "sketch"
    scene.render()
    whole = scene.sketch._surface
    assert whole is not None
    draws = {"whole": whole}
    for name, same in (("cut", False), ("cut-same-layers", True)):
        draws[name] = cut_draw(same)(scene.ctx, whole.map, whole.corner_normals)
    yaw0, pitch = scene.rotation
    for zoom in (1.0, 0.1):
        scene.zoom = zoom
        names = ["lambert", *draws]
        wall: dict[str, list[float]] = {n: [] for n in names}
        cpu: dict[str, list[float]] = {n: [] for n in names}
        for i in range(-1, args.frames):     # frame -1 warms every case up
            for name in names:
                scene.mode = "lambert" if name == "lambert" else "sketch"
                if name != "lambert":
                    scene.sketch._surface = draws[name]
                scene.rotation = (yaw0 + 7.0 * i, pitch)
                t0, c0 = time.perf_counter(), time.process_time()
                scene.render()
                if i >= 0:
                    wall[name].append(time.perf_counter() - t0)
                    cpu[name].append(time.process_time() - c0)
        base, base_cpu = statistics.median(wall["lambert"]), statistics.median(cpu["lambert"])
        for name, draw in draws.items():
            ms, cpu_ms = statistics.median(wall[name]), statistics.median(cpu[name])
            print(json.dumps({
                "case": f"surface-{name}/{args.model}", "zoom": zoom,
                "triangles": sum(n for _, _, n in draw.groups) // 3,
                "vertices": draw.n_vertices,
                "triangles_by_layers": {k: n // 3 for k, _, n in draw.groups},
                "ms_per_frame": round(1000.0 * ms, 2),
                "baseline_ms_per_frame": round(1000.0 * base, 2),
                "baseline": "lambert, same scene and run", "ratio": round(ms / base, 3),
                "cpu_ratio": round(cpu_ms / base_cpu, 3),
                "load": [round(v, 2) for v in os.getloadavg()]}), flush=True)
    scene.sketch._surface = whole
    for draw in draws.values():
        if draw is not whole:
            draw.release()


if __name__ == "__main__":
    main()
