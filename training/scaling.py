"""Training SPD models at unit scale, exactly.

The networks read the flat ambient coordinates of a point. On SPD(n) those are matrix entries
of the data's scale (the Riemannian LASA goal is ``100 I``), which saturates the tanh and
softplus layers at initialisation and leaves the tangent outputs (entries of order ``100`` per
second) far from the initial network's range. The affine-invariant geometry is invariant under
``x -> x / c``: distances, inner products of tangents transported with the points, and hence the
paper's loss are unchanged. So training runs on the data divided by ``c = det(x_e)^(1/n)``
(goal of unit determinant), and the trained model is folded back exactly:

    h(x) = c h'(x / c)        first layer's weights / c, last layer * c
    H(x) = H'(x / c)          first layer's weights / c
    C(F(x)) = C'(F'(x / c))   the ICNN's weights on the carried-over x (and w_x) / c

(with `SNMODEConfig.chart` the networks' inputs do not change under the scaling, so only
``h``'s last layer is multiplied; with `SNMODEConfig.body_frame` the base field ``x^1/2 r(x)
x^1/2`` scales with ``x`` by itself, so ``h``'s last layer is not), which gives
``g(x) = c g'(x/c)``, ``V(x) = V'(x/c)``, ``grad V(x) = c grad V'(x/c)`` and
``f(x) = c f'(x/c)``: the solutions are the scaled
solutions, the certificate the same. Other manifolds train at their own scale (``c = 1``).

Independently of that, `input_standardization` gives the centre and scale with which the
networks can read the demos' coordinates (the config's ``standardize``): a parametrisation of
the first layers (`snmode_drake.model.snmode.SNMODE.standardize_inputs`) that the trained model
folds into ordinary weights.
"""

from __future__ import annotations

import copy

import numpy as np
import torch

from snmode_drake.backend import get_ops
from snmode_drake.datasets import Dataset
from snmode_drake.manifolds import SPD
from snmode_drake.model.snmode import SNMODE
from snmode_drake.runtime.chart import chart_inputs
from snmode_drake.runtime.field import component_kinds


def spd_scale(ds: Dataset) -> float:
    """``det(goal)^(1/n)`` on SPD(n), 1 elsewhere."""
    if not isinstance(ds.manifold, SPD):
        return 1.0
    sign, logdet = np.linalg.slogdet(ds.goal)
    return float(np.exp(logdet / ds.goal.shape[-1]))


#: ``coordinate`` standardisation: no coordinate's scale below this share of the scalar one
COORDINATE_FLOOR = 0.1


def input_standardization(
    ds: Dataset, mode: str, *, chart: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """``(shift, scale)`` over the flat ambient coordinates of every sample of ``ds`` (with
    ``chart``, over their log-chart coordinates at the goal, `SNMODEConfig.chart`): the
    mean, and ``mode`` ``"scalar"`` (the root-mean-square of the coordinates' standard
    deviations, for all of them) or ``"coordinate"`` (each one's standard deviation, floored at
    `COORDINATE_FLOOR` times the scalar one, so that a coordinate the demos hardly move is not
    blown up)."""
    m = ds.manifold
    flat = np.asarray(m.to_flat(ds.demos), dtype=np.float64).reshape(-1, m.ambient_size)
    if chart:
        goal = np.asarray(m.to_flat(ds.goal), dtype=np.float64)
        flat, _ = chart_inputs(get_ops(flat), component_kinds(m), flat, goal)
    shift = flat.mean(axis=0)
    std = flat.std(axis=0)
    rms = float(np.sqrt(np.mean(std**2)))
    if not rms > 1e-12 * (1.0 + float(np.abs(shift).max())):
        raise ValueError(f"{ds.name}: the demos do not move; there is nothing to standardise")
    if mode == "scalar":
        return shift, np.full_like(std, rms)
    if mode == "coordinate":
        return shift, np.maximum(std, COORDINATE_FLOOR * rms)
    raise ValueError(f"standardize: must be 'scalar' or 'coordinate', got {mode!r}")


def scaled_dataset(ds: Dataset, c: float) -> Dataset:
    if c == 1.0:
        return ds
    return ds.replace(demos=ds.demos / c, goal=ds.goal / c)


@torch.no_grad()
def rescale_model(model: SNMODE, c: float) -> SNMODE:
    """The model for the data multiplied by ``c`` (module docstring: ``c`` takes a model
    trained at unit scale back to the data's scale, ``1 / c`` the other way): a new model, also
    for ``c = 1``; ``model`` is left as it is."""
    out = copy.deepcopy(model)
    if c == 1.0:
        return out
    out.x_e.mul_(c)
    if not out.config.body_frame:  # x^1/2 r x^1/2 carries the factor c itself
        out.h.layers[-1].weight.mul_(c)
        out.h.layers[-1].bias.mul_(c)
    if out.config.chart:  # the chart of x / c at x_e / c is the chart of x at x_e
        return out
    out.h.layers[0].weight.div_(c)
    out.H.layers[0].weight.div_(c)
    k = out.config.features
    out.C.W.weight[:, k:].div_(c)
    out.C.w[k:].div_(c)
    return out
