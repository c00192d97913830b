"""Surface hatching quality, measured from the rendered PNGs against screen UVs.

Prints one JSON object per line.  Every figure is measured on the frame's
pixels alone (darkness = 1 - luminance), with the screen-UV render of the
same scene as the baseline in the same run, for the ink and pencil packs:

* ``quad/<pack>/<tone mode>``: a square facing the viewer, lit (ambient 0)
  so that the wanted darkness is each of the pack's measured tones; inside a
  400 px crop: the mean darkness against the wanted one, the evenness (std of
  darkness after a 16 px Gaussian blur) and the strokes' skeleton piece
  lengths (ink above 50 %, skeletonised, split at crossings: every skeleton
  pixel with three or more neighbours is cut out with its neighbours).
* ``model/<model>/<pack>``: the same piece lengths over the pixels of the
  goblet and the spring at the default view and light, lines off.
* ``flat/<mesh>/<pack>``: a box read from an STL file (12 triangles) and a
  plane, lit light enough for one hatching direction; the strokes'
  orientation in 64 px windows inside each visible face (structure tensor
  of the darkness), and the share of windows within 15 degrees of the
  face's median.
* ``sphere/icosphere``: a clean icosphere (5120 faces): the notes the scene
  printed and the singularities of the field (their count and the largest
  curvature they sit at, against the median).
* ``grazing/cc-cube``: the rounded cube's top face seen at a grazing angle:
  darkness against the wanted one and piece lengths on that face, with the
  frame's time.
* ``layouts/<model>/ink``: ``model/<model>/ink``'s piece ratio for six patch
  layouts (the lapped patches' random placement, seeds 0-5; 0 is the previewer's):
  each seed's, their mean, least and greatest, so a single layout's figure can be
  read against the spread the placement alone gives.
* ``bound/spring/<pack>/<direction>``: what any chart layout could reach on the
  spring: ``model/spring``'s scene drawn through the same surface pipeline with
  one seamless chart instead of the lapped patches (u around the wire, or
  along it: the wire's own arc lengths, exact on its tube), so no patch border
  anywhere; its piece ratio against the same screen baseline.
* ``charts/<model>``: the seven bundled models' patches, measured on the mesh
  (no render): over the faces whose field is their own (every corner from the
  face's side of any crease, the corners agreeing), the share of their area
  whose shown chart turns more than 10 degrees off the field (where strokes
  bend or kink into the next patch's), and its 99th percentile.
* ``borders/<model>``: what the patch borders cost, at one uniform tone (light
  from behind, ambient only), ink, over four yaws: skeleton ends (strokes
  stopping) per 1000 pixels within 2 px of a border between two patches (from
  the patch the shader draws per pixel) against the same elsewhere.  Aligned
  borders would show the same density on both sides; a border whose two charts
  are offset or turned cuts the strokes crossing it.  Creases count among the
  borders (no patch crosses one), where strokes end with the form.
* ``window/goblet/<pack>``: where the goblet's strokes are shorter, at one
  uniform tone (light from behind, ambient only, so no stroke ends at a tone
  boundary): piece lengths in three windows, the bowl facing the viewer, its
  left side (the strokes, running around, turn away) and below its middle
  (the surface tilts away across the strokes, the pack's levels blend).

    python benchmarks/bench_surface_quality.py [--quick] [--save DIR]

``--save DIR`` writes every render as a PNG there, to look at.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

WIDTH, HEIGHT = 1024, 768
CROP = 400               # quad crop (px), centred
BLUR = 16.0              # evenness: Gaussian sigma in px
WINDOW = 64              # flat faces: structure tensor window (px)
WITHIN_DEG = 15.0
PACKS = ("ink", "pencil")
SAVE: Path | None = None


def _load() -> float:
    return round(os.getloadavg()[0], 2)


def _save(name: str, image: np.ndarray) -> None:
    if SAVE is not None:
        from PIL import Image

        SAVE.mkdir(parents=True, exist_ok=True)
        Image.fromarray(image).save(SAVE / f"{name}.png")


# ------------------------------------------------------------------ measures


def darkness(image: np.ndarray) -> np.ndarray:
    """1 - luminance (0 = paper, 1 = ink) of an (H, W, 3) uint8 frame."""
    return 1.0 - image[..., :3].astype(np.float64).mean(axis=2) / 255.0


def skeleton_pieces(dark: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
    """Lengths (px) of the ink's skeleton pieces, split at crossings.

    Ink is darkness above 0.5; its skeleton's pixels with three or more
    skeleton neighbours (crossings, branches), and their neighbours, are cut
    out; each 8-connected piece that remains counts its pixels.  ``mask``
    limits the ink to those pixels first.
    """
    from scipy import ndimage as ndi
    from skimage.morphology import skeletonize

    ink = dark > 0.5
    if mask is not None:
        ink &= mask
    skel = skeletonize(ink)
    neighbours = ndi.convolve(skel.astype(np.int32), np.ones((3, 3), np.int32),
                              mode="constant") - 1
    branch = ndi.binary_dilation(skel & (neighbours >= 3)) & skel
    label, _ = ndi.label(skel & ~branch, structure=np.ones((3, 3)))
    sizes = np.bincount(label.ravel())[1:]
    return sizes[sizes > 0]


def piece_stats(dark: np.ndarray, mask: np.ndarray | None = None) -> dict:
    sizes = skeleton_pieces(dark, mask)
    if len(sizes) == 0:
        return {"pieces": 0, "piece_mean_px": 0.0, "piece_median_px": 0.0}
    return {"pieces": int(len(sizes)), "piece_mean_px": round(float(sizes.mean()), 1),
            "piece_median_px": float(np.median(sizes))}


def evenness(dark: np.ndarray) -> float:
    """Std of darkness after a Gaussian blur of BLUR px (margin of 2 sigma dropped)."""
    from scipy import ndimage as ndi

    blurred = ndi.gaussian_filter(dark, BLUR)
    m = int(2 * BLUR)
    return float(blurred[m:-m, m:-m].std())


def window_orientations(dark: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Stroke orientation (degrees, 0..180, y up) in each WINDOW px window fully inside
    ``mask`` with some ink: the structure tensor's minor axis."""
    from scipy import ndimage as ndi

    gx = ndi.sobel(dark, axis=1)
    gy = -ndi.sobel(dark, axis=0)   # y up
    angles = []
    h, w = dark.shape
    for y in range(0, h - WINDOW + 1, WINDOW // 2):
        for x in range(0, w - WINDOW + 1, WINDOW // 2):
            if not mask[y:y + WINDOW, x:x + WINDOW].all():
                continue
            if dark[y:y + WINDOW, x:x + WINDOW].mean() < 0.02:
                continue
            a, b = gx[y:y + WINDOW, x:x + WINDOW], gy[y:y + WINDOW, x:x + WINDOW]
            jxx, jyy, jxy = (a * a).sum(), (b * b).sum(), (a * b).sum()
            gradient = 0.5 * math.degrees(math.atan2(2.0 * jxy, jxx - jyy))
            angles.append((gradient + 90.0) % 180.0)
    return np.array(angles)


def within_median(angles: np.ndarray, tolerance: float = WITHIN_DEG) -> tuple[float, float]:
    """(share of ``angles`` within ``tolerance`` of their median line, that median)."""
    if len(angles) == 0:
        return float("nan"), float("nan")
    doubled = np.exp(2j * np.radians(angles))
    ref = math.degrees(0.5 * np.angle(doubled.sum()))
    off = (angles - ref + 90.0) % 180.0 - 90.0
    median = ref + float(np.median(off))
    off = np.abs((angles - median + 90.0) % 180.0 - 90.0)
    return float(np.mean(off <= tolerance)), median % 180.0


# ------------------------------------------------------------------ scenes


def face_on_quad():
    import trimesh

    verts = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]
    return trimesh.Trimesh(vertices=verts, faces=[[0, 1, 2], [0, 2, 3]], process=False)


def light_for(scene, wanted: float, darkest: float) -> None:
    """Light a face-on surface (ambient 0) so that the wanted darkness is ``wanted``."""
    intensity = min(max(1.0 - wanted / darkest, 0.0), 1.0)
    scene.light = (0.0, math.degrees(math.acos(intensity)))


def quad_rows(scene, pack: str, tone: str) -> dict:
    from tamgen.tone_map import measured_tones

    scene.set_mesh(face_on_quad())
    scene.set_pack(pack)
    scene.tone = tone
    scene.rotation, scene.zoom, scene.ambient = (0.0, 0.0), 1.0, 0.0
    tones = measured_tones(scene.pack)
    lo_y, lo_x = (HEIGHT - CROP) // 2, (WIDTH - CROP) // 2
    row: dict = {"case": f"quad/{pack}/{tone}", "crop_px": CROP, "tones": []}
    for t, wanted in enumerate(tones):
        light_for(scene, float(wanted), float(tones[-1]))
        entry = {"tone": t, "wanted": round(float(wanted), 4)}
        for uv in ("screen", "surface"):
            scene.uv = uv
            t0 = time.perf_counter()
            img = scene.render()
            entry[f"{uv}_s"] = round(time.perf_counter() - t0, 2)
            _save(f"quad-{pack}-{tone}-t{t}-{uv}", img)
            dark = darkness(img)[lo_y:lo_y + CROP, lo_x:lo_x + CROP]
            stats = piece_stats(dark)
            entry[f"{uv}_darkness"] = round(float(dark.mean()), 4)
            entry[f"{uv}_evenness"] = round(evenness(dark), 4)
            entry[f"{uv}_piece_mean_px"] = stats["piece_mean_px"]
            entry[f"{uv}_piece_median_px"] = stats["piece_median_px"]
        entry["surface_tone_error"] = round(abs(entry["surface_darkness"] - wanted), 4)
        entry["piece_ratio"] = round(entry["surface_piece_mean_px"]
                                     / max(entry["screen_piece_mean_px"], 1e-9), 2)
        entry["evenness_ratio"] = round(entry["surface_evenness"]
                                        / max(entry["screen_evenness"], 1e-9), 2)
        row["tones"].append(entry)
    inked = [e for e in row["tones"]]
    row["worst_surface_tone_error"] = max(e["surface_tone_error"] for e in inked)
    row["worst_evenness_ratio"] = max(e["evenness_ratio"] for e in inked)
    row["tone1_piece_ratio"] = row["tones"][1]["piece_ratio"]
    row["min_piece_ratio"] = min(e["piece_ratio"] for e in inked)
    row["load_avg_1min"] = _load()
    return row


def model_mask(scene) -> np.ndarray:
    """Pixels the model covers (a Lambert frame on a black background)."""
    mode, background = scene.mode, scene.background
    scene.mode, scene.background = "lambert", "black"
    img = scene.render()
    scene.mode, scene.background = mode, background
    return img.max(axis=2) > 0


def model_row(scene, model: str, pack: str, tone: str = "threshold") -> dict:
    from scipy import ndimage as ndi

    scene.set_mesh(model)
    scene.set_pack(pack)
    scene.tone = tone
    scene.rotation, scene.zoom, scene.ambient = (20.0, 15.0), 1.0, 0.1
    scene.light = (30.0, 30.0)
    mask = ndi.binary_erosion(model_mask(scene), iterations=3)
    row: dict = {"case": f"model/{model}/{pack}/{tone}", "pixels": int(mask.sum())}
    for uv in ("screen", "surface"):
        scene.uv = uv
        img = scene.render()
        _save(f"model-{model}-{pack}-{uv}", img)
        dark = darkness(img)
        stats = piece_stats(dark, mask)
        row[f"{uv}_piece_mean_px"] = stats["piece_mean_px"]
        row[f"{uv}_piece_median_px"] = stats["piece_median_px"]
        row[f"{uv}_darkness"] = round(float(dark[mask].mean()), 4)
    row["piece_ratio"] = round(row["surface_piece_mean_px"] / max(row["screen_piece_mean_px"],
                                                                  1e-9), 2)
    row["load_avg_1min"] = _load()
    return row


LAYOUT_SEEDS = tuple(range(6))


def layouts_row(scene, model: str, pack: str = "ink") -> dict:
    """model_row's piece ratio over several patch layouts (the placement's seed)."""
    import functools

    from tamgen.render.surface import mapping

    computed = mapping.surface_map
    ratios = []
    try:
        for seed in LAYOUT_SEEDS:
            mapping.surface_map = functools.partial(computed, seed=seed)
            scene.sketch._release_surface()
            ratios.append(model_row(scene, model, pack)["piece_ratio"])
    finally:
        mapping.surface_map = computed
        scene.sketch._release_surface()
    return {"case": f"layouts/{model}/{pack}", "seeds": list(LAYOUT_SEEDS),
            "piece_ratios": ratios, "mean": round(float(np.mean(ratios)), 3),
            "least": min(ratios), "greatest": max(ratios), "load_avg_1min": _load()}


def box_stl(folder: Path) -> Path:
    import trimesh

    path = folder / "box.stl"
    trimesh.creation.box(extents=(1.0, 1.0, 1.0)).export(path)
    return path


def plane_mesh(facing: str = "front"):
    """A 40 x 40 grid square facing the viewer (+z) or up (+y, a floor)."""
    import trimesh

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from surface_meshes import plane

    mesh = plane(40)
    if facing == "up":
        v = mesh.vertices.copy()
        mesh = trimesh.Trimesh(np.stack([v[:, 0], v[:, 2], -v[:, 1]], axis=1), mesh.faces,
                               process=False)
    return mesh


def visible_groups(scene) -> np.ndarray:
    """Per pixel, which flat face of the model shows (faces grouped by their normal;
    -1 off the model), from the surface mesh's visible face ids."""
    from tamgen.render.svg.patch_buffers import dominant_patch

    smap = scene.surface_map()
    face, _ = dominant_patch(scene, smap)
    mesh = smap.mesh
    p = mesh.positions[mesh.faces].astype(np.float64)
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    _, group = np.unique(np.round(n, 2), axis=0, return_inverse=True)
    out = np.where(face >= 0, group.reshape(-1)[np.maximum(face, 0)], -1)
    return out


def flat_row(scene, label: str, mesh, pack: str, rotation=(20.0, 15.0),
             light=(0.0, 0.0), ambient: float = 0.0) -> dict:
    from scipy import ndimage as ndi

    scene.set_mesh(mesh)
    scene.set_pack(pack)
    scene.tone = "threshold"
    scene.rotation, scene.zoom = rotation, 1.0
    # Lit so that every visible face is drawn with the pack's first hatching
    # direction alone (darkness below its third tone), but not blank.
    scene.ambient, scene.light = ambient, light
    scene.uv = "surface"
    notes_before = len(scene.notes)
    img = scene.render()
    notes = scene.notes[notes_before:]
    _save(f"flat-{label}-{pack}", img)
    groups = visible_groups(scene)
    dark = darkness(img)
    row: dict = {"case": f"flat/{label}/{pack}", "notes": notes, "faces": []}
    for g in np.unique(groups[groups >= 0]):
        inside = ndi.binary_erosion(groups == g, iterations=4)
        if inside.sum() < WINDOW * WINDOW:
            continue
        angles = window_orientations(dark, inside)
        share, median = within_median(angles)
        row["faces"].append({"face": int(g), "windows": int(len(angles)),
                             "within_15deg": round(share, 3),
                             "median_deg": round(median, 1)})
    shares = [f["within_15deg"] for f in row["faces"] if f["windows"]]
    row["worst_within_15deg"] = min(shares) if shares else None
    row["load_avg_1min"] = _load()
    return row


def sphere_row(scene) -> dict:
    import trimesh
    from tamgen.render.surface.direction_field import singularities

    mesh = trimesh.creation.icosphere(subdivisions=4)
    scene.set_mesh(mesh)
    scene.set_pack("ink")
    scene.rotation, scene.zoom, scene.ambient, scene.light = (20.0, 15.0), 1.0, 0.1, (30.0, 30.0)
    scene.uv = "surface"
    notes_before = len(scene.notes)
    img = scene.render()
    _save("sphere-icosphere-ink", img)
    notes = scene.notes[notes_before:]
    smap = scene.surface_map()
    sing = singularities(smap)
    return {"case": "sphere/icosphere", "faces": int(len(mesh.faces)),
            "estimated": bool(smap.estimated),
            "cannot_be_estimated_note": any("cannot be estimated" in n for n in notes),
            "notes": notes, "singularities": sing, "load_avg_1min": _load()}


def _seamless_spring_chart(smap, to_raw, scale: float, along: bool):
    """``smap`` with one chart on every face layer: the spring wire's arc lengths (u
    around the wire, v along its centre line; swapped when ``along``), model units."""
    import dataclasses

    from scipy.spatial import cKDTree
    from tamgen.render.mesh.shapes import SPRING_TURNS, SPRING_WIRE, spring_frame

    t = np.linspace(0.0, 2.0 * np.pi * SPRING_TURNS, 200_001)
    centre, _, inward, binormal = spring_frame(t)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(centre, axis=0), axis=1))])
    raw = to_raw(smap.mesh.positions.astype(np.float64))
    _, i = cKDTree(centre).query(raw)
    d = raw - centre[i]
    phi = np.arctan2(np.einsum("ij,ij->i", d, binormal[i]), np.einsum("ij,ij->i", d, inward[i]))
    faces = smap.mesh.faces
    corner_phi = phi[faces]
    corner_phi = corner_phi[:, :1] + np.angle(np.exp(1j * (corner_phi - corner_phi[:, :1])))
    u, v = SPRING_WIRE * corner_phi * scale, arc[i][faces] * scale
    uv = np.stack([v, u] if along else [u, v], -1)
    uv = np.repeat(uv[:, :, None, :], smap.uv.shape[2], axis=2).astype(np.float32)
    return dataclasses.replace(smap, uv=uv, patch=np.zeros_like(smap.patch),
                               distance=np.zeros_like(smap.distance), drawn=None)


def spring_bound_row(scene, pack: str, along: bool) -> dict:
    """model/spring's piece ratio with one seamless chart in place of the patches."""
    from scipy import ndimage as ndi
    from tamgen.render.mesh.shapes import spring
    from tamgen.render.surface import mapping

    raw = spring()
    prepared = scene.set_mesh(raw)   # the raw mesh centred and scaled, its vertices in order
    scene.set_pack(pack)
    scene.tone = "threshold"
    scene.rotation, scene.zoom, scene.ambient = (20.0, 15.0), 1.0, 0.1
    scene.light = (30.0, 30.0)
    given = np.hstack([np.asarray(raw.vertices, np.float64), np.ones((len(raw.vertices), 1))])
    fit, *_ = np.linalg.lstsq(given, prepared.positions.astype(np.float64), rcond=None)
    linear, offset = fit[:3], fit[3]
    scale = float(np.cbrt(np.linalg.det(linear)))
    inverse = np.linalg.inv(linear)
    mask = ndi.binary_erosion(model_mask(scene), iterations=3)
    row: dict = {"case": f"bound/spring/{pack}/{'along' if along else 'around'}"}
    computed = mapping.surface_map
    for label in ("screen", "surface", "seamless"):
        scene.uv = "screen" if label == "screen" else "surface"
        if label == "seamless":
            mapping.surface_map = lambda *a, **k: _seamless_spring_chart(
                computed(*a, **k), lambda p: (p - offset) @ inverse, scale, along)
            scene.sketch._release_surface()
        try:
            img = scene.render()
        finally:
            mapping.surface_map = computed
        _save(f"bound-spring-{pack}-{row['case'].rsplit('/', 1)[1]}-{label}", img)
        row[f"{label}_piece_mean_px"] = piece_stats(darkness(img), mask)["piece_mean_px"]
    scene.sketch._release_surface()
    for label in ("surface", "seamless"):
        row[f"{label}_piece_ratio"] = round(row[f"{label}_piece_mean_px"]
                                            / max(row["screen_piece_mean_px"], 1e-9), 2)
    row["load_avg_1min"] = _load()
    return row


GOBLET_WINDOWS = {"facing": (450, 600, 130, 280), "side": (360, 450, 130, 280),
                  "below": (450, 600, 280, 380)}   # x0, x1, y0, y1 in the 1024x768 frame


def goblet_window_row(scene, pack: str) -> dict:
    """Piece lengths at one uniform tone in three windows of the goblet's bowl."""
    scene.set_mesh("goblet")
    scene.set_pack(pack)
    scene.tone = "threshold"
    scene.rotation, scene.zoom, scene.ambient = (20.0, 15.0), 1.0, 0.85
    scene.light = (180.0, 0.0)   # from behind: every visible face lit by the ambient alone
    row: dict = {"case": f"window/goblet/{pack}"}
    for uv in ("screen", "surface"):
        scene.uv = uv
        img = scene.render()
        _save(f"window-goblet-{pack}-{uv}", img)
        dark = darkness(img)
        for name, (x0, x1, y0, y1) in GOBLET_WINDOWS.items():
            window = np.zeros(dark.shape, bool)
            window[y0:y1, x0:x1] = True
            row[f"{name}_{uv}_piece_mean_px"] = piece_stats(dark, window)["piece_mean_px"]
    for name in GOBLET_WINDOWS:
        row[f"{name}_piece_ratio"] = round(row[f"{name}_surface_piece_mean_px"]
                                           / max(row[f"{name}_screen_piece_mean_px"], 1e-9), 2)
    scene.ambient, scene.light = 0.1, (30.0, 30.0)
    row["load_avg_1min"] = _load()
    return row


def grazing_row(scene, pack: str) -> dict:
    """The rounded cube's top face at a grazing angle: tone and pieces on it."""
    from scipy import ndimage as ndi

    from tamgen.tone_map import ToneMap

    scene.set_mesh("cc-cube")
    scene.set_pack(pack)
    scene.tone = "threshold"
    pitch = 12.0
    scene.rotation, scene.zoom, scene.ambient = (30.0, pitch), 1.0, 0.0
    # The top face lit to about 0.2 darkness (at its centre 0.3: intensity
    # sin(elevation + pitch); its rounded sides are lit more).
    scene.light = (0.0, 27.0)
    scene.uv = "surface"
    smap = scene.surface_map()
    mesh = smap.mesh
    # The top face: its pixels show faces whose normal is +y.
    from tamgen.render.svg.patch_buffers import dominant_patch

    face, _ = dominant_patch(scene, smap)
    p = mesh.positions[mesh.faces].astype(np.float64)
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    top_face = n[:, 1] > 0.95
    top = (face >= 0) & top_face[np.maximum(face, 0)]
    top = ndi.binary_erosion(top, iterations=3)
    # The wanted darkness on the top face, pixel by pixel: the tone map of the light
    # intensity a Lambert frame of the same view shows there (its grey is the
    # intensity; the rounded cube's top is not one flat normal, so the face's
    # central (0, 1, 0) asked for 0.08 more darkness than its pixels are lit for).
    mode, background = scene.mode, scene.background
    scene.mode, scene.background = "lambert", "white"
    intensity = 1.0 - darkness(scene.render())
    scene.mode, scene.background = mode, background
    wanted = float(ToneMap.from_pack(scene.pack).darkness(intensity[top]).mean())
    row: dict = {"case": f"grazing/cc-cube/{pack}", "top_pixels": int(top.sum()),
                 "wanted": round(wanted, 4)}
    scene.render()
    t0 = time.perf_counter()
    img = scene.render()
    row["frame_s"] = round(time.perf_counter() - t0, 3)
    _save(f"grazing-cc-cube-{pack}", img)
    dark = darkness(img)
    row["top_darkness"] = round(float(dark[top].mean()), 4)
    row["tone_error"] = round(abs(row["top_darkness"] - wanted), 4)
    row.update({f"top_{k}": v for k, v in piece_stats(dark, top).items()})
    scene.uv = "screen"
    img = scene.render()
    _save(f"grazing-cc-cube-{pack}-screen", img)
    dark = darkness(img)
    row["screen_top_darkness"] = round(float(dark[top].mean()), 4)
    row.update({f"screen_top_{k}": v for k, v in piece_stats(dark, top).items()})
    row["load_avg_1min"] = _load()
    return row


def borders_row(scene, model: str) -> dict:
    """Stroke ends near patch borders against elsewhere, at one uniform tone, four yaws."""
    from scipy import ndimage as ndi
    from skimage.morphology import skeletonize
    from tamgen.render.svg.patch_buffers import dominant_patch

    scene.set_mesh(model)
    scene.set_pack("ink")
    scene.tone, scene.uv = "threshold", "surface"
    scene.zoom, scene.light, scene.ambient = 1.0, (180.0, 0.0), 0.75
    counts = {"near_ends": 0, "near_px": 0, "far_ends": 0, "far_px": 0}
    for yaw in (20.0, 110.0, 200.0, 290.0):
        scene.rotation = (yaw, 15.0)
        img = scene.render()
        mask = ndi.binary_erosion(model_mask(scene), iterations=4)
        skel = skeletonize((darkness(img) > 0.5) & mask)
        neighbours = ndi.convolve(skel.astype(np.int32), np.ones((3, 3), np.int32),
                                  mode="constant") - 1
        ends = skel & (neighbours == 1)
        _, patch = dominant_patch(scene, scene.surface_map())
        border = np.zeros_like(mask)
        border[:, 1:] |= patch[:, 1:] != patch[:, :-1]
        border[1:, :] |= patch[1:, :] != patch[:-1, :]
        near = ndi.binary_dilation(border & (patch >= 0) & mask, iterations=2) & mask
        _save(f"borders-{model}-{int(yaw)}", img)
        counts["near_ends"] += int((ends & near).sum())
        counts["near_px"] += int(near.sum())
        counts["far_ends"] += int((ends & mask & ~near).sum())
        counts["far_px"] += int((mask & ~near).sum())
    near = 1000.0 * counts["near_ends"] / max(counts["near_px"], 1)
    far = 1000.0 * counts["far_ends"] / max(counts["far_px"], 1)
    return {"case": f"borders/{model}", "ends_per_1000px_near_borders": round(near, 2),
            "ends_per_1000px_elsewhere": round(far, 2),
            "near_over_elsewhere": round(near / max(far, 1e-9), 2),
            "near_border_share": round(counts["near_px"] / max(counts["near_px"]
                                                                + counts["far_px"], 1), 3),
            "load_avg_1min": _load()}


def charts_row(model: str) -> dict:
    """How far the patches' charts turn off the field on a model's own-field faces."""
    from tamgen.render.surface.direction_field import face_geometry
    from tamgen.render.surface.mapping import chart_turn, surface_map

    smap = surface_map(model)
    turn, trusted, _ = chart_turn(smap)
    _, area = face_geometry(smap.mesh.positions.astype(np.float64), smap.mesh.faces)
    w, t = area[trusted], turn[trusted]
    order = np.argsort(t)
    p99 = float(t[order][np.searchsorted(np.cumsum(w[order]) / w.sum(), 0.99)])
    return {"case": f"charts/{model}", "faces": int(len(turn)),
            "trusted_area_share": round(float(w.sum() / area.sum()), 3),
            "turned_over_10deg_share": round(float(w[t > 10.0].sum() / w.sum()), 4),
            "turn_p99_deg": round(p99, 1), "load_avg_1min": _load()}


def main() -> None:
    global SAVE
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="ink only, threshold only")
    parser.add_argument("--save", type=Path, default=None, help="write every render here")
    parser.add_argument("--only", default=None,
                        help="comma-separated case prefixes (quad, model, flat, sphere, grazing, "
                             "layouts, bound, window, charts, borders)")
    args = parser.parse_args()
    SAVE = args.save
    os.environ.setdefault("XDG_CACHE_HOME", tempfile.mkdtemp(prefix="tamgen-bench-cache-"))
    only = set(args.only.split(",")) if args.only else None

    def wanted(kind: str) -> bool:
        return only is None or kind in only

    from tamgen.render import Scene
    from tamgen.render.gl.context import offscreen_context

    ctx = offscreen_context()
    print(json.dumps({"case": "machine", "cpus": os.cpu_count(),
                      "renderer": ctx.info.get("GL_RENDERER"), "load_avg_1min": _load()}),
          flush=True)
    packs = PACKS[:1] if args.quick else PACKS
    scene = Scene(WIDTH, HEIGHT)
    scene.silhouettes = False
    if wanted("quad"):
        for pack in packs:
            for tone in ("threshold",) if args.quick else ("threshold", "blend"):
                print(json.dumps(quad_rows(scene, pack, tone)), flush=True)
    if wanted("model"):
        for model in ("goblet", "spring"):
            for pack in packs:
                print(json.dumps(model_row(scene, model, pack)), flush=True)
    if wanted("layouts"):
        for model in ("goblet", "spring"):
            print(json.dumps(layouts_row(scene, model)), flush=True)
    if wanted("flat"):
        with tempfile.TemporaryDirectory() as tmp:
            stl = box_stl(Path(tmp))
            for pack in packs:
                print(json.dumps(flat_row(scene, "box-stl", str(stl), pack,
                                          rotation=(30.0, 35.0), ambient=0.3)), flush=True)
                print(json.dumps(flat_row(scene, "plane-front", plane_mesh("front"), pack,
                                          rotation=(10.0, 10.0), light=(0.0, 40.0))),
                      flush=True)
                print(json.dumps(flat_row(scene, "plane-up", plane_mesh("up"), pack,
                                          rotation=(10.0, 50.0))), flush=True)
    if wanted("sphere"):
        print(json.dumps(sphere_row(scene)), flush=True)
    if wanted("grazing"):
        for pack in packs:
            print(json.dumps(grazing_row(scene, pack)), flush=True)
    if wanted("bound"):
        for pack in packs:
            for along in (False, True):
                print(json.dumps(spring_bound_row(scene, pack, along)), flush=True)
    if wanted("window"):
        for pack in packs:
            print(json.dumps(goblet_window_row(scene, pack)), flush=True)
    if wanted("charts"):
        for model in ("goblet", "x29", "fractal", "cc-cube", "cross", "vw", "spring"):
            print(json.dumps(charts_row(model)), flush=True)
    if wanted("borders"):
        for model in ("goblet", "x29", "fractal", "cc-cube", "cross", "vw", "spring"):
            print(json.dumps(borders_row(scene, model)), flush=True)
    scene.release()


if __name__ == "__main__":
    main()
