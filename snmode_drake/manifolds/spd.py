"""Symmetric positive-definite matrices ``SPD(n)`` with the affine-invariant metric."""

from __future__ import annotations

import math

import numpy as np

from snmode_drake.backend import Array, get_ops
from snmode_drake.manifolds.base import Manifold, _like


def _psi_coefficients(k: int) -> np.ndarray:
    """Taylor coefficients ``c_j`` of ``psi(d) = (d/2) / sinh(d/2) = sum_j c_j d^(2j)``, by
    inverting the series of ``sinh(d/2) / (d/2) = sum_j d^(2j) / (4^j (2j+1)!)``."""
    s = np.array([1.0 / (4.0**j * math.factorial(2 * j + 1)) for j in range(k)])
    c = np.zeros(k)
    c[0] = 1.0
    for j in range(1, k):
        c[j] = -np.dot(s[1 : j + 1], c[j - 1 :: -1][:j])
    return c


# 17 terms: truncation ~ (spread / 2 pi)^34, below 1e-13 for eigenvalue spreads of the whitened
# tangent up to 2.5 (the DC chart radius 1.0 keeps the spread below 2).
_PSI = tuple(float(c) for c in _psi_coefficients(17))


def _sym(ops, a):
    return 0.5 * (a + ops.mT(a))


class SPD(Manifold):
    """``SPD(n)``: points are ``(..., n, n)`` symmetric positive-definite matrices, tangent
    vectors symmetric matrices, ``<U, W>_S = tr(S^-1 U S^-1 W)``.

    Every map is written with a Cholesky factor ``S = L L^T`` (``exp_S(U) = L expm(L^-1 U L^-T)
    L^T`` and likewise for ``log``; any square root of ``S`` gives the same maps) and symmetric
    eigendecompositions whose torch backward stays finite at repeated eigenvalues, e.g. at
    ``S = x_e``.
    """

    chart_radius = 1.0
    _off_manifold_hint = "asymmetry, or an eigenvalue <= 0"

    def __init__(self, n: int):
        if int(n) != n or n < 1:
            raise ValueError(f"SPD: matrix size must be a positive integer, got {n!r}")
        self.n = int(n)
        self.name = f"SPD{self.n}"
        self.point_shape = (self.n, self.n)
        self.dim = self.n * (self.n + 1) // 2

    @staticmethod
    def _whiten(ops, L, Y):
        """``L^-1 Y L^-T`` for symmetric ``Y`` (symmetrised against rounding)."""
        A = ops.solve(L, Y)
        return _sym(ops, ops.solve(L, ops.mT(A)))

    def exp(self, x: Array, u: Array) -> Array:
        # S + L expm1(L^-1 U L^-T) L^T: exactly S at U = 0, no cancellation for small U; under
        # torch one autograd node with a closed-form backward (`backend.spd_exp_backward`).
        return get_ops(x, u).spd_exp(x, u)

    def log(self, x: Array, y: Array) -> Array:
        ops = get_ops(x, y)
        L = ops.cholesky(x)
        # logm(L^-1 Y L^-T) = log1p of the whitened difference: exactly 0 at Y = S.
        G = ops.sym_fn(self._whiten(ops, L, y - x), "log1p")
        return _sym(ops, L @ G @ ops.mT(L))

    def log_sqdist(self, x: Array, y: Array):
        ops = get_ops(x, y)
        L = ops.cholesky(x)
        G = ops.sym_fn(self._whiten(ops, L, y - x), "log1p")
        return _sym(ops, L @ G @ ops.mT(L)), ops.sum(ops.sum(G * G, axis=-1), axis=-1)

    def sqdist(self, x: Array, y: Array) -> Array:
        ops = get_ops(x, y)
        G = ops.sym_fn(self._whiten(ops, ops.cholesky(x), y - x), "log1p")
        return ops.sum(ops.sum(G * G, axis=-1), axis=-1)

    def inner(self, x: Array, u: Array, v: Array) -> Array:
        ops = get_ops(x, u, v)
        L = ops.cholesky(x)
        return ops.sum(ops.sum(self._whiten(ops, L, u) * self._whiten(ops, L, v), axis=-1), axis=-1)

    def proj(self, x: Array, v: Array) -> Array:
        return _sym(get_ops(v), v)

    def egrad2rgrad(self, x: Array, g: Array) -> Array:
        ops = get_ops(x, g)
        return _sym(ops, x @ _sym(ops, g) @ x)

    def projx(self, x: Array) -> Array:
        """Symmetrise and floor the eigenvalues at ``1e-12`` times the largest."""
        ops = get_ops(x)
        w, Q = ops.eigh(_sym(ops, x))
        floor = 1e-12 * ops.maximum(ops.abs(w[..., -1:]), ops.ones_like(w[..., -1:]) * 1e-300)
        w = ops.maximum(w, floor)
        return _sym(ops, (Q * w[..., None, :]) @ ops.mT(Q))

    def dlog(self, x: Array, y: Array, w: Array) -> Array:
        return self.dexpinv(x, self.log(x, y), w)

    def dexpinv(self, x: Array, v: Array, w: Array) -> Array:
        # With Z = R^-1 v R^-1 and E = R^-1 w R^-1 (R = x^1/2), in the eigenbasis of Z
        # dlogm(e^Z)[E]_ij = E_ij (mu_i - mu_j) / (e^mu_i - e^mu_j)
        #                  = e^(-(mu_i + mu_j)/2) psi(mu_i - mu_j) E_ij,  psi(d) = (d/2)/sinh(d/2),
        # i.e. e^(-Z/2) psi(ad_Z)[E] e^(-Z/2): a polynomial in Z (Horner in ad_Z^2) and one
        # matrix exponential, smooth and differentiable at repeated eigenvalues (chart centre).
        # Under torch one autograd node with a hand-written backward (`backend`).
        return get_ops(x, v, w).spd_dexpinv(x, v, w, _PSI)

    # --- the same two maps in ordinary array operations (autograd through every step): the
    # references the one-node versions are tested and benchmarked against
    def exp_reference(self, x: Array, u: Array) -> Array:
        """`exp` composed of Cholesky whitening and the spectral ``expm1``."""
        ops = get_ops(x, u)
        L = ops.cholesky(x)
        E = ops.sym_fn(self._whiten(ops, L, u), "expm1")
        return _sym(ops, x + L @ E @ ops.mT(L))

    def dexpinv_reference(self, x: Array, v: Array, w: Array) -> Array:
        """`dexpinv` composed of Cholesky whitening, Horner in ``ad_Z^2`` and the spectral
        ``exp``."""
        ops = get_ops(x, v, w)
        L = ops.cholesky(x)
        Z, E = self._whiten(ops, L, v), self._whiten(ops, L, w)
        P = _PSI[-1] * E
        for c in _PSI[-2::-1]:
            A = Z @ P - P @ Z
            P = c * E + (Z @ A - A @ Z)
        H = ops.sym_fn(-0.5 * Z, "exp")
        return _sym(ops, L @ H @ P @ H @ ops.mT(L))

    def origin(self, like=None) -> Array:
        return _like(np.eye(self.n), like)

    def _random(self, rng, n, scale):
        g = rng.standard_normal((n, self.n, self.n)) * scale
        w, Q = np.linalg.eigh(0.5 * (g + np.swapaxes(g, -1, -2)))
        return (Q * np.exp(w)[..., None, :]) @ np.swapaxes(Q, -1, -2)

    def _manifold_error(self, x):
        asym = np.max(np.abs(x - np.swapaxes(x, -1, -2)), axis=(-1, -2))
        w = np.linalg.eigvalsh(0.5 * (x + np.swapaxes(x, -1, -2)))
        return np.where(w[..., 0] > 0, asym, math.inf)
