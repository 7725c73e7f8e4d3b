"""Live control: names, bounds, presets, CC maps, and the OSC listener on a real socket."""
from __future__ import annotations

import dataclasses
import socket
import time

import pytest
from pythonosc.osc_bundle_builder import IMMEDIATELY, OscBundleBuilder
from pythonosc.osc_message_builder import OscMessageBuilder

from live.config.loader import load_config
from live.config.sections import SCHEMA
from live.errors import ConfigError
from live.runtime.control import apply_param, apply_preset, cc_changes, cc_rules, current, resolve
from live.runtime.control_server import MAX_PACKET, ControlServer, RateLimitedLog, parse_request

CONFIG = load_config()


def osc(address, *args):
    b = OscMessageBuilder(address)
    for a in args:
        b.add_arg(a)
    return b.build().dgram


def test_weights_and_short_names_resolve():
    assert resolve("w3").key == "segment.weights" and resolve("w3").index == 2
    assert resolve("ideal_duration").key == "segment.ideal_duration"
    assert resolve("segment.max_notes").key == "segment.max_notes"


@pytest.mark.parametrize("name, needle", [
    ("nonsense", "unknown parameter"),
    ("vmc.host", "cannot change while running"),
    ("midi.melody_channel", "cannot change while running"),
    ("../../etc/passwd", "unknown parameter"),
])
def test_names_that_cannot_be_changed_are_refused(name, needle):
    with pytest.raises(ConfigError, match=needle):
        resolve(name)


def test_in_range_changes_apply_and_out_of_range_change_nothing():
    changed, ref = apply_param(CONFIG, "w2", 3.5)
    assert current(changed, ref) == 3.5 and current(CONFIG, ref) == 1.0
    with pytest.raises(ConfigError, match=r"w2 = 1000: must be a number in \[0.0, 100.0\]"):
        apply_param(CONFIG, "w2", 1000)
    with pytest.raises(ConfigError, match=r"\[1, 64\]"):
        apply_param(CONFIG, "max_notes", 99)
    with pytest.raises(ConfigError, match="must not exceed"):
        apply_param(CONFIG, "min_notes", 30)


def test_every_live_parameter_has_numeric_or_choice_bounds():
    from live.runtime.control import live_keys
    for key in live_keys():
        spec = SCHEMA[key]
        assert hasattr(spec, "lo") or hasattr(spec, "values") or type(spec).__name__ == "Bool", key


def test_unknown_preset_names_the_known_ones():
    with pytest.raises(ConfigError, match="unknown preset 'nope'"):
        apply_preset(CONFIG, "nope")


def test_cc_rules_map_0_127_onto_the_range():
    config = dict(CONFIG, cc_map=[{"cc": 1, "param": "w1", "min": 0, "max": 4},
                                  {"cc": 7, "param": "max_notes", "channel": 2}])
    rules = cc_rules(config)
    assert cc_changes(rules, 0, 1, 127) == [("w1", 4.0)]
    assert cc_changes(rules, 5, 1, 0) == [("w1", 0.0)]
    assert cc_changes(rules, 0, 7, 127) == []             # wrong channel
    assert cc_changes(rules, 1, 7, 127) == [("segment.max_notes", 64)]
    with pytest.raises(ConfigError, match=r"cc_map\[0\].max = 500"):
        cc_rules(dict(CONFIG, cc_map=[{"cc": 1, "param": "w1", "max": 500}]))
    with pytest.raises(ConfigError, match=r"cc_map\[0\]: unknown parameter"):
        cc_rules(dict(CONFIG, cc_map=[{"cc": 1, "param": "bogus"}]))


def test_parse_request_refuses_wrong_types_addresses_and_size():
    assert parse_request(osc("/live/param/w1", 0.5))[0] == [("param", "w1", 0.5)]
    assert parse_request(osc("/live/preset", "jazz"))[0] == [("preset", "jazz")]
    for dgram in (osc("/live/param/w1", "x"), osc("/live/param/w1"), osc("/live/preset", 3),
                  osc("/live/param/w1", True), osc("/other/thing", 1.0), osc("/live/param/", 1.0),
                  b"\x00garbage", b"#bundle\x00" + b"\xff" * 20, b"x" * (MAX_PACKET + 1)):
        requests, problems = parse_request(dgram)
        assert requests == [] and problems, dgram


def test_rate_limited_log_counts_everything_but_warns_rarely(caplog):
    fake = [0.0]
    limiter = RateLimitedLog(interval_s=1.0, clock=lambda: fake[0])
    with caplog.at_level("WARNING"):
        for k in range(100):
            fake[0] = k * 0.01
            limiter.warn("type", "bad")
    assert limiter.counts["type"] == 100
    assert len([r for r in caplog.records if "bad" in r.message]) == 1


@pytest.mark.network
def test_listener_on_a_real_socket_survives_garbage_and_delivers_requests():
    got = []
    with ControlServer(got.append, host="127.0.0.1", port=0) as server:
        assert server.host == "127.0.0.1"
        out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        target = ("127.0.0.1", server.port)
        for dgram in (b"junk", osc("/live/param/w1", "x"), b"y" * 5000,
                      osc("/live/param/w1", 2.0)):
            out.sendto(dgram, target)
        bundle = OscBundleBuilder(IMMEDIATELY)
        bundle.add_content(OscMessageBuilder("/live/preset").build())
        # a bundle timed far in the future must not stall the listener
        future = OscBundleBuilder(time.time() + 3600)
        m = OscMessageBuilder("/live/param/w2")
        m.add_arg(0.25)
        future.add_content(m.build())
        out.sendto(future.build().dgram, target)
        deadline = time.monotonic() + 2.0
        while len(got) < 2 and time.monotonic() < deadline:
            time.sleep(0.01)
        out.close()
    assert got == [("param", "w1", 2.0), ("param", "w2", 0.25)]
    assert server.warnings.counts.get("malformed", 0) + server.warnings.counts.get("oversized", 0) >= 2


def test_live_bounds_are_the_section_records():
    from live.config.schema import Float, FloatList, Int
    from live.config.sections import SECTIONS
    from live.runtime.control import live_keys
    keys = live_keys()
    for cls in SECTIONS:
        for f in dataclasses.fields(cls):
            key, check = f"{cls.name}.{f.name}", f.metadata["check"]
            if key in keys and isinstance(check, (Float, Int, FloatList)):
                assert resolve(key).bounds() == (float(check.lo), float(check.hi)), key
    assert "motion.l1" in keys and "segment.max_notes" in keys and "midi.tempo_bpm" in keys
    assert "vmc.port" not in keys and "motion.preset" not in keys    # wiring and names
