"""Contact between body capsules (pure maths, vectorised over frames).

A capsule is a segment with a radius. ``segment_distance`` is the closest
distance of two segments; a capsule pair's *penetration* is the sum of radii
minus it (positive: they overlap). ``body_capsules`` lays the rig's body
volume (``Rig.volume``) over forward-kinematics positions: torso, head and
each arm's upper arm, forearm and hand; ``arm_penetration`` is the deepest
overlap of any arm capsule with the torso, the head or the other arm.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from live.body.rig import Rig
from live.body.rotations import quat_rotate

_EPS = 1e-12
HEAD_CENTRE = 0.55      # the head capsule ends this share of the way to the head top


def segment_distance(p0: np.ndarray, p1: np.ndarray, q0: np.ndarray,
                     q1: np.ndarray) -> np.ndarray:
    """Closest distance (...) between segments p0-p1 and q0-q1 (each (..., 3)),
    degenerate segments (points) included."""
    p0, p1, q0, q1 = (np.asarray(v, dtype=float) for v in (p0, p1, q0, q1))
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a = np.sum(d1 * d1, axis=-1)
    e = np.sum(d2 * d2, axis=-1)
    f = np.sum(d2 * r, axis=-1)
    c = np.sum(d1 * r, axis=-1)
    b = np.sum(d1 * d2, axis=-1)
    denom = a * e - b * b
    safe_a, safe_e = np.where(a > _EPS, a, 1.0), np.where(e > _EPS, e, 1.0)
    # s on p's segment: the lines' closest point, clamped (0 for parallel lines);
    # a point q (e = 0): the projection of q on p's segment
    s = np.clip((b * f - c * e) / np.where(denom > _EPS, denom, 1.0), 0.0, 1.0)
    s = np.where(denom > _EPS, s, 0.0)
    s = np.where(e > _EPS, s, np.clip(-c / safe_a, 0.0, 1.0))
    s = np.where(a > _EPS, s, 0.0)
    t = np.where(e > _EPS, (b * s + f) / safe_e, 0.0)
    # t outside [0, 1]: clamp it and recompute s for the clamped t
    t_c = np.clip(t, 0.0, 1.0)
    s = np.where((t != t_c) & (a > _EPS), np.clip((b * t_c - c) / safe_a, 0.0, 1.0), s)
    gap = (p0 + d1 * s[..., None]) - (q0 + d2 * t_c[..., None])
    return np.linalg.norm(gap, axis=-1)


@dataclass(frozen=True, slots=True)
class Capsules:
    """Segments (..., k, 2, 3) and radii (k,) with names."""

    names: tuple[str, ...]
    ends: np.ndarray
    radii: np.ndarray


ARM_PARTS = ("upper", "fore", "hand")


def body_capsules(rig: Rig, positions: np.ndarray, rotations: np.ndarray) -> Capsules:
    """The body volume over FK ``positions`` (..., n, 3) and world ``rotations``
    (..., n, 4): torso, head, then r_/l_ upper, fore, hand."""
    v = rig.volume
    j = rig.index
    pos = np.asarray(positions, dtype=float)
    chest = 0.5 * (pos[..., j("r_shoulder"), :] + pos[..., j("l_shoulder"), :])
    head = j("skullbase")
    tip = np.asarray(rig.end_sites[head], dtype=float) * HEAD_CENTRE
    head_c = pos[..., head, :] + quat_rotate(rotations[..., head, :], tip)
    ends = [(pos[..., j("sacroiliac"), :], chest), (pos[..., head, :], head_c)]
    names = ["torso", "head"]
    radii = [v.torso_radius, v.head_radius]
    for s in ("r", "l"):
        sh, el, wr = j(f"{s}_shoulder"), j(f"{s}_elbow"), j(f"{s}_wrist")
        hand = pos[..., wr, :] + quat_rotate(rotations[..., wr, :],
                                                np.asarray(rig.end_sites[wr], dtype=float))
        ends += [(pos[..., sh, :], pos[..., el, :]), (pos[..., el, :], pos[..., wr, :]),
                 (pos[..., wr, :], hand)]
        names += [f"{s}_{p}" for p in ARM_PARTS]
        radii += [v.upper_arm_radius, v.forearm_radius, v.hand_radius]
    arr = np.stack([np.stack(e, axis=-2) for e in ends], axis=-3)
    return Capsules(tuple(names), arr, np.array(radii))


def contact_pairs(names: tuple[str, ...]) -> tuple[tuple[int, int], ...]:
    """Pairs checked: every arm capsule with the torso and the head, and every
    right-arm capsule with every left-arm one."""
    idx = {n: k for k, n in enumerate(names)}
    pairs = []
    for s in ("r", "l"):
        for p in ARM_PARTS:
            pairs += [(idx[f"{s}_{p}"], idx["torso"]), (idx[f"{s}_{p}"], idx["head"])]
    pairs += [(idx[f"r_{a}"], idx[f"l_{b}"]) for a in ARM_PARTS for b in ARM_PARTS]
    return tuple(pairs)


def penetrations(caps: Capsules) -> tuple[np.ndarray, tuple[tuple[int, int], ...]]:
    """Penetration depth (..., pairs) of every checked pair (negative: clear)."""
    pairs = contact_pairs(caps.names)
    a = np.array([p[0] for p in pairs])
    b = np.array([p[1] for p in pairs])
    e = caps.ends
    dist = segment_distance(e[..., a, 0, :], e[..., a, 1, :], e[..., b, 0, :], e[..., b, 1, :])
    return caps.radii[a] + caps.radii[b] - dist, pairs


def arm_penetration(rig: Rig, positions: np.ndarray, rotations: np.ndarray) -> np.ndarray:
    """The deepest overlap (...) of any arm capsule with the torso, the head or
    the other arm, per frame (m; negative: the closest pair's clearance)."""
    depth, _ = penetrations(body_capsules(rig, positions, rotations))
    return depth.max(axis=-1)
