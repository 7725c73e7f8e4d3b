"""Segments -> a motion plan: parameters and presets, keyframes, the right hand's
Bezier chains, speed profiles, reach, the other body parts, and timelines."""
from __future__ import annotations

from typing import TYPE_CHECKING

from live import lazy_exports

if TYPE_CHECKING:
    from live.motion.expression import NO_LEVEL, Expression, shaped, varied
    from live.motion.face import (
        EYE_PITCH,
        EYE_REST_PER_HEAD,
        EYE_YAW_MAX,
        NEUTRAL,
        Face,
        FaceTrack,
        eye_point,
        face_at,
        face_many,
        faded,
        track_of,
    )
    from live.motion.keyframes import Kind
    from live.motion.layers import with_limbs
    from live.motion.motion_plan import MotionPlan, MotionState, SegmentPlan
    from live.motion.params import AutoParams, MotionParams, anchors_of, following, preset_names
    from live.motion.planner import part_start, plan_segment, plan_song
    from live.motion.reach import body_frame, left_extended
    from live.motion.reactive import (
        MIN_APPROACH_S,
        FollowState,
        beat_grid,
        eased_place,
        expected_length,
        key_time,
        level_speed,
        play_note,
        rest,
        to_ready,
    )
    from live.motion.speed_profiles import End, Start, profile
    from live.motion.style import StyleState, styled
    from live.motion.timeline import Pieces, make_pieces

__all__ = ["anchors_of", "AutoParams", "beat_grid", "body_frame", "eased_place", "End",
           "expected_length", "Expression", "EYE_PITCH", "eye_point", "EYE_REST_PER_HEAD",
           "EYE_YAW_MAX", "Face", "face_at", "face_many", "FaceTrack", "faded", "following",
           "FollowState", "key_time", "Kind", "left_extended", "level_speed", "make_pieces",
           "MIN_APPROACH_S", "MotionParams", "MotionPlan", "MotionState", "NEUTRAL", "NO_LEVEL",
           "part_start", "Pieces", "plan_segment", "plan_song", "play_note", "preset_names",
           "profile", "rest", "SegmentPlan", "shaped", "Start", "styled", "StyleState", "to_ready",
           "track_of", "varied", "with_limbs"]

__getattr__ = lazy_exports(__name__, __file__, __all__)
