"""A pack on a mesh as a binary glTF 2.0 asset, with the hatching's surface coordinates.

::

    from tamgen.render.gltf import write_glb
    result = write_glb("pencil", "goblet", "goblet.glb")          # lapped surface coordinates
    write_glb("pencil", "scan.ply", "scan.glb", up="z", uv="surface", tiles=4)

The asset (:mod:`tamgen.render.gltf.asset` describes its layout) carries the
mesh as the previewer's surface mode draws it, the pack's own mip chain and
its measured tones in the vendor extension ``TAMGEN_hatching``; any glTF
viewer shows the mesh with a plain material, and the three.js plugin of a
web export (``tam-gltf.js``) draws the hatching.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .asset import EXTENSION, GENERATOR, UV_MODES, GltfAsset, GltfOptions, build_asset
from .glb import accessor_array, read_glb, view_bytes

SUFFIX = ".glb"


@dataclass
class GltfResult:
    """What :func:`write_glb` wrote."""

    path: Path
    bytes: int
    faces: int
    vertices: int
    source_faces: int
    notes: list[str] = field(default_factory=list)


def n_steps(pack: Any) -> int:
    """Progress steps of :func:`write_glb`: the surface map's, then one per image."""
    from tamgen.export.packed_rgb import n_images

    from ..surface.mapping import STAGES

    return STAGES + n_images(pack.n_tones) * pack.n_levels


def prepare(mesh: Any, up: str = "y") -> Any:
    """A mesh (file, bundled model name, trimesh or MeshData) as the previewer prepares it."""
    from ..mesh.meshes import check_up, orient, resolve_mesh

    return orient(resolve_mesh(mesh), check_up(up))


def write_glb(pack: Any, mesh: Any, out: str | os.PathLike, *, uv: str = "surface",
              direction: Any = "curvature", tiles: float | None = None,
              smooth_angle: float | None = None, up: str = "y", force: bool = False,
              progress: Any = None) -> GltfResult:
    """Write ``pack`` on ``mesh`` as a ``.glb`` file.

    Parameters
    ----------
    pack : Pack, path-like or str
        A pack, its folder or a bundled pack's name.
    mesh : MeshData, trimesh.Trimesh, path-like or str
        Any mesh ``tamgen render`` reads, or a bundled model's name.
    out : path-like
        The file to create.
    uv : {"surface", "mesh"}
        Lapped surface coordinates along a direction field, or the mesh's own UVs.
    direction, tiles, smooth_angle, up
        As ``tamgen render``'s options of the same names.
    force : bool
        Replace an existing ``out`` that tamgen wrote.
    progress : Progress, optional
        Advanced :func:`n_steps` times.

    Returns
    -------
    GltfResult

    Raises
    ------
    TamgenError
        One line for the user's mistakes (existing output, unreadable mesh,
        a mesh without faces, ``uv="mesh"`` without UVs); nothing is written.
    """
    import errno

    from tamgen.atomic import atomic_file, check_target
    from tamgen.errors import TamgenError
    from tamgen.export import resolve, validate

    from ..errors import RenderError
    from ..mesh.normals import check_smooth_angle
    from ..surface.direction_field import parse_direction

    out = Path(out)
    # Refuse an existing output first, before the slow work (as every export does).
    check_target(out, force, folder=False)
    if uv not in UV_MODES:
        raise RenderError(f"unknown uv mode {uv!r}; choose surface or mesh")
    if smooth_angle is not None:
        try:
            smooth_angle = check_smooth_angle(smooth_angle)
        except ValueError as exc:
            raise RenderError(str(exc)) from None
    options = GltfOptions(uv=uv, direction=parse_direction(direction), tiles=tiles,
                          smooth_angle=smooth_angle, up=up)
    loaded = resolve(pack)
    validate(loaded)
    prepared = prepare(mesh, up)
    asset = build_asset(loaded, prepared, options,
                        progress=None if progress is None else progress.update)
    try:
        with atomic_file(out, force=force) as tmp:
            Path(tmp).write_bytes(asset.data)
    except OSError as exc:
        reason = exc.strerror or str(exc)
        fix = ("free some space or choose another output"
               if exc.errno in (errno.ENOSPC, errno.EDQUOT) else "choose another output")
        raise TamgenError(f"could not write {out} ({reason}); nothing was written, {fix}") \
            from None
    return GltfResult(path=out, bytes=len(asset.data), faces=asset.faces,
                      vertices=asset.vertices, source_faces=asset.source_faces,
                      notes=asset.notes)


__all__ = ["EXTENSION", "GENERATOR", "SUFFIX", "UV_MODES", "GltfAsset", "GltfOptions",
           "GltfResult", "accessor_array", "build_asset", "n_steps", "prepare", "read_glb",
           "view_bytes", "write_glb"]
