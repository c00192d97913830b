"""Hatching on the surface: direction field, lapped coordinates, cache, and rendered pixels."""

from __future__ import annotations

import numpy as np
import pytest
from surface_meshes import cylinder, messy_scan, plane

# ------------------------------------------------------------------ helpers

def phase_shift(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Sub-pixel (dy, dx) by which ``b`` is ``a`` moved, by phase correlation."""
    wy, wx = np.hanning(a.shape[0])[:, None], np.hanning(a.shape[1])[None, :]
    fa = np.fft.fft2((a - a.mean()) * wy * wx)
    fb = np.fft.fft2((b - b.mean()) * wy * wx)
    r = fb * np.conj(fa)
    r = np.fft.ifft2(r / (np.abs(r) + 1e-9)).real
    peak = np.array(np.unravel_index(np.argmax(r), r.shape))
    shift = []
    for axis, n in enumerate(r.shape):
        # Parabolic refinement around the peak.
        idx = [peak.copy(), peak.copy(), peak.copy()]
        idx[0][axis] = (peak[axis] - 1) % n
        idx[2][axis] = (peak[axis] + 1) % n
        y0, y1, y2 = (r[tuple(i)] for i in idx)
        den = y0 - 2 * y1 + y2
        frac = 0.5 * (y0 - y2) / den if den != 0 else 0.0
        p = peak[axis] + frac
        shift.append(p - n if p > n / 2 else p)
    return np.array(shift)


def stroke_angle(gray: np.ndarray) -> float:
    """Dominant stroke direction in degrees (0 = horizontal, 90 = vertical), from the
    structure tensor: strokes run across the dominant gradient."""
    g = gray.astype(float)
    gy, gx = np.gradient(g)
    jxx, jyy, jxy = (gx * gx).sum(), (gy * gy).sum(), (gx * gy).sum()
    grad_angle = 0.5 * np.degrees(np.arctan2(2 * jxy, jxx - jyy))
    return float((grad_angle + 90.0) % 180.0)


def angle_off(a: float, b: float) -> float:
    d = abs(a - b) % 180.0
    return min(d, 180.0 - d)


def run_widths(dark: np.ndarray) -> np.ndarray:
    """Lengths of horizontal runs of dark pixels."""
    widths = []
    for row in dark:
        padded = np.concatenate([[0], row.astype(np.int8), [0]])
        edges = np.flatnonzero(np.diff(padded))
        widths.extend((edges[1::2] - edges[::2]).tolist())
    return np.asarray(widths)


@pytest.fixture(scope="module")
def scene():
    from tamgen.render import Scene

    s = Scene(width=512, height=384)
    s.set_pack("pencil")
    s.silhouettes = False
    yield s
    s.release()


# ------------------------------------------------------------------ direction field

def test_curvature_field_runs_around_a_cylinder():
    from tamgen.render.surface.direction_field import direction_field

    m = cylinder()
    field = direction_field(m.vertices, m.vertex_normals, m.faces)
    assert field.estimated
    assert np.abs(field.directions[:, 1]).max() < 0.05  # around, not along the axis
    tangency = np.abs(np.sum(field.directions * m.vertex_normals, axis=1))
    assert tangency.max() < 1e-4


def test_along_runs_along_a_cylinder_on_the_same_cross():
    """``direction="along"`` takes the cross's other arm, the direction of least
    curvature: along the axis, at every vertex a quarter turn from "curvature"'s."""
    from tamgen.render.surface.direction_field import direction_field

    m = cylinder()
    across = direction_field(m.vertices, m.vertex_normals, m.faces)
    along = direction_field(m.vertices, m.vertex_normals, m.faces, "along")
    assert along.estimated and along.symmetry == 4
    assert np.abs(along.directions[:, 1]).min() > 0.95  # along the axis
    assert np.abs(np.sum(along.directions * across.directions, axis=1)).max() < 0.05
    np.testing.assert_array_equal(along.curvature, across.curvature)  # same patch sizes


@pytest.mark.parametrize("given", ["along", " Along ", "ALONG"])
def test_along_is_a_direction_setting(given):
    from tamgen.render.surface.direction_field import parse_direction

    assert parse_direction(given) == "along"


def test_fixed_direction_is_projected_onto_the_tangent_planes():
    import trimesh
    from tamgen.render.surface.direction_field import direction_field

    s = trimesh.creation.icosphere(subdivisions=3)
    field = direction_field(s.vertices, s.vertex_normals, s.faces, (0, 1, 0))
    n = s.vertex_normals
    expect = np.array([0, 1, 0]) - n * n[:, 1:2]
    ok = np.linalg.norm(expect, axis=1) > 0.3
    expect = expect[ok] / np.linalg.norm(expect[ok], axis=1, keepdims=True)
    assert np.abs(np.sum(expect * field.directions[ok], axis=1)).min() > 0.999


def test_a_sphere_gets_a_smooth_field_with_quarter_turn_singularities():
    """An icosphere is umbilic (no curvature direction anywhere) and still gets a field:
    the smoothest cross field, the model's axes as one cubic frame, whose singularities
    are eight quarter turns where a cube's corners are.  Before, it printed "cannot be
    estimated" and took the vertical projected onto the sphere: two full turns at the
    poles, where every stroke converged."""
    import trimesh
    from tamgen.render.surface.direction_field import direction_field, face_indices

    s = trimesh.creation.icosphere(subdivisions=4)
    field = direction_field(s.vertices, s.vertex_normals, s.faces)
    assert field.reliability.max() < 0.5
    assert field.estimated
    index = face_indices(s.vertices, s.faces, field.directions, 4)
    singular = index[index != 0]
    assert sorted(singular.tolist()) == [0.25] * 8
    corners = s.vertices[s.faces[index != 0]].mean(axis=1)
    corners /= np.linalg.norm(corners, axis=1, keepdims=True)
    assert np.all(np.abs(corners) > 0.45)            # off the axes: near (+-1, +-1, +-1)


@pytest.mark.parametrize("bad", ["0,0,0", "a,b,c", "1,2", "1,2,3,4", "nan,0,1", ""])
def test_bad_directions_are_refused(bad):
    from tamgen.render.errors import RenderError
    from tamgen.render.surface.direction_field import parse_direction

    with pytest.raises(RenderError, match="direction"):
        parse_direction(bad)


# ------------------------------------------------------------------ coordinates

def _gradients(smap, layer=0):
    data = smap.mesh
    p = data.positions[data.faces].astype(float)
    uv = smap.uv[:, :, layer, :].astype(float)
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    n = np.cross(e1, e2)
    ok = np.linalg.norm(n, axis=1) > 1e-9
    a = np.stack([e1, e2, n], axis=1)[ok]
    out = []
    for k in range(2):
        b = np.stack([uv[ok, 1, k] - uv[ok, 0, k], uv[ok, 2, k] - uv[ok, 0, k],
                      np.zeros(ok.sum())], axis=1)
        out.append(np.linalg.solve(a, b[..., None])[..., 0])
    return out


def test_plane_coordinates_follow_the_direction_at_unit_scale():
    from tamgen.render.mesh.meshes import prepare
    from tamgen.render.surface.mapping import surface_map

    data = prepare(plane())
    smap = surface_map(data, (0, 1, 0), use_cache=False)
    gu, gv = _gradients(smap)
    assert np.allclose(np.abs(gu[:, 1]), 1.0, atol=1e-3)       # u along y at 1 per unit
    assert np.allclose(np.abs(gv[:, 0]), 1.0, atol=1e-3)       # v across it
    assert smap.n_patches > 3                                   # lapped, not one chart


def border_mismatch(smap) -> np.ndarray:
    """At face corners on a border between two patches (both within 0.01 of the
    nearest), how far apart the two patches' charts put the corner (model units)."""
    uv, patch, dist = smap.uv, smap.patch, smap.distance
    both = (patch[:, 0] != patch[:, 1])[:, None] & (dist[:, :, 0] < 0.01) & \
        (dist[:, :, 1] < 0.01)
    return np.linalg.norm(uv[:, :, 0] - uv[:, :, 1], axis=-1)[both]


@pytest.mark.parametrize("model", ["plane", "goblet"])
def test_strokes_run_on_across_patch_borders(model):
    """A border cuts no stroke where the charts can agree: on a plane the two charts
    meeting at a border give every corner there the same coordinates (they were
    offset at random, and every stroke stopped and restarted shifted there); on the
    goblet, whose charts differ by their distortion, most border corners are within
    a pixel (about 0.003 model units at zoom 1)."""
    from tamgen.render.surface.mapping import surface_map

    smap = surface_map(plane(40) if model == "plane" else model, use_cache=False)
    off = border_mismatch(smap)
    assert len(off) > 10
    if model == "plane":
        assert off.max() < 1e-3, off.max()
    else:
        assert np.median(off) < 0.02 and np.mean(off < 0.003) > 0.15, \
            (np.median(off), np.mean(off < 0.003))


def test_charts_follow_the_field_beside_creases():
    """Where creases pass, a patch's chart still follows the field.

    The cross's faces along its edges have one or two corners from their own fan;
    trusted as fully as the rest, they turned the charts over them, and 0.21 of the
    area of the faces whose field is their own was drawn more than 10 degrees off it
    (strokes swirling beside the edges).  The 31 faces of the goblet's rim whose
    corners are all from fans across creases took the chart's arm from their patch's
    far seed, a quarter turn away, and turned up to 36 degrees off the field, bending
    the wall's strokes below the rim into kinks.
    """
    from tamgen.render.surface.direction_field import face_geometry
    from tamgen.render.surface.mapping import chart_turn, surface_map

    smap = surface_map("cross", use_cache=False)
    turn, trusted, _ = chart_turn(smap)
    _, area = face_geometry(smap.mesh.positions.astype(np.float64), smap.mesh.faces)
    assert trusted.mean() > 0.5
    off = area[trusted & (turn > 10.0)].sum() / area[trusted].sum()
    assert off < 0.1, off

    turn, _, own = chart_turn(surface_map("goblet", use_cache=False))
    assert (own == 0).sum() > 10
    assert turn[own == 0].max() < 10.0, turn[own == 0].max()


@pytest.mark.parametrize("which", ["two faces", "messy scan", "spring"])
def test_coordinates_cover_awkward_meshes(which):
    import trimesh
    from tamgen.render.mesh.meshes import prepare, resolve_mesh
    from tamgen.render.surface.mapping import surface_map

    if which == "two faces":
        data = prepare(trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]],
                                       [[0, 1, 2], [0, 2, 3]], process=False))
    elif which == "messy scan":
        data = prepare(messy_scan(), name="scan")
    else:
        data = resolve_mesh("spring")
    smap = surface_map(data, use_cache=False)
    assert smap.uv.shape == (smap.mesh.n_faces, 3, 3, 2)
    assert np.isfinite(smap.uv).all() and np.isfinite(smap.distance).all()
    assert (smap.patch >= 0).all()
    gu, _ = _gradients(smap)
    scale = np.median(np.linalg.norm(gu, axis=1))
    assert 0.8 < scale < 1.2


@pytest.mark.parametrize("model", ["goblet", "cross"])
def test_neighbouring_faces_agree_on_patch_weights(model):
    """No seams: at a shared vertex every face gives each patch (almost) the same weight.
    Creases are the exception: there the border is meant to be (a patch folded over
    a sharp edge has no flat chart), and each side keeps its own patches."""
    from tamgen.render.surface.mapping import crease_normals, surface_map, weld

    smap = surface_map(model, use_cache=False)
    mesh = smap.mesh
    _, faces, _, _ = weld(mesh.positions, mesh.faces, mesh.normals)
    cn = crease_normals(mesh).reshape(-1, 3)
    n_vert = faces.max() + 1
    lo_n = np.full((n_vert, 3), np.inf)
    hi_n = np.full((n_vert, 3), -np.inf)
    np.minimum.at(lo_n, faces.reshape(-1), cn)
    np.maximum.at(hi_n, faces.reshape(-1), cn)
    smooth = np.all(hi_n - lo_n < 1e-4, axis=1)               # no crease through the vertex
    w = smap.layer_weights()                                   # (F, 3, L)
    n_patch = smap.n_patches
    corner = faces.reshape(-1)
    per_corner = np.zeros((len(corner), n_patch))
    rows = np.repeat(np.arange(len(corner)), w.shape[-1])
    np.add.at(per_corner, (rows, np.repeat(smap.patch, 3, axis=0).reshape(-1)), w.reshape(-1))
    lo = np.full((faces.max() + 1, n_patch), np.inf)
    hi = np.full((faces.max() + 1, n_patch), -np.inf)
    np.minimum.at(lo, corner, per_corner)
    np.maximum.at(hi, corner, per_corner)
    spread = (hi - lo)[(hi > 0) & smooth[:, None]]             # patches seen at a vertex
    assert np.mean(spread > 0.1) < 0.05
    assert np.mean(spread > 0.5) < 0.02


def test_same_seed_same_coordinates_and_another_seed_differs():
    from tamgen.render.mesh.meshes import resolve_mesh
    from tamgen.render.surface.mapping import surface_map

    data = resolve_mesh("cc-cube")
    a = surface_map(data, seed=3, use_cache=False)
    b = surface_map(data, seed=3, use_cache=False)
    c = surface_map(data, seed=4, use_cache=False)
    assert a.uv.tobytes() == b.uv.tobytes() and a.distance.tobytes() == b.distance.tobytes()
    assert a.uv.tobytes() != c.uv.tobytes()


# ------------------------------------------------------------------ cache

def test_cache_is_reused_keyed_by_content_and_recomputed_when_corrupt(tmp_path, monkeypatch):
    from tamgen.render.mesh.meshes import resolve_mesh
    from tamgen.render.surface.mapping import surface_map

    from tamgen import cache

    data = resolve_mesh("cross")  # (its prepared model is cached apart, before the count)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    first = surface_map(data)
    assert not first.from_cache
    files = cache.entries()
    assert len(files) == 1 and files[0].parent == tmp_path / "xdg" / "tamgen"
    again = surface_map(data)
    assert again.from_cache and again.uv.tobytes() == first.uv.tobytes()
    assert not surface_map(data, (0, 1, 0)).from_cache   # other parameters, other entry
    assert len(cache.entries()) == 2

    files[0].write_bytes(files[0].read_bytes()[:100])     # torn write
    healed = surface_map(data)
    assert not healed.from_cache and healed.uv.tobytes() == first.uv.tobytes()
    assert surface_map(data).from_cache


@pytest.mark.parametrize("compiled", [False, True])
def test_a_cache_entry_gives_back_every_corner_on_both_paths_and_refuses_a_gap(compiled,
                                                                             monkeypatch):
    """A cache hit rebuilds the corner arrays the computation gave, bit for bit, through
    numpy's binary search of the unknowns and through the compiled lookup big meshes
    take; an entry missing one unknown a corner needs is refused (recomputed), not
    read out of place."""
    from tamgen.render.mesh.meshes import resolve_mesh
    from tamgen.render.surface import mapping, store

    data = resolve_mesh("goblet")
    monkeypatch.setattr(store, "_COMPILED_LOOKUP_KEYS", 1 if compiled else 10**12)
    arrays, entry = mapping._compute(data, "curvature", 0, lambda n: None)
    fine = mapping.refine(data, mapping.MAX_EDGE)
    back = store.unpack(entry, fine.faces, fine.positions)
    for name in ("uv", "distance", "drawn", "patch", "order", "count"):
        assert back[name].tobytes() == arrays[name].tobytes(), name
    gap = dict(entry)
    keep = np.ones(len(entry["unknown_key"]), bool)
    keep[len(keep) // 2] = False
    for name in ("unknown_key", "unknown_uv", "unknown_distance"):
        gap[name] = entry[name][keep]
    with pytest.raises(ValueError, match="has no unknown"):
        store.unpack(gap, fine.faces, fine.positions)


def test_lookup_keys_finds_each_key_and_counts_the_absent():
    from tamgen.render.surface.kernels import lookup_keys

    rng = np.random.default_rng(5)
    table = np.unique(rng.integers(0, 10**12, 5000))
    keys = table[rng.integers(0, len(table), 40000)].reshape(200, 200)
    keys[3, ::7] += 1                       # absent (the table is spaced far apart)
    before = keys.copy()
    at, missing = lookup_keys(table, keys)
    assert at.shape == keys.shape and np.array_equal(keys, before)
    absent = ~np.isin(keys, table)
    assert missing == int(absent.sum()) > 0
    assert np.all(at[absent] == -1) and np.array_equal(table[at[~absent]], keys[~absent])


def test_cache_clear_and_info_commands(tmp_path, monkeypatch, capsys):
    from tamgen.render.mesh.meshes import resolve_mesh
    from tamgen.render.surface.mapping import surface_map

    from tamgen.cli import main

    cross = resolve_mesh("cross")  # (its prepared model is cached apart, before the count)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    surface_map(cross)
    (tmp_path / "xdg" / "tamgen" / "keep.txt").write_text("not ours")
    with pytest.raises(SystemExit) as exit_:
        main(["cache", "info"])
    assert exit_.value.code == 0
    assert "1 entries" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exit_:
        main(["cache", "clear"])
    assert exit_.value.code == 0
    assert "removed 1 cache entries" in capsys.readouterr().err
    assert [p.name for p in (tmp_path / "xdg" / "tamgen").iterdir()] == ["keep.txt"]


def test_cache_defaults_to_home_cache(monkeypatch, tmp_path):
    from tamgen import cache

    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    monkeypatch.setenv("HOME", str(tmp_path))
    assert cache.cache_dir() == tmp_path / ".cache" / "tamgen"
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/path")  # not absolute: ignored (XDG spec)
    assert cache.cache_dir() == tmp_path / ".cache" / "tamgen"


# ------------------------------------------------------------------ rendered pixels

def _front(scene, mesh, uv, yaw, direction="curvature"):
    scene.set_mesh(mesh)
    scene.uv, scene.direction = uv, direction
    scene.rotation, scene.light, scene.zoom = (yaw, 0.0), (0.0, 45.0), 1.0
    img = scene.render()[..., 0].astype(float)
    cy, cx = img.shape[0] // 2, img.shape[1] // 2
    return img[cy - 48:cy + 48, cx - 48:cx + 48]


def test_hatching_moves_with_a_turning_cylinder(scene):
    """Turned 5 degrees, surface hatching moves as far as a texture on the cylinder's own UVs."""
    from tamgen.render.mesh.meshes import prepare

    textured = prepare(cylinder(with_uv=True), name="uv-cylinder")
    bare = prepare(cylinder(), name="cylinder")
    shifts = {}
    for key, mesh, uv in (("mesh", textured, "mesh"), ("surface", bare, "surface"),
                          ("screen", bare, "screen")):
        if uv == "mesh":
            scene.uv_repeat = 1.0
        a = _front(scene, mesh, uv, 0.0)
        b = _front(scene, mesh, uv, 5.0)
        shifts[key] = phase_shift(a, b)
    reference = shifts["mesh"][1]
    assert abs(reference) > 8.0                                # the surface really moved
    assert abs(shifts["mesh"][0]) < 1.0
    assert abs(shifts["surface"][1] - reference) <= 0.25 * abs(reference), shifts
    assert abs(shifts["screen"][1]) < 1.0                      # the shower door


@pytest.mark.parametrize(("direction", "expect"), [("curvature", (0.0, 90.0)),
                                                   ((0, 1, 0), (90.0,)),
                                                   ("along", (90.0,))])
def test_strokes_follow_the_direction_field(scene, direction, expect):
    from tamgen.render.mesh.meshes import prepare

    bare = prepare(cylinder(), name="cylinder")
    window = _front(scene, bare, "surface", 0.0, direction)  # lit from above: a light tone
    assert 0.75 < window.mean() / 255.0 < 0.97
    angle = stroke_angle(window)
    assert min(angle_off(angle, e) for e in expect) <= 15.0, angle


def test_zooming_out_keeps_stroke_width_and_tone(scene):
    """The pack's coarser levels take over: same pixel width, same tone, on a plane."""
    from tamgen.render.mesh.meshes import prepare

    scene.set_mesh(prepare(plane(), name="plane"))
    scene.uv, scene.direction = "surface", (0, 1, 0)
    scene.rotation, scene.light = (0.0, 0.0), (0.0, 55.0)
    results = []
    for zoom in (1.0, 0.25):
        scene.zoom = zoom
        img = scene.render()[..., 0].astype(float) / 255.0
        half = int(0.5 * 0.7 * 343.4 * 1.414 * zoom * scene.height / 768)  # 70% of the plane
        cy, cx = img.shape[0] // 2, img.shape[1] // 2
        window = img[cy - half:cy + half, cx - half:cx + half]
        widths = run_widths(window < 0.5)
        results.append((float(np.median(widths)), float(window.mean())))
    (w1, t1), (w4, t4) = results
    assert abs(w1 - w4) <= 0.5, results
    assert abs(t1 - t4) <= 0.03, results
    scene.zoom = 1.0


def test_a_larger_frame_keeps_the_strokes_at_the_packs_pixel_width():
    """By default one texel is about one pixel at zoom 1 in the frame drawn, as screen
    hatching's strokes are: a frame twice as large gets twice the tiles.  With the
    tiles of a 1024x768 frame everywhere, a 2048x1536 render magnified the pack into
    blurred bands twice as wide."""
    from tamgen.render import Scene
    from tamgen.render.mesh.meshes import prepare

    results = []
    for size in ((1024, 768), (2048, 1536)):
        s = Scene(*size)
        try:
            s.set_pack("pencil")
            s.silhouettes = False
            s.set_mesh(prepare(plane(), name="plane"))
            s.uv, s.direction = "surface", (0, 1, 0)
            s.rotation, s.light, s.zoom = (0.0, 0.0), (0.0, 55.0), 1.0
            img = s.render()[..., 0].astype(float) / 255.0
        finally:
            s.release()
        half = int(0.5 * 0.7 * 343.4 * 1.414 * size[1] / 768)  # 70% of the plane
        cy, cx = img.shape[0] // 2, img.shape[1] // 2
        window = img[cy - half:cy + half, cx - half:cx + half]
        results.append((float(np.median(run_widths(window < 0.5))), float(window.mean())))
    (w_small, t_small), (w_large, t_large) = results
    assert abs(w_small - w_large) <= 0.5, results
    assert abs(t_small - t_large) <= 0.03, results


def test_a_still_close_up_keeps_the_strokes_width_and_a_zoom_in_the_window_stays_glued(
        scene):
    """A still at zoom 2 gets twice the tiles, so its strokes keep the pack's pixel
    width (magnified, they were twice as wide and blurred); frames a person zooms
    through (``Scene.interactive``, ``tamgen view``) keep their tiles, so the strokes
    stay on the surface and grow with it."""
    from tamgen.render.mesh.meshes import prepare

    scene.set_mesh(prepare(plane(), name="plane"))
    scene.uv, scene.direction = "surface", (0, 1, 0)
    scene.rotation, scene.light = (0.0, 0.0), (0.0, 55.0)
    widths = {}
    try:
        for interactive, zoom in ((False, 1.0), (False, 2.0), (True, 2.0)):
            scene.interactive, scene.zoom = interactive, zoom
            img = scene.render()[..., 0].astype(float) / 255.0
            half = int(0.5 * 0.7 * 343.4 * scene.height / 768)   # inside the plane
            cy, cx = img.shape[0] // 2, img.shape[1] // 2
            window = img[cy - half:cy + half, cx - half:cx + half]
            widths[interactive, zoom] = (float(np.median(run_widths(window < 0.5))),
                                         float(window.mean()))
    finally:
        scene.interactive, scene.zoom = False, 1.0
    (w1, t1), (w2, t2) = widths[False, 1.0], widths[False, 2.0]
    assert abs(w1 - w2) <= 0.5 and abs(t1 - t2) <= 0.03, widths
    assert widths[True, 2.0][0] >= 1.5 * w1, widths


def test_surface_render_is_deterministic_and_differs_from_screen(scene):
    scene.set_mesh("spring")
    scene.rotation, scene.light = (20.0, 15.0), (35.0, 30.0)
    scene.uv, scene.direction = "surface", "curvature"
    a = scene.render()
    b = scene.render()
    scene.uv = "screen"
    c = scene.render()
    assert a.tobytes() == b.tobytes()
    assert np.abs(a.astype(int) - c.astype(int)).mean() > 5


def test_cli_flat_or_degenerate_meshes_render_without_a_note(tmp_path, capsys):
    """A triangle beside a degenerate face is a plane: it is hatched along the vertical,
    the field a plane gets, and nothing is wrong to note (it printed "curvature cannot
    be estimated" before, as for a sphere)."""
    from tamgen.cli import main

    obj = tmp_path / "tri.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 2\n")
    out = tmp_path / "tri.png"
    with pytest.raises(SystemExit) as exit_:
        main(["render", str(obj), "--uv", "surface", "--size", "160x120", "-o", str(out)])
    assert exit_.value.code == 0
    assert "cannot be estimated" not in capsys.readouterr().err
    assert out.is_file()


def test_a_mesh_of_degenerate_faces_alone_is_not_estimated():
    """The fixed direction is taken, and the scene's note printed, only where there is no
    surface to estimate anything on: every face degenerate."""
    from tamgen.render.surface.direction_field import DEFAULT_DIRECTION, direction_field

    pos = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [3.0, 0.0, 0.0]])
    field = direction_field(pos, np.tile([0.0, 0.0, 1.0], (4, 1)), np.array([[0, 1, 2], [1, 2, 3]]))
    assert not field.estimated
    assert np.allclose(np.abs(field.directions @ np.array(DEFAULT_DIRECTION)), 1.0)


@pytest.mark.parametrize("bad", ["0,0,0", "up", "1,2"])
def test_cli_bad_direction_is_one_line_exit_2(tmp_path, capsys, bad):
    from tamgen.cli import main

    with pytest.raises(SystemExit) as exit_:
        main(["render", "cross", "--uv", "surface", f"--direction={bad}", "-o",
              str(tmp_path / "x.png")])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--direction" in err
    assert "'along'" in err  # the message names every choice
    assert not (tmp_path / "x.png").exists()


def test_cli_direction_along_hatches_the_spring_along_its_wire(tmp_path):
    """--direction along: the coil's front, where the wire runs across the frame, is
    hatched across the frame (along the wire); by default, around the wire."""
    from PIL import Image

    from tamgen.cli import main

    angles = {}
    for direction in ("curvature", "along"):
        out = tmp_path / f"{direction}.png"
        with pytest.raises(SystemExit) as exit_:
            main(["render", "spring", "--uv", "surface", "--direction", direction,
                  "--rotate", "0,0", "--light", "180,0", "--ambient", "0.7",
                  "--no-silhouettes", "--tam", "ink", "-q", "-o", str(out)])
        assert exit_.value.code == 0
        gray = np.asarray(Image.open(out).convert("L"), float)
        # The front of the middle coil, inside the wire.
        angles[direction] = stroke_angle(gray[392:416, 452:572])
    assert angle_off(angles["along"], 0.0) <= 20.0, angles
    assert angle_off(angles["curvature"], 90.0) <= 20.0, angles


def test_cli_surface_with_tiles(tmp_path, capsys):
    from PIL import Image

    from tamgen.cli import main

    out = tmp_path / "s.png"
    with pytest.raises(SystemExit) as exit_:
        main(["render", "cc-cube", "--uv", "surface", "--direction", "0,1,0", "--tiles", "4",
              "--size", "200x150", "-q", "-o", str(out)])
    assert exit_.value.code == 0
    img = np.asarray(Image.open(out))
    assert img.shape == (150, 200, 3) and img.std() > 10


def test_viewer_key_toggles_screen_and_surface(capsys):
    from tamgen.render import Scene
    from tamgen.render.app.window import toggle_surface

    with Scene(width=160, height=120) as s:
        s.set_mesh("cross")
        s.set_pack("pencil")
        screen = s.render()
        toggle_surface(s)
        assert s.uv == "surface" and s.surface_map().from_cache in (True, False)
        surface = s.render()
        assert np.abs(surface.astype(int) - screen.astype(int)).mean() > 3
        toggle_surface(s)
        assert s.uv == "screen"
        assert s.render().tobytes() == screen.tobytes()
    assert "surface texture coordinates" in capsys.readouterr().err
