"""Every export that claims to hold a pack gives it back whole, a ``--stroke`` pack included
(issue 25, 4).

The zip export of a pack drawn with a stroke image used to leave out
``stroke.png``: unzipped, the pack could not be baked, drawn as SVG or pass
``inspect``.  Here a ``--stroke`` pack goes through every image format, and the
zip (the one export that is the pack itself) is unzipped as any user would and
used as the original is.
"""

from __future__ import annotations

import zipfile

import numpy as np
import pytest
from cli_run import run
from conftest import SMALL
from PIL import Image

import tamgen
from tamgen.export import IMAGE_FORMATS, read_array, read_dds, read_packed_rgb, read_zip


def _read_web(path):
    from tamgen.render.web import read_web

    return read_web(path)


READERS = {"packed-rgb": read_packed_rgb, "array": read_array, "dds": read_dds,
           "zip": lambda path: read_zip(path).images, "web": _read_web}


@pytest.fixture(scope="module")
def stroke_pack_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("stroke-pack")
    pen = root / "pen.png"
    stroke = np.full((14, 90), 255, np.uint8)
    stroke[4:10, 3:87] = 25
    stroke[6:8, 40:50] = 120  # not a plain bar: the bytes must survive, not only the shape
    Image.fromarray(stroke).save(pen)
    pack = tamgen.generate("ink", seed=9, overrides={**SMALL, "style": "image",
                                                      "stroke_image": str(pen)})
    return tamgen.write_pack(pack, root / "pack")


@pytest.mark.parametrize("fmt", sorted({*IMAGE_FORMATS, "web"}))
def test_every_image_export_of_a_stroke_pack_holds_its_images(stroke_pack_dir, tmp_path, capsys,
                                                              fmt):
    out = tmp_path / ("out.zip" if fmt == "zip" else "out")
    code, _, err = run(["export", stroke_pack_dir, "-f", fmt, "-o", out, "-q"], capsys)
    assert code == 0, err
    original = tamgen.load_pack(stroke_pack_dir).images
    back = READERS[fmt](out)
    assert len(back) == len(original)
    for t, levels in enumerate(original):
        for m, img in enumerate(levels):
            assert np.array_equal(back[t][m], img), (fmt, t, m)


def test_an_unzipped_stroke_pack_is_the_pack(stroke_pack_dir, tmp_path, capsys):
    archive = tmp_path / "shared.zip"
    assert run(["export", stroke_pack_dir, "-f", "zip", "-o", archive, "-q"], capsys)[0] == 0
    with zipfile.ZipFile(archive) as zf:
        zf.extractall(tmp_path / "unzipped")
    (folder,) = (tmp_path / "unzipped").iterdir()
    source, copy = tamgen.load_pack(stroke_pack_dir), tamgen.load_pack(folder)
    assert (folder / "stroke.png").read_bytes() == (stroke_pack_dir / "stroke.png").read_bytes()
    assert copy.attachments == source.attachments
    assert copy.strokes == source.strokes
    assert {k: v for k, v in copy.manifest.items()} == source.manifest
    # Used as a user would use the original: inspect, bake, SVG.
    code, out, err = run(["inspect", folder], capsys)
    assert code == 0, out + err
    for pack in (source, copy):
        assert pack.attachments["stroke.png"]
    baked = tamgen.bake(copy)
    for t in range(source.n_tones):
        for m in range(source.n_levels):
            assert np.array_equal(baked.images[t][m], source.images[t][m])
    code, _, err = run(["export", folder, "-f", "svg", "-o", tmp_path / "svg", "-q"], capsys)
    assert code == 0, err
    code, _, err = run(["bake", folder, "--size", "128", "-o", tmp_path / "big", "-q"], capsys)
    assert code == 0, err
    assert (tmp_path / "big" / "stroke.png").read_bytes() == (folder / "stroke.png").read_bytes()
