"""One array namespace for numpy and torch.

The manifold and solver code is written once against the small set of operations below and
works on whatever arrays it is handed: numpy arrays (the deployment runtime, never importing
torch) or torch tensors (training, differentiable). The namespace is picked from the inputs, not
from a global switch: ``ops = get_ops(x, y)``.

Thresholds that guard series expansions and divisions are chosen per dtype (`small_angle`,
`safe_eps`), following geoopt's convention of one value per floating type.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from snmode_drake import elementwise

Array = Any  # numpy.ndarray or torch.Tensor


#: softplus(x) is taken as x above this (torch's default of 20 leaves a jump of e^-20 ~ 2e-9, too
#: coarse for numpy/torch agreement at 1e-10; at 40 the jump is e^-40 ~ 4e-18).
SOFTPLUS_THRESHOLD = 40.0


def is_torch(x: Any) -> bool:
    """True when ``x`` is a torch tensor (checked without importing torch)."""
    return type(x).__module__.startswith("torch")


class NumpyOps:
    """The numpy namespace."""

    name = "numpy"

    @staticmethod
    def asarray(x, like=None):
        dtype = like.dtype if like is not None else None
        return np.asarray(x, dtype=dtype)

    sqrt = staticmethod(np.sqrt)
    cos = staticmethod(np.cos)
    sin = staticmethod(np.sin)
    exp = staticmethod(np.exp)
    log = staticmethod(np.log)
    abs = staticmethod(np.abs)
    arctan2 = staticmethod(np.arctan2)

    @staticmethod
    def tanh(x):
        # numpy's tanh is scalar code: on large arrays `snmode_drake.elementwise.tanh` (one
        # vectorised loop with numba; benchmarks/batch_field.py measures the field)
        if x.size < 4096:
            return np.tanh(x)
        return elementwise.tanh(x)

    where = staticmethod(np.where)
    maximum = staticmethod(np.maximum)
    matmul = staticmethod(np.matmul)
    einsum = staticmethod(np.einsum)
    zeros_like = staticmethod(np.zeros_like)
    ones_like = staticmethod(np.ones_like)

    @staticmethod
    def sum(x, axis=None, keepdims=False):
        # np.add.reduce skips np.sum's Python-level dispatch (~1 us, which matters on tiny arrays)
        return np.add.reduce(x, axis=axis, keepdims=keepdims)

    @staticmethod
    def clip(x, lo=None, hi=None):
        # maximum / minimum: np.clip's dispatch costs more than the work on small arrays
        if lo is not None:
            x = np.maximum(x, lo)
        return x if hi is None else np.minimum(x, hi)

    @staticmethod
    def concat(xs, axis=-1):
        return np.concatenate(xs, axis=axis)

    @staticmethod
    def stack(xs, axis=0):
        return np.stack(xs, axis=axis)

    @staticmethod
    def mT(x):
        return np.swapaxes(x, -1, -2)

    @staticmethod
    def eye(n, like):
        return np.eye(n, dtype=like.dtype)

    @staticmethod
    def diag_embed(d):
        n = d.shape[-1]
        out = np.zeros((*d.shape, n), dtype=d.dtype)
        idx = np.arange(n)
        out[..., idx, idx] = d
        return out

    @staticmethod
    def diagonal(x):
        return np.diagonal(x, axis1=-2, axis2=-1)

    @staticmethod
    def eigh(x):
        return np.linalg.eigh(x)

    @staticmethod
    def all_finite(x) -> bool:
        return bool(np.all(np.isfinite(x)))

    @staticmethod
    def softplus(x):
        t = SOFTPLUS_THRESHOLD
        return np.where(x > t, x, np.log1p(np.exp(np.minimum(x, t))))

    @staticmethod
    def sigmoid(x):
        return 0.5 * (1.0 + np.tanh(0.5 * x))

    @staticmethod
    def softplus_sigmoid(x):
        """``(softplus(x), sigmoid(x))`` (`snmode_drake.elementwise.softplus_sigmoid`)."""
        return elementwise.softplus_sigmoid(x)

    @staticmethod
    def relu(x):
        return np.maximum(x, 0.0)

    @staticmethod
    def zeros(shape, like):
        return np.zeros(shape, dtype=like.dtype)

    @staticmethod
    def cast(mask, like):
        return mask.astype(like.dtype)

    cholesky = staticmethod(np.linalg.cholesky)
    solve = staticmethod(np.linalg.solve)
    expm1 = staticmethod(np.expm1)
    log1p = staticmethod(np.log1p)

    @staticmethod
    def to_numpy(x):
        return np.asarray(x)

    @staticmethod
    def spd_exp(X, U):
        """``exp_X(U)`` on SPD(n) (`spd_exp_forward`)."""
        X, U = np.broadcast_arrays(X, U)
        return spd_exp_forward(np, X, U)[0]

    @staticmethod
    def spd_dexpinv(X, V, W, psi):
        """``(d exp_X)_V^-1 [W]`` on SPD(n) (`spd_dexpinv_forward`)."""
        X, V, W = np.broadcast_arrays(X, V, W)
        return spd_dexpinv_forward(np, X, V, W, psi)[0]

    @staticmethod
    def sym_fn(M, kind: str):
        """``Q fn(L) Q^T`` for symmetric ``M = Q diag(L) Q^T``, ``fn`` named by ``kind``."""
        w, Q = np.linalg.eigh(M)
        return (Q * _SPECTRAL[kind][0](np, w)[..., None, :]) @ np.swapaxes(Q, -1, -2)


class TorchOps:
    """The torch namespace (imported lazily so the numpy path never loads torch)."""

    name = "torch"

    def __init__(self):
        import torch

        self.torch = torch
        self.sqrt = torch.sqrt
        self.cos = torch.cos
        self.sin = torch.sin
        self.exp = torch.exp
        self.log = torch.log
        self.tanh = torch.tanh
        self.abs = torch.abs
        self.arctan2 = torch.atan2
        self.where = torch.where
        self.maximum = torch.maximum
        self.matmul = torch.matmul
        self.einsum = torch.einsum
        self.zeros_like = torch.zeros_like
        self.ones_like = torch.ones_like
        self.diag_embed = torch.diag_embed
        self._sym_fn = None
        self._spd_exp = None
        self._spd_dexpinv = None

    def asarray(self, x, like=None):
        if like is not None:
            return self.torch.as_tensor(x, dtype=like.dtype, device=like.device)
        return self.torch.as_tensor(x)

    def sum(self, x, axis=None, keepdims=False):
        if axis is None:
            return self.torch.sum(x)
        return self.torch.sum(x, dim=axis, keepdim=keepdims)

    def clip(self, x, lo=None, hi=None):
        return self.torch.clamp(x, lo, hi)

    def concat(self, xs, axis=-1):
        return self.torch.cat(list(xs), dim=axis)

    def stack(self, xs, axis=0):
        return self.torch.stack(list(xs), dim=axis)

    @staticmethod
    def mT(x):
        return x.transpose(-1, -2)

    def eye(self, n, like):
        return self.torch.eye(n, dtype=like.dtype, device=like.device)

    @staticmethod
    def diagonal(x):
        return x.diagonal(dim1=-2, dim2=-1)

    def eigh(self, x):
        return self.torch.linalg.eigh(x)

    def all_finite(self, x) -> bool:
        return bool(self.torch.isfinite(x).all())

    def softplus(self, x):
        return self.torch.nn.functional.softplus(x, threshold=SOFTPLUS_THRESHOLD)

    def softplus_sigmoid(self, x):
        """``(softplus(x), sigmoid(x))``, the sigmoid as ``exp(x - softplus(x))``."""
        z = self.softplus(x)
        return z, self.torch.exp(x - z)

    def sigmoid(self, x):
        return self.torch.sigmoid(x)

    def relu(self, x):
        return self.torch.relu(x)

    def zeros(self, shape, like):
        return self.torch.zeros(shape, dtype=like.dtype, device=like.device)

    @staticmethod
    def cast(mask, like):
        return mask.to(like.dtype)

    def cholesky(self, x):
        return self.torch.linalg.cholesky(x)

    def solve(self, A, B):
        return self.torch.linalg.solve(A, B)

    def expm1(self, x):
        return self.torch.expm1(x)

    def log1p(self, x):
        return self.torch.log1p(x)

    @staticmethod
    def to_numpy(x):
        return x.detach().cpu().numpy()

    def sym_fn(self, M, kind: str):
        """``Q fn(L) Q^T`` with a Daleckii–Krein backward that stays finite at repeated eigenvalues.

        ``torch.linalg.eigh``'s own backward divides by eigenvalue gaps and returns NaN at
        ``M = c I`` — exactly the SPD equilibrium. The first derivative of a spectral function
        is ``Q (Gamma o (Q^T G Q)) Q^T`` with the divided differences ``Gamma_ij`` of ``fn``,
        evaluated in a cancellation-free form. Second derivatives are not provided
        (``once_differentiable``); the model computes the gradient of ``d(x, x_e)^2`` in closed
        form, so training never needs them.
        """
        if self._sym_fn is None:
            self._sym_fn = _make_torch_sym_fn(self.torch)
        return self._sym_fn.apply(M, kind)

    def spd_exp(self, X, U):
        """``exp_X(U)`` on SPD(n) as one autograd node (`spd_exp_forward`, `spd_exp_backward`;
        numpy arithmetic for CPU tensors); first derivatives only."""
        if self._spd_exp is None:
            self._spd_exp = _make_torch_node(
                self.torch, "SPDExp", spd_exp_forward, spd_exp_backward, 2
            )
        X, U = self.torch.broadcast_tensors(X, U)
        return self._spd_exp.apply(X, U)

    def spd_dexpinv(self, X, V, W, psi):
        """``(d exp_X)_V^-1 [W]`` on SPD(n) as one autograd node (`spd_dexpinv_forward`,
        `spd_dexpinv_backward`; numpy arithmetic for CPU tensors); first derivatives only."""
        if self._spd_dexpinv is None:
            self._spd_dexpinv = _make_torch_node(
                self.torch, "SPDDexpinv", spd_dexpinv_forward, spd_dexpinv_backward, 3
            )
        X, V, W = self.torch.broadcast_tensors(X, V, W)
        return self._spd_dexpinv.apply(X, V, W, psi)


def _make_torch_sym_fn(torch):
    from torch.autograd.function import once_differentiable

    class SymFn(torch.autograd.Function):
        @staticmethod
        def forward(ctx, M, kind):
            w, Q = torch.linalg.eigh(M)
            ctx.save_for_backward(w, Q)
            ctx.kind = kind
            return (Q * _SPECTRAL[kind][0](torch, w).unsqueeze(-2)) @ Q.transpose(-1, -2)

        @staticmethod
        @once_differentiable
        def backward(ctx, G):
            w, Q = ctx.saved_tensors
            gamma = _SPECTRAL[ctx.kind][1](torch, w.unsqueeze(-1), w.unsqueeze(-2))
            Gs = 0.5 * (G + G.transpose(-1, -2))
            inner = Q.transpose(-1, -2) @ Gs @ Q
            return Q @ (gamma * inner) @ Q.transpose(-1, -2), None

    return SymFn


def _msym(xp, a):
    """``(a + a^T) / 2`` with ``xp`` numpy or torch itself."""
    return 0.5 * (a + xp.swapaxes(a, -1, -2))


def _spectral(xp, w, Q, fn):
    """``Q diag(fn(w)) Q^T``."""
    return (Q * fn(w)[..., None, :]) @ xp.swapaxes(Q, -1, -2)


def spd_exp_forward(xp, X, U):
    """``(exp_X(U), cache)`` on SPD(n), ``xp`` numpy or torch itself: with ``X = L L^T`` and
    ``W = L^-1 U L^-T = Q diag(w) Q^T``, ``exp_X(U) = X + L Q expm1(w) Q^T L^T`` (exactly ``X``
    at ``U = 0``, no cancellation for small ``U``), symmetrised against rounding."""
    L = xp.linalg.cholesky(X)
    Li = xp.linalg.inv(L)
    W = Li @ U @ xp.swapaxes(Li, -1, -2)
    w, Q = xp.linalg.eigh(_msym(xp, W))
    LQ = L @ Q
    out = X + _msym(xp, _spectral(xp, w, LQ, xp.expm1))
    return out, (L, Li, w, Q, LQ)


def spd_exp_backward(xp, cache, C):
    """``(X_bar, U_bar)`` of `spd_exp_forward` for the cotangent ``C``, both symmetric.

    With ``A = X^-1 U = P diag(w) P^-1``, ``P = L^-T Q``, ``exp_X(U) = X expm(A)`` and, for
    symmetric ``dX, dU``, ``Gamma`` the divided differences of exp at ``w`` and
    ``K = (LQ)^T C (LQ)``:
        U_bar = L^-T Q (Gamma o K) Q^T L^-1,
        X_bar = C L Q e^w Q^T L^-1 - L^-T Q ((Gamma o K) diag(w)) Q^T L^-1.
    """
    L, Li, w, Q, LQ = cache
    C = _msym(xp, C)
    K = xp.swapaxes(LQ, -1, -2) @ C @ LQ
    GK = _dd_exp(xp, w[..., :, None], w[..., None, :]) * K
    LiQ = xp.swapaxes(Li, -1, -2) @ Q
    LiQt = xp.swapaxes(LiQ, -1, -2)
    Ub = LiQ @ GK @ LiQt
    Xb = C @ (LQ * xp.exp(w)[..., None, :]) @ LiQt - LiQ @ (GK * w[..., None, :]) @ LiQt
    return _msym(xp, Xb), _msym(xp, Ub)


def _dk_backward(xp, w, Q, G, kind):
    """Daleckii-Krein: the cotangent of ``M`` for the cotangent ``G`` of ``fn(M)``, ``M =
    Q diag(w) Q^T``, with the cancellation-free divided differences of `_SPECTRAL`."""
    Qt = xp.swapaxes(Q, -1, -2)
    gamma = _SPECTRAL[kind][1](xp, w[..., :, None], w[..., None, :])
    return Q @ (gamma * (Qt @ _msym(xp, G) @ Q)) @ Qt


def spd_dexpinv_forward(xp, X, V, W, psi):
    """``(d exp_X)_V^-1 [W]`` on SPD(n) and its cache, ``xp`` numpy or torch itself (the
    arithmetic of `SPD.dexpinv`): with ``R = X^1/2``, ``Z = R^-1 V R^-1``, ``E = R^-1 W R^-1``,
    ``R e^(-Z/2) psi(ad_Z)[E] e^(-Z/2) R`` (Horner in ``ad_Z^2`` on the Taylor coefficients
    ``psi`` of ``(d/2) / sinh(d/2)``): a polynomial in ``Z``, smooth at repeated eigenvalues."""

    def sym(a):
        return _msym(xp, a)

    lam, Qx = xp.linalg.eigh(sym(X))
    R = _spectral(xp, lam, Qx, xp.sqrt)
    Ri = _spectral(xp, lam, Qx, lambda t: 1 / xp.sqrt(t))
    Z = sym(Ri @ V @ Ri)
    E = sym(Ri @ W @ Ri)
    Ps, As = [psi[-1] * E], []
    for c in psi[-2::-1]:
        A = Z @ Ps[-1] - Ps[-1] @ Z
        As.append(A)
        Ps.append(c * E + (Z @ A - A @ Z))
    mu, Qz = xp.linalg.eigh(-0.5 * Z)
    H = _spectral(xp, mu, Qz, xp.exp)
    P = Ps[-1]
    M = H @ P @ H
    out = sym(R @ M @ R)
    return out, (lam, Qx, R, Ri, V, W, Z, Ps, As, mu, Qz, H, M, psi)


def spd_dexpinv_backward(xp, cache, C):
    """``(X_bar, V_bar, W_bar)`` of `spd_dexpinv_forward` for the cotangent ``C`` (reverse mode
    step by step; the square roots and e^(-Z/2) by Daleckii-Krein), all symmetric."""
    lam, Qx, R, Ri, V, W, Z, Ps, As, mu, Qz, H, M, psi = cache

    def sym(a):
        return _msym(xp, a)

    C = sym(C)
    # out = R M R, M = H P H
    R_b = C @ R @ M + M @ R @ C
    M_b = R @ C @ R
    P = Ps[-1]
    H_b = M_b @ H @ P + P @ H @ M_b
    P_b = H @ M_b @ H
    Z_b = -0.5 * _dk_backward(xp, mu, Qz, H_b, "exp")
    # Horner: P_{i+1} = c E + Z A_i - A_i Z, A_i = Z P_i - P_i Z, P_0 = psi[-1] E
    E_b = 0.0 * P_b
    coefs = list(psi[-2::-1])
    for i in range(len(As) - 1, -1, -1):
        A, Pp = As[i], Ps[i]
        E_b = E_b + coefs[i] * P_b
        A_b = Z @ P_b - P_b @ Z
        Z_b = Z_b + P_b @ xp.swapaxes(A, -1, -2) - xp.swapaxes(A, -1, -2) @ P_b
        P_b = Z @ A_b - A_b @ Z
        Z_b = Z_b + A_b @ xp.swapaxes(Pp, -1, -2) - xp.swapaxes(Pp, -1, -2) @ A_b
    E_b = E_b + psi[-1] * P_b
    Z_b, E_b = sym(Z_b), sym(E_b)
    # Z = Ri V Ri, E = Ri W Ri
    V_b = Ri @ Z_b @ Ri
    W_b = Ri @ E_b @ Ri
    Ri_b = Z_b @ Ri @ V + V @ Ri @ Z_b + E_b @ Ri @ W + W @ Ri @ E_b
    X_b = _dk_backward(xp, lam, Qx, R_b, "sqrt") + _dk_backward(xp, lam, Qx, Ri_b, "invsqrt")
    return sym(X_b), sym(V_b), sym(W_b)


def _make_torch_node(torch, name, forward, backward, n_arrays):
    """A torch autograd Function computing ``forward(xp, *arrays, *static) -> (out, cache)``
    with the backward ``backward(xp, cache, C) -> grads of the arrays``: numpy arithmetic for
    CPU tensors (on small matrices its per-operation cost is a fraction of torch's), torch
    elsewhere; ``static`` arguments get no gradient. First derivatives only."""
    from torch.autograd.function import once_differentiable

    def node_forward(ctx, *args):
        arrays, static = args[:n_arrays], args[n_arrays:]
        ctx.cpu, ctx.n_static = arrays[0].device.type == "cpu", len(static)
        if ctx.cpu:
            out, ctx.cache = forward(np, *(a.detach().numpy() for a in arrays), *static)
            return torch.from_numpy(out)
        out, ctx.cache = forward(torch, *arrays, *static)
        return out

    @once_differentiable
    def node_backward(ctx, C):
        if ctx.cpu:
            grads = tuple(torch.from_numpy(g) for g in backward(np, ctx.cache, C.detach().numpy()))
        else:
            grads = tuple(backward(torch, ctx.cache, C))
        return (*grads, *(None,) * ctx.n_static)

    return type(
        name,
        (torch.autograd.Function,),
        {"forward": staticmethod(node_forward), "backward": staticmethod(node_backward)},
    )


def _dd_exp(xp, a, b):
    # (e^a - e^b) / (a - b) = e^b expm1(d) / d, d = a - b; series for small d.
    d = a - b
    small = xp.abs(d) < 1e-4
    ds = xp.where(small, xp.ones_like(d), d)
    return xp.exp(b) * xp.where(small, 1 + d / 2 + d * d / 6, xp.expm1(ds) / ds)


def _dd_log(xp, a, b):
    # (log a - log b) / (a - b) = log1p(r) / (b r), r = (a - b) / b; series for small r.
    r = (a - b) / b
    small = xp.abs(r) < 1e-4
    rs = xp.where(small, xp.ones_like(r), r)
    return xp.where(small, 1 - r / 2 + r * r / 3, xp.log1p(rs) / rs) / b


def _dd_sqrt(xp, a, b):
    return 1 / (xp.sqrt(a) + xp.sqrt(b))


def _dd_invsqrt(xp, a, b):
    sa, sb = xp.sqrt(a), xp.sqrt(b)
    return -1 / (sa * sb * (sa + sb))


# kind -> (fn(xp, w), divided differences(xp, w_i, w_j)); ``xp`` is numpy or torch itself.
_SPECTRAL = {
    "exp": (lambda xp, w: xp.exp(w), _dd_exp),
    "expm1": (lambda xp, w: xp.expm1(w), _dd_exp),
    "log": (lambda xp, w: xp.log(w), _dd_log),
    "log1p": (lambda xp, w: xp.log1p(w), lambda xp, a, b: _dd_log(xp, 1 + a, 1 + b)),
    "sqrt": (lambda xp, w: xp.sqrt(w), _dd_sqrt),
    "invsqrt": (lambda xp, w: 1 / xp.sqrt(w), _dd_invsqrt),
}


_NUMPY = NumpyOps()
_TORCH: TorchOps | None = None


def get_ops(*arrays) -> NumpyOps | TorchOps:
    """The namespace for ``arrays``: torch if any of them is a tensor, numpy otherwise."""
    global _TORCH
    if any(is_torch(a) for a in arrays):
        if _TORCH is None:
            _TORCH = TorchOps()
        return _TORCH
    return _NUMPY


def small_angle(dtype) -> float:
    """Below this angle, series expansions replace ``sin(t)/t``-type quotients."""
    return 1e-2 if _is_single(dtype) else 1e-4


def safe_eps(dtype) -> float:
    """Smallest denominator that is still trusted (about sqrt of machine epsilon)."""
    return 1e-6 if _is_single(dtype) else 1e-12


def _is_single(dtype) -> bool:
    return "float32" in str(dtype) or "float16" in str(dtype) or "bfloat16" in str(dtype)
