"""Who performs: one avatar from the command line, or a band from ``performers:``.

Each performer has its melody and rhythm channels, a rig, a preset and its own
sinks. Channels ``auto`` are picked from the file when a file plays; on a live
port, where nothing is known in advance, ``auto`` is melody 1 and rhythm 10
(the General MIDI drum channel), and ``clock`` takes beats from MIDI clock.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from live.body.rig import DEFAULT_RIG
from live.body.rigs import load_rig
from live.config.schema import Channel
from live.config.sections import VmcSection
from live.errors import ConfigError
from live.midi.smf import MidiData
from live.midi.song import pick_channels
from live.runtime.performer import Performer, PerformerSpec
from live.runtime.reactive import ReactivePerformer, follows_live

LIVE_MELODY = 0      # channel 1
LIVE_RHYTHM = 9      # channel 10
ENTRY_KEYS = frozenset({"name", "melody_channel", "rhythm_channel", "rig", "preset", "vmc", "osc"})
_VMC = VmcSection()


@dataclass(frozen=True, slots=True)
class PerformerSetup:
    """The single performer the command line describes."""

    melody: int | str = "auto"               # 1-16 or auto
    rhythm: int | str = "auto"               # 1-16, auto or clock
    rig: str = DEFAULT_RIG
    preset: str | None = None
    vmc: tuple[str, int] | None = (_VMC.host, _VMC.port)
    osc: tuple[str, int] | None = None
    vmc_bundled: bool = _VMC.bundle


_ENTRY = PerformerSetup()   # what a performers: entry leaves out


def parse_endpoint(text: str, what: str = "address") -> tuple[str, int]:
    """``HOST:PORT`` (or ``:PORT`` for 127.0.0.1) -> (host, port); ConfigError if not."""
    if not isinstance(text, str) or ":" not in text:
        raise ConfigError(f"{what} {text!r}: expected HOST:PORT")
    host, _, port = text.rpartition(":")
    host = host.strip("[]") or "127.0.0.1"
    if not port.isdigit() or not 1 <= int(port) <= 65535:
        raise ConfigError(f"{what} {text!r}: the port must be 1-65535")
    return host, int(port)


def _channel(value: Any, where: str, allow_clock: bool) -> int | str:
    if allow_clock and value == "clock":
        return value
    try:
        return Channel().check(value)
    except ValueError:
        allowed = "1-16, auto or clock" if allow_clock else "1-16 or auto"
        raise ConfigError(f"{where} = {value!r}: must be {allowed}") from None


def resolve_channels(melody: int | str, rhythm: int | str,
                     midi_data: MidiData | None) -> tuple[int, int | None]:
    """mido channels (melody, rhythm or None for clock beats)."""
    clock = rhythm == "clock"
    if midi_data is not None:
        pick = pick_channels(midi_data, melody, "auto" if clock else rhythm)
        return pick.melody, None if clock else pick.rhythm
    m = LIVE_MELODY if melody == "auto" else int(melody) - 1
    if clock:
        return m, None
    return m, LIVE_RHYTHM if rhythm == "auto" else int(rhythm) - 1


def setups_from_config(config: Mapping[str, Any]) -> list[tuple[str, PerformerSetup]]:
    entries = config.get("performers") or []
    if not isinstance(entries, list):
        raise ConfigError("performers must be a list of performer entries")
    out = []
    for k, entry in enumerate(entries):
        where = f"performers[{k}]"
        if not isinstance(entry, Mapping):
            raise ConfigError(f"{where}: must be a mapping")
        unknown = set(entry) - ENTRY_KEYS
        if unknown:
            raise ConfigError(f"{where}: unknown key {sorted(unknown)[0]} "
                              f"(allowed: {', '.join(sorted(ENTRY_KEYS))})")
        vmc = entry.get("vmc")
        osc = entry.get("osc")
        setup = PerformerSetup(
            melody=_channel(entry.get("melody_channel", _ENTRY.melody), f"{where}.melody_channel",
                            False),
            rhythm=_channel(entry.get("rhythm_channel", _ENTRY.rhythm), f"{where}.rhythm_channel",
                            True),
            rig=str(entry.get("rig", _ENTRY.rig)),
            preset=entry.get("preset"),
            vmc=parse_endpoint(vmc, f"{where}.vmc") if vmc else None,
            osc=parse_endpoint(osc, f"{where}.osc") if osc else None,
        )
        out.append((str(entry.get("name", f"performer{k + 1}")), setup))
    return out


def build_performers(config: Mapping[str, Any], setup: PerformerSetup,
                     midi_data: MidiData | None, lookahead_s: float,
                     bpm: float | None, tempo_auto: bool = False) -> list[Performer]:
    """``tempo_auto``: with no clock (or tempo meta) the tempo is the onsets' own."""
    team = setups_from_config(config) or [("performer", setup)]
    performers = []
    for name, s in team:
        melody, rhythm = resolve_channels(s.melody, s.rhythm, midi_data)
        spec = PerformerSpec(name, melody, rhythm, s.rig, s.preset, s.vmc, s.osc)
        kind = ReactivePerformer if follows_live(config, lookahead_s) else Performer
        performers.append(kind(spec, load_rig(s.rig), config, lookahead_s, bpm, tempo_auto))
    return performers
