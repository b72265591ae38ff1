"""The coverage curve of issue 25: the default recipe's RMSE on the improved S^3 set against
the demos' distance to the goal, at six tangent scales, beside the GMM baseline SDS-RM.

    python experiments/lasa.py comparison --solvers exp --out results/default-a.csv \\
        --families rlasa2-s3:scale=0.002,rlasa2-s3:scale=0.005      # and the other scales
    python experiments/coverage_curve.py        # results/coverage.png, docs/coverage.png

The rows come from ``results/default-*.csv`` and ``results/coverage-*.csv`` (the latest row
per dataset; 0.001 is ``rlasa2-s3:<Shape>:legible``, 0.01 the literal ``rlasa2-s3:<Shape>``):
the default recipe, seed 0, one trial each. SDS-RM's figures are
``../shared/baselines/sdsrm_coverage.csv`` (best of 6 GMM fits per dataset). The claim holds
where ours is at or below SDS-RM's and at most `CLAIM_BOUND` at every scale; both count the
continuous flow (ours ``rmse_flow``, SDS-RM's ``rmse_full``).
"""

from __future__ import annotations

import csv
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"
DOCS = ROOT / "docs"
COVERAGE_CSV = ROOT.parent / "shared" / "baselines" / "sdsrm_coverage.csv"
SCALES = (0.001, 0.002, 0.003, 0.005, 0.007, 0.01)
SHAPES = ("GShape", "NShape", "WShape", "BendedLine", "Multi_Models_4")
#: the issue's bound on ours at every scale
CLAIM_BOUND = 0.3
PRESET_SCALES = {"legible": 0.001, "": 0.01}


def scale_of(dataset: str) -> float | None:
    """The tangent scale of an ``rlasa2-s3`` dataset name (``...:legible`` 0.001, no preset
    0.01, ``...:scale=X`` X); None for another family or preset."""
    parts = dataset.split(":")
    if parts[0] != "rlasa2-s3" or len(parts) < 2:
        return None
    third = parts[2] if len(parts) > 2 else ""
    if third.startswith("scale="):
        return float(third[len("scale=") :])
    return PRESET_SCALES.get(third)


def coverage_rows(rows: list[dict]) -> dict[tuple[str, float], dict]:
    """``(shape, scale) -> row`` for the rows of the curve's shapes and scales (the last row
    of a pair wins, as the CSVs append)."""
    out = {}
    for r in rows:
        scale = scale_of(r["dataset"])
        shape = r["dataset"].split(":")[1]
        if scale in SCALES and shape in SHAPES:
            out[(shape, scale)] = r
    return out


def sdsrm_coverage(path: Path | None = None) -> dict[tuple[str, float], dict]:
    """``(shape, scale) -> row`` of SDS-RM's coverage CSV ({} if it is not there)."""
    path = COVERAGE_CSV if path is None else Path(path)
    if not path.is_file():
        return {}
    with path.open(newline="") as fh:
        return {
            (r["dataset"].split(":")[1], float(r["tangent_scale"])): r for r in csv.DictReader(fh)
        }


def _flow(r: dict | None) -> float | None:
    return float(r["rmse_flow"]) if r and r.get("rmse_flow") else None


def coverage_section(ours: dict, sdsrm: dict) -> list[str]:
    """Markdown: per shape and scale ours (continuous flow) / SDS-RM (full), the demos' mean
    distance to the goal, and whether the claim holds."""
    out = ["## Coverage curve: the improved S^3 set at six tangent scales (issue 25)", ""]
    if not ours:
        return out + [
            "_Missing: run the commands in `experiments/coverage_curve.py`'s docstring._",
            "",
        ]
    out += [
        "The default recipe (one trial per cell, seed 0) on `rlasa2-s3` built at tangent "
        "scales 0.001 (`:legible`) to 0.01 (the literal construction), against SDS-RM "
        "(`../shared/baselines/sdsrm_coverage.csv`, best of 6 GMM fits). Each cell: ours, "
        "the continuous flow's RMSE / SDS-RM's at every sample; `d` is the demos' mean "
        "distance to the goal (rad). A cell is marked `*` where ours is at or below SDS-RM "
        f"and at most {CLAIM_BOUND}. Picture: `coverage.png`.",
        "",
        "| shape | " + " | ".join(f"{s:g}" for s in SCALES) + " |",
        "|---|" + "---|" * len(SCALES),
    ]
    held = total = 0
    for shape in SHAPES:
        cells = []
        for s in SCALES:
            mine, base = _flow(ours.get((shape, s))), sdsrm.get((shape, s))
            if mine is None:
                cells.append("—")
                continue
            dist = float(ours[(shape, s)]["mean_goal_distance"])
            ref = float(base["rmse_full"]) if base else None
            ok = ref is not None and mine <= ref and mine <= CLAIM_BOUND
            total += ref is not None
            held += ok
            cells.append(
                f"{mine:.3g} / {'—' if ref is None else f'{ref:.3g}'}"
                f"{' *' if ok else ''} (d {dist:.2f})"
            )
        out.append(f"| {shape} | " + " | ".join(cells) + " |")
    times = [float(r["time_s"]) for r in ours.values()]
    commits = sorted({r["commit"] for r in ours.values() if r.get("commit")})
    commands = sorted({r["command"] for r in ours.values()})
    out += [
        "",
        f"The claim holds in {held} of {total} cells with both figures "
        f"({len(ours)} of {len(SHAPES) * len(SCALES)} cells trained). Training time per "
        f"model: median {statistics.median(times):.0f} s, slowest {max(times):.0f} s.",
        "",
        f"Commands: {'; '.join(f'`{c}`' for c in commands)}. Commits: {', '.join(commits)}.",
        "",
    ]
    by_commit = {}
    for (_, scale), r in ours.items():
        by_commit.setdefault(r.get("commit", ""), set()).add(f"{scale:g}")
    if len(by_commit) > 1:
        out[-1:-1] = [
            "Cells of different commits are the default recipe of their commit, which may "
            "differ (`git log training/config.py`): "
            + "; ".join(f"{c or '?'}: scales {', '.join(sorted(v))}" for c, v in by_commit.items())
            + ".",
            "",
        ]
    return out


def coverage_figure(ours: dict, sdsrm: dict, paths) -> list[Path]:
    """One panel per shape: RMSE against the tangent scale (log-log), ours (continuous flow,
    solid) and SDS-RM's (dashed), each scale's tick labelled with the demos' mean distance to
    the goal; the claim's bound dotted. Written to each of ``paths``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(SHAPES), figsize=(3.0 * len(SHAPES), 3.4), sharey=True)
    for ax, shape in zip(axes, SHAPES, strict=True):
        mine = [(s, _flow(ours[(shape, s)])) for s in SCALES if (shape, s) in ours]
        base = [(s, float(sdsrm[(shape, s)]["rmse_full"])) for s in SCALES if (shape, s) in sdsrm]
        if mine:
            ax.plot(*zip(*mine, strict=True), "o-", color="tab:orange", label="sNMODE (default)")
        if base:
            ax.plot(*zip(*base, strict=True), "s--", color="tab:blue", label="SDS-RM")
        ax.axhline(CLAIM_BOUND, color="0.5", lw=0.8, ls=":")
        ax.set_xscale("log")
        ax.set_yscale("log")
        dist = {s: float(r["mean_goal_distance"]) for (sh, s), r in ours.items() if sh == shape}
        ax.set_xticks(list(SCALES))
        ax.set_xticklabels(
            [f"{s:g}\n{dist[s]:.2f}" if s in dist else f"{s:g}" for s in SCALES], fontsize=6
        )
        ax.minorticks_off()
        ax.set_title(shape, fontsize=9)
        ax.set_xlabel("tangent scale / mean distance (rad)", fontsize=7)
    axes[0].set_ylabel("RMSE (rad), continuous flow")
    axes[0].legend(fontsize=7)
    fig.suptitle("improved R-LASA on S^3: the default recipe against SDS-RM", fontsize=10)
    fig.tight_layout()
    out = []
    for p in paths:
        p = Path(p)
        p.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(p, dpi=120)
        out.append(p)
    plt.close(fig)
    return out


def load_curve() -> tuple[dict, dict]:
    """Ours (from ``results/default-*.csv`` and ``results/coverage-*.csv``) and SDS-RM's."""
    from experiments.report_common import _rows
    from experiments.rows import latest

    return coverage_rows(latest(_rows("default") + _rows("coverage"))), sdsrm_coverage()


def main() -> int:
    sys.path.insert(0, str(ROOT))
    ours, sdsrm = load_curve()
    if not ours:
        print("no coverage rows yet: see this script's docstring", file=sys.stderr)
        return 1
    for p in coverage_figure(ours, sdsrm, [RESULTS / "coverage.png", DOCS / "coverage.png"]):
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    from snmode_drake.scripting import run_main

    raise SystemExit(run_main(main))
