"""Fuzzing every reader of input anyone may hand tamgen (issue 25, "what it must reach").

hypothesis mutates manifests, ``strokes.json``, batch specs, ``--set`` values,
meshes and images, and drives ``load_pack``, ``inspect``, ``bake``, ``export``
and ``render`` with them.  Every case must either work or end in one line
(``tamgen: error: ...``) with a non-zero exit: no traceback, no other exception
from the API than a :class:`tamgen.TamgenError`.  Every case must also

* finish within :data:`CASE_SECONDS` seconds of CPU time (this machine is shared:
  wall time would measure the neighbours; one-time compiles are warmed up first),
* raise this process's peak memory by less than :data:`CASE_MEGABYTES` MB,
* write nothing outside its own output.

The examples are derandomised (the same ones on every run); ``make test`` runs
a few per target, ``TAMGEN_FUZZ_SCALE=N`` runs N times as many.
"""

from __future__ import annotations

import copy
import io
import json
import os
import resource
import shutil
import time
from pathlib import Path

import numpy as np
import pytest
from cli_run import one_line, run
from conftest import SMALL
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image

import tamgen
from tamgen.errors import TamgenError

SCALE = int(os.environ.get("TAMGEN_FUZZ_SCALE", "1"))
CASE_SECONDS = 30.0
CASE_MEGABYTES = 1024
FUZZ = settings(max_examples=12 * SCALE, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow, HealthCheck.data_too_large])

# Any JSON value, including the ones crafted input likes: huge, negative, NaN, deep.
SCALARS = (st.none() | st.booleans() | st.integers(-2 ** 70, 2 ** 70)
           | st.sampled_from([0, 1, 6, 10 ** 9, 2 ** 62, -1, 4096, 2 ** 30])
           | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=12))
JSON = st.recursive(SCALARS, lambda inner: st.lists(inner, max_size=4)
                    | st.dictionaries(st.text(max_size=8), inner, max_size=4), max_leaves=12)


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _listing(root: Path, skip: Path) -> list[str]:
    return sorted(p.relative_to(root).as_posix() for p in root.rglob("*")
                  if skip not in p.parents and p != skip)


def _bounded_cli(argv, capsys, root: Path, out: Path) -> int:
    """Run tamgen; check the outcome, the time, the memory and that only ``out`` changed."""
    before = _listing(root, out)
    peak, start = _peak_mb(), time.process_time()
    code, stdout, err = run(argv, capsys)
    assert time.process_time() - start < CASE_SECONDS, argv
    assert _peak_mb() - peak < CASE_MEGABYTES, argv
    assert "Traceback" not in err and "Traceback" not in stdout
    if code not in (0, None):
        assert code in (1, 2), err
        if not (argv[0] == "inspect" and code == 1 and not err.strip()):
            one_line(err)  # (inspect's exit 1 without an error is its report: the pack fails)
    else:
        assert "error" not in err
    assert _listing(root, out) == before, "wrote outside its output"
    return code


@pytest.fixture(scope="module")
def sources(tmp_path_factory):
    root = tmp_path_factory.mktemp("fuzz-src")
    pen = root / "pen.png"
    stroke = np.full((12, 80), 255, np.uint8)
    stroke[3:9, 2:78] = 30
    Image.fromarray(stroke).save(pen)
    plain = tamgen.write_pack(tamgen.generate("pencil", seed=8, overrides={**SMALL,
                                                                           "size": 32}),
                              root / "plain")
    image = tamgen.write_pack(tamgen.generate("ink", seed=8, overrides={
        **SMALL, "size": 32, "style": "image", "stroke_image": str(pen)}), root / "image")
    # Compile (or load) every kernel the cases reach once, outside their time bound.
    from tamgen.cli import main

    for argv in (["render", "--size", "48x36", "--tam", plain, "-q", "-o", root / "w.png"],
                 ["render", "--size", "48x36", "--tam", plain, "-q", "-o", root / "w.svg"],
                 ["export", plain, "-f", "svg", "-q", "-o", root / "svg"],
                 ["bake", image, "--size", "64", "-q", "-o", root / "b"]):
        with pytest.raises(SystemExit):
            main([str(a) for a in argv])
    return {"plain": plain, "image": image, "pen": pen}


def _mutate(value, path: list, new):
    """``value`` with the item at ``path`` replaced by ``new`` (or deleted for ...)."""
    value = copy.deepcopy(value)
    if not path:
        return new
    target = value
    for key in path[:-1]:
        target = target[key]
    if new is Ellipsis:
        del target[path[-1]]
    else:
        target[path[-1]] = new
    return value


def _paths(value, prefix=()):
    """Every place inside a JSON value, to pick one to mutate."""
    yield list(prefix)
    if isinstance(value, dict):
        for key, item in value.items():
            yield from _paths(item, (*prefix, key))
    elif isinstance(value, list):
        for i, item in enumerate(value[:3]):
            yield from _paths(item, (*prefix, i))


def _copy(source: Path, root: Path) -> Path:
    folder = root / "case"
    if folder.exists():
        shutil.rmtree(folder)
    shutil.copytree(source, folder, ignore=shutil.ignore_patterns(".tamgen-written.json"))
    return folder


COMMANDS = {
    "inspect": lambda pack, out: ["inspect", pack],
    "export": lambda pack, out: ["export", pack, "-f", "packed-rgb", "-q", "-o", out],
    "bake": lambda pack, out: ["bake", pack, "--size", "64", "-q", "-o", out],
    "svg": lambda pack, out: ["export", pack, "-f", "svg", "-q", "-o", out],
}


@pytest.mark.parametrize("name", ["manifest.json", "strokes.json"])
@pytest.mark.parametrize("which", ["plain", "image"])
@FUZZ
@given(data=st.data())
def test_mutated_pack_documents(sources, tmp_path, capsys, name, which, data):
    folder = _copy(sources[which], tmp_path)
    document = json.loads((folder / name).read_text())
    paths = list(_paths(document))
    where = data.draw(st.sampled_from(paths))
    new = data.draw(JSON | st.just(Ellipsis)) if where else data.draw(JSON)
    (folder / name).write_text(json.dumps(_mutate(document, where, new)))
    command = data.draw(st.sampled_from(sorted(COMMANDS)))
    out = tmp_path / "out"
    if out.exists():
        shutil.rmtree(out)
    _bounded_cli(COMMANDS[command](folder, out), capsys, tmp_path, out)


@pytest.mark.parametrize("which", ["plain", "image"])
@FUZZ
@given(data=st.data())
def test_mutated_images(sources, tmp_path, capsys, which, data):
    folder = _copy(sources[which], tmp_path)
    names = sorted(p.name for p in folder.glob("*.png"))
    name = data.draw(st.sampled_from(names))
    blob = bytearray((folder / name).read_bytes())
    for _ in range(data.draw(st.integers(1, 8))):
        kind = data.draw(st.sampled_from(["flip", "cut", "size"]))
        if kind == "flip" and blob:
            at = data.draw(st.integers(0, len(blob) - 1))
            blob[at] = data.draw(st.integers(0, 255))
        elif kind == "cut":
            del blob[data.draw(st.integers(0, len(blob))):]
        elif len(blob) >= 24:  # the header's size: a bomb of any size
            side = data.draw(st.sampled_from([0, 1, 31, 33, 64, 30000, 2 ** 31 - 1]))
            blob[16:24] = side.to_bytes(4, "big") * 2
    (folder / name).write_bytes(bytes(blob))
    command = data.draw(st.sampled_from(sorted(COMMANDS)))
    out = tmp_path / "out"
    if out.exists():
        shutil.rmtree(out)
    _bounded_cli(COMMANDS[command](folder, out), capsys, tmp_path, out)


SET_KEYS = ["size", "min_size", "tones", "targets", "candidates", "candidates_dark",
            "length_range", "width", "angle_jitter", "hatching", "darkness_range",
            "taper_range", "pressure", "bend", "wobble", "grain", "pyramid_weight",
            "pyramid_min", "overshoot", "tone_range", "style", "nonsense"]


@FUZZ
@given(sets=st.lists(st.tuples(st.sampled_from(SET_KEYS), JSON), min_size=1, max_size=3))
def test_set_values(sets):
    from tamgen.params import make_params, parse_set

    items = [f"{key}={json.dumps(value, allow_nan=True)}" for key, value in sets]
    start = time.process_time()
    try:
        params = make_params("pencil", parse_set(items))
    except TamgenError:
        return
    finally:
        assert time.process_time() - start < CASE_SECONDS
    # Accepted: then every number is within the generator's bounds.
    assert 32 <= params.size <= 2048 and 1 <= params.candidates <= 10_000
    assert 1 <= params.tones <= 64 and params.length_range[0] >= 0.002


@FUZZ
@given(data=st.data())
def test_generate_with_set_values(tmp_path, capsys, data):
    key = data.draw(st.sampled_from(SET_KEYS))
    value = data.draw(JSON)
    out = tmp_path / "out"
    if out.exists():
        shutil.rmtree(out)
    argv = ["generate", "--size", "32", "--min-size", "8", "--candidates", "4", "-q",
            "--set", f"{key}={json.dumps(value, allow_nan=True)}", "-o", out]
    _bounded_cli(argv, capsys, tmp_path, out)


SPEC_KEYS = ["name", "preset", "seed", "set"]


@FUZZ
@given(data=st.data())
def test_batch_specs(tmp_path, data):
    from tamgen.batch_spec import read_spec

    entry = {"name": "p", "set": {"size": 32, "candidates": 4}}
    key = data.draw(st.sampled_from([*SPEC_KEYS, "set.size", "set.width", "seed.from"]))
    value = data.draw(JSON)
    if key.startswith("seed."):
        entry["seed"] = {"from": 1, "to": 2}
    head, _, tail = key.partition(".")
    if tail:
        entry[head][tail] = value
    else:
        entry[key] = value
    spec = {"packs": [entry]}
    if data.draw(st.booleans()):
        spec["defaults"] = data.draw(JSON)
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(spec, allow_nan=True))
    start = time.process_time()
    try:
        jobs = read_spec(path)
    except TamgenError:
        return
    finally:
        assert time.process_time() - start < CASE_SECONDS
    assert 1 <= len(jobs) <= 10_000


OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n"


@FUZZ
@given(data=st.data())
def test_mutated_meshes(tmp_path, data):
    from tamgen.render.mesh.meshes import MeshError, prepare, read_mesh_file

    suffix = data.draw(st.sampled_from([".obj", ".stl"]))
    if suffix == ".obj":
        lines = OBJ.splitlines()
        for _ in range(data.draw(st.integers(1, 4))):
            at = data.draw(st.integers(0, len(lines) - 1))
            lines[at] = data.draw(st.sampled_from([
                "f 1 1 1", "f 1 2 3 4 5", "f 0 -9 99", "v nan inf 1", "v 1e308 -1e308 0",
                "f a b c", "", "vt 0 0", "\x00\xff junk", lines[at][::-1]]))
        blob = "\n".join(lines).encode("utf-8", "surrogateescape")
    else:
        blob = data.draw(st.binary(min_size=1, max_size=400))
    path = tmp_path / f"mesh{suffix}"
    path.write_bytes(blob)
    start = time.process_time()
    try:
        prepare(read_mesh_file(path), name=path.name)
    except (MeshError, TamgenError):
        pass
    assert time.process_time() - start < CASE_SECONDS


@pytest.mark.parametrize("which", ["plain", "image"])
@settings(FUZZ, max_examples=4 * SCALE)
@given(data=st.data())
def test_render_with_mutated_packs(sources, tmp_path, capsys, which, data):
    folder = _copy(sources[which], tmp_path)
    document = json.loads((folder / "manifest.json").read_text())
    where = data.draw(st.sampled_from(list(_paths(document))))
    (folder / "manifest.json").write_text(json.dumps(_mutate(document, where, data.draw(JSON))))
    out = tmp_path / data.draw(st.sampled_from(["r.png", "r.svg"]))
    if out.exists():
        out.unlink()
    argv = ["render", "--size", "48x36", "--tam", folder, "-q", "-o", out]
    _bounded_cli(argv, capsys, tmp_path, out)


def test_stroke_images_from_bytes(sources):
    from tamgen.strokes import load_stroke_image

    @FUZZ
    @given(cut=st.integers(0, 400), flips=st.lists(st.tuples(st.integers(0, 399),
                                                            st.integers(0, 255)), max_size=6))
    def case(cut, flips):
        blob = bytearray(sources["pen"].read_bytes())[:cut or None]
        for at, value in flips:
            if at < len(blob):
                blob[at] = value
        try:
            load_stroke_image("pen.png", data=bytes(blob))
        except TamgenError:
            pass

    case()
    assert io  # (io is kept for readers who extend the cases with in-memory images)


# Seeded mutation where hypothesis samples: every place of a pack's documents,
# replaced by each kind of wrong value in turn (or deleted).  hypothesis's dozen
# draws per target reach a given field rarely: a `sizes` of ["x", 16, 8] passed
# them all while load_pack raised TypeError on it.
WRONG = [None, True, "x", -1, 2 ** 62, 1e308, float("nan"), [], {}]


@pytest.mark.parametrize("name,which", [("manifest.json", "plain"), ("manifest.json", "image"),
                                        ("strokes.json", "plain")])
def test_every_place_of_a_pack_document_with_each_wrong_value(sources, tmp_path, name, which):
    from tamgen.baking import load_strokes, pack_params

    folder = _copy(sources[which], tmp_path)
    text = (folder / name).read_text()
    document = json.loads(text)
    failures = []
    for where in _paths(document):
        for new in [*WRONG, *([Ellipsis] if where else [])]:
            (folder / name).write_text(json.dumps(_mutate(document, where, new),
                                                  allow_nan=True))
            start = time.process_time()
            try:
                pack = tamgen.load_pack(folder)
                pack_params(pack)
                if pack.strokes is not None:
                    load_strokes(pack, pack.n_tones, pack.n_levels)
            except TamgenError:
                pass
            except Exception as exc:  # what the test is looking for
                failures.append(f"{where} = {new!r}: {type(exc).__name__}: {exc}")
            if time.process_time() - start > CASE_SECONDS:
                failures.append(f"{where} = {new!r}: took too long")
    (folder / name).write_text(text)
    assert failures == []
