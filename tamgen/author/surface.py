"""Surface texture coordinates for the author page: the web export's own records.

The page draws ``--uv surface`` with the web viewer's own surface mode: the
mesh's lapped-texture coordinates as :func:`tamgen.render.web.export.surface_record`
writes them (the previewer's arrays, :func:`tamgen.render.surface.surface_map`
cached on disk), and per pack the previewer's default tiles and first hatch angle.
"""

from __future__ import annotations

from typing import Any


def surface_json(mesh: Any) -> dict[str, Any]:
    """A mesh's surface coordinates as the viewer reads them in a mesh record's ``surface``."""
    from tamgen.render.web.export import surface_record

    return surface_record(mesh)


def surface_fields(pack: Any) -> dict[str, Any]:
    """What a pack record carries for surface coordinates (as the web export's pack_record)."""
    from tamgen.render.surface.mapping import default_tiles, first_hatch_angle

    return {"surface_tiles": default_tiles(pack.sizes[0]), "hatch_angle": first_hatch_angle(pack)}


def surface_constants() -> dict[str, Any]:
    """The viewer's surface-mode constants the page's data carries (as the web export's)."""
    from tamgen.render.web.export import surface_constants as constants

    return constants()
