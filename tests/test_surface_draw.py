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


def _model_pixels(scene) -> tuple[np.ndarray, np.ndarray]:
    """(grey frame 0..1, mask of the pixels the model covers)."""
    from tamgen.render.surface_buffers import dominant_patch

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


def _border_band(patch: np.ndarray, width: int) -> np.ndarray:
    """Pixels within ``width`` of a change of patch (both on the model)."""
    band = np.zeros(patch.shape, dtype=bool)
    for axis in (0, 1):
        change = (np.diff(patch, axis=axis) != 0)
        change &= (np.take(patch, range(1, patch.shape[axis]), axis=axis) >= 0)
        change &= (np.take(patch, range(patch.shape[axis] - 1), axis=axis) >= 0)
        pad = [(0, 0), (0, 0)]
        pad[axis] = (0, 1)
        band |= np.pad(change, pad)
    grown = band.copy()
    for _ in range(width):
        for axis in (0, 1):
            for step in (-1, 1):
                grown |= np.roll(band, step, axis=axis)
        band = grown.copy()
    return grown


@pytest.mark.parametrize("model", ["goblet", "vw"])
def test_patch_borders_keep_strokes_crisp_and_the_tone(scene, model):
    """Threshold hatching near patch borders is as crisp as inside a patch (no ghosted,
    cross-faded strokes: few pixels between ink and paper) and just as dark."""
    from tamgen.render.surface_buffers import dominant_patch

    scene.set_mesh(model)
    scene.tone = "threshold"
    scene.rotation, scene.light = (20.0, 15.0), (30.0, 30.0)
    img = scene.render()[..., 0].astype(float) / 255.0
    _, patch = dominant_patch(scene, scene.surface_map())
    on = patch >= 0
    inner = on & np.roll(on, 3, 0) & np.roll(on, -3, 0) & np.roll(on, 3, 1) & np.roll(on, -3, 1)
    band = _border_band(patch, 3) & inner
    interior = inner & ~_border_band(patch, 8)
    assert band.sum() > 2000 and interior.sum() > 2000

    def grey(mask: np.ndarray) -> float:
        v = img[mask]
        return float(np.mean((v > 0.25) & (v < 0.75)))

    assert grey(band) <= 1.25 * grey(interior) + 0.01, (grey(band), grey(interior))
    # The same darkness near borders as inside patches, where the light is alike:
    # compare within bands of the same lighting (rows of similar tone would need the
    # shading; the whole-model means differ only by where borders fall).
    assert abs(img[band].mean() - img[interior].mean()) <= 0.06


@pytest.mark.parametrize("model", ["goblet", "cc-cube", "cross"])
def test_dropped_layers_can_never_win_anywhere_on_their_face(model):
    """visible_layers keeps every layer whose score can be the best at some point of a
    face (whatever the border noise there), so drawing the rest changes no pixel."""
    from tamgen.render.surface import surface_map
    from tamgen.render.surface_layers import BORDER_NOISE, visible_layers

    smap = surface_map(model, use_cache=False)
    d, patch = smap.distance.astype(np.float64), smap.patch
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
    # A dropped layer trails the best kept one by more than the noise can make up.
    margin = at - best_kept[:, :, None]
    assert (margin[np.broadcast_to(dropped[:, None, :], margin.shape)]
            >= 2.0 * BORDER_NOISE - 1e-6).all()
    # And the test is tight enough to matter: most faces draw one layer.
    assert np.mean(count == 1) > 0.3


def test_faces_are_drawn_once_grouped_by_layer_count(scene):
    scene.set_mesh("goblet")
    scene.tone = "threshold"
    scene.render()
    draw = scene._surface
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
    from tamgen.render.context import offscreen_context
    from tamgen.render.program_set import ProgramSet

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
