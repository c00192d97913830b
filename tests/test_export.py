"""Every export format round-trips level by level; DDS is checked against Pillow and the spec."""

from __future__ import annotations

import json
import struct
import zipfile
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import tamgen
from tamgen.errors import TamgenError
from tamgen.export import (
    IMAGE_FORMATS,
    decode_dds,
    encode_dds,
    export_pack,
    read_array,
    read_dds,
    read_dds_file,
    read_manifest,
    read_packed_rgb,
    read_zip,
)
from tamgen.export import array as array_format
from tamgen.export.dds import full_chain
from tamgen.ownership import RECORD_NAME

SIZES = (64, 32, 16, 8)


def synthetic_pack(n_tones: int, sizes: tuple[int, ...] = SIZES, seed: int = 0) -> tamgen.Pack:
    """A nested TAM: tone t holds the strokes of every lighter tone plus its own.

    Each level is drawn at its own size with 1-px strokes (as the generator
    does), so the levels are not a box-filtered chain of each other.
    """
    rng = np.random.default_rng(seed)
    per_tone = 5
    strokes = rng.random((n_tones * per_tone, 4))
    images = []
    for t in range(n_tones):
        levels = []
        for s in sizes:
            img = np.full((s, s), 255, dtype=np.uint8)
            for pos, orient, start, ink in strokes[:per_tone * (t + 1)]:
                i, j = int(pos * s), int(start * s)
                value = int(ink * 160)
                if orient < 0.5:
                    img[i, j:] = np.minimum(img[i, j:], value)
                else:
                    img[j:, i] = np.minimum(img[j:, i], value)
            levels.append(img)
        images.append(levels)
    return tamgen.Pack(images=images, manifest={"seed": seed, "targets": [
        round((t + 1) / (n_tones + 1), 4) for t in range(n_tones)]})


@pytest.fixture
def pack_dir(tmp_path: Path) -> Path:
    return tamgen.write_pack(synthetic_pack(6), tmp_path / "pack6")


def assert_same_images(got: list[list[np.ndarray]], pack: tamgen.Pack) -> None:
    assert len(got) == pack.n_tones
    for t in range(pack.n_tones):
        assert len(got[t]) == pack.n_levels, f"tone {t}"
        for m in range(pack.n_levels):
            assert got[t][m].dtype == np.uint8
            assert got[t][m].shape == (pack.sizes[m], pack.sizes[m]), f"tone {t} level {m}"
            assert np.array_equal(got[t][m], pack.images[t][m]), f"tone {t} level {m} differs"


# Every format that holds the pack's images bit for bit: the core's, and the web page's.
ROUND_TRIP_FORMATS = (*IMAGE_FORMATS, "web")


def read_web(path):
    from tamgen.render.web import read_web

    return read_web(path)


def export(pack, out, fmt):
    """``fmt`` written as the command line writes it (the web page by the previewer's side)."""
    if fmt == "web":
        from tamgen.render.web import export_web

        return export_web(pack, out)
    return export_pack(pack, out, fmt)


READERS = {
    "packed-rgb": read_packed_rgb,
    "array": read_array,
    "dds": read_dds,
    "zip": lambda path: read_zip(path).images,
    "web": lambda path: read_web(path),
}


def out_path(tmp_path: Path, fmt: str, tag: str = "out") -> Path:
    return tmp_path / (f"{tag}-{fmt}.zip" if fmt == "zip" else f"{tag}-{fmt}")


@pytest.mark.parametrize("n_tones", [1, 2, 4, 6, 7])
@pytest.mark.parametrize("fmt", ROUND_TRIP_FORMATS)
def test_every_format_round_trips_level_by_level(tmp_path, fmt, n_tones):
    pack_path = tamgen.write_pack(synthetic_pack(n_tones, seed=n_tones), tmp_path / "pack")
    pack = tamgen.load_pack(pack_path)
    out = export(pack_path, out_path(tmp_path, fmt), fmt)
    assert out.exists()
    assert_same_images(READERS[fmt](out), pack)


def test_the_test_pack_has_distinct_real_levels():
    # Guard for the round trips: a chain equal to its own box filter would hide a
    # format that regenerates mips instead of storing the pack's.
    pack = synthetic_pack(6)
    for t in range(pack.n_tones):
        assert not np.array_equal(full_chain(pack.images[t][:1])[1], pack.images[t][1])
    # ... and the tones differ, so a format that swaps tones or channels fails.
    assert len({lv[0].tobytes() for lv in pack.images}) == pack.n_tones


@pytest.mark.parametrize("fmt", ROUND_TRIP_FORMATS)
def test_exports_are_byte_identical_for_the_same_pack(tmp_path, pack_dir, fmt):
    a = export(pack_dir, out_path(tmp_path, fmt, "a"), fmt)
    b = export(pack_dir, out_path(tmp_path, fmt, "b"), fmt)
    if fmt == "zip":
        assert a.read_bytes() == b.read_bytes()
        return
    names = sorted(str(p.relative_to(a)) for p in a.rglob("*") if p.is_file())
    assert names == sorted(str(p.relative_to(b)) for p in b.rglob("*") if p.is_file())
    for name in names:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


@pytest.mark.parametrize("fmt", ["packed-rgb", "array", "dds"])
def test_manifest_describes_the_export(tmp_path, pack_dir, fmt):
    pack = tamgen.load_pack(pack_dir)
    out = export_pack(pack_dir, out_path(tmp_path, fmt), fmt)
    manifest = read_manifest(out)
    assert manifest["export"] == fmt
    assert manifest["tones"] == 6
    assert manifest["levels"] == 4
    assert manifest["sizes"] == [64, 32, 16, 8]
    assert manifest["colour_space"] == "linear"
    assert "not sRGB" in manifest["colour_space_note"]
    assert manifest["targets"] == pack.manifest["targets"]
    glsl = (resources.files("tamgen.shaders") / "tam_sampling.glsl").read_text()
    tone_map = (resources.files("tamgen.shaders") / "tone_map.glsl").read_text()
    # The reference, with its tone-map include written out: self-contained.
    reference = (out / manifest["glsl_reference"]).read_text()
    assert "#include" not in reference and tone_map.strip() in reference
    for part in glsl.split('#include "tone_map.glsl"'):
        assert part.strip() in reference
    assert "#define TAM_TONES 6" in (out / manifest["glsl"]).read_text()
    # Every file the manifest names exists, and nothing else was written.
    named = {"manifest.json", manifest["glsl"], manifest["glsl_reference"], manifest["hlsl"]}
    if fmt == "packed-rgb":
        named |= {f for image in manifest["images"] for f in image["files"]}
    else:
        named |= {f["file"] for f in manifest["files"]}
    assert named | {RECORD_NAME} == {p.name for p in out.iterdir()}  # + what --force checks


def test_packed_rgb_layout_follows_praun(tmp_path):
    pack = synthetic_pack(4)
    out = export_pack(pack, tmp_path / "rgb", "packed-rgb")
    manifest = read_manifest(out)
    assert len(manifest["images"]) == 2  # ceil(4 / 3)
    assert manifest["channels"][3] == {"tone": 3, "image": 1, "channel": "r"}
    assert manifest["images"][1]["channels"] == {"r": 3, "g": None, "b": None}
    assert manifest["unused_channels"] == [{"image": 1, "channel": "g", "fill": 255},
                                           {"image": 1, "channel": "b", "fill": 255}]
    for m, size in enumerate(SIZES):
        with Image.open(out / f"tam_rgb0_mip{m}.png") as im:
            assert im.mode == "RGB" and im.size == (size, size)
            rgb = np.asarray(im)
        assert np.array_equal(rgb[:, :, 1], pack.images[1][m])  # tone 1 is G of image 0
        with Image.open(out / f"tam_rgb1_mip{m}.png") as im:
            rgb = np.asarray(im)
        assert np.array_equal(rgb[:, :, 0], pack.images[3][m])
        assert (rgb[:, :, 1:] == 255).all(), "unused channels must be paper white"


def test_array_is_a_horizontal_strip_in_tone_order(tmp_path):
    pack = synthetic_pack(5)
    out = export_pack(pack, tmp_path / "arr", "array")
    slices = read_manifest(out)["slices"]
    assert (slices["columns"], slices["rows"], slices["unused_cells"]) == (5, 1, 0)
    with Image.open(out / "tam_array_mip1.png") as im:
        assert im.mode == "L" and im.size == (5 * 32, 32)
        strip = np.asarray(im)
    assert np.array_equal(strip[:, 2 * 32:3 * 32], pack.images[2][1])


def test_array_wraps_into_a_grid_when_too_wide(tmp_path, monkeypatch):
    monkeypatch.setattr(array_format, "MAX_WIDTH", 128)  # two 64-px tiles per row
    pack = synthetic_pack(5)
    out = export_pack(pack, tmp_path / "grid", "array")
    slices = read_manifest(out)["slices"]
    assert (slices["columns"], slices["rows"], slices["unused_cells"]) == (2, 3, 1)
    assert slices["cells"][3] == {"slice": 3, "tone": 3, "column": 1, "row": 1}
    with Image.open(out / "tam_array_mip0.png") as im:
        grid = np.asarray(im)
    assert grid.shape == (192, 128)
    assert np.array_equal(grid[64:128, 64:128], pack.images[3][0])
    assert (grid[128:, 64:] == 255).all(), "the empty cell must be paper"
    assert_same_images(read_array(out), pack)


def _header(path: Path) -> dict[str, int]:
    """DDS header fields read straight from the spec's offsets, independent of tamgen."""
    data = path.read_bytes()
    fields = struct.unpack_from("<7I", data, 4)
    names = ("size", "flags", "height", "width", "pitch", "depth", "mipmaps")
    header = dict(zip(names, fields, strict=True))
    pf = struct.unpack_from("<8I", data, 76)
    header.update(pf_size=pf[0], pf_flags=pf[1], fourcc=pf[2], bits=pf[3], rmask=pf[4],
                  gmask=pf[5], bmask=pf[6], amask=pf[7])
    header["caps"], header["caps2"] = struct.unpack_from("<2I", data, 108)
    header["magic"] = data[:4]
    header["length"] = len(data)
    return header


def test_dds_opens_in_pillow_and_every_level_parses_back(tmp_path, pack_dir):
    pack = tamgen.load_pack(pack_dir)
    out = export_pack(pack_dir, tmp_path / "dds", "dds")
    manifest = read_manifest(out)
    assert manifest["real_levels"] == 4
    assert manifest["mip_levels_in_file"] == 7  # 64 -> 1 px
    assert [p["size"] for p in manifest["padded_levels"]] == [4, 2, 1]
    assert manifest["mip_chain"]["levels"] == 7 and manifest["mip_chain"]["real_levels"] == 4
    for t in range(pack.n_tones):
        path = out / f"tone{t}.dds"
        with Image.open(path) as im:  # the independent reader
            assert im.format == "DDS" and im.mode == "L" and im.size == (64, 64)
            assert np.array_equal(np.asarray(im), pack.images[t][0])
        levels = read_dds_file(path)
        assert len(levels) == 7
        for m in range(4):
            assert np.array_equal(levels[m], pack.images[t][m]), f"tone {t} level {m}"
        # Padding: the 2x2 box average of the level above, keeping the mean tone.
        for m in range(4, 7):
            above = levels[m - 1].astype(np.float64)
            expect = above.reshape(above.shape[0] // 2, 2, -1, 2).mean(axis=(1, 3))
            assert levels[m].shape == (64 >> m, 64 >> m)
            assert np.abs(levels[m] - expect).max() <= 0.5
        assert abs(float(levels[6][0, 0]) - pack.images[t][3].mean()) <= 2.0


def test_dds_header_follows_the_spec(tmp_path, pack_dir):
    out = export_pack(pack_dir, tmp_path / "dds", "dds")
    h = _header(out / "tone2.dds")
    assert h["magic"] == b"DDS " and h["size"] == 124 and h["pf_size"] == 32
    # DDSD_CAPS | HEIGHT | WIDTH | PITCH | PIXELFORMAT | MIPMAPCOUNT
    assert h["flags"] == 0x1 | 0x2 | 0x4 | 0x8 | 0x1000 | 0x20000
    assert (h["width"], h["height"], h["pitch"], h["mipmaps"]) == (64, 64, 64, 7)
    # DDPF_LUMINANCE, 8 bits, R mask 0xFF: L8 as Godot, Unity and Pillow read it.
    assert (h["pf_flags"], h["fourcc"], h["bits"], h["rmask"]) == (0x20000, 0, 8, 0xFF)
    assert (h["gmask"], h["bmask"], h["amask"]) == (0, 0, 0)
    assert h["caps"] == 0x1000 | 0x8 | 0x400000  # TEXTURE | COMPLEX | MIPMAP
    assert h["caps2"] == 0
    assert h["length"] == 128 + sum((64 >> m) ** 2 for m in range(7))


def test_dds_short_chain_is_legal_and_round_trips():
    levels = synthetic_pack(1).images[0]
    data = encode_dds(levels)
    back = decode_dds(data)
    assert len(back) == 4
    assert all(np.array_equal(a, b) for a, b in zip(back, levels, strict=True))
    single = decode_dds(encode_dds(levels[:1]))
    assert len(single) == 1 and np.array_equal(single[0], levels[0])


def test_dds_reader_refuses_what_it_cannot_read(tmp_path):
    data = encode_dds(synthetic_pack(1).images[0])
    with pytest.raises(TamgenError, match="truncated"):
        decode_dds(data[:-10])
    with pytest.raises(TamgenError, match="not a DDS"):
        decode_dds(b"PNG " + data[4:])
    rgb = tmp_path / "rgb.dds"
    Image.new("RGB", (8, 8), (1, 2, 3)).save(rgb)  # Pillow's own uncompressed RGB DDS
    with pytest.raises(TamgenError, match="pixel format"):
        read_dds_file(rgb)


def test_zip_is_the_pack_folder_deterministically(tmp_path, pack_dir):
    pack = tamgen.load_pack(pack_dir)
    out = export_pack(pack_dir, tmp_path / "share.zip", "zip")
    with zipfile.ZipFile(out) as zf:
        infos = zf.infolist()
        names = [i.filename for i in infos]
        assert names[0] == "pack6/"
        assert names[1:] == sorted(names[1:])
        assert all(i.date_time == (1980, 1, 1, 0, 0, 0) for i in infos)
        assert "pack6/tam_sampling.glsl" in names
        manifest = json.loads(zf.read("pack6/manifest.json"))
        assert manifest["format"] == "tamgen-pack" and manifest["tones"] == 6
        zf.extractall(tmp_path / "unzipped")
    # The plain route a user takes: unzip, then load the folder.
    unzipped = tamgen.load_pack(tmp_path / "unzipped" / "pack6")
    assert_same_images(unzipped.images, pack)
    assert unzipped.manifest["targets"] == pack.manifest["targets"]


def test_export_takes_a_pack_object_and_leaves_its_arrays_alone(tmp_path):
    pack = synthetic_pack(3)
    before = [[img.copy() for img in lv] for lv in pack.images]
    for fmt in ROUND_TRIP_FORMATS:
        export(pack, out_path(tmp_path, fmt), fmt)
    for t in range(3):
        for m in range(4):
            assert np.array_equal(pack.images[t][m], before[t][m])


def test_export_takes_a_bundled_pack_name(tmp_path, monkeypatch, pack_dir):
    import tamgen.bundled

    monkeypatch.setattr(tamgen.bundled, "bundled_pack_path", lambda name: pack_dir)
    monkeypatch.chdir(tmp_path)  # no folder named "pencil" here
    out = export_pack("pencil", tmp_path / "pencil-dds", "dds")
    assert_same_images(read_dds(out), tamgen.load_pack(pack_dir))


def test_export_api_errors_are_tamgen_errors(tmp_path, pack_dir):
    with pytest.raises(TamgenError, match="unknown export format"):
        export_pack(pack_dir, tmp_path / "x", "ktx")
    (tmp_path / "taken").mkdir()
    with pytest.raises(tamgen.OutputExistsError):
        export_pack(pack_dir, tmp_path / "taken", "array")
    with pytest.raises(tamgen.PackError):
        export_pack(tmp_path / "missing", tmp_path / "y", "array")
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


@pytest.fixture
def gl():
    import moderngl
    from tamgen.render.gl.context import offscreen_context

    # The project's one shared context; the tests render for real.
    yield moderngl, offscreen_context()


def _render_tones(gl, snippet: str, body: str, textures, tones) -> list[float]:
    """Draw one pixel per tone with ``snippet`` + a fragment ``body``; return the values."""
    moderngl, ctx = gl
    vs = "#version 330 core\n" + snippet + """
in vec2 p;
uniform float tone_in;
out vec3 w_rgb[TAM_TONES];  // generous: only the first images are used
out vec4 w4[TAM_TONES];
out float tone;
void main() {
    tone = tone_in;
#ifdef TAM_IMAGES
    for (int k = 0; k < TAM_IMAGES; k++) { w_rgb[k] = tamWeightsRGB(tone_in, k); }
#endif
#ifdef TAM_GROUPS
    for (int k = 0; k < TAM_GROUPS; k++) { w4[k] = tamWeights4(tone_in, k); }
#endif
    gl_Position = vec4(p, 0.0, 1.0);
}
"""
    fs = "#version 330 core\n" + snippet + """
in vec3 w_rgb[TAM_TONES];
in vec4 w4[TAM_TONES];
in float tone;
out vec4 color;
""" + body
    prog = ctx.program(vertex_shader=vs, fragment_shader=fs)
    for unit, (_, tex) in enumerate(textures):
        tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        tex.use(unit)
    # A sampler array is one uniform holding every unit (moderngl names it "tam").
    names = sorted({name.split("[")[0] for name, _ in textures})
    assert len(names) == 1
    units = list(range(len(textures)))
    prog[names[0]].value = units if len(units) > 1 or "[" in textures[0][0] else units[0]
    quad = ctx.buffer(np.array([-1, -1, 1, -1, -1, 1, 1, 1], dtype="f4").tobytes())
    vao = ctx.vertex_array(prog, [(quad, "2f", "p")])
    fbo = ctx.simple_framebuffer((1, 1), components=4, dtype="f4")
    fbo.use()
    # The context is shared: set the state this draw relies on (an earlier Scene
    # frame may have left the depth test on, and this framebuffer has a depth buffer).
    ctx.enable_only(moderngl.NOTHING)
    fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
    out = []
    for tone in tones:
        prog["tone_in"].value = tone
        vao.render(moderngl.TRIANGLE_STRIP)
        out.append(float(np.frombuffer(fbo.read(components=4, dtype="f4"), dtype="f4")[0]))
    return out


# Flat tones, darker and darker, and the blend the snippets must produce.
VALUES = np.array([250, 200, 150, 100, 50, 0], dtype=np.uint8)
TONES = [0.0, 1.0, 2.25, 2.5, 3.0, 4.75, 5.0]


def _expected(n_tones: int) -> list[float]:
    out = []
    for tone in TONES:
        t = min(tone, n_tones - 1)
        lo = int(np.floor(t))
        hi = min(lo + 1, n_tones - 1)
        out.append(((1 - (t - lo)) * int(VALUES[lo]) + (t - lo) * int(VALUES[hi])) / 255)
    return out


@pytest.mark.parametrize("n_tones", [4, 6])
def test_packed_rgb_snippet_blends_floor_and_ceil(gl, tmp_path, n_tones):
    from tamgen.export.glsl import PACKED_RGB_NAME

    pack = tamgen.Pack(images=[[np.full((s, s), VALUES[t], np.uint8) for s in (4, 2, 1)]
                               for t in range(n_tones)])
    out = export_pack(pack, tmp_path / "rgb", "packed-rgb")
    assert read_manifest(out)["glsl"] == PACKED_RGB_NAME
    snippet = (out / PACKED_RGB_NAME).read_text()
    _, ctx = gl
    textures = []
    for k in range(-(-n_tones // 3)):
        with Image.open(out / f"tam_rgb{k}_mip0.png") as im:  # the exported files themselves
            textures.append((f"tam[{k}]", ctx.texture(im.size, 3, im.tobytes())))
    body = """
uniform sampler2D tam[TAM_IMAGES];
void main() {
    vec3 w[TAM_IMAGES];
    for (int k = 0; k < TAM_IMAGES; k++) { w[k] = w_rgb[k]; }
    color = vec4(tamSampleRGB(tam, w, vec2(0.5)));
}
"""
    got = _render_tones(gl, snippet, body, textures, TONES)
    # Unused paper-white channels must get no weight: tone 3 of 4 stays at its own value.
    assert got == pytest.approx(_expected(n_tones), abs=2e-3)


@pytest.mark.parametrize("fmt", ["array", "dds"])
def test_array_snippet_blends_floor_and_ceil(gl, tmp_path, fmt):
    from tamgen.export.glsl import ARRAY_NAME, DDS_NAME

    pack = tamgen.Pack(images=[[np.full((s, s), v, np.uint8) for s in (4, 2, 1)]
                               for v in VALUES])
    out = export_pack(pack, tmp_path / fmt, fmt)
    name = ARRAY_NAME if fmt == "array" else DDS_NAME
    assert read_manifest(out)["glsl"] == name
    layers = np.stack([img[0] for img in (read_array(out) if fmt == "array" else read_dds(out))])
    _, ctx = gl
    tex = ctx.texture_array((4, 4, 6), 1, layers.tobytes())
    body = """
uniform sampler2DArray tam;
void main() { color = vec4(tamSampleArray(tam, tone, vec2(0.5))); }
"""
    got = _render_tones(gl, (out / name).read_text(), body, [("tam", tex)], TONES)
    assert got == pytest.approx(_expected(6), abs=2e-3)


@pytest.mark.parametrize("n_tones", [5, 6])
def test_dds_snippet_blends_one_sampler_per_tone(gl, tmp_path, n_tones):
    from tamgen.export.glsl import DDS_NAME

    pack = tamgen.Pack(images=[[np.full((s, s), VALUES[t], np.uint8) for s in (4, 2, 1)]
                               for t in range(n_tones)])
    out = export_pack(pack, tmp_path / "dds", "dds")
    _, ctx = gl
    textures = []
    for t in range(n_tones):
        with Image.open(out / f"tone{t}.dds") as im:  # as an engine would: top level via Pillow
            textures.append((f"tam[{t}]", ctx.texture(im.size, 1, im.tobytes())))
    body = """
uniform sampler2D tam[TAM_TONES];
void main() {
    vec4 w[TAM_GROUPS];
    for (int k = 0; k < TAM_GROUPS; k++) { w[k] = w4[k]; }
    color = vec4(tamSampleTones(tam, w, vec2(0.5)));
}
"""
    got = _render_tones(gl, (out / DDS_NAME).read_text(), body, textures, TONES)
    assert got == pytest.approx(_expected(n_tones), abs=2e-3)


@pytest.mark.parametrize(("sizes", "in_file", "padded"), [
    ((16, 8, 4, 2, 1), 5, []),      # already complete: nothing added
    ((32,), 6, [16, 8, 4, 2, 1]),   # a single drawn level
])
def test_dds_pads_only_what_is_missing(tmp_path, sizes, in_file, padded):
    pack = synthetic_pack(2, sizes=sizes)
    out = export_pack(pack, tmp_path / "dds", "dds")
    manifest = read_manifest(out)
    assert manifest["mip_levels_in_file"] == in_file
    assert [p["size"] for p in manifest["padded_levels"]] == padded
    assert _header(out / "tone1.dds")["mipmaps"] == in_file
    assert_same_images(read_dds(out), pack)


@pytest.mark.parametrize("bad", ["float", "ragged", "not-halving", "empty"])
def test_a_hand_built_pack_that_cannot_export_is_refused(tmp_path, bad):
    pack = synthetic_pack(3)
    images = [list(lv) for lv in pack.images]
    if bad == "float":
        images[1][2] = images[1][2].astype(np.float64)
    elif bad == "ragged":
        images[2] = images[2][:3]
    elif bad == "not-halving":
        images[0][1] = np.full((30, 30), 255, np.uint8)
    else:
        images = []
    with pytest.raises(tamgen.PackError):
        export_pack(tamgen.Pack(images=images), tmp_path / "out", "array")
    assert not (tmp_path / "out").exists()
