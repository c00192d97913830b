"""The web export: a WebGL2 viewer page of packs on meshes, and a three.js material.

It owns ``tamgen export --format web``: the page's data (packs in the
packed-rgb layout, meshes with their edge tables), the previewer's shaders
translated to GLSL ES (:mod:`.glsl_es`) and the page's own scripts
(``assets/``: viewer.js, chains.js, tam-material.js, the vendored three.js).

It may import the core (``tamgen``: packs, the export formats it shares
the layout with) and the previewer (meshes, edges, normals); nothing imports
it but the command line and the demo.

::

    from tamgen.render.web import export_web, read_web
    export_web("pencil", "pencil-web")        # open pencil-web/index.html
    images = read_web("pencil-web")           # images[t][m], like Pack.images
"""

from __future__ import annotations

from .export import WebContent, export_web, read_web, web_content, write_viewer

__all__ = ["WebContent", "export_web", "read_web", "web_content", "write_viewer"]
