"""Stability sweep, level (a): the field alone on its manifold
(snmode_drake.analysis.field_sweep)."""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
import pytest

from snmode_drake.analysis.field_sweep import (
    BOX_HALF_WIDTH,
    STATUS,
    TOL,
    field_sweep,
)
from snmode_drake.analysis.sweep_report import plot_basin
from snmode_drake.cli.sweep import run_sweep_field
from snmode_drake.model.snmode import SNMODE, SNMODEConfig
from snmode_drake.runtime import load_model
from snmode_drake.solvers import odeint

GOALS = {
    "S3": [0.5, 0.5, -0.5, 0.5],
    "R3xS3": [0.1, 0.0, 0.2, 0.5, 0.5, 0.5, 0.5],
    "SPD2": [[2.0, 0.3], [0.3, 1.0]],
}
# Untrained models decay at exactly alpha where the projection is active. A large eps keeps
# them free of the thin layers at the edge of V's ReHU zone, which a small eps makes stiff
# (steps ~ eps) and slow to sweep.
CONFIG = SNMODEConfig(alpha=1.0, eps=1.0, hidden=16, feature_hidden=16, icnn_hidden=16)
N = {"S3": 300, "R3xS3": 300, "SPD2": 150}


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("sweep")
    return {
        spec: SNMODE(spec, x_e, CONFIG, seed=0).save(d / f"{spec}.npz")
        for spec, x_e in GOALS.items()
    }


@pytest.fixture(scope="module")
def reports(files):
    return {spec: field_sweep(load_model(p), starts=N[spec], seed=1) for spec, p in files.items()}


def test_the_progress_bar_never_reads_done_before_the_last_start(files, capsys, monkeypatch):
    """tqdm's percentage rounds 4996 of 5000 up to 100 %: the bar shows the count instead, and
    it ends at all starts."""
    import tqdm

    import snmode_drake.analysis.field_sweep as fs

    formats = []

    class Recording(tqdm.tqdm):
        def __init__(self, *a, **kw):
            formats.append(kw.get("bar_format"))
            super().__init__(*a, **kw)

    monkeypatch.setattr(fs, "tqdm", Recording)
    field_sweep(load_model(files["S3"]), starts=20, seed=1, progress=True)
    assert len(formats) == 1 and formats[0] is not None
    late = tqdm.tqdm.format_meter(4996, 5000, 3.0, prefix="sweep", bar_format=formats[0])
    assert "4996/5000" in late and "100" not in late and "%" not in late
    assert "20/20" in capsys.readouterr().err


def args(model, **kw) -> argparse.Namespace:
    base = dict(
        model=str(model),
        level="field",
        starts=200,
        seed=0,
        duration=None,
        dt=None,
        tol=TOL,
        box=BOX_HALF_WIDTH,
        spd_radius=2.0,
        solver="exp",
        method="rk4",
        max_steps=None,
        plot=None,
        json=False,
    )
    base.update(kw)
    return argparse.Namespace(**base)


@pytest.mark.parametrize("spec", list(GOALS))
def test_every_start_converges_at_the_certified_rate(reports, spec):
    r = reports[spec]
    s = r.summary()
    assert r.passed and s["starts"] == N[spec] and s["converged"] == N[spec]
    assert s["convergence fraction"] == 1.0 and s["on cut locus"] == 0
    assert np.all(r.final_distance <= TOL)
    # stopped at V <= eps tol^2, which V >= eps d^2 turns into d <= tol
    assert np.all(r.status == "stopped") and np.all(r.V_final <= r.eps * TOL**2)
    assert s["rate"]["min"] >= r.alpha * (1 - 0.01)
    assert abs(s["rate"]["median"] - r.alpha) < 0.01 * r.alpha  # untrained: exactly alpha
    assert s["V increase"]["max"] < 0 and s["V increase"]["fraction of starts"] == 0
    # the Exp solver's own error (second order): a few 1e-3 on spheres, ~0.1 on SPD(2)
    assert s["bound excess"]["max"] < (0.2 if spec == "SPD2" else 0.02)
    tc = r.time_to_converge
    assert np.all(np.isfinite(tc)) and np.all(tc <= r.final_time + 1e-12)
    assert np.all(tc <= r.settings["duration"])
    assert 0 < s["time to converge"]["median"] <= s["time to converge"]["max"]


def test_duration_default_follows_the_guarantee(reports):
    r = reports["S3"]
    v_stop = r.eps * TOL**2
    assert r.settings["stop at V <="] == pytest.approx(v_stop)
    want = 1.1 * math.log(r.V0.max() / v_stop) / r.alpha
    assert r.settings["duration"] == pytest.approx(want)
    assert r.settings["duration rule"] == "guarantee"
    # the guarantee holds with the margin: every start is in before the duration
    assert r.final_time.max() < r.settings["duration"]


def test_region_is_the_documented_one(reports):
    r = reports["R3xS3"]
    p, q = r.starts[:, :3], r.starts[:, 3:]
    assert np.abs(p - r.x_e[:3]).max() <= BOX_HALF_WIDTH
    assert np.abs(np.linalg.norm(q, axis=-1) - 1).max() < 1e-12
    # all of S^3: some starts lie beyond pi/2 of the goal, towards the antipode
    assert (q @ r.x_e[3:]).min() < -0.8
    assert "box x_e +- 1" in r.settings["region"] and "uniform on S3" in r.settings["region"]


def test_region_of_a_power_names_its_factor_once():
    from snmode_drake.analysis.field_sweep import _region_text
    from snmode_drake.manifolds import get_manifold

    text = _region_text(get_manifold("(R3xS3)^9"), 1.0, 2.0)
    assert text == "each of 9 factors: R3: box x_e +- 1, uniform on S3"
    # not a power: every component, in order
    mixed = _region_text(get_manifold("R3xS3xR3"), 0.5, 2.0)
    assert mixed == "R3: box x_e +- 0.5, uniform on S3, R3: box x_e +- 0.5"


def test_report_is_json_ready_and_reproducible(files, reports):
    r = reports["SPD2"]
    d = json.loads(json.dumps(r.to_dict(per_start=True), allow_nan=False))
    assert d["passed"] and d["level"] == "field" and d["manifold"] == "SPD2"
    assert d["summary"]["ended"] == {k: (150 if k == "stopped" else 0) for k in STATUS}
    assert len(d["per_start"]["rate"]) == 150 and len(d["worst"]["slowest"]) == 5
    assert d["worst"]["not converged"] == []
    again = field_sweep(load_model(files["SPD2"]), starts=150, seed=1)
    np.testing.assert_array_equal(again.starts, r.starts)
    np.testing.assert_array_equal(again.time_to_converge, r.time_to_converge)


def test_a_start_that_ends_non_finite_keeps_the_report_json_ready(reports):
    """A start whose solution left the field's domain ends with an infinite final distance;
    the summary says None there (``snmode sweep --json`` once died on that inf)."""
    import dataclasses

    r = reports["SPD2"]
    final = r.final_distance.copy()
    final[3] = np.inf
    status = r.status.astype(object)
    status[3] = "non-finite"
    conv = r.converged.copy()
    conv[3] = False
    bad = dataclasses.replace(r, final_distance=final, status=status, converged=conv)
    d = json.loads(json.dumps(bad.to_dict(per_start=True), allow_nan=False))
    assert d["summary"]["final distance max"] is None
    assert d["summary"]["ended"]["non-finite"] == 1 and not d["passed"]
    assert d["worst"]["not converged"][0]["final distance"] is None


def test_starts_on_the_cut_locus_are_counted_apart(files):
    model = load_model(files["S3"])
    x_e = model.x_e
    u = model.manifold.proj(-x_e, np.array([0.0, 1, 0, 0]))
    near = model.manifold.exp(-x_e, 1e-3 * u / np.linalg.norm(u))
    x0 = np.stack([-x_e, -x_e + 1e-12 * np.array([1.0, 0, 0, 0]), near, x_e])
    x0 /= np.linalg.norm(x0, axis=-1, keepdims=True)
    r = field_sweep(model, starts=x0)
    np.testing.assert_array_equal(r.on_cut, [True, True, False, False])
    s = r.summary()
    assert s["on cut locus"] == 2 and s["converged"] == 2 and s["convergence fraction"] == 1.0
    assert r.passed and list(r.status[:2]) == ["cut locus"] * 2
    assert np.all(r.final_distance[:2] == pytest.approx(math.pi))
    # 1e-3 rad from the antipode (pi - 1e-3 from x_e) is no obstacle: it converges
    assert r.converged[2] and r.initial_distance[2] == pytest.approx(math.pi - 1e-3)
    assert r.time_to_converge[3] == 0.0  # x_e itself


def test_time_to_converge_matches_a_plain_solution(files):
    model = load_model(files["R3xS3"])
    m = model.manifold
    x0 = m.random_point(6, rng=3) * np.array([0.5] * 3 + [1] * 4)
    dt = 0.05
    r = field_sweep(model, starts=x0, dt=dt, duration=25.0)
    t = np.arange(0, 25.0 + dt / 2, dt)
    X = odeint(model.f, x0, t, m, solver="exp", method="rk4")
    d = m.dist(np.broadcast_to(model.x_e, X.shape), X)
    for i in range(len(x0)):
        k = int(r.steps[i])  # the sweep stops at V <= eps tol^2
        out = np.flatnonzero(d[: k + 1, i] > TOL)
        assert r.time_to_converge[i] == pytest.approx(t[out[-1] + 1], abs=1e-9)
        assert r.final_distance[i] == pytest.approx(d[k, i], rel=1e-9)


def test_four_field_evaluations_per_rk4_step(files, monkeypatch):
    """The first stage of a step reuses f from the step's own V evaluation: three more
    evaluations for the other RK4 stages, one at the new point."""
    model = load_model(files["S3"])
    calls = []
    batched = model._batched

    def count(x, threads, value_only):
        calls.append(value_only)
        return batched(x, threads, value_only)

    monkeypatch.setattr(model, "_batched", count)
    r = field_sweep(model, starts=20, dt=0.1)
    # V(x0) alone for the duration, the pool's first evaluation, then 4 per step of the pool
    assert calls.count(True) == 1
    assert calls.count(False) == 1 + 4 * r.steps.max()


def test_plot_basin_writes_a_picture(reports, tmp_path):
    for spec, r in reports.items():
        out = plot_basin(r, tmp_path / f"{spec}.png")
        assert out.stat().st_size > 20_000
        with open(out, "rb") as fh:
            assert fh.read(8) == b"\x89PNG\r\n\x1a\n"


def test_cli_table_json_plot_and_exit_status(files, tmp_path, capsys):
    assert run_sweep_field(args(files["R3xS3"])) == 0
    out = capsys.readouterr().out
    assert "sweep: PASS" in out and "200 / 200 (100.00%)" in out and "empirical rate" in out
    png = tmp_path / "basin.png"
    assert run_sweep_field(args(files["S3"], json=True, plot=str(png), starts=50)) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["passed"] and d["summary"]["starts"] == 50 and d["plot"] == str(png)
    assert png.is_file()
    # a parser shared with other levels may leave options out or None: field_sweep's defaults
    ns = argparse.Namespace(model=str(files["S3"]), starts=30, seed=None, json=True)
    assert run_sweep_field(ns) == 0
    assert json.loads(capsys.readouterr().out)["settings"]["seed"] == 0
    # too short to converge: exit status 1, the farthest start named
    assert run_sweep_field(args(files["S3"], duration=0.5, starts=50)) == 1
    out = capsys.readouterr().out
    assert "sweep: FAIL" in out and "farthest not converged" in out and "duration 50" in out


@pytest.mark.parametrize("option", ["--joint-starts", "--payload", "--scene"])
def test_robot_options_are_refused_at_the_field_level(files, capsys, option):
    from snmode_drake.cli import main

    value = {"--joint-starts": "3", "--payload": "1", "--scene": "shelving"}[option]
    assert main(["sweep", str(files["S3"]), "--starts", "5", option, value]) == 2
    assert f"{option}: options of --level robot" in capsys.readouterr().err


@pytest.mark.parametrize(
    "given, named",
    [
        (["--starts", "5"], "--starts"),
        (
            ["--max-steps", "3", "--tol", "0.1", "--starts", "5", "--starts", "6"],
            "--max-steps, --tol, --starts",
        ),
        (["--solver", "ts", "--plot", "x.png", "--dt", "0.1"], "--solver, --plot, --dt"),
        (["--box", "1", "--spd-radius", "1", "--method", "euler"], "--box, --spd-radius, --method"),
    ],
)
def test_field_options_are_refused_at_the_robot_level(files, tmp_path, capsys, given, named):
    """Only the options given are named (not the field level's defaults), before any drake
    import or rollout: nothing is written."""
    from snmode_drake.cli import main

    out = tmp_path / "robot"
    argv = ["sweep", str(files["R3xS3"]), "--level", "robot", "--out-dir", str(out), *given]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err == f"snmode sweep: {named}: options of --level field (this is a robot sweep)\n"
    assert not out.exists()


def test_the_robot_level_takes_the_shared_options_and_the_field_defaults(files, monkeypatch):
    import sys
    import types

    from snmode_drake.cli import main

    seen = []
    fake = types.ModuleType("snmode_drake.cli.sweep_robot")
    fake.run_sweep_robot = lambda args: seen.append(args) or 0
    monkeypatch.setitem(sys.modules, "snmode_drake.cli.sweep_robot", fake)
    argv = ["sweep", str(files["R3xS3"]), "--level", "robot", "--seed", "2", "--duration", "1"]
    assert main([*argv, "--json", "--threads", "1", "--joint-starts", "1"]) == 0
    assert len(seen) == 1 and seen[0].field_options == [] and seen[0].starts == 10_000


@pytest.mark.parametrize(
    "change",
    [
        {"model": "missing.npz"},
        {"starts": 0},
        {"max_steps": 0},
        {"seed": -1},
        {"duration": -1.0},
        {"duration": math.nan},
        {"dt": 0.0},
        {"tol": math.inf},
        {"box": -1.0},
        {"plot": "no/such/folder/basin.png"},
        {"solver": "leapfrog"},
    ],
)
def test_cli_bad_input_exit_2(files, tmp_path, capsys, change):
    change = dict(change)
    for key in ("model", "plot"):
        if key in change:
            change[key] = str(tmp_path / change[key])
    assert run_sweep_field(args(change.pop("model", files["S3"]), **change)) == 2
    assert "snmode sweep:" in capsys.readouterr().err


def test_a_corrupt_model_file_is_bad_input(tmp_path, capsys):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a model")
    assert run_sweep_field(args(bad)) == 2
    assert "snmode sweep:" in capsys.readouterr().err


def test_dc_removes_the_exp_solvers_error_on_spd(files, reports):
    r = field_sweep(load_model(files["SPD2"]), starts=reports["SPD2"].starts[:40], solver="dc")
    assert r.passed and r.summary()["bound excess"]["max"] < 0.01
    assert r.summary()["rate"]["min"] >= r.alpha * (1 - 1e-3)


def test_step_budget_ends_a_start_as_not_converged(files):
    r = field_sweep(load_model(files["S3"]), starts=10, max_steps=5)
    assert not r.passed and np.all(r.status == "step budget")
    assert np.all(r.steps + r.rejected == 5) and r.summary()["ended"]["step budget"] == 10
    # the summary says how far in time they got: short of the horizon
    ft = r.summary()["final time"]
    assert 0 < ft["min"] <= ft["median"] <= ft["max"] < r.settings["duration"]
    assert ft["max"] == pytest.approx(float(np.max(r.final_time)))


@pytest.mark.slow
def test_the_default_ten_thousand_starts(files):
    r = field_sweep(load_model(files["R3xS3"]))
    assert len(r.starts) == 10_000 and r.passed
    assert r.summary()["rate"]["min"] >= r.alpha * (1 - 0.01)


def test_traces_are_thinned_and_keep_their_ends(files, monkeypatch):
    import snmode_drake.analysis.field_sweep as sweep

    monkeypatch.setattr(sweep, "TRACE_POINTS", 10)
    r = field_sweep(load_model(files["S3"]), starts=5)
    assert len(r.traces) == 5
    for i, t, V in r.traces:
        assert 2 <= len(t) <= 11 and t[0] == 0 and np.all(np.diff(t) > 0)
        assert t[-1] == r.final_time[i] and V[0] == pytest.approx(r.V0[i], rel=1e-12)


def test_a_step_that_raises_v_is_rejected_on_a_stiff_trained_model():
    """The embedded shelving model (eps = 1e-3: stiff layers) swept with the default step
    control: a step that raises V is an error of the step (the exact flow of f does not) and
    is rejected and halved, so V rises only on steps forced at the smallest step. Measured on
    10,000 starts (``snmode sweep MODEL --starts 10000``) before this rule (commit 4b4783f):
    8.3 % of the starts with a rise, the worst 0.9, the bound exceeded by e^5.5; after: rises
    of at most 2e-8, the bound by e^0.22."""
    from pathlib import Path

    path = Path(__file__).parents[1] / "snmode_drake" / "models" / "shelving.npz"
    r = field_sweep(load_model(path), starts=200, seed=0)
    assert r.rejected_rise.sum() > 0
    assert not np.any(r.increased & (r.forced == 0))
    assert r.summary()["V increase"]["max"] < 1e-6
    assert r.bound_excess.max() < 0.05
    assert r.summary()["steps"]["rejected for a rise of V"] == r.rejected_rise.sum()


def test_a_step_that_leaves_the_spd_domain_is_rejected_not_raised(files, monkeypatch):
    """A trial step so long that an SPD stage rounds to an indefinite matrix (no Cholesky
    factor) is rejected and shortened like a step over its error target; before, the
    whole sweep ended in numpy's LinAlgError."""
    import snmode_drake.analysis.field_sweep as sweep

    monkeypatch.setattr(sweep, "MIN_STEPS", 1)  # first trial steps over the whole horizon
    monkeypatch.setattr(sweep, "STEP_LENGTH", 1e12)
    r = field_sweep(load_model(files["SPD2"]), starts=40, seed=1)
    assert r.passed and r.rejected.sum() > 0


def test_points_outside_the_field_get_nan_not_an_error(files):
    from snmode_drake.analysis.field_sweep import _evaluate_or_nan, _in_domain

    model = load_model(files["SPD2"])
    x = np.array([[[2.0, 0.3], [0.3, 1.0]], [[1.0, 2.0], [2.0, 1.0]], [[1.5, 0.0], [0.0, 1.0]]])
    assert _in_domain(model.manifold, x).tolist() == [True, False, True]
    with pytest.raises(np.linalg.LinAlgError):
        model.evaluate(x)
    ev = _evaluate_or_nan(model, x)
    assert np.isnan(ev["V"][1]) and np.all(np.isnan(ev["f"][1]))
    good = model.evaluate(x[[0, 2]])
    np.testing.assert_allclose(ev["V"][[0, 2]], good["V"], rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(ev["f"][[0, 2]], good["f"], rtol=1e-12, atol=1e-14)
