"""Identities every manifold must satisfy, over manifold x backend x dtype."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from snmode_drake.manifolds import get_manifold

SPECS = ["R3", "S2", "S3", "SPD2", "SPD3", "R3xS3", "(R3xS3)^3", "SPD2xS3xR2"]
BACKENDS = ["numpy", "torch"]
DTYPES = ["float64", "float32"]
TOL = {"float64": 1e-9, "float32": 2e-4}


def as_backend(a, backend, dtype):
    a = np.asarray(a, dtype=dtype)
    return torch.from_numpy(a) if backend == "torch" else a


def to_np(a):
    return a.detach().numpy() if isinstance(a, torch.Tensor) else np.asarray(a)


def pair(m, n=64, seed=0, max_step=2.5):
    """Points x and y = exp_x(v) with |v| < max_step per component (inside the injectivity
    radius of the sphere), as numpy float64."""
    rng = np.random.default_rng(seed)
    x = m.random_point(n, rng=rng, scale=0.7)
    v = m.random_tangent(x, rng=rng)
    nv = np.sqrt(np.maximum(m.inner(x, v, v), 1e-300))
    v = (
        v
        * (
            rng.uniform(0.05, 1.0, size=n)
            * max_step
            / nv
            / max(1, len(getattr(m, "components", [m])))
        )[(...,) + (None,) * len(m.point_shape)]
    )
    return x, m.exp(x, v), v


@pytest.fixture(params=SPECS)
def manifold(request):
    return get_manifold(request.param)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("dtype", DTYPES)
class TestIdentities:
    def test_exp_log_roundtrip(self, manifold, backend, dtype):
        x, y, _ = pair(manifold)
        xb, yb = as_backend(x, backend, dtype), as_backend(y, backend, dtype)
        back = to_np(manifold.exp(xb, manifold.log(xb, yb)))
        assert np.abs(back - y).max() < 10 * TOL[dtype] * max(1, np.abs(y).max())

    def test_log_exp_roundtrip(self, manifold, backend, dtype):
        x, _, v = pair(manifold)
        xb, vb = as_backend(x, backend, dtype), as_backend(v, backend, dtype)
        back = to_np(manifold.log(xb, manifold.exp(xb, vb)))
        assert np.abs(back - v).max() < 10 * TOL[dtype] * max(1, np.abs(x).max() ** 2)

    def test_dist_is_norm_of_log(self, manifold, backend, dtype):
        x, y, _ = pair(manifold, seed=1)
        xb, yb = as_backend(x, backend, dtype), as_backend(y, backend, dtype)
        d = to_np(manifold.dist(xb, yb))
        n = to_np(manifold.norm(xb, manifold.log(xb, yb)))
        assert d.shape == (64,)
        assert np.abs(d - n).max() < 10 * TOL[dtype]
        assert np.abs(to_np(manifold.sqdist(xb, yb)) - d**2).max() < 20 * TOL[dtype]

    def test_dist_symmetric_and_zero_on_diagonal(self, manifold, backend, dtype):
        x, y, _ = pair(manifold, seed=2)
        xb, yb = as_backend(x, backend, dtype), as_backend(y, backend, dtype)
        assert (
            np.abs(to_np(manifold.dist(xb, yb)) - to_np(manifold.dist(yb, xb))).max()
            < 10 * TOL[dtype]
        )
        assert np.abs(to_np(manifold.dist(xb, xb))).max() < 10 * np.sqrt(TOL[dtype])

    def test_proj_idempotent_and_tangent(self, manifold, backend, dtype):
        rng = np.random.default_rng(3)
        x = manifold.random_point(32, rng=rng)
        v = rng.standard_normal(x.shape)
        xb, vb = as_backend(x, backend, dtype), as_backend(v, backend, dtype)
        p = manifold.proj(xb, vb)
        pp = manifold.proj(xb, p)
        assert np.abs(to_np(pp) - to_np(p)).max() < 10 * TOL[dtype]
        # Tangent: exp along p stays on the manifold, and log of a point is fixed by proj.
        y = manifold.exp(xb, 0.1 * p)
        manifold.check_point(y, "exp(x, proj(x, v))")
        u = manifold.log(xb, y)
        assert np.abs(to_np(manifold.proj(xb, u)) - to_np(u)).max() < 10 * TOL[dtype]

    def test_egrad2rgrad_matches_finite_differences(self, manifold, backend, dtype):
        # f(x) = <a, x> + 0.5 <x, B x> on the ambient coordinates; d/dt f(exp_x(t u)) at 0
        # must equal <rgrad f(x), u>_x in the manifold's metric.
        rng = np.random.default_rng(4)
        x = manifold.random_point(16, rng=rng, scale=0.5)
        u = manifold.random_tangent(x, rng=rng)
        m = manifold.ambient_size
        a = rng.standard_normal(m)
        B = rng.standard_normal((m, m))
        B = B + B.T

        def f(p):
            q = manifold.to_flat(p)
            return q @ a + 0.5 * np.einsum("...i,ij,...j->...", q, B, q)

        egrad = manifold.from_flat(manifold.to_flat(x) @ B + a)
        xb, gb, ub = (as_backend(t, backend, dtype) for t in (x, egrad, u))
        lhs = to_np(manifold.inner(xb, manifold.egrad2rgrad(xb, gb), ub))
        h = 1e-5
        fd = (f(manifold.exp(x, h * u)) - f(manifold.exp(x, -h * u))) / (2 * h)
        scale = 1 + np.abs(fd)
        assert np.abs(lhs - fd).max() / scale.max() < (1e-6 if dtype == "float64" else 1e-3)


@pytest.mark.parametrize("dtype", DTYPES)
def test_numpy_and_torch_agree(manifold, dtype):
    x, y, v = pair(manifold, seed=5)
    w = manifold.random_tangent(y, rng=6)
    np_args = [a.astype(dtype) for a in (x, y, v, w)]
    th_args = [torch.from_numpy(a) for a in np_args]
    tol = 1e-12 if dtype == "float64" else 1e-5
    for name, idx in [
        ("exp", (0, 2)),
        ("log", (0, 1)),
        ("dist", (0, 1)),
        ("sqdist", (0, 1)),
        ("inner", (0, 2, 2)),
        ("norm", (0, 2)),
        ("proj", (0, 3)),
        ("egrad2rgrad", (0, 3)),
        ("projx", (1,)),
        ("dlog", (0, 1, 3)),
    ]:
        fn = getattr(manifold, name)
        a = fn(*[np_args[i] for i in idx])
        b = fn(*[th_args[i] for i in idx])
        assert isinstance(b, torch.Tensor) and b.dtype == getattr(torch, dtype), name
        assert a.dtype == np.dtype(dtype), name
        err = np.abs(np.asarray(a, np.float64) - to_np(b).astype(np.float64)).max()
        assert err < tol * max(1.0, np.abs(a).max()) * 100, (name, err)


def test_dlog_matches_finite_differences_of_log(manifold):
    x, y, _ = pair(manifold, seed=7, max_step=1.0)
    w = manifold.random_tangent(y, rng=8)
    h = 1e-5
    fd = (manifold.log(x, manifold.exp(y, h * w)) - manifold.log(x, manifold.exp(y, -h * w))) / (
        2 * h
    )
    assert np.abs(manifold.dlog(x, y, w) - fd).max() < 1e-6 * max(1, np.abs(fd).max())


def test_dlog_is_identity_at_the_chart_centre(manifold):
    x = manifold.random_point(8, rng=9)
    w = manifold.random_tangent(x, rng=10)
    assert np.abs(manifold.dlog(x, x, w) - w).max() < 1e-10 * max(1, np.abs(w).max())


def test_random_points_are_on_the_manifold_and_reproducible(manifold):
    a = manifold.random_point(3, 5, rng=11)
    b = manifold.random_point(3, 5, rng=11)
    assert a.shape == (3, 5, *manifold.point_shape)
    np.testing.assert_array_equal(a, b)
    manifold.check_point(a)
    t = manifold.random_point(4, rng=1, like=torch.zeros(1, dtype=torch.float32))
    assert isinstance(t, torch.Tensor) and t.dtype == torch.float32


@pytest.mark.parametrize("backend", BACKENDS)
def test_log_sqdist_is_log_and_sqdist_together(manifold, backend):
    x, y, _ = pair(manifold, seed=12)
    xb, yb = as_backend(x, backend, "float64"), as_backend(y, backend, "float64")
    u, d2 = manifold.log_sqdist(xb, yb)
    np.testing.assert_allclose(to_np(u), to_np(manifold.log(xb, yb)), atol=1e-12)
    np.testing.assert_allclose(to_np(d2), to_np(manifold.sqdist(xb, yb)), atol=1e-12)
    # exactly zero on the diagonal: V(x_e) = 0 and f(x_e) = 0 rely on it
    u0, d0 = manifold.log_sqdist(xb, xb)
    assert np.all(to_np(u0) == 0) and np.all(to_np(d0) == 0)


def test_near_cut_marks_the_cut_locus_only(manifold):
    x = manifold.random_point(50, rng=13)
    cut = manifold.cut_point(x)
    if cut is None:
        assert manifold.near_cut(x, x, 1e-6) is None
        return
    assert np.all(manifold.near_cut(x, cut, 1e-6))
    near = manifold.exp(cut, 1e-3 * manifold.random_tangent(cut, rng=14))
    assert not np.any(manifold.near_cut(x, near, 1e-6))
    assert not np.any(manifold.near_cut(x, manifold.random_point(50, rng=15), 1e-6))
