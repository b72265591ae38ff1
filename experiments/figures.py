"""Figures of the experiments, drawn from the model files in ``results/models`` with the numpy
runtime (`snmode_drake.analysis.evaluate`): demonstrations (blue) against solutions (orange), the
paper's figure style."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"


def _panel(ax, rep, model, title: str) -> None:
    from snmode_drake.analysis.evaluate import DEMO_COLOR, SOLUTION_COLOR, view_coords

    d, _ = view_coords(model.manifold, model.x_e, rep.demos)
    s, _ = view_coords(model.manifold, model.x_e, rep.solutions)
    g, _ = view_coords(model.manifold, model.x_e, np.asarray(model.x_e)[None])
    for i in range(d.shape[0]):
        ax.plot(*d[i].T, color=DEMO_COLOR, lw=0.8)
        ax.plot(*s[i].T, color=SOLUTION_COLOR, lw=0.8, ls="--")
    ax.plot(*g.T, marker="*", color="k", ms=5, ls="none")
    ax.set_title(f"{title}\nRMSE {rep.rmse:.3g}", fontsize=6)
    for axis in ("x", "y", "z"):
        getattr(ax, f"set_{axis}ticklabels")([])


def all30_grid(family: str, rows_csv: Path | None = None) -> Path:
    """A grid of every shape of ``family`` in ``results/all30.csv`` (one model per shape)."""
    from matplotlib.figure import Figure

    from experiments.rows import read_rows, split_name
    from snmode_drake.analysis.evaluate import evaluate_model
    from snmode_drake.datasets import load_dataset
    from snmode_drake.datasets.plot import save_figure
    from snmode_drake.runtime import load_model

    rows = read_rows(rows_csv or RESULTS / "all30.csv")
    rows = [r for r in rows if split_name(r["dataset"])[0] == family]
    rows = [r for r in rows if (ROOT / r["model"]).is_file()]
    if not rows:
        raise FileNotFoundError(f"no {family} models of results/all30.csv in results/models")
    cols = 6
    nrows = math.ceil(len(rows) / cols)
    fig = Figure(figsize=(2.2 * cols, 2.2 * nrows), dpi=120)
    for i, r in enumerate(sorted(rows, key=lambda r: split_name(r["dataset"])[1].lower())):
        model = load_model(ROOT / r["model"])
        rep, _ = evaluate_model(model, load_dataset(r["dataset"]))
        ax = fig.add_subplot(nrows, cols, i + 1, projection="3d")
        _panel(ax, rep, model, split_name(r["dataset"])[1])
    fig.suptitle(
        f"{family}: demonstrations (blue) and sNMODE solutions (orange, dashed) from each demo's "
        "start",
        fontsize=9,
    )
    fig.tight_layout()
    return save_figure(fig, RESULTS / f"all30-{family.replace(':', '-')}.png")
