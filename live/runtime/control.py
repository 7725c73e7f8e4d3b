"""Live control (docs/DESIGN.md §7): parameter names, checked changes, MIDI CC mapping.

Pure functions over a config dict; the OSC listener that feeds them lives in
``live.runtime.control_server``. Only the music and motion sections can change while
running; anything naming a port, a host or a file needs a restart, so no
control message can point the daemon at a path or at code.

A parameter is named by its dotted key (``motion.L1``), by its short name when
that is unique across the live sections (``L1``), or as ``w1``..``w4`` for the
segment weights. Names and bounds come from ``SCHEMA``, derived from the
section records of ``live.config.sections``.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from live.config.loader import check_value, with_value
from live.config.schema import Float, FloatList, Int, Text
from live.config.sections import AUTO_PRESET, SCHEMA
from live.errors import ConfigError
from live.motion.params import anchors_of

LIVE_SECTIONS = ("segment", "motion", "midi")
# midi keys that describe the wiring, not the music: fixed for a run
FIXED_KEYS = frozenset({"midi.melody_channel", "midi.rhythm_channel"})
WEIGHT_NAMES = {"w1": 0, "w2": 1, "w3": 2, "w4": 3}


@dataclass(frozen=True, slots=True)
class ParamRef:
    """Where a control name points: a config key, and an index into a list value."""

    key: str
    index: int | None = None

    @property
    def name(self) -> str:
        if self.index is not None and self.key == "segment.weights":
            return f"w{self.index + 1}"
        return self.key

    def bounds(self) -> tuple[float, float]:
        spec = SCHEMA[self.key]
        if isinstance(spec, (Float, Int, FloatList)):
            return float(spec.lo), float(spec.hi)
        raise ConfigError(f"{self.key} is not numeric")


def live_keys() -> list[str]:
    """Keys a control message may change: numbers, flags and choices of the
    music and motion sections (never free text: no names, hosts or paths)."""
    return [k for k, spec in SCHEMA.items()
            if k.split(".", 1)[0] in LIVE_SECTIONS and k not in FIXED_KEYS
            and not isinstance(spec, Text)]


def _short_names() -> dict[str, str]:
    counts: dict[str, list[str]] = {}
    for key in live_keys():
        counts.setdefault(key.split(".", 1)[1], []).append(key)
    return {short: keys[0] for short, keys in counts.items() if len(keys) == 1}


SHORT_NAMES = _short_names()


def resolve(name: str) -> ParamRef:
    """The parameter a control message names, or ConfigError saying why not."""
    if name in WEIGHT_NAMES:
        return ParamRef("segment.weights", WEIGHT_NAMES[name])
    key = SHORT_NAMES.get(name, name)
    if key not in SCHEMA:
        raise ConfigError(f"unknown parameter {name!r}")
    if key not in live_keys():
        raise ConfigError(f"{key} cannot change while running (restart with --config)")
    return ParamRef(key)


def current(config: Mapping[str, Any], ref: ParamRef) -> Any:
    section, name = ref.key.split(".", 1)
    value = config[section][name]
    return value[ref.index] if ref.index is not None else value


def apply_param(config: Mapping[str, Any], name: str, value: Any) -> tuple[dict[str, Any], ParamRef]:
    """A new config with one parameter changed; ConfigError (with bounds) if refused."""
    ref = resolve(name)
    if ref.index is not None:
        try:
            checked = SCHEMA[ref.key].item.check(value)
        except (TypeError, ValueError) as err:
            raise ConfigError(f"{ref.name} = {value!r}: must be {err}") from None
        values = list(current_list(config, ref.key))
        values[ref.index] = checked
        return with_value(config, ref.key, values), ref
    return with_value(config, ref.key, value), ref


def current_list(config: Mapping[str, Any], key: str) -> Sequence[float]:
    section, name = key.split(".", 1)
    return config[section][name]


def apply_preset(config: Mapping[str, Any], preset: str) -> dict[str, Any]:
    """A new config with the named preset's values laid over the motion section
    (``auto``: only named, its style follows the music from the next segment)."""
    presets = config.get("presets") or {}
    if preset == AUTO_PRESET:
        anchors_of(presets)   # refused here (not in a performer) if its anchors are missing
        return with_value(dict(config), "motion.preset", preset)
    if not isinstance(preset, str) or preset not in presets:
        known = ", ".join(sorted(presets) + [AUTO_PRESET])
        raise ConfigError(f"unknown preset {preset!r} (known: {known})")
    updated = dict(config)
    for key, value in (presets[preset] or {}).items():
        dotted = key if "." in key else f"motion.{key}"
        updated = with_value(updated, dotted, value)
    return with_value(updated, "motion.preset", preset)


# --- MIDI CC -> parameter ------------------------------------------------------


@dataclass(frozen=True, slots=True)
class CcRule:
    cc: int
    param: ParamRef
    lo: float
    hi: float
    channel: int | None = None   # mido channel 0-15, None for any

    def value(self, cc_value: int) -> float:
        v = self.lo + (self.hi - self.lo) * max(0, min(127, cc_value)) / 127.0
        return round(v) if isinstance(SCHEMA[self.param.key], Int) else v


def cc_rules(config: Mapping[str, Any]) -> tuple[CcRule, ...]:
    """Parse and check the ``cc_map`` section: a list of {cc, param, min?, max?, channel?}."""
    rules = []
    for k, entry in enumerate(config.get("cc_map") or []):
        where = f"cc_map[{k}]"
        if not isinstance(entry, Mapping):
            raise ConfigError(f"{where}: must be a mapping with cc and param")
        unknown = set(entry) - {"cc", "param", "min", "max", "channel"}
        if unknown:
            raise ConfigError(f"{where}: unknown key {sorted(unknown)[0]}")
        cc = entry.get("cc")
        if isinstance(cc, bool) or not isinstance(cc, int) or not 0 <= cc <= 127:
            raise ConfigError(f"{where}.cc = {cc!r}: must be an integer in [0, 127]")
        try:
            ref = resolve(str(entry.get("param")))
            lo_b, hi_b = ref.bounds()
        except ConfigError as err:
            raise ConfigError(f"{where}: {err}") from None
        lo = entry.get("min", lo_b)   # unset: the parameter's own bounds
        hi = entry.get("max", hi_b)
        for label, v in (("min", lo), ("max", hi)):
            try:
                Float(lo_b, hi_b).check(v)
            except (TypeError, ValueError) as err:
                raise ConfigError(f"{where}.{label} = {v!r}: must be {err}") from None
        channel = entry.get("channel")
        if channel is not None:
            channel = check_value("midi.melody_channel", channel)
            if channel == "auto":
                channel = None
        rules.append(CcRule(cc, ref, float(lo), float(hi),
                            None if channel is None else int(channel) - 1))
    return tuple(rules)


def cc_changes(rules: Sequence[CcRule], channel: int, control: int,
               value: int) -> list[tuple[str, float]]:
    """The (parameter name, value) changes one control_change message asks for."""
    return [(r.param.name if r.param.index is not None else r.param.key, r.value(value))
            for r in rules if r.cc == control and (r.channel is None or r.channel == channel)]
