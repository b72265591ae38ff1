"""experiments/manytasks.py: one tiny job per subcommand, resuming, the fit, the profile's
buckets, and bad input (exit status 2)."""

import contextlib
import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("torch")

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "training"))
sys.path.insert(0, str(ROOT / "tests" / "datasets"))
from shared_data import ROBOTTASKS9, needs_robottasks  # noqa: E402
from training_data import tiny_config  # noqa: E402

from experiments import manytasks as mt  # noqa: E402
from experiments.manytasks_job import _child_main, train_job  # noqa: E402
from experiments.manytasks_profile import (  # noqa: E402
    BUCKETS,
    allocate_cprofile,
    classify,
    field_sections,
)
from snmode_drake import scripting  # noqa: E402
from training.config import dump_config  # noqa: E402


@pytest.fixture
def tiny_yaml(tmp_path):
    path = tmp_path / "tiny.yaml"
    dump_config(tiny_config("R3xS3", steps=5).replace(stride=20), path)
    return path


def _csv(path: Path, fields: list[str], rows: list[dict]) -> None:
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)


def test_help_documents_every_subcommand(capsys):
    with pytest.raises(SystemExit) as e:
        mt.main(["--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    for word in ("single", "multi", "fit", "profile", "VmHWM", "--force"):
        assert word in out
    for sub in ("single", "multi", "fit", "profile"):
        with pytest.raises(SystemExit):
            mt.main([sub, "--help"])
        assert "skipped" in capsys.readouterr().out or sub == "fit"


@pytest.mark.parametrize(
    "argv, message",
    [
        (["single", "--tasks", "openbox,nosuchtask"], "unknown task 'nosuchtask'"),
        (["single", "--tasks", "openbx"], "did you mean openbox"),
        (["multi", "--ks", "2,10"], "k = 10 is outside 1..9"),
        (["multi", "--ks", "0"], "k = 0 is outside 1..9"),
        (["multi", "--ks", "two"], "--ks: expected comma-separated integers"),
        (["profile", "--k", "10"], "k = 10 is outside 1..9"),
        (["single", "--seeds", "x"], "--seeds"),
    ],
)
def test_bad_input_exits_2(argv, message, capsys):
    assert mt.main(argv) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("sub", ["single", "multi", "profile"])
def test_missing_data_folder_exits_2(sub, tmp_path, capsys):
    missing = tmp_path / "no-such-folder"
    assert mt.main([sub, "--root", str(missing)]) == 2
    err = capsys.readouterr().err
    assert f"data folder {missing} does not exist" in err


def test_missing_task_file_exits_2(tmp_path, capsys):
    (tmp_path / "openbox.npy").touch()
    assert mt.main(["multi", "--ks", "2", "--root", str(tmp_path), "--out", "x.csv"]) == 2
    assert "bottle2shelf.npy not found" in capsys.readouterr().err


def test_resume_skips_jobs_in_the_csv(tmp_path, capsys):
    # a data folder with the files present (never read: every job is already done)
    for t in ("openbox", "bottle2shelf"):
        (tmp_path / f"{t}.npy").touch()
    single = tmp_path / "single.csv"
    _csv(single, mt.SINGLE_FIELDS, [{"task": "openbox", "seed": 0, "rmse": "0.5"}])
    before = single.read_text()
    argv = ["single", "--tasks", "openbox", "--seeds", "0", "--root", str(tmp_path)]
    assert mt.main([*argv, "--out", str(single)]) == 0
    assert "skipped" in capsys.readouterr().out
    assert single.read_text() == before
    multi = tmp_path / "multi.csv"
    _csv(multi, mt.MULTI_FIELDS, [{"k": 2, "dimension": 12, "seed": 0, "rmse": "0.5"}])
    argv = ["multi", "--ks", "2", "--root", str(tmp_path), "--out", str(multi)]
    assert mt.main(argv) == 0
    assert "multi:2 seed 0: in" in capsys.readouterr().out


def test_fit_on_a_synthetic_csv(tmp_path):
    rows = []
    rng = np.random.default_rng(0)
    for k in (2, 3, 5, 7, 9):
        for seed in (0, 1):
            rows.append(
                {
                    "k": k,
                    "dimension": 6 * k,
                    "dataset": f"multi:{k}",
                    "seed": seed,
                    "time_s": 30.0 * 6 * k + 100.0,
                    "rmse": 0.01 * k,
                    "rmse_paper_units": 0.1 * k,
                    "peak_rss_mib": 300 + 10 * k,
                    "rss_before_training_mib": 290,
                }
            )
    src = tmp_path / "multi.csv"
    _csv(src, mt.MULTI_FIELDS, rows)
    out = tmp_path / "fit.json"
    png = tmp_path / "fit.png"
    argv = ["fit", "--csv", str(src), "--json", str(out), "--png", str(png)]
    assert mt.main(argv) == 0
    data = json.loads(out.read_text())
    assert data["fit"]["slope"] == pytest.approx(30.0)
    assert data["fit"]["intercept"] == pytest.approx(100.0)
    assert data["fit"]["r2"] == pytest.approx(1.0)
    assert data["fit"]["n"] == 10
    per_k = {p["k"]: p for p in data["per_k"]}
    assert sorted(per_k) == [2, 3, 5, 7, 9]
    assert per_k[2]["paper_loss"] == 0.05 and per_k[9]["paper_loss"] == 0.26
    assert per_k[2]["paper_time_s"] == 1429 and per_k[9]["paper_time_s"] == 2794
    assert per_k[5]["paper_time_s"] == 1998
    assert data["paper"]["loss"]["6"] == 0.31
    assert data["command"].startswith("python experiments/manytasks.py fit")
    assert png.is_file() and png.stat().st_size > 1000

    # with noise: R^2 of a least-squares line is the squared correlation
    for r in rows:
        r["time_s"] = float(r["time_s"]) + rng.normal(0, 200)
    _csv(src, mt.MULTI_FIELDS, rows)
    assert mt.main(argv) == 0
    data = json.loads(out.read_text())
    x = np.array([float(r["dimension"]) for r in rows])
    y = np.array([float(r["time_s"]) for r in rows])
    assert data["fit"]["r2"] == pytest.approx(np.corrcoef(x, y)[0, 1] ** 2)
    assert data["fit"]["slope"] == pytest.approx(np.polyfit(x, y, 1)[0])


def test_fit_needs_two_dimensions_and_the_csv(tmp_path, capsys):
    src = tmp_path / "multi.csv"
    _csv(src, mt.MULTI_FIELDS, [{"k": 2, "dimension": 12, "seed": 0, "time_s": 5}])
    assert mt.main(["fit", "--csv", str(src), "--json", str(tmp_path / "f.json")]) == 2
    assert "at least two different k" in capsys.readouterr().err
    assert mt.main(["fit", "--csv", str(tmp_path / "none.csv")]) == 2
    assert "none.csv not found" in capsys.readouterr().err


def test_cprofile_time_goes_to_callers_in_proportion():
    sph = str(ROOT / "snmode_drake" / "manifolds" / "sphere.py")
    sol = str(ROOT / "snmode_drake" / "solvers.py")
    ops = str(ROOT / "snmode_drake" / "backend.py")
    red = ("~", 0, "<method 'reduce' of 'numpy.ufunc' objects>")
    f_sph, f_sol, f_sum = (sph, 58, "exp"), (sol, 61, "odeint"), (ops, 90, "sum")
    stats = {
        # reduce: 1 s, all of it under backend.sum
        red: (4, 4, 1.0, 1.0, {f_sum: (4, 4, 1.0, 1.0)}),
        # backend.sum: 0.2 s self; called from the sphere (inclusive 0.9 s) and the solver (0.3)
        f_sum: (4, 4, 0.2, 1.2, {f_sph: (3, 3, 0.15, 0.9), f_sol: (1, 1, 0.05, 0.3)}),
        f_sph: (3, 3, 0.5, 1.4, {f_sol: (3, 3, 0.5, 1.4)}),
        f_sol: (1, 1, 0.1, 1.8, {}),
    }
    alloc, top = allocate_cprofile(stats)
    assert alloc["manifold"] == pytest.approx(0.5 + 0.15 + 1.0 * 0.75)
    assert alloc["solver"] == pytest.approx(0.1 + 0.05 + 1.0 * 0.25)
    assert top[0]["self_s"] == 1.0 and top[0]["bucket"] == "manifold"


def test_buckets_and_fused_field_sections():
    torch_dir = Path(__import__("torch").__file__).parent
    assert classify(str(torch_dir / "nn" / "modules" / "linear.py"), "forward") == "networks"
    assert classify(str(torch_dir / "optim" / "adam.py"), "adam") == "other"
    assert classify(str(torch_dir / "functional.py"), "einsum") is None
    assert classify(str(ROOT / "snmode_drake" / "model" / "snmode.py"), "vjp") == "lyapunov"
    assert classify(str(ROOT / "snmode_drake" / "runtime" / "field.py"), "_proj_vjp") == "manifold"
    assert classify(str(ROOT / "training" / "trainer.py"), "shooting_loss") == "other"
    # the markers still split snmode_drake/runtime/field.py's two fused functions
    sections = field_sections()
    assert sections is not None
    for name in ("stable_field_forward", "stable_field_backward"):
        assert {"networks", "lyapunov"} <= set(sections[name].values())


@needs_robottasks
def test_job_function_writes_a_row_with_the_columns(tmp_path):
    cfg = tiny_config("R3xS3", steps=5).replace(stride=20)
    row = train_job(
        "robottasks9:openbox", 0, root=ROBOTTASKS9, config=cfg, models=tmp_path, command="test"
    )
    assert set(mt.METRICS) <= set(row)
    rmse, pos, ori = (float(row[c]) for c in ("rmse", "rmse_position_m", "rmse_orientation_rad"))
    assert rmse > 0 and pos > 0 and ori > 0
    # the parts recombine into the trainer's RMSE; the paper's units scale positions by 100
    assert np.hypot(pos, ori) == pytest.approx(rmse, rel=1e-5)
    assert float(row["rmse_position_cm"]) == pytest.approx(100 * pos, rel=1e-5)
    assert float(row["rmse_paper_units"]) == pytest.approx(np.hypot(100 * pos, ori), rel=1e-5)
    assert row["_check"] < 1e-9
    assert row["time_cut"] == "" and row["max_time"] == ""
    stages = {"tangent", "shoot_g", "lyapunov", "shoot_f", "reproduce"}
    assert set(json.loads(row["stage_times_s"])) == stages
    assert float(row["peak_rss_mib"]) >= float(row["rss_before_training_mib"]) > 0
    assert row["peak_rss_source"] == "in-process VmHWM"
    assert Path(row["model"]).is_file()


@needs_robottasks
def test_single_end_to_end_in_a_child_process_and_resume(tmp_path, tiny_yaml):
    out = tmp_path / "single.csv"
    cmd = [
        sys.executable,
        "experiments/manytasks.py",
        "single",
        "--tasks",
        "openbox",
        "--config",
        str(tiny_yaml),
        "--root",
        str(ROBOTTASKS9),
        "--out",
        str(out),
        "--models",
        str(tmp_path / "models"),
    ]
    first = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert first.returncode == 0, first.stderr
    assert "[1/1] robottasks9:openbox seed 0" in first.stdout
    with out.open(newline="") as fh:
        reader = csv.DictReader(fh)
        assert reader.fieldnames == mt.SINGLE_FIELDS
        rows = list(reader)
    assert len(rows) == 1
    row = rows[0]
    assert row["task"] == "openbox" and row["seed"] == "0" and float(row["rmse"]) > 0
    assert row["peak_rss_source"] == "child VmHWM" and float(row["peak_rss_mib"]) > 50
    assert row["command"].startswith("python experiments/manytasks.py single --tasks openbox")
    assert row["machine"] and row["date"] and row["config"].endswith("tiny.yaml")
    again = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0 and "skipped" in again.stdout
    assert out.read_text().count("\n") == 2  # header and the one row


def _children(pid: int) -> list[int]:
    path = Path(f"/proc/{pid}/task/{pid}/children")
    return [int(c) for c in path.read_text().split()] if path.is_file() else []


def _job_children(pid: int) -> list[int]:
    """The children of ``pid`` that run a job (their command line names the job's spec), not
    the `git` call with which the runner starts, before it takes SIGTERM over."""
    jobs = []
    for c in _children(pid):
        with contextlib.suppress(OSError):  # gone between the listing and the read
            if b"spec.json" in Path(f"/proc/{c}/cmdline").read_bytes():
                jobs.append(c)
    return jobs


@needs_robottasks
@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="needs Linux's /proc")
def test_sigterm_to_the_runner_ends_its_job_too(tmp_path):
    """`kill PID` on the runner (as a scheduler does): exit status 130, no row, and the job's
    own process does not go on training as an orphan."""
    cfg = tmp_path / "long.yaml"
    dump_config(tiny_config("R3xS3", steps=20000).replace(stride=20), cfg)
    out = tmp_path / "single.csv"
    argv = ["single", "--tasks", "openbox", "--config", str(cfg), "--root", str(ROBOTTASKS9)]
    argv += ["--out", str(out), "--models", str(tmp_path / "models")]
    proc = subprocess.Popen(
        [sys.executable, "experiments/manytasks.py", *argv],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    children = []
    try:
        deadline = time.monotonic() + 120
        while not (children := _job_children(proc.pid)) and proc.poll() is None:
            assert time.monotonic() < deadline, "the job's process never started"
            time.sleep(0.1)
        time.sleep(2)  # into its training (20000 steps a stage: minutes, were it let run)
        proc.terminate()
        _, err = proc.communicate(timeout=30)
        assert proc.returncode == 130, err
        assert "interrupted; rows so far are saved" in err
        assert not out.exists()
        (child,) = children
        deadline = time.monotonic() + 10
        while Path(f"/proc/{child}").exists():
            assert time.monotonic() < deadline, f"the job's process {child} is still running"
            time.sleep(0.1)
    finally:
        for pid in [proc.pid, *children]:  # nothing left training after a failed assertion
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        proc.wait()


@needs_robottasks
def test_sigterm_in_the_job_process_is_an_interrupt(
    tmp_path, tiny_yaml, monkeypatch, sigterm_guard
):
    from training.trainer import Trainer

    run_stage = Trainer._run_stage

    def run_stage_then_sigterm(self, name, *args):
        run_stage(self, name, *args)
        os.kill(os.getpid(), signal.SIGTERM)

    monkeypatch.setattr(Trainer, "_run_stage", run_stage_then_sigterm)
    monkeypatch.setattr(scripting, "_COMMIT", [])  # the job pins its parent's commit
    spec = {"dataset": "robottasks9:openbox", "seed": 0, "root": str(ROBOTTASKS9)}
    spec |= {"config": str(tiny_yaml), "models": str(tmp_path), "command": "test"}
    (tmp_path / "spec.json").write_text(json.dumps({"job": spec, "commit": "abc"}))
    assert _child_main(str(tmp_path / "spec.json"), str(tmp_path / "row.json")) == 130
    assert not sigterm_guard and not (tmp_path / "row.json").exists()


@needs_robottasks
def test_the_job_process_names_the_commit_its_runner_started_at(tmp_path, tiny_yaml, monkeypatch):
    from snmode_drake.runtime import load_model

    monkeypatch.setattr(scripting, "_COMMIT", [])
    monkeypatch.setattr(scripting, "_git_describe", lambda: "edited+dirty")  # the tree now
    spec = {"dataset": "robottasks9:openbox", "seed": 0, "root": str(ROBOTTASKS9)}
    spec |= {"config": str(tiny_yaml), "models": str(tmp_path), "command": "test"}
    (tmp_path / "spec.json").write_text(json.dumps({"job": spec, "commit": "abc123"}))
    assert _child_main(str(tmp_path / "spec.json"), str(tmp_path / "row.json")) == 0
    row = json.loads((tmp_path / "row.json").read_text())["row"]
    assert row["commit"] == "abc123"
    assert load_model(row["model"]).provenance["commit"] == "abc123"


@needs_robottasks
def test_multi_row_has_k_and_dimension(tmp_path, tiny_yaml, capsys):
    out = tmp_path / "multi.csv"
    argv = ["multi", "--ks", "2", "--config", str(tiny_yaml), "--root", str(ROBOTTASKS9)]
    argv += ["--out", str(out), "--models", str(tmp_path / "models")]
    assert mt.main(argv) == 0
    (row,) = mt.read_rows(out)
    assert (row["k"], row["dimension"], row["dataset"]) == ("2", "12", "multi:2")
    assert row["tasks"] == "openbox,bottle2shelf"
    assert float(row["rmse_paper_units"]) > float(row["rmse"]) > 0
    # a job with a config file names its model file after the config, beside the default's
    assert Path(row["model"]).name == "manytasks-multi-2-s0-tiny.npz"
    assert Path(row["model"]).is_file()


@needs_robottasks
def test_profile_buckets_and_resume(tmp_path, tiny_yaml, capsys):
    out = tmp_path / "profile.json"
    argv = ["profile", "--k", "2", "--steps", "2", "--steps-lyapunov", "3", "--warmup", "1"]
    argv += ["--config", str(tiny_yaml), "--root", str(ROBOTTASKS9), "--out", str(out)]
    assert mt.main(argv) == 0
    printed = capsys.readouterr().out
    assert "stage shoot_f" in printed and "stage lyapunov" in printed
    entry = json.loads(out.read_text())["profiles"]["2"]
    assert entry["dimension"] == 12 and entry["command"].startswith("python experiments")
    for stage in ("shoot_f", "lyapunov"):
        r = entry["stages"][stage]
        assert r["steps"] == (2 if stage == "shoot_f" else 3)
        assert set(BUCKETS) <= set(r["buckets"])
        shares = [v["cprofile_share"] for v in r["buckets"].values()]
        assert sum(shares) == pytest.approx(1.0)
        assert r["buckets"]["networks"]["cprofile_s"] > 0
    assert entry["stages"]["shoot_f"]["buckets"]["solver"]["cprofile_s"] > 0
    assert mt.main(argv) == 0
    assert "skipped" in capsys.readouterr().out


def _untrained_model(path: Path) -> Path:
    from snmode_drake.model.snmode import SNMODE, SNMODEConfig

    # untrained, alpha and eps large: no stiff layer at the edge of V's ReHU zone, a fast sweep
    cfg = SNMODEConfig(alpha=1.0, eps=1.0, hidden=16, feature_hidden=16, icnn_hidden=16)
    SNMODE("R3xS3", [0.1, 0.0, 0.2, 0.5, 0.5, 0.5, 0.5], cfg, seed=0).save(path)
    return path


def test_stability_checks_each_model_once_and_the_report_shows_it(tmp_path, capsys):
    from experiments import report

    model = _untrained_model(tmp_path / "tiny-model.npz")
    out = tmp_path / "stability.json"
    argv = ["stability", "--model", str(model), "--starts", "20", "--points", "500"]
    argv += ["--max-steps", "3000", "--out", str(out)]
    assert mt.main(argv) == 0
    printed = capsys.readouterr().out
    assert "tiny-model.npz: verify passed; sweep 20/20 converged" in printed
    entry = json.loads(out.read_text())["models"]["tiny-model.npz"]
    assert entry["verify"]["passed"] and entry["verify"]["points"] >= 500
    assert entry["sweep"]["passed"] and entry["sweep"]["summary"]["converged"] == 20
    assert entry["sweep"]["settings"]["max_steps"] == 3000
    assert entry["model_config"]["eps"] == 1.0 and entry["command"].startswith("python experim")
    assert (tmp_path / entry["figure"]).is_file() and entry["figure"] == "stability-tiny-model.png"
    # a model already there is skipped (its stored verdict counts), --force checks it again
    assert mt.main(argv) == 0
    assert "already in" in capsys.readouterr().out
    text = "\n".join(report.stability_section(out))
    assert "| tiny-model.npz | 1 | 0.1 |" in text and "| passed (" in text and "20 / 20" in text
    assert "![tiny-model.npz](stability-tiny-model.png)" in text


def test_stability_bad_input_is_named(tmp_path, capsys):
    missing = tmp_path / "nope.npz"
    assert mt.main(["stability", "--model", str(missing), "--out", str(tmp_path / "s.json")]) == 2
    assert "nope.npz: file not found" in capsys.readouterr().err
    model = _untrained_model(tmp_path / "m.npz")
    assert mt.main(["stability", "--model", str(model), "--starts", "0"]) == 2
    assert "--starts: must be >= 1" in capsys.readouterr().err
    argv = ["stability", "--model", str(model), "--out", str(tmp_path / "no" / "s.json")]
    assert mt.main(argv) == 2
    assert "folder" in capsys.readouterr().err and not (tmp_path / "no").exists()
    assert not (tmp_path / "s.json").exists()


def test_rows_of_another_config_stand_beside_the_default_ones(tmp_path):
    from experiments import report

    default = tmp_path / "manytasks.json"
    default.write_text(json.dumps({"per_k": [{"k": 9, "rmse": 0.2424, "time_s": 215.3}]}))
    row = {"k": "9", "seed": "0", "rmse": "0.256", "time_s": "233.8", "peak_rss_mib": "436.6"}
    row |= {"config": "training/configs/x.yaml", "commit": "abc", "machine": "vm", "date": "d"}
    row |= {"command": "python experiments/manytasks.py multi --ks 9"}
    text = "\n".join(report.config_rows([row], default))
    assert "### k manipulators with `training/configs/x.yaml`" in text
    assert "| 9 | 0.256 | 0.2424 | 0.26 | 233.8 | 215.3 | 436.6 |" in text
    assert report.config_rows([], default) == []
    # two k: a linear fit of time against dimension (6k), like the default rows'
    two = [row, row | {"k": "2", "time_s": "107.8"}]
    text = "\n".join(report.config_rows(two, default))
    assert "over 2 rows: slope 3 s/dim, intercept 71.8 s, R^2 1." in text
    # rows of two configs in one file: each row names its config
    other = row | {"config": "training/configs/y.yaml", "rmse": "0.25"}
    text = "\n".join(report.config_rows([other, row], default))
    assert "with `training/configs/x.yaml`, `training/configs/y.yaml`" in text
    assert "| 9 | 0.256 | 0.2424 | 0.26 | 233.8 | 215.3 | 436.6 | `x.yaml` |" in text
    assert "| 9 | 0.25 | 0.2424 | 0.26 | 233.8 | 215.3 | 436.6 | `y.yaml` |" in text
    assert text.index("`x.yaml` |") < text.index("`y.yaml` |")
    # and no linear fit over rows of two configs at two k: their time is not one cost's
    text = "\n".join(report.config_rows([other | {"k": "2"}, row], default))
    assert "| 2 | 0.25 |" in text and "Linear fit" not in text


def test_best_per_k_takes_the_lowest_rmse_and_says_met_or_missed(tmp_path):
    from experiments import report

    def row(k, rmse, time_s, config):
        return {"k": str(k), "rmse": str(rmse), "time_s": str(time_s), "config": config}

    rows = [
        row(2, 0.078, 171.2, "training/configs/tuned/a.yaml"),
        row(2, 0.0304, 531.4, "training/configs/tuned/b.yaml"),  # lower: the one shown
        row(3, 0.13, 1700, "default"),  # loss and time both above the paper's 0.12 and 1636 s
    ]
    text = "\n".join(report.best_per_k(rows))
    assert "| 2 | 0.0304 | 0.05 | yes | 531.4 | 1429 | yes | `b.yaml` |" in text
    assert "| 3 | 0.13 | 0.12 | no | 1700 | 1636 | no | default |" in text
    assert "| 9 | — | 0.26 | — | — | 2794 | — | — |" in text  # no row for k = 9
    assert "Loss met for 1 of 8 k; time met for 1 of 8 k." in text
    assert report.best_per_k([]) == []


def test_profile_section_shows_each_buckets_share_per_stage(tmp_path):
    from experiments import report

    def bucket(c, t):
        return {"cprofile_share": c, "sampled_share": t}

    stage = {"shot": 55, "wall_s_per_step": 0.3434, "autograd_engine": bucket(0.36, 0.43)}
    stage["buckets"] = {b: bucket(0.2, 0.1) for b in report.PROFILE_BUCKETS}
    stage["buckets"]["manifold"] = bucket(0.45, 0.24)
    prov = {"command": "python experiments/manytasks.py profile --k 9", "config": "default"}
    prof = {"stages": {"shoot_f": stage}, "commit": "abc", "machine": "vm", "date": "d"} | prov
    path = tmp_path / "profile.json"
    path.write_text(
        json.dumps({"buckets": {"solver": "snmode_drake/solvers"}, "profiles": {"9": prof}})
    )
    text = "\n".join(report.profile_section(path))
    assert "| 9 | shoot_f | 55 | 0.3434 | 20 / 10 % | 20 / 10 % | 45 / 24 % | 20 / 10 % " in text
    assert "| 20 / 10 % | 36 / 43 % |" in text and "solver: snmode_drake/solvers" in text
    assert (
        "k = 9: `python experiments/manytasks.py profile --k 9`, config default, commit abc" in text
    )
    assert "_Missing" in "\n".join(report.profile_section(tmp_path / "none.json"))


@needs_robottasks
def test_floor_of_two_tasks_and_the_growth_the_paper_needs(tmp_path, capsys):
    out = tmp_path / "floor.json"
    argv = ["floor", "--ks", "2", "--growth", "1,5", "--root", str(ROBOTTASKS9)]
    assert mt.main([*argv, "--out", str(out)]) == 0
    row = json.loads(out.read_text())["floors"]["2"]
    assert row["dataset"] == "multi:2" and row["tasks"] == "openbox,bottle2shelf"
    # the demos of multi:2 start 0.036-0.105 apart, and every pair moves 0.15-0.41 apart
    assert row["floor"]["1"] == pytest.approx(0.07304, abs=5e-5)
    assert row["floor"]["5"] < row["floor"]["1"]
    g = row["least_growth_for_paper_loss"]
    assert 2.0 < g < 2.2  # a field must pull some pair of starts more than 2x apart
    from snmode_drake.analysis.metrics import separation_floor
    from snmode_drake.datasets import load

    ds = load("multi:2", root=ROBOTTASKS9)

    def floor(growth):
        return separation_floor(ds.manifold, ds.demos, ds.times, stride=10, growth=growth).rmse

    assert floor(g) <= 0.05 < floor(0.99 * g)
    # the numbers the docstring of `floor` quotes
    x, n = ds.demos[:, ::10], len(ds.demos)
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    starts = [float(ds.manifold.dist(x[i, 0], x[j, 0])) for i, j in pairs]
    widest = [float(np.max(ds.manifold.dist(x[i], x[j]))) for i, j in pairs]
    assert (round(min(starts), 3), round(max(starts), 3)) == (0.036, 0.105)
    assert (round(min(widest), 2), round(max(widest), 2)) == (0.15, 0.41)
    assert "growth 2.1" in capsys.readouterr().out


@pytest.mark.parametrize("growth", ["1,-2", "one", ""])
def test_floor_bad_growth_exits_2(growth, capsys):
    assert mt.main(["floor", "--growth", growth]) == 2
    assert "--growth" in capsys.readouterr().err
