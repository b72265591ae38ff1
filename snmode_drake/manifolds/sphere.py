"""The unit sphere ``S^n`` in ``R^(n+1)``; ``S^3`` is the unit quaternions ``[w, x, y, z]``."""

from __future__ import annotations

import math

import numpy as np

from snmode_drake.backend import Array, get_ops, safe_eps
from snmode_drake.manifolds.base import Manifold, _like, _safe_sqrt

# tau^2 in `_log_parts` / `exp`: far below the square of any resolvable norm, above underflow.
_TAU2_64 = 1e-300
_TAU2_32 = 1e-37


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

    def _log_parts(self, ops, x, y):
        """``(theta/sin theta, v, theta^2, theta)`` with ``v = proj_x(y - x)``, so that
        ``|v| = sin theta`` and ``log_x(y) = theta/sin(theta) v``.

        ``v`` is formed from ``y - x``: exactly 0 at ``y = x``, free of the cancellation of
        ``y - <x,y> x``. ``theta = atan2(|v|, 1 + <x, y - x>)`` is accurate near 0 and near pi.
        ``|v|`` is taken as ``sqrt(|v|^2 + tau^2)`` with ``tau`` far below rounding (finite at
        ``v = 0``) and, in the quotient, floored near the antipode, so ``|log| <= theta`` and the
        gradients stay finite everywhere.
        """
        d = y - x
        xd = ops.sum(x * d, axis=-1, keepdims=True)
        v = d - xd * x
        tau2 = _TAU2_32 if "float32" in str(v.dtype) else _TAU2_64
        r = ops.sqrt(ops.sum(v * v, axis=-1, keepdims=True) + tau2)
        c = 1 + xd
        theta = ops.arctan2(r, c)
        # Past pi/2 the quotient theta / |v| blows up towards the antipode: floor |v| there.
        r_div = ops.where(c > 0, r, ops.maximum(r, ops.zeros_like(r) + safe_eps(r.dtype)))
        # theta^2 - tau^2: exactly 0 at v = 0 (theta = tau there), else unchanged.
        t2 = ops.maximum(theta * theta - tau2, ops.zeros_like(theta))
        return theta / r_div, v, t2, theta

    def exp(self, x: Array, u: Array) -> Array:
        ops = get_ops(x, u)
        tau2 = _TAU2_32 if "float32" in str(u.dtype) else _TAU2_64
        n = ops.sqrt(ops.sum(u * u, axis=-1, keepdims=True) + tau2)  # sin(n)/n: 1 at u = 0
        y = ops.cos(n) * x + (ops.sin(n) / n) * u
        # Renormalise: keeps solver iterates on the sphere to rounding error.
        return y / ops.sqrt(ops.sum(y * y, axis=-1, keepdims=True))

    def log(self, x: Array, y: Array) -> Array:
        ratio, v, _, _ = self._log_parts(get_ops(x, y), x, y)
        return ratio * v

    def log_sqdist(self, x: Array, y: Array):
        ratio, v, t2, _ = self._log_parts(get_ops(x, y), x, y)
        return ratio * v, t2[..., 0]

    def sqdist(self, x: Array, y: Array) -> Array:
        return self._log_parts(get_ops(x, y), x, y)[2][..., 0]

    def dist(self, x: Array, y: Array) -> Array:
        ops = get_ops(x, y)
        d = y - x
        xd = ops.sum(x * d, axis=-1, keepdims=True)
        v = d - xd * x
        return ops.arctan2(_safe_sqrt(ops, ops.sum(v * v, axis=-1)), 1 + xd[..., 0])

    def near_cut(self, x: Array, y: Array, tol: float) -> Array:
        # |x + y| (the chord to the antipode, ~ its distance): y within ~tol of -x.
        s = x + y
        return get_ops(s).sum(s * s, axis=-1) < tol * tol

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
        ratio, _, _, t = self._log_parts(ops, x, y)
        t2 = t * t
        c = ops.sum(x * y, axis=-1, keepdims=True)
        xw = ops.sum(x * w, axis=-1, keepdims=True)
        # b's quotient loses ~eps/t^3 to cancellation: use its Taylor series up to t^10
        # (truncation ~(t/pi)^12) on a wide interval instead.
        small = t < (1.0 if "float32" in str(t.dtype) else 0.3)
        ts = ops.where(small, ops.ones_like(t), t)
        sin = ops.maximum(ops.sin(ts), ops.zeros_like(t) + safe_eps(t.dtype))
        series = 1 / 3 + t2 * (
            2 / 15 + t2 * (2 / 63 + t2 * (4 / 675 + t2 * (2 / 2079 + t2 * 2764 / 19348875)))
        )
        b = ops.where(small, series, (sin - ts * ops.cos(ts)) / sin**3)
        return ratio * (w - xw * x) - b * xw * (y - c * x)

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
