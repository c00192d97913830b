"""Time the generator; prints one JSON object per line.

* ``machine``: CPUs, versions and the load average when the run starts (the
  machine is shared: figures taken under load are slower than the targets assume);
* ``default``: the default pencil pack (6 tones, 256 px down to 8 px, K = 128),
  best of three, against the target of 0.5 s; ``baseline`` is the same pack with
  one candidate per step (random placement: the cost of drawing alone), same run;
* ``size``: one fresh process per finest size, 128 ... 2048 px at K = 128: the
  cold start (import and loading the compiled kernels), ``generate()``, writing
  the pack, ``load_pack`` + ``inspect_pack``, the peak resident memory, and the
  growth of time and memory from the size before; each against its target
  (256 px <= 0.5 s, 1024 px <= 3 s, 2048 px <= 10 s and <= 600 MB, inspect of
  2048 px <= 3 s).  At 2048 px the same pack with K = 1 is the baseline;
* ``candidates``: how time grows with K (256 px);
* ``preset``: the quality every preset reaches (read from its PNGs, as
  ``tamgen inspect`` does) over three seeds.

Wall-clock and CPU seconds are both given: on a loaded machine the process
waits for a core, and CPU time shows the work itself.

Run: ``.venv/bin/python benchmarks/bench_generate.py [--quick]``
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import time

import numpy as np

import tamgen
from tamgen.quality import inspect_pack

TARGETS = {256: 0.5, 1024: 3.0, 2048: 10.0}
MEMORY_TARGET_MB = {2048: 600}
INSPECT_TARGET = {2048: 3.0}


def emit(**row) -> None:
    print(json.dumps(row), flush=True)


def load() -> list[float]:
    return [round(v, 2) for v in os.getloadavg()]


def timed(overrides: dict, repeat: int = 1, preset: str = "pencil", seed: int = 1):
    best_wall = best_cpu = float("inf")
    pack = None
    for _ in range(repeat):
        wall, cpu = time.perf_counter(), time.process_time()
        pack = tamgen.generate(preset, seed=seed, overrides=overrides)
        best_wall = min(best_wall, time.perf_counter() - wall)
        best_cpu = min(best_cpu, time.process_time() - cpu)
    return best_wall, best_cpu, pack


def quality(report: dict) -> dict:
    return {"evenness": round(report["evenness"]["mean"], 4),
            "worst_tone_error": round(report["tone"]["max_error"], 4),
            "worst_seam_ratio": round(report["seams"]["max"], 3),
            "nesting_violations": report["nesting_tones"]["total"],
            "rebake_identical": report["nesting_levels"]["ok"], "ok": report["ok"]}


# One size in a fresh process: what a user's `tamgen generate` and `inspect` pay.
_CHILD = r"""
import json, resource, sys, tempfile, time
wall, cpu = time.perf_counter(), time.process_time()
import tamgen, tamgen.generator, tamgen.kernels
start = {"wall": time.perf_counter() - wall, "cpu": time.process_time() - cpu}
size, k = int(sys.argv[1]), int(sys.argv[2])
wall, cpu = time.perf_counter(), time.process_time()
pack = tamgen.generate("pencil", seed=1, overrides={"size": size, "candidates": k})
gen = {"wall": time.perf_counter() - wall, "cpu": time.process_time() - cpu}
with tempfile.TemporaryDirectory() as tmp:
    wall = time.perf_counter()
    tamgen.write_pack(pack, tmp + "/pack")
    write = time.perf_counter() - wall
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    del pack
    wall, cpu = time.perf_counter(), time.process_time()
    loaded = tamgen.load_pack(tmp + "/pack")
    report = tamgen.inspect_pack(loaded)
    inspect = {"wall": time.perf_counter() - wall, "cpu": time.process_time() - cpu}
print(json.dumps({"start": start, "generate": gen, "write": write, "inspect": inspect,
                  "peak_mb": peak, "strokes": len(loaded.strokes), "report": report}))
"""


def run_size(size: int, k: int = 128) -> dict:
    env = dict(os.environ)
    out = subprocess.run([sys.executable, "-c", _CHILD, str(size), str(k)], check=True,
                         capture_output=True, text=True, env=env).stdout
    return json.loads(out.strip().splitlines()[-1])


def size_cases(sizes: tuple[int, ...]) -> None:
    prev = None
    for size in sizes:
        before = load()
        r = run_size(size)
        gen_s, mem = r["generate"]["wall"], r["peak_mb"]
        row = dict(case="size", size=size, candidates=128, strokes=r["strokes"],
                   start_seconds=round(r["start"]["wall"], 3),
                   seconds=round(gen_s, 3), cpu_seconds=round(r["generate"]["cpu"], 3),
                   target_seconds=TARGETS.get(size),
                   write_seconds=round(r["write"], 3),
                   inspect_seconds=round(r["inspect"]["wall"], 3),
                   inspect_cpu_seconds=round(r["inspect"]["cpu"], 3),
                   inspect_target_seconds=INSPECT_TARGET.get(size),
                   peak_mb=round(mem, 1), peak_target_mb=MEMORY_TARGET_MB.get(size),
                   time_ratio_to_previous=None if prev is None else round(gen_s / prev[0], 2),
                   cpu_ratio_to_previous=None if prev is None
                   else round(r["generate"]["cpu"] / prev[1], 2),
                   memory_ratio_to_previous=None if prev is None else round(mem / prev[2], 2),
                   **quality(r["report"]), load_before=before, load_after=load())
        emit(**row)
        prev = (gen_s, r["generate"]["cpu"], mem)


def main() -> None:
    quick = "--quick" in sys.argv
    emit(case="machine", cpus=os.cpu_count(), python=platform.python_version(),
         numpy=np.__version__, processor=platform.machine(), load_average=load(),
         note="shared machine: wall seconds include waiting for a core; see cpu_seconds")

    # Warm the kernels (a first run may compile them) before timing in this process.
    tamgen.generate("pencil", seed=1, overrides={"size": 32, "min_size": 8})
    wall, cpu, pack = timed({}, repeat=1 if quick else 3)
    base_wall, base_cpu, base_pack = timed({"candidates": 1}, repeat=1 if quick else 3)
    emit(case="default", preset="pencil", tones=pack.n_tones, size=pack.sizes[0],
         min_size=pack.sizes[-1], candidates=pack.manifest["params"]["candidates"],
         strokes=len(pack.strokes), seconds=round(wall, 3), cpu_seconds=round(cpu, 3),
         target_seconds=TARGETS[256], **quality(inspect_pack(pack)),
         baseline_seconds=round(base_wall, 3), baseline_cpu_seconds=round(base_cpu, 3),
         baseline="same pack, 1 candidate per step (random placement)",
         baseline_strokes=len(base_pack.strokes), load_after=load())

    size_cases((128, 256, 512) if quick else (128, 256, 512, 1024, 2048))
    if not quick:
        r = run_size(2048, k=1)
        emit(case="baseline", size=2048, candidates=1,
             baseline="2048 px with 1 candidate per step (random placement): drawing alone",
             strokes=r["strokes"], seconds=round(r["generate"]["wall"], 3),
             cpu_seconds=round(r["generate"]["cpu"], 3), peak_mb=round(r["peak_mb"], 1),
             load_after=load())

    prev = None
    for k in (1, 32, 64, 128, 256, 512):
        wall, cpu, p = timed({"candidates": k})
        emit(case="candidates", size=256, candidates=k, strokes=len(p.strokes),
             seconds=round(wall, 3), cpu_seconds=round(cpu, 3),
             ms_per_stroke=round(1000 * wall / len(p.strokes), 3),
             cpu_ratio_to_previous=None if prev is None else round(cpu / prev, 2),
             **quality(inspect_pack(p)))
        prev = cpu

    for preset in ("pencil", "ink", "crosshatch"):
        rows = []
        for seed in (1, 2, 3):
            wall, cpu, p = timed({}, preset=preset, seed=seed)
            rows.append((wall, inspect_pack(p)))
        emit(case="preset", preset=preset, size=256, seeds=[1, 2, 3],
             seconds=[round(r[0], 3) for r in rows],
             evenness=[round(r[1]["evenness"]["mean"], 4) for r in rows], evenness_goal=0.030,
             worst_tone_error=round(max(r[1]["tone"]["max_error"] for r in rows), 4),
             tolerance=0.02,
             worst_seam_ratio=round(max(r[1]["seams"]["max"] for r in rows), 3),
             seam_limit=2.0,
             nesting_violations=sum(r[1]["nesting_tones"]["total"] for r in rows),
             all_ok=all(r[1]["ok"] for r in rows))


if __name__ == "__main__":
    main()
