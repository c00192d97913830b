"""``svg``: every image of the pack as a vector tile, and a layered sheet per level.

``tone{t}_mip{m}.svg`` draws image (t, m) from ``strokes.json`` as filled
stroke outlines (opacity = the stroke's ink), with the pieces of strokes that
wrap across the tile's edge clipped to the tile, so each file tiles
seamlessly; ``layers_mip{m}.svg`` holds level m with one Inkscape layer per
tone (the strokes that tone introduced). Units are the level's pixels.
See tamgen/vector/tiles.py.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..pack import Pack
from ..progress import Progress
from .manifest import base_manifest, write_manifest

FORMAT = "svg"
TILE_NAME = "tone{t}_mip{m}.svg"
LAYERS_NAME = "layers_mip{m}.svg"


def write_into(pack: Pack, folder: Path, progress: Progress) -> dict[str, Any]:
    """Write the tiles, the layered sheets and the manifest into the (empty) ``folder``."""
    from ..vector.hatching import pack_strokes
    from ..vector.tiles import layers_tile, level_pieces, tone_tile
    from ..work import check_work, svg_tile_work

    strokes = pack_strokes(pack)
    # Drawing them was checked as they were read; writing them per tile is its own work.
    check_work(f"writing the {len(strokes)} strokes of pack {pack.name} into "
               f"{(pack.n_tones + 1) * pack.n_levels} SVG tiles",
               svg_tile_work(strokes, pack.n_levels, pack.n_tones),
               "use fewer tones or levels, or export the raster formats")
    tiles = [[""] * pack.n_levels for _ in range(pack.n_tones)]
    layers = []
    for m in range(pack.n_levels):
        pieces = level_pieces(pack, strokes, m)
        for t in range(pack.n_tones):
            name = TILE_NAME.format(t=t, m=m)
            write_text(folder / name, tone_tile(pack, m, t, pieces))
            tiles[t][m] = name
            progress.update(1)
        name = LAYERS_NAME.format(m=m)
        write_text(folder / name, layers_tile(pack, m, pieces))
        layers.append(name)
        progress.update(1)
    manifest = base_manifest(pack, FORMAT)
    manifest["files"] = tiles
    manifest["layers"] = layers
    manifest["layout"] = ("files[t][m] is tone t at level m as an SVG tile of sizes[m] px "
                          "(strokes of tones 0..t introduced at level m or coarser, filled "
                          "outlines with fill-opacity = ink; wrapped pieces clipped to the "
                          "tile, so it repeats seamlessly); layers[m] is level m with one "
                          "Inkscape layer per tone holding the strokes it introduced: show "
                          "layers 0..t for tone t")
    write_manifest(manifest, folder)
    return manifest


def write_text(path: Path, text: str) -> None:
    """Write one SVG file ("\\n" line ends on every platform: the same bytes everywhere)."""
    path.write_text(text, encoding="utf-8", newline="\n")


def n_files(pack: Pack) -> int:
    """Number of SVG files :func:`write_into` writes (for the progress bar)."""
    return (pack.n_tones + 1) * pack.n_levels
