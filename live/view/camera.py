"""An orbit camera and its matrices, in plain numpy (no GL), so tests can
project joint positions with exactly the matrices the shaders get.

Matrices are row-major numpy arrays acting on column vectors
(``clip = P @ V @ [x, y, z, 1]``); ``gl_matrix`` flattens one column-major
for ``glUniformMatrix4fv``. Pixel coordinates are image coordinates: x to
the right, y down from the top row, the layout of a read-back numpy image.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from live.body.rig import Rig

MIN_PITCH, MAX_PITCH = math.radians(-10.0), math.radians(85.0)
MIN_DISTANCE, MAX_DISTANCE = 0.8, 20.0
ORBIT_RAD_PER_PX = 0.008     # a drag across a 1280 px window turns ~590 degrees
ZOOM_PER_STEP = 0.9          # one scroll notch moves 10% closer


def perspective(fovy_rad: float, aspect: float, near: float, far: float) -> np.ndarray:
    """OpenGL's perspective projection (right-handed eye space, -Z forward)."""
    f = 1.0 / math.tan(fovy_rad / 2.0)
    return np.array([[f / aspect, 0, 0, 0],
                     [0, f, 0, 0],
                     [0, 0, (far + near) / (near - far), 2 * far * near / (near - far)],
                     [0, 0, -1, 0]])


UP = np.array([0.0, 1.0, 0.0])
UP.setflags(write=False)


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray = UP) -> np.ndarray:
    forward = np.asarray(target, float) - np.asarray(eye, float)
    forward /= np.linalg.norm(forward)
    side = np.cross(forward, up)
    side /= np.linalg.norm(side)
    true_up = np.cross(side, forward)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = side, true_up, -forward
    m[:3, 3] = -m[:3, :3] @ np.asarray(eye, float)
    return m


def gl_matrix(m: np.ndarray) -> tuple[float, ...]:
    """16 floats, column-major, as GL takes a mat4 uniform."""
    return tuple(float(v) for v in np.asarray(m).T.ravel())


@dataclass
class OrbitCamera:
    """Looks at ``target`` from ``distance`` away; ``yaw`` 0 is in front of the
    character (on +Z, looking back at it), ``pitch`` > 0 looks down."""

    target: np.ndarray = field(default_factory=lambda: np.array([0.0, 1.1, 0.0]))
    yaw: float = math.radians(-20.0)
    pitch: float = math.radians(8.0)
    distance: float = 3.4
    fovy: float = math.radians(40.0)
    near: float = 0.05
    far: float = 60.0

    @classmethod
    def framing(cls, rig: Rig | None, upper_body: bool = False) -> OrbitCamera:
        """A camera on the whole avatar, or closer on its upper body, where
        the hands and the head move (the key C switches between the two)."""
        if rig is None:
            return cls()
        height = rig.height
        # Whole: fit 1.55 heights around 0.62 of the height, so the feet, the
        # head and a hand raised straight up (about 1.25 heights) stay in view.
        # Upper body: 0.8 heights around the shoulders, with the reach around them.
        span, centre = (0.8, 0.74) if upper_body else (1.55, 0.62)
        distance = span * height / (2.0 * math.tan(cls.fovy / 2.0))
        return cls(target=np.array([0.0, centre * height, 0.0]), distance=distance)

    def eye(self) -> np.ndarray:
        cp = math.cos(self.pitch)
        offset = np.array([math.sin(self.yaw) * cp, math.sin(self.pitch), math.cos(self.yaw) * cp])
        return self.target + self.distance * offset

    def view_matrix(self) -> np.ndarray:
        return look_at(self.eye(), self.target)

    def projection_matrix(self, aspect: float) -> np.ndarray:
        return perspective(self.fovy, aspect, self.near, self.far)

    def view_projection(self, width: int, height: int) -> np.ndarray:
        return self.projection_matrix(width / max(height, 1)) @ self.view_matrix()

    def project(self, pts: np.ndarray, width: int, height: int) -> np.ndarray:
        """Pixel (x, y-down) of world points (k, 3); NaN for points behind the eye."""
        p = np.asarray(pts, float).reshape(-1, 3)
        clip = np.c_[p, np.ones(len(p))] @ self.view_projection(width, height).T
        w = clip[:, 3:4]
        ndc = np.where(w > 1e-9, clip[:, :2] / np.where(w > 1e-9, w, 1.0), np.nan)
        x = (ndc[:, 0] + 1.0) * 0.5 * width
        y = (1.0 - ndc[:, 1]) * 0.5 * height
        return np.c_[x, y]

    # --- mouse controls -----------------------------------------------------

    def orbit(self, dx_px: float, dy_px: float) -> None:
        """A drag turns the avatar as if grabbed: right spins it to the right, up
        tips its top away (the camera goes lower)."""
        self.yaw -= dx_px * ORBIT_RAD_PER_PX
        self.pitch = min(MAX_PITCH, max(MIN_PITCH, self.pitch - dy_px * ORBIT_RAD_PER_PX))

    def zoom(self, steps: float) -> None:
        """Scroll up (positive) moves closer."""
        self.distance = min(MAX_DISTANCE, max(MIN_DISTANCE, self.distance * ZOOM_PER_STEP ** steps))

    def pan(self, dx_px: float, dy_px: float, height_px: int) -> None:
        """Move the target in the view plane, so the drag follows the pointer."""
        metres_per_px = 2.0 * self.distance * math.tan(self.fovy / 2.0) / max(height_px, 1)
        v = self.view_matrix()
        right, up = v[0, :3], v[1, :3]
        self.target = self.target - (right * dx_px + up * dy_px) * metres_per_px
