"""live.body.rotations, each helper against scipy.spatial.transform.Rotation on
random inputs (quaternions compared as rotations: q and -q are the same one)."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from live.body.rotations import (
    quat_from_rotvec,
    quat_multiply,
    quat_multiply_one,
    quat_rotate,
    quat_rotate_one,
    quat_to_euler_zxy,
)


def _same_rotation(q1: np.ndarray, q2: np.ndarray) -> bool:
    """Unit quaternions of the same rotation: |q1 . q2| = 1."""
    dot = np.abs(np.sum(np.asarray(q1) * np.asarray(q2), axis=-1))
    return bool(np.allclose(dot, 1.0, atol=1e-9))


def _pair(count: int, seed: int) -> tuple[Rotation, Rotation]:
    return Rotation.random(count, random_state=seed), Rotation.random(count, random_state=seed + 1)


@pytest.mark.parametrize("count", [1, 3, 2048])
def test_quat_multiply(count: int) -> None:
    a, b = _pair(count, 1)
    assert _same_rotation(quat_multiply(a.as_quat(), b.as_quat()), (a * b).as_quat())
    # broadcasting one quaternion over many, either side
    assert _same_rotation(quat_multiply(a.as_quat()[0], b.as_quat()), (a[0] * b).as_quat())
    assert _same_rotation(quat_multiply(a.as_quat(), b.as_quat()[0]), (a * b[0]).as_quat())
    # and over leading dims (frames, joints)
    got = quat_multiply(a.as_quat().reshape(1, count, 4), b.as_quat().reshape(1, count, 4))
    assert got.shape == (1, count, 4) and _same_rotation(got[0], (a * b).as_quat())


def test_quat_multiply_is_not_commutative() -> None:
    a, b = _pair(50, 3)
    ab, ba = quat_multiply(a.as_quat(), b.as_quat()), quat_multiply(b.as_quat(), a.as_quat())
    assert not _same_rotation(ab, ba)   # the order matters: a * b applies b first


def test_quat_multiply_over_joints_and_frames() -> None:
    a, b = _pair(400, 5)
    got = quat_multiply(a.as_quat().reshape(20, 20, 4), b.as_quat().reshape(20, 20, 4))
    assert got.shape == (20, 20, 4) and _same_rotation(got.reshape(-1, 4), (a * b).as_quat())
    # one rotation per frame (20, 1, 4) over every joint (20, 20, 4)
    got = quat_multiply(a.as_quat()[:20, None], b.as_quat().reshape(20, 20, 4))
    want = (Rotation.from_quat(np.repeat(a.as_quat()[:20], 20, axis=0)) * b).as_quat()
    assert _same_rotation(got.reshape(-1, 4), want)


def test_quat_rotate() -> None:
    q = Rotation.random(300, random_state=7)
    v = np.random.default_rng(8).normal(size=(300, 3))
    np.testing.assert_allclose(quat_rotate(q.as_quat(), v), q.apply(v), atol=1e-12)
    # one vector turned by many quaternions, and many vectors by one
    np.testing.assert_allclose(quat_rotate(q.as_quat(), v[0]), q.apply(v[0]), atol=1e-12)
    np.testing.assert_allclose(quat_rotate(q.as_quat()[0], v), q[0].apply(v), atol=1e-12)


def test_one_quaternion_forms() -> None:
    a, b = _pair(100, 9)
    v = np.random.default_rng(10).normal(size=(100, 3))
    for qa, qb, vec, ra, rab in zip(a.as_quat(), b.as_quat(), v, a, a * b, strict=True):
        product = quat_multiply_one(qa, qb)
        assert isinstance(product, tuple) and all(type(c) is float for c in product)
        assert _same_rotation(np.array(product), rab.as_quat())
        np.testing.assert_allclose(quat_rotate_one(qa, vec), ra.apply(vec), atol=1e-12)
    # the scalar and the vectorised products are the same function
    np.testing.assert_allclose([quat_multiply_one(x, y) for x, y in zip(a.as_quat(), b.as_quat(), strict=True)],
                               quat_multiply(a.as_quat(), b.as_quat()), atol=1e-15)


def test_quat_from_rotvec() -> None:
    v = np.random.default_rng(11).normal(size=(500, 3)) * 2.0   # angles up to ~3 pi
    got = quat_from_rotvec(v)
    assert got.shape == (500, 4)
    assert _same_rotation(got, Rotation.from_rotvec(v).as_quat())
    nested = quat_from_rotvec(v.reshape(25, 20, 3))
    assert nested.shape == (25, 20, 4) and np.array_equal(nested.reshape(500, 4), got)


def test_quat_from_rotvec_tiny_and_zero_angles() -> None:
    v = np.array([[0.0, 0.0, 0.0], [1e-9, 0.0, 0.0], [0.0, 3e-7, 0.0], [0.0, 0.0, 2e-6]])
    np.testing.assert_allclose(quat_from_rotvec(v), Rotation.from_rotvec(v).as_quat(), atol=1e-15)


def test_quat_to_euler_zxy() -> None:
    q = Rotation.random(500, random_state=12)
    x, y, z = quat_to_euler_zxy(q.as_quat()).T
    zxy = q.as_euler("ZXY", degrees=True)                # intrinsic Z, then X, then Y
    np.testing.assert_allclose(np.stack([z, x, y], axis=1), zxy, atol=1e-7)
    # the angles rebuild the rotation, R = Rz(z) Rx(x) Ry(y)
    back = Rotation.from_euler("ZXY", np.stack([z, x, y], axis=1), degrees=True)
    assert (back.inv() * q).magnitude().max() < 1e-9
    assert np.all(np.abs(x) <= 90.0) and np.all(np.abs(y) <= 180.0) and np.all(np.abs(z) <= 180.0)
