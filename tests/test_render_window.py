"""``tamgen view`` in a real window under Xvfb, and pack hot-reload."""

from __future__ import annotations

import os
import queue
import re
import shutil
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from test_render_helpers import synthetic_pack

import tamgen

XVFB_RUN = shutil.which("xvfb-run")


@pytest.mark.skipif(XVFB_RUN is None, reason="Xvfb is not installed (Debian package xvfb)")
@pytest.mark.parametrize("mode", ["sketch", "toon"])
def test_view_runs_under_xvfb_and_reports_the_frame_rate(tmp_path, mode):
    pack = tamgen.write_pack(synthetic_pack(size=32, n_levels=3), tmp_path / "pack")
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    cmd = [XVFB_RUN, "-a", "-s", "-screen 0 640x480x24", sys.executable, "-m", "tamgen.cli",
           "view", "cross", "--mode", mode, "--tam", str(pack), "--size", "320x240",
           "--frames", "8"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120, env=env)
    assert proc.returncode == 0, proc.stderr
    match = re.search(r"^8 frames in [\d.]+ s: ([\d.]+) frames per second", proc.stdout, re.M)
    assert match, proc.stdout
    assert float(match.group(1)) > 0


def test_view_without_a_display_is_one_clear_line(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    proc = subprocess.run([sys.executable, "-m", "tamgen.cli", "view", "--mode", "toon",
                           "--frames", "1"], capture_output=True, text=True, timeout=60,
                          env=env)
    assert proc.returncode == 1
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "xvfb" in lines[0].lower(), proc.stderr


def test_pack_change_on_disk_is_noticed_and_reloaded(tmp_path):
    from tamgen.render import Scene
    from tamgen.render.app.window import PackWatcher, _maybe_reload

    path = tamgen.write_pack(synthetic_pack(size=32, n_levels=3, seed=1), tmp_path / "pack")
    sc = Scene(width=64, height=64)
    sc.set_mesh("goblet")
    sc.set_pack(path)
    watcher = PackWatcher(path)
    assert not watcher.changed()
    before = sc.pack.images[3][0].copy()
    # Regenerated in place, as `tamgen generate --force` does (atomic folder swap).
    tamgen.write_pack(synthetic_pack(size=32, n_levels=3, seed=2), path, force=True)
    _maybe_reload(sc, watcher)
    assert not np.array_equal(sc.pack.images[3][0], before)
    assert not watcher.changed()  # once per change
    # A broken pack on disk keeps the old one on screen.
    (path / "tone1_mip1.png").write_bytes(b"not a png")
    kept = sc.pack
    _maybe_reload(sc, watcher)
    assert sc.pack is kept
    sc.release()


XVFB = shutil.which("Xvfb")


@pytest.mark.skipif(XVFB is None, reason="Xvfb is not installed (Debian package xvfb)")
def test_window_reloads_a_regenerated_pack(tmp_path):
    pack = tamgen.write_pack(synthetic_pack(size=32, n_levels=3, seed=1), tmp_path / "pack")
    read_fd, write_fd = os.pipe()
    xvfb = subprocess.Popen([XVFB, "-displayfd", str(write_fd), "-screen", "0", "640x480x24",
                             "-nolisten", "tcp"], pass_fds=(write_fd,),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write_fd)
    viewer = None
    try:
        with os.fdopen(read_fd) as f:
            display = ":" + f.readline().strip()
        env = dict(os.environ, DISPLAY=display)
        viewer = subprocess.Popen(
            [sys.executable, "-m", "tamgen.cli", "view", "cross", "--tam", str(pack),
             "--size", "160x120", "--frames", "1000000"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        lines: queue.Queue[str] = queue.Queue()
        threading.Thread(target=lambda: [lines.put(ln) for ln in viewer.stderr],
                         daemon=True).start()

        def wait_for(text: str) -> str:
            deadline = time.monotonic() + 30
            while time.monotonic() < deadline:
                try:
                    line = lines.get(timeout=1)
                except queue.Empty:
                    assert viewer.poll() is None, "the viewer exited"
                    continue
                if text in line:
                    return line
            raise AssertionError(f"no {text!r} from the viewer within 30 s")

        wait_for("tamgen view: cross")  # the window is up, the pack loaded
        tamgen.write_pack(synthetic_pack(size=32, n_levels=3, seed=2), pack, force=True)
        assert str(pack) in wait_for("reloaded")
    finally:
        if viewer is not None:
            viewer.terminate()
            viewer.wait(timeout=30)
        xvfb.terminate()
        xvfb.wait(timeout=30)


def test_screenshot_writes_a_new_png_each_time(tmp_path, monkeypatch):
    from PIL import Image
    from tamgen.render import Scene
    from tamgen.render.app.window import _Input, _screenshot

    monkeypatch.chdir(tmp_path)
    sc = Scene(width=48, height=32)
    sc.set_mesh("cross")
    sc.mode = "toon"
    state = _Input()
    _screenshot(sc, state)
    _screenshot(sc, state)
    shots = sorted(tmp_path.glob("tamgen-view-*.png"))
    assert len(shots) == 2
    assert Image.open(shots[0]).size == (48, 32)
    sc.release()
