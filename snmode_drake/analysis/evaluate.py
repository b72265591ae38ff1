"""The paper's loss of a model file on a dataset, with the numpy runtime (``snmode eval``).

The solution started at each demo's first point is computed by the model's own solver, method
and stride (from its training provenance; overridable) on the demo's time grid, and compared
with the demo by the manifold distance (`snmode_drake.analysis.metrics`): `evaluate_model_file` (or,
in steps, `eval_dataset` then `evaluate`) gives the RMSE over all demos and per demo (absolute,
and relative to the dataset's mean distance to the goal), and the RMSE of the continuous flow
(RK4 at every sample, `metrics.flow_reproduction`) and its time-free path distance to the demos
(`metrics.path_distance`). `plot_reproduction` draws demos (blue) against solutions (orange) in
the dataset pictures' views (`view_coords`), `plot_curves` the learning curves that ``snmode
train`` recorded in the model file. Without a dataset named, the model's training dataset is
reloaded by its recorded name; where that fails (a user's file moved or gone, a synthetic demo)
the demos the model file holds are used, on their training grid (`EvalDataset` says so). The
command itself (options, printing, exit status) is `snmode_drake.cli.evaluation`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from snmode_drake.analysis.metrics import (
    Reproduction,
    flow_reproduction,
    path_distance,
    reproduction,
)

if TYPE_CHECKING:
    from snmode_drake.datasets import Dataset

DEMO_COLOR = "tab:blue"
SOLUTION_COLOR = "tab:orange"
#: the training stages in their order, as the learning-curve picture names them
CURVE_STAGES = {
    "tangent": ("1a tangents (g)", "tab:blue"),
    "shoot_g": ("1b shooting (g)", "tab:orange"),
    "lyapunov": ("2 Lyapunov function", "tab:green"),
    "shoot_f": ("3 shooting (f)", "tab:red"),
    "reproduce": ("4 reproduction loss (f, RMSE^2)", "tab:purple"),
}
#: the fine-tuning stage's label in a fine-tuned model's curves, by the loss it was fine-tuned on
FINE_TUNE_LABELS = {
    "rmse": "fine-tuning: reproduction loss (RMSE^2)",
    "shooting": "fine-tuning: shooting (f)",
}


def evaluate_model(
    model, ds, *, solver=None, method=None, stride=None
) -> tuple[Reproduction, dict]:
    """`Reproduction` of runtime ``model`` on dataset ``ds`` and the settings used (``solver``,
    ``method``, ``stride``; None for the model's training settings). ValueError where ``ds`` is
    on another manifold than the model."""
    prov = model.provenance
    settings = {
        "solver": solver or prov.get("solver", "exp"),
        "method": method or prov.get("method", "euler"),
        "stride": int(prov.get("stride", 1) if stride is None else stride),
    }
    if ds.manifold.name != model.manifold.name:
        raise ValueError(
            f"dataset {ds.name} is on {ds.manifold.name}, the model on {model.manifold.name}"
        )
    rep = reproduction(
        model.f,
        model.manifold,
        ds.demos,
        ds.times,
        x_ref=model.x_e,
        **settings,
    )
    return rep, settings


def view_coords(manifold, goal: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, list[str]]:
    """Points ``(..., *point_shape)`` as 2-D or 3-D picture coordinates and axis labels: R^2
    as is, S^3 as ``log_{x_e}(q)`` in the goal's frame (rad), SPD(2) in Mandel coordinates,
    R^3 x S^3 (and products) by the position of the first pose."""
    from snmode_drake.datasets.plot import s3_goal_tangent, spd_mandel

    name = manifold.name
    if name == "R2":
        return x, ["x", "y"]
    if name == "S3":
        return s3_goal_tangent(goal, x), ["rx (rad)", "ry (rad)", "rz (rad)"]
    if name == "SPD2":
        return spd_mandel(x), ["S11", "S22", "sqrt2 S12"]
    if name.startswith("R3xS3") or name.startswith("(R3xS3)"):
        return x[..., :3], ["x (m)", "y (m)", "z (m)"]
    if x.shape[-1] >= 3 and x.ndim >= 2:
        return x[..., :3], ["x0", "x1", "x2"]
    raise NotImplementedError(f"no picture view for {name}")


def plot_reproduction(rep: Reproduction, manifold, goal, out, *, title: str = ""):
    """Demos against solutions, one picture (`snmode_drake.datasets.plot.save_figure`)."""
    from matplotlib.figure import Figure

    from snmode_drake.datasets.plot import save_figure

    d, labels = view_coords(manifold, goal, rep.demos)
    s, _ = view_coords(manifold, goal, rep.solutions)
    g, _ = view_coords(manifold, goal, np.asarray(goal)[None])
    three = d.shape[-1] == 3
    fig = Figure(figsize=(6.4, 5.6), dpi=150)
    ax = fig.add_subplot(projection="3d" if three else None)
    for i in range(d.shape[0]):
        ax.plot(*d[i].T, color=DEMO_COLOR, lw=1.2, label="demonstrations" if i == 0 else None)
        ax.plot(
            *s[i].T,
            color=SOLUTION_COLOR,
            lw=1.2,
            ls="--",
            label="sNMODE solutions" if i == 0 else None,
        )
        ax.plot(*d[i, :1].T, "o", color=DEMO_COLOR, ms=3)
    ax.plot(*g.T, marker="*", color="k", ms=10, ls="none", label="goal")
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    if three:
        ax.set_zlabel(labels[2])
    ax.set_title(f"{title}\nRMSE {rep.rmse:.4g}", fontsize=9)
    ax.legend(fontsize=7, loc="upper left", frameon=False)
    return save_figure(fig, out)


def plot_curves(
    curves: dict,
    out,
    *,
    title: str = "",
    start_rmse: float | None = None,
    fine_tune_loss: str | None = None,
):
    """The learning curves of a model file's provenance (``snmode train`` records them): the
    fitting loss of stages 1a, 1b and 3 (squared distances, the stages one after another),
    stage 2's loss on its own axis (it reaches 0 once V decays along every trajectory), and
    the reproduction RMSE of stages 3 and 4 against their steps with the best so far, the model
    kept. A fine-tuned model's ``start_rmse`` (its start's, the model to beat) is drawn as a
    line, and its stage is named by ``fine_tune_loss``, the loss it was fine-tuned on."""
    from matplotlib.figure import Figure

    from snmode_drake.datasets.plot import save_figure

    fig = Figure(figsize=(13, 3.8), dpi=150)
    fit_ax, lyap_ax, rmse_ax = fig.subplots(1, 3)
    offset = 0
    for name, (label, color) in CURVE_STAGES.items():
        if name not in curves:
            continue
        if name in ("shoot_f", "reproduce") and fine_tune_loss in FINE_TUNE_LABELS:
            label = FINE_TUNE_LABELS[fine_tune_loss]
        x = offset + np.asarray(curves[name]["step"]) + 1
        loss = np.asarray(curves[name]["loss"], dtype=float)
        if name == "lyapunov":
            lyap_ax.plot(x - offset, np.maximum(loss, loss.max() * 1e-12), lw=1, color=color)
            lyap_ax.set_yscale("log")
            lyap_ax.set_title("floored at 1e-12 of its largest", fontsize=8)
        else:
            fit_ax.plot(x, loss, lw=1, color=color, label=label)
        offset = int(x[-1])
        fit_ax.axvline(offset, color="0.85", lw=0.8)
    fit_ax.set_yscale("log")
    fit_ax.set_xlabel("step (the stages one after another)")
    fit_ax.set_ylabel("shooting / tangent loss (mean of each stretch)")
    fit_ax.legend(fontsize=7, frameon=False)
    lyap_ax.set_xlabel("stage 2 step")
    lyap_ax.set_ylabel("Lyapunov loss (mean of each stretch)")
    if "lyapunov" not in curves:
        lyap_ax.text(0.5, 0.5, "stage 2 did not run", ha="center", va="center", fontsize=8)
        lyap_ax.set_xticks([])
        lyap_ax.set_yticks([])
    if "rmse" in curves:
        step = np.asarray(curves["rmse"]["step"]) + 1
        rmse = np.asarray(curves["rmse"]["rmse"], dtype=float)
        kept = np.minimum.accumulate(rmse)
        if start_rmse is not None:
            kept = np.minimum(kept, start_rmse)
            rmse_ax.axhline(start_rmse, color="k", lw=0.8, ls="--", label="the start (fine-tuning)")
        rmse_ax.plot(step, rmse, lw=0.8, color="0.6", label="best of each stretch")
        rmse_ax.plot(step, kept, lw=1.5, label="best so far (kept)")
        rmse_ax.set_title(f"kept {kept[-1]:.4g}", fontsize=8)
        rmse_ax.legend(fontsize=7, frameon=False)
    rmse_ax.set_xlabel("step from the start of stage 3 (then stage 4)")
    rmse_ax.set_ylabel("reproduction RMSE")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return save_figure(fig, out)


@dataclass(frozen=True)
class EvalDataset:
    """The demonstrations an evaluation compares a model with (`eval_dataset`).

    ``dataset``: the `Dataset` (`evaluate` checks that it is on the model's manifold).
    ``from_model_file``: True where they are the demos the model file holds (`file_demos`, on
    the training grid: `evaluate` then defaults to stride 1). ``load_error``: why the model's
    recorded training dataset did not load, where it was tried and the model file's demos were
    used instead; else None."""

    dataset: Dataset
    from_model_file: bool = False
    load_error: str | None = None


@dataclass(frozen=True)
class EvalResult:
    """What `evaluate` found.

    ``report``: JSON-able, the keys ``model`` (the model file's path), ``dataset``, ``solver``,
    ``method``, ``stride``, ``samples`` (per demo, on the strided grid), ``rmse``,
    ``rmse_flow``, ``path_distance_flow`` (mean over demos) and ``..._per_demo``,
    ``rmse_relative`` (to ``mean_goal_distance``), ``rmse_per_demo`` and
    ``final_distance_per_demo``. ``reproduction``: the solutions on the strided grid;
    ``flow``: the continuous flow (`metrics.flow_reproduction`); ``data``: the demonstrations
    compared with."""

    report: dict
    reproduction: Reproduction
    flow: Reproduction
    data: EvalDataset


def eval_dataset(
    model,
    *,
    dataset: str | None = None,
    root: str | None = None,
    manifold: str | None = None,
) -> EvalDataset:
    """The demonstrations to evaluate runtime ``model`` (`runtime.load_model`) on.

    ``dataset``: a `load_dataset` name or file (with ``root``, ``manifold``); None: the model's
    recorded training dataset (``provenance["dataset"]``) or, where it records none or that
    does not load (a user's file moved or gone, a synthetic demo) and the model file holds its
    demos, those (`file_demos`; ``load_error`` says why). Raises ValueError when there is no
    dataset (none recorded, none held) or a named one does not load, FileNotFoundError,
    NotImplementedError."""
    from snmode_drake.datasets import load_dataset

    name = dataset or model.provenance.get("dataset")
    if not name and model.demos is None:
        raise ValueError(f"{model.path}: records no dataset; pass --dataset NAME")
    load_error = None
    try:
        ds = load_dataset(name, root, manifold) if name else None
    except ValueError as e:
        if dataset is not None or model.demos is None:
            raise
        load_error = str(e)
        ds = None
    if ds is None:  # a user's file, moved or gone, or a synthetic demo: the file's copy
        return EvalDataset(file_demos(model, name), from_model_file=True, load_error=load_error)
    return EvalDataset(ds)


def evaluate(
    model,
    data: EvalDataset,
    *,
    solver: str | None = None,
    method: str | None = None,
    stride: int | None = None,
) -> EvalResult:
    """The paper's loss of runtime ``model`` on ``data`` (`eval_dataset`), and the continuous
    flow's. ``solver``, ``method``, ``stride``: None for the model's training settings (stride
    1 for the demos the model file holds). Raises ValueError for a stride below 1 or a dataset
    on another manifold, NotImplementedError, and `numpy.linalg.LinAlgError` (naming the model
    and the manifold) when a solution leaves the manifold: the model diverges, the input is
    good."""
    if stride is not None and stride < 1:
        raise ValueError(f"stride: must be a positive integer, got {stride}")
    if stride is None and data.from_model_file:
        stride = 1  # they are the training grid already
    ds = data.dataset
    try:
        rep, settings = evaluate_model(model, ds, solver=solver, method=method, stride=stride)
        flow = flow_reproduction(
            model.f, model.manifold, ds.demos, ds.times, solver=settings["solver"], x_ref=model.x_e
        )
    except np.linalg.LinAlgError as e:  # a ValueError, but the model's fault, not the input's
        raise np.linalg.LinAlgError(
            f"a solution of {model.path} left {ds.manifold.name} ({e}): the model diverges "
            "from the demos' starts"
        ) from e
    path = path_distance(model.manifold, flow.solutions, flow.demos)
    scale = float(np.mean(ds.goal_distances()))
    report = {
        "model": model.path,
        "dataset": ds.name,
        **settings,
        "samples": int(len(rep.times)),
        "rmse": rep.rmse,
        "rmse_flow": flow.rmse,
        "path_distance_flow": float(np.mean(path)),
        "path_distance_flow_per_demo": [float(v) for v in path],
        "rmse_relative": rep.rmse / scale,
        "mean_goal_distance": scale,
        "rmse_per_demo": [float(v) for v in rep.rmse_per_demo],
        "final_distance_per_demo": [float(v) for v in rep.errors[:, -1]],
    }
    return EvalResult(report=report, reproduction=rep, flow=flow, data=data)


def evaluate_model_file(
    model_path: str | os.PathLike,
    *,
    dataset: str | None = None,
    solver: str | None = None,
    method: str | None = None,
    stride: int | None = None,
    root: str | None = None,
    manifold: str | None = None,
) -> EvalResult:
    """`evaluate` the model file ``model_path`` (`runtime.load_model`, Manek-Kolter models
    included) on `eval_dataset`'s demonstrations: ``snmode eval`` without its pictures. Raises
    FileNotFoundError, `modelfile.ModelFileError` (a ValueError) for a file that cannot be
    used, and what `eval_dataset` and `evaluate` raise."""
    from snmode_drake.runtime import load_model

    model = load_model(model_path, allow_unstable=True)
    data = eval_dataset(model, dataset=dataset, root=root, manifold=manifold)
    return evaluate(model, data, solver=solver, method=method, stride=stride)


def file_demos(model, name: str | None = None):
    """The demos a model file holds (`Model.demos`, on its training grid) as a `Dataset`
    named after ``name`` (the recorded dataset's name) and ending at the model's ``x_e``."""
    from snmode_drake.datasets import Dataset

    return Dataset(
        name=f"{name or 'demos'} (the model file's copy)",
        manifold=model.manifold.name,
        demos=model.demos,
        times=model.demo_times,
        goal=model.x_e,
    )
