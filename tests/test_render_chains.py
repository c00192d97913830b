"""Line chains: walking edge sets, visibility runs, hook removal, mitred GL quads."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from tamgen.render.lines import chains
from tamgen.render.lines.chains import Run, chain_edges, clean_runs, gl_instances


def test_chains_hold_every_edge_once_and_stop_at_junctions():
    # A path 0-1-2-3 with a branch 2-4 (a T at vertex 2), and a separate square loop.
    edges = np.array([[1, 2], [0, 1], [2, 3], [4, 2], [10, 11], [11, 12], [12, 13], [13, 10]])
    before = edges.copy()
    ch = chain_edges(edges)
    assert np.array_equal(edges, before)
    assert ch.n_segments == len(edges)
    walked = sorted(tuple(sorted(map(int, pair)))
                    for p in ch.paths for pair in itertools.pairwise(p))
    assert walked == sorted(tuple(sorted(map(int, e))) for e in edges)
    open_paths = [p.tolist() for p, c in zip(ch.paths, ch.closed) if not c]
    assert sorted(open_paths) == [[0, 1, 2], [2, 3], [2, 4]]
    loops = [p.tolist() for p, c in zip(ch.paths, ch.closed) if c]
    assert len(loops) == 1 and loops[0][0] == loops[0][-1] and len(loops[0]) == 5
    assert chain_edges(edges).paths[0].tolist() == ch.paths[0].tolist()  # deterministic


def run(*xy) -> Run:
    pts = np.array(xy, dtype=np.float64)
    return Run(np.c_[pts, np.full(len(pts), 0.5), np.ones(len(pts))])


def test_a_tail_past_a_t_junction_is_trimmed():
    bar = run((0, 50), (200, 50))
    stem = run((100, 0), (100, 30), (101, 62))  # 12 px past the bar
    bar2, stem2 = clean_runs([bar, stem], line_width=2.0)
    assert np.array_equal(bar2.points, bar.points)
    assert stem2.points[0, 1] == 0 and abs(stem2.points[-1, 1] - 50) < 1.5


def test_corners_and_long_crossings_are_kept():
    a = run((0, 0), (50, 0))
    b = run((50, 0), (80, 25))  # an L: both end at the same point
    c = run((30, -40), (30, 60))  # crosses a 15 widths from its free end: not a tail
    out = clean_runs([a, b, c], line_width=2.0)
    for before, after in zip((a, b, c), out):
        assert np.array_equal(before.points, after.points)


def test_zigzag_spurs_and_specks_are_removed():
    zig = run((0, 0), (40, 0), (43, 1), (38, 0.5), (80, 0))  # doubles back over 5 px
    speck = run((300, 300), (301, 300))
    out = clean_runs([zig, speck], line_width=2.0)
    assert len(out) == 1
    xs = out[0].points[:, 0]
    assert np.all(np.diff(xs) > 0)


def test_gl_instances_mark_ends_and_close_loops():
    open_run = run((0, 0), (10, 0), (20, 5))
    inst = gl_instances([open_run], height=100)
    assert inst.shape == (2, 16)
    prev, p0, p1, nxt = inst[:, 0:4], inst[:, 4:8], inst[:, 8:12], inst[:, 12:16]
    assert np.array_equal(prev[0], p0[0]) and np.array_equal(nxt[-1], p1[-1])  # butt ends
    assert np.array_equal(nxt[0], p1[1]) and np.array_equal(prev[1], p0[0])
    assert p0[0, 1] == 100  # y up for GL
    loop = Run(np.array([[0, 0, .5, 1], [10, 0, .5, 1], [10, 10, .5, 1], [0, 0, .5, 1.]]),
               closed=True)
    inst = gl_instances([loop], height=100)
    assert np.array_equal(inst[0, 0:4], inst[-1, 4:8]) and np.array_equal(inst[-1, 12:16],
                                                                           inst[0, 8:12])


def dense(r: Run) -> np.ndarray:
    return chains.resample_runs([r.points[:, :2]], 0.5)[0]


@pytest.fixture(scope="module")
def goblet_lines():
    from tamgen.render import Scene

    sc = Scene(512, 384)
    sc.set_mesh("goblet")
    sc.set_pack("pencil")
    sc.rotation, sc.line_width = (20.0, 15.0), 2.0
    sc.ink = "white"  # the lines alone
    image = sc.render()
    yield sc, image
    sc.release()


def test_the_goblet_has_long_chains_and_no_hooks(goblet_lines):
    """Every visible run ends at another line (a joint) or stops clear of the lines:
    none runs on for a few pixels past a line it meets (the stem on the base)."""
    sc, _ = goblet_lines
    runs = sc.last_line_runs["silhouettes"]
    assert 1 <= len(runs) < sc.last_line_count / 10  # chains, not two-point segments
    lw = sc.line_width
    from scipy.spatial import cKDTree

    for k, r in enumerate(runs):
        others = [dense(o) for j, o in enumerate(runs) if j != k]
        if not others:
            continue
        tree = cKDTree(np.concatenate(others))
        xy, _, s, _ = chains.resample_runs([r.points[:, :2]], 0.5)
        for end, from_end in ((xy[0], s), (xy[-1], s[-1] - s)):
            if tree.query(end)[0] <= chains.JOINT_WIDTHS * lw:
                continue
            tail = (from_end > chains.JOINT_WIDTHS * lw) & (from_end <= 5 * lw)
            assert tree.query(xy[tail])[0].min() > 0.5 * lw, (k, end)


def test_the_gl_pass_draws_the_runs_and_nothing_past_them(goblet_lines):
    from scipy.spatial import cKDTree

    sc, image = goblet_lines
    ink = image.mean(axis=2) < 128
    runs = [r for per in sc.last_line_runs.values() for r in per]
    dense = chains.resample_runs([r.points[:, :2] for r in runs], 0.25)[0]
    ys, xs = np.nonzero(ink)
    dist, _ = cKDTree(dense).query(np.c_[xs + 0.5, ys + 0.5])
    hw = sc.line_width / 2
    assert np.quantile(dist, 0.999) <= hw + 1.0  # no ink past a run's end or side
    iy = np.clip(dense[:, 1].astype(int), 0, image.shape[0] - 1)
    ix = np.clip(dense[:, 0].astype(int), 0, image.shape[1] - 1)
    assert ink[iy, ix].mean() > 0.97  # and the runs are drawn


def test_joints_are_mitred():
    """A thick outline of a cube seen corner-on: the outer corner of every joint is ink."""
    import trimesh
    from tamgen.render import Scene

    sc = Scene(256, 256)
    sc.set_mesh(trimesh.creation.box())
    sc.mode, sc.rotation, sc.line_width = "toon", (45.0, 35.26), 14.0
    sc.color, sc.background = "white", "white"
    ink = sc.render().mean(axis=2) < 128
    (loop,) = sc.last_line_runs["silhouettes"]
    pts = loop.points[:, :2]
    assert loop.closed and len(pts) == 7  # a hexagon, one closed chain
    hw = sc.line_width / 2
    centre = pts[:-1].mean(axis=0)
    for p in pts[:-1]:
        out = (p - centre) / np.linalg.norm(p - centre)
        tip = p + out * hw * 0.85  # butt-ended quads leave the outer bisector bare
        assert ink[int(tip[1]), int(tip[0])], p
    sc.release()


def test_runs_that_all_meet_at_joints_are_kept():
    # A triangle drawn as three open runs: every end is a joint, no tail to trim.
    sides = [run((0, 0), (60, 0)), run((60, 0), (30, 50)), run((30, 50), (0, 0))]
    out = clean_runs(sides, line_width=2.0)
    assert all(np.array_equal(a.points, b.points) for a, b in zip(sides, out))


@pytest.mark.parametrize(("model", "rotation"), [("goblet", (20.0, 15.0)),
                                                 ("cross", (35.0, 25.0)),
                                                 ("fractal", (20.0, 30.0))])
def test_gpu_depth_probe_makes_the_cpu_test(model, rotation):
    """The previewer tests line samples on the GPU; the SVG tests them against a
    read-back depth array.  Both must keep the same samples."""
    from tamgen.render import Scene
    from tamgen.render.lines.chains import _visible
    from tamgen.render.lines.visibility import GpuDepthProbe, build_probe_program

    sc = Scene(width=320, height=240)
    sc.set_mesh(model)
    sc.mode, sc.rotation = "lambert", rotation
    sc.render()
    targets = sc._ensure_targets()
    # The CPU side: the frame's depth resolved and read back, as the SVG writer reads it.
    resolved = sc.ctx.depth_texture((320, 240))
    resolve = sc.ctx.framebuffer(color_attachments=[sc.ctx.renderbuffer((320, 240), 4)],
                                 depth_attachment=resolved)
    sc.ctx.copy_framebuffer(resolve, targets["fbo"])
    depth = np.frombuffer(resolved.read(), np.float32).reshape(240, 320)[::-1]
    rng = np.random.default_rng(7)
    # Points on and around the model, with depths near the surface's.
    ys, xs = rng.uniform(0, 240, 20000), rng.uniform(0, 320, 20000)
    surface = depth[ys.astype(int), xs.astype(int)]
    zs = surface + rng.normal(0.0, 0.002, len(xs))
    samples = np.stack([xs, ys, zs, np.ones_like(xs)], axis=1)
    angle = rng.uniform(0, np.pi, len(xs))
    normal = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    cpu = _visible(samples, normal, depth)
    program = build_probe_program(sc.ctx, targets["samples"] > 0)
    gpu = GpuDepthProbe(sc.ctx, targets["depth"], program).visible(samples, normal)
    sc.release()
    assert 0.2 < cpu.mean() < 0.95  # the points test both ways
    assert np.mean(cpu != gpu) < 0.002


def assert_same_runs(expected, got):
    assert list(expected) == list(got)
    for name in expected:
        assert len(expected[name]) == len(got[name]), name
        for a, b in zip(expected[name], got[name]):
            assert a.closed == b.closed
            assert np.array_equal(a.points, b.points)  # bit for bit


@pytest.mark.parametrize(("model", "creases", "views"), [
    ("goblet", None, [(20.0, 15.0), (200.0, 60.0)]),
    ("cross", 60.0, [(35.0, 25.0), (95.0, -30.0)]),
    ("cc-cube", None, [(95.0, -30.0)]),
    ("vw", None, [(20.0, 15.0), (200.0, 60.0)]),
    ("x29", None, [(95.0, -30.0)]),
    ("fractal", None, [(20.0, 15.0)]),
])
def test_the_compiled_line_pass_gives_the_reference_runs(model, creases, views):
    """The previewer's compiled line pass (render/lines/chain_kernels.py) against the numpy
    functions it compiles: the same runs, point for point, and the same GL quads;
    with the GPU depth probe the scene draws with, and with a read-back depth array."""
    from tamgen.render import Scene
    from tamgen.render.camera import view_setup

    sc = Scene(320, 240)
    sc.set_mesh(model)
    sc.mode, sc.creases = "lambert", creases
    targets = sc._ensure_targets()
    resolved = sc.ctx.depth_texture((320, 240))
    resolve = sc.ctx.framebuffer(color_attachments=[sc.ctx.renderbuffer((320, 240), 4)],
                                 depth_attachment=resolved)
    for rotation in views:
        for width in (0.7, 2.0, 5.0):
            sc.rotation, sc.line_width = rotation, width
            sc.render()
            mv, proj, eye, _ = view_setup(320, 240, *rotation, 1.0)
            sets = sc.line_sets(eye)
            et = sc.edges
            frame = (et.points, et.edges, sets, mv, proj)
            probe = sc.depth_probe()
            expected = chains.frame_runs_reference(*frame, probe, width)
            assert_same_runs(expected, sc.last_line_runs)
            lines = chains.frame_lines(*frame, probe, width)
            runs = [r for per in expected.values() for r in per]
            assert np.array_equal(lines.instances, gl_instances(runs, 240))
            sc.ctx.copy_framebuffer(resolve, targets["fbo"])
            depth = np.frombuffer(resolved.read(), np.float32).reshape(240, 320)[::-1]
            assert_same_runs(chains.frame_runs_reference(*frame, depth, width),
                             chains.frame_runs(*frame, depth, width))
    resolve.release()
    resolved.release()
    sc.release()


def test_the_probe_keeps_its_buffers_from_frame_to_frame():
    from tamgen.render import Scene

    with Scene(160, 120) as sc:
        sc.set_mesh("goblet")
        sc.mode = "lambert"
        sc.render()
        probe = sc.depth_probe()
        buffers = probe._buffers
        sc.rotation = (40.0, 10.0)
        sc.render()
        assert sc.depth_probe() is probe and probe._buffers is buffers


def compiled_clean(runs, line_width):
    """The compiled cleaning and capping of render/lines/chain_kernels.py on a list of runs."""
    from tamgen.render.lines import chain_kernels

    pts = np.ascontiguousarray(np.concatenate([r.points for r in runs]), dtype=np.float64)
    start = np.r_[0, np.cumsum([len(r.points) for r in runs])].astype(np.int64)
    closed = np.array([r.closed for r in runs], dtype=bool)
    pts, start, closed, alive = chain_kernels.clean(
        pts, start, closed, max(line_width, 1.0), line_width,
        float(np.cos(np.radians(chains.SPUR_TURN_DEG))), chains.SPUR_WIDTHS,
        chains.TAIL_WIDTHS, chains.JOINT_WIDTHS, chains.MIN_RUN_WIDTHS)
    return [Run(pts[start[k]:start[k + 1]], bool(closed[k])) if alive[k] else None
            for k in range(len(runs))]


@pytest.mark.parametrize("width", [0.5, 2.0, 6.0])
def test_the_compiled_cleaning_matches_on_drawn_cases(width):
    """Tails, spurs, specks, corners, crossings and loops, cleaned both ways."""
    rng = np.random.default_rng(5)
    wiggly = np.cumsum(rng.normal(0.0, 4.0, (60, 2)), axis=0) + 200.0
    loop = Run(np.array([[0, 0, .5, 1], [40, 0, .5, 1], [40, 40, .5, 1], [0, 0, .5, 1.]]) + 300.0,
               closed=True)
    runs = [run((0, 50), (200, 50)), run((100, 0), (100, 30), (101, 62)),
            run((0, 0), (40, 0), (43, 1), (38, 0.5), (80, 0)), run((300, 300), (301, 300)),
            run((0, 0), (50, 0)), run((50, 0), (80, 25)), run((30, -40), (30, 60)),
            run(*wiggly), loop, run((98, 52), (99, 58)), run((-20, 5), (5, 5))]
    expected = chains.cap_joints(chains.clean_runs_keep_slots(runs, width), width)
    got = compiled_clean(runs, width)
    assert [r is None for r in expected] == [r is None for r in got]
    for a, b in zip(expected, got):
        if a is not None:
            assert a.closed == b.closed and np.array_equal(a.points, b.points)
