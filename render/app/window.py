"""``tamgen view``: the interactive window (GLFW), with pack hot-reload.

The window shows a :class:`tamgen.render.Scene` drawn into the scene's own
multisampled framebuffer and blitted to the window, so the window looks
exactly like ``tamgen render``'s pictures.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import click

from tamgen.errors import TamgenError
from tamgen.messages import say

_DRAG_DEG_PER_PX = 0.5
_KEY_STEP_DEG = 5.0
_POLL_S = 0.5


class PackWatcher:
    """Notices when a pack folder changes on disk (regenerated, replaced or edited).

    ``tamgen generate --force`` swaps the whole folder in atomically, so the
    folder's inode is part of the signature as well as every file's mtime and size.
    """

    def __init__(self, path: Path | None) -> None:
        self.path = path
        self._last = self.signature()

    def signature(self) -> tuple[Any, ...] | None:
        if self.path is None:
            return None
        try:
            st = self.path.stat()
            files = sorted((e.name, e.stat().st_mtime_ns, e.stat().st_size)
                           for e in os.scandir(self.path)
                           if e.name.endswith((".png", ".json")))
        except OSError:
            return None  # mid-replace: try again at the next poll
        return (st.st_ino, tuple(files))

    def changed(self) -> bool:
        """True once per change, when the folder has settled (same signature twice)."""
        sig = self.signature()
        if sig is None or sig == self._last:
            return False
        time.sleep(0.05)
        if self.signature() != sig:
            return False
        self._last = sig
        return True


@dataclass
class _Input:
    dragging: str | None = None
    last: tuple[float, float] = (0.0, 0.0)
    pack_index: int = 0
    shots: int = 0
    quiet: bool = False
    messages: list[str] = field(default_factory=list)


def _pack_list(opts: dict[str, Any]) -> list[str]:
    from tamgen.bundled import BUNDLED_PACKS

    packs = [opts["tam"], *opts.get("extra_tams", ())]
    packs += [p for p in BUNDLED_PACKS if p not in packs]
    return packs


def _pack_path(spec: str) -> Path:
    from tamgen.bundled import resolve_pack

    return resolve_pack(spec)


def _load_frame_kernels(n_faces: int) -> None:
    """Load (or, the first time on a machine, compile) the kernels frames use.

    A cold compile takes seconds.  Done before the window opens, it is a
    notice in the terminal rather than a window frozen on its first frames;
    the compiled silhouette walk serves meshes of ``COMPILED_WALK_FACES`` faces
    or more (render/lines/edges.py), the line pass every mesh.
    """
    from ..lines import chain_kernels  # noqa: F401
    from ..lines.edges import COMPILED_WALK_FACES

    if n_faces >= COMPILED_WALK_FACES:
        from ..lines import silhouette_kernels  # noqa: F401


def run_viewer(opts: dict[str, Any]) -> None:
    """Open the window and run until it is closed (or ``opts['frames']`` frames).

    Parameters
    ----------
    opts : dict
        The options of ``tamgen view`` (see :func:`tamgen.cli.render.look_options`).
    """
    from tamgen.bundled import resolve_pack
    from tamgen.pack import load_pack

    from ..gl.context import window_context
    from ..mesh.meshes import resolve_mesh
    from ..scene import Scene
    from .configure import configure, mesh_notes, prepare_surface

    # The user's inputs first: a missing mesh or pack is the mistake to report,
    # not a missing display.
    with mesh_notes():
        mesh = resolve_mesh(opts["mesh"])
    if opts["mode"] == "sketch":
        load_pack(resolve_pack(opts["tam"]))
    _load_frame_kernels(mesh.n_faces)
    import glfw

    quiet = bool(opts.get("quiet"))
    width, height = opts["size"]
    # The scene multisamples offscreen and blits; the window itself needs none.
    window, ctx = window_context(width, height, "tamgen view", samples=0)
    try:
        fb_w, fb_h = glfw.get_framebuffer_size(window)
        scene = Scene(width=fb_w, height=fb_h, ctx=ctx)
        scene.interactive = True
        scene.set_mesh(mesh)
        configure(scene, opts)
        if opts["uv"] == "surface":
            prepare_surface(scene, quiet=False)
        packs = _pack_list(opts)
        state = _Input(quiet=quiet)
        watcher = _load_pack(scene, packs, state, first=True,
                             required=opts["mode"] == "sketch")
        holder = {"watcher": watcher}

        def _set_watcher(w: PackWatcher) -> None:
            holder["watcher"] = w

        _install_callbacks(window, scene, packs, state, opts, _set_watcher)
        pack_name = scene.pack.name if scene.pack is not None else "no pack"
        say(f"tamgen view: {scene.mesh.name} ({scene.mesh.n_faces} faces), pack "
            f"{pack_name}; keys and mouse: `tamgen view --help`", quiet)
        frames_wanted = opts.get("frames")
        frames = 0
        start = time.perf_counter()
        next_poll = start + _POLL_S
        title_at = start
        while not glfw.window_should_close(window):
            glfw.poll_events()
            now = time.perf_counter()
            if now >= next_poll:
                next_poll = now + _POLL_S
                _maybe_reload(scene, holder["watcher"], quiet)
            scene.draw(screen=ctx.screen)
            glfw.swap_buffers(window)
            frames += 1
            if frames_wanted is not None and frames >= frames_wanted:
                break
            if now - title_at > 1.0:
                title_at = now
                pack = scene.pack.name if scene.pack is not None else "no pack"
                glfw.set_window_title(window, f"tamgen view - {scene.mesh.name} - "
                                      f"{scene.mode} - {pack}")
        elapsed = time.perf_counter() - start
        if frames_wanted is not None:
            ctx.finish()
            elapsed = time.perf_counter() - start
            click.echo(f"{frames} frames in {elapsed:.2f} s: {frames / elapsed:.1f} frames "
                       f"per second ({scene.width}x{scene.height}, {scene.mode}, "
                       f"{scene.mesh.n_faces} faces)")
    finally:
        glfw.destroy_window(window)
        glfw.terminate()


def _load_pack(scene: Any, packs: list[str], state: _Input, first: bool,
               required: bool) -> PackWatcher:
    spec = packs[state.pack_index]
    try:
        scene.set_pack(spec)
    except TamgenError as exc:
        if required and first:
            raise
        click.echo(f"tamgen view: {exc}", err=True)
        return PackWatcher(None)
    return PackWatcher(_pack_path(spec))


def _maybe_reload(scene: Any, watcher: PackWatcher, quiet: bool = False) -> None:
    if watcher.path is None or not watcher.changed():
        return
    try:
        scene.set_pack(watcher.path)
        say(f"tamgen view: reloaded {watcher.path}", quiet)
    except TamgenError as exc:  # half-written or broken: keep drawing the old pack
        click.echo(f"tamgen view: kept the previous pack ({exc})", err=True)


def _screenshot(scene: Any, state: _Input) -> None:
    from .outputs import write_png

    stamp = time.strftime("%Y%m%d-%H%M%S")
    while True:
        state.shots += 1
        out = Path(f"tamgen-view-{stamp}-{state.shots}.png")
        if not out.exists():
            break
    write_png(scene.render(), out, force=False)
    say(f"tamgen view: wrote {out}", state.quiet)


def toggle_surface(scene: Any) -> None:
    """The U key: screen-space <-> surface texture coordinates (mesh UVs go to screen)."""
    from .configure import prepare_surface

    if scene.uv == "surface":
        scene.uv = "screen"
        return
    scene.uv = "surface"
    prepare_surface(scene, quiet=True)
    click.echo("tamgen view: surface texture coordinates", err=True)


def next_normals(current: float | None, asked: float | None) -> float | None:
    """The N key: the normals asked for (``asked``), then flat, then smooth, and round again."""
    cycle = list(dict.fromkeys([asked, 0.0, 180.0]))
    at = cycle.index(current) if current in cycle else -1
    return cycle[(at + 1) % len(cycle)]


def _install_callbacks(window: Any, scene: Any, packs: list[str], state: _Input,
                       opts: dict[str, Any], set_watcher: Any) -> None:
    import glfw

    normals_at_start = scene.smooth_angle

    def light_by(d_az: float, d_el: float) -> None:
        az, el = scene.light
        scene.light = (az + d_az, max(-90.0, min(90.0, el + d_el)))

    def on_key(win: Any, key: int, scancode: int, action: int, mods: int) -> None:
        if action not in (glfw.PRESS, glfw.REPEAT):
            return
        if key in (glfw.KEY_ESCAPE, glfw.KEY_Q):
            glfw.set_window_should_close(win, True)
        elif key == glfw.KEY_LEFT:
            light_by(-_KEY_STEP_DEG, 0.0)
        elif key == glfw.KEY_RIGHT:
            light_by(_KEY_STEP_DEG, 0.0)
        elif key == glfw.KEY_UP:
            light_by(0.0, _KEY_STEP_DEG)
        elif key == glfw.KEY_DOWN:
            light_by(0.0, -_KEY_STEP_DEG)
        elif key == glfw.KEY_T:
            if scene.mode == "sketch":
                scene.mode = "toon"
            elif scene.pack is not None:
                scene.mode = "sketch"
        elif key == glfw.KEY_S:
            scene.silhouettes = not scene.silhouettes
        elif key == glfw.KEY_C:
            scene.creases = None if scene.creases is not None else (opts["creases"] or 40.0)
        elif key == glfw.KEY_B:
            scene.boundaries = not scene.boundaries
        elif key == glfw.KEY_L:
            scene.per_pixel = not scene.per_pixel
        elif key == glfw.KEY_H:
            scene.tone = "blend" if scene.tone == "threshold" else "threshold"
        elif key == glfw.KEY_N:
            scene.smooth_angle = next_normals(scene.smooth_angle, normals_at_start)
        elif key == glfw.KEY_U:
            toggle_surface(scene)
        elif key == glfw.KEY_P:
            state.pack_index = (state.pack_index + 1) % len(packs)
            set_watcher(_load_pack(scene, packs, state, first=False, required=False))
        elif key in (glfw.KEY_EQUAL, glfw.KEY_KP_ADD):
            scene.zoom = min(50.0, scene.zoom * 1.1)
        elif key in (glfw.KEY_MINUS, glfw.KEY_KP_SUBTRACT):
            scene.zoom = max(0.05, scene.zoom / 1.1)
        elif key == glfw.KEY_R:
            scene.rotation, scene.light, scene.zoom = opts["rotate"], opts["light"], opts["zoom"]
        elif key in (glfw.KEY_F12, glfw.KEY_X):
            _screenshot(scene, state)

    def on_button(win: Any, button: int, action: int, mods: int) -> None:
        if action == glfw.PRESS:
            light = button == glfw.MOUSE_BUTTON_RIGHT or (
                button == glfw.MOUSE_BUTTON_LEFT and mods & glfw.MOD_SHIFT)
            state.dragging = "light" if light else (
                "model" if button == glfw.MOUSE_BUTTON_LEFT else None)
            state.last = glfw.get_cursor_pos(win)
        elif action == glfw.RELEASE:
            state.dragging = None

    def on_move(win: Any, x: float, y: float) -> None:
        if state.dragging is None:
            return
        dx, dy = x - state.last[0], y - state.last[1]
        state.last = (x, y)
        if state.dragging == "model":
            yaw, pitch = scene.rotation
            scene.rotation = (yaw + dx * _DRAG_DEG_PER_PX,
                              max(-90.0, min(90.0, pitch + dy * _DRAG_DEG_PER_PX)))
        else:
            light_by(dx * _DRAG_DEG_PER_PX, -dy * _DRAG_DEG_PER_PX)

    def on_scroll(win: Any, dx: float, dy: float) -> None:
        scene.zoom = max(0.05, min(50.0, scene.zoom * (1.1 ** dy)))

    def on_resize(win: Any, w: int, h: int) -> None:
        if w > 0 and h > 0:
            scene.resize(w, h)

    glfw.set_key_callback(window, on_key)
    glfw.set_mouse_button_callback(window, on_button)
    glfw.set_cursor_pos_callback(window, on_move)
    glfw.set_scroll_callback(window, on_scroll)
    glfw.set_framebuffer_size_callback(window, on_resize)


__all__ = ["PackWatcher", "next_normals", "run_viewer"]
