"""Unit quaternions ``[w, x, y, z]`` (scalar first, as Drake and Eigen): the products and
conversions the project needs outside the S^3 manifold maps. numpy, broadcasting."""

from __future__ import annotations

import numpy as np


def quat_mul(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product of scalar-first quaternions ``[w, x, y, z]`` (broadcasting)."""
    pw, px, py, pz = np.moveaxis(p, -1, 0)
    qw, qx, qy, qz = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
        ],
        axis=-1,
    )


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices ``(..., 3, 3)`` of unit quaternions ``[w, x, y, z]``."""
    q = np.asarray(q, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=-2,
    )


def sign_continuous(q: np.ndarray, first_reference: np.ndarray) -> np.ndarray:
    """A path of unit quaternions ``q (N, 4)`` with each sign chosen as a continuous path on
    S^3 would: the first in the hemisphere of ``first_reference (4,)`` (``<q_0, r> >= 0``),
    each next one on the side of the one before (``<q_k, q_(k-1)> >= 0``). ``q`` and ``-q``
    are one rotation; a model on S^3 must see a measured orientation path as the continuous
    path it is (a flip to a fixed hemisphere at every sample jumps by 180 deg on S^3 where
    the path crosses that hemisphere's edge). Returns a new ``(N, 4)`` array."""
    q = np.array(q, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != 4:
        raise ValueError(f"q: expected (N, 4) quaternions, got shape {q.shape}")
    if len(q) == 0:
        return q
    turns = np.concatenate(
        [[q[0] @ np.asarray(first_reference, dtype=np.float64) < 0], np.sum(q[1:] * q[:-1], 1) < 0]
    )
    flip = np.cumsum(turns) % 2 == 1
    q[flip] *= -1.0
    return q
