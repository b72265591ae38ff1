"""Fixed-step solvers for ODEs on manifolds: TS, Exp and DC, each with Euler, midpoint or RK4.

One entry point, in the manner of torchdiffeq::

    traj = odeint(field, x0, t, manifold, solver="exp", method="rk4")

``field(x)`` returns a tangent vector at each point of the batch ``x``; ``x0`` is
``(*batch, *point_shape)``; ``t`` is a 1-D increasing time grid; the result is
``(len(t), *batch, *point_shape)`` with ``traj[0] = x0``. Works on numpy arrays and torch
tensors alike and is differentiable end to end under torch.

The three ways of carrying a Euclidean stepper onto the manifold (paper, "Numerical Solutions of
MODEs"; DESIGN.md §5):

- ``ts``: one tangent space at ``x_ref`` (the model's ``x_e``): integrate
  ``zeta' = proj_xr(f(exp_xr(zeta)))`` and map back with ``exp_xr``. The projection is not the
  exact push-forward of ``f``, so TS converges (at the stepper's order) to the solution of that
  tangent ODE, which differs from the manifold solution away from ``x_ref``.
- ``exp``: re-centre every step at the current point: ``x_{i+1} = exp_{x_i}(zeta_i)`` where
  ``zeta_i`` solves ``zeta' = proj_{x_i}(f(exp_{x_i}(zeta)))`` from 0 over one step. With Euler
  this is ``exp_x(dt f(x))``. The projection differs from the exact chart velocity at second
  order in the step, so Exp is at most second order, whatever the stepper.
- ``dc``: dynamic charts (Lou et al. 2020): exp charts ``zeta -> exp_c(zeta)`` with the exact
  push-forward ``zeta' = (d exp_c)_zeta^-1 f(exp_c(zeta))``; the chart of a trajectory is
  re-centred at its current point when ``||zeta||_c`` exceeds ``chart_radius`` (default: the
  manifold's) or every ``chart_steps`` steps. DC keeps the stepper's full order.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from snmode_drake.backend import Array, get_ops
from snmode_drake.manifolds import Manifold, get_manifold

Field = Callable[[Array], Array]


def _euler(F, z, dt, k1):
    return z + dt * k1


def _midpoint(F, z, dt, k1):
    return z + dt * F(z + (0.5 * dt) * k1)


def _rk4(F, z, dt, k1):
    k2 = F(z + (0.5 * dt) * k1)
    k3 = F(z + (0.5 * dt) * k2)
    k4 = F(z + dt * k3)
    return z + (dt / 6) * (k1 + 2 * k2 + 2 * k3 + k4)


# name -> (order, step(F, z, dt, F(z)) -> z_next)
METHODS = {"euler": (1, _euler), "midpoint": (2, _midpoint), "rk4": (4, _rk4)}
SOLVERS = ("ts", "exp", "dc")


def odeint(
    field: Field,
    x0: Array,
    t: Array,
    manifold: Manifold | str,
    *,
    solver: str = "exp",
    method: str = "rk4",
    x_ref: Array | None = None,
    substeps: int = 1,
    chart_radius: float | None = None,
    chart_steps: int | None = None,
    check: bool = True,
) -> Array:
    """Solve ``x' = field(x)``, ``x(t[0]) = x0`` on ``manifold`` on the grid ``t``.

    Args:
        field: ``x (*batch, *point_shape) -> tangent vectors of the same shape``.
        x0: initial points, ``(*batch, *point_shape)``.
        t: 1-D strictly increasing times (numpy or torch, any spacing), length >= 1.
        manifold: a manifold or spec string (``"S3"``, ``"R3xS3"``, ...).
        solver: ``"ts"``, ``"exp"`` or ``"dc"`` (module docstring).
        method: ``"euler"``, ``"midpoint"`` or ``"rk4"``.
        x_ref: TS reference point (required for ``ts``; the model's ``x_e``), one point or
            broadcastable to ``x0``.
        substeps: fixed steps per grid interval.
        chart_radius / chart_steps: DC re-centring rules (defaults: the manifold's radius, and no
            step limit).
        check: validate ``x0`` / ``x_ref`` / ``t`` (one host sync); turn off in inner loops.

    Returns:
        ``(len(t), *batch, *point_shape)``, same backend and dtype as ``x0``.
    """
    m = get_manifold(manifold)
    if solver not in SOLVERS:
        raise ValueError(f"solver: unknown solver {solver!r}; choose one of {', '.join(SOLVERS)}")
    if method not in METHODS:
        raise ValueError(f"method: unknown method {method!r}; choose one of {', '.join(METHODS)}")
    if int(substeps) != substeps or substeps < 1:
        raise ValueError(f"substeps: must be a positive integer, got {substeps!r}")
    if not hasattr(t, "shape"):
        t = np.asarray(t, dtype=np.float64)
    ops = get_ops(x0, t)
    if check:
        m.check_point(x0, "x0")
        _check_times(ops, t)
        if x_ref is not None:
            m.check_point(x_ref, "x_ref")
    if solver == "ts" and x_ref is None:
        raise ValueError("x_ref: the ts solver needs a reference point (use the model's x_e)")
    step = METHODS[method][1]
    # Python-float steps for numpy grids (a numpy scalar would promote float32 data).
    steps = [
        (t[i + 1] - t[i]) / substeps
        if get_ops(t).name == "torch"
        else float(t[i + 1] - t[i]) / substeps
        for i in range(len(t) - 1)
    ]
    out = [x0]
    if solver == "ts":
        xr = x_ref + ops.zeros_like(x0)

        def F(z):
            return m.proj(xr, field(m.exp(xr, z)))

        z = m.log(xr, x0)
        for i in range(len(t) - 1):
            dt = steps[i]
            for _ in range(substeps):
                z = step(F, z, dt, F(z))
            out.append(m.exp(xr, z))
    elif solver == "exp":
        x = x0
        for i in range(len(t) - 1):
            dt = steps[i]
            for _ in range(substeps):
                xc = x

                def F(z, xc=xc):
                    return m.proj(xc, field(m.exp(xc, z)))

                k1 = m.proj(xc, field(xc))
                x = m.exp(xc, step(F, ops.zeros_like(xc), dt, k1))
            out.append(x)
    else:
        radius = m.chart_radius if chart_radius is None else float(chart_radius)
        c, z = x0, ops.zeros_like(x0)
        since = 0
        bshape = (...,) + (None,) * len(m.point_shape)
        for i in range(len(t) - 1):
            dt = steps[i]
            for _ in range(substeps):
                cc = c

                def F(z, cc=cc):
                    return m.dexpinv(cc, z, field(m.exp(cc, z)))

                z = step(F, z, dt, F(z))
                since += 1
                x = m.exp(c, z)
                switch = m.norm(c, z) > radius
                if chart_steps is not None and since >= chart_steps:
                    switch = switch | True
                    since = 0
                c = ops.where(switch[bshape], x, c)
                z = ops.where(switch[bshape], ops.zeros_like(z), z)
            out.append(m.exp(c, z))
    return ops.stack(out, axis=0)


def _check_times(ops, t) -> None:
    shape = tuple(getattr(t, "shape", ()))
    if len(shape) != 1 or shape[0] < 1:
        raise ValueError(f"t: expected a 1-D array of times with at least one entry, got {shape}")
    tn = np.asarray(ops.to_numpy(t), dtype=np.float64)
    if not np.all(np.isfinite(tn)):
        raise ValueError("t: contains non-finite times")
    if np.any(np.diff(tn) <= 0):
        raise ValueError("t: times must be strictly increasing")
