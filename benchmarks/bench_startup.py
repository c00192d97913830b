"""What a new user waits for: whole commands from a plain install, cold and warm.

Prints one JSON object per line:

* ``machine``: CPUs, versions, the load average when the run starts;
* ``install``: ``pip wheel`` of a clean copy of this tree (no extension built in it
  yet), the kernels compiled ahead of time, and ``pip install`` of the wheel:
  what a user's ``pip install .`` costs once (``--no-install`` skips the build and
  reuses this tree's extensions, which are current after ``make``);
* one line per case: a whole ``tamgen`` command (or a baseline) in a fresh process,
  ``runs`` times, with ``min_s`` and ``median_s`` of the wall time, the target it is
  held to, and ``cache``: ``cold`` runs each get an empty ``XDG_CACHE_HOME`` (a
  first run after installing), ``warm`` ones share one filled by a run before them.
  ``cpu_median_s`` is the command's CPU time (user + system, its threads and
  children included), which a loaded machine inflates less.  ``heavy`` lists the
  heavy packages (numba, moderngl, scikit-image, scipy, trimesh) the command
  imported; ``said`` is the summary line it printed;
* the baselines, in the same run: ``python -c pass`` and ``python -c "import numpy"``.

The install is a non-editable one in a virtual environment of its own, whose
dependencies come from this interpreter's (one line in a ``.pth`` file), so no
file of this tree can be imported from it: ``tamgen`` there is the installed one.

Run: ``.venv/bin/python benchmarks/bench_startup.py [--runs N] [--no-install]``
(about 3 minutes with the install, on 2 cores).
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import platform
import resource
import shutil
import statistics
import subprocess
import sys
import sysconfig
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("numba", "moderngl", "skimage", "scipy", "trimesh")

# (name, tamgen arguments, cache, target seconds); {out} is a fresh path per run.
CASES = [
    ("help", ["--help"], "warm", 0.3),
    ("models", ["models"], "warm", None),
    ("generate", ["generate", "-o", "{out}"], "cold", 3.0),
    ("generate", ["generate", "-o", "{out}"], "warm", 0.6),
    ("render goblet", ["render", "goblet", "-o", "{out}.png"], "cold", 5.0),
    ("render goblet", ["render", "goblet", "-o", "{out}.png"], "warm", 1.0),
    ("render goblet --uv surface", ["render", "goblet", "--uv", "surface", "-o", "{out}.png"],
     "cold", 8.0),
    ("render goblet --uv surface", ["render", "goblet", "--uv", "surface", "-o", "{out}.png"],
     "warm", None),
]

# Runs a command as the console script does, then reports which heavy packages it loaded.
_RUN = """
import sys, atexit
def _report():
    heavy = [m for m in {heavy!r} if m in sys.modules]
    sys.stderr.write("\\nHEAVY " + ",".join(heavy) + "\\n")
atexit.register(_report)
from tamgen.cli import main
sys.argv = ["tamgen", *sys.argv[1:]]
main()
"""


def emit(**row) -> None:
    print(json.dumps(row), flush=True)


def load() -> list[float]:
    return [round(v, 2) for v in os.getloadavg()]


def build_install(work: Path, fresh: bool) -> tuple[Path, dict]:
    """A virtual environment with tamgen installed from a wheel; the install's timings."""
    timings = {}
    source = ROOT
    if fresh:
        # A clean copy: setup.py reuses a tree's current extensions, a user's has none.
        source = work / "src"
        shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(
            ".venv", ".git", "build", "dist", "*.egg-info", "gallery", "__pycache__",
            "*.so", "*.pyd", ".pytest_cache", ".ruff_cache", "out"))
    wheels = work / "wheels"
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps",
                    "--no-build-isolation", "-w", str(wheels), str(source)],
                   check=True, cwd=work, env={**os.environ, "PIP_NO_INPUT": "1"})
    timings["wheel_s"] = round(time.perf_counter() - start, 2)
    venv = work / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    python = venv / "bin" / "python"
    site = subprocess.run([str(python), "-c",
                           "import sysconfig; print(sysconfig.get_path('purelib'))"],
                          capture_output=True, text=True, check=True).stdout.strip()
    # The dependencies: this interpreter's packages, after the venv's own (a plain path
    # line: that folder's own .pth files, an editable tamgen's among them, do not run).
    Path(site, "zz_dependencies.pth").write_text(sysconfig.get_path("purelib") + "\n")
    wheel = next(wheels.glob("tamgen-*.whl"))
    start = time.perf_counter()
    subprocess.run([str(python), "-m", "pip", "install", "--quiet", "--no-deps",
                    "--no-index", str(wheel)], check=True, cwd=work)
    timings["install_s"] = round(time.perf_counter() - start, 2)
    timings["wheel"] = wheel.name
    timings["extensions"] = sorted(p.name.split(".")[0] for p in Path(site, "tamgen").rglob(
        "_*_native.*"))
    return python, timings


_fresh = itertools.count()


def run_case(python: Path, args: list[str], cache: str, runs: int, work: Path) -> dict:
    times, cpus, said, heavy = [], [], "", []
    for i in range(runs + (1 if cache == "warm" else 0)):
        xdg = work / (f"xdg-cold-{next(_fresh)}" if cache == "cold" else "xdg-warm")
        out = work / "out" / f"{time.monotonic_ns()}"
        out.parent.mkdir(exist_ok=True)
        argv = [a.replace("{out}", str(out)) for a in args]
        env = {**os.environ, "XDG_CACHE_HOME": str(xdg)}
        env.pop("TAMGEN_JIT", None)
        start, before = time.perf_counter(), _children_cpu()
        result = subprocess.run([str(python), "-c", _RUN.format(heavy=HEAVY), *argv],
                                capture_output=True, text=True, env=env, cwd=work)
        wall, cpu = time.perf_counter() - start, _children_cpu() - before
        if result.returncode != 0:
            raise RuntimeError(f"tamgen {' '.join(argv)} failed: {result.stderr[-2000:]}")
        lines = [line for line in result.stderr.splitlines() if line.strip()]
        heavy = next((line[6:].split(",") for line in lines if line.startswith("HEAVY ")), [])
        heavy = [h for h in heavy if h]
        said = next((line for line in lines if line.startswith("wrote")), said)
        if cache == "warm" and i == 0:
            continue  # fills the cache
        times.append(wall)
        cpus.append(cpu)
    return {"runs": len(times), "min_s": round(min(times), 3),
            "median_s": round(statistics.median(times), 3),
            "cpu_median_s": round(statistics.median(cpus), 3), "heavy": heavy, "said": said}


def _children_cpu() -> float:
    """CPU seconds (user + system) of this process's finished children: on a loaded
    machine the wall time includes waiting for a core, the CPU time does not."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def baseline(python: Path, code: str, runs: int) -> dict:
    times, cpus = [], []
    for _ in range(runs):
        start, before = time.perf_counter(), _children_cpu()
        subprocess.run([str(python), "-c", code], check=True)
        times.append(time.perf_counter() - start)
        cpus.append(_children_cpu() - before)
    return {"runs": runs, "min_s": round(min(times), 3),
            "median_s": round(statistics.median(times), 3),
            "cpu_median_s": round(statistics.median(cpus), 3)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=5, help="runs per case (default 5)")
    parser.add_argument("--no-install", action="store_true",
                        help="build the wheel from this tree's current extensions")
    parser.add_argument("--only", help="run only the cases whose name contains this")
    options = parser.parse_args()
    emit(case="machine", cpus=os.cpu_count(), python=platform.python_version(),
         platform=platform.platform(), load=load())
    with tempfile.TemporaryDirectory(prefix="bench-startup-") as tmp:
        work = Path(tmp)
        python, timings = build_install(work, fresh=not options.no_install)
        emit(case="install", fresh_build=not options.no_install, **timings, load=load())
        for name, code in (("python -c pass", "pass"), ("import numpy", "import numpy")):
            emit(case="baseline", name=name, **baseline(python, code, options.runs),
                 load=load())
        for name, args, cache, target in CASES:
            if options.only and options.only not in name:
                continue
            row = run_case(python, args, cache, options.runs, work)
            meets = None if target is None else row["median_s"] <= target
            emit(case=name, cache=cache, command="tamgen " + " ".join(args).replace(
                "{out}", "OUT"), **row, target_s=target, meets_target=meets, load=load())


if __name__ == "__main__":
    main()
