"""Reproduction error of a learned field: the paper's loss.

The solution started at each demonstration's first point is computed on the demonstration's
time grid (every ``stride``-th sample and the last one), and compared with the demonstration by
the manifold distance: ``RMSE = sqrt(mean_i d(x_hat_i, x_i)^2)``, per demo and over all of them.
Works with numpy arrays (the runtime) and torch tensors (training) alike.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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
