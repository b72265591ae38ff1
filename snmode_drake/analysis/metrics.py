"""Reproduction error of a learned field: the paper's loss.

The solution started at each demonstration's first point is computed on the demonstration's
time grid (every ``stride``-th sample and the last one), and compared with the demonstration by
the manifold distance: ``RMSE = sqrt(mean_i d(x_hat_i, x_i)^2)``, per demo and over all of them.
Works with numpy arrays (the runtime) and torch tensors (training) alike.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from snmode_drake.checks import check_positive
from snmode_drake.manifolds import Manifold, get_manifold
from snmode_drake.solvers import odeint


def strided_indices(n_samples: int, stride: int) -> np.ndarray:
    """``0, stride, 2 stride, ...`` and the last sample ``n_samples - 1``."""
    if int(stride) != stride or stride < 1:
        raise ValueError(f"stride: must be a positive integer, got {stride!r}")
    idx = np.arange(0, n_samples, int(stride))
    if idx[-1] != n_samples - 1:
        idx = np.append(idx, n_samples - 1)
    return idx


@dataclass(frozen=True)
class Reproduction:
    """Solutions against demonstrations on the strided grid ``times``.

    ``solutions`` and ``demos`` are ``(n_demos, len(times), *point_shape)``; ``errors`` the
    distances ``(n_demos, len(times))``; ``rmse`` over all demos, ``rmse_per_demo`` each."""

    times: np.ndarray
    solutions: np.ndarray
    demos: np.ndarray
    errors: np.ndarray
    rmse: float
    rmse_per_demo: np.ndarray


def reproduction(
    field,
    manifold: Manifold | str,
    demos,
    times,
    *,
    solver: str = "exp",
    method: str = "euler",
    x_ref=None,
    stride: int = 1,
    substeps: int = 1,
) -> Reproduction:
    """The paper's loss for ``field`` on ``demos`` (``(n_demos, n_samples, *shape)``) with the
    time grid ``times`` (``(n_samples,)``); see the module docstring. numpy in, numpy out;
    ``field`` may be a numpy function or a torch model's (inputs converted as needed)."""
    m = get_manifold(manifold)
    demos = np.asarray(demos, dtype=np.float64)
    times = np.asarray(times, dtype=np.float64)
    idx = strided_indices(demos.shape[1], stride)
    d = demos[:, idx]
    t = times[idx]
    sol = odeint(
        field,
        d[:, 0],
        t,
        m,
        solver=solver,
        method=method,
        x_ref=None if x_ref is None else np.asarray(x_ref, dtype=np.float64),
        substeps=substeps,
        check=False,
    )
    sol = np.moveaxis(np.asarray(sol), 0, 1)
    err = np.asarray(m.dist(sol, d))
    per = np.sqrt(np.mean(err**2, axis=1))
    return Reproduction(t, sol, d, err, float(np.sqrt(np.mean(err**2))), per)


#: the continuous flow's reproduction (`flow_reproduction`): RK4 at every sample of the demos'
#: grid, which is what a controller that follows the field at its control rate sees
FLOW_METHOD = "rk4"
FLOW_STRIDE = 1


def flow_reproduction(field, manifold, demos, times, *, solver: str = "exp", x_ref=None):
    """`reproduction` of the continuous flow of ``field``: RK4 on the full-rate grid
    (`FLOW_METHOD`, `FLOW_STRIDE`), whatever discretisation the field was trained with; the
    RMSE that counts for a robot, beside the training discretisation's."""
    return reproduction(
        field,
        manifold,
        demos,
        times,
        solver=solver,
        method=FLOW_METHOD,
        x_ref=x_ref,
        stride=FLOW_STRIDE,
    )


@dataclass(frozen=True)
class SeparationFloor:
    """`separation_floor`'s answer: the least errors ``errors`` (``(n_demos, len(times))``)
    that the demos allow a field whose solutions separate by at most ``growth`` times their
    starts' distance, and their RMSE over all demos and per demo."""

    growth: float
    times: np.ndarray
    errors: np.ndarray
    rmse: float
    rmse_per_demo: np.ndarray


def separation_floor(
    manifold: Manifold | str, demos, times, *, stride: int = 1, growth: float = 1.0
) -> SeparationFloor:
    """A lower bound on the paper's loss from the demonstrations alone.

    For any field whose solutions ``s_i`` (started at the demos' first points ``x_i``) keep
    ``d(s_i(t), s_j(t)) <= growth * d(x_i, x_j)`` at every time (``growth = 1``: the field does
    not separate its solutions, as a contracting one; a larger ``growth``, a field that may), the
    triangle inequality gives ``e_i(t) + e_j(t) >= D_ij(t) - growth d(x_i, x_j)`` for the errors
    ``e_i(t) = d(s_i(t), demo_i(t))`` and the demos' distances ``D_ij(t)``. At each time of the
    strided grid, the least ``sum_i e_i(t)^2`` under these constraints bounds the solutions'
    squared errors from below; their mean is a floor of the RMSE of every such field. Demos
    that start close together and move apart raise it: a field reaches them only by separating
    its solutions as much.

    The small QP ``min |e|^2, A e >= b`` is solved through its dual,
    ``max_{lam >= 0} b.lam - |A^T lam|^2 / 4`` (L-BFGS-B), whose value at any ``lam >= 0`` is
    below the QP's minimum: the floor stays a lower bound however the optimiser ends.
    ``errors`` are the minimisers ``A^T lam / 2``."""
    from scipy.optimize import minimize

    check_positive("growth", growth, zero_ok=True)
    m = get_manifold(manifold)
    demos = np.asarray(demos, dtype=np.float64)
    idx = strided_indices(demos.shape[1], stride)
    d = demos[:, idx]
    n = d.shape[0]
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    if not pairs:  # one demo: a field can follow it exactly, as far as this bound can tell
        z = np.zeros((n, len(idx)))
        return SeparationFloor(float(growth), np.asarray(times, np.float64)[idx], z, 0.0, z[:, 0])
    starts = np.array([float(m.dist(d[i, 0], d[j, 0])) for i, j in pairs])
    dists = np.stack([np.asarray(m.dist(d[i], d[j]), dtype=np.float64) for i, j in pairs])
    need = np.maximum(dists - float(growth) * starts[:, None], 0.0)  # (pairs, times)
    A = np.zeros((len(pairs), n))
    for k, (i, j) in enumerate(pairs):
        A[k, i] = A[k, j] = 1.0
    errors = np.zeros((n, len(idx)))
    values = np.zeros(len(idx))
    lam = np.zeros(len(pairs))
    for t in range(len(idx)):
        b = need[:, t]
        if not (b > 0).any():
            continue

        def neg_dual(v, b=b):
            r = A.T @ v
            return 0.25 * (r @ r) - b @ v, 0.5 * (A @ r) - b

        res = minimize(
            neg_dual, lam, jac=True, method="L-BFGS-B", bounds=[(0.0, None)] * len(pairs),
            options={"ftol": 1e-15, "gtol": 1e-12, "maxiter": 2000},
        )  # fmt: skip
        lam = np.maximum(res.x, 0.0)
        values[t] = max(-neg_dual(lam)[0], 0.0)
        errors[:, t] = 0.5 * (A.T @ lam)
    per = np.sqrt(np.mean(errors**2, axis=1))
    rmse = float(np.sqrt(np.sum(values) / (n * len(idx))))
    return SeparationFloor(float(growth), np.asarray(times, np.float64)[idx], errors, rmse, per)


#: the largest growth `least_growth` tries by default
LEAST_GROWTH_HI = 64.0


def least_growth(
    manifold: Manifold | str,
    demos,
    times,
    target: float,
    *,
    stride: int = 1,
    hi: float = LEAST_GROWTH_HI,
    rel: float = 1e-3,
) -> float | None:
    """The least ``growth`` at which `separation_floor` is at most ``target``: how far a field
    must pull apart the solutions from the demos' starts to reach that loss at all. Bisection to
    ``rel`` (the floor does not increase with the growth); 0 if the floor of ``growth = 0`` is
    already at most ``target``, None if even ``hi`` is not enough."""
    check_positive("target", target, zero_ok=True)

    def floor(g):
        return separation_floor(manifold, demos, times, stride=stride, growth=g).rmse

    if floor(0.0) <= target:
        return 0.0
    if floor(hi) > target:
        return None
    lo, up = 0.0, float(hi)
    while up - lo > rel * up:
        mid = 0.5 * (lo + up)
        lo, up = (lo, mid) if floor(mid) <= target else (mid, up)
    return up


def path_distance(manifold: Manifold | str, solutions, demos) -> np.ndarray:
    """Time-free distance between each solution's path and its demo's, shape ``(n_demos,)``:
    the mean over the demo's samples of the distance to the nearest sample of the solution,
    and the same from the solution to the demo, averaged (a symmetric mean closest-point
    distance). ``solutions`` and ``demos``: ``(n_demos, n_samples, *point_shape)`` (the two
    sample counts may differ). A solution that follows the demo's path late or early, or at
    another speed, is at distance near 0; a path that leaves the demo's is not. The two
    curves' sampling must be fine against the distance sought (the full-rate grid)."""
    m = get_manifold(manifold)
    sol = np.asarray(solutions, dtype=np.float64)
    dem = np.asarray(demos, dtype=np.float64)
    k = len(m.point_shape)
    if sol.ndim != 2 + k or dem.ndim != 2 + k or sol.shape[0] != dem.shape[0]:
        raise ValueError(
            f"path_distance: solutions {sol.shape} and demos {dem.shape} must both be "
            f"(n_demos, n_samples, *{m.point_shape}) with one solution per demo"
        )
    out = np.empty(sol.shape[0])
    for i in range(sol.shape[0]):
        a = sol[i][(slice(None), None) + (slice(None),) * k]
        b = dem[i][(None, slice(None)) + (slice(None),) * k]
        d = np.asarray(m.dist(a, b), dtype=np.float64)  # (n_sol, n_demo)
        out[i] = 0.5 * (d.min(axis=0).mean() + d.min(axis=1).mean())
    return out
