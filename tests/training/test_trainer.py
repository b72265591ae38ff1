"""Each stage reduces its loss on a small dataset within seconds; determinism; interruption."""

import dataclasses
import math

import numpy as np
import pytest
import torch
from training_data import rising_dataset, small_dataset, tiny_config

from training.trainer import Trainer


def _stage_losses(tr: Trainer, name: str) -> list[float]:
    losses = []
    tr.on_step = lambda row: losses.append(row["loss"]) if row["stage"] == name else None
    return losses


@pytest.mark.parametrize("spec", ["S3", "SPD2", "R3xS3"])
@pytest.mark.parametrize("stage", ["tangent", "shoot_g", "lyapunov", "shoot_f", "reproduce"])
def test_each_stage_reduces_its_loss(spec, stage):
    """Each stage alone, from the random initialisation, with a fixed shot length so that its
    losses are comparable from step to step."""
    ds = small_dataset(spec)
    cfg = tiny_config(spec, steps=40)
    stages = {}
    for name in ("tangent", "shoot_g", "lyapunov", "shoot_f", "reproduce"):
        st = cfg.stage(name)
        stages[name] = dataclasses.replace(
            st, steps=40 if name == stage else 0, shot_min=4, shot_max=4
        )
    tr = Trainer(ds, cfg.replace(**stages), seed=0, progress=False)
    rows = []
    tr.on_step = rows.append
    result = tr.run()
    losses = [r["loss"] for r in rows if r["stage"] == stage]
    assert len(losses) == 40
    first, last = np.mean(losses[:5]), np.mean(losses[-5:])
    assert last < 0.8 * first or last == 0.0, (first, last)
    assert np.isfinite(result.rmse)
    assert set(result.stage_times) == {stage}


def test_three_stage_beats_the_untrained_field(s3_data):
    cfg = tiny_config(steps=60)
    untrained = Trainer(s3_data, cfg, seed=0, progress=False).evaluate("f")[0]
    result = Trainer(s3_data, cfg, seed=0, progress=False).run()
    assert result.rmse < 0.7 * untrained


def test_direct_training_runs_stage_3_only(s3_data):
    cfg = tiny_config(steps=20).replace(direct=True)
    rows = []
    result = Trainer(s3_data, cfg, seed=0, progress=False, on_step=rows.append).run()
    assert {r["stage"] for r in rows} == {"shoot_f"} and len(rows) == 20
    assert result.stage_rmse == {"shoot_f": result.rmse}


@pytest.mark.parametrize("spec", ["S3", "SPD2"])
def test_fine_tuning_minimises_the_rmse_that_evaluate_reports(spec):
    """The default fine-tuning loss (stage 4's) is the square of `evaluate`'s RMSE, so each
    step's loss is the squared RMSE of the model it starts from (evaluated independently after
    the step before), and the RMSE falls; the best of them is the result."""
    ds = small_dataset(spec)
    cfg = tiny_config(spec, steps=30)
    three = cfg.replace(reproduce=dataclasses.replace(cfg.reproduce, steps=0))
    start = Trainer(ds, three, seed=0, progress=False).run().model  # stages 1-3
    reproduce = dataclasses.replace(cfg.reproduce, steps=20, lr=1e-3)
    tr = Trainer(
        ds, cfg.replace(reproduce=reproduce), seed=0, progress=False, model=start, fine_tune=True
    )
    rows, after = [], []
    tr.on_step = lambda row: rows.append(row) or after.append(tr.evaluate("f")[0])
    result = tr.run()
    before = [result.start_rmse, *after[:-1]]  # the model each step starts from
    assert len(rows) == 20
    for k, row in enumerate(rows):
        assert row["loss"] == pytest.approx(before[k] ** 2, rel=1e-9), k
        assert row["rmse"] == pytest.approx(before[k], rel=1e-9) and "shot" not in row
    assert result.rmse < 0.9 * result.start_rmse, (result.start_rmse, result.rmse)
    assert result.rmse == pytest.approx(min([*before, after[-1]]), rel=1e-9)


def test_a_partial_batch_in_stage_4_keeps_the_best_evaluation(s3_data):
    """With fewer demos per step than there are, a step's loss is not the RMSE: every
    ``eval_every`` steps an evaluation scores the model, and the best of them is kept."""
    cfg = tiny_config(steps=10)
    reproduce = dataclasses.replace(cfg.reproduce, steps=12, eval_every=4, batch=1)
    rows = []
    result = Trainer(
        s3_data, cfg.replace(reproduce=reproduce), seed=0, progress=False, on_step=rows.append
    ).run()
    four = [r for r in rows if r["stage"] == "reproduce"]
    assert [r["step"] for r in four if "rmse" in r] == [3, 7, 11]
    assert result.rmse <= min(r["rmse"] for r in rows if "rmse" in r) * (1 + 1e-9)


@pytest.mark.parametrize("spec", ["S3", "SPD2"])
def test_stage_4_starts_from_stage_3s_best_and_keeps_the_best_step(spec):
    """With every demo in the batch, each step's loss is the squared RMSE of the model before
    it: the result is the best of stage 3's evaluations and of all stage 4's steps, and the
    model returned scores the RMSE it reports."""
    ds = small_dataset(spec)
    cfg = tiny_config(spec, steps=20)
    tr = Trainer(ds, cfg, seed=0, progress=False)
    rows = []
    tr.on_step = rows.append
    result = tr.run()
    three = [r["rmse"] for r in rows if r["stage"] == "shoot_f" and "rmse" in r]
    four = [r for r in rows if r["stage"] == "reproduce"]
    assert len(four) == 20 and all(r["rmse"] == pytest.approx(r["loss"] ** 0.5) for r in four)
    # stage 4's first step is measured on stage 3's best model (stage 2's f a candidate)
    start = min([*three, result.stage_rmse["lyapunov"]])
    assert four[0]["rmse"] == pytest.approx(start, rel=1e-9)
    assert result.stage_rmse["shoot_f"] == pytest.approx(start, rel=1e-12)
    assert result.rmse <= min(r["rmse"] for r in four) * (1 + 1e-9)
    assert result.rmse < result.stage_rmse["shoot_f"]
    again = Trainer(ds, cfg, seed=0, progress=False, model=result.model)
    assert again.evaluate("f")[0] == pytest.approx(result.rmse, rel=1e-9)


def _stage_4_from_stage_3(data, cfg, rows, **reproduce):
    """Stage 4 alone (``reproduce`` changes to the config's) from the model of stages 1-3,
    its rows appended to ``rows``: the result."""
    three = cfg.replace(reproduce=cfg.reproduce.__class__(steps=0))
    start = Trainer(data, three, seed=0, progress=False).run().model
    four = cfg.replace(reproduce=dataclasses.replace(cfg.reproduce, **reproduce))
    return Trainer(
        data, four, seed=0, progress=False, model=start, fine_tune=True, on_step=rows.append
    ).run()


def test_stage_4_rolls_back_to_its_best_when_a_leap_does_not_come_back(s3_data):
    """A rate far too high throws stage 4 off; once its best is `ROLLBACK_PATIENCE` of the
    steps old and the model is `ROLLBACK` times worse, the best model comes back (the next step
    starts from it) with the rate scaled by `ROLLBACK_LR`, warmed up again from there."""
    from training import trainer

    cfg = tiny_config(steps=20)
    rows = []
    result = _stage_4_from_stage_3(s3_data, cfg, rows, steps=60, lr=0.3)
    backs = [k for k, r in enumerate(rows) if "rollback" in r]
    assert backs and result.rollbacks == len(backs)
    assert [rows[k]["rollback"] for k in backs] == [
        trainer.ROLLBACK_LR ** (i + 1) for i in range(len(backs))
    ]
    patience = math.ceil(trainer.ROLLBACK_PATIENCE * 60)
    best, since = result.start_rmse, 0  # the best so far and the step of the last new best
    for k, row in enumerate(rows):
        if row["rmse"] < best:
            best, since = row["rmse"], k
        if k in backs:
            assert row["rmse"] > trainer.ROLLBACK * best and k - since >= patience
            since = k
            if k + 1 < len(rows):  # the next step starts from the best model
                assert rows[k + 1]["rmse"] == pytest.approx(best, rel=1e-9)
    assert result.rmse == pytest.approx(best, rel=1e-9)


def test_stage_4_by_lbfgs_takes_the_best_of_its_evaluations(s3_data):
    """``optimizer: lbfgs``: every loss evaluation (the line search's too) is the squared RMSE
    of a model, ``steps`` of them at most; the RMSE falls and the best is the result."""
    cfg = tiny_config(steps=20)
    rows = []
    result = _stage_4_from_stage_3(s3_data, cfg, rows, steps=30, optimizer="lbfgs")
    assert 0 < len(rows) <= 30
    assert all(r["rmse"] == pytest.approx(r["loss"] ** 0.5) for r in rows)
    assert result.rmse == pytest.approx(min(r["rmse"] for r in rows), rel=1e-9)
    assert result.rmse < 0.9 * result.start_rmse
    again = Trainer(s3_data, cfg, seed=0, progress=False, model=result.model)
    assert again.evaluate("f")[0] == pytest.approx(result.rmse, rel=1e-9)


def test_the_learning_rate_warms_up_then_follows_the_cosine():
    from training.trainer import lr_factor

    assert [lr_factor(k, 100, 0.1) for k in (0, 50, 100)] == pytest.approx([1.0, 0.55, 0.1])
    warm = [lr_factor(k, 100, 0.1, warmup=10) for k in range(100)]
    assert warm[:3] == pytest.approx(
        [0.1 * lr_factor(0, 100, 0.1), 0.2 * lr_factor(1, 100, 0.1), 0.3 * lr_factor(2, 100, 0.1)]
    )
    assert warm[9:] == [lr_factor(k, 100, 0.1) for k in range(9, 100)]  # then the cosine alone


def test_only_stage_4_and_fine_tuning_warm_their_learning_rate_up(s3_data, monkeypatch):
    from training import trainer

    seen = []
    real = trainer.lr_factor
    monkeypatch.setattr(
        trainer,
        "lr_factor",
        lambda k, n, f, warmup=0, since=0: seen.append(warmup) or real(k, n, f, warmup, since),
    )
    cfg = tiny_config(steps=20)
    warm = math.ceil(trainer.FINE_TUNE_WARMUP * 20)
    start = Trainer(s3_data, cfg, seed=0, progress=False).run().model
    assert set(seen) == {0, warm}  # stages 1-3: the cosine alone; stage 4 warms up
    seen.clear()
    Trainer(s3_data, cfg.replace(reproduce=cfg.reproduce.__class__(steps=0)), progress=False).run()
    assert set(seen) == {0}
    seen.clear()
    Trainer(s3_data, cfg, seed=0, progress=False, model=start, fine_tune=True).run()
    assert set(seen) == {math.ceil(trainer.FINE_TUNE_WARMUP * 20)}


def test_fine_tuning_by_multiple_shooting_is_stage_3_from_the_model(s3_data):
    cfg = tiny_config(steps=30)
    start = Trainer(s3_data, cfg, seed=0, progress=False).run().model
    rows = []
    tr = Trainer(
        s3_data,
        cfg,
        seed=0,
        progress=False,
        model=start,
        fine_tune=True,
        fine_tune_loss="shooting",
        on_step=rows.append,
    )
    result = tr.run()
    assert [r["shot"] for r in rows][:: len(rows) - 1] == [
        cfg.shoot_f.shot_min,
        cfg.shoot_f.shot_max,
    ]
    assert result.rmse <= result.start_rmse
    with pytest.raises(ValueError, match="fine_tune_loss: one of rmse, shooting, got 'mse'"):
        Trainer(s3_data, cfg, model=start, fine_tune=True, fine_tune_loss="mse")


def test_a_stage_3_that_makes_f_worse_returns_stage_2s_model(s3_data):
    """Stage 3 keeps the best of its evaluations and of the f it starts from, so a stage
    that only makes things worse (here a learning rate far too high) costs nothing."""
    cfg = tiny_config(steps=30)
    cfg = cfg.replace(
        shoot_f=dataclasses.replace(cfg.shoot_f, lr=3.0),
        reproduce=dataclasses.replace(cfg.reproduce, steps=0),
    )
    result = Trainer(s3_data, cfg, seed=0, progress=False).run()
    assert result.stage_rmse["shoot_f"] == result.stage_rmse["lyapunov"] == result.rmse
    assert math.isfinite(result.rmse)


def test_a_stage_1b_that_makes_g_worse_returns_stage_1as_g(s3_data):
    """Stage 1b (shooting g) never ends with a worse g than stage 1a's (here a learning rate
    far too high): the 1a model comes back."""
    cfg = tiny_config(steps=30)
    cfg = cfg.replace(
        shoot_g=dataclasses.replace(cfg.shoot_g, lr=0.3, steps=5),
        lyapunov=dataclasses.replace(cfg.lyapunov, steps=0),
        shoot_f=dataclasses.replace(cfg.shoot_f, steps=0),
        reproduce=dataclasses.replace(cfg.reproduce, steps=0),
    )
    tr = Trainer(s3_data, cfg, seed=0, progress=False)
    seen = {}
    run_stage = tr._run_stage

    def run_and_evaluate(name, stage, deadline):
        run_stage(name, stage, deadline)
        seen[name] = tr.evaluate("g")[0]

    tr._run_stage = run_and_evaluate
    result = tr.run()
    assert seen["shoot_g"] > 2 * seen["tangent"]  # the stage itself made g worse
    # (two evaluations of one model may differ in the last bit: torch's threaded sums)
    assert result.stage_rmse["shoot_g"] == pytest.approx(seen["tangent"], rel=1e-12)
    assert result.stage_rmse["tangent"] == pytest.approx(seen["tangent"], rel=1e-12)
    assert tr.evaluate("g")[0] == pytest.approx(seen["tangent"], rel=1e-12)


def test_each_stage_ends_with_the_rmse_of_the_field_it_trains(s3_data, monkeypatch):
    """g after stages 1a and 1b, the stable f after stage 2, the best model after stages 3
    and 4."""
    cfg = tiny_config(steps=30)
    tr = Trainer(s3_data, cfg, seed=0, progress=False)
    seen = []
    run_stage = tr._run_stage

    def run_and_evaluate(name, stage, deadline):  # each field's RMSE as the stage ends
        run_stage(name, stage, deadline)
        seen.append((name, tr.evaluate("g")[0], tr.evaluate("f")[0]))

    monkeypatch.setattr(tr, "_run_stage", run_and_evaluate)
    result = tr.run()
    assert list(result.stage_rmse) == ["tangent", "shoot_g", "lyapunov", "shoot_f", "reproduce"]
    (_, g1a, _), (_, g1b, _), (_, g2, f2), _, _ = seen
    assert result.stage_rmse["tangent"] == g1a and result.stage_rmse["shoot_g"] == g1b
    assert result.stage_rmse["lyapunov"] == f2 and g2 == g1b  # stage 2 leaves g as it is
    assert f2 != g2  # the projection is active here, so the test tells f from g
    assert result.stage_rmse["reproduce"] == result.rmse <= result.stage_rmse["shoot_f"]
    assert all(math.isfinite(v) for v in result.stage_rmse.values())


def test_deterministic_given_the_seed(s3_data):
    cfg = tiny_config(steps=10)
    a = Trainer(s3_data, cfg, seed=5, progress=False).run().model.state_dict()
    b = Trainer(s3_data, cfg, seed=5, progress=False).run().model.state_dict()
    c = Trainer(s3_data, cfg, seed=6, progress=False).run().model.state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not all(torch.equal(a[k], c[k]) for k in a)


def test_interruption_keeps_a_usable_model(s3_data):
    cfg = tiny_config(steps=30)

    def stop(row):
        if row["stage"] == "shoot_f" and row["step"] == 12:
            raise KeyboardInterrupt

    result = Trainer(s3_data, cfg, seed=0, progress=False, on_step=stop).run()
    assert result.interrupted
    assert np.isfinite(result.rmse)
    # the best evaluation (step 9) was restored
    assert result.rmse <= min(r["rmse"] for r in result.history if "rmse" in r) + 1e-12


def test_time_budget_is_respected(s3_data):
    cfg = tiny_config(steps=100000)
    result = Trainer(s3_data, cfg, seed=0, progress=False, max_time=2.0).run()
    assert result.elapsed < 6.0
    assert set(result.stage_times) == {"tangent", "shoot_g", "lyapunov", "shoot_f", "reproduce"}
    # each stage stopped by its share of the budget says after how many of its steps
    assert set(result.time_cut) == set(result.stage_times)
    assert all(0 <= n < of == 100000 for n, of in result.time_cut.values())
    ran = sum(r["stage"] == "tangent" for r in result.history)
    assert result.time_cut["tangent"] == (ran, 100000)
    assert result.time_cut_text().startswith(f"stage tangent after {ran} of 100000 steps, ")


def test_non_uniform_grid_is_refused(s3_data):
    t = s3_data.times.copy()
    t[10:] += 0.05
    ds = s3_data.replace(times=t)
    with pytest.raises(ValueError, match="uniform time grid"):
        Trainer(ds, tiny_config(), progress=False)


def test_stage_2_terms_keep_v_alive_and_f_close_to_g():
    """With the projection and 'alive' terms, stage 2 leaves f close to g along the data; with
    the paper's loss alone the ReHU stays dead on most points (V = eps d^2, which rises along
    these demos) and the projection bends f (measured: alive on 4 % against 69 % of the points,
    mean |f - g| 0.064 against 0.003)."""
    ds = rising_dataset()
    base = tiny_config("S3", steps=60)
    base = base.replace(  # as measured: raw inputs, no stage 3 or 4
        standardize="none",
        pin_start=False,
        shoot_f=dataclasses.replace(base.shoot_f, steps=0),
        reproduce=dataclasses.replace(base.reproduce, steps=0),
    )
    out = {}
    for name, cfg in {
        # as the figures were measured: weight 1, the last V of stage 2
        "paper": base.replace(
            lyapunov_projection=0.0, lyapunov_alive=0.0, lyapunov_keep_best=False
        ),
        "ours": base.replace(lyapunov_projection=1.0, lyapunov_keep_best=False),
        "default": base,  # weight 30, the best V: f closer still to g
    }.items():
        tr = Trainer(ds, cfg, seed=0, progress=False)
        tr.run()
        x = tr.data.demos
        with torch.no_grad():
            gap = tr.model.convex_gap(x)
            d = tr.m.norm(x, tr.model.f(x) - tr.model.g(x))
        out[name] = (float((gap > 0).float().mean()), float(d.mean()))
    assert out["ours"][0] > 0.5 > 0.1 > out["paper"][0]
    assert out["ours"][1] < 0.2 * out["paper"][1]
    assert out["default"][1] <= out["ours"][1] and out["default"][0] > 0.1


@pytest.mark.parametrize("batch", [0, 1])
def test_stage_2_fits_v_on_the_demos_and_on_solutions_of_g(s3_data, batch, monkeypatch):
    """Stage 2 (DESIGN.md section 6) draws its trajectories from the demos and the solutions
    of g from their starts: with batch 0 every step sees all of them, with batch b a random
    2 b of them, solutions of g included."""
    cfg = tiny_config(steps=12)
    stages = {n: dataclasses.replace(cfg.stage(n), steps=0) for n in ("shoot_f", "reproduce")}
    lyap = dataclasses.replace(cfg.stage("lyapunov"), batch=batch)
    cfg = cfg.replace(**stages, lyapunov=lyap, lyapunov_rollouts=1)
    tr = Trainer(s3_data, cfg, seed=0, progress=False)
    n = tr.data.n_demos
    seen = []
    loss = tr.lyapunov_loss
    monkeypatch.setattr(tr, "lyapunov_loss", lambda traj: seen.append(traj.clone()) or loss(traj))
    tr.run()
    trajs = tr._lyapunov_trajectories()
    assert len(trajs) == 2 * n and len(seen) == 12
    demos = tr.data.demos

    def is_demo(t):
        return any(torch.equal(t, d) for d in demos)

    if batch == 0:
        assert all(len(s) == 2 * n for s in seen)
    else:
        assert all(len(s) == 2 for s in seen)
    assert any(not is_demo(t) for s in seen for t in s)  # solutions of g are used


@pytest.mark.parametrize("error", [np.linalg.LinAlgError, torch.linalg.LinAlgError])
def test_a_failed_factorisation_counts_as_a_non_finite_step(s3_data, error, monkeypatch):
    """A solution that leaves SPD in floating point fails its Cholesky factorisation (numpy
    in the fused path, torch elsewhere): the step is skipped like a non-finite loss, and
    training goes on."""
    cfg = tiny_config(steps=6)
    tr = Trainer(s3_data, cfg, seed=0, progress=False)
    calls = []
    loss = tr.tangent_loss

    def flaky(idx):
        calls.append(1)
        if len(calls) in (2, 3):
            raise error("Matrix is not positive definite")
        return loss(idx)

    monkeypatch.setattr(tr, "tangent_loss", flaky)
    result = tr.run()
    assert result.nonfinite_steps == 2 and np.isfinite(result.rmse)


@pytest.mark.parametrize("where", ["solve", "dist"])
@pytest.mark.parametrize("fail", ["first", "all"])
def test_an_evaluation_whose_solution_leaves_spd_scores_nan(s3_data, fail, where, monkeypatch):
    """The evaluation's solutions fail a factorisation (numpy's in the fused field, torch's
    in the distance to the demos) when they leave SPD: that evaluation has no finite RMSE,
    and training goes on instead of ending with the traceback (a tuning study ended so)."""
    cfg = tiny_config(steps=4)
    cfg = cfg.replace(
        shoot_f=dataclasses.replace(cfg.shoot_f, eval_every=1),
        reproduce=dataclasses.replace(cfg.reproduce, steps=0),
    )
    tr = Trainer(s3_data, cfg, seed=0, progress=False)
    owner = tr if where == "solve" else tr.m
    name = "_solve" if where == "solve" else "dist"
    error = np.linalg.LinAlgError if where == "solve" else torch.linalg.LinAlgError
    original, run_stage, failed, stage = getattr(owner, name), tr._run_stage, [], []

    def leaves_spd(*args):
        evaluation = stage[-1] == "shoot_f" and not torch.is_grad_enabled()
        if evaluation and (fail == "all" or not failed):
            failed.append(1)
            raise error("the input is not positive-definite")
        return original(*args)

    def tracked(name, *args):
        stage.append(name)
        return run_stage(name, *args)

    monkeypatch.setattr(owner, name, leaves_spd)
    monkeypatch.setattr(tr, "_run_stage", tracked)
    result = tr.run()
    assert failed and result.diverged is None and not result.interrupted
    evals = [row["rmse"] for row in result.history if "rmse" in row]
    assert len(evals) == cfg.shoot_f.steps and math.isnan(evals[0])
    if fail == "first":  # the later evaluations score, and the best of them is kept
        assert all(math.isfinite(v) for v in evals[1:])
        assert result.rmse == pytest.approx(min(evals[1:]), rel=1e-9)
    else:
        assert math.isnan(result.rmse) and np.isnan(result.rmse_per_demo).all()


@pytest.mark.parametrize("pin", [False, True])
def test_pin_start_solves_the_first_fragment_from_the_demo_start(s3_data, pin):
    cfg = tiny_config("S3").replace(pin_start=pin)
    tr = Trainer(s3_data, cfg, seed=0, progress=False)
    tr._stage = "shoot_g"
    d = tr.data
    delta = torch.tensor(
        tr.m.random_tangent(d.demos.numpy(), rng=np.random.default_rng(0), scale=0.05),
        requires_grad=True,
    )
    idx = torch.arange(d.n_demos)
    n = 5
    tr.shooting_loss("g", idx, n, 0, delta).backward()
    first, second = delta.grad[:, 0], delta.grad[:, n]
    assert float(second.abs().min()) > 0  # later fragments keep their learned starts
    assert (float(first.abs().max()) == 0) == pin
    # a fragment at another phase has no sample 0 to pin
    delta.grad = None
    tr.shooting_loss("g", idx, n, 2, delta).backward()
    assert float(delta.grad[:, 2].abs().max()) > 0


def test_fine_tuning_with_no_steps_is_refused(s3_data):
    cfg = tiny_config(steps=5)
    start = Trainer(s3_data, cfg, seed=0, progress=False).run().model
    none = cfg.replace(reproduce=dataclasses.replace(cfg.reproduce, steps=0))
    with pytest.raises(ValueError, match=r"reproduce\.steps is 0"):
        Trainer(s3_data, none, model=start, fine_tune=True)
    no_shooting = cfg.replace(shoot_f=dataclasses.replace(cfg.shoot_f, steps=0))
    with pytest.raises(ValueError, match=r"shoot_f\.steps is 0"):
        Trainer(s3_data, no_shooting, model=start, fine_tune=True, fine_tune_loss="shooting")
