"""What the sections of `experiments.report` share: the results folder, its rows, and the
cells and provenance lines of its tables."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"

# Table comparison-lasa of the paper: best RMSE per shape over TS / Exp / DC.
PAPER_BEST = {
    "GShape": 0.11,
    "NShape": 0.18,
    "WShape": 0.06,
    "BendedLine": 0.27,
    "Multi_Models_4": 0.11,
    "CShape": 0.0064,
    "Sshape": 0.0049,
    "Zshape": 0.0061,
    "Leaf_1": 0.0037,
    "Multi_Models_3": 0.0018,
}


PAPER_MEDIAN_TIME = 135.0  # s per model, three-stage, 24-core CPU


def _rows(name: str) -> list[dict]:
    """Rows of ``results/<name>.csv`` and of ``results/<name>-*.csv`` (parts run in parallel
    processes write separate files)."""
    from experiments.rows import read_rows

    files = [RESULTS / f"{name}.csv", *sorted(RESULTS.glob(f"{name}-*.csv"))]
    return [r for f in files for r in read_rows(f)]


def _provenance(rows: list[dict]) -> str:
    commits = sorted({r["commit"] for r in rows if r["commit"]})
    machines = sorted({r["machine"] for r in rows})
    commands = sorted({r["command"] for r in rows})
    dates = sorted(r["date"] for r in rows)
    return (
        f"Commands: {'; '.join(f'`{c}`' for c in commands)}. Commits: {', '.join(commits)}. "
        f"Machines: {'; '.join(machines)}. Dates: {dates[0]} to {dates[-1]}."
    )


def _best_rows(rows, key: str) -> dict[str, dict]:
    """The row of lowest RMSE of ``rows`` per value of ``key`` (the first of equal ones), in the
    order the values first appear."""
    best: dict[str, dict] = {}
    for r in rows:
        if r[key] not in best or float(r["rmse"]) < float(best[r[key]]["rmse"]):
            best[r[key]] = r
    return best


def _cell(v) -> str:
    if isinstance(v, bool) or v is None:
        return str(v)
    if isinstance(v, int | float):
        return f"{v:.4g}"
    if isinstance(v, list) and all(isinstance(x, int | float) for x in v):
        return ", ".join(f"{x:.4g}" for x in v)
    return str(v)
