"""live.midi.ports and the modules behind it: API choice, port listing and
matching, probing JACK, the stamping callback;
JACK tests use a private dummy server (tests/support/jack.py)."""
from __future__ import annotations

import os
import time
from pathlib import Path

import mido
import numpy as np
import pytest

from live import cli
from live.errors import PortError
from live.midi import alsa, jack_probe, port_names, ports
from live.midi.arrival import ArrivalClock
from tests.support.jack import wait_until

NO_ALSA = not os.path.exists(alsa.ALSA_SEQ_DEVICE)


def one_line(err: BaseException) -> str:
    text = str(err)
    assert text and "\n" not in text and "Traceback" not in text
    return text


# --- no server, no sound card ---------------------------------------------------

@pytest.mark.skipif(not NO_ALSA, reason="this machine has ALSA MIDI")
@pytest.mark.parametrize("call", [
    lambda: ports.list_ports("alsa"),
    lambda: ports.open_input(api="alsa"),
    lambda: ports.open_input(virtual_name="in", api="alsa"),
    lambda: ports.open_output("synth", api="alsa"),
])
def test_alsa_unavailable_is_one_line(call, capfd):
    with pytest.raises(PortError) as info:
        call()
    assert "ALSA" in one_line(info.value)
    out, err = capfd.readouterr()
    assert out == "" and err == ""  # no alsa-lib or RtMidi dump on the terminal


@pytest.mark.skipif(not NO_ALSA, reason="this machine has ALSA MIDI")
def test_auto_without_jack_or_alsa(monkeypatch, capfd):
    monkeypatch.setenv("JACK_DEFAULT_SERVER", "lm-no-such-server")
    with pytest.raises(PortError) as info:
        ports.list_ports("auto")
    text = one_line(info.value)
    assert "ALSA" in text and "JACK" in text and "lm-no-such-server" in text
    assert capfd.readouterr() == ("", "")


def test_jack_requested_without_server(monkeypatch, capfd):
    monkeypatch.setenv("JACK_DEFAULT_SERVER", "lm-no-such-server")
    assert not jack_probe.jack_available()
    with pytest.raises(PortError) as info:
        ports.open_output("x", api="jack")
    assert "no JACK server 'lm-no-such-server'" in one_line(info.value)
    assert capfd.readouterr() == ("", "")


# jack_lsp's failures as jackd gives them (a server that is there but too busy,
# and one that is not there at all), from a jack_lsp of the test's own on PATH
BUSY = ("Cannot open lsp client\nError: cannot connect to JACK, "
        "jack_client_open() failed, status = 0x21\n")
NOT_THERE = ("Cannot connect to server socket err = No such file or directory\n"
             "jack server is not running or cannot be started\n"
             "Error: cannot connect to JACK, server is not running.\n")


def fake_jack_lsp(monkeypatch, tmp_path, script: str) -> Path:
    """Put a ``jack_lsp`` running ``script`` (bash) first on PATH; each call is
    counted in the file returned."""
    calls = tmp_path / "calls"
    tool = tmp_path / "bin" / "jack_lsp"
    tool.parent.mkdir()
    tool.write_text(f"#!/bin/bash\necho x >> {calls}\n{script}\n")
    tool.chmod(0o755)
    monkeypatch.setenv("PATH", f"{tool.parent}{os.pathsep}{os.environ['PATH']}")
    monkeypatch.setattr(jack_probe, "LSP_RETRY_S", 0.001)
    return calls


def test_a_busy_server_is_not_a_missing_one(monkeypatch, tmp_path):
    """Every probe failing without "not running" (jackd gave up on a jack_lsp too
    slow to answer, as under load) leaves the server available: the daemon
    quit its start-up for that, its virtual input already open."""
    calls = fake_jack_lsp(monkeypatch, tmp_path, f"printf '{BUSY}' >&2; exit 1")
    assert jack_probe.jack_available()
    assert ports.resolve_api("jack") == "jack"
    assert len(calls.read_text().split()) == 2 * jack_probe.LSP_ATTEMPTS   # each retried in full
    assert jack_probe.jack_midi_ports() is None     # no listing: rtmidi's is the fallback


def test_a_probe_that_hangs_is_not_a_missing_server(monkeypatch, tmp_path):
    calls = fake_jack_lsp(monkeypatch, tmp_path, "sleep 5")
    monkeypatch.setattr(jack_probe, "LSP_TIMEOUT_S", 0.05)
    assert jack_probe.jack_available()
    assert len(calls.read_text().split()) == jack_probe.LSP_ATTEMPTS


def test_a_probe_that_fails_once_answers_the_next_time(monkeypatch, tmp_path):
    calls = fake_jack_lsp(monkeypatch, tmp_path, f"""[ "$(wc -l < {tmp_path / 'calls'})" -gt 1 ] || {{ printf '{BUSY}' >&2; exit 1; }}
printf 'live-motion:in\\n\\tproperties: input,\\n\\t8 bit raw midi\\n'""")
    assert jack_probe.jack_midi_ports() == ((), ("live-motion:in",))
    assert len(calls.read_text().split()) == 2


def test_not_running_is_final_at_once(monkeypatch, tmp_path):
    calls = fake_jack_lsp(monkeypatch, tmp_path, f"printf '{NOT_THERE}' >&2; exit 1")
    assert not jack_probe.jack_available()
    assert len(calls.read_text().split()) == 1
    with pytest.raises(PortError, match="JACK MIDI is unavailable"):
        ports.resolve_api("jack")


def test_unknown_api():
    with pytest.raises(PortError, match="unknown MIDI API 'coremidi'"):
        ports.resolve_api("coremidi")


@pytest.mark.skipif(not NO_ALSA, reason="this machine has ALSA MIDI")
def test_cli_ports_alsa_error_exit_2(capsys):
    assert cli.main(["ports", "--api", "alsa"]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.startswith("live-motion: error: ALSA MIDI is unavailable") and err.count("\n") == 1


# --- pure helpers ---------------------------------------------------------------

NAMES = ("Midi Through:Port-0", "FLUID Synth (123):Synth input port", "live-motion:in")


@pytest.mark.parametrize("wanted, found", [
    ("fluid", "FLUID Synth (123):Synth input port"),
    ("LIVE-MOTION", "live-motion:in"),
    ("Midi Through:Port-0", "Midi Through:Port-0"),
])
def test_match_port(wanted, found):
    assert port_names.match_port(wanted, NAMES) == found


def test_match_port_unknown_lists_ports_in_one_line():
    with pytest.raises(PortError) as info:
        port_names.match_port("korg", NAMES, "input port")
    text = one_line(info.value)
    assert "no MIDI input port matches 'korg'" in text
    assert all(repr(n) in text for n in NAMES)


def test_match_port_ambiguous():
    with pytest.raises(PortError, match="matches several"):
        port_names.match_port("i", NAMES)


def test_stamped_queue_stamps_and_never_raises():
    clock = iter([1.0, 2.0, 3.0])
    q = ports.StampedQueue(clock=lambda: next(clock))
    assert q and len(q) == 0  # an empty queue is still a callback for mido's `if callback:`
    a, b = mido.Message("note_on", note=60), mido.Message("note_off", note=60)
    q(a)
    q(b)
    q(a)
    q(b)  # the clock is exhausted: counted, not raised
    assert q.failures == 1
    assert [(s.time, s.message) for s in q.drain()] == [(1.0, a), (2.0, b), (3.0, a)]
    assert q.drain() == [] and q.get(timeout=0.01) is None


def stamps_for(polls: list[tuple[float, float, float]]) -> list[float]:
    """Stamps an ArrivalClock gives for (rtmidi delta, seen, last empty poll) triples."""
    clock, out = ArrivalClock(), []
    for delta, seen, empty in polls:
        clock, stamps = clock.stamps([(delta, seen)], empty)
        out += stamps
    return out


def test_arrival_stamps_one_poll_as_message_by_message():
    polls = [(0.0, 10.0008, 9.999), (0.003, 10.0032, 9.999), (0.007, 10.0105, 9.999)]
    _, together = ArrivalClock().stamps([(d, seen) for d, seen, _ in polls], 9.999)
    assert together == stamps_for(polls)


def test_arrival_keeps_the_tightest_poll_delay():
    # true arrivals 10.000, 10.003, 10.010, 10.0101; seen 0.8, 0.2, 0.5 and 0.4 ms later
    polls = [(0.0, 10.0008, 9.999), (0.003, 10.0032, 10.001),
             (0.007, 10.0105, 10.009), (0.0001, 10.0105, 10.009)]
    got = stamps_for(polls)
    # 0.8 ms late until a message seen sooner (0.2 ms) sets the offset for the rest
    assert got == pytest.approx([10.0008, 10.0032, 10.0102, 10.0103], abs=1e-9)
    assert all(stamp <= seen for stamp, (_, seen, _) in zip(got, polls, strict=True))


def test_arrival_never_before_the_queue_was_seen_empty_nor_going_back():
    # the clocks drift: by the deltas the third would have come before the poll
    # that found the ring empty at 11.0, so it is placed at that poll
    got = stamps_for([(0.0, 10.0001, 9.9), (0.5, 10.5001, 10.4), (0.49, 11.0003, 11.0)])
    assert got == pytest.approx([10.0001, 10.5001, 11.0], abs=1e-9)
    # a bound that moves the estimate back never makes a stamp earlier than the last
    got = stamps_for([(0.0, 10.002, 9.9), (0.0, 10.002, 9.9), (0.001, 10.0015, 9.9)])
    assert got == sorted(got) and got[-1] == pytest.approx(10.002)


# --- JACK -----------------------------------------------------------------------

@pytest.mark.jack
def test_list_ports_shows_virtual_ports(jack_server):
    with ports.open_output("lm-out", api="jack", virtual=True) as out, \
            ports.open_input(virtual_name="lm-in", api="jack") as inp:
        assert out.virtual and inp.virtual
        assert out.name.endswith(":lm-out") and inp.name.endswith(":lm-in")
        # others see our virtual output as an input, and our virtual input as an output
        assert wait_until(lambda: out.name in ports.list_ports("jack")[0])
        inputs, outputs = ports.list_ports("auto")
        assert out.name in inputs and inp.name in outputs
    assert wait_until(lambda: not any("lm-out" in n for n in ports.list_ports("jack")[0]))


@pytest.mark.jack
def test_open_input_unknown_name_lists_ports(jack_server, capfd):
    with ports.open_output("lm-known", api="jack", virtual=True) as out:
        with pytest.raises(PortError) as info:
            ports.open_input("no-such-synth", api="jack")
        text = one_line(info.value)
        assert "no MIDI input port matches 'no-such-synth'" in text and repr(out.name) in text
        with pytest.raises(PortError, match="no MIDI output port matches"):
            ports.open_output("no-such-synth", api="jack", virtual=False)
    assert capfd.readouterr().err == ""


@pytest.mark.jack
def test_input_stamps_on_arrival(jack_server):
    with ports.open_output("lm-stamp", api="jack", virtual=True) as out, \
            ports.open_input("LM-STAMP", api="jack") as inp:
        assert not inp.virtual and inp.queue is not None
        sent = []
        for note in range(60, 70):
            sent.append(time.perf_counter())
            out.send(mido.Message("note_on", note=note, velocity=90))
            time.sleep(0.01)
        assert wait_until(lambda: len(inp.queue) >= 10)
        drained = time.perf_counter()
        got = inp.queue.drain()
    assert [m.message.note for m in got] == list(range(60, 70))
    stamps = [m.time for m in got]
    assert all(m.message.time == 0 for m in got)  # mido's time is useless live: our stamp is the time
    # Stamped on arrival, not when drained: each after its send, in order,
    # before the drain, and in the median before the next message was sent
    # (10 ms later): a percentile, so one late wake-up on a loaded machine
    # does not decide it, where stamping at the drain would put every one late.
    assert all(t_sent <= t < drained for t_sent, t in zip(sent, stamps, strict=True))
    assert stamps == sorted(stamps)
    assert np.median(np.array(stamps) - np.array(sent)) < np.median(np.diff(sent))
    assert inp.closed and out.closed


@pytest.mark.jack
def test_output_to_virtual_input(jack_server):
    """The daemon's side: a virtual input a sequencer (here open_output) connects to."""
    with ports.open_input(virtual_name="lm-daemon", api="jack") as inp, \
            ports.open_output("lm-daemon", api="jack") as out:  # matches the existing port
        assert not out.virtual and out.name == inp.name
        out.send(mido.Message("control_change", control=1, value=5))
        assert wait_until(lambda: len(inp.queue) == 1)
    assert inp.queue.drain()[0].message.value == 5


@pytest.mark.jack
def test_output_closed_right_after_send_delivers(jack_server):
    """The exit path (all-notes-off, then close): rtmidi's JACK output only
    queues for the next cycle, so closing at once used to lose the tail."""
    with ports.open_input(virtual_name="lm-tail", api="jack") as inp:
        for round_ in range(10):
            out = ports.open_output("lm-tail", api="jack")
            out.send(mido.Message("control_change", control=123, value=round_))
            out.close()
        assert wait_until(lambda: len(inp.queue) >= 10, timeout=2.0)
        got = inp.queue.drain()
    assert [s.message.value for s in got] == list(range(10))


@pytest.mark.jack
def test_cli_ports_lists_jack(jack_server, capsys):
    with ports.open_output("lm-cli", api="jack", virtual=True) as out:
        assert cli.main(["ports", "--api", "jack"]) == 0
    text = capsys.readouterr().out
    assert "MIDI API: JACK" in text and out.name in text
