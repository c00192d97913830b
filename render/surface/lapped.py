"""Lapped-texture surface coordinates (after Praun, Finkelstein, Hoppe, SIGGRAPH 2000).

The TAM tile is the patch texture.  Patches grow from random seed vertices
(a fixed seed) outwards over the surface, vertex by vertex in order of
distance along the mesh (multi-source Dijkstra), until every vertex is
within 1.5 patch radii of a seed; seeds are added, in a few rounds, where the
surface is still uncovered, so every connected component gets its own.  The
distance metric is stretched where the surface is strongly curved, so
patches stay small on thin stems and tubes and never wrap all the way around
them, and where the field turns within the surface, so a patch's one chart
never has to follow a right-angle turn.

Each patch is parametrised on its own region with a least-squares fit: the
texture's u axis follows the direction field (for a cross field, the arm
that the combing gives at the patch's seed, followed continuously outwards,
a quarter turn at a time where needed: see :func:`_path_turns`), v its perpendicular in the
tangent plane, at one uniform scale (one unit of uv = one model unit), i.e.
``sum_f w_f area_f (|grad u - d_f|^2 + |grad v - n_f x d_f|^2)`` is minimised
(``w_f`` how much the face's corners agree on the field's direction),
lightly pinned to the seed's tangent-plane projection so each patch keeps
its place.  Each chart is then turned and shifted to equal its neighbours'
along their borders (:func:`_align_patches`), so strokes run on across them.

Patches overlap where they meet: every face carries three layers (three
patches meet at a patch corner), with each one's distance at each corner
beyond the corner's nearest patch.  The shader turns those into blend
weights per pixel with a narrow smoothstep, so borders are soft and drawn
per pixel, and neighbouring faces agree on every weight along their shared
edge.  The distances are perturbed by a smooth per-patch noise so borders
are splotch-shaped rather than straight bisectors.  Neighbouring patches
are given different "colours" and Dijkstra is run once per colour, which
yields every vertex's nearest patch of each colour (hence its nearest
patches) in a few vectorised passes.  Edges much longer than the blend are
split first (render/mesh/refine.py), so a face never spans more than a patch
corner.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .direction_field import edge_list, face_geometry, mean_edge_length
from .sparse_solve import Multigrid, conjugate_gradient

# Patch radius on flat and gently curved parts, model units (the mesh fills the
# unit sphere).  A patch's chart is exact where the surface is flat and the field
# constant, and a patch border cuts every stroke it crosses, so patches are as
# large as the charts allow: 0.8 cut the face-on quad's strokes half as often as
# 0.4 (mean skeleton piece 0.62x -> 0.97x of screen-space hatching's, blend tone).
PATCH_RADIUS = 0.8
# Patch radius where the surface curves strongly (distances are stretched by
# 1 + PATCH_RADIUS * curvature, at most PATCH_RADIUS / MIN_PATCH_RADIUS): small
# enough that a patch never wraps around a thin tube (the spring's), whose
# chart would fold.
MIN_PATCH_RADIUS = 0.1
BLEND_WIDTH = 0.025       # half-width of the soft border, model units
_SPLOTCH = 0.12           # amplitude of the border's wobble, in patch radii
_PIN = 1.0                # weight of the pin to the seed frame (1 / model units^2)
LAYERS = 3                # patches blended per face (three meet at a patch corner)
_TURN_COST = 2.0          # patch radii of distance per right angle the field turns
_CREASE_COST = 4.0        # patch radii of distance to cross a crease
_CREASE_COS = float(np.cos(np.radians(30.0)))  # normals turning more: a crease (30 deg,
                                               # the previewer's default smooth angle)
_AGREE_POWER = 2.0        # face weight in the fit: (corner agreement) ** this
_SPREAD = 2.0            # later seeds: one per cell of twice the spacing the first ones cover
_COVER = 1.5             # every vertex is within this many radii of a seed (stretched metric)


@dataclass(frozen=True)
class LappedCoordinates:
    """``LAYERS`` texture layers per face corner.

    Attributes
    ----------
    uv : ndarray, float32 (F, 3, L, 2)
        ``uv[f, corner, layer]``: texture coordinates in model units of the
        face's patches, most weight first; scale by tiles per model unit to
        sample the TAM.
    distance : ndarray, float32 (F, 3, L)
        Each layer's (perturbed) distance at each corner beyond the corner's
        nearest patch, model units, capped at ``3 * BLEND_WIDTH``.  Per point,
        with ``r`` interpolated and ``t = clamp(1 - (r - min r) / (2 BLEND_WIDTH))``,
        a layer's weight is ``smoothstep(t)`` normalised over the layers.
    patch : ndarray, int32 (F, L)
        The patch of each layer (an unused layer repeats layer 0's).
    n_patches : int
    unknown_key : ndarray, int64 (U,)
        The fit's unknowns, sorted: ``patch * V + vertex`` (one per patch and vertex
        it covers; ``uv`` and ``distance`` hold their values at every face corner).
    unknown_uv : ndarray, float32 (U, 2)
    unknown_distance : ndarray, float32 (U,)
        The patch's distance at the vertex beyond the vertex's nearest patch (capped
        as ``distance``); a layer that repeats another's patch, or a face corner on a
        crease, may hold another value (see :mod:`render.surface.store`).
    """

    uv: np.ndarray
    distance: np.ndarray
    patch: np.ndarray
    n_patches: int
    unknown_key: np.ndarray | None = None
    unknown_uv: np.ndarray | None = None
    unknown_distance: np.ndarray | None = None


def curve_stretch(radius: float = PATCH_RADIUS) -> float:
    """The most a curved region's distances are stretched, for patches of ``radius``."""
    return max(1.0, float(radius) / MIN_PATCH_RADIUS)


def _vertex_graph(positions: np.ndarray, normals: np.ndarray, faces: np.ndarray,
                  stretch: np.ndarray, directions: np.ndarray, turn_cost: float,
                  edges: np.ndarray | None = None, crease_cost: float = 0.0):
    """The mesh's edge graph, lengths stretched where the surface curves strongly and
    lengthened by ``turn_cost`` per right angle the direction field turns along an edge.

    The turn is measured within the surface: each end's direction is projected
    onto the other's tangent plane first, so a field that runs straight around
    a curved surface (circles around a tube) does not count as turning; only
    its turning in the tangent plane does, which is what a patch's one flat
    chart cannot follow.
    """
    import scipy.sparse as sp

    if edges is None:
        edges = edge_list(faces)
    i, j = edges[:, 0], edges[:, 1]
    length = np.linalg.norm(positions[i] - positions[j], axis=1)
    length = length * 0.5 * (stretch[i] + stretch[j])
    d_j = directions[j] - normals[i] * np.einsum("ij,ij->i", normals[i], directions[j])[:, None]
    norm = np.linalg.norm(directions[i], axis=1) * np.linalg.norm(d_j, axis=1)
    cos = np.abs(np.einsum("ij,ij->i", directions[i], d_j)) / np.maximum(norm, 1e-30)
    length = length + turn_cost * np.arccos(np.clip(cos, 0.0, 1.0)) / (0.5 * np.pi)
    # A crease (the normals turn by more than the smooth angle along the edge) is a
    # wall: a patch folded over a box's edge, or around its corner, has no flat chart.
    crease = np.einsum("ij,ij->i", normals[i], normals[j]) < _CREASE_COS
    length = length + np.where(crease, crease_cost, 0.0)
    # csgraph drops explicit zeros: zero-length edges still connect.
    length = np.maximum(length, 1e-9)
    n = len(positions)
    graph = sp.coo_matrix((length, (i, j)), shape=(n, n)).tocsr()
    return graph, edges


def _spread(candidates: np.ndarray, positions: np.ndarray, radius: float,
            rng: np.random.Generator, label: np.ndarray,
            keep: np.ndarray | None = None) -> np.ndarray:
    """A well spread subset of ``candidates`` (in random order): one random vertex per
    occupied cell of a randomly shifted grid, thinned so that no two of one component
    are closer than ``radius / 2``; ``keep`` (indices into ``candidates``) are kept too."""
    from scipy.spatial import cKDTree

    cell = radius / 1.2
    shift = rng.uniform(0.0, cell, size=3)
    voxel = np.floor((positions[candidates] + shift) / cell).astype(np.int64)
    voxel -= voxel.min(axis=0, initial=0)
    span = voxel.max(axis=0, initial=0) + 1
    key = (voxel[:, 0] * span[1] + voxel[:, 1]) * span[2] + voxel[:, 2]
    first = np.unique(key, return_index=True)[1]
    if keep is not None:
        first = np.union1d(first, keep)
    picked = candidates[first]
    picked = picked[rng.permutation(len(picked))]
    tree = cKDTree(positions[picked])
    drop: set[int] = set()
    for i, j in sorted(tree.query_pairs(0.5 * radius)):
        if i not in drop and j not in drop and label[picked[i]] == label[picked[j]]:
            drop.add(j)
    return np.delete(picked, sorted(drop))


def _grow_seeds(graph, positions: np.ndarray, areas: np.ndarray, rng: np.random.Generator,
                radius: float, used: np.ndarray) -> np.ndarray:
    """Seed vertices such that every used vertex is within ``radius`` of one.

    A first, well spread set (see :func:`_spread`, plus one seed per connected
    component), then rounds that add random vertices still farther than
    ``radius`` from every seed, a few per round (weighted by area, about a
    quarter of the uncovered area's worth of patches).  A round's distances
    come from a Dijkstra run from its new seeds only, limited to ``radius``
    and merged with the previous ones, so a round costs what its new patches
    cover, not the whole mesh.
    """
    from scipy.sparse.csgraph import connected_components, dijkstra

    _, label = connected_components(graph, directed=False)
    candidates = rng.permutation(np.flatnonzero(used))
    per_component = np.unique(label[candidates], return_index=True)[1]
    new = _spread(candidates, positions, radius, rng, label, keep=per_component)
    seeds = [new]
    dist = np.full(len(positions), np.inf)
    reach_limit = _COVER * radius
    while True:
        reach = dijkstra(graph, directed=False, indices=new, min_only=True, limit=reach_limit)
        np.minimum(dist, reach, out=dist)
        covered = used & (dist <= reach_limit)
        open_ = np.flatnonzero(used & ~covered)
        if len(open_) == 0:
            break
        # The stretched metric makes a patch smaller than a disc of ``radius``: spread
        # the next seeds at the spacing the seeds so far actually cover.
        per_seed = areas[covered].sum() / sum(len(s) for s in seeds)
        spacing = min(radius, max(np.sqrt(per_seed / np.pi), 1e-6))
        new = _spread(rng.permutation(open_), positions, _SPREAD * spacing, rng, label)
        seeds.append(new)
    return np.concatenate(seeds).astype(np.int64)


def _colour_patches(owner: np.ndarray, edges: np.ndarray, n_patches: int) -> np.ndarray:
    """Greedy colouring of the patch adjacency graph (patches sharing an edge differ)."""
    a, b = owner[edges[:, 0]], owner[edges[:, 1]]
    cross = (a != b) & (a >= 0) & (b >= 0)
    pairs = np.unique(np.sort(np.stack([a[cross], b[cross]], axis=1), axis=1), axis=0)
    neighbours: list[list[int]] = [[] for _ in range(n_patches)]
    for i, j in pairs.tolist():
        neighbours[i].append(j)
        neighbours[j].append(i)
    colour = np.full(n_patches, -1, dtype=np.int64)
    for p in np.argsort([-len(nb) for nb in neighbours], kind="stable"):
        taken = {colour[q] for q in neighbours[p]}
        c = 0
        while c in taken:
            c += 1
        colour[p] = c
    return colour


def _splotch(positions: np.ndarray, patch: np.ndarray, phases: np.ndarray,
             waves: np.ndarray) -> np.ndarray:
    """A smooth per-patch noise in [-1, 1] at ``positions`` (broadcast with ``patch``)."""
    # Three plane waves per patch with random directions and phases.
    arg = np.einsum("...i,...ki->...k", positions, waves[patch]) + phases[patch]
    return np.sin(arg).mean(axis=-1)


def lapped_coordinates(positions: np.ndarray, normals: np.ndarray, faces: np.ndarray,
                       directions: np.ndarray, curvature: np.ndarray, seed: int = 0,
                       radius: float = PATCH_RADIUS,
                       progress: Callable[[int], None] | None = None,
                       edges: np.ndarray | None = None, symmetry: int = 2
                       ) -> LappedCoordinates:
    """Patches, their least-squares parametrisations and the per-corner layers.

    Parameters
    ----------
    positions, normals : ndarray (V, 3)
        A welded mesh (one vertex per position), unit normals; not modified.
    faces : ndarray (F, 3) of int
    directions : ndarray (V, 3)
        The line field (unit tangents), or with ``symmetry=4`` one arm of a
        cross field combed into the strokes' preferred line.
    curvature : ndarray (V,)
        Largest absolute principal curvature per vertex (stretches distances).
    seed : int
        Seed of the random patch placement and offsets.
    radius : float
        Patch radius in model units.
    progress : callable, optional
        Called with 1 after each of 4 stages.
    edges : ndarray (E, 2), optional
        The mesh's unique edges (:func:`edge_list`), when the caller has them.
    symmetry : int
        2: ``directions`` is a line field, each patch orients it along its
        paths.  4: it is a cross field: each patch starts from the arm at its
        seed and follows the cross continuously (a quarter turn at a time)
        outwards, so it never straddles the combing's 90-degree switches.
    """
    from scipy.sparse.csgraph import dijkstra

    tick = progress or (lambda n: None)
    rng = np.random.default_rng(seed)
    pos = np.asarray(positions, dtype=np.float64)
    nrm = np.asarray(normals, dtype=np.float64)
    fcs = np.asarray(faces, dtype=np.int64)
    n_vert, n_face = len(pos), len(fcs)
    fnormal, farea = face_geometry(pos, fcs)
    varea = np.bincount(fcs.ravel(), weights=np.repeat(farea / 3.0, 3), minlength=n_vert)
    used = np.zeros(n_vert, dtype=bool)
    used[fcs.ravel()] = True
    kappa = np.where(np.isfinite(curvature), curvature, 0.0)
    stretch = np.minimum(1.0 + radius * kappa, curve_stretch(radius))
    # A patch should not span a large turn of the field: its one chart cannot
    # follow it without distorting the texture.
    graph, edges = _vertex_graph(pos, nrm, fcs, stretch, np.asarray(directions, np.float64),
                                 _TURN_COST * radius, edges, _CREASE_COST * radius)
    seeds = _grow_seeds(graph, pos, varea, rng, radius, used)
    n_patches = len(seeds)
    tick(1)

    _, _, owner_seed = dijkstra(graph, directed=False, indices=seeds, min_only=True,
                                return_predecessors=True, limit=np.inf)
    seed_index = np.full(n_vert, -1, dtype=np.int64)
    seed_index[seeds] = np.arange(n_patches)
    owner = np.where(owner_seed >= 0, seed_index[np.maximum(owner_seed, 0)], -1)
    colour = _colour_patches(owner, edges, n_patches)
    n_colours = int(colour.max()) + 1
    # Every vertex is within _COVER radii of its owner, so a patch farther than
    # this (noise and blend included) never has weight there: no need to reach it.
    limit = (_COVER + 2.0 * _SPLOTCH) * radius + 4.0 * BLEND_WIDTH
    cand_d = np.full((n_vert, n_colours), np.inf)
    cand_p = np.full((n_vert, n_colours), -1, dtype=np.int64)
    cand_turn = np.zeros((n_vert, n_colours), dtype=np.int64)
    d_vert = np.asarray(directions, dtype=np.float64)
    p_vert = np.cross(nrm, d_vert)
    for c in range(n_colours):
        members = seeds[colour == c]
        d_c, pred, src = dijkstra(graph, directed=False, indices=members, min_only=True,
                                  return_predecessors=True, limit=limit)
        ok = src >= 0
        cand_d[ok, c] = d_c[ok]
        cand_p[ok, c] = seed_index[src[ok]]
        cand_turn[:, c] = _path_turns(pred, d_vert, p_vert, symmetry)
    tick(1)

    # Splotch-shaped borders: distances scaled by a smooth per-patch noise.
    waves = rng.normal(size=(n_patches, 3, 3))
    waves *= (2.0 * np.pi / (1.5 * radius)) / np.linalg.norm(waves, axis=2, keepdims=True)
    phases = rng.uniform(0.0, 2.0 * np.pi, size=(n_patches, 3))
    safe_p = np.maximum(cand_p, 0)
    noise = _splotch(pos[:, None, :], safe_p, phases, waves)
    # Additive and small against the patch spacing, so that it bends borders
    # without making a patch nearest that is not a neighbour (patches of the
    # same colour are never neighbours, see _colour_patches).
    cand_d = np.where(cand_p >= 0, cand_d + _SPLOTCH * radius * noise, np.inf)

    # Per face: the LAYERS patches with the most weight at its corners.  Each
    # corner's distances are taken relative to its nearest patch; the weight of
    # a patch falls from 1 (nearest) to 0 at 2 * BLEND_WIDTH further.  Patches
    # of one colour are never neighbours, so per colour one patch (the one
    # nearest a corner) can matter in a face.
    dmin = cand_d.min(axis=1)
    rel = np.where(np.isfinite(cand_d), cand_d - np.where(np.isfinite(dmin), dmin, 0.0)[:, None],
                   np.inf)                                   # (V, C), inf = unreachable
    from .kernels import face_layer_scores

    q, r_q, score = face_layer_scores(rel, cand_p, fcs, BLEND_WIDTH)   # (F, C), (F, 3, C)
    _crease_layers(rel, cand_p, fcs, _own_fan(nrm, fcs, fnormal), q, r_q, score)
    n_layers = min(LAYERS, n_colours)
    chosen = np.argsort(-score, axis=1, kind="stable")[:, :n_layers]     # (F, L)
    rows = np.arange(n_face)[:, None]
    layer_patch = q[rows, chosen]
    layer_rel = np.transpose(r_q[rows, :, chosen], (0, 2, 1))          # (F, 3, L)
    relevant = score[rows, chosen] > 0.0
    relevant[:, 0] = True
    lone = layer_patch[:, 0] < 0  # unreachable (should not happen): the owner's patch
    layer_patch[:, 0] = np.where(lone, np.maximum(owner[fcs[:, 0]], 0), layer_patch[:, 0])
    relevant &= layer_patch >= 0
    # An irrelevant layer repeats layer 0's patch at zero weight (the shader skips it).
    layer_patch = np.where(relevant, layer_patch, layer_patch[:, :1])
    far = 3.0 * BLEND_WIDTH
    layer_rel = np.where(relevant[:, None, :] & np.isfinite(layer_rel),
                         np.minimum(layer_rel, far), far)
    layer_rel[lone, :, 0] = 0.0
    if n_layers < LAYERS:
        pad = LAYERS - n_layers
        layer_patch = np.concatenate([layer_patch, np.repeat(layer_patch[:, :1], pad, 1)], 1)
        layer_rel = np.concatenate([layer_rel, np.full((n_face, 3, pad), far)], 2)
    tick(1)

    uv, unknown_key, unknown_uv = _fit_patches(
        pos, nrm, fcs, fnormal, farea, directions, seeds, layer_patch, rng,
        (cand_p, cand_turn, colour), mean_edge_length(pos, edges), symmetry)
    # Each unknown's distance: its patch's at its vertex, beyond the vertex's nearest.
    u_patch, u_vert = unknown_key // n_vert, unknown_key % n_vert
    u_colour = colour[u_patch]
    mine = cand_p[u_vert, u_colour] == u_patch
    unknown_distance = np.where(mine, np.minimum(rel[u_vert, u_colour], far), far)
    sign, shift = _align_patches(u_patch, u_vert, unknown_uv, unknown_distance, n_patches)
    unknown_uv = sign[u_patch, None] * unknown_uv + shift[u_patch]
    uv = sign[layer_patch][:, None, :, None] * uv + shift[layer_patch][:, None, :, :]
    tick(1)
    return LappedCoordinates(uv=uv.astype(np.float32), distance=layer_rel.astype(np.float32),
                             patch=layer_patch.astype(np.int32), n_patches=n_patches,
                             unknown_key=unknown_key, unknown_uv=unknown_uv.astype(np.float32),
                             unknown_distance=unknown_distance.astype(np.float32))


def _align_patches(u_patch: np.ndarray, u_vert: np.ndarray, u_uv: np.ndarray,
                   u_distance: np.ndarray, n_patches: int) -> tuple[np.ndarray, np.ndarray]:
    """Per patch a sign (P,) and a shift (P, 2) that line its chart up with its neighbours'.

    A border between two patches whose charts are offset at random cuts every
    stroke it crosses: the strokes stop and restart shifted, a jagged line
    across the hatching (the face-on quad's strokes were cut into pieces 0.77x
    as long as screen hatching's).  Where two patches overlap their charts
    differ by little more than a translation (and, the field having no sign,
    perhaps a half turn), so each patch takes the half turn and the shift that
    make its chart equal its neighbour's along their border (the overlap's
    vertices, weighted towards where the two are equally near), patch after
    patch along a spanning tree of the heaviest borders: strokes run on across
    them.  A border off the tree (around a loop of patches) keeps a mismatch,
    as a cylinder's chart must somewhere.  The first patch of each connected
    piece keeps its random offset.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order, minimum_spanning_tree

    sign = np.ones(n_patches)
    shift = np.zeros((n_patches, 2))
    order = np.argsort(u_vert, kind="stable")
    pairs_a, pairs_b = [], []
    for step in range(1, int(np.bincount(u_vert).max(initial=1))):
        i, j = order[:-step], order[step:]
        same = u_vert[i] == u_vert[j]
        pairs_a.append(i[same])
        pairs_b.append(j[same])
    if not pairs_a or sum(len(a) for a in pairs_a) == 0:
        return sign, shift
    ia, ib = np.concatenate(pairs_a), np.concatenate(pairs_b)
    swap = u_patch[ia] > u_patch[ib]
    ia, ib = np.where(swap, ib, ia), np.where(swap, ia, ib)
    pa, pb = u_patch[ia], u_patch[ib]
    w = np.exp(-(u_distance[ia] + u_distance[ib]) / BLEND_WIDTH).astype(np.float64)
    edge, inverse = np.unique(pa * n_patches + pb, return_inverse=True)
    inverse = inverse.reshape(-1)
    ea, eb = edge // n_patches, edge % n_patches
    total = np.bincount(inverse, weights=w, minlength=len(edge))
    ua, ub = u_uv[ia].astype(np.float64), u_uv[ib].astype(np.float64)
    mean_a = np.stack([np.bincount(inverse, weights=w * ua[:, k], minlength=len(edge))
                       for k in range(2)], axis=1) / total[:, None]
    mean_b = np.stack([np.bincount(inverse, weights=w * ub[:, k], minlength=len(edge))
                       for k in range(2)], axis=1) / total[:, None]
    corr = np.bincount(inverse, weights=w * np.einsum("ij,ij->i", ua, ub),
                       minlength=len(edge)) - total * np.einsum("ij,ij->i", mean_a, mean_b)
    count = np.bincount(inverse, minlength=len(edge))
    # A half turn only where the overlap spans enough vertices to say so.
    flip = (corr < 0.0) & (count >= 3)
    # The heaviest borders first: a minimum spanning tree of 1 / weight.
    graph = coo_matrix((1.0 / np.maximum(total, 1e-300), (ea, eb)),
                       shape=(n_patches, n_patches)).tocsr()
    tree = minimum_spanning_tree(graph)
    tree = (tree + tree.T).tocsr()
    lookup = {int(k): e for e, k in enumerate(edge.tolist())}
    seen = np.zeros(n_patches, bool)
    for root in range(n_patches):
        if seen[root]:
            continue
        visit, parent = breadth_first_order(tree, root, directed=False,
                                            return_predecessors=True)
        seen[visit] = True
        for b in visit[1:].tolist():
            a = int(parent[b])
            e = lookup[min(a, b) * n_patches + max(a, b)]
            own, other = (mean_b[e], mean_a[e]) if b == eb[e] else (mean_a[e], mean_b[e])
            sign[b] = -sign[a] if flip[e] else sign[a]
            # sign[b] * own + shift[b] = sign[a] * other + shift[a]
            shift[b] = sign[a] * other + shift[a] - sign[b] * own
    return sign, shift


def _own_fan(normals: np.ndarray, faces: np.ndarray, face_normals: np.ndarray) -> np.ndarray:
    """Per face corner (F, 3): whether the corner's normal is from the face's own side of
    any crease through it (see render.surface.field_normals)."""
    return np.einsum("fki,fi->fk", normals[faces], face_normals) > _CREASE_COS


def _crease_layers(rel: np.ndarray, cand_p: np.ndarray, faces: np.ndarray, own: np.ndarray,
                   q: np.ndarray, r_q: np.ndarray, score: np.ndarray) -> None:
    """Redo, in place, the layers of faces with a corner on a crease from their own corners.

    A vertex on a crease belongs to the patches of the side its normal is from; a
    face on the other side would otherwise show those patches over half its area
    (a box's top patch spilled over the side faces' top rows, strokes along the
    edge beside the side's vertical ones).  Such a face takes its patches from its
    own corners, and gives its crease corners its own corners' nearest distances:
    the crease itself is the border.
    """
    bad = np.flatnonzero(~own.all(axis=1) & own.any(axis=1))
    if len(bad) == 0:
        return
    blend2 = 2.0 * BLEND_WIDTH
    corners = faces[bad]                                  # (B, 3)
    mine = own[bad]                                       # (B, 3)
    r = rel[corners]                                      # (B, 3, C)
    p = cand_p[corners]                                   # (B, 3, C)
    r_own = np.where(mine[..., None], r, np.inf)
    best = np.argmin(r_own, axis=1)                       # (B, C) the nearest own corner
    rows = np.arange(len(bad))[:, None]
    cols = np.arange(r.shape[2])[None, :]
    patch = p[rows, best, cols]                           # (B, C)
    r_best = r_own[rows, best, cols]
    same = (p == patch[:, None, :]) & mine[..., None]
    corner_r = np.where(same, r, np.inf)
    # A crease corner takes the least distance its face's own corners give the patch.
    least = corner_r.min(axis=1)
    corner_r = np.where(mine[..., None], corner_r, least[:, None, :])
    hats = np.clip(1.0 - corner_r / blend2, 0.0, 1.0).sum(axis=1)
    q[bad] = np.where(np.isfinite(r_best), patch, q[bad])
    r_q[bad] = np.where(np.isfinite(r_best)[:, None, :], corner_r, r_q[bad])
    score[bad] = np.where(np.isfinite(r_best), hats - 1e-6 * np.minimum(least, 1e3), score[bad])


def _path_turns(pred: np.ndarray, directions: np.ndarray, perpendicular: np.ndarray,
                symmetry: int) -> np.ndarray:
    """Orient the field along each vertex's path to its patch seed: quarter turns (0..3).

    A line field has no sign and a cross field no arm, but a patch's
    parametrisation needs one direction: each vertex takes the rotation of its
    field by ``k`` quarter turns (``d``, ``n x d``, ``-d``, ``-n x d``) that
    agrees with its predecessor's on the shortest path to the seed, so the
    field may turn all the way round across a patch without folding it, and a
    cross field's arm is followed continuously.  With ``symmetry`` 2 only half
    turns (signs) are allowed.  The sum of the turns along every path is found
    by pointer jumping (log of the path length vectorised passes).
    """
    n = len(pred)
    has = pred >= 0
    parent = np.where(has, pred, np.arange(n))
    along = np.einsum("ij,ij->i", directions, directions[parent])
    if symmetry == 4:
        across = np.einsum("ij,ij->i", perpendicular, directions[parent])
        # The k with (rotated by k) d_i nearest d_parent: 0 along, 1 across, 2, 3 opposite.
        k = np.where(np.abs(along) >= np.abs(across), np.where(along >= 0.0, 0, 2),
                     np.where(across >= 0.0, 1, 3))
    else:
        k = np.where(along < 0.0, 2, 0)
    turn = np.where(has, k, 0).astype(np.int64)
    for _ in range(64):
        turn = (turn + turn[parent]) % 4
        grand = parent[parent]
        if np.array_equal(grand, parent):
            break
        parent = grand
    return turn


def face_field(positions: np.ndarray, normals: np.ndarray, faces: np.ndarray,
               face_normals: np.ndarray, directions: np.ndarray, symmetry: int = 2
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The field per face as the patch fit takes it.

    Parameters
    ----------
    positions, normals, directions : ndarray (V, 3)
        The welded mesh's vertices, their crease-respecting normals
        (render.surface.field_normals) and the field.
    faces : ndarray (F, 3) of int
    face_normals : ndarray (F, 3)
        Unit normals of the faces.
    symmetry : int
        2 for a line field, 4 for a cross field.

    Returns
    -------
    fdir : ndarray (F, 3)
        The mean of the face's corners' lines (symmetry 2: doubled angles) or
        crosses (4: quadrupled angles) in its plane, its own corners counting
        (a corner whose normal is from a fan across a crease says next to nothing).
    agree : ndarray (F,)
        How much the corners agree on that axis (1: one line or cross, 0: crossed
        lines or crosses at 45 degrees).
    own : ndarray bool (F, 3)
        Whether each corner is from the face's own side of any crease.
    """
    d = np.asarray(directions, dtype=np.float64)
    e0 = positions[faces[:, 1]] - positions[faces[:, 0]]
    t1 = e0 / np.maximum(np.linalg.norm(e0, axis=1, keepdims=True), 1e-30)
    t2 = np.cross(face_normals, t1)
    corner_d = d[faces]                                          # (F, 3, 3)
    x = np.einsum("fki,fi->fk", corner_d, t1)
    y = np.einsum("fki,fi->fk", corner_d, t2)
    # A corner on a crease carries the field of the fan its normal is from: it
    # says nothing about the faces on the crease's other side (a box's side faces
    # took the top's direction along their top edge and bent into chevrons there).
    own = _own_fan(normals, faces, face_normals)
    power = (x + 1j * y) ** symmetry * np.where(own, 1.0, 1e-3)
    mean = power.sum(axis=1)
    phi = np.angle(mean) / symmetry
    fdir = np.cos(phi)[:, None] * t1 + np.sin(phi)[:, None] * t2
    agree = np.abs(mean) / np.maximum(np.abs(power).sum(axis=1), 1e-30)
    return fdir, agree, own


def _fit_patches(pos: np.ndarray, nrm: np.ndarray, fcs: np.ndarray, fnormal: np.ndarray,
                 farea: np.ndarray, directions: np.ndarray, seeds: np.ndarray,
                 layers: np.ndarray, rng: np.random.Generator,
                 orientation: tuple[np.ndarray, np.ndarray, np.ndarray],
                 spacing: float, symmetry: int = 2
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Least-squares field-aligned (u, v) of every patch on its faces.

    Returns (uv (F, 3, L, 2), the unknowns' keys ``patch * V + vertex`` (U,) sorted,
    their (u, v) (U, 2))."""
    import scipy.sparse as sp

    n_vert, n_face = len(pos), len(fcs)
    n_patches = len(seeds)
    fdir, agree, own_corner = face_field(pos, nrm, fcs, fnormal, directions, symmetry)
    corner_weight = own_corner.astype(np.float64)
    d = np.asarray(directions, dtype=np.float64)
    # Where the field turns a right angle within one face the faces around the turn
    # alternate between the two directions; trusting them fully bent every patch's
    # chart into a zig-zag there (the wavy band below the goblet's rim): a face
    # weighs its corners' agreement.
    # A face with one or two corners from its own fan rests on those alone, and weighs
    # their share: trusted fully, such faces (every face along a box's edges) turned
    # the charts over them, and the cross's flat faces swirled beside their edges
    # (0.21 of the area of the faces whose field is their own was drawn more than
    # 10 degrees off it; 0.04 so).  A face with none (a rim's strip, or the fractal's
    # walls, all of whose vertices are on creases) has only the corners across the
    # creases to go by, and keeps its weight: weighed by its share, nothing held the
    # fractal's walls and their charts shrank into smears along the bottom edge.
    own = corner_weight.sum(axis=1)
    face_weight = agree ** _AGREE_POWER * np.where(own > 0.0, own / 3.0, 1.0)
    # Gradients of the hat functions on each face, grad phi_i = n x e_i / (2 A),
    # along the face's field and across it.
    p = pos[fcs]
    opp = np.stack([p[:, 2] - p[:, 1], p[:, 0] - p[:, 2], p[:, 1] - p[:, 0]], axis=1)
    grad = np.cross(fnormal[:, None, :], opp) / np.maximum(2.0 * farea, 1e-30)[:, None, None]
    face_gu = np.einsum("fki,fi->fk", grad, fdir)
    face_gv = np.einsum("fki,fi->fk", grad, np.cross(fnormal, fdir))

    # Seed frames: the field at the seed and its perpendicular.
    s_pos, s_nrm, s_dir = pos[seeds], nrm[seeds], d[seeds]
    s_perp = np.cross(s_nrm, s_dir)
    offset = rng.uniform(0.0, 16.0, size=(n_patches, 2))

    # (face, patch) pairs: every face in each of its layers' patches.  An unused
    # layer repeats an earlier layer's patch: it shares that layer's pair.
    n_layers = layers.shape[1]
    pair_of = np.full(layers.shape, -1, dtype=np.int64)
    distinct = np.ones(layers.shape, dtype=bool)
    for layer in range(1, n_layers):
        for earlier in range(layer):
            distinct[:, layer] &= layers[:, layer] != layers[:, earlier]
    pair_face, pair_layer = np.nonzero(distinct)
    pair_patch = layers[pair_face, pair_layer]
    pair_of[pair_face, pair_layer] = np.arange(len(pair_face))
    for layer in range(1, n_layers):
        for earlier in range(layer):
            same = (pair_of[:, layer] < 0) & (layers[:, layer] == layers[:, earlier])
            pair_of[same, layer] = pair_of[same, earlier]
    ok = farea[pair_face] > 1e-14
    corner_v = fcs[pair_face]                                   # (P, 3)
    unk_key = pair_patch[:, None] * n_vert + corner_v
    unk, unk_index = np.unique(unk_key, return_inverse=True)
    unk_index = unk_index.reshape(-1, 3)
    n_unk = len(unk)
    unk_patch, unk_vert = unk // n_vert, unk % n_vert
    # Each pair's rows are sqrt(w) (grad . d) = sqrt(w) and sqrt(w) (grad . b) = 0 for u,
    # the reverse for v, w its face's area times trust, d the field turned as the patch
    # orients it (its corners' path-oriented field, see _path_turns, or the seed's
    # direction where no corner has a path).  As (d, b) is an orthonormal basis of the
    # face's plane, the normal equations' matrix is the weighted FEM stiffness
    # w grad_i . grad_j whatever the direction: assembled directly, pair by pair.
    weight = farea[pair_face] * face_weight[pair_face] * ok
    from .kernels import fit_terms

    rows, cols, vals, rhs_uv, mass = fit_terms(
        pair_face, pair_patch, fcs, unk_index, n_unk, fdir, np.cross(fnormal, fdir), grad,
        face_gu, face_gv, weight, farea, orientation, d, np.cross(nrm, d), s_dir, symmetry,
        corner_weight)
    mass = np.maximum(mass, 1e-12)
    rel = pos[unk_vert] - s_pos[unk_patch]
    guess = np.stack([np.sum(rel * s_dir[unk_patch], axis=1),
                      np.sum(rel * s_perp[unk_patch], axis=1)], axis=1)
    matrix = (sp.csr_matrix((vals, (rows, cols)), shape=(n_unk, n_unk))
              + sp.diags(_PIN * mass)).tocsr()
    rhs = rhs_uv + _PIN * mass[:, None] * guess
    # Patches are independent systems: the multigrid never merges two patches' unknowns.
    precondition = Multigrid(matrix, pos[unk_vert], spacing, group=unk_patch)
    sol = conjugate_gradient(matrix, rhs, guess, tol=1e-4, maxiter=400, precondition=precondition)
    sol += offset[unk_patch]

    # Gather each face's corners in its layers.
    uv = np.empty((n_face, 3, n_layers, 2))
    for layer in range(n_layers):
        uv[:, :, layer, :] = sol[unk_index[pair_of[:, layer]]]
    return uv, unk, sol


__all__ = ["BLEND_WIDTH", "LAYERS", "MIN_PATCH_RADIUS", "PATCH_RADIUS", "LappedCoordinates",
           "curve_stretch", "face_field", "lapped_coordinates"]
