"""What `tamgen author` starts with: the first controls and model (`--pack`, `--mesh`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any


def first_controls(session: Any, pack: str | None, mesh: str) -> dict[str, Any]:
    """The page's first controls and model, from ``--pack`` and ``--mesh``.

    A pack made by ``tamgen generate`` gives its preset, seed and parameters (and
    its stroke image, kept as an upload), so the page remakes it byte for byte; a
    mesh file named on the command line is read from its path (the user named it).
    """
    from tamgen.render.mesh.meshes import orient, resolve_mesh
    from tamgen.render.mesh.models import list_models

    from ..bundled import resolve_pack
    from ..messages import warn
    from ..pack import STROKE_IMAGE_NAME, load_pack
    from ..params import PRESETS

    controls: dict[str, Any] = {"preset": "pencil", "seed": 0, "values": {}}
    if pack is not None:
        loaded = load_pack(resolve_pack(pack))
        manifest = loaded.manifest
        params = manifest.get("params")
        if manifest.get("preset") in PRESETS and isinstance(params, dict):
            values = {k: v for k, v in params.items() if k != "stroke_image"}
            controls = {"preset": manifest["preset"], "seed": int(manifest.get("seed", 0)),
                        "values": values}
            if params.get("style") == "image":
                data = loaded.attachments.get(STROKE_IMAGE_NAME)
                if data is None:
                    warn(f"{pack} names a stroke image it does not carry; starting from the "
                         "preset's strokes")
                    controls["values"].pop("style", None)
                else:
                    stroke = session.add_stroke(data, STROKE_IMAGE_NAME)
                    controls["stroke"] = stroke["id"]
                    controls["stroke_info"] = stroke
        else:
            warn(f"{pack} records no generator parameters (a hand-made pack?); starting from "
                 "the pencil preset")
    if mesh in list_models():
        mesh_id = f"model-{mesh}"
    else:
        data = resolve_mesh(mesh)  # the user named this file on the command line
        mesh_id = "file-" + Path(mesh).name
        session.meshes[mesh_id] = orient(data, "y")
    return {"controls": controls, "mesh": mesh_id}
