"""Types and bounds of every tunable, as data (mido ``checks.py`` style).

Defaults live in ``config.yaml`` (one place, with a comment each); this table
says what each key may hold, so a bad value is refused with its bounds before
anything changes. Keys are ``section.name``.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True, slots=True)
class Float:
    lo: float
    hi: float

    def check(self, value: Any) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise TypeError(f"a number in [{self.lo}, {self.hi}]")
        if not self.lo <= float(value) <= self.hi:
            raise ValueError(f"a number in [{self.lo}, {self.hi}]")
        return float(value)


@dataclass(frozen=True, slots=True)
class Int:
    lo: int
    hi: int

    def check(self, value: Any) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise TypeError(f"an integer in [{self.lo}, {self.hi}]")
        if not self.lo <= value <= self.hi:
            raise ValueError(f"an integer in [{self.lo}, {self.hi}]")
        return value


@dataclass(frozen=True, slots=True)
class Bool:
    def check(self, value: Any) -> bool:
        if not isinstance(value, bool):
            raise TypeError("true or false")
        return value


@dataclass(frozen=True, slots=True)
class Choice:
    values: tuple[str, ...]

    def check(self, value: Any) -> str:
        if value not in self.values:
            raise ValueError("one of " + ", ".join(self.values))
        return value


@dataclass(frozen=True, slots=True)
class Channel:
    """A MIDI channel as musicians number it, 1-16, or ``auto`` where allowed."""

    auto: bool = True

    def check(self, value: Any) -> int | str:
        if self.auto and value == "auto":
            return "auto"
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 16:
            raise ValueError("a channel 1-16" + (" or auto" if self.auto else ""))
        return value


@dataclass(frozen=True, slots=True)
class OptionalFloat:
    """A number in bounds, or ``auto`` (derived at run time)."""

    lo: float
    hi: float

    def check(self, value: Any) -> float | str:
        if value == "auto":
            return "auto"
        return Float(self.lo, self.hi).check(value)


@dataclass(frozen=True, slots=True)
class FloatList:
    length: int
    lo: float
    hi: float

    def check(self, value: Any) -> tuple[float, ...]:
        if not isinstance(value, Sequence) or isinstance(value, str) or len(value) != self.length:
            raise TypeError(f"a list of {self.length} numbers in [{self.lo}, {self.hi}]")
        item = Float(self.lo, self.hi)
        try:
            return tuple(item.check(v) for v in value)
        except (TypeError, ValueError):
            raise ValueError(f"a list of {self.length} numbers in [{self.lo}, {self.hi}]") from None


@dataclass(frozen=True, slots=True)
class Text:
    """A short free string (a name, a host:port). Never a path to run or load code."""

    max_len: int = 200

    def check(self, value: Any) -> str:
        if not isinstance(value, str) or len(value) > self.max_len:
            raise TypeError(f"a string of at most {self.max_len} characters")
        return value


SCHEMA: dict[str, Any] = {
    # --- midi: reading notes (DESIGN §1) ---
    "midi.melody_channel": Channel(),
    "midi.rhythm_channel": Channel(),
    "midi.tempo_bpm": Float(20.0, 400.0),
    "midi.chord_window_s": Float(0.0, 0.2),
    "midi.beat_window_s": Float(0.0, 0.2),
    "midi.max_note_s": Float(0.5, 120.0),
    # --- segment: objective and DP (DESIGN §2, §3) ---
    "segment.weights": FloatList(4, 0.0, 100.0),
    "segment.ideal_pitch_range": Float(1.0, 48.0),
    "segment.ideal_duration": Float(1.0, 64.0),
    "segment.min_notes": Int(1, 64),
    "segment.max_notes": Int(1, 64),
    "segment.max_duration": Float(1.0, 256.0),
    "segment.rho_ref": OptionalFloat(0.0, 16.0),
}

# --- live I/O edges: ports, VMC, plain OSC, MIDI thru (DESIGN §6, §7) ---
SCHEMA.update({
    "live.api": Choice(("auto", "jack", "alsa")),
    "live.input": Text(200),
    "live.virtual_input": Text(60),
    "live.lookahead_s": Float(0.0, 60.0),
    "live.fps": Float(1.0, 240.0),
    "live.frame_lead_s": Float(0.0, 0.05),
    "live.control": Text(100),
    "live.control_enabled": Bool(),
    "live.status_interval_s": Float(0.5, 3600.0),
    "vmc.enabled": Bool(),
    "vmc.host": Text(253),
    "vmc.port": Int(1, 65535),
    "vmc.bundle": Bool(),
    "vmc.bundle_limit": Int(256, 65000),
    "vmc.status_interval_s": Float(0.1, 60.0),
    "osc.enabled": Bool(),
    "osc.host": Text(253),
    "osc.port": Int(1, 65535),
    "osc.prefix": Text(100),
    "osc.rotation": Choice(("quat", "euler", "both")),
    "osc.bundle": Bool(),
    "osc.bundle_limit": Int(256, 65000),
    "thru.enabled": Bool(),
    "thru.port": Text(200),
    "thru.offset_s": Float(-0.5, 0.5),
    "thru.min_gap_s": Float(0.0, 0.01),
})

# --- motion: keyframes, trajectories, speed, other body parts (DESIGN §4) ---
# Lengths are in arm lengths (shoulder to wrist) so every rig size gets the same motion.
SCHEMA.update({
    "motion.preset": Text(60),
    "motion.reach_factor": Float(0.5, 1.0),
    "motion.plane_depth": Float(0.2, 0.8),
    "motion.forward_curve": Float(0.0, 3.0),
    "motion.mid_height": Float(-0.6, 0.3),
    "motion.inward": Float(-0.3, 0.4),
    "motion.sweep": Float(0.1, 1.0),
    "motion.y_scale": Float(0.0, 0.2),
    "motion.rest_dip": Float(0.0, 0.3),
    "motion.l1": Float(0.0, 1.0),
    "motion.l2": Float(0.0, 1.0),
    "motion.bounce": Float(0.0, 1.0),
    "motion.v_max": Float(0.1, 20.0),
    "motion.stop_fraction": Float(0.02, 0.5),
    "motion.accel": Float(0.0, 1.0),
    "motion.beat_hold_s": Float(0.0, 0.2),
    "motion.ictus_brake_s": Float(0.0, 0.2),
    "motion.wrist_speed_max": Float(0.5, 20.0),
    "motion.wrist_accel_max": Float(5.0, 1000.0),
    "motion.wrist_follow": Float(0.0, 3.0),
    "motion.wrist_lag_s": Float(0.02, 0.4),
    "motion.ease_s": Float(0.05, 5.0),
    "motion.neutral_gap_s": Float(0.1, 60.0),
    "motion.long_note": Float(1.0, 64.0),
    "motion.staccato_ratio": Float(0.0, 1.0),
    "motion.left_extend": Float(0.0, 0.6),
    "motion.left_lift": Float(-0.3, 0.5),
    "motion.staccato_drop": Float(0.0, 0.3),
    "motion.left_ease_s": Float(0.02, 2.0),
    "motion.nod_deg": Float(0.0, 30.0),
    "motion.sway_deg": Float(0.0, 15.0),
    "motion.nod_s": Float(0.05, 2.0),
    "motion.min_reversal_s": Float(0.05, 5.0),
})

# --- view: the pyglet window and video export (DESIGN §6 "pyglet view") ---
SCHEMA.update({
    "view.width": Int(160, 7680),
    "view.height": Int(120, 4320),
    "view.fullscreen": Bool(),
    "view.screen": Int(0, 15),
    "view.fps": Float(10.0, 240.0),
    "view.vsync": Bool(),
    "view.samples": Int(0, 16),
    "view.show_hud": Bool(),
    "view.screenshot_dir": Text(500),
    "view.trail_s": Float(0.1, 30.0),
    "view.trail_width_px": Float(0.5, 50.0),
    "view.path_width_px": Float(0.5, 50.0),
    "view.beat_flash_s": Float(0.05, 5.0),
    "view.colour_background": FloatList(3, 0.0, 1.0),
    "view.colour_body": FloatList(3, 0.0, 1.0),
    "view.colour_right": FloatList(3, 0.0, 1.0),
    "view.colour_left": FloatList(3, 0.0, 1.0),
    "view.colour_trail": FloatList(3, 0.0, 1.0),
    "view.colour_path": FloatList(3, 0.0, 1.0),
    "view.video_width": Int(16, 7680),
    "view.video_height": Int(16, 4320),
    "view.video_samples": Int(0, 16),
    "view.video_crf": Int(0, 51),
    "view.video_hud": Bool(),
})
