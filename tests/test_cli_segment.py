"""`live-motion segment`, run as a user runs it (a subprocess)."""
from __future__ import annotations

import json
import math
import subprocess
import sys
from itertools import pairwise
from pathlib import Path

import pytest

DATA = Path(__file__).parent / "data" / "midi"


def cli(*args, check=True):
    proc = subprocess.run([sys.executable, "-m", "live", *args], capture_output=True,
                          text=True, timeout=120)
    if check:
        assert proc.returncode == 0, proc.stderr
    return proc


@pytest.fixture(scope="module")
def demo_doc():
    return json.loads(cli("segment", "demo", "--json").stdout)


def test_json_document_follows_the_contract(demo_doc):
    doc = demo_doc
    assert doc["file"] == "demo"
    assert 1 <= doc["melody_channel"] <= 16 and 1 <= doc["rhythm_channel"] <= 16
    assert doc["tempo_bpm"] > 0
    keys = {"onset_s", "pitch", "duration", "intensity", "is_beat", "is_rest"}
    assert all(set(n) == keys | ({"beat_from"} if n["is_beat"] else set()) for n in doc["notes"])
    assert {n["beat_from"] for n in doc["notes"] if n["is_beat"]} == {"rhythm"}   # the demo's guitar
    assert doc["beats"] == {"rhythm": sum(n["is_beat"] for n in doc["notes"]), "metre": 0}
    assert set(doc["params"]) == {"weights", "ideal_pitch_range", "ideal_duration",
                                  "min_notes", "max_notes", "max_duration", "rho_ref"}
    segs = doc["segments"]
    assert segs[0]["start"] == 0 and segs[-1]["end"] == len(doc["notes"])
    assert all(a["end"] == b["start"] for a, b in pairwise(segs))
    assert math.isclose(sum(s["cost"] for s in segs), doc["total_cost"], abs_tol=1e-6)


def test_costs_can_be_recomputed_from_the_document_alone(demo_doc):
    # An outside check: f1..f4 and the time-weighted cost from the notes and params.
    doc = demo_doc
    p = doc["params"]
    for s in doc["segments"]:
        part = doc["notes"][s["start"]:s["end"]]
        d = sum(n["duration"] for n in part)
        pitches = [n["pitch"] for n in part if n["pitch"] is not None]
        r = max(pitches) - min(pitches) if len(pitches) >= 2 else 0
        beats = sum(n["is_beat"] for n in part)
        last = part[-1]
        f1 = 0.0 if (last["is_beat"] or last["is_rest"]) else 1.0
        f2 = min(1, abs(r - p["ideal_pitch_range"]) / p["ideal_pitch_range"])
        f3 = min(1, abs(beats / d - p["rho_ref"]) / p["rho_ref"])
        f4 = min(1, abs(d - p["ideal_duration"]) / p["ideal_duration"])
        assert s["terms"] == pytest.approx([f1, f2, f3, f4], abs=1e-6)
        f = sum(w * t for w, t in zip(p["weights"], (f1, f2, f3, f4), strict=True))
        weight = max(d, p["ideal_duration"] / 2) / p["ideal_duration"]
        assert s["cost"] == pytest.approx(f * weight, abs=1e-6)
        assert len(part) == 1 or (p["min_notes"] <= len(part) <= p["max_notes"]
                                  and d <= p["max_duration"])


def test_demo_segments_sit_near_a_bar_and_end_on_beats(demo_doc):
    segs = demo_doc["segments"]
    notes = demo_doc["notes"]
    ends_well = [notes[s["end"] - 1]["is_beat"] or notes[s["end"] - 1]["is_rest"] for s in segs]
    assert sum(ends_well) >= 0.9 * len(segs)
    durations = [sum(n["duration"] for n in notes[s["start"]:s["end"]]) for s in segs]
    assert sum(8 <= d <= 32 for d in durations) >= 0.8 * len(segs)


def test_table_output_is_readable():
    out = cli("segment", "demo").stdout
    assert "melody ch 1" in out and "total cost" in out
    assert len([ln for ln in out.splitlines() if ln.strip()[:1].isdigit()]) >= 5


def test_online_with_a_long_lookahead_matches_offline(demo_doc):
    # 60 s, the most live.lookahead_s allows, is longer than any segment of the demo
    doc = json.loads(cli("segment", "demo", "--online", "--lookahead", "60", "--json").stdout)
    assert doc["online"]["forced_commits"] == 0
    assert doc["total_cost"] == pytest.approx(demo_doc["total_cost"], abs=1e-6)
    assert doc["online"]["gap"] == pytest.approx(0.0, abs=1e-6)


def test_online_with_a_short_lookahead_reports_its_gap():
    doc = json.loads(cli("segment", "demo", "--online", "--lookahead", "0.5", "--json").stdout)
    assert doc["online"]["gap"] >= -1e-9
    assert doc["online"]["forced_commits"] >= 1


def test_channels_and_config_are_honoured(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("segment:\n  max_notes: 6\n")
    doc = json.loads(cli("segment", "demo", "--config", str(cfg), "--melody", "1",
                         "--rhythm", "2", "--json").stdout)
    assert doc["params"]["max_notes"] == 6
    assert all(s["end"] - s["start"] <= 6 for s in doc["segments"])


@pytest.mark.parametrize("name", ["badinput/jazzsoft_test-empty-file.mid",
                                  "badinput/jazzsoft_test-not-a-midi-file.mid",
                                  "badinput/nfroidure_MIDIBadHeaderSMTPE.mid"])
def test_bad_files_give_one_line_and_exit_2(name):
    proc = cli("segment", str(DATA / name), check=False)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and Path(name).name in lines[0]
    assert "Traceback" not in proc.stderr


def test_bad_config_gives_one_line_naming_the_key(tmp_path):
    cfg = tmp_path / "bad.yaml"
    cfg.write_text("segment:\n  max_notes: 500\n")
    proc = cli("segment", "demo", "--config", str(cfg), check=False)
    assert proc.returncode == 2
    assert "segment.max_notes" in proc.stderr and "[1, 64]" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_bad_channel_argument_is_refused_by_argparse():
    proc = cli("segment", "demo", "--melody", "17", check=False)
    assert proc.returncode == 2 and "1-16" in proc.stderr


def test_online_reports_what_the_performer_plays_beside_the_dps_commits():
    """At 0.1 s the DP is forced to commit nearly note by note, while the live
    performer plays a sweep per phrase: both are reported, the sweeps with
    their start times and pitches, and they tile the melody."""
    doc = json.loads(cli("segment", "demo", "--online", "--lookahead", "0.1", "--json").stdout)
    played = doc["online"]["performed"]
    sweeps = played["sweeps"]
    assert played["mode"] == "live"
    assert 5 <= len(sweeps) < len(doc["segments"]) / 3
    assert all(a["end"] == b["start"] for a, b in pairwise(sweeps))
    assert all(a["start_s"] < b["start_s"] for a, b in pairwise(sweeps))
    assert sum(len(s["pitches"]) for s in sweeps) <= len([n for n in doc["notes"] if not n["is_rest"]])
    table = cli("segment", "demo", "--online", "--lookahead", "0.1").stdout
    assert f"performed (live follow): {len(sweeps)} sweeps" in table
