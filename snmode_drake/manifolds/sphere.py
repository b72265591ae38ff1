"""The unit sphere ``S^n`` in ``R^(n+1)``; ``S^3`` is the unit quaternions ``[w, x, y, z]``."""

from __future__ import annotations

import math

import numpy as np

from snmode_drake.backend import Array, get_ops, safe_eps, small_angle
from snmode_drake.manifolds.base import Manifold, _like, _safe_sqrt


class Sphere(Manifold):
    """``S^n = {x in R^(n+1) : |x| = 1}`` with the metric induced by ``R^(n+1)``.

    Points and tangent vectors: ``(..., n+1)``. ``log_x`` is undefined at the antipode ``-x``
    (the finite set ``E`` of quasi-global stability); there it returns 0 with finite gradients.
    """

    chart_radius = math.pi / 2
    _off_manifold_hint = "| |x| - 1 |"

    def __init__(self, n: int):
        if int(n) != n or n < 1:
            raise ValueError(f"Sphere: dimension must be a positive integer, got {n!r}")
        self.n = int(n)
        self.name = f"S{self.n}"
        self.point_shape = (self.n + 1,)
        self.dim = self.n

    def _angle(self, ops, x, y):
        # theta = 2 atan2(|x - y|, |x + y|): accurate near 0 and near pi, unlike arccos <x, y>.
        d, s = y - x, y + x
        return 2 * ops.arctan2(
            _safe_sqrt(ops, ops.sum(d * d, axis=-1)), _safe_sqrt(ops, ops.sum(s * s, axis=-1))
        )

    def _theta_over_sin(self, ops, t):
        """``t / sin t`` (and 1 at 0); ``sin t`` floored near pi so the antipode stays finite."""
        thr = small_angle(t.dtype)
        small = t < thr
        ts = ops.where(small, ops.ones_like(t), t)
        sin = ops.maximum(ops.sin(ts), ops.zeros_like(t) + safe_eps(t.dtype))
        return ops.where(small, 1 + t * t / 6 + 7 * t**4 / 360, ts / sin)

    def exp(self, x: Array, u: Array) -> Array:
        ops = get_ops(x, u)
        n2 = ops.sum(u * u, axis=-1, keepdims=True)
        thr = small_angle(u.dtype)
        small = n2 < thr * thr
        ns = ops.sqrt(ops.where(small, ops.ones_like(n2), n2))
        c = ops.where(small, 1 - n2 / 2 + n2 * n2 / 24, ops.cos(ns))
        s = ops.where(small, 1 - n2 / 6 + n2 * n2 / 120, ops.sin(ns) / ns)
        y = c * x + s * u
        # Renormalise: keeps solver iterates on the sphere to rounding error.
        return y / ops.sqrt(ops.sum(y * y, axis=-1, keepdims=True))

    def log(self, x: Array, y: Array) -> Array:
        ops = get_ops(x, y)
        t = self._angle(ops, x, y)[..., None]
        # proj_x(y - x) = proj_x(y) on the sphere, but exactly 0 at y = x and free of the
        # cancellation in y - <x, y> x near it.
        d = y - x
        return self._theta_over_sin(ops, t) * (d - ops.sum(x * d, axis=-1, keepdims=True) * x)

    def dist(self, x: Array, y: Array) -> Array:
        return self._angle(get_ops(x, y), x, y)

    def sqdist(self, x: Array, y: Array) -> Array:
        return self.dist(x, y) ** 2

    def inner(self, x: Array, u: Array, v: Array) -> Array:
        return get_ops(u, v).sum(u * v, axis=-1)

    def proj(self, x: Array, v: Array) -> Array:
        return v - get_ops(x, v).sum(x * v, axis=-1, keepdims=True) * x

    egrad2rgrad = proj

    def projx(self, x: Array) -> Array:
        ops = get_ops(x)
        return x / ops.sqrt(ops.sum(x * x, axis=-1, keepdims=True))

    def dlog(self, x: Array, y: Array, w: Array) -> Array:
        # log_x(y) = a(t) (y - cos t x), t = d(x, y), a = t / sin t. Differentiating in y along w
        # with dt = -<x, w> / sin t gives a (w - <x,w> x) - b <x,w> (y - cos t x), where
        # b = (sin t - t cos t) / sin^3 t  (-> 1/3 + 2 t^2 / 15 as t -> 0).
        ops = get_ops(x, y, w)
        t = self._angle(ops, x, y)[..., None]
        c = ops.sum(x * y, axis=-1, keepdims=True)
        xw = ops.sum(x * w, axis=-1, keepdims=True)
        # b's quotient loses ~eps/t^3 to cancellation: use its Taylor series up to t^10
        # (truncation ~(t/pi)^12) on a wide interval instead.
        small = t < (1.0 if "float32" in str(t.dtype) else 0.3)
        ts = ops.where(small, ops.ones_like(t), t)
        sin = ops.maximum(ops.sin(ts), ops.zeros_like(t) + safe_eps(t.dtype))
        t2 = t * t
        series = 1 / 3 + t2 * (
            2 / 15 + t2 * (2 / 63 + t2 * (4 / 675 + t2 * (2 / 2079 + t2 * 2764 / 19348875)))
        )
        b = ops.where(small, series, (sin - ts * ops.cos(ts)) / sin**3)
        return self._theta_over_sin(ops, t) * (w - xw * x) - b * xw * (y - c * x)

    def cut_point(self, x: Array) -> Array:
        return -x

    def origin(self, like=None) -> Array:
        e = np.zeros(self.point_shape)
        e[0] = 1.0
        return _like(e, like)

    def _random(self, rng, n, scale):
        v = rng.standard_normal((n, self.n + 1))
        return v / np.linalg.norm(v, axis=-1, keepdims=True)

    def _manifold_error(self, x):
        return np.abs(np.linalg.norm(x, axis=-1) - 1.0)
