"""The orbit camera's moves (orbit, pan, zoom towards the cursor, framing, preset views) and its matrices.

Every function edits a :class:`copper.scene.Camera` in place. Pixel arguments are in the same units as
the ``width``/``height`` given with them (the app uses logical pixels); angles are in degrees.
"""

from __future__ import annotations

import math

import numpy as np

from ..scene import Camera

ORBIT_DEGREES_PER_PIXEL = 0.3
ZOOM_PER_STEP = 0.85  # distance factor of one wheel notch
PITCH_LIMIT = 89.0

PRESETS = {  # name: (yaw, pitch) in degrees
    "front": (0.0, 0.0),
    "back": (180.0, 0.0),
    "right": (90.0, 0.0),
    "left": (-90.0, 0.0),
    "top": (0.0, PITCH_LIMIT),
    "bottom": (0.0, -PITCH_LIMIT),
}


def orbit(cam: Camera, dx: float, dy: float) -> None:
    """Turn the eye around the target by a cursor drag of (dx, dy) pixels."""
    cam.yaw = (cam.yaw - dx * ORBIT_DEGREES_PER_PIXEL + 180.0) % 360.0 - 180.0
    cam.pitch = max(-PITCH_LIMIT, min(PITCH_LIMIT, cam.pitch + dy * ORBIT_DEGREES_PER_PIXEL))


def units_per_pixel(cam: Camera, height: float) -> float:
    """World units per pixel on the plane through the target facing the camera."""
    return 2.0 * cam.distance * math.tan(math.radians(cam.fov) / 2) / height


def pan(cam: Camera, dx: float, dy: float, height: float) -> None:
    """Slide target and eye so that the target plane follows a drag of (dx, dy) pixels."""
    _, right, up = cam.basis()
    s = units_per_pixel(cam, height)
    cam.target = tuple(np.asarray(cam.target) - right * dx * s + up * dy * s)


def zoom(cam: Camera, steps: float, x: float, y: float, width: float, height: float,
         depth: float | None = None) -> None:
    """Move the eye ``steps`` wheel notches towards the point under pixel (x, y), which stays under it.

    ``depth`` is the distance along the cursor's ray to the surface there (from the renderer's depth
    image); without a hit the point is taken on the plane through the target facing the camera.
    """
    factor = ZOOM_PER_STEP ** steps
    eye, d = cam.ray(x, y, width, height)
    forward = cam.basis()[0]
    if depth is None or not math.isfinite(depth):
        depth = cam.distance / max(float(d @ forward), 1e-6)
    point = eye + d * depth
    new_distance = min(max(cam.distance * factor, 1e-3), 1e5)
    factor = new_distance / cam.distance
    cam.target = tuple(point + (np.asarray(cam.target) - point) * factor)
    cam.distance = new_distance


def frame(cam: Camera, lo, hi, aspect: float = 1.0) -> None:
    """Aim at the box (lo, hi) and back off until its bounding sphere fits the view."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    centre = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 1e-3)
    half = math.radians(cam.fov) / 2
    half = min(half, math.atan(math.tan(half) * aspect))  # the narrower of the two fields of view
    cam.target = tuple(centre)
    cam.distance = radius / math.sin(half) * 1.05


def preset(cam: Camera, name: str) -> None:
    """Look from one of :data:`PRESETS`, keeping target and distance."""
    cam.yaw, cam.pitch = PRESETS[name]


def view_matrix(cam: Camera) -> np.ndarray:
    """The 4x4 world-to-view matrix (right-handed, looking down -z), for column vectors."""
    forward, right, up = cam.basis()
    eye = cam.eye()
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = right, up, -forward
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def projection_matrix(cam: Camera, aspect: float, near: float = 0.05, far: float = 1000.0) -> np.ndarray:
    """The OpenGL-style perspective matrix matching the renderer's rays (vertical fov, clip z in [-1, 1])."""
    f = 1.0 / math.tan(math.radians(cam.fov) / 2)
    m = np.zeros((4, 4))
    m[0, 0], m[1, 1] = f / aspect, f
    m[2, 2], m[2, 3] = (far + near) / (near - far), 2 * far * near / (near - far)
    m[3, 2] = -1.0
    return m
