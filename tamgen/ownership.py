"""What tamgen wrote, so that ``--force`` replaces nothing else.

Every folder tamgen writes (a pack, an export, a gallery, any future output
folder written through :func:`tamgen.atomic.atomic_dir`) carries a record,
:data:`RECORD_NAME`, listing every file in it with its size and SHA-256.
Every single file tamgen writes (a PNG, a GIF, a zip, an SVG, a glTF) carries a
signature in its own format's metadata (:data:`SIGNATURE`: a PNG ``Software``
text chunk, a GIF comment, a zip comment, a glTF ``asset.generator`` "tamgen X.Y";
:data:`XML_SIGNATURE`, an XML/HTML comment within the first KiB, for SVG and other text formats).

An existing output may be replaced only when :func:`owned_by_tamgen` says so:

* an empty folder, or an empty file;
* a folder whose every file is listed in its record, unchanged (a user's file
  added inside, or a file edited since, makes it the user's);
* a folder written before the record existed: a pack or an export whose
  ``manifest.json`` is tamgen's and names every file present, or a demo gallery
  whose ``index.html`` links every file present;
* a file carrying the signature.

The public interface::

    from tamgen.ownership import owned_by_tamgen, not_owned_reason, write_record
    not_owned_reason("precious")   # "holds files tamgen did not write: thesis.txt"
    write_record(folder, "pack")   # called by atomic_dir just before the rename

:func:`tamgen.atomic.check_target` and :func:`tamgen.atomic.atomic_dir` apply
this to every output, so a new writer only has to write through them (and,
for a single file, embed :data:`SIGNATURE`: see :func:`png_info`).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import struct
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

RECORD_NAME = ".tamgen-written.json"
RECORD_FORMAT = "tamgen-written"
SIGNATURE = "tamgen"
XML_SIGNATURE = "<!-- written by tamgen -->"
# Files a pack carries beside those its manifest names (written by every tamgen).
_PACK_FILES = {"manifest.json", "strokes.json", "contact.png", "stroke.png"}
_LINK_RE = re.compile(r'(?:src|href)="([^"]+)"')


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _entries(folder: Path) -> Iterator[tuple[str, bool]]:
    """``(relative POSIX name, is a regular file)`` of everything under ``folder``, lazily.

    Symbolic links and empty folders come out as non-files (tamgen writes neither).
    Lazy, so that a mistaken ``-o ~ --force`` is refused at its first foreign
    file instead of after reading the whole tree.
    """
    for root, dirs, names in os.walk(folder):
        base = Path(root)
        dirs.sort()
        for name in dirs:
            if (base / name).is_symlink():
                yield (base / name).relative_to(folder).as_posix(), False
        dirs[:] = [d for d in dirs if not (base / d).is_symlink()]
        if not dirs and not names and base != folder:
            yield base.relative_to(folder).as_posix() + "/", False
        for name in sorted(names):
            entry = base / name
            yield entry.relative_to(folder).as_posix(), entry.is_file() and not entry.is_symlink()


def write_record(folder: str | os.PathLike, kind: str) -> Path:
    """List every file under ``folder`` in its record; call it when the folder is complete.

    Parameters
    ----------
    folder : path-like
        The finished output folder (still at its temporary name).
    kind : str
        What it is (``"pack"``, ``"export packed-rgb"``, ``"gallery"``, ...), for people.

    Returns
    -------
    Path
        The record file.
    """
    folder = Path(folder)
    entries = {name: {"size": (folder / name).stat().st_size, "sha256": _sha256(folder / name)}
               for name, is_file in _entries(folder) if is_file and name != RECORD_NAME}
    record = {"format": RECORD_FORMAT, "format_version": 1, "kind": kind,
              "note": "the files tamgen wrote here; `--force` replaces this folder only "
                      "while it holds exactly these",
              "files": entries}
    path = folder / RECORD_NAME
    path.write_text(json.dumps(record, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    return path


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None


def _strings(value: Any) -> set[str]:
    """Every string anywhere inside a JSON value."""
    if isinstance(value, str):
        return {value}
    if isinstance(value, dict):
        return set().union(*(_strings(v) for v in value.values())) if value else set()
    if isinstance(value, list):
        return set().union(*(_strings(v) for v in value)) if value else set()
    return set()


def _recorded_foreign(folder: Path, listed: dict, name: str) -> str | None:
    """Why ``name`` is not the file the record lists, or None when it is."""
    entry = listed.get(name)
    if not isinstance(entry, dict):
        return name
    if (entry.get("size") != (folder / name).stat().st_size
            or entry.get("sha256") != _sha256(folder / name)):
        return f"{name} (changed since tamgen wrote it)"
    return None


def _legacy_known(folder: Path) -> set[str] | None:
    """Files an output written before the record existed accounts for, or None."""
    manifest = _read_json(folder / "manifest.json")
    if isinstance(manifest, dict) and str(manifest.get("format", "")).startswith("tamgen-"):
        known = {"manifest.json"} | _strings(manifest)
        if manifest.get("format") == "tamgen-pack":
            known |= _PACK_FILES
        return known
    index = folder / "index.html"
    try:
        page = index.read_text(encoding="utf-8") if index.is_file() else ""
    except (OSError, UnicodeDecodeError):
        page = ""
    if "<title>tamgen demo gallery</title>" in page:
        return {"index.html", *_LINK_RE.findall(page)}
    return None


def _foreign_files(folder: Path, limit: int = 4) -> list[str]:
    """What in ``folder`` tamgen did not write, the first ``limit`` of it (empty: tamgen's)."""
    record = _read_json(folder / RECORD_NAME)
    listed = None
    known = None
    if isinstance(record, dict) and record.get("format") == RECORD_FORMAT:
        listed = record.get("files")
        if not isinstance(listed, dict):
            return [f"{RECORD_NAME} (unreadable)"]
    else:
        known = _legacy_known(folder)
    foreign: list[str] = []
    for name, is_file in _entries(folder):
        if not is_file:
            why: str | None = name
        elif listed is not None:
            why = None if name == RECORD_NAME else _recorded_foreign(folder, listed, name)
        elif known is None:
            why = name
        elif "/" in name:
            # A pack inside an old gallery (packs/NAME/...), judged as a folder of its own.
            head, _, rest = name.partition("/")
            sub = folder / head / rest.partition("/")[0] if head == "packs" else None
            why = name if sub is None or not sub.is_dir() or _foreign_files(sub, 1) else None
        else:
            why = None if name in known else name
        if why is not None:
            foreign.append(why)
            if len(foreign) >= limit:
                break
    return foreign


def _png_signed(path: Path) -> bool:
    with open(path, "rb") as fh:
        if fh.read(8) != b"\x89PNG\r\n\x1a\n":
            return False
        while True:
            head = fh.read(8)
            if len(head) < 8:
                return False
            length, kind = struct.unpack(">I4s", head)
            if kind in (b"IDAT", b"IEND"):
                return False
            data = fh.read(length)
            fh.read(4)  # CRC
            if kind == b"tEXt" and data == b"Software\x00" + SIGNATURE.encode():
                return True


def _glb_signed(path: Path) -> bool:
    """A binary glTF whose ``asset.generator`` is tamgen's (its JSON chunk comes first)."""
    with open(path, "rb") as fh:
        head = fh.read(20)
        if len(head) < 20:
            return False
        length, kind = struct.unpack("<II", head[12:20])
        if kind != 0x4E4F534A or length > 1 << 26:
            return False
        doc = json.loads(fh.read(length).decode("utf-8"))
    generator = doc.get("asset", {}).get("generator", "") if isinstance(doc, dict) else ""
    return isinstance(generator, str) and generator.startswith(SIGNATURE + " ")


def _file_signed(path: Path) -> bool:
    """Whether a single file carries tamgen's signature in its own metadata."""
    try:
        if path.stat().st_size == 0:
            return True
        with open(path, "rb") as fh:
            magic = fh.read(8)
        if magic.startswith(b"\x89PNG"):
            return _png_signed(path)
        if magic.startswith(b"GIF8"):
            from PIL import Image

            with Image.open(path) as im:
                comment = im.info.get("comment", b"")
            return comment == SIGNATURE.encode()
        if magic.startswith(b"glTF"):
            return _glb_signed(path)
        if magic.startswith(b"PK"):
            with zipfile.ZipFile(path) as zf:
                return zf.comment == SIGNATURE.encode()
        with open(path, "rb") as fh:
            return XML_SIGNATURE.encode() in fh.read(1024)
    except (OSError, ValueError, zipfile.BadZipFile, struct.error):
        return False
    return False


def not_owned_reason(path: str | os.PathLike) -> str | None:
    """Why tamgen may not replace ``path``, or None when it may (see the module doc).

    Parameters
    ----------
    path : path-like
        An existing output.

    Returns
    -------
    str or None
        A phrase to put after the path ("holds files tamgen did not write: a.txt").
    """
    path = Path(path)
    if path.is_symlink():
        return "is a symbolic link, not something tamgen wrote"
    if path.is_dir():
        foreign = _foreign_files(path)
        if not foreign:
            return None
        shown = ", ".join(foreign[:3]) + (" and more" if len(foreign) > 3 else "")
        return f"holds files tamgen did not write: {shown}"
    if not path.exists():
        return None
    if _file_signed(path):
        return None
    return "was not written by tamgen"


def owned_by_tamgen(path: str | os.PathLike) -> bool:
    """True when ``path`` holds only what tamgen wrote (or nothing), so ``force`` may replace it."""
    return not_owned_reason(path) is None


def png_info() -> Any:
    """PIL ``pnginfo`` carrying tamgen's signature, for a PNG written as an output of its own."""
    from PIL.PngImagePlugin import PngInfo

    info = PngInfo()
    info.add_text("Software", SIGNATURE)
    return info
