"""The tone options shared by ``tamgen render`` and ``tamgen view``."""

from __future__ import annotations

from typing import Any

import click

from .tone_map import DEFAULT_TONE, TONE_MODES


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


def configure_tone(scene: Any, opts: dict[str, Any]) -> None:
    """Apply the tone options to a :class:`render.Scene`."""
    scene.tone = opts["tone"]
    scene.contrast = opts["contrast"]
    scene.texture_tone = not opts["no_texture_tone"]
