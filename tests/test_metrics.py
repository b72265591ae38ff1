"""snmode_drake.analysis.metrics: the separation floor, a lower bound on the paper's loss."""

import numpy as np
import pytest

from snmode_drake.analysis.metrics import least_growth, separation_floor
from snmode_drake.manifolds import get_manifold

T = np.linspace(0.0, 1.0, 11)


def _demos(*paths):
    return np.stack([np.asarray(p, dtype=np.float64).reshape(len(T), -1) for p in paths])


def test_two_demos_from_one_start_share_their_distance():
    # both start at 0; |a - b| = 2t: the best any field can do is the midpoint, error t each
    demos = _demos(T, -T)
    f = separation_floor("R1", demos, T, growth=1.0)
    np.testing.assert_allclose(f.errors, np.stack([T, T]), atol=1e-9)
    assert f.rmse == pytest.approx(np.sqrt(np.mean(T**2)), abs=1e-9)


def test_growth_pays_for_the_distance_of_the_starts():
    # starts 0.2 apart, 2.2 apart at t = 1: growth g leaves (2.2 t + 0.2 - 0.2 g) / 2 per demo
    demos = _demos(0.1 + 1.1 * T, -0.1 - 1.1 * T)
    for g in (0.0, 1.0, 5.0, 20.0):
        want = np.maximum(2.2 * T + 0.2 - 0.2 * g, 0.0) / 2
        f = separation_floor("R1", demos, T, growth=g)
        assert f.growth == g
        assert f.rmse == pytest.approx(np.sqrt(np.mean(want**2)), abs=1e-9)


def test_three_demos_on_a_line_and_the_bound_holds_for_a_field():
    # demos -t, 0, t from one start: e1 + e3 >= 2t and e1, e3 >= 0 with e1 + e2, e2 + e3 >= t
    # give e = (t, 0, t) at best, 2 t^2 in all
    demos = _demos(-T, 0 * T, T)
    f = separation_floor("R1", demos, T)
    assert f.rmse == pytest.approx(np.sqrt(np.mean(2 * T**2 / 3)), abs=1e-9)
    # any field's solutions from the one start coincide: their RMSE is at least the floor
    for c in (-0.5, 0.0, 0.3):
        sol = c * T
        rmse = np.sqrt(np.mean((demos[..., 0] - sol) ** 2))
        assert rmse >= f.rmse - 1e-12


def test_on_a_sphere_with_the_stride():
    m = get_manifold("S3")
    ang = 0.3 * T
    a = np.stack([np.cos(ang), np.sin(ang), 0 * T, 0 * T], axis=-1)
    b = np.stack([np.cos(ang), -np.sin(ang), 0 * T, 0 * T], axis=-1)
    f = separation_floor(m, np.stack([a, b]), T, stride=5)
    np.testing.assert_allclose(f.times, T[[0, 5, 10]])
    # S^3 distance of the two is 2 * 0.3 t (geodesic), shared equally
    assert f.rmse == pytest.approx(np.sqrt(np.mean((0.3 * T[[0, 5, 10]]) ** 2)), abs=1e-9)


def test_bad_growth_is_named():
    with pytest.raises(ValueError, match="growth"):
        separation_floor("R1", _demos(T, -T), T, growth=-1.0)


def test_one_demo_has_no_floor():
    f = separation_floor("R1", _demos(T), T)
    assert f.rmse == 0.0 and f.errors.shape == (1, len(T))


def test_least_growth_brackets_the_target():
    demos = _demos(0.1 + 1.1 * T, -0.1 - 1.1 * T)  # the floor of growth g is known in closed form

    def floor(g):
        return np.sqrt(np.mean(np.maximum(2.2 * T + 0.2 - 0.2 * g, 0.0) ** 2 / 4))

    g = least_growth("R1", demos, T, 0.3)
    assert floor(g) <= 0.3 < floor(g * (1 - 2e-3))
    assert least_growth("R1", demos, T, 1.0) == 0.0  # the floor of growth 0 is already below 1
    assert least_growth("R1", demos, T, 0.0, hi=5.0) is None  # t = 1 needs growth 12
    assert least_growth("R1", demos, T, 0.0) == pytest.approx(12.0, rel=1e-3)
    with pytest.raises(ValueError, match="target"):
        least_growth("R1", demos, T, -0.1)


def test_path_distance_is_time_free_and_symmetric():
    from snmode_drake.analysis.metrics import path_distance

    t = np.linspace(0.0, 1.0, 201)
    demo = np.stack([np.cos(np.pi * t), np.sin(np.pi * t)], axis=-1)[None]  # a half circle
    late = np.stack([np.cos(np.pi * t**2), np.sin(np.pi * t**2)], axis=-1)[None]
    # same path, another timing: apart only by the sampling, at most half the largest step
    half_step = 0.5 * np.max(np.linalg.norm(np.diff(late[0], axis=0), axis=-1))
    assert path_distance("R2", late, demo)[0] < half_step
    off = 1.1 * demo  # the path 0.1 outside: distance 0.1 both ways
    assert path_distance("R2", off, demo)[0] == pytest.approx(0.1, rel=1e-9)
    short = demo[:, :101]  # stops half way: the demo's second half is far from it
    d = path_distance("R2", short, demo)[0]
    assert d == pytest.approx(path_distance("R2", demo, short)[0])
    # the nearest point of the first quarter to a point of the second is where it stops
    chord = 2.0 * np.sin(0.5 * (np.pi * t - 0.5 * np.pi))
    assert d == pytest.approx(0.5 * np.mean(np.where(t > 0.5, chord, 0.0)), rel=1e-12)
    q = get_manifold("S3")
    x = q.exp(np.array([1.0, 0, 0, 0]), np.array([[[0, 0.1 * s, 0, 0] for s in t]]))
    assert path_distance("S3", x[:, ::-1], x)[0] == pytest.approx(0.0, abs=1e-7)
    with pytest.raises(ValueError, match="one solution per demo"):
        path_distance("R2", demo, np.concatenate([demo, demo]))
