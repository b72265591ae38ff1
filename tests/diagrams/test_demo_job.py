"""``snmode demo`` (diagrams/shelving_demo.py): the embedded shelving model's job, shortened — fewer
rollouts, a small sweep — through the CLI: the table, the files, the exit status."""

from __future__ import annotations

import csv
import re
import shutil
from pathlib import Path

import pytest

pytest.importorskip("pydrake")

from diagrams import shelving_demo as demo  # noqa: E402
from snmode_drake.cli import main  # noqa: E402

COLUMNS = (
    "rollout",
    "perturbation",
    "final pos err (mm)",
    "final ori err (deg)",
    "conv time (s)",
    "max V increase",
    "min joint margin (rad)",
    "converged",
    "task",
)


@pytest.fixture(autouse=True)
def panda_cache_env(panda_cache_root, monkeypatch):
    monkeypatch.setenv("SNMODE_CACHE", str(panda_cache_root))


def read_csv(path):
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def test_embedded_model_is_the_trained_shelving_model():
    from snmode_drake.runtime import load_model

    path = demo.embedded_model_path()
    model = load_model(path)
    assert path.name == "shelving.npz" and model.manifold.name == "R3xS3"
    assert model.provenance["dataset"] == "shelving"
    assert model.provenance["command"].startswith("snmode train --dataset shelving")
    assert "--config training/configs/shelving.yaml" in model.provenance["command"]
    line = demo.provenance_line(model, path, embedded=True)
    assert "(embedded)" in line and "trained by `snmode train --dataset shelving" in line
    assert f"RMSE {model.provenance['rmse']:.4g}" in line


def test_perturbations_alternate_joints_and_pose_seeded():
    perts = demo.perturbations(4, seed=2)
    assert [p.name for p in perts] == ["nominal", "1", "2", "3", "4"]
    assert perts[0].text == "none" and perts[0].seed is None
    assert perts[1].text == "joints ±0.3 rad" and perts[1].seed == 2001
    assert perts[2].text == "pose ±10 cm ±30°" and perts[2].seed == 2002
    assert perts[3].joints == 0.3 and perts[4].pose == (0.1, 30.0)


def test_demo_runs_the_rollouts_prints_the_table_and_writes_the_files(tmp_path, capsys):
    out = tmp_path / "demo"
    argv = ["demo", "--out", str(out), "--perturbed", "1", "--sweep-starts", "40", "--no-record"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    lines = text.splitlines()
    assert lines[0].startswith(f"model {demo.embedded_model_path()} (embedded); R3xS3")
    header = next(line for line in lines if line.startswith("rollout"))
    assert all(c in header for c in COLUMNS)
    nominal = next(line for line in lines if line.startswith("nominal "))
    # converged, and the shelving task done: the book upright on the board, no penetration
    assert nominal.split()[-2:] == ["yes", "ok"]
    first = next(line for line in lines if line.startswith("1 "))
    assert "joints ±0.3 rad" in first and " yes " in first
    assert "converged (<= 2 mm, <= 1 deg): 2 of 2 reachable rollouts (100%); total time" in text
    # rollout 1's drawn start (seed 1) had the book 48 mm inside the table: lifted clear, it
    # shelves the book too
    assert first.split()[-1] == "ok"
    assert (
        "task (book upright on the shelf board, hand and book never 1 mm into the table or "
        "shelf): 2 of 2 converged rollouts from a clear start\n"
    ) in text
    assert re.search(r"\n  \d+ of 40 starts off the cut locus converged \(", text)
    rows = read_csv(out / "rollouts.csv")
    assert [r["rollout"] for r in rows] == ["nominal", "1"]
    for r in rows:
        assert r["converged"] == "1" and r["status"] == "converged"
        assert float(r["final_position_error_mm"]) <= 2.0
        assert float(r["final_orientation_error_deg"]) <= 1.0
        assert 0 < float(r["convergence_time_s"]) < 20.0
        assert float(r["min_joint_margin_rad"]) > 0
    assert rows[0]["shelving_success"] == "1" and rows[0]["shelving_reason"] == ""
    assert float(rows[0]["shelving_max_penetration_mm"]) <= 1.0
    assert float(rows[0]["shelving_upright_deg"]) < 1.0
    assert rows[1]["shelving_start_clear"] == "1" and rows[1]["shelving_success"] == "1"
    for name in ("rollouts.png", "sweep.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    assert not (out / "recording.html").exists()


def test_demo_too_short_to_converge_exits_1_and_records(tmp_path, capsys):
    out = tmp_path / "short"
    argv = ["demo", "--out", str(out), "--perturbed", "0", "--duration", "2"]
    assert main([*argv, "--sweep-starts", "0"]) == 1
    text = capsys.readouterr().out
    nominal = next(line for line in text.splitlines() if line.startswith("nominal "))
    assert "no (not converged)" in nominal
    assert "0 of 1 reachable rollouts (0%)" in text
    html = (out / "recording.html").read_text(encoding="utf-8")
    assert html.lstrip().lower().startswith("<!doctype html") or "<html" in html[:2000].lower()
    assert len(html) > 1_000_000  # the Panda's meshes are embedded
    assert not (out / "sweep.png").exists()


def test_unreachable_start_is_reported_and_left_out_of_the_status(tmp_path, capsys, monkeypatch):
    def perts(n, seed):
        # 1.5 m per axis from the book on the table: out of the Panda's reach
        return [demo.Perturbation("nominal"), demo.Perturbation("far", pose=(1.5, 0.0), seed=3)]

    monkeypatch.setattr(demo, "perturbations", perts)
    out = tmp_path / "far"
    argv = ["demo", "--out", str(out), "--duration", "10", "--sweep-starts", "0", "--no-record"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    far = next(line for line in text.splitlines() if line.startswith("far "))
    assert "unreachable start" in far
    assert "1 of 1 reachable rollouts (100%), 1 start(s) out of reach" in text
    assert "rollout far: the perturbed start pose" in text
    rows = read_csv(out / "rollouts.csv")
    assert [r["status"] for r in rows] == ["converged", "unreachable"]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--out", "model.npz"], "the Drake demo writes a folder"),
        (["--model", "no-such-model.npz"], "no-such-model.npz"),
        (["--perturbed", "-1"], "--perturbed must be >= 0"),
        (["--seed", "-1"], "--seed must be an integer >= 0, got -1"),
    ],
)
def test_bad_input_exits_2(argv, message, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["demo", *argv]) == 2
    assert message in capsys.readouterr().err


def test_a_folder_of_an_earlier_demo_is_refused_without_force(tmp_path, capsys):
    out = tmp_path / "demo"
    out.mkdir()
    (out / "rollouts.csv").write_text("an earlier run")
    for extra in ([], ["--train"]):
        assert main(["demo", "--out", str(out), *extra]) == 2
        assert "holds an earlier demo's rollouts.csv; --force" in capsys.readouterr().err
    assert (out / "rollouts.csv").read_text() == "an earlier run"


def _no_rollouts(*args, **kwargs):
    raise AssertionError("a rollout ran before --out was checked")


@pytest.mark.parametrize(
    ("out", "message"),
    [
        ("/proc/x", "--out /proc/x: cannot make it in /proc"),
        ("/proc/x/y", "--out /proc/x/y: cannot make it in /proc"),
        ("/sys", "--out /sys: cannot write in /sys"),
    ],
)
def test_an_out_folder_that_cannot_be_written_is_refused_before_the_rollouts(
    out, message, capsys, monkeypatch
):
    if not Path("/proc").is_dir() or not Path("/sys").is_dir():
        pytest.skip("needs Linux's /proc and /sys")
    monkeypatch.setattr(demo, "run_rollouts", _no_rollouts)
    assert main(["demo", "--out", out, "--force"]) == 2
    assert capsys.readouterr().err.startswith(f"snmode demo: {message}")


def test_an_output_file_blocked_by_a_folder_is_refused_before_the_rollouts(
    tmp_path, capsys, monkeypatch
):
    monkeypatch.setattr(demo, "run_rollouts", _no_rollouts)
    out = tmp_path / "demo"
    (out / "sweep.png").mkdir(parents=True)
    assert main(["demo", "--out", str(out), "--force"]) == 2
    assert f"--out {out / 'sweep.png'}: is a folder" in capsys.readouterr().err
    # without a sweep, sweep.png is not written: the folder is no obstacle
    with pytest.raises(AssertionError, match="a rollout ran"):
        main(["demo", "--out", str(out), "--force", "--sweep-starts", "0", "--no-record"])


def test_train_trains_on_shelving_into_the_folder_then_runs_it(tmp_path, capsys, monkeypatch):
    """--train hands `snmode train` a request it accepts (checked with its own `prepare`, which
    loads the dataset and config) and runs the job on the file it writes; the training itself
    is replaced by a copy of the embedded model."""
    pytest.importorskip("torch")
    import snmode_drake.cli.train
    import training.run

    seen = {}

    def fake_train_and_report(req, **kwargs):
        job = training.run.prepare(req)
        seen.update(dataset=job.ds.name, seed=req.seed, out=req.out, quiet=req.quiet)
        seen.update(lyapunov=(job.cfg.lyapunov_projection, job.cfg.lyapunov_alive))
        shutil.copy(demo.embedded_model_path(), req.out)
        return 0

    monkeypatch.setattr(snmode_drake.cli.train, "train_and_report", fake_train_and_report)
    out = tmp_path / "trained"
    argv = ["demo", "--train", "--out", str(out), "--seed", "3", "--perturbed", "0"]
    rc = main([*argv, "--duration", "1", "--sweep-starts", "0", "--no-record"])
    assert rc == 1  # 1 s is too short to converge; the wiring is what is tested
    assert seen == dict(
        dataset="shelving",
        seed=3,
        out=str(out / "shelving.npz"),
        quiet=False,
        lyapunov=(0.0, 0.0),  # training/configs/shelving.yaml, the embedded model's config
    )
    assert capsys.readouterr().out.startswith(f"model {out / 'shelving.npz'}; R3xS3")
