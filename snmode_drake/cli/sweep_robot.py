"""``snmode sweep --level robot``: the command's handler over `diagrams.robot_sweep` (the CLI's
parser hands it its arguments). Imported only when that level is asked for: it needs drake."""

from __future__ import annotations

import json
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from diagrams.robot_sweep import (
    CSV_NAME,
    DEFAULT_DURATION,
    DEFAULT_JOINT_RANGE,
    DEFAULT_POSE_RANGE,
    PLOT_NAME,
    SUMMARY_NAME,
    _pose_vector,
    format_summary,
    get_runner,
    robot_sweep,
    summarize,
    write_csv,
)
from diagrams.sweep_plot import plot_sweep
from snmode_drake.fileio import check_output_dir, write_atomic


class _BadInput(Exception):
    """An argument `run_sweep_robot` refuses (exit status 2); the message follows
    ``snmode sweep: ``."""


@dataclass(frozen=True)
class _Settings:
    """The robot sweep's arguments with their defaults filled in and checked."""

    n_joint: int  #: perturbed joint starts
    n_pose: int  #: perturbed pose starts
    duration: float  #: simulated seconds per rollout
    joint_range: float  #: joint perturbation, rad
    pose_range: tuple[float, float]  #: pose perturbation (m, deg)
    seed: int
    workers: int | None  #: processes; None: one per CPU (at most one per rollout)
    scene: str  #: "empty" or "shelving"
    payload: float  #: unmodelled mass at the hand, kg (0: none)
    centering: float | None  #: --ik-centering gain, 1/s; None: the reference's default
    options: dict[str, Any]  #: `robot_sweep`'s scene keywords (scene, payload, limits)
    as_json: bool
    out_dir: Path


def _fail(msg: str) -> int:
    """Print ``snmode sweep: <msg>`` to stderr; returns 2 (bad input)."""
    print(f"snmode sweep: {msg}", file=sys.stderr)
    return 2


def _given(args, name: str, default):
    """``args.name``, or ``default`` where ``args`` lacks it or holds None."""
    value = getattr(args, name, None)
    return default if value is None else value


def _read_settings(args) -> _Settings:
    """The sweep's settings from ``args`` (an `argparse.Namespace` or anything with its
    attributes; a missing or None one takes its default: 50 joint and 50 pose starts,
    `DEFAULT_DURATION`, `DEFAULT_JOINT_RANGE`, `DEFAULT_POSE_RANGE`, seed 0, the empty scene,
    no payload, folder ``sweep-robot``). Raises `_BadInput` for a seed that is not an integer
    >= 0, a payload `check_payload` refuses, or an ``--ik-centering`` gain that is not a finite
    number >= 0."""
    pose_range = getattr(args, "pose_range", None)
    pose_range = DEFAULT_POSE_RANGE if pose_range is None else tuple(pose_range)
    seed = _given(args, "seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise _BadInput(f"--seed must be an integer >= 0, got {seed!r}")
    scene = getattr(args, "scene", None) or "empty"
    payload = getattr(args, "payload", None) or 0.0
    centering = getattr(args, "ik_centering", None)
    return _Settings(
        n_joint=_given(args, "joint_starts", 50),
        n_pose=_given(args, "pose_starts", 50),
        duration=_given(args, "duration", DEFAULT_DURATION),
        joint_range=_given(args, "joint_range", DEFAULT_JOINT_RANGE),
        pose_range=pose_range,
        seed=seed,
        workers=getattr(args, "workers", None),
        scene=scene,
        payload=payload,
        centering=centering,
        options=_scene_options(scene, payload, centering),
        as_json=bool(getattr(args, "json", False)),
        out_dir=Path(getattr(args, "out_dir", None) or "sweep-robot"),
    )


def _scene_options(scene: str, payload: float, centering: float | None) -> dict[str, Any]:
    """`robot_sweep`'s keywords for the scene: ``scene``, ``payload`` (kg, only when not 0)
    and ``limits`` (a `ReferenceLimits` with ``centering`` as its gain, only when given).
    Raises `_BadInput` for a payload `check_payload` refuses or a gain that is not a finite
    number >= 0."""
    from diagrams.scenario import check_payload

    options: dict[str, Any] = {"scene": scene}
    try:
        check_payload(payload)
    except ValueError as e:
        raise _BadInput(f"--{e}") from None
    if payload:
        options["payload"] = float(payload)
    if centering is not None:
        if not (math.isfinite(centering) and centering >= 0):
            raise _BadInput(f"--ik-centering must be a finite number >= 0, got {centering!r}")
        from diagrams.reference import ReferenceLimits

        options["limits"] = ReferenceLimits(centering_gain=float(centering))
    return options


def _check_paths(model: str, out_dir: Path, force: bool) -> None:
    """Refuse, with `_BadInput`, an ``out_dir`` that is a file, holds an earlier sweep's files
    (unless ``force``) or cannot be made or written (`check_output_dir`), and a ``model`` that
    is not a file."""
    if out_dir.exists() and not out_dir.is_dir():
        raise _BadInput(f"--out-dir {out_dir}: is a file")
    earlier = [n for n in (CSV_NAME, PLOT_NAME, SUMMARY_NAME) if (out_dir / n).exists()]
    if earlier and not force:
        raise _BadInput(
            f"--out-dir {out_dir}: holds an earlier sweep's {', '.join(earlier)}; --force to "
            "replace them, or another folder"
        )
    try:
        check_output_dir(
            out_dir, "--out-dir", names=(CSV_NAME, PLOT_NAME, SUMMARY_NAME), force=True
        )
    except ValueError as e:
        raise _BadInput(str(e)) from None
    if not Path(model).is_file():
        raise _BadInput(f"model file not found: {model}")


def _sweep(model: str, s: _Settings) -> list:
    """`robot_sweep`'s rows for ``model`` under the settings ``s``, with a progress bar on a
    terminal unless the report goes out as JSON. Raises what `robot_sweep` raises."""
    return robot_sweep(
        model,
        n_joint=s.n_joint,
        n_pose=s.n_pose,
        joint_range=s.joint_range,
        pose_range=s.pose_range,
        duration=s.duration,
        seed=s.seed,
        workers=s.workers,
        progress=not s.as_json and sys.stderr.isatty(),
        **s.options,
    )


def _goal_and_nominal(model: str, scene: str) -> tuple[np.ndarray | None, np.ndarray]:
    """The pose vectors that the plot marks: the goal's (None when the runner has no goal
    configuration) and the nominal start's, by forward kinematics of the model's runner."""
    runner = get_runner(model, (("scene", scene),))
    nominal = _pose_vector(runner.fk(runner.default_start()))
    goal = None if runner.goal_q is None else _pose_vector(runner.fk(runner.goal_q))
    return goal, nominal


def _header(model: str, s: _Settings, n_workers: int, wall: float) -> str:
    """The line above the summary table: what was swept, how, and its wall time (s)."""
    return (
        f"robot sweep of {model}: {s.n_joint} joint starts (+-{s.joint_range:g} rad) and "
        f"{s.n_pose} pose starts (+-{s.pose_range[0]:g} m, +-{s.pose_range[1]:g} deg), "
        f"{s.duration:g} s each, seed {s.seed}, {n_workers} worker(s): {wall:.1f} s"
    )


def _summary_record(
    model: str, s: _Settings, n_workers: int, wall: float, summary: dict
) -> dict[str, Any]:
    """The content of ``sweep_robot.json`` but the files' paths: the settings, the worker
    count, the wall time (s) and `summarize`'s summary."""
    return {
        "model": str(model),
        "joint_starts": s.n_joint,
        "pose_starts": s.n_pose,
        "joint_range_rad": s.joint_range,
        "pose_range": list(s.pose_range),
        "duration_s": s.duration,
        "seed": s.seed,
        "ik_centering_gain": s.centering,
        "payload_kg": s.payload,
        "workers": n_workers,
        "wall_time_s": wall,
        "summary": summary,
    }


def _write_files(model: str, s: _Settings, rows: list, poses, record: dict) -> tuple:
    """Write ``sweep_robot.csv``, ``sweep_robot.png`` (``poses``: `_goal_and_nominal`'s pair)
    and ``sweep_robot.json`` (``record`` with the two files' paths added) into ``s.out_dir``
    (created). Returns ``(csv_path, plot_path, json_text)``; raises OSError when a file cannot
    be written."""
    goal, nominal = poses
    s.out_dir.mkdir(parents=True, exist_ok=True)
    csv_path = write_csv(rows, s.out_dir / CSV_NAME)
    plot_path = plot_sweep(
        rows, s.out_dir / PLOT_NAME, goal=goal, nominal=nominal, title=Path(model).name
    )
    report = {**record, "csv": str(csv_path), "plot": str(plot_path)}
    text = json.dumps(report, indent=1, default=_json_default)
    write_atomic(s.out_dir / SUMMARY_NAME, text)
    return csv_path, plot_path, text


def run_sweep_robot(args) -> int:
    """``snmode sweep MODEL --level robot [--joint-starts N] [--pose-starts N] [--workers N]
    [--duration S] [--seed N] [--out-dir DIR] [--joint-range RAD] [--pose-range M DEG]
    [--scene empty|shelving] [--ik-centering GAIN] [--json]``: run `robot_sweep`, write
    ``sweep_robot.csv``, ``sweep_robot.png`` and ``sweep_robot.json`` (the summary) into
    ``--out-dir`` (created; default ``sweep-robot``), print the summary table (or the summary
    as JSON). Exit status 0 when every reachable rollout converged within the joint limits, 1
    otherwise (or when a rollout failed to run), 2 on bad input."""
    try:
        s = _read_settings(args)
        _check_paths(args.model, s.out_dir, bool(getattr(args, "force", False)))
    except _BadInput as e:
        return _fail(str(e))
    t0 = time.perf_counter()
    try:
        rows = _sweep(args.model, s)
    except ValueError as e:
        return _fail(str(e))
    except RuntimeError as e:
        print(f"snmode sweep: {e}", file=sys.stderr)
        return 1
    wall = time.perf_counter() - t0
    summary = summarize(rows)
    poses = _goal_and_nominal(args.model, s.scene)
    n_workers = s.workers or min(os.cpu_count() or 1, len(rows))
    header = _header(args.model, s, n_workers, wall)
    record = _summary_record(args.model, s, n_workers, wall, summary)
    try:
        csv_path, plot_path, text = _write_files(args.model, s, rows, poses, record)
    except OSError as e:
        return _fail(f"--out-dir {s.out_dir}: {e}")
    if s.as_json:
        print(text)
    else:
        print(format_summary(summary, header))
        print(f"wrote {csv_path}, {plot_path}, {s.out_dir / SUMMARY_NAME}")
    return 0 if summary["passed"] else 1


def _json_default(v):
    if isinstance(v, np.generic):
        return v.item()
    raise TypeError(f"not JSON-serialisable: {type(v).__name__}")
