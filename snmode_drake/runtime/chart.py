"""The networks' inputs in the log chart at the goal (`SNMODEConfig.chart`), for numpy and torch.

An SPD(2) component ``X`` is read as ``logm(L^-1 X L^-T)`` with ``x_e = L L^T`` (its own block
of the goal), flattened to the component's four columns: the chart of the affine-invariant
metric at the goal, so the input's Frobenius norm is ``d(X, x_e)`` and it grows without bound
towards the boundary of SPD (matrix entries stay bounded there). Every other component passes
through unchanged.

The logarithm of a symmetric 2x2 matrix ``W = m I + N`` (``m = tr W / 2``, ``N`` traceless,
``N^2 = s I``) is written without eigenvectors, ``logm W = a I + b N`` with
``a = log(det W) / 2`` and ``b = atanh(sqrt(u)) / sqrt(u) / m``, ``u = s / m^2``, so it and its
derivatives are smooth at repeated eigenvalues (the goal itself): a series below `_SERIES_U`.
"""

from __future__ import annotations

#: below this ``u = s / m^2`` (eigenvalue ratio about 1.6) phi and its derivatives are summed as
#: series (truncation below 1e-20 there; the closed forms lose digits to cancellation as u -> 0)
_SERIES_U = 0.05
_TERMS = 16


def _phi(xp, u):
    """``(phi, phi', phi'')`` at ``u`` for ``phi(u) = atanh(sqrt u) / sqrt u``, ``0 <= u < 1``
    (``phi = sum_k u^k / (2k + 1)``)."""
    small = u < _SERIES_U
    us = xp.where(small, u, 0.0 * u)
    zero = 0.0 * u
    p, dp, ddp = zero, zero, zero
    for k in range(_TERMS - 1, -1, -1):
        c = 1.0 / (2 * k + 1)
        p = p * us + c
        if k >= 1:
            dp = dp * us + k * c
        if k >= 2:
            ddp = ddp * us + k * (k - 1) * c
    uc = xp.where(small, zero + _SERIES_U, u)
    t = xp.sqrt(uc)
    pc = 0.5 * (xp.log1p(t) - xp.log1p(-t)) / t
    om = 1.0 / (1.0 - uc)
    dpc = (om - pc) / (2.0 * uc)
    ddpc = (om * om - 3.0 * dpc) / (2.0 * uc)
    return xp.where(small, p, pc), xp.where(small, dp, dpc), xp.where(small, ddp, ddpc)


def chart_blocks(kinds) -> list[slice]:
    """The flat column slices read in the chart: the SPD(2) components of ``kinds``
    (`snmode_drake.runtime.field.component_kinds`). ValueError for a larger SPD component."""
    out = []
    for kind, s in kinds:
        if kind == "P":
            if s.stop - s.start != 4:
                raise ValueError(
                    "chart: the log-chart inputs are written for SPD(2) components; this "
                    f"manifold has an SPD component of {s.stop - s.start} entries"
                )
            out.append(s)
    return out


def require_blocks(kinds, name: str) -> list[slice]:
    """`chart_blocks` of a manifold (``kinds``: `component_kinds`, None outside R^n, S^n and
    SPD(n) products; ``name`` for the message) whose model reads the chart: ValueError unless
    it has an SPD(2) component and no larger SPD one."""
    blocks = chart_blocks(kinds) if kinds is not None else []
    if not blocks:
        raise ValueError(
            f"model.chart: the networks read SPD(2) components in the log chart at the goal; "
            f"{name} has none"
        )
    return blocks


def _whiten(xp, x_e, s):
    """``L^-1`` of the goal's block ``s`` (``x_e = L L^T``), shape ``(2, 2)``."""
    Xe = x_e[s].reshape(1, 2, 2)
    L = xp.cholesky(Xe)
    return xp.solve(L, xp.eye(2, Xe) + 0.0 * Xe)[0]


def _parts(xp, Li, v):
    """``(m, n1, q)`` of ``Li V Li^T`` for the flat 2x2 blocks ``v (N, 4)``: ``m = tr / 2``,
    ``n1`` half the diagonal's difference, ``q`` the mean of the off-diagonal entries."""
    W = Li @ v.reshape(v.shape[0], 2, 2) @ xp.mT(Li)
    q = 0.5 * (W[:, 0, 1] + W[:, 1, 0])
    return 0.5 * (W[:, 0, 0] + W[:, 1, 1]), 0.5 * (W[:, 0, 0] - W[:, 1, 1]), q


def _to_x(xp, Li, g_m, g_n, g_q):
    """The gradient in the block's flat ``x`` of a function with partials ``g_m, g_n, g_q`` in
    `_parts`' ``(m, n1, q)``: ``Li^T G Li`` with ``G = (g_m I + g_n diag(1, -1) + g_q J) / 2``."""
    top = xp.stack([g_m + g_n, g_q], axis=-1)
    bottom = xp.stack([g_q, g_m - g_n], axis=-1)
    G = 0.5 * xp.stack([top, bottom], axis=-2)
    return (xp.mT(Li) @ G @ Li).reshape(g_m.shape[0], 4)


class _Block:
    """One SPD(2) block of a batch: ``logm W = a I + b N`` and the partials of ``a(m, s)``,
    ``b(m, s)`` to second order (``s = n1^2 + q^2``, ``u = s / m^2``)."""

    def __init__(self, xp, s, Li, x):
        self.s, self.Li = s, Li
        m, n1, q = _parts(xp, Li, x[:, s])
        sq = n1 * n1 + q * q
        det = m * m - sq
        u = sq / (m * m)
        ph, dph, ddph = _phi(xp, u)
        m2 = m * m
        self.m, self.n1, self.q = m, n1, q
        self.a = 0.5 * xp.log(det)
        self.b = ph / m
        self.a_m, self.a_s = m / det, -0.5 / det
        self.b_m, self.b_s = -(ph + 2.0 * u * dph) / m2, dph / (m2 * m)
        d2 = det * det
        self.a_mm, self.a_ms, self.a_ss = -(m2 + sq) / d2, m / d2, -0.5 / d2
        self.b_mm = (2.0 * ph + 10.0 * u * dph + 4.0 * u * u * ddph) / (m2 * m)
        self.b_ms = -(3.0 * dph + 2.0 * u * ddph) / (m2 * m2)
        self.b_ss = ddph / (m2 * m2 * m)

    _ROWS = (
        *("m", "n1", "q", "a", "b"),
        *("a_m", "a_s", "b_m", "b_s"),
        *("a_mm", "a_ms", "a_ss", "b_mm", "b_ms", "b_ss"),
    )

    def head(self, n: int) -> _Block:
        """The block of the batch's first ``n`` rows."""
        out = object.__new__(_Block)
        out.s, out.Li = self.s, self.Li
        for k in self._ROWS:
            setattr(out, k, getattr(self, k)[:n])
        return out

    def value(self, xp):
        a, b = self.a, self.b
        return xp.stack([a + b * self.n1, b * self.q, b * self.q, a - b * self.n1], axis=-1)

    def vjp(self, xp, c):
        """``x_bar`` of `value` for the flat cotangent ``c (N, 4)``."""
        T, dC, oC = c[:, 0] + c[:, 3], c[:, 0] - c[:, 3], c[:, 1] + c[:, 2]
        K = self.n1 * dC + self.q * oC
        ks = self.a_s * T + self.b_s * K
        g_m = self.a_m * T + self.b_m * K
        return _to_x(
            xp, self.Li, g_m, 2 * ks * self.n1 + self.b * dC, 2 * ks * self.q + self.b * oC
        )

    def jvp_and_curvature(self, xp, v, c):
        """``(J v, x_bar)``: the derivative of `value` along the flat direction ``v (N, 4)``, and
        the gradient in ``x`` of ``<c, J(x) v>`` at fixed ``v``, ``c``."""
        dm, dn, dq = _parts(xp, self.Li, v)
        n1, q, b = self.n1, self.q, self.b
        ds = 2.0 * (n1 * dn + q * dq)
        da = self.a_m * dm + self.a_s * ds
        db = self.b_m * dm + self.b_s * ds
        jv = xp.stack(
            [da + db * n1 + b * dn, db * q + b * dq, db * q + b * dq, da - db * n1 - b * dn],
            axis=-1,
        )
        T, dC, oC = c[:, 0] + c[:, 3], c[:, 0] - c[:, 3], c[:, 1] + c[:, 2]
        K = n1 * dC + q * oC
        P = dn * dC + dq * oC
        p_m = T * (self.a_mm * dm + self.a_ms * ds) + K * (self.b_mm * dm + self.b_ms * ds)
        p_m = p_m + self.b_m * P
        p_s = T * (self.a_ms * dm + self.a_ss * ds) + K * (self.b_ms * dm + self.b_ss * ds)
        p_s = p_s + self.b_s * P
        w = 2.0 * (T * self.a_s + K * self.b_s)
        p_n = 2.0 * p_s * n1 + w * dn + db * dC
        p_q = 2.0 * p_s * q + w * dq + db * oC
        return jv, _to_x(xp, self.Li, p_m, p_n, p_q)


def _splice(xp, x, blocks, values):
    """``x`` with the columns of each block replaced by its value."""
    parts, at = [], 0
    for blk, v in zip(blocks, values, strict=True):
        parts.append(x[:, at : blk.s.start])
        parts.append(v)
        at = blk.s.stop
    parts.append(x[:, at:])
    return xp.concat([t for t in parts if t.shape[1]], axis=-1)


def chart_inputs(xp, kinds, x, x_e):
    """``(y, blocks)``: the networks' inputs ``y (N, m)`` of the flat batch ``x (N, m)``
    (module docstring); ``blocks`` is what `chart_inputs_vjp` and `chart_inputs_jvp` need."""
    blocks = [_Block(xp, s, _whiten(xp, x_e, s), x) for s in chart_blocks(kinds)]
    if not blocks:
        return x, blocks
    return _splice(xp, x, blocks, [b.value(xp) for b in blocks]), blocks


def head(blocks, n: int) -> list:
    """`chart_inputs`' ``blocks`` for the batch's first ``n`` rows."""
    return [b.head(n) for b in blocks]


def chart_inputs_vjp(xp, blocks, cot):
    """``x_bar`` of `chart_inputs` for the cotangent ``cot (N, m)`` of its ``y``."""
    if not blocks:
        return cot
    return _splice(xp, cot, blocks, [b.vjp(xp, cot[:, b.s]) for b in blocks])


def chart_inputs_jvp(xp, blocks, v, c):
    """``(J v, x_bar)`` of `chart_inputs` (Jacobian ``J`` at ``x``): its derivative along ``v``
    and the gradient in ``x`` of ``<c, J v>`` at fixed ``v`` and ``c`` (zero outside the
    chart's blocks), for the reverse mode of ``J^T c``."""
    if not blocks:
        return v, xp.zeros_like(v)
    out = [b.jvp_and_curvature(xp, v[:, b.s], c[:, b.s]) for b in blocks]
    jv = _splice(xp, v, blocks, [o[0] for o in out])
    xb = _splice(xp, xp.zeros_like(v), blocks, [o[1] for o in out])
    return jv, xb
