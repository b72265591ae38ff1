"""RoboTasks9 (Auddy et al. 2023, MIT licence) on ``R3xS3`` and the multi-manipulator sets on
``(R3xS3)^k`` built from it.

The files are not part of the project: get ``datasets/robottasks/pos_ori/*.npy`` and
``datasets/robottasks/robottasks_pos_ori_sequence_all.txt`` from the public repository
``sayantanauddy/clfd-snode`` and pass their folder as ``root`` (CLI: ``--root``) or set the
environment variable ``SNMODE_ROBOTTASKS9``.

Each ``<task>.npy`` is float64 ``(9, 1000, 7)`` = ``[px, py, pz, qw, qx, qy, qz]`` with positions
in cm. At this API:

- positions are metres (``meta["position_unit"] = "m"``); ``meta["to_paper_units"] = 100.0`` is
  the factor back to the paper's cm (`positions_to_paper_units`);
- quaternions are made sign-continuous along each demo (`sign_continuous`), then each demo is
  negated as a whole if its final quaternion lies in the other hemisphere than the goal's;
- the goal position is the common final position (all 9 demos end at the same position; the
  mean of the finals is used and their spread recorded); the goal orientation is the normalised
  mean of the 9 final quaternions after aligning their signs to demo 0's final quaternion. The
  finals differ by up to ~0.23 rad on ``S3`` (~13 deg), so demos do not end exactly at the goal:
  no common goal is required, and the offsets are recorded in the metadata;
- the time grid is the source's ``t = linspace(0, 1000, 1000) / 60`` s (record rate 60 Hz).
"""

from __future__ import annotations

import difflib
import os
from pathlib import Path

import numpy as np

from snmode_drake.datasets.base import Dataset, sign_continuous
from snmode_drake.manifolds import get_manifold

ENV_VAR = "SNMODE_ROBOTTASKS9"
ORDER_FILE = "robottasks_pos_ori_sequence_all.txt"
# The order of robottasks_pos_ori_sequence_all.txt (clfd-snode commit cf610ac); `multi` reads
# the file from the data folder and falls back to this copy when the file is absent.
TASKS: tuple[str, ...] = (
    "openbox",
    "bottle2shelf",
    "platestandingtolying",
    "pouring",
    "matfolding",
    "obstaclerotate",
    "pan2stove",
    "scoop",
    "wineglass",
)
SOURCE_POSITION_UNIT = "cm"
TO_PAPER_UNITS = 100.0  # metres -> cm (the source's and the paper's position unit)
_HOW = (
    f"pass root=<folder> (CLI: --root FOLDER) or set {ENV_VAR}=<folder>, the folder holding "
    "<task>.npy and robottasks_pos_ori_sequence_all.txt from the public repository "
    "sayantanauddy/clfd-snode (datasets/robottasks/pos_ori/ and datasets/robottasks/)"
)


def resolve_root(root: str | Path | None = None, *, required: bool = True) -> Path | None:
    """``root``, else ``$SNMODE_ROBOTTASKS9``; a ValueError saying how to provide it (or None
    when not ``required``)."""
    if root is None:
        env = os.environ.get(ENV_VAR, "").strip()
        root = env or None
    if root is None:
        if not required:
            return None
        raise ValueError(f"robottasks9: no data folder given: {_HOW}")
    path = Path(root).expanduser()
    if not path.is_dir():
        if not required:
            return None
        raise ValueError(f"robottasks9: data folder {path} does not exist: {_HOW}")
    return path


def canonical_task(task: str) -> str:
    if task in TASKS:
        return task
    close = difflib.get_close_matches(str(task), TASKS, n=3, cutoff=0.5)
    hint = f"; did you mean {', '.join(close)}?" if close else ""
    raise ValueError(f"robottasks9: unknown task {task!r}{hint} (tasks: {', '.join(TASKS)})")


def task_order(root: str | Path | None = None) -> tuple[list[str], str]:
    """The task order from ``<root>/robottasks_pos_ori_sequence_all.txt`` (``.npy`` suffixes
    dropped) and where it came from; the built-in copy when the file is absent."""
    folder = resolve_root(root)
    path = folder / ORDER_FILE
    if not path.is_file():
        return list(TASKS), f"built-in copy of {ORDER_FILE} (file absent in {folder})"
    names = [w.removesuffix(".npy") for w in path.read_text(encoding="utf-8").split()]
    for n in names:
        canonical_task(n)
    return names, str(path)


def positions_to_paper_units(x: np.ndarray) -> np.ndarray:
    """Copy of points of ``R3xS3`` or ``(R3xS3)^k`` (flat ``7k`` vectors) with the position
    components scaled from metres to the paper's cm."""
    x = np.array(x, dtype=np.float64, copy=True)
    k = x.shape[-1] // 7
    if x.shape[-1] != 7 * k or k < 1:
        raise ValueError(f"expected points of (R3xS3)^k (last axis 7k), got shape {x.shape}")
    for j in range(k):
        x[..., 7 * j : 7 * j + 3] *= TO_PAPER_UNITS
    return x


def _quat_angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Geodesic distance on S3 (not the rotation angle, which is twice it, modulo sign)."""
    return np.arccos(np.clip(np.einsum("...i,...i->...", a, b), -1.0, 1.0))


def robottasks9(task: str, root: str | Path | None = None) -> Dataset:
    """RoboTasks9 task ``task`` on ``R3xS3``: 9 demos x 1000 samples, positions in metres."""
    task = canonical_task(task)
    folder = resolve_root(root)
    path = folder / f"{task}.npy"
    if not path.is_file():
        raise FileNotFoundError(f"robottasks9: {path} not found: {_HOW}")
    raw = np.load(path, allow_pickle=False)
    if raw.ndim != 3 or raw.shape[-1] != 7:
        raise ValueError(
            f"robottasks9: {path}: expected shape (demos, samples, 7), got {raw.shape}"
        )
    raw = raw.astype(np.float64)
    p = raw[..., :3] / TO_PAPER_UNITS
    q = raw[..., 3:] / np.linalg.norm(raw[..., 3:], axis=-1, keepdims=True)
    q, flips_along = sign_continuous(q)

    finals = q[:, -1]
    aligned = finals * np.where(finals @ finals[0] < 0, -1.0, 1.0)[:, None]
    q_goal = aligned.mean(axis=0)
    q_goal /= np.linalg.norm(q_goal)
    whole = finals @ q_goal < 0
    q[whole] *= -1.0
    p_goal = p[:, -1].mean(axis=0)

    demos = np.concatenate([p, q], axis=-1)
    goal = np.concatenate([p_goal, q_goal])
    ori_off = _quat_angle(q[:, -1], q_goal)
    pos_off = np.linalg.norm(p[:, -1] - p_goal, axis=-1)
    n = demos.shape[1]
    return Dataset(
        name=f"robottasks9:{task}",
        manifold="R3xS3",
        demos=demos,
        times=np.linspace(0.0, 1000.0, n) / 60.0,
        goal=goal,
        meta={
            "source": "RoboTasks9 (Auddy et al. 2023, MIT licence), sayantanauddy/clfd-snode "
            f"datasets/robottasks/pos_ori/{task}.npy",
            "path": str(path),
            "task": task,
            "units": "positions m, quaternions scalar-first [w, x, y, z]",
            "position_unit": "m",
            "source_position_unit": SOURCE_POSITION_UNIT,
            "to_paper_units": TO_PAPER_UNITS,
            "time_grid": "linspace(0, 1000, n_samples) / 60 s (source record rate 60 Hz)",
            "goal_position": "mean of the demos' final positions (they coincide in the source)",
            "goal_orientation": "normalised mean of the final quaternions after aligning their "
            "signs to demo 0's final quaternion",
            "sign_flips_along_demos": int(flips_along),
            "demos_negated_to_goal_hemisphere": int(np.sum(whole)),
            "final_position_offsets_m": [float(x) for x in pos_off],
            "final_orientation_offsets_rad": [float(x) for x in ori_off],
            "max_final_position_offset_m": float(np.max(pos_off)),
            "max_final_orientation_offset_rad": float(np.max(ori_off)),
            "orientation_distance": "geodesic distance on S3 (rotation angle / 2)",
        },
    )


def multi(k: int, root: str | Path | None = None) -> Dataset:
    """The first ``k`` RoboTasks9 tasks (file order) as one ``(R3xS3)^k`` dataset: demo ``j``
    concatenates demo ``j`` of every task, the goal concatenates their goals. ``k = 2..9``."""
    if isinstance(k, bool) or not isinstance(k, int | np.integer) or not 2 <= int(k) <= 9:
        raise ValueError(f"multi: k must be an integer in 2..9 (tasks of RoboTasks9), got {k!r}")
    k = int(k)
    folder = resolve_root(root)
    order, order_source = task_order(folder)
    if len(order) < k:
        raise ValueError(f"multi: {order_source} lists {len(order)} tasks, fewer than k = {k}")
    parts = [robottasks9(t, folder) for t in order[:k]]
    shapes = {d.demos.shape[:2] for d in parts}
    if len(shapes) != 1:
        raise ValueError(f"multi: tasks have different (demos, samples) shapes {sorted(shapes)}")
    if any(not np.array_equal(d.times, parts[0].times) for d in parts):
        raise ValueError("multi: tasks have different time grids")
    return Dataset(
        name=f"multi:{k}",
        manifold=get_manifold(f"(R3xS3)^{k}"),
        demos=np.concatenate([d.demos for d in parts], axis=-1),
        times=parts[0].times,
        goal=np.concatenate([d.goal for d in parts]),
        meta={
            "source": "RoboTasks9 (Auddy et al. 2023, MIT licence) tasks combined per demo",
            "tasks": order[:k],
            "task_order_source": order_source,
            "construction": "demo j = concatenation of demo j of each task; goal likewise",
            "units": "positions m, quaternions scalar-first [w, x, y, z]",
            "position_unit": "m",
            "source_position_unit": SOURCE_POSITION_UNIT,
            "to_paper_units": TO_PAPER_UNITS,
            "max_final_position_offset_m": max(
                d.meta["max_final_position_offset_m"] for d in parts
            ),
            "max_final_orientation_offset_rad": max(
                d.meta["max_final_orientation_offset_rad"] for d in parts
            ),
            "per_task": {
                d.meta["task"]: {
                    "max_final_position_offset_m": d.meta["max_final_position_offset_m"],
                    "max_final_orientation_offset_rad": d.meta["max_final_orientation_offset_rad"],
                }
                for d in parts
            },
        },
    )
