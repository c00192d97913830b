"""``zip``: the pack folder as one deterministic archive, ready to share.

The archive holds one folder named after the pack with the pack exactly as
``tamgen.write_pack`` writes it (:func:`tamgen.pack.pack_files`: the images,
``contact.png``, ``manifest.json``, ``strokes.json`` and the stroke image a
``--stroke`` pack carries) (its ``manifest.json`` is the pack
manifest: tones, sizes, the file of every image, colour space) plus the GLSL
sampling snippet. Unzipped, it loads with ``tamgen.load_pack``.

Entries are sorted and carry a fixed timestamp (1980-01-01, the earliest a
zip can store), fixed permissions and a fixed host system, so the same pack
gives the same bytes on any machine.
"""

from __future__ import annotations

import os
import re
import tempfile
import zipfile
from pathlib import Path, PurePosixPath
from typing import Any

from ..errors import PackError, TamgenError
from ..ownership import SIGNATURE
from ..pack import Pack, load_pack, pack_files
from ..progress import Progress
from .manifest import GLSL_NAME, glsl_snippet

FORMAT = "zip"
FIXED_TIME = (1980, 1, 1, 0, 0, 0)
_UNIX = 3  # ZipInfo.create_system for Unix: makes the permission bits meaningful


def folder_name(pack: Pack) -> str:
    """The archive's top folder: the pack name, restricted to portable characters."""
    name = re.sub(r"[^A-Za-z0-9._-]+", "_", pack.name).strip("._")
    return name or "pack"


def _info(name: str, is_dir: bool = False) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name, date_time=FIXED_TIME)
    info.create_system = _UNIX
    if is_dir:
        info.external_attr = (0o40755 << 16) | 0x10  # MS-DOS directory flag too
        info.compress_type = zipfile.ZIP_STORED
    else:
        info.external_attr = 0o100644 << 16
        info.compress_type = zipfile.ZIP_DEFLATED
    return info


def write_zip_file(pack: Pack, target: Path, progress: Progress) -> dict[str, Any]:
    """Write the archive to ``target`` (a temporary path the caller renames into place).

    Returns
    -------
    dict
        A summary: top folder and entry names.
    """
    top = folder_name(pack)
    # The pack's files are made in memory: nothing is staged on disk (a killed
    # export used to leave tamgen-zip-* folders in the system temp folder).
    files = pack_files(pack, str(target))
    progress.update(1)
    files[GLSL_NAME] = glsl_snippet()
    names = sorted(files)
    with zipfile.ZipFile(target, "w") as zf:
        zf.comment = SIGNATURE.encode()  # lets --force tell tamgen's archive from others
        zf.writestr(_info(top + "/", is_dir=True), b"")
        for name in names:
            zf.writestr(_info(f"{top}/{name}"), files[name], compresslevel=9)
    progress.update(1)
    return {"export": FORMAT, "folder": top, "entries": [f"{top}/{n}" for n in names]}


def n_files(pack: Pack) -> int:
    """Steps :func:`write_zip_file` reports (for the progress bar)."""
    return 2


def read_zip(path: str | os.PathLike) -> Pack:
    """Unzip a ``zip`` export and load the pack it holds.

    Parameters
    ----------
    path : path-like
        The archive.

    Returns
    -------
    Pack
        The pack, held in memory (``path`` is None: the unzipped copy is removed).
    """
    path = Path(path)
    try:
        with zipfile.ZipFile(path) as zf, tempfile.TemporaryDirectory() as tmp:
            tops = set()
            for name in zf.namelist():
                parts = PurePosixPath(name).parts
                # Refuse entries that would land outside the extraction folder.
                if not parts or name.startswith("/") or ".." in parts:
                    raise TamgenError(f"{path} holds an unsafe entry {name!r}")
                tops.add(parts[0])
            if len(tops) != 1:
                raise PackError(f"{path} should hold one pack folder, found {sorted(tops)}")
            zf.extractall(tmp)
            pack = load_pack(Path(tmp) / tops.pop())
    except (OSError, zipfile.BadZipFile) as exc:
        raise TamgenError(f"{path} is not a readable zip ({exc}); re-run `tamgen export`") from None
    pack.path = None
    return pack
