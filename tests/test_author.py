"""tamgen author's server without a browser: refusals, uploads, the command line it copies.

The page itself is tested in Chromium (tests/test_author_browser.py); here
every request is made by hand, so the refusals can send what a browser never
would (a foreign Host, no token, a lying length).
"""

from __future__ import annotations

import http.client
import json
import shlex
import struct
import sys

import numpy as np
import pytest

import tamgen
from tamgen.author import controls
from tamgen.author.server import start_in_thread
from tamgen.author.session import MAX_STROKE_BYTES, Session
from tamgen.cli import main


@pytest.fixture
def server(tmp_path):
    session = Session(tmp_path / "out")
    (tmp_path / "out").mkdir()
    srv = start_in_thread(session, start={"controls": {"preset": "pencil", "seed": 0,
                                                       "values": {}}, "mesh": "model-goblet"})
    yield srv
    srv.shutdown()
    srv.server_close()
    session.close()


def request(srv, method, path, body=None, headers=None, token=True):
    conn = http.client.HTTPConnection("127.0.0.1", srv.port, timeout=600)
    head = {"Host": f"127.0.0.1:{srv.port}"}
    head.update(headers or {})
    url = (f"/{srv.token}" if token else "") + path
    data = body if isinstance(body, (bytes, type(None))) else json.dumps(body).encode()
    conn.request(method, url, body=data, headers=head)
    resp = conn.getresponse()
    out = resp.status, resp.getheader("Content-Type"), resp.read()
    conn.close()
    return out


def pack_header(raw: bytes) -> dict:
    n = struct.unpack("<I", raw[:4])[0]
    return json.loads(raw[4:4 + n])


def generate(srv, values, seed=0, **extra):
    status, _, raw = request(srv, "POST", "/api/generate",
                                {"preset": "pencil", "seed": seed, "values": values, **extra})
    assert status == 200, raw
    return pack_header(raw)


# ----------------------------------------------------------------- refusals


def test_only_loopback_and_the_token(server):
    assert server.server_address[0] == "127.0.0.1"
    assert request(server, "GET", "/")[0] == 200
    status, _, body = request(server, "GET", "/", token=False)
    assert status == 403 and b"token" in body
    # A token one character off (never the token itself, whatever its first character).
    wrong = ("y" if server.token[0] == "x" else "x") + server.token[1:]
    assert request(server, "GET", "/" + wrong + "/api/schema", token=False)[0] == 403
    # Every route needs it, the API as much as the page.
    for path in ("/api/schema", "/asset?name=viewer.js", "/api/progress"):
        assert request(server, "GET", path, token=False)[0] == 403
        assert request(server, "GET", path)[0] == 200


@pytest.mark.parametrize("headers", [
    {"Host": "evil.example:80"},
    {"Host": "127.0.0.1"},              # another port's origin
    {"Origin": "http://evil.example"},
    {"Origin": "null"},
])
def test_foreign_host_or_origin_is_refused_even_with_the_token(server, headers):
    status, _, body = request(server, "GET", "/api/schema", headers=headers)
    assert status == 403, body
    status, _, body = request(server, "POST", "/api/generate", {"values": {}}, headers=headers)
    assert status == 403, body


def test_own_origin_and_localhost_are_served(server):
    assert request(server, "GET", "/api/schema",
                   headers={"Origin": f"http://127.0.0.1:{server.port}"})[0] == 200
    assert request(server, "GET", "/api/schema",
                   headers={"Host": f"localhost:{server.port}"})[0] == 200


def test_oversized_and_corrupt_uploads_are_one_message_and_the_server_goes_on(server):
    big = b"\x89PNG" + b"\0" * (MAX_STROKE_BYTES + 1)
    status, _, body = request(server, "POST", "/api/upload/stroke?name=big.png", big)
    assert status == 413 and "limit is 16 MB" in json.loads(body)["error"]
    status, _, body = request(server, "POST", "/api/upload/stroke?name=x.png", b"not an image")
    assert status == 400 and "cannot be read" in json.loads(body)["error"]
    status, _, body = request(server, "POST", "/api/upload/mesh?name=m.obj", b"v 1 2\nf 9 9 9\n")
    message = json.loads(body)["error"]
    assert status == 400 and message.startswith("cannot read mesh 'm.obj'"), message
    status, _, body = request(server, "POST", "/api/upload/mesh?name=m.exe", b"MZ")
    assert status == 400 and "OBJ, STL, PLY or GLB" in json.loads(body)["error"]
    assert request(server, "GET", "/api/schema")[0] == 200


def test_an_uploaded_obj_names_no_other_file(server, tmp_path):
    # mtllib with a path: parsed from memory with no resolver, nothing else is opened.
    secret = tmp_path / "secret.mtl"
    secret.write_text("newmtl a\nKd 1 0 0\n")
    obj = (f"mtllib {secret}\nmtllib ../../secret.mtl\nusemtl a\n"
           "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n")
    status, _, body = request(server, "POST", "/api/upload/mesh?name=../../t.obj", obj.encode())
    assert status == 200, body
    rec = json.loads(body)
    assert rec["name"] == "t.obj" and rec["triangles"] == 4
    status, _, mesh = request(server, "GET", f"/api/mesh?id={rec['id']}")
    assert status == 200 and json.loads(mesh)["triangles"] == 4
    assert json.loads(mesh)["color"] is None  # the material was not read


def test_save_names_are_plain_folder_names(server, tmp_path):
    head = generate(server, {"size": 64})
    for name in ("../x", "/tmp/x", "a/b", "..", ".", "", ".hidden"):
        status, _, body = request(server, "POST", "/api/save", {"key": head["key"], "name": name})
        assert status == 400, name
        assert "plain folder name" in json.loads(body)["error"]
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == []
    assert not (tmp_path / "x").exists()


def test_unknown_routes_and_methods(server):
    assert request(server, "GET", "/../../etc/passwd")[0] == 404
    assert request(server, "GET", "/asset?name=../server.py")[0] == 404
    assert request(server, "DELETE", "/api/schema")[0] == 405


# ----------------------------------------------------------------- controls


def test_values_get_the_command_lines_messages(server):
    for values, field, text in [
        ({"width": 40.0}, "width", "width: 40.0 px is out of range; use 0.1 to 32 px"),
        ({"size": 100}, "size",
         "size: 100 is not a power of two; use a power of two from 32 to 2048 (try 256)"),
        ({"tones": 65}, "tones", "tones: 65 is out of range; use 1 to 64 tones"),
        ({"candidates": 0}, "candidates",
         "candidates: 0 is out of range; use 1 to 10000 candidates per stroke"),
        ({"hatching": [{"from_tone": 0, "angles": [None]}]}, "hatching", "every angle"),
        ({"targets": ["a"]}, "targets", "give increasing darknesses"),
        ({"targets": [0.5, 0.2]}, "targets", "targets must increase"),
    ]:
        status, _, body = request(server, "POST", "/api/generate",
                                  {"preset": "pencil", "seed": 0, "values": values})
        reply = json.loads(body)
        assert status == 400, values
        assert text in reply["error"], reply
        assert reply["field"] == field


def test_schema_groups_every_parameter_with_the_generators_limits(server):
    schema = json.loads(request(server, "GET", "/api/schema")[2])
    names = [c["name"] for g in schema["groups"] for c in g["controls"]]
    assert set(names) | {"stroke_image"} == set(tamgen.params.FIELD_NAMES)
    width = next(c for g in schema["groups"] for c in g["controls"] if c["name"] == "width")
    assert (width["min"], width["max"]) == (0.1, 32.0)
    assert schema["presets"]["ink"]["values"]["width"] == 1.2
    assert "goblet" in [m["name"] for m in schema["models"]]
    assert schema["formats"] == [*tamgen.export.FORMATS, *tamgen.export.SCENE_FORMATS]


def test_copied_command_line_and_batch_entry_make_the_saved_pack(server, tmp_path, monkeypatch):
    values = {"size": 64, "width": 2.2, "tones": 4, "candidates": 16,
              "hatching": [{"from_tone": 0, "angles": [15.0]}, {"from_tone": 2, "angles": [105]}]}
    head = generate(server, values, seed=7)
    assert head["sizes"] == [64, 32, 16, 8]
    status, _, body = request(server, "POST", "/api/save", {"key": head["key"], "name": "mine"})
    reply = json.loads(body)
    assert status == 200 and reply["ok"], reply
    args = shlex.split(head["command"])
    assert args[:2] == ["tamgen", "generate"] and args[-2:] == ["-o", "mypack"]
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as done:
        main([*args[1:-2], "-o", "cli", "-q"])
    assert done.value.code == 0
    saved, cli = tmp_path / "out" / "mine", tmp_path / "cli"
    names = sorted(p.name for p in saved.iterdir())
    assert names == sorted(p.name for p in cli.iterdir())
    for name in names:
        assert (saved / name).read_bytes() == (cli / name).read_bytes(), name
    # The batch entry, run by tamgen batch, makes the same pack too.
    (tmp_path / "spec.toml").write_text(head["batch"])
    with pytest.raises(SystemExit) as done:
        main(["batch", str(tmp_path / "spec.toml"), "-o", str(tmp_path / "batch"), "-q"])
    assert done.value.code == 0
    batch = tamgen.load_pack(tmp_path / "batch" / "mypack")
    ref = tamgen.load_pack(cli)
    assert all(np.array_equal(a, b) for ca, cb in zip(batch.images, ref.images)
               for a, b in zip(ca, cb))


def test_save_follows_generates_force_rules(server, tmp_path):
    head = generate(server, {"size": 32})
    assert request(server, "POST", "/api/save", {"key": head["key"], "name": "p"})[0] == 200
    status, _, body = request(server, "POST", "/api/save", {"key": head["key"], "name": "p"})
    assert status == 400 and "already exists" in json.loads(body)["error"]
    status, _, body = request(server, "POST", "/api/save",
                              {"key": head["key"], "name": "p", "force": True})
    assert status == 200
    (tmp_path / "out" / "p" / "notes.txt").write_text("mine")
    status, _, body = request(server, "POST", "/api/save",
                              {"key": head["key"], "name": "p", "force": True})
    assert status == 400 and "tamgen did not write: notes.txt" in json.loads(body)["error"]
    assert (tmp_path / "out" / "p" / "notes.txt").read_text() == "mine"


def test_a_preview_is_saved_at_the_packs_own_size(server, tmp_path):
    head = generate(server, {"size": 256, "candidates": 4, "min_size": 32}, preview=128)
    assert head["sizes"] == [128, 64, 32] and head["preview_of"] == 256
    status, _, body = request(server, "POST", "/api/save", {"key": head["key"], "name": "big"})
    assert status == 200, body
    assert tamgen.load_pack(tmp_path / "out" / "big").sizes == [256, 128, 64, 32]
    # A preview larger than the pack is the pack itself.
    head = generate(server, {"size": 64, "candidates": 4}, preview=256)
    assert head["sizes"][0] == 64 and head["preview_of"] is None


def test_a_newer_change_cancels_the_running_one(tmp_path):
    import threading

    session = Session(None)
    try:
        slow = session.request({"preset": "pencil", "seed": 1, "values": {"size": 1024}})
        results = {}

        def first():
            try:
                results["first"] = session.make(slow)
            except Exception as exc:  # the test reads what it was
                results["first"] = exc

        t = threading.Thread(target=first)
        t.start()
        import time

        while session.current is None:
            time.sleep(0.01)
        quick = session.make(session.request({"preset": "pencil", "seed": 1,
                                              "values": {"size": 32}}))
        t.join(60)
        assert type(results["first"]).__name__ == "Cancelled"
        assert quick.pack.sizes[0] == 32
    finally:
        session.close()


@pytest.mark.parametrize("preset,values", [
    ("pencil", {}),
    ("ink", {"width": 2.5, "tones": 3, "size": 512, "min_size": 16, "candidates": 40}),
    ("crosshatch", {"targets": [0.05, 0.3, 0.62], "tone_range": [0.2, 0.7], "grain": 0.0,
                    "hatching": [{"from_tone": 1, "angles": [12.5, 100]}],
                    "candidates_dark": 16, "style": "ink", "length_range": [0.1, 0.5]}),
])
def test_the_copied_command_line_parses_to_the_pages_parameters(preset, values):
    from tamgen.cli.packs import generate_cmd

    req = controls.read_request({"preset": preset, "seed": 4, "values": values})
    args = shlex.split(req.command_line())[2:]
    ctx = generate_cmd.make_context("generate", args)
    p = ctx.params
    overrides = tamgen.params.parse_set(p["sets"])
    for key in ("tones", "size", "min_size", "candidates"):
        if p[key] is not None:
            overrides[key] = p[key]
    if p["targets"] is not None:
        overrides["targets"] = [float(v) for v in p["targets"].split(",")]
    cli = tamgen.params.make_params(p["preset"], overrides)
    assert (p["preset"], p["seed"]) == (preset, 4)
    assert cli.to_json() == req.params().to_json()


def test_request_names_only_changes_from_the_preset():
    req = controls.read_request({"preset": "ink", "seed": 3,
                                 "values": {"width": 1.2, "grain": 0.0, "wobble": 0.5}})
    assert req.changed == {"wobble": 0.5}
    assert req.command_line() == ("tamgen generate --preset ink --seed 3 --set wobble=0.5 "
                                  "-o mypack")


def test_cli_registers_the_command(capsys):
    with pytest.raises(SystemExit) as done:
        main(["author", "--help"])
    assert done.value.code == 0
    assert "127.0.0.1" in capsys.readouterr().out
    assert sys.modules.get("tamgen.cli.author") is not None


def test_starting_from_a_pack_remakes_it(tmp_path, monkeypatch):
    from PIL import Image

    from tamgen.author.app import first_controls

    yy = np.mgrid[0:24, 0:300][0]
    Image.fromarray(np.where(np.abs(yy - 12) < 6, 30, 255).astype(np.uint8)).save(
        tmp_path / "pen.png")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit):
        main(["generate", "--preset", "ink", "--seed", "5", "--size", "64", "--stroke", "pen.png",
              "--set", "grain=0.2", "-o", "mine", "-q"])
    session = Session(None)
    try:
        start = first_controls(session, str(tmp_path / "mine"), "goblet")
        assert start["mesh"] == "model-goblet"
        made = session.make(session.request(start["controls"]))
        ours = tamgen.load_pack(tmp_path / "mine")
        assert all(np.array_equal(a, b) for ca, cb in zip(made.pack.images, ours.images)
                   for a, b in zip(ca, cb))
        assert made.pack.attachments == ours.attachments
    finally:
        session.close()


def test_ctrl_c_stops_the_server_cleanly(tmp_path):
    import signal
    import subprocess

    proc = subprocess.Popen([sys.executable, "-m", "tamgen.cli", "author", "--no-browser",
                             "--save-dir", str(tmp_path), "--mesh", "cross"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        url = proc.stdout.readline().strip()
        assert url.startswith("http://127.0.0.1:"), proc.stderr.read()
        host = url.split("/")[2]
        conn = http.client.HTTPConnection(host, timeout=60)
        conn.request("GET", "/" + url.split("/")[3] + "/api/schema", headers={"Host": host})
        reply = json.loads(conn.getresponse().read())
        assert reply["start"]["mesh"] == "model-cross"
        conn.close()
        proc.send_signal(signal.SIGINT)
        err = proc.communicate(timeout=60)[1]
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130
    assert "tamgen: interrupted" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []
