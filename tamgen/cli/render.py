"""``tamgen render``, ``tamgen view`` and ``tamgen models``.

Heavy modules (moderngl, trimesh) are imported inside the commands so that
``tamgen --help`` stays fast.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

from tamgen.cli.options import force_option, quiet_option
from tamgen.errors import TamgenError
from tamgen.messages import say
from tamgen.tone_map import DEFAULT_TONE, TONE_MODES

CONVENTIONS = (
    "Conventions: --light AZ,EL in degrees, azimuth 0 = light from the viewer, "
    "+90 = from the viewer's right, -90 = from the left, elevation up from the "
    "horizontal (negative values: --light=-90,20). --rotate YAW,PITCH in degrees turns "
    "the model (yaw about the vertical axis, pitch tips the top towards you). "
    "Up is +y, as glTF's spec has it; --up z turns a Z-up scan or CAD file upright. "
    "Colours are #RRGGBB or a CSS name (black, steelblue, ...)."
)
VIEW_KEYS = (
    "Mouse: left drag rotates the model, right drag (or shift + left drag) moves the light, "
    "wheel zooms. Keys: arrows move the light, T toggles sketch/toon, S silhouettes on/off, "
    "C creases on/off, B boundary edges on/off, P next pack, L per-pixel lighting, "
    "H threshold/blend tone, N normals: as asked, flat, smooth, "
    "U screen/surface texture coordinates, "
    "+/- zoom, R reset the view, F12 or X screenshot (PNG in the current folder), "
    "Q or Esc quits."
)


# ------------------------------------------------------------------ value parsers

def _pair(value: str | None, what: str) -> tuple[float, float] | None:
    if value is None:
        return None
    parts = value.replace(" ", "").split(",")
    try:
        a, b = (float(p) for p in parts)
    except ValueError:
        raise click.BadParameter(f"{value!r} is not {what}, two numbers like 30,20") from None
    return a, b


def parse_light(ctx: click.Context, param: click.Parameter, value: str | None):
    pair = _pair(value, "AZ,EL")
    if pair is not None and not -90.0 <= pair[1] <= 90.0:
        raise click.BadParameter(f"elevation {pair[1]:g} is outside -90..90 degrees")
    return pair


def parse_rotate(ctx: click.Context, param: click.Parameter, value: str | None):
    return _pair(value, "YAW,PITCH")


def parse_smooth_angle(ctx: click.Context, param: click.Parameter, value: str | None):
    if value is None:
        return None
    from tamgen.render.mesh.normals import check_smooth_angle

    try:
        return check_smooth_angle(value)
    except ValueError as exc:
        raise click.BadParameter(str(exc)) from None


def parse_size(ctx: click.Context, param: click.Parameter, value: str | None):
    if value is None:
        return None
    match = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", value)
    if not match:
        raise click.BadParameter(f"{value!r} is not WIDTHxHEIGHT, e.g. 1024x768")
    w, h = int(match.group(1)), int(match.group(2))
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise click.BadParameter(f"{w}x{h} is outside 16..8192 pixels a side")
    return w, h


def _option_parser(name: str) -> Callable[..., Any]:
    """A click callback running ``render.colors.<name>`` and reporting its error as usage."""
    def callback(ctx: click.Context, param: click.Parameter, value: str | None):
        if value is None:
            return None
        from tamgen.render import colors

        try:
            return getattr(colors, name)(value)
        except TamgenError as exc:
            raise click.BadParameter(str(exc)) from None
    return callback


def parse_direction_option(ctx: click.Context, param: click.Parameter, value: str | None):
    from tamgen.render.surface.direction_field import parse_direction

    try:
        return parse_direction(value)
    except TamgenError as exc:
        raise click.BadParameter(str(exc)) from None


parse_color_option = _option_parser("parse_color")
parse_ramp_option = _option_parser("parse_ramp")


def parse_paper_option(ctx: click.Context, param: click.Parameter, value: str | None):
    """A paper colour (an RGB triple), or a paper size for SVG output (kept as text)."""
    from tamgen.vector.document import is_paper_size

    if value is not None and is_paper_size(value):
        return value
    try:
        return parse_color_option(ctx, param, value)
    except click.BadParameter:
        raise click.BadParameter(f"{value!r} is neither a colour (#RRGGBB or a CSS name) nor "
                                 "a paper size (A5, A4, A3, A2, letter, legal, tabloid or "
                                 "WxHmm)") from None


# ------------------------------------------------------------------ shared options

def tone_options() -> list[Any]:
    """``--tone``, ``--contrast`` and ``--no-texture-tone`` as click decorators."""
    return [
        click.option("--tone", type=click.Choice(list(TONE_MODES)), default=DEFAULT_TONE,
                     show_default=True,
                     help="Sketch: threshold = one fetch of the pack's threshold map per pixel "
                          "(continuous tone, crisp strokes; Webb et al. 2002); blend = Praun's "
                          "blend of the two nearest tones."),
        click.option("--contrast", type=click.FloatRange(0.1, 10.0), default=1.0,
                     show_default=True,
                     help="Sketch: exponent on the light before it becomes darkness "
                          "(above 1: darker shadows and mid-tones; highlights stay white)."),
        click.option("--no-texture-tone", is_flag=True,
                     help="Sketch: do not darken the tone by the mesh's vertex colours or "
                          "base-colour texture."),
    ]


def look_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """The options that set how a frame looks, shared by render and view."""
    options = [
        click.argument("mesh", required=False, default="goblet", metavar="[MESH|MODEL]"),
        click.option("--mode", type=click.Choice(["sketch", "toon"]), default="sketch",
                     show_default=True, help="Pen-and-ink/pencil hatching or cartoon shading."),
        click.option("--light", callback=parse_light, metavar="AZ,EL", default="30,30",
                     show_default=True, help="Light direction in degrees (see conventions)."),
        click.option("--rotate", callback=parse_rotate, metavar="YAW,PITCH", default="20,15",
                     show_default=True, help="Model rotation in degrees."),
        click.option("--up", type=click.Choice(["y", "z", "x", "-y", "-z", "-x"]), default="y",
                     show_default=True,
                     help="The model axis that points up. y is glTF's convention and most "
                          "game assets'; scans and CAD files (STL, PLY) are often z."),
        click.option("--zoom", type=click.FloatRange(min=0.05, max=50.0), default=1.0,
                     show_default=True, help="Camera zoom; 1 fits the model."),
        click.option("--no-silhouettes", is_flag=True, help="Do not draw silhouette edges."),
        click.option("--boundaries", is_flag=True, help="Also draw open boundary edges."),
        click.option("--creases", type=click.FloatRange(min=0.0, max=180.0, min_open=True),
                     metavar="DEG", default=None,
                     help="Also draw edges whose dihedral angle exceeds DEG degrees "
                          "[default: no crease lines]."),
        click.option("--line-width", type=click.FloatRange(min=0.0, max=64.0, min_open=True),
                     default=2.0, show_default=True, metavar="PX", help="Line width in pixels."),
        click.option("--depth-lines", is_flag=True,
                     help="Thin lines with distance (Lake et al.) instead of one width."),
        click.option("--line-color", callback=parse_color_option, default="black",
                     show_default=True, metavar="C", help="Line colour."),
        click.option("--background", callback=parse_color_option, default=None, metavar="C",
                     help="Background colour [default: the paper colour, white]."),
        click.option("--tam", "tam", default="pencil", show_default=True, metavar="PACK",
                     help="Pack folder, or a bundled pack: pencil, ink."),
        click.option("--paper", callback=parse_paper_option, default="white",
                     metavar="C|A4|A3|letter|WxHmm", show_default=True,
                     help="Sketch: paper colour; for an .svg output also the paper size "
                          "(turned to the frame; default: the frame at 96 px per inch)."),
        click.option("--ink", callback=parse_color_option, default="black", metavar="C",
                     show_default=True, help="Sketch: ink colour."),
        click.option("--ambient", type=click.FloatRange(0.0, 1.0), default=0.1,
                     show_default=True, help="Light on faces turned away from the light."),
        click.option("--per-pixel", is_flag=True,
                     help="Light per pixel, not per vertex (toon: shadow edges follow smooth "
                          "curves, not the triangles)."),
        click.option("--smooth-angle", callback=parse_smooth_angle, default=None,
                     metavar="DEG",
                     help="Split normals at edges sharper than DEG degrees, replacing a file's "
                          "own normals [default: the file's, else 30, Blender's auto smooth]."),
        click.option("--flat", is_flag=True, help="Flat faces: every face its own normal."),
        click.option("--smooth", is_flag=True, help="Smooth normals across every edge."),
        *tone_options(),
        click.option("--uv", type=click.Choice(["screen", "mesh", "surface"]), default="screen",
                     show_default=True,
                     help="Sketch: screen-space texture coordinates, the mesh's own UVs, or "
                          "surface coordinates along a direction field (lapped patches, "
                          "cached in $XDG_CACHE_HOME/tamgen)."),
        click.option("--direction", callback=parse_direction_option, default="curvature",
                     show_default=True, metavar="curvature|X,Y,Z",
                     help="Sketch, --uv surface: strokes follow the direction of largest "
                          "curvature, or a fixed model-space direction (0,1,0 = vertical)."),
        click.option("--tiles", type=click.FloatRange(min=0.01, max=1000.0), default=None,
                     metavar="N", help="Sketch, --uv surface: TAM tiles across the model "
                     "[default: one texel about one pixel at zoom 1 and 1024x768]."),
        click.option("--surface-quality", type=click.Choice(["auto", "speed", "quality"]),
                     default="auto", show_default=True,
                     help="Sketch, --uv surface: quality = anisotropic filtering at grazing "
                          "angles and the threshold tone blended between its steps; speed = "
                          "the level the strokes' width asks for, point-sampled along them "
                          "(strokes thin instead of thickening); auto = quality on a GPU, "
                          "speed on a software rasteriser (llvmpipe), where quality costs "
                          "about twice the frame."),
        click.option("--stroke-scale", type=click.FloatRange(min=0.01, max=100.0),
                     default=1.0, show_default=True,
                     help="Sketch, screen UVs: screen pixels per texel of the pack."),
        click.option("--ramp", callback=parse_ramp_option, default=None, metavar="C1,C2,…",
                     help="Toon: band colours, lit first, or a ramp image (left = shadow, "
                          "right = lit) [default: --color lit and a darker shadow]."),
        click.option("--color", callback=parse_color_option, default=None, metavar="C",
                     help="Toon: material colour [default: the mesh's colours, else gold]."),
        click.option("--threshold", type=click.FloatRange(0.0, 1.0, min_open=True,
                                                          max_open=True),
                     default=0.5, show_default=True,
                     help="Toon, 2 bands: light intensity where lit turns to shadow."),
    ]
    for option in reversed(options):
        func = option(func)
    return func


def _command_help(text: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    def wrap(func: Callable[..., Any]) -> Callable[..., Any]:
        func.__doc__ = text
        return func
    return wrap


# ------------------------------------------------------------------ commands

@click.command("render")
@look_options
@click.option("--size", callback=parse_size, default="1024x768", show_default=True,
              metavar="WxH", help="Frame size in pixels.")
@click.option("-o", "--output", required=True, type=click.Path(path_type=Path),
              help="Output .png, .svg (a vector drawing) or .gif (with --turntable).")
@click.option("--turntable", type=click.IntRange(min=2, max=720), default=None, metavar="N",
              help="Write an animated GIF of N frames of a full orbit "
                   "[default: one PNG, no turntable].")
@click.option("--orbit", type=click.Choice(["model", "light"]), default="model",
              show_default=True, help="Turntable: spin the model or orbit the light.")
@click.option("--fps", type=click.FloatRange(min=1.0, max=60.0), default=20.0,
              show_default=True, help="Turntable: frames per second of the GIF.")
@click.option("--margin", type=float, default=None, metavar="MM",
              help="SVG: blank border in millimetres [default: 10 on paper, else 0].")
@click.option("--plotter", is_flag=True,
              help="SVG: centrelines only, no fills, every path at the line width.")
@force_option()
@quiet_option()
@_command_help(
    "Render MESH (a mesh file: OBJ, PLY, STL, OFF, GLB, glTF) or a bundled MODEL "
    "(see `tamgen models`; default goblet) to a PNG, an SVG drawing (-o x.svg: "
    "hatching and lines as vector paths, one Inkscape layer per tone and line set), "
    "or a turntable GIF.\n\n"
    + CONVENTIONS)
def render_cmd(**opts: Any) -> None:
    from tamgen.atomic import check_target

    out: Path = opts["output"]
    suffix = out.suffix.lower()
    if opts["turntable"] is None:
        source = click.get_current_context().get_parameter_source
        for name in ("orbit", "fps"):
            if source(name) == click.core.ParameterSource.COMMANDLINE:
                raise click.UsageError(f"--{name} only applies to a turntable; add "
                                       "--turntable N (and -o NAME.gif) or drop it")
    if suffix == ".svg" and opts["turntable"] is None:
        from tamgen.render.app.configure import make_scene
        from tamgen.render.app.outputs import write_svg

        return write_svg(opts, make_scene)
    if isinstance(opts["paper"], str):
        raise click.BadParameter(f"a paper size ({opts['paper']}) is for .svg output; "
                                 "give a colour, or write a .svg", param_hint="'--paper'")
    if opts["turntable"] is None and suffix != ".png":
        raise click.BadParameter(f"{out} must end in .png or .svg (--turntable N: .gif)",
                                 param_hint="'-o'")
    if opts["turntable"] is not None and suffix != ".gif":
        raise click.BadParameter(f"a turntable is an animated GIF; name it .gif, not {out}",
                                 param_hint="'-o'")
    check_target(out, opts["force"], folder=False)  # fail before the (slow) rendering, not after

    from tamgen.render.app.configure import make_scene, render_turntable
    from tamgen.render.app.outputs import write_gif, write_png

    scene = make_scene(opts, opts["size"])
    if opts["turntable"] is None:
        write_png(scene.render(), out, opts["force"])
        say(f"wrote {out}", opts["quiet"])
        return
    frames = render_turntable(scene, opts["turntable"], opts["orbit"], opts["quiet"])
    write_gif(frames, out, opts["fps"], opts["force"])
    say(f"wrote {out} ({len(frames)} frames)", opts["quiet"])


@click.command("view")
@look_options
@click.option("--size", callback=parse_size, default="960x720", show_default=True,
              metavar="WxH", help="Window size.")
@click.option("--extra-tam", "extra_tams", multiple=True, metavar="PACK",
              help="More packs for the P key to cycle through (repeatable).")
@click.option("--frames", type=click.IntRange(min=1), default=None, metavar="N",
              help="Close after N frames and print the frame rate (scripted checks) "
                   "[default: run until closed].")
@quiet_option("No status messages (warnings still go to stderr).")
@_command_help(
    "Open a window showing MESH or a bundled MODEL (default goblet) with a pack; the "
    "pack is reloaded when it changes on disk.\n\n" + VIEW_KEYS + "\n\n" + CONVENTIONS)
def view_cmd(**opts: Any) -> None:
    from tamgen.render.app.window import run_viewer

    if isinstance(opts["paper"], str):
        raise click.BadParameter(f"a paper size ({opts['paper']}) is for `tamgen render -o "
                                 "x.svg`; give a colour", param_hint="'--paper'")
    run_viewer(opts)


@click.command("models")
@quiet_option("Only the names, one per line.")
def models_cmd(quiet: bool) -> None:
    """List the bundled models (use a name wherever a mesh is asked for)."""
    from tamgen.render.mesh.models import describe_model, list_models, load_model

    for name in list_models():
        if quiet:
            click.echo(name)
            continue
        faces = len(load_model(name).faces)
        click.echo(f"{name:<8} {faces:>6} triangles  {describe_model(name)}")


__all__ = ["models_cmd", "render_cmd", "view_cmd"]
