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


def _tanh(z):
    # sign(z) (1 - E) / (1 + E), E = exp(-2|z|), as `snmode_drake.elementwise.tanh`: one
    # exponential instead of a tanh call per entry
    E = np.exp(-2.0 * np.abs(z))
    return np.copysign((1.0 - E) / (1.0 + E), z)


def _softplus_sigmoid(p):
    # softplus and sigmoid from one exponential, as `snmode_drake.elementwise`
    e = np.exp(-np.abs(p))
    return np.maximum(p, 0.0) + np.log1p(e), np.where(p >= 0.0, 1.0, e) / (1.0 + e)


def _tanh_loop(z):
    # `_tanh` entry by entry: the compiled kernel's version (one allocation, no temporaries)
    out = np.empty(z.shape[0])
    for i in range(z.shape[0]):
        E = math.exp(-2.0 * abs(z[i]))
        out[i] = math.copysign((1.0 - E) / (1.0 + E), z[i])
    return out


def _softplus_sigmoid_loop(p):
    # `_softplus_sigmoid` entry by entry: the compiled kernel's version
    z = np.empty(p.shape[0])
    s = np.empty(p.shape[0])
    for i in range(p.shape[0]):
        v = p[i]
        e = math.exp(-abs(v))
        z[i] = max(v, 0.0) + math.log1p(e)
        s[i] = (1.0 if v >= 0.0 else e) / (1.0 + e)
    return z, s


#: positions in the layout vector ``ix`` of `SinglePoint` (sizes, then offsets into ``w``)
_M, _H1, _NH, _WIDTH, _LAYERS = 0, 1, 2, 3, 4
_O_WT, _O_BT, _O_HW, _O_HB, _O_BO, _O_BOB, _O_HE, _O_WF, _O_BF, _O_U, _O_UV, _O_XE, _O_SC = range(
    5, 18
)
_N_SPH, _N_EUC, _SPANS = 18, 19, 20


def field_at(x, w, ix):
    """``f(x)`` at one point ``x`` (ambient vector, float64, C-contiguous): the projection of
    ``g = proj(h(x) - h(x_e))`` that makes ``grad V . f <= -alpha V``; zero on the cut locus
    of ``x_e`` on a sphere part. ``w``: every weight and constant in one float64 vector,
    ``ix``: the layout (`SinglePoint`). ValueError for a width other than ``x_e``'s or a
    non-finite entry."""
    m, h1, nH, width = ix[_M], ix[_H1], ix[_NH], ix[_WIDTH]
    if x.shape[0] != m:
        raise ValueError(WIDTH_MESSAGE)
    if not np.isfinite(x).all():
        raise ValueError(NON_FINITE_MESSAGE)
    nt = h1 + nH
    ny = nH + m
    o = ix[_O_WT]
    Wt = w[o : o + nt * m].reshape(nt, m)
    o = ix[_O_BT]
    t = _tanh(np.dot(Wt, x) + w[o : o + nt])
    # the base network h
    a = t[:h1].copy()
    for layer in range(ix[_LAYERS]):
        o, ob = ix[_O_HW] + layer * h1 * h1, ix[_O_HB] + layer * h1
        a = _tanh(np.dot(w[o : o + h1 * h1].reshape(h1, h1), a) + w[ob : ob + h1])
    o, ob = ix[_O_BO], ix[_O_BOB]
    r = np.dot(w[o : o + m * h1].reshape(m, h1), a) + w[ob : ob + m] - w[ix[_O_HE] : ix[_O_HE] + m]
    # the convex part C(F(x)) on y = [tanh(A_1 x + c_1), x] and its gradient
    y = np.empty(ny)
    y[:nH] = t[h1:]
    y[nH:] = x
    o, ob = ix[_O_WF], ix[_O_BF]
    nP = 2 * width + 1
    Wf = w[o : o + nP * ny].reshape(nP, ny)
    P = np.dot(Wf, y) + w[ob : ob + nP]
    o = ix[_O_U]
    U = w[o : o + width * width].reshape(width, width)
    u = w[ix[_O_UV] : ix[_O_UV] + width]
    z0, s0 = _softplus_sigmoid(P[:width])
    p1 = P[width : 2 * width] + np.dot(U, z0)
    z1, s1 = _softplus_sigmoid(p1)
    sc = ix[_O_SC]
    C_e, alpha, eps, dr, tiny, cut_tol2 = (
        w[sc],
        w[sc + 1],
        w[sc + 2],
        w[sc + 3],
        w[sc + 4],
        w[sc + 5],
    )
    c = float(np.dot(u, z1)) + P[nP - 1]
    d1 = u * s1
    d0 = np.dot(d1, U) * s0
    dd = np.empty(2 * width)
    dd[:width] = d0
    dd[width:] = d1
    gy = np.dot(dd, Wf[: nP - 1]) + Wf[nP - 1]
    aH = t[h1:]
    A1 = Wt[h1:]
    e = gy[nH:] + np.dot(gy[:nH] * (1.0 - aH * aH), A1)
    xe = w[ix[_O_XE] : ix[_O_XE] + m]
    zc = c - C_e
    zcl = min(max(zc, 0.0), dr)
    V = zcl * zcl / (2.0 * dr) + max(zc - dr, 0.0)
    q = (zcl / dr) * e
    g = r.copy()
    G = q.copy()
    two_eps = 2.0 * eps
    n_sph = ix[_N_SPH]
    for k in range(ix[_N_EUC]):
        lo, hi = ix[_SPANS + 2 * (n_sph + k)], ix[_SPANS + 2 * (n_sph + k) + 1]
        dlt = xe[lo:hi] - x[lo:hi]
        V += eps * float(np.dot(dlt, dlt))
        G[lo:hi] = q[lo:hi] - two_eps * dlt
    for k in range(n_sph):
        lo, hi = ix[_SPANS + 2 * k], ix[_SPANS + 2 * k + 1]
        xs = x[lo:hi]
        sm = xs + xe[lo:hi]
        if float(np.dot(sm, sm)) < cut_tol2:  # on the cut locus of x_e: f = 0
            return np.zeros(m)
        rs, qs = r[lo:hi], q[lo:hi]
        g[lo:hi] = rs - float(np.dot(xs, rs)) * xs
        dlt = xe[lo:hi] - xs
        xd = float(np.dot(xs, dlt))
        v = dlt - xd * xs
        rr = math.sqrt(float(np.dot(v, v)) + 1e-300)
        cc = 1.0 + xd
        theta = math.atan2(rr, cc)
        V += eps * max(theta * theta - 1e-300, 0.0)
        ratio = theta / (rr if cc > 0 else max(rr, 1e-12))
        G[lo:hi] = (qs - float(np.dot(xs, qs)) * xs) - (two_eps * ratio) * v
    kk = max(float(np.dot(G, g)) + alpha * V, 0.0) / (float(np.dot(G, G)) + tiny)
    return g - kk * G


def convex_at(x, w, ix):
    """``C(F(x))`` at one point: what `SinglePoint` needs at ``x_e`` (``C(F(x_e))``)."""
    m, h1, nH, width = ix[_M], ix[_H1], ix[_NH], ix[_WIDTH]
    nt, ny, nP = h1 + nH, nH + m, 2 * width + 1
    o = ix[_O_WT]
    t = _tanh(np.dot(w[o : o + nt * m].reshape(nt, m), x) + w[ix[_O_BT] : ix[_O_BT] + nt])
    y = np.empty(ny)
    y[:nH] = t[h1:]
    y[nH:] = x
    o = ix[_O_WF]
    P = np.dot(w[o : o + nP * ny].reshape(nP, ny), y) + w[ix[_O_BF] : ix[_O_BF] + nP]
    o = ix[_O_U]
    z0 = _softplus_sigmoid(P[:width])[0]
    z1 = _softplus_sigmoid(
        P[width : 2 * width] + np.dot(w[o : o + width * width].reshape(width, width), z0)
    )[0]
    return float(np.dot(w[ix[_O_UV] : ix[_O_UV] + width], z1)) + P[nP - 1]


def base_at(x, w, ix):
    """``h(x)`` at one point: what `SinglePoint` needs at ``x_e`` (``h(x_e)``)."""
    m, h1, nH = ix[_M], ix[_H1], ix[_NH]
    nt = h1 + nH
    o = ix[_O_WT]
    t = _tanh(np.dot(w[o : o + nt * m].reshape(nt, m), x) + w[ix[_O_BT] : ix[_O_BT] + nt])
    a = t[:h1].copy()
    for layer in range(ix[_LAYERS]):
        o, ob = ix[_O_HW] + layer * h1 * h1, ix[_O_HB] + layer * h1
        a = _tanh(np.dot(w[o : o + h1 * h1].reshape(h1, h1), a) + w[ob : ob + h1])
    o, ob = ix[_O_BO], ix[_O_BOB]
    return np.dot(w[o : o + m * h1].reshape(m, h1), a) + w[ob : ob + m]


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
_KERNEL = ("_tanh", "_softplus_sigmoid", "convex_at", "base_at", "field_at")
#: the compiled kernel's elementwise helpers: the same formulas as loops (numba allocates an
#: array per vector operation; numpy runs loops in Python)
_LOOPS = {"_tanh": "_tanh_loop", "_softplus_sigmoid": "_softplus_sigmoid_loop"}


def compiled_kernel() -> dict:
    """``{name: numba dispatcher}`` of `_KERNEL`: copies of these functions that see each
    other's compiled versions (the module's own stay plain numpy). Compiled at the first call
    of each (machine code cached on disk)."""
    global _COMPILED
    if _COMPILED is None:
        ns = dict(globals())
        for name in _KERNEL:
            f = globals()[_LOOPS.get(name, name)]
            copy = types.FunctionType(f.__code__, ns, name, f.__defaults__, f.__closure__)
            copy.__qualname__ = f.__qualname__
            ns[name] = _numba.njit(cache=True)(copy)
        _COMPILED = {name: ns[name] for name in _KERNEL}
    return _COMPILED


def supports(model) -> bool:
    """Whether ``model`` (a `snmode_drake.runtime.Model`) has this path: a product of ``R^n``
    and ``S^n`` with an ICNN of depth 2 and the ambient base field (no ``body_frame``)."""
    kinds = model._info[0]
    return (
        kinds is not None
        and all(kind in "RS" for kind, _ in kinds)
        and model.config["icnn_depth"] == 2
        and not model.config.get("body_frame", False)
    )


class SinglePoint:
    """``x -> f(x)`` at one point of ``model`` (see `supports`) through `field_at`, compiled
    (``compiled=True``, needs `available`) or plain numpy. Every weight and constant is packed
    once into one float64 vector ``w`` with an int64 layout ``ix`` (three arguments per call);
    ``h(x_e)`` and ``C(F(x_e))`` are computed by the same path as every later call, so
    ``f(x_e) = 0`` exactly."""

    def __init__(self, model, compiled: bool = False):
        if compiled and not available():
            raise RuntimeError("the compiled single-point path needs numba")
        Wf, bf, u, Us, Wt, bt, hp = model._weights
        kinds, alpha, eps, dr, mk, width, tiny = model._info[:7]
        m = model.manifold.ambient_size
        nH = Wf.shape[1] - m
        h1 = Wt.shape[0] - nH
        hidden = [(hp[2 * i], hp[2 * i + 1]) for i in range(len(hp) // 2 - 1)]
        xe = np.asarray(model._xe_flat, dtype=np.float64)
        blocks = {
            _O_WT: Wt,
            _O_BT: bt,
            _O_HW: np.array([B for B, _ in hidden]).reshape(-1),
            _O_HB: np.array([b for _, b in hidden]).reshape(-1),
            _O_BO: hp[-2],
            _O_BOB: hp[-1],
            _O_HE: np.zeros(m),  # h(x_e), below
            _O_WF: Wf,
            _O_BF: bf,
            _O_U: Us[0],
            _O_UV: u,
            _O_XE: xe,
            _O_SC: np.zeros(6),  # C(F(x_e)), alpha, eps, rehu_d, tiny, cut tolerance^2
        }
        spans = [(k, s.start, s.stop) for k, s in kinds]
        sph = [(a, b) for k, a, b in spans if k == "S"]
        euc = [(a, b) for k, a, b in spans if k == "R"]
        ix = np.zeros(_SPANS + 2 * len(spans), dtype=np.int64)
        ix[[_M, _H1, _NH, _WIDTH, _LAYERS]] = (m, h1, nH, int(width), len(hidden))
        ix[_N_SPH], ix[_N_EUC] = len(sph), len(euc)
        ix[_SPANS:] = np.array(sph + euc, dtype=np.int64).reshape(-1)
        pieces, at = [], 0
        for key, arr in blocks.items():
            a = np.ascontiguousarray(arr, dtype=np.float64).reshape(-1)
            ix[key] = at
            pieces.append(a)
            at += a.size
        w = np.concatenate(pieces)
        self.compiled = compiled
        fns = compiled_kernel() if compiled else globals()
        sc = ix[_O_SC]
        w[sc + 1 : sc + 6] = (
            alpha,
            eps,
            dr,
            tiny,
            (float(np.finfo(np.float64).eps) ** 0.5) ** 2,
        )
        w[sc] = fns["convex_at"](xe, w, ix)
        if not mk:
            w[ix[_O_HE] : ix[_O_HE] + m] = fns["base_at"](xe, w, ix)
        self._fn = fns["field_at"]
        self._w, self._ix = w, ix

    def __call__(self, x):
        return self._fn(x, self._w, self._ix)
