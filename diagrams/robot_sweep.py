"""Stability sweep, level (b): the whole robot in Drake from many perturbed starts, in parallel.

``snmode sweep MODEL --level robot`` (`snmode_drake.cli.sweep_robot.run_sweep_robot`; level (a), the
field alone, is `snmode_drake.analysis.field_sweep`) runs the closed loop of `diagrams.rollout` from
``n_joint`` perturbed initial joint configurations and ``n_pose`` perturbed end-effector poses
and measures what the stability guarantee promises on the real arm: every start inside the
reachable workspace converges to within 2 mm and 1 deg of the goal (`CONVERGED_POSITION`,
`CONVERGED_ANGLE_DEG`), never crossing a joint limit.

    rows = robot_sweep("shelving.npz", n_joint=50, n_pose=50, workers=2)
    write_csv(rows, "out/sweep_robot.csv")   # the picture: diagrams.sweep_plot.plot_sweep

Starts. The nominal start is the model's (`RolloutRunner.default_start`: inverse kinematics of
its first demonstration pose, else the ready pose). A ``"joint"`` start moves every joint of it
by a uniform ``[-joint_range, joint_range]`` rad (then clipped into the IK integrator's joint
limits); a ``"pose"`` start moves its TCP by a uniform ``[-M, M]^3`` m offset and turns it
about a uniform random axis (world frame) by a uniform angle in ``[-DEG, DEG]`` deg
(``pose_range = (M, DEG)``), solved by inverse kinematics seeded at the nominal start. A pose
that inverse kinematics cannot reach within the joint limits is recorded with status
``"unreachable start"``: it says where the workspace ends, not how the controller behaves, and
is left out of the convergence figures. Each start is drawn in the parent from its own seed
(`numpy.random.SeedSequence` of ``(seed, kind, index)``, recorded), so a sweep is reproducible
and independent of how its tasks are spread over processes.

Tasks and executors. Every rollout is a picklable `RobotSweepTask` (kind, seed, perturbation
range, the concrete start, the model's path, the duration, the runner's options) run by
`run_task`, a module-level function: each process builds one `RolloutRunner` (one diagram, one
Simulator) per model and options on its first task and keeps it in a module global for the
next ones. `run_task` never raises: a failure inside a task is recorded with status
``"error"`` and its message. The default executor is a
`concurrent.futures.ProcessPoolExecutor` over ``workers`` local processes (default: the CPU
count) started with the ``spawn`` method (Drake's threads and a forked parent do not mix; a
fresh interpreter imports pydrake in ~1-2 s); ``workers=1`` runs the tasks one after the other
in this process. Children get single-threaded OpenBLAS (``OPENBLAS_NUM_THREADS=1`` etc., unless
set): the parallelism is the processes, and spinning BLAS threads made the batch evaluation of
``V`` after a rollout ~10x dearer on the 2-core machine.

Any object with the ``map(fn, iterable)`` method of `concurrent.futures.Executor` (results in
order) can run the tasks instead (``executor=``), e.g. a cluster engine's:

- Ray: ``from ray.util.multiprocessing import Pool; robot_sweep(path, executor=Pool())``
  (its ``Pool.map`` ships `run_task` and the tasks to the cluster's workers);
- Dask: ``from distributed import Client; robot_sweep(path,
  executor=Client(address).get_executor())`` (a `concurrent.futures.Executor` on the
  cluster).

The model file must then be readable at the same path on every worker, and the workers need
this package and Drake installed; the tasks and the returned rows are plain Python data.

Output. One row (a dict) per rollout, in task order: `RolloutResult.summary` plus ``kind``,
``index``, ``seed``, ``perturbation`` (the range, text), the start (joints ``q0``, TCP pose
``start_pose`` ``[p (m), q wxyz]``; for an unreachable start the pose asked for), its distance
from the nominal start (``start_offset_m``, ``start_offset_deg``), for a rollout that did not
converge ``model_path_out_of_reach_s`` (`model_path_out_of_reach`: the first time at which the
model's own path from that start leaves the arm's reach, else None), ``message`` and
``task_wall_s`` (the task's wall time in its process: IK and measurement included, and for a
process's first task the building of its runner). In the shelving scene the rows also have the
task's outcome (`diagrams.task.TaskOutcome.summary`, keys ``shelving_*``), and `summarize`
counts it over the converged rollouts whose start is clear of the table and shelf. Spawned
workers silence Drake's warnings (the IK integrator logs each "stuck" episode; the rows count
its failures).
`write_csv` writes them (one line per rollout, `CSV_COLUMNS`, atomically),
`diagrams.sweep_plot.plot_sweep` draws the final errors (mm against deg, with the 2 mm / 1 deg
box), the convergence times and the start positions coloured by outcome, `summarize` and
`format_summary` make the table `run_sweep_robot` prints."""

from __future__ import annotations

import contextlib
import math
import multiprocessing
import os
import sys
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from diagrams.rollout import (
    RolloutRunner,
    angle_to,
)
from diagrams.task import CSV_FIELDS as TASK_CSV_FIELDS
from diagrams.task import csv_cells as task_csv_cells
from snmode_drake.checks import check_positive
from snmode_drake.fileio import write_csv_atomic

KINDS = ("joint", "pose")
#: seconds simulated per rollout by default (the embedded shelving model converged within 11 s
#: from the starts tried while writing this, 5.2 s from the nominal one; alpha = 0.1 makes the
#: guaranteed rate slow)
DEFAULT_DURATION = 30.0
DEFAULT_JOINT_RANGE = 0.3
DEFAULT_POSE_RANGE = (0.10, 30.0)
UNREACHABLE = "unreachable start"
#: `model_path_out_of_reach`: seconds between the poses checked, random IK seeds besides three
PATH_CHECK_EVERY = 0.25
PATH_CHECK_SEEDS = 6
ERROR = "error"
#: the most joint or pose starts of one robot sweep
MAX_STARTS = 100_000
CSV_NAME = "sweep_robot.csv"
PLOT_NAME = "sweep_robot.png"
SUMMARY_NAME = "sweep_robot.json"
#: environment of the worker processes, unless already set: one BLAS thread each
SINGLE_THREADED = {
    "OPENBLAS_NUM_THREADS": "1",
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
}
CSV_COLUMNS = (
    "kind",
    "index",
    "seed",
    "perturbation",
    "status",
    "converged",
    "final_position_error_mm",
    "final_orientation_error_deg",
    "convergence_time_s",
    "max_V_increase",
    "max_V_increase_relative",
    "min_joint_margin_rad",
    "path_deviation_mm",
    "path_deviation_deg",
    "start_x_m",
    "start_y_m",
    "start_z_m",
    "start_qw",
    "start_qx",
    "start_qy",
    "start_qz",
    "start_offset_m",
    "start_offset_deg",
    *(f"q0_{j}" for j in range(1, 8)),
    "diff_ik_failures",
    "model_path_out_of_reach_s",
    "simulated_s",
    "wall_time_s",
    "real_time_factor",
    "task_wall_s",
    *TASK_CSV_FIELDS,
    "message",
)


@dataclass(frozen=True)
class RobotSweepTask:
    """One rollout of a robot sweep: picklable, self-contained (see the module docstring).

    Attributes:
        index: position in the sweep (0-based, joint starts first).
        kind: ``"joint"`` or ``"pose"``.
        seed: the seed its start was drawn from.
        perturbation: the range sampled: ``(rad,)`` for joints, ``(m, deg)`` for poses.
        model_path: the model file (readable where the task runs).
        duration: s simulated.
        q_nominal: the nominal start (rad), the IK seed of a pose start.
        q0: a joint start (rad), or None.
        X_WE0: a pose start ``[p (m), q wxyz]``, or None.
        options: keyword arguments of `RolloutRunner` as sorted ``(name, value)`` pairs.
    """

    index: int
    kind: str
    seed: int
    perturbation: tuple[float, ...]
    model_path: str
    duration: float
    q_nominal: tuple[float, ...]
    q0: tuple[float, ...] | None = None
    X_WE0: tuple[float, ...] | None = None
    options: tuple[tuple[str, object], ...] = ()

    def describe(self) -> str:
        """The perturbation range as text (``"+-0.3 rad"``, ``"+-0.1 m, +-30 deg"``)."""
        if self.kind == "joint":
            return f"+-{self.perturbation[0]:g} rad"
        return f"+-{self.perturbation[0]:g} m, +-{self.perturbation[1]:g} deg"


# --- workers ----------------------------------------------------------------------------------
#: this process's runners, by (model path, options): built on a process's first task
_RUNNERS: dict[tuple, RolloutRunner] = {}


def get_runner(model_path, options: tuple[tuple[str, object], ...] = ()) -> RolloutRunner:
    """This process's `RolloutRunner` for ``model_path`` and ``options`` (built once, then
    reused: one diagram and one Simulator per process)."""
    key = (os.fspath(model_path), tuple(options))
    runner = _RUNNERS.get(key)
    if runner is None:
        runner = _RUNNERS[key] = RolloutRunner(os.fspath(model_path), **dict(options))
    return runner


def run_task(task: RobotSweepTask) -> dict:
    """Run one `RobotSweepTask` in this process and return its row (module docstring). Never
    raises: an unreachable pose start gets status ``"unreachable start"``, any other failure
    ``"error"``, both with ``message``."""
    t0 = time.perf_counter()
    row = {
        "kind": task.kind,
        "index": int(task.index),
        "seed": int(task.seed),
        "perturbation": task.describe(),
        "message": "",
    }
    try:
        runner = get_runner(task.model_path, task.options)
        X_nominal = _pose_vector(runner.fk(task.q_nominal))
        if task.kind == "joint":
            q_start = runner.start(q0=task.q0)
        else:
            try:
                q_start = runner.start(q0=task.q_nominal, X_WE0=task.X_WE0)
            except ValueError as e:
                row.update(_unreached(task, X_nominal, str(e)))
                row["task_wall_s"] = time.perf_counter() - t0
                return row
        result = runner.run(q0=q_start, duration=task.duration)
    except Exception as e:  # recorded, so one bad task does not lose a sweep
        row.update(_unreached(task, None, f"{type(e).__name__}: {e}", status=ERROR))
        row["task_wall_s"] = time.perf_counter() - t0
        return row
    row.update(result.summary())
    start = _pose_vector(runner.fk(result.q0))
    row["start_pose"] = start.tolist()
    row["start_offset_m"], row["start_offset_deg"] = _offset(start, X_nominal)
    row["model_path_out_of_reach_s"] = None
    if not result.converged:
        try:
            row["model_path_out_of_reach_s"] = model_path_out_of_reach(
                runner, result.q0, task.duration
            )
        except Exception as e:  # a diagnosis only
            row["message"] = f"path check failed: {type(e).__name__}: {e}"
    row["task_wall_s"] = time.perf_counter() - t0
    return row


def model_path_out_of_reach(
    runner: RolloutRunner, q_start, duration: float, every: float = PATH_CHECK_EVERY
) -> float | None:
    """Where the learned field itself leads out of the arm's reach: the model's own flow
    (`diagrams.rollout.model_path`, a perfect kinematic robot) from the TCP pose at
    ``q_start``, checked every ``every`` s of its ``duration`` by inverse kinematics within the
    joint limits (seeded at the previous solution, the goal's joints, the ready pose and
    `PATH_CHECK_SEEDS` random ones). Returns the first time (s) with no solution, or None
    when every checked pose is reachable. For rollouts that did not converge: it tells a field
    that leaves the workspace from a loop that fails to follow a reachable path."""
    from diagrams.ik import IKError
    from diagrams.rollout import model_path, pose_from_vector

    model, panda = runner.model, runner.panda
    if model.manifold.name != "R3xS3":
        return None
    dt = runner.loop.control_period
    scale = runner.loop.snmode.position_scale
    X = runner.fk(q_start)
    x = model.align(np.concatenate([scale * X.translation(), X.rotation().ToQuaternion().wxyz()]))
    stride = max(1, round(every / dt))
    rng = np.random.default_rng(0)
    q = np.asarray(q_start, dtype=np.float64)
    ticks = np.arange(round(duration / dt) + 1)
    path = model_path(model, x, ticks * dt)
    for k in ticks[::stride]:
        x = path[k]
        target = pose_from_vector(np.concatenate([x[:3] / scale, x[3:]]))
        seeds = [q, runner.goal_q, panda.q_ready]
        seeds += [rng.uniform(panda.q_lower, panda.q_upper) for _ in range(PATH_CHECK_SEEDS)]
        for seed in seeds:
            try:
                q = runner.ik(target, seed)
                break
            except IKError:
                continue
        else:
            return float(k * dt)
    return None


def _unreached(task: RobotSweepTask, X_nominal, message: str, status: str = UNREACHABLE) -> dict:
    start = None if task.X_WE0 is None else np.asarray(task.X_WE0, dtype=np.float64)
    offset = (math.nan, math.nan)
    if start is not None and X_nominal is not None:
        offset = _offset(start, X_nominal)
    return {
        "status": status,
        "converged": False,
        "start_pose": None if start is None else start.tolist(),
        "start_offset_m": offset[0],
        "start_offset_deg": offset[1],
        "q0": None if task.q0 is None else list(task.q0),
        "message": message,
    }


def _pose_vector(X) -> np.ndarray:
    return np.concatenate([X.translation(), X.rotation().ToQuaternion().wxyz()])


def _offset(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """Distance (m) and rotation angle (deg) between poses ``[p, q wxyz]``."""
    return (
        float(np.linalg.norm(a[:3] - b[:3])),
        float(np.degrees(angle_to(a[3:][None], b[3:] / np.linalg.norm(b[3:])))[0]),
    )


# --- the sweep --------------------------------------------------------------------------------
def make_tasks(
    model_path,
    q_nominal,
    X_nominal,
    *,
    n_joint: int,
    n_pose: int,
    joint_range: float,
    pose_range: tuple[float, float],
    duration: float,
    seed: int,
    options: dict | None = None,
) -> list[RobotSweepTask]:
    """The tasks of a sweep: ``n_joint`` joint starts then ``n_pose`` pose starts around
    ``q_nominal`` (rad; its TCP pose ``X_nominal``, a `RigidTransform`), each drawn from the
    seed ``SeedSequence((seed, kind, index))`` (module docstring)."""
    from pydrake.common.eigen_geometry import AngleAxis
    from pydrake.math import RotationMatrix

    q_nominal = tuple(float(v) for v in q_nominal)
    opts = tuple(sorted((options or {}).items()))
    path = os.fspath(model_path)
    R_nominal, p_nominal = X_nominal.rotation(), X_nominal.translation()
    m, deg = (float(v) for v in pose_range)
    tasks = []
    for kind, n in (("joint", n_joint), ("pose", n_pose)):
        for i in range(n):
            task_seed = int(
                np.random.SeedSequence([int(seed), KINDS.index(kind), i]).generate_state(1)[0]
            )
            rng = np.random.default_rng(task_seed)
            common = dict(
                index=len(tasks),
                kind=kind,
                seed=task_seed,
                model_path=path,
                duration=float(duration),
                q_nominal=q_nominal,
                options=opts,
            )
            if kind == "joint":
                q0 = np.asarray(q_nominal) + rng.uniform(-joint_range, joint_range, size=7)
                task = RobotSweepTask(
                    perturbation=(float(joint_range),), q0=tuple(q0.tolist()), **common
                )
            else:
                axis = rng.normal(size=3)
                axis /= np.linalg.norm(axis)
                angle = math.radians(rng.uniform(-deg, deg))
                R = RotationMatrix(AngleAxis(angle, axis)).multiply(R_nominal)
                p = p_nominal + rng.uniform(-m, m, size=3)
                X = np.concatenate([p, R.ToQuaternion().wxyz()])
                task = RobotSweepTask(perturbation=(m, deg), X_WE0=tuple(X.tolist()), **common)
            tasks.append(task)
    return tasks


def robot_sweep(
    model_path,
    *,
    n_joint: int = 50,
    n_pose: int = 50,
    joint_range: float = DEFAULT_JOINT_RANGE,
    pose_range: tuple[float, float] = DEFAULT_POSE_RANGE,
    duration: float = DEFAULT_DURATION,
    seed: int = 0,
    executor=None,
    workers: int | None = None,
    progress: bool = False,
    **runner_options,
) -> list[dict]:
    """Run the robot sweep of ``model_path`` (module docstring) and return one row per
    rollout, in task order.

    Args:
        model_path: the model file (R3xS3 or S3; `RolloutRunner`).
        n_joint, n_pose: number of joint and pose starts (>= 0, not both 0).
        joint_range: rad, half-width of the uniform joint perturbation.
        pose_range: ``(m, deg)``, half-widths of the TCP offset and turn.
        duration: s simulated per rollout.
        seed: seeds every start (with the kind and index).
        executor: anything with ``map(fn, iterable)`` of `concurrent.futures.Executor`
            (e.g. Ray's ``Pool``, Dask's ``Client.get_executor()``); None: local processes.
        workers: local processes when ``executor`` is None (default: the CPU count); 1 runs
            the tasks serially in this process.
        progress: a progress bar on stderr.
        runner_options: keyword arguments of `RolloutRunner` (``scene``, ``control_period``,
            ...; they must be picklable).

    Raises ValueError for bad numbers, a model the loop cannot run (missing file, wrong
    manifold, unreachable goal) or an unreachable nominal start, before any rollout runs;
    RuntimeError when a worker process dies.
    """
    for name, v in (("n_joint", n_joint), ("n_pose", n_pose)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise ValueError(f"{name} must be an integer >= 0, got {v!r}")
        if v > MAX_STARTS:
            raise ValueError(
                f"{name} must be at most {MAX_STARTS:,} (each start is a Drake simulation of "
                f"seconds), got {v}"
            )
    if n_joint + n_pose == 0:
        raise ValueError("a robot sweep needs at least one start (n_joint + n_pose >= 1)")
    try:
        pm, pdeg = (float(v) for v in pose_range)
    except (TypeError, ValueError):
        raise ValueError(f"pose_range must be (metres, degrees), got {pose_range!r}") from None
    for name, v in (("joint_range", joint_range), ("pose_range metres", pm), ("degrees", pdeg)):
        check_positive(name, v, zero_ok=True)
    check_positive("duration", duration, unit="seconds")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)):
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    if workers is not None and workers < 1:
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    options = tuple(sorted(runner_options.items()))
    # checks the model, the goal and the nominal start here, before dispatching anything
    runner = get_runner(model_path, options)
    q_nominal = runner.default_start()
    tasks = make_tasks(
        model_path,
        q_nominal,
        runner.fk(q_nominal),
        n_joint=n_joint,
        n_pose=n_pose,
        joint_range=float(joint_range),
        pose_range=(pm, pdeg),
        duration=float(duration),
        seed=seed,
        options=dict(options),
    )
    bar = _progress(len(tasks)) if progress else None
    try:
        if executor is not None:
            return _collect(executor.map(run_task, tasks), bar)
        workers = min(os.cpu_count() or 1, len(tasks)) if workers is None else workers
        if workers == 1:
            return _collect(map(run_task, tasks), bar)
        context = multiprocessing.get_context("spawn")
        try:
            with (
                _environment(SINGLE_THREADED),
                ProcessPoolExecutor(
                    max_workers=workers, mp_context=context, initializer=_quiet_worker
                ) as pool,
            ):
                return _collect(pool.map(run_task, tasks), bar)
        except BrokenProcessPool as e:
            raise RuntimeError(
                f"a worker process of the robot sweep died ({e}); spawned workers import the "
                "main module, which must then not start work itself (an `if __name__ == "
                "'__main__':` guard); workers=1 runs the sweep in this process"
            ) from None
    finally:
        if bar is not None:
            bar.close()


def _quiet_worker() -> None:
    """Initializer of the spawned workers: Drake's warnings off (the IK integrator logs every
    start and end of a "stuck" episode; the rows count its failures)."""
    import logging

    logging.getLogger("drake").setLevel(logging.ERROR)


def _collect(results, bar) -> list[dict]:
    rows = []
    for row in results:
        rows.append(row)
        if bar is not None:
            bar.update(1)
    return rows


def _progress(total: int):
    from tqdm import tqdm

    return tqdm(total=total, desc="robot sweep", unit="rollout", file=sys.stderr)


@contextlib.contextmanager
def _environment(values: dict):
    """Set the environment variables in ``values`` that are unset (for the processes started
    meanwhile), and restore them afterwards."""
    added = [k for k in values if k not in os.environ]
    try:
        for k in added:
            os.environ[k] = values[k]
        yield
    finally:
        for k in added:
            os.environ.pop(k, None)


# --- figures, files -----------------------------------------------------------------------------
def is_reachable(row: dict) -> bool:
    return row["status"] not in (UNREACHABLE, ERROR)


def meets_target(row: dict) -> bool:
    """Converged (2 mm, 1 deg, staying there) and never at or past a joint limit."""
    margin = row.get("min_joint_margin_rad")
    return bool(row["converged"]) and margin is not None and margin > 0


def summarize(rows: Sequence[dict]) -> dict:
    """The sweep's figures, overall and per kind: rollouts, reachable, converged, meeting the
    target, worst final errors (mm, deg), longest convergence time (s), smallest joint margin
    (rad), largest V increase, errors; and ``passed`` (every reachable rollout meets the
    target and none failed to run)."""

    def figures(rs) -> dict:
        reach = [r for r in rs if is_reachable(r)]

        def worst(key, fn, scale=1.0):
            vals = [r[key] for r in reach if r.get(key) is not None]
            vals = [v for v in vals if math.isfinite(v)]
            return scale * fn(vals) if vals else None

        times = [r["convergence_time_s"] for r in reach if r["convergence_time_s"] is not None]
        return {
            "rollouts": len(rs),
            "reachable": len(reach),
            "unreachable": sum(r["status"] == UNREACHABLE for r in rs),
            "errors": sum(r["status"] == ERROR for r in rs),
            "converged": sum(bool(r["converged"]) for r in reach),
            "met_target": sum(meets_target(r) for r in reach),
            "converged_fraction": (
                sum(bool(r["converged"]) for r in reach) / len(reach) if reach else None
            ),
            "worst_final_position_error_mm": worst("final_position_error_m", max, 1e3),
            "worst_final_orientation_error_deg": worst("final_orientation_error_deg", max),
            "max_convergence_time_s": max(times) if times else None,
            "min_joint_margin_rad": worst("min_joint_margin_rad", min),
            "max_V_increase": worst("max_V_increase", max),
            "max_path_deviation_mm": worst("path_deviation_m", max, 1e3),
            "max_path_deviation_deg": worst("path_deviation_deg", max),
            "limit_crossings": sum(
                (r.get("min_joint_margin_rad") or 0.0) < 0 for r in rs if r["status"] != UNREACHABLE
            ),
            "statuses": {s: sum(r["status"] == s for r in rs) for s in sorted(_statuses(rs))},
            # the shelving scene's task (`diagrams.task`), over converged rollouts whose start
            # is clear of the table and shelf; None in other scenes
            "shelving": None
            if not any("shelving_success" in r for r in reach)
            else {
                "clear_converged": sum(
                    bool(r["converged"]) and bool(r.get("shelving_start_clear")) for r in reach
                ),
                "succeeded": sum(
                    bool(r["converged"])
                    and bool(r.get("shelving_start_clear"))
                    and bool(r.get("shelving_success"))
                    for r in reach
                ),
                "start_in_scene": sum(
                    "shelving_start_clear" in r and not r["shelving_start_clear"] for r in reach
                ),
            },
            "path_out_of_reach": [
                (r["kind"], r["index"], r["model_path_out_of_reach_s"])
                for r in reach
                if r.get("model_path_out_of_reach_s") is not None
            ],
        }

    out = {"all": figures(rows)}
    for kind in KINDS:
        rs = [r for r in rows if r["kind"] == kind]
        if rs:
            out[kind] = figures(rs)
    a = out["all"]
    out["passed"] = a["errors"] == 0 and a["met_target"] == a["reachable"]
    return out


def _statuses(rows) -> set:
    return {r["status"] for r in rows}


def format_summary(summary: dict, header: str = "") -> str:
    """The table `run_sweep_robot` prints."""

    def g(v, fmt):
        return "-" if v is None else format(v, fmt)

    lines = [header] if header else []
    lines.append(
        f"{'starts':7s} {'rollouts':>8s} {'reachable':>9s} {'converged':>10s} {'fraction':>8s} "
        f"{'worst mm':>9s} {'worst deg':>9s} {'max conv s':>10s} {'min margin':>10s} "
        f"{'max V rise':>10s}"
    )
    for kind in (*KINDS, "all"):
        if kind not in summary:
            continue
        s = summary[kind]
        frac = s["converged_fraction"]
        lines.append(
            f"{kind:7s} {s['rollouts']:8d} {s['reachable']:9d} "
            f"{str(s['converged']) + '/' + str(s['reachable']):>10s} "
            f"{'-' if frac is None else f'{100 * frac:.1f}%':>8s} "
            f"{g(s['worst_final_position_error_mm'], '9.3f'):>9s} "
            f"{g(s['worst_final_orientation_error_deg'], '9.3f'):>9s} "
            f"{g(s['max_convergence_time_s'], '10.2f'):>10s} "
            f"{g(s['min_joint_margin_rad'], '10.3f'):>10s} "
            f"{g(s['max_V_increase'], '10.3g'):>10s}"
        )
    a = summary["all"]
    notes = []
    if a.get("limit_crossings"):
        notes.append(f"{a['limit_crossings']} rollout(s) went past a joint limit")
    if a.get("max_path_deviation_mm") is not None:
        notes.append(
            f"largest deviation from the model's own path: {a['max_path_deviation_mm']:.3g} mm, "
            f"{a['max_path_deviation_deg']:.3g} deg"
        )
    if a.get("shelving") is not None:
        t = a["shelving"]
        notes.append(
            f"shelving task (book upright on the board, no penetration): {t['succeeded']} of "
            f"{t['clear_converged']} converged rollouts from a clear start"
            + (
                f"; {t['start_in_scene']} start(s) inside the table or shelf"
                if t["start_in_scene"]
                else ""
            )
        )
    if a["unreachable"]:
        notes.append(f"{a['unreachable']} unreachable start(s), left out (outside the workspace)")
    if a["errors"]:
        notes.append(f"{a['errors']} rollout(s) failed to run (status 'error')")
    other = {k: v for k, v in a["statuses"].items() if k not in ("converged", UNREACHABLE)}
    if other:
        notes.append("statuses: " + ", ".join(f"{k} {v}" for k, v in other.items()))
    if a["path_out_of_reach"]:
        notes.append(
            f"{len(a['path_out_of_reach'])} not converged where the model's own path leaves the "
            "arm's reach (kind index at s: "
            + ", ".join(f"{k} {i} at {t:g}" for k, i, t in a["path_out_of_reach"])
            + ")"
        )
    lines += [f"  {n}" for n in notes]
    lines.append(
        "robot sweep: "
        + (
            "PASS (every reachable start converged to <= 2 mm and <= 1 deg, joint limits kept)"
            if summary["passed"]
            else "FAIL (not every reachable start converged within the joint limits)"
        )
    )
    return "\n".join(lines)


def csv_row(row: dict) -> dict:
    """``row`` flattened to `CSV_COLUMNS` (errors in mm, missing values empty)."""
    start = row.get("start_pose") or [None] * 7
    q0 = row.get("q0") or [None] * 7
    pos = row.get("final_position_error_m")
    out = {
        "kind": row["kind"],
        "index": row["index"],
        "seed": row["seed"],
        "perturbation": row["perturbation"],
        "status": row["status"],
        "converged": bool(row["converged"]),
        "final_position_error_mm": None if pos is None else 1e3 * pos,
        "final_orientation_error_deg": row.get("final_orientation_error_deg"),
        "convergence_time_s": row.get("convergence_time_s"),
        "max_V_increase": row.get("max_V_increase"),
        "max_V_increase_relative": row.get("max_V_increase_relative"),
        "min_joint_margin_rad": row.get("min_joint_margin_rad"),
        "path_deviation_mm": None
        if row.get("path_deviation_m") is None
        else 1e3 * row["path_deviation_m"],
        "path_deviation_deg": row.get("path_deviation_deg"),
        "start_offset_m": row.get("start_offset_m"),
        "start_offset_deg": row.get("start_offset_deg"),
        "diff_ik_failures": row.get("diff_ik_failures"),
        "model_path_out_of_reach_s": row.get("model_path_out_of_reach_s"),
        "simulated_s": row.get("simulated_s"),
        "wall_time_s": row.get("wall_time_s"),
        "real_time_factor": row.get("real_time_factor"),
        "task_wall_s": row.get("task_wall_s"),
        **task_csv_cells(row),
        "message": row.get("message", ""),
    }
    for name, v in zip(("x_m", "y_m", "z_m", "qw", "qx", "qy", "qz"), start, strict=True):
        out[f"start_{name}"] = v
    for j, v in enumerate(q0, start=1):
        out[f"q0_{j}"] = v
    return {k: _cell(out[k]) for k in CSV_COLUMNS}


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)
    return v


def write_csv(rows: Sequence[dict], path) -> Path:
    """Write one line per rollout (`csv_row`) to ``path``, atomically (a temporary file in the
    same folder, then renamed)."""
    return write_csv_atomic(path, (csv_row(r) for r in rows), CSV_COLUMNS, lineterminator="\n")
