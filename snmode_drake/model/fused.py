"""The stable field ``f`` as one autograd node with a hand-written backward pass.

Training differentiates through ``f``, which contains ``grad V``: a second derivative. Built
from ordinary torch operations (``SNMODE.f_reference``) that costs ~100 autograd nodes per
evaluation, and on the small tensors of a control-size problem the cost is per node, not per
flop. Here forward and backward are written out by hand (reverse mode through every step of
`SNMODE.f_reference`, in the same floating-point order, so both agree to rounding), as one
``torch.autograd.Function``.

The arithmetic is written once against the array namespace of `snmode_drake.backend` and
runs on numpy for CPU tensors: on arrays of a few hundred numbers numpy's per-operation cost is a
fraction of torch's, and that cost is all there is. Other devices run it in torch.

Supported: products of ``R^n``, ``S^n`` and ``SPD(n)`` (affine-invariant metric, written with
Cholesky factors and eigendecompositions of the whitened matrices, `snmode_drake.runtime.field`);
`SNMODE.f` falls back to `SNMODE.evaluate` (autograd) on any other manifold.
``h(x_e)`` and ``C(F(x_e))`` are recomputed at every call as an extra row of the batch, which
also makes ``f(x_e) = 0`` exact. First derivatives only (``once_differentiable``).
"""

from __future__ import annotations

import torch
from torch.autograd.function import once_differentiable

from snmode_drake.backend import get_ops
from snmode_drake.runtime.field import (
    component_kinds,
    stable_field_backward,
    stable_field_forward,
    unpack,
)

__all__ = ["StableField", "component_kinds", "pack"]


def pack(tensors) -> tuple[torch.Tensor, tuple]:
    """``(flat, layout)``: the tensors concatenated into one vector, and their shapes."""
    return torch.cat([t.reshape(-1) for t in tensors]), tuple(tuple(t.shape) for t in tensors)


class StableField(torch.autograd.Function):
    """``f(x)`` of `SNMODE` as one autograd node (`SNMODE.f_reference` is the same computation
    in plain torch).

    ``apply(info, x (N, m), x_e (m,), packed)``, ``info = (kinds, alpha, eps, rehu_d,
    manek_kolter, icnn_width, chart, body_frame, layout, n_U)``; ``packed`` (`pack`) holds
    ``W, bW, u, U_1..U_n``, the stacked first layers ``[B_1; A_1], [b_1; c_1]`` of ``h`` and
    ``H``, and the later weights and biases of ``h``: the folded / non-negative Lyapunov weights
    of `SNMODE.constants` and the networks' own parameters. One packed input keeps the
    autograd engine's per-call work to one gradient.
    """

    @staticmethod
    def forward(ctx, info, x, x_e, packed):
        kinds, alpha, eps, dr, mk, width, chart, body, layout, n_us = info
        numpy = x.device.type == "cpu"
        conv = (lambda t: None if t is None else t.detach().numpy()) if numpy else (lambda t: t)
        ts = unpack(conv(packed), layout)
        W, bW, u = ts[:3]
        Us, (Wt, bt), hp = ts[3 : 3 + n_us], ts[3 + n_us : 5 + n_us], ts[5 + n_us :]
        xv = conv(x)
        xp = get_ops(xv)
        tiny = float(torch.finfo(x.dtype).tiny) ** 0.5
        full = (kinds, alpha, eps, dr, mk, width, tiny, chart, body)
        f, cache = stable_field_forward(xp, full, xv, conv(x_e), W, bW, u, Us, Wt, bt, hp)
        ctx.full, ctx.cache, ctx.numpy = full, cache, numpy
        return torch.from_numpy(f) if numpy else f

    @staticmethod
    @once_differentiable
    def backward(ctx, fb):
        fbv = fb.detach().numpy() if ctx.numpy else fb
        xp = get_ops(fbv)
        x_b, W_b, bW_b, u_b, U_b, Wt_b, bt_b, hp_b = stable_field_backward(
            xp, ctx.full, ctx.cache, fbv
        )
        ctx.cache = None
        flat = xp.concat([t.reshape(-1) for t in (W_b, bW_b, u_b, *U_b, Wt_b, bt_b, *hp_b)], axis=0)
        if ctx.numpy:
            x_b, flat = torch.from_numpy(x_b), torch.from_numpy(flat)
        return None, x_b, None, flat
