"""The bundled vehicles: a forward-swept-wing jet (``x29``) and a Beetle-shaped car (``vw``).

Lofted superellipse and airfoil sections, assembled from closed parts, with
per-part normals so wing edges, fins and wheel rims read as creases.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .shapes import torus

if TYPE_CHECKING:
    import trimesh


# --------------------------------------------------------------------------- vehicles
# The seed's X29 and VW Beetle files cannot ship, so both are built from parts:
# lofted cross-sections and swept profiles, each part closed and consistently
# wound, the parts overlapping where the real ones join.  Normals are split at
# edges sharper than ``_CREASE_DEG`` so wing edges, fins and wheel rims read as
# creases while the rounded bodies stay smooth.

_CREASE_DEG = 35.0


def _loft(rings: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Closed tube through ``rings`` (S, N, 3), each end capped by a fan to its centre."""
    s, n, _ = rings.shape
    verts = rings.reshape(-1, 3)
    i, j = np.meshgrid(np.arange(s - 1), np.arange(n), indexing="ij")
    a = i * n + j
    b = i * n + (j + 1) % n
    c, d = a + n, b + n
    faces = [np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)]
    k = np.arange(n)
    first, last = len(verts), len(verts) + 1
    verts = np.vstack([verts, rings[0].mean(axis=0), rings[-1].mean(axis=0)])
    faces.append(np.stack([np.full(n, first), (k + 1) % n, k], -1))
    faces.append(np.stack([np.full(n, last), (s - 1) * n + k, (s - 1) * n + (k + 1) % n], -1))
    return verts, np.concatenate(faces)


def _part(verts: np.ndarray, faces: np.ndarray) -> trimesh.Trimesh:
    """A closed part, merged and wound outward."""
    import trimesh

    mesh = trimesh.Trimesh(vertices=verts, faces=faces, process=True)
    mesh.update_faces(mesh.nondegenerate_faces())
    mesh.remove_unreferenced_vertices()
    mesh.fix_normals()
    return mesh


def _assemble(parts: list[trimesh.Trimesh]) -> trimesh.Trimesh:
    """Concatenate parts and split their normals at creases."""
    import trimesh

    whole = trimesh.util.concatenate(parts)
    return trimesh.graph.smooth_shade(whole, angle=np.radians(_CREASE_DEG), facet_minarea=None)


def _superellipse(n: int, power: float) -> np.ndarray:
    """``n`` points (cos, sin)-like around a superellipse |x|^p + |y|^p = 1, from +x."""
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    c, s = np.cos(t), np.sin(t)
    e = 2.0 / power
    return np.stack([np.sign(c) * np.abs(c) ** e, np.sign(s) * np.abs(s) ** e], -1)


def _airfoil(n: int, thickness: float) -> np.ndarray:
    """A symmetric NACA 4-digit section as a closed ring of ``2n - 2`` (x, y) points.

    x runs from the leading edge (0) to the trailing edge (1); cosine spacing
    puts points where the curvature is.
    """
    x = 0.5 * (1.0 - np.cos(np.linspace(0.0, np.pi, n)))
    y = 5.0 * thickness * (0.2969 * np.sqrt(x) - 0.1260 * x - 0.3516 * x ** 2
                           + 0.2843 * x ** 3 - 0.1036 * x ** 4)
    y[-1] = 0.0  # a closed, sharp trailing edge
    upper = np.stack([x, y], -1)
    lower = np.stack([x[-2:0:-1], -y[-2:0:-1]], -1)
    return np.vstack([upper, lower])


def _surface(root: tuple[float, float, float], tip: tuple[float, float, float],
             root_chord: float, tip_chord: float, thickness: float, *,
             vertical: bool = False, stations: int = 6, n: int = 14) -> trimesh.Trimesh:
    """A wing, canard or fin: an airfoil lofted from root to tip leading edges.

    Chords run along -x (nose at +x).  A horizontal surface spans along z, a
    vertical one along y.
    """
    section = _airfoil(n, thickness)
    root_p, tip_p = np.asarray(root, float), np.asarray(tip, float)
    rings = []
    for t in np.linspace(0.0, 1.0, stations):
        le = (1.0 - t) * root_p + t * tip_p
        chord = (1.0 - t) * root_chord + t * tip_chord
        ring = np.zeros((len(section), 3))
        ring[:, 0] = le[0] - chord * section[:, 0]
        if vertical:
            ring[:, 1] = le[1]
            ring[:, 2] = le[2] + chord * section[:, 1]
        else:
            ring[:, 1] = le[1] + chord * section[:, 1]
            ring[:, 2] = le[2]
        rings.append(ring)
    return _part(*_loft(np.array(rings)))


def _mirror_z(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    verts = np.asarray(mesh.vertices) * [1.0, 1.0, -1.0]
    return _part(verts, np.asarray(mesh.faces)[:, ::-1])


def x29() -> trimesh.Trimesh:
    """Grumman X-29: forward-swept wings, canards ahead of them, one tail fin.

    Metres, nose at +x, y up.  The fuselage is lofted from superelliptic
    sections (round at the nose, boxy where the side intakes widen it).
    """
    # station x, half-width, half-height, centre height
    body = np.array([
        [7.40, 0.00, 0.00, 0.05], [7.20, 0.10, 0.09, 0.05], [6.80, 0.24, 0.21, 0.06],
        [6.20, 0.38, 0.33, 0.08], [5.40, 0.50, 0.44, 0.10], [4.50, 0.58, 0.52, 0.12],
        [3.60, 0.70, 0.58, 0.12], [2.60, 0.92, 0.62, 0.10], [1.60, 1.00, 0.64, 0.08],
        [0.40, 1.00, 0.64, 0.06], [-1.00, 0.98, 0.62, 0.04], [-2.60, 0.90, 0.58, 0.02],
        [-4.20, 0.74, 0.54, 0.02], [-5.60, 0.60, 0.50, 0.04], [-6.80, 0.50, 0.46, 0.06],
        [-7.30, 0.46, 0.44, 0.06],
    ])
    xs = np.linspace(body[0, 0], body[-1, 0], 40)
    half_w, half_h, centre = (np.interp(-xs, -body[:, 0], body[:, k]) for k in (1, 2, 3))
    half_w, half_h = np.maximum(half_w, 1e-3), np.maximum(half_h, 1e-3)
    power = np.interp(xs, [-7.3, -2.0, 2.6, 5.0, 7.4], [2.6, 3.2, 3.4, 2.2, 2.0])
    rings = []
    for x, w, h, c, p in zip(xs, half_w, half_h, centre, power, strict=True):
        ring = _superellipse(24, p)
        rings.append(np.stack([np.full(24, x), c + h * ring[:, 1], w * ring[:, 0]], -1))
    fuselage = _part(*_loft(np.array(rings)))

    # Bubble canopy: a stretched half-ellipsoid sitting on the forward fuselage.
    canopy = _ellipsoid(centre=(4.3, 0.52, 0.0), radii=(1.7, 0.42, 0.42), n_u=20, n_v=10)

    wing_r = _surface(root=(-0.6, 0.02, 0.9), tip=(0.7, 0.06, 4.15),
                      root_chord=3.4, tip_chord=1.1, thickness=0.05)
    canard_r = _surface(root=(2.9, 0.08, 0.9), tip=(1.9, 0.08, 2.6),
                        root_chord=1.7, tip_chord=0.75, thickness=0.06, stations=3)
    fin = _surface(root=(-3.9, 0.45, 0.0), tip=(-6.2, 2.9, 0.0), root_chord=2.9,
                   tip_chord=1.1, thickness=0.06, vertical=True, stations=5)
    # Strakes along the rear fuselage, ending in the X-29's strake flaps.
    strake_r = _surface(root=(-4.2, -0.05, 0.7), tip=(-4.6, -0.05, 1.25),
                        root_chord=3.0, tip_chord=2.5, thickness=0.05, stations=2)
    parts = [fuselage, canopy, wing_r, _mirror_z(wing_r), canard_r, _mirror_z(canard_r),
             fin, strake_r, _mirror_z(strake_r)]
    return _assemble(parts)


def _ellipsoid(centre: tuple[float, float, float], radii: tuple[float, float, float],
               n_u: int, n_v: int, power: float = 2.0) -> trimesh.Trimesh:
    """A (super)ellipsoid as latitude rings about x, capped at both ends of x."""
    cx, cy, cz = centre
    ax, ay, az = radii
    lat = np.linspace(-np.pi / 2, np.pi / 2, n_v + 2)[1:-1]
    ring = _superellipse(n_u, power)
    rings = []
    for phi in lat:
        s, c = np.sin(phi), np.cos(phi)
        e = 2.0 / power
        x = np.sign(s) * np.abs(s) ** e
        r = np.abs(c) ** e
        rings.append(np.stack([np.full(n_u, cx + ax * x), cy + ay * r * ring[:, 1],
                               cz + az * r * ring[:, 0]], -1))
    return _part(*_loft(np.array(rings)))


def vw() -> trimesh.Trimesh:
    """Volkswagen Beetle: round body, four separate fenders, wheels, running boards.

    Metres, front at +x, y up.
    """
    # The body's side profile: (x, roof height, floor height, half-width).
    profile = np.array([
        [2.05, 0.62, 0.42, 0.40], [1.95, 0.78, 0.36, 0.56], [1.70, 0.88, 0.32, 0.64],
        [1.30, 0.96, 0.30, 0.68], [0.80, 1.04, 0.30, 0.70], [0.55, 1.18, 0.30, 0.72],
        [0.30, 1.38, 0.30, 0.74], [0.00, 1.48, 0.30, 0.75], [-0.40, 1.50, 0.30, 0.75],
        [-0.80, 1.44, 0.30, 0.75], [-1.20, 1.30, 0.30, 0.74], [-1.55, 1.10, 0.32, 0.71],
        [-1.85, 0.86, 0.36, 0.64], [-2.02, 0.62, 0.42, 0.52], [-2.08, 0.48, 0.46, 0.40],
    ])
    xs = np.linspace(profile[0, 0], profile[-1, 0], 44)
    roof, floor, half_w = (np.interp(-xs, -profile[:, 0], profile[:, k]) for k in (1, 2, 3))
    n = 28
    ring = _superellipse(n, 2.6)
    rings = []
    for x, top, bottom, w in zip(xs, roof, floor, half_w, strict=True):
        c, h = (top + bottom) / 2.0, (top - bottom) / 2.0
        y = c + h * ring[:, 1]
        # Tumblehome: the glasshouse narrows towards the roof.
        narrowing = 1.0 - 0.22 * np.clip((y - 0.85) / 0.65, 0.0, 1.0)
        rings.append(np.stack([np.full(n, x), y, w * narrowing * ring[:, 0]], -1))
    shell = _part(*_loft(np.array(rings)))

    wheelbase, track, wheel_r = 2.40, 1.30, 0.33
    parts = [shell]
    for axle_x, front in ((wheelbase / 2, True), (-wheelbase / 2, False)):
        for side in (1.0, -1.0):
            hub = np.array([axle_x, wheel_r, side * track / 2])
            parts.extend(_wheel(hub, wheel_r, side))
            parts.append(_fender(hub, wheel_r, side, front))
            if front:
                # Headlight pods on top of the front fenders.
                parts.append(_ellipsoid(centre=(axle_x + 0.48, 0.66, side * 0.63),
                                        radii=(0.12, 0.09, 0.09), n_u=14, n_v=6))
    # Running boards between the fenders, with sharp edges.
    for side in (1.0, -1.0):
        parts.append(_box(lo=(-0.85, 0.24, side * 0.62 - 0.14),
                          hi=(0.85, 0.29, side * 0.62 + 0.14)))
    # Bumpers: thin bars across the front and back.
    for x in (2.12, -2.14):
        parts.append(_box(lo=(x - 0.05, 0.36, -0.74), hi=(x + 0.05, 0.44, 0.74)))
    return _assemble(parts)


def _box(lo: tuple[float, float, float], hi: tuple[float, float, float]) -> trimesh.Trimesh:
    import trimesh

    lo_a, hi_a = np.asarray(lo, float), np.asarray(hi, float)
    box = trimesh.creation.box(extents=hi_a - lo_a)
    box.apply_translation((lo_a + hi_a) / 2.0)
    return box


def _wheel(hub: np.ndarray, radius: float, side: float) -> list[trimesh.Trimesh]:
    """A tyre (a fat torus) and a domed hub cap facing outward."""
    tyre_minor = 0.11
    ring = torus(28, 10, major=radius - tyre_minor, minor=tyre_minor)
    # torus() turns about y; the tyre's axis is z (it rolls along x), a little fat.
    tyre_v = np.asarray(ring.vertices)[:, [0, 2, 1]] * [1.0, 1.0, 1.15] + hub
    tyre_f = np.asarray(ring.faces)
    tyre = _part(tyre_v, tyre_f)
    cap_c = hub + np.array([0.0, 0.0, side * 0.06])
    cap = _ellipsoid(centre=(0.0, 0.0, 0.0), radii=(0.07, 0.2, 0.2), n_u=18, n_v=6)
    # The ellipsoid's long axis is x: turn it so the dome faces out along z.
    cap_v = np.asarray(cap.vertices)[:, [2, 1, 0]] + cap_c
    cap = _part(cap_v, np.asarray(cap.faces)[:, ::-1])
    return [tyre, cap]


def _fender(hub: np.ndarray, radius: float, side: float, front: bool) -> trimesh.Trimesh:
    """A wing over one wheel: a rounded section swept along an arch, stretched into
    the Beetle's teardrop (long forward on the front wheels, back on the rear)."""
    arch_r = radius + 0.08
    theta = np.linspace(np.radians(-4.0), np.radians(184.0), 22)
    if not front:
        theta = theta[::-1]
    path = np.stack([hub[0] + arch_r * np.cos(theta), hub[1] + arch_r * np.sin(theta),
                     np.full_like(theta, hub[2])], -1)
    # Stretch the outer end of the arch into the long teardrop tail.
    tail = np.clip(np.cos(theta) * (1.0 if front else -1.0), 0.0, None)
    path[:, 0] += (0.30 * tail ** 2) * (1.0 if front else -1.0)
    path[:, 1] -= 0.06 * tail
    n = 16
    section = _superellipse(n, 2.4)
    rings = []
    for p, t in zip(path, theta, strict=True):
        radial = np.array([np.cos(t), np.sin(t), 0.0])
        # Thickest over the top of the wheel, thinning towards both ends.
        swell = 0.55 + 0.45 * np.sin(np.clip(t, 0.0, np.pi))
        depth, width = 0.11 * swell + 0.03, 0.17 * swell + 0.05
        centre = p + radial * depth * 0.6 + [0.0, 0.0, side * 0.02 * swell]
        ring = (centre + np.outer(section[:, 1] * depth, radial)
                + np.outer(section[:, 0] * width, [0.0, 0.0, 1.0]))
        rings.append(ring)
    return _part(*_loft(np.array(rings)))


# In the seed system's gallery order.
