"""Where the hands may go (paper Figure 4 and 8, docs/DESIGN.md §4.1): the reach sphere
around each shoulder, the right hand's working plane, the ready poses, and
the y-rescaling that keeps a segment's keyframes and trajectory in reach.

All positions are in the rest character frame (+Y up, +Z front, +X the
character's left), in metres; params give lengths in arm lengths.
"""
from __future__ import annotations

import math
import weakref
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from live.body.ik import reach_radius
from live.body.rig import Rig
from live.errors import ConfigError
from live.motion import bezier, fits
from live.motion.params import MotionParams

# Left hand poses, as offsets from the left shoulder in arm lengths (x to the
# character's left, y up, z front): a relaxed hand in front of the belly.
LEFT_HOME = (-0.05, -0.6, 0.45)
LEFT_OUT = (1.0, 0.0, 0.3)      # direction of a long note's extension (normalised), plus lift
CHECK_SAMPLES = 24              # curve points per piece for the trajectory's reach check
WRIST_MARGIN = 0.05             # arm lengths the wrist keeps clear of the torso, beyond the radii
MARGIN = 0.995                  # the check's radius share: chords between samples bulge out a little
FIT_STEPS = 14                  # bisection steps of a fit (to 1/16384 of its range: well under a millimetre)
CHECK_BASIS = bezier.uniform_basis(CHECK_SAMPLES)   # the check's Bernstein weights (samples, 4)


@dataclass(frozen=True, slots=True)
class BodyFrame:
    """The geometry one rig and one set of params give the planner."""

    arm: float                 # right arm length (m): the unit of params' lengths
    arm_left: float
    shoulder: np.ndarray       # (3,) right shoulder, rest
    shoulder_left: np.ndarray
    pivot: np.ndarray          # (3,) vl5, rest: the torso turns about it
    radius: float              # right hand's planning reach (m)
    radius_left: float
    plane_z: float             # the right hand's working plane
    y_mid: float               # where a segment's median pitch goes
    x_centre: float            # middle of the sweep
    x_scale: float             # width of one segment's sweep
    neutral_right: np.ndarray  # (3,) ready pose of the right wrist
    home_left: np.ndarray      # (3,) ready pose of the left wrist
    plane_radius: float        # the reach sphere's circle in the working plane
    inward_sign: float = 1.0   # sign of x toward the body's midline from the right shoulder
    curve: float = 0.0         # forward curve: metres forward per metre inward, squared (1/m)
    torso_xz: tuple[float, float] = (0.0, 0.0)   # the torso capsule's axis, seen from above
    clear_radius: float = 0.0  # the wrist keeps this far from that axis (torso + forearm + margin)
    low_right: np.ndarray | None = None  # (3,) the right wrist at rest in a long silence

    def sweep_start(self, direction: int) -> float:
        """x of a segment's first keyframe when it sweeps toward ``direction``."""
        return self.x_centre - direction * self.x_scale / 2.0

    def depth_at(self, x: np.ndarray | float) -> np.ndarray | float:
        """z of the working surface at ``x``: the plane, curving forward as the
        hand crosses inward of the shoulder (quadratically, so it joins the
        plane with no kink), which keeps the hand and forearm in front of the chest."""
        x = np.asarray(x, dtype=float)
        inward = np.maximum(0.0, (x - self.shoulder[0]) * self.inward_sign)
        return np.maximum(self.plane_z + self.curve * inward * inward, self.front_z(x))

    def front_z(self, x: np.ndarray | float) -> np.ndarray:
        """The contact check of the wrist: the least z at ``x`` that keeps the
        wrist clear of the torso (only a working plane set close to the body
        meets it; keyframes there are moved forward onto it)."""
        dx = np.asarray(x, dtype=float) - self.torso_xz[0]
        return self.torso_xz[1] + np.sqrt(np.maximum(0.0, self.clear_radius ** 2 - dx * dx))

    def moved(self, x: np.ndarray) -> np.ndarray:
        """Which keyframe x the contact check moves (the plane lies inside the clearance)."""
        x = np.asarray(x, dtype=float)
        inward = np.maximum(0.0, (x - self.shoulder[0]) * self.inward_sign)
        return self.front_z(x) > self.plane_z + self.curve * inward * inward


def sway_margin(rig: Rig, params: MotionParams) -> float:
    """How far the torso's largest sway moves a shoulder: the wrists are held
    still in the world while the body sways, so their reach shrinks by this."""
    pivot = rig.rest_positions[rig.index("vl5")]
    lever = max(float(np.linalg.norm(rig.shoulder(s) - pivot)) for s in ("right", "left"))
    return 2.0 * lever * math.sin(math.radians(params.sway_deg) / 2.0)


# The params body_frame reads: a frame is made once per rig and these values
# (the planner asks twice per segment, mostly for the same ones).
_FRAME_PARAMS = ("sway_deg", "reach_factor", "plane_depth", "mid_height", "inward", "sweep",
                 "forward_curve")
_FRAMES: weakref.WeakKeyDictionary[Rig, dict[tuple[float, ...], BodyFrame]] = \
    weakref.WeakKeyDictionary()
_FRAMES_PER_RIG = 256            # bounded: the auto style and dynamics vary the params


def body_frame(rig: Rig, params: MotionParams) -> BodyFrame:
    """The planner's geometry for ``rig``; ConfigError if params leave no room.

    Its arrays are read-only: one frame is shared by every caller that asks
    with the same values."""
    key = tuple(getattr(params, name) for name in _FRAME_PARAMS)
    frames = _FRAMES.setdefault(rig, {})
    frame = frames.get(key)
    if frame is None:
        frame = _made_frame(rig, params)
        for value in (frame.shoulder, frame.shoulder_left, frame.pivot, frame.neutral_right,
                      frame.home_left, frame.low_right):
            if value is not None:
                value.flags.writeable = False
        if len(frames) >= _FRAMES_PER_RIG:
            frames.clear()
        frames[key] = frame
    return frame


def _made_frame(rig: Rig, params: MotionParams) -> BodyFrame:
    arm, arm_l = rig.arm_length("right"), rig.arm_length("left")
    margin = sway_margin(rig, params)
    radius = reach_radius(rig, "right", params.reach_factor) - margin
    radius_l = reach_radius(rig, "left", params.reach_factor) - margin
    s = rig.shoulder("right").astype(float)
    s_l = rig.shoulder("left").astype(float)
    depth = params.plane_depth * arm
    if depth >= radius * 0.98:
        raise ConfigError(f"motion.plane_depth {params.plane_depth} puts the hand's plane "
                          f"beyond reach (reach_factor {params.reach_factor})")
    r_plane = math.sqrt(radius * radius - depth * depth)
    dy = params.mid_height * arm
    if abs(dy) >= r_plane * 0.9:
        raise ConfigError(f"motion.mid_height {params.mid_height} leaves no room to sweep "
                          f"in the hand's plane")
    half = math.sqrt(r_plane * r_plane - dy * dy)
    toward_mid = -math.copysign(1.0, s[0]) if s[0] != 0 else 1.0
    shift = params.inward * arm * toward_mid
    room = half - abs(shift)
    if room <= 0.05 * half:
        raise ConfigError(f"motion.inward {params.inward} moves the sweep out of reach")
    x_centre = float(s[0] + shift)
    plane_z = float(s[2] + depth)
    y_mid = float(s[1] + dy)
    x_scale = 2.0 * room * params.sweep
    # The forward curve, capped so the sweep's inner end at mid height stays in reach.
    inner = params.inward * arm + x_scale / 2.0     # how far inward of the shoulder it reaches
    curve = params.forward_curve / arm
    if inner > 0.0:
        deepest = math.sqrt(max(0.0, (radius * MARGIN * 0.97) ** 2 - inner * inner - dy * dy))
        curve = max(0.0, min(curve, (deepest - depth) / (inner * inner)))
    vol = rig.volume
    pos = rig.rest_positions
    chest = 0.5 * (pos[rig.index("r_shoulder")] + pos[rig.index("l_shoulder")])
    torso_xz = (float(chest[0]), float(chest[2]))
    clear = vol.torso_radius + vol.forearm_radius + WRIST_MARGIN * arm
    home = s_l + arm_l * np.asarray(LEFT_HOME)
    home = inside_sphere(home, s_l, radius_l)
    # the right hand's rest in a long silence: the left's home, mirrored
    low = s + arm * np.array([-toward_mid * LEFT_HOME[0], LEFT_HOME[1], LEFT_HOME[2]])
    low = inside_sphere(low, s, radius)
    frame = BodyFrame(arm=arm, arm_left=arm_l, shoulder=s, shoulder_left=s_l,
                     pivot=rig.rest_positions[rig.index("vl5")].astype(float),
                     radius=radius, radius_left=radius_l, plane_z=plane_z, y_mid=y_mid,
                     x_centre=x_centre, x_scale=x_scale,
                     neutral_right=np.array([x_centre, y_mid, plane_z]),
                     home_left=home, plane_radius=r_plane, inward_sign=toward_mid, curve=curve,
                     torso_xz=torso_xz, clear_radius=clear, low_right=low)
    # the ready pose sits on the working surface too
    return replace(frame, neutral_right=np.array([x_centre, y_mid, float(frame.depth_at(x_centre))]))


def inside_sphere(p: np.ndarray, centre: np.ndarray, radius: float) -> np.ndarray:
    """``p`` pulled toward ``centre`` onto the sphere if it lies outside (for
    fixed poses only, computed once per rig; motion is rescaled, never pulled)."""
    d = p - centre
    n = float(np.linalg.norm(d))
    limit = radius * MARGIN * 0.98
    return p if n <= limit else centre + d * (limit / n)


def left_extended(frame: BodyFrame, params: MotionParams, amount: float) -> np.ndarray:
    """The left wrist at a long note: out to the side and up, ``amount`` in [0, 1]."""
    out = np.asarray(LEFT_OUT, dtype=float)
    out = out / np.linalg.norm(out)
    offset = (out * params.left_extend + np.array([0.0, params.left_lift, 0.0])) * frame.arm_left
    return inside_sphere(frame.home_left + amount * offset, frame.shoulder_left, frame.radius_left)


def left_dropped(frame: BodyFrame, params: MotionParams) -> np.ndarray:
    """The left wrist at the bottom of a staccato drop."""
    p = frame.home_left - np.array([0.0, params.staccato_drop * frame.arm_left, 0.0])
    return inside_sphere(p, frame.shoulder_left, frame.radius_left)


def reach_ratio(points: np.ndarray, centre: np.ndarray, radius: float) -> np.ndarray:
    """Distance from ``centre`` over ``radius`` for points (..., 3)."""
    return bezier.lengths(points - centre) / radius


def scale_y(points: np.ndarray, y_mid: float, factor: float,
            fixed: np.ndarray | None = None) -> np.ndarray:
    """Heights pulled toward ``y_mid`` by ``factor``; ``fixed`` marks points
    (same leading shape, bool) that must not move (the hand's start)."""
    out = np.array(points, dtype=float)
    moved = y_mid + factor * (out[..., 1] - y_mid)
    out[..., 1] = moved if fixed is None else np.where(fixed, out[..., 1], moved)
    return out


def fit_factor(inside: Callable[[float], bool], lo: float = 0.0, steps: int = FIT_STEPS) -> float:
    """The largest factor in [lo, 1] for which ``inside(factor)`` holds, by
    bisection (every reach test here is monotone in the y factor: points move
    toward mid height, which the sweep's geometry keeps in reach)."""
    if inside(1.0):
        return 1.0
    hi = 1.0
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        if inside(mid):
            lo = mid
        else:
            hi = mid
    return lo


def curve_in_reach(ctrl: np.ndarray, centre: np.ndarray, radius: float) -> bool:
    """Whether sampled points of every piece (n, 4, 3) lie within the sphere
    (CHECK_SAMPLES chords a piece, MARGIN of the radius: ``fits.in_reach``)."""
    if not len(ctrl):
        return True
    return bool(fits.in_reach(np.ascontiguousarray(ctrl, dtype=float), CHECK_BASIS,
                              np.asarray(centre, dtype=float), float(radius), MARGIN))
