"""What tamgen wrote, so that ``--force`` replaces nothing else.

Every folder tamgen writes (a pack, an export, a gallery, any future output
folder written through :func:`tamgen.atomic.atomic_dir`) carries a record,
:data:`RECORD_NAME`, listing every file in it with its size and SHA-256.
Every single file tamgen writes (a PNG, a GIF, a zip, an SVG, a binary glTF)
carries a mark in its own format's metadata (:data:`SIGNATURE`: a PNG
``Software`` text chunk, a GIF comment, a zip comment, a glTF's
``asset.extras.written_by`` beside its ``asset.generator`` "tamgen X.Y";
:data:`XML_SIGNATURE`, an XML/HTML comment within the first KiB, for SVG and
other text formats) that holds the SHA-256 of the rest of the file, written in
by :func:`seal_file` when the file is complete.  The mark alone proves nothing
(an edited PNG keeps its text chunks, a zip its comment): the digest must match too.

An existing output may be replaced only when :func:`owned_by_tamgen` says so:

* an empty folder (never an empty file: a user may keep one on purpose);
* a folder whose every file is listed in its record, unchanged (a user's file
  added inside, or a file edited since, makes it the user's);
* a folder written before the record existed: a pack or an export whose
  ``manifest.json`` is tamgen's and names every file present, or a demo gallery
  whose ``index.html`` links every file present;
* a regular file whose mark holds the digest of its content, unchanged since
  (a FIFO, a device node or a file a user touched is never tamgen's).

The public interface::

    from tamgen.ownership import owned_by_tamgen, not_owned_reason, write_record
    not_owned_reason("precious")   # "holds files tamgen did not write: thesis.txt"
    write_record(folder, "pack")   # called by atomic_dir just before the rename

:func:`tamgen.atomic.check_target` and :func:`tamgen.atomic.atomic_dir` apply
this to every output, so a new writer only has to write through them (and,
for a single file, embed :data:`SIGNATURE` and let atomic_file seal it: see
:func:`png_info`).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import stat
import struct
import zipfile
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

RECORD_NAME = ".tamgen-written.json"
RECORD_FORMAT = "tamgen-written"
# The mark a single file carries: its digest is written into the blank by
# tamgen.atomic.atomic_file (seal_file) once the file is complete.
_BLANK = "0" * 64
SIGNATURE = "tamgen sha256=" + _BLANK
XML_SIGNATURE = f"<!-- written by {SIGNATURE} -->"
# The bare marks an earlier tamgen wrote, with no digest.
LEGACY_SIGNATURE = "tamgen"
_LEGACY_XML = "<!-- written by tamgen -->"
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
    """A record or manifest, or None when it is unreadable (then it proves nothing)."""
    from .documents import DocumentError, read_json

    try:
        return read_json(path, 64 << 20)
    except (OSError, DocumentError):
        return None


def _strings(value: Any) -> set[str]:
    """Every string anywhere inside a JSON value (walked without recursing)."""
    found: set[str] = set()
    stack = [value]
    while stack:
        item = stack.pop()
        if isinstance(item, str):
            found.add(item)
        elif isinstance(item, dict):
            stack.extend(item.values())
        elif isinstance(item, list):
            stack.extend(item)
    return found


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


_SEAL_RE = re.compile(rb"tamgen sha256=([0-9a-f]{64})")
_PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
# A PNG leaves out its mark's digest and the chunk CRC after it.
_PNG_SKIP = 64 + 4
# A mark sits near the start of a PNG, GIF or SVG and at the very end of a zip.
_HEAD = 1 << 16
# A binary glTF's mark is in its JSON chunk, the first after the 12-byte header.
_GLB_MAGIC = b"glTF"
_GLB_JSON = 0x4E4F534A
_GLB_JSON_LIMIT = 1 << 26


def _glb_json(fh: Any, head: bytes) -> tuple[int, bytes] | None:
    """(offset, bytes) of a binary glTF's JSON chunk, or None when it has none."""
    if len(head) < 20:
        return None
    length, kind = struct.unpack("<II", head[12:20])
    if kind != _GLB_JSON or length > _GLB_JSON_LIMIT:
        return None
    fh.seek(20)
    return 20, fh.read(length)


def _digest_span(path: Path, size: int) -> tuple[int, int, str] | None:
    """Where a file's mark keeps its digest: (offset, bytes the digest leaves out, digest).

    A PNG's mark is the ``Software`` text of a chunk before the image data, and its
    chunk CRC (which covers the digest) is left out with it; a zip's is its comment,
    the last bytes of the file; a GIF's comment and an XML comment come first; a
    binary glTF's is a string of its JSON chunk (never looked for in its binary one).
    """
    with open(path, "rb") as fh:
        head = fh.read(_HEAD)
        if head.startswith(_GLB_MAGIC):
            chunk = _glb_json(fh, head)
            match = None if chunk is None else _SEAL_RE.search(chunk[1])
            if match is None:
                return None
            return chunk[0] + match.start(1), 64, match.group(1).decode()
        if head.startswith(_PNG_MAGIC):
            for at, text in _png_software(head):
                match = _SEAL_RE.fullmatch(text)
                if match:
                    return at + match.start(1), _PNG_SKIP, match.group(1).decode()
            return None
        if head.startswith(b"PK"):
            fh.seek(max(0, size - len(SIGNATURE)))
            tail = fh.read()
            match = _SEAL_RE.search(tail)
            if match is None or match.end() != len(tail):
                return None
            return size - 64, 64, match.group(1).decode()
    match = _SEAL_RE.search(head[:4096])
    if match is None:
        return None
    return match.start(1), 64, match.group(1).decode()


def _content_digest(path: Path, offset: int, skip: int) -> str:
    """SHA-256 of the file without the ``skip`` bytes at ``offset`` (the digest itself)."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        left = offset
        while left > 0:
            block = fh.read(min(left, 1 << 20))
            if not block:
                break
            digest.update(block)
            left -= len(block)
        fh.seek(offset + skip)
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def seal_file(path: str | os.PathLike) -> bool:
    """Write the content digest into the blank mark of a file tamgen just wrote.

    Called by :func:`tamgen.atomic.atomic_file` before the rename, so every single
    file tamgen writes records its own content: ``--force`` replaces it only while
    it is unchanged.  Returns False when the file carries no blank mark.
    """
    path = Path(path)
    span = _digest_span(path, path.stat().st_size)
    if span is None or span[2] != _BLANK:
        return False
    offset, skip, _ = span
    digest = _content_digest(path, offset, skip).encode()
    with open(path, "r+b") as fh:
        fh.seek(offset)
        fh.write(digest)
        if skip == _PNG_SKIP:
            # The chunk's CRC covers its type and data, digest included; the chunk
            # data ends with the digest, so the CRC follows it.
            text = b"Software\x00" + SIGNATURE.removesuffix(_BLANK).encode() + digest
            fh.write(struct.pack(">I", zlib.crc32(b"tEXt" + text) & 0xFFFFFFFF))
    return True


def _legacy_signed(path: Path) -> bool:
    """Whether a file carries the bare mark of a tamgen that kept no digest."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(_HEAD)
            if head.startswith(_PNG_MAGIC):
                return _png_text(head) == LEGACY_SIGNATURE.encode()
            if head.startswith(b"GIF8"):
                return b"\xfe\x06" + LEGACY_SIGNATURE.encode() + b"\x00" in head
            if head.startswith(b"PK"):
                with zipfile.ZipFile(path) as zf:
                    return zf.comment == LEGACY_SIGNATURE.encode()
            if head.startswith(_GLB_MAGIC):
                chunk = _glb_json(fh, head)
                doc = None if chunk is None else json.loads(chunk[1].decode("utf-8"))
                asset = doc.get("asset") if isinstance(doc, dict) else None
                generator = asset.get("generator", "") if isinstance(asset, dict) else ""
                return isinstance(generator, str) and generator.startswith(LEGACY_SIGNATURE + " ")
            return _LEGACY_XML.encode() in head[:1024]
    except (OSError, ValueError, zipfile.BadZipFile, struct.error, RecursionError):
        return False


def signed_by_older_tamgen(path: str | os.PathLike) -> bool:
    """Whether ``path`` carries the bare mark an earlier tamgen wrote (no digest).

    Such a file cannot be told apart from one edited since; only a writer that
    owns it for another reason (a batch folder's own ``index.png``) may replace it.
    """
    path = Path(path)
    return path.is_file() and not path.is_symlink() and _legacy_signed(path)


def _png_software(head: bytes) -> Iterator[tuple[int, bytes]]:
    """Each ``Software`` text among a PNG's chunks before its image data, with the
    offset in the file where the text starts."""
    prefix = b"Software\x00"
    at = 8
    while at + 8 <= len(head):
        length, kind = struct.unpack(">I4s", head[at:at + 8])
        if kind in (b"IDAT", b"IEND"):
            return
        data = head[at + 8:at + 8 + length]
        if kind == b"tEXt" and data.startswith(prefix):
            yield at + 8 + len(prefix), data[len(prefix):]
        at += 12 + length


def _png_text(head: bytes) -> bytes | None:
    """The first ``Software`` text of a PNG's leading chunks."""
    return next((text for _, text in _png_software(head)), None)


def _file_reason(path: Path) -> str | None:
    """Why tamgen may not replace the single file ``path``, or None when it may."""
    try:
        info = path.stat()
    except OSError as exc:
        return f"cannot be read ({exc.strerror or exc})"
    if not stat.S_ISREG(info.st_mode):
        return ("is not a regular file (a FIFO, a device or a socket), so not something "
                "tamgen wrote")
    if info.st_size == 0:
        return "is an empty file, not something tamgen wrote"
    try:
        span = _digest_span(path, info.st_size)
        if span is not None and span[2] != _BLANK:
            offset, skip, recorded = span
            if _content_digest(path, offset, skip) == recorded:
                return None
            return "was changed since tamgen wrote it"
    except (OSError, struct.error) as exc:
        return f"cannot be read ({getattr(exc, 'strerror', None) or exc})"
    if _legacy_signed(path):
        return ("carries the mark of an older tamgen that kept no record of its content, so an "
                "edit since cannot be told apart; delete it yourself if nothing in it is yours")
    return "was not written by tamgen"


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
    if not os.path.lexists(path):
        return None
    return _file_reason(path)


def owned_by_tamgen(path: str | os.PathLike) -> bool:
    """True when ``path`` holds only what tamgen wrote (or nothing), so ``force`` may replace it."""
    return not_owned_reason(path) is None


def png_info() -> Any:
    """PIL ``pnginfo`` carrying tamgen's signature, for a PNG written as an output of its own."""
    from PIL.PngImagePlugin import PngInfo

    info = PngInfo()
    info.add_text("Software", SIGNATURE)
    return info
