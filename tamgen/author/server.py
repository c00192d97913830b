"""The author server: the standard library's threaded HTTP server, for one user on one machine.

Every request must pass :meth:`Handler.refused`:

* the server listens on 127.0.0.1 only;
* every URL starts with ``/<token>/``, a random token (``secrets``, 32 bytes)
  that only the page's address carries, compared in constant time;
* the ``Host`` header must name this server (``127.0.0.1:PORT`` or
  ``localhost:PORT``) and an ``Origin`` header, when sent, this server's
  origin: a page of another site that rebinds its DNS name to 127.0.0.1 is
  refused even if it learned the token;
* request bodies have a size limit, uploads are parsed as data (never as
  paths, see :mod:`tamgen.author.session`) and every name the page sends is
  checked as one plain folder name, written only inside the folder the user
  named.

Anything refused gets 403 with one line; a mistake in a request gets 400 (or
413 for an oversized body) with the one-line message the command line would
print, and the server keeps running.  Routes, below the token::

    GET  /                      the page
    GET  /assets/NAME           its scripts and style (a fixed list)
    GET  /api/schema            the controls, presets, models, formats
    POST /api/generate          controls -> a pack (binary, see records.pack_body)
    GET  /api/progress          the running generation's progress
    GET  /api/figures?key=K     inspect's figures of a pack
    GET  /api/mesh?id=ID        a mesh as the web viewer reads it
    GET  /api/surface?id=ID     its surface texture coordinates (the web export's record)
    POST /api/upload/stroke     a stroke image (body: the file's bytes)
    POST /api/upload/mesh       a mesh file (body: the file's bytes)
    POST /api/save              {key, name, force} -> DIR/NAME, inspected
    POST /api/export            {key, name, format, force, mesh}
    POST /api/choose-folder     the folder dialog: where saves go
    GET  /api/command?key=K     the generate command line and batch entry
"""

from __future__ import annotations

import hmac
import json
import secrets
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any
from urllib.parse import parse_qs, unquote, urlsplit

from ..errors import TamgenError
from . import controls, records
from .session import MAX_MESH_BYTES, MAX_STROKE_BYTES, Cancelled, Session

MAX_JSON = 1 << 20
# An oversized body is read and dropped up to this much (so the page gets the 413 and
# its message, not a reset connection); past it the connection is closed.
DRAIN_LIMIT = 512 << 20
# Files the page loads: name -> (package, path in it, content type).
ASSETS = {
    "author.js": ("tamgen.author", "assets/author.js", "text/javascript"),
    "author.css": ("tamgen.author", "assets/author.css", "text/css"),
    "viewer.js": ("tamgen.render.web", "assets/viewer.js", "text/javascript"),
    "chains.js": ("tamgen.render.web", "assets/chains.js", "text/javascript"),
}


class AuthorServer(ThreadingHTTPServer):
    """The listening server: its token, its session and the page's address."""

    daemon_threads = True
    allow_reuse_address = False

    def __init__(self, session: Session, port: int = 0, start: dict[str, Any] | None = None
                 ) -> None:
        super().__init__(("127.0.0.1", port), Handler)
        self.session = session
        self.token = secrets.token_urlsafe(32)
        self.port = self.server_address[1]
        self.hosts = {f"127.0.0.1:{self.port}", f"localhost:{self.port}"}
        self.origins = {f"http://{h}" for h in self.hosts}
        self.start = start or {}
        self._shaders: str | None = None

    @property
    def url(self) -> str:
        """The page's address, token included."""
        return f"http://127.0.0.1:{self.port}/{self.token}/"

    def shaders_script(self) -> str:
        if self._shaders is None:
            from tamgen.render.web import export as web

            self._shaders = ("window.TAMGEN_SHADERS = "
                             + json.dumps(web.shader_sources()).replace("</", "<\\/") + ";\n")
        return self._shaders


class Refused(Exception):
    def __init__(self, status: int, message: str) -> None:
        super().__init__(message)
        self.status = status


class Handler(BaseHTTPRequestHandler):
    server: AuthorServer
    protocol_version = "HTTP/1.1"
    server_version = "tamgen-author"

    def log_message(self, format: str, *args: Any) -> None:
        pass  # one user, one machine: requests are not news

    # ------------------------------------------------------------ checks

    def refused(self) -> str | None:
        """Why this request is refused (403), or None; sets self.route."""
        host = self.headers.get("Host", "")
        if host not in self.server.hosts:
            return f"this server answers only as {self.server.url.split('/')[2]}"
        origin = self.headers.get("Origin")
        if origin is not None and origin not in self.server.origins:
            return "requests from other pages are refused"
        parts = urlsplit(self.path)
        path = parts.path
        head, _, rest = path.lstrip("/").partition("/")
        if not hmac.compare_digest(head.encode(), self.server.token.encode()):
            return "the address lacks this session's token; open the address tamgen author printed"
        self.route = "/" + unquote(rest)
        self.query = {k: v[0] for k, v in parse_qs(parts.query).items()}
        return None

    def body(self, limit: int) -> bytes:
        try:
            length = int(self.headers.get("Content-Length", ""))
        except ValueError:
            raise Refused(411, "the request has no length") from None
        if length > limit:
            if length <= DRAIN_LIMIT:
                left = length
                while left > 0:
                    chunk = self.rfile.read(min(left, 1 << 20))
                    if not chunk:
                        break
                    left -= len(chunk)
            else:
                self.close_connection = True  # the unread body must not reach another request
            raise Refused(413, f"the upload is {length / (1 << 20):.1f} MB; the limit is "
                               f"{limit >> 20} MB")
        return self.rfile.read(length) if length > 0 else b""

    def json_body(self) -> Any:
        raw = self.body(MAX_JSON)
        try:
            return json.loads(raw.decode("utf-8")) if raw else {}
        except (UnicodeDecodeError, ValueError):
            raise Refused(400, "the request is not JSON") from None

    # ------------------------------------------------------------ replies

    def send(self, status: int, data: bytes, kind: str) -> None:
        self.send_response(status)
        self.send_header("Content-Type", kind)
        self.send_header("Content-Length", str(len(data)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.send_header("Referrer-Policy", "no-referrer")
        self.send_header("Content-Security-Policy",
                         "default-src 'self'; img-src 'self' data: blob:; "
                         "style-src 'self' 'unsafe-inline'; script-src 'self'; "
                         "connect-src 'self'; frame-ancestors 'none'")
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(data)

    def send_json(self, status: int, value: Any) -> None:
        self.send(status, json.dumps(value).encode("utf-8"), "application/json")

    def fail(self, status: int, message: str, **extra: Any) -> None:
        self.send_json(status, {"error": message, **extra})

    # ------------------------------------------------------------ methods

    def do_GET(self) -> None:
        self.dispatch("GET")

    def do_HEAD(self) -> None:
        self.dispatch("GET")

    def do_POST(self) -> None:
        self.dispatch("POST")

    def do_PUT(self) -> None:
        self.dispatch("PUT")

    def do_DELETE(self) -> None:
        self.dispatch("DELETE")

    def dispatch(self, method: str) -> None:
        why = self.refused()
        if why is not None:
            self.close_connection = True
            self.fail(403, why)
            return
        route = f"{method} {self.route}"
        handler = ROUTES.get(route)
        if handler is None:
            self.close_connection = True
            self.fail(404 if method == "GET" else 405, f"no such thing here: {self.route}")
            return
        try:
            handler(self)
        except Refused as exc:
            self.fail(exc.status, str(exc))
        except Cancelled:
            self.send_json(200, {"cancelled": True})
        except TamgenError as exc:
            message = " ".join(str(exc).split())
            self.fail(400, message, field=controls.field_of(message))
        except (BrokenPipeError, ConnectionResetError):
            pass
        except Exception as exc:  # a bug: say so on the page, keep serving
            import traceback

            traceback.print_exc()
            self.fail(500, f"internal error ({type(exc).__name__}: {exc}); please report it")


def _asset(name: str) -> tuple[bytes, str]:
    package, path, kind = ASSETS[name]
    return (resources.files(package) / path).read_bytes(), kind + "; charset=utf-8"


def page(h: Handler) -> None:
    data = (resources.files("tamgen.author") / "assets" / "author.html").read_bytes()
    h.send(200, data, "text/html; charset=utf-8")


def asset(h: Handler) -> None:
    name = h.query.get("name", "")
    if name not in ASSETS:
        raise Refused(404, f"no asset {name!r}")
    h.send(200, *_asset(name))


def shaders(h: Handler) -> None:
    h.send(200, h.server.shaders_script().encode("utf-8"), "text/javascript; charset=utf-8")


def schema(h: Handler) -> None:
    from tamgen.render.mesh.models import describe_model, list_models

    from ..export import FORMATS, SCENE_FORMATS
    from .surface import surface_constants

    out = controls.schema()
    out["models"] = [{"id": f"model-{m}", "name": m, "about": describe_model(m)}
                     for m in list_models()]
    out["formats"] = [*FORMATS, *SCENE_FORMATS]
    out.update(surface_constants())
    out["save_dir"] = None if h.server.session.save_dir is None else \
        str(h.server.session.save_dir)
    out["start"] = h.server.start
    out["limits"] = {"stroke_mb": MAX_STROKE_BYTES >> 20, "mesh_mb": MAX_MESH_BYTES >> 20}
    h.send_json(200, out)


def generate(h: Handler) -> None:
    import time

    from .surface import surface_fields

    start = time.perf_counter()
    body = h.json_body()
    session = h.server.session
    req = session.request(body)
    size = body.get("preview") if isinstance(body, dict) else None
    if size is not None and size not in controls.PREVIEW_SIZES:
        size = None
    made = session.make(req, size=size)
    header = {"key": made.key, "seconds": made.seconds, "cpu_seconds": made.cpu_seconds,
              "preview_of": made.preview_of,
              "command": req.command_line(), "batch": req.batch_entry(),
              "changed": req.changed, "width": made.pack.manifest["params"]["width"],
              **surface_fields(made.pack)}
    # The server's whole share (parsing, generating, the threshold map) goes in the header.
    data = records.pack_body(made.pack, header, since=start)
    h.send(200, data, "application/octet-stream")


def progress(h: Handler) -> None:
    h.send_json(200, h.server.session.progress())


def figures(h: Handler) -> None:
    made = h.server.session.made(h.query.get("key"))
    h.send_json(200, records.figures(made.pack))


def mesh(h: Handler) -> None:
    from tamgen.render.web.export import mesh_record

    m = h.server.session.mesh(h.query.get("id", ""))
    h.send_json(200, mesh_record(m))


def surface(h: Handler) -> None:
    from .surface import surface_json

    session = h.server.session
    mid = h.query.get("id", "")
    body = session.surfaces.get(mid)
    if body is None:
        body = session.surfaces[mid] = json.dumps(surface_json(session.mesh(mid))).encode()
    h.send(200, body, "application/json")


def upload_stroke(h: Handler) -> None:
    data = h.body(MAX_STROKE_BYTES)
    h.send_json(200, h.server.session.add_stroke(data, h.query.get("name", "stroke.png")))


def upload_mesh(h: Handler) -> None:
    data = h.body(MAX_MESH_BYTES)
    session = h.server.session
    mid = session.add_mesh(data, h.query.get("name", "mesh"), h.query.get("up", "y"))
    m = session.meshes[mid]
    h.send_json(200, {"id": mid, "name": m.name, "triangles": int(m.n_faces)})


def _flag(body: dict, key: str) -> bool:
    return body.get(key) is True


def save(h: Handler) -> None:
    body = h.json_body()
    session = h.server.session
    made = session.made(body.get("key"))
    h.send_json(200, session.save(made, body.get("name"), _flag(body, "force")))


def export(h: Handler) -> None:
    body = h.json_body()
    session = h.server.session
    made = session.made(body.get("key"))
    h.send_json(200, session.export(made, body.get("name"), body.get("format"),
                                    _flag(body, "force"), body.get("mesh")))


def choose_folder(h: Handler) -> None:
    from .dialog import choose_folder as ask

    h.json_body()
    folder = ask()
    if folder is not None:
        h.server.session.save_dir = folder
    h.send_json(200, {"save_dir": None if h.server.session.save_dir is None
                      else str(h.server.session.save_dir), "chosen": folder is not None})


ROUTES = {
    "GET /": page,
    "GET /asset": asset,
    "GET /tamgen-shaders.js": shaders,
    "GET /api/schema": schema,
    "POST /api/generate": generate,
    "GET /api/progress": progress,
    "GET /api/figures": figures,
    "GET /api/mesh": mesh,
    "GET /api/surface": surface,
    "POST /api/upload/stroke": upload_stroke,
    "POST /api/upload/mesh": upload_mesh,
    "POST /api/save": save,
    "POST /api/export": export,
    "POST /api/choose-folder": choose_folder,
}


def serve(session: Session, port: int = 0, start: dict[str, Any] | None = None,
          ready: Any = None) -> None:
    """Serve until interrupted (Ctrl-C) or ``server.shutdown()``; ``ready(server)`` once up."""
    server = AuthorServer(session, port, start)
    try:
        if ready is not None:
            ready(server)
        server.serve_forever(poll_interval=0.2)
    finally:
        server.server_close()


def start_in_thread(session: Session, port: int = 0, start: dict[str, Any] | None = None
                    ) -> AuthorServer:
    """A server running in a background thread (tests, benchmarks); ``shutdown()`` stops it."""
    server = AuthorServer(session, port, start)
    threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.1},
                     daemon=True).start()
    return server


__all__ = ["AuthorServer", "serve", "start_in_thread"]
