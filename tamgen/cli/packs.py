"""``tamgen generate``, ``tamgen inspect`` and ``tamgen bake``."""

from __future__ import annotations

import contextlib
import json
import tempfile
from pathlib import Path

import click

from ..atomic import check_target
from ..bundled import resolve_pack
from ..errors import ParameterError, TamgenError
from ..messages import say, waited, warn
from ..pack import load_pack, write_pack
from ..params import PRESETS, load_preset, make_params, parse_set, size_problem
from ..progress import progress_bar
from .options import force_option, quiet_option, unicode_text


def _preset_default(key: str) -> str:
    """``--help``'s default of an option the preset sets: "  [default: 6, from the preset]"."""
    values = {name: load_preset(name)["params"][key] for name in PRESETS}
    if len(set(values.values())) == 1:
        return f"  [default: {next(iter(values.values()))}, from the preset]"
    return "  [default: from the preset: " + ", ".join(f"{k} {v}" for k, v in values.items()) + "]"


def _targets(text: str | None) -> list[float] | None:
    if text is None:
        return None
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise click.BadParameter("give increasing darknesses separated by commas, "
                                 "e.g. 0.1,0.3,0.5", param_hint="--targets") from None


def _summary(pack, seconds: float | None = None) -> str:
    """What a pack holds; ``seconds``: the whole command's time so far (``waited``)."""
    sizes = pack.sizes
    text = (f"{pack.n_tones} tones x {len(sizes)} levels ({sizes[0]}..{sizes[-1]} px), "
            f"{len(pack.strokes or [])} strokes")
    if seconds is not None:
        text += f", {seconds:.1f} s"
    return text


@click.command("generate")
@click.option("--preset", type=click.Choice(PRESETS), default="pencil", show_default=True,
              help="Starting parameters (a data file per preset).")
@click.option("--tones", type=click.IntRange(1, 64),
              help="Number of evenly spaced tones." + _preset_default("tones"))
@click.option("--targets", help="Explicit increasing darknesses, e.g. 0.1,0.25,0.4.  "
                   "[default: --tones spaced evenly over the preset's tone_range]")
@click.option("--size", type=int,
              help="Finest level in px: a power of two, 32..2048." + _preset_default("size"))
@click.option("--min-size", type=int,
              help="Coarsest level in px (power of two)." + _preset_default("min_size"))
@click.option("--candidates", type=click.IntRange(1, None),
              help="Random candidates per stroke (best of K)." + _preset_default("candidates"))
@click.option("--stroke", "stroke_path", type=click.Path(dir_okay=False),
              help="Your own stroke image (a dark stroke on light paper, a scan or photo; "
                   "running left to right), stretched to each stroke's length: its paper is "
                   "levelled to white and it is cropped to its ink; its width keeps the "
                   "ink's aspect ratio at the mean stroke length (600x30 px at 256 px: "
                   "8.3 px); --set width=PX sets it yourself.  [default: the preset's drawn "
                   "strokes]")
@click.option("--stroke-threshold", type=click.FloatRange(0.0, 1.0, max_open=True),
              default=None, metavar="T",
              help="--stroke: coverage (0..1) below which the scan counts as paper, after "
                   "its paper is levelled to white  [default: three of the paper's own "
                   "deviations, at least 0.02]")
@click.option("--seed", type=click.IntRange(0, None), default=0, show_default=True,
              help="Random seed: the same seed and parameters give a byte-identical pack.")
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE",
              help="Override any preset field; VALUE is JSON (e.g. width=2.0). Repeatable.")
@click.option("--name", callback=unicode_text,
              help="The pack's name, kept in its manifest.  [default: the folder's name is "
                   "shown; the manifest keeps the preset's, so the bytes do not depend on "
                   "where the pack is written]")
@click.option("-o", "--output", required=True, type=click.Path(file_okay=False),
              help="Pack folder to write.")
@force_option()
@quiet_option()
def generate_cmd(preset, tones, targets, size, min_size, candidates, stroke_path,
                 stroke_threshold, seed, sets, name, output, force, quiet):
    """Generate a tonal art map pack into OUTPUT, after Praun, Hoppe, Webb, Finkelstein 2001.

    Columns are tones light to dark, rows mip levels fine to coarse; every
    stroke of a lighter tone or coarser level stays in place in every darker
    tone and finer level, and tiles wrap.
    """
    from ..generator import generate, progress_steps

    if tones is not None and targets is not None:
        raise click.UsageError("give either --tones or --targets, not both")
    overrides = parse_set(sets)
    for key, value in (("tones", tones), ("targets", _targets(targets)), ("size", size),
                       ("min_size", min_size), ("candidates", candidates)):
        if value is not None:
            overrides[key] = value
    if stroke_threshold is not None and stroke_path is None:
        raise click.UsageError("--stroke-threshold only applies to a stroke image; add "
                               "--stroke PATH or drop --stroke-threshold")
    # Only a --stroke needs a folder (for its cleaned image): one made for every run was
    # left in the system temp folder by a killed generate.
    staging = (tempfile.TemporaryDirectory(prefix="tamgen-stroke-") if stroke_path is not None
               else contextlib.nullcontext(None))
    with staging as tmp:
        scan = None
        if stroke_path is not None:
            scan = _read_stroke(stroke_path, stroke_threshold, quiet)
            # The generator draws with the cleaned stroke (cleaning it again changes nothing).
            cleaned = Path(tmp) / "stroke.png"
            from ..stroke_image import coverage_png

            cleaned.write_bytes(coverage_png(scan.cover))
            overrides["style"] = "image"
            overrides["stroke_image"] = str(cleaned)
        params = make_params(preset, overrides)
        if scan is not None and "width" not in overrides:
            _warn_clamped_width(stroke_path, scan.cover, params)
        _warn_preview_tones(params.tones)
        check_target(output, force, folder=True)
        with progress_bar(progress_steps(params), "generating", quiet) as bar:
            pack = generate(preset=preset, seed=seed, params=params, progress=bar.update)
    pack.manifest["name"] = name or preset
    write_pack(pack, output, force=force)
    say(f"wrote {output}: {_summary(pack, waited())}; "
        f"check it with `tamgen inspect {output}`", quiet)


def _read_stroke(path: str, threshold: float | None, quiet: bool):
    """The user's stroke image, cleaned; its warnings and what was done, on stderr."""
    from ..stroke_image import read_stroke_image

    if not Path(path).is_file():
        raise ParameterError(f"--stroke: {path} does not exist; give a PNG or JPEG of a dark "
                             "stroke on white")
    try:  # unreadable or blank is the same usage mistake as missing (exit 2)
        scan = read_stroke_image(path, threshold=threshold)
    except TamgenError as exc:
        raise ParameterError(f"--stroke: {exc}") from None
    for note in scan.notes:
        warn(note)
    h, w = scan.source_shape
    if scan.levelled or scan.cover.size < 0.5 * h * w:
        levelled = (f"paper at grey {scan.paper:.0f} +- {scan.noise:.0f} levelled to white, "
                    if scan.levelled else "")
        say(f"note: stroke image {path}: {levelled}ink below {100 * scan.threshold:.0f}% "
            f"coverage taken as paper (--stroke-threshold), cropped from {w}x{h} to its ink, "
            f"{scan.cover.shape[1]}x{scan.cover.shape[0]} px", quiet)
    return scan


def _warn_clamped_width(path: str, cover, params) -> None:
    """A warning when the stroke image's aspect ratio asks for a width out of range."""
    from ..params import MAX_WIDTH, MIN_WIDTH, stroke_image_width

    wanted = stroke_image_width(cover, params.length_range, params.size)
    if not MIN_WIDTH <= wanted <= MAX_WIDTH:
        warn(f"stroke image {path}: its ink ({cover.shape[1]}x{cover.shape[0]} px) asks for "
             f"strokes {wanted:.1f} px wide at {params.size} px; clamped to {params.width:g} "
             f"px, so they are {'thinner' if wanted > MAX_WIDTH else 'wider'} than the image; "
             "crop it closer to its ink, change --size, or set --set width=PX")


def _warn_preview_tones(tones: int) -> None:
    """A warning when the previewer cannot show every tone of the pack."""
    if tones <= 8:
        return
    from tamgen.render.materials.textures import MAX_TAM_TEXTURES, TONES_PER_TEXTURE

    most = MAX_TAM_TEXTURES * TONES_PER_TEXTURE
    if tones > most:
        warn(f"{tones} tones: the pack is written, but `tamgen render` and `view` draw at "
             f"most {most} tones (exports take them all); use --tones {most} or fewer to "
             "preview it")


# A stroke thinner than this covers no pixel fully: scaled down, the hatching is a grey haze.
THIN_STROKE_PX = 0.75


def _warn_thin_strokes(source, baked, keep_width: bool) -> None:
    """A warning when scaling a pack down makes its strokes thinner than a pixel can draw."""
    before = (source.manifest.get("params") or {}).get("width")
    after = (baked.manifest.get("params") or {}).get("width")
    if keep_width or not isinstance(after, (int, float)) or after >= THIN_STROKE_PX:
        return
    was = f" (from {before:g} px at {source.sizes[0]} px)" if isinstance(before, (int, float)) \
        else ""
    warn(f"at {baked.sizes[0]} px the strokes are {after:.2g} px wide{was}, thinner than a "
         "pixel draws: a grey haze rather than lines; add --keep-width to keep their width "
         "(the pack's own levels of that size), or bake at a larger size")


@click.command("inspect")
@click.argument("pack")
@click.option("--json", "as_json", is_flag=True, help="Print the report as JSON (on stdout).")
@click.option("--tolerance", type=click.FloatRange(0, 1), default=0.02, show_default=True,
              help="Largest accepted tone error at any level.")
@quiet_option("Print nothing; the exit status alone says whether the pack passes.")
def inspect_cmd(pack, as_json, tolerance, quiet):
    """Quality report of PACK (a folder or a bundled pack name).

    Exits with 1 when the pack breaks nesting or wrapping or misses a target
    by more than the tolerance.
    """
    from ..quality import format_report, inspect_pack

    report = inspect_pack(load_pack(resolve_pack(pack)), tolerance=tolerance)
    if quiet:
        pass
    elif as_json:
        click.echo(json.dumps(report, indent=1))
    else:
        click.echo(format_report(report))
    return 0 if report["ok"] else 1


@click.command("bake")
@click.argument("pack")
@click.option("--size", type=int,
              help="Finest level in px (a power of two).  [default: the pack's own]")
@click.option("--keep-width", is_flag=True,
              help="At another size keep the strokes' width in px (the pack's levels of the "
                   "new sizes stay as they are) instead of scaling the whole tile; best "
                   "for shrinking.")
@click.option("--name", callback=unicode_text,
              help="The baked pack's name, kept in its manifest.  "
                   "[default: the source pack's given name, else the folder's]")
@click.option("-o", "--output", required=True, type=click.Path(file_okay=False),
              help="Pack folder to write.")
@force_option()
@quiet_option()
def bake_cmd(pack, size, keep_width, name, output, force, quiet):
    """Re-render PACK from its strokes.json into OUTPUT.

    At the pack's own size every image is reproduced bit for bit.  At another
    size the tile scales, stroke width included (or, with --keep-width, strokes
    keep their pixel width), and every level is re-fitted to its tone with the
    generator's own placement; the levels run down to the pack's minimum size.
    """
    from ..baking import bake

    if size is not None and size_problem(size) is not None:
        # Before the pack is read: a usage mistake, whatever the pack.
        raise click.BadParameter(size_problem(size), param_hint="'--size'")
    source = load_pack(resolve_pack(pack))
    check_target(output, force, folder=True)
    with progress_bar(source.n_tones, "baking", quiet) as bar:
        baked = bake(source, size=size, progress=bar.update,
                     mode="keep-width" if keep_width else "scale")
    if name:  # else the source's own, copied (a preset's name shows the folder's: Pack.name)
        baked.manifest["name"] = name
    write_pack(baked, output, force=force)
    say(f"wrote {output}: {_summary(baked, waited())}", quiet)
    _warn_thin_strokes(source, baked, keep_width)
    targets = baked.targets or []
    worst = max((abs(v - targets[t]) for t, row in enumerate(baked.measured())
                 for v in row), default=0.0) if len(targets) == baked.n_tones else 0.0
    if worst > 0.02:
        # A warning, so never silenced by --quiet.
        warn(f"at {baked.sizes[0]} px some levels are off their target by up to {worst:.3f}; "
             "generate at this size for exact tones")
