"""``tamgen export --format gltf``: a binary glTF 2.0 with the pack and the surface coordinates.

The asset holds exactly what the previewer's surface mode uploads
(:func:`tamgen.render.surface.surface_vertices`), the pack's own levels and
threshold map, and passes the Khronos glTF validator (npm ``gltf-validator``)
with no errors and no warnings: an unknown vendor extension is an info.
"""

from __future__ import annotations

import io
import json

import numpy as np
import pytest
from cli_run import one_line, run
from npm_packages import validate_gltf
from PIL import Image
from surface_meshes import cylinder, messy_scan, plane
from tamgen.render.gltf import EXTENSION, accessor_array, read_glb, view_bytes, write_glb
from tamgen.render.mesh.models import list_models

import tamgen
from tamgen.bundled import bundled_pack_path

# What the validator may say about an asset: an extension it does not know and
# objects only that extension uses (the pack's images and threshold views, the
# surface coordinates the fallback material does not sample).
ALLOWED_INFOS = {"UNSUPPORTED_EXTENSION", "UNUSED_OBJECT"}


@pytest.fixture(scope="module")
def pencil():
    return tamgen.load_pack(bundled_pack_path("pencil"))


def _issues(report: dict) -> dict:
    issues = report["issues"]
    return {"errors": issues["numErrors"], "warnings": issues["numWarnings"],
            "codes": sorted({m["code"] for m in issues["messages"]})}


def assert_valid(reports: dict) -> None:
    for path, report in reports.items():
        got = _issues(report)
        assert got["errors"] == 0 and got["warnings"] == 0, (path, report["issues"]["messages"])
        assert set(got["codes"]) <= ALLOWED_INFOS, (path, got)


def test_every_bundled_model_validates(pencil, tmp_path, request):
    paths = []
    for model in list_models():
        out = tmp_path / f"{model}.glb"
        write_glb(pencil, model, out)
        paths.append(out)
    reports = validate_gltf(request.config.cache, paths)
    assert_valid(reports)
    # The validator read what we meant: the mesh, its images, an extension it skipped.
    info = reports[str(paths[0])]["info"]
    assert info["extensionsUsed"] == [EXTENSION]
    assert "extensionsRequired" not in info
    assert info["drawCallCount"] >= 1 and info["totalTriangleCount"] > 1000
    assert "UNSUPPORTED_EXTENSION" in _issues(reports[str(paths[0])])["codes"]


def test_real_meshes_and_mesh_uvs_validate(pencil, tmp_path, request):
    ink = tamgen.load_pack(bundled_pack_path("ink"))
    tube = tmp_path / "tube.obj"
    cylinder(with_uv=True).export(tube)
    scan = tmp_path / "scan.ply"
    import trimesh

    trimesh.util.concatenate(messy_scan()).export(scan)
    outs = {
        "tube-mesh.glb": dict(mesh=tube, uv="mesh"),
        "tube-surface.glb": dict(mesh=tube, uv="surface", smooth_angle=0),
        "scan.glb": dict(mesh=scan, up="z", direction="0,0,1", tiles=6),
        "plane.glb": dict(mesh=plane()),
    }
    for name, kw in outs.items():
        write_glb(ink if name == "scan.glb" else pencil, kw.pop("mesh"), tmp_path / name, **kw)
    assert_valid(validate_gltf(request.config.cache, [tmp_path / n for n in outs]))


def test_asset_holds_what_the_previewer_draws(pencil, tmp_path):
    from tamgen.render.mesh.meshes import orient, resolve_mesh
    from tamgen.render.mesh.normals import shading_mesh
    from tamgen.render.surface.draw import surface_vertices
    from tamgen.render.surface.mapping import default_tiles, surface_map

    from tamgen.export.packed_rgb import pack_level
    from tamgen.threshold import cached_threshold

    out = tmp_path / "spring.glb"
    write_glb(pencil, "spring", out)
    doc, binary = read_glb(out.read_bytes())
    ext = doc["extensions"][EXTENSION]
    assert doc["extensionsUsed"] == [EXTENSION] and "extensionsRequired" not in doc
    # The mesh: the previewer's vertices, layers and groups.
    mesh = orient(resolve_mesh("spring"), "y")
    smap = surface_map(mesh)
    shaded = shading_mesh(smap.mesh)
    verts = surface_vertices(smap, shaded.normals[shaded.faces.reshape(-1)])
    prims = doc["meshes"][0]["primitives"]
    assert [doc["materials"][p["material"]]["extensions"][EXTENSION]["surface_layers"]
            for p in prims] == [g[0] for g in verts.groups]
    attrs = prims[0]["attributes"]
    # Corner by corner (the soft weights may keep a few more vertices apart).
    index = np.concatenate([accessor_array(doc, binary, p["indices"]) for p in prims])
    assert len(index) == len(verts.index)

    def corners(name: str) -> np.ndarray:
        return accessor_array(doc, binary, attrs[name])[index]

    def previewer(name: str) -> np.ndarray:
        return verts.columns[name][verts.index]

    assert np.array_equal(corners("POSITION"), previewer("in_position"))
    assert np.allclose(corners("NORMAL"), previewer("in_normal"), atol=1e-6)
    assert np.array_equal(corners("_TAMGEN_DISTANCE"), previewer("in_distance"))
    tiles = default_tiles(pencil.sizes[0])
    assert ext["options"]["tiles"] == pytest.approx(tiles)
    # The frame those default tiles are for, which a viewer scales them from.
    assert ext["options"]["tiles_frame"] == [1024, 768]
    assert ext["options"]["direction"] == "curvature" and ext["options"]["up"] == "y"
    a = np.radians(ext["options"]["hatch_angle"])
    rot = 0.5 * tiles * np.array([[np.cos(a), np.sin(a)], [-np.sin(a), np.cos(a)]])
    for k, name in enumerate(ext["surface"]["layers"]):
        want = previewer(f"in_uv{k}") @ rot.T * [1.0, -1.0]   # glTF: v down the image
        assert np.allclose(corners(name), want, atol=1e-5)
    weights = accessor_array(doc, binary, attrs["_TAMGEN_WEIGHTS"])
    assert np.allclose(weights.sum(axis=1), 1.0, atol=1e-5) and weights.min() >= 0.0
    # The pack: every level of every image bit for bit, the threshold map, the tones.
    rec = ext["pack"]
    for k, levels in enumerate(rec["images"]):
        assert len(levels) == pencil.n_levels
        for m, image in enumerate(levels):
            png = view_bytes(doc, binary, doc["images"][image]["bufferView"])
            assert np.array_equal(np.asarray(Image.open(io.BytesIO(png))), pack_level(pencil, k, m))
    tmap = cached_threshold(pencil)
    assert len(rec["thresholds"]) == pencil.n_levels
    for m, intervals in enumerate(rec["thresholds"]):
        assert len(intervals) == pencil.n_tones
        for k, iv in enumerate(intervals):
            png = view_bytes(doc, binary, doc["images"][iv["index"]]["bufferView"])
            ids = np.asarray(Image.open(io.BytesIO(png))).astype(np.int64)
            index = ids[..., 0] * 256 + ids[..., 1]
            start = np.frombuffer(view_bytes(doc, binary, iv["start"]), "<u2")
            end = np.frombuffer(view_bytes(doc, binary, iv["end"]), "<u2")
            # Every texel's span, bit for bit: what the previewer samples.
            assert np.array_equal(start[index], tmap.spans[m][k, ..., 0])
            assert np.array_equal(end[index], tmap.spans[m][k, ..., 1])
    assert len(rec["measured"]) == pencil.n_tones and rec["tone_map"] == sorted(rec["tone_map"])


def test_same_input_same_bytes(pencil, tmp_path):
    write_glb(pencil, "goblet", tmp_path / "a.glb")
    write_glb(pencil, "goblet", tmp_path / "b.glb")
    assert (tmp_path / "a.glb").read_bytes() == (tmp_path / "b.glb").read_bytes()


def test_goblet_size(pencil, tmp_path):
    out = tmp_path / "goblet.glb"
    write_glb(pencil, "goblet", out)
    assert out.stat().st_size <= 3_000_000


def test_command_line(tmp_path, capsys):
    out = tmp_path / "goblet.glb"
    code, _, err = run(["export", "pencil", "--format", "gltf", "--mesh", "goblet",
                             "-o", out, "--direction", "0,1,0", "--tiles", "3",
                             "--smooth-angle", "40"], capsys)
    assert code == 0, err
    assert "exported pencil on goblet as gltf" in err
    doc, _ = read_glb(out.read_bytes())
    opts = doc["extensions"][EXTENSION]["options"]
    assert opts["direction"] == [0.0, 1.0, 0.0] and opts["tiles"] == 3.0
    assert "tiles_frame" not in opts  # given tiles are kept at any canvas
    assert opts["smooth_angle"] == 40.0
    # An existing output is refused, and --force replaces only tamgen's own.
    before = out.read_bytes()
    code, _, err = run(["export", "pencil", "-f", "gltf", "-o", out], capsys)
    assert code == 1 and "already exists" in one_line(err)
    assert out.read_bytes() == before
    code, _, err = run(["export", "pencil", "-f", "gltf", "-o", out, "--force", "-q"], capsys)
    assert code == 0, err
    foreign = tmp_path / "theirs.glb"
    foreign.write_bytes(b"glTF" + bytes(16))
    code, _, err = run(["export", "pencil", "-f", "gltf", "-o", foreign, "--force"], capsys)
    assert code == 1 and "not written by tamgen" in one_line(err)
    assert foreign.read_bytes() == b"glTF" + bytes(16)


def test_bad_input_is_one_line(tmp_path, capsys):
    empty = tmp_path / "empty.obj"
    empty.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    line = tmp_path / "line.obj"
    line.write_text("v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nf 1 2 3\nf 2 3 4\n")
    cases = [
        (["--mesh", empty], 1),
        (["--mesh", line], 1),                  # faces, but none with area
        (["--mesh", tmp_path / "missing.obj"], 2),  # not there: a usage mistake
        (["--uv", "mesh"], 1),                  # the goblet has no UVs
        (["--uv", "screen"], 2),
        (["--also", "ink"], 2),
        (["--direction", "0,0,0"], 2),
        (["--smooth-angle", "500"], 2),
    ]
    for extra, want in cases:
        out = tmp_path / "x.glb"
        code, _, err = run(["export", "pencil", "-f", "gltf", "-o", out, *extra], capsys)
        assert code == want, (extra, err)
        one_line(err)
        assert "Traceback" not in err
        assert not out.exists(), extra
    # Options of a mesh export are refused by the formats that take no mesh.
    code, _, err = run(["export", "pencil", "-f", "packed-rgb", "-o", tmp_path / "p",
                        "--tiles", "3"], capsys)
    assert code == 2 and "--tiles" in err


def test_flat_mesh_is_exported_without_a_note(tmp_path, capsys):
    """A plane's curvature says nothing, but it is a surface: its field is the model's
    axes (one smooth field, issue 23), not the 'cannot be estimated' fallback."""
    flat = tmp_path / "plane.obj"
    plane().export(flat)
    out = tmp_path / "plane.glb"
    code, _, err = run(["export", "pencil", "-f", "gltf", "--mesh", flat, "-o", out], capsys)
    assert code == 0, err
    assert "cannot be estimated" not in err
    doc, _ = read_glb(out.read_bytes())
    assert doc["extensions"][EXTENSION]["surface"]["estimated"] is True
    json.dumps(doc)  # plain JSON all through
