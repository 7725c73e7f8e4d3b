"""What the view draws: one immutable snapshot, published by the pipeline.

The daemon (or a test, or the offline video writer) builds a ``ViewState``
whenever it has a new frame and publishes it by replacing a reference; the
view calls ``get_state()`` once per draw and never waits for a new one. Every
field has a default, so a publisher fills only what it knows.

Frames and units are the rig's (docs/DESIGN.md §5.1, docs/CONTRACTS.md): the character
frame (+Y up, +Z front, +X the character's left), metres, seconds. Arrays are
converted once here to contiguous float32 ``(k, 3)``, the layout the GPU
buffers take; a publisher must not modify them (or the ``hud`` mapping) after
publishing, since the view may be reading them on another thread.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from live.body.rig import Pose, Rig
from live.motion.face import Face

NO_POINTS = np.zeros((0, 3), dtype=np.float32)
NO_POINTS.setflags(write=False)


def points(value: Any) -> np.ndarray:
    """``value`` as a read-only contiguous float32 (k, 3) array (empty for None)."""
    if value is None:
        return NO_POINTS
    a = np.ascontiguousarray(value, dtype=np.float32)
    if a.size == 0:
        return NO_POINTS
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"points must have shape (k, 3), got {a.shape}")
    a.setflags(write=False)
    return a


@dataclass(frozen=True, slots=True)
class Param:
    """One tunable the view can change (the paper's GUI).

    ``name`` is what the view hands back to ``control(name, value)``: the
    daemon's own control name (``w1``..``w4``, ``L1``, ``motion.bounce``, ...).
    ``value`` is the value in force (or pending for the next segment); the
    view never assumes a change was accepted until a later snapshot shows it.
    """

    name: str
    value: float
    lo: float
    hi: float
    step: float = 0.0          # one Left/Right press; 0: (hi - lo) / 50
    label: str = ""            # shown in the HUD; empty: ``name``
    pending: bool = False      # accepted, takes effect at the next segment

    @property
    def title(self) -> str:
        return self.label or self.name

    @property
    def increment(self) -> float:
        return self.step if self.step > 0 else (self.hi - self.lo) / 50.0


@dataclass(frozen=True, slots=True)
class ViewState:
    """A snapshot of everything the view shows. All fields optional.

    rig, pose     the avatar: one frame (``pose.shape == ()``); None draws no body
    face          its face (live/motion/face.py): blinks and expressions on the
                  avatar's morph targets, or the drawn eyes' blinks; None: neutral
    time_s        the pose's time on the render clock (the clock ``last_beat_s`` uses)
    trail         (k, 3) the right wrist's recent positions, oldest first
    path          (m, 3) its planned path from now through the end of the next
                  segment, in time order (the look-ahead made visible)
    boundaries    (b, 3) points on the path where a segment starts
    last_beat_s   time of the latest beat onset (<= time_s), for the beat flash
    tempo_bpm, segment, late_frames   the HUD's fixed lines
    hud           further HUD lines, label -> text, in order (latency, ports ...)
    params        the tunables, in the order Tab walks them
    presets       preset names; number key n picks ``presets[n - 1]``
    preset        the preset in force, if any
    message       the answer to the last control, e.g. a refusal naming the bounds
    seq           the publisher's frame counter (the view counts fresh snapshots)
    """

    rig: Rig | None = None
    pose: Pose | None = None
    face: Face | None = None
    time_s: float = 0.0
    trail: np.ndarray = field(default_factory=lambda: NO_POINTS)
    path: np.ndarray = field(default_factory=lambda: NO_POINTS)
    boundaries: np.ndarray = field(default_factory=lambda: NO_POINTS)
    last_beat_s: float | None = None
    tempo_bpm: float | None = None
    segment: int | None = None
    late_frames: int = 0
    hud: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))
    params: tuple[Param, ...] = ()
    presets: tuple[str, ...] = ()
    preset: str | None = None
    message: str = ""
    seq: int = 0

    def __post_init__(self) -> None:
        for name in ("trail", "path", "boundaries"):
            object.__setattr__(self, name, points(getattr(self, name)))
        if self.pose is not None and self.pose.shape != ():
            raise ValueError(f"ViewState.pose must be one frame, got leading dims {self.pose.shape}")
        if not isinstance(self.hud, MappingProxyType):
            object.__setattr__(self, "hud", MappingProxyType(dict(self.hud)))
        object.__setattr__(self, "params", tuple(self.params))
        object.__setattr__(self, "presets", tuple(self.presets))

    def beat_age(self) -> float | None:
        """Seconds since the last beat on the state's own clock, or None."""
        if self.last_beat_s is None:
            return None
        return max(0.0, self.time_s - self.last_beat_s)


EMPTY_STATE = ViewState()
