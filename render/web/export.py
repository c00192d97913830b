"""``web``: a self-contained WebGL2 viewer of packs on meshes, plus a three.js material.

The folder opens from ``file://`` with no server, no build step and no
network: browsers refuse to let a page read local files (``fetch``) or feed
local images to WebGL, so the packs (packed-rgb PNGs, Praun's layout) and the
meshes (little-endian binary arrays) travel base64-encoded inside two classic
scripts.  Its files::

    index.html          the viewer page (assets/viewer.js draws it)
    viewer.js           WebGL2 viewer: sketch, toon, silhouettes, orbit, light
    tamgen-shaders.js   GLSL ES 3.00 generated from shaders/ at export time
    tamgen-data.js      the packs and meshes
    tam-material.js     ES module: a pack as a three.js material (shaders inside)
    tam-gltf.js         ES module: a GLTFLoader plugin for `tamgen export --format gltf` assets
    three-example.html  tam-material.js on a three.js scene (serve the folder over http)
    gltf-example.html   with --uv surface: a .glb through GLTFLoader + tam-gltf.js
    three/              three.js r170 (MIT), so the example needs no network
    manifest.json       what the folder holds

Shaders are never written by hand for the web: :mod:`tamgen.render.web.glsl_es`
translates the previewer's own files, so the page renders what the
previewer renders.
"""

from __future__ import annotations

import base64
import json
import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from tamgen.export.manifest import base_manifest, png_bytes, write_manifest
from tamgen.export.packed_rgb import n_images, pack_level
from tamgen.pack import Pack
from tamgen.progress import Progress

from . import glsl_es

if TYPE_CHECKING:
    from tamgen.render.mesh.data import MeshData

    from tamgen.threshold import ThresholdMap

FORMAT = "web"
ASSETS = "assets"
THREE_VERSION = "0.170.0"  # the vendored build in assets/three/
# Programs the page compiles; the test compiles every program in shaders/.
PAGE_PROGRAMS = ("sketch", "toon", "lines", "depth_copy")
# Copied as they are; index.html and tam-material.js are filled in.
STATIC_FILES = ("viewer.js", "chains.js", "three-example.html", "three-example.js",
                "tam-gltf.js", "three/three.module.min.js", "three/LICENSE")
# With surface coordinates (--uv surface), also the page that draws a tamgen .glb through
# three.js's GLTFLoader (r170, MIT) and tam-gltf.js (left out otherwise: 140 kB).
GLTF_FILES = ("gltf-example.html", "gltf-example.js", "three/addons/loaders/GLTFLoader.js",
              "three/addons/utils/BufferGeometryUtils.js")
DEFAULT_MESH = "goblet"


@dataclass(frozen=True)
class WebContent:
    """What a web export shows besides its main pack.

    ``surface``: also carry each mesh's lapped surface coordinates (what
    ``tamgen render --uv surface`` draws, along ``direction``), so the page can
    switch between screen and surface coordinates; ``uv`` is the one it opens with.
    """

    meshes: tuple[MeshData, ...]
    packs: tuple[Pack, ...] = ()
    surface: bool = False
    direction: Any = "curvature"
    uv: str = "screen"


def asset_text(name: str) -> str:
    """The text of ``render/web/assets/<name>``."""
    return (resources.files(__package__) / ASSETS / name).read_text(encoding="utf-8")


def _asset_bytes(name: str) -> bytes:
    return (resources.files(__package__) / ASSETS / name).read_bytes()


def shader_sources() -> dict[str, str]:
    """The page's GLSL ES 3.00 sources, defines left to the page (tones, switches)."""
    return {f"{name}.{stage}": glsl_es.es_source(name, stage)
            for name in PAGE_PROGRAMS for stage in glsl_es.STAGES}


def _b64(data: bytes) -> str:
    return base64.b64encode(data).decode("ascii")


def _index_array(a: np.ndarray) -> tuple[str, str]:
    """Indices as uint16 when they fit (half the bytes), else uint32."""
    a = np.ascontiguousarray(a)
    if a.size == 0 or int(a.max()) < 65536:
        return "u16", _b64(a.astype("<u2").tobytes())
    return "u32", _b64(a.astype("<u4").tobytes())


def _floats(a: np.ndarray) -> str:
    return _b64(np.ascontiguousarray(a, dtype="<f4").tobytes())


def prepare_mesh(spec: Any) -> MeshData:
    """A mesh as the previewer's Scene holds it (read, centred, turned y-up)."""
    from tamgen.render.mesh.meshes import orient, resolve_mesh

    return orient(resolve_mesh(spec), "y")


def mesh_record(mesh: MeshData) -> dict[str, Any]:
    """A mesh and its edge table as the page reads them (binary arrays, base64).

    The triangles are the ones the previewer draws (vertices split where the
    default smoothing angle makes a crease, render/mesh/normals.py); the edge table
    is built from the unsplit mesh, as the previewer builds it.
    """
    from tamgen.render.lines.edges import build_edge_table
    from tamgen.render.mesh.normals import shading_mesh

    edges = build_edge_table(mesh.positions, mesh.faces)
    drawn = shading_mesh(mesh)
    rec: dict[str, Any] = {
        "name": mesh.name,
        "vertices": len(drawn.positions),
        "triangles": drawn.n_faces,
        # The previewer lights back faces only where they can show (TWO_SIDED).
        "closed": bool(mesh.topology is not None and mesh.topology.closed),
        "position": _floats(drawn.positions),
        "normal": _floats(drawn.normals),
        "uv": None if drawn.uv is None else _floats(drawn.uv),
        "color": None if drawn.colors is None else _b64(
            np.clip(np.round(drawn.colors * 255.0), 0, 255).astype(np.uint8).tobytes()),
        # The previewer's silhouette walk, run by the page every frame.
        "edges": {
            "points": _floats(edges.points),
            "non_manifold": edges.non_manifold,
            "face_normals": _floats(edges.face_normals),
            "face_offsets": _floats(edges.face_offsets),
        },
    }
    kind, rec["index"] = _index_array(drawn.faces.ravel())
    rec["index_type"] = kind
    for key, arr in (("edges", edges.edges.ravel()), ("pair_edge", edges.pair_edge),
                     ("pair_a", edges.pair_a), ("pair_b", edges.pair_b)):
        kind, rec["edges"][key] = _index_array(arr)
        rec["edges"][f"{key}_type"] = kind
    return rec


def surface_record(mesh: MeshData, direction: Any = "curvature") -> dict[str, Any]:
    """A mesh's surface coordinates as the page draws them (the previewer's own arrays).

    The vertices, layers and draw groups of
    :func:`tamgen.render.surface.draw.surface_vertices`: per vertex the refined
    mesh's position, its normal split at the default smoothing angle, colour,
    each layer's coordinates (model units) and frayed distance; the triangles
    grouped by the number of layers that can show on them.
    """
    from tamgen.render.mesh.normals import shading_mesh
    from tamgen.render.surface.draw import surface_vertices
    from tamgen.render.surface.mapping import surface_map

    smap = surface_map(mesh, direction)
    shaded = shading_mesh(smap.mesh)
    verts = surface_vertices(smap, shaded.normals[shaded.faces.reshape(-1)])
    c = verts.columns
    rec: dict[str, Any] = {
        "vertices": verts.n_vertices,
        "triangles": len(verts.index) // 3,
        "position": _floats(c["in_position"]),
        "normal": _floats(c["in_normal"]),
        "color": None if smap.mesh.colors is None else _b64(
            np.clip(np.round(c["in_color"] * 255.0), 0, 255).astype(np.uint8).tobytes()),
        **{f"uv{k}": _floats(c[f"in_uv{k}"]) for k in range(3)},
        "distance": _floats(c["in_distance"]),
        "groups": [list(g) for g in verts.groups],
        "estimated": bool(smap.estimated),
    }
    kind, rec["index"] = _index_array(verts.index)
    rec["index_type"] = kind
    return rec


def pack_record(pack: Pack) -> dict[str, Any]:
    """A pack as the page reads it.

    ``images[k][m]``: RGB image k at level m in the packed-rgb layout (PNG,
    base64); ``measured``: the mean darkness of every tone (the previewer's
    tone map); ``thresholds[m][k]``: the threshold map's spans of level m,
    interval k (:func:`threshold_record`), or None when the pack's tones do
    not nest.
    """
    from tamgen.render.surface.mapping import default_tiles, first_hatch_angle

    from tamgen.errors import PackError
    from tamgen.threshold import cached_threshold
    from tamgen.tone_map import measured_tones

    try:
        tmap = cached_threshold(pack)
    except PackError:
        thresholds = None
    else:
        thresholds = threshold_record(tmap)
    return {
        "name": pack.name,
        "tones": pack.n_tones,
        "sizes": list(pack.sizes),
        # Surface coordinates: the previewer's default tiles (for surface_constants'
        # surface_tiles_frame; the page scales them to its canvas) and the first hatch angle.
        "surface_tiles": default_tiles(pack.sizes[0]),
        "hatch_angle": first_hatch_angle(pack),
        "measured": [float(v) for v in measured_tones(pack)],
        "images": [[_b64(png_bytes(pack_level(pack, k, m))) for m in range(pack.n_levels)]
                   for k in range(n_images(pack.n_tones))],
        "thresholds": thresholds,
    }


def threshold_record(tmap: ThresholdMap) -> list[list[dict[str, str]]]:
    """The spans of a threshold map as the page reads them, per level and interval.

    Each interval's spans are a handful of distinct (start, end) pairs, one
    per stroke: ``index`` is a PNG (rows top first, like the pack's images)
    whose R and G hold the high and low byte of each texel's entry in the
    tables ``start`` and ``end`` (16-bit UNORM, base64).  The page rebuilds
    :func:`tamgen.threshold.tone_layers` from them and the pack's own images.
    """
    from tamgen.threshold import span_tables

    levels = []
    for spans in tmap.spans:
        intervals = []
        for k in range(spans.shape[0]):
            index, start, end = span_tables(spans[k])
            rgb = np.stack([index >> 8, index & 0xFF, np.zeros_like(index)], axis=-1)
            intervals.append({
                "index": _b64(png_bytes(rgb.astype(np.uint8))),
                "start": _b64(start.astype("<u2").tobytes()),
                "end": _b64(end.astype("<u2").tobytes())})
        levels.append(intervals)
    return levels


# Bytes of tamgen-data.js per face of a mesh (base64 arrays: vertices, normals,
# indices, the edge table), measured at 200k-400k faces: 103 in screen coordinates,
# 170 with surface coordinates as well.  A 6.47M-face mesh made 657 MB.
PAGE_BYTES_PER_FACE = 105
PAGE_SURFACE_BYTES_PER_FACE = 175
# The longest script a browser can load: a JavaScript string holds at most 2**29 - 24
# characters in V8 (Chromium, Node), so a larger tamgen-data.js never runs.
MAX_PAGE_SCRIPT = 2**29 - 24


def check_page_size(content: WebContent | None) -> None:
    """Refuse, before any work, meshes whose page data no browser could load.

    Raises
    ------
    TamgenError
        One line: the estimated size, the browser's limit and how many faces fit.
    """
    from tamgen.errors import TamgenError

    if content is None:
        return
    per_face = PAGE_SURFACE_BYTES_PER_FACE if content.surface else PAGE_BYTES_PER_FACE
    faces = sum(len(m.faces) for m in content.meshes)
    size = faces * per_face
    if size > MAX_PAGE_SCRIPT:
        raise TamgenError(
            f"the meshes' {faces:,} faces would make a page script (tamgen-data.js) of about "
            f"{size / 1e6:.0f} MB, more than a browser can load ({MAX_PAGE_SCRIPT / 1e6:.0f} "
            f"MB, the longest JavaScript string); simplify the mesh to fewer than about "
            f"{MAX_PAGE_SCRIPT // per_face:,} faces (e.g. Blender's Decimate modifier)")


def _script(variable: str, value: Any) -> str:
    body = json.dumps(value, separators=(",", ":"), ensure_ascii=True)
    # "</" never closes a script here, but keep the file safe to inline anyway.
    body = body.replace("</", "<\\/")
    return f"// Generated by tamgen export --format web.\nwindow.{variable} = {body};\n"


def n_files(pack: Pack) -> int:
    """Progress steps of :func:`write_into`: each pack image, then each other file."""
    return n_images(pack.n_tones) * pack.n_levels + 4


def write_into(pack: Pack, folder: Path, progress: Progress,
               content: WebContent | None = None) -> dict[str, Any]:
    """Write the viewer, its data and the three.js material into the (empty) ``folder``.

    Parameters
    ----------
    pack : Pack
        The main pack (the page opens with it).
    folder : Path
    progress : Progress
    content : WebContent, optional
        The meshes (default: the bundled goblet) and further packs to switch to.

    Returns
    -------
    dict
        The manifest written.
    """
    if content is None:
        content = WebContent(meshes=(default_mesh(),))
    packs = [pack, *[p for p in content.packs if p is not pack]]
    records = []
    for p in packs:
        records.append(pack_record(p))
        if p is pack:
            progress.update(n_images(p.n_tones) * p.n_levels)
    meshes = [mesh_record(m) for m in content.meshes]
    if content.surface:
        for rec, m in zip(meshes, content.meshes, strict=True):
            rec["surface"] = surface_record(m, content.direction)
    data = {"packs": records, "meshes": meshes, **surface_constants(),
            "uv": content.uv if content.surface else "screen"}
    (folder / "tamgen-data.js").write_text(_script("TAMGEN_DATA", data), encoding="utf-8",
                                           newline="\n")
    shaders = shader_sources()
    (folder / "tamgen-shaders.js").write_text(_script("TAMGEN_SHADERS", shaders),
                                              encoding="utf-8", newline="\n")
    progress.update(2)
    title = f"{pack.name} on {content.meshes[0].name}"
    page = asset_text("index.html").replace("{{TITLE}}", _html_escape(title))
    (folder / "index.html").write_text(page, encoding="utf-8", newline="\n")
    material_shaders = {f"{name}.{stage}": glsl_es.es_source(name, stage, version=False)
                        for name in ("sketch", "toon") for stage in glsl_es.STAGES}
    material = asset_text("tam-material.js").replace(
        "/*TAMGEN:SHADERS*/null", json.dumps(material_shaders, indent=1)).replace(
        "/*TAMGEN:BORDER_SOFT*/0.006", repr(_border_soft())).replace(
        "/*TAMGEN:MAX_ANISOTROPY*/4", repr(_max_anisotropy()))
    (folder / "tam-material.js").write_text(material, encoding="utf-8", newline="\n")
    for name in STATIC_FILES + (GLTF_FILES if content.surface else ()):
        target = folder / name
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(_asset_bytes(name))
    progress.update(2)
    manifest = base_manifest(pack, FORMAT)
    manifest["page"] = "index.html"
    manifest["packs"] = [{"name": p.name, "tones": p.n_tones, "sizes": list(p.sizes)}
                         for p in packs]
    manifest["meshes"] = [{"name": m["name"], "vertices": m["vertices"],
                           "triangles": m["triangles"],
                           **({"surface": {"vertices": m["surface"]["vertices"],
                                           "triangles": m["surface"]["triangles"]}}
                              if "surface" in m else {})} for m in meshes]
    manifest["three_js"] = {"module": "tam-material.js", "example": "three-example.html",
                            "gltf_plugin": "tam-gltf.js",
                            **({"gltf_example": "gltf-example.html (opens model.glb or "
                                                "?glb=NAME.glb beside it)"}
                               if content.surface else {}),
                            "vendored": f"three/three.module.min.js (three.js {THREE_VERSION}, "
                                        "MIT, three/LICENSE)"}
    manifest["layout"] = ("packs in the packed-rgb layout (tone t = channel 'rgb'[t % 3] of "
                          "image t // 3), PNG level by level, base64 in tamgen-data.js; "
                          "shaders are GLSL ES 3.00 generated from tamgen's shaders/")
    write_manifest(manifest, folder)
    return manifest


def _border_soft() -> float:
    from tamgen.render.surface.layers import BORDER_SOFT

    return float(BORDER_SOFT)


def surface_constants() -> dict[str, Any]:
    """What the viewer's surface mode reads from its data besides the meshes and packs:
    the layers' handover (``border_soft``), the footprint ratio the level of detail
    allows along the strokes (``surface_max_anisotropy``), the previewer's own values,
    and the frame a pack record's ``surface_tiles`` are for (``surface_tiles_frame``:
    the page scales them to its canvas, as the previewer does to its frame)."""
    from tamgen.render.surface.mapping import REFERENCE_FRAME

    return {"border_soft": _border_soft(), "surface_max_anisotropy": _max_anisotropy(),
            "surface_tiles_frame": list(REFERENCE_FRAME)}


def _max_anisotropy() -> float:
    from tamgen.render.surface.draw import MAX_ANISOTROPY

    return float(MAX_ANISOTROPY)


def export_web(pack_or_path: Pack | str | os.PathLike, out: str | os.PathLike,
               content: WebContent | None = None, force: bool = False,
               progress: Progress | None = None) -> Path:
    """Write the WebGL2 viewer page of a pack (``tamgen export --format web``).

    Parameters
    ----------
    pack_or_path : Pack, str or path-like
        The pack, its folder, or the name of a bundled pack.
    out : path-like
        The folder to create.
    content : WebContent, optional
        The meshes (default: the bundled goblet) and further packs the page shows.
    force : bool
        Replace an existing ``out`` that tamgen wrote.
    progress : Progress, optional
        Advanced once per file written (:func:`n_files` steps).

    Returns
    -------
    Path
        ``out``.
    """
    from tamgen.export import write_export

    check_page_size(content)
    return write_export(pack_or_path, out, FORMAT, force, progress,
                        lambda pack, folder, bar: write_into(pack, folder, bar, content))


def describe(pack: Pack, out: Path) -> str:
    """The command line's summary of a web export."""
    from tamgen.export import described

    return described(pack, FORMAT, out, "index.html (WebGL2 viewer), tam-material.js "
                     "(three.js) and three-example.html", " + manifest.json")


def _html_escape(text: str) -> str:
    import html

    return html.escape(text)


def default_mesh() -> MeshData:
    """The bundled goblet, prepared as the previewer prepares it."""
    return prepare_mesh(DEFAULT_MESH)


# A page larger than this is slow to open over a network (a 2048 px pack: about 50 MB).
SIZE_WARNING_BYTES = 25_000_000


def export_notes(packs: list[Pack]) -> list[str]:
    """Warnings for packs the page cannot draw fully: tones that do not nest (blend only)."""
    from tamgen.errors import PackError
    from tamgen.threshold import check_nesting

    notes = []
    for pack in packs:
        try:
            check_nesting(pack)
        except PackError as exc:
            notes.append(f"{exc}; the page draws pack {pack.name} with blend only (its "
                         "threshold button is off)")
    return notes


def size_note(folder: Path) -> str | None:
    """A warning when the page is large to load, naming what makes it large, else None."""
    total = page_size(folder)["total"]
    if total <= SIZE_WARNING_BYTES:
        return None
    text = (Path(folder) / "tamgen-data.js").read_text(encoding="utf-8")
    data = json.loads(text[text.index("=") + 1:].strip().rstrip(";"))
    parts = [(len(json.dumps(p)), f"pack {p['name']} ({max(p['sizes'])} px)")
             for p in data["packs"]]
    parts += [(len(json.dumps(m)), f"mesh {m['name']} ({m['triangles']} triangles)")
              for m in data["meshes"]]
    parts.sort(reverse=True)
    shown = ", ".join(f"{what} {size / 1e6:.0f} MB" for size, what in parts[:2])
    return (f"{folder} is {total / 1e6:.0f} MB ({shown}): slow to open over a network; "
            "bake the pack smaller (tamgen bake PACK --size 512) or simplify the mesh")


def page_size(folder: Path) -> dict[str, int]:
    """Bytes the viewer page loads (``page``) and the whole folder holds (``total``)."""
    folder = Path(folder)
    page = sum((folder / n).stat().st_size
               for n in ("index.html", "viewer.js", "chains.js", "tamgen-shaders.js",
                         "tamgen-data.js"))
    total = sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())
    return {"page": page, "total": total}


def web_content(mesh: str | None = None, also: tuple[str, ...] | list[str] = (),
                uv: str = "screen", direction: Any = "curvature") -> WebContent:
    """The command line's ``--mesh`` / ``--also`` / ``--uv`` / ``--direction`` as WebContent.

    Everything is read here, before any output exists, so a bad mesh or pack
    costs one line and writes nothing.
    """
    from tamgen.export import resolve

    meshes = (prepare_mesh(mesh),) if mesh is not None else (default_mesh(),)
    extra = tuple(resolve(name) for name in also)
    return WebContent(meshes=meshes, packs=extra, surface=uv == "surface",
                      direction=direction, uv=uv)


def read_web(path: str | os.PathLike, pack: int = 0) -> list[list[np.ndarray]]:
    """Read a pack back out of a ``web`` export as ``images[t][m]`` (like :attr:`Pack.images`).

    Parameters
    ----------
    path : path-like
        The export folder.
    pack : int
        Which of the page's packs (0 = the main one).
    """
    import io

    from PIL import Image

    from tamgen.errors import TamgenError

    path = Path(path)
    script = path / "tamgen-data.js"
    try:
        text = script.read_text(encoding="utf-8")
        data = json.loads(text[text.index("=") + 1:].strip().rstrip(";"))
        rec = data["packs"][pack]
    except (OSError, ValueError, KeyError, IndexError) as exc:
        raise TamgenError(f"{script} is not a readable web export ({exc}); "
                          "re-run `tamgen export --format web`") from None
    planes = [[np.asarray(Image.open(io.BytesIO(base64.b64decode(b))).convert("RGB"))
               for b in levels] for levels in rec["images"]]
    return [[level[:, :, t % 3].copy() for level in planes[t // 3]]
            for t in range(rec["tones"])]


class _NoProgress:
    def update(self, n_steps: int, current_item: object = None) -> None:
        pass


def write_viewer(folder: str | os.PathLike, packs: list[Pack], models: list[str]) -> Path:
    """Write a viewer of several packs and bundled models into the new ``folder``.

    What ``tamgen demo`` embeds in its gallery: every bundled model and pack
    selectable.  The first pack and model are shown first.
    """
    folder = Path(folder)
    folder.mkdir()
    # The gallery's live viewer switches to surface coordinates too (its surface column).
    content = WebContent(meshes=tuple(prepare_mesh(m) for m in models), packs=tuple(packs[1:]),
                         surface=True)
    write_into(packs[0], folder, _NoProgress(), content)
    return folder
