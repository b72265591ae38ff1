"""The scaling fit of ``experiments/manytasks.py fit``: training time against dimension.

Functions of the rows of ``manytasks-multi.csv`` (dicts of strings, as `csv.DictReader` gives
them) and of the paper's numbers (``{k: value}``): `check_rows` (the columns the fit reads hold
numbers), `linear_fit` (slope, intercept, R^2), `fit_summary` (the fit and the rows per k beside
the paper's numbers, a JSON-ready dict), `single_summary` (the numbers of the single-task rows),
`print_fit` (the fit and the table per k) and `plot_fit` (the figure, to a file). Rows the fit
cannot use raise FitError.
"""

from __future__ import annotations

from pathlib import Path

#: the columns of a single-task row that `single_summary` keeps
SINGLE_COLUMNS = (
    "rmse",
    "rmse_paper_units",
    "rmse_position_cm",
    "rmse_orientation_rad",
    "time_s",
    "peak_rss_mib",
)


class FitError(ValueError):
    """Rows the fit cannot use (none, one dimension only, a column without a number)."""


def linear_fit(x, y) -> dict:
    """Least-squares line ``y = slope x + intercept`` (`numpy.polyfit`) and its R^2."""
    import numpy as np

    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if len(np.unique(x)) < 2:
        raise FitError("fit: needs rows of at least two different k (dimensions)")
    slope, intercept = np.polyfit(x, y, 1)
    res = y - (slope * x + intercept)
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum(res**2)) / ss_tot if ss_tot > 0 else float("nan")
    return {"slope": float(slope), "intercept": float(intercept), "r2": r2, "n": int(len(x))}


def _f(v) -> float | None:
    try:
        return float(v)
    except (TypeError, ValueError):
        return None


def check_rows(rows: list[dict], source) -> None:
    """FitError unless every row has a number in each column the fit reads."""
    for r in rows:
        for col in ("k", "dimension", "time_s", "seed"):
            if _f(r.get(col)) is None:
                raise FitError(f"fit: {source}: a row has no number in column {col!r}: {r}")


def fit_summary(
    rows: list[dict], paper_loss: dict[int, float], paper_time_s: dict[int, float]
) -> dict:
    """The fit of training time against dimension over all rows, and the rows per k (means
    over seeds) beside the paper's numbers (``paper_loss``, ``paper_time_s``: ``{k: value}``)."""
    import numpy as np

    if not rows:
        raise FitError("fit: no rows")
    dims = [int(r["dimension"]) for r in rows]
    times = [float(r["time_s"]) for r in rows]
    fit = linear_fit(dims, times)
    per_k = []
    for k in sorted({int(r["k"]) for r in rows}):
        rs = [r for r in rows if int(r["k"]) == k]

        def mean(col, rs=rs):
            vals = [v for v in (_f(r.get(col)) for r in rs) if v is not None]
            return float(np.mean(vals)) if vals else None

        per_k.append(
            {
                "k": k,
                "dimension": 6 * k,
                "dataset": rs[0].get("dataset", ""),
                "seeds": sorted(int(r["seed"]) for r in rs),
                "time_s": mean("time_s"),
                "time_fit_s": fit["slope"] * 6 * k + fit["intercept"],
                "rmse": mean("rmse"),
                "rmse_paper_units": mean("rmse_paper_units"),
                "rmse_position_cm": mean("rmse_position_cm"),
                "rmse_orientation_rad": mean("rmse_orientation_rad"),
                "peak_rss_mib": mean("peak_rss_mib"),
                "rss_before_training_mib": mean("rss_before_training_mib"),
                "paper_loss": paper_loss.get(k),
                "paper_time_s": paper_time_s.get(k),
            }
        )
    paper_fit = linear_fit([6 * k for k in paper_time_s], list(paper_time_s.values()))
    return {
        "fit": {"x": "dimension (6k)", "y": "time_s", **fit},
        "paper": {
            "loss": {str(k): v for k, v in paper_loss.items()},
            "time_s": {str(k): v for k, v in paper_time_s.items()},
            "fit": paper_fit,
            "note": "the paper's loss is a root mean squared distance without units; it is "
            "compared with rmse (positions in m, angles in rad); rmse_paper_units has the "
            "positions in cm, as in the source files",
        },
        "per_k": per_k,
    }


def plot_fit(summary: dict, rows: list[dict], out: Path, command: str) -> Path:
    """The figure of ``summary`` (`fit_summary`'s) and ``rows`` to ``out``: time against
    dimension with the fit, RMSE against k, peak memory against k; ``command`` as its title."""
    import numpy as np
    from matplotlib.figure import Figure

    from snmode_drake.datasets.plot import save_figure

    per_k = summary["per_k"]
    fit = summary["fit"]
    paper_loss = {int(k): v for k, v in summary["paper"]["loss"].items()}
    paper_time_s = {int(k): v for k, v in summary["paper"]["time_s"].items()}
    fig = Figure(figsize=(13.5, 4.4), dpi=120)
    ax1, ax2, ax3 = (fig.add_subplot(1, 3, i) for i in (1, 2, 3))
    dims = np.array([int(r["dimension"]) for r in rows])
    ax1.plot(dims, [float(r["time_s"]) for r in rows], "o", color="tab:blue", label="this run")
    xs = np.linspace(min(dims.min(), 12), max(dims.max(), 54), 50)
    ax1.plot(
        xs,
        fit["slope"] * xs + fit["intercept"],
        "-",
        color="tab:blue",
        label=f"fit {fit['slope']:.3g} s/dim + {fit['intercept']:.3g} s, R² {fit['r2']:.3f}",
    )
    pk = sorted(paper_time_s)
    ax1.plot([6 * k for k in pk], [paper_time_s[k] for k in pk], "s--", color="tab:red",
             label="paper (24-core CPU)")  # fmt: skip
    ax1.set_xlabel("dimension 6k")
    ax1.set_ylabel("training time (s)")
    ax1.set_title("training time against dimension", fontsize=9)
    ax1.legend(fontsize=7)
    ks = [p["k"] for p in per_k]
    ax2.plot(ks, [p["rmse_paper_units"] for p in per_k], "o-", label="RMSE, positions in cm")
    ax2.plot(ks, [p["rmse"] for p in per_k], "^:", label="RMSE, positions in m")
    paper_k = sorted(paper_loss)
    ax2.plot(paper_k, [paper_loss[k] for k in paper_k], "s--", color="tab:red",
             label="paper's loss")  # fmt: skip
    ax2.set_xlabel("k (manipulators)")
    ax2.set_ylabel("RMSE (log scale)")
    ax2.set_yscale("log")  # cm and m differ by 100
    ax2.set_title("reproduction RMSE against k", fontsize=9)
    ax2.legend(fontsize=7)
    peak = [p["peak_rss_mib"] for p in per_k]
    ax3.plot(ks, peak, "o-", label="peak RSS of the job's process")
    base = [p["rss_before_training_mib"] for p in per_k]
    if all(b is not None for b in base):
        ax3.plot(ks, base, "^:", label="RSS before training")
    ax3.set_xlabel("k (manipulators)")
    ax3.set_ylabel("memory (MiB)")
    ax3.set_title("peak memory against k", fontsize=9)
    ax3.legend(fontsize=7)
    fig.suptitle(command, fontsize=9)
    fig.tight_layout()
    return save_figure(fig, out)


def single_summary(rows: list[dict]) -> list[dict]:
    """Task, seed and the numbers of `SINGLE_COLUMNS` (None where empty) of each single-task
    row (``manytasks-single.csv``)."""
    return [
        {"task": r.get("task"), "seed": r.get("seed"), **{c: _f(r.get(c)) for c in SINGLE_COLUMNS}}
        for r in rows
    ]


def print_fit(summary: dict) -> None:
    """The fit of ``summary`` (`fit_summary`'s) beside the paper's, and its table per k."""
    f = summary["fit"]
    print(
        f"time = {f['slope']:.4g} s/dim x dimension + {f['intercept']:.4g} s "
        f"(R^2 {f['r2']:.4f}, {f['n']} rows); the paper's: "
        f"{summary['paper']['fit']['slope']:.4g} s/dim + {summary['paper']['fit']['intercept']:.4g}"
        f" s (R^2 {summary['paper']['fit']['r2']:.4f})"
    )
    print(
        f"{'k':>2} {'dim':>4} {'time s':>9} {'fit s':>9} {'paper s':>8} {'RMSE':>7} {'paper':>6}"
        f" {'RMSE cm':>8} {'MiB':>7}"
    )

    def cell(v, fmt):
        return "" if v is None else format(v, fmt)

    for p in summary["per_k"]:
        print(
            f"{p['k']:>2} {p['dimension']:>4} {p['time_s']:>9.1f} {p['time_fit_s']:>9.1f} "
            f"{cell(p['paper_time_s'], '.0f'):>8} {cell(p['rmse'], '.4g'):>7} "
            f"{cell(p['paper_loss'], '.2f'):>6} {cell(p['rmse_paper_units'], '.4g'):>8} "
            f"{cell(p['peak_rss_mib'], '.0f'):>7}"
        )
