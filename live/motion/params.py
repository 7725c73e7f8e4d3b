"""Motion tunables (docs/DESIGN.md §4) as one frozen record, and the named style presets.

The fields, their defaults and bounds are the ``motion:`` section of
``live.config.sections`` (``MotionSection``); a preset from ``presets:`` lays a
few overrides over them. Lengths are in arm lengths (shoulder to wrist), so
the same params fit every rig size.

Params are values: the planner takes them per segment, so a live change (a new
preset, a knob) takes effect from the next planned segment on.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, fields
from typing import Any

from live.config.loader import check_value
from live.config.sections import AUTO_ANCHORS, AUTO_PRESET, NO_PRESET, MotionSection
from live.errors import ConfigError

__all__ = ["AUTO_PRESET", "NO_PRESET", "AutoParams", "MotionParams", "check_presets",
           "following", "preset_names"]

Anchors = tuple[tuple[str, tuple[tuple[str, Any], ...]], ...]


@dataclass(frozen=True, slots=True)
class MotionParams(MotionSection):
    """The motion section's values, with ``preset`` naming the preset they came
    from (for reports)."""

    @classmethod
    def from_config(cls, config: Mapping[str, Any] | None,
                    preset: str | None = None) -> MotionParams:
        """The ``motion:`` section with ``preset`` (or ``motion.preset``) laid over it.

        Raises ConfigError for an unknown preset or a preset key or value the
        motion schema refuses."""
        motion = dataclasses.asdict(MotionSection.from_config(config))
        presets = (config or {}).get("presets") or {}
        check_presets(presets)
        name = preset if preset is not None else motion["preset"]
        if name == AUTO_PRESET:
            motion["preset"] = name
            return AutoParams(**motion, anchors=anchors_of(presets))
        if name not in (None, "", NO_PRESET):
            if name not in presets:
                known = ", ".join(sorted(presets) + [AUTO_PRESET]) or "none defined"
                raise ConfigError(f"unknown preset {name!r}: choose one of {known}")
            motion.update(presets[name] or {})
        else:
            name = NO_PRESET
        motion["preset"] = name
        return cls(**motion)

    def with_overrides(self, **overrides: Any) -> MotionParams:
        """A copy with some values changed, each checked against the schema."""
        checked = {k: check_value(f"motion.{k}", v) for k, v in overrides.items()}
        return dataclasses.replace(self, **checked)

    def as_json(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(MotionSection)}


@dataclass(frozen=True, slots=True)
class AutoParams(MotionParams):
    """``motion.preset: auto``: the motion section's values, and the anchor
    presets' overrides that live/motion/style.py blends per segment by what the
    music does (the values here are the base an anchor's missing key keeps).
    ``pinned`` keys were set live (a knob, ``/live/param``): the blend leaves them."""

    anchors: Anchors = ()
    pinned: tuple[str, ...] = ()

    def anchor(self, name: str) -> dict[str, Any]:
        return dict(dict(self.anchors).get(name, ()))

    def pinning(self, keys: Iterable[str]) -> AutoParams:
        return dataclasses.replace(
            self, pinned=tuple(sorted(set(self.pinned) | set(keys) - {"preset"})))


def anchors_of(presets: Mapping[str, Any]) -> Anchors:
    """The anchor presets' overrides as a value; ConfigError if one is missing."""
    missing = [name for name in AUTO_ANCHORS if name not in presets]
    if missing:
        raise ConfigError(f"preset {AUTO_PRESET!r} blends {', '.join(AUTO_ANCHORS)}: "
                          f"presets: lacks {', '.join(missing)}")
    return tuple((name, tuple(sorted((presets[name] or {}).items()))) for name in AUTO_ANCHORS)


def following(params: MotionParams, config: Mapping[str, Any]) -> MotionParams:
    """``params`` as ``AutoParams`` when its preset is auto (a live change to
    it: the anchors from ``config``), as plain ``MotionParams`` otherwise."""
    auto = isinstance(params, AutoParams)
    if params.preset == AUTO_PRESET and not auto:
        body = {f.name: getattr(params, f.name) for f in fields(MotionSection)}
        return AutoParams(**body, anchors=anchors_of((config or {}).get("presets") or {}))
    if params.preset != AUTO_PRESET and auto:
        return MotionParams(**{f.name: getattr(params, f.name) for f in fields(MotionSection)})
    return params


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
    """The presets to choose from: those of ``presets:``, then auto when its anchors are there."""
    names = tuple(sorted((config.get("presets") or {}).keys()))
    return names + ((AUTO_PRESET,) if all(a in names for a in AUTO_ANCHORS) else ())
