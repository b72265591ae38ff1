"""The stable neural manifold ODE (sNMODE) in torch.

    g(x) = proj_x(h(x) - h(x_e))                                  base field, g(x_e) = 0
    V(x) = ReHU(C(F(x)) - C(F(x_e))) + eps d(x, x_e)^2            Lyapunov function
    f(x) = g(x) - grad V(x) ReLU(L_g V(x) + alpha V(x)) / ||grad V(x)||_x^2

with ``F(x) = [H(x), x]`` (invertible: ``x`` is carried over) and ``C`` an input-convex network.
Then ``L_f V = <grad V, f>_x <= -alpha V``: ``x_e`` is alpha-exponentially stable (quasi-globally
where the manifold has a cut locus, e.g. the antipode of ``x_e`` on S^3, where ``f = 0``).

``grad V`` is written out by hand (a backward pass through ``C`` and ``H`` expressed in
ordinary differentiable torch operations, plus the closed form ``-2 log_x(x_e)`` for the
distance term) rather than taken with ``torch.autograd.grad(create_graph=True)``: training then
needs only a first-order backward through ``f``, which is what makes it cheap (see
``benchmarks/gradient_cost.py``).

This module imports torch; the deployment runtime does not use it.
"""

from __future__ import annotations

import copy
from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import nn
from torch.nn import functional as Fn

from snmode_drake.backend import SOFTPLUS_THRESHOLD, get_ops
from snmode_drake.checks import check_positive
from snmode_drake.manifolds import Manifold, get_manifold
from snmode_drake.model.fused import StableField, component_kinds, pack
from snmode_drake.runtime.chart import chart_inputs, chart_inputs_vjp, require_blocks
from snmode_drake.runtime.field import base_field, has_body_frame, stable_field_forward, unpack
from snmode_drake.solvers import odeint


@dataclass(frozen=True)
class SNMODEConfig:
    """Architecture and stability parameters (all documented defaults).

    Attributes:
        hidden: width of the base network ``h`` (tanh MLP ``R^m -> R^m``).
        depth: hidden layers of ``h``.
        features: output size ``k'`` of the feature network ``H`` (``F(x) = [H(x), x]``).
        feature_hidden: width of ``H``'s one hidden layer (tanh).
        icnn_hidden: width of the ICNN ``C`` (softplus activations, non-negative hidden weights).
        icnn_depth: hidden layers of ``C``.
        alpha: exponential rate: ``L_f V <= -alpha V``  (1/s, in the time unit of the data;
            > 0).
        eps: weight of ``d(x, x_e)^2`` in ``V`` (``V >= eps d^2``).
        rehu_d: width of the smoothed ReLU's quadratic zone.
        manek_kolter: use the unconstrained base field ``g(x) = proj_x(h(x))`` of Manek & Kolter
            (2019), whose equilibrium is not fixed — kept for the comparison experiment only.
        centered: replace the ICNN's linear term ``w`` by ``w - grad C(F(x_e))`` (recomputed with
            the constants): ``C`` stays input-convex, its gradient at ``F(x_e)`` is 0, so
            ``C(F(x)) - C(F(x_e)) >= 0`` everywhere (a Bregman divergence of ``C``) and the
            learned part of ``V`` vanishes nowhere but where ``C`` is flat. False: the paper's
            ``V``, zero wherever ``C(F(x)) < C(F(x_e))`` (near ``x_e`` on one side of the level
            set at least). A model file holds the replaced ``w`` (idempotent), so the runtime
            needs no flag.
        chart: the networks read each SPD(2) component as ``logm(L^-1 X L^-T)`` (``x_e = L
            L^T``), the log chart at the goal (`snmode_drake.runtime.chart`), instead of its
            matrix entries: inputs as large as the distance to the goal, unbounded towards the
            boundary of SPD. Only for manifolds with an SPD(2) component.
        body_frame: the network's output ``r = h(x) - h(x_e)`` is read in a body frame at
            ``x`` (`snmode_drake.runtime.field.base_field`): on each SPD component ``X^1/2
            sym(r) X^1/2`` (its affine-invariant norm is that of ``sym(r)`` wherever ``X`` is),
            on each S^3 component ``q (x) [0, r_1, r_2, r_3]``, instead of ``proj_x(r)``. A true
            vector field: integrate it with the ``exp`` (or ``dc``) solver; the ``ts`` solver
            reads a field as a velocity in the chart at ``x_e``, which this one is not. Only
            for manifolds with an SPD or S^3 component.
    """

    hidden: int = 64
    depth: int = 2
    features: int = 16
    feature_hidden: int = 64
    icnn_hidden: int = 64
    icnn_depth: int = 2
    alpha: float = 0.1
    eps: float = 1e-3
    rehu_d: float = 0.1
    manek_kolter: bool = False
    centered: bool = False
    chart: bool = False
    body_frame: bool = False

    def __post_init__(self):
        for name in ("hidden", "depth", "features", "feature_hidden", "icnn_hidden", "icnn_depth"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                raise ValueError(f"SNMODEConfig.{name}: must be a positive integer, got {v!r}")
        for name in ("alpha", "eps", "rehu_d"):  # alpha = 0 would certify no rate at all
            check_positive(f"SNMODEConfig.{name}", getattr(self, name))
        for name in ("manek_kolter", "centered", "chart", "body_frame"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"SNMODEConfig.{name}: must be true or false")

    def to_dict(self) -> dict:
        return asdict(self)


class _MLP(nn.Module):
    """tanh MLP with a hand-written vector-Jacobian product."""

    def __init__(self, n_in: int, width: int, depth: int, n_out: int):
        super().__init__()
        sizes = [n_in] + [width] * depth + [n_out]
        self.layers = nn.ModuleList(
            nn.Linear(a, b) for a, b in zip(sizes[:-1], sizes[1:], strict=True)
        )
        _no_standardization(self)

    @property
    def input_layer(self) -> nn.Linear:
        return self.layers[0]

    def first(self):
        """The first layer's ``(weight, bias)`` acting on ``x`` (`standardize_inputs`)."""
        return _first(self)

    def forward(self, x, keep: bool = False, first=None):
        """``first``: `first()` when already computed (once per solution, not per step)."""
        acts = []
        for i, layer in enumerate(self.layers[:-1]):
            x = torch.tanh(Fn.linear(x, *(first or self.first())) if i == 0 else layer(x))
            acts.append(x)
        out = self.layers[-1](x)
        return (out, acts) if keep else out

    def vjp(self, acts, v):
        """``J^T v`` at the input whose hidden activations are ``acts``."""
        v = v @ self.layers[-1].weight
        weights = [self.first()[0]] + [layer.weight for layer in self.layers[1:-1]]
        for weight, a in zip(reversed(weights), reversed(acts), strict=True):
            v = (v * (1 - a * a)) @ weight
        return v


def _no_standardization(module: nn.Module) -> None:
    module.register_buffer("in_shift", None)
    module.register_buffer("in_scale", None)


def _first(module: nn.Module):
    """``(W / s, b - (W / s) mu)``: ``module``'s input layer ``W (y - mu) / s + b`` written on
    ``y``, with ``mu, s`` its input shift and scale (``(W, b)`` itself when it has none)."""
    lin = module.input_layer
    if module.in_scale is None:
        return lin.weight, lin.bias
    w = lin.weight / module.in_scale
    return w, lin.bias - w @ module.in_shift


class _ICNN(nn.Module):
    """Input-convex network ``C: R^p -> R`` (Amos et al. 2017) with its input gradient.

    ``z_0 = s(W_0 y + b_0)``, ``z_l = s(U_l z_(l-1) + W_l y + b_l)``, ``C = u^T z_L + w^T y``;
    ``s`` = softplus (convex, non-decreasing), ``U_l, u >= 0`` through a softplus
    reparametrisation. Convex in ``y``. The input layers ``W_l`` of all depths are one matmul.
    """

    def __init__(self, n_in: int, width: int, depth: int):
        super().__init__()
        self.width, self.depth = width, depth
        self.W = nn.Linear(n_in, width * depth)
        self.U_raw = nn.ParameterList(
            nn.Parameter(torch.randn(width, width) / width - 1.0) for _ in range(depth - 1)
        )
        self.u_raw = nn.Parameter(torch.randn(width) / width - 1.0)
        self.w = nn.Parameter(torch.zeros(n_in))
        _no_standardization(self)

    @property
    def input_layer(self) -> nn.Linear:
        return self.W

    def linear(self):
        """``(W, b, w)``: the input layers ``W y + b`` and the linear term ``w^T y`` as they
        act on ``y`` (`standardize_inputs`; the linear term's shift is a constant, which ``V``
        does not see, so it is left out)."""
        W, b = _first(self)
        w = self.w if self.in_scale is None else self.w / self.in_scale
        return W, b, w

    def positive_weights(self):
        """``([U_1, ..., U_L], u)`` after the non-negativity reparametrisation."""
        return [_softplus(U) for U in self.U_raw], _softplus(self.u_raw)

    def forward(self, y, weights=None):
        """``(C(y), dC/dy)``; ``weights`` = `positive_weights()` when already computed, or
        ``(Us, u, w)`` with a linear term ``w`` in place of `linear`'s."""
        weights = weights if weights is not None else self.positive_weights()
        Us, u = weights[:2]
        W, b, w = self.linear()
        if len(weights) > 2:
            w = weights[2]
        Wy = Fn.linear(y, W, b)
        k = self.width
        pre = [Wy[..., :k]]
        z = _softplus(pre[0])
        for l, U in enumerate(Us, start=1):
            pre.append(z @ U.T + Wy[..., l * k : (l + 1) * k])
            z = _softplus(pre[-1])
        c = z @ u + y @ w
        # Backward by hand, delta_l = dC/d(pre_l); the W_l blocks again in one matmul.
        deltas = [u * torch.sigmoid(pre[-1])]
        for l in range(len(Us) - 1, -1, -1):
            deltas.append((deltas[-1] @ Us[l]) * torch.sigmoid(pre[l]))
        delta = torch.cat(deltas[::-1], dim=-1) if len(deltas) > 1 else deltas[0]
        return c, w + delta @ W


def _softplus(x):
    return Fn.softplus(x, threshold=SOFTPLUS_THRESHOLD)


def rehu(z, d: float):
    """Smoothed ReLU: 0 for z <= 0, z^2/(2d) on (0, d), z - d/2 beyond; and its derivative."""
    zc = torch.clamp(z, 0.0, d)
    return zc * zc / (2 * d) + torch.relu(z - d), zc / d


class SNMODE(nn.Module):
    """sNMODE on a manifold with equilibrium ``x_e`` (fixed by construction).

    Points are ``(..., *manifold.point_shape)`` tensors (e.g. ``(..., 4)`` unit quaternions
    ``[w, x, y, z]`` on S^3, ``(..., 2, 2)`` on SPD(2), flat 7-vectors on R^3 x S^3).

    Methods: ``g(x)``, ``V(x)``, ``grad_V(x)`` (Riemannian), ``f(x)`` (= ``forward``),
    ``lie_derivative(x, field)``, ``solve(x0, t, ...)``.
    """

    def __init__(
        self,
        manifold: Manifold | str,
        x_e,
        config: SNMODEConfig | None = None,
        *,
        dtype: torch.dtype = torch.float64,
        seed: int | None = None,
    ):
        super().__init__()
        self.manifold = get_manifold(manifold)
        self.config = config if config is not None else SNMODEConfig()
        if not isinstance(self.config, SNMODEConfig):
            raise ValueError(f"config: expected an SNMODEConfig, got {type(config).__name__}")
        if isinstance(x_e, np.ndarray):
            x_e = x_e.copy()  # datasets hand out read-only arrays
        x_e = torch.as_tensor(x_e, dtype=dtype)
        if tuple(x_e.shape) != self.manifold.point_shape:
            raise ValueError(
                f"x_e: expected one point of {self.manifold.name} with shape "
                f"{self.manifold.point_shape}, got shape {tuple(x_e.shape)}"
            )
        self.manifold.check_point(x_e, "x_e")
        self.register_buffer("x_e", self.manifold.projx(x_e))
        self._kinds = component_kinds(self.manifold)
        if self.config.chart:
            require_blocks(self._kinds, self.manifold.name)
        if self.config.body_frame and not has_body_frame(self._kinds):
            raise ValueError(
                f"SNMODEConfig.body_frame: {self.manifold.name} has no SPD or S^3 component to "
                "read in a body frame"
            )
        m = self.manifold.ambient_size
        c = self.config
        if seed is not None:
            state = torch.random.get_rng_state()
            torch.manual_seed(seed)
        self.h = _MLP(m, c.hidden, c.depth, m)
        self.H = _MLP(m, c.feature_hidden, 1, c.features)
        self.C = _ICNN(c.features + m, c.icnn_hidden, c.icnn_depth)
        if seed is not None:
            torch.random.set_rng_state(state)
        self.to(dtype)

    # --- pieces -------------------------------------------------------------------------------
    @property
    def alpha(self) -> float:
        return self.config.alpha

    @property
    def variant(self) -> str:
        return "manek_kolter" if self.config.manek_kolter else "snmode"

    # --- input standardisation (a training-time parametrisation) ------------------------------
    def _input_layers(self):
        """The modules that read ``x`` and the slice of their input that ``x`` fills."""
        k = self.config.features
        return ((self.h, slice(None)), (self.H, slice(None)), (self.C, slice(k, None)))

    @property
    def standardized(self) -> bool:
        return self.h.in_scale is not None

    @torch.no_grad()
    def standardize_inputs(self, shift, scale, *, keep_function: bool = False) -> SNMODE:
        """Let the networks read ``(x - shift) / scale`` (flat ambient coordinates): their first
        layers hold ``W'`` with ``W = W' / scale``, ``b = b' - W shift``, which is what the
        optimiser then moves. Data that spread over a small part of a coordinate's range (an
        SPD(2) set 0.1 from its goal) otherwise reach only the near-linear part of a network
        initialised for unit inputs. ``keep_function``: rewrite the weights so that ``f``, ``g``
        and ``V`` stay as they are (the first layers' weights are set to ``W scale``, their
        biases to ``b + W shift``); otherwise the current weights become ``W'`` (a fresh
        network then sees standardised inputs from its initialisation). `folded` and `save`
        give back ordinary weights. Returns ``self``."""
        m = self.manifold.ambient_size
        ref = self.x_e
        shift = torch.as_tensor(np.asarray(shift, dtype=np.float64), dtype=ref.dtype)
        scale = torch.as_tensor(np.asarray(scale, dtype=np.float64), dtype=ref.dtype)
        for name, v in (("shift", shift), ("scale", scale)):
            if tuple(v.shape) != (m,) or not torch.isfinite(v).all():
                raise ValueError(
                    f"standardize_inputs: {name} must be {m} finite numbers (the flat ambient "
                    f"coordinates of {self.manifold.name}), got shape {tuple(v.shape)}"
                )
        if not (scale > 0).all():
            raise ValueError(f"standardize_inputs: scale must be positive, got {scale.tolist()}")
        if keep_function:
            self._fold()
        for mod, part in self._input_layers():
            lin = mod.input_layer
            mu, s = ref.new_zeros(lin.in_features), ref.new_ones(lin.in_features)
            mu[part], s[part] = shift, scale
            if keep_function:
                lin.bias.add_(lin.weight @ mu)
                lin.weight.mul_(s)
                if isinstance(mod, _ICNN):
                    mod.w.mul_(s)
            mod.in_shift, mod.in_scale = mu, s
        return self

    @torch.no_grad()
    def _fold(self) -> None:
        for mod, _ in self._input_layers():
            if mod.in_scale is None:
                continue
            W, b = _first(mod)
            if isinstance(mod, _ICNN):
                mod.w.div_(mod.in_scale)
            mod.input_layer.weight.copy_(W)
            mod.input_layer.bias.copy_(b)
            mod.in_shift = mod.in_scale = None

    def folded(self) -> SNMODE:
        """A copy with any input standardisation folded into ordinary first-layer weights (the
        same ``f``, ``g`` and ``V``); ``self`` is left as it is."""
        out = copy.deepcopy(self)
        out._fold()
        return out

    def _flat(self, x):
        self.manifold.check_shape(x, "x")
        return self.manifold.to_flat(x)

    def _inputs(self, xf):
        """``(y, blocks)``: what the networks read of the flat points ``xf (..., m)``: ``xf``
        itself, or with `SNMODEConfig.chart` its chart coordinates
        (`snmode_drake.runtime.chart.chart_inputs`; ``blocks`` for `_input_vjp`)."""
        if not self.config.chart:
            return xf, None
        m = self.manifold.ambient_size
        y, blocks = chart_inputs(
            get_ops(xf), self._kinds, xf.reshape(-1, m), self.manifold.to_flat(self.x_e)
        )
        return y.reshape(xf.shape), blocks

    def _input_vjp(self, blocks, cot):
        """The gradient in the flat points of one in the networks' inputs (`_inputs`)."""
        if blocks is None:
            return cot
        m = self.manifold.ambient_size
        return chart_inputs_vjp(get_ops(cot), blocks, cot.reshape(-1, m)).reshape(cot.shape)

    def constants(self) -> dict:
        """What does not depend on ``x``, for the current parameters: ``h(x_e)``, ``C(F(x_e))``,
        the ICNN's non-negative weights, and the folded weights of the fused path. Every public
        method recomputes them (``C(F(x_e))`` is never frozen); `field` / `solve` compute them
        once per solution, during which the parameters do not change.

        Folding: ``C``'s input layers act on ``F(x) = [H(x), x]`` with
        ``H(x) = A_2 tanh(A_1 x + c_1) + c_2``, so ``W F(x) + b = (W_H A_2) a + W_x x +
        (b + W_H c_2)`` with ``a = tanh(A_1 x + c_1)``: one matmul on ``[a, x]`` gives every
        ICNN input layer and, as a last row, the linear term ``w^T F(x)``.
        """
        xe, _ = self._inputs(self.manifold.to_flat(self.x_e))
        Us, u = self.C.positive_weights()
        z_e = torch.cat([self.H(xe), xe], dim=-1)
        c_e, dc_e = self.C(z_e, (Us, u))
        k = self.config.features
        A2, c2 = self.H.layers[1].weight, self.H.layers[1].bias
        W, b, w = self.C.linear()
        if self.config.centered:  # C(y) - grad C(F(x_e)) . y: the same C up to a linear term
            w = w - dc_e
            c_e = c_e - z_e @ dc_e
        WH, Wx, wH, wx = W[:, :k], W[:, k:], w[:k], w[k:]
        (hW, hb), (HW, Hb) = self.h.first(), self.H.first()
        consts = {
            "h_e": self.h(xe, first=(hW, hb)),
            "h_first": (hW, hb),
            "C_e": c_e,
            "U": Us,
            "u": u,
            "w": w,
            "W": torch.cat([torch.cat([WH @ A2, Wx], 1), torch.cat([wH @ A2, wx])[None]], 0),
            "b": torch.cat([b + WH @ c2, (wH @ c2)[None]]),
        }
        # everything the fused field reads, as one vector: one autograd input per call
        hp = [t for layer in self.h.layers[1:] for t in (layer.weight, layer.bias)]
        Wt = torch.cat([hW, HW])
        bt = torch.cat([hb, Hb])
        consts["packed"] = pack([consts["W"], consts["b"], u, *Us, Wt, bt, *hp])
        return consts

    def g(self, x, consts: dict | None = None):
        """Base field ``proj_x(h(x) - h(x_e))`` (Manek–Kolter: ``proj_x(h(x))``); with
        `SNMODEConfig.body_frame` its body-frame form on SPD and S^3 components."""
        xf = self._flat(x)
        out = self.h(self._inputs(xf)[0], first=consts["h_first"] if consts else None)
        if not self.config.manek_kolter:
            out = out - (consts or self.constants())["h_e"]
        if self.config.body_frame:
            m = self.manifold.ambient_size
            g = base_field(get_ops(xf), self._kinds, xf.reshape(-1, m), out.reshape(-1, m), True)
            return self.manifold.from_flat(g[0].reshape(out.shape))
        return self.manifold.proj(x, self.manifold.from_flat(out))

    def lyapunov(self, x, consts: dict | None = None):
        """``(V(x), grad V(x))``: value (batch shape) and Riemannian gradient (point shape)."""
        m = self.manifold
        consts = consts or self.constants()
        xf, blocks = self._inputs(self._flat(x))
        hF, acts = self.H(xf, keep=True)
        c, dc = self.C(torch.cat([hF, xf], dim=-1), (consts["U"], consts["u"], consts["w"]))
        k = self.config.features
        egrad = self._input_vjp(blocks, self.H.vjp(acts, dc[..., :k]) + dc[..., k:])
        s, ds = rehu(c - consts["C_e"], self.config.rehu_d)
        eps = self.config.eps
        log_e, d2 = m.log_sqdist(x, self.x_e.expand_as(x))
        V = s + eps * d2
        # grad d(x, x_e)^2 = -2 log_x(x_e)
        grad = m.egrad2rgrad(x, m.from_flat(ds[..., None] * egrad)) - (2 * eps) * log_e
        return V, grad

    def convex_gap(self, x, consts: dict | None = None):
        """``C(F(x)) - C(F(x_e))``, the argument of the ReHU in ``V``: where it is <= 0 the
        learned part of ``V`` vanishes (``V = eps d^2``) and passes no gradient to ``H``, ``C``."""
        consts = consts or self.constants()
        xf, _ = self._inputs(self._flat(x))
        weights = (consts["U"], consts["u"], consts["w"])
        c, _ = self.C(torch.cat([self.H(xf), xf], dim=-1), weights)
        return c - consts["C_e"]

    def V(self, x):
        return self.lyapunov(x)[0]

    def grad_V(self, x):
        return self.lyapunov(x)[1]

    def f(self, x, consts: dict | None = None):
        """The stable field (paper eq. stable-nmode): ``g`` corrected along ``grad V``; 0 on the
        cut locus of ``x_e`` where ``grad V`` is undefined, and 0 at ``x_e``.

        On products of ``R^n``, ``S^n`` and ``SPD(n)`` this runs as one autograd node with a
        hand-written backward (`snmode_drake.model.fused`); elsewhere through `evaluate`. Both use
        the arithmetic of the numpy runtime; `f_reference` is an independent plain-torch
        formulation."""
        if self._kinds is None:
            return self.evaluate(x, consts)["f"]
        self.manifold.check_shape(x, "x")
        consts = consts or self.constants()
        m = self.manifold.ambient_size
        xf = x.reshape(-1, m)
        packed, layout = consts["packed"]
        info = (*self._field_info(), layout, len(consts["U"]))
        out = StableField.apply(info, xf, self.manifold.to_flat(self.x_e), packed)
        return out.reshape(x.shape)

    def _field_info(self) -> tuple:
        """The static part of `snmode_drake.runtime.field`'s ``info`` tuple."""
        c = self.config
        return (
            self._kinds,
            c.alpha,
            c.eps,
            c.rehu_d,
            c.manek_kolter,
            c.icnn_hidden,
            c.chart,
            c.body_frame,
        )

    def evaluate(self, x, consts: dict | None = None) -> dict:
        """``{"f", "V", "grad_V", "g"}`` in one pass of the runtime's arithmetic
        (`snmode_drake.runtime.field`) in torch operations, differentiable by autograd."""
        mf = self.manifold
        mf.check_shape(x, "x")
        consts = consts or self.constants()
        batch = x.shape[: x.ndim - len(mf.point_shape)]
        xf = mf.to_flat(x).reshape(-1, mf.ambient_size)
        packed, layout = consts["packed"]
        ts = unpack(packed, layout)
        n_us = len(consts["U"])
        *head, chart, body = self._field_info()
        info = (*head, torch.finfo(x.dtype).tiny ** 0.5, chart, body)
        f, cache = stable_field_forward(
            get_ops(xf),
            info,
            xf,
            mf.to_flat(self.x_e),
            *ts[:3],
            ts[3 : 3 + n_us],
            *ts[3 + n_us : 5 + n_us],
            ts[5 + n_us :],
            manifold=mf,
        )

        def shape(a):
            return mf.from_flat(a.reshape(*batch, mf.ambient_size))

        return {
            "f": shape(f),
            "V": cache["V"].reshape(batch),
            "grad_V": shape(cache["G"]),
            "g": shape(cache["g"]),
        }

    def f_reference(self, x, consts: dict | None = None):
        """`f` composed of ordinary torch operations (any manifold; the reference the fused
        version is tested against)."""
        m = self.manifold
        consts = consts or self.constants()
        g = self.g(x, consts)
        V, gV = self.lyapunov(x, consts)
        n2 = m.inner(x, gV, gV)
        lg = m.inner(x, gV, g)
        # Convention 0 * x / 0 = 0 where grad V vanishes (for sNMODE only at x_e, where g = 0
        # too; for Manek-Kolter f(x_e) = g(x_e) != 0, the discontinuity the paper points out):
        # a denominator offset far below any attainable ||grad V||^2 > 0 implements it.
        tiny = torch.finfo(n2.dtype).tiny ** 0.5
        scale = torch.relu(lg + self.config.alpha * V) / (n2 + tiny)
        b = (...,) + (None,) * len(m.point_shape)
        out = g - gV * scale[b]
        # On the cut locus of x_e (the antipode on S^3) grad V is undefined: f = 0 there.
        cut = self.on_cut_locus(x)
        if cut is not None:
            out = out * (~cut)[b]
        return out

    forward = f

    def on_cut_locus(self, x):
        """Mask of points within ``sqrt(machine eps)`` of the cut locus of ``x_e`` — on a
        product, of any component's (e.g. one quaternion at the antipode of its goal) — where
        ``grad V`` is undefined and ``f = 0``; None if the manifold has no cut locus. The
        guarantee ``L_f V <= -alpha V`` holds off this set."""
        return self.manifold.near_cut(self.x_e, x, torch.finfo(x.dtype).eps ** 0.5)

    def lie_derivative(self, x, field: str = "f"):
        """``L_v V(x) = <grad V(x), v(x)>_x`` for ``v`` = ``"f"`` or ``"g"``."""
        consts = self.constants()
        v = self.f(x, consts) if field == "f" else self.g(x, consts)
        return self.manifold.inner(x, self.lyapunov(x, consts)[1], v)

    def field(self, which: str = "f"):
        """``x -> f(x)`` (or ``g``) with the constants computed once, for a solver."""
        if which not in ("f", "g"):
            raise ValueError(f"field: must be 'f' or 'g', got {which!r}")
        consts = self.constants()
        fn = self.f if which == "f" else self.g
        return lambda x: fn(x, consts)

    def solve(self, x0, t, *, solver: str = "exp", method: str = "rk4", field: str = "f", **kwargs):
        """Solutions from ``x0`` on the grid ``t``: ``(len(t), *x0.shape)`` (see ``odeint``)."""
        return odeint(
            self.field(field),
            x0,
            t,
            self.manifold,
            solver=solver,
            method=method,
            x_ref=self.x_e,
            **kwargs,
        )

    # --- model files --------------------------------------------------------------------------
    def save(self, path, *, provenance: dict | None = None, demos=None, demo_times=None):
        """Write this model to a model file (`snmode_drake.runtime.modelfile`; atomic).
        ``provenance`` (dataset, solver, config, seed, date, final_loss, ...) is stored as given,
        with the date added if absent; ``demos`` / ``demo_times`` let `snmode verify` check
        along them."""
        import datetime

        from snmode_drake.runtime.modelfile import write_model_file

        # the model file holds ordinary weights: a standardisation is folded in, and a centred
        # C's replaced linear term
        plain = self.folded() if self.standardized else self
        state = plain.state_dict()
        arrays = {k: v.detach().cpu().numpy().astype(np.float64) for k, v in state.items()}
        if self.config.centered:
            arrays["C.w"] = plain.constants()["w"].detach().cpu().numpy().astype(np.float64)
        if demos is not None:
            demos = np.asarray(demos, dtype=np.float64)
            self.manifold.check_point(demos, "demos")
            arrays["demos"] = demos
        if demo_times is not None:
            arrays["demo_times"] = np.asarray(demo_times, dtype=np.float64)
        prov = dict(provenance or {})
        prov.setdefault("date", datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"))
        meta = {
            "variant": self.variant,
            "manifold": self.manifold.name,
            "config": self.config.to_dict(),
            "x_e": arrays["x_e"].tolist(),
            "provenance": prov,
        }
        return write_model_file(path, meta, arrays)

    @classmethod
    def load(cls, path, *, dtype: torch.dtype = torch.float64, allow_unstable: bool = True):
        """A torch model from a model file, for further training (`save`'s inverse)."""
        from snmode_drake.runtime import Model
        from snmode_drake.runtime.modelfile import ModelFileError, read_model_file

        content = read_model_file(path)
        if content.variant == "manek_kolter" and not allow_unstable:
            raise ModelFileError(f"{path}: holds the Manek-Kolter variant")
        Model(content, path=str(path))  # the same architecture checks as the runtime
        # files written before `centered` existed hold the paper's V
        cfg = {"centered": False, **content.meta["config"]}
        config = SNMODEConfig(**{k: cfg[k] for k in SNMODEConfig.__dataclass_fields__})
        model = cls(content.meta["manifold"], content.arrays["x_e"], config, dtype=dtype)
        state = {
            k: torch.as_tensor(v, dtype=dtype)
            for k, v in content.arrays.items()
            if k not in ("demos", "demo_times")
        }
        model.load_state_dict(state)
        model.provenance = dict(content.meta.get("provenance", {}))
        return model
