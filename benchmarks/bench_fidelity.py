"""Does the previewer draw the pack the artist made?  Figures from rendered PNGs alone.

Prints one JSON object per line.  For every pack and sketch tone mode, a
face-on quad fills the frame (``--ambient 0``, screen-space coordinates at
stroke scale 1: one texel per pixel), lit so that the wanted darkness
``(1 - I) * darkest tone`` is a chosen value.  A tile-sized crop from the
middle of the frame is aligned with the pack's image by circular
cross-correlation (the screen-space tile is a circular shift of the image)
and compared:

* ``fidelity``: at each of the pack's own tones, the correlation of the crop
  with that tone's image and the mean absolute difference of darkness
  (the issue's bar: correlation >= 0.97, difference <= 0.02);
* ``between``: at the midpoint of two tones, the share of 25-75 % grey
  pixels over the mean share of the two tones' own images (bar <= 1.25), and
  the standard deviation of darkness after a 16 px Gaussian blur over the
  larger of the two tones' own (bar <= 1.25); and the share of pixels that
  are neither the lighter nor the darker tone's (within 1.5/255): strokes
  part way on, half-grey ghosts (``neither_share``);
* ``tone_error``: the largest difference between the crop's mean darkness
  and the darkness asked for, over the tones, the midpoints and six light
  levels (bar <= 0.03).

Packs: the bundled pencil and ink, the crosshatch preset, a pack made from a
user's own tapered stroke image, a pack with uneven ``--targets``, and a
1024 px ink pack (generated once with fixed seeds, kept in ``--packs-dir``).  Modes: every
sketch tone mode of the installed code (``--modes``).  ``--baseline-python``
runs the same measurement with another installation's interpreter (e.g. a
checkout of the previous release in its own venv) in the same run, its lines
marked ``"code": "baseline"``; ``--web`` measures the exported web viewer from
a headless Chromium screenshot as well (``"source": "web"``).  ``--save DIR``
writes every crop beside its tone image as PNGs to look at.

    python benchmarks/bench_fidelity.py [--packs pencil,ink] [--modes threshold,blend]
        [--web] [--save DIR] [--baseline-python PATH]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

ZOOM = 2.4  # the face-on quad fills the frame (tests/test_render_tone.py)
MARGIN = 32  # frame pixels around the tile-sized crop
BLUR_SIGMA = 16.0
GREY = (0.25, 0.75)
INTENSITIES = (0.87, 0.64, 0.5, 0.34, 0.17)
PACKS = ("pencil", "ink", "crosshatch", "stroke-image", "uneven", "ink-1024")
UNEVEN_TARGETS = [0.05, 0.12, 0.4, 0.46, 0.75]


# ----------------------------------------------------------------- packs


def lens_stroke(path: Path) -> Path:
    """A user's brush: a lens-shaped stroke, tapering to points at both ends, soft-edged."""
    from PIL import Image

    w, h = 600, 40
    x = (np.arange(w) + 0.5) / w
    half = 0.5 * (h - 4) * np.sin(np.pi * x) ** 0.8  # half-width along the stroke
    y = np.abs(np.arange(h)[:, None] + 0.5 - h / 2)
    cover = np.clip(half[None, :] - y + 0.5, 0.0, 1.0)
    Image.fromarray(np.rint(255 * (1.0 - 0.9 * cover)).astype(np.uint8)).save(path)
    return path


def load_packs(names: list[str], folder: Path) -> dict:
    import tamgen
    from tamgen.bundled import resolve_pack

    packs = {}
    for name in names:
        if name in ("pencil", "ink"):
            packs[name] = tamgen.load_pack(resolve_pack(name))
            continue
        where = folder / name
        if (where / "manifest.json").is_file():
            packs[name] = tamgen.load_pack(where)
            continue
        if name == "crosshatch":
            pack = tamgen.generate("crosshatch", seed=1)
        elif name == "stroke-image":
            stroke = lens_stroke(folder / "lens-stroke.png")
            pack = tamgen.generate("pencil", seed=1, overrides={"style": "image",
                                                                "stroke_image": str(stroke)})
        elif name == "uneven":
            pack = tamgen.generate("ink", seed=1, overrides={"targets": UNEVEN_TARGETS})
        elif name == "ink-1024":
            pack = tamgen.generate("ink", seed=1, overrides={"size": 1024, "candidates": 16})
        else:
            raise SystemExit(f"unknown pack {name!r}; choose from {', '.join(PACKS)}")
        pack.manifest["name"] = name
        tamgen.write_pack(pack, where, force=True)
        packs[name] = tamgen.load_pack(where)
    return packs


# ----------------------------------------------------------------- figures


def darkness_of(image: np.ndarray) -> np.ndarray:
    """Darkness (0 = paper, 1 = ink) of an RGB frame or a uint8 tone image."""
    grey = image.astype(np.float64)
    if grey.ndim == 3:
        grey = grey.mean(axis=2)
    return 1.0 - grey / 255.0


def crop(frame: np.ndarray, tile: int) -> np.ndarray:
    h, w = frame.shape[:2]
    top, left = (h - tile) // 2, (w - tile) // 2
    return darkness_of(frame[top:top + tile, left:left + tile])


def align(crop_d: np.ndarray, image_d: np.ndarray) -> np.ndarray:
    """``crop_d`` circularly shifted onto ``image_d`` (by the largest cross-correlation)."""
    a = np.fft.rfft2(crop_d - crop_d.mean())
    b = np.fft.rfft2(image_d - image_d.mean())
    xc = np.fft.irfft2(a * np.conj(b), s=crop_d.shape)
    dy, dx = np.unravel_index(int(np.argmax(xc)), xc.shape)
    return np.roll(crop_d, (-dy, -dx), axis=(0, 1))


def compare(crop_d: np.ndarray, image_d: np.ndarray) -> tuple[float, float]:
    aligned = align(crop_d, image_d)
    a, b = aligned - aligned.mean(), image_d - image_d.mean()
    denom = math.sqrt(float((a * a).sum() * (b * b).sum()))
    corr = float((a * b).sum() / denom) if denom > 0 else (1.0 if np.allclose(a, b) else 0.0)
    return corr, float(np.abs(aligned - image_d).mean())


def grey_share(d: np.ndarray) -> float:
    return float(((d > GREY[0]) & (d < GREY[1])).mean())


def blur_std(d: np.ndarray) -> float:
    from scipy import ndimage

    return float(ndimage.gaussian_filter(d, BLUR_SIGMA, mode="wrap").std())


# ----------------------------------------------------------------- renderers


def face_on_quad():
    import trimesh

    verts = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]
    return trimesh.Trimesh(vertices=verts, faces=[[0, 1, 2], [0, 2, 3]], process=False)


def intensity_for(darkness: float, darkest: float) -> float:
    return float(np.clip(1.0 - darkness / darkest, 0.0, 1.0))


def light_for(intensity: float) -> tuple[float, float]:
    """A light from the viewer, raised so the face-on quad receives ``intensity``."""
    return (0.0, math.degrees(math.acos(intensity)))


class PreviewerFrames:
    """Frames of ``tamgen.render.Scene`` (what ``tamgen render`` and ``view`` draw)."""

    source = "previewer"

    def __init__(self, pack, mode: str) -> None:
        from tamgen.render import Scene

        tile = pack.sizes[0]
        self.scene = Scene(tile + 2 * MARGIN, tile + 2 * MARGIN)
        self.scene.set_mesh(face_on_quad())
        self.scene.set_pack(pack)
        self.scene.rotation, self.scene.zoom, self.scene.ambient = (0.0, 0.0), ZOOM, 0.0
        self.scene.silhouettes = False
        self.scene.tone = mode

    def frame(self, intensity: float) -> np.ndarray:
        self.scene.light = light_for(intensity)
        return self.scene.render()

    def close(self) -> None:
        self.scene.release()


class WebFrames:
    """Screenshots of the exported web viewer in headless Chromium (SwiftShader)."""

    source = "web"

    def __init__(self, pack, mode: str, browser, folder: Path) -> None:
        try:
            from tamgen.render.web import export as web
        except ImportError:  # before the restructure
            from tamgen.export import web

        tile = pack.sizes[0]
        self.size = tile + 2 * MARGIN
        out = folder / f"web-{pack.name}"
        if not out.exists():
            content = web.WebContent(meshes=(web.prepare_mesh(face_on_quad()),))
            web.export_web(pack, out, content)
        self.page = browser.new_page()
        self.page.goto((out / "index.html").as_uri() + f"?ui=0&silhouettes=0&tone={mode}"
                       f"&rotate=0,0&zoom={ZOOM}")
        self.page.wait_for("window.tamViewer && (tamViewer.ready || tamViewer.error)",
                           timeout=180)
        error = self.page.evaluate("tamViewer.error")
        if error:
            raise SystemExit(f"web viewer: {error}")
        drawn = self.page.evaluate("tamViewer.drawn.tone")
        if drawn != mode:
            raise SystemExit(f"web viewer drew tone {drawn}, not {mode}")

    def frame(self, intensity: float) -> np.ndarray:
        light = list(light_for(intensity))
        frames = self.page.evaluate("tamViewer.frames")  # before the change: no race
        self.page.evaluate(f"tamViewer.set({{ambient: 0, light: {json.dumps(light)}}})")
        self.page.wait_for(f"tamViewer.frames > {frames}", timeout=60)
        shot = self.page.screenshot()
        h, w = shot.shape[:2]
        top, left = (h - self.size) // 2, (w - self.size) // 2
        return shot[top:top + self.size, left:left + self.size]

    def close(self) -> None:
        pass


# ----------------------------------------------------------------- measurement


def measured_tones(pack) -> np.ndarray:
    """Mean darkness of every tone at the finest level (the previewer's tone map)."""
    return np.array([float(pack.darkness(t, 0).mean()) for t in range(pack.n_tones)])


def measure(pack, frames, save: Path | None, label: str) -> dict:

    tile = pack.sizes[0]
    tones = measured_tones(pack)
    darkest = float(tones[-1])
    images = [darkness_of(pack.images[t][0]) for t in range(pack.n_tones)]
    corr, mad, errors = [], [], []
    crops = {}
    for t in range(pack.n_tones):
        c = crop(frames.frame(intensity_for(float(tones[t]), darkest)), tile)
        crops[f"tone{t}"] = c
        r, m = compare(c, images[t])
        corr.append(round(r, 4))
        mad.append(round(m, 4))
        errors.append(abs(float(c.mean()) - float(tones[t])))
    grey_ratio, blur_ratio, mid_grey, mid_blur, neither = [], [], [], [], []
    for t in range(pack.n_tones - 1):
        want = 0.5 * float(tones[t] + tones[t + 1])
        c = crop(frames.frame(intensity_for(want, darkest)), tile)
        crops[f"mid{t}-{t + 1}"] = c
        errors.append(abs(float(c.mean()) - want))
        shifted = align(c, images[t + 1])
        off = np.minimum(np.abs(shifted - images[t]), np.abs(shifted - images[t + 1]))
        neither.append(round(float((off > 1.5 / 255).mean()), 4))
        own_grey = 0.5 * (grey_share(images[t]) + grey_share(images[t + 1]))
        own_blur = max(blur_std(images[t]), blur_std(images[t + 1]))
        mid_grey.append(round(grey_share(c), 4))
        mid_blur.append(round(blur_std(c), 4))
        grey_ratio.append(round(grey_share(c) / max(own_grey, 1e-9), 3))
        blur_ratio.append(round(blur_std(c) / max(own_blur, 1e-9), 3))
    light_blur = []
    for intensity in INTENSITIES:
        c = crop(frames.frame(intensity), tile)
        errors.append(abs(float(c.mean()) - (1.0 - intensity) * darkest))
        light_blur.append(round(blur_std(c), 4))
    if save is not None:
        save_crops(save / label, crops, images, tones)
    return {"corr_min": min(corr), "mad_max": max(mad), "corr": corr, "mad": mad,
            "grey_ratio_max": max(grey_ratio), "blur_ratio_max": max(blur_ratio),
            "grey_ratio": grey_ratio, "blur_ratio": blur_ratio,
            "neither_share_max": max(neither), "neither_share": neither,
            "mid_grey_share": mid_grey, "mid_blur_std": mid_blur,
            "light_levels": list(INTENSITIES), "blur_std_at_light_levels": light_blur,
            "own_blur_std": [round(blur_std(d), 4) for d in images],
            "tone_error_max": round(max(errors), 4),
            "passes": bool(min(corr) >= 0.97 and max(mad) <= 0.02 and max(grey_ratio) <= 1.25
                           and max(blur_ratio) <= 1.25 and max(errors) <= 0.03)}


def save_crops(folder: Path, crops: dict, images: list, tones) -> None:
    """Each tone's aligned crop beside the tone's image; midpoints beside both tones."""
    from PIL import Image

    folder.mkdir(parents=True, exist_ok=True)

    def png(d: np.ndarray) -> np.ndarray:
        return np.rint(255.0 * (1.0 - np.clip(d, 0.0, 1.0))).astype(np.uint8)

    gap = np.full((images[0].shape[0], 8), 255, np.uint8)
    for name, c in crops.items():
        if name.startswith("tone"):
            t = int(name[4:])
            row = [png(align(c, images[t])), gap, png(images[t])]
        else:
            a, b = (int(v) for v in name[3:].split("-"))
            row = [png(images[a]), gap, png(align(c, images[b])), gap, png(images[b])]
        Image.fromarray(np.hstack(row)).save(folder / f"{name}.png")


# ----------------------------------------------------------------- main


def run(args, code: str) -> None:
    packs_dir = Path(args.packs_dir)
    packs_dir.mkdir(parents=True, exist_ok=True)
    packs = load_packs(args.packs.split(","), packs_dir)
    save = Path(args.save) if args.save else None
    modes = args.modes.split(",")
    browser = None
    if args.web:
        from headless_chromium import Browser, find_chromium

        if find_chromium() is None:
            raise SystemExit("--web needs chromium (apt-get install chromium)")
        size = max(p.sizes[0] for p in packs.values()) + 2 * MARGIN
        browser = Browser(size, size)
    web_dir = Path(tempfile.mkdtemp(prefix="bench-fidelity-web-"))
    try:
        for name, pack in packs.items():
            sources = [("previewer", None)] + ([("web", browser)] if browser else [])
            for mode in modes:
                for source, b in sources:
                    t0 = time.perf_counter()
                    frames = (PreviewerFrames(pack, mode) if b is None
                              else WebFrames(pack, mode, b, web_dir))
                    try:
                        label = f"{code}-{source}-{name}-{mode}"
                        row = {"case": f"fidelity/{name}/{mode}", "pack": name, "mode": mode,
                               "source": source, "code": code, "size": pack.sizes[0],
                               "tones": pack.n_tones,
                               **measure(pack, frames, save, label),
                               "seconds": round(time.perf_counter() - t0, 1),
                               "load": [round(v, 2) for v in os.getloadavg()]}
                    finally:
                        frames.close()
                    print(json.dumps(row), flush=True)
    finally:
        if browser is not None:
            browser.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--packs", default=",".join(PACKS))
    parser.add_argument("--modes", default=None, help="sketch tone modes (default: all)")
    parser.add_argument("--web", action="store_true", help="also the web viewer in Chromium")
    parser.add_argument("--save", default=None, help="folder for the crops as PNGs")
    parser.add_argument("--packs-dir", default=os.path.join(tempfile.gettempdir(),
                                                            "tamgen-bench-fidelity-packs"))
    parser.add_argument("--baseline-python", default=None,
                        help="interpreter of another installation to measure in the same run")
    parser.add_argument("--code", default="this", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.modes is None:
        try:
            from tamgen.tone_map import TONE_MODES
        except ImportError:  # before the restructure
            from tamgen.render.tone_map import TONE_MODES

        args.modes = ",".join(TONE_MODES)
    print(json.dumps({"case": "machine", "code": args.code,
                      "load": [round(v, 2) for v in os.getloadavg()]}), flush=True)
    if args.baseline_python:
        cmd = [args.baseline_python, __file__, "--packs", args.packs, "--code", "baseline",
               "--packs-dir", args.packs_dir]
        if args.save:
            cmd += ["--save", args.save]
        if args.web:
            cmd.append("--web")
        # The baseline's own modes; its lines go straight through.
        subprocess.run(cmd, check=True)
    run(args, args.code)


if __name__ == "__main__":
    main()
