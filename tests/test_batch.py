"""`tamgen batch`: specs expand and are checked up front, packs are deterministic
whatever --jobs, finished packs are skipped, and a failure stays with its pack."""

from __future__ import annotations

import json

import numpy as np
import pytest
from cli_run import run
from PIL import Image

import tamgen
from tamgen.batch import run_batch
from tamgen.batch_spec import read_spec

SPEC = """
[defaults]
preset = "pencil"
set = { size = 32, min_size = 8, candidates = 12, tones = 3 }

[[packs]]
name = "wood"
seed = 7
set = { width = 2.0 }

[[packs]]
name = "ink-{seed}"
preset = "ink"
seed = { from = 1, to = 2 }

[[packs]]
name = "sweep"
set = { width = { from = 1.2, to = 2.0, steps = 3 } }
"""
NAMES = ["wood", "ink-1", "ink-2", "sweep-width1.2", "sweep-width1.6", "sweep-width2"]


def files(folder):
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture()
def spec(tmp_path):
    path = tmp_path / "spec.toml"
    path.write_text(SPEC)
    return path


def test_a_spec_expands_into_packs_identical_whatever_the_jobs(tmp_path, spec, capsys):
    one, two = tmp_path / "one", tmp_path / "two"
    code, out, err = run(["batch", str(spec), "-o", str(one), "--jobs", "1"], capsys)
    assert code == 0, err
    assert "6 packs (6 generated)" in err and out == ""  # "wrote X" goes to stderr
    code, _, err = run(["batch", str(spec), "-o", str(two), "--jobs", "2", "-q"], capsys)
    assert code == 0, err
    a, b = files(one), files(two)
    assert sorted(a) == sorted(b) and all(a[k] == b[k] for k in a), \
        [k for k in a if a[k] != b.get(k)]

    index = json.loads((one / "index.json").read_text())
    assert [p["name"] for p in index["packs"]] == NAMES
    assert index["ok"] == 6 and index["failed"] == 0
    assert all(p["status"] == "ok" and p["worst_tone_error"] <= 0.02 for p in index["packs"])
    assert index["packs"][3]["swept"] == {"width": 1.2}
    assert index["packs"][1]["preset"] == "ink" and index["packs"][1]["seed"] == 1

    # Every entry means what it says: the same images as generating it directly.
    direct = tamgen.generate("ink", seed=2, overrides={"size": 32, "min_size": 8,
                                                      "candidates": 12, "tones": 3})
    batch = tamgen.load_pack(one / "ink-2")
    assert all(np.array_equal(batch.images[t][m], direct.images[t][m])
               for t in range(3) for m in range(3))
    assert json.loads((one / "sweep-width2" / "strokes.json").read_text())[
        "strokes"][0]["width"] == 2.0

    # The contact sheet holds a row per pack with its tones: a white label column,
    # then hatching that darkens from tone to tone.
    sheet = np.asarray(Image.open(one / "index.png").convert("L"), dtype=float)
    assert sheet.shape[0] == 8 + 6 * (128 + 8)
    row = sheet[8 + 2 * 136: 8 + 2 * 136 + 128]           # ink-2
    cells = [row[:, 248 + t * 136: 248 + t * 136 + 128].mean() for t in range(3)]
    assert cells[0] > cells[1] > cells[2]
    assert abs((255 - cells[1]) / 255 - batch.targets[1]) < 0.03


def test_finished_packs_are_skipped_and_changed_entries_need_force(tmp_path, spec, capsys):
    out = tmp_path / "out"
    assert run(["batch", str(spec), "-o", str(out), "-j", "1", "-q"], capsys)[0] == 0
    before = files(out)
    stamp = (out / "wood" / "manifest.json").stat().st_mtime_ns
    code, _, text = run(["batch", str(spec), "-o", str(out), "-j", "1"], capsys)
    assert code == 0 and "0 generated, 6 already complete" in text
    assert (out / "wood" / "manifest.json").stat().st_mtime_ns == stamp
    assert files(out) == before

    spec.write_text(SPEC.replace("width = 2.0", "width = 2.5"))
    code, _, err = run(["batch", str(spec), "-o", str(out), "-j", "1"], capsys)
    assert code == 1 and "made with other parameters (wood)" in err and "--force" in err
    assert files(out) == before
    code, text, err = run(["batch", str(spec), "-o", str(out), "-j", "1", "--force"], capsys)
    assert code == 0, err
    strokes = json.loads((out / "wood" / "strokes.json").read_text())["strokes"]
    assert {s["width"] for s in strokes} == {2.5}


BAD = [
    ('[[packs]]\nname = "a"\nsed = 3\n', "pack 'a': unknown key 'sed'"),
    ('[[packs]]\nname = "a"\nset = { widht = 3 }\n', "pack 'a': set.widht: unknown parameter"),
    ('[[packs]]\nname = "a"\nset = { width = 3\n', "not valid TOML"),
    ('[[packs]]\nname = "a"\nset = { width = { from = 1, to = 40, step = 13 } }\n',
     "pack 'a' (a-width40): set.width: 40.0 px is out of range"),
    ('[[packs]]\nname = "a"\nseed = -1\n', "pack 'a': seed: -1"),
    ('[[packs]]\nname = "a"\nseed = [1, 1]\n', "'a-seed1' is also made by pack 'a'"),
    ('[[packs]]\nname = "../a"\n', "not a usable folder name"),
    ('[[packs]]\nname = "a-{sede}"\nseed = [1, 2]\n', "name: 'a-{sede}' uses 'sede'"),
    ('[[packs]]\nname = "a"\nset = { size = { values = [64, 100] } }\n',
     "(a-size100): set.size: 100 is not a power of two"),
    ('[[packs]]\nname = "a"\nset = { width = { from = 1.0, to = 2.0 } }\n',
     "set.width: a range of fractional numbers needs steps"),
    ('[[packs]]\nname = "a"\nset = { stroke_image = "nope.png" }\n',
     "set.stroke_image: stroke image"),
    ('packs = []\n', "no packs"),
    ('[[pack]]\nname = "a"\n', "unknown key 'pack' at the top"),
]


@pytest.mark.parametrize("text,message", BAD)
def test_bad_specs_are_refused_before_any_work(tmp_path, capsys, text, message):
    path = tmp_path / "spec.toml"
    path.write_text(text)
    out = tmp_path / "out"
    code, _, err = run(["batch", str(path), "-o", str(out)], capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("tamgen: error: spec.toml: "), err
    assert message in lines[0]
    assert not out.exists()


def test_json_specs_read_like_toml_and_names_must_tell_packs_apart(tmp_path):
    from tamgen.batch_spec import SpecError

    path = tmp_path / "spec.json"
    entry = {"name": "p{seed}", "seed": [3, 5], "set": {"tones": {"values": [2, 3]}}}
    path.write_text(json.dumps({"packs": [entry]}))
    with pytest.raises(SpecError, match=r"'p3' is also made by pack 'p\{seed\}'"):
        read_spec(path)
    entry["name"] = "p{seed}-{tones}"
    path.write_text(json.dumps({"packs": [entry]}))
    assert [(j.name, j.seed, j.params.tones) for j in read_spec(path)] == [
        ("p3-2", 3, 2), ("p3-3", 3, 3), ("p5-2", 5, 2), ("p5-3", 5, 3)]


def test_a_failed_pack_is_reported_and_the_others_finish(tmp_path):
    pen = tmp_path / "pen.png"
    stroke = np.full((10, 60), 255, np.uint8)
    stroke[3:7, 2:58] = 20
    Image.fromarray(stroke).save(pen)
    path = tmp_path / "spec.toml"
    path.write_text(SPEC + '\n[[packs]]\nname = "mine"\nset = { stroke_image = "pen.png" }\n')
    jobs = read_spec(path)
    pen.unlink()  # the image goes missing after the spec was read
    out = tmp_path / "out"
    failures = []
    result = run_batch(jobs, out, n_jobs=2, on_failure=lambda n, why: failures.append(n))
    assert list(result.failed) == failures == ["mine"]
    assert "pen.png does not exist" in result.failed["mine"]
    assert result.generated == NAMES
    assert sorted(p.name for p in out.iterdir()) == sorted([*NAMES, "index.json", "index.png"])
    index = json.loads((out / "index.json").read_text())
    assert index["failed"] == 1 and index["packs"][-1]["status"] == "failed"
    assert "does not exist" in index["packs"][-1]["error"]
    for name in NAMES:
        assert tamgen.load_pack(out / name).n_tones == 3


def test_a_failure_exits_1_naming_the_pack(tmp_path, spec, capsys, monkeypatch):
    from tamgen import generator

    real = generator.generate

    def flaky(preset, seed, params, progress):
        if seed == 2:
            raise tamgen.TamgenError("the ink ran dry")
        return real(preset=preset, seed=seed, params=params, progress=progress)

    monkeypatch.setattr(generator, "generate", flaky)
    out = tmp_path / "out"
    code, _, err = run(["batch", str(spec), "-o", str(out), "-j", "1", "-q"], capsys)
    assert code == 1
    assert "pack ink-2 failed: the ink ran dry" in err
    assert err.strip().splitlines()[-1] == (f"tamgen: error: 1 of 6 packs failed: ink-2; "
                                            f"the others are in {out}")
    assert not (out / "ink-2").exists() and (out / "ink-1" / "manifest.json").exists()
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


def test_the_batch_folder_must_be_new_empty_or_a_batch(tmp_path, spec, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "thesis.txt").write_text("x")
    code, _, err = run(["batch", str(spec), "-o", str(out), "--force"], capsys)
    assert code == 1 and "holds no tamgen batch index" in err
    assert sorted(p.name for p in out.iterdir()) == ["thesis.txt"]

    out = tmp_path / "out2"
    (out / "wood").mkdir(parents=True)
    (out / "wood" / "notes.txt").write_text("mine")
    (out / "index.json").write_text(json.dumps({"format": "tamgen-batch"}))
    code, _, err = run(["batch", str(spec), "-o", str(out), "--force"], capsys)
    assert code == 1 and "wood is not a tamgen pack" in err
    assert (out / "wood" / "notes.txt").read_text() == "mine"

    # A finished batch, then a user's file inside one pack: --force keeps its hands off.
    out = tmp_path / "out3"
    assert run(["batch", str(spec), "-o", str(out), "-j", "1", "-q"], capsys)[0] == 0
    (out / "ink-1" / "notes.txt").write_text("mine")
    before = files(out)
    code, _, err = run(["batch", str(spec), "-o", str(out), "-j", "1", "--force"], capsys)
    assert code == 1 and "ink-1 holds files tamgen did not write: notes.txt" in err
    assert files(out) == before


def test_the_readme_spec_reads_as_documented(tmp_path):
    from pathlib import Path

    readme = (Path(__file__).parent.parent / "README.md").read_text()
    section = readme[readme.index("### Batches of variants"):]
    spec = section[section.index("```toml\n") + 8:section.index("```\n", section.index("```toml"))]
    (tmp_path / "spec.toml").write_text(spec)
    stroke = np.full((20, 200), 255, np.uint8)
    stroke[5:15, 5:195] = 30
    Image.fromarray(stroke).save(tmp_path / "pen.png")
    jobs = read_spec(tmp_path / "spec.toml")
    assert [j.name for j in jobs] == ["wood", "ink-1", "ink-2", "ink-3", "ink-4",
                                      "soft-width1.2", "soft-width1.6", "soft-width2"]
    assert jobs[0].params.tones == 8 and jobs[0].params.size == 256
    assert jobs[-1].params.style == "image" and jobs[-1].params.width == 2.0


def test_ctrl_c_stops_the_workers_and_leaves_no_half_written_pack(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    spec = tmp_path / "spec.toml"
    # More packs than two workers draw in the seconds before the Ctrl-C, on any machine
    # (six finished within them on a fast one, and the batch exited 0).
    spec.write_text('[[packs]]\nname = "p{seed}"\nseed = { from = 1, to = 60 }\n'
                    'set = { size = 512 }\n')
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "tamgen.cli", "batch", str(spec), "-o",
                             str(out), "-j", "2"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 60
        while not (out / "index.json").exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(2.0)  # the workers are drawing
        os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: every process
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode != 0
    assert b"Traceback" not in err
    leftovers = [p.name for p in out.iterdir() if p.name.startswith(".")]
    assert leftovers == []
    for pack in out.iterdir():
        if pack.is_dir():
            assert tamgen.load_pack(pack).sizes[0] == 512  # whole packs only
