"""Export packs to engine-ready formats (packed-rgb, array, dds, zip, threshold) and as SVG tiles.

::

    from tamgen.export import export_pack, read_packed_rgb
    export_pack("pencil", "out/pencil-rgb", "packed-rgb")   # a folder or a bundled name
    images = read_packed_rgb("out/pencil-rgb")   # images[t][m], like Pack.images

Every format keeps the pack's own mip levels and writes a ``manifest.json``,
a GLSL snippet sampling its layout and a copy of the reference
``shaders/tam_sampling.glsl`` beside the images (``zip``: the pack's own
manifest and the reference snippet, inside the archive). Outputs are
written atomically and are byte-identical for the same pack.

These formats need only the pack, so they are part of the core.  The web
export draws a mesh with the previewer's shaders: it lives with the previewer,
as :func:`tamgen.render.web.export_web`, and writes through the same
:func:`write_export`.
"""

from __future__ import annotations

import errno
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import atomic_dir, atomic_file, check_target
from ..bundled import resolve_pack
from ..errors import PackError, TamgenError
from ..pack import Pack, load_pack
from ..progress import Progress
from . import archive, array, dds, packed_rgb, svg, threshold
from .archive import read_zip
from .array import read_array
from .dds import decode_dds, encode_dds, read_dds, read_dds_file
from .manifest import read_manifest
from .packed_rgb import read_packed_rgb
from .threshold import read_threshold, read_threshold_dds

# Format name -> module; ``zip`` writes one file, the others a folder.
FORMATS = {
    "packed-rgb": packed_rgb,
    "array": array,
    "dds": dds,
    "zip": archive,
    "threshold": threshold,
    "svg": svg,
}
# Formats written by the previewer's side (tamgen.render.web), named here so that the
# command line can offer them and export_pack can say where they are.
SCENE_FORMATS = ("web",)
# The formats that hold any pack's images bit for bit; svg draws from strokes.json instead
# (and web holds them too: tamgen.render.web.read_web).
IMAGE_FORMATS = ("packed-rgb", "array", "dds", "zip")

__all__ = [
    "FORMATS",
    "IMAGE_FORMATS",
    "decode_dds",
    "encode_dds",
    "export_pack",
    "n_steps",
    "output_path",
    "read_array",
    "read_dds",
    "read_dds_file",
    "read_manifest",
    "read_packed_rgb",
    "read_threshold",
    "read_threshold_dds",
    "read_zip",
    "resolve",
    "validate",
    "write_export",
]


class _NoProgress:
    def update(self, n_steps: int, current_item: object = None) -> None:
        pass


def resolve(pack_or_path: Pack | str | os.PathLike) -> Pack:
    """A Pack as given, or loaded from a folder or a bundled pack name."""
    if isinstance(pack_or_path, Pack):
        return pack_or_path
    if isinstance(pack_or_path, str):
        return load_pack(resolve_pack(pack_or_path))
    return load_pack(pack_or_path)


def validate(pack: Pack) -> None:
    """Check that an in-memory Pack can be exported; raise PackError naming the first problem.

    A loaded pack is always valid; a Pack built by hand may not be.
    """
    if pack.n_tones == 0 or not pack.images[0]:
        raise PackError("the pack has no images; generate one with `tamgen generate`")
    size0 = pack.images[0][0].shape[0] if pack.images[0][0].ndim == 2 else -1
    for t, levels in enumerate(pack.images):
        if len(levels) != len(pack.images[0]):
            raise PackError(f"tone {t} has {len(levels)} levels, tone 0 has "
                            f"{len(pack.images[0])}; every tone needs the same levels")
        for m, img in enumerate(levels):
            expect = (max(1, size0 >> m),) * 2
            if not isinstance(img, np.ndarray) or img.dtype != np.uint8 or img.shape != expect:
                got = (f"{img.dtype} {img.shape}" if isinstance(img, np.ndarray)
                       else type(img).__name__)
                raise PackError(f"image of tone {t} level {m} is {got}, expected uint8 "
                                f"{expect} (square tiles, each level half the one above)")


def n_steps(pack: Pack, format: str) -> int:
    """Progress steps :func:`export_pack` reports for ``format``."""
    return FORMATS[format].n_files(pack)


def output_path(out: str | os.PathLike, format: str) -> Path:
    """Where :func:`export_pack` writes ``format``: ``out``, with ``.zip`` added for a zip."""
    out = Path(out)
    if format == "zip" and out.suffix.lower() != ".zip":
        out = out.with_name(out.name + ".zip")
    return out


def export_pack(pack_or_path: Pack | str | os.PathLike, out: str | os.PathLike, format: str,
                force: bool = False, progress: Progress | None = None) -> Path:
    """Export a pack in one of :data:`FORMATS`.

    Parameters
    ----------
    pack_or_path : Pack, str or path-like
        The pack, its folder, or the name of a bundled pack (``pencil``, ``ink``).
    out : path-like
        The folder to create (the archive file for ``zip``: ``.zip`` is appended
        when ``out`` does not end in it).
    format : str
        ``"packed-rgb"``, ``"array"``, ``"dds"``, ``"zip"``, ``"threshold"`` or ``"svg"``
        (the web viewer: :func:`tamgen.render.web.export_web`).
    force : bool
        Replace an existing ``out``.
    progress : Progress, optional
        Advanced once per file written (see :func:`n_steps`).

    Returns
    -------
    Path
        What was written: ``out``, or ``out`` + ``.zip``.

    Raises
    ------
    TamgenError
        With one line when the format is unknown, the pack does not load, ``out``
        exists without ``force``, or writing fails; nothing is left half-written.
    """
    if format in SCENE_FORMATS:
        raise TamgenError(f"the {format} export draws a mesh with the previewer; call "
                          f"tamgen.render.web.export_web(pack, out) instead")
    if format not in FORMATS:
        raise TamgenError(f"unknown export format {format!r}; choose one of "
                          + ", ".join([*FORMATS, *SCENE_FORMATS]))
    module = FORMATS[format]
    if format == "zip":
        return write_export(pack_or_path, out, format, force, progress, module.write_zip_file,
                            folder=False)
    return write_export(pack_or_path, out, format, force, progress, module.write_into)


def write_export(pack_or_path: Pack | str | os.PathLike, out: str | os.PathLike, format: str,
                 force: bool, progress: Progress | None,
                 write: Callable[[Pack, Path, Progress], Any], folder: bool = True) -> Path:
    """Write one export of a pack atomically: what every export format shares.

    The existing output is refused (unless ``force`` and tamgen wrote it)
    before the pack is loaded; ``write(pack, target, progress)`` then fills a
    temporary folder (or file, when ``folder`` is False) that is renamed into
    place, and a write error (a full disk, a read-only folder) becomes one line
    with nothing left behind.
    """
    out = output_path(out, format)
    # Refuse an existing output before loading anything, so the mistake costs nothing.
    check_target(out, force, folder=folder)
    pack = resolve(pack_or_path)
    validate(pack)
    bar = progress if progress is not None else _NoProgress()
    try:
        if folder:
            with atomic_dir(out, force=force, kind=f"export {format}") as tmp:
                write(pack, tmp, bar)
        else:
            with atomic_file(out, force=force) as tmp:
                write(pack, tmp, bar)
    except OSError as exc:
        reason = exc.strerror or str(exc)
        fix = ("free some space or choose another output"
               if exc.errno in (errno.ENOSPC, errno.EDQUOT) else "choose another output")
        raise TamgenError(f"could not write {out} ({reason}); nothing was written, {fix}") from None
    return out


def describe(pack: Pack, format: str, out: Path) -> str:
    """One line saying what :func:`export_pack` wrote (for the command line)."""
    what: dict[str, Any] = {
        "packed-rgb": f"{packed_rgb.n_files(pack)} RGB images "
                      f"({packed_rgb.n_images(pack.n_tones)} x {pack.n_levels} levels)",
        "array": f"{pack.n_levels} level images of "
                 "{}x{} slices".format(*array.grid_shape(pack.n_tones, pack.sizes[0])),
        "dds": f"{pack.n_tones} DDS files",
        "zip": "one archive",
        "threshold": f"{pack.n_levels} 16-bit RGBA level strips of {pack.n_tones} array slices "
                     "+ threshold.dds (the texture array with its mip chain)",
        "svg": f"{svg.n_files(pack)} SVG tiles and layered sheets",
    }
    return described(pack, format, out, what[format],
                     "" if format == "zip" else " + manifest.json + GLSL snippets")


def described(pack: Pack, format: str, out: Path, what: str, extra: str) -> str:
    """The summary line of an export: ``exported NAME (tones, levels, sizes) as F to OUT: ...``."""
    sizes = f"{pack.sizes[0]}-{pack.sizes[-1]} px" if pack.n_levels > 1 else f"{pack.sizes[0]} px"
    # The folder the user named (a pack's own name is its preset's unless --name set it).
    source = pack.path.name if pack.path is not None else pack.name
    return (f"exported {source} ({pack.n_tones} tones, {pack.n_levels} levels, {sizes}) "
            f"as {format} to {out}: {what}{extra}")
