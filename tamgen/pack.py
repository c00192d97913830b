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

import io
import json
import math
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
from .errors import PackError, PackNotFoundError

FORMAT_NAME = "tamgen-pack"
FORMAT_VERSION = 1
IMAGE_NAME = "tone{t}_mip{m}.png"
_IMAGE_RE = re.compile(r"^tone(\d+)_mip(\d+)\.png$")
# The one name under which a pack carries a user's stroke image (``--stroke``).
STROKE_IMAGE_NAME = "stroke.png"
# A stroke image is a scan of one stroke: far larger is not a stroke but a mistake or an attack.
_MAX_ATTACHMENT_BYTES = 64 << 20
# Bounds on what a pack may state, checked before anything is allocated: tamgen
# generates up to 64 tones and 2048 px (a hand-made pack may be 4096 px).
MAX_TONES = 64
MAX_SIDE = 4096
MAX_LEVELS = 13  # 4096 px down to 1 px
# A 2048 px pack of 64 tones lists well under a million strokes.
MAX_STROKES = 2_000_000
_MANIFEST_BYTES = 4 << 20
_STROKES_BYTES = 512 << 20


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
        """What the pack is called: the name given to it (``generate --name``), else its folder's.

        ``generate`` without ``--name`` keeps the preset's name in the manifest
        (so a pack's bytes never depend on where it was written); a name that
        is only the preset's is not one the user gave, and the folder's name
        says which of several pencil packs this is.
        """
        given = self.given_name
        if given is not None:
            return given
        if self.path is not None:
            from .documents import readable_name

            # It goes into pages and manifests: bytes that are not UTF-8 shown as \\xNN.
            return readable_name(self.path.resolve().name or str(self.path))
        return str(self.manifest.get("name") or "pack")

    @property
    def given_name(self) -> str | None:
        """The name the pack was given (``--name``), None where it holds only its preset's."""
        name = self.manifest.get("name")
        if not name or not isinstance(name, str):
            return None
        if name == self.manifest.get("preset") and self.path is not None:
            return None
        return name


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


def _read_png(path: Path, side: int) -> np.ndarray:
    """The greyscale image at ``path``, refused before decoding when it is not ``side`` px square.

    A PNG's header states its size: a few hundred bytes can claim 30000 x 30000
    pixels (a decompression bomb), so the size is checked before any pixel is.
    """
    try:
        with _open_image(path, side) as im:
            if im.size != (side, side):
                raise PackError(f"pack {path.parent}: {path.name} is {im.size[0]}x{im.size[1]}, "
                                f"expected {side}x{side} (each level halves the one above); "
                                "regenerate the pack")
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
    except (OSError, SyntaxError, ValueError, Image.DecompressionBombError) as exc:
        raise PackError(f"{path} is not a readable PNG ({exc}); "
                        "re-export or regenerate it") from None


def _open_image(path: Path, side: int) -> Image.Image:
    """``Image.open``, with PIL's decompression-bomb refusal worded as the size check is."""
    try:
        return Image.open(path)
    except Image.DecompressionBombError:
        from .documents import png_header_size

        with open(path, "rb") as fh:
            w, h = png_header_size(fh.read(24))
        raise PackError(f"pack {path.parent}: {path.name} is {w}x{h}, expected {side}x{side} "
                        "(each level halves the one above); regenerate the pack") from None


def _read_json(path: Path, limit: int) -> Any:
    from .documents import DocumentError, read_json

    try:
        return read_json(path, limit)
    except (OSError, DocumentError) as exc:
        raise PackError(f"{path} {exc}; regenerate the pack") from None


def _image_side(path: Path) -> int:
    """The edge of ``tone0_mip0.png`` in a hand-made pack, from its header."""
    try:
        with _open_image(path, MAX_SIDE) as im:
            w, h = im.size
    except (OSError, SyntaxError, ValueError) as exc:
        raise PackError(f"{path} is not a readable PNG ({exc}); "
                        "re-export or regenerate it") from None
    if w != h:
        raise PackError(f"pack {path.parent} is inconsistent: {path.name} is {w}x{h}, "
                        "tiles must be square")
    if not 1 <= w <= MAX_SIDE:
        raise PackError(f"pack {path.parent}: {path.name} is {w}x{h}; a pack's images are at "
                        f"most {MAX_SIDE} px a side")
    return w


def _is_whole(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _check_manifest(manifest: Any, path: Path) -> dict[str, Any]:
    """The manifest, every field tamgen reads checked for type and bounds before use.

    A crafted or damaged manifest can make tamgen allocate nothing and loop over
    nothing on its word: counts and sizes are bounded here, before any file is
    listed or any image read.
    """
    where = path / "manifest.json"
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT_NAME:
        raise PackError(f"{where} is not a {FORMAT_NAME} manifest; "
                        "remove it or regenerate the pack")

    def bad(key: str, why: str) -> PackError:
        return PackError(f"{where}: {key} {why}; regenerate the pack (or fix the manifest)")

    version = manifest.get("format_version")
    if not _is_whole(version):
        raise bad("format_version", f"is {version!r}, not a whole number (this tamgen reads "
                  f"format version {FORMAT_VERSION})")
    if version != FORMAT_VERSION:
        raise PackError(f"{path} uses pack format version {version}, this tamgen reads "
                        f"version {FORMAT_VERSION}; re-bake it with a matching tamgen")
    tones = manifest.get("tones")
    if not _is_whole(tones) or not 1 <= tones <= MAX_TONES:
        raise bad("tones", f"is {_shown(tones)}, not a whole number of tones from 1 to "
                  f"{MAX_TONES}")
    sizes = manifest.get("sizes")
    if (not isinstance(sizes, list) or not 1 <= len(sizes) <= MAX_LEVELS
            or not all(_is_whole(s) for s in sizes)):
        raise bad("sizes", f"is {_shown(sizes)}, not a list of 1 to {MAX_LEVELS} level sizes "
                  "in px, finest first (e.g. [256, 128, 64])")
    if not (1 <= sizes[0] <= MAX_SIDE and sizes[0] & (sizes[0] - 1) == 0
            and all(s == max(1, sizes[0] >> m) for m, s in enumerate(sizes))):
        raise bad("sizes", f"is {_shown(sizes)}: the finest must be a power of two up to "
                  f"{MAX_SIDE} px and each level half the one before")
    targets = manifest.get("targets")
    if targets is not None and (
            not isinstance(targets, list) or len(targets) != tones
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                       and math.isfinite(v) and 0.0 <= v <= 1.0 for v in targets)):
        raise bad("targets", f"is {_shown(targets)}, not {tones} darknesses from 0 to 1 "
                  "(one per tone)")
    seed = manifest.get("seed", 0)
    if not _is_whole(seed) or seed < 0:
        raise bad("seed", f"is {_shown(seed)}, not a whole number >= 0")
    name = manifest.get("name")
    if name is not None and not isinstance(name, str):
        raise bad("name", f"is {_shown(name)}, not text")
    params = manifest.get("params")
    if params is not None:
        from .errors import ParameterError
        from .params import params_from_json

        try:
            params_from_json(params)
        except ParameterError as exc:
            raise bad("params", f"are unusable ({exc})") from None
    return manifest


def _shown(value: Any) -> str:
    """A value for a message, cut short: a crafted one may be megabytes long."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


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
        With one line listing what is missing or inconsistent.  Every count and
        size the folder or its manifest states is bounded (:data:`MAX_TONES`,
        :data:`MAX_LEVELS`, :data:`MAX_SIDE`) before anything is allocated.
    """
    from .bundled import resolve_pack

    path = resolve_pack(os.fspath(path))
    if not path.exists():
        raise PackNotFoundError(_not_found(path))
    if not path.is_dir():
        raise PackError(_not_a_pack(path))
    found: dict[tuple[int, int], Path] = {}
    beyond: list[str] = []
    try:
        entries = list(os.scandir(path))
    except OSError as exc:
        raise PackError(f"pack {path} cannot be read ({exc.strerror or exc})") from None
    for entry in entries:
        match = _IMAGE_RE.match(entry.name)
        if match:
            t, m = int(match.group(1)), int(match.group(2))
            if t >= MAX_TONES or m >= MAX_LEVELS:
                beyond.append(entry.name)
            else:
                found[(t, m)] = path / entry.name
    if beyond:
        raise PackError(f"pack {path} holds {sorted(beyond)[0]}, but a pack has at most "
                        f"{MAX_TONES} tones and {MAX_LEVELS} levels; remove it")
    if not found:
        raise PackError(_not_a_pack(path))

    manifest: dict[str, Any] = {}
    if os.path.lexists(path / "manifest.json"):
        # Like every file of the pack, read only when it is the pack's own, not a link out.
        member = pack_member(path, "manifest.json", "manifest")
        manifest = _check_manifest(_read_json(member, _MANIFEST_BYTES), path)

    if manifest:
        n_tones = manifest["tones"]
        n_levels = len(manifest["sizes"])
    else:
        n_tones = max(t for t, _ in found) + 1
        n_levels = max(m for _, m in found) + 1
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
    size0 = manifest["sizes"][0] if manifest else _image_side(files[0])
    if not manifest and n_levels > 1 and size0 >> (n_levels - 1) < 1:
        raise PackError(f"pack {path} is inconsistent: {n_levels} levels cannot halve "
                        f"{size0} px (the last would be under 1 px)")
    attachments = _read_attachments(path, manifest)
    sides = [max(1, size0 >> m) for m in range(n_levels)] * n_tones
    # zlib releases the GIL: both cores decode.
    with ThreadPoolExecutor(max_workers=min(2, os.cpu_count() or 1)) as pool:
        flat = list(pool.map(_read_png, files, sides))
    images = [flat[t * n_levels:(t + 1) * n_levels] for t in range(n_tones)]

    strokes = None
    if os.path.lexists(path / "strokes.json"):
        data = _read_json(pack_member(path, "strokes.json", "stroke list"), _STROKES_BYTES)
        strokes = data.get("strokes") if isinstance(data, dict) else None
        if not isinstance(strokes, list) or not all(isinstance(s, dict) for s in strokes):
            raise PackError(f"{path / 'strokes.json'} has no stroke list; regenerate the pack")
        if len(strokes) > MAX_STROKES:
            raise PackError(f"{path / 'strokes.json'} lists {len(strokes)} strokes, more than "
                            f"the {MAX_STROKES} a pack can hold; regenerate the pack")
    if not manifest:
        manifest = {"format": FORMAT_NAME, "format_version": FORMAT_VERSION,
                    "tones": n_tones, "sizes": [img.shape[0] for img in images[0]],
                    "hand_made": True}
    return Pack(images=images, manifest=manifest, strokes=strokes, path=path,
                attachments=attachments)


def _not_found(path: Path) -> str:
    """A missing pack: how to make it (a preset's name makes that preset's pack)."""
    from .bundled import BUNDLED_PACKS
    from .params import PRESETS

    name = str(path)
    if name in PRESETS:
        return (f"pack {name} does not exist: {name} is a preset, not a bundled pack (bundled: "
                f"{', '.join(BUNDLED_PACKS)}); make it with `tamgen generate --preset {name} "
                f"-o {name}`")
    return (f"pack {name} does not exist; make one with `tamgen generate -o {name}` "
            f"(or tamgen.write_pack), or use a bundled pack: {', '.join(BUNDLED_PACKS)}")


def _not_a_pack(path: Path) -> str:
    """What a file or folder given as a pack is instead, and what to give."""
    if path.is_file():
        if path.suffix.lower() == ".zip":
            return (f"{path} is a zip archive, not a pack folder; unzip it and give the folder "
                    "it holds")
        return (f"pack {path} is a file, not a folder; a pack is a folder of "
                "tone{t}_mip{m}.png images")
    manifest = path / "manifest.json"
    if manifest.is_file():
        try:
            data = json.loads(manifest.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError):
            data = None
        if isinstance(data, dict) and data.get("format") == "tamgen-export":
            return (f"{path} is a pack exported as {data.get('export', 'an engine format')}, "
                    "not a pack folder; give the pack it was exported from")
    packs = sorted(p.name for p in path.iterdir()
                   if p.is_dir() and any(p.glob("tone*_mip*.png")))
    if packs:
        shown = ", ".join(packs[:4]) + (", ..." if len(packs) > 4 else "")
        return (f"{path} holds packs ({shown}), not a pack's images; give one of them, e.g. "
                f"{path / packs[0]}")
    return (f"pack {path} holds no tone{{t}}_mip{{m}}.png images; give a pack folder, or "
            "generate one with `tamgen generate`")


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


def _png_bytes(array: np.ndarray) -> bytes:
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(array, dtype=np.uint8), mode="L").save(
        buf, format="PNG", optimize=False, compress_level=6)
    return buf.getvalue()


def _json_text(obj: Any) -> str:
    return json.dumps(obj, indent=1, ensure_ascii=False) + "\n"


def write_json(obj: Any, path: Path) -> None:
    """Write JSON the same way every time (stable for byte-identical packs)."""
    path.write_text(_json_text(obj), encoding="utf-8")


def pack_files(pack: Pack, where: str = "pack") -> dict[str, bytes]:
    """Every file of ``pack`` as :func:`write_pack` writes it: name -> bytes.

    Parameters
    ----------
    pack : Pack
        The images, manifest, strokes and attachments.
    where : str
        What to call the pack in an error (an attachment with a bad name).

    Returns
    -------
    dict of str to bytes
        Images, ``contact.png``, ``manifest.json``, ``strokes.json`` (when the
        pack has strokes) and the attachments, in a fixed order.
    """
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
    names = [image_name(t, m) for t in range(pack.n_tones) for m in range(pack.n_levels)]
    arrays = [pack.images[t][m] for t in range(pack.n_tones) for m in range(pack.n_levels)]
    names.append("contact.png")
    arrays.append(contact_sheet(pack))
    # zlib releases the GIL: both cores compress.  Each file is the same either way.
    with ThreadPoolExecutor(max_workers=min(2, os.cpu_count() or 1)) as pool:
        files = dict(zip(names, pool.map(_png_bytes, arrays)))
    files["manifest.json"] = _json_text(manifest).encode("utf-8")
    if pack.strokes is not None:
        files["strokes.json"] = _json_text(
            {"format": FORMAT_NAME + "-strokes", "format_version": FORMAT_VERSION,
             "strokes": pack.strokes}).encode("utf-8")
    for name, data in sorted(pack.attachments.items()):
        # Only a plain name: tmp / "/abs" would be /abs.
        files[plain_file_name(name, "attachment", where)] = bytes(data)
    return files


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
    with atomic_dir(out, force=force, kind="pack") as tmp:
        for name, data in pack_files(pack, str(out)).items():
            (tmp / name).write_bytes(data)
    return out
