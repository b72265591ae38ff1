"""The stable field at one point: the control loop's kernel, written once.

`field_at` evaluates ``f(x)`` at one point of a product of ``R^n`` and ``S^n`` (ICNN of depth
2, the default architecture) from the weights `SinglePoint` prepares once per model: the
arithmetic of `snmode_drake.runtime.field.stable_field_forward` on vectors. It is one function in
the subset of numpy that numba compiles: with the optional ``numba`` dependency (``pip install
'snmode-drake[fast]'``) `SinglePoint` runs it compiled (cached per machine), without numba the
same function runs as plain numpy. Both paths are tested in every run where numba is installed.

`field_at` checks its input's width and finiteness itself (ValueError), so no call reads past
the end of ``x``; `snmode_drake.runtime.Model.f_single` checks shape and dtype before it.
"""

from __future__ import annotations

import math
import types

import numpy as np

try:  # optional dependency
    import numba as _numba
except ImportError:  # pragma: no cover - exercised where numba is absent
    _numba = None

#: the message of the ValueError for a non-finite input, on both paths
NON_FINITE_MESSAGE = "x: contains non-finite values (nan or inf)"
#: the message of the ValueError for an input of the wrong width, on both paths
WIDTH_MESSAGE = "x: wrong width for this model"


def available() -> bool:
    """Whether the compiled path can be used (numba importable)."""
    return _numba is not None


def _softplus(p):
    return np.where(p > 40.0, p, np.log1p(np.exp(np.minimum(p, 40.0))))


def _sigmoid(p):
    return 0.5 * (1.0 + np.tanh(0.5 * p))


def convex_at(x, Wt, bt, h1, Wf, bf, U, u, width):
    """``C(F(x))`` at one point and what its gradient needs: ``(c, t, p0, p1)`` with ``t`` the
    first layers' activations of ``h`` and ``H`` stacked, ``p0``, ``p1`` the ICNN's
    pre-activations."""
    t = np.tanh(Wt @ x + bt)
    P = Wf @ np.concatenate((t[h1:], x)) + bf
    p0 = P[:width].copy()
    p1 = P[width : 2 * width] + U @ _softplus(p0)
    return float(u @ _softplus(p1) + P[-1]), t, p0, p1


def base_at(t, h1, hw, hb, Bo, bo):
    """``h(x)`` from the first layer's activations ``t`` (`convex_at`); the hidden layers of
    ``h`` (``hw`` ``(layers, width, width)``, ``hb``) are equally wide."""
    a = t[:h1].copy()
    for layer in range(hw.shape[0]):
        a = np.tanh(hw[layer] @ a + hb[layer])
    return Bo @ a + bo


def field_at(
    x,
    Wt,
    bt,
    h1,
    hw,
    hb,
    Bo,
    bo,
    h_e,
    Wf,
    bf,
    U,
    u,
    C_e,
    A1,
    width,
    alpha,
    eps,
    dr,
    tiny,
    xe,
    sph,
    euc,
    cut_tol2,
):
    """``f(x)`` at one point ``x`` (ambient vector, float64, C-contiguous): the projection of
    ``g = proj(h(x) - h(x_e))`` that makes ``grad V . f <= -alpha V``; zero on the cut locus
    of ``x_e`` on a sphere part. ``sph`` / ``euc`` ``(k, 2)`` int64 arrays: the ``[start,
    stop)`` columns of the sphere and Euclidean parts. ValueError for a width other than
    ``x_e``'s or a non-finite entry."""
    m = x.shape[0]
    if m != xe.shape[0]:
        raise ValueError(WIDTH_MESSAGE)
    if not np.isfinite(x).all():
        raise ValueError(NON_FINITE_MESSAGE)
    c, t, p0, p1 = convex_at(x, Wt, bt, h1, Wf, bf, U, u, width)
    r = base_at(t, h1, hw, hb, Bo, bo) - h_e
    aH = t[h1:]
    nH = aH.shape[0]
    # grad of C(F(x)): the hand-written backward, on vectors
    d1 = u * _sigmoid(p1)
    d0 = (d1 @ U) * _sigmoid(p0)
    gy = np.concatenate((d0, d1)) @ Wf[:-1] + Wf[-1]
    e = gy[nH:] + (gy[:nH] * (1.0 - aH * aH)) @ A1
    zc = c - C_e
    zcl = min(max(zc, 0.0), dr)
    V = zcl * zcl / (2.0 * dr) + max(zc - dr, 0.0)
    q = (zcl / dr) * e
    g = r.copy()
    G = q.copy()
    two_eps = 2.0 * eps
    for k in range(euc.shape[0]):
        lo, hi = euc[k, 0], euc[k, 1]
        dlt = xe[lo:hi] - x[lo:hi]
        V += eps * float(dlt @ dlt)
        G[lo:hi] = q[lo:hi] - two_eps * dlt
    for k in range(sph.shape[0]):
        lo, hi = sph[k, 0], sph[k, 1]
        xs = x[lo:hi]
        sm = xs + xe[lo:hi]
        if float(sm @ sm) < cut_tol2:  # on the cut locus of x_e: f = 0
            return np.zeros(m)
        rs, qs = r[lo:hi], q[lo:hi]
        g[lo:hi] = rs - float(xs @ rs) * xs
        dlt = xe[lo:hi] - xs
        xd = float(xs @ dlt)
        v = dlt - xd * xs
        rr = math.sqrt(float(v @ v) + 1e-300)
        cc = 1.0 + xd
        theta = math.atan2(rr, cc)
        V += eps * max(theta * theta - 1e-300, 0.0)
        ratio = theta / (rr if cc > 0 else max(rr, 1e-12))
        G[lo:hi] = (qs - float(xs @ qs) * xs) - (two_eps * ratio) * v
    kk = max(float(G @ g) + alpha * V, 0.0) / (float(G @ G) + tiny)
    return g - kk * G


def exp_at(x, u, spheres):
    """``exp_x(u)`` at one point of a product of ``R^n`` and ``S^n`` (ambient vectors): ``x + u``
    on the Euclidean parts, ``cos|u| x + sin|u| / |u| u`` renormalised on each sphere part
    (``spheres``: their slices), as `snmode_drake.manifolds.Sphere.exp` computes it, without
    the manifold layer's per-call dispatch."""
    y = x + u
    for s in spheres:
        us = u[s]
        n = math.sqrt(float(us @ us) + 1e-300)  # sin(n)/n: 1 at u = 0
        ys = math.cos(n) * x[s] + (math.sin(n) / n) * us
        y[s] = ys / math.sqrt(float(ys @ ys))
    return y


_COMPILED: dict | None = None
#: the functions of this module that `field_at` calls, compiled together with it
_KERNEL = ("_softplus", "_sigmoid", "convex_at", "base_at", "field_at")


def compiled_kernel() -> dict:
    """``{name: numba dispatcher}`` of `_KERNEL`: copies of these functions that see each
    other's compiled versions (the module's own stay plain numpy). Compiled at the first call
    of each (machine code cached on disk)."""
    global _COMPILED
    if _COMPILED is None:
        ns = dict(globals())
        for name in _KERNEL:
            f = globals()[name]
            copy = types.FunctionType(f.__code__, ns, name, f.__defaults__, f.__closure__)
            copy.__qualname__ = f.__qualname__
            ns[name] = _numba.njit(cache=True)(copy)
        _COMPILED = {name: ns[name] for name in _KERNEL}
    return _COMPILED


def supports(model) -> bool:
    """Whether ``model`` (a `snmode_drake.runtime.Model`) has this path: a product of ``R^n``
    and ``S^n`` with an ICNN of depth 2."""
    kinds = model._info[0]
    return (
        kinds is not None
        and all(kind in "RS" for kind, _ in kinds)
        and model.config["icnn_depth"] == 2
    )


class SinglePoint:
    """``x -> f(x)`` at one point of ``model`` (see `supports`) through `field_at`, compiled
    (``compiled=True``, needs `available`) or plain numpy. Everything that does not depend on
    the point (``h(x_e)``, ``C(F(x_e))``, contiguous weight blocks) is computed once, by the
    same path as every later call, so ``f(x_e) = 0`` exactly."""

    def __init__(self, model, compiled: bool = False):
        if compiled and not available():
            raise RuntimeError("the compiled single-point path needs numba")
        Wf, bf, u, Us, Wt, bt, hp = model._weights
        kinds, alpha, eps, dr, mk, width, tiny, _ = model._info
        nH = Wf.shape[1] - model.manifold.ambient_size
        h1 = Wt.shape[0] - nH
        hidden = [(hp[2 * i], hp[2 * i + 1]) for i in range(len(hp) // 2 - 1)]
        c = np.ascontiguousarray
        hw = c(np.array([B for B, _ in hidden]).reshape(len(hidden), h1, h1))
        hb = c(np.array([b for _, b in hidden]).reshape(len(hidden), h1))
        Wt, bt, Bo, bo = c(Wt), c(bt), c(hp[-2]), c(hp[-1])
        Wf, bf, U, u = c(Wf), c(bf), c(Us[0]), c(u)
        xe = c(model._xe_flat)
        self.compiled = compiled
        fns = compiled_kernel() if compiled else globals()
        c_e, t_e, _, _ = fns["convex_at"](xe, Wt, bt, h1, Wf, bf, U, u, int(width))
        h_e = np.zeros(Bo.shape[0]) if mk else fns["base_at"](t_e, h1, hw, hb, Bo, bo)
        spans = [(k, s.start, s.stop) for k, s in kinds]
        self._fn = fns["field_at"]
        self._args = (
            Wt,
            bt,
            h1,
            hw,
            hb,
            Bo,
            bo,
            c(h_e),
            Wf,
            bf,
            U,
            u,
            float(c_e),
            c(Wt[h1:]),
            int(width),
            float(alpha),
            float(eps),
            float(dr),
            float(tiny),
            xe,
            np.array([[a, b] for k, a, b in spans if k == "S"], dtype=np.int64).reshape(-1, 2),
            np.array([[a, b] for k, a, b in spans if k == "R"], dtype=np.int64).reshape(-1, 2),
            (float(np.finfo(np.float64).eps) ** 0.5) ** 2,
        )

    def __call__(self, x):
        return self._fn(x, *self._args)
