"""Normals that respect the mesh: smoothing angle, flat/smooth, winding repair, two-sided
lighting and per-pixel toon shading.  Rendered for real and judged on pixels."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from test_render_helpers import luminance, sphere

W, H = 480, 360
CUBE_VIEW = {"rotation": (35.0, 30.0), "light": (-40.0, 50.0)}  # three faces, three tones


def darkness(img: np.ndarray) -> np.ndarray:
    return 1.0 - luminance(img) / 255.0


def cube_face_masks(width: int, height: int, yaw: float, pitch: float) -> list[np.ndarray]:
    """Pixel masks of the visible faces of the unit-radius cube, projected by hand."""
    from skimage.draw import polygon
    from tamgen.render import camera

    mv, proj, eye, _ = camera.view_setup(width, height, yaw, pitch, 1.0)
    s = 1.0 / np.sqrt(3.0)  # a cube centred and scaled into the unit sphere
    masks = []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            n = np.zeros(3)
            n[axis] = sign
            if n @ (eye - n * s) <= 0:
                continue
            u, v = np.eye(3)[(axis + 1) % 3], np.eye(3)[(axis + 2) % 3]
            corners = []
            for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                c = proj @ (mv @ np.r_[s * (n + a * u + b * v), 1.0])
                corners.append(((c[0] / c[3] * 0.5 + 0.5) * width,
                                (0.5 - c[1] / c[3] * 0.5) * height))
            corners = np.array(corners)
            mask = np.zeros((height, width), bool)
            rr, cc = polygon(corners[:, 1], corners[:, 0], (height, width))
            mask[rr, cc] = True
            masks.append(mask)
    return masks


@pytest.fixture(scope="module")
def cube_stl(tmp_path_factory):
    import trimesh

    path = tmp_path_factory.mktemp("stl") / "cube.stl"
    trimesh.creation.box().export(path)
    return path


def _scene(width=W, height=H, **attrs):
    from tamgen.render import Scene

    sc = Scene(width=width, height=height)
    for key, value in attrs.items():
        setattr(sc, key, value)
    return sc


def test_stl_cube_splits_into_flat_faces(cube_stl):
    from tamgen.render.mesh.meshes import resolve_mesh
    from tamgen.render.mesh.normals import shading_mesh

    data = resolve_mesh(str(cube_stl))
    assert len(data.positions) == 8  # STL shares the corners after reading
    split = shading_mesh(data)
    assert len(split.positions) == 24 and split.n_faces == 12
    face_n = np.cross(*(split.positions[split.faces[:, k]] - split.positions[split.faces[:, 0]]
                        for k in (1, 2)))
    face_n /= np.linalg.norm(face_n, axis=1, keepdims=True)
    for k in range(3):  # every corner has its face's normal
        assert np.allclose(split.normals[split.faces[:, k]], face_n, atol=1e-5)
    assert len(shading_mesh(data, 180.0).positions) == 8
    assert len(shading_mesh(data, 89.0).positions) == 24
    assert len(shading_mesh(data, 91.0).positions) == 8


@pytest.mark.parametrize("mode", ["sketch", "lambert"])
def test_stl_cube_has_three_even_faces_of_three_tones(cube_stl, mode):
    from scipy import ndimage

    sc = _scene(mode=mode, silhouettes=False, **CUBE_VIEW)
    sc.set_mesh(str(cube_stl))
    masks = cube_face_masks(W, H, *CUBE_VIEW["rotation"])
    assert len(masks) == 3
    inners = [ndimage.binary_erosion(m, iterations=30) for m in masks]  # clear of blurred edges
    assert min(m.sum() for m in inners) > 2000
    means, spreads = {}, {}
    for angle in (None, 180.0):
        sc.smooth_angle = angle
        dark = darkness(sc.render())
        blurred = ndimage.gaussian_filter(dark, 10)
        means[angle] = np.sort([dark[m].mean() for m in inners])
        spreads[angle] = np.array([blurred[m].std() for m in inners])
    sc.release()
    assert np.diff(means[None]).min() > 0.1, means  # three different tones
    # Each even: what varies inside a face is the hatching's own grain, not the light.
    assert spreads[None].max() < (0.05 if mode == "sketch" else 0.005), spreads
    assert (spreads[None] < 0.5 * spreads[180.0]).all(), spreads


@pytest.mark.parametrize("mode, tone, limit", [("sketch", "threshold", 0.5),
                                               ("sketch", "blend", 0.5),
                                               ("lambert", "threshold", 0.05)])
def test_flat_faces_have_half_the_tone_gradient_of_smooth(cube_stl, mode, tone, limit):
    """After a 10 px blur, the median tone gradient inside the cube: default vs --smooth.

    Lambert shows the light alone: flat faces have none.  In sketch mode the
    blurred hatching keeps the pack's own grain, which the normals cannot
    change: Praun's blend keeps the least of it (0.25 of the smooth gradient);
    threshold mode's crisp strokes keep more, 0.47 with the even stroke order
    of tamgen/stroke_order.py (0.58 with the stratified random order it replaced).
    """
    from scipy import ndimage

    sc = _scene(mode=mode, silhouettes=False, tone=tone, **CUBE_VIEW)
    sc.set_mesh(str(cube_stl))
    inside = np.zeros((H, W), bool)
    for mask in cube_face_masks(W, H, *CUBE_VIEW["rotation"]):
        # Three blur widths from the face's edges: the blurred step does not reach.
        inside |= ndimage.binary_erosion(mask, iterations=30)
    assert inside.sum() > 10000
    median = {}
    for angle in (None, 180.0):
        sc.smooth_angle = angle
        blurred = ndimage.gaussian_filter(darkness(sc.render()), 10)
        gy, gx = np.gradient(blurred)
        median[angle] = np.median(np.hypot(gx, gy)[inside])
    sc.release()
    assert median[180.0] > 0
    assert median[None] <= limit * median[180.0], median


def test_sphere_stays_smooth(tmp_path):
    path = tmp_path / "ball.stl"
    sphere(3).export(path)
    sc = _scene(width=160, height=120, light=(60.0, 20.0))
    sc.set_mesh(str(path))
    images = {}
    for mode in ("sketch", "toon"):
        sc.mode = mode
        for angle in (None, 180.0, 0.0):
            sc.smooth_angle = angle
            images[mode, angle] = sc.render()
        # The default smoothing angle splits nothing on a sphere: the very same pixels.
        assert np.array_equal(images[mode, None], images[mode, 180.0])
        assert not np.array_equal(images[mode, None], images[mode, 0.0])
    sc.smooth_angle = None
    assert len(sc.shaded_mesh.positions) == len(sc.mesh.positions)
    sc.release()


def test_files_own_normals_are_kept_unless_an_angle_is_asked_for(tmp_path):
    import trimesh
    from tamgen.render.mesh.meshes import resolve_mesh
    from tamgen.render.mesh.normals import shading_mesh

    box = trimesh.creation.box()
    # Smooth normals written into the file, as a modeller does for a rounded look.
    smooth = box.vertices / np.linalg.norm(box.vertices, axis=1, keepdims=True)
    rounded = trimesh.Trimesh(box.vertices, box.faces, vertex_normals=smooth, process=False)
    path = tmp_path / "rounded.ply"
    rounded.export(path, vertex_normal=True)
    data = resolve_mesh(str(path))
    assert data.normals_given is not None and data.normals_given.all()
    assert np.allclose(data.normals, smooth, atol=1e-5)
    assert shading_mesh(data) is data
    assert len(shading_mesh(data, 30.0).positions) == 24


def test_file_normals_against_the_winding_are_turned(tmp_path):
    import trimesh
    from tamgen.render.mesh.meshes import resolve_mesh

    ball = sphere(2)
    inward = trimesh.Trimesh(ball.vertices, ball.faces, vertex_normals=-ball.vertex_normals,
                             process=False)
    path = tmp_path / "inward.ply"
    inward.export(path, vertex_normal=True)
    data = resolve_mesh(str(path))
    assert data.normals_given.all()
    assert (np.einsum("ij,ij->i", data.normals, data.positions) > 0.9).all()


def test_face_colours_and_uvs_survive_the_split():
    import trimesh
    from tamgen.render.mesh.meshes import resolve_mesh
    from tamgen.render.mesh.normals import shading_mesh

    box = trimesh.creation.box()
    rgb = np.array([[255, 0, 0, 255], [0, 255, 0, 255], [0, 0, 255, 255]] * 4, np.uint8)
    box.visual.face_colors = rgb
    data = resolve_mesh(box)
    split = shading_mesh(data)
    want = rgb[:, :3] / 255.0
    for k in range(3):
        assert np.allclose(split.colors[split.faces[:, k]], want)
    uv_mesh = sphere(2)
    uv = np.stack([uv_mesh.vertices[:, 0], uv_mesh.vertices[:, 1]], 1) * 0.5 + 0.5
    uv_mesh.visual = trimesh.visual.TextureVisuals(uv=uv)
    data = resolve_mesh(uv_mesh)
    split = shading_mesh(data, 0.0)  # flat: every corner a vertex of its own
    assert np.allclose(split.uv[split.faces], data.uv[data.faces.astype(np.int64)])
    assert np.allclose(split.positions[split.faces],
                       data.positions[data.faces.astype(np.int64)])


def test_silhouettes_use_the_welded_mesh_whatever_the_normals(cube_stl):
    sc = _scene(width=200, height=150, **CUBE_VIEW)
    sc.set_mesh(str(cube_stl))
    counts = set()
    for angle in (None, 0.0, 180.0):
        sc.smooth_angle = angle
        sc.render()
        counts.add(sc.last_line_count)
    assert counts == {6}  # the cube's outline: six edges in every case
    assert sc.edges.n_edges == 18 and len(sc.edges.boundary) == 0
    sc.release()


def _torus():
    import trimesh

    return trimesh.creation.torus(1.0, 0.4, major_sections=48, minor_sections=24)


@pytest.mark.parametrize("mode", ["sketch", "toon"])
def test_inside_out_torus_renders_like_the_right_one(tmp_path, mode):
    from tamgen.render.errors import MeshWarning

    right, wrong = _torus(), _torus()
    wrong.invert()
    assert wrong.volume < 0
    right.export(tmp_path / "right.stl")
    wrong.export(tmp_path / "wrong.stl")
    sc = _scene(width=240, height=180, mode=mode, rotation=(10.0, 40.0))
    sc.set_mesh(str(tmp_path / "right.stl"))
    good = sc.render()
    with pytest.warns(MeshWarning, match="inside out .*flipped its faces"):
        sc.set_mesh(str(tmp_path / "wrong.stl"))
    fixed = sc.render()
    sc.release()
    assert abs(darkness(fixed).mean() - darkness(good).mean()) < 0.05
    assert np.abs(fixed.astype(int) - good.astype(int)).mean() < 2.0


def test_open_inside_out_mesh_is_lit_from_the_viewers_side():
    """Not closed, so not flipped: two-sided lighting has to make it right."""
    import trimesh
    from tamgen.render.errors import MeshWarning

    torus = _torus()
    keep = torus.triangles_center[:, 0] < 1.0  # cut a piece off one side: an open scan
    right = trimesh.Trimesh(torus.vertices, torus.faces[keep], process=False)
    wrong = trimesh.Trimesh(torus.vertices, torus.faces[keep][:, ::-1], process=False)
    sc = _scene(width=240, height=180, rotation=(0.0, 50.0), silhouettes=False)
    results = {}
    for mode in ("sketch", "toon"):
        for per_pixel in (False, True):
            sc.mode, sc.per_pixel = mode, per_pixel
            sc.set_mesh(right)
            a = darkness(sc.render())
            with warnings.catch_warnings():
                warnings.simplefilter("error", MeshWarning)  # an open mesh is not "repaired"
                sc.set_mesh(wrong)
            b = darkness(sc.render())
            results[mode, per_pixel] = (a.mean(), b.mean())
            assert abs(a.mean() - b.mean()) < 0.05, (mode, per_pixel, a.mean(), b.mean())
    sc.release()


@pytest.mark.parametrize("mode, tone, colored", [
    ("sketch", "threshold", False), ("sketch", "blend", False), ("sketch", "threshold", True),
    ("sketch", "blend", True), ("toon", "threshold", False)])
@pytest.mark.parametrize("per_pixel", [False, True])
def test_single_sided_sheet_seen_from_behind_is_lit(mode, tone, colored, per_pixel):
    import trimesh

    sheet = trimesh.Trimesh([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]],
                            [[0, 1, 2], [0, 2, 3]]).subdivide().subdivide()
    if colored:  # vertex colours modulate the tone (a per-fragment tone path)
        sheet.visual.vertex_colors = np.tile([200, 200, 200, 255], (len(sheet.vertices), 1))
    sc = _scene(width=160, height=120, mode=mode, tone=tone, per_pixel=per_pixel,
                silhouettes=False, light=(0.0, 0.0), ambient=0.1)
    if mode == "toon":
        sc.ramp = ["black", "white"]
    sc.set_mesh(sheet)
    tone = {}
    for yaw in (0.0, 180.0):  # its front faces the viewer, then its back
        sc.rotation = (yaw, 0.0)
        img = sc.render()
        inner = np.zeros(img.shape[:2], bool)
        inner[30:90, 50:110] = True
        tone[yaw] = darkness(img)[inner].mean()
    sc.release()
    assert abs(tone[0.0] - tone[180.0]) < 0.02, tone
    assert tone[180.0] < 0.5  # lit, not the unlit ambient tone


def _terminator(img: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows and columns of the first lit pixel right of the shadow, central rows only."""
    lit = (img == 255).all(axis=2)
    shadow = (img == 0).all(axis=2)
    ys, xs = [], []
    for y in range(img.shape[0]):
        lit_x, dark_x = np.flatnonzero(lit[y]), np.flatnonzero(shadow[y])
        if len(lit_x) > 2 and len(dark_x) > 2 and lit_x.min() > dark_x.min():
            ys.append(y)
            xs.append(lit_x.min())
    ys, xs = np.array(ys, float), np.array(xs, float)
    n = len(ys)
    central = slice(n // 6, n - n // 6)  # away from where the boundary meets the outline
    return ys[central], xs[central]


def test_toon_per_pixel_shadow_edge_follows_a_smooth_curve():
    import trimesh
    from tamgen.render import Scene

    sc = Scene(width=400, height=400, samples=0)
    sc.set_mesh(trimesh.creation.icosphere(subdivisions=1))  # 80 big triangles
    sc.mode, sc.rotation, sc.light = "toon", (10.0, 5.0), (70.0, 10.0)
    sc.ramp, sc.silhouettes, sc.background = ["black", "white"], False, "red"
    roughness = {}
    for per_pixel in (False, True):
        sc.per_pixel = per_pixel
        ys, xs = _terminator(sc.render())
        assert len(ys) > 150
        fit = np.polyval(np.polyfit(ys, xs, 4), ys)
        roughness[per_pixel] = np.sqrt(np.mean((xs - fit) ** 2))
    sc.release()
    # Per vertex the boundary is a polyline bent at the triangle edges.
    assert roughness[True] <= 0.5 * roughness[False], roughness


def test_smooth_angle_outside_0_180_is_refused():
    from tamgen.render.errors import RenderError

    sc = _scene(width=32, height=32)
    sc.set_mesh(sphere(1))
    for bad in (-1.0, 180.5, float("nan"), "wide"):
        # Refused where it is set (issue 24), not at the next render().
        with pytest.raises(RenderError, match="smooth_angle"):
            sc.smooth_angle = bad
        assert sc.smooth_angle is None
    sc.render()
    sc.release()


def test_cli_smoothing_options(capsys, tmp_path, cube_stl):
    from PIL import Image
    from test_render_cli import run

    outs = {}
    for flags in ((), ("--smooth",), ("--flat",), ("--smooth-angle", "120")):
        out = tmp_path / f"cube{len(outs)}.png"
        code, _, err = run(capsys, "render", str(cube_stl), "--size", "96x72",
                           "--rotate", "35,30", "--light=-40,50", "-o", str(out), "-q", *flags)
        assert code == 0, err
        outs[flags] = np.asarray(Image.open(out))
    assert np.array_equal(outs[()], outs[("--flat",)])
    assert np.array_equal(outs[("--smooth",)], outs[("--smooth-angle", "120")])
    assert not np.array_equal(outs[()], outs[("--smooth",)])


@pytest.mark.parametrize("args, match", [
    (("--smooth-angle", "200"), "smooth angle 200 is outside 0..180 degrees"),
    (("--smooth-angle=-5",), "smooth angle -5 is outside 0..180"),
    (("--smooth-angle", "wide"), "not a number of degrees"),
    (("--flat", "--smooth"), "--flat and --smooth contradict each other"),
    (("--smooth-angle", "40", "--flat"), "--smooth-angle and --flat contradict"),
])
def test_cli_refuses_bad_smoothing_in_one_line(capsys, tmp_path, args, match):
    from test_render_cli import run

    out = tmp_path / "x.png"
    code, _, err = run(capsys, "render", "--size", "32x32", "-o", str(out), *args)
    assert code == 2
    assert err.count("\n") == 1 and match in err and "Traceback" not in err
    assert not out.exists()


def test_cli_notes_a_flipped_mesh(capsys, tmp_path):
    from test_render_cli import run

    wrong = _torus()
    wrong.invert()
    wrong.export(tmp_path / "wrong.stl")
    code, _, err = run(capsys, "render", str(tmp_path / "wrong.stl"), "--mode", "toon",
                       "--size", "48x48", "-o", str(tmp_path / "t.png"), "-q")
    assert code == 0
    assert err == ("note: wrong.stl is inside out (negative volume); flipped its "
                   "faces to face outward\n")


def test_split_is_deterministic_and_leaves_the_input_alone():
    from tamgen.render.mesh.meshes import resolve_mesh
    from tamgen.render.mesh.normals import shading_mesh

    data = resolve_mesh("goblet")
    before = data.positions.copy(), data.normals.copy(), data.faces.copy()
    a, b = shading_mesh(data, 30.0), shading_mesh(data, 30.0)
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.faces, b.faces)
    assert np.array_equal(a.normals, b.normals)
    assert all(np.array_equal(x, y) for x, y in
               zip(before, (data.positions, data.normals, data.faces)))


@pytest.mark.parametrize("sections, side_fans", [(12, 1), (11, 2)])
def test_edges_at_exactly_the_smoothing_angle_stay_smooth(sections, side_fans):
    """A 12-sided cylinder turns exactly 30 degrees a facet: smooth whatever the rounding."""
    import trimesh
    from tamgen.render.mesh.meshes import resolve_mesh
    from tamgen.render.mesh.normals import shading_mesh

    tube = trimesh.creation.cylinder(radius=1.0, height=2.0, sections=sections)
    tube.apply_transform(trimesh.transformations.rotation_matrix(0.7, (0.3, 0.8, 0.5)))
    tube.apply_translation((3.3, -1.7, 12.1))
    data = resolve_mesh(tube)
    rim = 2 * sections  # plus two cap centres; each rim vertex: one cap fan and the side
    assert len(shading_mesh(data).positions) == 2 + rim * (1 + side_fans)


def test_view_key_n_cycles_asked_flat_and_smooth():
    from tamgen.render.app.window import next_normals

    seen, angle = [], None
    for _ in range(4):
        angle = next_normals(angle, None)
        seen.append(angle)
    assert seen == [0.0, 180.0, None, 0.0]
    assert [next_normals(a, 45.0) for a in (45.0, 0.0, 180.0)] == [0.0, 180.0, 45.0]
    assert next_normals(0.0, 0.0) == 180.0 and next_normals(180.0, 0.0) == 0.0


def test_components_are_numbered_as_scipy_numbers_them():
    # The fans and shells were labelled by scipy.sparse.csgraph; the labels order the
    # split vertices, so the numpy version must give the very same numbers.
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from tamgen.render.mesh.normals import _components

    rng = np.random.default_rng(5)
    for trial in range(200):
        n = int(rng.integers(1, 300))
        if trial % 3 == 0:  # a long chain in shuffled order: the worst case for hooking
            order = rng.permutation(n)
            a, b = order[:-1], order[1:]
        else:
            m = int(rng.integers(0, 2 * n))
            a, b = rng.integers(0, n, m), rng.integers(0, n, m)
        graph = coo_matrix((np.ones(len(a), np.int8), (a, b)), shape=(n, n)).tocsr()
        expected = connected_components(graph, directed=False)[1]
        assert np.array_equal(_components(n, a, b), expected), trial
