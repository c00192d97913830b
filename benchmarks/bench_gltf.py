"""``tamgen export PACK --format gltf``: the whole command, cold and warm, and the asset's size.

Prints one JSON object per line per model: the mesh's faces, the triangles and
vertices the asset holds (surface mode refines long edges), its bytes (the
pack's part is the same for every mesh, so the rest shows how the size grows
with faces), and the seconds the user waits for the command: cold (an empty
cache: the surface map, the threshold map and the compiled kernels computed
afresh) and warm (all three read from the cache).  The baseline, in the same
run, is ``tamgen export pencil --format packed-rgb`` (the pack alone).

    python benchmarks/bench_gltf.py [--models goblet,spring]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TAMGEN = Path(sys.executable).with_name("tamgen")


def timed(args: list[str], cache: Path) -> float:
    env = dict(os.environ, XDG_CACHE_HOME=str(cache))
    start = time.perf_counter()
    subprocess.run([str(TAMGEN), *args, "-q"], check=True, env=env)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--models", default="goblet,spring,fractal")
    args = parser.parse_args()
    sys.path.insert(0, str(ROOT))
    from tamgen.render.gltf import read_glb

    tmp = Path(tempfile.mkdtemp(prefix="bench-gltf-"))
    cases = [("packed-rgb (baseline)", ["export", "pencil", "-f", "packed-rgb"], "rgb")]
    cases += [(m, ["export", "pencil", "-f", "gltf", "--mesh", m], f"{m}.glb")
              for m in args.models.split(",")]
    for name, command, out in cases:
        cold_cache = tmp / f"cache-{out}"
        cold = timed([*command, "-o", str(tmp / f"cold-{out}")], cold_cache)
        warm = timed([*command, "-o", str(tmp / f"warm-{out}")], cold_cache)
        row = {"bench": "gltf_export", "case": name, "cold_s": round(cold, 2),
               "warm_s": round(warm, 2), "pack": "pencil",
               "loadavg_1min": round(os.getloadavg()[0], 2)}
        if out.endswith(".glb"):
            data = (tmp / f"warm-{out}").read_bytes()
            doc, _ = read_glb(data)
            ext = doc["extensions"]["TAMGEN_hatching"]
            # The pack's bytes: its level images, and per level and tone interval the
            # threshold map's stroke-number image and its two span tables.
            images = [i for row_ in ext["pack"]["images"] for i in row_]
            spans = []
            for level in ext["pack"]["thresholds"] or []:
                for interval in level:
                    images.append(interval["index"])
                    spans += [interval["start"], interval["end"]]
            views = [doc["images"][i]["bufferView"] for i in images] + spans
            pack_bytes = sum(doc["bufferViews"][v]["byteLength"] for v in views)
            mesh = ext["mesh"]
            row.update({"faces": mesh["source_faces"], "triangles": mesh["faces"],
                        "vertices": mesh["vertices"], "bytes": len(data),
                        "pack_bytes": pack_bytes, "mesh_bytes": len(data) - pack_bytes,
                        "mesh_bytes_per_triangle": round((len(data) - pack_bytes)
                                                         / mesh["faces"], 1)})
        print(json.dumps(row), flush=True)
    shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
