"""The networks' elementwise functions on large numpy arrays, compiled where numba is installed.

`tanh` and `softplus_sigmoid` are what the batched field (`snmode_drake.runtime.field`, through
`snmode_drake.backend.NumpyOps`) spends most of its elementwise time on. With the optional
``numba`` (``pip install 'snmode-drake[fast]'``) each runs as one compiled loop that releases
the GIL, so the worker threads of `snmode_drake.runtime.parallel` run them side by side; without
numba, numpy expressions of the same formulas. Both give the same values to a few units of
rounding:

- ``tanh x = sign(x) (1 - E) / (1 + E)``, ``E = exp(-2|x|)``: within three units in the last
  place for ``|x| > 0.5``, where the gradients' ``1 - tanh^2`` reads it, and about 2e-16
  absolute near 0.
- ``softplus x = max(x, 0) + log1p(e)`` and ``sigmoid x = (1 or e) / (1 + e)``, ``e =
  exp(-|x|)``: one exponential for both, no overflow.

The compiled loops compute ``exp`` and ``log1p`` without calling the C library (see
`_exp_nonpositive` and `_softplus_sigmoid_loop`), so that the compiler vectorises them; NaN
stays NaN.

Inputs are float arrays of any shape; the results are new C-contiguous arrays of the same shape.
"""

from __future__ import annotations

import math
import types

import numpy as np

try:  # optional dependency
    import numba as _numba
except ImportError:  # pragma: no cover - exercised where numba is absent
    _numba = None


# exp on (-inf, 0] without a libm call, so that the compiler vectorises the loops: 2^k e^r with
# k = round(a / ln 2) (the 1.5 * 2^52 rounding trick), r = a - k ln 2 (Cody-Waite, two parts),
# e^r by its Taylor polynomial to degree 13 (|r| <= ln 2 / 2: truncation ~4e-18 relative), 2^k
# from its bits; 0 below -708 (e^-708 ~ 3e-308). Within one unit in the last place of numpy's
# exp; NaN stays NaN.
_LOG2E = 1.4426950408889634
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_ROUND = 6755399441055744.0
_EXP_MIN = -708.0


def _exp_nonpositive(a, out, work):
    n = a.shape[0]
    for j in range(n):
        v = a[j] if a[j] > _EXP_MIN else _EXP_MIN
        k = (v * _LOG2E + _ROUND) - _ROUND
        r = (v - k * _LN2_HI) - k * _LN2_LO
        p = 1.6059043836821613e-10
        p = p * r + 2.08767569878681e-09
        p = p * r + 2.505210838544172e-08
        p = p * r + 2.755731922398589e-07
        p = p * r + 2.755731922398589e-06
        p = p * r + 2.48015873015873e-05
        p = p * r + 0.0001984126984126984
        p = p * r + 0.001388888888888889
        p = p * r + 0.008333333333333333
        p = p * r + 0.041666666666666664
        p = p * r + 0.16666666666666666
        p = p * r + 0.5
        p = p * r + 1.0
        out[j] = p * r + 1.0
        work[j] = k + (1023.0 + _ROUND)  # the low bits hold k + 1023
    bits = work.view(np.int64)
    for j in range(n):
        bits[j] = bits[j] << 52  # the float 2^k
    for j in range(n):
        # below -708 (e^-708 ~ 3e-308): 0; NaN stays NaN
        out[j] = out[j] * work[j] if a[j] >= _EXP_MIN else (0.0 if a[j] == a[j] else a[j])


#: entries per block of the loops below: rows are gathered into contiguous blocks of about this
#: size, long enough for vectorised loops, small enough for the L1 cache
_BLOCK = 1024


def _tanh_loop(x, y):
    rows, n = x.shape
    B = max(1, _BLOCK // max(n, 1))
    a, E, work = np.empty(B * n), np.empty(B * n), np.empty(B * n)
    for i0 in range(0, rows, B):
        i1 = min(i0 + B, rows)
        k = (i1 - i0) * n
        for i in range(i0, i1):
            for j in range(n):
                a[(i - i0) * n + j] = -2.0 * abs(x[i, j])
        _exp_nonpositive(a[:k], E[:k], work[:k])
        for q in range(k):
            work[q] = (1.0 - E[q]) / (1.0 + E[q])
        for i in range(i0, i1):
            for j in range(n):
                y[i, j] = math.copysign(work[(i - i0) * n + j], x[i, j])


def _softplus_sigmoid_loop(x, z, s):
    # log1p(e) for e in [0, 1] as 2 atanh(u), u = e / (2 + e) <= 1/3: its series to u^33
    rows, n = x.shape
    B = max(1, _BLOCK // max(n, 1))
    xb, a, e = np.empty(B * n), np.empty(B * n), np.empty(B * n)
    zb, sb = np.empty(B * n), np.empty(B * n)
    for i0 in range(0, rows, B):
        i1 = min(i0 + B, rows)
        k = (i1 - i0) * n
        for i in range(i0, i1):
            for j in range(n):
                xb[(i - i0) * n + j] = x[i, j]
        for q in range(k):
            a[q] = -abs(xb[q])
        _exp_nonpositive(a[:k], e[:k], zb[:k])
        for q in range(k):
            eq = e[q]
            u = eq / (2.0 + eq)
            u2 = u * u
            p = 1.0 / 33.0
            p = p * u2 + 1.0 / 31.0
            p = p * u2 + 1.0 / 29.0
            p = p * u2 + 1.0 / 27.0
            p = p * u2 + 1.0 / 25.0
            p = p * u2 + 1.0 / 23.0
            p = p * u2 + 1.0 / 21.0
            p = p * u2 + 1.0 / 19.0
            p = p * u2 + 1.0 / 17.0
            p = p * u2 + 1.0 / 15.0
            p = p * u2 + 1.0 / 13.0
            p = p * u2 + 1.0 / 11.0
            p = p * u2 + 1.0 / 9.0
            p = p * u2 + 1.0 / 7.0
            p = p * u2 + 1.0 / 5.0
            p = p * u2 + 1.0 / 3.0
            p = p * u2 + 1.0
            xq = xb[q]
            zb[q] = (xq if xq > 0.0 else 0.0) + 2.0 * u * p
            sb[q] = (1.0 if xq >= 0.0 else eq) / (1.0 + eq)
        for i in range(i0, i1):
            for j in range(n):
                z[i, j] = zb[(i - i0) * n + j]
                s[i, j] = sb[(i - i0) * n + j]


_LOOPS: dict | None = None


def compiled() -> bool:
    """Whether the compiled loops are used (numba importable)."""
    return _numba is not None


def _loops() -> dict:
    global _LOOPS
    if _LOOPS is None:
        # error_model numpy: no zero-division checks, which keep the loops from vectorising
        jit = _numba.njit(nogil=True, cache=True, error_model="numpy")
        ns = dict(globals())  # the loops call the compiled _exp_nonpositive
        ns["_exp_nonpositive"] = jit(_exp_nonpositive)
        loops = {}
        for name, f in (("tanh", _tanh_loop), ("softplus_sigmoid", _softplus_sigmoid_loop)):
            copy = types.FunctionType(f.__code__, ns, f.__name__)
            copy.__qualname__ = f.__qualname__
            loops[name] = jit(copy)
        _LOOPS = loops  # complete before any worker thread can see it
    return _LOOPS


def _as_2d(x: np.ndarray) -> np.ndarray:
    return x.reshape(1, -1) if x.ndim < 2 else x.reshape(-1, x.shape[-1])


def tanh(x: np.ndarray) -> np.ndarray:
    """``tanh`` elementwise (module docstring)."""
    if _numba is None or x.size == 0:
        E = np.abs(x)
        E *= -2.0
        np.exp(E, out=E)
        y = 1.0 - E
        E += 1.0
        y /= E
        return np.copysign(y, x, out=y)
    y = np.empty(x.shape, dtype=x.dtype)
    _loops()["tanh"](_as_2d(x), _as_2d(y))
    return y


def softplus_sigmoid(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(softplus(x), sigmoid(x))`` elementwise (module docstring)."""
    if _numba is None or x.size == 0:
        e = np.abs(x)
        np.negative(e, out=e)
        np.exp(e, out=e)
        s = np.where(x >= 0, 1.0, e)
        z = np.log1p(e)
        z += np.maximum(x, 0.0)
        e += 1.0
        s /= e
        return z, s
    z = np.empty(x.shape, dtype=x.dtype)
    s = np.empty(x.shape, dtype=x.dtype)
    _loops()["softplus_sigmoid"](_as_2d(x), _as_2d(z), _as_2d(s))
    return z, s
