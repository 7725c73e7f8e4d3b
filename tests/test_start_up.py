"""The daemon's start-up (live/runtime/warm_up.py, docs/DESIGN.md §7): each
avatar holds its ready pose, worked out as plain Python, while the loader
thread makes the kernels' first calls; a stop then is prompt and starts
nothing; once loaded the show is the one it always was."""
from __future__ import annotations

import threading

import numpy as np
import pytest
from numba.core.dispatcher import Dispatcher

import live.runtime.daemon as daemon_module
from live.body.rigs import load_rig
from live.config.loader import load_config
from live.jit import plain_python
from live.motion import sampling
from live.output.vmc import VmcEncoder
from live.runtime.band import PerformerSetup, build_performers
from live.runtime.daemon import Daemon, RunOptions, Station
from live.runtime.warm_up import hold_ready_poses
from tests.support.daemon_proc import STOP_S
from tests.support.oscwire import UdpRecorder, decode, vmc_frames

RIGS = ("adult", "child", "tall")


def _performer(rig: str, lookahead_s: float = 4.0):
    config = load_config(None)
    return build_performers(config, PerformerSetup(rig=rig), None, lookahead_s, None)[0]


@pytest.mark.parametrize("rig", RIGS)
def test_the_plain_ready_pose_is_the_compiled_one(rig):
    performer = _performer(rig)
    plain = hold_ready_poses([Station(performer)])[0]
    compiled = performer.rest_pose()
    assert np.allclose(plain.rotations, compiled.rotations, rtol=0, atol=1e-12)
    assert np.allclose(plain.root_position, compiled.root_position, rtol=0, atol=1e-12)


def _arrays(value):
    if isinstance(value, np.ndarray):
        return [value]
    if isinstance(value, tuple | list):
        return [a for v in value for a in _arrays(v)]
    return [np.asarray(value)]


@pytest.mark.parametrize("lookahead_s", [4.0, 1.0], ids=["score", "live follow"])
@pytest.mark.parametrize("rig", RIGS)
def test_a_performer_built_as_plain_python_is_the_compiled_one(rig, lookahead_s):
    """The daemon builds its performers as plain Python (before its first
    frame): what they hold is what compiled code builds, bit for bit."""
    with plain_python():
        plain = _performer(rig, lookahead_s)
    compiled = _performer(rig, lookahead_s)
    assert type(plain) is type(compiled)
    for a, b in zip(_arrays(plain.plan.kernel_args()), _arrays(compiled.plan.kernel_args()),
                    strict=True):
        assert a.shape == b.shape and np.array_equal(a, b, equal_nan=True)
    assert np.array_equal(plain.ready_rows(), compiled.ready_rows())


def test_plain_python_runs_the_python_and_puts_the_kernels_back():
    kernel = sampling.plan_rows_many
    with plain_python():
        assert sampling.plan_rows_many is kernel.py_func
    assert sampling.plan_rows_many is kernel and isinstance(kernel, Dispatcher)


def _held_daemon(monkeypatch, vmc_port: int, loading: threading.Event) -> Daemon:
    """A daemon on the demo whose loading waits for ``loading``."""
    real = daemon_module.rehearse

    def slow_rehearse(performer, config):
        loading.wait(30.0)
        real(performer, config)

    monkeypatch.setattr(daemon_module, "rehearse", slow_rehearse)
    options = RunOptions(source="demo", control=None,
                         setup=PerformerSetup(vmc=("127.0.0.1", vmc_port)))
    return Daemon(options, status=lambda line: None).start()


def _bones(messages: list) -> dict[str, np.ndarray]:
    return {args[0]: np.array(args[1:8], dtype=float) for address, _, args in messages
            if address == "/VMC/Ext/Bone/Pos"}


@pytest.mark.realtime
def test_while_the_kernels_load_the_avatar_holds_its_ready_pose_and_a_stop_starts_nothing(
        monkeypatch):
    loading = threading.Event()
    with UdpRecorder() as vmc:
        daemon = _held_daemon(monkeypatch, vmc.port, loading)
        try:
            assert daemon.wait(1.0) is False
            assert len(vmc_frames(vmc.datagrams)) > 10    # the frames stream from the start
            assert daemon.stats.messages == 0             # the file waits for the kernels
            daemon.stop()
        finally:
            daemon.close()
        loading.set()                  # the loader goes on; nothing may start after the close
        threading.Event().wait(0.5)
        frames = vmc_frames(vmc.datagrams)
    assert daemon.stats.summary["stop_s"] < STOP_S
    assert daemon.stats.messages == 0 and not daemon.source.done.is_set()
    assert not any(thread.name == "worker" for thread in daemon._threads)
    assert daemon.stats.thread_failures == 0
    # every frame, the rest sent at the close too, is the compiled ready pose (to float32)
    ready = VmcEncoder(load_rig("adult")).encode(_performer("adult").rest_pose(), 0.0)
    expected = _bones([m for datagram in ready for m in decode(datagram)])
    assert len(expected) > 10
    for _, messages in frames:
        got = _bones(messages)
        assert expected.keys() <= got.keys()       # and the face layer's eyes and breath
        assert max(np.abs(got[k] - expected[k]).max() for k in expected) < 1e-6


@pytest.mark.realtime
def test_once_loaded_the_show_runs(monkeypatch):
    loading = threading.Event()
    with UdpRecorder() as vmc:
        daemon = _held_daemon(monkeypatch, vmc.port, loading)
        try:
            threading.Event().wait(0.5)
            assert daemon.stats.messages == 0
            loading.set()
            pause = threading.Event()
            for _ in range(300):
                if daemon.stats.segments:
                    break
                pause.wait(0.1)
            assert daemon.stats.messages > 0 and daemon.stats.segments > 0
        finally:
            daemon.close()
    assert daemon.stats.thread_failures == 0
