# live-motion configuration: every tunable with its default.
# Pass your own file with --config PATH; it only needs the keys you change.
# Bounds are checked at load time and on every live change. Every section but
# presets, cc_map and performers is written from live/config/sections.py, which
# states each key's default, bounds and comment: change them there, then run
# python -m live.config.sections --write

midi:
  melody_channel: auto      # 1-16, or auto: the highest-pitched busy non-drum part
  rhythm_channel: auto      # 1-16, or auto: channel 10 if it has notes, else the lowest-pitched busy part
  tempo_bpm: 120.0          # tempo when neither the file nor MIDI clock gives one
  chord_window_s: 0.02      # melody onsets this close together are one chord (skyline keeps the top)
  beat_window_s: 0.04       # a rhythm onset within +- this of a melody onset makes it a beat
  max_note_s: 10.0          # a note still sounding after this long is closed (stuck note)
  metre_beats: auto         # a melody note on a beat of the metre (a file's time signatures and tempo map, or MIDI clock live) is a beat too: auto where the rhythm part is silent or rarely meets the melody, always, or never
  follow_gap_s: 4.0         # a file's melody silent longer than this while other parts play: the next most melodic part leads until it returns (0: never)

segment:
  weights: [1.0, 1.0, 1.0, 1.0]  # w1..w4: end on beat/rest, pitch range, beat density, duration
  ideal_pitch_range: 12.0   # R*, semitones
  ideal_duration: 16.0      # D*, sixteenths (a 4/4 bar)
  min_notes: 2              # fewest notes in a segment (a one-note segment is always allowed)
  max_notes: 24             # most notes in a segment
  max_duration: 64.0        # longest segment, sixteenths
  rho_ref: auto             # reference beat density (beats per sixteenth); auto: the whole piece offline, a running estimate live

live:
  api: auto                 # MIDI API: auto (JACK if a server is running, else ALSA), jack or alsa
  input: ""                 # input port to follow, any unique part of its name; empty: the first port
  virtual_input: ""         # if set, open a virtual input live-motion:NAME for a DAW to connect to instead
  lookahead_s: 4.0          # the avatar runs this far behind the music: the planning window (set your DAW's track delay to it)
  follow: auto              # score: plan whole segments, the look-ahead behind (equal to the offline render); live: play each note as it begins (docs/DESIGN.md 3.4); auto: live below a 4 s look-ahead
  follow_speed_max: 0.5     # live follow: the hand's mean speed into a note announced late (m/s); a faster leap is played smaller
  fps: 60.0                 # frames per second sent to the sinks
  frame_lead_s: 0.05        # poses are computed this long ahead and sent on the frame's deadline (at most a frame: then each right after the last is sent, one wake-up a frame)
  frame_priority: 1         # the frame thread's realtime (SCHED_FIFO) priority where the system grants it (root, or an rtprio limit as JACK setups give); 1, the lowest, stays below every audio thread (JACK's clients run at 5); 0: ordinary scheduling
  control: 127.0.0.1:9000   # OSC control listener (/live/param/NAME value, /live/preset NAME); 127.0.0.1 keeps it private
  control_enabled: true     # listen for OSC control at all
  status_interval_s: 5.0    # a one-line status on stderr this often

vmc:
  enabled: true             # stream VMC (protocol.vmc.info) to a Marionette: Unity/EVMC4U, VSeeFace, Warudo, VMCLiveLink
  host: 127.0.0.1           # the receiver's address
  port: 39539               # the receiver's port (39539 is the VMC default)
  bundle: true              # pack each frame into OSC bundles; false: plain messages, for receivers that reject bundles
  bundle_limit: 1200        # bytes per bundle datagram; a frame is split over several
  status_interval_s: 1.0    # send /VMC/Ext/OK and /VMC/Ext/T this often (and in the first frame)
  blendshapes: vrm0         # the face over /VMC/Ext/Blend/Val: VRM 0.x preset names (Blink, Joy, Sorrow...; what the protocol asks), VRM 1.0 names (blink, happy, sad...), or off (eye bones still sent)
  look_blendshapes: false   # also send the gaze as LookUp/LookDown/LookLeft/LookRight (avatars whose eyes are blendshapes, not bones)

osc:
  enabled: false            # stream the plain OSC scheme for VJ tools (TouchDesigner, Resolume, Max)
  host: 127.0.0.1           # the receiver's address
  port: 7000                # the receiver's port (Resolume listens on 7000; 9000 is our control listener)
  prefix: /live             # every address starts with this
  rotation: both            # per joint: quat (/live/joint/NAME qx qy qz qw), euler (/live/euler/NAME x y z degrees) or both
  bundle: false             # pack a frame into OSC bundles (false: plain messages, which every tool accepts)
  bundle_limit: 1200        # bytes per bundle datagram when bundled

thru:
  enabled: false            # forward the MIDI input to an output port, delayed by the look-ahead
  port: thru                # output port, any unique part of its name; unmatched: a virtual output live-motion:NAME
  offset_s: 0.0             # added to the look-ahead delay (negative when the synth itself is slow)
  min_gap_s: 0.0002         # spacing between forwarded messages (JACK drops back-to-back bursts)

web:
  enabled: false            # serve the avatar page (three-vrm) and its frames over a WebSocket (--web)
  host: 127.0.0.1           # the address to listen on; 127.0.0.1 keeps it private, 0.0.0.0 opens it
  port: 8765                # the page is http://HOST:PORT/
  max_clients: 8            # pages connected at once; more are refused until one leaves

motion:
  reach_factor: 0.92        # reach sphere radius around the shoulder, as a share of the arm's length
  plane_depth: 0.6          # the right hand's working plane lies this far in front of the shoulder (arm lengths)
  forward_curve: 1.0        # inward of the shoulder the plane curves forward by this x (inward distance)^2 / arm: the hand passes in front of the chest
  mid_height: -0.15         # where a segment's median pitch sits, relative to the shoulder's height (arm lengths)
  inward: 0.0               # centre of the sweep, moved from the shoulder toward the body's midline (arm lengths)
  sweep: 0.7                # x_scale: share of the reachable width at mid height that one segment sweeps
  y_scale: 0.03             # height per semitone (arm lengths); rescaled down per segment to stay in reach
  rest_dip: 0.03            # a rest's keyframe sits this much below the height before it (arm lengths)
  grace_s: 0.06             # a note the next one follows sooner than this (seconds; not a beat) is a grace note or run: its keyframe is folded toward its main note's, pitch order kept (0: none)
  l1: 0.25                  # L1: length of the smooth approach into a beat or rest (arm lengths), capped by v_max
  l2: 0.15                  # L2: height of the drop from above into a beat (arm lengths)
  bounce: 0.4               # rebound after a beat or rest: 0 none, 1 the full mirror image of the approach
  v_max: 4.0                # hand speed limit that caps L1 <= v_max * T / 3 (arm lengths per second)
  stop_fraction: 0.1        # share of a piece into a beat in which the hand brakes to a stop
  accel: 0.6                # starting speed into a beat, as a share of the piece's mean speed (then it accelerates)
  beat_hold_s: 0.034        # the hand rests this long at a beat before it sets off (at most half the next note): two frames of live.fps 60, so a viewer at that rate sees the stop
  ictus_brake_s: 0.12       # the fall into a beat and its stop (the ictus) may accelerate harder than wrist_accel_max
  wrist_speed_max: 3.0      # wrist speed limit (m/s): a segment that would move faster is played smaller
  wrist_accel_max: 50.0     # wrist acceleration limit (m/s^2) outside the ictus: likewise
  wrist_follow: 1.0         # living wrists: the hand bends toward where its motion of wrist_lag_s ago would carry it (0: rigid); follow-through after an ictus, relaxed in legato
  wrist_lag_s: 0.1          # the lag of that follow-through (seconds)
  ease_s: 0.6               # time to ease into or out of the neutral ready pose
  neutral_gap_s: 2.5        # a silence between segments longer than this returns the body to the ready pose
  idle: 1.0                 # with nothing to play: a quiet breath (wrists ~8 mm) and weight shift (torso 1.2 deg), this many times that size, eased in and out (0: stand still)
  blinks: 1.0               # blinks: the share of a person's blinks made (about 13 a minute, fewer when intense, one at each phrase's end; 0: none)
  gaze: 1.0                 # the eyes' saccades around the camera and glance at the leading hand at phrase starts, this many times their size (0: eyes still on the camera)
  expressions: 1.0          # expressions from the music (Joy/Fun loud and bright, Sorrow soft and minor), this many times their low default (0: a neutral face)
  breath: 1.0               # a continuous breath in the chest and shoulders, 12-20 a minute (slower, deeper when calm), this many times its size (0: none)
  long_note: 4.0            # a note longer than this (sixteenths) extends the left hand outward
  staccato_ratio: 0.5       # a note sounding under this share of its inter-onset interval is staccato
  left_extend: 0.35         # how far the left hand reaches outward on a long note (arm lengths)
  left_lift: 0.15           # how far it rises as it extends (arm lengths)
  staccato_drop: 0.12       # depth of the left hand's rapid drop on a staccato note (arm lengths)
  left_ease_s: 0.25         # time for the left hand to extend or to return
  variation: 0.4            # seeded variation of each segment's width, heights, V's, bounce and place (0: a repeated passage repeats exactly; 1: about +-12% width, +-30% V's)
  variation_seed: 0         # the seed of that variation
  left_join_level: 0.75     # from this loudness level (0 pp .. 1 ff) on the left hand joins the right, mirroring its beats (above 1: never)
  left_rest_level: 0.2      # under this loudness level (pianissimo) the left hand rests, long and staccato notes too
  left_mark_level: 0.3      # from this level on the left hand marks each phrase's last beat; below it, in soft passages, it rests (but for long and staccato notes)
  left_mark: 0.14           # how high the left hand lifts before a phrase's last beat (arm lengths)
  nod_deg: 6.0              # head nod on a beat at full intensity (degrees)
  sway_deg: 3.0             # torso sway to each side on beats at full intensity (degrees)
  nod_s: 0.3                # time for the head to come up after a nod, and to go down into one
  swing: 0.0                # swing feel: the head is back up from a nod at this share of the way to the next beat (the swung off-beat), then waits (0: it rises until it falls into the next nod)
  min_reversal_s: 0.3       # least time between two direction changes of the head, or of the torso
  dynamics: 1.0             # how much loudness shapes the gesture: soft small and close, loud broad, high and further out, with larger V's, nods and sways (0: every segment the same size)
  dynamics_neutral: 0.6     # the loudness level (0 pp, velocity 30 .. 1 ff, velocity 112) at which the sizes above apply unchanged
  dynamics_follow: 0.6      # share of a segment's own loudness in its size; the rest carries over from the segments before, so sizes change smoothly
  hands: true               # finger layer: hand shapes per style and loudness, firming at the ictus
  hand_grip: 0.5            # the right hand's shape while conducting: 0 an open palm (legato), 1 fingers gathered as if holding a baton
  hand_firm: 0.1            # how much the fingers close at the ictus (a share of their curl), released after it
  legs: true                # leg layer: the weight on one leg, shifting at phrase boundaries, feet planted
  weight_shift_s: 24.0      # the weight moves to the other leg at the first phrase boundary after this many seconds
  hip_shift: 0.02           # how far the hips move sideways over the loaded leg (m); the upper body moves with them
  knee_dip: 0.004           # how far the hips sink on a full-strength beat, the knees flexing (m; 0: never)
  preset: none              # a named set of overrides from presets: below (none: the values here; auto: a blend of classical, country, jazz that follows the music)

# Named styles, each a few motion: overrides. Pick one with --preset NAME or motion.preset.
presets:
  e1: {l1: 0.8, l2: 0.2, bounce: 0.6, inward: -0.15, v_max: 14.0, wrist_speed_max: 8.0, wrist_accel_max: 400.0}  # the paper's Figure 10, E1: large L1 (speed caps raised so it shows): large curves, loops at beats; the sweep a little outward so the loops stay clear of the left hand
  e2: {l1: 0.08}                       # the paper's Figure 10, E2: small L1, flatter curves
  large_l1: {l1: 0.6, v_max: 10.0}     # long approaches into beats, big rebounds
  small_l1: {l1: 0.04}                 # short approaches: tight, small loops at beats
  classical: {hand_grip: 0.15, weight_shift_s: 32.0, knee_dip: 0.0, sweep: 0.9, l1: 0.35, l2: 0.06, bounce: 0.15, stop_fraction: 0.3, accel: 0.9, nod_deg: 2.0, sway_deg: 1.5, min_reversal_s: 0.5, blinks: 1.0, gaze: 0.8, expressions: 0.8, breath: 1.2}  # smooth and broad: wide sweeps, gentle braking into beats, calm head and body
  country: {hand_grip: 0.9, weight_shift_s: 12.0, knee_dip: 0.012, y_scale: 0.035, l1: 0.2, l2: 0.3, bounce: 0.8, stop_fraction: 0.04, accel: 0.4, nod_deg: 11.0, sway_deg: 2.5, nod_s: 0.2, min_reversal_s: 0.22, blinks: 0.8, gaze: 1.2, expressions: 1.3, breath: 0.8}  # bouncy: sharp drops from above, hard stops, strong rebound, a big nod on every beat it can
  jazz: {hand_grip: 0.55, weight_shift_s: 16.0, knee_dip: 0.007, l1: 0.3, l2: 0.18, bounce: 0.85, stop_fraction: 0.14, accel: 0.7, rest_dip: 0.08, nod_deg: 5.0, sway_deg: 7.0, nod_s: 0.35, min_reversal_s: 0.3, swing: 0.67, blinks: 0.9, gaze: 1.3, expressions: 1.2, breath: 1.0}  # loose: swung head (back up on the off-beat), big body sway, big rebound, soft landings, dips on rests

view:
  width: 1280               # window width in pixels
  height: 720               # window height in pixels
  fullscreen: false         # open fullscreen, for a stage screen (F toggles it)
  screen: 0                 # the screen to go fullscreen on: 0 the primary, 1 the next (a projector) ...
  fps: 60.0                 # window draw rate; the view drops frames rather than ever slow the pipeline
  vsync: true               # wait for the display's refresh, so a projector shows no tearing
  samples: 4                # multisample antialiasing (0 off); software renderers such as llvmpipe draw without it
  show_hud: true            # start with the HUD shown (H toggles it)
  screenshot_dir: .         # where S saves live-motion-YYYYmmdd-HHMMSS.png
  trail_s: 1.5              # the right hand's trail shows this many seconds of its past
  trail_width_px: 8.0       # trail width in pixels on a 720-pixel-high view (scales with the window)
  path_width_px: 5.0        # width of the planned path likewise
  beat_flash_s: 0.3         # a beat flash (floor glow and ring) fades out over this many seconds
  colour_background: [0.07, 0.08, 0.11]  # RGB in 0-1, behind everything
  colour_body: [0.62, 0.66, 0.74]        # RGB of the torso
  colour_right: [0.95, 0.55, 0.15]       # RGB of the right arm, which conducts the melody
  colour_left: [0.2, 0.65, 0.85]         # RGB of the left arm
  colour_trail: [1.0, 0.88, 0.5]         # RGB of the right hand's trail
  colour_path: [0.45, 0.95, 0.65]        # RGB of its planned path (the look-ahead)
  video_width: 1280         # --video / --frames width unless --video-size says otherwise (even: yuv420p)
  video_height: 720         # --video / --frames height likewise (even)
  video_samples: 4          # antialiasing of exported frames (0 off)
  video_crf: 20             # x264 quality of --video: lower is better and bigger (18-28 is sensible)
  video_hud: false          # draw the HUD (tempo, segment, time) into exported frames

# MIDI CC -> live parameter: each rule maps 0-127 onto [min, max] (default: the
# parameter's bounds), from any channel unless `channel` (1-16) is given, e.g.
#   - {cc: 1, param: l1, min: 0.05, max: 0.6}
#   - {cc: 74, param: bounce, channel: 1}
cc_map: []

# A band: several avatars in one daemon, each with its channels, rig, preset and
# outputs; empty: one performer from the command line. For example
#   - {name: flute, melody_channel: 1, rhythm_channel: 10, rig: adult, preset: classical, vmc: 127.0.0.1:39539}
#   - {name: kid, melody_channel: 3, rhythm_channel: clock, rig: child, preset: jazz, osc: 127.0.0.1:7000}
performers: []
