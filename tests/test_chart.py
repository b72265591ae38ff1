"""The networks' inputs in the log chart at the goal (`snmode_drake.runtime.chart`)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from snmode_drake.backend import get_ops
from snmode_drake.manifolds import get_manifold
from snmode_drake.model.snmode import SNMODE, SNMODEConfig
from snmode_drake.runtime import load_model
from snmode_drake.runtime.chart import chart_inputs, chart_inputs_jvp, chart_inputs_vjp
from snmode_drake.runtime.field import component_kinds

GOAL = np.array([[100.0, 20.0], [20.0, 50.0]])


def spd_points(n, spreads, rng):
    """SPD(2) matrices ``L W L^T`` (``GOAL = L L^T``) whose whitened ``W`` has log-eigenvalues
    of the given spreads, from exactly the goal (0) to eigenvalue ratios near 1e8."""
    L = np.linalg.cholesky(GOAL)
    out = []
    for i in range(n):
        Q = np.linalg.qr(rng.normal(size=(2, 2)))[0]
        lam = np.exp(rng.normal(size=2) * spreads[i % len(spreads)])
        out.append(L @ (Q * lam) @ Q.T @ L.T)
    X = np.array(out)
    return 0.5 * (X + X.transpose(0, 2, 1))


SPREADS = [0.0, 1e-12, 1e-7, 1e-3, 0.05, 0.2, 1.0, 4.0]
KINDS = component_kinds(get_manifold("R3xSPD2"))


def flat_batch(n=64, seed=0):
    rng = np.random.default_rng(seed)
    X = spd_points(n, SPREADS, rng)
    x = np.concatenate([rng.normal(size=(n, 3)), X.reshape(n, 4)], axis=1)
    return x, np.concatenate([np.zeros(3), GOAL.reshape(4)])


def test_chart_is_the_log_at_the_goal():
    x, xe = flat_batch()
    y, _ = chart_inputs(get_ops(x), KINDS, x, xe)
    np.testing.assert_array_equal(y[:, :3], x[:, :3])
    Li = np.linalg.inv(np.linalg.cholesky(GOAL))
    for row, X in zip(y, x[:, 3:].reshape(-1, 2, 2), strict=True):
        w, U = np.linalg.eigh(Li @ X @ Li.T)
        ref = (U * np.log(w)) @ U.T
        np.testing.assert_allclose(
            row[3:].reshape(2, 2), ref, rtol=0, atol=1e-12 * (1 + abs(ref).max())
        )
    # its Frobenius norm is the affine-invariant distance to the goal
    spd = get_manifold("SPD2")
    d = spd.dist(x[:, 3:].reshape(-1, 2, 2), np.broadcast_to(GOAL, (len(x), 2, 2)))
    np.testing.assert_allclose(np.linalg.norm(y[:, 3:], axis=1), d, rtol=1e-10, atol=1e-13)
    y_e, _ = chart_inputs(get_ops(x), KINDS, xe[None], xe)
    assert np.abs(y_e).max() < 1e-15


def test_chart_derivatives_match_autograd():
    """vjp, jvp and the curvature term of the fused backward against torch's autograd of the
    same closed form, at the goal itself, near it (the series) and at eigenvalue ratios ~1e8."""
    x, xe = flat_batch(seed=1)
    rng = np.random.default_rng(2)
    c, v = rng.normal(size=x.shape), rng.normal(size=x.shape)
    xt = torch.tensor(x, requires_grad=True)
    cz = torch.zeros(x.shape, dtype=torch.float64, requires_grad=True)
    yt, _ = chart_inputs(get_ops(xt), KINDS, xt, torch.tensor(xe))
    (g,) = torch.autograd.grad((yt * torch.tensor(c)).sum(), xt, create_graph=True)
    (gz,) = torch.autograd.grad((yt * cz).sum(), xt, create_graph=True)
    (jv_ref,) = torch.autograd.grad((gz * torch.tensor(v)).sum(), cz)
    (curv_ref,) = torch.autograd.grad((g * torch.tensor(v)).sum(), xt)
    xp = get_ops(x)
    _, blocks = chart_inputs(xp, KINDS, x, xe)
    vjp = chart_inputs_vjp(xp, blocks, c)
    jv, curv = chart_inputs_jvp(xp, blocks, v, c)
    for ours, ref in ((vjp, g), (jv, jv_ref), (curv, curv_ref)):
        ref = ref.detach().numpy()
        assert np.isfinite(ref).all()
        scale = np.abs(ref).max(axis=1, keepdims=True) + 1.0
        assert (np.abs(ours - ref) / scale).max() < 1e-11


def test_chart_needs_an_spd2_component():
    with pytest.raises(ValueError, match="model.chart: .* S3 has none"):
        SNMODE("S3", [1.0, 0, 0, 0], SNMODEConfig(chart=True))
    with pytest.raises(ValueError, match="SPD component of 9 entries"):
        SNMODE("SPD3", np.eye(3), SNMODEConfig(chart=True))
    with pytest.raises(ValueError, match="SNMODEConfig.chart: must be true or false"):
        SNMODEConfig(chart=1)


def test_chart_model_keeps_the_guarantee_and_the_runtime_agrees(tmp_path):
    """A chart model after a few fitting steps: ``L_f V <= -alpha V`` at the points, the
    hand-written grad V equals autograd's, and the saved model's numpy runtime gives the
    torch model's f and V."""
    m = get_manifold("SPD2")
    model = SNMODE(m, GOAL, SNMODEConfig(chart=True, centered=True), seed=0)
    rng = np.random.default_rng(3)
    x = torch.tensor(spd_points(400, SPREADS[2:], rng))
    target = torch.tensor(m.random_tangent(x.numpy(), rng=rng, scale=30.0))
    opt = torch.optim.AdamW(model.parameters(), lr=3e-3)
    for _ in range(40):
        opt.zero_grad()
        ((model.f(x) - target) ** 2).mean().backward()
        opt.step()
    xg = x.clone().requires_grad_(True)
    V, gV = model.lyapunov(xg)
    (eg,) = torch.autograd.grad(V.sum(), xg)
    rg = m.egrad2rgrad(x, eg)
    assert (rg - gV).abs().max().item() < 1e-9 * (1 + gV.abs().max().item())
    with torch.no_grad():
        f = model.f(x)
        lf = m.inner(x, gV.detach(), f)
        assert (lf + model.alpha * V.detach() <= 1e-10 * (1 + V.detach())).all()
    path = tmp_path / "chart.npz"
    model.save(path)
    rt = load_model(path)
    assert rt.config["chart"] is True
    np.testing.assert_allclose(
        rt.f(x.numpy()), f.numpy(), rtol=1e-8, atol=1e-10 * f.abs().median().item()
    )  # numpy and torch round differently: 3e-10 relative at |f| ~ 1e5 (eigenvalue ratio e^8)
    np.testing.assert_allclose(rt.V(x.numpy()), V.detach().numpy(), rtol=1e-10, atol=1e-14)
    assert np.abs(rt.f(rt.x_e)).max() == 0.0


def test_runtime_refuses_a_chart_model_without_an_spd2_component(tmp_path):
    from snmode_drake.runtime.modelfile import ModelFileError, read_model_file, write_model_file

    good = tmp_path / "s3.npz"
    SNMODE("S3", [1.0, 0, 0, 0], seed=0).save(good)
    content = read_model_file(good)
    meta = {k: content.meta[k] for k in ("variant", "manifold", "config", "x_e", "provenance")}
    meta["config"] = {**meta["config"], "chart": True}
    bad = write_model_file(tmp_path / "s3-chart.npz", meta, dict(content.arrays))
    with pytest.raises(ModelFileError, match="model.chart: .* S3 has none"):
        load_model(bad)
