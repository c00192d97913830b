"""The one place that creates OpenGL contexts.

Offscreen work (``tamgen render``, tests, benchmarks, the ``Scene`` API) shares
a single headless EGL context, created on first use; on machines without a GPU
this is Mesa's llvmpipe.  ``tamgen view`` gets a real window from GLFW and a
moderngl context wrapping the window's GL context.
"""

from __future__ import annotations

import os
import weakref
from typing import TYPE_CHECKING, Any

from ..errors import GLUnavailableError

if TYPE_CHECKING:
    import moderngl

REQUIRED_GL = 330
# The README names the same packages (tests/test_readme.py checks it).
SYSTEM_PACKAGES = "libegl1 libegl-mesa0 libgl1-mesa-dri"
_INSTALL_HINT = (f"install Mesa's EGL/GL drivers (Debian/Ubuntu: apt-get install "
                 f"{SYSTEM_PACKAGES}) or run on a machine with a GPU driver")

_offscreen: moderngl.Context | None = None


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def offscreen_context() -> moderngl.Context:
    """The shared headless OpenGL 3.3+ context, created on the first call.

    Returns
    -------
    moderngl.Context

    Raises
    ------
    GLUnavailableError
        When EGL or OpenGL 3.3 core is missing, with what to install.
    """
    global _offscreen
    if _offscreen is not None:
        return _offscreen
    import moderngl

    backend = os.environ.get("TAMGEN_GL_BACKEND", "egl")
    try:
        ctx = moderngl.create_standalone_context(backend=backend, require=REQUIRED_GL)
    except Exception as exc:  # glcontext raises bare Exceptions of many kinds
        raise GLUnavailableError(
            f"no OpenGL 3.3 context through {backend.upper()} ({_one_line(exc)}); "
            + _INSTALL_HINT) from None
    if ctx.version_code < REQUIRED_GL:
        version = ctx.info.get("GL_VERSION", ctx.version_code)
        ctx.release()
        raise GLUnavailableError(f"OpenGL {version} found, 3.3 or later is needed; "
                                 + _INSTALL_HINT)
    _offscreen = ctx
    return ctx


def flush(ctx: moderngl.Context) -> None:
    """Hand the commands queued so far to the driver without waiting for them (glFlush).

    A software rasteriser (llvmpipe) only starts drawing a frame when it is
    flushed; flushing after the mesh lets it rasterise while the CPU works on
    the frame's lines.  moderngl has ``finish`` but no flush, so the function
    comes from the context's own loader; a context without one skips the hint.
    """
    function = _flushes.get(ctx)
    if function is None:
        function = gl_function(ctx, "glFlush", ()) or _no_flush
        _flushes[ctx] = function
    function()


def _no_flush() -> None:
    pass


_flushes: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # per context


def gl_function(ctx: moderngl.Context, name: str, argtypes: tuple) -> Any | None:
    """An OpenGL entry point moderngl does not wrap, from the context's own loader.

    Parameters
    ----------
    ctx : moderngl.Context
    name : str
        The GL function, e.g. ``"glTexSubImage3D"``.
    argtypes : tuple of ctypes types
        Its parameters (it returns nothing).

    Returns
    -------
    callable or None
        None when the context has no loader that knows the function.
    """
    import ctypes

    loader = getattr(getattr(ctx, "mglo", None), "_context", None)
    try:
        address = loader.load(name) if loader is not None else 0
    except Exception:  # a loader of another kind
        address = 0
    return ctypes.CFUNCTYPE(None, *argtypes)(address) if address else None


def max_samples(ctx: moderngl.Context, wanted: int) -> int:
    """The multisample count to use: ``wanted`` clamped to what the driver allows."""
    if wanted <= 1:
        return 0
    allowed = int(ctx.max_samples)
    samples = 1
    while samples * 2 <= min(wanted, allowed):
        samples *= 2
    return samples if samples > 1 else 0


def window_context(width: int, height: int, title: str,
                   samples: int = 4) -> tuple[Any, moderngl.Context]:
    """Open a GLFW window with an OpenGL 3.3 core context and wrap it.

    Parameters
    ----------
    width, height : int
        Window size in screen coordinates.
    title : str
        Window title.
    samples : int
        Multisamples of the window's framebuffer (hint only).

    Returns
    -------
    window, ctx
        The GLFW window handle and a moderngl context current on it.

    Raises
    ------
    GLUnavailableError
        When there is no display or no OpenGL 3.3 for windows.
    """
    try:
        import glfw
    except ImportError as exc:  # the wheel bundles libglfw; a missing one means a broken env
        raise GLUnavailableError(f"the GLFW library cannot be loaded ({_one_line(exc)}); "
                                 "reinstall tamgen (`pip install glfw`)") from None
    import moderngl

    errors: list[str] = []
    glfw.set_error_callback(lambda code, msg: errors.append(
        msg.decode() if isinstance(msg, bytes) else str(msg)))
    no_display = ("no display: set DISPLAY, or run under Xvfb "
                  "(`xvfb-run -a tamgen view ...`, Debian package xvfb), "
                  "or use `tamgen render` for pictures")
    if not glfw.init():
        raise GLUnavailableError(f"cannot open a window ({'; '.join(errors) or 'GLFW init'}); "
                                 + no_display)
    glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)
    glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
    glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
    glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
    glfw.window_hint(glfw.SAMPLES, samples)
    window = glfw.create_window(width, height, title, None, None)
    if not window:
        glfw.terminate()
        raise GLUnavailableError("cannot open an OpenGL 3.3 core window ("
                                 + ("; ".join(errors) or "unknown GLFW error") + "); "
                                 + _INSTALL_HINT)
    glfw.make_context_current(window)
    glfw.swap_interval(0)
    try:
        ctx = moderngl.create_context(require=REQUIRED_GL)
    except Exception as exc:
        glfw.destroy_window(window)
        glfw.terminate()
        raise GLUnavailableError(f"the window has no OpenGL 3.3 ({_one_line(exc)}); "
                                 + _INSTALL_HINT) from None
    return window, ctx
