"""What the ``--force`` safety costs: recording a folder's files and checking them again.

Prints one JSON object per line. For synthetic packs of growing size, it times
in the same run

* ``write_pack`` (the baseline: PNG encoding and writing, record included),
* ``write_record`` alone (listing and hashing every file once), and
* ``not_owned_reason`` (what ``--force`` runs before replacing: hashing again),

and reports the checks as a fraction of the write. Both checks read every byte
once, so they grow linearly with the pack's size on disk, as the write does.

    python benchmarks/bench_ownership.py [--repeat N]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

SIZES = (256, 512, 1024, 2048)
TONES = 6


def synthetic_pack(size: int):
    """Six nested random tones with levels down to 8 px (incompressible-ish, worst case)."""
    from tamgen.pack import Pack

    rng = np.random.default_rng(size)
    images = []
    noise = [rng.random((size >> m, size >> m)) for m in range(int(np.log2(size // 8)) + 1)]
    for t in range(TONES):
        images.append([np.where(n < (t + 1) / (TONES + 1), 40, 255).astype(np.uint8)
                       for n in noise])
    return Pack(images=images)


def timed(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> int:
    from tamgen.ownership import not_owned_reason, write_record
    from tamgen.pack import write_pack

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for size in SIZES:
            pack = synthetic_pack(size)
            out = Path(tmp) / f"p{size}"
            write_s = timed(lambda p=pack, o=out: write_pack(p, o, force=True), args.repeat)
            total = sum(p.stat().st_size for p in out.iterdir())
            record_s = timed(lambda o=out: write_record(o, "pack"), args.repeat)
            check_s = timed(lambda o=out: not_owned_reason(o), args.repeat)
            assert not_owned_reason(out) is None
            print(json.dumps({
                "bench": "ownership", "size_px": size, "files": len(list(out.iterdir())),
                "bytes": total, "write_pack_s": round(write_s, 4),
                "record_s": round(record_s, 4), "check_s": round(check_s, 4),
                "check_vs_write": round(check_s / write_s, 3),
                "check_mb_per_s": round(total / check_s / 1e6, 1),
            }), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
