"""Drawing surface hatching: one pass per face, crisp patch borders, no traces along edges."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture(scope="module")
def scene():
    from tamgen.render import Scene

    s = Scene(width=512, height=384)
    s.set_pack("pencil")
    s.silhouettes = False
    s.uv = "surface"
    yield s
    s.release()


@pytest.fixture(scope="module")
def single_sampled():
    """Each pixel one face's (no multisample resolve mixing two faces' layers)."""
    from tamgen.render import Scene

    s = Scene(width=512, height=384, samples=0)
    s.set_pack("pencil")
    s.silhouettes = False
    s.uv = "surface"
    yield s
    s.release()


def _model_pixels(scene) -> tuple[np.ndarray, np.ndarray]:
    """(grey frame 0..1, mask of the pixels the model covers)."""
    from tamgen.render.svg.patch_buffers import dominant_patch

    img = scene.render()[..., 0].astype(float) / 255.0
    face, _ = dominant_patch(scene, scene.surface_map())
    return img, face >= 0


@pytest.mark.parametrize("tone", ["threshold", "blend"])
@pytest.mark.parametrize("model", ["cc-cube", "vw"])
def test_a_fully_lit_surface_is_blank_paper_along_every_patch_border(scene, model, tone):
    """Every pixel shows a whole layer: no grey traces where layers meet (they were the
    weights of a pass that was not drawn) and no seam along the mesh's edges."""
    scene.set_mesh(model)
    scene.tone, scene.ambient = tone, 1.0          # intensity 1 everywhere: paper
    try:
        img, on = _model_pixels(scene)
    finally:
        scene.ambient = 0.1
    # Pixels whose neighbourhood is entirely model (the silhouette's anti-aliasing aside).
    inner = on.copy()
    for axis in (0, 1):
        for step in (-1, 1):
            inner &= np.roll(on, step, axis=axis)
    assert inner.sum() > 5000
    assert img[inner].min() >= 254.0 / 255.0, np.sort(img[inner])[:10]


def _one_layer_frames(scene) -> list[np.ndarray]:
    """The frame drawn with every face showing its k-th layer only, k = 0, 1, 2."""
    import dataclasses

    from tamgen.render.surface.draw import SurfaceDraw

    drawn = scene.sketch._surface
    frames = []
    try:
        for k in range(3):
            d = np.ones_like(drawn.map.distance)
            d[:, :, k] = 0.0
            scene.sketch._surface = SurfaceDraw(
                scene.ctx, dataclasses.replace(drawn.map, distance=d), drawn.corner_normals)
            frames.append(scene.render()[..., 0].astype(int))
            scene.sketch._surface.release()
    finally:
        scene.sketch._surface = drawn
    return frames


@pytest.mark.parametrize("tone", ["threshold", "blend"])
@pytest.mark.parametrize("model", ["goblet", "cc-cube"])
def test_every_pixel_shows_one_whole_layer_but_a_narrow_handover(single_sampled, model, tone):
    """No cross-fade of two hatchings (grey mush, ghosted strokes): a pixel is the pixel
    one of its face's patch layers gives alone, so strokes stay crisp at borders and the
    tone is each layer's own, except in the 1-2 px handover along a border, where it lies
    between two layers' pixels.  (The cross-fade this replaced spanned about 15 px.)"""
    scene = single_sampled
    scene.set_mesh(model)
    scene.tone = tone
    scene.rotation, scene.light = (20.0, 15.0), (30.0, 30.0)
    frame = scene.render()[..., 0].astype(int)
    alone = np.stack(_one_layer_frames(scene))
    off = np.abs(frame[None] - alone).min(axis=0)
    on = (alone.max(axis=0) - alone.min(axis=0)) > 2              # where layers differ
    assert on.sum() > 3000                           # borders really cross the view
    assert np.mean(off[on] > 2) < 0.06, np.mean(off[on] > 2)
    between = (frame >= alone.min(axis=0) - 2) & (frame <= alone.max(axis=0) + 2)
    assert between.mean() > 0.999
    # The frame takes from more than one layer: each shows where its patch is nearest.
    shares = [np.mean(np.abs(frame - a)[on] <= 2) for a in alone]
    assert sorted(shares)[-2] > 0.1, shares
    # The handover is narrow: pixels showing no single layer have one within 2 px.
    whole = (off <= 2) | ~on
    near_whole = np.zeros_like(whole)
    for dy in range(-2, 3):
        for dx in range(-2, 3):
            if (dy, dx) != (0, 0):
                near_whole |= np.roll(np.roll(whole, dy, 0), dx, 1)
    assert (~whole & ~near_whole).sum() <= 0.002 * on.sum()


@pytest.mark.parametrize("model", ["goblet", "cc-cube", "cross"])
def test_dropped_layers_can_never_win_anywhere_on_their_face(model):
    """visible_layers keeps every layer that is the nearest at some point of a face, so
    drawing only those changes no pixel; and the fraying moves borders without tearing
    them (a patch keeps the same distance at a corner in every face)."""
    from tamgen.render.surface.layers import FRAY_AMPLITUDE, fray, visible_layers
    from tamgen.render.surface.mapping import surface_map, weld

    smap = surface_map(model, use_cache=False)
    mesh = smap.mesh
    d = fray(smap.distance, smap.patch, mesh.positions[mesh.faces])
    assert np.abs(d - smap.distance).max() <= 2.0 * FRAY_AMPLITUDE + 1e-9
    patch = smap.patch
    order, count = visible_layers(d, patch)
    assert ((count >= 1) & (count <= 3)).all()
    assert (np.sort(order, axis=1) == np.arange(3)).all()
    n_face = len(d)
    rng = np.random.default_rng(0)
    bary = rng.dirichlet(np.ones(3), size=64)                         # points in a face
    bary = np.concatenate([bary, np.eye(3), np.full((1, 3), 1 / 3)])  # corners, centre
    at = np.einsum("pc,fcl->fpl", bary, d)                            # (F, P, L)
    kept = np.zeros((n_face, 3), bool)
    np.put_along_axis(kept, order, np.arange(3) < count[:, None], axis=1)
    first = np.zeros((n_face, 3), bool)                               # not a repeated patch
    for k in range(3):
        first[:, k] = ~(patch[:, :k] == patch[:, k:k + 1]).any(axis=1)
    dropped = first & ~kept
    best_kept = np.where(kept[:, None, :], at, np.inf).min(axis=2)   # (F, P)
    margin = at - best_kept[:, :, None]
    assert (margin[np.broadcast_to(dropped[:, None, :], margin.shape)] >= -1e-9).all()
    assert np.mean(count == 1) > 0.3                   # most faces need no choice at all
    # The fraying is a function of the position and the patch: every face sharing a
    # corner moves a patch's distance there by the same amount (no seams at edges).
    _, faces, _, _ = weld(mesh.positions, mesh.faces, mesh.normals)
    key = faces[:, :, None] * (int(patch.max()) + 1) + patch[:, None, :]   # (F, 3, L)
    shift = (d - smap.distance).reshape(-1)
    key = key.reshape(-1)
    sort = np.argsort(key, kind="stable")
    key, shift = key[sort], shift[sort]
    same = key[1:] == key[:-1]
    assert same.sum() > len(key) // 2
    assert np.abs(shift[1:] - shift[:-1])[same].max() < 1e-9


def test_faces_are_drawn_once_grouped_by_layer_count(scene):
    scene.set_mesh("goblet")
    scene.tone = "threshold"
    scene.render()
    draw = scene.sketch._surface
    assert draw is not None
    counts = [layers for layers, _, _ in draw.groups]
    assert counts == sorted(counts) and len(set(counts)) == len(counts)
    total = sum(n for _, _, n in draw.groups)
    assert total == 3 * len(draw.map.mesh.faces)                      # each face once
    firsts = [first for _, first, _ in draw.groups]
    ends = [first + n for _, first, n in draw.groups]
    assert firsts[0] == 0 and firsts[1:] == ends[:-1]
    assert draw.n_vertices < total                                     # corners shared


def test_program_set_sets_each_variant_what_it_kept():
    from tamgen.render.gl.context import offscreen_context
    from tamgen.render.gl.program_set import ProgramSet

    ctx = offscreen_context()
    vert = """#version 330
uniform vec3 u_shared;
uniform float u_list[4];
in vec2 in_p;
out vec3 v;
void main() { v = u_shared * u_list[%s]; gl_Position = vec4(in_p, 0.0, 1.0); }"""
    frag = """#version 330
in vec3 v;
uniform float u_only;
out vec4 f;
void main() { f = vec4(v * %s, 1.0); }"""
    a = ctx.program(vertex_shader=vert % "3", fragment_shader=frag % "u_only")
    b = ctx.program(vertex_shader=vert % "0", fragment_shader=frag % "1.0")
    progs = ProgramSet([a, b])
    assert "u_only" in progs and "u_shared" in progs and "u_missing" not in progs
    progs["u_shared"].value = (1.0, 2.0, 3.0)
    progs["u_only"].value = 0.5
    progs["u_list"].value = (1.0, 2.0, 3.0, 4.0)
    assert a["u_shared"].value == b["u_shared"].value == (1.0, 2.0, 3.0)
    assert a["u_only"].value == 0.5 and "u_only" not in b
    assert a["u_list"].value[3] == 4.0
    assert progs["u_list"].array_length >= 1
    progs.release()


@pytest.mark.parametrize("model, mode, uv", [("goblet", "sketch", "surface"),
                                             ("x29", "sketch", "surface"),
                                             ("spring", "sketch", "surface"),
                                             ("goblet", "sketch", "screen"),
                                             ("x29", "lambert", "screen"),
                                             ("spring", "toon", "screen")])
def test_culling_the_back_of_a_closed_mesh_keeps_the_frame(scene, model, mode, uv,
                                                            monkeypatch):
    """Closed, outward-wound meshes skip their back faces (in surface mode about half of
    what was shaded before the near side covered it); the frame is the same, but for a few
    multisampled silhouette pixels where a back face's sliver had covered some samples, and
    a pixel or two where a crack between faces shows another hidden face than before."""
    import moderngl
    from tamgen.render.svg.patch_buffers import dominant_patch

    scene.set_mesh(model)
    scene.mode, scene.uv, scene.tone = mode, uv, "threshold"
    scene.rotation, scene.light = (20.0, 15.0), (30.0, 30.0)
    assert scene._mesh.topology.closed
    culled = scene.render().astype(int)
    ctx = scene.ctx
    enable_only = ctx.enable_only
    monkeypatch.setattr(ctx, "enable_only", lambda flags: enable_only(flags & ~moderngl.CULL_FACE))
    full = scene.render().astype(int)
    monkeypatch.undo()
    differ = (np.abs(culled - full) > 2).any(axis=-1)
    face, _ = dominant_patch(scene, scene.surface_map())
    outside = face < 0
    near_outside = outside.copy()
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            near_outside |= np.roll(np.roll(outside, dy, 0), dx, 1)
    assert differ.sum() <= 10
    assert (differ & ~near_outside).sum() <= 2


def _pinholes(frame: np.ndarray, background: tuple[int, int, int]) -> np.ndarray:
    """Pixels inside the model's outline that show some of the background (a crack).

    The hatching is grey, the background red: a pixel where even one of four samples
    missed every face is tinted.  The outline's own anti-aliased pixels are left out.
    """
    from scipy import ndimage

    img = frame.astype(int)
    model = ~(img == np.array(background)).all(axis=-1)
    inside = ndimage.binary_erosion(ndimage.binary_fill_holes(model), iterations=2)
    tinted = (img[..., 0] - img[..., 1]) > 30
    return inside & tinted


def _t_junction_crack(mesh, eye: np.ndarray, gap: float):
    """``mesh`` with the face most squarely facing ``eye`` split at a point moved ``gap``
    off one of its edges, which the neighbour across that edge does not share: a
    T-junction opened into a sliver crack."""
    import trimesh

    pos, faces = np.asarray(mesh.vertices, float), np.asarray(mesh.faces)
    centre = pos[faces].mean(axis=1)
    normal = np.asarray(mesh.face_normals)
    facing = np.einsum("fi,fi->f", normal, eye - centre) / np.linalg.norm(eye - centre, axis=1)
    f = int(np.argmax(facing))
    a, b, c = faces[f]
    m = 0.5 * (pos[a] + pos[b])
    m = m + gap * (pos[c] - m) / np.linalg.norm(pos[c] - m)
    k = len(pos)
    kept = np.delete(faces, f, axis=0)
    return trimesh.Trimesh(np.vstack([pos, m]), np.vstack([kept, [[a, k, c], [k, b, c]]]),
                           process=False)


@pytest.mark.parametrize("model", ["goblet", "cc-cube", "box"])
def test_no_pinholes_in_a_closed_surface_frame(scene, model, monkeypatch):
    """Refined (the box's 12 faces become hundreds) or not, grouped by layer count, every
    sample inside a closed mesh's outline is covered: no crack or pinhole between faces
    lets the background through (back faces are culled, so a crack would show it).  The
    check is shown to find a T-junction crack half a pixel wide."""
    import moderngl
    import trimesh
    from tamgen.render import camera

    mesh = trimesh.creation.box() if model == "box" else model
    red = (255, 0, 0)
    scene.mode, scene.uv, scene.tone = "sketch", "surface", "threshold"   # grey hatching
    scene.background = "#ff0000"
    try:
        for rotation in ((20.0, 15.0), (135.0, -30.0)):
            scene.set_mesh(mesh)
            scene.rotation = rotation
            assert scene._mesh.topology.closed
            frame = scene.render()
            holes = _pinholes(frame, red)
            assert holes.sum() == 0, np.argwhere(holes)[:10]
        # The control: the same check on a frame with a crack (back faces still culled).
        if model == "box":
            _, _, eye, _ = camera.view_setup(scene.width, scene.height, 20.0, 15.0, 1.0)
            fine = scene.surface_map().mesh
            cracked = _t_junction_crack(trimesh.Trimesh(fine.positions, fine.faces,
                                                        process=False), eye, gap=0.003)
            scene.set_mesh(cracked)
            scene.rotation = (20.0, 15.0)
            enable_only = scene.ctx.enable_only
            monkeypatch.setattr(scene.ctx, "enable_only",
                                lambda flags: enable_only(flags | moderngl.CULL_FACE))
            assert _pinholes(scene.render(), red).sum() >= 3
    finally:
        scene.background = None
        scene.rotation = (20.0, 15.0)


@pytest.mark.parametrize("compiled", [False, True])
def test_shared_corners_are_found_exactly_on_both_paths(compiled, monkeypatch):
    """unique_rows (the draw's shared vertices): every row maps back to itself bit for bit
    (with -0.0 and 0.0 one value), and the distinct rows are exactly np.unique's, on the
    numpy path and on the compiled one big meshes take."""
    from tamgen.render.surface import draw

    rng = np.random.default_rng(3)
    base = rng.standard_normal((5000, 7)).astype(np.float32)
    rows = base[rng.integers(0, len(base), 20000)]
    rows[:50, 0], rows[50:100, 0] = -0.0, 0.0
    monkeypatch.setattr(draw, "_COMPILED_DEDUP_ROWS", 1 if compiled else 10**9)
    unique, inverse = draw.unique_rows(rows)
    same = rows + np.float32(0.0)
    assert unique[inverse].view(np.uint32).tobytes() == same.view(np.uint32).tobytes()
    assert len(unique) == len(np.unique(same, axis=0))


@pytest.mark.parametrize("compiled", [False, True])
def test_corners_alike_in_all_they_carry_share_one_vertex(compiled, monkeypatch):
    """surface_vertices: two triangle corners share a vertex exactly when every column
    they carry is alike, also where the mesh repeats a vertex (an STL's triangles each
    have their own three), on the numpy path and on the compiled one big meshes take."""
    import trimesh
    from tamgen.render.surface import draw
    from tamgen.render.surface.mapping import surface_map

    box = trimesh.creation.box()
    box.unmerge_vertices()                               # 36 vertices for 12 triangles
    smap = surface_map(trimesh.Trimesh(box.vertices, box.faces, process=False),
                       use_cache=False)
    positions = smap.mesh.positions
    assert len(np.unique(positions, axis=0)) < len(positions)    # the repeats survive
    monkeypatch.setattr(draw, "_COMPILED_DEDUP_ROWS", 1 if compiled else 10**9)
    verts = draw.surface_vertices(smap)
    corner_rows = np.hstack([verts.columns[k][verts.index] for k in verts.columns])
    assert list(verts.columns)[:4] == ["in_position", "in_normal", "in_uv", "in_color"]
    assert len(np.unique(corner_rows.view(np.uint32), axis=0)) == verts.n_vertices
    corners = smap.mesh.faces[verts.face].reshape(-1)
    assert verts.columns["in_position"][verts.index].tobytes() == \
        (positions[corners].astype(np.float32) + np.float32(0.0)).tobytes()


def test_the_speed_settings_vertex_stage_level_is_the_per_pixel_one(monkeypatch):
    """Interactive frames on llvmpipe (the speed setting) take the level across the
    strokes from the vertex stage for faces of one layer (SURFACE_VERTEX_LOD).  At a
    grazing angle, where that level matters (the rounded cube's top face, seen along
    its strokes), it draws what the per-pixel level draws, far closer than the frame
    drawn at GL's own isotropic level (the footprint along the strokes not discounted),
    and at the same tone."""
    from tamgen.render import Scene
    from tamgen.render.surface import draw

    def frame(vertex_lod: bool, max_anisotropy: float) -> np.ndarray:
        monkeypatch.setattr(draw, "VERTEX_LOD", vertex_lod)
        monkeypatch.setattr(draw, "MAX_ANISOTROPY", max_anisotropy)
        with Scene(512, 384) as scene:
            scene.interactive, scene.silhouettes = True, False
            scene.set_mesh("cc-cube")
            scene.set_pack("ink")
            scene.tone, scene.uv = "threshold", "surface"
            scene.rotation, scene.ambient, scene.light = (30.0, 12.0), 0.0, (0.0, 27.0)
            return scene.render().astype(np.float64) / 255.0

    vertex, pixel = frame(True, draw.MAX_ANISOTROPY), frame(False, draw.MAX_ANISOTROPY)
    isotropic = frame(True, 1.0)

    def mean_difference(a: np.ndarray, b: np.ndarray) -> float:
        return float(np.abs(a - b).max(axis=2).mean())

    assert mean_difference(vertex, pixel) < 0.25 * mean_difference(vertex, isotropic)
    assert abs(vertex.mean() - pixel.mean()) < 0.002
