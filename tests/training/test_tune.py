"""`snmode tune`: the search space, a real three-trial search on a tiny budget that resumes and
whose best YAML trains again to the same RMSE, pruning and Ctrl-C with a stand-in trainer, and
bad input that fails before any trial."""

import json
import math
import os
import shlex
import shutil
import signal
import tempfile
import time
from pathlib import Path

import numpy as np
import optuna
import pytest
import torch
from training_data import small_dataset, tiny_config

from snmode_drake.cli import main
from training import search_space, tune
from training.config import StageConfig, default_config, dump_config, load_config
from training.trainer import Trainer, TrainResult


@pytest.fixture
def tmp(tmp_path):
    """A folder in RAM where there is one, else ``tmp_path``: SQLite syncs each commit to disk
    and an Optuna trial makes dozens of commits (seconds per test on a slow shared disk)."""
    shm = Path("/dev/shm")
    if not (shm.is_dir() and os.access(shm, os.W_OK)):
        yield tmp_path
        return
    folder = Path(tempfile.mkdtemp(dir=shm, prefix="snmode-test-tune-"))
    yield folder
    shutil.rmtree(folder, ignore_errors=True)


@pytest.fixture
def files(tmp):
    data = small_dataset("S3").save_npz(tmp / "demos.npz")
    cfg = tmp / "tiny.yaml"
    dump_config(tiny_config("S3", steps=5), cfg)
    return data, cfg


def _study(url: str, name: str) -> optuna.Study:
    return optuna.load_study(study_name=name, storage=url)


# --- search space -----------------------------------------------------------------------


def _sampled(base, n=40, seed=0, max_shot=None):
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=seed))
    for _ in range(n):
        trial = study.ask()
        yield trial, search_space.suggest(trial, base, max_shot=max_shot)


def test_search_space_stays_valid_and_around_the_base():
    base = default_config("S3").replace(lyapunov=StageConfig(steps=0))
    for trial, cfg in _sampled(base, max_shot=60):
        assert cfg.lyapunov.steps == 0  # a skipped stage stays skipped, and is not searched
        assert not any(p.startswith("lyapunov") for p in trial.params)
        assert cfg.lyapunov_projection == base.lyapunov_projection
        for name in ("tangent", "shoot_g", "shoot_f"):
            st, b = cfg.stage(name), base.stage(name)
            assert 1 / 10 <= st.lr / b.lr <= 10
            assert b.steps / 2 <= st.steps <= 2 * b.steps
        for name in ("shoot_g", "shoot_f"):
            st = cfg.stage(name)
            assert 1 <= st.shot_min <= st.shot_max <= 60
            assert 0.1 <= st.lambda_ms <= 10
        assert cfg.shoot_f.shot_max <= 60 < 2 * base.shoot_f.shot_max  # capped at the data
        # shot_min <= shot_max everywhere in the space, not only where we sampled
        d = trial.distributions
        for name in ("shoot_g", "shoot_f"):
            assert d[f"{name}.shot_min"].high <= d[f"{name}.shot_max"].low
        # the parameters alone rebuild the config (how a best trial is replayed)
        assert search_space.suggest(optuna.trial.FixedTrial(trial.params), base, max_shot=60) == cfg
        # untouched: architecture, solver, stride, tangent shots
        assert (cfg.model, cfg.solver, cfg.stride) == (base.model, base.solver, base.stride)
        assert cfg.tangent.shot_max == base.tangent.shot_max == 1


def test_the_weight_of_stage_2s_projection_term_is_searched_when_stage_2_runs():
    base = default_config("SPD2").replace(lyapunov_projection=2.0)
    weights = [cfg.lyapunov_projection for _, cfg in _sampled(base, n=30)]
    assert all(0.2 <= w <= 20 for w in weights) and len(set(weights)) == 30
    assert search_space.base_params(base)["lyapunov_projection"] == 2.0  # trial 0: the base's own
    off = base.replace(lyapunov_projection=0.0)  # a term switched off stays off
    for trial, cfg in _sampled(off, n=5):
        assert "lyapunov_projection" not in trial.params and cfg.lyapunov_projection == 0.0


def test_search_space_of_direct_training():
    base = tiny_config("S3").replace(direct=True, direct_steps=40)
    for trial, cfg in _sampled(base, n=10):
        assert set(trial.params) == {
            "direct_steps",
            "shoot_f.lr",
            "shoot_f.shot_min",
            "shoot_f.shot_max",
            "shoot_f.lambda_ms",
        }
        assert 20 <= cfg.direct_steps <= 80 and cfg.shoot_f.steps == base.shoot_f.steps
        assert cfg.shoot_g == base.shoot_g
    assert search_space.max_shot_length(42, 5) == 9 and search_space.max_shot_length(42, 1) == 41


# --- a real search ----------------------------------------------------------------------


def test_tune_writes_best_config_resumes_and_trains_again(files, tmp, capsys):
    data, cfg = files
    best = tmp / "best.yaml"
    args = ["tune", "--dataset", str(data), "--config", str(cfg), "--out", str(best)]
    assert main([*args, "--trials", "3"]) == 0
    out, err = capsys.readouterr()
    assert "a new study)" in err  # its queued base trial has not run
    assert [line.split(":")[0] for line in err.splitlines() if line.startswith("trial ")] == [
        "trial 0 [1/3]",
        "trial 1 [2/3]",
        "trial 2 [3/3]",
    ]
    assert "best" in out and "shoot_f.lr" in out
    # default storage beside the YAML, default study name from dataset and solver
    url = f"sqlite:///{tmp / 'best.db'}"
    study = _study(url, "small-S3-exp")
    values = [t.value for t in study.trials]
    assert len(values) == 3 and all(math.isfinite(v) for v in values)
    side = json.loads((tmp / "best.tune.json").read_text())
    assert side["study"] == "small-S3-exp" and side["storage"] == url
    assert side["best_rmse"] == min(values) and side["trials"] == side["complete"] == 3
    assert "snmode tune --dataset" in side["command"]
    winner = study.trials[side["best_trial"]]
    assert winner.user_attrs["elapsed_s"] > 0 and len(winner.user_attrs["rmse_per_demo"]) == 3
    assert {"commit", "machine", "seed", "stage_times_s"} <= set(winner.user_attrs)
    # the YAML is the winning trial's config, loadable as a training config
    cfg_best = load_config(best, "S3")
    assert cfg_best.to_dict() == winner.user_attrs["config"]
    assert cfg_best.shoot_f.lr == winner.params["shoot_f.lr"]

    # a second run with the same storage resumes the study (and draws new points)
    assert main([*args, "--trials", "1"]) == 0
    err = capsys.readouterr().err
    assert "3 trials so far" in err and "trial 3 [1/1]" in err
    study = _study(url, "small-S3-exp")
    assert len(study.trials) == 4
    assert study.trials[3].params != study.trials[0].params
    assert json.loads((tmp / "best.tune.json").read_text())["trials"] == 4

    # the YAML says where it came from: trial, RMSE, study, base, record and commands
    header = [ln[2:] for ln in best.read_text().splitlines() if ln.startswith("# ")]
    winner = study.best_trial
    assert header[0].startswith(
        f"snmode tune: trial {winner.number}, RMSE {winner.value:.6g}, the best of 4 complete "
        f"trials (4 in all) of study small-S3-exp in {url}, trained in "
    )
    assert header[1] == f"Base config: {cfg}; its trial 0: RMSE {study.trials[0].value:.6g}."
    record = tmp / "best.tune.json"
    assert header[2] == f"Record: {record}. The commands that ran the study's trials:"
    side = json.loads((tmp / "best.tune.json").read_text())
    assert [ln.strip() for ln in header[3:5]] == side["study_commands"]
    assert "--trials 3" in header[3] and "--trials 1" in header[4]
    # and `snmode train` as it says (`--config BEST.yaml`) reproduces the trial's RMSE
    assert header[5].startswith("Train it: snmode train --dataset ")
    model = tmp / "m.npz"
    train = shlex.split(header[5].removeprefix("Train it: "))[1:]
    assert train[-2:] == ["--out", "MODEL.npz"] and str(best) in train
    assert main([*train[:-1], str(model), "--quiet", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["rmse"] == pytest.approx(study.best_value, rel=1e-9)


def test_each_command_is_an_attribute_of_its_own_and_old_lists_are_read(files, tmp, monkeypatch):
    _fake_run(monkeypatch, [0.3, 0.2])
    rc, url, _ = _tune(files, tmp, "--trials", "1")
    assert rc == 0
    study = _study(url, "s")
    # a study of before kept one list, which two processes could overwrite for each other
    study.set_user_attr("commands", ["snmode tune --old"])
    rc, _, _ = _tune(files, tmp, "--trials", "1", "--sampler-seed", "7")
    assert rc == 0
    study = _study(url, "s")
    keys = [k for k in study.user_attrs if k.startswith(tune.COMMAND_ATTR)]
    assert len(keys) == 2 and study.user_attrs["commands"] == ["snmode tune --old"]
    commands = tune.study_commands(study)
    assert commands[0] == "snmode tune --old" and len(commands) == 3
    assert "--sampler-seed 7" in commands[2] and "--sampler-seed" not in commands[1]
    assert json.loads((tmp / "best.tune.json").read_text())["study_commands"] == commands


# --- pruning, failures, Ctrl-C and the sampler seed, with a stand-in trainer --------------


def _fake_run(monkeypatch, outcomes):
    """Replace `Trainer.run` by one that returns (or raises) the next of ``outcomes``: an RMSE,
    ``"diverged"``, ``"time_cut"``, ``"interrupt"``, ``"sigterm"`` (sends one to this process)
    or an exception."""
    it = iter(outcomes)

    def run(self):
        o = next(it)
        if isinstance(o, BaseException):
            raise o
        if o == "sigterm":  # as `kill` or a batch scheduler would, in the middle of a trial
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(1)  # the handler raises at the next bytecode; never this long
        res = TrainResult(None, float("nan"), [float("nan")] * 3, 0.01, {"shoot_f": 0.01})
        if o == "diverged":
            res.diverged = "stage shoot_f: loss non-finite for 10 consecutive steps (step 3)"
        elif o == "time_cut":  # stopped by --max-time-per-trial, with the best RMSE of all
            res.rmse, res.time_cut = 0.01, {"shoot_f": (3, self.cfg.shoot_f.steps)}
        elif o == "interrupt":
            res.interrupted = True
        else:
            res.rmse = o
        return res

    monkeypatch.setattr(Trainer, "run", run)


def _tune(files, tmp, *extra):
    data, cfg = files
    url = f"sqlite:///{tmp / 'study.db'}"
    out = tmp / "best.yaml"
    argv = ["tune", "--dataset", str(data), "--config", str(cfg), "--out", str(out)]
    return main([*argv, "--storage", url, "--study", "s", *extra]), url, out


def test_diverged_and_nonfinite_trials_are_pruned_failures_skipped(files, tmp, capsys, monkeypatch):
    spd = np.linalg.LinAlgError("Matrix is not positive definite")  # numpy's, not a RuntimeError
    outcomes = ["diverged", float("nan"), RuntimeError("cholesky failed"), spd, 0.5, 0.2]
    _fake_run(monkeypatch, outcomes)
    rc, url, out = _tune(files, tmp, "--trials", "6")
    assert rc == 0
    err = capsys.readouterr().err
    assert "trial 0 [1/6]: pruned (stage shoot_f: loss non-finite" in err
    assert "trial 1 [2/6]: pruned (RMSE not finite)" in err
    assert "trial 2 [3/6]: failed (RuntimeError: cholesky failed)" in err
    assert "trial 3 [4/6]: failed (LinAlgError: Matrix is not positive definite)" in err
    assert "best 0.2 (trial 5)" in err
    S = optuna.trial.TrialState
    states = [t.state for t in _study(url, "s").trials]
    assert states == [S.PRUNED, S.PRUNED, S.FAIL, S.FAIL, S.COMPLETE, S.COMPLETE]
    side = json.loads((tmp / "best.tune.json").read_text())
    assert (side["best_trial"], side["pruned"], side["failed"]) == (5, 2, 2)
    # every trial's figure is in the record, not only the best one's
    values = side["trial_values"]
    assert [v["number"] for v in values] == [0, 1, 2, 3, 4, 5]
    assert [v["state"] for v in values] == [s.name for s in states]
    assert [v["rmse"] for v in values] == [None, None, None, None, 0.5, 0.2]
    assert values[4]["elapsed_s"] == 0.01 and values[4]["commit"] == side["best_attrs"]["commit"]


def test_a_trial_the_time_limit_cut_short_is_pruned(files, tmp, capsys, monkeypatch):
    _fake_run(monkeypatch, [0.3, "time_cut"])
    rc, url, out = _tune(files, tmp, "--trials", "2", "--max-time-per-trial", "60")
    assert rc == 0
    trials = _study(url, "s").trials
    assert [t.state.name for t in trials] == ["COMPLETE", "PRUNED"]
    steps = trials[1].user_attrs["config"]["shoot_f"]["steps"]
    reason = f"--max-time-per-trial stopped stage shoot_f after 3 of {steps} steps"
    assert f"trial 1 [2/2]: pruned ({reason})" in capsys.readouterr().err
    assert trials[1].user_attrs["pruned"] == reason
    assert trials[1].user_attrs["rmse_time_cut"] == 0.01
    # the best config is the complete trial's, not the shorter training's with the lower RMSE
    assert load_config(out, "S3").to_dict() == trials[0].user_attrs["config"]


def test_trials_0_rewrites_the_config_and_record_of_a_study(files, tmp, capsys, monkeypatch):
    _fake_run(monkeypatch, [0.3, 0.2])
    rc, url, out = _tune(files, tmp, "--trials", "2")
    assert rc == 0
    side = tmp / "best.tune.json"
    first = json.loads(side.read_text())
    out.unlink()
    side.unlink()
    rc, _, _ = _tune(files, tmp, "--trials", "0")
    assert rc == 0
    assert "no trial run (--trials 0)" in capsys.readouterr().err
    trials = _study(url, "s").trials
    assert len(trials) == 2  # nothing ran
    assert load_config(out, "S3").to_dict() == trials[1].user_attrs["config"]
    record = json.loads(side.read_text())
    assert record["trial_values"] == first["trial_values"] and record["trials_this_run"] == 0
    assert "--trials 0" in record["command"]
    # the commands that ran trials, not the one that only wrote the record
    assert record["study_commands"] == first["study_commands"] == [first["command"]]
    assert "--trials 2" in first["command"]
    # a study name the database does not hold is named, and nothing is created
    other = ["--out", str(tmp / "other.yaml")]  # (best.yaml is study s's: refused for other)
    rc, _, _ = _tune(files, tmp, "--trials", "0", "--study", "other", *other)
    assert rc == 2 and "--trials 0: no study other in" in capsys.readouterr().err
    assert optuna.get_all_study_names(url) == ["s"]


def test_record_goes_where_given_and_the_header_names_it(files, tmp, monkeypatch):
    _fake_run(monkeypatch, [0.3, 0.2])
    (tmp / "results").mkdir()
    record = tmp / "results" / "study.tune.json"
    rc, _, out = _tune(files, tmp, "--trials", "2", "--record", str(record))
    assert rc == 0 and not (tmp / "best.tune.json").exists()
    assert json.loads(record.read_text())["best_trial"] == 1
    assert f"# Record: {record}. The commands" in out.read_text()


def test_no_complete_trial_writes_nothing(files, tmp, capsys, monkeypatch):
    _fake_run(monkeypatch, ["diverged", "diverged"])
    rc, _, out = _tune(files, tmp, "--trials", "2")
    assert rc == 1 and not out.exists()
    assert "no trial completed" in capsys.readouterr().err


def test_ctrl_c_writes_the_best_config_so_far(files, tmp, capsys, monkeypatch):
    _fake_run(monkeypatch, [0.3, "interrupt", 0.1])
    rc, url, out = _tune(files, tmp, "--trials", "3")
    assert rc == 130
    assert "interrupted; the best config so far was written" in capsys.readouterr().err
    trials = _study(url, "s").trials
    assert [t.state.name for t in trials] == ["COMPLETE", "FAIL"]  # nothing after the Ctrl-C
    assert load_config(out, "S3").to_dict() == trials[0].user_attrs["config"]
    side = json.loads((tmp / "best.tune.json").read_text())
    assert side["interrupted"] and side["best_rmse"] == 0.3 and side["trials_this_run"] == 1


def test_sigterm_writes_the_best_config_and_fails_the_trial(
    files, tmp, capsys, monkeypatch, sigterm_guard
):
    _fake_run(monkeypatch, [0.3, "sigterm", 0.1])
    rc, url, out = _tune(files, tmp, "--trials", "3")
    assert rc == 130 and not sigterm_guard
    assert "interrupted; the best config so far was written" in capsys.readouterr().err
    trials = _study(url, "s").trials
    assert [t.state.name for t in trials] == ["COMPLETE", "FAIL"]  # none left RUNNING
    assert load_config(out, "S3").to_dict() == trials[0].user_attrs["config"]


def test_sampler_is_seeded(files, tmp, monkeypatch):
    params = []
    for sub in ("a", "b"):
        (tmp / sub).mkdir()
        _fake_run(monkeypatch, [0.3, 0.3])
        rc, url, _ = _tune(files, tmp / sub, "--trials", "2", "--seed", "7")
        assert rc == 0
        params.append([t.params for t in _study(url, "s").trials])
    assert params[0] == params[1]
    (tmp / "c").mkdir()
    _fake_run(monkeypatch, [0.3, 0.3])
    _, url, _ = _tune(files, tmp / "c", "--trials", "2", "--seed", "7", "--sampler-seed", "8")
    trials = _study(url, "s").trials
    assert trials[0].params == params[0][0]  # the base config, whatever the sampler
    assert trials[1].params != params[0][1]


def test_a_new_study_tries_the_base_config_first(files, tmp, monkeypatch):
    data, cfg = files
    _fake_run(monkeypatch, [0.3, 0.2, 0.1])
    rc, url, _ = _tune(files, tmp, "--trials", "2")
    assert rc == 0
    base = load_config(cfg, "S3")
    first = _study(url, "s").trials[0]
    assert first.params == search_space.base_params(base, max_shot=41)
    assert first.user_attrs["config"] == base.to_dict()
    # a resumed study does not try it again
    rc, url, _ = _tune(files, tmp, "--trials", "1")
    trials = _study(url, "s").trials
    assert len(trials) == 3 and trials[2].params != first.params


def test_set_changes_the_base_config_and_the_header_says_so(files, tmp, monkeypatch):
    data, cfg = files
    _fake_run(monkeypatch, [0.3, 0.2])
    rc, url, out = _tune(
        files, tmp, "--trials", "1", "--set", "stride=2", "--set", "pin_start=true"
    )
    assert rc == 0
    first = _study(url, "s").trials[0]
    assert (
        first.user_attrs["config"]
        == load_config(cfg, "S3").replace(stride=2, pin_start=True).to_dict()
    )
    text = out.read_text()
    assert f"# Base config: {cfg} with --set stride=2 --set pin_start=true; its trial 0" in text
    assert load_config(out).stride == 2 and load_config(out).pin_start is True


def test_base_params_are_clipped_into_the_ranges():
    base = default_config("S3").replace(shoot_f=StageConfig(shot_min=10, shot_max=100))
    params = search_space.base_params(base, max_shot=60)
    assert params["shoot_f.shot_max"] == 60 and params["shoot_f.shot_min"] == 10
    assert params["shoot_f.lr"] == base.shoot_f.lr and params["tangent.steps"] == 400
    cfg = search_space.suggest(optuna.trial.FixedTrial(params), base, max_shot=60)
    assert cfg.shoot_f.shot_max == 60 and cfg.replace(shoot_f=base.shoot_f) == base


# --- bad input --------------------------------------------------------------------------


@pytest.mark.parametrize(
    "args, message",
    [
        (["--dataset", "rlasa9:GShape"], "unknown family 'rlasa9'"),
        (["--config", "CFG_BAD"], "shoot_f.lr: must be a finite number > 0"),
        (["--out", "/nonexistent/dir/best.yaml"], "does not exist"),
        (["--out", "OUT_NPZ"], "give a .yaml file name"),
        (["--record", "OUT_NPZ"], "best.npz: give a .json file name"),
        (["--record", "/nonexistent/dir/r.json"], "--record /nonexistent/dir/r.json: folder"),
        (["--trials", "-2"], "--trials: must be a positive integer or 0, got -2"),
        (["--trials", "0"], "--trials 0: no study database at"),
        (["--max-time-per-trial", "-1"], "--max-time-per-trial: must be a positive"),
        (["--timeout", "0"], "--timeout: must be a positive"),
        (["--storage", "nosuchdb://x"], "--storage nosuchdb://x: cannot open"),
        (["--storage", "postgresql://me:secret@nowhere/db"], "postgresql://me:***@nowhere/db"),
        (["--study", "TAKEN"], "belongs to dataset 'other-data'"),
        (["--set", "shoot_f.stepz=3"], "--set shoot_f.stepz: unknown key"),
    ],
)
def test_bad_input_fails_before_any_trial(files, tmp, capsys, monkeypatch, args, message):
    data, cfg = files
    bad = tmp / "bad.yaml"
    bad.write_text("shoot_f:\n  lr: 0\n")
    if "TAKEN" in args:
        url = f"sqlite:///{tmp / 'best.db'}"
        optuna.create_study(study_name="taken", storage=url).set_user_attr("dataset", "other-data")
    subs = {"CFG_BAD": str(bad), "OUT_NPZ": str(tmp / "best.npz"), "TAKEN": "taken"}
    given = dict(zip(args[::2], [subs.get(a, a) for a in args[1::2]], strict=True))
    argv = {
        "--dataset": str(data),
        "--config": str(cfg),
        "--trials": "3",
        "--out": str(tmp / "best.yaml"),
        **given,
    }

    def no_training(self):
        raise AssertionError("a trial ran")

    monkeypatch.setattr(Trainer, "run", no_training)
    t = time.perf_counter()
    assert main(["tune", *[x for kv in argv.items() for x in kv]]) == 2
    assert time.perf_counter() - t < 5
    err = capsys.readouterr().err
    assert message in err and "secret" not in err
    assert not (tmp / "best.yaml").exists()
    if given.get("--trials") == "0":  # it writes an existing study's config, never a new study
        assert not (tmp / "best.db").exists()


def test_an_existing_out_is_replaced_only_for_its_own_study_or_with_force(
    files, tmp, capsys, monkeypatch
):
    """Issue 29: a file at --out is refused (exit 2, left as it was) unless its record says it
    is this study's (the study run again, resuming its storage) or --force is given."""
    _fake_run(monkeypatch, [0.3, 0.2, 0.1])
    out = tmp / "best.yaml"
    out.write_text("a config of mine\n")
    rc, _, _ = _tune(files, tmp, "--trials", "1")
    assert rc == 2 and "--out" in capsys.readouterr().err
    assert out.read_text() == "a config of mine\n" and not (tmp / "best.tune.json").exists()
    rc, _, _ = _tune(files, tmp, "--trials", "1", "--force")
    assert rc == 0 and out.read_text() != "a config of mine\n"
    capsys.readouterr()
    rc, _, _ = _tune(files, tmp, "--trials", "1")  # the same study again: its own files
    assert rc == 0
    rc, _, _ = _tune(files, tmp, "--trials", "0", "--study", "t")  # another study's name
    assert rc == 2 and "exists" in capsys.readouterr().err


def test_jobs_run_trials_from_several_processes_into_one_study(files, tmp, capfd):
    data, cfg = files
    best = tmp / "best.yaml"
    args = ["tune", "--dataset", str(data), "--config", str(cfg), "--out", str(best)]
    threads = torch.get_num_threads()
    assert main([*args, "--trials", "2", "--jobs", "2"]) == 0
    assert torch.get_num_threads() == threads  # this process's threads given back
    err = capfd.readouterr().err  # the worker writes to the process's stderr
    study = _study(f"sqlite:///{tmp / 'best.db'}", "small-S3-exp")
    trials = study.get_trials(deepcopy=False)
    assert len(trials) == 2 and all(math.isfinite(t.value) for t in trials)
    pids = {t.user_attrs["pid"] for t in trials}
    assert len(pids) == 2 and os.getpid() in pids  # this process and one worker, one each
    assert "(worker " in err
    side = json.loads((tmp / "best.tune.json").read_text())
    assert side["trials"] == side["complete"] == 2
    assert side["best_rmse"] == min(t.value for t in trials)
    assert "--jobs 2" in side["command"]
    assert main([*args, "--trials", "1", "--jobs", "0"]) == 2
    assert "--jobs" in capfd.readouterr().err
