"""Drive headless Chromium over the DevTools protocol, with nothing but the standard library.

Chromium is started with ``--remote-debugging-pipe``: commands go in on file
descriptor 3 and replies come out on 4, as NUL-terminated JSON (what
playwright does under the hood, minus a 40 MB dependency).  WebGL2 renders on
the CPU through SwiftShader, so the tests need no GPU.  Used by the browser
tests and by ``benchmarks/bench_web.py``.
"""

from __future__ import annotations

import base64
import contextlib
import io
import json
import os
import queue
import shutil
import subprocess
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

FLAGS = (
    "--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--disable-gpu-sandbox", "--no-first-run", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--disable-extensions",
    "--disable-default-apps", "--mute-audio", "--hide-scrollbars",
)
# The tests' browsers: the pages' WebGL still renders in SwiftShader; only the page's
# composite (what a screenshot reads) is drawn by Skia on the CPU rather than in a
# second SwiftShader pass.  The four browser test files: 75.7 -> 53.0 s of CPU, the
# same 40 passes.  The benchmarks (benchmarks/bench_web.py) keep GPU compositing, as a
# browser has it, so that their figures compare with earlier runs.
SOFTWARE_COMPOSITING = ("--disable-gpu-compositing",)


@contextlib.contextmanager
def pages_programs():
    """The previewer draws with the programs a web page runs: its speed setting finds
    the level across the strokes per pixel (render/surface/draw.py ``VERTEX_LOD`` off;
    the previewer's own window takes it from the vertex stage, which
    test_surface_draw holds to the per-pixel one).  The pages keep the per-pixel
    level because SwiftShader's level at implicit derivatives is not llvmpipe's: the
    author page's goblet, both fetching with texture() at bias 0, differed by 2.6/255
    (2.9 % of pixels by more than 32), against 0.21/255 at explicit derivatives."""
    from tamgen.render.surface import draw

    kept, draw.VERTEX_LOD = draw.VERTEX_LOD, False
    try:
        yield
    finally:
        draw.VERTEX_LOD = kept


def find_chromium() -> str | None:
    """The Chromium executable ($TAMGEN_CHROMIUM, then ``chromium`` on PATH), or None."""
    for candidate in (os.environ.get("TAMGEN_CHROMIUM"), shutil.which("chromium"),
                      shutil.which("chromium-browser"), "/usr/bin/chromium"):
        if candidate and Path(candidate).is_file() and os.access(candidate, os.X_OK):
            return candidate
    return None


class BrowserError(RuntimeError):
    """Chromium failed to start or a DevTools command failed."""


class Browser:
    """One headless Chromium with a fresh profile; close it (or use ``with``)."""

    def __init__(self, width: int = 1024, height: int = 768, extra_args: tuple[str, ...] = (),
                 executable: str | None = None, gpu_compositing: bool = False) -> None:
        exe = executable or find_chromium()
        if exe is None:
            raise BrowserError("no chromium executable found")
        self.width, self.height = width, height
        self._profile = tempfile.mkdtemp(prefix="tamgen-chromium-")
        to_chrome_r, to_chrome_w = os.pipe()
        from_chrome_r, from_chrome_w = os.pipe()

        def remap() -> None:
            # Chromium reads commands from fd 3 and writes replies to fd 4.
            a, b = os.dup(to_chrome_r), os.dup(from_chrome_w)
            os.dup2(a, 3)
            os.dup2(b, 4)

        compositing = () if gpu_compositing else SOFTWARE_COMPOSITING
        args = [exe, *FLAGS, *compositing, *extra_args, f"--user-data-dir={self._profile}",
                f"--window-size={width},{height}", "--remote-debugging-pipe", "about:blank"]
        self._proc = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL, preexec_fn=remap,
                                      # close_fds would close 3 and 4 after remap ran;
                                      # Python's own fds are non-inheritable anyway.
                                      close_fds=False)
        os.close(to_chrome_r)
        os.close(from_chrome_w)
        self._out = os.fdopen(to_chrome_w, "wb", buffering=0)
        self._in = os.fdopen(from_chrome_r, "rb", buffering=0)
        self._next_id = 0
        self._lock = threading.Lock()
        self._replies: dict[int, queue.Queue] = {}
        self._events: dict[str | None, list[dict]] = {}
        self._event_signal = threading.Condition()
        self._reader = threading.Thread(target=self._read_loop, daemon=True)
        self._reader.start()
        try:
            self.call("Target.setDiscoverTargets", {"discover": True}, timeout=30)
        except BrowserError:
            self.close()
            raise

    def _read_loop(self) -> None:
        buf = b""
        while True:
            chunk = self._in.read(1 << 16)
            if not chunk:
                break
            buf += chunk
            while b"\0" in buf:
                raw, buf = buf.split(b"\0", 1)
                msg = json.loads(raw)
                if "id" in msg:
                    q = self._replies.get(msg["id"])
                    if q is not None:
                        q.put(msg)
                else:
                    with self._event_signal:
                        self._events.setdefault(msg.get("sessionId"), []).append(msg)
                        self._event_signal.notify_all()
        for q in list(self._replies.values()):
            q.put({"error": {"message": "chromium exited"}})

    def call(self, method: str, params: dict | None = None, session: str | None = None,
             timeout: float = 60.0) -> dict:
        """Send one DevTools command and wait for its result."""
        with self._lock:
            self._next_id += 1
            msg_id = self._next_id
            q: queue.Queue = queue.Queue()
            self._replies[msg_id] = q
            msg: dict[str, Any] = {"id": msg_id, "method": method, "params": params or {}}
            if session:
                msg["sessionId"] = session
            try:
                self._out.write(json.dumps(msg).encode() + b"\0")
            except BrokenPipeError:
                raise BrowserError("chromium exited") from None
        try:
            reply = q.get(timeout=timeout)
        except queue.Empty:
            raise BrowserError(f"{method} timed out after {timeout} s") from None
        finally:
            self._replies.pop(msg_id, None)
        if "error" in reply:
            raise BrowserError(f"{method}: {reply['error'].get('message')}")
        return reply.get("result", {})

    def events(self, session: str | None) -> list[dict]:
        with self._event_signal:
            return list(self._events.get(session, []))

    def wait_event(self, session: str | None, method: str, timeout: float) -> dict:
        deadline = time.monotonic() + timeout
        seen = 0
        with self._event_signal:
            while True:
                events = self._events.get(session, [])
                for ev in events[seen:]:
                    if ev.get("method") == method:
                        return ev
                seen = len(events)
                left = deadline - time.monotonic()
                if left <= 0:
                    raise BrowserError(f"no {method} within {timeout} s")
                self._event_signal.wait(left)

    def new_page(self) -> Page:
        """A fresh tab of the browser's window size."""
        target = self.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = self.call("Target.attachToTarget",
                            {"targetId": target, "flatten": True})["sessionId"]
        page = Page(self, session, target)
        for domain in ("Page", "Runtime", "Log"):
            self.call(f"{domain}.enable", session=session)
        self.call("Emulation.setDeviceMetricsOverride",
                  {"width": self.width, "height": self.height, "deviceScaleFactor": 1,
                   "mobile": False}, session=session)
        return page

    def close(self) -> None:
        try:
            self._out.close()
        except OSError:
            pass
        if self._proc.poll() is None:
            self._proc.terminate()
            try:
                self._proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait()
        shutil.rmtree(self._profile, ignore_errors=True)

    def __enter__(self) -> Browser:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class Page:
    """One tab: navigate, evaluate, screenshot, mouse and keys, console errors."""

    def __init__(self, browser: Browser, session: str, target: str) -> None:
        self.browser, self.session, self.target = browser, session, target

    def call(self, method: str, params: dict | None = None, timeout: float = 60.0) -> dict:
        return self.browser.call(method, params, session=self.session, timeout=timeout)

    def goto(self, url: str, timeout: float = 60.0) -> None:
        """Open ``url`` and wait for its load event."""
        start = len(self.browser.events(self.session))
        self.call("Page.navigate", {"url": url})
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            events = self.browser.events(self.session)[start:]
            if any(e.get("method") == "Page.loadEventFired" for e in events):
                return
            time.sleep(0.02)
        raise BrowserError(f"{url} did not load within {timeout} s")

    def evaluate(self, expression: str, timeout: float = 60.0) -> Any:
        """The JSON value of a JavaScript expression (promises are awaited)."""
        result = self.call("Runtime.evaluate", {"expression": expression, "returnByValue": True,
                                                "awaitPromise": True}, timeout=timeout)
        if "exceptionDetails" in result:
            details = result["exceptionDetails"]
            text = details.get("exception", {}).get("description") or details.get("text")
            raise BrowserError(f"JavaScript error: {text}")
        return result.get("result", {}).get("value")

    def wait_for(self, expression: str, timeout: float = 60.0) -> Any:
        """Poll a JavaScript expression until it is truthy; return its value."""
        deadline = time.monotonic() + timeout
        while True:
            value = self.evaluate(expression)
            if value:
                return value
            if time.monotonic() > deadline:
                raise BrowserError(f"{expression} still false after {timeout} s")
            time.sleep(0.05)

    def screenshot(self) -> np.ndarray:
        """The viewport as (height, width, 3) uint8."""
        from PIL import Image

        data = self.call("Page.captureScreenshot", {"format": "png"})["data"]
        img = Image.open(io.BytesIO(base64.b64decode(data))).convert("RGB")
        return np.asarray(img).copy()

    def _mouse(self, kind: str, x: float, y: float, button: str = "none", buttons: int = 0,
               modifiers: int = 0, **extra: Any) -> None:
        self.call("Input.dispatchMouseEvent", {"type": kind, "x": x, "y": y, "button": button,
                                                "buttons": buttons, "clickCount": 1,
                                                "modifiers": modifiers, **extra})

    def drag(self, x0: float, y0: float, x1: float, y1: float, button: str = "left",
             steps: int = 8, modifiers: int = 0) -> None:
        """Press at (x0, y0), move in ``steps`` to (x1, y1), release."""
        mask = {"left": 1, "right": 2, "middle": 4}[button]
        self._mouse("mouseMoved", x0, y0)
        self._mouse("mousePressed", x0, y0, button, mask, modifiers)
        for i in range(1, steps + 1):
            t = i / steps
            self._mouse("mouseMoved", x0 + (x1 - x0) * t, y0 + (y1 - y0) * t, button, mask,
                        modifiers)
        self._mouse("mouseReleased", x1, y1, button, 0, modifiers)

    def wheel(self, x: float, y: float, delta_y: float) -> None:
        self._mouse("mouseWheel", x, y, deltaX=0, deltaY=delta_y)

    def key(self, key: str) -> None:
        """Press and release a printable key (e.g. ``"t"``)."""
        for kind in ("keyDown", "keyUp"):
            self.call("Input.dispatchKeyEvent", {"type": kind, "key": key, "text": key
                                                  if kind == "keyDown" else "",
                                                  "code": f"Key{key.upper()}"})

    def console_errors(self) -> list[str]:
        """Console errors, uncaught exceptions and failed loads so far."""
        out = []
        for ev in self.browser.events(self.session):
            method, params = ev.get("method"), ev.get("params", {})
            if method == "Runtime.exceptionThrown":
                d = params.get("exceptionDetails", {})
                out.append(d.get("exception", {}).get("description") or d.get("text", ""))
            elif method == "Runtime.consoleAPICalled" and params.get("type") in ("error",
                                                                                 "assert"):
                out.append(" ".join(str(a.get("value", a.get("description", "")))
                                    for a in params.get("args", [])))
            elif method == "Log.entryAdded" and params.get("entry", {}).get("level") == "error":
                out.append(params["entry"].get("text", ""))
        return out

    def console_messages(self) -> list[str]:
        """Every console.log/warn/... message so far, as text."""
        return [" ".join(str(a.get("value", a.get("description", "")))
                         for a in ev["params"].get("args", []))
                for ev in self.browser.events(self.session)
                if ev.get("method") == "Runtime.consoleAPICalled"]
