"""The stable field's arithmetic, written once for numpy and torch (no torch import).

``stable_field_forward`` evaluates ``g``, ``V``, ``grad V`` and ``f`` of an sNMODE from its
(folded) weights on a flat batch; ``stable_field_backward`` is its reverse mode, step by step,
for products of ``R^n``, ``S^n`` and ``SPD(n)``. `snmode_drake.model.fused` wraps both as a torch
autograd Function for training; `snmode_drake.runtime` evaluates deployed models with the forward
alone, on numpy, for any manifold.

Weights (all arrays of the backend in use):
    W, bW   folded input layers of the ICNN on ``[tanh(A_1 x + c_1), x]`` plus, as the last
            row, its linear term (see `SNMODE.constants`);
    u, Us   the ICNN's non-negative output and hidden weights;
    Wt, bt  the stacked first layers ``[B_1; A_1]``, ``[b_1; c_1]`` of ``h`` and ``H``;
    hp      the later weights and biases of ``h``, layer by layer.
"""

from __future__ import annotations

import numpy as np

from snmode_drake.backend import _SPECTRAL
from snmode_drake.manifolds import SPD, Euclidean, Manifold, Product, Sphere
from snmode_drake.manifolds.spd import _sym
from snmode_drake.runtime import chart as _chart

_TAU2 = {"float64": 1e-300, "float32": 1e-37}
_FLOOR = {"float64": 1e-12, "float32": 1e-6}


# (sqrt eps)^2 as `SNMODE.on_cut_locus` forms it, so both masks agree bit for bit
_CUT_TOL2 = {k: (float(np.finfo(k).eps) ** 0.5) ** 2 for k in ("float64", "float32")}


def _dt(x) -> str:
    return "float32" if "float32" in str(x.dtype) else "float64"


def component_kinds(m: Manifold) -> list[tuple[str, slice]] | None:
    """``[("R" | "S" | "P", slice), ...]`` for products of Euclidean spaces, spheres and SPD
    spaces (``"P"``, flat ``n * n`` entries), else None."""
    comps = m.components if isinstance(m, Product) else (m,)
    slices = m.slices if isinstance(m, Product) else (slice(0, m.ambient_size),)
    kinds = []
    for c, s in zip(comps, slices, strict=True):
        if isinstance(c, Sphere):
            kinds.append(("S", s))
        elif isinstance(c, Euclidean):
            kinds.append(("R", s))
        elif isinstance(c, SPD):
            kinds.append(("P", s))
        else:
            return None
    return kinds


# --- SPD(n) components ---------------------------------------------------------------------------
# Points X = L L^T (Cholesky), tangent vectors symmetric, <A, B>_X = tr(X^-1 A X^-1 B); the maps
# as `SPD` computes them. Gradients in x are returned symmetrised: every SPD point the solvers
# produce is symmetrised (`SPD.exp` ends in sym), so only the symmetric part reaches a parameter.
def _square(a):
    """``(N, n * n) -> (N, n, n)``."""
    n = int(round(a.shape[1] ** 0.5))
    return a.reshape(a.shape[0], n, n)


def _mat(a, s):
    """The ``(N, n, n)`` matrices of the flat columns ``s`` of ``a``."""
    return _square(a[:, s])


def _flat(xp, M):
    return M.reshape(M.shape[0], M.shape[1] * M.shape[2])


def _spd_geometry(xp, kinds, x):
    """Per component: None, or ``(X, L, L^-1, X^-1)`` for an SPD component."""
    out = []
    for kind, s in kinds:
        if kind == "P":
            X = _mat(x, s)
            L = xp.cholesky(X)
            Li = xp.solve(L, xp.eye(X.shape[-1], X) + xp.zeros_like(X))
            out.append((X, L, Li, xp.mT(Li) @ Li))
        else:
            out.append(None)
    return out


def _rgrad(xp, kinds, geo, x, q):
    """The Riemannian gradient of a function of ``x`` with Euclidean gradient ``q`` (``geo``:
    `_spd_geometry`, None without SPD components)."""
    if geo is None:
        return _proj(xp, kinds, x, q)
    parts = []
    for (kind, s), p in zip(kinds, geo, strict=True):
        if kind == "P":
            X = p[0]
            parts.append(_flat(xp, _sym(xp, X @ _sym(xp, _mat(q, s)) @ X)))
        else:
            parts.append(_proj1(xp, kind, x[:, s], q[:, s]))
    return parts[0] if len(parts) == 1 else xp.concat(parts, axis=-1)


def _rgrad_vjp(xp, kinds, geo, x, q, cot):
    """``(q_bar, x_bar)`` of `_rgrad` for the cotangent ``cot``."""
    if geo is None:
        return _proj_vjp(xp, kinds, x, q, cot)
    qb, xb = [], []
    for (kind, s), p in zip(kinds, geo, strict=True):
        if kind == "P":
            X = p[0]
            C, Q = _sym(xp, _mat(cot, s)), _sym(xp, _mat(q, s))
            qb.append(_flat(xp, _sym(xp, X @ C @ X)))
            xb.append(_flat(xp, _sym(xp, C @ X @ Q + Q @ X @ C)))
        else:
            a, b = _proj_vjp1(xp, kind, x[:, s], q[:, s], cot[:, s])
            qb.append(a)
            xb.append(b)
    if len(qb) == 1:
        return qb[0], xb[0]
    return xp.concat(qb, axis=-1), xp.concat(xb, axis=-1)


def _dual(xp, kinds, geo, v):
    """The covector ``<v, .>_x`` as an ambient array: ``v`` itself for R and S (dot products),
    ``X^-1 V X^-1`` for SPD."""
    if geo is None:
        return v
    parts = []
    for (kind, s), p in zip(kinds, geo, strict=True):
        parts.append(_flat(xp, p[3] @ _mat(v, s) @ p[3]) if kind == "P" else v[:, s])
    return parts[0] if len(parts) == 1 else xp.concat(parts, axis=-1)


def _inner_x_vjp(xp, kinds, geo, G, DG, g, w_gg, w_GG):
    """Gradient in ``x`` of ``w_gg <G, g>_x + w_GG <G, G>_x`` at fixed ``G, g`` (weights per
    row), given the dual ``DG`` of ``G`` (`_dual`): zero on R and S; on SPD
    ``d tr(X^-1 A X^-1 B) = -sym2(X^-1 A X^-1 B X^-1)``."""
    parts = []
    for (kind, s), p in zip(kinds, geo, strict=True):
        if kind == "P":
            Gm, gm, Xi = _mat(G, s), _mat(g, s), p[3]
            M = w_gg[:, None, None] * (_mat(DG, s) @ gm @ Xi)
            M = M + w_GG[:, None, None] * (_mat(DG, s) @ Gm @ Xi)
            parts.append(_flat(xp, -(M + xp.mT(M))))
        else:
            parts.append(xp.zeros_like(G[:, s]))
    return parts[0] if len(parts) == 1 else xp.concat(parts, axis=-1)


# --- per-component pieces (forward and vector-Jacobian products in x) --------------------------
def _proj1(xp, kind, xs, vs):
    """``proj_x(v)`` on one component (its columns ``xs``, ``vs``)."""
    if kind == "S":
        return vs - xp.sum(xs * vs, axis=-1, keepdims=True) * xs
    if kind == "P":
        return _flat(xp, _sym(xp, _square(vs)))
    return vs


def _proj_vjp1(xp, kind, xs, vs, cs):
    """``(v_bar, x_bar)`` of `_proj1` for the cotangent ``cs``."""
    if kind == "S":
        xc = xp.sum(xs * cs, axis=-1, keepdims=True)
        return cs - xc * xs, -(xp.sum(xs * vs, axis=-1, keepdims=True) * cs + xc * vs)
    if kind == "P":
        return _flat(xp, _sym(xp, _square(cs))), xp.zeros_like(cs)
    return cs, xp.zeros_like(cs)


def _proj(xp, kinds, x, v):
    parts = [_proj1(xp, kind, x[:, s], v[:, s]) for kind, s in kinds]
    return parts[0] if len(parts) == 1 else xp.concat(parts, axis=-1)


def _proj_vjp(xp, kinds, x, v, cot):
    """``(v_bar, x_bar)`` of ``proj_x(v)`` for the cotangent ``cot``."""
    vb, xb = zip(*(_proj_vjp1(xp, k, x[:, s], v[:, s], cot[:, s]) for k, s in kinds), strict=True)
    if len(vb) == 1:
        return vb[0], xb[0]
    return xp.concat(list(vb), axis=-1), xp.concat(list(xb), axis=-1)


def _spd_sqrt(xp, X):
    """``(R, w, Q)``: ``R = X^1/2`` for a batch of SPD matrices ``X = Q diag(w) Q^T``. With torch
    ``R`` is one autograd node whose backward stays finite at repeated eigenvalues
    (`TorchOps.sym_fn`); ``w, Q`` serve the hand-written backward (`_base_field_vjp`)."""
    w, Q = xp.eigh(X)
    if getattr(xp, "name", "") == "torch":
        return xp.sym_fn(X, "sqrt"), w, Q
    return (Q * xp.sqrt(w)[:, None, :]) @ xp.mT(Q), w, Q


def _cross(xp, a, b):
    """Row-wise ``a x b`` of ``(N, 3)`` arrays."""
    a0, a1, a2 = a[:, 0:1], a[:, 1:2], a[:, 2:3]
    b0, b1, b2 = b[:, 0:1], b[:, 1:2], b[:, 2:3]
    return xp.concat([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _body_kind(kind, s) -> str | None:
    """The body frame a component has: ``"P"`` (SPD), ``"Q"`` (S^3, unit quaternions) or None."""
    if kind == "P":
        return "P"
    if kind == "S" and s.stop - s.start == 4:
        return "Q"
    return None


def has_body_frame(kinds) -> bool:
    """Whether ``kinds`` (`component_kinds`) has a component with a body frame (`base_field`)."""
    return any(_body_kind(k, s) for k, s in kinds or ())


def base_field(xp, kinds, x, r, body: bool):
    """``(g, roots)``: the base field ``proj_x(r)`` from the network's output ``r (N, m)``, or
    with ``body`` ``r`` read in a body frame at ``x`` on the components that have one:

    - SPD: ``X^1/2 sym(R) X^1/2`` (``R`` the component of ``r``), so that ``||g||_x =
      ||sym(R)||_F`` under the affine-invariant metric wherever ``X`` is;
    - S^3 (quaternions ``[w, x, y, z]``): ``q (x) [0, r_1, r_2, r_3]`` (Hamilton product; ``r_0``
      unused), the velocity of ``q (x) exp([0, s v])``, ``|g| = |v|``.

    ``roots``: per component None or `_spd_sqrt`'s triple, for `_base_field_vjp`."""
    if not body:
        return _proj(xp, kinds, x, r), None
    parts, roots = [], []
    for kind, s in kinds:
        root, frame = None, _body_kind(kind, s)
        if frame == "P":
            root = _spd_sqrt(xp, _mat(x, s))
            R = root[0]
            parts.append(_flat(xp, _sym(xp, R @ _sym(xp, _mat(r, s)) @ R)))
        elif frame == "Q":
            q0, qv, v = x[:, s][:, :1], x[:, s][:, 1:], r[:, s][:, 1:]
            w = -xp.sum(qv * v, axis=-1, keepdims=True)
            parts.append(xp.concat([w, q0 * v + _cross(xp, qv, v)], axis=-1))
        else:
            parts.append(_proj1(xp, kind, x[:, s], r[:, s]))
        roots.append(root)
    return (parts[0] if len(parts) == 1 else xp.concat(parts, axis=-1)), roots


def _base_field_vjp(xp, kinds, x, r, roots, cot):
    """``(r_bar, x_bar)`` of `base_field` for the cotangent ``cot`` (``roots`` from it). On an
    SPD component ``g = R S R`` with ``R = X^1/2``, ``S = sym(r)``: ``r_bar = sym(R C R)`` and
    ``R_bar = C R S + S R C`` (``C = sym(cot)``), carried to ``X`` by the Daleckii-Krein formula
    of the square root. On S^3, ``g = (-q_v.v, q_0 v + q_v x v)`` with the cotangent ``(c_0,
    c_v)``: ``v_bar = q_0 c_v - c_0 q_v + c_v x q_v``, ``q_0_bar = c_v.v``, ``q_v_bar = -c_0 v +
    v x c_v``."""
    if roots is None:
        return _proj_vjp(xp, kinds, x, r, cot)
    rb, xb = [], []
    for (kind, s), root in zip(kinds, roots, strict=True):
        frame = _body_kind(kind, s)
        if frame == "P":
            R, w, Q = root
            C, S = _sym(xp, _mat(cot, s)), _sym(xp, _mat(r, s))
            rb.append(_flat(xp, _sym(xp, R @ C @ R)))
            Rb = C @ R @ S + S @ R @ C
            xb.append(_flat(xp, _sym(xp, _dk_sqrt(xp, w, Q, Rb))))
        elif frame == "Q":
            q0, qv, v = x[:, s][:, :1], x[:, s][:, 1:], r[:, s][:, 1:]
            c0, cv = cot[:, s][:, :1], cot[:, s][:, 1:]
            vb = q0 * cv - c0 * qv + _cross(xp, cv, qv)
            rb.append(xp.concat([xp.zeros_like(c0), vb], axis=-1))
            xb.append(
                xp.concat(
                    [xp.sum(cv * v, axis=-1, keepdims=True), -c0 * v + _cross(xp, v, cv)], axis=-1
                )
            )
        else:
            a, b = _proj_vjp1(xp, kind, x[:, s], r[:, s], cot[:, s])
            rb.append(a)
            xb.append(b)
    if len(rb) == 1:
        return rb[0], xb[0]
    return xp.concat(rb, axis=-1), xp.concat(xb, axis=-1)


def _dk_sqrt(xp, w, Q, G):
    """The cotangent of ``X = Q diag(w) Q^T`` for the cotangent ``G`` of ``X^1/2``:
    ``Q ((Q^T sym(G) Q) / (sqrt(w_i) + sqrt(w_j))) Q^T`` (finite at repeated eigenvalues)."""
    Qt = xp.mT(Q)
    rw = xp.sqrt(w)
    return Q @ ((Qt @ _sym(xp, G) @ Q) / (rw[:, :, None] + rw[:, None, :])) @ Qt


def _log_sqdist(xp, kinds, x, y, geo=None):
    """``log_x(y)``, ``d(x, y)^2`` and what the backward needs, exactly as the manifolds
    compute them (`Sphere._log_parts`, `SPD.log_sqdist`)."""
    logs, d2, cache = [], None, []
    for i, (kind, s) in enumerate(kinds):
        xs, ys = x[:, s], y[s]
        d = ys - xs
        if kind == "P":
            # log_X(Y) = L logm(L^-1 Y L^-T) L^T; the whitened Y - X has eigenvalues mu,
            # logm(...) = U log1p(mu) U^T (exactly 0 at Y = X)
            _, L, Li, _ = geo[i]
            mu, U = xp.eigh(_sym(xp, Li @ _square(d) @ xp.mT(Li)))
            lg = xp.log1p(mu)
            G0 = (U * lg[:, None, :]) @ xp.mT(U)
            logs.append(_flat(xp, _sym(xp, L @ G0 @ xp.mT(L))))
            t2c = xp.sum(lg * lg, axis=-1)
            cache.append((mu, U, G0))
        elif kind == "S":
            tau2, floor = _TAU2[_dt(x)], _FLOOR[_dt(x)]
            xd = xp.sum(xs * d, axis=-1, keepdims=True)
            v = d - xd * xs
            r = xp.sqrt(xp.sum(v * v, axis=-1, keepdims=True) + tau2)
            c = 1 + xd
            theta = xp.arctan2(r, c)
            rdiv = xp.where(c > 0, r, xp.clip(r, floor, None))
            ratio = theta / rdiv
            logs.append(ratio * v)
            t2 = theta * theta - tau2
            t2c = xp.clip(t2, 0.0, None)[:, 0]
            cache.append((d, xd, v, r, c, theta, rdiv, ratio, t2 > 0))
        else:
            logs.append(d)
            t2c = xp.sum(d * d, axis=-1)
            cache.append((d,))
        d2 = t2c if d2 is None else d2 + t2c
    log = logs[0] if len(logs) == 1 else xp.concat(logs, axis=-1)
    return log, d2, cache


def _log_sqdist_vjp(xp, kinds, x, cache, log_bar, d2_bar, geo=None):
    """``x_bar`` of ``(log_x(y), d(x, y)^2)`` for cotangents ``log_bar`` and ``d2_bar``."""
    xb = []
    for i, ((kind, s), cc) in enumerate(zip(kinds, cache, strict=True)):
        lb = log_bar[:, s]
        if kind == "P":
            # With Z = L^-1 Y L^-T = U diag(lam) U^T, lam = 1 + mu, log_X(Y) = X logm(X^-1 Y) and
            # X^-1 Y = P diag(lam) P^-1, P = L^-T U. For a symmetric dX, with Gamma the divided
            # differences of log at lam and E = U^T L^-1 dX L^-T U:
            #   d log = dX logm(X^-1 Y) - L U (Gamma o (E diag(lam))) U^T L^T,
            # and grad_X d^2 = -2 X^-1 log_X(Y) X^-1 = -2 L^-T logm(Z) L^-1.
            mu, U, G0 = cc
            _, L, Li, _ = geo[i]
            C = _sym(xp, _square(lb))
            LU = L @ U
            K = xp.mT(LU) @ C @ LU
            gamma = _SPECTRAL["log1p"][1](xp, mu[:, :, None], mu[:, None, :])
            H = (gamma * K) * (1 + mu)[:, None, :]
            LiU = xp.mT(Li) @ U
            M = C @ L @ G0 @ Li - LiU @ H @ xp.mT(LiU)
            M = _sym(xp, M) - (2 * d2_bar)[:, None, None] * (xp.mT(Li) @ G0 @ Li)
            xb.append(_flat(xp, M))
        elif kind == "S":
            d, xd, v, r, c, theta, rdiv, ratio, t2pos = cc
            xs = x[:, s]
            ratio_b = xp.sum(lb * v, axis=-1, keepdims=True)
            v_b = ratio * lb
            theta_b = ratio_b / rdiv + xp.where(t2pos, 2 * theta * d2_bar[:, None], 0.0)
            r_b = xp.where(rdiv == r, -ratio_b * theta / (rdiv * rdiv), 0.0)
            den = r * r + c * c
            r_b = r_b + theta_b * c / den
            xd_b = -theta_b * r / den
            v_b = v_b + r_b * v / r
            # v = d - xd x;  xd = <x, d>;  d = y - x
            xd_b = xd_b - xp.sum(v_b * xs, axis=-1, keepdims=True)
            d_b = v_b + xd_b * xs
            xb.append(-xd * v_b + xd_b * d - d_b)
        else:
            (d,) = cc
            xb.append(-lb - 2 * d * d2_bar[:, None])
    return xb[0] if len(xb) == 1 else xp.concat(xb, axis=-1)


def _off_cut_locus(xp, kinds, x, x_e):
    """1 off, 0 within sqrt(machine eps) of the cut locus of ``x_e`` (a sphere component at
    the antipode of its goal), as `Sphere.near_cut`; None without sphere components."""
    tol2 = _CUT_TOL2[_dt(x)]
    cut = None
    for kind, s in kinds:
        if kind == "S":
            sm = x[:, s] + x_e[s]
            near = xp.sum(sm * sm, axis=-1) < tol2
            cut = near if cut is None else cut | near
    return None if cut is None else xp.cast(~cut, x)


class _Generic:
    """The manifold's own maps on flat arrays, for manifolds without a fast path (none of the
    built-in ones: `component_kinds` covers R^n, S^n, SPD(n) and their products)."""

    def __init__(self, m: Manifold, x, x_e):
        self.m, self.X, self.Xe = m, m.from_flat(x), m.from_flat(x_e)

    def proj(self, v):
        return self.m.to_flat(self.m.proj(self.X, self.m.from_flat(v)))

    def rgrad(self, q):
        return self.m.to_flat(self.m.egrad2rgrad(self.X, self.m.from_flat(q)))

    def log_sqdist(self):
        log, d2 = self.m.log_sqdist(self.X, self.Xe)
        return self.m.to_flat(log), d2

    def inner(self, a, b):
        return self.m.inner(self.X, self.m.from_flat(a), self.m.from_flat(b))


def _convex(xp, aH, X, W, bW, u, Us, width):
    """The ICNN ``C`` on ``F = [aH, X]`` with the folded weights: ``(yv, pre, zs, sig, cval)``,
    its input, per layer the pre-activations, their softplus and sigmoid, and its value per
    row."""
    yv = xp.concat([aH, X], axis=-1)
    P = yv @ W.T + bW
    pre = [P[:, :width]]
    zs, sig = [], []
    for l in range(len(Us) + 1):
        if l:
            pre.append(P[:, l * width : (l + 1) * width] + zs[-1] @ Us[l - 1].T)
        z_, s_ = xp.softplus_sigmoid(pre[-1])
        zs.append(z_)
        sig.append(s_)
    return yv, pre, zs, sig, zs[-1] @ u + P[:, -1]


def _rehu(xp, zc, dr):
    """The ReHU of width ``dr`` at ``zc`` and its derivative."""
    zcl = xp.clip(zc, 0.0, dr)
    return zcl * zcl / (2 * dr) + xp.relu(zc - dr), zcl / dr


def stable_field_forward(
    xp, info, x, x_e, W, bW, u, Us, Wt, bt, hp, manifold=None, value_only: bool = False
):
    """``(f, cache)``: the stable field on a flat batch ``x (N, m)``; ``cache`` also holds
    ``V`` and ``G`` (= grad V) and what `stable_field_backward` needs.

    ``info = (kinds, alpha, eps, rehu_d, manek_kolter, icnn_width, tiny, chart, body)`` with
    ``kinds`` from `component_kinds`, or None together with ``manifold`` for the generic path
    (forward only); ``chart``: the networks read SPD(2) components in the log chart at the goal
    (`snmode_drake.runtime.chart`), else the flat ambient coordinates; ``body``: the base field
    reads ``h`` in a body frame on SPD and S^3 components (`base_field`). ``value_only``: ``V``
    alone, as ``(None, {"V": V})``, without the base network and the gradient.
    """
    kinds, alpha, eps, dr, mk, width, tiny, chart, body = info
    N, m = x.shape
    geo = None if kinds is not None else _Generic(manifold, x, x_e)
    sp = None
    if geo is None:
        keep = _off_cut_locus(xp, kinds, x, x_e)
        if any(kind == "P" for kind, _ in kinds):
            sp = _spd_geometry(xp, kinds, x)
    else:
        cut = manifold.near_cut(geo.Xe, geo.X, float(np.finfo(_dt(x)).eps) ** 0.5)
        keep = None if cut is None else xp.cast(~cut, x)
    nH = W.shape[1] - m
    h1 = Wt.shape[0] - nH
    A1 = Wt[h1:]
    X = xp.concat([x, x_e[None]], axis=0)  # the last row is x_e: h(x_e), C(F(x_e)) alike
    blocks = None
    if chart:  # kinds: a chart model has an SPD(2) component (`chart.require_blocks`)
        X, blocks = _chart.chart_inputs(xp, kinds, X, x_e)
        blocks = _chart.head(blocks, N)
    if value_only:  # C(F(x)) from H alone, the ReHU and eps d^2
        cval = _convex(xp, xp.tanh(X @ A1.T + bt[h1:]), X, W, bW, u, Us, width)[-1]
        s = _rehu(xp, cval[:N] - cval[N:], dr)[0]
        d2 = _log_sqdist(xp, kinds, x, x_e, sp)[1] if geo is None else geo.log_sqdist()[1]
        return None, {"V": s + eps * d2}
    T = xp.tanh(X @ Wt.T + bt)  # first hidden layers of h and H in one matmul
    aH = T[:, h1:]
    # base network h on all rows
    ys = [X, T[:, :h1]]
    a = ys[1]
    for i in range(len(hp) // 2 - 1):
        a = xp.tanh(a @ hp[2 * i].T + hp[2 * i + 1])
        ys.append(a)
    hout = a @ hp[-2].T + hp[-1]
    r = hout[:N] - hout[N:] if not mk else hout[:N]
    if geo is None:
        g, roots = base_field(xp, kinds, x, r, body)
    else:
        g, roots = geo.proj(r), None
    # convex part C(F(x)) (folded weights) and its Euclidean gradient, on all rows
    yv, pre, zs, sig, cval = _convex(xp, aH, X, W, bW, u, Us, width)
    L = len(Us) + 1
    deltas = [None] * L
    ms = [None] * L
    deltas[L - 1] = u * sig[L - 1][:N]
    for l in range(L - 1, 0, -1):
        ms[l] = deltas[l] @ Us[l - 1]
        deltas[l - 1] = ms[l] * sig[l - 1][:N]
    Delta = xp.concat(deltas, axis=-1) if L > 1 else deltas[0]
    gy = Delta @ W[:-1] + W[-1]
    gaH = gy[:, :nH]
    om = 1 - aH[:N] * aH[:N]
    tt = gaH * om
    e = gy[:, nH:] + tt @ A1
    e_in = e
    if blocks:  # the Euclidean gradient in x from the one in the networks' inputs
        e = _chart.chart_inputs_vjp(xp, blocks, e_in)
    zc = cval[:N] - cval[N:]
    s, ds = _rehu(xp, zc, dr)
    if geo is None:
        log_e, d2, lcache = _log_sqdist(xp, kinds, x, x_e, sp)
    else:
        (log_e, d2), lcache = geo.log_sqdist(), None
    V = s + eps * d2
    q = ds[:, None] * e
    G = (_rgrad(xp, kinds, sp, x, q) if geo is None else geo.rgrad(q)) - (2 * eps) * log_e
    # stability projection
    DG = None
    if geo is None:
        DG = _dual(xp, kinds, sp, G)
        sg = xp.sum(DG * g, axis=-1) + alpha * V
        n = xp.sum(DG * G, axis=-1) + tiny
    else:
        sg = geo.inner(G, g) + alpha * V
        n = geo.inner(G, G) + tiny
    rr = xp.relu(sg)
    k = rr / n
    f = g - k[:, None] * G
    if keep is not None:
        f = f * keep[:, None]
    cache = dict(
        x=x,
        keep=keep,
        W=W,
        u=u,
        Wt=Wt,
        A1=A1,
        Us=Us,
        hp=hp,
        ys=ys,
        pre=pre,
        zs=zs,
        sig=sig,
        deltas=deltas,
        ms=ms,
        r=r,
        roots=roots,
        yv=yv,
        aH=aH,
        om=om,
        gaH=gaH,
        tt=tt,
        Delta=Delta,
        e=e,
        e_in=e_in,
        blocks=blocks,
        q=q,
        ds=ds,
        zc=zc,
        G=G,
        g=g,
        V=V,
        sg=sg,
        rr=rr,
        n=n,
        k=k,
        lcache=lcache,
        sp=sp,
        DG=DG,
    )
    return f, cache


def stable_field_backward(xp, info, c, fb):
    """Gradients ``(x, W, bW, u, Us, Wt, bt, hp)`` of ``<fb, f>`` (reverse mode through
    `stable_field_forward`, step by step)."""
    kinds, alpha, eps, dr, mk, width, tiny, chart, body = info
    x, W, u, A1, Us, hp = c["x"], c["W"], c["u"], c["A1"], c["Us"], c["hp"]
    ys, zs, sig, deltas, ms = c["ys"], c["zs"], c["sig"], c["deltas"], c["ms"]
    aH, G, g, n, k = c["aH"], c["G"], c["g"], c["n"], c["k"]
    N = x.shape[0]
    L = len(Us) + 1
    nH = A1.shape[0]
    if c["keep"] is not None:
        fb = fb * c["keep"][:, None]
    # projection f = g - k G, k = relu(<G, g> + alpha V) / (<G, G> + tiny)
    sp, DG = c["sp"], c["DG"]
    p = xp.sum(fb * G, axis=-1)
    on = xp.cast(c["sg"] > 0, x)
    a_ = p * on / n
    b_ = p * c["rr"] / (n * n)
    # <., .>_x: dot products on R and S; on SPD also a function of x (_dual, _inner_x_vjp)
    Dg = _dual(xp, kinds, sp, g)
    g_b = fb - a_[:, None] * DG
    G_b = (2 * b_)[:, None] * DG - k[:, None] * fb - a_[:, None] * Dg
    V_b = -alpha * a_
    # G = rgrad_x(q) - 2 eps log_x(x_e);  V = s + eps d2
    q_b, x_b = _rgrad_vjp(xp, kinds, sp, x, c["q"], G_b)
    if sp is not None:
        x_b = x_b + _inner_x_vjp(xp, kinds, sp, G, DG, g, -a_, b_)
    x_b = x_b + _log_sqdist_vjp(xp, kinds, x, c["lcache"], -2 * eps * G_b, eps * V_b, sp)
    e_b = c["ds"][:, None] * q_b
    ds_b = xp.sum(q_b * c["e"], axis=-1)
    blocks = c["blocks"]
    if blocks:  # e = J^T e_in with J the chart's Jacobian at x
        e_b, xc_b = _chart.chart_inputs_jvp(xp, blocks, e_b, c["e_in"])
        x_b = x_b + xc_b
    zc = c["zc"]
    inside = xp.cast((zc > 0) & (zc < dr), x)
    zc_b = V_b * c["ds"] + ds_b * inside / dr
    c_b = xp.concat([zc_b, -xp.sum(zc_b, axis=0, keepdims=True)], axis=0)  # rows x, x_e
    # e = gy[:, nH:] + (gaH * om) A1,  gy = Delta W[:-1] + W[-1]
    A1_b = c["tt"].T @ e_b
    t_b = e_b @ A1.T
    gaH_b = t_b * c["om"]
    aH_b = xp.concat([-2 * t_b * c["gaH"] * aH[:N], xp.zeros_like(aH[N:])], axis=0)
    gy_b = xp.concat([gaH_b, e_b], axis=-1)
    Delta_b = gy_b @ W[:-1].T
    W_b = xp.concat([c["Delta"].T @ gy_b, xp.sum(gy_b, axis=0, keepdims=True)], axis=0)
    d_b = [Delta_b[:, l * width : (l + 1) * width] for l in range(L)]
    sig_b = [xp.zeros_like(s_[:N]) for s_ in sig]
    U_b = [xp.zeros_like(U) for U in Us]
    for l in range(1, L):  # delta_{l-1} = (delta_l U_l) * sig_{l-1}
        m_b = d_b[l - 1] * sig[l - 1][:N]
        sig_b[l - 1] = sig_b[l - 1] + d_b[l - 1] * ms[l]
        d_b[l] = d_b[l] + m_b @ Us[l - 1].T
        U_b[l - 1] = U_b[l - 1] + deltas[l].T @ m_b
    u_b = xp.sum(d_b[L - 1] * sig[L - 1][:N], axis=0)  # delta_{L-1} = u * sig_{L-1}
    sig_b[L - 1] = sig_b[L - 1] + d_b[L - 1] * u
    # forward ICNN chain: c = z_{L-1} u + P[:, -1]
    u_b = u_b + c_b @ zs[-1]
    z_b = c_b[:, None] * u
    P_parts = [None] * L
    for l in range(L - 1, -1, -1):
        sl = sig[l]
        sb = xp.concat([sig_b[l], xp.zeros_like(sl[N:])], axis=0)
        pre_b = z_b * sl + sb * sl * (1 - sl)
        P_parts[l] = pre_b
        if l >= 1:
            z_b = pre_b @ Us[l - 1]
            U_b[l - 1] = U_b[l - 1] + pre_b.T @ zs[l - 1]
    P_b = xp.concat([*P_parts, c_b[:, None]], axis=-1)
    W_b = W_b + P_b.T @ c["yv"]
    bW_b = xp.sum(P_b, axis=0)
    yv_b = P_b @ W
    aH_b = aH_b + yv_b[:, :nH]
    apre_b = aH_b * (1 - aH * aH)
    X_b = yv_b[:, nH:]
    # base field g = proj_x(r) (or its body-frame form), r = h(x) - h(x_e)
    r_b, xg_b = _base_field_vjp(xp, kinds, x, c["r"], c["roots"], g_b)
    x_b = x_b + xg_b
    last = xp.zeros_like(r_b[:1]) if mk else -xp.sum(r_b, axis=0, keepdims=True)
    y_b = xp.concat([r_b, last], axis=0)
    hp_b = [None] * len(hp)
    hp_b[-2] = y_b.T @ ys[-1]
    hp_b[-1] = xp.sum(y_b, axis=0)
    y_b = y_b @ hp[-2]
    for i in range(len(hp) // 2 - 2, -1, -1):
        ap_b = y_b * (1 - ys[i + 2] * ys[i + 2])
        hp_b[2 * i] = ap_b.T @ ys[i + 1]
        hp_b[2 * i + 1] = xp.sum(ap_b, axis=0)
        y_b = ap_b @ hp[2 * i]
    # the stacked first layers of h and H
    T_b = xp.concat([y_b * (1 - ys[1] * ys[1]), apre_b], axis=-1)
    Wt_b = T_b.T @ ys[0]
    Wt_b = xp.concat([Wt_b[: Wt_b.shape[0] - nH], Wt_b[Wt_b.shape[0] - nH :] + A1_b], axis=0)
    bt_b = xp.sum(T_b, axis=0)
    X_b = X_b + T_b @ c["Wt"]
    x_b = x_b + (_chart.chart_inputs_vjp(xp, blocks, X_b[:N]) if blocks else X_b[:N])
    return x_b, W_b, bW_b, u_b, U_b, Wt_b, bt_b, hp_b


def unpack(flat, layout):
    out, i = [], 0
    for shape in layout:
        n = 1
        for d in shape:
            n *= d
        out.append(flat[i : i + n].reshape(shape))
        i += n
    return out
