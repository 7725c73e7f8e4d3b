"""Soak (docs/FAULTS.md): more than 20 minutes of real music replayed eight times
as fast (about 2.7 minutes of wall time) through JACK into the daemon's virtual
port, as a sequencer would play it, while its VMC stream is received and its
resident memory read from /proc.

What must hold: memory levels off after the warm-up (the first piece, the
densest, and the 30 s of plan history behind it) and grows by at most 5 MB
after it; the frame schedule does not drift (the delay from each frame's
deadline, read back from ``/VMC/Ext/T``, to its arrival is the same late in
the run as early), the frame rate is the same in every half minute, and the daemon
ends cleanly. The piece played first is played again last, so a leak cannot
hide behind a quieter ending.
"""
from __future__ import annotations

import os
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from live.midi.file_player import play, schedule
from live.midi.output_port import open_output
from live.midi.smf import read_midi
from live.midi.song import pick_channels
from tests.support.daemon_proc import DaemonProcess, stopped_in_time
from tests.support.faultkit import KernelStampedRecorder, rss_kb
from tests.support.oscwire import vmc_frames

pytestmark = pytest.mark.realtime

PIECES = Path(__file__).parent / "data" / "midi" / "permissive"
PLAYLIST = ("rock_multitrack_with_drums_magenta", "ragtime_joplin_entertainer_tonejs",
            "folk_english_william_and_nancy_magenta", "folk_jig_banish_misfortune_cre",
            "folk_hornpipe_boyne_water_cre", "folk_reel_masons_apron_cre",
            "folk_reel_sally_gardens_cre", "folk_english_dusty_miller_magenta",
            "rock_multitrack_with_drums_magenta")
SPEED = 8.0              # every note of the playlist, in half the wall time of 4x
FPS = 60.0
LOOKAHEAD = 1.0
GAP_S = 1.0              # silence between pieces
WARM_UP_S = 80.0         # the first piece (37 s at 8x), the plan history (30 s) and a margin
WINDOW_S = 30.0          # the schedule and the rate compared window by window
MAX_GROWTH_MB = 5.0


def program() -> tuple[list[tuple[float, object]], float]:
    """The whole playlist as one schedule, each piece's melody moved to channel 1
    (swapped with what was there), and the music's length in its own seconds."""
    events: list[tuple[float, object]] = []
    start, music_s = 0.0, 0.0
    for name in PLAYLIST:
        data = read_midi(PIECES / f"{name}.mid")
        melody = pick_channels(data, "auto", "auto").melody
        swap = {melody: 0, 0: melody}
        for t, message in schedule(data, speed=SPEED):
            if hasattr(message, "channel") and message.channel in swap:
                message = message.copy(channel=swap[message.channel])
            events.append((start + t, message))
        start = events[-1][0] + GAP_S
        music_s += data.duration_s
    return events, music_s


def schedule_offsets(frames) -> tuple[np.ndarray, np.ndarray]:
    """(arrival, arrival - deadline + const) of every frame carrying /VMC/Ext/T:
    T is ``deadline - lookahead - clock start``, so the second column is the
    scheduling error plus a constant (the start and the transport)."""
    out = [(t, t - args[0]) for t, messages in frames
           for address, _, args in messages if address == "/VMC/Ext/T"]
    a = np.array(out)
    return a[:, 0], a[:, 1]


@pytest.mark.jack
@pytest.mark.slow
def test_soak(jack_server, tmp_path):
    events, music_s = program()
    assert music_s >= 20 * 60
    config = tmp_path / "soak.yaml"
    # /VMC/Ext/T ten times a second: a sample of the schedule every 100 ms
    config.write_text("vmc:\n  status_interval_s: 0.1\nlive:\n  status_interval_s: 30.0\n")
    samples: list[tuple[float, int]] = []
    with KernelStampedRecorder() as vmc:
        daemon = DaemonProcess("--virtual", "soak", "--api", "jack", "--melody", "1", "--rhythm",
                               "clock", "--lookahead", str(LOOKAHEAD), "--fps", str(FPS),
                               "--vmc", f"127.0.0.1:{vmc.port}", "--no-control", "--config",
                               str(config), tmp_path=tmp_path).start()
        try:
            port = daemon.wait_for_port(":soak")
            time.sleep(1.0)
            done = threading.Event()

            def sample() -> None:
                while not done.wait(5.0):
                    samples.append((time.perf_counter(), rss_kb(daemon.proc.pid)))

            sampler = threading.Thread(target=sample, daemon=True)
            with open_output(port, api="jack", virtual=False) as out:
                sampler.start()
                report = play(events, out.send, lead_s=0.2)
                failures = out.send_failures
            time.sleep(LOOKAHEAD + 2.0)
            done.set()
            sampler.join(6.0)
            exit_s = daemon.stop()
        finally:
            if daemon.proc.poll() is None:
                daemon.proc.kill()
                daemon.proc.wait(5)
    stats = daemon.stats()
    assert "Traceback" not in daemon.stderr()
    t0 = report.t0
    frames = vmc_frames(vmc.datagrams)
    arrivals = np.array([t for t, _ in frames])
    at, offset = schedule_offsets(frames)
    offset -= np.median(offset)

    def window(k):
        lo, hi = t0 + WINDOW_S * k, t0 + WINDOW_S * (k + 1)
        inside = arrivals[(arrivals >= lo) & (arrivals < hi)]
        sel = (at >= lo) & (at < hi)
        return len(inside) / WINDOW_S, offset[sel]

    per_window = [window(k) for k in range(int(report.elapsed_s // WINDOW_S))]
    rates = [r for r, _ in per_window]
    medians = [float(np.median(o)) * 1e3 for _, o in per_window]
    p99s = [float(np.percentile(o, 99)) * 1e3 for _, o in per_window]
    kb = [k for _, k in samples]
    warm = [k for t, k in samples if t - t0 <= WARM_UP_S]
    after = [k for t, k in samples if t - t0 > WARM_UP_S]
    growth_mb = (max(after) - warm[-1]) / 1024
    performer = stats["performers"][0]
    print(f"\nsoak: {music_s / 60:.1f} min of music in {report.elapsed_s / 60:.1f} min "
          f"({report.sent} messages, sender late at most {report.late_max_s * 1e3:.1f} ms); "
          f"{stats['frames']} frames, {stats['late_frames']} late, {stats['skipped_frames']} skipped; "
          f"RSS {kb[0] / 1024:.1f} MB at the start, {warm[-1] / 1024:.1f} after the warm-up, "
          f"at most {max(after) / 1024:.1f} after it (+{growth_mb:.2f} MB), {kb[-1] / 1024:.1f} at the end")
    print(f"  per {WINDOW_S:.0f} s: frames/s {[round(r, 2) for r in rates]}")
    print(f"  deadline-to-arrival, median ms {[round(m, 2) for m in medians]}")
    print(f"  deadline-to-arrival, p99 ms {[round(p, 2) for p in p99s]}")
    print(f"  daemon: scheduling error of the last 4096 frames {stats['scheduling_error_ms']}, "
          f"worst {stats['worst_scheduling_error_ms']} ms; {performer['notes']} notes, "
          f"{performer['segments']} segments, segmenter {performer['segmenter']}, "
          f"input queue at most {stats['input_queue_max']}")
    print(f"  RSS every 5 s (MB): {[round(k / 1024, 1) for k in kb]}")
    assert failures == 0 and not report.interrupted
    assert daemon.proc.returncode == 0 and stopped_in_time(daemon, exit_s) and stats["thread_failures"] == 0
    assert growth_mb <= MAX_GROWTH_MB
    # no drift: every window at the frame rate, the deadline-to-arrival delay of
    # the last windows that of the first (each within a millisecond of the run's)
    assert len(per_window) >= 4
    assert min(rates) >= 0.98 * FPS and max(rates) <= 1.01 * FPS
    assert abs(np.mean(medians[-2:]) - np.mean(medians[:2])) < 1.0
    assert max(abs(m) for m in medians) < 1.0
    assert stats["late_frames"] < 0.01 * stats["frames"]
    assert performer["segments"] > 200 and stats["messages"] >= 0.99 * report.sent


if __name__ == "__main__":   # the playlist's length, for the docs
    events, music_s = program()
    print(f"{music_s:.0f} s of music, {events[-1][0]:.0f} s at {SPEED}x, {len(events)} messages")
    os._exit(0)
