"""``tamgen export PACK --format F -o OUT``: write a pack in an engine-ready format."""

from __future__ import annotations

from typing import Any

import click
from click.core import ParameterSource

from ..errors import TamgenError
from ..export import FORMATS, SCENE_FORMATS, describe, export_pack, n_steps, output_path, resolve
from ..messages import say, warn
from ..progress import progress_bar
from .options import force_option, parse_smooth_angle, quiet_option

# Written by the previewer's glTF writer (tamgen.render.gltf), not by tamgen.export.
GLTF = "gltf"
# Options that only a mesh export reads, and the formats that read them.
MESH_OPTIONS = ("uv", "direction", "tiles", "smooth_angle", "up")


def _direction(ctx: click.Context, param: click.Parameter, value: str | None) -> Any:
    if value is None:
        return "curvature"
    from tamgen.render.surface.direction_field import parse_direction

    try:
        return parse_direction(value)
    except TamgenError as exc:
        raise click.BadParameter(str(exc)) from None


@click.command("export")
@click.argument("pack")
@click.option("--format", "-f", "fmt", required=True,
              type=click.Choice([*FORMATS, *SCENE_FORMATS, GLTF]),
              help="packed-rgb: 3 tones per RGB image (Praun); array: one strip of all "
                   "tones per level; dds: one L8 DDS per tone with the mip chain; "
                   "zip: the pack folder as one archive; threshold: the pack's threshold map "
                   "(Webb et al. 2002), one single-channel PNG per level and DDS files; svg: "
                   "every image as a seamless vector tile from strokes.json, and a sheet per "
                   "level with a layer per tone; web: a WebGL2 viewer page (index.html, works "
                   "from file://) and a three.js material; gltf: the pack on --mesh as one "
                   "binary glTF 2.0 file (.glb) with its surface hatching coordinates.")
@click.option("--output", "-o", "out", required=True, type=click.Path(),
              help="Folder to create (the archive for --format zip; .zip is added when "
                   "missing; the .glb file for --format gltf).")
@click.option("--mesh", "mesh", default="goblet", show_default=True, metavar="FILE|MODEL",
              help="web, gltf: the mesh (a mesh file tamgen render reads, or a bundled model).")
@click.option("--also", "also", multiple=True, metavar="PACK",
              help="web: another pack the page can switch to (repeatable, e.g. "
                   "--also ink).")
@click.option("--uv", type=click.Choice(["screen", "mesh", "surface"]), default=None,
              help="gltf: the hatching coordinates: surface (lapped patches along a "
                   "direction field, the default) or mesh (the mesh's own UVs); web: "
                   "surface also carries the surface coordinates and opens in that mode "
                   "[default: screen].")
@click.option("--direction", callback=_direction, default=None,
              metavar="curvature|along|X,Y,Z",
              help="gltf, web --uv surface: strokes follow the direction of largest "
                   "curvature (across the form: around a tube), of least (along: along a "
                   "tube, a cable, a stem), or a fixed model-space direction (0,1,0 = "
                   "vertical) [default: curvature].")
@click.option("--tiles", type=click.FloatRange(min=0.01, max=1000.0), default=None,
              metavar="N", help="gltf --uv surface: TAM tiles across the model [default: one "
                                "texel about one pixel at 1024x768].")
@click.option("--smooth-angle", "smooth_angle", callback=parse_smooth_angle, default=None,
              metavar="DEG", help="gltf: split normals at edges sharper than DEG "
                                  "[default: the file's own normals, else 30].")
@click.option("--up", type=click.Choice(["y", "z", "x", "-y", "-z", "-x"]), default="y",
              show_default=True, help="gltf: the model axis that points up (z for most "
                                      "scans and CAD files).")
@force_option()
@quiet_option()
def export_cmd(pack: str, fmt: str, out: str, mesh: str | None, also: tuple[str, ...],
               uv: str | None, direction: Any, tiles: float | None, smooth_angle: float | None,
               up: str, force: bool, quiet: bool) -> None:
    """Export PACK (a pack folder, or the bundled `pencil` / `ink`) with its own mip levels.

    Every export carries manifest.json (tones, channels or slices, levels,
    linear colour space), tam_sampling.glsl, the GLSL that blends the tones,
    and tam_sampling.hlsl, the same in HLSL. --format gltf writes one .glb
    instead: the pack on --mesh with its surface coordinates, for engines and
    three.js (tam-gltf.js in a web export reads it).
    """
    from ..atomic import check_target

    ctx = click.get_current_context()
    given = {name for name in ("mesh", *MESH_OPTIONS)
             if ctx.get_parameter_source(name) not in (ParameterSource.DEFAULT, None)}
    if fmt == GLTF:
        _export_gltf(pack, out, mesh or "goblet", uv or "surface", direction, tiles,
                     smooth_angle, up, force, quiet, also)
        return
    web_options = {"uv", "direction"} if fmt == "web" else set()
    if given & set(MESH_OPTIONS) - web_options:
        flag = "--" + sorted(given & set(MESH_OPTIONS) - web_options)[0].replace("_", "-")
        where = "--format gltf" if flag not in ("--uv", "--direction") else \
            "--format gltf or web"
        raise click.UsageError(f"{flag} only applies to {where}")
    if fmt == "web" and uv == "mesh":
        raise click.UsageError("--uv mesh applies to --format gltf; the web page switches "
                               "to mesh UVs itself")
    # Refuse an existing output before loading the pack: the cheap mistake first.
    target = check_target(output_path(out, fmt), force, folder=fmt != "zip")
    loaded = resolve(pack)
    # Only a --mesh the user gave is refused for formats other than web.
    mesh_given = mesh if "mesh" in given else None
    if fmt not in SCENE_FORMATS:
        if mesh_given is not None or also:
            flag = "--mesh" if mesh_given is not None else "--also"
            raise click.UsageError(f"{flag} only applies to --format web or gltf")
        # progress_bar draws nothing off a terminal (logs, pipes) or under --quiet.
        with progress_bar(n_steps(loaded, fmt), f"exporting {fmt}", quiet) as bar:
            path = export_pack(loaded, target, fmt, force=force, progress=bar)
        say(describe(loaded, fmt, path), quiet)
        return
    from tamgen.render import web

    content = web.web_content(mesh_given, also, uv=uv or "screen", direction=direction)
    if content.surface:
        _surface_notes(content)
    notes = web.export.export_notes([loaded, *[p for p in content.packs if p is not loaded]])
    with progress_bar(web.export.n_files(loaded), f"exporting {fmt}", quiet) as bar:
        path = web.export_web(loaded, target, content, force=force, progress=bar)
    say(web.export.describe(loaded, path), quiet)
    for note in [*notes, web.export.size_note(path)]:
        if note:
            warn(note)


def _export_gltf(pack: str, out: str, mesh: str, uv: str, direction: Any, tiles: float | None,
                 smooth_angle: float | None, up: str, force: bool, quiet: bool,
                 also: tuple[str, ...]) -> None:
    from tamgen.render import gltf

    from ..atomic import check_target

    if also:
        raise click.UsageError("--also only applies to --format web")
    if uv == "screen":
        raise click.UsageError("--uv screen has no coordinates to store; use --uv surface "
                               "or --uv mesh with --format gltf")
    if tiles is not None and uv != "surface":
        raise click.UsageError("--tiles only applies to --uv surface")
    check_target(out, force, folder=False)  # the cheap mistake first
    loaded = resolve(pack)
    prepared = _read_mesh(mesh, up)
    with progress_bar(gltf.n_steps(loaded), "exporting gltf", quiet) as bar:
        result = gltf.write_glb(loaded, prepared, out, uv=uv, direction=direction, tiles=tiles,
                                smooth_angle=smooth_angle, up="y", force=force, progress=bar)
    for note in result.notes:
        click.echo(note, err=True)
    source = loaded.path.name if loaded.path is not None else loaded.name
    say(f"exported {source} on {prepared.name} as gltf to {result.path}: {result.faces} "
        f"triangles ({result.source_faces} in the mesh), {result.vertices} vertices, "
        f"{loaded.n_tones} tones x {loaded.n_levels} levels, {uv} coordinates, "
        f"{result.bytes / 1e6:.2f} MB", quiet)


def _surface_notes(content: Any) -> None:
    """The note `render --uv surface` prints for a mesh whose curvature cannot be estimated.

    The surface maps computed here are cached, so the export reads them back.
    """
    from tamgen.render.surface import surface_map
    from tamgen.render.surface.direction_field import DEFAULT_DIRECTION

    for mesh in content.meshes:
        if not surface_map(mesh, content.direction).estimated:
            axis = ",".join(f"{v:g}" for v in DEFAULT_DIRECTION)
            click.echo(f"note: the curvature of {mesh.name} cannot be estimated (flat, "
                       f"degenerate or too few faces); strokes follow the fixed direction "
                       f"{axis}", err=True)


def _read_mesh(mesh: str, up: str) -> Any:
    """The mesh, read and turned as `tamgen render` reads it, its repairs printed as notes."""
    import warnings

    from tamgen.render.errors import MeshWarning
    from tamgen.render.gltf import prepare

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", MeshWarning)
        prepared = prepare(mesh, up)
    for w in caught:
        if issubclass(w.category, MeshWarning):
            click.echo(f"note: {w.message}", err=True)
    return prepared

