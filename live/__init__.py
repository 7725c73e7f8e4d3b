"""live-motion: expressive upper-body motion of a humanoid from MIDI, live.

Pipeline by stage package (docs/DESIGN.md says why, docs/CONTRACTS.md what each hands the next):

- ``live.midi.smf``          tolerant Standard MIDI File reader -> timed messages
- ``live.midi.notes``        ``Note`` records from timestamped messages (files and live alike)
- ``live.midi.song``         a MIDI file -> ``Song`` (channels picked, notes, tempo)
- ``live.segmentation.objective``    the segment objective f1-f4 and feasibility
- ``live.segmentation.dp``      production DP segmentation; ``live.segmentation.reference`` the paper's reference
- ``live.segmentation.online``       the incremental segmenter with a look-ahead
- ``live.motion.planner``         keyframes, Bezier trajectories, speed profiles -> ``MotionPlan``
  (with ``keyframes``, ``trajectory``, ``speed_profiles``, ``gestures``, ``reach``, ``timeline``)
- ``live.body.rig``, ``live.body.ik``   LOA1 rigs, forward and inverse kinematics -> ``Pose``
- ``live.render.bvh``, ``live.render.offline``   offline render to BVH
- ``live.runtime.performer``    one avatar's live pipeline on injected time
- ``live.runtime.daemon``       threads and clocks: sources, worker, frame clock, sinks
- ``live.output.vmc``, ``live.output.osc_plain``, ``live.output.sinks``, ``live.midi.ports``, ``live.midi.sources``   I/O edges
- ``live.view``         the pyglet avatar view; ``live.render.video`` video export
"""
from __future__ import annotations

__version__ = "0.1.0"
