"""Every config section, stated once: a frozen record per section whose fields
carry the default, the checker (bounds) and the one-line comment.

From these come ``SCHEMA`` (what ``live.config.loader.check_value`` checks),
the live-control and window bounds that read it, the defaults of
``MotionParams`` and ``Theme``, and the typed sections of ``config.yaml``,
written by ``python -m live.config.writer --write`` (tests/test_config.py
fails when the committed file differs). The named-entry sections (presets,
performers, cc_map) are hand-written in ``config.yaml`` and checked by their
owners.

    SectionClass.from_config(config)    the typed section of a loaded config
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import Field, dataclass, field, fields
from typing import Any, ClassVar, Self

from live.config.schema import (
    Bool,
    Channel,
    Choice,
    Float,
    FloatList,
    Int,
    OptionalFloat,
    Text,
)

NO_PRESET = "none"   # motion.preset naming no preset: the motion section as it is
AUTO_PRESET = "auto"  # motion.preset whose style follows the music (live/motion/style.py) ...
AUTO_ANCHORS = ("classical", "country", "jazz")  # ... blending these presets, by what it hears


def setting(default: Any, check: Any, doc: str) -> Any:
    """A section field: its default, its checker and its one-line comment."""
    return field(default=default, metadata={"check": check, "doc": doc})


class Section:
    """What every section record has: its name in config.yaml, and a reader."""

    __slots__ = ()
    name: ClassVar[str]

    @classmethod
    def from_config(cls, config: Mapping[str, Any] | None) -> Self:
        """This section of a loaded (checked) config; a key or section the
        mapping lacks takes the default stated here."""
        body = (config or {}).get(cls.name) or {}
        names = {f.name for f in section_fields(cls)}
        return cls(**{k: v for k, v in body.items() if k in names})


@dataclass(frozen=True, slots=True)
class MidiSection(Section):
    """Reading notes: channels, tempo, the windows of the note model."""

    name: ClassVar[str] = "midi"
    melody_channel: int | str = setting(
        "auto", Channel(), "1-16, or auto: the highest-pitched busy non-drum part")
    rhythm_channel: int | str = setting(
        "auto", Channel(), "1-16, or auto: channel 10 if it has notes, else the lowest-pitched busy part")
    tempo_bpm: float = setting(
        120.0, Float(20.0, 400.0), "tempo when neither the file nor MIDI clock gives one")
    chord_window_s: float = setting(
        0.02, Float(0.0, 0.2), "melody onsets this close together are one chord (skyline keeps the top)")
    beat_window_s: float = setting(
        0.04, Float(0.0, 0.2), "a rhythm onset within +- this of a melody onset makes it a beat")
    max_note_s: float = setting(
        10.0, Float(0.5, 120.0), "a note still sounding after this long is closed (stuck note)")
    metre_beats: str = setting(
        "auto", Choice(("auto", "always", "never")),
        "a melody note on a beat of the metre (a file's time signatures and tempo map, or MIDI "
        "clock live) is a beat too: auto where the rhythm part is silent or rarely meets the "
        "melody, always, or never")
    follow_gap_s: float = setting(
        4.0, Float(0.0, 600.0),
        "a file's melody silent longer than this while other parts play: the next most melodic "
        "part leads until it returns (0: never)")


@dataclass(frozen=True, slots=True)
class SegmentSection(Section):
    """The segmentation objective and its dynamic programme."""

    name: ClassVar[str] = "segment"
    weights: tuple[float, float, float, float] = setting(
        (1.0, 1.0, 1.0, 1.0), FloatList(4, 0.0, 100.0),
        "w1..w4: end on beat/rest, pitch range, beat density, duration")
    ideal_pitch_range: float = setting(12.0, Float(1.0, 48.0), "R*, semitones")
    ideal_duration: float = setting(16.0, Float(1.0, 64.0), "D*, sixteenths (a 4/4 bar)")
    min_notes: int = setting(
        2, Int(1, 64), "fewest notes in a segment (a one-note segment is always allowed)")
    max_notes: int = setting(24, Int(1, 64), "most notes in a segment")
    max_duration: float = setting(64.0, Float(1.0, 256.0), "longest segment, sixteenths")
    rho_ref: float | str = setting(
        "auto", OptionalFloat(0.0, 16.0),
        "reference beat density (beats per sixteenth); auto: the whole piece offline, "
        "a running estimate live")


@dataclass(frozen=True, slots=True)
class LiveSection(Section):
    """The live daemon's input, timing and control listener."""

    name: ClassVar[str] = "live"
    api: str = setting(
        "auto", Choice(("auto", "jack", "alsa")),
        "MIDI API: auto (JACK if a server is running, else ALSA), jack or alsa")
    input: str = setting(
        "", Text(200), "input port to follow, any unique part of its name; empty: the first port")
    virtual_input: str = setting(
        "", Text(60),
        "if set, open a virtual input live-motion:NAME for a DAW to connect to instead")
    lookahead_s: float = setting(
        4.0, Float(0.0, 60.0),
        "the avatar runs this far behind the music: the planning window "
        "(set your DAW's track delay to it)")
    follow: str = setting(
        "auto", Choice(("auto", "score", "live")),
        "score: plan whole segments, the look-ahead behind (equal to the offline render); "
        "live: play each note as it begins (docs/DESIGN.md 3.4); auto: live below a 4 s look-ahead")
    follow_speed_max: float = setting(
        0.5, Float(0.1, 5.0),
        "live follow: the hand's mean speed into a note announced late (m/s); "
        "a faster leap is played smaller")
    fps: float = setting(60.0, Float(1.0, 240.0), "frames per second sent to the sinks")
    frame_lead_s: float = setting(
        0.05, Float(0.0, 0.05),
        "poses are computed this long ahead and sent on the frame's deadline (at most a frame: "
        "then each right after the last is sent, one wake-up a frame)")
    frame_priority: int = setting(
        1, Int(0, 98),
        "the frame thread's realtime (SCHED_FIFO) priority where the system grants it (root, "
        "or an rtprio limit as JACK setups give); 1, the lowest, stays below every audio "
        "thread (JACK's clients run at 5); 0: ordinary scheduling")
    control: str = setting(
        "127.0.0.1:9000", Text(100),
        "OSC control listener (/live/param/NAME value, /live/preset NAME); "
        "127.0.0.1 keeps it private")
    control_enabled: bool = setting(True, Bool(), "listen for OSC control at all")
    status_interval_s: float = setting(
        5.0, Float(0.5, 3600.0), "a one-line status on stderr this often")


@dataclass(frozen=True, slots=True)
class VmcSection(Section):
    """The VMC stream to an avatar application."""

    name: ClassVar[str] = "vmc"
    enabled: bool = setting(
        True, Bool(),
        "stream VMC (protocol.vmc.info) to a Marionette: Unity/EVMC4U, VSeeFace, Warudo, VMCLiveLink")
    host: str = setting("127.0.0.1", Text(253), "the receiver's address")
    port: int = setting(39539, Int(1, 65535), "the receiver's port (39539 is the VMC default)")
    bundle: bool = setting(
        True, Bool(),
        "pack each frame into OSC bundles; false: plain messages, for receivers that reject bundles")
    bundle_limit: int = setting(
        1200, Int(256, 65000), "bytes per bundle datagram; a frame is split over several")
    status_interval_s: float = setting(
        1.0, Float(0.1, 60.0), "send /VMC/Ext/OK and /VMC/Ext/T this often (and in the first frame)")
    blendshapes: str = setting(
        "vrm0", Choice(("vrm0", "vrm1", "off")),
        "the face over /VMC/Ext/Blend/Val: VRM 0.x preset names (Blink, Joy, Sorrow...; what the "
        "protocol asks), VRM 1.0 names (blink, happy, sad...), or off (eye bones still sent)")
    look_blendshapes: bool = setting(
        False, Bool(), "also send the gaze as LookUp/LookDown/LookLeft/LookRight (avatars whose "
        "eyes are blendshapes, not bones)")


@dataclass(frozen=True, slots=True)
class OscSection(Section):
    """The plain OSC stream for VJ tools."""

    name: ClassVar[str] = "osc"
    enabled: bool = setting(
        False, Bool(), "stream the plain OSC scheme for VJ tools (TouchDesigner, Resolume, Max)")
    host: str = setting("127.0.0.1", Text(253), "the receiver's address")
    port: int = setting(
        7000, Int(1, 65535),
        "the receiver's port (Resolume listens on 7000; 9000 is our control listener)")
    prefix: str = setting("/live", Text(100), "every address starts with this")
    rotation: str = setting(
        "both", Choice(("quat", "euler", "both")),
        "per joint: quat (/live/joint/NAME qx qy qz qw), euler (/live/euler/NAME x y z degrees) "
        "or both")
    bundle: bool = setting(
        False, Bool(),
        "pack a frame into OSC bundles (false: plain messages, which every tool accepts)")
    bundle_limit: int = setting(
        1200, Int(256, 65000), "bytes per bundle datagram when bundled")


@dataclass(frozen=True, slots=True)
class ThruSection(Section):
    """MIDI thru: the input forwarded to a synth, delayed by the look-ahead."""

    name: ClassVar[str] = "thru"
    enabled: bool = setting(
        False, Bool(), "forward the MIDI input to an output port, delayed by the look-ahead")
    port: str = setting(
        "thru", Text(200),
        "output port, any unique part of its name; unmatched: a virtual output live-motion:NAME")
    offset_s: float = setting(
        0.0, Float(-0.5, 0.5), "added to the look-ahead delay (negative when the synth itself is slow)")
    min_gap_s: float = setting(
        0.0002, Float(0.0, 0.01), "spacing between forwarded messages (JACK drops back-to-back bursts)")


@dataclass(frozen=True, slots=True)
class WebSection(Section):
    """The page the daemon serves: the avatar in a browser or an OBS Browser Source."""

    name: ClassVar[str] = "web"
    enabled: bool = setting(
        False, Bool(), "serve the avatar page (three-vrm) and its frames over a WebSocket (--web)")
    host: str = setting(
        "127.0.0.1", Text(253), "the address to listen on; 127.0.0.1 keeps it private, 0.0.0.0 opens it")
    port: int = setting(8765, Int(1, 65535), "the page is http://HOST:PORT/")
    max_clients: int = setting(
        8, Int(1, 64), "pages connected at once; more are refused until one leaves")


@dataclass(frozen=True, slots=True)
class MotionSection(Section):
    """Keyframes, trajectories, speed and the other body parts. Lengths are in
    arm lengths (shoulder to wrist), so every rig size gets the same motion."""

    name: ClassVar[str] = "motion"
    # geometry of the right hand's working plane
    reach_factor: float = setting(
        0.92, Float(0.5, 1.0),
        "reach sphere radius around the shoulder, as a share of the arm's length")
    plane_depth: float = setting(
        0.6, Float(0.2, 0.8),
        "the right hand's working plane lies this far in front of the shoulder (arm lengths)")
    forward_curve: float = setting(
        1.0, Float(0.0, 3.0),
        "inward of the shoulder the plane curves forward by this x (inward distance)^2 / arm: "
        "the hand passes in front of the chest")
    mid_height: float = setting(
        -0.15, Float(-0.6, 0.3),
        "where a segment's median pitch sits, relative to the shoulder's height (arm lengths)")
    inward: float = setting(
        0.0, Float(-0.3, 0.4),
        "centre of the sweep, moved from the shoulder toward the body's midline (arm lengths)")
    sweep: float = setting(
        0.7, Float(0.1, 1.0),
        "x_scale: share of the reachable width at mid height that one segment sweeps")
    y_scale: float = setting(
        0.03, Float(0.0, 0.2),
        "height per semitone (arm lengths); rescaled down per segment to stay in reach")
    rest_dip: float = setting(
        0.03, Float(0.0, 0.3),
        "a rest's keyframe sits this much below the height before it (arm lengths)")
    grace_s: float = setting(
        0.06, Float(0.0, 0.25),
        "a note the next one follows sooner than this (seconds; not a beat) is a grace note or "
        "run: its keyframe is folded toward its main note's, pitch order kept (0: none)")
    # trajectory shape at beats and rests
    l1: float = setting(
        0.25, Float(0.0, 1.0),
        "L1: length of the smooth approach into a beat or rest (arm lengths), capped by v_max")
    l2: float = setting(
        0.15, Float(0.0, 1.0), "L2: height of the drop from above into a beat (arm lengths)")
    bounce: float = setting(
        0.4, Float(0.0, 1.0),
        "rebound after a beat or rest: 0 none, 1 the full mirror image of the approach")
    v_max: float = setting(
        4.0, Float(0.1, 20.0),
        "hand speed limit that caps L1 <= v_max * T / 3 (arm lengths per second)")
    # speed profiles
    stop_fraction: float = setting(
        0.1, Float(0.02, 0.5), "share of a piece into a beat in which the hand brakes to a stop")
    accel: float = setting(
        0.6, Float(0.0, 1.0),
        "starting speed into a beat, as a share of the piece's mean speed (then it accelerates)")
    beat_hold_s: float = setting(
        0.034, Float(0.0, 0.2),
        "the hand rests this long at a beat before it sets off (at most half the next note): "
        "two frames of live.fps 60, so a viewer at that rate sees the stop")
    ictus_brake_s: float = setting(
        0.12, Float(0.0, 0.2),
        "the fall into a beat and its stop (the ictus) may accelerate harder than wrist_accel_max")
    wrist_speed_max: float = setting(
        3.0, Float(0.5, 20.0),
        "wrist speed limit (m/s): a segment that would move faster is played smaller")
    wrist_accel_max: float = setting(
        50.0, Float(5.0, 1000.0),
        "wrist acceleration limit (m/s^2) outside the ictus: likewise")
    wrist_follow: float = setting(
        1.0, Float(0.0, 3.0),
        "living wrists: the hand bends toward where its motion of wrist_lag_s ago would carry it "
        "(0: rigid); follow-through after an ictus, relaxed in legato")
    wrist_lag_s: float = setting(
        0.1, Float(0.02, 0.4), "the lag of that follow-through (seconds)")
    # the neutral ready pose
    ease_s: float = setting(
        0.6, Float(0.05, 5.0), "time to ease into or out of the neutral ready pose")
    neutral_gap_s: float = setting(
        2.5, Float(0.1, 60.0),
        "a silence between segments longer than this returns the body to the ready pose")
    idle: float = setting(
        1.0, Float(0.0, 3.0),
        "with nothing to play: a quiet breath (wrists ~8 mm) and weight shift (torso 1.2 deg), "
        "this many times that size, eased in and out (0: stand still)")
    # the face and the breath (live/motion/face.py)
    blinks: float = setting(
        1.0, Float(0.0, 1.0),
        "blinks: the share of a person's blinks made (about 13 a minute, fewer when intense, one "
        "at each phrase's end; 0: none)")
    gaze: float = setting(
        1.0, Float(0.0, 2.0),
        "the eyes' saccades around the camera and glance at the leading hand at phrase starts, "
        "this many times their size (0: eyes still on the camera)")
    expressions: float = setting(
        1.0, Float(0.0, 2.0),
        "expressions from the music (Joy/Fun loud and bright, Sorrow soft and minor), this many "
        "times their low default (0: a neutral face)")
    breath: float = setting(
        1.0, Float(0.0, 3.0),
        "a continuous breath in the chest and shoulders, 12-20 a minute (slower, deeper when calm), "
        "this many times its size (0: none)")
    # left hand
    long_note: float = setting(
        4.0, Float(1.0, 64.0), "a note longer than this (sixteenths) extends the left hand outward")
    staccato_ratio: float = setting(
        0.5, Float(0.0, 1.0),
        "a note sounding under this share of its inter-onset interval is staccato")
    left_extend: float = setting(
        0.35, Float(0.0, 0.6), "how far the left hand reaches outward on a long note (arm lengths)")
    left_lift: float = setting(
        0.15, Float(-0.3, 0.5), "how far it rises as it extends (arm lengths)")
    staccato_drop: float = setting(
        0.12, Float(0.0, 0.3),
        "depth of the left hand's rapid drop on a staccato note (arm lengths)")
    left_ease_s: float = setting(
        0.25, Float(0.02, 2.0), "time for the left hand to extend or to return")
    variation: float = setting(
        0.4, Float(0.0, 1.0),
        "seeded variation of each segment's width, heights, V's, bounce and place (0: a "
        "repeated passage repeats exactly; 1: about +-12% width, +-30% V's)")
    variation_seed: int = setting(0, Int(0, 1_000_000), "the seed of that variation")
    left_join_level: float = setting(
        0.75, Float(0.0, 1.01),
        "from this loudness level (0 pp .. 1 ff) on the left hand joins the right, mirroring "
        "its beats (above 1: never)")
    left_rest_level: float = setting(
        0.2, Float(0.0, 1.0),
        "under this loudness level (pianissimo) the left hand rests, long and staccato notes too")
    left_mark_level: float = setting(
        0.3, Float(0.0, 1.01),
        "from this level on the left hand marks each phrase's last beat; below it, in soft "
        "passages, it rests (but for long and staccato notes)")
    left_mark: float = setting(
        0.14, Float(0.0, 0.4), "how high the left hand lifts before a phrase's last beat (arm lengths)")
    # head and torso
    nod_deg: float = setting(
        6.0, Float(0.0, 30.0), "head nod on a beat at full intensity (degrees)")
    sway_deg: float = setting(
        3.0, Float(0.0, 15.0), "torso sway to each side on beats at full intensity (degrees)")
    nod_s: float = setting(
        0.3, Float(0.05, 2.0), "time for the head to come up after a nod, and to go down into one")
    swing: float = setting(
        0.0, Float(0.0, 0.8),
        "swing feel: the head is back up from a nod at this share of the way to the next beat "
        "(the swung off-beat), then waits (0: it rises until it falls into the next nod)")
    min_reversal_s: float = setting(
        0.3, Float(0.05, 5.0),
        "least time between two direction changes of the head, or of the torso")
    # expression (live/motion/expression.py)
    dynamics: float = setting(
        1.0, Float(0.0, 1.5),
        "how much loudness shapes the gesture: soft small and close, loud broad, high and "
        "further out, with larger V's, nods and sways (0: every segment the same size)")
    dynamics_neutral: float = setting(
        0.6, Float(0.0, 1.0),
        "the loudness level (0 pp, velocity 30 .. 1 ff, velocity 112) at which the sizes above "
        "apply unchanged")
    dynamics_follow: float = setting(
        0.6, Float(0.05, 1.0),
        "share of a segment's own loudness in its size; the rest carries over from the "
        "segments before, so sizes change smoothly")
    # hands and legs, after the IK (live/motion/layers.py)
    hands: bool = setting(
        True, Bool(), "finger layer: hand shapes per style and loudness, firming at the ictus")
    hand_grip: float = setting(
        0.5, Float(0.0, 1.0),
        "the right hand's shape while conducting: 0 an open palm (legato), 1 fingers gathered "
        "as if holding a baton")
    hand_firm: float = setting(
        0.1, Float(0.0, 0.3),
        "how much the fingers close at the ictus (a share of their curl), released after it")
    legs: bool = setting(
        True, Bool(), "leg layer: the weight on one leg, shifting at phrase boundaries, feet planted")
    weight_shift_s: float = setting(
        24.0, Float(4.0, 300.0),
        "the weight moves to the other leg at the first phrase boundary after this many seconds")
    hip_shift: float = setting(
        0.02, Float(0.0, 0.05),
        "how far the hips move sideways over the loaded leg (m); the upper body moves with them")
    knee_dip: float = setting(
        0.004, Float(0.0, 0.03),
        "how far the hips sink on a full-strength beat, the knees flexing (m; 0: never)")
    # last, as MotionParams.as_json has always listed it
    preset: str = setting(
        NO_PRESET, Text(60),
        f"a named set of overrides from presets: below ({NO_PRESET}: the values here; "
        f"{AUTO_PRESET}: a blend of {', '.join(AUTO_ANCHORS)} that follows the music)")


@dataclass(frozen=True, slots=True)
class ViewSection(Section):
    """The window and the video export."""

    name: ClassVar[str] = "view"
    width: int = setting(1280, Int(160, 7680), "window width in pixels")
    height: int = setting(720, Int(120, 4320), "window height in pixels")
    fullscreen: bool = setting(False, Bool(), "open fullscreen, for a stage screen (F toggles it)")
    screen: int = setting(
        0, Int(0, 15),
        "the screen to go fullscreen on: 0 the primary, 1 the next (a projector) ...")
    fps: float = setting(
        60.0, Float(10.0, 240.0),
        "window draw rate; the view drops frames rather than ever slow the pipeline")
    vsync: bool = setting(
        True, Bool(), "wait for the display's refresh, so a projector shows no tearing")
    samples: int = setting(
        4, Int(0, 16),
        "multisample antialiasing (0 off); software renderers such as llvmpipe draw without it")
    show_hud: bool = setting(True, Bool(), "start with the HUD shown (H toggles it)")
    screenshot_dir: str = setting(".", Text(500), "where S saves live-motion-YYYYmmdd-HHMMSS.png")
    trail_s: float = setting(
        1.5, Float(0.1, 30.0), "the right hand's trail shows this many seconds of its past")
    trail_width_px: float = setting(
        8.0, Float(0.5, 50.0),
        "trail width in pixels on a 720-pixel-high view (scales with the window)")
    path_width_px: float = setting(5.0, Float(0.5, 50.0), "width of the planned path likewise")
    beat_flash_s: float = setting(
        0.3, Float(0.05, 5.0), "a beat flash (floor glow and ring) fades out over this many seconds")
    colour_background: tuple[float, float, float] = setting(
        (0.07, 0.08, 0.11), FloatList(3, 0.0, 1.0), "RGB in 0-1, behind everything")
    colour_body: tuple[float, float, float] = setting(
        (0.62, 0.66, 0.74), FloatList(3, 0.0, 1.0), "RGB of the torso")
    colour_right: tuple[float, float, float] = setting(
        (0.95, 0.55, 0.15), FloatList(3, 0.0, 1.0), "RGB of the right arm, which conducts the melody")
    colour_left: tuple[float, float, float] = setting(
        (0.20, 0.65, 0.85), FloatList(3, 0.0, 1.0), "RGB of the left arm")
    colour_trail: tuple[float, float, float] = setting(
        (1.00, 0.88, 0.50), FloatList(3, 0.0, 1.0), "RGB of the right hand's trail")
    colour_path: tuple[float, float, float] = setting(
        (0.45, 0.95, 0.65), FloatList(3, 0.0, 1.0), "RGB of its planned path (the look-ahead)")
    video_width: int = setting(
        1280, Int(16, 7680),
        "--video / --frames width unless --video-size says otherwise (even: yuv420p)")
    video_height: int = setting(720, Int(16, 4320), "--video / --frames height likewise (even)")
    video_samples: int = setting(4, Int(0, 16), "antialiasing of exported frames (0 off)")
    video_crf: int = setting(
        20, Int(0, 51), "x264 quality of --video: lower is better and bigger (18-28 is sensible)")
    video_hud: bool = setting(
        False, Bool(), "draw the HUD (tempo, segment, time) into exported frames")


# In config.yaml's order.
SECTIONS: tuple[type[Section], ...] = (
    MidiSection, SegmentSection, LiveSection, VmcSection, OscSection, ThruSection,
    WebSection, MotionSection, ViewSection,
)


def section_fields(cls: type[Section]) -> tuple[Field[Any], ...]:
    return fields(cls)  # type: ignore[arg-type]  # every Section is a dataclass; the base can't say so


def schema_table() -> dict[str, Any]:
    """``section.key`` -> checker, for every key of every section."""
    return {f"{cls.name}.{f.name}": f.metadata["check"]
            for cls in SECTIONS for f in section_fields(cls)}


SCHEMA: dict[str, Any] = schema_table()


def defaults() -> dict[str, dict[str, Any]]:
    """Every section's defaults, as ``load_config`` returns them."""
    return {cls.name: {f.name: f.default for f in section_fields(cls)} for cls in SECTIONS}


# --- config.yaml ----------------------------------------------------------------
