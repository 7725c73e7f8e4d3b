"""A show's kernels loaded before its clock needs them (docs/DESIGN.md §7).

A kernel's first call in a process loads its machine code from numba's cache,
or compiles it on the first run after an install (live/jit.py): tens of
seconds for a show's kernels, which the frame thread would pay in skipped
frames and the worker in late segments. The daemon's loader thread makes
those first calls on a stand-in: ``rehearse`` plays a short phrase to a copy
of each performer, through the performer's own public path (feed, advance,
finish, the frame's pose and face), so what the show then calls is loaded.
Meanwhile the frame thread holds each avatar in its ready pose, worked out
with its VMC rows as plain Python before the threads start
(``hold_ready_poses``): nothing is compiled or loaded before the first frame.
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import mido
import numpy as np

from live.body.rig import Pose, Rig, forward_kinematics
from live.jit import plain_python
from live.motion.face import NEUTRAL
from live.output.blend import FaceLayout, face_messages
from live.output.sinks import VmcSink
from live.output.vmc import VmcEncoder
from live.runtime.performer import Performer

# The stand-in's phrase, (onset beat, MIDI pitch, length in beats), on the
# melody channel at a fixed tempo, with a hit on the rhythm channel each beat:
# leaps, steps and a held note, so the planner's fits all run.
REHEARSAL = ((0.0, 60, 1.0), (1.0, 64, 0.5), (1.5, 67, 0.5), (2.0, 72, 2.0),
             (4.0, 71, 0.25), (4.25, 69, 0.25), (4.5, 67, 0.5), (5.0, 60, 3.0))
REHEARSAL_BPM = 120.0
REHEARSAL_FRAME_S = 0.25     # the stand-in's frames, over its whole plan
RHYTHM_PITCH = 36


def hold_ready_poses(stations: Iterable[Any]) -> tuple[Pose, ...]:
    """Each station's ready pose (``performer.rest_pose()``), worked out as
    plain Python, its VMC rows too (``VmcEncoder.hold``): the frame thread
    then sends it with no kernel call. Only before the show's threads start
    (``plain_python``)."""
    poses = []
    with plain_python():
        for station in stations:
            pose = station.performer.rest_pose()
            for sink in station.sinks:
                if isinstance(sink, VmcSink):
                    sink.encoder.hold(pose)
            poses.append(pose)
    return tuple(poses)


def load_encoders(rig: Rig, pose: Pose) -> None:
    """The kernels a VMC frame of ``pose`` is encoded by, face and all,
    called on throwaway encoders."""
    VmcEncoder(rig).encode(pose, 0.0)
    face_messages(FaceLayout.for_rig(rig), NEUTRAL, pose.rotations)


def _phrase(melody: int, rhythm: int | None) -> list[tuple[float, mido.Message]]:
    beat_s = 60.0 / REHEARSAL_BPM
    messages = []
    for onset, pitch, length in REHEARSAL:
        messages.append((onset * beat_s, mido.Message("note_on", channel=melody, note=pitch,
                                                       velocity=90)))
        messages.append(((onset + length) * beat_s, mido.Message("note_off", channel=melody,
                                                                  note=pitch)))
    if rhythm is not None:
        end = max(onset + length for onset, _, length in REHEARSAL)
        for beat in range(int(end)):
            messages.append((beat * beat_s, mido.Message("note_on", channel=rhythm,
                                                          note=RHYTHM_PITCH, velocity=100)))
            messages.append(((beat + 0.25) * beat_s, mido.Message("note_off", channel=rhythm,
                                                                   note=RHYTHM_PITCH)))
    return sorted(messages, key=lambda item: item[0])


def rehearse(performer: Performer, config: Mapping[str, Any]) -> None:
    """Play ``REHEARSAL`` to a stand-in of ``performer`` (its class, spec,
    rig and ``config``) and take its frames: every kernel of a show loads.
    ``performer`` itself is not touched."""
    spec = performer.spec
    stand_in = type(performer)(spec, performer.rig, config, performer.lookahead_s, REHEARSAL_BPM)
    melody = spec.melody if spec.melody is not None else 0
    messages = _phrase(melody, spec.rhythm)
    for t, message in messages:
        stand_in.feed(t, message)
        stand_in.advance(t)
    end = messages[-1][0]
    stand_in.finish(end)
    last = stand_in.render_end_s if np.isfinite(stand_in.render_end_s) else end
    pose = stand_in.rest_pose()
    for render in np.arange(0.0, last + REHEARSAL_FRAME_S, REHEARSAL_FRAME_S):
        pose = stand_in.pose_at(float(render))
        stand_in.face_at(float(render))
    stand_in.limbs_at(0.0, stand_in.ready_rows(), stand_in.pose_of(stand_in.ready_rows()))
    forward_kinematics(performer.rig, pose)     # the window's skin (live/body/skin.py)
    load_encoders(performer.rig, pose)
