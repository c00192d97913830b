"""A killed, terminated or hung-up run loses nothing and leaves nothing (issue 25, 3 and 4).

The folder swap is two renames: a SIGKILL between them used to leave the output
missing, the old one in ``.NAME.old-*`` and the new one in ``.NAME.tmp-*``,
forever.  SIGTERM and SIGHUP ended a command on the spot with its temporary
folders left behind; a Ctrl-C inside a compiled kernel came out as numba's
``SystemError``; and ``batch``'s workers outlived a killed batch.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import pytest
from cli_run import run

import tamgen
from tamgen.atomic import recover_leftovers
from tamgen.signals import process_alive

TINY = ["--size", "32", "--min-size", "8", "--candidates", "4", "-q"]
TAMGEN = [sys.executable, "-m", "tamgen.cli"]


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if ".tmp-" in p.name or ".old-" in p.name)


def _killed_between_the_renames(out: Path, seed: int) -> None:
    """``generate --force`` over ``out``, SIGKILLed right after its first rename."""
    script = textwrap.dedent(f"""
        import os, signal
        import tamgen.atomic as atomic
        real = os.rename
        def rename(a, b):
            real(a, b)
            if str(b).endswith("/x"):  # the old output is aside, the new one not yet in place
                os.kill(os.getpid(), signal.SIGKILL)
        atomic.os.rename = rename
        from tamgen.cli import main
        main(["generate", *{TINY!r}, "--seed", "{seed}", "-o", {str(out)!r}, "--force"])
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == -signal.SIGKILL, done.stderr


def test_a_kill_between_the_swaps_two_renames_is_put_right_by_the_next_run(tmp_path, capsys):
    out = tmp_path / "pack"
    assert run(["generate", *TINY, "--seed", "1", "-o", out], capsys)[0] == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    _killed_between_the_renames(out, seed=2)
    # The state the kill left: no output, the old one and the new one aside.
    assert not out.exists()
    assert [n.split("-")[0] for n in leftovers(tmp_path)] == [".pack.old", ".pack.tmp"]

    done = recover_leftovers(out, quiet=True)
    assert any("put back" in d for d in done)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert leftovers(tmp_path) == []


def test_the_next_run_says_what_it_recovered(tmp_path, capsys):
    out = tmp_path / "pack"
    assert run(["generate", *TINY, "--seed", "1", "-o", out], capsys)[0] == 0
    _killed_between_the_renames(out, seed=2)
    code, _, err = run(["generate", *TINY, "--seed", "3", "-o", out, "--force"], capsys)
    assert code == 0, err
    assert "put back" in err and "interrupted run" in err
    assert json.loads((out / "manifest.json").read_text())["seed"] == 3
    assert leftovers(tmp_path) == []


def test_a_leftover_of_a_run_still_going_is_left_alone(tmp_path):
    out = tmp_path / "pack"
    busy = tmp_path / f".pack.tmp-{os.getppid()}-abcd1234"  # pytest's parent: alive
    busy.mkdir()
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp_path / f".pack.tmp-{dead.pid}-efgh5678"
    stale.mkdir()
    recover_leftovers(out, quiet=True)
    assert busy.exists() and not stale.exists()


def _start(argv, tmp_path, systmp=None, **kwargs):
    systmp = systmp or tmp_path / "systmp"
    env = dict(os.environ, TMPDIR=str(systmp))
    systmp.mkdir(exist_ok=True)
    return subprocess.Popen([*TAMGEN, *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env, start_new_session=True, **kwargs)


def _wait_for_temp(folder: Path, proc, timeout=120.0) -> None:
    """Until the command is writing (its temporary sibling exists)."""
    deadline = time.monotonic() + timeout
    while not any(".tmp-" in p.name for p in folder.rglob(".*")):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.01)


@pytest.mark.parametrize("signum,code,line", [
    (signal.SIGTERM, 143, "tamgen: terminated (SIGTERM)"),
    (signal.SIGHUP, 129, "tamgen: hung up (SIGHUP)")])
def test_sigterm_and_sighup_end_like_ctrl_c(tmp_path, signum, code, line):
    out = tmp_path / "pack"
    # Large enough that the images take a while to write.
    proc = _start(["generate", "--size", "1024", "--candidates", "2", "--tones", "2",
                   "-q", "-o", str(out)], tmp_path)
    _wait_for_temp(tmp_path, proc)
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err
    assert [text for text in err.splitlines() if text.strip()] == [line]
    assert not out.exists() and leftovers(tmp_path) == []
    assert list((tmp_path / "systmp").iterdir()) == []


def test_a_ctrl_c_inside_a_compiled_kernel_exits_130_in_one_line(tmp_path, capsys,
                                                                 monkeypatch):
    # What numba's dispatcher makes of a Ctrl-C that lands while it boxes a result.
    from tamgen import threshold_kernels

    def interrupted(*args):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise SystemError("CPUDispatcher(<function _stamp_label>) returned a result "
                              "with an exception set") from exc

    # The derivation labels texels from the pack's strokes, or from its images alone.
    for kernel in ("stamp_label", "interval_labels"):
        monkeypatch.setattr(threshold_kernels, kernel, interrupted)
    pack = tamgen.write_pack(tamgen.generate("ink", seed=1, overrides={"size": 32,
                                                                       "candidates": 4}),
                             tmp_path / "pack")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))  # no cached threshold map
    code, _, err = run(["export", pack, "-f", "threshold", "-o", tmp_path / "t", "-q"], capsys)
    assert code == 130
    assert [line for line in err.splitlines() if line.strip()] == ["tamgen: interrupted"]
    assert leftovers(tmp_path) == []


def test_a_ctrl_c_during_trimeshs_optional_imports_is_not_lost(tmp_path):
    # trimesh imports its optional parts under `except BaseException`: a Ctrl-C that
    # landed there (0.6-0.9 s into render) was swallowed and the render exited 0.
    # The Ctrl-C arrives as trimesh imports its path loaders, inside such a block.
    # A mesh file: a bundled model is drawn without importing trimesh at all.
    mesh = tmp_path / "tetra.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n")
    out = tmp_path / "frame.png"
    script = textwrap.dedent(f"""
        import os, signal, sys
        class CtrlC:
            def find_spec(self, name, path=None, target=None):
                if name == "trimesh.path.exchange.load":
                    sys.meta_path.remove(self)
                    os.kill(os.getpid(), signal.SIGINT)
                return None
        sys.meta_path.insert(0, CtrlC())
        from tamgen.cli import main
        main(["render", {str(mesh)!r}, "--size", "48x48", "-q", "-o", {str(out)!r}])
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 130, done.stderr
    assert [line for line in done.stderr.splitlines() if line.strip()] == ["tamgen: interrupted"]
    assert list(tmp_path.iterdir()) == [mesh]


def _descendants(pid: int) -> set[int]:
    """Every process whose chain of parents reaches ``pid`` (or whose group is ``pid``'s)."""
    found = set()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_bytes().rpartition(b")")[2].split()
        except OSError:
            continue
        if int(fields[2]) == pid and int(entry.name) != pid:  # process group
            found.add(int(entry.name))
    return {p for p in found if process_alive(p)}


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads the process table from /proc")
def test_batch_workers_exit_when_the_batch_is_killed(tmp_path, request):
    spec = tmp_path / "spec.toml"
    spec.write_text('[defaults]\nset = { size = 512, candidates = 8, tones = 3 }\n'
                    '[[packs]]\nname = "p"\nseed = { from = 1, to = 4 }\n')
    out = tmp_path / "out"
    # A short temp folder: pytest's is too long for the fork server's socket (then the
    # batch spawns its workers instead of forking them from the server).
    systmp = Path(tempfile.mkdtemp(prefix="tg-", dir="/tmp"))
    request.addfinalizer(lambda: shutil.rmtree(systmp, ignore_errors=True))
    proc = _start(["batch", str(spec), "-o", str(out), "-j", "2", "-q"], tmp_path, systmp)
    _wait_for_temp(out if out.exists() else tmp_path, proc, timeout=300)
    # Until a worker writes a pack (not just the batch's own index.json, written
    # through a temporary name before any worker is up).
    while not out.exists() or not any(p.name.startswith(".p-seed") and ".tmp-" in p.name
                                      for p in out.iterdir()):
        assert proc.poll() is None
        time.sleep(0.01)
    workers = _descendants(proc.pid)
    assert workers  # the fork server and its workers are up
    proc.kill()
    proc.wait()
    deadline = time.monotonic() + 60
    while _descendants(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _descendants(proc.pid), "workers outlived the batch"
    # The next run finds no temporary pack of the dead workers and finishes the batch.
    done = subprocess.run([*TAMGEN, "batch", str(spec), "-o", str(out), "-j", "1", "-q"],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert leftovers(out) == []
    assert json.loads((out / "index.json").read_text())["ok"] == 4


def test_a_batch_under_a_temp_folder_too_long_for_a_socket_still_runs(tmp_path):
    # The fork server's socket lives in the temp folder: under a long TMPDIR it
    # could not be bound, and `batch -j 2` ended in "OSError: AF_UNIX path too long".
    spec = tmp_path / "spec.toml"
    spec.write_text('[defaults]\nset = { size = 32, min_size = 8, candidates = 4 }\n'
                    '[[packs]]\nname = "p"\nseed = { from = 1, to = 2 }\n')
    systmp = tmp_path / ("t" * 120)
    systmp.mkdir()
    out = tmp_path / "out"
    done = subprocess.run([*TAMGEN, "batch", str(spec), "-o", str(out), "-j", "2", "-q"],
                          capture_output=True, text=True, timeout=600,
                          env=dict(os.environ, TMPDIR=str(systmp)))
    assert done.returncode == 0, done.stderr
    assert json.loads((out / "index.json").read_text())["ok"] == 2
    assert list(systmp.iterdir()) == []


@pytest.mark.parametrize("writer", ["folder", "file"])
def test_a_signal_as_the_temporary_output_is_made_leaves_nothing(tmp_path, capsys,
                                                                 monkeypatch, writer):
    # SIGTERM right after the temporary sibling exists, before the writer's clean-up is
    # in place: the sibling was left behind (seen as a flaky SIGHUP test above).
    name = "mkdtemp" if writer == "folder" else "mkstemp"
    real = getattr(tempfile, name)
    fired = []

    def made_then_terminated(*args, **kwargs):
        made = real(*args, **kwargs)
        if not fired and Path(kwargs.get("dir", "")) == tmp_path:  # the output's, not a cache's
            fired.append(made)
            os.kill(os.getpid(), signal.SIGTERM)
        return made

    monkeypatch.setattr(tempfile, name, made_then_terminated)
    if writer == "folder":
        argv = ["generate", *TINY, "-o", tmp_path / "pack"]
    else:
        argv = ["render", "goblet", "--size", "32x24", "-q", "-o", tmp_path / "frame.png"]
    code, _, err = run(argv, capsys)
    assert fired and code == 143, err
    assert [line for line in err.splitlines() if line.strip()] == ["tamgen: terminated (SIGTERM)"]
    assert list(tmp_path.iterdir()) == []
