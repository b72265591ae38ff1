"""Compiled single-point evaluation of the stable field (optional: needs ``numba``).

The control loop evaluates ``f`` at one point per tick. In numpy that is ~70 library calls on
vectors of 4–128 numbers, and their fixed cost (~50 µs) is the whole time. With the optional
``numba`` dependency (``pip install 'snmode-drake[fast]'``) `Model.f_single` runs this kernel
instead: the same arithmetic as `snmode_drake.runtime._SinglePoint` as explicit loops, compiled
once per machine (cached) and called in a few microseconds. Without numba, `available()` is
False and the numpy path is used. The kernel checks its input's width and finiteness itself
(ValueError), so no call reads past the end of ``x``; `Model.f_single` checks shape and dtype
before it.
"""

from __future__ import annotations

import math

import numpy as np

try:  # optional dependency
    import numba as _numba
except ImportError:  # pragma: no cover - exercised where numba is absent
    _numba = None


def available() -> bool:
    """Whether the compiled kernel can be used (numba importable)."""
    return _numba is not None


def _softplus(p):
    return p if p > 40.0 else math.log1p(math.exp(p))


def _sigmoid(p):
    return 0.5 * (1.0 + math.tanh(0.5 * p))


def _trunk(x, Wt, bt):
    nt, m = Wt.shape
    t = np.empty(nt)
    for i in range(nt):
        acc = bt[i]
        for j in range(m):
            acc += Wt[i, j] * x[j]
        t[i] = math.tanh(acc)
    return t


def _hnet(t, h1, hidden_W, hidden_b, n_hidden, Bo, bo):
    a = t[:h1].copy()
    for layer in range(n_hidden):
        W = hidden_W[layer]  # (n_hidden, width, width): all hidden layers of h are equally wide
        b = hidden_b[layer]
        nxt = np.empty(W.shape[0])
        for i in range(W.shape[0]):
            acc = b[i]
            for j in range(W.shape[1]):
                acc += W[i, j] * a[j]
            nxt[i] = math.tanh(acc)
        a = nxt
    out = np.empty(Bo.shape[0])
    for i in range(Bo.shape[0]):
        acc = bo[i]
        for j in range(a.shape[0]):
            acc += Bo[i, j] * a[j]
        out[i] = acc
    return out


def _convex(x, t, h1, nH, Wf, bf, U, u, width):
    """``C(F(x))`` and the pre-activations ``(c, P, z0, p1)``."""
    m = x.shape[0]
    nP = Wf.shape[0]
    P = np.empty(nP)
    for i in range(nP):
        acc = bf[i]
        for j in range(nH):
            acc += Wf[i, j] * t[h1 + j]
        for j in range(m):
            acc += Wf[i, nH + j] * x[j]
        P[i] = acc
    z0 = np.empty(width)
    for i in range(width):
        z0[i] = _softplus(P[i])
    c = P[nP - 1]
    p1 = np.empty(width)
    for i in range(width):
        acc = P[width + i]
        for j in range(width):
            acc += U[i, j] * z0[j]
        p1[i] = acc
        c += u[i] * _softplus(acc)
    return c, P, p1


def _kernel(
    x,
    Wt,
    bt,
    h1,
    hidden_W,
    hidden_b,
    n_hidden,
    Bo,
    bo,
    h_e,
    Wf,
    bf,
    U,
    u,
    C_e,
    A1,
    nH,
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
    m = x.shape[0]
    if m != xe.shape[0]:  # the caller checks; never index past x
        raise ValueError("x: wrong width for this model")
    for i in range(m):
        if not math.isfinite(x[i]):
            raise ValueError("x: contains non-finite values (nan or inf)")
    t = _trunk(x, Wt, bt)
    hout = _hnet(t, h1, hidden_W, hidden_b, n_hidden, Bo, bo)
    r = hout - h_e
    c, P, p1 = _convex(x, t, h1, nH, Wf, bf, U, u, width)
    nP = Wf.shape[0]
    s0 = np.empty(width)
    d1 = np.empty(width)
    for i in range(width):
        s0[i] = _sigmoid(P[i])
        d1[i] = u[i] * _sigmoid(p1[i])
    d0 = np.zeros(width)
    for i in range(width):  # row-wise, so the inner loop runs along memory
        di = d1[i]
        for j in range(width):
            d0[j] += di * U[i, j]
    for j in range(width):
        d0[j] *= s0[j]
    # gy = [d0, d1] W[:-1] + W[-1]  (columns: aH then x)
    ncol = nH + m
    gy = Wf[nP - 1].copy()
    for i in range(width):
        a0 = d0[i]
        a1 = d1[i]
        for k in range(ncol):
            gy[k] += a0 * Wf[i, k] + a1 * Wf[width + i, k]
    e = gy[nH:].copy()
    for j in range(nH):
        th = t[h1 + j]
        gj = gy[j] * (1.0 - th * th)
        for k in range(m):
            e[k] += gj * A1[j, k]
    zc = c - C_e
    zcl = min(max(zc, 0.0), dr)
    V = zcl * zcl / (2.0 * dr) + max(zc - dr, 0.0)
    ds = zcl / dr
    g = r.copy()
    G = np.empty(m)
    for i in range(m):
        G[i] = ds * e[i]
    for k in range(euc.shape[0]):
        for i in range(euc[k, 0], euc[k, 1]):
            dlt = xe[i] - x[i]
            V += eps * dlt * dlt
            G[i] -= 2.0 * eps * dlt
    for k in range(sph.shape[0]):
        lo, hi = sph[k, 0], sph[k, 1]
        sm2 = 0.0
        xr = 0.0
        xq = 0.0
        xd = 0.0
        for i in range(lo, hi):
            sm = x[i] + xe[i]
            sm2 += sm * sm
            xr += x[i] * r[i]
            xq += x[i] * G[i]
            xd += x[i] * (xe[i] - x[i])
        if sm2 < cut_tol2:
            return np.zeros(m)
        vv = 0.0
        for i in range(lo, hi):
            vi = (xe[i] - x[i]) - xd * x[i]
            vv += vi * vi
        rr = math.sqrt(vv + 1e-300)
        cc = 1.0 + xd
        theta = math.atan2(rr, cc)
        V += eps * max(theta * theta - 1e-300, 0.0)
        ratio = theta / (rr if cc > 0 else max(rr, 1e-12))
        for i in range(lo, hi):
            g[i] = r[i] - xr * x[i]
            vi = (xe[i] - x[i]) - xd * x[i]
            G[i] = (G[i] - xq * x[i]) - 2.0 * eps * ratio * vi
    Gg = 0.0
    GG = 0.0
    for i in range(m):
        Gg += G[i] * g[i]
        GG += G[i] * G[i]
    kk = max(Gg + alpha * V, 0.0) / (GG + tiny)
    out = np.empty(m)
    for i in range(m):
        out[i] = g[i] - kk * G[i]
    return out


if _numba is not None:
    _softplus = _numba.njit(cache=True, fastmath=False)(_softplus)
    _sigmoid = _numba.njit(cache=True, fastmath=False)(_sigmoid)
    # reassociation and fused multiply-add let LLVM vectorise the dot products (results move
    # by rounding only); no finite-math assumptions.
    _fm = {"reassoc", "contract"}
    _trunk = _numba.njit(cache=True, fastmath=_fm)(_trunk)
    _hnet = _numba.njit(cache=True, fastmath=_fm)(_hnet)
    _convex = _numba.njit(cache=True, fastmath=_fm)(_convex)
    _kernel = _numba.njit(cache=True, fastmath=_fm)(_kernel)


class CompiledField:
    """``x -> f(x)`` at one point through the compiled kernel (see `available`)."""

    def __init__(self, sp):
        self.args_head = (np.ascontiguousarray(sp.Wt), np.ascontiguousarray(sp.bt), sp.h1)
        w = sp.h1
        hw = np.array([B for B, _ in sp.hidden]).reshape(len(sp.hidden), w, w)
        hb = np.array([b for _, b in sp.hidden]).reshape(len(sp.hidden), w)
        Bo, bo = np.ascontiguousarray(sp.Bo), np.ascontiguousarray(sp.bo)
        Wf, bf = np.ascontiguousarray(sp.Wf), np.ascontiguousarray(sp.bf)
        U, u = np.ascontiguousarray(sp.U), np.ascontiguousarray(sp.u)
        xe = np.ascontiguousarray(sp.xe)
        # h(x_e) and C(F(x_e)) by the same compiled code as every later call: f(x_e) = 0 exactly
        t_e = _trunk(xe, *self.args_head[:2])
        h_e = np.zeros(Bo.shape[0]) if sp.mk else _hnet(t_e, sp.h1, hw, hb, len(sp.hidden), Bo, bo)
        C_e = _convex(xe, t_e, sp.h1, int(sp.nH), Wf, bf, U, u, int(sp.width))[0]
        self.args_tail = (
            hw,
            hb,
            len(sp.hidden),
            Bo,
            bo,
            h_e,
            Wf,
            bf,
            U,
            u,
            float(C_e),
            np.ascontiguousarray(sp.A1),
            int(sp.nH),
            int(sp.width),
            float(sp.alpha),
            float(sp.eps),
            float(sp.dr),
            float(sp.tiny),
            xe,
            np.array([[s.start, s.stop] for s in sp.spheres], dtype=np.int64).reshape(-1, 2),
            np.array([[s.start, s.stop] for s in sp.eucl], dtype=np.int64).reshape(-1, 2),
            float(sp.cut_tol2),
        )

    def __call__(self, x):
        return _kernel(x, *self.args_head, *self.args_tail)
