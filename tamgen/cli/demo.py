"""``tamgen demo``: the seed system's gallery, redrawn with the bundled packs.

For every bundled model: sketch; sketch with the light moved to the left;
sketch rotated; sketch on the surface (lapped coordinates along the curvature
field); cartoon; cartoon with the light moved to the left; cartoon rotated.
Plus the contact sheet of each bundled pack, one turntable GIF, the live
WebGL2 viewer with every model and pack (``viewer/``), an ``index.html`` that
lays it all out with captions and one ``overview.png``.
"""

from __future__ import annotations

import html
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

import click
from PIL import Image, ImageDraw

from tamgen.render.web.export import write_viewer

from ..atomic import atomic_dir, check_target
from ..bundled import BUNDLED_PACKS, bundled_pack_path
from ..messages import say, waited, warn
from ..pack import load_pack, write_pack
from ..progress import progress_bar
from .options import force_option, quiet_option


@dataclass(frozen=True)
class View:
    """One picture of the seed's gallery."""

    key: str
    caption: str
    mode: str
    light: tuple[float, float]
    rotation: tuple[float, float]
    uv: str = "screen"
    # Toon lights per pixel: lit per vertex, its shadow edge follows the triangles, a
    # stair step across the goblet's foot and the cube's faces (`--per-pixel`).
    per_pixel: bool = False


# The seed shows each model lit, with the light moved to the left, and rotated.
LIGHT = (35.0, 30.0)
LIGHT_LEFT = (-75.0, 25.0)
ROTATION = (20.0, 15.0)
ROTATED = (110.0, 35.0)
VIEWS = (
    View("sketch", "sketch shading", "sketch", LIGHT, ROTATION),
    View("sketch-light-left", "sketch, light moved to the left", "sketch", LIGHT_LEFT, ROTATION),
    View("sketch-rotated", "sketch, rotated", "sketch", LIGHT, ROTATED),
    View("sketch-surface", "sketch on the surface (--uv surface)", "sketch", LIGHT, ROTATION,
         "surface"),
    View("toon", "cartoon shading", "toon", LIGHT, ROTATION, per_pixel=True),
    View("toon-light-left", "cartoon, light moved to the left", "toon", LIGHT_LEFT, ROTATION,
         per_pixel=True),
    View("toon-rotated", "cartoon, rotated", "toon", LIGHT, ROTATED, per_pixel=True),
)
TURNTABLE_FRAMES = 36
# Not a surface of revolution: a spinning goblet looks frozen (its outline never changes).
TURNTABLE_MODEL = "x29"
THUMB = (256, 192)


def _packs(tmp: Path, quiet: bool) -> dict[str, Path]:
    """The bundled packs, generated into the gallery if the install lacks them."""
    from ..generator import generate

    packs = {}
    for name in BUNDLED_PACKS:
        path = bundled_pack_path(name)
        if not (path / "manifest.json").exists():
            warn(f"bundled pack {name} is missing; generating it")
            path = write_pack(generate(name, seed=1), tmp / "packs" / name)
        load_pack(path)  # refuse a broken bundled pack here, in one line
        packs[name] = path
    return packs


def build_gallery(out: str | Path, force: bool = False, quiet: bool = False,
                  size: tuple[int, int] = (1024, 768)) -> dict[str, Path]:
    """Render the demo gallery into the folder ``out``.

    Parameters
    ----------
    out : path-like
        Folder to create (``gallery`` for ``make demo``).
    force : bool
        Replace an existing ``out``.
    quiet : bool
        No progress bar.
    size : (int, int)
        Width and height of every picture.

    Returns
    -------
    dict
        ``index``, ``overview`` and ``turntable`` paths inside ``out``.
    """
    from tamgen.render import Scene
    from tamgen.render.mesh.models import list_models

    out = check_target(out, force, folder=True)
    models = list_models()
    steps = len(models) * len(VIEWS) + TURNTABLE_FRAMES + 2
    entries: list[dict] = []
    with atomic_dir(out, force=force, kind="gallery") as tmp, \
            progress_bar(steps, "rendering gallery", quiet) as bar:
        packs = _packs(tmp, quiet)
        scene = Scene(width=size[0], height=size[1])
        scene.set_pack(packs["pencil"])
        for model in models:
            scene.set_mesh(model)
            for view in VIEWS:
                scene.mode = view.mode
                scene.light = view.light
                scene.rotation = view.rotation
                scene.uv = view.uv
                scene.per_pixel = view.per_pixel
                name = f"{model}-{view.key}.png"
                picture = Image.fromarray(scene.render())
                picture.save(tmp / name)
                # Keep the thumbnail now rather than reading the PNG back later.
                thumb = picture.resize(THUMB, Image.LANCZOS)
                entries.append({"model": model, "view": view, "file": name, "thumb": thumb})
                bar.update(1)
        for pack_name, path in packs.items():
            shutil.copyfile(path / "contact.png", tmp / f"contact-{pack_name}.png")
            bar.update(1)
        turntable = _turntable(scene, tmp / f"turntable-{TURNTABLE_MODEL}.gif", bar)
        renderer = str(scene.ctx.info.get("GL_RENDERER", "an unknown OpenGL renderer"))
        scene.release()
        write_viewer(tmp / "viewer", [load_pack(p) for p in packs.values()], models)
        _overview(tmp, models, entries)
        _index(tmp, models, entries, list(packs), turntable.name, renderer)
    return {"index": out / "index.html", "overview": out / "overview.png",
            "turntable": out / turntable.name}


def _turntable(scene, path: Path, bar) -> Path:
    from tamgen.render.app.turntable import save_gif, turntable_frames

    scene.set_mesh(TURNTABLE_MODEL)
    # On the surface, so the strokes are seen travelling with it.
    scene.mode, scene.light, scene.rotation = "sketch", LIGHT, ROTATION
    scene.uv = "surface"
    size = (scene.width, scene.height)
    scene.resize(480, 360)
    frames = turntable_frames(scene, TURNTABLE_FRAMES, "model", progress=bar.update)
    scene.resize(*size)
    save_gif(frames, path, fps=16.0)
    return path


def _overview(tmp: Path, models: list[str], entries: list[dict]) -> None:
    """All models x views as thumbnails on one sheet, captioned."""
    tw, th = THUMB
    label_h, left = 18, 90
    sheet = Image.new("RGB", (left + tw * len(VIEWS), label_h + th * len(models)), "white")
    draw = ImageDraw.Draw(sheet)
    for j, view in enumerate(VIEWS):
        draw.text((left + j * tw + 6, 3), view.caption, fill=(60, 60, 60))
    for entry in entries:
        i = models.index(entry["model"])
        j = VIEWS.index(entry["view"])
        sheet.paste(entry["thumb"], (left + j * tw, label_h + i * th))
    for i, model in enumerate(models):
        draw.text((6, label_h + i * th + th // 2 - 6), model, fill=(0, 0, 0))
    sheet.save(tmp / "overview.png")


def _index(tmp: Path, models: list[str], entries: list[dict], packs: list[str],
           turntable: str, renderer: str) -> None:
    esc = html.escape
    rows = []
    for model in models:
        cells = "".join(
            f'<figure><a href="{esc(e["file"])}"><img src="{esc(e["file"])}" '
            f'alt="{esc(model)}, {esc(e["view"].caption)}"></a>'
            f'<figcaption>{esc(model)}, {esc(e["view"].caption)}</figcaption></figure>'
            for e in entries if e["model"] == model)
        rows.append(f"<h2>{esc(model)}</h2>\n<div class=row>{cells}</div>")
    contacts = "".join(
        f'<figure><a href="contact-{p}.png"><img class=sheet src="contact-{p}.png" '
        f'alt="{p} pack"></a><figcaption>the bundled {p} pack: tones light to dark '
        f"(columns) x mip levels fine to coarse (rows), each level tiled</figcaption></figure>"
        for p in packs)
    page = f"""<!doctype html>
<html lang=en><meta charset=utf-8>
<title>tamgen demo gallery</title>
<style>
body {{ font-family: sans-serif; margin: 2em; color: #222; }}
.row {{ display: flex; flex-wrap: wrap; gap: 12px; }}
figure {{ margin: 0; }}
img {{ width: 320px; border: 1px solid #ddd; }}
img.sheet {{ width: 640px; }}
figcaption {{ font-size: 0.85em; color: #555; }}
</style>
<h1>tamgen demo gallery</h1>
<p>Real-time hatching (Praun et al. 2001) and cartoon shading (Lake et al. 2000) with
silhouette edges, rendered through OpenGL by {esc(renderer)}. Generated {time.strftime(
        "%Y-%m-%d")}. <a href="overview.png">All in one picture</a>.</p>
<h2>Live viewer</h2>
<p>The same shaders in your browser (WebGL2, no server needed): drag to turn the model, right
or shift drag to move the light, wheel to zoom; pick any bundled model and pack, and screen
or surface coordinates (U: the surface column, strokes along the form).
<a href="viewer/index.html">Open it on its own</a>, or
<a href="viewer/index.html?uv=surface">on the surface</a>.</p>
<iframe src="viewer/index.html" title="live viewer: every bundled model and pack"
 width="960" height="600" style="border: 1px solid #ddd; max-width: 100%;"></iframe>
<h2>Turntable</h2>
<figure><img src="{esc(turntable)}" alt="{TURNTABLE_MODEL} turntable"><figcaption>
{TURNTABLE_MODEL}, sketch shading on the surface, model turning under a fixed light
</figcaption></figure>
{chr(10).join(rows)}
<h2>The packs</h2>
<div class=row>{contacts}</div>
</html>
"""
    (tmp / "index.html").write_text(page, encoding="utf-8")


def _parse_size(ctx, param, value: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in value.lower().split("x"))
    except ValueError:
        raise click.BadParameter(f"{value!r} is not WIDTHxHEIGHT, e.g. 1024x768") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise click.BadParameter("each side must be 16 to 8192 pixels")
    return w, h


@click.command("demo")
@click.option("-o", "--output", default="gallery", show_default=True,
              type=click.Path(file_okay=False), help="Folder to write the gallery into.")
@click.option("--size", default="1024x768", show_default=True, callback=_parse_size,
              metavar="WxH", help="Size of every picture.")
@force_option()
@quiet_option()
def demo_cmd(output, size, force, quiet):
    # The help (below) counts VIEWS, so that it cannot fall behind them.
    paths = build_gallery(output, force=force, quiet=quiet, size=size)
    lines = [f"wrote {output} in {waited():.0f} s:"]
    lines += [f"  {key:<9} {paths[key]}" for key in ("index", "overview", "turntable")]
    say("\n".join(lines), quiet)


_NUMBERS = ("no", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten")
demo_cmd.help = (
    "Render the demo gallery: every bundled model in sketch and cartoon shading.\n\n"
    f"{_NUMBERS[len(VIEWS)].capitalize()} views per model ("
    + "; ".join(view.caption for view in VIEWS)
    + "), the packs' contact sheets, a turntable GIF, index.html and one overview.png."
)
