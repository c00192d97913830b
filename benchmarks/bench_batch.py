"""Time `tamgen batch` and `tamgen bake --size`; prints one JSON object per line.

* ``batch``: N default pencil packs (256 px) with ``--jobs 1`` and ``--jobs 2``;
  the baseline is the same N packs generated one after another in this
  process with :func:`tamgen.generate` and written (no pool, no index), so the
  rows show the pool's start-up cost and what a second core buys.  N grows to
  show how the cost grows with the number of packs.  The first ``jobs2`` row
  also pays for starting the fork server (it imports the generator once per
  process, as every ``tamgen batch`` run does).
* ``bake``: the bundled pencil pack (256 px) baked at other sizes, in both
  modes, against generating a pack of that size from scratch (the baseline),
  with the worst tone error of each result.

Run: ``.venv/bin/python benchmarks/bench_batch.py [--quick]``
"""

from __future__ import annotations

import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import tamgen
from tamgen.baking import bake
from tamgen.batch import run_batch
from tamgen.batch_spec import read_spec

PACK = {"size": 256}


def emit(**row) -> None:
    print(json.dumps(row), flush=True)


def worst(pack, targets) -> float:
    return round(max(abs(v - targets[t]) for t, row in enumerate(pack.measured())
                     for v in row), 4)


def bench_batch(counts) -> None:
    tamgen.generate("pencil", seed=0, overrides=PACK)  # warm: kernels loaded or compiled
    for n in counts:
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            for seed in range(n):
                pack = tamgen.generate("pencil", seed=seed, overrides=PACK)
                tamgen.write_pack(pack, Path(tmp) / f"plain{seed}")
            baseline = time.perf_counter() - start
            row = {"case": "batch", "packs": n, "pack": PACK,
                   "baseline_seconds": round(baseline, 3),
                   "baseline": "the same packs generated and written one after another, "
                               "in process (no index)"}
            spec = Path(tmp) / "spec.json"
            spec.write_text(json.dumps({"packs": [{"name": "p{seed}",
                                                   "seed": {"from": 0, "to": n - 1},
                                                   "set": PACK}]}))
            jobs = read_spec(spec)
            for n_jobs in (1, 2):
                start = time.perf_counter()
                result = run_batch(jobs, Path(tmp) / f"out{n_jobs}", n_jobs=n_jobs)
                row[f"jobs{n_jobs}_seconds"] = round(time.perf_counter() - start, 3)
                assert not result.failed, result.failed
        emit(**row)


def bench_bake(sizes) -> None:
    source = tamgen.load_pack(tamgen.bundled_pack_path("pencil"))
    for size in sizes:
        row = {"case": "bake", "source": "bundled pencil, 256 px", "size": size}
        for mode in ("scale", "keep-width"):
            start = time.perf_counter()
            baked = bake(source, size=size, mode=mode)
            row[f"{mode}_seconds"] = round(time.perf_counter() - start, 3)
            row[f"{mode}_worst_tone_error"] = worst(baked, source.targets)
            row[f"{mode}_strokes"] = len(baked.strokes)
        start = time.perf_counter()
        fresh = tamgen.generate("pencil", seed=1, overrides={"size": size})
        row["baseline_seconds"] = round(time.perf_counter() - start, 3)
        row["baseline"] = f"tamgen generate --size {size} from scratch"
        row["baseline_strokes"] = len(fresh.strokes)
        row["source_strokes"] = len(source.strokes)
        emit(**row)


def main() -> None:
    quick = "--quick" in sys.argv
    emit(case="machine", cpus=os.cpu_count(), python=platform.python_version(),
         numpy=np.__version__, load_average=[round(v, 2) for v in os.getloadavg()])
    bench_batch((2, 4) if quick else (2, 4, 8))
    bench_bake((128, 512) if quick else (32, 128, 512, 1024))


if __name__ == "__main__":
    main()
