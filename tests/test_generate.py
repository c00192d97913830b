"""The generator's promises: nesting, wrapping, tone, evenness, determinism, re-bake."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from conftest import small_pack

import tamgen
from tamgen.baking import bake
from tamgen.placement import ScoreFields
from tamgen.quality import evenness, inspect_pack, seam_ratio
from tamgen.strokes import Stroke, composite, rasterize


def test_darker_tones_contain_lighter_ones_pixel_by_pixel(any_small_pack):
    pack = any_small_pack
    for m in range(pack.n_levels):
        for t in range(1, pack.n_tones):
            lighter_in_darker = pack.images[t][m] > pack.images[t - 1][m]
            assert not lighter_in_darker.any(), f"tone {t} level {m}"


def test_every_stroke_of_a_coarse_level_is_in_every_finer_level(pencil_small):
    pack = pencil_small
    sizes = pack.sizes
    coarse = [Stroke.from_json(s) for s in pack.strokes if s["level"] >= 2][:25]
    assert coarse, "the pack should have strokes introduced at coarse levels"
    for stroke in coarse:
        for m in range(stroke.level + 1):
            for t in range(stroke.tone, pack.n_tones):
                flat, cover = rasterize(stroke, sizes[m])
                dark = pack.darkness(t, m).ravel()[flat]
                # Grain lightens a pencil stroke by at most `grain`; compositing only darkens.
                expected = cover * (1 - pack.manifest["params"]["grain"])
                assert np.all(dark >= expected - 1.0 / 255), (stroke.id, t, m)


def test_levels_hold_strokes_not_blur_and_keep_pixel_width(pencil_small):
    pack = pencil_small
    per_level = [sum(1 for s in pack.strokes if s["level"] >= m) for m in range(pack.n_levels)]
    # Coarser levels hold fewer strokes.
    assert all(a > b for a, b in itertools.pairwise(per_level))
    # Strokes keep their pixel width: the coarsest level still has near-paper and
    # near-ink pixels, which a blurred (box-filtered) level would not.
    coarse = pack.images[2][-1]
    assert coarse.max() >= 250 and coarse.min() <= 120


def test_every_level_is_within_tolerance_of_its_target(any_small_pack):
    pack = any_small_pack
    for t, target in enumerate(pack.targets):
        for m in range(pack.n_levels):
            measured = pack.darkness(t, m).mean()
            assert abs(measured - target) <= 0.02, (t, m, measured, target)


def test_tiles_wrap_and_a_clipped_tile_is_caught():
    pack = small_pack("ink", size=128, min_size=32)
    for t in range(pack.n_tones):
        d = pack.darkness(t, 0)
        assert seam_ratio(d, 0) <= 1.6 and seam_ratio(d, 1) <= 1.6
    # A quarter of a wrapped tile is no longer toroidal: its strokes run off the edge.
    quarter = pack.darkness(1, 0)[:64, :64]
    assert max(seam_ratio(quarter, 0), seam_ratio(quarter, 1)) >= 3.0


def test_a_stroke_leaving_one_edge_reenters_at_the_opposite_edge():
    stroke = Stroke(id=0, tone=0, level=0, x=0.98, y=0.5, angle=0.0, length=0.3, width=2.0,
                    style="ink", darkness=1.0, taper=0.05)
    paper = np.ones((64, 64))
    composite(paper, *rasterize(stroke, 64))
    row = 1.0 - paper[32]
    assert row[0] > 0.5 and row[63] > 0.5 and row[5] > 0.5
    assert row[20:40].max() == 0.0


def test_pyramid_scoring_prefers_empty_areas_to_next_to_a_stroke():
    size = 64
    paper = np.ones((size, size))
    existing = Stroke(id=0, tone=0, level=0, x=0.5, y=0.5, angle=0.0, length=0.6, width=1.6,
                      style="ink")
    composite(paper, *rasterize(existing, size))
    fields = ScoreFields([paper], [size], [True], pyramid_min=4, pyramid_weight=2.0)
    # Same length and angle: one 3 px beside the existing stroke (no overlap), one far away.
    x = np.array([0.5, 0.5])
    y = np.array([0.5 + 3.0 / size, 0.0])
    dx = np.array([0.6, 0.6])
    dy = np.zeros(2)
    beside, empty = fields.score(x, y, dx, dy)
    assert empty > beside


def test_same_seed_same_bytes_and_another_seed_differs(tmp_path):
    a = tamgen.write_pack(small_pack("pencil", seed=5), tmp_path / "a")
    b = tamgen.write_pack(small_pack("pencil", seed=5), tmp_path / "b")
    c = tamgen.write_pack(small_pack("pencil", seed=6), tmp_path / "c")
    names = sorted(p.name for p in a.iterdir())
    assert names == sorted(p.name for p in b.iterdir())
    for name in names:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    assert (a / "tone2_mip0.png").read_bytes() != (c / "tone2_mip0.png").read_bytes()


def test_rebake_at_own_size_is_bit_identical(small_pack_dir):
    pack = tamgen.load_pack(small_pack_dir)
    baked = bake(pack)
    for t in range(pack.n_tones):
        for m in range(pack.n_levels):
            assert np.array_equal(baked.images[t][m], pack.images[t][m]), (t, m)


def test_rebake_at_twice_the_size_keeps_tones(pencil_small):
    baked = bake(pencil_small, size=128)
    assert baked.sizes == [128, 64, 32, 16, 8]
    for t, target in enumerate(pencil_small.targets):
        assert abs(baked.darkness(t, 0).mean() - target) <= 0.02


def test_more_candidates_and_pyramid_make_hatching_more_even():
    # How candidates are scored matters: with one candidate placement is random.
    even = [np.mean([evenness(p.darkness(t, 0)) for t in range(p.n_tones)])
            for p in (small_pack("ink", size=128, candidates=1),
                      small_pack("ink", size=128, candidates=64))]
    assert even[1] < 0.75 * even[0]


def test_cross_hatching_adds_new_directions_in_dark_tones(pencil_small):
    angles = {}
    for s in pencil_small.strokes:
        angles.setdefault(s["tone"], []).append(s["angle"] % 180)
    near = lambda values, a: np.mean(np.abs(((np.array(values) - a + 90) % 180) - 90) < 20)  # noqa: E731
    assert near(angles[0], 40) == 1.0
    assert near(angles[3], 130) == 1.0
    assert near(angles[5], 85) > 0.1


def test_user_stroke_image_is_used_and_rebaked(tmp_path):
    from PIL import Image

    stroke = np.full((12, 80), 255, np.uint8)
    stroke[4:8, 4:76] = 30
    path = tmp_path / "pen.png"
    Image.fromarray(stroke).save(path)
    pack = small_pack("ink", stroke_image=str(path), style="image", tones=3)
    out = tamgen.write_pack(pack, tmp_path / "pack")
    assert (out / "stroke.png").exists()
    loaded = tamgen.load_pack(out)
    report = inspect_pack(loaded)
    assert report["ok"], report["problems"]
    assert report["nesting_levels"]["ok"] is True


def test_explicit_targets_and_tone_count(tmp_path):
    pack = small_pack("ink", targets=[0.2, 0.5])
    assert pack.n_tones == 2 and pack.targets == [0.2, 0.5]
    pack = small_pack("ink", tones=3)
    assert pack.n_tones == 3


@pytest.mark.parametrize("key,value", [("size", 100), ("size", 4096), ("min_size", 3),
                                       ("targets", [0.5, 0.3]), ("targets", [0.0, 0.5]),
                                       ("style", "crayon"), ("width", -1.0), ("nonsense", 1),
                                       ("hatching", "up")])
def test_bad_parameters_are_refused_with_the_field_named(key, value):
    with pytest.raises(tamgen.TamgenError, match=key.split("_")[0]):
        tamgen.generate("pencil", overrides={key: value})


def test_inputs_are_not_modified(pencil_small):
    before = [[img.copy() for img in col] for col in pencil_small.images]
    inspect_pack(pencil_small)
    bake(pencil_small)
    for t, col in enumerate(before):
        for m, img in enumerate(col):
            assert np.array_equal(img, pencil_small.images[t][m])


def test_levels_down_to_two_pixels_still_hold_their_tone():
    pack = small_pack("pencil", min_size=2)
    assert pack.sizes[-1] == 2
    for t, target in enumerate(pack.targets):
        for m in range(pack.n_levels):
            assert abs(pack.darkness(t, m).mean() - target) <= 0.02, (t, m)


def test_progress_reports_every_step_once_and_never_goes_backwards():
    from tamgen.generator import progress_steps
    from tamgen.params import make_params

    calls = []
    pack = tamgen.generate("ink", seed=9, overrides={"size": 64, "min_size": 8,
                                                      "candidates": 16},
                           progress=calls.append)
    assert pack.n_tones == 6
    assert all(n > 0 for n in calls)
    assert sum(calls) == progress_steps(make_params("ink", {"size": 64, "min_size": 8}))
    # The bar moves within the finest level, not only between levels.
    assert len(calls) > 6 * 4


def test_incremental_score_fields_match_a_full_rebuild():
    from tamgen.levels import LevelStack

    sizes = [64, 32, 16, 8]
    stack = LevelStack(sizes, seed=0)
    active = [True] * 4
    fields = ScoreFields(stack.papers, sizes, active, pyramid_min=4, pyramid_weight=2.0)
    rng = np.random.default_rng(0)
    for i in range(30):
        # Strokes near the corners wrap across both edges.
        stroke = Stroke(id=i, tone=0, level=3, x=float(rng.random()), y=float(rng.random()),
                        angle=float(rng.uniform(0, 180)), length=float(rng.uniform(0.2, 1.0)),
                        width=1.5, style="ink")
        stamps = [stack.stamp(stroke, m) for m in range(4)]
        stack.draw_stamps(stamps)
        fields.update(stack.papers, stamps)
    fresh = ScoreFields(stack.papers, sizes, active, pyramid_min=4, pyramid_weight=2.0)
    assert fields.resolutions == fresh.resolutions
    for a, b in zip(fields.fields, fresh.fields):
        assert np.array_equal(a, b)
