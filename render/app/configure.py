"""A Scene set up from the options ``tamgen render`` and ``tamgen view`` share.

The command line (:mod:`tamgen.cli.render`) parses the options; the window
(:mod:`.window`) and the render command both turn them into a scene here, so
the two draw the same frame for the same options.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

import click


def configure(scene: Any, opts: dict[str, Any]) -> None:
    """Apply the look options to a :class:`tamgen.render.Scene`: its parts, then each material."""
    scene.mode = opts["mode"]
    scene.up = opts["up"]
    scene.smooth_angle = smooth_angle(opts)
    scene.background = opts["background"]
    if not isinstance(opts["paper"], str):  # a paper size is the SVG writer's business
        scene.paper = opts["paper"]
    scene.ink = opts["ink"]
    scene.camera.rotation = opts["rotate"]
    scene.camera.zoom = opts["zoom"]
    scene.lighting.direction = opts["light"]
    scene.lighting.ambient = opts["ambient"]
    lines = scene.lines
    lines.silhouettes = not opts["no_silhouettes"]
    lines.boundaries = opts["boundaries"]
    lines.creases = opts["creases"]
    lines.width = opts["line_width"]
    lines.depth_scaled = opts["depth_lines"]
    lines.color = opts["line_color"]
    sketch = scene.material_of("sketch")
    sketch.per_pixel = opts["per_pixel"]
    sketch.tone = opts["tone"]
    sketch.contrast = opts["contrast"]
    sketch.texture_tone = not opts["no_texture_tone"]
    sketch.uv = opts["uv"]
    sketch.direction = opts["direction"]
    sketch.tiles = opts["tiles"]
    sketch.stroke_scale = opts["stroke_scale"]
    toon = scene.material_of("toon")
    toon.per_pixel = opts["per_pixel"]
    toon.ramp = opts["ramp"]
    toon.color = opts["color"]
    toon.threshold = opts["threshold"]


def smooth_angle(opts: dict[str, Any]) -> float | None:
    """The smoothing angle that --smooth-angle, --flat or --smooth ask for (one at most)."""
    given = [name for name in ("smooth_angle", "flat", "smooth")
             if opts.get(name) not in (None, False)]
    if len(given) > 1:
        names = " and ".join("--" + name.replace("_", "-") for name in given)
        raise click.UsageError(f"{names} contradict each other; give one")
    if opts.get("flat"):
        return 0.0
    if opts.get("smooth"):
        return 180.0
    return opts.get("smooth_angle")


@contextlib.contextmanager
def mesh_notes() -> Iterator[None]:
    """Print each repair made while reading a mesh inside the block as one stderr line."""
    import warnings

    from ..errors import MeshWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", MeshWarning)
        yield
    for w in caught:
        if issubclass(w.category, MeshWarning):
            click.echo(f"note: {w.message}", err=True)
        else:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)


def set_mesh_with_notes(scene: Any, mesh: Any) -> None:
    """``scene.set_mesh(mesh)``, printing each repair made on reading (see :func:`mesh_notes`)."""
    with mesh_notes():
        scene.set_mesh(mesh)


def make_scene(opts: dict[str, Any], size: tuple[int, int], ctx: Any = None,
               scale: float = 1.0, pack: bool = False) -> Any:
    """A Scene of ``size`` set up from the look options, its mesh read and pack loaded.

    ``scale`` grows the lines, strokes and tiles with a frame drawn that many
    times larger (render/app/scale.py); ``pack`` loads the pack in toon mode too.
    """
    from ..scene import Scene
    from .scale import apply_scale

    scene = Scene(width=size[0], height=size[1], ctx=ctx)
    configure(scene, opts)  # option mistakes end before the mesh is read
    set_mesh_with_notes(scene, opts["mesh"])
    quiet = opts.get("quiet", False)
    if opts["mode"] == "sketch" or pack:
        scene.set_pack(opts["tam"])
    apply_scale(scene, opts, scale, quiet)
    if scene.pack is not None and opts["uv"] == "surface":
        prepare_surface(scene, quiet)
    for note in scene.notes:
        click.echo(note, err=True)
    scene.notes.clear()
    return scene


def prepare_surface(scene: Any, quiet: bool) -> None:
    """Compute (or read from the cache) the surface coordinates, with a progress bar and notes."""
    from tamgen.progress import progress_bar

    from ..surface.mapping import STAGES

    with progress_bar(STAGES, "preparing surface coordinates", quiet) as bar:
        scene.surface_map(progress=bar.update)
    for note in scene.notes:
        click.echo(note, err=True)
    scene.notes.clear()


def render_turntable(scene: Any, n: int, orbit: str, quiet: bool,
                     alpha: bool = False) -> list[Any]:
    """``n`` frames of a full orbit of the model or the light, under a progress bar."""
    from tamgen.progress import progress_bar

    from .turntable import turntable_frames

    with progress_bar(n, "rendering turntable", quiet) as bar:
        return turntable_frames(scene, n, orbit, progress=bar.update, alpha=alpha)
