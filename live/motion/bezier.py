"""Cubic Bezier curves, vectorised: points, derivatives, arc-length tables, and
the inverse of a monotone 1-D cubic (for time profiles).

Control points are arrays ``(..., 4, D)``; parameters ``u`` broadcast against
the leading dims. Nothing here knows about music or bodies.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

ARC_SAMPLES = 32          # chords per piece in an arc-length table
NEWTON_STEPS = 6          # enough for the profiles of live.motion.speed_profiles (error < 1e-12)


def bernstein(u: np.ndarray) -> np.ndarray:
    """The four cubic Bernstein weights (..., 4) at ``u`` (...)."""
    u = np.asarray(u, dtype=float)
    w = 1.0 - u
    return np.stack([w * w * w, 3.0 * w * w * u, 3.0 * w * u * u, u * u * u], axis=-1)


def point(ctrl: np.ndarray, u: np.ndarray) -> np.ndarray:
    """B(u) for control points ``ctrl`` (..., 4, D) and parameters ``u`` (...)."""
    return np.einsum("...k,...kd->...d", bernstein(u), ctrl)


def derivative(ctrl: np.ndarray, u: np.ndarray) -> np.ndarray:
    """B'(u) (per unit parameter), same shapes as ``point``."""
    u = np.asarray(u, dtype=float)
    w = 1.0 - u
    d = np.diff(ctrl, axis=-2)                                   # (..., 3, D)
    basis = np.stack([w * w, 2.0 * w * u, u * u], axis=-1) * 3.0
    return np.einsum("...k,...kd->...d", basis, d)


@lru_cache(maxsize=8)
def _uniform(n: int) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
    """``n + 1`` uniform parameters and each Bernstein weight's column (n + 1, 1)
    there, made once per ``n`` (the planner's fits sample thousands of
    chains), read-only so no caller can change them."""
    u = np.linspace(0.0, 1.0, n + 1)
    basis = bernstein(u)
    columns = tuple(np.ascontiguousarray(basis[:, k, None]) for k in range(4))
    for a in (u,) + columns:
        a.flags.writeable = False
    return u, columns


def uniform_basis(n: int) -> np.ndarray:
    """The four Bernstein weights at ``n + 1`` uniform parameters (n + 1, 4),
    read-only: ``sample_uniform``'s weights, for the kernels that sample so."""
    return _basis(n)


@lru_cache(maxsize=8)
def _basis(n: int) -> np.ndarray:
    basis = np.ascontiguousarray(np.hstack(_uniform(n)[1]))
    basis.flags.writeable = False
    return basis


def sample_uniform(ctrl: np.ndarray, n: int) -> np.ndarray:
    """Points at ``n + 1`` uniform parameters for every curve: (..., n + 1, D).

    The weighted sum runs over the four controls in order, as einsum's
    ``"jk,...kd->...jd"`` did (equal to the last bit), at a third to a half
    of its cost on the planner's small chains."""
    b = _uniform(n)[1]
    out = b[0] * ctrl[..., None, 0, :]
    out += b[1] * ctrl[..., None, 1, :]
    out += b[2] * ctrl[..., None, 2, :]
    out += b[3] * ctrl[..., None, 3, :]
    return out


def arc_table(ctrl: np.ndarray, n: int = ARC_SAMPLES) -> tuple[np.ndarray, np.ndarray]:
    """Cumulative chord length at ``n + 1`` uniform parameters, normalised to
    [0, 1] per curve, and each curve's total length: ((..., n + 1), (...)).

    A curve of zero length gets the identity table (arc share = parameter), so
    the table stays increasing and inverting it never divides by zero."""
    pts = sample_uniform(ctrl, n)
    steps = lengths(np.diff(pts, axis=-2))
    total = steps.sum(axis=-1)
    cum = np.concatenate([np.zeros(steps.shape[:-1] + (1,)), np.cumsum(steps, axis=-1)], axis=-1)
    flat = total <= 1e-12
    safe = np.where(flat, 1.0, total)
    table = np.where(flat[..., None], _uniform(n)[0], cum / safe[..., None])
    return table, total


def cubic_1d(c1: np.ndarray, c2: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The 1-D cubic Bezier with controls (0, c1, c2, 1) at ``v``."""
    w = 1.0 - v
    return 3.0 * w * w * v * c1 + 3.0 * w * v * v * c2 + v * v * v


def cubic_1d_slope(c1: np.ndarray, c2: np.ndarray, v: np.ndarray) -> np.ndarray:
    w = 1.0 - v
    return 3.0 * (w * w * c1 + 2.0 * w * v * (c2 - c1) + v * v * (1.0 - c2))


def invert_cubic_1d(c1: np.ndarray, c2: np.ndarray, x: np.ndarray) -> np.ndarray:
    """v in [0, 1] with cubic_1d(c1, c2, v) == x, for 0 < c1 <= c2 < 1 (so the
    cubic is strictly increasing). Newton from v = x, a fixed number of steps:
    the same arithmetic as the scalar path of live.motion.timeline, so both agree."""
    v = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
    target = v
    # cubic_1d and cubic_1d_slope term by term, their shared factors made
    # once per step and the controls' differences once (the same values)
    c21, c2_end = c2 - c1, 1.0 - c2
    for _ in range(NEWTON_STEPS):
        w = 1.0 - v
        w3, vv = 3.0 * w, v * v
        value = w3 * w * v * c1 + w3 * v * v * c2 + vv * v
        slope = 3.0 * (w * w * c1 + 2.0 * w * v * c21 + vv * c2_end)
        v = np.clip(v - (value - target) / slope, 0.0, 1.0)
    return v


def lengths(v: np.ndarray, keepdims: bool = False) -> np.ndarray:
    """|v| along the last axis: ``np.linalg.norm(v, axis=-1)``'s arithmetic to
    the bit (the square root of the summed squares) without its checks, which
    cost more than the sum on the planner's few points."""
    squares = np.add.reduce(v * v, axis=-1)
    return np.sqrt(squares[..., None] if keepdims else squares)


def unit(v: np.ndarray, fallback: np.ndarray | None = None) -> np.ndarray:
    """``v`` / |v| along the last axis; ``fallback`` (or zeros) where |v| ~ 0."""
    n = lengths(v, keepdims=True)
    out = v / np.where(n > 1e-12, n, 1.0)
    if fallback is None:
        return np.where(n > 1e-12, out, 0.0)
    return np.where(n > 1e-12, out, fallback)
