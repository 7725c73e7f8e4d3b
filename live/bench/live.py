"""Live benchmark: the real daemon over real JACK and UDP against a floor.

For each frame rate and number of avatars, a private JACK dummy server, the
daemon as a subprocess (``live-motion run --virtual``; several avatars through
a ``performers:`` config, each with its own VMC port), a real MIDI file
replayed into its virtual input in real time, and every VMC datagram received
here, stamped on arrival by the kernel. Then the floor (live.bench.floor): a
bare loop in its own process that wakes on the same FrameClock deadlines and
sends the same number of pre-encoded VMC frames of a fixed pose to the same
kind of receiver.

Figures: scheduling error of frames (the process's own wake - deadline, and
independently each frame's arrival after the ideal grid), the jitter of frame
intervals at the receiver, the CPU share of one core (utime + stime from
/proc over the measured window, divided by its wall time), and the added
latency of a note: its /live/note event's arrival (plain OSC) minus its send
time minus the look-ahead. Goals: scheduling error p99 <= 2 ms; one avatar at
60 fps within 10% of a core; notes within one frame of the look-ahead.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from live.bench import timing
from live.bench.harness import BenchError, JackDummy, UdpCapture, cpu_seconds, log_tail, spawn, stop
from live.bench.stats import summary, table, write_json
from live.commands import checks
from live.commands.checks import Bounded, MidiFile, Numbers, OutputFolder, Setting
from live.midi.apis import list_ports
from live.midi.file_player import play, schedule
from live.midi.output_port import open_output
from live.midi.smf import read_midi
from live.midi.song import pick_channels, resolve_path
from live.runtime.performer import PLAN_MARGIN_S

GOAL_P99_MS = 2.0
GOAL_CPU_ONE_60 = 0.10
WARM_S = 1.0          # after the avatar starts moving, before the window opens
LEAD_S = 0.2          # before the first message of the file
MAX_ATTEMPTS = 2      # of a daemon case, when the daemon dropped its input
RIGS = ("adult", "child", "tall", "adult")
MAX_AVATARS = 16      # per daemon: past that, one core is the bound, not the scheduling
# The OSC sink is there only for the /live/note probe: quaternions, bundled,
# so its frames cost as little as they can; the figures include its cost.
OSC_CONFIG = {"rotation": "quat", "bundle": True}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seconds", type=Bounded(1.0, 3600.0), default=20.0,
                        help="measured window per case (default: %(default)s)")
    parser.add_argument("--file", type=MidiFile(), default="demo",
                        help="MIDI file to replay (default: demo)")
    parser.add_argument("--fps", type=Numbers(Setting("live.fps")), default=[60.0, 120.0],
                        metavar="LIST",
                        help="frame rates (default: 60,120)")
    parser.add_argument("--avatars", type=Numbers(Bounded(1, MAX_AVATARS, integer=True)),
                        default=[1, 4], metavar="LIST",
                        help="avatars per daemon (default: 1,4)")
    parser.add_argument("--lookahead", type=Setting("live.lookahead_s"), default=1.0,
                        metavar="SECONDS",
                        help="the daemon's look-ahead (default: %(default)s)")
    parser.add_argument("--web-clients", type=Numbers(Bounded(0, 64, integer=True)), default=[1, 4],
                        metavar="LIST",
                        help="pages for the web sink's cost per client (live/bench/web.py; "
                             "0 alone skips it; default: 1,4)")
    parser.add_argument("--logs", type=OutputFolder(), metavar="DIR", help="keep the children's logs and stats here")


class _Context:
    """What every case shares: the file's schedule and channels, a scratch
    directory, the JACK server and the environment children get."""

    def __init__(self, args: argparse.Namespace, data, tmp: Path, jack: JackDummy) -> None:
        self.args = args
        self.tmp = tmp
        self.jack = jack
        self.env = {**os.environ, "JACK_DEFAULT_SERVER": jack.name, "PYTHONUNBUFFERED": "1"}
        self.pick = pick_channels(data)
        needed = LEAD_S + args.lookahead + WARM_S + args.seconds + 1.0
        self.events = _looped(schedule(data), needed)
        self.kernel_stamps = True      # every capture had the kernel's arrival stamps


def _looped(events: tuple, needed_s: float) -> list:
    """The schedule repeated until it lasts ``needed_s`` (a short file loops)."""
    if not events:
        raise BenchError("the MIDI file has no messages to replay")
    out, offset, span = [], 0.0, events[-1][0] + 0.5
    while offset < needed_s:
        out += [(t + offset, m) for t, m in events]
        offset += span
    return out


def _sleep_until(t: float) -> None:
    while (left := t - time.perf_counter()) > 0:
        time.sleep(min(left, 0.1))


def _wait_for_port(fragment: str, proc, log: Path, timeout: float = 30.0) -> str:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise BenchError(f"the daemon exited ({proc.returncode}): {log_tail(log)}")
        hits = [n for n in list_ports("jack")[1] if fragment in n]
        if hits:
            return hits[0]
        time.sleep(0.1)
    raise BenchError(f"the daemon's virtual port {fragment!r} never appeared: {log_tail(log)}")


def _daemon_argv(ctx: _Context, tag: str, fps: float, n: int, vmc: list[int], osc: int,
                 stats: Path) -> list[str]:
    melody = ctx.pick.melody + 1
    rhythm = "clock" if ctx.pick.rhythm is None else ctx.pick.rhythm + 1
    config: dict = {"osc": dict(OSC_CONFIG)}
    argv = [sys.executable, "-m", "live", "run", "--headless", "--virtual", tag, "--api", "jack",
            "--no-control", "--stats-json", str(stats), "--fps", f"{fps:g}",
            "--lookahead", f"{ctx.args.lookahead:g}"]
    if n == 1:
        argv += ["--melody", str(melody), "--rhythm", str(rhythm), "--vmc", f"127.0.0.1:{vmc[0]}",
                 "--osc", f"127.0.0.1:{osc}"]
    else:
        config["performers"] = [
            {"name": f"avatar{i + 1}", "melody_channel": melody, "rhythm_channel": rhythm,
             "rig": RIGS[i % len(RIGS)], "vmc": f"127.0.0.1:{port}",
             **({"osc": f"127.0.0.1:{osc}"} if i == 0 else {})}      # the note probe: one avatar
            for i, port in enumerate(vmc)]
    path = ctx.tmp / f"{tag}.yaml"
    path.write_text(yaml.safe_dump(config), encoding="utf-8")
    return argv + ["--config", str(path)]


def _window_cpu(pids: dict[str, tuple[int, bool]], start: float,
                seconds: float) -> tuple[dict[str, float], float, float]:
    """CPU share of one core of each process ``name: (pid, with children)``
    over ``[start, start + seconds]``; and the window's ends."""
    def sample() -> dict[str, float]:
        return {name: cpu_seconds(pid, children) for name, (pid, children) in pids.items()}
    _sleep_until(start)
    c0, w0 = sample(), time.perf_counter()
    _sleep_until(start + seconds)
    c1, w1 = sample(), time.perf_counter()
    return {name: (c1[name] - c0[name]) / (w1 - w0) for name in pids}, w0, w1


def _frame_figures(cap: UdpCapture, socks: range, fps: float, w0: float, w1: float) -> dict:
    """Receiver-side figures over the window, pooled over the avatars."""
    streams = []
    for i in socks:
        times = timing.vmc_frame_times((t, d) for t, s, d in cap.datagrams if s == i)
        streams.append(times[(times >= w0) & (times <= w1)])
    origin, late = timing.grid_lateness(streams, fps)
    jitter = np.concatenate([timing.interval_jitter(s, fps) for s in streams])
    lateness_ms = np.concatenate(late) * 1e3
    expected = (w1 - w0) * fps * len(streams)
    return {
        "frames_received": int(sum(s.size for s in streams)),
        "frames_expected": round(expected),
        "grid_lateness_ms": summary(lateness_ms),
        "grid_late_frames": int((lateness_ms > 500.0 / fps).sum()),
        "interval_std_ms": float(np.std(jitter) * 1e3) if jitter.size else float("nan"),
        "interval_abs_dev_ms": summary(np.abs(jitter) * 1e3),
        "grid_origin": origin,
    }


def daemon_case(ctx: _Context, fps: float, n: int) -> dict:
    tag = f"bench{int(fps)}x{n}"
    stats_path, log = ctx.tmp / f"{tag}-stats.json", ctx.tmp / f"{tag}.log"
    lookahead = ctx.args.lookahead
    with UdpCapture(n + 1) as cap:
        argv = _daemon_argv(ctx, tag, fps, n, cap.ports[:n], cap.ports[n], stats_path)
        proc = spawn(argv, ctx.env, log)
        xruns0 = ctx.jack.xruns()
        sent: list[tuple[float, object]] = []
        try:
            port = _wait_for_port(tag, proc, log)
            time.sleep(0.3)
            with open_output(port, api="jack", virtual=False) as out:
                def send(message) -> None:
                    sent.append((time.perf_counter(), message))
                    out.send(message)
                halt = threading.Event()
                player = threading.Thread(target=play, args=(ctx.events, send),
                                          kwargs={"stop": halt, "lead_s": LEAD_S}, daemon=True)
                t_play = time.perf_counter() + LEAD_S
                jackd = ctx.jack.proc
                assert jackd is not None  # started before the first case, stopped after the last
                player.start()
                try:
                    cpu, w0, w1 = _window_cpu(
                        {"daemon": (proc.pid, True), "daemon_threads": (proc.pid, False),
                         "bench": (os.getpid(), False), "jackd": (jackd.pid, False)},
                        t_play + lookahead + WARM_S, ctx.args.seconds)
                finally:
                    halt.set()
                    player.join(5.0)
            time.sleep(0.1)         # the last frames of the window reach us
        finally:
            code = stop(proc)
    if code != 0 or not stats_path.exists():
        raise BenchError(f"the daemon failed (exit {code}): {log_tail(log)}")
    own = json.loads(stats_path.read_text())
    doc = {"cpu_share": cpu["daemon"], "bench_cpu_share": cpu["bench"],
           # the helpers it ran and reaped (jack_lsp, for the port watch)
           "children_cpu_share": cpu["daemon"] - cpu["daemon_threads"],
           "jackd_cpu_share": cpu["jackd"], "window_s": w1 - w0, "frames": own["frames"],
           "late_frames": own["late_frames"], "skipped_frames": own["skipped_frames"],
           "scheduling_error_ms": own["scheduling_error_ms"],
           "worst_scheduling_error_ms": own["worst_scheduling_error_ms"],
           "frame_thread_priority": own["frame_thread_priority"],
           "vmc_dropped": sum((p["vmc"] or {}).get("dropped", 0) for p in own["performers"]),
           "messages": own["messages"], "segments": own["segments"],
           "thread_failures": own["thread_failures"], "jack_xruns": ctx.jack.xruns() - xruns0,
           "input_losses": (own.get("source") or {}).get("losses", 0),
           "receiver_thread_delay_ms": summary(np.asarray(cap.user_minus_kernel_s) * 1e3)}
    doc.update(_frame_figures(cap, range(n), fps, w0, w1))
    ctx.kernel_stamps &= cap.kernel_stamps
    osc = [(t, d) for t, s, d in cap.datagrams if s == n]
    doc["latency"] = timing.latency_figures(sent, osc, ctx.pick.melody, ctx.args.lookahead, fps,
                                            doc.pop("grid_origin"), PLAN_MARGIN_S)
    _keep(ctx, stats_path, log)
    return doc


def floor_case(ctx: _Context, fps: float, n: int) -> dict:
    tag = f"floor{int(fps)}x{n}"
    stats_path, log = ctx.tmp / f"{tag}-stats.json", ctx.tmp / f"{tag}.log"
    with UdpCapture(n) as cap:
        argv = [sys.executable, "-m", "live.bench.floor", "--fps", f"{fps:g}",
                "--stats-json", str(stats_path)]
        for port in cap.ports:
            argv += ["--to", f"127.0.0.1:{port}"]
        proc = spawn(argv, ctx.env, log)
        try:
            deadline = time.monotonic() + 30.0
            while not cap.datagrams:
                if proc.poll() is not None or time.monotonic() > deadline:
                    raise BenchError(f"the floor loop did not start: {log_tail(log)}")
                time.sleep(0.05)
            cpu, w0, w1 = _window_cpu({"floor": (proc.pid, True), "bench": (os.getpid(), False)},
                                      time.perf_counter() + WARM_S, ctx.args.seconds)
            time.sleep(0.1)
        finally:
            code = stop(proc)
    if code != 0 or not stats_path.exists():
        raise BenchError(f"the floor loop failed (exit {code}): {log_tail(log)}")
    own = json.loads(stats_path.read_text())
    doc = {"cpu_share": cpu["floor"], "bench_cpu_share": cpu["bench"], "window_s": w1 - w0,
           **{k: own[k] for k in ("frames", "late_frames", "skipped_frames", "scheduling_error_ms",
                                  "worst_scheduling_error_ms", "frame_thread_priority",
                                  "send_failures")}}
    doc.update(_frame_figures(cap, range(n), fps, w0, w1))
    ctx.kernel_stamps &= cap.kernel_stamps
    _keep(ctx, stats_path, log)
    return doc


def _keep(ctx: _Context, *paths: Path) -> None:
    if ctx.args.logs:
        target = Path(ctx.args.logs)
        try:
            target.mkdir(parents=True, exist_ok=True)
            for p in paths:
                if p.exists():
                    (target / p.name).write_bytes(p.read_bytes())
        except OSError as err:     # the logs are a by-product: the benchmark goes on
            print(f"live-motion: warning: --logs {target}: cannot write "
                  f"({err.strerror or err})", file=sys.stderr)


def _rows(cases: list[dict]) -> list[list]:
    rows = []
    for case in cases:
        for who in ("daemon", "floor"):
            d = case[who]
            rows.append([f"{case['fps']:g}", case["avatars"], who, d["frames_received"],
                         d["scheduling_error_ms"]["median_ms"], d["scheduling_error_ms"]["p99_ms"],
                         d["grid_lateness_ms"]["median"], d["grid_lateness_ms"]["p99"],
                         d["interval_std_ms"], d["interval_abs_dev_ms"]["p99"],
                         d["cpu_share"] * 100, d["late_frames"]])
    return rows


def _goals(cases: list[dict]) -> dict:
    own = max(c["daemon"]["scheduling_error_ms"]["p99_ms"] for c in cases)
    grid = max(c["daemon"]["grid_lateness_ms"]["p99"] for c in cases)
    one60 = [c["daemon"]["cpu_share"] for c in cases if c["fps"] == 60 and c["avatars"] == 1]
    latency = [c["daemon"]["latency"]["within_one_frame"] for c in cases]
    return {"scheduling_p99_ms": GOAL_P99_MS, "worst_own_p99_ms": own, "worst_grid_p99_ms": grid,
            "scheduling_met": max(own, grid) <= GOAL_P99_MS,
            "cpu_one_avatar_60fps": GOAL_CPU_ONE_60,
            "cpu_one_avatar_60fps_share": one60[0] if one60 else None,
            "cpu_met": one60[0] <= GOAL_CPU_ONE_60 if one60 else None,
            "latency_within_one_frame_met": all(latency)}


def _verdict(ok: bool | None) -> str:
    return "not run" if ok is None else "met" if ok else "MISSED"


def run(args: argparse.Namespace) -> int:
    fpss, avatars = args.fps, args.avatars
    data = read_midi(resolve_path(args.file))       # a bad file fails before anything starts
    checks.start_work()
    main = threading.current_thread() is threading.main_thread()
    # SIGTERM unwinds like Ctrl-C, so every child is stopped and JACK shut down
    previous = signal.signal(signal.SIGTERM, _interrupt) if main else None
    try:
        return _run(args, data, fpss, avatars)
    finally:
        if main:
            signal.signal(signal.SIGTERM, previous)


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _web_table(args: argparse.Namespace, fpss: list[float]) -> list[dict] | None:
    """The web sink's cost per page (live/bench/web.py), or None without pages or the extra."""
    clients = [int(c) for c in args.web_clients if c > 0]
    if not clients:
        return None
    from live.bench.web import web_cost
    from live.web import WebUnavailable
    try:
        runs = [web_cost(fps, clients, min(args.seconds, 10.0)) for fps in fpss]
    except WebUnavailable as err:
        print(f"\nweb sink: not measured ({err})")
        return None
    print("\nthe web sink's cost per page (a WebServer in one process, pages as readers in another):")
    print(table(["fps", "pages", "CPU %", "per page %", "per page us/frame", "submit us"],
                [[f"{r['fps']:g}", c["clients"], c["cpu_share"] * 100, c["per_client_share"] * 100,
                  c["per_client_us_per_frame"], c["submit_us"]] for r in runs for c in r["cases"]]))
    print("(CPU % of one core, of the server's process; with no page it is "
          + ", ".join(f"{r['cpu_share_no_client']:.1%}" for r in runs)
          + f"; a frame of the adult rig is {runs[0]['bytes_per_frame']} bytes)")
    return runs


def _run(args: argparse.Namespace, data, fpss: list[float], avatars: list[int]) -> int:
    load0 = os.getloadavg()
    saved = os.environ.get("JACK_DEFAULT_SERVER")
    cases = []
    with tempfile.TemporaryDirectory(prefix="lm-bench-live-") as tmp, JackDummy() as jack:
        os.environ["JACK_DEFAULT_SERVER"] = jack.name   # this process's own JACK client
        try:
            ctx = _Context(args, data, Path(tmp), jack)
            for fps in fpss:
                for n in avatars:
                    case: dict[str, Any] = {"fps": fps, "avatars": n, "load_before": os.getloadavg()[0]}
                    for attempt in range(1, MAX_ATTEMPTS + 1):
                        case["daemon"], case["daemon_attempts"] = daemon_case(ctx, fps, n), attempt
                        # a daemon that dropped its input lost our connection to it:
                        # its figures would be those of a daemon with no music
                        if not case["daemon"]["input_losses"]:
                            break
                        print(f"  warning: {fps:g} fps x {n}: the daemon dropped its input port "
                              f"{case['daemon']['input_losses']} time(s) (its port watch)"
                              + ("; running the case again" if attempt < MAX_ATTEMPTS else ""),
                              file=sys.stderr)
                    case["floor"] = floor_case(ctx, fps, n)
                    case["load_after"] = os.getloadavg()[0]
                    cases.append(case)
                    print(f"  {fps:g} fps x {n} done (load {case['load_after']:.2f})", file=sys.stderr)
        finally:
            if saved is None:
                os.environ.pop("JACK_DEFAULT_SERVER", None)
            else:
                os.environ["JACK_DEFAULT_SERVER"] = saved
    print(f"bench live: {args.file}, {args.seconds:g} s per case, look-ahead {args.lookahead:g} s, "
          f"{os.cpu_count()} CPUs, load {load0[0]:.2f} before, {os.getloadavg()[0]:.2f} after")
    print(table(["fps", "avatars", "run", "frames", "own med ms", "own p99 ms", "grid med ms",
                 "grid p99 ms", "ivl std ms", "ivl p99 ms", "CPU %", "late"], _rows(cases)))
    rows = []
    for c in cases:
        lat = c["daemon"]["latency"]
        held = lat["held_longer_than_lookahead"]
        rows.append([f"{c['fps']:g}", c["avatars"], lat["added_ms"]["n"], lat["min_ms"],
                     lat["added_ms"]["median"], lat["added_ms"]["p99"], lat["added_ms"]["max"],
                     lat["frame_ms"], "yes" if lat["within_one_frame"] else "NO",
                     lat["before_frame_ms"]["max"], lat["after_frame_ms"]["max"],
                     lat["midi_transport_at_least_ms"], held["notes"], held["added_ms"]["max"]])
    print("(CPU: utime + stime over the window / its wall time, one core = 100%; the daemon's\n"
          " includes the helpers it ran: " + ", ".join(
              f"{c['daemon']['children_cpu_share']:.1%} at {c['fps']:g}x{c['avatars']}" for c in cases)
          + ";\n jackd used " + ", ".join(f"{c['daemon']['jackd_cpu_share']:.1%}" for c in cases)
          + ";\n the frame threads' realtime priority (0: ordinary), daemon / floor: " + ", ".join(
              f"{c['daemon']['frame_thread_priority']} / {c['floor']['frame_thread_priority']}"
              for c in cases)
          + ";\n own: the process's wake - deadline, and late: its frames over half a period late,\n"
          " both over the whole run; grid: arrival after the ideal grid, over the window)")
    print("\nadded latency of a note (arrival - send - look-ahead):")
    print(table(["fps", "avatars", "notes", "min ms", "median ms", "p99 ms", "max ms", "frame ms",
                 "<= frame", "to frame max", "after max", "MIDI >= ms", "held > LA", "their max ms"],
                rows))
    print("(to frame: MIDI transport + wait for the frame; after: the output path; MIDI >=: the\n"
          " worst note's transport before the daemon stamped it, at least; held > LA: notes held\n"
          " longer than the look-ahead, handed over only when they end)")
    retried = [f"{c['fps']:g}x{c['avatars']}" for c in cases if c["daemon_attempts"] > 1]
    if retried:
        print(f"(run again after the daemon dropped its input port: {', '.join(retried)})")
    web = _web_table(args, fpss)
    goals = _goals(cases)
    share = goals["cpu_one_avatar_60fps_share"]
    print(f"\ngoals: scheduling p99 <= {GOAL_P99_MS:g} ms: worst {goals['worst_own_p99_ms']:.3f} ms own,"
          f" {goals['worst_grid_p99_ms']:.3f} ms at the receiver ({_verdict(goals['scheduling_met'])});"
          f" one avatar at 60 fps <= {GOAL_CPU_ONE_60:.0%} of a core: "
          f"{'-' if share is None else f'{share:.1%}'} ({_verdict(goals['cpu_met'])});"
          f" notes within one frame: {_verdict(goals['latency_within_one_frame_met'])}")
    write_json(args.out, {"benchmark": "live", "file": args.file, "seconds": args.seconds,
                          "lookahead_s": args.lookahead, "cpus": os.cpu_count(),
                          "load_before": load0[0], "load_after": os.getloadavg()[0],
                          "kernel_stamps": ctx.kernel_stamps, "osc_probe": OSC_CONFIG, "cases": cases,
                          "web": web, "goals": goals})
    print(f"wrote {args.out}", file=sys.stderr)
    return 0
