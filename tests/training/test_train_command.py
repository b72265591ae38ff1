"""`snmode train` end to end on a tiny budget, then `snmode verify` and `snmode eval`; bad input
fails before any training starts."""

import json
import os
import re
import signal
import threading
import time

import numpy as np
import pytest
from training_data import small_dataset, tiny_config

from snmode_drake.cli import main
from snmode_drake.runtime import load_model
from training.config import dump_config


@pytest.fixture
def files(tmp_path):
    data = small_dataset("S3").save_npz(tmp_path / "demos.npz")
    cfg = tmp_path / "tiny.yaml"
    dump_config(tiny_config("S3", steps=15), cfg)
    return data, cfg


def test_train_verify_eval(files, tmp_path, capsys):
    data, cfg = files
    out = tmp_path / "model.npz"
    rc = main(
        ["train", "--dataset", str(data), "--config", str(cfg), "--out", str(out), "--quiet"]
        + ["--seed", "3", "--json"]
    )
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["model"] == str(out) and np.isfinite(summary["rmse"])
    model = load_model(out)
    prov = model.provenance
    assert prov["seed"] == 3 and prov["solver"] == "exp" and prov["dataset"] == "small-S3"
    assert prov["train_config"]["shoot_f"]["steps"] == 15
    assert prov["time_cut"] == {} and summary["time_cut"] == {}  # no --max-time: no stage cut
    assert "snmode train --dataset" in prov["command"]
    stages = ["tangent", "shoot_g", "lyapunov", "shoot_f", "reproduce"]
    assert list(summary["stage_rmse"]) == stages
    assert prov["stage_rmse"] == summary["stage_rmse"]  # the model file sorts its keys
    assert prov["stage_rmse"]["reproduce"] == summary["rmse"] <= prov["stage_rmse"]["shoot_f"]
    assert prov["method"] == "midpoint" and prov["train_config"]["shooting_method"] == "euler"
    assert main(["verify", str(out), "--points", "2000"]) == 0
    capsys.readouterr()
    plot = tmp_path / "eval.png"
    assert main(["eval", str(out), "--dataset", str(data), "--json", "--plot", str(plot)]) == 0
    report = json.loads(capsys.readouterr().out)
    # the numpy runtime reproduces the training's own evaluation
    assert report["rmse"] == pytest.approx(summary["rmse"], rel=1e-8)
    assert len(report["rmse_per_demo"]) == 3
    # beside it the continuous flow's (RK4 at every sample), independently computed
    from snmode_drake.analysis.metrics import path_distance, reproduction
    from snmode_drake.datasets import load_dataset

    ds = load_dataset(str(data))
    flow = reproduction(
        model.f, "S3", ds.demos, ds.times, solver="exp", method="rk4", x_ref=model.x_e, stride=1
    )
    assert report["rmse_flow"] == pytest.approx(flow.rmse, rel=1e-12)
    path = path_distance("S3", flow.solutions, flow.demos)
    assert report["path_distance_flow_per_demo"] == pytest.approx(path, rel=1e-12)
    assert 0 <= report["path_distance_flow"] <= report["rmse_flow"]
    assert plot.stat().st_size > 10_000


def test_set_changes_the_config_over_the_file_and_is_recorded(files, tmp_path, capsys):
    data, cfg = files
    out = tmp_path / "m.npz"
    argv = ["train", "--dataset", str(data), "--config", str(cfg), "--out", str(out), "--quiet"]
    sets = ["--set", "shoot_f.steps=4", "--set", "shoot_f.lambda_ms=0.25"]
    sets += ["--set", "method=midpoint"]
    assert main([*argv, *sets, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["model"] == str(out)
    prov = load_model(out).provenance
    assert prov["train_config"]["shoot_f"]["steps"] == 4  # the file's 15, changed
    assert prov["train_config"]["shoot_f"]["lambda_ms"] == 0.25
    assert prov["train_config"]["tangent"]["steps"] == 15  # the file's, kept
    assert prov["method"] == "midpoint"
    sets_text = "--set shoot_f.steps=4 --set shoot_f.lambda_ms=0.25 --set method=midpoint"
    assert sets_text in prov["command"]


def test_init_fine_tunes_a_model_and_records_what_it_started_from(files, tmp_path, capsys):
    from training.run import file_sha256

    data, cfg = files
    first = tmp_path / "first.npz"
    argv = ["train", "--dataset", str(data), "--quiet", "--json"]
    assert main([*argv, "--config", str(cfg), "--seed", "3", "--out", str(first)]) == 0
    before = json.loads(capsys.readouterr().out)
    tuned = tmp_path / "tuned.npz"
    # no --config: the first model's training config, with stage 4's steps changed
    assert (
        main([*argv, "--init", str(first), "--set", "reproduce.steps=40", "--out", str(tuned)]) == 0
    )
    after = json.loads(capsys.readouterr().out)
    assert after["start_rmse"] == pytest.approx(before["rmse"], rel=1e-6)
    assert after["rmse"] <= after["start_rmse"]  # the start is the model to beat
    assert list(after["stage_times_s"]) == ["reproduce"]  # stage 4 alone
    prov = load_model(tuned).provenance
    assert prov["train_config"]["reproduce"]["steps"] == 40
    assert prov["train_config"]["tangent"]["steps"] == 15  # the first model's config
    assert prov["train_config"]["model"] == load_model(first).provenance["train_config"]["model"]
    init = prov["init"]
    assert init["path"] == str(first) and init["sha256"] == file_sha256(first)
    assert init["rmse"] == before["rmse"] and init["seed"] == 3
    assert init["start_rmse"] == after["start_rmse"]
    assert init["loss"] == "rmse"  # the default: the reproduction loss
    assert "--init" in prov["command"]
    assert main(["verify", str(tuned), "--points", "2000"]) == 0
    png = tmp_path / "curve.png"  # the start drawn beside stage 4's steps
    assert main(["eval", str(tuned), "--dataset", str(data), "--curve", str(png)]) == 0
    assert png.stat().st_size > 20_000


def test_init_fine_tunes_a_directly_trained_model(files, tmp_path, capsys):
    data, cfg = files
    first, tuned = tmp_path / "direct.npz", tmp_path / "tuned.npz"
    argv = ["train", "--dataset", str(data), "--quiet"]
    assert main([*argv, "--config", str(cfg), "--direct", "--out", str(first)]) == 0
    shooting = ["--fine-tune-loss", "shooting"]
    assert main([*argv, "--init", str(first), *shooting, "--out", str(tuned)]) == 0  # direct
    prov = load_model(tuned).provenance
    assert prov["direct"] is False and list(prov["stage_times_s"]) == ["shoot_f"]
    assert prov["rmse"] <= prov["init"]["rmse"]
    assert prov["init"]["loss"] == "shooting" and "--fine-tune-loss shooting" in prov["command"]


def test_init_refuses_a_model_for_another_manifold_or_goal(files, tmp_path, capsys):
    from snmode_drake.datasets import Dataset

    data, cfg = files
    model = tmp_path / "m.npz"
    argv = ["train", "--quiet", "--out", str(tmp_path / "new.npz")]
    assert main([*argv[:2], "--dataset", str(data), "--config", str(cfg), "--out", str(model)]) == 0
    capsys.readouterr()
    r3 = small_dataset("R3").save_npz(tmp_path / "r3.npz")
    assert main([*argv, "--dataset", str(r3), "--init", str(model)]) == 2
    assert "a model on S3, the dataset small-R3 is on R3" in capsys.readouterr().err
    ds = small_dataset("S3")
    other = Dataset("moved", ds.manifold, ds.demos, ds.times, ds.demos[0, 0])
    moved = other.save_npz(tmp_path / "moved.npz")
    assert main([*argv, "--dataset", str(moved), "--init", str(model)]) == 2
    assert "its equilibrium is" in capsys.readouterr().err
    assert main([*argv, "--dataset", str(data), "--init", str(model), "--direct"]) == 2
    assert "--init and --direct" in capsys.readouterr().err
    assert main([*argv, "--dataset", str(data), "--fine-tune-loss", "rmse"]) == 2
    assert "--fine-tune-loss: only with --init" in capsys.readouterr().err
    assert main([*argv, "--dataset", str(data), "--init", str(tmp_path / "none.npz")]) == 2
    assert "none.npz: not found" in capsys.readouterr().err
    assert main([*argv, "--dataset", str(data), "--init", str(cfg)]) == 2
    assert "not a model file snmode can read" in capsys.readouterr().err
    assert not (tmp_path / "new.npz").exists()


def test_the_model_file_keeps_the_learning_curves_and_eval_draws_them(files, tmp_path, capsys):
    from snmode_drake.model.snmode import SNMODE

    data, cfg = files
    out = tmp_path / "m.npz"
    argv = ["train", "--dataset", str(data), "--config", str(cfg), "--quiet", "--json"]
    assert main([*argv, "--out", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out)
    curves = load_model(out).provenance["curves"]
    assert set(curves) == {"tangent", "shoot_g", "lyapunov", "shoot_f", "reproduce", "rmse"}
    assert curves["shoot_f"]["step"] == list(range(15))  # 15 steps: one stretch each
    # stage 3 evaluated every 10 steps and at the end, stage 4 at every step (counted on) and
    # after its last
    assert curves["rmse"]["step"] == [9, 14, *range(15, 31)]
    assert min(curves["rmse"]["rmse"]) == pytest.approx(summary["rmse"], rel=1e-5)
    png = tmp_path / "curve.png"
    assert main(["eval", str(out), "--dataset", str(data), "--curve", str(png)]) == 0
    assert f"wrote {png}" in capsys.readouterr().out and png.stat().st_size > 20_000
    # a model file without curves (an older snmode train's) is named, before any picture
    old = tmp_path / "old.npz"
    model = SNMODE.load(out)
    model.save(old, provenance={k: v for k, v in model.provenance.items() if k != "curves"})
    assert main(["eval", str(old), "--dataset", str(data), "--curve", str(tmp_path / "o.png")]) == 2
    assert "records no learning curves" in capsys.readouterr().err
    assert not (tmp_path / "o.png").exists()


def test_training_curves_keep_a_mean_loss_and_the_best_rmse_per_stretch():
    from training.run import training_curves

    history = [{"stage": "tangent", "step": k, "loss": float(k)} for k in range(1000)]
    history += [
        {
            "stage": "shoot_f",
            "step": k,
            "loss": 1.0,
            **({"rmse": 1.0 / (k + 1)} if k % 5 == 4 else {}),
        }
        for k in range(500)
    ]
    curves = training_curves(history, points=100)
    assert len(curves["tangent"]["step"]) == 100
    assert curves["tangent"]["step"][0] == 9 and curves["tangent"]["loss"][0] == 4.5  # 0..9
    assert len(curves["rmse"]["step"]) == 100  # 500 steps evaluated every 5: one each
    assert curves["rmse"]["rmse"][-1] == 1.0 / 500
    few = training_curves(history, points=10)["rmse"]
    assert few["step"][0] == 49 and few["rmse"][0] == 1.0 / 50  # the best of 4, 9, ..., 49


def test_train_prints_the_rmse_at_the_end_of_each_stage(files, tmp_path, capsys):
    data, cfg = files
    argv = ["train", "--dataset", str(data), "--config", str(cfg), "--quiet"]
    assert main([*argv, "--out", str(tmp_path / "m.npz")]) == 0
    out = capsys.readouterr().out
    line = next(x for x in out.splitlines() if x.startswith("RMSE at the end of each stage: "))
    assert re.fullmatch(
        r"RMSE at the end of each stage: tangent \(g\) \S+, shoot_g \(g\) \S+, "
        r"lyapunov \(f\) \S+, shoot_f \(f\) \S+, reproduce \(f\) \S+",
        line,
    )
    rmse = float(re.search(r"^RMSE (\S+) \(per demo", out, re.M).group(1))
    assert float(line.rsplit(" ", 1)[1]) == pytest.approx(rmse, rel=1e-3)


def test_a_stage_stopped_by_max_time_is_named_and_recorded(files, tmp_path, capsys):
    data, _ = files
    cfg = tmp_path / "long.yaml"
    dump_config(tiny_config("S3", steps=100000), cfg)
    out = tmp_path / "m.npz"
    argv = ["train", "--dataset", str(data), "--config", str(cfg), "--out", str(out)]
    assert main([*argv, "--max-time", "2", "--quiet"]) == 0
    err = capsys.readouterr().err
    cut = load_model(out).provenance["time_cut"]
    assert set(cut) == {"tangent", "shoot_g", "lyapunov", "shoot_f", "reproduce"}
    assert all(0 <= n < of == 100000 for n, of in cut.values())
    assert f"--max-time 2 s stopped stage tangent after {cut['tangent'][0]} of 100000 steps" in err


def test_eval_defaults_to_the_training_dataset(files, tmp_path, capsys):
    data, cfg = files
    out = tmp_path / "m.npz"
    argv = ["train", "--dataset", str(data), "--config", str(cfg), "--out", str(out)]
    assert main([*argv, "--json", "--quiet"]) == 0
    trained = json.loads(capsys.readouterr().out)
    # the training dataset was a file: its name does not load, so eval says so and uses the
    # demos the model file holds, on the training grid: the training's own RMSE
    assert main(["eval", str(out), "--json"]) == 0
    captured = capsys.readouterr()
    assert "small-S3" in captured.err and "using the 3 demos the model file holds" in captured.err
    report = json.loads(captured.out)
    assert report["rmse"] == pytest.approx(trained["rmse"], rel=1e-8)
    assert report["dataset"] == "small-S3 (the model file's copy)"
    assert main(["eval", str(out), "--dataset", "small-S3"]) == 2  # named: no fallback


def test_eval_of_a_model_whose_solution_leaves_the_manifold(files, tmp_path, capsys, monkeypatch):
    from snmode_drake.analysis import evaluate

    data, cfg = files
    out = tmp_path / "m.npz"
    assert main(["train", "--dataset", str(data), "--config", str(cfg), "--out", str(out)]) == 0
    capsys.readouterr()

    def leaves(*args, **kwargs):  # as numpy's Cholesky of a matrix no longer SPD raises
        raise np.linalg.LinAlgError("Matrix is not positive definite")

    monkeypatch.setattr(evaluate, "reproduction", leaves)
    assert main(["eval", str(out), "--dataset", str(data)]) == 1  # not 2: the input is good
    err = capsys.readouterr().err
    assert f"a solution of {out} left S3 (Matrix is not positive definite)" in err
    assert "the model diverges" in err


@pytest.mark.parametrize(
    "args, message",
    [
        (["--dataset", "rlasa9:GShape"], "unknown family 'rlasa9'"),
        (["--dataset", "missing.npz"], "missing.npz: not found"),
        (["--dataset", "DATA", "--config", "CFG_BAD"], "shoot_f.lr: must be a finite number > 0"),
        (["--dataset", "DATA", "--out", "/nonexistent/dir/m.npz"], "does not exist"),
        (["--dataset", "DATA", "--out", "model.txt"], "--out model.txt: give a .npz file name"),
        (["--dataset", "DATA", "--max-time", "-1"], "--max-time: must be a positive"),
        (["--dataset", "DATA", "--set", "shoot_f.stepz=3"], "--set shoot_f.stepz: unknown key"),
        (["--dataset", "DATA", "--set", "shoot_f.lr=0"], "--set shoot_f.lr: must be a finite"),
        (["--dataset", "DATA", "--set", "steps"], "--set 'steps': expected KEY=VALUE"),
    ],
)
def test_bad_input_fails_before_training(files, tmp_path, capsys, args, message):
    data, cfg = files
    bad = tmp_path / "bad.yaml"
    bad.write_text("shoot_f:\n  lr: 0\n")
    args = [str(data) if a == "DATA" else str(bad) if a == "CFG_BAD" else a for a in args]
    if "--out" not in args:
        args += ["--out", str(tmp_path / "m.npz")]
    t = time.perf_counter()
    assert main(["train", *args]) == 2
    assert time.perf_counter() - t < 5
    err = capsys.readouterr().err
    assert message in err
    assert not (tmp_path / "m.npz").exists()


def test_unknown_solver_is_an_argument_error(files, capsys):
    with pytest.raises(SystemExit) as e:
        main(["train", "--dataset", str(files[0]), "--solver", "rk45", "--out", "m.npz"])
    assert e.value.code == 2
    assert "invalid choice: 'rk45'" in capsys.readouterr().err


def test_sigterm_saves_the_best_model_so_far(files, tmp_path, capsys, monkeypatch, sigterm_guard):
    from training.trainer import Trainer

    run_stage = Trainer._run_stage
    stages = []

    def run_stage_then_sigterm(self, name, *args):
        stages.append(name)
        run_stage(self, name, *args)
        if name == "tangent":  # as `kill` or a scheduler would, after the first stage
            os.kill(os.getpid(), signal.SIGTERM)

    monkeypatch.setattr(Trainer, "_run_stage", run_stage_then_sigterm)
    data, cfg = files
    out = tmp_path / "m.npz"
    assert main(["train", "--dataset", str(data), "--config", str(cfg), "--out", str(out)]) == 130
    assert "interrupted; the best model so far was saved" in capsys.readouterr().err
    assert stages == ["tangent"] and not sigterm_guard
    assert load_model(out).provenance["dataset"] == "small-S3"
    # the handler is the caller's again once training is over
    os.kill(os.getpid(), signal.SIGTERM)
    assert sigterm_guard == [1]


def test_an_existing_file_is_replaced_only_with_force_and_never_by_an_interrupted_run(
    files, tmp_path, capsys, monkeypatch, sigterm_guard
):
    from training.trainer import Trainer

    data, cfg = files
    out = tmp_path / "m.npz"
    out.write_bytes(b"a good model")
    argv = ["train", "--dataset", str(data), "--config", str(cfg), "--out", str(out), "--quiet"]
    assert main(argv) == 2
    assert f"--out {out}: exists; --force to replace it" in capsys.readouterr().err
    assert out.read_bytes() == b"a good model"

    run_stage = Trainer._run_stage

    def run_stage_then_sigterm(self, name, *args):
        run_stage(self, name, *args)
        os.kill(os.getpid(), signal.SIGTERM)

    monkeypatch.setattr(Trainer, "_run_stage", run_stage_then_sigterm)
    assert main([*argv, "--force"]) == 130
    err = capsys.readouterr().err
    assert out.read_bytes() == b"a good model" and f"{out} left as it was" in err
    assert load_model(tmp_path / "m.interrupted.npz").provenance["interrupted"] is True
    monkeypatch.setattr(Trainer, "_run_stage", run_stage)
    assert main([*argv, "--force"]) == 0
    assert load_model(out).provenance["interrupted"] is False


def test_sigterm_as_interrupt_outside_the_main_thread_changes_nothing(sigterm_guard):
    from snmode_drake.scripting import sigterm_as_interrupt

    seen = []

    def worker():
        with sigterm_as_interrupt():
            seen.append(signal.getsignal(signal.SIGTERM))

    t = threading.Thread(target=worker)
    t.start()
    t.join()
    assert seen == [signal.getsignal(signal.SIGTERM)] and len(seen) == 1
    with sigterm_as_interrupt(), pytest.raises(KeyboardInterrupt, match="SIGTERM"):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(1)  # the handler runs at the next bytecode; never this long
    assert not sigterm_guard


@pytest.mark.parametrize(
    ("loss", "label"),
    [
        ("rmse", "fine-tuning: reproduction loss (RMSE^2)"),
        ("shooting", "fine-tuning: shooting (f)"),
        (None, "3 shooting (f)"),
    ],
)
def test_the_curve_names_the_loss_a_model_was_fine_tuned_on(loss, label, tmp_path, monkeypatch):
    from snmode_drake.analysis.evaluate import plot_curves
    from snmode_drake.datasets import plot

    figures = []
    monkeypatch.setattr(plot, "save_figure", lambda fig, out: figures.append(fig) or out)
    curves = {
        "shoot_f": {"step": [0, 1, 2], "loss": [0.3, 0.2, 0.1]},
        "rmse": {"step": [0, 2], "rmse": [0.5, 0.4]},
    }
    plot_curves(curves, tmp_path / "c.png", start_rmse=0.45, fine_tune_loss=loss)
    (fig,) = figures
    legend = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert legend == [label]


def test_max_time_inf_is_no_limit_and_eval_refuses_stride_0(files, tmp_path, capsys):
    data, cfg = files
    out = tmp_path / "m.npz"
    argv = ["train", "--dataset", str(data), "--config", str(cfg), "--quiet", "--json"]
    assert main([*argv, "--max-time", "inf", "--out", str(out)]) == 0
    assert json.loads(capsys.readouterr().out)["time_cut"] == {}
    assert load_model(out).provenance["max_time"] is None
    assert main(["eval", str(out), "--dataset", str(data), "--stride", "0"]) == 2
    assert "--stride: must be a positive integer, got 0" in capsys.readouterr().err


def test_init_refuses_a_config_that_gives_fine_tuning_no_steps(files, tmp_path, capsys):
    data, cfg = files
    first, out = tmp_path / "first.npz", tmp_path / "out.npz"
    argv = ["train", "--dataset", str(data), "--quiet"]
    assert (
        main([*argv, "--config", str(cfg), "--set", "reproduce.steps=0", "--out", str(first)]) == 0
    )
    capsys.readouterr()
    assert main([*argv, "--init", str(first), "--out", str(out)]) == 2  # its config: 0 steps
    assert "reproduce.steps is 0" in capsys.readouterr().err and not out.exists()
    assert main([*argv, "--init", str(first), "--set", "reproduce.steps=3", "--out", str(out)]) == 0
