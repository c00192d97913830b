"""Errors of the previewer; each reaches the user as one line (see ``tamgen.cli.main``)."""

from __future__ import annotations

from tamgen.errors import InputNotFoundError, TamgenError


class RenderError(TamgenError):
    """Something the previewer cannot do with the given input; the message says the fix."""


class GLUnavailableError(RenderError):
    """No OpenGL 3.3+ context (offscreen or windowed) could be created."""


class MeshError(RenderError):
    """A mesh file or model name cannot be turned into triangles."""


class MeshNotFoundError(MeshError, InputNotFoundError):
    """The mesh file or bundled model named does not exist (a usage mistake, exit 2)."""


class MeshWarning(UserWarning):
    """A mesh was repaired on reading (e.g. an inside-out shell flipped); the CLI prints it."""
