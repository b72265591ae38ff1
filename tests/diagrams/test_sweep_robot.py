"""Level (b) of the stability sweep (diagrams/robot_sweep.py): the robot in Drake from perturbed
joint configurations and end-effector poses, serial, over spawned processes and through any executor
with ``map``; rows, CSV, plot, summary, exit status; unreachable starts and failing tasks
recorded, not raised. The real 100-rollout sweep of the embedded shelving model is ``slow``."""

from __future__ import annotations

import csv
import json
import math
import pickle
from argparse import Namespace
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pydrake")
pytest.importorskip("torch")

from loop_models import make_models  # noqa: E402

from diagrams import robot_sweep as sweep  # noqa: E402
from diagrams.robot_sweep import (  # noqa: E402
    CSV_COLUMNS,
    ERROR,
    UNREACHABLE,
    RobotSweepTask,
    make_tasks,
    robot_sweep,
    run_task,
    summarize,
    write_csv,
)
from diagrams.rollout import CONVERGED_POSITION  # noqa: E402
from snmode_drake.cli.sweep_robot import run_sweep_robot  # noqa: E402

#: small perturbations and short runs: the untrained test model converges in ~1.5 s
SMALL = {"joint_range": 0.05, "pose_range": (0.02, 5.0), "duration": 3.0}


@pytest.fixture(scope="module")
def models(tmp_path_factory, panda_cache_root):
    return make_models(tmp_path_factory.mktemp("loop-models"), panda_cache_root)


@pytest.fixture(scope="module")
def serial(models, panda_cache_root):
    """A 3 + 3 sweep run in this process."""
    return robot_sweep(
        models["R3xS3"], n_joint=3, n_pose=3, seed=1, workers=1, cache=panda_cache_root, **SMALL
    )


# --- tasks ------------------------------------------------------------------------------------
def test_tasks_are_seeded_picklable_and_inside_their_ranges(models, panda_cache_root):
    runner = sweep.get_runner(models["R3xS3"], (("cache", panda_cache_root),))
    q_nom = runner.default_start()
    X_nom = runner.fk(q_nom)
    kw = dict(n_joint=20, n_pose=20, joint_range=0.3, pose_range=(0.1, 30.0), duration=1.0)
    tasks = make_tasks(models["R3xS3"], q_nom, X_nom, seed=3, **kw)
    again = make_tasks(models["R3xS3"], q_nom, X_nom, seed=3, **kw)
    other = make_tasks(models["R3xS3"], q_nom, X_nom, seed=4, **kw)
    assert tasks == again and tasks != other
    assert pickle.loads(pickle.dumps(tasks)) == tasks
    assert [t.kind for t in tasks] == ["joint"] * 20 + ["pose"] * 20
    assert [t.index for t in tasks] == list(range(40))
    assert len({t.seed for t in tasks}) == 40
    dq = np.array([t.q0 for t in tasks[:20]]) - q_nom
    assert np.all(np.abs(dq) <= 0.3) and np.max(np.abs(dq)) > 0.25
    poses = np.array([t.X_WE0 for t in tasks[20:]])
    dp = poses[:, :3] - X_nom.translation()
    assert np.all(np.abs(dp) <= 0.1) and np.max(np.abs(dp)) > 0.08
    nominal = X_nom.rotation().ToQuaternion().wxyz()
    angles = np.degrees(sweep.angle_to(poses[:, 3:], nominal))
    assert np.all(angles <= 30.0 + 1e-9) and np.max(angles) > 20.0
    assert tasks[0].describe() == "+-0.3 rad" and tasks[-1].describe() == "+-0.1 m, +-30 deg"


def test_an_unreachable_start_is_recorded_not_raised(models, panda_cache_root):
    runner = sweep.get_runner(models["R3xS3"], (("cache", panda_cache_root),))
    q_nom = tuple(runner.default_start())
    far = RobotSweepTask(
        index=0,
        kind="pose",
        seed=0,
        perturbation=(2.0, 0.0),
        model_path=str(models["R3xS3"]),
        duration=1.0,
        q_nominal=q_nom,
        X_WE0=(1.8, 0.0, 0.5, 1.0, 0.0, 0.0, 0.0),
        options=(("cache", panda_cache_root),),
    )
    row = run_task(far)
    assert row["status"] == UNREACHABLE and not row["converged"]
    assert "out of reach" in row["message"]
    assert row["start_pose"] == list(far.X_WE0) and row["start_offset_m"] > 1.0
    # a task that cannot run at all is an error row, not an exception
    broken = RobotSweepTask(**{**far.__dict__, "model_path": "/nonexistent/model.npz"})
    row = run_task(broken)
    assert row["status"] == ERROR and "model file not found" in row["message"]
    s = summarize([row, run_task(far)])
    assert s["all"]["reachable"] == 0 and s["all"]["unreachable"] == 1
    assert s["all"]["errors"] == 1 and not s["passed"]


def test_the_models_own_path_is_checked_for_reach(models, panda_cache_root):
    """`model_path_out_of_reach` follows the model's Exp-Euler path from a start and solves IK
    along it: None while every checked pose is reachable; the summary names the rollouts
    whose path leaves the arm's reach."""
    runner = sweep.get_runner(models["R3xS3"], (("cache", panda_cache_root),))
    q0 = runner.default_start() + 0.05
    assert sweep.model_path_out_of_reach(runner, q0, 1.0, every=0.5) is None
    row = {
        "kind": "pose",
        "index": 7,
        "status": "stuck",
        "converged": False,
        "min_joint_margin_rad": 0.1,
        "model_path_out_of_reach_s": 1.25,
        "convergence_time_s": None,
        "final_position_error_m": 0.5,
        "final_orientation_error_deg": 40.0,
        "max_V_increase": 0.0,
    }
    s = summarize([row])
    assert s["all"]["path_out_of_reach"] == [("pose", 7, 1.25)] and not s["passed"]
    assert "leaves the arm's reach (kind index at s: pose 7 at 1.25)" in sweep.format_summary(s)


# --- sweeps -----------------------------------------------------------------------------------
def test_a_small_sweep_converges_and_reports(serial):
    assert [r["kind"] for r in serial] == ["joint"] * 3 + ["pose"] * 3
    for r in serial:
        assert r["status"] == "converged", r
        assert r["final_position_error_m"] <= CONVERGED_POSITION
        assert r["min_joint_margin_rad"] > 0
        assert len(r["start_pose"]) == 7 and len(r["q0"]) == 7
        assert r["start_offset_m"] > 0 and r["task_wall_s"] > 0
        assert r["model_path_out_of_reach_s"] is None  # checked for failures only
    pose = [r for r in serial if r["kind"] == "pose"]
    assert all(r["start_offset_m"] <= 0.02 * math.sqrt(3) + 1e-4 for r in pose)
    s = summarize(serial)
    assert s["passed"] and s["all"]["converged_fraction"] == 1.0
    assert s["joint"]["rollouts"] == s["pose"]["rollouts"] == 3
    assert s["all"]["max_convergence_time_s"] < SMALL["duration"]
    text = sweep.format_summary(s, "header")
    assert "PASS" in text and "100.0%" in text


def test_spawned_workers_and_any_executor_give_the_serial_rows(models, panda_cache_root, serial):
    """Each process builds its own runner; the rows do not depend on where a task ran."""
    keys = ("final_position_error_m", "final_orientation_error_deg", "convergence_time_s")
    kw = dict(n_joint=1, n_pose=1, seed=1, cache=panda_cache_root, **SMALL)
    pooled = robot_sweep(models["R3xS3"], workers=2, **kw)
    expected = [serial[0], serial[3]]  # the first joint and the first pose start

    class Recording:
        """Anything with `map` will do (Ray's Pool, Dask's executor, ...)."""

        calls = 0

        def map(self, fn, tasks):
            Recording.calls += 1
            with ThreadPoolExecutor(1) as pool:
                return list(pool.map(fn, tasks))

    through = robot_sweep(models["R3xS3"], executor=Recording(), **kw)
    assert Recording.calls == 1
    for rows in (pooled, through):
        for got, want in zip(rows, expected, strict=True):
            assert got["seed"] == want["seed"] and got["q0"] == want["q0"]
            for k in keys:
                assert got[k] == want[k], k


def test_bad_input_is_refused_before_any_rollout(models, panda_cache_root):
    for kwargs, match in [
        ({"n_joint": -1}, "n_joint"),
        ({"n_joint": 0, "n_pose": 0}, "at least one"),
        ({"joint_range": -0.1}, "joint_range"),
        ({"pose_range": (0.1,)}, "pose_range"),
        ({"duration": 0.0}, "duration"),
        ({"workers": 0}, "workers"),
    ]:
        with pytest.raises(ValueError, match=match):
            robot_sweep(models["R3xS3"], cache=panda_cache_root, **kwargs)
    with pytest.raises(ValueError, match="manifold"):
        robot_sweep(models["R3"], cache=panda_cache_root)
    with pytest.raises(ValueError, match="out of the Panda's reach"):
        robot_sweep(models["far"], cache=panda_cache_root)


# --- files and the command ----------------------------------------------------------------------
def test_csv_has_one_line_per_rollout(serial, tmp_path):
    path = write_csv(serial, tmp_path / "rows.csv")
    with open(path, newline="") as f:
        lines = list(csv.DictReader(f))
    assert len(lines) == len(serial) and tuple(lines[0]) == CSV_COLUMNS
    first = lines[0]
    assert first["kind"] == "joint" and first["status"] == "converged"
    assert float(first["final_position_error_mm"]) == pytest.approx(
        1e3 * serial[0]["final_position_error_m"]
    )
    assert float(first["q0_7"]) == serial[0]["q0"][6]
    assert not list(tmp_path.glob(".*.tmp"))  # written atomically, nothing left over


def _args(model, out_dir, **kw):
    base = dict(
        model=str(model),
        joint_starts=1,
        pose_starts=1,
        workers=1,
        duration=SMALL["duration"],
        seed=1,
        out_dir=str(out_dir),
        joint_range=SMALL["joint_range"],
        pose_range=list(SMALL["pose_range"]),
    )
    base.update(kw)
    return Namespace(**base)


def test_the_command_prints_the_table_writes_the_files_and_exits_0(
    models, tmp_path, capsys, monkeypatch, panda_cache_root
):
    monkeypatch.setenv("SNMODE_CACHE", str(panda_cache_root))
    out = tmp_path / "out"
    assert run_sweep_robot(_args(models["R3xS3"], out, ik_centering=0.5)) == 0
    text = capsys.readouterr().out
    assert json.loads((out / sweep.SUMMARY_NAME).read_text())["ik_centering_gain"] == 0.5
    assert "PASS" in text and "joint" in text and "pose" in text and "worst mm" in text
    for name in (sweep.CSV_NAME, sweep.PLOT_NAME, sweep.SUMMARY_NAME):
        assert (out / name).is_file() and (out / name).stat().st_size > 0
    assert (out / sweep.PLOT_NAME).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_command_exits_1_when_a_rollout_does_not_converge(
    models, tmp_path, capsys, monkeypatch, panda_cache_root
):
    monkeypatch.setenv("SNMODE_CACHE", str(panda_cache_root))
    args = _args(models["R3xS3"], tmp_path / "out", duration=0.2, pose_starts=0)
    assert run_sweep_robot(args) == 1
    assert "FAIL" in capsys.readouterr().out


def test_the_command_exits_2_on_bad_input(models, tmp_path, capsys, monkeypatch, panda_cache_root):
    monkeypatch.setenv("SNMODE_CACHE", str(panda_cache_root))
    a_file = tmp_path / "file"
    a_file.write_text("x")
    for args in (
        _args(tmp_path / "missing.npz", tmp_path / "out"),
        _args(models["R3xS3"], a_file),
        _args(models["R3xS3"], tmp_path / "out", joint_starts=-2),
        _args(models["R3"], tmp_path / "out"),
        _args(models["R3xS3"], tmp_path / "out", seed=-1),
        _args(models["R3xS3"], tmp_path / "out", ik_centering=-0.5),
    ):
        assert run_sweep_robot(args) == 2
        assert "snmode sweep:" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "out_dir, message",
    [
        ("/proc/x", "--out-dir /proc/x: cannot make it in /proc"),
        ("/sys", "--out-dir /sys: cannot write in /sys"),
        ("blocked", "sweep_robot.png: is a folder"),
    ],
)
def test_an_out_dir_that_cannot_be_written_is_refused_before_the_rollouts(
    models, tmp_path, capsys, monkeypatch, out_dir, message
):
    if out_dir.startswith("/") and not Path(out_dir).parent.is_dir():
        pytest.skip("needs Linux's /proc and /sys")
    if out_dir == "blocked":
        out_dir = tmp_path / "blocked"
        (out_dir / sweep.PLOT_NAME).mkdir(parents=True)
    import snmode_drake.cli.sweep_robot as cli_sweep_robot

    def no_rollouts(*args, **kwargs):
        raise AssertionError("a rollout ran before --out-dir was checked")

    monkeypatch.setattr(cli_sweep_robot, "robot_sweep", no_rollouts)
    assert run_sweep_robot(_args(models["R3xS3"], out_dir, force=True)) == 2
    err = capsys.readouterr().err
    assert err.startswith("snmode sweep: --out-dir ") and message in err


def test_a_shelving_sweep_reports_the_task_per_rollout(tmp_path, panda_cache_root):
    """In the shelving scene each row carries the task's outcome and the summary counts it
    over the converged rollouts from a clear start (the embedded model; 2 joint starts)."""
    model = Path(sweep.__file__).parents[1] / "snmode_drake" / "models" / "shelving.npz"
    rows = robot_sweep(
        model,
        n_joint=2,
        n_pose=0,
        seed=0,
        workers=1,
        cache=panda_cache_root,
        joint_range=0.05,
        duration=12.0,
        scene="shelving",
    )
    for r in rows:
        assert isinstance(r["shelving_success"], bool) and r["shelving_start_clear"]
        assert r["shelving_success"] == (r["shelving_reason"] == "")
        assert r["shelving_max_penetration_m"] >= 0
    s = summarize(rows)["all"]["shelving"]
    assert s["clear_converged"] == sum(r["converged"] for r in rows)
    assert s["succeeded"] == sum(r["converged"] and r["shelving_success"] for r in rows)
    text = sweep.format_summary(summarize(rows))
    assert f"shelving task (book upright on the board, no penetration): {s['succeeded']} of" in text
    write_csv(rows, tmp_path / "s.csv")
    with open(tmp_path / "s.csv", newline="", encoding="utf-8") as f:
        lines = list(csv.DictReader(f))
    assert [line["shelving_success"] for line in lines] == [
        str(r["shelving_success"]) for r in rows
    ]


# --- the real sweep -----------------------------------------------------------------------------
@pytest.mark.slow
def test_the_shelving_model_converges_from_100_perturbed_starts():
    """50 joint starts (+-0.3 rad) and 50 pose starts (+-10 cm, +-30 deg) of the embedded
    shelving model, 30 s each (~3 min on 2 workers): every reachable start converges to
    <= 2 mm and <= 1 deg within the joint limits (the issue's target). Measured: 100/100 on
    sweep seeds 0, 1 and 2 with the IK integrator's default centering gain 0; with 0.5, 99/100
    on seeds 0 and 1 (the pull towards the ready pose drove one start into a joint limit)."""
    model = Path(sweep.__file__).parents[1] / "snmode_drake" / "models" / "shelving.npz"
    if not model.is_file():
        pytest.skip("the embedded shelving model is not there")
    rows = robot_sweep(model, n_joint=50, n_pose=50, seed=0)
    s = summarize(rows)
    assert s["all"]["errors"] == 0 and s["all"]["reachable"] >= 80
    assert s["passed"], sweep.format_summary(s)
