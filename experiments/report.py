"""``results/README.md`` from the experiments' CSV and JSON files, the paper's figures beside ours.

    python experiments/report.py

Reads ``results/comparison.csv``, ``all30.csv``, ``strategies.csv``, ``gradient-cost.json`` and
``equilibrium.json`` (whichever exist; a missing one is listed as missing) and writes the
summary. Every table states the command that produced its rows and the commits and machines
they came from.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

if str(Path(__file__).resolve().parents[1]) not in sys.path:  # run as a script
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from experiments.report_common import (  # noqa: E402
    RESULTS,
    _best_rows,
    _cell,
    _rows,
)
from experiments.report_lasa import (  # noqa: E402
    LASA_STABILITY,
    _lasa_rows,
    all30_section,
    best_per_shape,
    comparison_section,
    default_section,
    finetune_section,
    paper_v_section,
    seeds_section,
    strategies_section,
    tuned_section,
)
from experiments.report_manytasks import (  # noqa: E402, F401  (tests read PROFILE_BUCKETS here)
    MANYTASKS_CONFIG_CSVS,
    MANYTASKS_ROW_CSVS,
    PROFILE_BUCKETS,
    best_per_k,
    config_rows,
    manytasks_section,
    profile_section,
    stability_section,
)
from experiments.rows import latest  # noqa: E402


def json_section(title: str, name: str, command: str) -> list[str]:
    out = [f"## {title}", ""]
    p = RESULTS / f"{name}.json"
    if not p.is_file():
        return out + [f"_Missing: run `{command}`._", ""]
    data = json.loads(p.read_text())
    out += summary_table(data.get("summary", data))
    for fig in data.get("figures", []):
        out += [f"![{name}]({fig})", ""]
    prov = [f"Command: `{data.get('command', command)}`."]
    prov += [f"{k.capitalize()}: {data[k]}." for k in ("commit", "machine", "date") if k in data]
    return out + [" ".join(prov), ""]


def summary_table(summary: dict) -> list[str]:
    """A JSON summary as a markdown table: one row per entry that is a dict (its keys are the
    columns), then the plain entries as one more table of name and value."""
    rows = {k: v for k, v in summary.items() if isinstance(v, dict)}
    plain = {k: v for k, v in summary.items() if not isinstance(v, dict)}
    out = []
    if rows:
        keys = (c for v in rows.values() for c in v if not isinstance(v[c], dict))
        cols = list(dict.fromkeys(keys))
        out += ["| | " + " | ".join(c.replace("_", " ") for c in cols) + " |"]
        out += ["|---|" + "---|" * len(cols)]
        for k, v in rows.items():
            out.append(f"| {k} | " + " | ".join(_cell(v.get(c, "—")) for c in cols) + " |")
        out.append("")
    if plain:
        out += ["| quantity | value |", "|---|---|"]
        out += [f"| {k.replace('_', ' ')} | {_cell(v)} |" for k, v in plain.items()]
        out.append("")
    return out


def _floor_table(first: str, items, paper: str, ours: dict) -> list[str]:
    """Rows ``(name, floor entry)`` of a floor JSON as a table: the floor per growth, the growth
    the paper's figure needs (key ``least_growth_for_<paper>``), our lowest RMSE and the paper's
    figure (key ``<paper>``)."""
    from snmode_drake.analysis.metrics import LEAST_GROWTH_HI

    items = list(items)
    growths = list(items[0][1]["floor"]) if items else []
    word = paper.replace("paper_", "")
    out = [
        f"| {first} | " + " | ".join(f"floor, growth {g}" for g in growths)
        + f" | growth the paper's {word} needs | lowest RMSE here | paper {word} |",
        "|---|" + "---|" * (len(growths) + 3),
    ]  # fmt: skip
    for name, r in items:
        need = r.get(f"least_growth_for_{paper}", "—")
        out.append(
            f"| {name} | " + " | ".join(_cell(v) for v in r["floor"].values())
            + f" | {f'> {LEAST_GROWTH_HI:g}' if need is None else _cell(need)} "
            f"| {_cell(ours.get(name, '—'))} | {_cell(r.get(paper) or '—')} |"
        )  # fmt: skip
    return out


def _floor_provenance(data: dict) -> str:
    prov = [f"Command: `{data.get('command')}` (stride {data.get('stride')})."]
    prov += [f"{k.capitalize()}: {data[k]}." for k in ("commit", "machine", "date") if k in data]
    return " ".join(prov)


def _floor_data(path: Path | None, name: str, command: str, heading: str):
    """``(lines so far, data)`` of the floor JSON ``results/<name>``; data None if missing."""
    out = [heading, ""]
    p = path or RESULTS / name
    if not p.is_file():
        return out + [f"_Missing: run `{command}`._", ""], None
    return out, json.loads(p.read_text())


def _lowest(rows, key: str) -> dict[str, float]:
    """The lowest RMSE of ``rows`` per value of ``key``."""
    return {k: float(r["rmse"]) for k, r in _best_rows(rows, key).items()}


def lasa_floor_section(path: Path | None = None, rows: list[dict] | None = None) -> list[str]:
    """The separation floor of the comparison's shapes (``python experiments/lasa.py floor``,
    ``results/lasa-floor.json``) beside the lowest RMSE of ``rows`` (default: the comparison,
    tuned and fine-tuned rows) and the paper's best."""
    out, data = _floor_data(
        path,
        "lasa-floor.json",
        "python experiments/lasa.py floor",
        "## How far the demos let a field get (the separation floor)",
    )
    if data is None:
        return out
    ours = _lowest(_lasa_rows() if rows is None else rows, "dataset")
    out += [
        "The least RMSE that any field whose solutions separate by at most `growth` times "
        "their starts' distance can reach on each shape's demos (`snmode_drake.analysis.metrics."
        "separation_floor`), the least growth at which that floor comes down to the paper's "
        "best for the shape (`least_growth`; paper figures apply to the improved sets only), "
        "and the lowest RMSE of the comparison, tuned and fine-tuned rows.",
        "",
    ]
    items = [(r["dataset"], r) for r in data.get("floors", [])]
    out += _floor_table("dataset", items, "paper_best", ours)
    return out + ["", _floor_provenance(data), ""]


def floor_section(path: Path | None = None) -> list[str]:
    """The separation floor of ``multi:<k>`` (``python experiments/manytasks.py floor``,
    ``results/manytasks-floor.json``) beside the lowest RMSE of the k-manipulator CSVs and the
    paper's loss."""
    out, data = _floor_data(
        path,
        "manytasks-floor.json",
        "python experiments/manytasks.py floor",
        "### How far the demos let a field get (the separation floor)",
    )
    if data is None:
        return out
    ours = _lowest([r for n in MANYTASKS_ROW_CSVS for r in _rows(n)], "k")
    out += [
        "The least RMSE that any field whose solutions separate by at most `growth` times "
        "their starts' distance can reach on the demos (`snmode_drake.analysis.metrics."
        "separation_floor`: growth 1 is a field that does not separate its solutions), the "
        "least growth at which that floor comes down to the paper's loss, and the lowest RMSE "
        "of the rows above.",
        "",
    ]
    out += _floor_table("k", data.get("floors", {}).items(), "paper_loss", ours)
    return out + ["", _floor_provenance(data), ""]


def _latest_per_dataset(rows: list[dict]) -> list[dict]:
    """The latest row (by date) of each dataset, in the order of the datasets' first rows: the
    default recipe's solver is part of the recipe, so a row of a later default supersedes the
    earlier default's whatever its solver."""
    last: dict[str, dict] = {}
    for r in rows:
        if r["dataset"] not in last or r["date"] >= last[r["dataset"]]["date"]:
            last[r["dataset"]] = r
    return list(last.values())


def main() -> int:
    from experiments.coverage_curve import coverage_section, load_curve

    lines = [
        "# Results",
        "",
        "Produced by `python experiments/report.py` from the files in this folder; each section "
        "names the command, commits and machine of its rows. Timings are wall-clock seconds on "
        "the machine named (a shared 2-core CPU unless stated), so they vary from run to run.",
        "",
    ]
    defaults = _latest_per_dataset(
        latest([r for r in _rows("default") if ":scale=" not in r["dataset"]])
    )
    lines += default_section(defaults)
    lines += paper_v_section(_rows("paper-v"), defaults)
    # one table per commit: each commit's seed rows are its own default recipe's
    by_commit: dict[str, list[dict]] = {}
    for r in _rows("seeds"):
        by_commit.setdefault(r["commit"], []).append(r)
    for commit, rows in by_commit.items():
        title = f"The default recipe of {commit[:12]} across seeds (issue 25)"
        lines += seeds_section(rows, _rows("default"), title=title)
    lines += coverage_section(*load_curve())
    lines += comparison_section(_rows("comparison"))
    lines += tuned_section(_rows("tuned"), _rows("comparison"))
    lines += finetune_section(_rows("finetune"))
    lines += best_per_shape(_lasa_rows())
    lines += lasa_floor_section()
    lines += all30_section(latest(_rows("all30")))
    lines += strategies_section(_rows("strategies"), _rows("comparison"))
    lines += json_section(
        "Gradient cost (g vs f)", "gradient-cost", "python benchmarks/gradient_cost.py --json"
    )
    lines += json_section(
        "The equilibrium issue (Manek-Kolter vs sNMODE)",
        "equilibrium",
        "python experiments/equilibrium.py",
    )
    lines += manytasks_section()
    for name in MANYTASKS_CONFIG_CSVS:
        lines += config_rows(_rows(name))
    lines += best_per_k([r for n in MANYTASKS_ROW_CSVS for r in _rows(n)])
    lines += profile_section()
    lines += stability_section()
    for name, what in LASA_STABILITY.items():
        lines += stability_section(
            RESULTS / f"{name}.json",
            f"Stability of the S^3 models: {what} (verify and the default field sweep)",
            f"python experiments/manytasks.py stability --model MODEL --starts 200 "
            f"--max-steps 2000 --out results/{name}.json",
        )
    lines += floor_section()
    (RESULTS / "README.md").write_text("\n".join(lines))
    print(f"wrote {RESULTS / 'README.md'}")
    return 0


if __name__ == "__main__":
    from snmode_drake.scripting import run_main

    raise SystemExit(run_main(main))
