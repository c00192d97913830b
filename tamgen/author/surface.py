"""Surface texture coordinates for the author page, in the format the previewer draws them.

The web export does not carry ``--uv surface`` yet, so the author server sends
the page what :class:`tamgen.render.surface.SurfaceDraw` uploads to the GPU:
the mesh's lapped-texture coordinates (:func:`tamgen.render.surface.surface_map`,
cached on disk) as one vertex per face corner, with each face's patch layers
ordered and counted by :func:`tamgen.render.surface.layers.visible_layers` and
the faces grouped by that count, one draw call per group (``SURFACE_LAYERS``).
Kept apart from the viewer's own code (``assets/surface.js`` draws it) so that
it can give way to the web export's surface mode when that lands.
"""

from __future__ import annotations

import json
import math
import struct
from typing import Any

import numpy as np

# Arrays per corner, as the sketch shader's SURFACE_UV inputs name them.
COLUMNS = (("in_position", 3), ("in_normal", 3), ("in_uv0", 2), ("in_uv1", 2), ("in_uv2", 2),
           ("in_distance", 3), ("in_color", 3))


def surface_body(mesh: Any) -> bytes:
    """The mesh's surface-coordinate vertices, as the page's surface.js reads them.

    A little-endian ``uint32`` header length, the JSON header (``columns``:
    name -> [offset, components]; ``groups``: [layers, first vertex, count];
    ``vertices``), then float32 arrays, 4-byte aligned.
    """
    from tamgen.render.mesh.normals import shading_mesh
    from tamgen.render.surface import surface_map
    from tamgen.render.surface.lapped import LAYERS
    from tamgen.render.surface.layers import fray, visible_layers

    smap = surface_map(mesh)
    data = smap.mesh
    shaded = shading_mesh(data)
    corner_normals = shaded.normals[shaded.faces.reshape(-1)].reshape(-1, 3, 3)
    distance = fray(smap.distance, smap.patch, data.positions[data.faces])
    layer_order, counts = visible_layers(distance, smap.patch)
    order = np.argsort(counts, kind="stable")
    layer_order, counts = layer_order[order], counts[order]
    corners = data.faces[order]
    n = 3 * len(order)
    corner_layers = np.repeat(layer_order[:, None, :], 3, axis=1)
    layer_uv = np.take_along_axis(smap.uv[order], corner_layers[..., None], axis=2)
    layer_uv = layer_uv.reshape(n, LAYERS, 2)
    layer_distance = np.take_along_axis(distance[order], corner_layers, axis=2).reshape(n, LAYERS)
    colors = data.colors if data.colors is not None else \
        np.ones((len(data.positions), 3), np.float32)
    arrays = {
        "in_position": data.positions[corners].reshape(n, 3),
        "in_normal": corner_normals[order].reshape(n, 3),
        "in_uv0": layer_uv[:, 0], "in_uv1": layer_uv[:, 1], "in_uv2": layer_uv[:, 2],
        "in_distance": layer_distance,
        "in_color": colors[corners].reshape(n, 3),
    }
    ends = np.searchsorted(counts, np.arange(1, LAYERS + 1), side="right")
    starts = np.concatenate([[0], ends[:-1]])
    groups = [[k + 1, 3 * int(a), 3 * int(b - a)]
              for k, (a, b) in enumerate(zip(starts, ends)) if b > a]
    blobs, columns, offset = [], {}, 0
    for name, width in COLUMNS:
        blob = np.ascontiguousarray(arrays[name], dtype="<f4").tobytes()
        columns[name] = [offset, width]
        blobs.append(blob)
        offset += len(blob)
    head = {"vertices": n, "groups": groups, "columns": columns,
            "patches": smap.n_patches, "estimated": smap.estimated,
            "has_color": data.colors is not None}
    text = json.dumps(head, separators=(",", ":")).encode("utf-8")
    text += b" " * ((-(4 + len(text))) % 4)
    return struct.pack("<I", len(text)) + text + b"".join(blobs)


def surface_uniforms(pack: Any) -> dict[str, Any]:
    """The pack's surface uniforms, as the previewer sets them (Scene._surface_uniforms)."""
    from tamgen.render.surface.lapped import BLEND_WIDTH
    from tamgen.render.surface.layers import BORDER_SOFT
    from tamgen.render.surface.mapping import default_tiles, first_hatch_angle

    angle = math.radians(first_hatch_angle(pack))
    return {"u_uv_scale": 0.5 * default_tiles(pack.sizes[0]),
            "u_hatch_axis": [math.cos(angle), math.sin(angle)],
            "u_blend": BLEND_WIDTH, "u_border_soft": BORDER_SOFT}
