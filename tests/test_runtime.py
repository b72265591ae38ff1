"""The numpy runtime: agreement with torch, no torch import, input handling."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import torch

import snmode_drake
from snmode_drake.manifolds import get_manifold
from snmode_drake.model.snmode import SNMODE
from snmode_drake.runtime import QUATERNION_NORM_TOLERANCE
from snmode_drake.runtime.sampling import certificate_points

SPECS = ["S3", "SPD2", "R3xS3", "(R3xS3)^3"]


def fitted(spec, steps=100, seed=0):
    m = get_manifold(spec)
    model = SNMODE(m, m.random_point(rng=seed, scale=0.5), seed=seed)
    rng = np.random.default_rng(seed)
    x = torch.tensor(m.random_point(128, rng=rng, scale=0.8))
    target = torch.tensor(m.random_tangent(x.numpy(), rng=rng))
    opt = torch.optim.AdamW(model.parameters(), lr=3e-3)
    for _ in range(steps):
        opt.zero_grad()
        ((model.f(x) - target) ** 2).mean().backward()
        opt.step()
    return model


@pytest.fixture(scope="module", params=SPECS)
def pair(request, tmp_path_factory):
    model = fitted(request.param)
    path = model.save(tmp_path_factory.mktemp("m") / "model.npz")
    return model, snmode_drake.load_model(path), path


def test_runtime_agrees_with_torch_to_1e_10(pair):
    model, rt, _ = pair
    m = model.manifold
    groups = certificate_points(m, rt.x_e, 10_000, rng=5)
    x = np.concatenate(list(groups.values()))
    assert len(x) >= 10_000
    ev = rt.evaluate(x)
    with torch.no_grad():
        xt = torch.tensor(x)
        f = model.f(xt).numpy()
        V, G = (t.numpy() for t in model.lyapunov(xt))
    for name, a, b in (("f", ev["f"], f), ("V", ev["V"], V), ("grad_V", ev["grad_V"], G)):
        assert a.dtype == np.float64
        err = np.abs(a - b).max()
        assert err <= 1e-10, (name, err)
    # the single-quantity methods give the same numbers (a smaller batch: same to rounding)
    np.testing.assert_allclose(rt.f(x[:5]), ev["f"][:5], rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(rt.V(x[:5]), ev["V"][:5], rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(rt.grad_V(x[:5]), ev["grad_V"][:5], rtol=1e-12, atol=1e-14)


def test_runtime_shapes_and_equilibrium(pair):
    _, rt, _ = pair
    m = rt.manifold
    one = m.random_point(rng=1)
    assert rt.f(one).shape == m.point_shape and rt.V(one).shape == ()
    grid = m.random_point(3, 4, rng=2)
    assert rt.f(grid).shape == (3, 4, *m.point_shape) and rt.V(grid).shape == (3, 4)
    assert np.all(rt.f(rt.x_e) == 0) and rt.V(rt.x_e) == 0
    assert rt.alpha == 0.1 and rt.manifold == m


def test_runtime_never_imports_torch(pair):
    _, _, path = pair
    code = (
        "import sys, numpy as np, snmode_drake\n"
        f"m = snmode_drake.load_model({str(path)!r})\n"
        "x = m.manifold.random_point(1000, rng=0)\n"
        "m.f(x); m.V(x); m.grad_V(x); m.prepare(x[0])\n"
        "import snmode_drake.runtime, snmode_drake.solvers, snmode_drake.runtime.sampling\n"
        "assert 'torch' not in sys.modules, 'torch was imported'\n"
        "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


def test_prepare_renormalises_rejects_and_aligns():
    rt_model = SNMODE("R3xS3", [0.1, 0.2, 0.3, 0.0, 1.0, 0.0, 0.0], seed=4)
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        rt = snmode_drake.load_model(rt_model.save(f"{d}/m.npz"))
    q = np.array([0.5, 0.5, 0.5, 0.5])
    x = np.concatenate([[1.0, 2.0, 3.0], q * (1 + 0.5 * QUATERNION_NORM_TOLERANCE)])
    p = rt.prepare(x)
    assert abs(np.linalg.norm(p[3:]) - 1) < 1e-15 and np.array_equal(p[:3], x[:3])
    with pytest.raises(ValueError, match=r"S3 component has norm 1\.01.*more than 0\.001"):
        rt.prepare(np.concatenate([[0, 0, 0], q * 1.01]))
    with pytest.raises(ValueError, match="non-finite"):
        rt.prepare(np.array([np.nan, 0, 0, 1, 0, 0, 0]))
    with pytest.raises(ValueError, match=r"expected an array of shape \(\.\.\., 7\)"):
        rt.prepare(np.zeros(6))
    # hemisphere: x_e's quaternion is [0, 1, 0, 0]; -q of a nearby q is flipped back
    qn = np.array([0.1, -0.99, 0.0, 0.1])
    qn /= np.linalg.norm(qn)
    p = rt.prepare(np.concatenate([[0, 0, 0], qn]))
    assert np.allclose(p[3:], -qn)
    assert np.allclose(rt.prepare(np.concatenate([[0, 0, 0], qn]), align=False)[3:], qn)
    batch = np.stack([np.concatenate([[0, 0, 0], qn]), np.concatenate([[0, 0, 0], -qn])])
    assert np.allclose(rt.align(batch)[:, 3:], -qn)


def test_prepare_checks_spd_parts(tmp_path):
    rt = snmode_drake.load_model(SNMODE("SPD2", np.eye(2), seed=5).save(tmp_path / "s.npz"))
    assert np.allclose(rt.prepare(np.diag([1.0, 2.0])), np.diag([1.0, 2.0]))
    with pytest.raises(ValueError, match="not symmetric"):
        rt.prepare(np.array([[1.0, 0.1], [0.0, 1.0]]))
    with pytest.raises(ValueError, match="not positive definite"):
        rt.prepare(np.diag([1.0, -1.0]))


@pytest.mark.parametrize("spec", ["S3", "R3xS3", "(R3xS3)^3", "R2xS2"])
def test_single_point_path_matches_the_batch_path(spec, tmp_path):
    model = fitted(spec, steps=50, seed=3)
    rt = snmode_drake.load_model(model.save(tmp_path / "m.npz"))
    assert rt._single is not None
    x = rt.manifold.random_point(300, rng=4)
    batch = rt.f(x)
    cut = rt.manifold.cut_point(rt.x_e)
    for name, path in _single_paths(rt).items():  # one kernel: compiled and plain numpy
        single = np.stack([path(xi) for xi in x])
        assert np.abs(single - batch).max() < 1e-12, name
        assert np.all(path(rt.x_e) == 0), name
        assert np.all(path(cut) == 0), name


def test_single_point_path_falls_back_where_unsupported(tmp_path):
    from snmode_drake.model.snmode import SNMODEConfig

    for spec, cfg in (("SPD2", SNMODEConfig()), ("S3", SNMODEConfig(icnn_depth=3))):
        m = get_manifold(spec)
        rt = snmode_drake.load_model(SNMODE(m, m.origin(), cfg, seed=5).save(tmp_path / "m.npz"))
        assert rt._single is None
        x = m.random_point(rng=6)
        np.testing.assert_array_equal(rt.f_single(x), rt.f(x))


def _single_paths(rt):
    """The single-point paths a model has here: compiled (where numba is installed), numpy."""
    paths = {"numpy": rt._single_numpy}
    if rt._single is not rt._single_numpy:
        paths["compiled"] = rt._single
    return paths


@pytest.mark.parametrize("spec", ["S3", "R3xS3"])
def test_f_single_refuses_every_malformed_input_on_every_path(spec, tmp_path):
    """Fuzz: wrong widths, ranks, dtypes and non-finite values raise ValueError on the
    compiled and the numpy path alike (no garbage, no read past the end); good inputs of
    other real dtypes, layouts and containers give the float64 vector's answer."""
    rt = snmode_drake.load_model(fitted(spec, steps=5, seed=1).save(tmp_path / "m.npz"))
    n = rt.manifold.ambient_size
    x = rt.prepare(rt.manifold.random_point(rng=2))
    rng = np.random.default_rng(0)
    for name, path in _single_paths(rt).items():
        rt._single = path
        want = rt.f_single(x)
        bad = [np.zeros(w) for w in range(0, 2 * n + 2) if w != n]
        bad += [rng.standard_normal(w) * 10.0 ** rng.integers(-3, 4) for w in (1, n - 1, n + 1)]
        bad += [x[None], x[:, None], np.float64(1.0), np.stack([x, x]), np.zeros((n, n))]
        bad += [x.astype(np.complex128), x.astype(object), np.array(["a"] * n), [x[:2], x]]
        for i in range(n):
            for v in (np.nan, np.inf, -np.inf):
                y = x.copy()
                y[i] = v
                bad.append(y)
        for b in bad:
            with pytest.raises(ValueError, match="^x: "):
                rt.f_single(b)
        strided = np.empty(2 * n)
        strided[::2] = x
        readonly = x.copy()
        readonly.flags.writeable = False
        for good in (x.tolist(), tuple(x), strided[::2], readonly, x.astype(np.float32)):
            tol = 1e-5 if getattr(good, "dtype", None) == np.float32 else 0.0
            np.testing.assert_allclose(rt.f_single(good), want, rtol=0, atol=tol, err_msg=name)
        assert np.array_equal(rt.f_single(x), want), name  # nothing was corrupted


@pytest.mark.parametrize("spec", ["S3", "R3xS3", "R2xS2"])
def test_single_point_exp_matches_the_manifold(spec):
    from snmode_drake.runtime.field import component_kinds
    from snmode_drake.runtime.single_point import exp_at

    m = get_manifold(spec)
    spheres = [s for k, s in component_kinds(m) if k == "S"]
    rng = np.random.default_rng(0)
    for x in m.random_point(20, rng=1):
        u = m.proj(x, rng.standard_normal(m.ambient_size))
        for scale in (0.0, 1e-9, 0.3, 3.0):
            np.testing.assert_allclose(
                exp_at(x, scale * u, spheres), m.exp(x, scale * u), atol=1e-15
            )


@pytest.mark.parametrize("spec", ["R2xSPD2", "R3xS3"])
def test_body_frame_model_round_trips_through_the_numpy_runtime(tmp_path, spec):
    """A body-frame model (`SNMODEConfig.body_frame`) keeps its base field in the file: the
    numpy runtime gives the torch model's f, g and V (``f_single`` too), and L_f V <= -alpha V
    holds."""
    from snmode_drake.model.snmode import SNMODEConfig

    m = get_manifold(spec)
    model = SNMODE(m, m.random_point(rng=0, scale=0.3), SNMODEConfig(body_frame=True), seed=1)
    x = m.random_point(200, rng=2, scale=1.5)
    path = tmp_path / "body.npz"
    model.save(path)
    rt = snmode_drake.load_model(path)
    assert rt.config["body_frame"] is True
    ev = rt.evaluate(x)
    with torch.no_grad():
        xt = torch.tensor(x)
        f, g = model.f(xt).numpy(), model.g(xt).numpy()
        V = model.lyapunov(xt)[0].numpy()
    np.testing.assert_allclose(ev["f"], f, rtol=1e-9, atol=1e-12 * np.abs(f).max())
    np.testing.assert_allclose(ev["g"], g, rtol=1e-9, atol=1e-12 * np.abs(g).max())
    np.testing.assert_allclose(ev["V"], V, rtol=1e-10, atol=1e-14)
    lf = m.inner(x, ev["grad_V"], ev["f"])
    assert (lf + rt.alpha * ev["V"] <= 1e-9 * (1 + ev["V"])).all()
    assert np.abs(rt.f(rt.x_e)).max() == 0.0
    for xi, fi in zip(x[:5], f[:5], strict=True):
        np.testing.assert_allclose(rt.f_single(xi), fi, rtol=1e-9, atol=1e-12 * np.abs(f).max())
