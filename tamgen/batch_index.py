"""A batch folder's index: ``index.json`` (every pack, its entry and status) and ``index.png``.

The contact sheet shows one row per pack with every tone at the same scale,
to pick a variant from.  Both are made from what the folder holds, so they are
the same bytes whatever ``--jobs`` and whichever order the workers finished in.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from . import __version__
from .atomic import atomic_file
from .pack import FORMAT_NAME, image_name, write_json

if TYPE_CHECKING:
    from .batch_spec import BatchJob

INDEX_FORMAT = "tamgen-batch"
INDEX_VERSION = 1
INDEX_JSON = "index.json"
INDEX_PNG = "index.png"
# Thumbnails show the pack's own level of this size (strokes keep their pixel
# width, so every pack is seen at the same scale).
THUMB = 128


def pack_manifest(folder: Path) -> dict[str, Any] | None:
    """The manifest of the pack in ``folder``, or None if it holds no readable pack."""
    try:
        data = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    if folder.is_symlink() or not isinstance(data, dict) or data.get("format") != FORMAT_NAME:
        return None
    return data


def write_index(out: Path, jobs: list[BatchJob], failed: dict[str, str],
                 spec_name: str | None, pending: set[str] | None = None) -> Path:
    """Write ``index.json`` and ``index.png`` from what is in ``out`` now."""
    entries = []
    for job in jobs:
        entry = job.to_json()
        entry["path"] = job.name
        manifest = None if pending and job.name in pending else pack_manifest(out / job.name)
        batch = (manifest or {}).get("batch", {})
        if manifest is not None and batch.get("fingerprint") == job.fingerprint():
            entry.update(status="ok", **_summary(manifest))
        elif pending and job.name in pending:
            entry["status"] = "pending"
        else:
            entry["status"] = "failed"
            entry["error"] = failed.get(job.name, "not generated")
        entries.append(entry)
    index = {
        "format": INDEX_FORMAT,
        "format_version": INDEX_VERSION,
        "generator": f"tamgen {__version__}",
        "spec": spec_name,
        "contact_sheet": INDEX_PNG,
        "ok": sum(e["status"] == "ok" for e in entries),
        "failed": sum(e["status"] == "failed" for e in entries),
        "packs": entries,
    }
    if pending is None:
        with atomic_file(out / INDEX_PNG, force=True) as tmp:
            _save_png(contact_sheet(out, entries), tmp)
    # JSON carries no signature: the index is tamgen's when it reads as one
    # (_prepare_folder refused any other folder), so replace it directly.
    fd, name = tempfile.mkstemp(prefix=f".{INDEX_JSON}.tmp-", dir=out)
    os.close(fd)
    try:
        write_json(index, Path(name))
        os.chmod(name, 0o644)
        os.replace(name, out / INDEX_JSON)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(name)
        raise
    return out / INDEX_JSON


def _summary(manifest: dict[str, Any]) -> dict[str, Any]:
    targets = manifest.get("targets") or []
    measured = manifest.get("measured") or []
    worst = max((abs(v - targets[t]) for t, row in enumerate(measured) for v in row
                 if t < len(targets)), default=None)
    return {"tones": manifest.get("tones"), "sizes": manifest.get("sizes"),
            "targets": targets, "worst_tone_error": None if worst is None else round(worst, 4),
            "contact": f"{manifest.get('name')}/{manifest.get('contact_sheet', 'contact.png')}"}


def _thumbnail(folder: Path, tone: int, sizes: list[int]) -> np.ndarray:
    """The pack's own drawing at THUMB px: its level of that size, else the nearest."""
    from PIL import Image

    level = min(range(len(sizes)), key=lambda m: (abs(np.log2(sizes[m] / THUMB)), m))
    with Image.open(folder / image_name(tone, level)) as im:
        img = np.asarray(im.convert("L"))
    size = sizes[level]
    if size < THUMB:
        reps = THUMB // size
        return np.tile(img, (reps, reps))
    if size > THUMB:
        f = size // THUMB
        return img.reshape(THUMB, f, THUMB, f).mean(axis=(1, 3)).round().astype(np.uint8)
    return img


LABEL_WIDTH = 240
MARGIN = 8


def contact_sheet(out: Path, entries: list[dict[str, Any]]) -> np.ndarray:
    """One row per pack: its name, preset, seed and swept values, then every tone.

    Parameters
    ----------
    out : Path
        The batch folder.
    entries : list of dict
        The index's ``packs``.

    Returns
    -------
    ndarray
        ``uint8`` greyscale sheet.
    """
    from PIL import Image, ImageDraw, ImageFont

    columns = max([e.get("tones") or 1 for e in entries] + [1])
    row_h = THUMB + MARGIN
    width = LABEL_WIDTH + columns * (THUMB + MARGIN) + MARGIN
    sheet = Image.new("L", (width, MARGIN + len(entries) * row_h), 200)
    draw = ImageDraw.Draw(sheet)
    font = ImageFont.load_default()
    for row, entry in enumerate(entries):
        y = MARGIN + row * row_h
        lines = [entry["name"], f"{entry['preset']}, seed {entry['seed']}"]
        lines += [f"{k} = {v}" for k, v in entry["swept"].items() if k != "seed"]
        if entry["status"] == "ok":
            lines.append(f"{entry['sizes'][0]} px, tone error {entry['worst_tone_error']}")
            for t in range(entry["tones"]):
                try:
                    thumb = _thumbnail(out / entry["path"], t, entry["sizes"])
                except (OSError, ValueError):
                    continue
                sheet.paste(Image.fromarray(thumb, mode="L"),
                            (LABEL_WIDTH + MARGIN + t * (THUMB + MARGIN), y))
        else:
            lines.append(f"{entry['status']}: {entry.get('error', '')}")
        for i, line in enumerate(lines):
            draw.text((MARGIN, y + 4 + 14 * i), _fit(draw, font, line), fill=0, font=font)
    return np.asarray(sheet)


def _fit(draw, font, text: str) -> str:
    """``text`` cut to the label column."""
    limit = LABEL_WIDTH - 2 * MARGIN
    if draw.textlength(text, font=font) <= limit:
        return text
    while text and draw.textlength(text + "...", font=font) > limit:
        text = text[:-1]
    return text + "..."


def _save_png(array: np.ndarray, path: Path) -> None:
    from PIL import Image

    from .ownership import png_info

    Image.fromarray(array, mode="L").save(path, format="PNG", optimize=False, compress_level=6,
                                          pnginfo=png_info())
