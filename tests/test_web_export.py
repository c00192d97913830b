"""``tamgen export --format web`` without a browser: files, size, determinism, bad input,
and the GLSL ES translation of shaders/ (compiled for real in test_web_browser.py)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh
from tamgen.render.web import export as web
from tamgen.render.web import glsl_es, read_web
from tamgen.shaders import preprocess, shader_source

import tamgen
from tamgen.cli import main
from tamgen.export.packed_rgb import pack_level

MB = 1 << 20


def run(argv: list[str], capsys) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    captured = capsys.readouterr()
    return exc.value.code, captured.out, captured.err


def one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("tamgen: error: ") and "Traceback" not in err
    return lines[0]


# ----------------------------------------------------------------- translator


def test_every_shader_program_translates():
    names = glsl_es.program_names()
    assert {"sketch", "toon", "lines", "lambert"} <= set(names)
    for name in names:
        for stage in glsl_es.STAGES:
            text = glsl_es.es_source(name, stage)
            lines = text.split("\n")
            assert lines[0] == "#version 300 es"
            directives = [ln.strip() for ln in lines if ln.strip().startswith("#")]
            assert not any(d.startswith(("#version 330", "#include")) for d in directives)
            assert "noperspective" not in text
            assert "precision highp float;" in text
            # Defines sit between the version and everything else, as the previewer's.
            body_start = lines.index("precision highp float;")
            assert all(line.startswith("#define") for line in lines[1:body_start])


def test_translation_is_of_the_previewers_own_source():
    # The ES text is the preprocessed 3.30 text with only the version, precision and
    # noperspective lines changed: every other line of the source survives verbatim.
    for name in glsl_es.program_names():
        for stage in glsl_es.STAGES:
            desktop = preprocess(shader_source(f"{name}.{stage}"), glsl_es.ES_DEFINES)
            es = glsl_es.es_source(name, stage)
            kept = [line for line in desktop.split("\n")[1:] if "noperspective" not in line]
            es_lines = es.split("\n")
            for line in kept:
                assert line in es_lines, (name, stage, line)


def test_noperspective_is_emulated_by_dividing_by_w():
    vert = ("#version 330\nnoperspective out vec2 v_px;\n"
            "void main() {\n    v_px = vec2(1.0);\n    gl_Position = vec4(0.0);\n}\n")
    frag = ("#version 330\nnoperspective in vec2 v_px;\nout vec4 c;\n"
            "void main() {\n    c = vec4(v_px, 0.0, 1.0);\n}\n")
    v = glsl_es.to_es(vert, "vert")
    f = glsl_es.to_es(frag, "frag")
    assert "out vec2 v_px_np; out float v_px_npw; vec2 v_px;" in v
    assert "v_px_np = v_px * gl_Position.w;" in v and "void tam_es_main()" in v
    assert "in vec2 v_px_np; in float v_px_npw; vec2 v_px;" in f
    assert f.index("v_px = v_px_np / v_px_npw;") < f.rindex("tam_es_main();")
    with pytest.raises(glsl_es.TranslationError):
        glsl_es.to_es("void main() {}", "vert")  # no version line


def test_flags_are_found_in_the_sources():
    flags = glsl_es.flag_defines("sketch")
    assert flags["MESH_UV"] == [0, 1] and flags["PER_PIXEL"] == [0, 1]
    assert "TAM_TONES" not in flags and "TAM_TEXTURES" not in flags  # numbers, not switches
    assert "MSAA" not in glsl_es.flag_defines("lines")  # forced off for WebGL2


def test_insert_defines_goes_after_the_version():
    text = glsl_es.insert_defines("#version 300 es\nfoo", {"A": 1, "B": 2})
    assert text == "#version 300 es\n#define A 1\n#define B 2\nfoo"


# ----------------------------------------------------------------- the export


@pytest.fixture(scope="module")
def default_export(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("web") / "pencil-web"
    web.export_web("pencil", out, web.web_content())
    return out


def test_default_export_holds_the_page_and_stays_under_2_mb(default_export):
    names = {str(p.relative_to(default_export)) for p in default_export.rglob("*")
             if p.is_file()}
    assert {"index.html", "viewer.js", "tamgen-data.js", "tamgen-shaders.js",
            "tam-material.js", "three-example.html", "three/three.module.min.js",
            "three/LICENSE", "manifest.json"} <= names
    size = web.page_size(default_export)
    assert size["page"] <= 2 * MB and size["total"] <= 2 * MB, size
    manifest = json.loads((default_export / "manifest.json").read_text())
    assert manifest["export"] == "web"
    assert [p["name"] for p in manifest["packs"]] == ["pencil"]  # more with --also
    assert [m["name"] for m in manifest["meshes"]] == ["goblet"]
    # No network: nothing the page loads points off the folder.
    for name in ("index.html", "viewer.js", "three-example.html"):
        text = (default_export / name).read_text()
        assert "http://" not in text and "https://" not in text, name


def test_page_holds_the_pack_level_by_level(default_export):
    pack = tamgen.load_pack(tamgen.bundled.bundled_pack_path("pencil"))
    images = read_web(default_export)
    assert len(images) == pack.n_tones
    for t in range(pack.n_tones):
        assert len(images[t]) == pack.n_levels
        for m in range(pack.n_levels):
            assert np.array_equal(images[t][m], pack.images[t][m]), (t, m)


def test_also_adds_packs_to_switch_to(tmp_path, capsys):
    code, _, err = run(["export", "pencil", "--format", "web", "--also", "ink", "-q",
                        "-o", str(tmp_path / "w")], capsys)
    assert code == 0, err
    ink = tamgen.load_pack(tamgen.bundled.bundled_pack_path("ink"))
    assert np.array_equal(read_web(tmp_path / "w", pack=1)[5][2], ink.images[5][2])
    manifest = json.loads((tmp_path / "w" / "manifest.json").read_text())
    assert [p["name"] for p in manifest["packs"]] == ["pencil", "ink"]


def test_packs_carry_the_previewers_threshold_map_and_tone_map():
    import base64
    import io

    from PIL import Image

    from tamgen.threshold import cached_threshold
    from tamgen.tone_map import measured_tones

    pack = tamgen.load_pack(tamgen.bundled.bundled_pack_path("pencil"))
    rec = web.pack_record(pack)
    assert rec["measured"] == pytest.approx(list(measured_tones(pack)))
    tmap = cached_threshold(pack)
    assert len(rec["thresholds"]) == pack.n_levels
    for m in (0, 2):
        for k in range(pack.n_tones):
            entry = rec["thresholds"][m][k]
            with Image.open(io.BytesIO(base64.b64decode(entry["index"]))) as im:
                rgb = np.asarray(im.convert("RGB"), dtype=np.int64)
            index = rgb[..., 0] * 256 + rgb[..., 1]
            start = np.frombuffer(base64.b64decode(entry["start"]), "<u2")
            end = np.frombuffer(base64.b64decode(entry["end"]), "<u2")
            # What render/textures.upload_thresholds uploads, span for span.
            assert np.array_equal(start[index], tmap.spans[m][k, ..., 0]), (m, k)
            assert np.array_equal(end[index], tmap.spans[m][k, ..., 1]), (m, k)


def test_a_pack_that_does_not_nest_has_no_threshold_map():
    rng = np.random.default_rng(1)
    images = [[rng.integers(0, 256, (s, s), dtype=np.uint8) for s in (32, 16, 8)]
              for _ in range(3)]
    rec = web.pack_record(tamgen.Pack(images=images))
    assert rec["thresholds"] is None and len(rec["images"]) == 1


def test_page_shaders_are_the_translated_ones(default_export):
    text = (default_export / "tamgen-shaders.js").read_text()
    shaders = json.loads(text[text.index("=") + 1:].strip().rstrip(";"))
    for key, source in shaders.items():
        name, stage = key.split(".")
        assert source == glsl_es.es_source(name, stage)
    material = (default_export / "tam-material.js").read_text()
    assert json.dumps(glsl_es.es_source("sketch", "frag", version=False))[1:40] in material


def test_mesh_arrays_round_trip(tmp_path):
    from tamgen.render.mesh.normals import shading_mesh

    mesh = web.prepare_mesh("cross")
    rec = web.mesh_record(mesh)
    mesh = shading_mesh(mesh)  # the triangles the previewer draws
    import base64

    pos = np.frombuffer(base64.b64decode(rec["position"]), "<f4").reshape(-1, 3)
    idx = np.frombuffer(base64.b64decode(rec["index"]),
                        "<u2" if rec["index_type"] == "u16" else "<u4").reshape(-1, 3)
    assert np.array_equal(pos, mesh.positions) and np.array_equal(idx, mesh.faces)
    assert rec["triangles"] == mesh.n_faces


def test_export_is_byte_identical(tmp_path, capsys):
    for name in ("a", "b"):
        code, _out, err = run(["export", "ink", "--format", "web", "-q",
                              "-o", str(tmp_path / name)], capsys)
        assert code == 0, err
    files = sorted(p.relative_to(tmp_path / "a") for p in (tmp_path / "a").rglob("*"))
    for rel in files:
        if (tmp_path / "a" / rel).is_file():
            assert (tmp_path / "a" / rel).read_bytes() == (tmp_path / "b" / rel).read_bytes()


def test_mesh_option_uses_the_users_mesh(tmp_path, capsys):
    path = tmp_path / "box.obj"
    trimesh.creation.box().export(path)
    code, _out, err = run(["export", "pencil", "--format", "web", "--mesh", str(path),
                          "-o", str(tmp_path / "w")], capsys)
    assert code == 0, err
    assert "exported pencil" in err  # the summary goes to stderr, like every "wrote X"
    manifest = json.loads((tmp_path / "w" / "manifest.json").read_text())
    # The box's creases split its corners, as the previewer draws it (flat faces).
    assert manifest["meshes"] == [{"name": "box.obj", "vertices": 24, "triangles": 12}]
    assert [p["name"] for p in manifest["packs"]] == ["pencil"]


def test_a_file_that_is_not_a_mesh_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "notes.obj"
    bad.write_text("this is not a mesh\n")
    out = tmp_path / "w"
    before = sorted(p.name for p in tmp_path.iterdir())
    code, _stdout, err = run(["export", "pencil", "--format", "web", "--mesh", str(bad),
                             "-o", str(out)], capsys)
    assert code == 1
    assert "notes.obj" in one_error_line(err)
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == before


def test_a_pack_that_fails_to_load_writes_nothing(tmp_path, capsys):
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "manifest.json").write_text("{ not json")
    out = tmp_path / "w"
    for argv in (["export", str(broken), "--format", "web", "-o", str(out)],
                 ["export", "pencil", "--format", "web", "--also", str(broken), "-o", str(out)]):
        code, _stdout, err = run(argv, capsys)
        assert code == 1
        assert "broken" in one_error_line(err)
        assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["broken"]


def test_web_options_need_the_web_format(tmp_path, capsys):
    code, _, err = run(["export", "pencil", "--format", "dds", "--mesh", "goblet",
                        "-o", str(tmp_path / "d")], capsys)
    assert code == 2 and "--mesh only applies to --format web" in err
    assert not (tmp_path / "d").exists()


def test_level_images_are_packed_rgb(default_export):
    # Praun's layout: the page's image k at level m is exactly packed-rgb's.
    import base64
    import io

    from PIL import Image

    text = (default_export / "tamgen-data.js").read_text()
    data = json.loads(text[text.index("=") + 1:].strip().rstrip(";"))
    pack = tamgen.load_pack(tamgen.bundled.bundled_pack_path("pencil"))
    img = np.asarray(Image.open(io.BytesIO(base64.b64decode(data["packs"][0]["images"][1][3]))))
    assert np.array_equal(img, pack_level(pack, 1, 3))
