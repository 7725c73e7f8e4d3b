"""Motion tunables (DESIGN §4) as one frozen record, and the named style presets.

Defaults live in ``config.yaml`` under ``motion:`` (bounds in ``live.config.schema``);
a preset from ``presets:`` lays a few overrides over them. Lengths are in arm
lengths (shoulder to wrist), so the same params fit every rig size.

Params are values: the planner takes them per segment, so a live change (a new
preset, a knob) takes effect from the next planned segment on.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

from live.config.loader import check_value
from live.errors import ConfigError

NO_PRESET = "none"


@dataclass(frozen=True, slots=True)
class MotionParams:
    # geometry of the right hand's working plane (arm lengths)
    reach_factor: float = 0.92
    plane_depth: float = 0.6
    forward_curve: float = 1.0    # the working plane curves forward inward of the shoulder
    mid_height: float = -0.15
    inward: float = 0.0
    sweep: float = 0.7
    y_scale: float = 0.03
    rest_dip: float = 0.03
    # trajectory shape at beats and rests (Figure 6)
    l1: float = 0.25
    l2: float = 0.15
    bounce: float = 0.4
    v_max: float = 4.0            # arm lengths per second
    # speed profiles (Figure 7)
    stop_fraction: float = 0.1
    accel: float = 0.6
    beat_hold_s: float = 0.034    # the hand rests this long at a beat (the ictus): 2 frames at 60 fps
    ictus_brake_s: float = 0.12   # the fall into a beat and its stop may exceed wrist_accel_max
    wrist_speed_max: float = 3.0  # m/s: a faster segment is played smaller
    wrist_accel_max: float = 50.0  # m/s^2, outside the ictus's braking
    # living wrists
    wrist_follow: float = 1.0     # the hand bends toward its motion's lead (0: rigid)
    wrist_lag_s: float = 0.1      # the lag that lead is taken over
    # the neutral ready pose
    ease_s: float = 0.6
    neutral_gap_s: float = 2.5
    # left hand
    long_note: float = 4.0        # sixteenths
    staccato_ratio: float = 0.5
    left_extend: float = 0.35
    left_lift: float = 0.15
    staccato_drop: float = 0.12
    left_ease_s: float = 0.25
    # head and torso
    nod_deg: float = 6.0
    sway_deg: float = 3.0
    nod_s: float = 0.3
    min_reversal_s: float = 0.3
    preset: str = NO_PRESET       # the preset these params came from (for reports)

    @classmethod
    def from_config(cls, config: Mapping[str, Any], preset: str | None = None) -> MotionParams:
        """The ``motion:`` section with ``preset`` (or ``motion.preset``) laid over it.

        Raises ConfigError for an unknown preset or a preset key or value the
        motion schema refuses."""
        motion = dict(config.get("motion", {}))
        presets = config.get("presets", {}) or {}
        check_presets(presets)
        name = preset if preset is not None else motion.get("preset", NO_PRESET)
        if name not in (None, "", NO_PRESET):
            if name not in presets:
                known = ", ".join(sorted(presets)) or "none defined"
                raise ConfigError(f"unknown preset {name!r}: choose one of {known}")
            motion.update(presets[name] or {})
        else:
            name = NO_PRESET
        motion["preset"] = name
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in motion.items() if k in names})

    def with_overrides(self, **overrides: Any) -> MotionParams:
        """A copy with some values changed, each checked against the schema."""
        checked = {k: check_value(f"motion.{k}", v) for k, v in overrides.items()}
        return dataclasses.replace(self, **checked)

    def as_json(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


def check_presets(presets: Any) -> None:
    """Every preset must be a mapping of motion keys with values in bounds."""
    if not isinstance(presets, Mapping):
        raise ConfigError("presets must be a mapping of name -> motion overrides")
    for name, body in presets.items():
        if body is None:
            continue
        if not isinstance(body, Mapping):
            raise ConfigError(f"presets.{name} must be a mapping of motion keys")
        for key, value in body.items():
            if key == "preset":
                raise ConfigError(f"presets.{name}: a preset cannot name another preset")
            try:
                check_value(f"motion.{key}", value)
            except ConfigError as err:
                raise ConfigError(f"presets.{name}: {err}") from None


def preset_names(config: Mapping[str, Any]) -> tuple[str, ...]:
    return tuple(sorted((config.get("presets") or {}).keys()))
