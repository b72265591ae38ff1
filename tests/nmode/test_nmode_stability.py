"""Stability properties of sNMODE, fresh and after training on random targets."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from snmode_drake.manifolds import Product, Sphere, get_manifold
from snmode_drake.model.snmode import SNMODE, SNMODEConfig
from snmode_drake.runtime.sampling import NEAR_CUT, NEAR_EQUILIBRIUM, certificate_points

SPECS = ["S3", "SPD2", "R3xS3", "(R3xS3)^3"]
N_RANDOM = 10_000


def xe_for(m):
    return m.random_point(rng=100, scale=0.6)


def fit_random_targets(model, steps=300, seed=0, which="f"):
    """A few hundred AdamW steps pulling ``f`` (or ``g``) towards random tangent vectors at
    random points — including ``x_e`` itself, so a NaN gradient there would show."""
    m = model.manifold
    rng = np.random.default_rng(seed)
    x = torch.tensor(m.random_point(255, rng=rng, scale=0.8))
    x = torch.cat([x, model.x_e[None]], dim=0)
    target = torch.tensor(m.random_tangent(x.numpy(), rng=rng, scale=1.0))
    opt = torch.optim.AdamW(model.parameters(), lr=3e-3)
    for _ in range(steps):
        opt.zero_grad()
        out = model.f(x) if which == "f" else model.g(x)
        loss = ((out - target) ** 2).mean()
        loss.backward()
        for p in model.parameters():
            assert torch.isfinite(p.grad).all()
        opt.step()
    return model


@pytest.fixture(
    scope="module",
    params=[(s, t) for s in SPECS for t in ("fresh", "trained")],
    ids=lambda p: f"{p[0]}-{p[1]}",
)
def model(request):
    spec, state = request.param
    m = get_manifold(spec)
    mod = SNMODE(m, xe_for(m), seed=1)
    if state == "trained":
        fit_random_targets(mod)
    return mod


def sample_points(model):
    """>= 10,000 random points, plus shells within 1e-6 (and closer) of x_e and of the cut
    locus (antipode of the sphere parts)."""
    groups = certificate_points(model.manifold, model.x_e.numpy(), N_RANDOM, rng=7)
    return torch.tensor(np.concatenate(list(groups.values())))


def _parts(m, x, xe):
    if isinstance(m, Product):
        return m.components, m.split(x), m.split(xe)
    return (m,), (x,), (xe,)


def test_equilibrium_is_fixed(model):
    xe = model.x_e
    assert torch.equal(model.g(xe), torch.zeros_like(xe))
    assert torch.equal(model.f(xe), torch.zeros_like(xe))
    assert model.V(xe).item() == 0.0
    assert torch.equal(model.grad_V(xe), torch.zeros_like(xe))


def test_lyapunov_decrease_everywhere(model):
    m = model.manifold
    x = sample_points(model)
    assert x.shape[0] >= N_RANDOM
    assert min(NEAR_EQUILIBRIUM) <= 1e-6 and min(NEAR_CUT) <= 1e-6
    with torch.no_grad():
        consts = model.constants()
        V, gV = model.lyapunov(x, consts)
        f = model.f(x, consts)
        g = model.g(x, consts)
        lf = m.inner(x, gV, f)
        lg = m.inner(x, gV, g)
    assert torch.isfinite(f).all() and torch.isfinite(V).all()
    # Off the cut locus E of x_e (where grad V is undefined and f = 0 by definition).
    cut = model.on_cut_locus(x)
    off = torch.ones_like(V, dtype=torch.bool) if cut is None else ~cut
    if cut is not None:
        assert torch.equal(f[cut], torch.zeros_like(f[cut]))
        assert cut.sum() <= 0.01 * len(cut)  # only the rare samples within 1.5e-8 of E
        dmin = None  # distance of each masked point to the nearest component cut locus
        for comp, part, xe in zip(*_parts(m, x[cut], model.x_e), strict=True):
            if comp.cut_point(xe) is not None:
                d = comp.dist(part, comp.cut_point(xe).expand_as(part))
                dmin = d if dmin is None else torch.minimum(dmin, d)
        assert dmin is None or (dmin < 1.6e-8).all()
    tol = 1e-12 * (1 + lg.abs() + model.alpha * V)
    excess = (lf + model.alpha * V - tol)[off]
    assert excess.max().item() <= 0, f"L_f V + alpha V up to {excess.max().item():.3g}"
    # V > 0 away from x_e, and V >= eps d^2 (the lower bound of the stability theorem).
    d2 = m.sqdist(x, model.x_e.expand_as(x))
    away = d2 > 0
    assert (V[away] > 0).all()
    assert (V - model.config.eps * d2 >= -1e-15).all()


def test_hand_written_gradient_matches_autograd(model):
    m = model.manifold
    x = sample_points(model)[:2000].clone().requires_grad_(True)
    V, gV = model.lyapunov(x)
    (eg,) = torch.autograd.grad(V.sum(), x)
    rg = m.egrad2rgrad(x.detach(), eg)
    err = (rg - gV.detach()).abs().max().item()
    assert err < 1e-9 * (1 + gV.abs().max().item()), err


@pytest.mark.parametrize("which", ["g", "f"])
def test_lie_derivative_identity(model, which):
    # (V(exp_x(t v)) - V(x)) / t -> L_v V(x) as t -> 0, at first order in t.
    m = model.manifold
    x = torch.tensor(m.random_point(64, rng=9, scale=0.8))
    with torch.no_grad():
        v = model.f(x) if which == "f" else model.g(x)
        lie = model.lie_derivative(x, which)
        V0 = model.V(x)
        errs = []
        quotients = {}
        for t in (1e-3, 1e-4, 1e-5, 5e-6):
            quotients[t] = fd = (model.V(m.exp(x, t * v)) - V0) / t
            errs.append(((fd - lie).abs() / (1 + lie.abs())).max().item())
        # the plain quotient's error is (t / 2) d^2V/dt^2 along v: on a trained model where
        # the ReHU is steep (V'' ~ 5e4 at a point of the S^3 model) that alone is 1e-2 at
        # t = 1e-5; the Richardson combination removes it and leaves O(t^2)
        rich = 2 * quotients[5e-6] - quotients[1e-5]
        rich_err = ((rich - lie).abs() / (1 + lie.abs())).max().item()
        # the symmetric quotient converges at O(t^2): a sharp check of the value itself (at
        # h = 1e-4). The order is read between 3e-3 and 3e-4, where truncation dominates: at
        # 1e-4 V's rounding noise (~1e-13 at V ~ 2, over 2h) was 3e-10 of a 4.8e-10 error on
        # one CPU (AMD EPYC, (R3xS3)^3); between 3e-3 and 3e-4 the ratio is 98-100 here
        # V is only C^1 where the ReHU's argument z = C(F(x)) - C(F(x_e)) crosses 0 or d (by
        # construction), and the O(h^2) order needs V smooth over [-h, h]: the points whose z
        # crosses a breakpoint within the widest step are left out of the central check (a
        # trained S^3 model on one machine had such a point, z = -0.0104 with a steep C).
        d = model.config.rehu_d
        zs = torch.stack([model.convex_gap(m.exp(x, s * 3e-3 * v)) for s in (-1.0, 0.0, 1.0)])
        smooth = ((zs > 0).all(0) | (zs <= 0).all(0)) & ((zs > d).all(0) | (zs <= d).all(0))
        assert smooth.sum() >= 0.9 * len(x), int(smooth.sum())
        central_errs = []
        for h in (3e-3, 3e-4, 1e-4):
            central = (model.V(m.exp(x, h * v)) - model.V(m.exp(x, -h * v))) / (2 * h)
            rel = (central - lie).abs() / (1 + lie.abs())
            central_errs.append(rel[smooth].max().item())
    assert rich_err < 1e-3, (rich_err, errs)
    assert errs[0] / errs[1] > 5 and errs[1] / errs[2] > 5, errs  # O(t) convergence
    assert central_errs[2] < 1e-5 and central_errs[0] / central_errs[1] > 30, central_errs


def test_training_through_the_solver_keeps_the_guarantee():
    m = get_manifold("S3")
    model = SNMODE(m, m.origin(), seed=3)
    rng = np.random.default_rng(10)
    x0 = torch.tensor(m.random_point(4, rng=rng, scale=0.6))
    goal_path = torch.tensor(m.random_point(rng=rng))
    t = torch.linspace(0, 1, 21, dtype=torch.float64)
    opt = torch.optim.AdamW(model.parameters(), lr=3e-3)
    for _ in range(30):
        opt.zero_grad()
        traj = model.solve(x0, t, solver="exp", method="euler")
        loss = m.sqdist(traj, goal_path.expand_as(traj)).mean()
        loss.backward()
        opt.step()
    x = torch.tensor(m.random_point(5000, rng=11))
    with torch.no_grad():
        V = model.V(x)
        lf = model.lie_derivative(x, "f")
    assert (lf + model.alpha * V).max().item() <= 1e-12


def test_manek_kolter_variant_moves_the_equilibrium():
    # Train g towards a constant nonzero tangent field around x_e: the unconstrained base field
    # of Manek & Kolter learns g(x_e) != 0 and f inherits it; sNMODE keeps f(x_e) = 0.
    m = Sphere(3)
    xe = m.origin()
    results = {}
    for mk in (False, True):
        model = SNMODE(m, xe, SNMODEConfig(manek_kolter=mk), seed=4)
        rng = np.random.default_rng(12)
        x = torch.tensor(
            m.exp(
                np.broadcast_to(xe, (256, 4)),
                0.3 * m.random_tangent(np.broadcast_to(xe, (256, 4)).copy(), rng=rng),
            )
        )
        drift = torch.tensor([0.0, 0.5, -0.2, 0.1], dtype=torch.float64)
        opt = torch.optim.AdamW(model.parameters(), lr=3e-3)
        for _ in range(300):
            opt.zero_grad()
            loss = ((model.g(x) - m.proj(x, drift.expand_as(x))) ** 2).mean()
            loss.backward()
            opt.step()
        with torch.no_grad():
            results[mk] = (model.g(model.x_e).norm().item(), model.f(model.x_e).norm().item())
    assert model.variant == "manek_kolter"
    assert results[False] == (0.0, 0.0)
    g_e, f_e = results[True]
    assert g_e > 0.1 and f_e > 0.1, results


def test_float32_model_keeps_the_guarantee():
    m = get_manifold("R3xS3")
    model = SNMODE(m, m.origin(), dtype=torch.float32, seed=5)
    x = torch.tensor(m.random_point(10_000, rng=13), dtype=torch.float32)
    with torch.no_grad():
        V = model.V(x)
        lf = model.lie_derivative(x, "f")
        lg = model.lie_derivative(x, "g")
    assert (lf + model.alpha * V - 1e-5 * (1 + lg.abs())).max().item() <= 0
    assert torch.equal(model.f(model.x_e), torch.zeros(7))


def test_f_is_zero_on_the_cut_locus():
    m = get_manifold("R3xS3")
    model = SNMODE(m, m.origin(), seed=6)
    anti = torch.tensor(m.cut_point(m.origin()))
    assert torch.equal(model.f(anti), torch.zeros(7))
    assert isinstance(m, Product)


def test_bad_model_input_raises():
    m = get_manifold("S3")
    with pytest.raises(ValueError, match=r"x_e: not a point of S3"):
        SNMODE(m, [2.0, 0, 0, 0])
    with pytest.raises(ValueError, match=r"x_e: expected one point of S3 with shape \(4,\)"):
        SNMODE(m, np.zeros((2, 4)))
    with pytest.raises(ValueError, match="x_e: contains non-finite"):
        SNMODE(m, [np.nan, 0, 0, 0])
    with pytest.raises(ValueError, match="unknown manifold"):
        SNMODE("S3xQ2", [1.0, 0, 0, 0])
    with pytest.raises(ValueError, match=r"SNMODEConfig.eps: must be a finite number > 0"):
        SNMODEConfig(eps=0.0)
    with pytest.raises(ValueError, match=r"SNMODEConfig.hidden: must be a positive integer"):
        SNMODEConfig(hidden=0)
    with pytest.raises(ValueError, match=r"SNMODEConfig.alpha"):
        SNMODEConfig(alpha=float("nan"))
    model = SNMODE(m, m.origin())
    with pytest.raises(ValueError, match=r"x: expected an array of shape \(\.\.\., 4\)"):
        model.f(torch.zeros(10, 3, dtype=torch.float64))
    with pytest.raises(ValueError, match="field: must be 'f' or 'g'"):
        model.field("h")


@pytest.mark.parametrize("spec", ["S3", "SPD2", "R3xS3"])
def test_centered_lyapunov_has_no_zone_without_its_learned_part(spec, tmp_path):
    """``centered``: ``C(F(x)) - C(F(x_e)) >= 0`` everywhere, also after training (the paper's
    ``V`` is ``eps d^2`` alone where it is negative); the model file holds the replaced linear
    term, so the runtime and a reloaded torch model give the same ``f`` and ``V``."""
    from snmode_drake.runtime import load_model

    m = get_manifold(spec)
    plain = SNMODE(m, xe_for(m), seed=1)
    x = sample_points(plain)
    assert (plain.convex_gap(x) < 0).any()
    mod = fit_random_targets(SNMODE(m, xe_for(m), SNMODEConfig(centered=True), seed=1), steps=60)
    gap = mod.convex_gap(x).detach()
    assert gap.min() >= -1e-12
    xe = m.to_flat(mod.x_e)
    consts = mod.constants()
    _, grad_e = mod.C(torch.cat([mod.H(xe), xe]), (consts["U"], consts["u"], consts["w"]))
    assert grad_e.abs().max() < 1e-12
    path = tmp_path / "centered.npz"
    mod.save(path)
    rt, again = load_model(path), SNMODE.load(path)
    f = mod.f(x).detach().numpy()
    assert np.abs(rt.f(x.numpy()) - f).max() < 1e-10
    assert np.abs(again.f(x).detach().numpy() - f).max() < 1e-10
    assert np.abs(rt.V(x.numpy()) - mod.V(x).detach().numpy()).max() < 1e-10
