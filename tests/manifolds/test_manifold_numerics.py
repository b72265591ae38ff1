"""Closed forms, numerical safety near singular points, and bad input."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from snmode_drake.manifolds import SPD, Sphere, get_manifold


def test_sphere_matches_textbook_formulas():
    s = Sphere(3)
    rng = np.random.default_rng(0)
    x, y = s.random_point(100, rng=rng), s.random_point(100, rng=rng)
    theta = np.arccos(np.clip(np.sum(x * y, -1), -1, 1))
    np.testing.assert_allclose(s.dist(x, y), theta, atol=1e-7)
    expected = (theta / np.sin(theta))[:, None] * (y - np.cos(theta)[:, None] * x)
    np.testing.assert_allclose(s.log(x, y), expected, atol=1e-9)
    u = s.proj(x, rng.standard_normal(x.shape))
    n = np.linalg.norm(u, axis=-1, keepdims=True)
    np.testing.assert_allclose(s.exp(x, u), np.cos(n) * x + np.sin(n) * u / n, atol=1e-12)


def test_spd_matches_eigenvalue_formulas():
    m = SPD(3)
    rng = np.random.default_rng(1)
    S, Y = m.random_point(50, rng=rng), m.random_point(50, rng=rng)
    # d(S, Y)^2 = sum log^2 of the generalised eigenvalues of (Y, S).
    lam = np.linalg.eigvals(np.linalg.solve(S, Y)).real
    np.testing.assert_allclose(m.dist(S, Y), np.sqrt(np.sum(np.log(lam) ** 2, -1)), rtol=1e-9)
    # exp through the symmetric square root (an independent route to the same map).
    w, Q = np.linalg.eigh(S)
    Sh = (Q * np.sqrt(w)[:, None, :]) @ np.swapaxes(Q, -1, -2)
    Shi = (Q / np.sqrt(w)[:, None, :]) @ np.swapaxes(Q, -1, -2)
    U = m.proj(S, rng.standard_normal(S.shape))
    mw, mQ = np.linalg.eigh(Shi @ U @ Shi)
    E = (mQ * np.exp(mw)[:, None, :]) @ np.swapaxes(mQ, -1, -2)
    np.testing.assert_allclose(m.exp(S, U), Sh @ E @ Sh, rtol=1e-10, atol=1e-10)
    # inner = tr(S^-1 U S^-1 W)
    W = m.proj(S, rng.standard_normal(S.shape))
    Si = np.linalg.inv(S)
    np.testing.assert_allclose(
        m.inner(S, U, W), np.trace(Si @ U @ Si @ W, axis1=-2, axis2=-1), rtol=1e-10
    )


def test_spd_dlog_matches_eigen_divided_differences():
    m = SPD(2)
    rng = np.random.default_rng(2)
    I = np.eye(2)[None].repeat(20, 0)
    V = m.proj(I, rng.standard_normal((20, 2, 2)))
    V = (
        V
        / np.linalg.norm(V, axis=(-1, -2), keepdims=True)
        * rng.uniform(0, m.chart_radius, (20, 1, 1))
    )
    Y = m.exp(I, V)
    W = m.proj(I, rng.standard_normal((20, 2, 2)))
    lam, Q = np.linalg.eigh(Y)
    li, lj = lam[:, :, None], lam[:, None, :]
    gap = np.where(np.abs(li - lj) < 1e-14, 1.0, li - lj)
    gamma = np.where(np.abs(li - lj) < 1e-14, 1 / li, (np.log(li) - np.log(lj)) / gap)
    exact = Q @ (gamma * (np.swapaxes(Q, -1, -2) @ W @ Q)) @ np.swapaxes(Q, -1, -2)
    np.testing.assert_allclose(m.dlog(I, Y, W), exact, atol=1e-12)
    np.testing.assert_allclose(m.dexpinv(I, V, W), exact, atol=1e-12)


SINGULAR = ["S3", "SPD2", "R3xS3"]


CASES = [
    (spec, where)
    for spec in SINGULAR
    for where in ("equal", "near", "antipode", "near_antipode")
    if get_manifold(spec).cut_point(get_manifold(spec).origin()) is not None
    or "antipode" not in where
]


@pytest.mark.parametrize(("spec", "where"), CASES)
@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_values_and_gradients_are_finite_near_singular_points(spec, dtype, where):
    m = get_manifold(spec)
    x = m.random_point(8, rng=3)
    off = {"equal": 0.0, "near": 1e-7, "antipode": 0.0, "near_antipode": 1e-7}[where]
    y = m.exp(x, off * m.random_tangent(x, rng=4))
    if where.endswith("antipode"):
        cut = m.cut_point(y)
        y = m.projx(cut + off * np.random.default_rng(5).standard_normal(cut.shape))
    xt = torch.tensor(x, dtype=dtype, requires_grad=True)
    yt = torch.tensor(y, dtype=dtype, requires_grad=True)
    ut = torch.zeros_like(xt, requires_grad=True)
    outs = {
        "log": m.log(xt, yt),
        "sqdist": m.sqdist(xt, yt),
        "dist": m.dist(xt, yt),
        "exp(x, 0)": m.exp(xt, ut),
        "dlog": m.dlog(xt, yt, m.proj(yt, torch.ones_like(yt))),
    }
    for name, out in outs.items():
        assert torch.isfinite(out).all(), (name, where)
        grads = torch.autograd.grad(out.sum(), [xt, yt, ut], allow_unused=True)
        for g in grads:
            assert g is None or torch.isfinite(g).all(), (name, where, g)


def test_sqdist_gradient_at_equality_is_zero():
    # d(x, y)^2 is smooth with a minimum at y = x: its gradient there is exactly 0.
    for spec in SINGULAR:
        m = get_manifold(spec)
        x = torch.tensor(m.random_point(4, rng=6), requires_grad=True)
        (g,) = torch.autograd.grad(m.sqdist(x, x.detach()).sum(), x)
        assert g.abs().max() < 1e-10, spec


def test_riemannian_gradient_of_sqdist_is_minus_two_log():
    rng = np.random.default_rng(7)
    for spec in ["S3", "SPD2", "R3xS3"]:
        m = get_manifold(spec)
        x = m.random_point(8, rng=rng, scale=0.5)
        xe = m.random_point(8, rng=rng, scale=0.5)
        xt = torch.tensor(x, requires_grad=True)
        (g,) = torch.autograd.grad(m.sqdist(xt, torch.tensor(xe)).sum(), xt)
        rg = m.egrad2rgrad(x, g.numpy())
        np.testing.assert_allclose(rg, -2 * m.log(x, xe), atol=1e-8)


def test_points_stay_on_the_manifold_under_repeated_exp():
    s = Sphere(3)
    x = s.random_point(100, rng=8)
    for i in range(1000):
        x = s.exp(x, s.random_tangent(x, rng=i, scale=0.3))
    assert np.abs(np.linalg.norm(x, axis=-1) - 1).max() < 1e-14


@pytest.mark.parametrize("spec", ["Q3", "", "S", "R0", "SPD", "R3xx S3", "(R3xS3", "(R3xS3)^0", 3])
def test_unknown_manifold_names_raise(spec):
    with pytest.raises(ValueError, match="manifold"):
        get_manifold(spec)


def test_manifold_spec_parsing():
    assert get_manifold("R3 × S3").name == "R3xS3"
    m = get_manifold("(R3xS3)^9")
    assert m.point_shape == (63,) and m.dim == 54 and len(m.components) == 18
    assert get_manifold(m.name) == m


def test_wrong_shapes_raise_instead_of_broadcasting():
    s = Sphere(3)
    with pytest.raises(ValueError, match=r"Sphere.exp argument 2.*\(\.\.\., 4\).*\(10, 3\)"):
        s.exp(np.array([1.0, 0, 0, 0]), np.zeros((10, 3)))
    with pytest.raises(ValueError, match="SPD2"):
        SPD(2).log(np.eye(2), np.eye(3))
    with pytest.raises(ValueError, match="R3xS3"):
        get_manifold("R3xS3").dist(np.zeros(7), np.zeros(6))


def test_check_point_names_the_problem():
    s = Sphere(3)
    s.check_point(np.array([1.0, 1e-7, 0, 0]))  # within tolerance
    with pytest.raises(ValueError, match=r"q: not a point of S3 \(off by 0\.1"):
        s.check_point(np.array([1.1, 0, 0, 0]), "q")
    with pytest.raises(ValueError, match="x_e: contains non-finite"):
        s.check_point(np.array([np.nan, 0, 0, 0]), "x_e")
    with pytest.raises(ValueError, match="eigenvalue <= 0"):
        SPD(2).check_point(np.diag([1.0, -1.0]))
    with pytest.raises(ValueError, match=r"x \(component S3\): not a point of S3"):
        get_manifold("R3xS3").check_point(np.array([0, 0, 0, 2.0, 0, 0, 0]))


@pytest.mark.parametrize("n", [2, 3])
def test_spd_exp_backward_matches_autograd_of_its_formula(n):
    # SPD.exp is one autograd node with a closed-form backward (backend.spd_exp_backward):
    # compare with autograd through the plain formula X + L expm1(L^-1 U L^-T) L^T, on
    # symmetric cotangents (points and tangent vectors are symmetric), also at U = 0, X = I,
    # where the eigenvalues repeat, and with one base point broadcast over the batch.
    from snmode_drake.backend import get_ops, spd_exp_backward, spd_exp_forward

    m = get_manifold(f"SPD{n}")

    def formula(X, U):
        L = torch.linalg.cholesky(X)
        W = torch.linalg.solve_triangular(L, U, upper=False)
        W = torch.linalg.solve_triangular(L, W.transpose(-1, -2), upper=False)
        # expm1 of the whitened U through the spectral function with a finite backward at
        # repeated eigenvalues (torch.linalg.eigh's own backward is NaN there)
        E = get_ops(W).sym_fn(0.5 * (W + W.transpose(-1, -2)), "expm1")
        out = X + L @ E @ L.transpose(-1, -2)
        return 0.5 * (out + out.transpose(-1, -2))

    def sym(t):
        return 0.5 * (t + t.transpose(-1, -2))

    X = m.random_point(30, rng=1)
    U = m.random_tangent(X, rng=2, scale=0.7)
    cases = [
        (X, U),
        (np.broadcast_to(np.eye(n), (4, n, n)).copy(), np.zeros((4, n, n))),
        (m.random_point(rng=5), U),
    ]
    gen = torch.Generator().manual_seed(3)
    for Xn, Un in cases:
        Xt = torch.tensor(Xn, requires_grad=True)
        Ut = torch.tensor(Un, requires_grad=True)
        out = m.exp(Xt, Ut)
        C = sym(torch.randn(out.shape, dtype=torch.float64, generator=gen))
        ref = formula(*torch.broadcast_tensors(Xt, Ut))
        assert (out - ref).abs().max() <= 1e-12 * (1 + ref.abs().max())
        got = torch.autograd.grad((out * C).sum(), [Xt, Ut])
        want = torch.autograd.grad((ref * C).sum(), [Xt, Ut])
        for a, b in zip(got, want, strict=True):
            assert torch.isfinite(a).all()
            assert (sym(a) - sym(b)).abs().max() <= 1e-10 * (1 + b.abs().max())
    # the torch arithmetic (devices other than the CPU) agrees with the numpy one
    Cn = np.random.default_rng(4).standard_normal(X.shape)
    o_n, c_n = spd_exp_forward(np, X, U)
    o_t, c_t = spd_exp_forward(torch, torch.tensor(X), torch.tensor(U))
    assert np.abs(o_t.numpy() - o_n).max() < 1e-12 * (1 + np.abs(o_n).max())
    grads_t = spd_exp_backward(torch, c_t, torch.tensor(Cn))
    for a, b in zip(grads_t, spd_exp_backward(np, c_n, Cn), strict=True):
        assert np.abs(a.numpy() - b).max() < 1e-10 * (1 + np.abs(b).max())


@pytest.mark.parametrize("n", [2, 3])
def test_spd_dexpinv_backward_matches_autograd_of_its_polynomial(n):
    # SPD.dexpinv (the DC solver's chart push-forward) is one autograd node with a hand-written
    # backward: compare with autograd through the same polynomial in ordinary torch operations
    # (SPD.dexpinv_reference: Cholesky whitening, Horner in ad_Z^2, e^(-Z/2) by the spectral
    # function), also at the chart centre (V = 0, X = I: every eigenvalue repeated).
    from snmode_drake.backend import spd_dexpinv_backward, spd_dexpinv_forward
    from snmode_drake.manifolds.spd import _PSI

    m = get_manifold(f"SPD{n}")

    def sym(t):
        return 0.5 * (t + t.transpose(-1, -2))

    X = m.random_point(30, rng=1)
    V = m.random_tangent(X, rng=2, scale=0.5)
    W = m.random_tangent(X, rng=3)
    gen = torch.Generator().manual_seed(4)
    for Xn, Vn in [(X, V), (np.broadcast_to(np.eye(n), X.shape).copy(), np.zeros_like(V))]:
        args = [torch.tensor(a, requires_grad=True) for a in (Xn, Vn, W)]
        out, ref = m.dexpinv(*args), m.dexpinv_reference(*args)
        assert (out - ref).abs().max() <= 1e-12 * (1 + ref.abs().max())
        C = sym(torch.randn(out.shape, dtype=torch.float64, generator=gen))
        got = torch.autograd.grad((out * C).sum(), args)
        want = torch.autograd.grad((ref * C).sum(), args)
        for a, b in zip(got, want, strict=True):
            assert torch.isfinite(a).all()
            assert (sym(a) - sym(b)).abs().max() <= 1e-10 * (1 + b.abs().max())
    # the torch arithmetic (devices other than the CPU) agrees with the numpy one
    Cn = np.random.default_rng(5).standard_normal(X.shape)
    o_n, c_n = spd_dexpinv_forward(np, X, V, W, _PSI)
    o_t, c_t = spd_dexpinv_forward(torch, *map(torch.tensor, (X, V, W)), _PSI)
    assert np.abs(o_t.numpy() - o_n).max() < 1e-12 * (1 + np.abs(o_n).max())
    grads_t = spd_dexpinv_backward(torch, c_t, torch.tensor(Cn))
    for a, b in zip(grads_t, spd_dexpinv_backward(np, c_n, Cn), strict=True):
        assert np.abs(a.numpy() - b).max() < 1e-10 * (1 + np.abs(b).max())
