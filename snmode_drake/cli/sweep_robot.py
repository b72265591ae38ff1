"""``snmode sweep --level robot``: the command's handler over `diagrams.robot_sweep` (the CLI's
parser hands it its arguments). Imported only when that level is asked for: it needs drake."""

from __future__ import annotations

import json
import math
import os
import sys
import time
from pathlib import Path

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
from snmode_drake.fileio import write_atomic


def run_sweep_robot(args) -> int:
    """``snmode sweep MODEL --level robot [--joint-starts N] [--pose-starts N] [--workers N]
    [--duration S] [--seed N] [--out-dir DIR] [--joint-range RAD] [--pose-range M DEG]
    [--scene empty|shelving] [--ik-centering GAIN] [--json]``: run `robot_sweep`, write
    ``sweep_robot.csv``, ``sweep_robot.png`` and ``sweep_robot.json`` (the summary) into
    ``--out-dir`` (created; default ``sweep-robot``), print the summary table (or the summary
    as JSON). Exit status 0 when every reachable rollout converged within the joint limits, 1
    otherwise (or when a rollout failed to run), 2 on bad input."""

    def fail(msg: str) -> int:
        print(f"snmode sweep: {msg}", file=sys.stderr)
        return 2

    n_joint = getattr(args, "joint_starts", None)
    n_pose = getattr(args, "pose_starts", None)
    n_joint = 50 if n_joint is None else n_joint
    n_pose = 50 if n_pose is None else n_pose
    duration = getattr(args, "duration", None)
    duration = DEFAULT_DURATION if duration is None else duration
    joint_range = getattr(args, "joint_range", None)
    joint_range = DEFAULT_JOINT_RANGE if joint_range is None else joint_range
    pose_range = getattr(args, "pose_range", None)
    pose_range = DEFAULT_POSE_RANGE if pose_range is None else tuple(pose_range)
    seed = getattr(args, "seed", None)
    seed = 0 if seed is None else seed
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        return fail(f"--seed must be an integer >= 0, got {seed!r}")
    workers = getattr(args, "workers", None)
    scene = getattr(args, "scene", None) or "empty"
    options = {"scene": scene}
    from diagrams.scenario import check_payload

    payload = getattr(args, "payload", None) or 0.0
    try:
        check_payload(payload)
    except ValueError as e:
        return fail(f"--{e}")
    if payload:
        options["payload"] = float(payload)
    centering = getattr(args, "ik_centering", None)
    if centering is not None:
        if not (math.isfinite(centering) and centering >= 0):
            return fail(f"--ik-centering must be a finite number >= 0, got {centering!r}")
        from diagrams.reference import ReferenceLimits

        options["limits"] = ReferenceLimits(centering_gain=float(centering))
    as_json = bool(getattr(args, "json", False))
    out_dir = Path(getattr(args, "out_dir", None) or "sweep-robot")
    if out_dir.exists() and not out_dir.is_dir():
        return fail(f"--out-dir {out_dir}: is a file")
    earlier = [n for n in (CSV_NAME, PLOT_NAME, SUMMARY_NAME) if (out_dir / n).exists()]
    if earlier and not getattr(args, "force", False):
        return fail(
            f"--out-dir {out_dir}: holds an earlier sweep's {', '.join(earlier)}; --force to "
            "replace them, or another folder"
        )
    if not Path(args.model).is_file():
        return fail(f"model file not found: {args.model}")
    t0 = time.perf_counter()
    try:
        rows = robot_sweep(
            args.model,
            n_joint=n_joint,
            n_pose=n_pose,
            joint_range=joint_range,
            pose_range=pose_range,
            duration=duration,
            seed=seed,
            workers=workers,
            progress=not as_json and sys.stderr.isatty(),
            **options,
        )
    except ValueError as e:
        return fail(str(e))
    except RuntimeError as e:
        print(f"snmode sweep: {e}", file=sys.stderr)
        return 1
    wall = time.perf_counter() - t0
    summary = summarize(rows)
    runner = get_runner(args.model, (("scene", scene),))
    q_nominal = runner.default_start()
    nominal = _pose_vector(runner.fk(q_nominal))
    goal = None if runner.goal_q is None else _pose_vector(runner.fk(runner.goal_q))
    n_workers = workers or min(os.cpu_count() or 1, len(rows))
    header = (
        f"robot sweep of {args.model}: {n_joint} joint starts (+-{joint_range:g} rad) and "
        f"{n_pose} pose starts (+-{pose_range[0]:g} m, +-{pose_range[1]:g} deg), "
        f"{duration:g} s each, seed {seed}, {n_workers} worker(s): {wall:.1f} s"
    )
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        csv_path = write_csv(rows, out_dir / CSV_NAME)
        plot_path = plot_sweep(
            rows, out_dir / PLOT_NAME, goal=goal, nominal=nominal, title=Path(args.model).name
        )
        report = {
            "model": str(args.model),
            "joint_starts": n_joint,
            "pose_starts": n_pose,
            "joint_range_rad": joint_range,
            "pose_range": list(pose_range),
            "duration_s": duration,
            "seed": seed,
            "ik_centering_gain": centering,
            "payload_kg": payload,
            "workers": n_workers,
            "wall_time_s": wall,
            "summary": summary,
            "csv": str(csv_path),
            "plot": str(plot_path),
        }
        text = json.dumps(report, indent=1, default=_json_default)
        write_atomic(out_dir / SUMMARY_NAME, text)
    except OSError as e:
        return fail(f"--out-dir {out_dir}: {e}")
    if as_json:
        print(text)
    else:
        print(format_summary(summary, header))
        print(f"wrote {csv_path}, {plot_path}, {out_dir / SUMMARY_NAME}")
    return 0 if summary["passed"] else 1


def _json_default(v):
    if isinstance(v, np.generic):
        return v.item()
    raise TypeError(f"not JSON-serialisable: {type(v).__name__}")
