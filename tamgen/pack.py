"""The pack format v1: a folder of ``tone{t}_mip{m}.png`` images plus JSON.

A pack folder holds

* ``tone{t}_mip{m}.png``: 8-bit greyscale, 255 = paper white; ``t = 0`` is the
  lightest tone and ``m = 0`` the finest level, as in GL mip levels;
* ``manifest.json``: format, versions, parameters, seed, targets, the measured
  tone of every image and the file of every image;
* ``strokes.json``: every stroke, enough to re-bake the pack exactly;
* ``contact.png``: all tones x levels on one sheet.

A hand-made folder of PNGs that follows the naming loads too.
"""

from __future__ import annotations

import json
import os
import re
import stat
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from .atomic import atomic_dir
from .errors import PackError

FORMAT_NAME = "tamgen-pack"
FORMAT_VERSION = 1
IMAGE_NAME = "tone{t}_mip{m}.png"
_IMAGE_RE = re.compile(r"^tone(\d+)_mip(\d+)\.png$")
# The one name under which a pack carries a user's stroke image (``--stroke``).
STROKE_IMAGE_NAME = "stroke.png"
# A stroke image is a scan of one stroke: far larger is not a stroke but a mistake or an attack.
_MAX_ATTACHMENT_BYTES = 64 << 20


def image_name(tone: int, level: int) -> str:
    """File name of the image of ``tone`` at mip ``level``."""
    return IMAGE_NAME.format(t=tone, m=level)


@dataclass
class Pack:
    """A tonal art map: ``images[t][m]`` is tone ``t`` at mip level ``m``.

    Attributes
    ----------
    images : list of list of ndarray
        ``uint8`` arrays of shape ``(size_m, size_m)``, 255 = paper.
    manifest : dict
        The parsed ``manifest.json`` (a minimal one for hand-made packs).
    strokes : list of dict or None
        The parsed ``strokes.json``, when the pack has one.
    path : Path or None
        The folder the pack was read from.
    attachments : dict of str to bytes
        Other files the pack carries, written beside the images: a user's stroke
        image as :data:`STROKE_IMAGE_NAME`.  Keys are plain file names.
    """

    images: list[list[np.ndarray]]
    manifest: dict[str, Any] = field(default_factory=dict)
    strokes: list[dict[str, Any]] | None = None
    path: Path | None = None
    attachments: dict[str, bytes] = field(default_factory=dict)

    @property
    def n_tones(self) -> int:
        return len(self.images)

    @property
    def n_levels(self) -> int:
        return len(self.images[0])

    @property
    def sizes(self) -> list[int]:
        """Edge length in pixels of every level, finest first."""
        return [int(img.shape[0]) for img in self.images[0]]

    @property
    def targets(self) -> list[float] | None:
        """The requested darkness of every tone, when the manifest has them."""
        targets = self.manifest.get("targets")
        return None if targets is None else [float(v) for v in targets]

    def darkness(self, tone: int, level: int) -> np.ndarray:
        """Darkness in [0, 1] (0 = paper, 1 = full ink) of one image, as float64."""
        return 1.0 - self.images[tone][level].astype(np.float64) / 255.0

    def measured(self) -> list[list[float]]:
        """Mean darkness of every (tone, level)."""
        # Summed as whole numbers: exact, so the same on every machine.
        return [[1.0 - float(img.sum(dtype=np.int64)) / (255.0 * img.size) for img in column]
                for column in self.images]

    @property
    def name(self) -> str:
        if self.manifest.get("name"):
            return str(self.manifest["name"])
        return self.path.name if self.path is not None else "pack"


def plain_file_name(name: Any, what: str, where: str) -> str:
    """``name`` if it is a plain file name (no folder, no ``..``, not absolute), else PackError.

    Every file name a pack or a caller gives for a file inside a pack goes
    through here, so that a crafted manifest can name no file outside its folder.
    """
    if (not isinstance(name, str) or not name or name in (".", "..") or name.strip() != name
            or any(c in name for c in "/\\:\0") or any(ord(c) < 32 for c in name)):
        raise PackError(f"{where}: {what} {name!r} is not a plain file name inside the pack "
                        "(no folders, no '..', not absolute); a pack names only its own files, "
                        "so regenerate it with `tamgen generate`")
    return name


def pack_member(folder: Path, name: Any, what: str) -> Path:
    """The regular file ``name`` directly inside the pack ``folder``, checked.

    Raises PackError when ``name`` is not a plain file name, when the file is
    missing, when it is a link that leads out of the folder, or when it is not
    a regular file (a FIFO or a device would hang or feed a read forever).
    """
    plain_file_name(name, what, str(folder))
    path = folder / name
    try:
        real = path.resolve(strict=True)
        mode = os.stat(real).st_mode
    except FileNotFoundError:
        raise PackError(f"pack {folder} names {what} {name} but does not carry it; "
                        "regenerate the pack") from None
    except (OSError, RuntimeError) as exc:
        raise PackError(f"pack {folder}: {what} {name} cannot be read ({exc}); "
                        "regenerate the pack") from None
    if real.parent != folder.resolve():
        raise PackError(f"pack {folder}: {what} {name} is a link to {real}, outside the pack; "
                        "a pack reads only its own files: replace the link with the file")
    if not stat.S_ISREG(mode):
        raise PackError(f"pack {folder}: {what} {name} is not a regular file; "
                        "replace it with the file itself")
    return path


def _read_png(path: Path) -> np.ndarray:
    try:
        with Image.open(path) as im:
            im.load()
            if im.mode in ("I;16", "I;16B", "I"):
                arr = np.asarray(im, dtype=np.float64)
                arr = np.round(arr / (65535.0 if arr.max() > 255 else 1.0) * 255.0)
                return arr.astype(np.uint8)
            if im.mode in ("RGBA", "LA", "PA") or (im.mode == "P" and "transparency" in im.info):
                # A transparent pixel is paper: composite over white.
                rgba = im.convert("RGBA")
                white = Image.new("RGBA", rgba.size, (255, 255, 255, 255))
                im2 = Image.alpha_composite(white, rgba).convert("L")
            else:
                im2 = im.convert("L")
            return np.asarray(im2, dtype=np.uint8).copy()
    except (OSError, SyntaxError, ValueError) as exc:
        raise PackError(f"{path} is not a readable PNG ({exc}); "
                        "re-export or regenerate it") from None


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise PackError(f"{path} is not valid JSON ({exc}); regenerate the pack") from None


def load_pack(path: str | os.PathLike) -> Pack:
    """Read a pack folder.

    Parameters
    ----------
    path : path-like
        A folder written by ``tamgen generate``, a hand-made folder of
        ``tone{t}_mip{m}.png`` images, or the name of a bundled pack
        (``"pencil"``, ``"ink"``; a folder of that name in the current folder wins).

    Returns
    -------
    Pack

    Raises
    ------
    PackError
        With one line listing what is missing or inconsistent.
    """
    from .bundled import resolve_pack

    path = resolve_pack(os.fspath(path))
    if not path.exists():
        raise PackError(f"pack {path} does not exist; make one with `tamgen generate -o {path}` "
                        "(or tamgen.write_pack)")
    if not path.is_dir():
        raise PackError(f"pack {path} is not a folder; a pack is a folder of "
                        "tone{t}_mip{m}.png images")
    found: dict[tuple[int, int], Path] = {}
    for entry in path.iterdir():
        match = _IMAGE_RE.match(entry.name)
        if match:
            found[(int(match.group(1)), int(match.group(2)))] = entry
    if not found:
        raise PackError(f"pack {path} holds no tone{{t}}_mip{{m}}.png images; "
                        "generate one with `tamgen generate`")

    manifest: dict[str, Any] = {}
    if (path / "manifest.json").exists():
        manifest = _read_json(path / "manifest.json")
        if not isinstance(manifest, dict) or manifest.get("format") != FORMAT_NAME:
            raise PackError(f"{path / 'manifest.json'} is not a {FORMAT_NAME} manifest; "
                            "remove it or regenerate the pack")
        version = manifest.get("format_version")
        if version != FORMAT_VERSION:
            raise PackError(f"{path} uses pack format version {version}, this tamgen reads "
                            f"version {FORMAT_VERSION}; re-bake it with a matching tamgen")

    n_tones = max(t for t, _ in found) + 1
    n_levels = max(m for _, m in found) + 1
    if manifest:
        n_tones = int(manifest.get("tones", n_tones))
        n_levels = len(manifest.get("sizes", [None] * n_levels))
    problems = [image_name(t, m) + " is missing"
                for t in range(n_tones) for m in range(n_levels) if (t, m) not in found]
    extra = sorted(k for k in found if k[0] >= n_tones or k[1] >= n_levels)
    problems += [f"{image_name(*k)} is not in the manifest" for k in extra]
    if problems:
        raise PackError(f"pack {path} is incomplete: " + "; ".join(problems[:6])
                        + ("; ..." if len(problems) > 6 else "")
                        + "; regenerate it or add the missing images")

    # Each image is a regular file of the pack itself, never a link out of it.
    files = [pack_member(path, found[(t, m)].name, "image")
             for t in range(n_tones) for m in range(n_levels)]
    attachments = _read_attachments(path, manifest)
    # zlib releases the GIL: both cores decode.
    with ThreadPoolExecutor(max_workers=min(2, os.cpu_count() or 1)) as pool:
        flat = list(pool.map(_read_png, files))
    images = [flat[t * n_levels:(t + 1) * n_levels] for t in range(n_tones)]
    size0 = images[0][0].shape
    if size0[0] != size0[1]:
        problems.append(f"{image_name(0, 0)} is {size0[1]}x{size0[0]}, tiles must be square")
    for t in range(n_tones):
        for m in range(n_levels):
            expect = max(1, size0[0] >> m)
            shape = images[t][m].shape
            if shape != (expect, expect):
                problems.append(f"{image_name(t, m)} is {shape[1]}x{shape[0]}, "
                                f"expected {expect}x{expect} (each level halves the one above)")
    if manifest and list(manifest.get("sizes", [])) != [img.shape[0] for img in images[0]]:
        problems.append("manifest sizes do not match the images")
    if problems:
        raise PackError(f"pack {path} is inconsistent: " + "; ".join(problems[:4])
                        + ("; ..." if len(problems) > 4 else ""))

    strokes = None
    if (path / "strokes.json").exists():
        data = _read_json(path / "strokes.json")
        strokes = data.get("strokes") if isinstance(data, dict) else None
        if not isinstance(strokes, list):
            raise PackError(f"{path / 'strokes.json'} has no stroke list; regenerate the pack")
    if not manifest:
        manifest = {"format": FORMAT_NAME, "format_version": FORMAT_VERSION,
                    "tones": n_tones, "sizes": [img.shape[0] for img in images[0]],
                    "hand_made": True}
    return Pack(images=images, manifest=manifest, strokes=strokes, path=path,
                attachments=attachments)


def _read_attachments(folder: Path, manifest: dict[str, Any]) -> dict[str, bytes]:
    """The stroke image an image-style pack carries, read once.

    A pack carries its stroke image as :data:`STROKE_IMAGE_NAME` and names it
    so in its manifest (``stroke_image`` and ``params.stroke_image``): any other
    name, above all a path, is refused, so a crafted pack names no other file.
    """
    name = manifest.get("stroke_image")
    params = manifest.get("params")
    given = params.get("stroke_image") if isinstance(params, dict) else None
    for key, value in (("stroke_image", name), ("params.stroke_image", given)):
        if value is not None and value != STROKE_IMAGE_NAME:
            raise PackError(f"pack {folder}: {key} is {value!r}, but a pack carries its stroke "
                            f"image as {STROKE_IMAGE_NAME} and names no other file; "
                            "regenerate it with `tamgen generate --stroke IMAGE`")
    if name is None or not os.path.lexists(folder / name):
        return {}  # what needs the image (bake, SVG) says it is missing
    member = pack_member(folder, name, "stroke image")
    if member.stat().st_size > _MAX_ATTACHMENT_BYTES:
        raise PackError(f"pack {folder}: stroke image {name} is larger than "
                        f"{_MAX_ATTACHMENT_BYTES >> 20} MB; a stroke image is one scanned "
                        "stroke: crop it and regenerate the pack")
    try:
        return {STROKE_IMAGE_NAME: member.read_bytes()}
    except OSError as exc:
        raise PackError(f"pack {folder}: stroke image {name} cannot be read ({exc}); "
                        "regenerate the pack") from None


def channel_image(pack: Pack, level: int, first_tone: int, channels: int) -> np.ndarray:
    """Tones ``first_tone ..`` of ``level`` as the ``channels`` channels of one image.

    How packs are packed for the GPU (Praun: three tones per RGB texture).
    Channels past the last tone are paper white (255).
    """
    size = pack.sizes[level]
    out = np.full((size, size, channels), 255, dtype=np.uint8)
    for c in range(min(channels, pack.n_tones - first_tone)):
        out[:, :, c] = pack.images[first_tone + c][level]
    return out


# Contact-sheet cells are at most this many pixels a side: a 2048 px pack's full-size
# sheet would be 12,300 x 18,500 pixels, too large to look at or to compress quickly.
CONTACT_CELL = 512


def contact_sheet(pack: Pack, margin: int = 8) -> np.ndarray:
    """All tones (columns, light to dark) x levels (rows, fine to coarse) on one sheet.

    Each level is shown at one texel per pixel, tiled up to the cell size
    (the finest size, at most :data:`CONTACT_CELL`) so that its stroke density
    reads as it does on screen and a seam would show.  A level larger than the
    cell shows the cell around its corner, where the tile wraps.
    """
    cell = min(pack.sizes[0], CONTACT_CELL)
    rows, cols = pack.n_levels, pack.n_tones
    sheet = np.full((margin + rows * (cell + margin), margin + cols * (cell + margin)),
                    200, dtype=np.uint8)
    for t in range(cols):
        for m in range(rows):
            img = pack.images[t][m]
            size = img.shape[0]
            if size > cell:
                around = (np.arange(cell) - cell // 2) % size
                view = img[np.ix_(around, around)]
            else:
                view = np.tile(img, (cell // size, cell // size))
            y = margin + m * (cell + margin)
            x = margin + t * (cell + margin)
            sheet[y:y + cell, x:x + cell] = view
    return sheet


def _write_png(array: np.ndarray, path: Path) -> None:
    Image.fromarray(np.ascontiguousarray(array, dtype=np.uint8), mode="L").save(
        path, format="PNG", optimize=False, compress_level=6)


def write_json(obj: Any, path: Path) -> None:
    """Write JSON the same way every time (stable for byte-identical packs)."""
    path.write_text(json.dumps(obj, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")


def write_pack(pack: Pack, out: str | os.PathLike, force: bool = False) -> Path:
    """Write ``pack`` to the folder ``out`` atomically.

    Parameters
    ----------
    pack : Pack
        The images, manifest and strokes to write.
    out : path-like
        The pack folder to create.
    force : bool
        Replace an existing ``out``.

    Returns
    -------
    Path
        The written folder.
    """
    out = Path(out)
    manifest = dict(pack.manifest)
    manifest["format"] = FORMAT_NAME
    manifest["format_version"] = FORMAT_VERSION
    manifest["tones"] = pack.n_tones
    manifest["sizes"] = pack.sizes
    manifest["measured"] = [[round(v, 6) for v in row] for row in pack.measured()]
    manifest["files"] = [[image_name(t, m) for m in range(pack.n_levels)]
                         for t in range(pack.n_tones)]
    manifest["contact_sheet"] = "contact.png"
    manifest.setdefault("colour_space", "linear coverage (not sRGB): 255 = paper, 0 = full ink")
    with atomic_dir(out, force=force, kind="pack") as tmp:
        # The contact sheet goes first: it is the one large image (at 256 px about as
        # much zlib as all the tones), so one core compresses it while the other
        # takes the tones and this thread the JSON, instead of it running alone last.
        images = [(contact_sheet(pack), tmp / "contact.png")]
        images += [(pack.images[t][m], tmp / image_name(t, m))
                   for t in range(pack.n_tones) for m in range(pack.n_levels)]
        # zlib releases the GIL: both cores compress.  Each file is the same either way.
        with ThreadPoolExecutor(max_workers=min(2, os.cpu_count() or 1)) as pool:
            written = pool.map(lambda job: _write_png(*job), images)
            write_json(manifest, tmp / "manifest.json")
            if pack.strokes is not None:
                write_json({"format": FORMAT_NAME + "-strokes",
                            "format_version": FORMAT_VERSION, "strokes": pack.strokes},
                           tmp / "strokes.json")
            for _ in written:
                pass
        for name, data in sorted(pack.attachments.items()):
            # Only a plain name: tmp / "/abs" would be /abs.
            (tmp / plain_file_name(name, "attachment", str(out))).write_bytes(data)
    return out
