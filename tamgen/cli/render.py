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

from tamgen.cli.options import force_option, parse_smooth_angle, quiet_option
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
# The paper sizes tamgen.vector.document.PAPER_SIZES takes, for the help (kept here so that
# `tamgen render --help` does not import numpy; tests/test_rough_edges.py checks them).
PAPER_NAMES = ("A5", "A4", "A3", "A2", "letter", "legal", "tabloid")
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


def parse_background_option(ctx: click.Context, param: click.Parameter, value: str | None):
    """A colour, or ``transparent`` (PNG alpha)."""
    if value is not None and value.strip().lower() == "transparent":
        return "transparent"
    return parse_color_option(ctx, param, value)
parse_ramp_option = _option_parser("parse_ramp")


def one_pack(ctx: click.Context, param: click.Parameter, value: tuple[str, ...]) -> str:
    """``--tam`` once: a second one would silently win over the first."""
    if len(value) > 1:
        more = (" (`tamgen view` takes more packs with --extra-tam)"
                if ctx.info_name == "view" else "")
        raise click.BadParameter(f"given {len(value)} times ({', '.join(value)}); give one "
                                 f"pack{more}")
    return value[0] if value else "pencil"


def parse_paper_option(ctx: click.Context, param: click.Parameter, value: str | None):
    """A paper colour (an RGB triple), or a paper size for SVG output (kept as text)."""
    from tamgen.vector.document import is_paper_size

    if value is not None and is_paper_size(value):
        return value
    try:
        return parse_color_option(ctx, param, value)
    except click.BadParameter:
        raise click.BadParameter(f"{value!r} is neither a colour (#RRGGBB or a CSS name) nor "
                                 f"a paper size ({', '.join(PAPER_NAMES)} or WxHmm)") from None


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
        click.option("--boundaries/--no-boundaries", default=True, show_default=True,
                     help="Draw open boundary edges, where an open mesh ends (part of its "
                          "outline; a closed mesh has none)."),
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
        click.option("--background", callback=parse_background_option, default=None,
                     metavar="C|transparent",
                     help="Background colour, or transparent (PNG alpha) [default: the paper "
                          "colour, white]."),
        click.option("--tam", "tam", default=("pencil",), multiple=True, callback=one_pack,
                     show_default=True, metavar="PACK",
                     help="Pack folder, or a bundled pack: pencil, ink."),
        click.option("--paper", callback=parse_paper_option, default="white",
                     metavar="C|SIZE", show_default=True,
                     help="Sketch: paper colour; for an .svg output or a --dpi page also the "
                          f"paper size: {', '.join(PAPER_NAMES)} or WxHmm (turned to the "
                          "frame; default: the frame at 96 px per inch)."),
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
                     show_default=True, metavar="curvature|along|X,Y,Z",
                     help="Sketch, --uv surface: strokes follow the direction of largest "
                          "curvature (across the form: around a tube), of least (along: "
                          "along a tube, a cable, a stem), or a fixed model-space direction "
                          "(0,1,0 = vertical)."),
        click.option("--tiles", type=click.FloatRange(min=0.01, max=1000.0), default=None,
                     metavar="N", help="Sketch, --uv surface: TAM tiles across the model "
                     "[default: one texel about one pixel in the frame; a still's --zoom above 1 "
                     "grows them]."),
        click.option("--surface-quality", type=click.Choice(["auto", "speed", "quality"]),
                     default="auto", show_default=True,
                     help="Sketch, --uv surface: quality = the pack's texels reconstructed "
                          "with a cubic (strokes keep their width and grain), anisotropic "
                          "filtering at grazing angles, patch borders blended; speed = one "
                          "bilinear fetch at the level the strokes' width asks for, "
                          "point-sampled along them; auto = quality, except speed in "
                          "tamgen view on a software rasteriser (llvmpipe), where quality "
                          "costs about twice the frame."),
        click.option("--stroke-scale", type=click.FloatRange(min=0.01, max=100.0),
                     default=1.0, show_default=True,
                     help="Sketch, screen UVs: screen pixels per texel of the pack."),
        click.option("--ramp", callback=parse_ramp_option, default=None, metavar="C1,C2,…",
                     help="Toon: band colours, shadow first (as a ramp image reads, left to "
                          "right), or a ramp image (left = shadow, right = lit) [default: "
                          "--color lit and a darker shadow]."),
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
              metavar="WxH", help="Frame size in pixels (the drawing's; --scale multiplies it).")
@click.option("--scale", type=click.FloatRange(min=0.1, max=16.0), default=None, metavar="S",
              help="Draw the frame S times larger than --size: lines, strokes and tiles grow "
                   "with it (the pack is redrawn larger, so strokes stay crisp): the same "
                   "drawing at S times the detail, e.g. 4 for print  [default: 1].")
@click.option("--dpi", type=click.FloatRange(min=10.0, max=4800.0), default=None, metavar="D",
              help="With a paper size (--paper A4, letter, WxHmm, ...): fill the paper inside "
                   "--margin with the --size drawing at D dots per inch (the scale follows); "
                   "a .png is then the whole page, tagged with its dpi  [default: no page; 96 "
                   "dpi, times --scale]")
@click.option("-o", "--output", required=True, type=click.Path(path_type=Path),
              help="Output .png, .svg (a vector drawing), or with --turntable a .gif or a "
                   "folder (a PNG sequence).")
@click.option("--turntable", type=click.IntRange(min=2, max=720), default=None, metavar="N",
              help="Write N frames of a full orbit: an animated GIF (-o NAME.gif) or a "
                   "numbered PNG sequence (-o FOLDER) [default: one image, no turntable].")
@click.option("--orbit", type=click.Choice(["model", "light"]), default="model",
              show_default=True, help="Turntable: spin the model or orbit the light.")
@click.option("--fps", type=click.FloatRange(min=1.0, max=60.0), default=20.0,
              show_default=True, help="Turntable GIF: frames per second.")
@click.option("--passes", is_flag=True,
              help="PNG: also write the passes to composite, aligned with it: NAME.hatching.png "
                   "(the ink, its coverage as alpha), NAME.lines.png, NAME.toon.png (RGBA on "
                   "transparent) and NAME.depth.png (16-bit distance, near = black).")
@click.option("--margin", type=float, default=None, metavar="MM",
              help="SVG, or a --dpi page: blank border in millimetres [default: 10 on paper, "
                   "else 0].")
@click.option("--plotter", is_flag=True,
              help="SVG: centrelines only, no fills, at the line width; strokes are thinned "
                   "or dropped to keep the PNG's tone.")
@force_option()
@quiet_option()
@_command_help(
    "Render MESH (a mesh file: OBJ, PLY, STL, OFF, GLB, glTF) or a bundled MODEL "
    "(see `tamgen models`; default goblet) to a PNG, an SVG drawing (-o x.svg: "
    "hatching and lines as vector paths, one Inkscape layer per tone and line set), "
    "or a turntable (GIF or PNG sequence).\n\n"
    + CONVENTIONS)
def render_cmd(**opts: Any) -> None:
    from tamgen.atomic import check_target

    out: Path = opts["output"]
    suffix = out.suffix.lower()
    check_render_options(opts)
    opts["print_frame"] = _print_frame(opts)
    if suffix == ".svg" and opts["turntable"] is None:
        from tamgen.render.app.configure import make_scene
        from tamgen.render.app.outputs import write_svg

        return write_svg(opts, make_scene)
    if opts["turntable"] is None and suffix != ".png":
        raise click.BadParameter(f"{out} must end in .png or .svg (--turntable N: .gif or a "
                                 "folder)", param_hint="'-o'")
    if opts["turntable"] is not None and suffix not in (".gif", ""):
        raise click.BadParameter(f"a turntable is an animated GIF (NAME.gif) or a folder of "
                                 f"PNGs (a name without a suffix), not {out}", param_hint="'-o'")
    sequence = opts["turntable"] is not None and suffix == ""
    check_target(out, opts["force"], folder=sequence)  # fail before the (slow) rendering
    if opts["passes"]:
        from tamgen.render.app.passes import pass_paths

        for path in pass_paths(out).values():
            check_target(path, opts["force"], folder=False)

    from tamgen.render.app.configure import make_scene, render_turntable
    from tamgen.render.app.outputs import is_blank, warn_blank, write_gif, write_png, write_sequence

    frame = opts["print_frame"]
    scene = make_scene(opts, frame.size, scale=frame.scale, pack=opts["passes"])
    alpha = opts["background"] == "transparent"
    if opts["turntable"] is None:
        image = scene.render(alpha=alpha)
        if is_blank(image, alpha):
            warn_blank(opts)  # written all the same: it is what was asked for
        write_png(_paged(image, frame, opts), out, opts["force"], dpi=frame.dpi)
        wrote = [str(out)]
        if opts["passes"]:
            from tamgen.render.app.passes import pass_paths, render_passes

            paths = pass_paths(out)
            for name, (image, text) in render_passes(scene).items():
                path = paths[name]
                write_png(_paged(image, frame, opts, clear=True), path, opts["force"],
                          dpi=frame.dpi, text=text)
                wrote.append(path.name)
        say(f"wrote {', '.join(wrote)}", opts["quiet"])
        return
    frames = render_turntable(scene, opts["turntable"], opts["orbit"], opts["quiet"],
                              alpha=alpha)
    if all(is_blank(f, alpha) for f in frames):
        warn_blank(opts)
    if sequence:
        write_sequence([_paged(f, frame, opts) for f in frames], out, opts["force"],
                       dpi=frame.dpi)
        say(f"wrote {out}/ ({len(frames)} frames: frame-000.png .. "
            f"frame-{len(frames) - 1:03d}.png)", opts["quiet"])
        return
    write_gif(frames, out, opts["fps"], opts["force"])
    say(f"wrote {out} ({len(frames)} frames)", opts["quiet"])


# Options that only change some outputs: (option, applies?, where it applies).  Given where
# it changes nothing, an option is a usage mistake (exit 2), as a typo would be: one rule.
def _sketch(o: dict[str, Any]) -> bool:
    return o["mode"] == "sketch" or o["passes"]


def _svg(o: dict[str, Any]) -> bool:
    return o["output"].suffix.lower() == ".svg" and o["turntable"] is None


RENDER_OPTION_RULES: list[tuple[str, Callable[[dict[str, Any]], bool], str]] = [
    ("tone", _sketch, "sketch mode (--mode sketch)"),
    ("contrast", _sketch, "sketch mode (--mode sketch)"),
    ("no_texture_tone", _sketch, "sketch mode (--mode sketch)"),
    ("ink", _sketch, "sketch mode (--mode sketch)"),
    ("uv", _sketch, "sketch mode (--mode sketch)"),
    ("direction", lambda o: _sketch(o) and o["uv"] == "surface", "--uv surface"),
    ("tiles", lambda o: _sketch(o) and o["uv"] == "surface", "--uv surface"),
    ("stroke_scale", lambda o: _sketch(o) and o["uv"] == "screen",
     "screen coordinates (--uv screen, the default)"),
    ("ramp", lambda o: o["mode"] == "toon" or o["passes"], "toon mode (--mode toon)"),
    ("color", lambda o: o["mode"] == "toon" or o["passes"], "toon mode (--mode toon)"),
    ("threshold", lambda o: o["mode"] == "toon" or o["passes"], "toon mode (--mode toon)"),
    ("plotter", _svg, "an .svg output"),
    ("margin", lambda o: _svg(o) or o["dpi"] is not None, "an .svg output or a --dpi page"),
    ("orbit", lambda o: o["turntable"] is not None, "a turntable (--turntable N)"),
    ("fps", lambda o: o["turntable"] is not None and o["output"].suffix.lower() == ".gif",
     "a turntable GIF (--turntable N -o NAME.gif)"),
    ("passes", lambda o: o["output"].suffix.lower() == ".png" and o["turntable"] is None,
     "a .png output"),
]


def check_render_options(opts: dict[str, Any]) -> None:
    """Refuse an option given where it changes nothing (see :data:`RENDER_OPTION_RULES`)."""
    source = click.get_current_context().get_parameter_source
    for name, applies, where in RENDER_OPTION_RULES:
        if source(name) in (None, click.core.ParameterSource.DEFAULT):
            continue
        if not applies(opts):
            flag = "--" + name.replace("_", "-")
            raise click.UsageError(f"{flag} only applies to {where}; change that or drop {flag}")
    if opts["background"] == "transparent" and (
            _svg(opts) or (opts["turntable"] is not None
                           and opts["output"].suffix.lower() == ".gif")):
        raise click.UsageError("--background transparent is for PNG output (an SVG has no "
                               "background; a GIF has no alpha: write a PNG sequence, "
                               "-o FOLDER)")


def _print_frame(opts: dict[str, Any]) -> Any:
    """The frame ``--size``, ``--scale``, ``--dpi`` and ``--paper`` ask for (usage mistakes: 2)."""
    from tamgen.render.app.scale import ScaleError, print_frame
    from tamgen.vector.document import SvgOptionError

    paper = opts["paper"] if isinstance(opts["paper"], str) else None
    if paper is not None and opts["dpi"] is None and opts["output"].suffix.lower() != ".svg":
        raise click.BadParameter(f"a paper size ({paper}) is for .svg output or a --dpi page; "
                                 "give a colour, add --dpi D, or write a .svg",
                                 param_hint="'--paper'")
    try:
        return print_frame(opts["size"], opts["scale"], opts["dpi"], paper, opts["margin"])
    except (ScaleError, SvgOptionError) as exc:
        raise click.UsageError(str(exc)) from None


def _paged(image: Any, frame: Any, opts: dict[str, Any], clear: bool = False) -> Any:
    """``image`` on its --dpi page (paper, background or clear around it), else as it is."""
    if frame.page is None:
        return image
    from tamgen.render.app.outputs import on_page
    from tamgen.render.colors import parse_color

    if image.ndim == 2:  # the depth pass: far
        fill: tuple[int, ...] = (65535,)
    elif image.shape[2] == 4:
        fill = (255, 255, 255, 0) if clear or opts["background"] == "transparent" else (
            *parse_color(opts["background"] or "white"), 255)
    else:
        fill = parse_color(opts["background"] or "white")
    return on_page(image, frame.page, frame.offset, fill[0] if image.ndim == 2 else fill)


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
