"""Follow live MIDI and drive an avatar: VMC to Unity/Unreal/VSeeFace, plain OSC
to VJ tools, MIDI thru to a synth, and a window when a display is there.

With no FILE and no port the bundled demo plays. Ctrl-C or SIGTERM stops it
cleanly; a file that has played out ends the run by itself (unless --loop).
"""
from __future__ import annotations

import argparse
import logging
import signal
import sys
import time
from pathlib import Path

from live.body.rig import DEFAULT_RIG
from live.body.rigs import load_rig
from live.commands import checks
from live.commands.checks import (
    Bounded,
    Endpoint,
    InputFile,
    MidiFile,
    Name,
    OutputFile,
    RigArg,
    Setting,
    folder_problem,
    refuse_output,
)
from live.commands.outputs import save_or_print
from live.config.loader import load_config
from live.config.sections import LiveSection, OscSection, ThruSection, VmcSection, WebSection
from live.midi.file_player import MAX_SPEED, MIN_SPEED
from live.midi.smf import read_midi
from live.midi.song import resolve_path
from live.motion.params import MotionParams
from live.runtime.band import PerformerSetup, parse_endpoint
from live.runtime.daemon import Daemon, RunOptions
from live.runtime.reactive import LIVE_LOOKAHEAD_S
from live.runtime.run_stats import write_stats


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", nargs="?", type=MidiFile(), metavar="FILE",
                        help="a MIDI file to play through the pipeline, or 'demo' (the default)")
    src = parser.add_mutually_exclusive_group()
    src.add_argument("--port", type=Name("live.input"), metavar="NAME", help="follow an input port (any unique part of its name)")
    src.add_argument("--virtual", type=Name("live.virtual_input"), metavar="NAME", nargs="?",
                     const="in",
                     help="open a virtual input live-motion:NAME for a DAW to connect to")
    parser.add_argument("--api", choices=("auto", "jack", "alsa"))
    parser.add_argument("--fps", type=Setting("live.fps"), help="frames per second (default: live.fps)")
    parser.add_argument("--lookahead", type=Setting("live.lookahead_s"), metavar="SECONDS",
                        help="planning look-ahead: the avatar runs this far behind (default: live.lookahead_s)")
    parser.add_argument("--follow", type=Setting("live.follow"), metavar="auto|score|live",
                        help="score: whole segments, offline-equal; live: each note as it begins, "
                             f"for a live player (look-ahead {LIVE_LOOKAHEAD_S:g} s unless given); "
                             "default: live.follow")
    parser.add_argument("--bpm", type=Setting("midi.tempo_bpm"), help="fix the tempo (else MIDI clock, the file, or midi.tempo_bpm)")
    parser.add_argument("--tempo", type=Setting("midi.tempo_bpm", ("auto", "clock")), default="auto",
                        metavar="auto|clock|BPM",
                        help="auto: on a port, the player's own tempo from the onsets until MIDI clock "
                             "gives one; clock: MIDI clock, else midi.tempo_bpm; BPM: fixed, as --bpm "
                             "(a file always plays at its own tempo)")
    parser.add_argument("--melody", type=Setting("midi.melody_channel"), default="auto",
                        metavar="CH|auto")
    parser.add_argument("--rhythm", type=Setting("midi.rhythm_channel", ("clock",)), default="auto",
                        metavar="CH|auto|clock")
    parser.add_argument("--rig", type=RigArg(), default=DEFAULT_RIG, metavar="NAME|PATH")
    parser.add_argument("--preset", type=Name("motion.preset"), metavar="NAME")
    parser.add_argument("--vmc", type=Endpoint(), metavar="HOST:PORT",
                        help="VMC receiver (default: vmc.host:vmc.port, 127.0.0.1:39539)")
    parser.add_argument("--no-vmc", action="store_true", help="send no VMC")
    parser.add_argument("--vmc-unbundled", action="store_true",
                        help="send VMC as plain messages, for receivers that reject bundles")
    parser.add_argument("--osc", type=Endpoint(), metavar="HOST:PORT",
                        help="send the plain OSC scheme (joints and musical events) here")
    parser.add_argument("--web", type=Endpoint(bare_port=True), metavar="[HOST:]PORT",
                        help="serve the avatar page (three-vrm, transparent for OBS) on "
                             "http://HOST:PORT/ (127.0.0.1 unless a host is given; default: web.*)")
    parser.add_argument("--midi-out", type=Name("thru.port"), metavar="NAME",
                        help="MIDI thru: forward the input to this port, delayed by the look-ahead")
    parser.add_argument("--control", type=Endpoint(), metavar="HOST:PORT",
                        help="OSC control listener (default: live.control, 127.0.0.1:9000)")
    parser.add_argument("--no-control", action="store_true", help="no OSC control listener")
    parser.add_argument("--config", type=InputFile("config file", text=True), metavar="PATH", help="a config file over the defaults (reloaded on change)")
    parser.add_argument("--loop", action="store_true", help="play FILE over and over")
    parser.add_argument("--speed", type=Bounded(MIN_SPEED, MAX_SPEED), default=1.0, help="play FILE faster or slower")
    parser.add_argument("--headless", action="store_true", help="no window, even with a display")
    parser.add_argument("--stats-json", type=OutputFile(), metavar="FILE", help="write the run's figures here at exit")
    parser.add_argument("-v", "--verbose", action="store_true", help="log every change")


def options_from(args: argparse.Namespace, config: dict) -> RunOptions:
    live = LiveSection.from_config(config)
    vmc = VmcSection.from_config(config)
    osc = OscSection.from_config(config)
    thru = ThruSection.from_config(config)
    web = WebSection.from_config(config)
    port = args.port or (live.input or None if not (args.file or args.virtual) else None)
    virtual = args.virtual or (live.virtual_input or None if not (args.file or args.port) else None)
    if port and virtual:
        virtual = None
    vmc_to = None if args.no_vmc else args.vmc or ((vmc.host, vmc.port) if vmc.enabled else None)
    osc_to = args.osc or ((osc.host, osc.port) if osc.enabled else None)
    if args.no_control or not live.control_enabled:
        control = None
    else:
        control = args.control or parse_endpoint(live.control, "live.control")
    midi_out = args.midi_out or (thru.port if thru.enabled else None)
    web_at = args.web or ((web.host, web.port) if web.enabled else None)
    if args.lookahead is not None:
        lookahead = args.lookahead
    else:
        lookahead = LIVE_LOOKAHEAD_S if args.follow == "live" else live.lookahead_s
    fps = args.fps if args.fps is not None else live.fps
    return RunOptions(
        source=args.file, port=port, virtual=virtual,
        api=args.api or live.api, fps=fps, lookahead_s=lookahead,
        bpm=args.bpm if args.bpm is not None or isinstance(args.tempo, str) else args.tempo,
        tempo=args.tempo if isinstance(args.tempo, str) else "fixed", loop=args.loop, speed=args.speed, config_path=args.config,
        midi_out=midi_out, control=control, web=web_at, web_max_clients=web.max_clients,
        status_interval_s=live.status_interval_s,
        frame_lead_s=live.frame_lead_s,
        frame_priority=live.frame_priority,
        setup=PerformerSetup(melody=args.melody, rhythm=args.rhythm, rig=args.rig,
                             preset=args.preset, vmc=vmc_to, osc=osc_to,
                             vmc_bundled=not args.vmc_unbundled and vmc.bundle),
    )


def run(args: argparse.Namespace) -> int:
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="live-motion: %(message)s", stream=sys.stderr)
    config = load_config(args.config)
    if args.follow is not None:
        config["live"]["follow"] = args.follow
    options = options_from(args, config)
    # what the daemon would refuse once started, refused before anything opens
    MotionParams.from_config(config, args.preset)
    load_rig(args.rig)
    if args.file:
        read_midi(resolve_path(args.file))
    if options.web is not None:
        from live.web import require
        require()           # the [web] extra, or one line saying so
    if not args.headless:
        folder = config["view"]["screenshot_dir"]
        refuse_output("view.screenshot_dir", folder, folder_problem(Path(folder)))
    checks.start_work()
    windowed = not args.headless and window_possible()
    daemon = Daemon(options, config)
    # before the start: a signal while the ports and listeners open (seconds on a
    # loaded machine) stops the show as cleanly as one during it
    signalled = Signalled()
    previous = {sig: signal.signal(sig, signalled) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        daemon.start()
    except BaseException:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        raise
    try:
        describe(daemon)
        if not (windowed and show_window(daemon, config, signalled)):
            while not (signalled.act_on(daemon) or daemon.wait(0.1)):
                pass
    finally:
        daemon.close()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if args.stats_json:
        save_or_print("--stats-json", args.stats_json, write_stats, daemon.stats.summary)
    return 1 if daemon.stats.thread_failures else 0


class Signalled:
    """The signal handler of a show: it only notes when the first signal came.
    A handler runs between two steps of the main thread, which may then hold
    the very lock ``Event.set`` takes (inside ``Event.wait``): stopping the
    daemon from the handler deadlocked. The main thread stops it instead."""

    def __init__(self) -> None:
        self.at_s: float | None = None

    def __call__(self, signum: int, frame: object) -> None:
        if self.at_s is None:
            self.at_s = time.perf_counter()

    def act_on(self, daemon: Daemon) -> bool:
        """Stop ``daemon`` if a signal came; whether one did."""
        if self.at_s is None:
            return False
        daemon.stop(asked_s=self.at_s)
        return True


def window_possible() -> bool:
    """Whether a window can open here; if not, say why in one line."""
    from live.view import view_available  # before anything imports pyglet.window
    ok, why = view_available()
    if not ok:
        print(f"live-motion: {why.split(': run with')[0]}: running headless", file=sys.stderr)
    return ok


def show_window(daemon: Daemon, config: dict, signalled: Signalled) -> bool:
    """Run the avatar window on this (the main) thread until it closes or the
    daemon stops; False if it could not open (the run goes on headless)."""
    from live.view import ViewUnavailable, open_view
    from live.view.feed import ViewFeed
    feed = ViewFeed(daemon)
    try:
        view = open_view(feed.state,
                         control=lambda name, value: daemon.requests.put(("param", name, value)),
                         preset=lambda name: daemon.requests.put(("preset", name)),
                         config=config)
    except ViewUnavailable as err:
        print(f"live-motion: {err}: running headless", file=sys.stderr)
        return False
    import pyglet

    def watch(_dt: float) -> None:
        signalled.act_on(daemon)
        if daemon.stop_event.is_set():
            view.request_close()

    pyglet.clock.schedule_interval(watch, 0.1)
    try:
        view.run()
    finally:
        pyglet.clock.unschedule(watch)
        daemon.stop()     # closing the window ends the run
    return True


def describe(daemon: Daemon) -> None:
    o = daemon.options
    assert daemon.source is not None   # open() made it
    source = daemon.source.info
    lines = [f"live-motion: following {source.kind} {source.name!r}, look-ahead {o.lookahead_s:g} s,"
             f" {o.fps:g} fps"]
    for station in daemon.stations:
        spec = station.performer.spec
        rhythm = "clock" if spec.rhythm is None else spec.rhythm + 1
        outs = []
        if spec.vmc:
            outs.append(f"VMC {spec.vmc[0]}:{spec.vmc[1]}")
        if spec.osc:
            outs.append(f"OSC {spec.osc[0]}:{spec.osc[1]}")
        if daemon.web is not None:
            outs.append("web page")
        melody = "auto" if spec.melody is None else spec.melody + 1
        lines.append(f"live-motion: {spec.name}: melody ch {melody}, rhythm {rhythm},"
                     f" rig {station.performer.rig.name} -> {', '.join(outs) or 'no network output'}")
    if daemon.control is not None:
        lines.append(f"live-motion: control on {daemon.control.host}:{daemon.control.port}")
    if daemon.web is not None:
        lines.append(f"live-motion: web page on {daemon.web.url} (an OBS Browser Source of that URL)")
    if daemon.thru is not None and daemon.thru_port is not None:
        lines.append(f"live-motion: MIDI thru to {daemon.thru_port.name!r}")
    print("\n".join(lines), file=sys.stderr, flush=True)
