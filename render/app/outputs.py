"""Writing a rendered frame to a file: PNG, turntable GIF, SVG drawing.

Each is written to a temporary sibling and renamed into place
(:mod:`tamgen.atomic`), so a failure leaves nothing half-written.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import click


def write_svg(opts: dict[str, Any], make_scene: Callable[[dict[str, Any], tuple[int, int]], Any]
              ) -> None:
    """Check the options, draw the frame as SVG and write it atomically.

    Parameters
    ----------
    opts : dict
        ``tamgen render``'s options.
    make_scene : callable
        Builds the configured Scene from the options and the frame size.
    """
    from tamgen.atomic import atomic_file, check_target
    from tamgen.vector.document import SvgOptionError, layout

    from ..svg.drawing import render_svg

    out: Path = opts["output"]
    if opts["mode"] != "sketch":
        raise click.BadParameter(f"SVG output draws sketch mode only, not {opts['mode']}; "
                                 "use --mode sketch, or write a .png", param_hint="'-o'")
    paper = opts["paper"] if isinstance(opts["paper"], str) else None  # else a colour
    try:
        layout(*opts["size"], paper, opts["margin"])  # refuse bad paper before drawing
    except SvgOptionError as exc:
        hint = "'--margin'" if "margin" in str(exc) else "'--paper'"
        raise click.BadParameter(str(exc), param_hint=hint) from None
    check_target(out, opts["force"])
    scene = make_scene(opts, opts["size"])
    drawing = render_svg(scene, paper=paper, margin_mm=opts["margin"],
                         plotter=opts["plotter"])
    with atomic_file(out, opts["force"]) as tmp:
        tmp.write_text(drawing.svg, encoding="utf-8", newline="\n")
    if not opts["quiet"]:
        st = drawing.stats
        click.echo(f"wrote {out} ({st['paths']} paths: {st['hatching_paths']} hatching, "
                   f"{st['line_paths']} lines; pen-up travel {st['travel_before_mm']:g} -> "
                   f"{st['travel_after_mm']:g} mm after ordering)", err=True)


def write_png(image: Any, out: Path, force: bool) -> None:
    """Write an RGB frame as a tagged PNG, atomically (``force`` replaces tamgen's own)."""
    from PIL import Image

    from tamgen.atomic import atomic_file
    from tamgen.ownership import png_info

    with atomic_file(out, force) as tmp:
        Image.fromarray(image, mode="RGB").save(tmp, format="PNG", pnginfo=png_info())


def write_gif(frames: list[Any], out: Path, fps: float, force: bool) -> None:
    """Write turntable frames as an animated GIF, atomically."""
    from tamgen.atomic import atomic_file

    from .turntable import save_gif

    with atomic_file(out, force) as tmp:
        save_gif(frames, tmp, fps)
