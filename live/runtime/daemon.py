"""The live daemon (docs/DESIGN.md §7): threads and clocks at the edge.

    source thread   port / virtual port / file player -> StampedQueue (stamp, enqueue)
    worker thread   drains the queue: performers' notes, segments and plans;
                    MIDI thru; CC and OSC control; config reloads
    loader thread   the kernels' first calls (live/runtime/warm_up.py), then starts
                    the worker and a file source
    frame thread    a FrameClock at ``fps``, woken ``frame_lead_s`` before each
                    deadline: each performer's pose at render time ``deadline -
                    lookahead``, encoded for each UDP sink at once and sent by
                    this thread on the deadline (non-blocking sockets: none
                    delays another); the window's feed takes the frame. Until
                    the loader is done, each avatar holds its ready pose
    sink threads    one per sink, for cues at their due times (and frames
                    submitted from elsewhere, such as the rest pose at exit)
    main thread     waits (or runs the pyglet view) and handles signals

Every output is a ``live.output.sink.Sink``: each performer holds a tuple of
them and hands all of them the same frames and cues; the window is one more
(``attach``). What the status line, the stats document and the window read is
a ``DaemonSnapshot`` (``snapshot()``). All music and motion maths is in
``live.runtime.performer`` and below, on injected time.
"""
from __future__ import annotations

import dataclasses
import functools
import logging
import math
import queue
import sys
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mido

from live.body.rig import Pose
from live.config.loader import load_config
from live.config.sections import LiveSection, WebSection
from live.errors import ConfigError, LiveMotionError
from live.jit import plain_python
from live.midi.file_player import release_messages
from live.midi.output_port import MidiOutput, open_output
from live.midi.sources import FileSource, PortSource
from live.midi.stamped_queue import StampedQueue
from live.motion.face import NEUTRAL, Face, faded
from live.output.sink import BeatCue, Cue, Frame, MidiCue, NoteCue, SegmentCue, Sink
from live.output.sinks import MidiThru, OscSink, UdpSink, VmcSink
from live.runtime.band import PerformerSetup, build_performers, parse_endpoint
from live.runtime.control import apply_param, apply_preset, cc_changes, cc_rules
from live.runtime.control_server import ControlServer
from live.runtime.frame_clock import (
    ClockStats,
    FrameClock,
    favour_the_frame_thread,
    frame_work,
    realtime_priority,
    release_the_interpreter,
)
from live.runtime.performer import Event, Performer
from live.runtime.run_stats import RunStats, report, status_line
from live.runtime.snapshot import (
    ClockSnapshot,
    ControlSnapshot,
    DaemonSnapshot,
    PerformerSnapshot,
    SourceSnapshot,
)
from live.runtime.stop_ease import Leaving, ease_weight
from live.runtime.warm_up import hold_ready_poses, rehearse

log = logging.getLogger(__name__)

# The worker wakes for each message and when a performer has work due by time
# alone (``Performer.due_s``), and at least this often for what has no due
# time (stuck notes, a file's end): each wake-up costs 35-70 us of CPU on a
# virtual machine (docs/DESIGN.md §7), so it does not tick faster.
WORKER_TICK_S = 0.05
WORKER_MIN_WAIT_S = 0.0005   # a due time already past never makes the worker spin


def worker_wait_s(now: float, due: float) -> float:
    """How long the worker waits for a message at ``now`` with work ``due``."""
    return min(WORKER_TICK_S, max(WORKER_MIN_WAIT_S, due - now))


STOP_JOIN_S = 0.8         # what close() waits for each thread (the frame thread's stop ease: 0.35 s)
FINISH_GRACE_S = 0.1      # after a file's last message, before its notes are flushed
CONFIG_POLL_S = 1.0


_LIVE = LiveSection()       # the config's live defaults (stated there once)
_WEB = WebSection()


@dataclass(frozen=True, slots=True)
class RunOptions:
    source: str | None = None          # a MIDI file or "demo"
    port: str | None = None            # an input port (substring)
    virtual: str | None = None         # a virtual input name
    api: str = _LIVE.api
    fps: float = _LIVE.fps
    lookahead_s: float = _LIVE.lookahead_s
    frame_lead_s: float = _LIVE.frame_lead_s
    frame_priority: int = _LIVE.frame_priority
    bpm: float | None = None
    tempo: str = "auto"                # auto: a live port's tempo from its onsets when no clock; clock: not
    loop: bool = False
    speed: float = 1.0
    config_path: str | None = None
    midi_out: str | None = None
    control: tuple[str, int] | None = parse_endpoint(_LIVE.control, "live.control")
    status_interval_s: float = _LIVE.status_interval_s
    web: tuple[str, int] | None = None  # serve the page here (live.web)
    web_max_clients: int = _WEB.max_clients
    setup: PerformerSetup = field(default_factory=PerformerSetup)


@dataclass(slots=True)
class Station:
    """A performer and its sinks (a tuple, replaced whole, so the frame thread
    iterates a consistent one while ``Daemon.attach`` adds a sink)."""

    performer: Performer
    sinks: tuple[Sink, ...] = ()
    beats: int = 0


def _vmc_sink(performer: Performer, endpoint: tuple[str, int], config: Mapping[str, Any],
              options: RunOptions) -> Sink:
    vmc = config["vmc"]
    return VmcSink(performer.rig, *endpoint, bundled=options.setup.vmc_bundled,
                   bundle_limit=vmc["bundle_limit"], status_interval_s=vmc["status_interval_s"],
                   blendshapes=vmc["blendshapes"],
                   look_blendshapes=vmc["look_blendshapes"]).start()


def _osc_sink(performer: Performer, endpoint: tuple[str, int], config: Mapping[str, Any],
              options: RunOptions) -> Sink:
    osc = config["osc"]
    return OscSink(performer.rig.joints, *endpoint, prefix=osc["prefix"], rotation=osc["rotation"],
                   bundle=osc["bundle"], bundle_limit=osc["bundle_limit"]).start()


SinkFactory = Callable[[Performer, tuple[str, int], Mapping[str, Any], RunOptions], Sink]

# How a performer's endpoint of each output becomes its sink (started), in opening order.
SINK_FACTORIES: tuple[tuple[str, SinkFactory], ...] = (("vmc", _vmc_sink), ("osc", _osc_sink))


def _endpoints(performer: Performer) -> dict[str, tuple[str, int] | None]:
    spec = performer.spec
    return {"vmc": spec.vmc, "osc": spec.osc}


def _cue(event: Event, beats: int) -> Cue:
    """The sinks' cue of a performer's event; ``beats`` is the running beat count."""
    if event.kind == "beat":
        return BeatCue(beats)
    if event.kind == "note":
        return NoteCue(*event.args)
    return SegmentCue(*event.args)


class Daemon:
    def __init__(self, options: RunOptions, config: dict[str, Any] | None = None,
                 status: Callable[[str], None] | None = None,
                 now: Callable[[], float] = time.perf_counter) -> None:
        self.options = options
        self.config = config if config is not None else load_config(options.config_path)
        self._status = status or (lambda line: print(line, file=sys.stderr, flush=True))
        self.now = now
        self.stop_event = threading.Event()
        self._stop_asked_s: float | None = None     # when stop() was first called (perf_counter)
        self.queue = StampedQueue(now)
        self.requests: queue.SimpleQueue[tuple] = queue.SimpleQueue()
        self.stats = RunStats()
        self.stations: list[Station] = []
        self.source: FileSource | PortSource | None = None
        self.thru: MidiThru | None = None
        self.thru_port: MidiOutput | None = None
        self.control: ControlServer | None = None
        self.web: Any = None                    # live.web.server.WebServer with --web
        self.clock = FrameClock(options.fps, now=now)
        self._thru_delay_s = 0.0                # a message's arrival stamp -> its thru due time
        self._threads: list[threading.Thread] = []     # the worker (once started), the frame thread
        self._ready_poses: tuple[Pose, ...] = ()       # what each avatar holds while the kernels load
        self._kernels_loaded = threading.Event()       # the show's path is loaded; the worker runs
        self._starting = threading.Lock()              # the loader starts the worker unless stopped
        self._frame_priority = 0
        self._switch_interval_s = sys.getswitchinterval()   # what the show's interval replaced
        self._finished = threading.Event()     # a file source has played out and been flushed
        self._halt = threading.Event()         # the frame thread ends now (its stop ease cut short)
        self._cc = cc_rules(self.config)
        self._config_mtime = self._mtime()
        self._t_start = now()
        self._last_status: DaemonSnapshot | None = None
        self.last_message = ""                  # the answer to the last control (for the view)

    # --- lifecycle -----------------------------------------------------------------

    def start(self) -> Daemon:
        """Open everything; raise LiveMotionError (one line) if anything cannot."""
        o = self.options
        try:
            self._open_source_and_performers()
            self._open_thru()
            self._open_web()
            if o.control is not None:
                self.control = ControlServer(self.requests.put, *o.control).start()
        except BaseException:
            self.close()
            raise
        self._ready_poses = hold_ready_poses(self.stations)
        self._switch_interval_s = favour_the_frame_thread()
        self._threads = [threading.Thread(target=self._guard(self._frames), name="frames", daemon=True)]
        self._threads[0].start()
        # not joined: a compile cannot be cut short, and nothing waits on it once stopped
        threading.Thread(target=self._guard(self._load), name="loader", daemon=True).start()
        return self

    def _load(self) -> None:
        """The kernels' first calls, off the frame path (live/runtime/warm_up.py);
        then the show starts."""
        for station in self.stations:
            if self.stop_event.is_set():
                return
            rehearse(station.performer, self.config)
        with self._starting:
            if self.stop_event.is_set():
                return
            # the worker first: close() ends it before the frame thread
            worker = threading.Thread(target=self._guard(self._work), name="worker", daemon=True)
            self._threads.insert(0, worker)
            worker.start()
            if isinstance(self.source, FileSource):
                self.source.start()     # a port source started when it opened
            self._kernels_loaded.set()

    def _open_source_and_performers(self) -> None:
        o = self.options
        if o.port is not None or o.virtual is not None:
            self.source = PortSource(self.queue, name=o.port, virtual_name=o.virtual, api=o.api,
                                     on_lost=self._input_lost, on_back=self._thru_back)
            midi_data = None
        else:
            self.source = FileSource(o.source or "demo", self.queue, speed=o.speed, loop=o.loop)
            midi_data = self.source.data
        # a file has its own tempo (its metas, else the SMF default) as offline; a port, the player's
        auto = o.tempo == "auto" and o.bpm is None and midi_data is None
        with plain_python():    # no compiled call before the first frame (warm_up.py)
            performers = build_performers(self.config, o.setup, midi_data, o.lookahead_s, o.bpm,
                                          auto)
        for performer in performers:
            station = Station(performer)
            performer.on_events = functools.partial(self._post_events, station)
            self.stations.append(station)       # first, so close() closes what opens below
            endpoints = _endpoints(performer)
            for kind, factory in SINK_FACTORIES:
                endpoint = endpoints[kind]
                if endpoint is not None:
                    station.sinks = (*station.sinks, factory(performer, endpoint, self.config, o))
        if isinstance(self.source, PortSource):
            # a port source opens now so a wrong name fails before anything runs
            self.source.start()

    def _open_thru(self) -> None:
        o = self.options
        if o.midi_out is None:
            return
        thru_cfg = self.config["thru"]
        delay = o.lookahead_s + thru_cfg["offset_s"]
        if delay < 0:
            raise ConfigError(f"thru.offset_s = {thru_cfg['offset_s']}: the look-ahead plus the offset "
                              "must not be negative")
        self._thru_delay_s = delay
        self.thru_port = open_output(o.midi_out, api=o.api)
        self.thru = MidiThru(self._thru_send, min_gap_s=thru_cfg["min_gap_s"], now=self.now).start()

    def _open_web(self) -> None:
        """The page's server, and a sink of it on each performer (live.web)."""
        o = self.options
        if o.web is None:
            return
        from live.web import require
        require()
        from live.web.files import avatar_of, avatar_url
        from live.web.protocol import FrameEncoder, shown
        from live.web.server import WebServer, WebSink
        performers = [station.performer for station in self.stations]
        encoders = [FrameEncoder(p.rig, i) for i, p in enumerate(performers)]
        show = shown([p.spec.name for p in performers],
                     [avatar_url(i) for i in range(len(performers))], encoders, o.fps)
        self.web = WebServer(*o.web, show, [avatar_of(p.spec.rig) for p in performers],
                             max_clients=o.web_max_clients).start()
        for station, encoder in zip(self.stations, encoders, strict=True):
            station.sinks = (*station.sinks, WebSink(self.web, encoder))

    def _thru_send(self, message: mido.Message) -> bool:
        port = self.thru_port              # None while the input is away (below)
        return port.send(message) if port is not None else False

    def _input_lost(self) -> None:
        """The input went away: the notes it left sounding will get no
        note-off, so each performer hears All Notes Off (in order, after what
        came before), and the thru lets go of them too."""
        now = self.now()
        for message in release_messages((), range(16), clock=False):
            self.queue.put(now, message)
        self._thru_lost()

    def _thru_lost(self) -> None:
        """The input went away (its port, or the JACK server with everything).
        If the thru output went with the server, let go of it (live.midi.open_port never
        closes a port of a dead server) until the input is back; else, once what
        came before has gone out, end the notes left sounding, whose note-offs
        will not come now."""
        port = self.thru_port
        if port is None or self.thru is None:
            return
        if not port.orphaned:
            self.thru.release(self.now() + self._thru_delay_s)
            return
        self.thru_port = None
        self.thru.reset()               # what waits cannot reach a synth of the dead server
        port.close()
        log.warning("MIDI thru %r went with the JACK server; back with the input", port.name)

    def _thru_back(self) -> None:
        if self.thru is None or self.thru_port is not None or self.options.midi_out is None:
            return
        try:
            self.thru_port = open_output(self.options.midi_out, api=self.options.api)
        except LiveMotionError as err:
            log.warning("MIDI thru not reopened: %s", err)
            return
        log.warning("MIDI thru to %r again", self.thru_port.name)

    def wait(self, timeout: float | None = None) -> bool:
        """Block until the run ends (stop requested, or a file played out); True if it ended."""
        return self.stop_event.wait(timeout)

    def stop(self, asked_s: float | None = None) -> None:
        """End the show; ``asked_s``: when it was asked (a signal's perf_counter time)."""
        if self._stop_asked_s is None:
            self._stop_asked_s = time.perf_counter() if asked_s is None else asked_s
        self.stop_event.set()

    def close(self) -> None:
        """Stop every thread, leave the avatars at rest, release the ports."""
        with self._starting:
            self.stop_event.set()   # the worker ends; the frame thread eases to the ready pose
        workers = [thread for thread in self._threads if thread.name == "worker"]
        frames = [thread for thread in self._threads if thread.name != "worker"]
        for thread in workers:
            thread.join(STOP_JOIN_S)
        # the input and the listener close while the frame thread eases (closing a
        # JACK client takes tens of ms, more on a loaded machine), not after it
        if self.source is not None:
            self.source.close()
        if self.control is not None:
            self.control.close()
        for thread in frames:
            thread.join(STOP_JOIN_S)
        self._halt.set()
        for thread in self._threads:
            thread.join(STOP_JOIN_S)
        loaded = self._kernels_loaded.is_set()
        for i, station in enumerate(self.stations):
            try:
                now = self.now()
                # stopped while loading: the pose held, as held (no first compiled call)
                rest = Frame(station.performer.rest_pose() if loaded else self._ready_poses[i],
                             now - self._t_start, now - self.options.lookahead_s,
                             NEUTRAL if loaded else None)
                for sink in station.sinks:
                    sink.submit(rest)
            except Exception:  # noqa: BLE001 - closing must finish
                log.exception("rest pose")
            for sink in station.sinks:
                sink.close()
        if self.web is not None:
            self.web.close()            # after the rest pose went to the pages
        if self.thru is not None:
            self.thru.close()           # releases every note it left sounding
        if self.thru_port is not None:
            self.thru_port.all_notes_off()
            self.thru_port.close()
        self.stats.summary = report(self.snapshot())
        if self._stop_asked_s is not None:     # asked to stop: how long the stop took, all closed
            self.stats.summary["stop_s"] = round(time.perf_counter() - self._stop_asked_s, 3)
        if self._threads:
            release_the_interpreter(self._switch_interval_s)

    def _guard(self, body: Callable[[], None]) -> Callable[[], None]:
        def run() -> None:
            try:
                body()
            except Exception:  # noqa: BLE001 - a dead thread must stop the show loudly
                log.exception("%s thread failed; stopping", threading.current_thread().name)
                self.stats.thread_failures += 1
                self.stop_event.set()
        return run

    # --- the worker ----------------------------------------------------------------

    def _work(self) -> None:
        stop = self.stop_event
        last_poll = self.now()
        finish_at: float | None = None
        while not stop.is_set():
            due = min((station.performer.due_s() for station in self.stations), default=math.inf)
            first = self.queue.get(timeout=worker_wait_s(self.now(), due))
            batch = [first, *self.queue.drain()] if first is not None else []
            # the input queue is unbounded (nothing is lost there): its high-water
            # mark in the stats shows whether the worker ever fell behind a flood
            self.stats.queue_max = max(self.stats.queue_max, len(batch))
            for item in batch:
                self._dispatch(item.time, item.message)
            now = self.now()
            for station in self.stations:
                self.stats.segments += len(station.performer.advance(now))
            self._apply_requests()
            if now - last_poll >= CONFIG_POLL_S:
                last_poll = now
                self._maybe_reload()
            if self.source is not None and self.source.done.is_set() and not self._finished.is_set():
                finish_at = finish_at or now + FINISH_GRACE_S
                if now >= finish_at and not len(self.queue):
                    for station in self.stations:
                        self.stats.segments += len(station.performer.finish(now))
                    self._finished.set()

    def _dispatch(self, t: float, msg: mido.Message) -> None:
        self.stats.messages += 1
        for station in self.stations:
            station.performer.feed(t, msg)
        if self.thru is not None and not isinstance(msg, mido.MetaMessage):
            self.thru.post(MidiCue(msg), t + self._thru_delay_s)
        if msg.type == "control_change" and self._cc:
            for name, value in cc_changes(self._cc, msg.channel, msg.control, msg.value):
                self.requests.put(("param", name, value))

    def _apply_requests(self) -> None:
        while True:
            try:
                request = self.requests.get_nowait()
            except queue.Empty:
                return
            try:
                if request[0] == "param":
                    self.config, ref = apply_param(self.config, request[1], request[2])
                    log.info("set %s = %s", ref.name, request[2])
                else:
                    self.config = apply_preset(self.config, request[1])
                    log.info("preset %s", request[1])
            except ConfigError as err:
                self.stats.refused += 1
                self.last_message = f"refused: {err}"
                log.warning("refused: %s", err)
                continue
            self.last_message = ""
            self.stats.changes += 1
            for station in self.stations:
                station.performer.set_config(self.config, live=True)

    def _mtime(self) -> float | None:
        path = self.options.config_path
        try:
            return Path(path).stat().st_mtime if path else None
        except OSError:
            return None

    def _maybe_reload(self) -> None:
        mtime = self._mtime()
        if mtime is None or mtime == self._config_mtime:
            return
        self._config_mtime = mtime
        try:
            config = load_config(self.options.config_path)
            self._cc = cc_rules(config)
        except LiveMotionError as err:
            self.stats.refused += 1
            log.warning("config not reloaded, keeping the running one: %s", err)
            return
        self.config = config
        for station in self.stations:
            station.performer.set_config(config)
        self.stats.reloads += 1
        log.warning("config reloaded from %s", self.options.config_path)

    # --- the frame clock -----------------------------------------------------------

    def _frames(self) -> None:
        clock = self.clock
        stop = self.stop_event
        lookahead = self.options.lookahead_s
        # The clock wakes ``lead`` before each frame's deadline; every pose is
        # computed and encoded then, and this thread sends them all on the
        # deadline, so however many avatars there are, their frames leave
        # together and on time, and no sink's thread wakes for them. With a
        # lead of a whole period (the default) the next frame is computed
        # right after the last is sent: one wake-up a frame. The clock's
        # stats count when frames went out, not when the thread woke.
        lead = min(self.options.frame_lead_s, clock.period)
        self._frame_priority = realtime_priority(self.options.frame_priority)
        if self.options.frame_priority and not self._frame_priority:
            log.info("frame thread: ordinary scheduling (the system grants no realtime priority)")
        self._t_start = clock.start()
        next_status = self.now() + self.options.status_interval_s
        leaving: list[Leaving] | None = None      # the stop's ease, once asked (stop_ease.py)
        held = True                               # the ready poses, until the kernels are loaded
        while True:
            woke_for = clock.wait(stop=self._halt.is_set, record=False)
            if woke_for is None:
                return
            deadline = woke_for + lead
            render = deadline - lookahead
            if held and self._kernels_loaded.is_set():
                held = False
                # the show's frame statistics count from here: the held frames
                # waited on the kernels' loading (the GIL), not on the show
                clock.stats = ClockStats()
            if stop.is_set() and leaving is None:
                if self._finished.is_set() or held:
                    return          # played out, or not begun: the avatars are at rest already
                leaving = [Leaving(deadline, render) for _ in self.stations]
            outgoing: list[tuple[UdpSink, list[bytes] | None]] = []
            with frame_work():
                if held:
                    # without the face layer (compiled maths); the VMC rows are
                    # worked out already (warm_up.hold_ready_poses)
                    for station, pose in zip(self.stations, self._ready_poses, strict=True):
                        held_frame = Frame(pose, deadline - self._t_start, render, None)
                        outgoing += self._hand_over(station, held_frame, deadline)
                elif leaving is None:
                    for station in self.stations:
                        outgoing += self._frame(station, render, deadline)
                else:
                    for i, station in enumerate(self.stations):
                        performer = station.performer
                        ready = performer.ready_rows()
                        rows, leaving[i] = leaving[i].step(
                            deadline, clock.period, performer.rows_at(leaving[i].render_s), ready,
                            performer.motion.wrist_speed_max * clock.period)
                        pose = performer.limbs_at(leaving[i].render_s, rows,
                                                  performer.pose_of(rows))
                        face = faded(performer.face_at(leaving[i].render_s),
                                     ease_weight(deadline - leaving[i].start_s))
                        outgoing += self._send(station, pose, leaving[i].render_s, deadline, face)
            late = clock.sleep_until(deadline)
            clock.stats.record(late, clock.period)
            if late > clock.period:
                # A stall (the machine, a server starting) outlived the frame: its
                # pose is of a moment a frame or more gone, and sent now it would
                # be followed at once by one that jumped ahead. It is dropped, as
                # the clock drops deadlines it missed; the next is computed now.
                clock.stats.skipped += 1
                continue
            for sink, datagrams in outgoing:
                sink.deliver(datagrams, deadline)
            if leaving is not None:
                if all(way.done(deadline, s.performer.ready_rows())
                       for way, s in zip(leaving, self.stations, strict=True)):
                    return
                continue
            now = self.now()
            if now >= next_status:
                next_status = now + self.options.status_interval_s
                snap = self.snapshot()
                self._status(status_line(snap, self._last_status))
                self._last_status = snap
            if self._finished.is_set() and all(render > s.performer.render_end_s
                                               for s in self.stations):
                stop.set()          # the file has played out and the avatars are at rest
                return

    def _frame(self, station: Station, render: float,
               deadline: float) -> list[tuple[UdpSink, list[bytes] | None]]:
        """One performer's frame: handed to its sinks, and the UDP sinks'
        datagrams returned, for this thread to send on the deadline."""
        return self._send(station, station.performer.pose_at(render), render, deadline)

    def _send(self, station: Station, pose: Pose, render: float, deadline: float,
              face: Face | None = None) -> list[tuple[UdpSink, list[bytes] | None]]:
        """``pose`` and the face (the performer's at ``render`` unless given) to
        the station's sinks."""
        if face is None:
            face = station.performer.face_at(render)
        return self._hand_over(station, Frame(pose, deadline - self._t_start, render, face),
                               deadline)

    def _hand_over(self, station: Station, frame: Frame,
                   deadline: float) -> list[tuple[UdpSink, list[bytes] | None]]:
        """``frame`` submitted to the station's sinks, the UDP sinks' datagrams returned."""
        outgoing = []
        for sink in station.sinks:      # /VMC/Ext/T (frame.t): seconds since the stream started
            if isinstance(sink, UdpSink):
                outgoing.append((sink, sink.prepare(frame)))
            else:
                sink.submit(frame, deadline)
        return outgoing

    def _post_events(self, station: Station) -> None:
        """Hand the musical events of newly planned segments to the sinks as
        cues, each timed for when the avatar shows it: its render time plus the
        look-ahead on the wall clock (each sink's thread sends it then)."""
        lag = self.options.lookahead_s
        for event in station.performer.take_events():
            if event.kind == "beat":
                station.beats += 1
            cue = _cue(event, station.beats)
            for sink in station.sinks:
                sink.post(cue, event.t + lag)

    # --- what the outside reads ------------------------------------------------------

    def attach(self, sink: Sink, performer: int = 0) -> None:
        """Give one more sink (the window's feed) a performer's frames and cues,
        from the next frame on; closing the daemon closes it too."""
        station = self.stations[performer]
        station.sinks = (*station.sinks, sink)

    def snapshot(self) -> DaemonSnapshot:
        """The run as it is now, in immutable records; any thread may call it."""
        clock = self.clock.stats
        source = self.source
        control = self.control
        stats = self.stats
        return DaemonSnapshot(
            time_s=time.perf_counter(),
            started_s=stats.started,
            fps_target=self.options.fps,
            lookahead_s=self.options.lookahead_s,
            clock=ClockSnapshot(clock.frames, clock.late, clock.skipped, clock.worst_error_s,
                                clock.recent(), self._frame_priority),
            messages=stats.messages,
            input_callback_failures=self.queue.failures,
            input_queue_max=stats.queue_max,
            changes=stats.changes,
            refused_changes=stats.refused,
            config_reloads=stats.reloads,
            thread_failures=stats.thread_failures,
            source=(SourceSnapshot(source.info.kind, source.info.name,
                                   getattr(source, "losses", 0), getattr(source, "reconnects", 0))
                    if source is not None else None),
            thru=self.thru.stats() if self.thru is not None else None,
            control=(ControlSnapshot(control.accepted, dict(control.warnings.counts))
                     if control is not None else None),
            performers=tuple(_performer_snapshot(s) for s in self.stations),
            config=self.config,
            last_message=self.last_message,
        )


def _performer_snapshot(station: Station) -> PerformerSnapshot:
    p = station.performer
    spec = p.spec
    return PerformerSnapshot(
        name=spec.name,
        melody_channel=spec.melody + 1 if spec.melody is not None else None,
        rhythm_channel=spec.rhythm + 1 if spec.rhythm is not None else "clock",
        rig=p.rig,
        notes=p.notes_seen,
        segments=p.segments_planned,
        tracker=dataclasses.replace(p.tracker.stats),
        segmenter=dataclasses.replace(p.segmenter.stats),
        tempo_bpm=p.tracker.tempo_bpm,
        tempo_source=p.tracker.tempo_source,
        tempo_confidence=(p.tracker.tempo_estimate.confidence
                          if p.tracker.tempo_estimate is not None else None),
        tempo_history=tuple(p.tracker.tempo_history),
        plan=p.plan,
        sinks=tuple(sink.stats() for sink in station.sinks),
        followed=p.followed,
        handovers=p.handover.handovers,
        handover_gap_m=p.handover.widest_m,
    )
