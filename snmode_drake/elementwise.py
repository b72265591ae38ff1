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

Inputs are float arrays of any shape; the results are new C-contiguous arrays of the same shape.
"""

from __future__ import annotations

import math

import numpy as np

try:  # optional dependency
    import numba as _numba
except ImportError:  # pragma: no cover - exercised where numba is absent
    _numba = None


def _tanh_loop(x, y):
    for i in range(x.shape[0]):
        for j in range(x.shape[1]):
            v = x[i, j]
            E = math.exp(-2.0 * abs(v))
            r = (1.0 - E) / (1.0 + E)
            y[i, j] = math.copysign(r, v)


def _softplus_sigmoid_loop(x, z, s):
    for i in range(x.shape[0]):
        for j in range(x.shape[1]):
            v = x[i, j]
            e = math.exp(-abs(v))
            z[i, j] = max(v, 0.0) + math.log1p(e)
            s[i, j] = (1.0 if v >= 0 else e) / (1.0 + e)


_LOOPS: dict | None = None


def compiled() -> bool:
    """Whether the compiled loops are used (numba importable)."""
    return _numba is not None


def _loops() -> dict:
    global _LOOPS
    if _LOOPS is None:
        jit = _numba.njit(nogil=True, cache=True)
        _LOOPS = {"tanh": jit(_tanh_loop), "softplus_sigmoid": jit(_softplus_sigmoid_loop)}
    return _LOOPS


def _as_2d(x: np.ndarray) -> np.ndarray:
    return x.reshape(1, -1) if x.ndim < 2 else x.reshape(-1, x.shape[-1])


def tanh(x: np.ndarray) -> np.ndarray:
    """``tanh`` elementwise (module docstring)."""
    if _numba is None:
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
    if _numba is None:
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
