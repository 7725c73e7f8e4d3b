"""Fingers and legs after the arm IK (docs/DESIGN.md §5.3): per-rig constants
and the two kernels, each a loop over frames of a one-frame function.

Fingers. Each digit curls in its own plane: all three of its joints turn
about one axis, ``d x n`` (its rest direction, knuckle to tip, crossed with
the palm's normal, pointing out of the palm), so a curl carries the finger
toward the palm and never sideways into its neighbour. The thumb turns about
``d x m``, ``m`` between the palm's normal and the little finger's side, so
it closes across the palm toward the fingers (opposition). A curl of 1 bends
each joint to ``FINGER_MAX_DEG`` (thumb ``THUMB_MAX_DEG``); curls stay in
[0, ``CURL_MAX``], within the joints' range, short of a fist.

Legs. Analytic two-bone IK per leg (hip, knee, ankle), like the arm's: the
knee is a pure hinge about the rig's lateral axis (the shank swings back),
turned by the closed form that gives the hip-to-ankle length wanted (the law
of cosines for a rest leg bent in any plane); the minimal rotation taking the rest
hip-to-ankle line to the wanted one turns the thigh (so the knee keeps
pointing ahead); the ankle undoes the leg's turn so the foot stays flat on
the floor and the toes where they were. The ankle's goal is its rest point:
the feet stay planted whatever the hips do, while it is reachable (the hips
sink with the weight shift so it is, ``sink_for``).
"""
from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np

from live.body.rig import DIGITS, Rig
from live.body.rotations import from_rotvec, mul, rotate
from live.jit import kernel

FINGER_MAX_DEG = (65.0, 70.0, 50.0)   # knuckle, middle, end joint at curl 1
THUMB_MAX_DEG = (40.0, 50.0, 55.0)    # carpometacarpal, metacarpophalangeal, interphalangeal
CURL_MAX = 0.92                       # never further: the tips stay off the palm
THUMB_TOWARD_LITTLE = 0.8             # the thumb's closing direction: palm normal + this x across
HANDS = ("r", "l")                    # digit rows: right hand's five, then the left's
LEG_SLACK_M = 0.002                   # the loaded leg is kept this much short of straight
_TINY = 1e-12


@dataclass(frozen=True, eq=False)
class HandConstants:
    """``axes`` (10, 3) each digit's curl axis, right hand then left, digits
    in ``DIGITS`` order; ``limits`` (10, 3) radians at curl 1 per joint;
    ``joints`` (10, 3) the rig indices of each digit's three joints."""

    axes: np.ndarray
    limits: np.ndarray
    joints: np.ndarray


@dataclass(frozen=True, eq=False)
class LegConstants:
    """``legs`` (2, 18) right, left: hip, knee, ankle indices; the hip's rest
    offset from the sacroiliac (3); the ankle's rest point (3); thigh and
    shank lengths; the rest flexion; the thigh and shank offsets (3 + 3).
    ``pelvis``, ``spine`` the sacroiliac's and vl5's indices; ``sacro`` the
    sacroiliac's offset from the root; ``root`` the root's rest offset."""

    legs: np.ndarray
    pelvis: int
    spine: int
    sacro: np.ndarray
    root: np.ndarray


_HANDS: weakref.WeakKeyDictionary[Rig, HandConstants] = weakref.WeakKeyDictionary()
_LEGS: weakref.WeakKeyDictionary[Rig, LegConstants] = weakref.WeakKeyDictionary()


def _unit(v: np.ndarray) -> np.ndarray:
    return np.asarray(v / max(float(np.linalg.norm(v)), _TINY))


def hand_constants(rig: Rig) -> HandConstants:
    """The rig's finger constants, worked out once per rig (it must have fingers)."""
    cached = _HANDS.get(rig)
    if cached is not None:
        return cached
    if not rig.has_fingers:
        raise ValueError(f"rig {rig.name} has no finger joints")
    p = rig.rest_positions
    axes, limits, joints = [], [], []
    for s in HANDS:
        wrist = p[rig.index(f"{s}_wrist")]
        along = _unit(p[rig.index(f"{s}_middle1")] - wrist)
        across = _unit(p[rig.index(f"{s}_index1")] - p[rig.index(f"{s}_pinky1")])
        normal = _unit(np.cross(along, across))
        if normal[1] > 0.0:          # the palm faces down in the T-pose
            normal = -normal
        for digit in DIGITS:
            idx = [rig.index(f"{s}_{digit}{k}") for k in (1, 2, 3)]
            tip = rig.end_site_positions[idx[2]]
            if digit == "thumb":
                d = _unit(p[idx[1]] - p[idx[0]])
                m = normal - THUMB_TOWARD_LITTLE * across
                m = _unit(m - (m @ d) * d)
                axes.append(_unit(np.cross(d, m)))
                limits.append(np.radians(THUMB_MAX_DEG))
            else:
                d = _unit(tip - p[idx[0]])
                n = _unit(normal - (normal @ d) * d)
                axes.append(_unit(np.cross(d, n)))
                limits.append(np.radians(FINGER_MAX_DEG))
            joints.append(idx)
    out = HandConstants(np.array(axes), np.array(limits), np.array(joints, dtype=np.intp))
    _HANDS[rig] = out
    return out


def leg_constants(rig: Rig) -> LegConstants:
    cached = _LEGS.get(rig)
    if cached is not None:
        return cached
    p = rig.rest_positions
    rows = []
    for s in ("r", "l"):
        hip, knee, ankle = (rig.index(f"{s}_{j}") for j in ("hip", "knee", "ankle"))
        thigh, shank = rig.offsets[knee], rig.offsets[ankle]
        a, b = float(np.linalg.norm(thigh)), float(np.linalg.norm(shank))
        flex = math.acos(max(-1.0, min(1.0, float(thigh @ shank) / (a * b))))
        rows.append([hip, knee, ankle, *rig.offsets[hip], *p[ankle], a, b, flex, *thigh, *shank])
    pelvis = rig.index("sacroiliac")
    out = LegConstants(np.array(rows), pelvis, rig.index("vl5"), rig.offsets[pelvis].copy(),
                       np.array(rig.offsets[0], dtype=float))
    _LEGS[rig] = out
    return out


def sink_for(rig: Rig, shift: float, roll: float) -> float:
    """How far the hips sink so that, shifted ``shift`` m sideways and rolled
    ``roll`` rad, each leg still reaches its planted ankle LEG_SLACK_M short
    of straight (the kernel ``sink``)."""
    c = leg_constants(rig)
    return float(sink(c.legs, c.sacro, c.root, shift, roll))


@kernel
def _reach(row: np.ndarray) -> float:
    """The hip-to-ankle length with the knee at its straightest about x."""
    ux, uy, uz, vx, vy, vz = row[12], row[13], row[14], row[15], row[16], row[17]
    rho = math.hypot(uy * vy + uz * vz, uz * vy - uy * vz)
    return math.sqrt(max(0.0, row[9] ** 2 + row[10] ** 2 + 2.0 * (ux * vx + rho)))


@kernel
def sink(rows: np.ndarray, sacro: np.ndarray, root: np.ndarray, shift: float, roll: float
         ) -> float:
    """``sink_for`` over the leg constants' arrays (rows, sacro, root)."""
    need = 0.0
    cr, sr = math.cos(roll), math.sin(roll)
    for i in range(rows.shape[0]):
        row = rows[i]
        ox, oy = row[3], row[4]
        hx = root[0] + sacro[0] + shift + cr * ox - sr * oy
        hy = root[1] + sacro[1] + sr * ox + cr * oy
        hz = root[2] + sacro[2] + row[5]
        dx, dz = row[6] - hx, row[8] - hz
        reach = _reach(row) - LEG_SLACK_M
        flat = dx * dx + dz * dz
        drop = hy - row[7]        # the hip above the ankle
        if flat < reach * reach:
            need = max(need, drop - math.sqrt(reach * reach - flat))
    return need


# --- the kernels -------------------------------------------------------------

@kernel
def fingers(axes: np.ndarray, limits: np.ndarray, joints: np.ndarray, curls: np.ndarray,
            out: np.ndarray) -> None:
    """out[f, joint] = the curl's turn about its digit's axis, for each of the
    ten digits' three joints; curls (frames, 10) in [0, CURL_MAX]."""
    for f in range(curls.shape[0]):
        for d in range(axes.shape[0]):
            c = curls[f, d]
            for k in range(3):
                angle = c * limits[d, k]
                j = joints[d, k]
                out[f, j, 0], out[f, j, 1], out[f, j, 2], out[f, j, 3] = from_rotvec(
                    axes[d, 0] * angle, axes[d, 1] * angle, axes[d, 2] * angle)


@kernel
def legs(rows: np.ndarray, pelvis: int, spine: int, sacro: np.ndarray, controls: np.ndarray,
         root: np.ndarray, out: np.ndarray) -> None:
    """Per frame: controls[f] = (shift x, sink, roll); moves the root by the
    shift and sink, rolls the pelvis about z (undone at vl5: the upper body
    stays upright and moves with the hips), and solves both legs to their
    rest ankles with flat feet. The root's rotation is the identity."""
    for f in range(controls.shape[0]):
        shift, sink, roll = controls[f, 0], controls[f, 1], controls[f, 2]
        root[f, 0] += shift
        root[f, 1] -= sink
        pq = from_rotvec(0.0, 0.0, roll)
        out[f, pelvis, 0], out[f, pelvis, 1], out[f, pelvis, 2], out[f, pelvis, 3] = pq
        sp = out[f, spine]
        sp[0], sp[1], sp[2], sp[3] = mul((-pq[0], -pq[1], -pq[2], pq[3]),
                                         (sp[0], sp[1], sp[2], sp[3]))
        cr, sr = math.cos(roll), math.sin(roll)
        for i in range(rows.shape[0]):
            c = rows[i]
            hip, knee, ankle = int(c[0]), int(c[1]), int(c[2])
            hx = root[f, 0] + sacro[0] + cr * c[3] - sr * c[4]
            hy = root[f, 1] + sacro[1] + sr * c[3] + cr * c[4]
            hz = root[f, 2] + sacro[2] + c[5]
            kq, hq = _leg(c, c[6] - hx, c[7] - hy, c[8] - hz, cr, sr)
            out[f, knee, 0], out[f, knee, 1], out[f, knee, 2], out[f, knee, 3] = kq
            out[f, hip, 0], out[f, hip, 1], out[f, hip, 2], out[f, hip, 3] = hq
            w = mul(mul(pq, hq), kq)     # the shank's world turn: the foot undoes it
            out[f, ankle, 0], out[f, ankle, 1], out[f, ankle, 2], out[f, ankle, 3] = \
                -w[0], -w[1], -w[2], w[3]


@kernel
def _leg(c: np.ndarray, tx: float, ty: float, tz: float, cr: float, sr: float
         ) -> tuple[tuple[float, float, float, float], tuple[float, float, float, float]]:
    """The knee's and hip's local turns putting the ankle ``t`` from the hip
    (world axes; the pelvis rolled by (cr, sr) about z)."""
    # |thigh + Rx(k) shank|^2 = |thigh|^2 + |shank|^2 + 2 (ux vx + rho cos(k - phi)):
    # the knee's turn k about x for the wanted length, the straightest if beyond reach
    ux, uy, uz, vx, vy, vz = c[12], c[13], c[14], c[15], c[16], c[17]
    p = uy * vy + uz * vz
    q = uz * vy - uy * vz
    rho = math.sqrt(p * p + q * q)
    want = 0.5 * (tx * tx + ty * ty + tz * tz - c[9] * c[9] - c[10] * c[10]) - ux * vx
    ratio = 1.0 if rho < _TINY else min(1.0, max(-1.0, want / rho))
    kq = from_rotvec(math.atan2(q, p) + math.acos(ratio), 0.0, 0.0)
    sx, sy, sz = rotate(kq, (c[15], c[16], c[17]))
    wx, wy, wz = c[12] + sx, c[13] + sy, c[14] + sz
    px, py, pz = cr * tx + sr * ty, -sr * tx + cr * ty, tz   # the goal in the pelvis's frame
    return kq, _between(wx, wy, wz, px, py, pz)


@kernel
def _between(ax: float, ay: float, az: float, bx: float, by: float, bz: float
             ) -> tuple[float, float, float, float]:
    """The minimal rotation taking the direction of a to that of b."""
    na = math.sqrt(ax * ax + ay * ay + az * az)
    nb = math.sqrt(bx * bx + by * by + bz * bz)
    ax, ay, az, bx, by, bz = ax / na, ay / na, az / na, bx / nb, by / nb, bz / nb
    cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    w = 1.0 + ax * bx + ay * by + az * bz
    n = math.sqrt(cx * cx + cy * cy + cz * cz + w * w)
    return (cx / n, cy / n, cz / n, w / n)
