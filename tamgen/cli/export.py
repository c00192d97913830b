"""``tamgen export PACK --format F -o OUT``: write a pack in an engine-ready format."""

from __future__ import annotations

import click
from click.core import ParameterSource

from ..export import FORMATS, SCENE_FORMATS, describe, export_pack, n_steps, output_path, resolve
from ..messages import say
from ..progress import progress_bar
from .options import force_option, quiet_option


@click.command("export")
@click.argument("pack")
@click.option("--format", "-f", "fmt", required=True, type=click.Choice([*FORMATS, *SCENE_FORMATS]),
              help="packed-rgb: 3 tones per RGB image (Praun); array: one strip of all "
                   "tones per level; dds: one L8 DDS per tone with the mip chain; "
                   "zip: the pack folder as one archive; threshold: the pack's threshold map "
                   "(Webb et al. 2002), one single-channel PNG per level and DDS files; svg: "
                   "every image as a seamless vector tile from strokes.json, and a sheet per "
                   "level with a layer per tone; web: a WebGL2 viewer page (index.html, works "
                   "from file://) and a three.js material.")
@click.option("--output", "-o", "out", required=True, type=click.Path(),
              help="Folder to create (the archive for --format zip; .zip is added when "
                   "missing).")
@click.option("--mesh", "mesh", default="goblet", show_default=True, metavar="FILE|MODEL",
              help="web: the mesh the page shows (a mesh file or a bundled model).")
@click.option("--also", "also", multiple=True, metavar="PACK",
              help="web: another pack the page can switch to (repeatable, e.g. "
                   "--also ink).")
@force_option()
@quiet_option()
def export_cmd(pack: str, fmt: str, out: str, mesh: str | None, also: tuple[str, ...],
               force: bool, quiet: bool) -> None:
    """Export PACK (a pack folder, or the bundled `pencil` / `ink`) with its own mip levels.

    Every export carries manifest.json (tones, channels or slices, levels,
    linear colour space) and tam_sampling.glsl, the GLSL that blends the tones.
    """
    from ..atomic import check_target

    # Refuse an existing output before loading the pack: the cheap mistake first.
    target = check_target(output_path(out, fmt), force, folder=fmt != "zip")
    loaded = resolve(pack)
    # Only a --mesh the user gave is refused for formats other than web.
    given = click.get_current_context().get_parameter_source("mesh")
    mesh = None if given == ParameterSource.DEFAULT else mesh
    if fmt not in SCENE_FORMATS:
        if mesh is not None or also:
            flag = "--mesh" if mesh is not None else "--also"
            raise click.UsageError(f"{flag} only applies to --format web")
        # progress_bar draws nothing off a terminal (logs, pipes) or under --quiet.
        with progress_bar(n_steps(loaded, fmt), f"exporting {fmt}", quiet) as bar:
            path = export_pack(loaded, target, fmt, force=force, progress=bar)
        say(describe(loaded, fmt, path), quiet)
        return
    from tamgen.render import web

    content = web.web_content(mesh, also)
    with progress_bar(web.export.n_files(loaded), f"exporting {fmt}", quiet) as bar:
        path = web.export_web(loaded, target, content, force=force, progress=bar)
    say(web.export.describe(loaded, path), quiet)
