"""The author server's state: one warm generator, the packs made so far, uploads, saving.

Generation runs in the server's own process, so the compiled kernels stay
loaded and a 256 px pack costs the generator's own time.  One pack is made at
a time; a newer request cancels the running one (its progress callback stops
it) and requests overtaken while waiting never start.  Packs are kept by the
digest of what decides their bytes (preset, seed, parameters, stroke image),
so undo, redo and comparing fetch the very pack made before; past a memory
budget the oldest are dropped and remade on demand, which gives the same bytes.

Uploads are bytes, never paths: a stroke image is decoded from memory and kept
in the session's private folder under a name of the server's choosing (the
generator reads stroke images from files); a mesh is parsed by trimesh from
memory with no resolver, so a crafted OBJ or glTF cannot make it read another
file.  Saving and exporting write only inside a folder the user named: the
``--save-dir`` folder, or the one chosen in a folder dialog.
"""

from __future__ import annotations

import hashlib
import io
import os
import tempfile
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import ParameterError, TamgenError
from ..pack import Pack
from . import controls

MAX_STROKE_BYTES = 16 << 20
MAX_MESH_BYTES = 64 << 20
MAX_MESH_FACES = 2_000_000
# Packs kept in memory (history, comparing); a 256 px pack is about 0.5 MB.
PACK_BUDGET = 512 << 20
MESH_TYPES = {"obj": "obj", "stl": "stl", "ply": "ply", "glb": "glb"}


class Cancelled(Exception):
    """A generation overtaken by a newer one."""


@dataclass
class Job:
    key: str
    total: int
    done: int = 0
    cancelled: bool = False
    started: float = field(default_factory=time.perf_counter)

    def tick(self, n: int) -> None:
        if self.cancelled:
            raise Cancelled()
        self.done += n


@dataclass
class Made:
    """A pack made for the page, with what made it."""

    key: str
    pack: Pack
    request: controls.Request
    seconds: float
    preview_of: int | None  # the full size, when this pack is a smaller preview
    cpu_seconds: float = 0.0  # the generator's own CPU time (its thread's)


def _nbytes(pack: Pack) -> int:
    return sum(img.nbytes for col in pack.images for img in col)


class Session:
    """Everything one author server holds.

    Parameters
    ----------
    save_dir : Path or None
        The folder saves and exports go into (``--save-dir``); None until the
        user chooses one in the folder dialog.
    """

    def __init__(self, save_dir: Path | None = None) -> None:
        self.save_dir = save_dir
        self._private = Path(tempfile.mkdtemp(prefix="tamgen-author-"))
        self._packs: OrderedDict[str, Made] = OrderedDict()
        self._strokes: dict[str, tuple[str, Path]] = {}  # id -> (display name, file)
        self.meshes: dict[str, Any] = {}  # id -> MeshData
        self.surfaces: dict[str, bytes] = {}  # id -> its surface coordinates for the page
        self._lock = threading.Lock()
        self._run = threading.Lock()
        self._latest: Job | None = None
        self.current: Job | None = None

    def close(self) -> None:
        import shutil

        shutil.rmtree(self._private, ignore_errors=True)

    # ------------------------------------------------------------ uploads

    def add_stroke(self, data: bytes, name: str) -> dict[str, Any]:
        """Keep an uploaded stroke image (checked as generate checks ``--stroke``)."""
        from ..strokes import load_stroke_image

        if len(data) > MAX_STROKE_BYTES:
            raise ParameterError(f"stroke image {name!r} is {len(data) >> 20} MB; the limit is "
                                 f"{MAX_STROKE_BYTES >> 20} MB: crop it to the one stroke")
        shown = _display_name(name, "stroke.png")
        try:
            cover = load_stroke_image(shown, data=data)
        except TamgenError as exc:
            raise ParameterError(str(exc)) from None
        digest = hashlib.sha256(data).hexdigest()[:16]
        path = self._private / f"stroke-{digest}.img"
        path.write_bytes(data)
        self._strokes[digest] = (shown, path)
        return {"id": digest, "name": shown, "width": int(cover.shape[1]),
                "height": int(cover.shape[0])}

    def stroke(self, sid: Any) -> tuple[str, Path] | None:
        if sid is None:
            return None
        if not isinstance(sid, str) or sid not in self._strokes:
            raise ParameterError("the stroke image is no longer on the server; upload it again")
        return self._strokes[sid]

    def add_mesh(self, data: bytes, name: str, up: str = "y") -> str:
        """Parse an uploaded mesh file from memory, turned so that ``up`` is up; its id."""
        import trimesh

        from tamgen.render.mesh.meshes import UP_AXES, _geometries, orient, prepare

        if up not in UP_AXES:
            raise ParameterError(f"up: {up!r} is not an axis; choose one of {', '.join(UP_AXES)}")

        if len(data) > MAX_MESH_BYTES:
            raise ParameterError(f"mesh {name!r} is {len(data) >> 20} MB; the limit is "
                                 f"{MAX_MESH_BYTES >> 20} MB")
        shown = _display_name(name, "mesh")
        kind = MESH_TYPES.get(shown.rsplit(".", 1)[-1].lower()) if "." in shown else None
        if kind is None:
            raise ParameterError(f"mesh {shown!r}: give an OBJ, STL, PLY or GLB file")
        if not data:
            raise ParameterError(f"mesh {shown!r} is empty; re-export it")
        try:
            # From memory and with no resolver: an OBJ's mtllib or a glTF buffer's uri
            # names no file this server would read.
            loaded = trimesh.load(io.BytesIO(data), file_type=kind, resolver=None,
                                  process=True)
            geoms = _geometries(loaded, f"mesh {shown!r}")
            if sum(len(g.faces) for g in geoms) > MAX_MESH_FACES:
                raise ParameterError(f"mesh {shown!r} has more than {MAX_MESH_FACES} "
                                     "triangles; decimate it first")
            mesh = orient(prepare(geoms, name=shown), up)
        except TamgenError as exc:
            raise ParameterError(str(exc)) from None
        except Exception as exc:  # trimesh raises anything on a corrupt file
            detail = " ".join(str(exc).split())[:120] or type(exc).__name__
            raise ParameterError(f"cannot read mesh {shown!r} ({detail}); check the file or "
                                 "re-export it as OBJ, STL, PLY or GLB") from None
        mid = f"upload-{up}-" + hashlib.sha256(data).hexdigest()[:16]
        self.meshes[mid] = mesh
        return mid

    def mesh(self, mid: str) -> Any:
        """A mesh by id: ``model-NAME`` for a bundled model, ``upload-...`` for an upload."""
        from tamgen.render.mesh.meshes import orient, resolve_mesh
        from tamgen.render.mesh.models import list_models

        if mid in self.meshes:
            return self.meshes[mid]
        name = mid.removeprefix("model-")
        if not mid.startswith("model-") or name not in list_models():
            raise ParameterError(f"no mesh {mid!r}; choose a bundled model or upload a file")
        mesh = orient(resolve_mesh(name), "y")
        self.meshes[mid] = mesh
        return mesh

    # ------------------------------------------------------------ generating

    def request(self, body: Any) -> controls.Request:
        stroke = self.stroke(body.get("stroke") if isinstance(body, dict) else None)
        name, path = stroke if stroke else (None, None)
        return controls.read_request(body, stroke_path=None if path is None else str(path),
                                     stroke_name=name)

    def make(self, req: controls.Request, size: int | None = None) -> Made:
        """The pack ``req`` asks for (at ``size``, a preview, when given): kept or made.

        Raises
        ------
        ParameterError
            A value the command line would refuse, with its message.
        Cancelled
            A newer request came first.
        """
        from ..generator import generate, progress_steps

        full = None
        if size is not None:
            # A preview only ever makes a pack smaller than the one it stands for.
            whole = req.params()
            if size < whole.size:
                full = whole.size
            else:
                size = None
        params = req.params(size)
        preset, seed = req.preset, req.seed
        key = _key(preset, seed, params)
        with self._lock:
            made = self._packs.get(key)
            if made is not None:
                self._packs.move_to_end(key)
                return made
            job = Job(key, progress_steps(params))
            if self._latest is not None:
                self._latest.cancelled = True
            self._latest = job
        with self._run:
            if job.cancelled:
                raise Cancelled()
            with self._lock:
                made = self._packs.get(key)
            if made is not None:
                return made
            self.current = job
            try:
                start, cpu = time.perf_counter(), time.thread_time()
                pack = generate(preset=preset, seed=seed, params=params, progress=job.tick)
                seconds = time.perf_counter() - start
                cpu = time.thread_time() - cpu
            finally:
                self.current = None
        pack.manifest["name"] = preset  # as generate without --name
        made = Made(key, pack, req, seconds, full, cpu)
        with self._lock:
            self._packs[key] = made
            while len(self._packs) > 1 and sum(_nbytes(m.pack) for m in self._packs.values()) \
                    > PACK_BUDGET:
                self._packs.popitem(last=False)
        return made

    def made(self, key: Any) -> Made:
        with self._lock:
            made = self._packs.get(key) if isinstance(key, str) else None
        if made is None:
            raise ParameterError("that pack is no longer kept; change a control to remake it")
        return made

    def progress(self) -> dict[str, Any]:
        job = self.current
        if job is None:
            return {"running": False}
        return {"running": True, "key": job.key, "done": job.done, "total": job.total,
                "seconds": time.perf_counter() - job.started}

    # ------------------------------------------------------------ saving

    def target(self, name: Any) -> Path:
        """Where a save or export named ``name`` goes: inside the folder the user named."""
        if self.save_dir is None:
            raise ParameterError("no folder to save into yet: choose one (Save folder), or "
                                 "start tamgen author with --save-dir DIR")
        return self.save_dir / controls.plain_name(name)

    def full(self, made: Made) -> Made:
        """The pack at its own size (a preview is remade at the size it stands for)."""
        if made.preview_of is None:
            return made
        return self.make(made.request)

    def save(self, made: Made, name: Any, force: bool) -> dict[str, Any]:
        """Write the pack as ``generate -o DIR/NAME [--force]`` would, and inspect it."""
        from ..atomic import check_target
        from ..pack import load_pack, write_pack
        from ..quality import format_report, inspect_pack

        out = self.target(name)
        check_target(out, force, folder=True)
        made = self.full(made)
        write_pack(made.pack, out, force=force)
        report = inspect_pack(load_pack(out))
        return {"path": str(out), "ok": report["ok"], "report": format_report(report),
                "command": made.request.command_line(str(out))}

    def export(self, made: Made, name: Any, fmt: Any, force: bool,
               mesh_id: str | None) -> dict[str, Any]:
        """``tamgen export`` of the pack into the save folder (``export``'s own code)."""
        from tamgen.render.web import export as web

        from ..atomic import check_target
        from ..export import FORMATS, SCENE_FORMATS, describe, export_pack, output_path

        if fmt not in FORMATS and fmt not in SCENE_FORMATS:
            raise ParameterError(f"unknown export format {fmt!r}; choose one of "
                                 + ", ".join([*FORMATS, *SCENE_FORMATS]))
        out = output_path(self.target(name), fmt)
        check_target(out, force, folder=fmt != "zip")
        made = self.full(made)
        if fmt == web.FORMAT:
            content = web.WebContent(meshes=(self.mesh(mesh_id or "model-goblet"),))
            path = web.export_web(made.pack, out, content=content, force=force)
            return {"path": str(path), "message": web.describe(made.pack, path)}
        path = export_pack(made.pack, out, fmt, force=force)
        return {"path": str(path), "message": describe(made.pack, fmt, path)}


def _key(preset: str, seed: int, params: Any) -> str:
    import json

    data = params.to_json()
    if data.get("stroke_image"):
        data["stroke_image"] = hashlib.sha256(Path(data["stroke_image"]).read_bytes()).hexdigest()
    blob = json.dumps({"preset": preset, "seed": seed, "params": data}, sort_keys=True)
    return hashlib.sha256(blob.encode("utf-8")).hexdigest()[:24]


def _display_name(name: Any, default: str) -> str:
    """An upload's file name, for messages and the copied command line only (never opened)."""
    if not isinstance(name, str):
        return default
    base = os.path.basename(name.replace("\\", "/")).strip()
    base = "".join(c for c in base if c.isprintable())[:100]
    return base if base and base not in (".", "..") else default
