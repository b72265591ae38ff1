"""The fused stable field (hand-written backward) against the plain-torch reference."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from snmode_drake.backend import get_ops
from snmode_drake.manifolds import get_manifold
from snmode_drake.model import fused
from snmode_drake.model.snmode import SNMODE, SNMODEConfig
from snmode_drake.runtime.sampling import certificate_points

CONFIGS = {
    "default": SNMODEConfig(),
    "shallow": SNMODEConfig(depth=1, icnn_depth=1, features=4),
    "deep-mk": SNMODEConfig(depth=3, icnn_depth=3, manek_kolter=True, rehu_d=0.01),
    "centered": SNMODEConfig(centered=True),
    "chart": SNMODEConfig(centered=True, chart=True),
    "body": SNMODEConfig(body_frame=True),
    "chart-body": SNMODEConfig(centered=True, chart=True, body_frame=True),
}


def points(m, xe, n=300):
    g = certificate_points(m, xe, n, per_shell=20, rng=3)
    return torch.tensor(np.concatenate(list(g.values())))


SPECS = ["S3", "R3", "S2xR2", "R3xS3", "(R3xS3)^3", "SPD2", "SPD3", "R2xSPD2"]
# the centred ICNN changes only the linear term's weights: one manifold of each kind; the
# chart inputs exist for SPD(2) components, the body frame for SPD components
ONLY = {
    "centered": ("S3", "R3xS3", "SPD2"),
    "chart": ("SPD2", "R2xSPD2"),
    "body": ("S3", "R3xS3", "(R3xS3)^3", "SPD2", "SPD3", "R2xSPD2"),
    "chart-body": ("SPD2", "R2xSPD2"),
}
CASES = [(spec, name) for name in CONFIGS for spec in SPECS if spec in ONLY.get(name, SPECS)]


@pytest.mark.parametrize(("spec", "name"), CASES)
def test_fused_matches_reference_values_and_gradients(spec, name):
    m = get_manifold(spec)
    model = SNMODE(m, m.random_point(rng=0, scale=0.5), CONFIGS[name], seed=1)
    assert model._kinds is not None
    x0 = points(m, model.x_e.numpy())
    R = torch.randn(x0.shape, dtype=torch.float64, generator=torch.Generator().manual_seed(2))

    def both(xin):
        xin = xin.clone().requires_grad_(True)
        out = {}
        for path in ("fused", "reference"):
            f = model.f(xin) if path == "fused" else model.f_reference(xin)
            params = [xin, *model.parameters()]
            grads = torch.autograd.grad((f * R).sum(), params, allow_unused=True)
            out[path] = (f.detach(), grads)
        return out

    # Fixed tolerances, widened only where the computation itself is ill-conditioned: by how
    # far either path moves when x moves by a relative 1e-15 (a rounding of its input), which
    # is how far two correct formulations may differ there. Within 1e-10 of x_e the projection
    # divides by |grad V|^2 ~ d^2 (and Manek-Kolter's field is discontinuous at x_e): there the
    # reference moved by 1e-11 (SPD2, deep-mk, on an AMD EPYC), the fused path differed from it
    # by 9.7e-12. Away from x_e and the cut locus the fixed tolerances alone must hold. The
    # parameter gradients sum over all points, the ill-conditioned ones too (deep-mk, SPD2:
    # 2.3e-10 against a fixed 2.1e-10 on that CPU).
    P = torch.randn(x0.shape, dtype=x0.dtype, generator=torch.Generator().manual_seed(4))
    xp = x0 + 1e-15 * x0.abs().max() * m.proj(x0, P)
    outs, pert = both(x0), both(xp)

    def moved(i):
        """Four times how far item ``i`` (0: f, 1: x-gradient, 2...: parameter gradients) of
        either path moved under the perturbation."""

        def get(o, path):
            f, g = o[path]
            return f if i == 0 else g[i - 1]

        a, b = get(pert, "fused"), get(outs, "fused")
        c, d = get(pert, "reference"), get(outs, "reference")
        if a is None or c is None:
            return 0.0
        return 4 * torch.maximum((a - b).abs(), (c - d).abs())

    f1, g1 = outs["fused"]
    f2, g2 = outs["reference"]
    xe = model.x_e.numpy()
    singular = torch.as_tensor(m.dist(x0.numpy(), xe) < 1e-6)
    cut = m.near_cut(np.broadcast_to(xe, x0.shape), x0.numpy(), 1e-6)
    if cut is not None:
        singular |= torch.as_tensor(cut)
    err, fixed, mv = (f1 - f2).abs(), 1e-12 * (1 + f2.abs().max()), moved(0)
    assert (err <= fixed + mv).all(), err.max()
    assert (err.flatten(1).amax(1)[~singular] <= fixed).all()
    # d f / d x grows like 1/d(x, x_e) next to x_e (the projection's kink), where rounding
    # differences are amplified accordingly: compare x-gradients 1e-4 away from x_e.
    far = m.dist(x0.numpy(), model.x_e.numpy()) > 1e-4
    a, b = g1[0][far], g2[0][far]
    if "SPD" in spec:
        # SPD points are symmetric matrices: the fused backward returns the symmetric part of
        # the x-gradient (all that reaches a parameter through the solvers' symmetrised
        # points), the reference's Cholesky reads the lower triangle only.
        xs = x0[far]
        a, b = m.proj(xs, a), m.proj(xs, b)
    assert (a - b).abs().max() <= 1e-9 * (1 + b.abs().max())
    for i, (a, b) in enumerate(zip(g1[1:], g2[1:], strict=True)):
        if b is None:
            assert a is None or a.abs().max() == 0
            continue
        assert ((a - b).abs() <= 1e-10 * (1 + b.abs().max()) + moved(i + 2)).all()


def test_fused_is_exact_at_the_equilibrium_and_zero_on_the_cut_locus():
    m = get_manifold("R3xS3")
    model = SNMODE(m, m.random_point(rng=4, scale=0.5), seed=5)
    assert torch.equal(model.f(model.x_e), torch.zeros(7, dtype=torch.float64))
    cut = torch.tensor(m.cut_point(model.x_e.numpy()))
    assert torch.equal(model.f(cut), torch.zeros(7, dtype=torch.float64))


@pytest.mark.parametrize(
    ("spec", "chart", "body"),
    [
        ("R3xS3", False, False),
        ("R2xSPD2", False, False),
        ("R2xSPD2", True, False),
        ("R2xSPD2", True, True),
    ],
)
def test_torch_backend_of_the_fused_code_matches_numpy(spec, chart, body):
    # Non-CPU tensors run the same code on torch ops: exercise that path on the CPU.
    m = get_manifold(spec)
    model = SNMODE(m, m.origin(), SNMODEConfig(chart=chart, body_frame=body), seed=6)
    c = model.constants()
    x = points(m, model.x_e.numpy(), 50)
    packed, layout = c["packed"]
    ts = fused.unpack(packed.detach(), layout)
    n_us = len(c["U"])
    args = [*ts[:3], ts[3 : 3 + n_us], *ts[3 + n_us : 5 + n_us], ts[5 + n_us :]]
    cfg = model.config
    info = (
        model._kinds,
        cfg.alpha,
        cfg.eps,
        cfg.rehu_d,
        False,
        cfg.icnn_hidden,
        1e-150,
        chart,
        body,
    )
    with torch.no_grad():
        ft, cache_t = fused.stable_field_forward(get_ops(x), info, x, model.x_e, *args)
    np_args = [
        a.detach().numpy() if torch.is_tensor(a) else [t.detach().numpy() for t in a] for a in args
    ]
    fn, cache_n = fused.stable_field_forward(
        get_ops(x.numpy()), info, x.numpy(), model.x_e.numpy(), *np_args
    )
    assert np.abs(ft.numpy() - fn).max() < 1e-13
    fb = np.random.default_rng(7).standard_normal(fn.shape)
    gt = fused.stable_field_backward(get_ops(x), info, cache_t, torch.tensor(fb))
    gn = fused.stable_field_backward(get_ops(fn), info, cache_n, fb)
    # x-gradients 1e-4 away from x_e, as above (on SPD the two LAPACKs pick different
    # eigenvectors of the near-zero whitened x_e - x, and the kink amplifies the rounding)
    far = m.dist(x.numpy(), model.x_e.numpy()) > 1e-4
    flat_t = [gt[0][far], gt[1], gt[2], gt[3], *gt[4], gt[5], gt[6], *gt[7]]
    flat_n = [gn[0][far], gn[1], gn[2], gn[3], *gn[4], gn[5], gn[6], *gn[7]]
    for i, (a, b) in enumerate(zip(flat_t, flat_n, strict=True)):
        tol = 1e-10 if i == 0 else 1e-12  # x-gradients: as in the test above
        assert np.abs(a.numpy() - b).max() < tol * (1 + np.abs(b).max())


def test_spd_is_fused_and_exact_at_the_equilibrium():
    m = get_manifold("SPD2")
    model = SNMODE(m, m.random_point(rng=7, scale=0.5), seed=8)
    assert model._kinds == [("P", slice(0, 4))]
    assert torch.equal(model.f(model.x_e), torch.zeros(2, 2, dtype=torch.float64))
    x = torch.tensor(m.random_point(20, rng=9))
    f = model.f(x)
    assert torch.equal(f, f.transpose(-1, -2))  # tangent vectors: symmetric matrices


def test_manifolds_without_a_fast_path_run_the_generic_path():
    # A manifold outside R^n, S^n, SPD(n) and their products (here SPD with its fast path
    # switched off) runs `evaluate` on the manifold's own maps, differentiated by autograd.
    m = get_manifold("SPD2")
    model = SNMODE(m, m.random_point(rng=7, scale=0.5), seed=8)
    model._kinds = None
    x = torch.tensor(m.random_point(200, rng=9)).requires_grad_(True)
    R = torch.randn(x.shape, dtype=torch.float64, generator=torch.Generator().manual_seed(3))
    grads = []
    for f in (model.f(x), model.f_reference(x)):
        assert torch.isfinite(f).all()
        grads.append(torch.autograd.grad((f * R).sum(), [x, *model.parameters()]))
    assert (model.f(x) - model.f_reference(x)).abs().max() < 1e-11
    for a, b in zip(*grads, strict=True):
        assert (a - b).abs().max() <= 1e-9 * (1 + b.abs().max())
    assert torch.equal(model.f(model.x_e), torch.zeros(2, 2, dtype=torch.float64))


def test_body_frame_base_field_is_the_root_conjugate_of_the_network_output():
    # Independent of the field code: g = X^1/2 sym(h(x) - h(x_e)) X^1/2 with scipy's sqrtm;
    # its affine-invariant norm is the Frobenius norm of sym(h(x) - h(x_e)).
    from scipy.linalg import sqrtm

    m = get_manifold("SPD2")
    model = SNMODE(m, m.random_point(rng=1, scale=0.5), SNMODEConfig(body_frame=True), seed=2)
    x = torch.tensor(m.random_point(30, rng=3, scale=2.0))
    with torch.no_grad():
        g = model.g(x).numpy()
        r = (model.h(x.reshape(30, 4)) - model.h(model.x_e.reshape(4))).reshape(30, 2, 2).numpy()
    for X, R, G in zip(x.numpy(), r, g, strict=True):
        S = 0.5 * (R + R.T)
        Xh = np.real(sqrtm(X))
        assert np.abs(G - Xh @ S @ Xh).max() < 1e-12 * (1 + np.abs(G).max())
        Xi = np.linalg.inv(X)
        assert np.isclose(np.sqrt(np.trace(Xi @ G @ Xi @ G)), np.linalg.norm(S), rtol=1e-10)
    assert torch.equal(model.f(model.x_e), torch.zeros(2, 2, dtype=torch.float64))


def test_body_frame_on_s3_is_the_left_translated_network_output():
    # Independent of the field code: g = q (x) [0, v], v = (h(q) - h(q_e))[1:], by the
    # project's quaternion product; g is tangent and |g| = |v|.
    from snmode_drake.quaternion import quat_mul

    m = get_manifold("S3")
    model = SNMODE(m, m.random_point(rng=1), SNMODEConfig(body_frame=True), seed=2)
    q = torch.tensor(m.random_point(30, rng=3))
    with torch.no_grad():
        g = model.g(q).numpy()
        r = (model.h(q) - model.h(model.x_e)).numpy()
    p = np.concatenate([np.zeros((30, 1)), r[:, 1:]], axis=1)
    want = quat_mul(q.numpy(), p)
    assert np.abs(g - want).max() < 1e-14
    assert np.abs(np.sum(g * q.numpy(), axis=1)).max() < 1e-14
    np.testing.assert_allclose(np.linalg.norm(g, axis=1), np.linalg.norm(r[:, 1:], axis=1))


def test_body_frame_needs_an_spd_or_s3_component():
    m = get_manifold("R2xS2")
    with pytest.raises(ValueError, match="body_frame"):
        SNMODE(m, m.origin(), SNMODEConfig(body_frame=True))
