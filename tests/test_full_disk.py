"""A full disk or a read-only folder ends every writing command in one line (issue 25, 5).

``generate``, ``render`` (PNG, SVG, GIF), ``bake``, ``demo`` and ``batch`` gave
a traceback on ``OSError 28`` (no space left) or ``30`` (read-only file
system); ``export`` already ended in one line, and now they all share its
words.  Nothing is left half-written.

The disk is a small tmpfs where the machine lets the test mount one (root in a
container); elsewhere a file-size limit (RLIMIT_FSIZE) makes the same writes
fail with EFBIG in a child process.
"""

from __future__ import annotations

import contextlib
import os
import resource
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from cli_run import one_line, run
from conftest import SMALL

import tamgen

SPEC = '[defaults]\nset = { size = 32, min_size = 8, candidates = 4 }\n[[packs]]\nname = "a"\n'


def _writers(pack: Path, spec: Path) -> dict[str, list]:
    """Every command that writes, with its output under OUT."""
    shot = ["--size", "96x72", "--tam", str(pack), "-q"]
    out = {
        "generate": ["generate", "--size", "64", "--min-size", "8", "--candidates", "4", "-q",
                     "-o", "OUT/p"],
        "bake": ["bake", str(pack), "-o", "OUT/b", "-q"],
        "render png": ["render", *shot, "-o", "OUT/r.png"],
        "render svg": ["render", *shot, "-o", "OUT/r.svg"],
        "render gif": ["render", *shot, "--turntable", "2", "-o", "OUT/r.gif"],
        "demo": ["demo", "--size", "64x48", "-q", "-o", "OUT/g"],
        "batch": ["batch", str(spec), "-j", "1", "-q", "-o", "OUT/batch"],
    }
    for fmt in ("packed-rgb", "array", "dds", "zip", "threshold", "svg", "web"):
        out[f"export {fmt}"] = ["export", str(pack), "-f", fmt, "-q", "-o", "OUT/e"]
    out["export gltf"] = ["export", str(pack), "-f", "gltf", "-q", "-o", "OUT/e.glb"]
    return out


@pytest.fixture(scope="module")
def sources(tmp_path_factory):
    root = tmp_path_factory.mktemp("src")
    pack = tamgen.write_pack(tamgen.generate("pencil", seed=1, overrides={**SMALL, "size": 32}),
                             root / "pack")
    spec = root / "spec.toml"
    spec.write_text(SPEC)
    return _writers(pack, spec)


@contextlib.contextmanager
def small_disk(folder: Path, read_only: bool = False):
    """A full 64 KB tmpfs at ``folder`` (or a read-only one), or None when mounting is refused."""
    folder.mkdir()
    options = "size=64k" + (",ro" if read_only else "")
    try:
        done = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tamgen-test", str(folder)],
                              capture_output=True)
    except FileNotFoundError:
        done = None
    if done is None or done.returncode != 0:
        yield None
        return
    try:
        if not read_only:
            with contextlib.suppress(OSError), open(folder / "filler", "wb") as fh:
                while True:  # leave no block free
                    fh.write(b"\0" * 4096)
                    fh.flush()
        yield folder
    finally:
        subprocess.run(["umount", "-l", str(folder)], capture_output=True)


def _argv(argv: list, out: Path) -> list[str]:
    return [a.replace("OUT", str(out)) for a in argv]


def _limited(argv: list[str]) -> subprocess.CompletedProcess:
    """``tamgen ARGV`` in a child whose files may not grow past 2 KB (writes fail: EFBIG)."""
    def limit():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (2048, 2048))

    return subprocess.run([sys.executable, "-m", "tamgen.cli", *argv], capture_output=True,
                          text=True, preexec_fn=limit, timeout=900)


@pytest.mark.parametrize("writer", list(_writers(Path("p"), Path("s"))))
def test_a_full_disk_ends_in_one_line_and_leaves_nothing(tmp_path, capsys, sources, writer):
    disk = tmp_path / "disk"
    with small_disk(disk) as mounted:
        if mounted is not None:
            before = sorted(os.listdir(disk))
            code, _, err = run(_argv(sources[writer], disk), capsys)
            after = sorted(os.listdir(disk))
        else:
            done = _limited(_argv(sources[writer], disk))
            code, err, before, after = done.returncode, done.stderr, [], sorted(os.listdir(disk))
    assert code == 1, err
    line = one_line(err)
    assert "could not write" in line and "nothing was written" in line
    assert "free some space" in line
    assert after == before  # no output, no temporary folder


@pytest.mark.parametrize("writer", ["generate", "render png", "demo", "batch", "export zip"])
def test_a_read_only_folder_ends_in_one_line(tmp_path, capsys, sources, writer):
    disk = tmp_path / "ro"
    with small_disk(disk, read_only=True) as mounted:
        if mounted is None:
            shutil.rmtree(disk)
            pytest.skip("mounting a read-only tmpfs is not allowed here")
        code, _, err = run(_argv(sources[writer], disk), capsys)
        assert os.listdir(disk) == []
    assert code == 1, err
    line = one_line(err)
    assert "could not write" in line and "Read-only file system" in line
    assert "a folder you can write to" in line
