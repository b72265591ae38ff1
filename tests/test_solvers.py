"""TS, Exp and DC against closed forms, their observed orders, and their guarantees."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from snmode_drake.manifolds import SPD, Sphere, get_manifold
from snmode_drake.quaternion import quat_mul
from snmode_drake.solvers import METHODS, SOLVERS, odeint

S3 = Sphere(3)


OMEGA = np.array([0.3, -0.8, 0.5])  # rad/s, body frame


def rotation_field(q):
    """Constant body rate: q' = q (x) [0, omega] / 2."""
    return 0.5 * quat_mul(q, np.concatenate([[0.0], OMEGA]) + 0 * q)


def rotation_closed_form(q0, t):
    a = np.linalg.norm(OMEGA) * t / 2
    r = np.concatenate([[np.cos(a)], np.sin(a) * OMEGA / np.linalg.norm(OMEGA)])
    return quat_mul(q0, r + 0 * q0)


def skew_field_and_flow():
    """x' = A x with A skew in R^4 (two planes, rates 1.0 and 0.35): a non-geodesic flow on S^3
    with the closed form x(t) = expm(t A) x0."""
    rng = np.random.default_rng(0)
    Q, _ = np.linalg.qr(rng.standard_normal((4, 4)))
    J = np.zeros((4, 4))
    J[0, 1], J[1, 0], J[2, 3], J[3, 2] = 1.0, -1.0, 0.35, -0.35
    A = Q @ J @ Q.T

    def field(x):
        return x @ A.T

    def flow(x0, t):
        E = torch.linalg.matrix_exp(torch.tensor(t * A)).numpy()
        return x0 @ E.T

    return field, flow


def x0_batch(n=6, seed=1):
    return S3.random_point(n, rng=seed)


@pytest.mark.parametrize("solver", SOLVERS)
def test_constant_rate_rotation_matches_closed_form(solver):
    q0 = x0_batch()
    t = np.linspace(0.0, 2.0, 41)
    traj = odeint(rotation_field, q0, t, S3, solver=solver, method="rk4", x_ref=q0)
    exact = np.stack([rotation_closed_form(q0, ti) for ti in t])
    assert traj.shape == (41, 6, 4)
    err = S3.dist(traj, exact).max()
    # TS projects f(exp(zeta)) onto T_q0 instead of pushing it forward: on this geodesic the
    # tangent ODE is phi' = s cos(phi) (s = |omega|/2), so TS lags the true rotation; its own
    # closed form is the Gudermannian phi(t) = gd(s t).
    assert err < {"ts": 0.2, "exp": 1e-3, "dc": 1e-9}[solver], err  # exp: 1.0e-4 measured
    if solver == "ts":
        s = np.linalg.norm(OMEGA) / 2
        phi = 2 * np.arctan(np.tanh(s * t / 2))
        ts_exact = np.stack([rotation_closed_form(q0, p / s) for p in phi])
        assert S3.dist(traj, ts_exact).max() < 1e-7


@pytest.mark.parametrize("solver", ["exp", "dc"])
def test_exp_euler_is_exact_on_a_geodesic(solver):
    # The constant-rate rotation is a unit-speed great circle: exp_x(dt f(x)) follows it exactly.
    q0 = x0_batch()
    t = np.linspace(0.0, 3.0, 7)
    traj = odeint(rotation_field, q0, t, S3, solver=solver, method="euler")
    exact = np.stack([rotation_closed_form(q0, ti) for ti in t])
    assert S3.dist(traj, exact).max() < 1e-12


def observed_order(solver, method, field, x0, T, exact, x_ref=None, ns=(20, 40, 80)):
    errs = []
    for n in ns:
        t = np.linspace(0.0, T, n + 1)
        xT = odeint(field, x0, t, S3, solver=solver, method=method, x_ref=x_ref)[-1]
        errs.append(S3.dist(xT, exact).max())
    errs = np.array(errs)
    return np.log2(errs[:-1] / errs[1:]), errs


@pytest.mark.parametrize("method", ["euler", "midpoint", "rk4"])
def test_dc_keeps_the_order_of_its_stepper(method):
    field, flow = skew_field_and_flow()
    x0 = x0_batch()
    orders, errs = observed_order("dc", method, field, x0, 2.0, flow(x0, 2.0))
    p = METHODS[method][0]
    assert np.all(np.abs(orders - p) < 0.3), (orders, errs)


@pytest.mark.parametrize("method", ["euler", "rk4"])
def test_exp_converges_at_first_or_second_order(method):
    field, flow = skew_field_and_flow()
    x0 = x0_batch()
    orders, errs = observed_order("exp", method, field, x0, 2.0, flow(x0, 2.0))
    expected = {"euler": 1, "rk4": 2}[method]  # projection error caps Exp at order 2
    assert np.all(np.abs(orders - expected) < 0.3), (orders, errs)


@pytest.mark.parametrize("method", ["euler", "midpoint", "rk4"])
def test_ts_integrates_its_tangent_ode_at_the_stepper_order(method):
    # TS solves a different ODE (projected, in one tangent space): measure self-convergence
    # against a fine solution of the same tangent ODE.
    field, _ = skew_field_and_flow()
    x0 = x0_batch()
    xr = S3.origin()
    ref = odeint(field, x0, np.linspace(0, 1.0, 2001), S3, solver="ts", method="rk4", x_ref=xr)
    orders, errs = observed_order("ts", method, field, x0, 1.0, ref[-1], x_ref=xr)
    p = METHODS[method][0]
    assert np.all(np.abs(orders - p) < 0.3), (orders, errs)


@pytest.mark.parametrize("solver", SOLVERS)
def test_spd_geodesic_flow_matches_closed_form(solver):
    # f(S) = log_S(P) flows along the geodesic to P: S(t) = exp_S0((1 - e^-t) log_S0(P)).
    m = SPD(2)
    S0 = m.random_point(5, rng=2, scale=0.8)
    P = m.random_point(rng=3, scale=0.8)
    t = np.linspace(0.0, 2.0, 81)
    traj = odeint(lambda S: m.log(S, P + 0 * S), S0, t, m, solver=solver, method="rk4", x_ref=P)
    exact = np.stack([m.exp(S0, (1 - np.exp(-ti)) * m.log(S0, P + 0 * S0)) for ti in t])
    err = m.dist(traj, exact).max()
    assert np.linalg.eigvalsh(traj).min() > 0
    if solver == "dc":
        assert err < 1e-7, err
    elif solver == "exp":
        # On SPD, proj = sym does not undo the first-order change of frame of exp_S, so Exp is a
        # first-order method here whatever the stepper: the error halves with the step.
        coarse = odeint(lambda S: m.log(S, P + 0 * S), S0, t[::2], m, solver="exp")
        err2 = m.dist(coarse, exact[::2]).max()
        assert err < 0.03 and 1.7 < err2 / err < 2.3, (err, err2)
    else:
        # TS uses the tangent space at P for everything: not the geodesic (and slower, as
        # tangents at S are read in the frame of P), but it still approaches the equilibrium P.
        d = m.dist(traj, P + 0 * traj)
        assert np.all(np.diff(d, axis=0) < 0) and np.all(d[-1] < 0.8 * d[0])


@pytest.mark.parametrize("spec", ["S3", "SPD2", "R3xS3", "(R3xS3)^3"])
@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("method", ["euler", "rk4"])
def test_solutions_stay_on_the_manifold(spec, solver, method):
    m = get_manifold(spec)
    rng = np.random.default_rng(4)
    x0 = m.random_point(16, rng=rng, scale=0.5)
    target = m.random_point(rng=rng, scale=0.5)
    W = rng.standard_normal((m.ambient_size, m.ambient_size))

    def field(x):  # attraction plus a swirl of Riemannian norm < 2
        w = m.proj(x, m.from_flat(np.tanh(m.to_flat(x) @ W.T)))
        swirl = 2 * w / (1 + m.norm(x, w))[(...,) + (None,) * len(m.point_shape)]
        return m.log(x, target + 0 * x) + swirl

    traj = odeint(
        field, x0, np.linspace(0, 3.0, 151), m, solver=solver, method=method, x_ref=target
    )
    assert np.all(np.isfinite(traj))
    for comp, part in zip(getattr(m, "components", [m]), _split(m, traj), strict=True):
        if isinstance(comp, Sphere):
            assert np.abs(np.linalg.norm(part, axis=-1) - 1).max() < 1e-12
        if isinstance(comp, SPD):
            assert np.linalg.eigvalsh(part).min() > 0


def _split(m, x):
    return m.split(x) if hasattr(m, "split") else [x]


@pytest.mark.parametrize("solver", SOLVERS)
def test_solvers_are_differentiable_end_to_end(solver):
    # d/dk of a loss on the solution of x' = k log_x(p), by autograd vs central differences.
    m = get_manifold("R3xS3")
    x0 = torch.tensor(m.random_point(4, rng=5, scale=0.5))
    p = torch.tensor(m.random_point(rng=6, scale=0.5))
    t = torch.linspace(0, 1.0, 11, dtype=torch.float64)
    y = torch.tensor(m.random_point(rng=7, scale=0.5))

    def loss(k):
        traj = odeint(lambda x: k * m.log(x, p + 0 * x), x0, t, m, solver=solver, x_ref=p)
        return m.sqdist(traj, y + 0 * traj).mean()

    k = torch.tensor(0.7, dtype=torch.float64, requires_grad=True)
    (g,) = torch.autograd.grad(loss(k), k)
    h = 1e-6
    fd = (
        loss(torch.tensor(0.7 + h, dtype=torch.float64))
        - loss(torch.tensor(0.7 - h, dtype=torch.float64))
    ) / (2 * h)
    assert abs(g.item() - fd.item()) < 1e-7


def test_torch_and_numpy_solutions_agree():
    field, _ = skew_field_and_flow()
    x0 = x0_batch()
    t = np.linspace(0, 1, 21)
    A = torch.tensor(field(np.eye(4)))
    for solver in SOLVERS:
        a = odeint(field, x0, t, S3, solver=solver, x_ref=S3.origin())
        b = odeint(
            lambda x: x @ A,
            torch.tensor(x0),
            torch.tensor(t),
            S3,
            solver=solver,
            x_ref=torch.tensor(S3.origin()),
        )
        assert np.abs(a - b.numpy()).max() < 1e-12


def test_bad_solver_input_raises():
    q0 = x0_batch(2)
    t = np.linspace(0, 1, 5)
    with pytest.raises(ValueError, match="solver: unknown solver 'rk45'"):
        odeint(rotation_field, q0, t, S3, solver="rk45")
    with pytest.raises(ValueError, match="method: unknown method"):
        odeint(rotation_field, q0, t, S3, method="heun3")
    with pytest.raises(ValueError, match="x_ref"):
        odeint(rotation_field, q0, t, S3, solver="ts")
    with pytest.raises(ValueError, match="strictly increasing"):
        odeint(rotation_field, q0, t[::-1], S3)
    with pytest.raises(ValueError, match="x0: not a point of S3"):
        odeint(rotation_field, 2 * q0, t, S3)
    with pytest.raises(ValueError, match=r"x0: expected .*\(\.\.\., 4\)"):
        odeint(rotation_field, q0[:, :3], t, S3)
    with pytest.raises(ValueError, match="non-finite"):
        odeint(rotation_field, q0, np.array([0.0, np.nan]), S3)
    with pytest.raises(ValueError, match="unknown manifold"):
        odeint(rotation_field, q0, t, "SO3")
