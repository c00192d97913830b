"""JSON and TOML (and PNG headers) from files anyone may have written, read within bounds.

A pack's ``manifest.json`` and ``strokes.json``, a batch spec, a ``--set``
value and an output's record may come from anywhere.  Python's parsers recurse
once per level of nesting, so a document nested 100,000 deep used to end in a
``RecursionError`` traceback, and a document within the parser's limit could
still exhaust the stack of whatever walked it next.  Here a document is read
only up to a size, parsed with the recursion caught, and refused when nested
deeper than any document tamgen writes (:data:`MAX_DEPTH`).  Every failure is
a :class:`DocumentError` whose message completes "FILE ...", for the caller to
put into its own one-line error.  :func:`png_header_size` reads the size a PNG
claims before any pixel is decoded (a decompression bomb claims gigapixels).
"""

from __future__ import annotations

import json
import os
import re
import stat
import sys
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10 reads TOML through the tomli backport
    import tomli as tomllib

# tamgen's own documents nest at most 5 deep (a batch spec's ranges, a pack's hatching).
MAX_DEPTH = 32


class DocumentError(ValueError):
    """A document that cannot be read: its message says why ("is not valid JSON (...)")."""


def depth(value: Any) -> int:
    """How deeply lists and tables nest in ``value`` (a scalar is 0), without recursing."""
    deepest = 0
    stack = [(value, 1)]
    while stack:
        item, level = stack.pop()
        if isinstance(item, dict):
            children = item.values()
        elif isinstance(item, (list, tuple)):
            children = item
        else:
            continue
        deepest = max(deepest, level)
        if deepest > MAX_DEPTH:
            return deepest
        stack.extend((child, level + 1) for child in children)
    return deepest


def _bounded(value: Any) -> Any:
    if depth(value) > MAX_DEPTH:
        raise DocumentError(f"nests lists or tables more than {MAX_DEPTH} deep; tamgen writes "
                            "nothing like it")
    return value


# A JSON escape of a UTF-16 surrogate: the only way a lone one gets into parsed text.
_SURROGATE_ESCAPE = re.compile(r"\\u[dD][89a-fA-F]")


def _lone_surrogate(value: Any) -> str | None:
    """The first string (or key) in ``value`` that UTF-8 cannot hold, or None."""
    stack = [value]
    while stack:
        item = stack.pop()
        if isinstance(item, dict):
            stack.extend(item.keys())
            stack.extend(item.values())
        elif isinstance(item, list):
            stack.extend(item)
        elif isinstance(item, str):
            try:
                item.encode("utf-8")
            except UnicodeEncodeError:
                return item
    return None


def parse_json(text: str) -> Any:
    """``text`` as JSON, refused when malformed, nested too deeply or not Unicode text.

    JSON may escape half of a UTF-16 surrogate pair on its own (``"\\ud800"``); such a
    string can be neither written as UTF-8 nor printed, so a name carrying one would
    fail every later write of the document (a traceback).  It is refused here.
    """
    try:
        value = _bounded(json.loads(text))
    except RecursionError:
        raise DocumentError(f"nests lists or tables more than {MAX_DEPTH} deep; tamgen writes "
                            "nothing like it") from None
    except json.JSONDecodeError as exc:
        raise DocumentError(f"is not valid JSON ({exc})") from None
    if _SURROGATE_ESCAPE.search(text):  # a pair is fine: only then is the walk needed
        lone = _lone_surrogate(value)
        if lone is not None:
            shown = lone.encode("utf-8", "backslashreplace").decode("ascii", "replace")[:40]
            raise DocumentError(f'holds text that is not valid Unicode ("{shown}" has half '
                                "of a UTF-16 surrogate pair on its own)")
    return value


def parse_toml(text: str) -> Any:
    """``text`` as TOML, refused when malformed or nested too deeply."""
    try:
        return _bounded(tomllib.loads(text))
    except RecursionError:
        raise DocumentError(f"nests lists or tables more than {MAX_DEPTH} deep; tamgen writes "
                            "nothing like it") from None
    except tomllib.TOMLDecodeError as exc:
        raise DocumentError(f"is not valid TOML ({exc})") from None


def read_text(path: str | os.PathLike, limit: int) -> str:
    """A UTF-8 file of at most ``limit`` bytes (a larger one is refused before it is read).

    Raises FileNotFoundError when it is missing, DocumentError otherwise.
    """
    path = Path(path)
    try:
        if not stat.S_ISREG(os.stat(path).st_mode):
            # A FIFO or a device would block the read, or feed it forever.
            raise DocumentError("is not a regular file")
        with open(path, "rb") as fh:
            info = os.fstat(fh.fileno())
            if info.st_size > limit:
                raise DocumentError(f"is {info.st_size >> 20} MB, more than the "
                                    f"{limit >> 20} MB such a file can be")
            data = fh.read(limit + 1)
    except FileNotFoundError:
        raise
    except OSError as exc:
        raise DocumentError(f"cannot be read ({exc.strerror or exc})") from None
    if len(data) > limit:  # not a regular file, or it grew
        raise DocumentError(f"is more than the {limit >> 20} MB such a file can be")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise DocumentError(f"is not UTF-8 text ({exc})") from None


def readable_name(name: str) -> str:
    """A file or folder name as text that any file can hold and any terminal print.

    A name's bytes that are not UTF-8 come in as lone surrogates (Python's
    ``surrogateescape``), which no UTF-8 file can hold: a mesh or pack named so
    broke every page, manifest or drawing its name went into.  They are shown as
    ``\\xNN`` instead; a UTF-8 name comes back unchanged.
    """
    try:
        name.encode("utf-8")
        return name
    except UnicodeEncodeError:
        return name.encode("utf-8", "surrogateescape").decode("utf-8", "backslashreplace")


def png_header_size(head: bytes) -> tuple[int, int]:
    """Width and height a PNG's first 24 bytes state, without decoding (0, 0 for no PNG)."""
    if head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        return 0, 0
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def read_json(path: str | os.PathLike, limit: int) -> Any:
    """A JSON file of at most ``limit`` bytes, parsed within bounds."""
    return parse_json(read_text(path, limit))


__all__ = ["MAX_DEPTH", "DocumentError", "depth", "parse_json", "parse_toml", "png_header_size",
           "read_json", "read_text", "readable_name"]
