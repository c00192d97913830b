"""The previewer as an application: the window, turntables, and scenes set up from options.

* :mod:`.configure`: a :class:`~tamgen.render.Scene` from the options
  ``tamgen render`` and ``tamgen view`` share (so both draw the same frame);
* :mod:`.outputs`: a frame written as PNG, turntable GIF or SVG, atomically;
* :mod:`.window`: ``tamgen view``'s GLFW window, keys, mouse and pack reload;
* :mod:`.turntable`: frames of a full orbit of the model or the light.

It sits above the rest of the previewer and its writers (SVG, web) and below
the command line (:mod:`tamgen.cli`), which alone imports it.
"""
