"""``Lines``: which edges a frame draws as lines, how they look, and the pass that draws them.

Each frame the silhouette, crease and boundary edges are chained, cut to
their visible runs against the frame's depth (tested on the GPU at the
samples, :mod:`.visibility`), cleaned, and drawn as screen-space quads with
mitred joints (:mod:`.chains`); the hidden-line test is in the line shader,
against the mesh's multisampled depth.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .. import settings
from ..camera import camera_distance
from ..colors import parse_color
from ..gl.programs import build_program, set_uniform
from ..gl.units import DEPTH_UNIT
from . import chains
from .visibility import GpuDepthProbe, build_probe_program

if TYPE_CHECKING:
    import moderngl

    from .edges import EdgeTable

_CORNERS = np.array([[0, -1], [0, 1], [1, -1], [1, 1]], dtype=np.float32)


class Lines:
    """The line settings of a scene (``scene.lines``) and the GPU objects that draw them.

    Parameters
    ----------
    silhouettes, boundaries : bool
        Draw silhouette edges / open-boundary edges.  Boundaries are on by
        default: where an open mesh (a sheet, a cut-away shell, a scan with
        holes) ends is part of its outline, which silhouettes alone never
        draw; a closed mesh has none, so the default changes nothing there.
    creases : float or None
        Also draw edges whose dihedral angle exceeds this many degrees.
    width : float
        Line width in pixels.
    color : colour
        ``#RRGGBB``, a CSS name or an (r, g, b) triple.
    depth_scaled : bool
        Thin lines with distance (Lake et al.) instead of a uniform width.
    """

    silhouettes = settings.flag()
    boundaries = settings.flag()
    creases = settings.number(0.0, 180.0, optional=True)
    width = settings.number(0.0, low_open=True)
    color = settings.color()
    depth_scaled = settings.flag()

    def __init__(self, silhouettes: bool = True, creases: float | None = None,
                 boundaries: bool = True, width: float = 2.0, color: Any = "#000000",
                 depth_scaled: bool = False) -> None:
        self.silhouettes = silhouettes
        self.creases = creases
        self.boundaries = boundaries
        self.width = width
        self.color = color
        self.depth_scaled = depth_scaled
        self._creases: tuple[EdgeTable, float, np.ndarray] | None = None
        self._gpu: dict[str, Any] = {}

    @property
    def any(self) -> bool:
        """Whether any line set is switched on."""
        return bool(self.silhouettes or self.creases is not None or self.boundaries)

    def sets(self, edges: EdgeTable, eye: np.ndarray) -> dict[str, np.ndarray]:
        """Edge indices of every line set drawn, seen from ``eye`` (model space).

        Keys ``silhouettes``, ``creases``, ``boundaries`` (those switched on);
        an edge in several sets is kept only in the first of them.
        """
        found: dict[str, np.ndarray] = {}
        if self.silhouettes:
            found["silhouettes"] = edges.silhouettes(eye)
        if self.creases is not None:
            angle = float(self.creases)
            cached = self._creases
            if cached is None or cached[0] is not edges or cached[1] != angle:
                self._creases = cached = (edges, angle, edges.creases(angle))
            found["creases"] = cached[2]
        if self.boundaries and len(edges.boundary):
            found["boundaries"] = edges.boundary
        seen = np.zeros(0, np.int64)
        for name, ids in found.items():
            found[name] = np.setdiff1d(ids, seen) if len(seen) else ids
            seen = np.union1d(seen, ids)
        return found

    def draw(self, ctx: moderngl.Context, edges: EdgeTable, sets: dict[str, np.ndarray],
             mv: np.ndarray, proj: np.ndarray, targets: dict[str, Any],
             programs: dict[tuple, Any], frame_size: tuple[int, int]
             ) -> dict[str, list[chains.Run]]:
        """Chain, cut, clean and draw the line sets into ``targets``; return the runs drawn.

        ``programs`` is the scene's program cache (released with the scene).
        """
        lines = chains.frame_lines(edges.points, edges.edges, sets, mv, proj,
                                   self.depth_probe(ctx, targets, programs), float(self.width))
        if len(lines.instances):
            self._draw_quads(ctx, lines.instances, targets, programs, frame_size)
        return lines.runs

    def depth_probe(self, ctx: moderngl.Context, targets: dict[str, Any],
                     programs: dict[tuple, Any]) -> GpuDepthProbe:
        """The frame's depth for cutting line runs, tested where the samples are."""
        msaa = targets["samples"] > 0
        key = ("line_visibility", msaa)
        probe = self._gpu.get("probe")
        if probe is None or probe.program is not programs.get(key):
            if probe is not None:
                probe.release()
            if key not in programs:
                programs[key] = build_probe_program(ctx, msaa)
            probe = self._gpu["probe"] = GpuDepthProbe(ctx, targets["depth"], programs[key])
        probe.use_depth(targets["depth"])
        return probe

    def _draw_quads(self, ctx: moderngl.Context, segments: np.ndarray, targets: dict[str, Any],
                    programs: dict[tuple, Any], frame_size: tuple[int, int]) -> None:
        """Draw run segments, (n, 16) window ``prev, p0, p1, next`` (:mod:`.chains`)."""
        import moderngl

        msaa = targets["samples"] > 0
        key = ("lines", msaa)
        if key not in programs:
            programs[key] = build_program(ctx, "lines", {"MSAA": int(msaa)})
        prog = programs[key]
        gpu = self._gpu
        need = segments.nbytes
        if gpu.get("prog") is not prog or gpu["capacity"] < need:
            for name in ("vao", "inst"):
                if name in gpu:
                    gpu[name].release()
            capacity = max(need, 1 << 16, 2 * gpu.get("capacity", 0))
            if "corners" not in gpu:
                gpu["corners"] = ctx.buffer(_CORNERS.tobytes())
            gpu["inst"] = ctx.buffer(reserve=capacity, dynamic=True)
            gpu["vao"] = ctx.vertex_array(prog, [
                (gpu["corners"], "2f", "in_corner"),
                (gpu["inst"], "4f 4f 4f 4f/i", "in_prev", "in_p0", "in_p1", "in_next"),
            ])
            gpu["capacity"], gpu["prog"] = capacity, prog
        gpu["inst"].write(segments.tobytes())

        width, height = frame_size
        targets["lines"].use()
        ctx.enable_only(moderngl.NOTHING)  # the hidden-line test is in the shader
        targets["depth"].use(location=DEPTH_UNIT)
        set_uniform(prog, "u_depth", DEPTH_UNIT)
        set_uniform(prog, "u_viewport", (float(width), float(height)))
        set_uniform(prog, "u_half_width", float(self.width) / 2.0)
        # Nominal width at the distance where zoom 1 puts the model's centre.
        set_uniform(prog, "u_ref_depth", camera_distance(width, height, 1.0))
        set_uniform(prog, "u_depth_scale", 1.0 if self.depth_scaled else 0.0)
        rgb = parse_color(self.color)
        set_uniform(prog, "u_line_color", (rgb[0] / 255.0, rgb[1] / 255.0, rgb[2] / 255.0))
        gpu["vao"].render(moderngl.TRIANGLE_STRIP, vertices=4, instances=len(segments))

    def release(self) -> None:
        """Free the pass's GPU objects (they are made again on the next frame)."""
        for name in ("vao", "inst", "corners", "probe"):
            if name in self._gpu:
                self._gpu[name].release()
        self._gpu = {}
