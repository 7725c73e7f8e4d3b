"""Forward kinematics of one pose, in plain floats (the live path).

Kept by hand for speed: one frame is 18 quaternion products and 17 offsets
turned, where numpy's per-call bookkeeping (1-7 us a call, two dozen calls
for the level-by-level FK) costs several times the arithmetic; Python floats
do each product in well under a microsecond. The sums are those of
``rig._fk_many`` (``rotations.quat_multiply_rows``, ``quat_rotate_rows``),
joint by joint in the rig's order (parents before children);
tests/test_rig.py (``test_fk_matches_joint_by_joint_reference``) and
tests/test_one_frame.py check it against them.
"""
from __future__ import annotations

import weakref
from itertools import chain
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from live.body.rig import Rig

_TABLES: weakref.WeakKeyDictionary[Rig, tuple[tuple[int, float, float, float], ...]] = \
    weakref.WeakKeyDictionary()


def _table(rig: Rig) -> tuple[tuple[int, float, float, float], ...]:
    """(parent, offset x, y, z) for joints 1..n-1, as floats."""
    table = _TABLES.get(rig)
    if table is None:
        off = rig.offsets
        table = tuple((int(p), float(off[j, 0]), float(off[j, 1]), float(off[j, 2]))
                      for j, p in enumerate(rig.parents) if j > 0)
        if any(p >= j + 1 for j, (p, *_) in enumerate(table)):
            raise ValueError(f"rig {rig.name}: joints must come after their parents")
        _TABLES[rig] = table
    return table


def fk_one(rig: Rig, root: np.ndarray, local: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World positions (n, 3) and rotations (n, 4) of one pose: root (3,), local (n, 4).

    A joint whose local rotation and parent's world rotation are both the
    identity (the legs, the pelvis: most of a solved pose) keeps the identity
    and its offset unturned, which is what the product and the turn give
    exactly (times 0 and 1, plus 0), at a fraction of the cost."""
    quats = local.tolist()
    world = [_IDENTITY if quats[0] == _IDENTITY_LIST else tuple(quats[0])]
    pos = [tuple(root.tolist())]
    for j, (p, ox, oy, oz) in enumerate(_table(rig), start=1):
        parent = world[p]
        px, py, pz = pos[p]
        q = quats[j]
        if parent is _IDENTITY:
            world.append(_IDENTITY if q == _IDENTITY_LIST else tuple(q))
            pos.append((px + ox, py + oy, pz + oz))
            continue
        ax, ay, az, aw = parent
        bx, by, bz, bw = q
        world.append((aw * bx + ax * bw + ay * bz - az * by,
                      aw * by - ax * bz + ay * bw + az * bx,
                      aw * bz + ax * by - ay * bx + az * bw,
                      aw * bw - ax * bx - ay * by - az * bz))
        tx, ty, tz = 2 * (ay * oz - az * oy), 2 * (az * ox - ax * oz), 2 * (ax * oy - ay * ox)
        pos.append((px + (ox + aw * tx + ay * tz - az * ty),
                    py + (oy + aw * ty + az * tx - ax * tz),
                    pz + (oz + aw * tz + ax * ty - ay * tx)))
    # fromiter over the flattened rows: the same floats, at half np.array's
    # cost of working out a nested list's shape
    n = len(pos)
    return (np.fromiter(chain.from_iterable(pos), float, 3 * n).reshape(n, 3),
            np.fromiter(chain.from_iterable(world), float, 4 * n).reshape(n, 4))


_IDENTITY = (0.0, 0.0, 0.0, 1.0)
_IDENTITY_LIST = list(_IDENTITY)
