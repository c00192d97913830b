"""OpenGL plumbing: the one place a GL context is made, and programs compiled from shader files.

* :mod:`.context`: the shared offscreen EGL context and the window's context,
  with a one-line error naming the system packages when GL is missing;
* :mod:`.programs`: ``build_program(ctx, "sketch", defines)`` from
  ``shaders/sketch.vert`` + ``.frag`` (text and ``#include`` from :mod:`tamgen.shaders`);
* :mod:`.program_set`: several programs driven as one (surface mode's layer counts).

It imports nothing of the previewer above it.
"""
