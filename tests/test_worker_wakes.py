"""The daemon's worker sleeps until the next message or until a performer has
work that time alone brings (``Performer.due_s``), and ticks only every
``WORKER_TICK_S`` otherwise: each wake-up costs CPU (docs/DESIGN.md §7).

Replayed on a simulated clock as the worker runs, real pieces give the
motion of a worker advancing every millisecond, with under half the
wake-ups of the old 5 ms tick (messages included); without the due times the live follow
performer places notes late and its hand leaves the path.
"""
from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

from live.config.loader import load_config
from live.midi.file_player import schedule
from live.midi.smf import read_midi
from live.runtime.band import PerformerSetup, build_performers
from live.runtime.daemon import worker_wait_s
from tests.support.motion_support import PIECES

ROOT = Path(__file__).parent.parent
DEMO = ROOT / "live" / "data" / "bach_air_bwv1068.mid"
FOLK = ROOT / "tests" / "data" / "midi" / "permissive" / "folk_reel_sally_gardens_cre.mid"
BAND = Path(PIECES["drums"])     # its melody rests from 17.8 s: another part leads from 21.8 s
START_S = 100.0
SECONDS = 25.0
FINE_S = 0.001
OLD_TICK_S = 0.005      # the worker's tick before it slept until work was due


def _replay(path: Path, follow: str, lookahead_s: float, wake: str,
            seconds: float = SECONDS) -> tuple[np.ndarray, int]:
    """The right wrist's path on a 60 fps grid, and how often the worker woke:
    ``fine`` every millisecond, ``due`` as the daemon's worker, ``tick`` on
    messages and the tick alone."""
    config = copy.deepcopy(dict(load_config()))
    config["live"] = {**config["live"], "follow": follow}
    data = read_midi(str(path))
    perf = build_performers(config, PerformerSetup(rig="adult", vmc=None), data, lookahead_s, None)[0]
    messages = [m for m in schedule(data) if m[0] <= seconds]
    i, t, wakes = 0, 0.0, 0
    while t <= seconds + 1.0:
        while i < len(messages) and messages[i][0] <= t:
            perf.feed(START_S + messages[i][0], messages[i][1])
            i += 1
        perf.advance(START_S + t)
        wakes += 1
        if wake == "fine":
            t += FINE_S
            continue
        due = perf.due_s() if wake == "due" else np.inf
        step = worker_wait_s(START_S + t, due)
        t = min(t + step, messages[i][0]) if i < len(messages) else t + step
    times = START_S + np.arange(1.0, seconds - lookahead_s, 1.0 / 60.0)
    return perf.plan.world_right(times), wakes


@pytest.mark.parametrize("follow, lookahead_s", [("live", 0.1), ("live", 1.0), ("score", 4.0)])
@pytest.mark.parametrize("path", [DEMO, FOLK], ids=["demo", "reel"])
def test_the_worker_woken_when_due_plays_what_a_continuous_one_does(path, follow, lookahead_s):
    fine, fine_wakes = _replay(path, follow, lookahead_s, "fine")
    due, wakes = _replay(path, follow, lookahead_s, "due")
    off = np.linalg.norm(due - fine, axis=1)
    # the reel at 0.1 s has one leap whose size depends on the millisecond
    # a note is heard (the old 5 ms tick gave the same 14 mm there)
    worst = 0.02 if (path, lookahead_s) == (FOLK, 0.1) else 0.001
    assert np.percentile(off, 99) < 0.002 and off.max() < worst, \
        f"p99 {np.percentile(off, 99) * 1e3:.2f} mm, max {off.max() * 1e3:.2f} mm"
    old_tick_wakes = (SECONDS + 1.0) / OLD_TICK_S
    assert wakes < 0.5 * old_tick_wakes < 0.5 * fine_wakes


def test_without_the_due_times_live_follow_places_notes_late():
    fine, _ = _replay(DEMO, "live", 0.1, "fine")
    tick, _ = _replay(DEMO, "live", 0.1, "tick")
    assert np.percentile(np.linalg.norm(tick - fine, axis=1), 99) > 0.003


@pytest.mark.parametrize("follow, lookahead_s", [("live", 0.1), ("score", 4.0)])
def test_the_lead_of_another_part_is_woken_when_due(follow, lookahead_s):
    """Where the melody rests and another part leads, the lead's held notes
    are released by time alone (``LiveLead.due_s``)."""
    fine, _ = _replay(BAND, follow, lookahead_s, "fine", seconds=40.0)
    due, _ = _replay(BAND, follow, lookahead_s, "due", seconds=40.0)
    off = np.linalg.norm(due - fine, axis=1)
    assert np.percentile(off, 99) < 0.002 and off.max() < 0.02, \
        f"p99 {np.percentile(off, 99) * 1e3:.2f} mm, max {off.max() * 1e3:.2f} mm"
