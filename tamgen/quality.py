"""The quality report of a pack, read from its PNGs (and its strokes, if any).

* tone: target against measured mean darkness at every (tone, level);
* nesting across tones: a darker image is nowhere lighter than the one before;
* nesting across levels: re-baking ``strokes.json``, in which every stroke is
  drawn into its level and all finer ones, reproduces every image bit for bit;
* seams: the mean difference across the wrap edge over the 99th percentile of
  the differences between neighbouring interior rows (and columns).  A wrapped
  tile stays below about 1.6; a clipped one scores 5 or more;
* evenness: the standard deviation of darkness after a wrap-around box blur
  over 1/8 of the tile.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .errors import TamgenError
from .pack import Pack

SEAM_LIMIT = 2.0
EVENNESS_GOAL = 0.030
DEFAULT_TOLERANCE = 0.02
# Below this edge a level has too few rows for a percentile to mean anything.
SEAM_MIN_SIZE = 32


def seam_ratio(darkness: np.ndarray, axis: int = 0) -> float:
    """Wrap-edge difference over the 99th percentile of interior neighbour differences.

    Parameters
    ----------
    darkness : ndarray
        One tile, (H, W).
    axis : int
        0 compares rows (the top/bottom seam), 1 compares columns (left/right).
    """
    d = np.asarray(darkness)
    # 8-bit grey (255 - 255 darkness) gives the same ratio in whole numbers.
    d = d.astype(np.int16) if d.dtype == np.uint8 else d.astype(np.float64, copy=False)
    if axis == 1:
        d = d.T
    interior = np.abs(np.diff(d, axis=0)).mean(axis=1)
    wrap = float(np.abs(d[0] - d[-1]).mean())
    p99 = float(np.percentile(interior, 99)) if len(interior) else 0.0
    if p99 <= 1e-12:
        return 0.0 if wrap <= 1e-12 else float("inf")
    return wrap / p99


def evenness(darkness: np.ndarray) -> float:
    """Standard deviation of darkness after a wrap-around box blur over 1/8 of the tile."""
    from . import kernels

    d = np.ascontiguousarray(darkness, dtype=np.float64)
    return kernels.box_deviation(d, max(1, d.shape[0] // 8))


def _image_figures(image: np.ndarray) -> tuple[float, float, float, float]:
    """Mean darkness, row and column seam ratios and evenness of one 8-bit image."""
    from . import kernels

    grey = np.ascontiguousarray(image, dtype=np.uint8)
    mean = 1.0 - float(grey.sum(dtype=np.int64)) / (255.0 * grey.size)
    # Darkness is 1 - grey / 255: the ratios are the same on grey, the spread 255 times.
    even = kernels.box_deviation(grey, max(1, grey.shape[0] // 8)) / 255.0
    return mean, seam_ratio(grey, 0), seam_ratio(grey, 1), even


def tone_nesting_violations(pack: Pack) -> list[list[int]]:
    """Pixels where tone ``t`` is lighter than tone ``t - 1``, per (t, level); row 0 is zeros."""
    out = [[0] * pack.n_levels]
    for t in range(1, pack.n_tones):
        out.append([int(np.count_nonzero(pack.images[t][m] > pack.images[t - 1][m]))
                    for m in range(pack.n_levels)])
    return out


def level_nesting(pack: Pack) -> dict[str, Any]:
    """Check the nesting across levels from ``strokes.json`` by re-baking."""
    if pack.strokes is None:
        return {"checked": False, "ok": None,
                "reason": "no strokes.json (hand-made pack): nesting across levels not checked"}
    from .baking import replay_columns
    from .generator import GENERATOR_VERSION
    from .work import WorkLimitError

    try:
        columns = replay_columns(pack)
    except WorkLimitError:
        raise  # too much work to check is no verdict on the pack: the command ends there
    except TamgenError as exc:
        return {"checked": True, "ok": False, "reason": str(exc), "mismatched": []}
    mismatched = [[t, m] for t in range(pack.n_tones) for m in range(pack.n_levels)
                  if t >= len(columns) or not np.array_equal(columns[t][m], pack.images[t][m])]
    made_by = pack.manifest.get("generator_version", 1)
    if mismatched and made_by != GENERATOR_VERSION:
        # Another generator version may draw the same strokes a last bit differently.
        return {"checked": False, "ok": None,
                "reason": f"made by generator version {made_by}, which this tamgen (version "
                          f"{GENERATOR_VERSION}) does not redraw bit for bit: nesting across "
                          "levels not checked (regenerate the pack to check it)"}
    return {"checked": True, "ok": not mismatched, "strokes": len(pack.strokes),
            "mismatched": mismatched,
            "reason": ("re-bake from strokes.json is identical" if not mismatched else
                       f"{len(mismatched)} images differ from a re-bake of strokes.json")}


def inspect_pack(pack: Pack, tolerance: float = DEFAULT_TOLERANCE) -> dict[str, Any]:
    """The quality report of ``pack`` as a JSON-ready dict.

    Parameters
    ----------
    pack : Pack
        The pack to check.
    tolerance : float
        Largest accepted difference between a level's tone and its target.

    Returns
    -------
    dict
        ``ok`` is False when the pack breaks nesting or wrapping, or misses a
        target by more than ``tolerance``; ``problems`` says why.
    """
    figures = [[_image_figures(pack.images[t][m]) for m in range(pack.n_levels)]
               for t in range(pack.n_tones)]
    measured = [[f[0] for f in row] for row in figures]
    targets = pack.targets
    problems: list[str] = []

    tone: dict[str, Any] = {"targets": targets, "measured": measured, "tolerance": tolerance}
    if targets is not None and len(targets) == pack.n_tones:
        errors = [[abs(measured[t][m] - targets[t]) for m in range(pack.n_levels)]
                  for t in range(pack.n_tones)]
        worst = max(max(row) for row in errors)
        tone.update(max_error=worst, ok=worst <= tolerance)
        if worst > tolerance:
            t, m = max(((t, m) for t in range(pack.n_tones) for m in range(pack.n_levels)),
                       key=lambda tm: errors[tm[0]][tm[1]])
            problems.append(f"tone {t} level {m} is {measured[t][m]:.3f}, target "
                            f"{targets[t]:.3f} (off by {worst:.3f} > {tolerance})")
    else:
        tone.update(max_error=None, ok=None)

    violations = tone_nesting_violations(pack)
    total = sum(map(sum, violations))
    nest_tones = {"violations": violations, "total": total, "ok": total == 0}
    if total:
        problems.append(f"{total} pixels are lighter in a darker tone (nesting across tones)")

    nest_levels = level_nesting(pack)
    if nest_levels["ok"] is False:
        problems.append("nesting across levels: " + nest_levels["reason"])

    rows = [[f[1] for f in row] for row in figures]
    cols = [[f[2] for f in row] for row in figures]
    judged = [m for m, s in enumerate(pack.sizes) if s >= SEAM_MIN_SIZE] or [0]
    worst_seam = max(max(rows[t][m], cols[t][m]) for t in range(pack.n_tones) for m in judged)
    seams = {"rows": rows, "cols": cols, "limit": SEAM_LIMIT, "judged_levels": judged,
             "max": worst_seam, "ok": worst_seam <= SEAM_LIMIT}
    if worst_seam > SEAM_LIMIT:
        problems.append(f"a tile does not wrap: seam ratio {worst_seam:.2f} > {SEAM_LIMIT}")

    levels = [[f[3] for f in row] for row in figures]
    even = [row[0] for row in levels]
    evenness_report = {"per_tone": even, "mean": float(np.mean(even)), "goal": EVENNESS_GOAL,
                       "levels": levels}

    return {
        "pack": str(pack.path) if pack.path is not None else pack.name,
        "tones": pack.n_tones,
        "sizes": pack.sizes,
        "preset": pack.manifest.get("preset"),
        "seed": pack.manifest.get("seed"),
        "tone": tone,
        "nesting_tones": nest_tones,
        "nesting_levels": nest_levels,
        "seams": seams,
        "evenness": evenness_report,
        "ok": not problems,
        "problems": problems,
    }


def format_report(report: dict[str, Any]) -> str:
    """The report as the table ``tamgen inspect`` prints."""
    sizes = report["sizes"]
    tone = report["tone"]
    lines = []
    head = f"pack {report['pack']}: {report['tones']} tones x {len(sizes)} levels " \
           f"({sizes[0]}..{sizes[-1]} px)"
    if report.get("preset"):
        head += f", preset {report['preset']}, seed {report['seed']}"
    lines.append(head)
    judged = report["seams"]["judged_levels"]
    seam_sizes = f"{sizes[judged[0]]}..{sizes[judged[-1]]} px"
    lines.append("measured darkness per level (target in the second column)")
    lines.append(f"seam r/c: worst of rows / columns over levels {seam_sizes}; "
                 "even: evenness of the finest level")
    cols = "".join(f"{s:>7}" for s in sizes)
    lines.append(f"tone  target{cols}   seam r/c  even")
    for t in range(report["tones"]):
        target = tone["targets"][t] if tone["targets"] is not None else None
        cells = "".join(f"{v:7.3f}" for v in tone["measured"][t])
        # The same levels as the summary's worst seam, so the column's largest value is it.
        row_seam = max(report["seams"]["rows"][t][m] for m in judged)
        col_seam = max(report["seams"]["cols"][t][m] for m in judged)
        seam = f"{row_seam:4.2f}/{col_seam:4.2f}"
        even = report["evenness"]["per_tone"][t]
        tgt = f"{target:6.3f}" if target is not None else "     -"
        lines.append(f"{t:>4}  {tgt}{cells}  {seam:>9}  {even:.3f}")
    nest = report["nesting_tones"]
    lines.append(f"nesting across tones:  {nest['total']} violating pixels")
    lines.append(f"nesting across levels: {report['nesting_levels']['reason']}")
    err = tone["max_error"]
    err_txt = "no targets" if err is None else f"{err:.3f} (tolerance {tone['tolerance']:.3f})"
    lines.append(f"worst tone error {err_txt};  worst seam {report['seams']['max']:.2f} "
                 f"({seam_sizes}, limit {SEAM_LIMIT});  evenness {report['evenness']['mean']:.3f} "
                 f"(goal {EVENNESS_GOAL})")
    if report["ok"]:
        lines.append("OK")
    else:
        lines.extend(f"FAIL: {p}" for p in report["problems"])
    return "\n".join(lines)
