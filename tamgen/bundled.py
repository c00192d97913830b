"""Where the packs bundled with the tool live (package data, not source paths)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from .errors import PackError

BUNDLED_PACKS = ("pencil", "ink")


def bundled_pack_path(name: str) -> Path:
    """Folder of the bundled pack ``name`` (``pencil`` or ``ink``)."""
    if name not in BUNDLED_PACKS:
        raise PackError(f"no bundled pack named {name!r}; choose one of "
                        + ", ".join(BUNDLED_PACKS))
    return Path(str(resources.files("tamgen.tams") / name))


def resolve_pack(spec: str) -> Path:
    """A pack given on the command line: a folder, or the name of a bundled pack."""
    path = Path(spec)
    if path.exists() or spec not in BUNDLED_PACKS:
        return path
    return bundled_pack_path(spec)
