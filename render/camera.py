"""Camera, model rotation and light direction as plain numpy matrices.

Conventions (also stated in ``tamgen render --help``): the model sits at the
origin inside the unit sphere, the camera looks down -z from +z; yaw turns the
model about the vertical axis, pitch about the horizontal one.  The light is a
direction in eye space: azimuth 0 = from the viewer, +90 = from the viewer's
right, -90 = from the left; elevation is measured up from the horizontal.
"""

from __future__ import annotations

import math

import numpy as np

from . import settings

FOV_Y_DEG = 30.0
_MARGIN = 1.08  # fraction of the frame the unit sphere may fill, inverted


def rotation(yaw_deg: float, pitch_deg: float) -> np.ndarray:
    """Model rotation (3, 3): yaw about +y, then pitch about +x."""
    y, p = math.radians(yaw_deg), math.radians(pitch_deg)
    ry = np.array([[math.cos(y), 0.0, math.sin(y)],
                   [0.0, 1.0, 0.0],
                   [-math.sin(y), 0.0, math.cos(y)]])
    rx = np.array([[1.0, 0.0, 0.0],
                   [0.0, math.cos(p), -math.sin(p)],
                   [0.0, math.sin(p), math.cos(p)]])
    return rx @ ry


def light_direction(azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """Unit vector towards the light in eye space."""
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    return np.array([math.cos(el) * math.sin(az), math.sin(el), math.cos(el) * math.cos(az)])


def camera_distance(width: int, height: int, zoom: float) -> float:
    """Distance from the eye to the origin that fits the unit sphere, divided by ``zoom``."""
    half_y = math.radians(FOV_Y_DEG) / 2.0
    half_x = math.atan(math.tan(half_y) * width / height)
    return _MARGIN / math.sin(min(half_x, half_y)) / zoom


def perspective(width: int, height: int, near: float, far: float) -> np.ndarray:
    """OpenGL projection matrix (4, 4), row-major numpy."""
    f = 1.0 / math.tan(math.radians(FOV_Y_DEG) / 2.0)
    aspect = width / height
    return np.array([[f / aspect, 0.0, 0.0, 0.0],
                     [0.0, f, 0.0, 0.0],
                     [0.0, 0.0, (far + near) / (near - far), 2.0 * far * near / (near - far)],
                     [0.0, 0.0, -1.0, 0.0]])


def view_setup(width: int, height: int, yaw: float, pitch: float,
               zoom: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """(model-view 4x4, projection 4x4, eye position in model space, eye distance)."""
    d = camera_distance(width, height, zoom)
    r = rotation(yaw, pitch)
    mv = np.eye(4)
    mv[:3, :3] = r
    mv[2, 3] = -d
    near = max(d - 1.5, 0.02)
    far = d + 1.5
    eye_model = r.T @ np.array([0.0, 0.0, d])
    return mv, perspective(width, height, near, far), eye_model, d


def gl_matrix(m: np.ndarray) -> bytes:
    """A numpy (row-major) matrix as the column-major float32 bytes GL expects."""
    return np.ascontiguousarray(m.T, dtype=np.float32).tobytes()


def to_window(points: np.ndarray, mv: np.ndarray, proj: np.ndarray, width: int, height: int,
              pull: float = 0.0) -> np.ndarray:
    """Model-space points to window coordinates, as GL rasterises them.

    Parameters
    ----------
    points : ndarray (n, 3)
        Not modified.
    mv, proj : ndarray (4, 4)
        Model-view and projection (row-major, as :func:`view_setup` returns them).
    width, height : int
        The frame in pixels.
    pull : float
        Model units each point first moves towards the eye along its view ray
        (the line pass's pull: same pixel, nearer).

    Returns
    -------
    ndarray float64 (n, 4)
        ``x, y`` in pixels with y down (image rows), window depth ``z`` (0 near,
        1 far) and the clip ``w`` (the eye distance); all NaN for points at or
        behind the eye.
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    eye = p @ mv[:3, :3].T + mv[:3, 3]
    if pull:
        norm = np.linalg.norm(eye, axis=1, keepdims=True)
        eye = eye - eye / np.maximum(norm, 1e-12) * pull
    clip = np.c_[eye, np.ones(len(eye))] @ proj.T
    w = np.where(clip[:, 3] > 1e-4, clip[:, 3], np.nan)
    ndc = clip[:, :3] / w[:, None]
    return np.stack([(ndc[:, 0] * 0.5 + 0.5) * width, (0.5 - ndc[:, 1] * 0.5) * height,
                     ndc[:, 2] * 0.5 + 0.5, w], axis=1)


class Camera:
    """Where the model is seen from: its rotation and the zoom (a scene's ``camera``).

    Parameters
    ----------
    rotation : (float, float)
        Model (yaw, pitch) in degrees.
    zoom : float
        1 fits the model's bounding sphere in the frame; 2 is twice as close.
    """

    rotation = settings.pair()
    zoom = settings.number(0.0, low_open=True)

    def __init__(self, rotation: tuple[float, float] = (0.0, 15.0), zoom: float = 1.0) -> None:
        self.rotation = rotation
        self.zoom = zoom

    def view(self, width: int, height: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """(model-view, projection, eye in model space, eye distance) for a frame size."""
        return view_setup(width, height, *self.rotation, float(self.zoom))


class Lighting:
    """The light on the model: one directional light and an ambient floor (a scene's ``lighting``).

    Parameters
    ----------
    direction : (float, float)
        (azimuth, elevation) in degrees: azimuth 0 = from the viewer, +90 =
        from the viewer's right; elevation up from the horizontal.
    ambient : float
        Light intensity of surfaces turned away from the light (0..1).
    """

    direction = settings.pair()
    ambient = settings.number(0.0, 1.0)

    def __init__(self, direction: tuple[float, float] = (30.0, 30.0), ambient: float = 0.1) -> None:
        self.direction = direction
        self.ambient = ambient

    def vector(self) -> np.ndarray:
        """Unit vector towards the light in eye space."""
        return light_direction(*self.direction)
