"""The batch paths on several threads: the workers, the elementwise kernels, equal results."""

from __future__ import annotations

import threading

import numpy as np
import pytest

import snmode_drake
from snmode_drake import elementwise
from snmode_drake.cli import main
from snmode_drake.manifolds import get_manifold
from snmode_drake.model.snmode import SNMODE, SNMODEConfig
from snmode_drake.runtime import EVAL_CHUNK, parallel
from snmode_drake.runtime.verify import verify


@pytest.fixture
def restore_threads():
    yield
    parallel.set_threads(None)


def test_threads_default_setting_and_environment(monkeypatch, restore_threads):
    monkeypatch.delenv(parallel.ENV, raising=False)
    assert parallel.threads() == parallel.available_cpus() >= 1
    monkeypatch.setenv(parallel.ENV, "3")
    assert parallel.threads() == 3
    parallel.set_threads(2)
    assert parallel.threads() == 2  # the explicit setting wins over the environment
    parallel.set_threads(None)
    for bad in ("0", "-1", "two", "1.5"):
        monkeypatch.setenv(parallel.ENV, bad)
        with pytest.raises(ValueError, match="SNMODE_THREADS"):
            parallel.threads()
    for bad in (0, -2, 1.5, True, "2"):
        with pytest.raises(ValueError, match="positive integer"):
            parallel.set_threads(bad)


def test_map_chunks_keeps_order_runs_on_workers_and_raises(restore_threads):
    parts = parallel.chunks(10, 3)
    assert [(s.start, s.stop) for s in parts] == [(0, 3), (3, 6), (6, 9), (9, 10)]
    names = set()

    def fn(s):
        names.add(threading.current_thread().name)
        # a nested map from inside a worker runs there, serially (no deadlock)
        inner = parallel.map_chunks(lambda t: t.stop - t.start, parallel.chunks(5, 2))
        return (s.start, s.stop, inner)

    out = parallel.map_chunks(fn, parts, 2)
    assert out == [(a.start, a.stop, [2, 2, 1]) for a in parts]
    assert all(n.startswith("snmode-batch") for n in names)
    assert parallel.map_chunks(fn, parts, 1)[0] == (0, 3, [2, 2, 1])

    def boom(s):
        if s.start == 3:
            raise ZeroDivisionError("chunk 3")
        return s.start

    with pytest.raises(ZeroDivisionError, match="chunk 3"):
        parallel.map_chunks(boom, parts, 2)
    assert parallel.map_chunks(lambda s: s.start, parts, 2) == [0, 3, 6, 9]  # pool still usable


def test_elementwise_kernels_match_the_reference_formulas():
    rng = np.random.default_rng(0)
    x = np.concatenate(
        [
            rng.standard_normal(20_000) * 8,
            np.geomspace(1e-300, 1e3, 500),
            -np.geomspace(1e-300, 1e3, 500),
            [0.0, -0.0, 40.0, -40.0, 710.0, -710.0, 1e300, -1e300],
        ]
    ).reshape(-1, 8)
    t = elementwise.tanh(x)
    assert np.abs(t - np.tanh(x)).max() <= 3e-16
    # away from 0 within three units in the last place of tanh x (what 1 - tanh^2 reads)
    big = np.abs(x) > 0.5
    assert np.all(np.abs(t[big] - np.tanh(x[big])) <= 3 * np.spacing(np.abs(np.tanh(x[big]))))
    assert np.array_equal(np.signbit(t), np.signbit(x))
    z, s = elementwise.softplus_sigmoid(x)
    with np.errstate(over="ignore"):
        z_ref = np.where(x > 40, x, np.log1p(np.exp(np.minimum(x, 40))))
        s_ref = 1 / (1 + np.exp(-x))
    assert np.abs(z - z_ref).max() <= 4e-16 * np.maximum(1, np.abs(x)).max()
    assert np.all(np.abs(z - z_ref) <= 4e-16 * np.maximum(1, np.abs(z_ref)))
    assert np.abs(s - s_ref).max() <= 3e-16  # the reference rounds too
    assert np.all(np.isfinite(z)) and np.all((s >= 0) & (s <= 1))
    # NaN stays NaN, the infinities and the far tail give the limits, empty stays empty
    edge = np.array([np.nan, np.inf, -np.inf, -709.0, 709.0])
    ze, se = elementwise.softplus_sigmoid(edge)
    assert np.isnan(ze[0]) and np.isnan(se[0]) and np.isnan(elementwise.tanh(edge)[0])
    np.testing.assert_array_equal(ze[1:], [np.inf, 0.0, 0.0, 709.0])
    np.testing.assert_array_equal(se[1:], [1.0, 0.0, 0.0, 1.0])
    np.testing.assert_array_equal(elementwise.tanh(edge)[1:], [1.0, -1.0, -1.0, 1.0])
    assert elementwise.tanh(np.zeros((0, 3))).shape == (0, 3)
    assert elementwise.softplus_sigmoid(np.zeros(0))[1].shape == (0,)
    # a strided (non-contiguous) input, as the field hands it over
    cols = x[:, 2:5]
    assert np.array_equal(elementwise.tanh(cols), t[:, 2:5])
    assert np.array_equal(elementwise.softplus_sigmoid(cols)[0], z[:, 2:5])


@pytest.fixture(scope="module", params=["R3xS3", "SPD2-chart"])
def runtime_model(request, tmp_path_factory):
    spec, _, chart = request.param.partition("-")
    m = get_manifold(spec)
    cfg = SNMODEConfig(chart=True, centered=True) if chart else SNMODEConfig()
    model = SNMODE(m, m.random_point(rng=0, scale=0.5), cfg, seed=0)
    path = model.save(tmp_path_factory.mktemp("par") / "m.npz")
    return snmode_drake.load_model(path)


def test_values_do_not_depend_on_the_number_of_workers(runtime_model):
    rt = runtime_model
    m = rt.manifold
    x = m.random_point(3 * EVAL_CHUNK + 17, rng=4)
    one, two = rt.evaluate(x, threads=1), rt.evaluate(x, threads=2)
    for k in one:
        assert np.array_equal(one[k], two[k]), k
    # V alone (no base network, no gradient) gives the same V
    assert np.array_equal(rt.V(x, threads=2), rt.V(x, threads=1))
    np.testing.assert_allclose(rt.V(x), one["V"], rtol=1e-13, atol=1e-15)
    # a chunk gives what it gives inside a larger batch
    part = rt.evaluate(x[EVAL_CHUNK : 2 * EVAL_CHUNK], threads=2)
    assert np.array_equal(part["f"], one["f"][EVAL_CHUNK : 2 * EVAL_CHUNK])


def test_verify_report_does_not_depend_on_the_number_of_workers(runtime_model):
    a = verify(runtime_model, points=3000, threads=1)
    b = verify(runtime_model, points=3000, threads=2)
    assert a["checks"] == b["checks"] and a["passed"] == b["passed"]
    assert a["worst (L_f V + alpha V)"] == b["worst (L_f V + alpha V)"]


def test_verify_threads_option(tmp_path, runtime_model, capsys, monkeypatch, restore_threads):
    path = str(runtime_model.path)
    assert main(["verify", path, "--points", "500", "--threads", "0"]) == 2
    assert "--threads" in capsys.readouterr().err
    monkeypatch.setenv(parallel.ENV, "many")
    assert main(["verify", path, "--points", "500"]) == 2
    assert "SNMODE_THREADS" in capsys.readouterr().err
    monkeypatch.delenv(parallel.ENV)
    assert main(["verify", path, "--points", "500", "--threads", "2", "--json"]) in (0, 1)
    assert parallel.threads() == 2
    for command in (["sweep", path, "--starts", "5"], ["eval", path]):
        assert main([*command, "--threads", "0"]) == 2  # refused before any work
        assert "--threads: must be a positive integer" in capsys.readouterr().err
