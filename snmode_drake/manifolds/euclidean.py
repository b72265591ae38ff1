"""Euclidean space ``R^n`` with the standard metric."""

from __future__ import annotations

import numpy as np

from snmode_drake.backend import Array, get_ops
from snmode_drake.manifolds.base import Manifold, _like


class Euclidean(Manifold):
    """``R^n``: points and tangent vectors are ``(..., n)`` arrays; every map is the identity."""

    def __init__(self, n: int):
        if int(n) != n or n < 1:
            raise ValueError(f"Euclidean: dimension must be a positive integer, got {n!r}")
        self.n = int(n)
        self.name = f"R{self.n}"
        self.point_shape = (self.n,)
        self.dim = self.n

    def exp(self, x: Array, u: Array) -> Array:
        return x + u

    def log(self, x: Array, y: Array) -> Array:
        return y - x

    def inner(self, x: Array, u: Array, v: Array) -> Array:
        return get_ops(u, v).sum(u * v, axis=-1)

    def sqdist(self, x: Array, y: Array) -> Array:
        d = y - x
        return get_ops(d).sum(d * d, axis=-1)

    def log_sqdist(self, x: Array, y: Array):
        d = y - x
        return d, get_ops(d).sum(d * d, axis=-1)

    def proj(self, x: Array, v: Array) -> Array:
        return v

    def projx(self, x: Array) -> Array:
        return x

    def dlog(self, x: Array, y: Array, w: Array) -> Array:
        return w

    def dexpinv(self, x: Array, v: Array, w: Array) -> Array:
        return w

    def origin(self, like=None) -> Array:
        return _like(np.zeros(self.point_shape), like)

    def _random(self, rng, n, scale):
        return rng.standard_normal((n, self.n)) * scale
