"""Writing a rendered frame to a file: PNG, turntable GIF, SVG drawing.

Each is written to a temporary sibling and renamed into place
(:mod:`tamgen.atomic`), so a failure leaves nothing half-written.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import click
import numpy as np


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
    from tamgen.vector.document import PX_MM, SvgOptionError, layout

    from ..svg.drawing import render_svg

    out: Path = opts["output"]
    if opts["mode"] != "sketch":
        raise click.BadParameter(f"SVG output draws sketch mode only, not {opts['mode']}; "
                                 "use --mode sketch, or write a .png", param_hint="'-o'")
    if opts["uv"] not in ("screen", "surface"):
        raise click.BadParameter(f"SVG output maps the pack with screen or surface "
                                 f"coordinates, not --uv {opts['uv']}; use --uv screen or --uv "
                                 "surface, or write a .png", param_hint="'-o'")
    paper = opts["paper"] if isinstance(opts["paper"], str) else None  # else a colour
    frame = opts["print_frame"]
    pixel_mm = PX_MM / frame.scale  # without paper: the 1x drawing's page
    try:
        layout(*frame.size, paper, opts["margin"], pixel_mm)  # refuse bad paper before drawing
    except SvgOptionError as exc:
        hint = "'--margin'" if "margin" in str(exc) else "'--paper'"
        raise click.BadParameter(str(exc), param_hint=hint) from None
    check_target(out, opts["force"])
    scene = make_scene(opts, frame.size, scale=frame.scale)
    drawing = render_svg(scene, paper=paper, margin_mm=opts["margin"],
                         plotter=opts["plotter"], pixel_mm=pixel_mm)
    with atomic_file(out, opts["force"]) as tmp:
        tmp.write_text(drawing.svg, encoding="utf-8", newline="\n")
    if not opts["quiet"]:
        st = drawing.stats
        click.echo(f"wrote {out} ({st['paths']} paths: {st['hatching_paths']} hatching, "
                   f"{st['line_paths']} lines; pen-up travel {plain_mm(st['travel_before_mm'])}"
                   f" -> {plain_mm(st['travel_after_mm'])} after ordering)", err=True)


def is_blank(image: Any, alpha: bool) -> bool:
    """Whether nothing of the model is in a rendered frame: every pixel the background."""
    pixels = np.asarray(image)
    return not pixels[..., 3].any() if alpha else bool((pixels == pixels[0, 0]).all())


def warn_blank(opts: dict[str, Any]) -> None:
    """One line on stderr (whatever ``--quiet``) for an output with nothing of the model in it."""
    from tamgen.messages import warn

    warn(f"nothing of {opts['mesh']} is in the frame at --zoom {opts['zoom']:g} (the "
         "camera is inside the model or past it): use a smaller --zoom")


def plain_mm(value: float) -> str:
    """A length in mm as people write it: ``3716910 mm``, ``38.5 mm`` (never ``3.7e+06``)."""
    return f"{value:.0f} mm" if abs(value) >= 100 else f"{value:.1f} mm"


def write_png(image: Any, out: Path, force: bool, dpi: float | None = None,
              text: dict[str, str] | None = None) -> None:
    """Write a frame as a tagged PNG, atomically (``force`` replaces tamgen's own).

    ``image`` is RGB or RGBA uint8, or 16-bit grey; ``dpi`` is written as the
    PNG's resolution, ``text`` as more text chunks.
    """
    from PIL import Image

    from tamgen.atomic import atomic_file
    from tamgen.ownership import png_info

    info = png_info()
    for key, value in (text or {}).items():
        info.add_text(key, value)
    extra = {} if dpi is None else {"dpi": (float(dpi), float(dpi))}
    if image.dtype == np.uint16:
        picture = Image.fromarray(image)
    else:
        picture = Image.fromarray(image, mode="RGBA" if image.shape[2] == 4 else "RGB")
    with atomic_file(out, force) as tmp:
        picture.save(tmp, format="PNG", pnginfo=info, **extra)


def on_page(image: np.ndarray, page: tuple[int, int], offset: tuple[int, int],
            background: tuple[int, ...]) -> np.ndarray:
    """``image`` placed at ``offset`` on a page of ``page`` pixels filled with ``background``.

    ``background`` has one value per channel of ``image`` (alpha 0 for a
    transparent page).
    """
    out = np.empty((page[1], page[0], *image.shape[2:]), dtype=image.dtype)
    out[...] = np.asarray(background, dtype=image.dtype)
    h, w = image.shape[:2]
    x0, y0 = offset
    out[y0:y0 + h, x0:x0 + w] = image
    return out


def write_sequence(frames: list[Any], out: Path, force: bool, dpi: float | None = None) -> None:
    """Write turntable frames as ``frame-000.png``, ... into the folder ``out``, atomically.

    The folder is tamgen's (its record lists the frames), so ``--force``
    replaces it only while it holds nothing else.
    """
    from PIL import Image

    from tamgen.atomic import atomic_dir
    from tamgen.ownership import png_info

    digits = max(3, len(str(len(frames) - 1)))
    extra = {} if dpi is None else {"dpi": (float(dpi), float(dpi))}
    with atomic_dir(out, force, kind="turntable") as tmp:
        for i, image in enumerate(frames):
            mode = "RGBA" if image.shape[2] == 4 else "RGB"
            Image.fromarray(image, mode=mode).save(tmp / f"frame-{i:0{digits}d}.png",
                                                   format="PNG", pnginfo=png_info(), **extra)


def write_gif(frames: list[Any], out: Path, fps: float, force: bool) -> None:
    """Write turntable frames as an animated GIF, atomically."""
    from tamgen.atomic import atomic_file

    from .turntable import save_gif

    with atomic_file(out, force) as tmp:
        save_gif(frames, tmp, fps)
