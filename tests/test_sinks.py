"""live.output.sinks: UDP sinks that never block or raise on the network, and MIDI
thru on a monotonic schedule (measured through JACK); every sink, the window's
feed too, takes the same calls (live.output.sink.Sink)."""
from __future__ import annotations

import socket
import statistics
import threading
import time

import mido
import pytest

from live.body.rig import rest_pose
from live.body.rigs import load_rig
from live.midi import ports
from live.output.sink import BeatCue, Frame, MidiCue, NoteCue, SegmentCue
from live.output.sinks import MidiThru, OscSink, UdpSink, VmcSink
from tests.support.jack import wait_until

pytestmark = pytest.mark.realtime


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def rig():
    return load_rig("adult")


def at_rest(rig, t: float = 0.0) -> Frame:
    return Frame(rest_pose(rig), t, t)


def marked(k: int) -> Frame:
    """A frame the tests' encoders tell apart by ``t``; its pose is never read."""
    return Frame(None, float(k), float(k))  # type: ignore[arg-type]  # the encoders below read t only


def test_no_receiver_never_raises(rig):
    port = free_udp_port()  # nobody listens there: the kernel answers port unreachable
    with VmcSink(rig, "127.0.0.1", port) as sink:
        for i in range(50):
            sink.submit(at_rest(rig, i / 60))
            time.sleep(0.002)
        assert wait_until(lambda: sink.stats().submitted == 50 and sink.stats().refused > 0)
    stats = sink.stats()
    assert stats.submitted == 50
    assert stats.refused > 0 and stats.errors == 0
    assert stats.sent + stats.dropped <= 50


def test_receiver_that_never_reads_keeps_submit_fast(rig):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx:
        rx.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        rx.bind(("127.0.0.1", 0))
        with VmcSink(rig, *rx.getsockname()) as sink:
            pose = rest_pose(rig)
            took = []
            for i in range(3000):
                t0 = time.perf_counter()
                sink.submit(Frame(pose, i / 60, i / 60))
                took.append(time.perf_counter() - t0)
        stats = sink.stats()
    assert stats.submitted == 3000
    assert stats.sent + stats.dropped >= 2990  # every frame was sent or superseded
    # A blocking send would wait for a reader that never comes: seconds, not
    # the few milliseconds a shared machine preempts a thread for now and then.
    took.sort()
    p99, worst = took[int(0.99 * len(took))], took[-1]
    assert p99 < 0.002 and worst < 0.1, f"submit p99 {p99 * 1e3:.2f} ms, worst {worst * 1e3:.2f} ms"


def test_mailbox_keeps_only_the_latest_frame():
    """Frames submitted faster than they fall due replace one another: only
    the latest goes out, the others are counted as dropped."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx:
        rx.bind(("127.0.0.1", 0))
        rx.settimeout(2.0)
        with UdpSink(*rx.getsockname(), lambda f: [str(int(f.t)).encode()], name="latest") as sink:
            due = time.perf_counter() + 0.2
            for k in range(10):
                sink.submit(marked(k), at=due)
            assert rx.recv(64) == b"9"
            rx.settimeout(0.3)
            with pytest.raises(TimeoutError):
                rx.recv(64)
        stats = sink.stats()
    assert stats.submitted == 10 and stats.sent == 1 and stats.dropped == 9


def _voluntary_switches(thread: threading.Thread) -> int:
    """How often a thread has gone to sleep (Linux counts it per thread)."""
    with open(f"/proc/self/task/{thread.native_id}/status") as status:
        for line in status:
            if line.startswith("voluntary_ctxt_switches:"):
                return int(line.split()[1])
    raise AssertionError("no voluntary_ctxt_switches in /proc")


def test_frames_on_a_grid_wake_the_sender_once_each():
    """The sender sleeps until the next frame of the grid its frames keep, so
    a frame due there goes out on that one wake-up: a submit (the frame
    clock's, ahead of the deadline) does not wake it as well."""
    period, frames = 1 / 60, 120
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx:
        rx.bind(("127.0.0.1", 0))
        rx.settimeout(2.0)
        with UdpSink(*rx.getsockname(), lambda f: [b"f"], name="grid") as sink:
            assert sink._thread is not None
            before = _voluntary_switches(sink._thread)
            t0 = time.perf_counter() + 0.05
            for k in range(frames):
                due = t0 + k * period
                time.sleep(max(0.0, due - 0.004 - time.perf_counter()))   # the frame clock's lead
                sink.submit(marked(k), at=due)
            for _ in range(frames):
                rx.recv(64)
            woke = _voluntary_switches(sink._thread) - before
        stats = sink.stats()
    assert stats.sent == frames and stats.dropped == 0
    # one wake-up a frame, some more where the machine delayed a submit off
    # the grid; woken by each submit as well, it was twice as many
    assert woke < 1.3 * frames, f"the sender woke {woke} times for {frames} frames"
    assert stats.late_p99_ms < 10.0


def test_frames_delivered_by_their_maker_never_wake_the_sender():
    """The daemon's frame thread prepares each sink's frame and delivers it on
    the deadline itself: sent at once, counted, and the sink's thread sleeps
    through it (it wakes for cues only)."""
    frames = 60
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx:
        rx.bind(("127.0.0.1", 0))
        rx.settimeout(2.0)
        with UdpSink(*rx.getsockname(), lambda f: [str(int(f.t)).encode()], name="made") as sink:
            assert sink._thread is not None
            before = _voluntary_switches(sink._thread)
            got = []
            for k in range(frames):
                due = time.perf_counter()
                sink.deliver(sink.prepare(marked(k)), due)
                got.append(rx.recv(64))
                time.sleep(0.002)
            woke = _voluntary_switches(sink._thread) - before
            sink.deliver(None, time.perf_counter())     # a frame that could not be encoded
        stats = sink.stats()
    assert got == [str(k).encode() for k in range(frames)]
    assert stats.submitted == frames + 1 and stats.sent == frames and stats.dropped == 0
    assert woke <= 2, f"the sender woke {woke} times"


def test_timed_frame_is_encoded_at_once_and_sent_on_its_due_time():
    """What lets the frame clock compute poses ahead: the sink encodes a frame
    when it gets it, holds the datagrams until ``at``, and meanwhile still
    sends an event that falls due earlier."""
    encoded: list[float] = []

    def encode(frame: Frame) -> list[bytes]:
        encoded.append(time.perf_counter())
        return [b"frame"]

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx:
        rx.bind(("127.0.0.1", 0))
        rx.settimeout(2.0)
        with UdpSink(*rx.getsockname(), encode, lambda cue: b"event", name="timed") as sink:
            t0 = time.perf_counter()
            sink.submit(marked(0), at=t0 + 0.3)
            sink.post(BeatCue(1), at=t0 + 0.1)
            arrivals = [(rx.recv(64), time.perf_counter()) for _ in range(2)]
        stats = sink.stats()
    assert [d for d, _ in arrivals] == [b"event", b"frame"]
    assert encoded[0] < t0 + 0.1                      # encoded long before it was due
    assert arrivals[0][1] >= t0 + 0.1 and arrivals[1][1] >= t0 + 0.3   # never early
    assert stats.sent == 1 and stats.dropped == 0
    assert 0.0 <= stats.late_max_ms < (arrivals[1][1] - t0 - 0.3) * 1e3 + 1.0


def test_timed_frame_waiting_when_the_sink_closes_still_goes_out():
    """Closing sends the frame waiting for its due time at once."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx:
        rx.bind(("127.0.0.1", 0))
        rx.settimeout(2.0)
        sink = UdpSink(*rx.getsockname(), lambda f: [b"frame"], name="closing").start()
        t0 = time.perf_counter()
        sink.submit(marked(0), at=t0 + 5.0)  # due later
        sink.close()
        assert time.perf_counter() - t0 < 1.0
        assert rx.recv(64) == b"frame"
        assert sink.stats().sent == 1


def test_a_frame_that_cannot_be_encoded_is_counted_and_the_sink_goes_on():
    def encode(frame: Frame) -> list[bytes]:
        if frame.t == 1:
            raise ValueError("no such joint")
        return [b"ok"]

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx:
        rx.bind(("127.0.0.1", 0))
        rx.settimeout(2.0)
        with UdpSink(*rx.getsockname(), encode, name="bad") as sink:
            for k in range(3):
                sink.submit(marked(k))
                if k != 1:
                    assert rx.recv(64) == b"ok"
        stats = sink.stats()
    assert stats.errors == 1 and stats.sent == 2 and stats.submitted == 3


def test_events_are_not_replaced_by_frames(rig):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx:
        rx.bind(("127.0.0.1", 0))
        rx.settimeout(2.0)
        with OscSink(rig.joints, *rx.getsockname(), rotation="quat") as sink:
            for pitch in (60, 62, 64):
                sink.post(NoteCue(pitch, 90, 0.25))
            sink.post(BeatCue(1))
            sink.post(MidiCue(mido.Message("note_on", note=60)))   # not OSC's: ignored
            sink.submit(at_rest(rig))
            sink.post(SegmentCue(0, 8, 2.5))
            got = []
            deadline = time.monotonic() + 2.0
            while time.monotonic() < deadline and len(got) < 5 + 1 + len(rig.joints):  # events, root, joints
                got.append(rx.recv(65536))
    addresses = [d.split(b"\x00", 1)[0].decode() for d in got]
    notes = [a for a in addresses if a == "/live/note"]
    assert len(notes) == 3 and "/live/beat" in addresses and "/live/segment" in addresses
    assert "/live/joint/r_wrist" in addresses and sink.stats().events_dropped == 0


def test_close_joins_the_thread(rig):
    sink = VmcSink(rig, "127.0.0.1", free_udp_port()).start()
    thread = sink._thread
    sink.close()
    assert thread is not None and not thread.is_alive()
    sink.close()  # twice is fine


def test_bad_host_is_a_port_error(rig):
    from live.errors import PortError
    with pytest.raises(PortError, match="cannot resolve host"):
        VmcSink(rig, "no-such-host.invalid", 39539).start()


# --- MIDI thru ----------------------------------------------------------------------

def test_thru_delays_in_order_and_releases_on_close(rig):
    sent: list[tuple[float, mido.Message]] = []
    delay = 0.05
    with MidiThru(lambda m: sent.append((time.perf_counter(), m))) as thru:
        t0 = time.perf_counter()
        for i in range(5):
            thru.post(MidiCue(mido.Message("note_on", note=60 + i, velocity=80)), t0 + i * 0.01 + delay)
        thru.post(NoteCue(61, 80, 0.5), t0)            # a cue for the OSC sinks: not MIDI, ignored
        thru.submit(at_rest(rig), t0)                   # and frames have nothing to forward
        thru.post(MidiCue(mido.Message("note_off", note=60)), t0 + 0.05 + delay)
        assert wait_until(lambda: len(sent) == 6)
        stats = thru.stats()
    notes = [m for _, m in sent[:6]]
    assert [m.note for m in notes] == [60, 61, 62, 63, 64, 60]
    for i, (t, _) in enumerate(sent[:5]):
        # never early (a delay must not be), and late by at most 30 ms: a woken
        # thread on a loaded 2-core machine waits a few ms for a core now and
        # then, tens of ms at worst; sent with the last post (a missed wake-up)
        # the first would be 90 ms late
        late = t - (t0 + i * 0.01 + delay)
        assert -0.0005 <= late < 0.03, (i, late)
    released = [m for _, m in sent[6:]]
    assert {(m.note) for m in released if m.type == "note_off"} == {61, 62, 63, 64}
    assert any(m.type == "control_change" and m.control == 123 for m in released)
    assert stats.sent == 6 and stats.pending == 0


def test_thru_close_discards_pending():
    sent: list[mido.Message] = []
    thru = MidiThru(sent.append).start()
    thru.post(MidiCue(mido.Message("note_on", note=60, velocity=80)), time.perf_counter() + 10.0)
    thru.close()
    assert sent == [] and thru.stats().discarded == 1


def test_thru_release_ends_what_sounds_after_what_came_before():
    """The input went away: what arrived before goes out on time, then every
    note left sounding is ended (its note-off will not come), then thru goes on."""
    sent: list[tuple[float, mido.Message]] = []
    delay = 0.05
    with MidiThru(lambda m: sent.append((time.perf_counter(), m))) as thru:
        t0 = time.perf_counter()
        thru.post(MidiCue(mido.Message("note_on", note=60, velocity=80)), t0 + delay)
        thru.post(MidiCue(mido.Message("note_on", channel=3, note=50, velocity=80)), t0 + 0.01 + delay)
        thru.release(t0 + 0.02 + delay)
        thru.post(MidiCue(mido.Message("note_on", note=62, velocity=80)), t0 + 0.03 + delay)
        assert wait_until(lambda: any(m.type == "note_on" and m.note == 62 for _, m in sent))
        order = [(m.type, getattr(m, "note", None), getattr(m, "control", None)) for _, m in sent]
        released_at = next(t for t, m in sent if m.type == "note_off")
    assert order[:2] == [("note_on", 60, None), ("note_on", 50, None)]
    assert set(order[2:4]) == {("note_off", 60, None), ("note_off", 50, None)}
    assert ("control_change", None, 123) in order[4:8] and order[8] == ("note_on", 62, None)
    assert released_at - t0 == pytest.approx(0.02 + delay, abs=0.01)


THRU_MARGIN_S = 0.008     # a woken thread's wait for a core on a loaded 2-core machine


@pytest.mark.jack
def test_thru_delay_through_jack(jack_server):
    """source -> JACK -> open_input (stamps) -> MidiThru -> JACK -> open_input:
    the second arrival follows the first by the look-ahead, give or take JACK's period."""
    delay = 0.1
    xruns_before = jack_server.xruns()
    with ports.open_output("lm-src", api="jack", virtual=True) as src, \
            ports.open_input(src.name, api="jack") as first, \
            ports.open_output("lm-thru", api="jack", virtual=True) as out, \
            ports.open_input(out.name, api="jack") as second:
        # baseline: one JACK hop, direct
        hop = []
        for i in range(20):
            t = time.perf_counter()
            src.send(mido.Message("note_on", note=40 + i, velocity=1))
            got = first.queue.get(timeout=1.0)
            hop.append(got.time - t)
            time.sleep(0.003)
        arrivals: dict[int, float] = {}
        forwarded: dict[int, float] = {}
        with MidiThru(out.send) as thru:
            stop = threading.Event()

            def worker() -> None:  # the daemon's worker: drain, forward
                while not stop.is_set():
                    item = first.queue.get(timeout=0.05)
                    if item is not None:
                        arrivals[item.message.note] = item.time
                        thru.post(MidiCue(item.message), item.time + delay)

            runner = threading.Thread(target=worker)
            runner.start()
            for note in range(60, 100):
                src.send(mido.Message("note_on", note=note, velocity=100))
                time.sleep(0.0137)
            wait_until(lambda: len(second.queue) >= 40, timeout=3.0)
            stop.set()
            runner.join()
        for item in second.queue.drain():
            if item.message.type == "note_on":
                forwarded[item.message.note] = item.time
    xruns = jack_server.xruns() - xruns_before
    assert set(forwarded) <= set(arrivals)
    if len(forwarded) < 40:  # JACK drops MIDI only in a cycle it missed (an xrun)
        assert xruns > 0 and 40 - len(forwarded) <= min(4 * xruns, 4), \
            f"{40 - len(forwarded)} lost, {xruns} xruns"
    errors = [forwarded[n] - arrivals[n] - delay for n in sorted(forwarded)]
    med, worst = statistics.median(errors), max(errors)
    print(f"\nJACK hop latency median {statistics.median(hop) * 1e3:.2f} ms; thru delay error "
          f"median {med * 1e3:.2f} ms, max {worst * 1e3:.2f} ms, min {min(errors) * 1e3:.2f} ms "
          f"({xruns} xruns)")
    period = jack_server.period_s
    # the second JACK hop adds 0..1 period (as the baseline hop does); the thru's
    # own error is its thread's wake-up, which on a loaded 2-core machine waits a
    # few ms for a core (MARGIN_S): a thru that ignored the delay would be 100 ms
    # early, one that sent on a coarse tick tens of ms late at the median
    assert min(errors) > -0.002
    assert abs(med - statistics.median(hop)) < period / 2 + THRU_MARGIN_S
    if xruns == 0:
        assert sorted(errors)[int(0.9 * len(errors))] < period + THRU_MARGIN_S


# --- one interface ----------------------------------------------------------------

def _sink_classes():
    from live.view.feed import ViewFeed
    return (UdpSink, VmcSink, OscSink, MidiThru, ViewFeed)


@pytest.mark.parametrize("cls", _sink_classes(), ids=lambda c: c.__name__)
def test_every_sink_takes_the_calls_of_the_protocol(cls):
    """Same names, order and kinds of parameters as live.output.sink.Sink; an
    implementation may only add parameters that have a default."""
    import inspect

    from live.output.sink import Sink
    for method in ("submit", "post", "stats", "close"):
        want = list(inspect.signature(getattr(Sink, method)).parameters.values())
        got = list(inspect.signature(getattr(cls, method)).parameters.values())
        assert [(p.name, p.kind) for p in got[:len(want)]] == [(p.name, p.kind) for p in want], method
        assert all(p.default is not inspect.Parameter.empty for p in got[len(want):]), method


def test_the_same_calls_reach_each_sink_as_it_needs(rig):
    """One frame and the same cues to VMC, plain OSC and MIDI thru: VMC sends the
    frame only, OSC the frame and its cues, the thru the MIDI message only."""
    from tests.support.oscwire import decode
    sent: list[mido.Message] = []
    cues = (NoteCue(64, 90, 0.5), BeatCue(3), SegmentCue(2, 7, 1.5),
            MidiCue(mido.Message("note_on", note=64, velocity=90)))
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as vmc_rx, \
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as osc_rx:
        for rx in (vmc_rx, osc_rx):
            rx.bind(("127.0.0.1", 0))
            rx.settimeout(0.5)
        sinks = (VmcSink(rig, *vmc_rx.getsockname()).start(),
                 OscSink(rig.joints, *osc_rx.getsockname(), rotation="quat").start(),
                 MidiThru(sent.append).start())
        t0 = time.perf_counter()
        for sink in sinks:
            sink.submit(at_rest(rig, 1.0), t0 + 0.02)
            for cue in cues:
                sink.post(cue, t0 + 0.01)
        got = {}
        for name, rx in (("vmc", vmc_rx), ("osc", osc_rx)):
            messages = []
            try:
                while True:
                    messages += decode(rx.recv(65536))
            except TimeoutError:
                pass
            got[name] = {address for address, _, _ in messages}
        for sink in sinks:
            sink.close()
    assert "/VMC/Ext/Blend/Apply" in got["vmc"] and not any(a.startswith("/live") for a in got["vmc"])
    assert {"/live/note", "/live/beat", "/live/segment", "/live/joint/r_wrist"} <= got["osc"]
    assert [(m.type, m.note) for m in sent[:1]] == [("note_on", 64)]
    assert [s.stats().name for s in sinks] == ["vmc", "osc", "thru"]
    assert sinks[1].stats().events_sent == 3 and sinks[0].stats().events_sent == 0


def test_daemon_snapshot_report_and_view_feed(rig):
    """A daemon in this process playing the demo fast: its sinks, the window's
    feed attached as one more, and what reads it (the snapshot, the status line,
    the stats document) see the same run."""
    import dataclasses

    from live.runtime.band import PerformerSetup
    from live.runtime.daemon import Daemon, RunOptions
    from live.runtime.run_stats import status_line
    from live.view.feed import ViewFeed
    from tests.support.oscwire import UdpRecorder, decode
    # both received as they come (a whole frame of 48 joints is several
    # datagrams: a buffer read only at the end would overflow before the cues)
    with UdpRecorder() as vmc_rx, UdpRecorder() as osc_rx:
        options = RunOptions(source="demo", lookahead_s=0.3, speed=8.0, control=None,
                             setup=PerformerSetup(vmc=("127.0.0.1", vmc_rx.port),
                                                  osc=("127.0.0.1", osc_rx.port)))
        lines: list[str] = []
        daemon = Daemon(options, status=lines.append).start()
        try:
            feed = ViewFeed(daemon)
            assert wait_until(lambda: daemon.snapshot().segments >= 2 and feed.stats().submitted > 0,
                              timeout=10.0)
            state = feed.state()
            snap = daemon.snapshot()
        finally:
            daemon.close()
        time.sleep(0.2)
    addresses = {a for _, data in osc_rx.datagrams for a, _, _ in decode(data)}
    with pytest.raises(dataclasses.FrozenInstanceError):
        snap.messages = 0  # type: ignore[misc]
    performer = snap.performers[0]
    assert [s.name for s in performer.sinks] == ["vmc", "osc", "view"]
    assert state.pose is not None and state.rig is performer.rig and state.seq == 1
    assert state.hud["source"] == "file demo" and state.preset == snap.config["motion"]["preset"]
    assert "/live/note" in addresses and "/live/segment" in addresses and "/live/root" in addresses
    assert status_line(snap).startswith("live-motion:") and f"{snap.segments} segments" in status_line(snap)
    doc = daemon.stats.summary
    assert doc["segments"] >= snap.segments and doc["frames"] >= snap.clock.frames > 0
    entry = doc["performers"][0]
    assert entry["vmc"]["name"] == "vmc" and entry["vmc"]["sent"] > 0
    assert entry["osc"]["events_sent"] > 0 and entry["notes"] >= performer.notes
    assert doc["source"] == {"kind": "file", "name": "demo", "losses": 0, "reconnects": 0}
    assert doc["thru"] is None and doc["control"] is None
