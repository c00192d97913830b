"""Meshes for the previewer: read with trimesh, centred, scaled and flattened to arrays.

Everything the GPU and the edge table need is copied into a :class:`MeshData`
so that a caller's trimesh object is never modified.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import sys
import warnings
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from tamgen.documents import readable_name
from tamgen.signals import import_holding_interrupts

from ..errors import MeshError, MeshNotFoundError, MeshWarning
from . import normals as shading
from .data import MeshData

if TYPE_CHECKING:
    import trimesh

MESH_SUFFIXES = (".obj", ".ply", ".stl", ".off", ".glb", ".gltf")

# Which model axis points up on screen.  The previewer draws +y up, as glTF's
# spec fixes; scans and CAD files (STL, many PLYs) are often +z up.
UP_AXES = ("y", "z", "x", "-y", "-z", "-x")
_UP_ROTATIONS = {  # proper rotations (det +1) taking the named axis to +y
    "y": ((1, 0, 0), (0, 1, 0), (0, 0, 1)),
    "-y": ((1, 0, 0), (0, -1, 0), (0, 0, -1)),
    "z": ((1, 0, 0), (0, 0, 1), (0, -1, 0)),
    "-z": ((1, 0, 0), (0, 0, -1), (0, 1, 0)),
    "x": ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
    "-x": ((0, 1, 0), (-1, 0, 0), (0, 0, 1)),
}


def _visual_arrays(geom: trimesh.Trimesh) -> tuple[np.ndarray | None, np.ndarray | None]:
    """(uv, colours) of one geometry, either may be None."""
    visual = getattr(geom, "visual", None)
    n = len(geom.vertices)
    uv = colors = None
    if visual is None:
        return None, None
    kind = getattr(visual, "kind", None)
    if kind == "texture":
        raw_uv = getattr(visual, "uv", None)
        if raw_uv is not None and len(raw_uv) == n:
            uv = np.asarray(raw_uv, dtype=np.float32)[:, :2]
        material = getattr(visual, "material", None)
        main = _material_color(material)
        if main is not None:
            colors = np.tile(np.asarray(main, dtype=np.float32)[:3] / 255.0, (n, 1))
    elif kind == "vertex":
        vc = np.asarray(visual.vertex_colors)
        if len(vc) == n:
            colors = vc[:, :3].astype(np.float32) / 255.0
    return uv, colors


def _material_color(material: object) -> np.ndarray | None:
    """The colour a textured geometry's material states, or None where it states none.

    trimesh fills a missing one with its placeholder grey (102, 102, 102), which
    is no colour of the model's: with a base-colour texture that grey would
    darken it.  glTF multiplies the texture by ``baseColorFactor`` only when
    given; an OBJ's ``Kd`` beside a ``map_Kd`` is ignored, as Blender's importer
    does (exporters write a nominal 0.8 or trimesh's 0.4 there).
    """
    if material is None:
        return None
    if hasattr(material, "baseColorFactor"):  # glTF's PBR material
        if material.baseColorFactor is not None:
            return np.asarray(material.main_color)
        if getattr(material, "baseColorTexture", None) is not None:
            return None
    elif getattr(material, "image", None) is not None:  # OBJ/MTL with map_Kd
        return None
    main = getattr(material, "main_color", None)
    return None if main is None else np.asarray(main)


def _base_color_image(geom: trimesh.Trimesh) -> np.ndarray | None:
    """The base-colour texture of a textured geometry as (H, W, 3) uint8, else None."""
    visual = getattr(geom, "visual", None)
    if getattr(visual, "kind", None) != "texture" or getattr(visual, "uv", None) is None:
        return None
    material = getattr(visual, "material", None)
    # glTF PBR materials keep it as baseColorTexture, OBJ/MTL ones as image.
    image = getattr(material, "baseColorTexture", None) or getattr(material, "image", None)
    if image is None:
        return None
    return np.asarray(image.convert("RGB"), dtype=np.uint8)


def _geometries(loaded: object, label: str) -> list[trimesh.Trimesh]:
    trimesh = import_holding_interrupts("trimesh")

    if isinstance(loaded, trimesh.Scene):
        # dump() applies every node's transform; meshes are kept apart so each
        # keeps its own material colour.
        geoms = [g for g in loaded.dump(concatenate=False) if isinstance(g, trimesh.Trimesh)]
    elif isinstance(loaded, trimesh.Trimesh):
        geoms = [loaded]
    elif isinstance(loaded, list | tuple):
        geoms = [g for g in loaded if isinstance(g, trimesh.Trimesh)]
    else:
        geoms = []
    if not geoms:
        raise MeshError(f"{label} holds no triangle mesh (only points or lines?); "
                        "give a file with faces")
    return geoms


def read_mesh_file(path: str | os.PathLike) -> list[trimesh.Trimesh]:
    """Read a mesh file with trimesh; every failure becomes one :class:`MeshError` line."""
    trimesh = import_holding_interrupts("trimesh")

    path = Path(path)
    if not path.exists():
        raise MeshNotFoundError(f"mesh {path} does not exist; give a mesh file or a bundled "
                                "model (see `tamgen models`)")
    if path.is_dir():
        raise MeshError(f"{path} is a folder; give a mesh file ({', '.join(MESH_SUFFIXES)})")
    if path.stat().st_size == 0:
        raise MeshError(f"mesh {path} is empty; re-export it")
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            loaded = trimesh.load(str(path), process=True)
        for w in caught:
            if not issubclass(w.category, RuntimeWarning):
                warnings.warn(w.message, w.category, stacklevel=2)
        if any(issubclass(w.category, RuntimeWarning) for w in caught):
            # trimesh merges vertices on a 1e-8 grid in int64: coordinates beyond about
            # 1e10 overflow it (numpy's "invalid value encountered in cast"), and vertices
            # could merge wrongly.  prepare() normalises the raw file instead.
            loaded = trimesh.load(str(path), process=False)
    except Exception as exc:  # trimesh's loaders raise anything from ValueError to KeyError
        detail = " ".join(str(exc).split())[:160] or type(exc).__name__
        if isinstance(exc, ImportError):
            # trimesh reports a file it cannot decode through the optional module it
            # would have tried next ("No module named 'charset_normalizer'").
            detail = "not text or binary that any mesh reader understands"
        raise MeshError(f"cannot read mesh {path} ({detail}); check the file or re-export it "
                        f"as one of {', '.join(MESH_SUFFIXES)}") from None
    geoms = _geometries(loaded, f"mesh {path}")
    if not sum(len(g.faces) for g in geoms) and _has_non_finite(path):
        # trimesh drops faces on NaN or infinite vertices while loading: say why none are left.
        raise MeshError(f"every face of mesh {path} has a vertex with a NaN or infinite "
                        "coordinate; fix those vertices or re-export the mesh")
    return geoms


def _has_non_finite(path: Path) -> bool:
    """Whether the file's own faces, read without trimesh's clean-up, use a non-finite vertex."""
    import trimesh

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            raw = _geometries(trimesh.load(str(path), process=False), str(path))
    except Exception:  # the processed read worked; this one is only for the message
        return False
    for geom in raw:
        verts, faces = np.asarray(geom.vertices), np.asarray(geom.faces, dtype=np.int64)
        if len(faces) and not np.isfinite(verts[faces.ravel()]).all():
            return True
    return False


def _has_area(positions: np.ndarray, faces: np.ndarray, chunk: int = 1 << 18) -> bool:
    """Whether any face has an area (looked for a chunk at a time: usually the first)."""
    for start in range(0, len(faces), chunk):
        p = positions[faces[start:start + chunk]]
        if np.any(np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1) > 1e-12):
            return True
    return False


def prepare(geoms: trimesh.Trimesh | list[trimesh.Trimesh], name: str = "mesh") -> MeshData:
    """Concatenate, clean and normalise trimesh geometry into :class:`MeshData`.

    Parameters
    ----------
    geoms : trimesh.Trimesh or list of trimesh.Trimesh
        Not modified.
    name : str
        Shown in messages and window titles.

    Returns
    -------
    MeshData
        Centred on its bounding-box centre and scaled into the unit sphere.
    """
    if not isinstance(geoms, list | tuple):
        geoms = [geoms]
    pos_parts, nrm_parts, face_parts, uv_parts, col_parts = [], [], [], [], []
    textures = []
    offset = 0
    non_finite = 0  # faces dropped for a NaN or infinite vertex
    for geom in geoms:
        verts = np.asarray(geom.vertices, dtype=np.float64)
        faces = np.asarray(geom.faces, dtype=np.int64).reshape(-1, 3)
        if len(verts) == 0 or len(faces) == 0:
            continue
        if faces.min() < 0 or faces.max() >= len(verts):
            raise MeshError(f"{name} has faces that index missing vertices; re-export it")
        face_ok = np.isfinite(verts).all(axis=1)[faces].all(axis=1)
        non_finite += int((~face_ok).sum())
        faces = faces[face_ok]
        normals = _carried_normals(geom)
        uv, colors = _visual_arrays(geom)
        textures.append(_base_color_image(geom))
        visual = getattr(geom, "visual", None)
        if getattr(visual, "kind", None) == "face" and len(visual.face_colors) == len(face_ok):
            # Face colours stay exact: every face gets its own three vertices
            # (normals and the edge table work on the mesh re-welded by position).
            face_rgb = np.asarray(visual.face_colors)[face_ok, :3].astype(np.float32) / 255.0
            flat = faces.ravel()
            verts = verts[flat]
            normals = None if normals is None else normals[flat]
            uv = None if uv is None else uv[flat]
            colors = np.repeat(face_rgb, 3, axis=0)
            faces = np.arange(len(flat), dtype=np.int64).reshape(-1, 3)
        pos_parts.append(verts)
        nrm_parts.append(normals)
        face_parts.append(faces + offset)
        uv_parts.append(uv)
        col_parts.append(colors)
        offset += len(verts)
    if not face_parts or sum(len(f) for f in face_parts) == 0:
        if non_finite:
            raise MeshError(f"every face of {name} has a vertex with a NaN or infinite "
                            "coordinate; fix those vertices or re-export the mesh")
        raise MeshError(f"{name} has no faces; give a mesh with triangles")
    if non_finite:
        warnings.warn(MeshWarning(f"{name}: dropped {non_finite} faces whose vertices have NaN "
                                  "or infinite coordinates"), stacklevel=2)

    positions = np.concatenate(pos_parts)
    faces = np.concatenate(face_parts)
    used = np.zeros(len(positions), dtype=bool)
    used[faces.ravel()] = True
    lo = positions[used].min(axis=0)
    hi = positions[used].max(axis=0)
    centre = (lo + hi) / 2.0
    # Measured in units of the largest offset, so that 1e200 coordinates do not overflow.
    offsets = positions[used] - centre
    span = float(np.abs(offsets).max())
    radius = span * float(np.sqrt(((offsets / span) ** 2).sum(axis=1).max())) if span else 0.0
    if not np.isfinite(radius) or radius <= 0.0:
        raise MeshError(f"{name} has no extent (all vertices at one point); check the file")
    positions = np.where(np.isfinite(positions), (positions - centre) / radius, 0.0)
    if not _has_area(positions, faces):
        # Collinear or repeated-index triangles only: nothing has a side to face the light.
        raise MeshError(f"{name} has no triangle with an area (every face is collinear or "
                        "repeats a corner); check the file or re-export it")

    positions = positions.astype(np.float32)
    oriented, normals, given = _orient_and_smooth(positions, faces, pos_parts, nrm_parts, name)

    uv = None
    if any(u is not None for u in uv_parts):
        uv = np.concatenate([u if u is not None else np.zeros((len(p), 2), np.float32)
                             for u, p in zip(uv_parts, pos_parts, strict=True)])
    colors = None
    if any(c is not None for c in col_parts):
        colors = np.concatenate([c if c is not None else np.ones((len(p), 3), np.float32)
                                 for c, p in zip(col_parts, pos_parts, strict=True)])
    return MeshData(
        positions=np.ascontiguousarray(positions, dtype=np.float32),
        normals=np.ascontiguousarray(normals, dtype=np.float32),
        faces=np.ascontiguousarray(oriented.faces, dtype=np.uint32),
        uv=None if uv is None else np.ascontiguousarray(uv, dtype=np.float32),
        colors=None if colors is None else np.ascontiguousarray(colors, dtype=np.float32),
        name=name,
        normals_given=given,
        topology=oriented.topology,
        base_color=_one_texture(textures),
    )


def _carried_normals(geom: trimesh.Trimesh) -> np.ndarray | None:
    """The vertex normals a geometry carries (read from its file or set on it), or None.

    trimesh keeps loaded or assigned normals in its cache and computes smooth
    ones on first access, so the cache is asked without computing.  (A
    trimesh object whose ``vertex_normals`` were read before carries those.)
    """
    cache = getattr(getattr(geom, "_cache", None), "cache", None)
    if not isinstance(cache, dict) or "vertex_normals" not in cache:
        return None
    normals = np.asarray(cache["vertex_normals"], dtype=np.float64)
    if normals.shape != (len(geom.vertices), 3):
        return None
    return normals


def _orient_and_smooth(positions: np.ndarray, faces: np.ndarray, pos_parts: list,
                       nrm_parts: list, name: str) -> tuple[shading.Orientation, np.ndarray,
                                                           np.ndarray | None]:
    """Flip inside-out shells (with a warning) and settle every vertex's normal.

    Returns the orientation (faces and topology), unit normals and which
    vertices carry their own (``None`` when none do).
    """
    topo = shading.build_topology(positions, faces)
    oriented = shading.orient(positions, faces, topo)
    if oriented.inverted:
        shells = len(oriented.topology.open_shell)
        what = (f"{name} is inside out (negative volume); flipped its faces" if shells == 1
                else f"{oriented.inverted} of the {shells} pieces of {name} are inside out "
                "(negative volume); flipped their faces")
        warnings.warn(f"{what} to face outward", MeshWarning, stacklevel=2)
    topo = oriented.topology
    normals = shading.vertex_normals(oriented.faces, topo, len(positions))
    given = np.zeros(len(positions), dtype=bool)
    start = 0
    for part, carried in zip(pos_parts, nrm_parts, strict=True):
        stop = start + len(part)
        if carried is not None:
            size = np.linalg.norm(carried, axis=1)
            ok = np.isfinite(size) & (size > 1e-12)
            given[start:stop] = ok
            normals[start:stop][ok] = carried[ok] / size[ok, None]
        start = stop
    if given.any():
        normals = shading.agree_with_winding(oriented.faces, topo, normals, given)
    normals[~normals.any(axis=1)] = (0.0, 0.0, 1.0)  # unused or zero-area: any unit vector
    return oriented, normals, (given if given.any() else None)


def _one_texture(textures: list[np.ndarray | None]) -> np.ndarray | None:
    """The mesh's base-colour texture when every part shares one (the GPU binds one)."""
    found = [t for t in textures if t is not None]
    if not found or len(found) != len(textures):
        return None
    first = found[0]
    return first if all(t.shape == first.shape and np.array_equal(t, first) for t in found) \
        else None


def check_up(up: str) -> str:
    """``up`` if it names an axis of :data:`UP_AXES`, else a ValueError saying which do."""
    if up not in _UP_ROTATIONS:
        raise ValueError(f"up must be one of {', '.join(UP_AXES)}, not {up!r}")
    return up


def orient(mesh: MeshData, up: str) -> MeshData:
    """A copy of ``mesh`` turned so that its axis ``up`` points up (+y).

    Parameters
    ----------
    mesh : MeshData
        Not modified.
    up : {"y", "z", "x", "-y", "-z", "-x"}
        The model axis that is up: ``"y"`` for glTF and most game assets,
        ``"z"`` for most scans and CAD exports.

    Returns
    -------
    MeshData
        ``mesh`` itself for ``"y"``; otherwise a rotated copy (a proper
        rotation, so winding and facing are kept).
    """
    check_up(up)
    if up == "y":
        return mesh
    rot = np.array(_UP_ROTATIONS[up], dtype=np.float32)
    topology = None if mesh.topology is None else mesh.topology.rotated(rot)
    return replace(mesh, positions=np.ascontiguousarray(mesh.positions @ rot.T),
                   normals=np.ascontiguousarray(mesh.normals @ rot.T), topology=topology)


def resolve_mesh(spec: object) -> MeshData:
    """A mesh from a :class:`MeshData`, a trimesh object, a file path or a model name.

    Parameters
    ----------
    spec : MeshData, trimesh.Trimesh, trimesh.Scene, str or path-like
        A bare word (no folder, no suffix) that is not an existing file is
        looked up among the bundled models.

    Returns
    -------
    MeshData
    """
    if isinstance(spec, MeshData):
        return spec
    if isinstance(spec, str | os.PathLike):
        path = Path(spec)
        # A bare word (no folder, no suffix) that is not a file is a model name.
        bare = isinstance(spec, str) and not path.suffix and os.sep not in spec \
            and "/" not in spec
        if bare and not path.exists():
            return bundled_model(spec)
        return prepare(read_mesh_file(path), name=readable_name(path.name))
    # A trimesh object comes from a caller who imported trimesh already.
    trimesh = sys.modules.get("trimesh")
    if trimesh is not None and isinstance(spec, trimesh.Scene | trimesh.Trimesh):
        return prepare(_geometries(spec, "the mesh"), name="mesh")
    raise MeshError(f"cannot use a {type(spec).__name__} as a mesh; "
                    "give a file path, a model name or a trimesh.Trimesh")


_TOPOLOGY_FIELDS = ("tri", "unit", "angles", "first", "second", "unpaired", "shell",
                    "open_shell")
_OPTIONAL_FIELDS = ("uv", "colors", "normals_given", "base_color")


def bundled_model(name: str) -> MeshData:
    """The bundled model ``name``, prepared: read from the cache, or built once.

    Building one takes trimesh (about a second to import, and the model's own
    construction); the prepared arrays are cached under ``$XDG_CACHE_HOME/tamgen``,
    keyed by the code that builds them and trimesh's version, so a later run
    draws it without importing trimesh.

    Raises
    ------
    MeshError
        For an unknown name, listing the known ones.
    """
    from tamgen import cache

    from . import models

    if name not in models.list_models():
        models.load_model(name)  # raises the MeshError that lists the models
    # What a prepared model depends on: the code that builds and prepares it (this
    # package: the models' shapes, welding, normals, preparation).
    digest = hashlib.sha256()
    for source in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(source.read_bytes())
    key = cache.cache_key("model", "1", {}, {"name": name, "code": digest.hexdigest(),
                                             "trimesh": installed_version("trimesh")})
    stored = cache.load(key)
    if stored is not None:
        with contextlib.suppress(KeyError, ValueError, TypeError):
            return _from_arrays(name, stored)
    mesh = prepare(models.load_model(name), name=name)
    cache.store(key, _to_arrays(mesh))
    return mesh


def installed_version(package: str) -> str:
    """``importlib.metadata.version(package)``, read without importing importlib.metadata.

    That import (email, csv and more) costs 20-100 ms, more than reading a cached
    model: the version is the ``Version:`` header of the one dist-info folder beside
    the package.  Anything else (no such folder, several) asks importlib.metadata.
    """
    import importlib.util

    spec = importlib.util.find_spec(package)
    if spec is not None and spec.origin:
        infos = list(Path(spec.origin).parent.parent.glob(f"{package}-*.dist-info"))
        if len(infos) == 1:
            with contextlib.suppress(OSError, UnicodeDecodeError):
                for line in (infos[0] / "METADATA").read_text(encoding="utf-8").splitlines():
                    if not line:
                        break  # the headers end at the first blank line
                    if line.startswith("Version:"):
                        return line.partition(":")[2].strip()
    from importlib import metadata

    return metadata.version(package)


def _to_arrays(mesh: MeshData) -> dict[str, np.ndarray]:
    arrays = {"positions": mesh.positions, "normals": mesh.normals, "faces": mesh.faces}
    arrays.update({f: getattr(mesh, f) for f in _OPTIONAL_FIELDS
                   if getattr(mesh, f) is not None})
    if mesh.topology is not None:
        arrays["topology.n_points"] = np.array(mesh.topology.n_points, np.int64)
        arrays.update({f"topology.{f}": getattr(mesh.topology, f) for f in _TOPOLOGY_FIELDS})
    return arrays


def _from_arrays(name: str, arrays: dict[str, np.ndarray]) -> MeshData:
    """A :class:`MeshData` from :func:`_to_arrays`'s arrays (KeyError if one is missing)."""
    from .data import Topology

    topology = None
    if "topology.n_points" in arrays:
        topology = Topology(n_points=int(arrays["topology.n_points"]),
                            **{f: arrays[f"topology.{f}"] for f in _TOPOLOGY_FIELDS})
    return MeshData(positions=arrays["positions"], normals=arrays["normals"],
                    faces=arrays["faces"], name=name, topology=topology,
                    **{f: arrays.get(f) for f in _OPTIONAL_FIELDS})
