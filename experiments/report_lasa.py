"""The Riemannian LASA sections of ``results/README.md`` (`experiments.report` assembles them):
the default recipe against SDS-RM, the centred ICNN against the paper's V, seeds, the solver
comparison, tuned and fine-tuned rows, the best per shape, all 30 shapes and the training
strategies. Each function takes its rows and returns the section's Markdown lines."""

from __future__ import annotations

import json
import re
import statistics
from pathlib import Path

from experiments.report_common import (
    PAPER_BEST,
    PAPER_MEDIAN_TIME,
    RESULTS,
    ROOT,
    _best_rows,
    _provenance,
    _rows,
)
from experiments.rows import split_name

# What each family of the comparison is (`snmode_drake.datasets.rlasa2` has the construction);
# how far its demos reach is read from the rows (``mean_goal_distance``).
_ORIGINAL = "SDS-RM's original Riemannian LASA, regenerated exactly from LASA."


FAMILY_NOTES = {
    "rlasa-s3": _ORIGINAL,
    "rlasa-spd": _ORIGINAL,
    "rlasa2-s3": "The paper's improved set read literally (tangent scale 1/100); its demos wind "
    "around S^3.",
    "rlasa2-s3:legible": "The paper's improved set at a tenth of the literal tangent scale, the "
    "letters legible as in the paper's figure.",
    "rlasa2-spd": "The paper's improved set at whitened tangent scale 0.002 (the literal one / 5).",
    "rlasa2-spd:ambient": "The paper's improved set at whitened tangent scale 1e-4: the chart "
    "coordinates at S^3's scale read as an ambient tangent at 100 I, the smallest reading of "
    "the text.",
}


#: JSON files of `manytasks.py stability` on the LASA models, and what their models are
LASA_STABILITY = {
    "lasa-stability-centered": "the default (a centred ICNN), results/default-o.csv's models",
    "lasa-stability-paper-v": "the paper's V (spec:s3-paper-v), results/paper-v-s3.csv's models",
}


PAPER_STRATEGIES = {"three-stage": (135.0, 0.11), "direct": (364.0, 0.14)}


#: the GMM baseline's measured figures (`../shared/baselines/README.md` says how they were made)
SDSRM_CSV = ROOT.parent / "shared" / "baselines" / "sdsrm.csv"


def _lasa_rows() -> list[dict]:
    """Every row of the paper's LASA table: the comparison's, the tuned configs' and the
    fine-tuned models'."""
    return _rows("comparison") + _rows("tuned") + _rows("finetune")


def _fam(r: dict) -> str:
    return split_name(r["dataset"])[0]


def _shape(r: dict) -> str:
    return split_name(r["dataset"])[1]


def _config_of(r: dict) -> str | None:
    """The ``--config`` of a row's command; None for the default config."""
    words = r["command"].split()
    return words[words.index("--config") + 1] if "--config" in words else None


def _paper_of(family: str, shape: str) -> float | None:
    """The paper's best RMSE for ``shape`` (its figures are for the improved sets only)."""
    return PAPER_BEST.get(shape) if family.startswith("rlasa2") else None


def _met(rmse: float | None, paper: float | None) -> str:
    """The "met" cell: at or below the paper's best, or "—" where either is missing."""
    return "—" if paper is None or rmse is None else ("yes" if rmse <= paper else "no")


def _config_name(r: dict) -> str:
    """A row's ``--config`` in backquotes (a run spec ``spec:NAME`` as it is, a file by its
    name), or "default"."""
    config = _config_of(r)
    if not config:
        return "default"
    return f"`{config}`" if config.startswith("spec:") else f"`{Path(config).name}`"


def tried_per_dataset(tune_dir: Path | None = None) -> dict[str, int]:
    """How many configs were tried per dataset beyond the default: its run specs
    (`training.run_specs`) and the trials of its `snmode tune` records in ``results/tune/``."""
    from training.run_specs import specs

    counts: dict[str, int] = {}
    for spec in specs().values():
        counts[spec["dataset"]] = counts.get(spec["dataset"], 0) + 1
    for path in sorted((tune_dir or RESULTS / "tune").glob("*.json")):
        record = json.loads(path.read_text())
        dataset = record.get("dataset")
        if dataset:
            counts[dataset] = counts.get(dataset, 0) + int(record.get("trials") or 0)
    return counts


def sdsrm_rows(path: Path | None = None) -> dict[tuple[str, str], dict]:
    """SDS-RM's rows by ``(dataset, variant)`` (empty where the file is missing)."""
    import csv

    path = SDSRM_CSV if path is None else path
    if not path.is_file():
        return {}
    with path.open(newline="") as fh:
        return {(r["dataset"], r["variant"]): r for r in csv.DictReader(fh)}


#: ``--config`` files of rows in the default table whose YAML is a later commit's default
#: (`snmode config` printed the same YAML there): the table counts those rows as that default
CONFIG_IS_DEFAULT = {
    "/tmp/exp/body/bodydc.yaml": (
        "`snmode config --manifold SPD2 --set model.body_frame=true --set solver=dc` at "
        "00af457, which is the SPD(2) default of e4d82da: `snmode config --manifold SPD2` "
        "prints the same YAML there, and `snmode train --dataset NAME` trains the same model"
    ),
}


def _config_notes(rows: list[dict]) -> list[str]:
    """What `CONFIG_IS_DEFAULT` says of the ``--config`` files the rows' commands name."""
    named = sorted({m for r in rows for m in re.findall(r"--config (\S+)", r["command"])})
    return [
        f"Rows run with `--config {c}`: {CONFIG_IS_DEFAULT[c]}."
        for c in named
        if c in CONFIG_IS_DEFAULT
    ]


def default_section(rows: list[dict], sdsrm: dict | None = None) -> list[str]:
    """The default recipe (no config, seed 0) against SDS-RM on the same data: our RMSE with
    the model's own discretisation and with the continuous flow, SDS-RM's on the stride-10
    grid and at every sample; the targets count the flows (ours ``rmse_flow`` against its
    ``rmse_full``)."""
    out = ["## The default recipe against SDS-RM (issue 25)", ""]
    if not rows:
        return out + [
            "_Missing: run `python experiments/lasa.py comparison --families "
            "rlasa-s3,rlasa2-s3:legible,rlasa2-s3 --solvers exp --out results/default-s3.csv` "
            "and the SPD families with `--solvers dc --out results/default-spd.csv`._",
            "",
        ]
    sdsrm = sdsrm_rows() if sdsrm is None else sdsrm
    out += [
        "One config for every row, the default of `training/config.py` (`snmode train "
        "--dataset NAME` with nothing else), seed 0, no selection: one trial per row. "
        "`rmse` is the model's own discretisation (its solver, midpoint steps at its stride: "
        "every 10th sample until stop 25, from the demos since, `training.config.for_dataset`), "
        "`flow` its continuous flow (RK4 at every sample, by the numpy runtime), "
        "what the robot follows. SDS-RM: `../shared/baselines/sdsrm.csv` (best of 6-20 GMM "
        "fits per shape), `grid` on every 10th sample, `full` at every sample; for the "
        "`:ambient` SPD rows also its stronger `scale20` variant. `beats` compares the flows: "
        "ours `flow` at or below SDS-RM's `full` (and, for `:ambient`, below `scale20`'s too "
        "and the paper's best).",
        "",
        "| dataset | rmse | flow | SDS-RM grid | SDS-RM full | SDS-RM scale20 full | paper best "
        "| beats | time (s) | commit |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    wins = total = 0
    times = []
    for r in rows:
        fam, shape = _fam(r), _shape(r)
        base = sdsrm.get((r["dataset"], "script"))
        s20 = sdsrm.get((r["dataset"], "scale20"))
        paper = _paper_of(fam, shape)
        flow = float(r["rmse_flow"]) if r.get("rmse_flow") else None
        targets = [float(base["rmse_full"])] if base else []
        if fam.endswith(":ambient"):
            targets += [float(s20["rmse_full"])] if s20 else []
            targets += [paper] if paper is not None else []
        beats = "—"
        if flow is not None and targets:
            total += 1
            ok = flow <= min(targets)
            wins += ok
            beats = "yes" if ok else f"no ({flow / min(targets):.2f}x)"
        times.append(float(r["time_s"]))
        out.append(
            f"| {r['dataset']} | {float(r['rmse']):.4g} | "
            f"{'—' if flow is None else f'{flow:.4g}'} | "
            f"{base['rmse_grid10'] if base else '—'} | {base['rmse_full'] if base else '—'} | "
            f"{s20['rmse_full'] if s20 else '—'} | {'—' if paper is None else paper} | "
            f"{beats} | {float(r['time_s']):.0f} | {r['commit']} |"
        )
    commits = sorted({r["commit"].removesuffix("+dirty") for r in rows if r.get("commit")})
    if len(commits) > 1:
        out += [
            "",
            "Each row is the default of its commit (the commit column); where the default "
            "changed between those commits (`git log training/config.py` says when) rows of "
            "different commits are different recipes.",
        ]
    notes = _config_notes(rows)
    if notes:
        out += ["", *notes]
    out += [
        "",
        f"At or below every target: {wins} of {total}. Training time per model: median "
        f"{statistics.median(times):.0f} s, slowest {max(times):.0f} s (two runs side by side "
        "on the machine named, some with the test suite or sweeps beside them as well; the "
        f"paper's median {PAPER_MEDIAN_TIME:.0f} s was on 24 cores).",
        "",
        _provenance(rows),
        "",
    ]
    return out


def paper_v_section(baseline: list[dict], defaults: list[dict], sdsrm: dict | None = None):
    """The S^3 default (a centred ICNN) against the same recipe with the paper's ``V``
    (``spec:s3-paper-v``, ``results/paper-v-s3.csv``), trained side by side on one machine:
    per dataset both flows and SDS-RM's ``rmse_full``; a default row of the baseline's commit
    (``defaults``: the latest per dataset)."""
    out = ["## The centred ICNN against the paper's V, side by side (issue 25)", ""]
    if not baseline:
        return out + [
            "_Missing: run `python experiments/lasa.py comparison --families "
            "rlasa-s3,rlasa2-s3:legible --solvers exp --config spec:s3-paper-v --out "
            "results/paper-v-s3.csv`._",
            "",
        ]
    sdsrm = sdsrm_rows() if sdsrm is None else sdsrm
    commits = {r["commit"] for r in baseline}
    centred = {r["dataset"]: r for r in defaults if r["commit"] in commits}
    out += [
        "Seed 0, one trial each; the same defaults but `model.centered` (the ICNN's linear "
        "term minus its gradient at `F(x_e)`, so `V`'s learned part vanishes nowhere). "
        "The field sweeps of both sets of models are the two stability tables at the end.",
        "",
        "| dataset | paper's V flow | centred flow | SDS-RM full | at or below: paper's V / "
        "centred |",
        "|---|---|---|---|---|",
    ]
    wins = [0, 0]
    for r in baseline:
        c = centred.get(r["dataset"])
        base = sdsrm.get((r["dataset"], "script"))
        pv = float(r["rmse_flow"])
        cv = float(c["rmse_flow"]) if c else None
        full = float(base["rmse_full"]) if base else None
        marks = []
        for i, v in enumerate((pv, cv)):
            ok = v is not None and full is not None and v <= full
            wins[i] += ok
            marks.append("yes" if ok else "no")
        out.append(
            f"| {r['dataset']} | {pv:.4g} | {'—' if cv is None else f'{cv:.4g}'} | "
            f"{'—' if full is None else f'{full:.4g}'} | {' / '.join(marks)} |"
        )
    rows = baseline + list(centred.values())
    out += [
        "",
        f"At or below SDS-RM: paper's V {wins[0]} of {len(baseline)}, centred {wins[1]}.",
        "",
        _provenance(rows),
        "",
    ]
    return out


def seeds_section(
    seeds: list[dict],
    defaults: list[dict],
    sdsrm: dict | None = None,
    title: str = "The default recipe across seeds (issue 25)",
) -> list[str]:
    """The default recipe at other seeds (rows of ``results/seeds-*.csv`` of one recipe)
    beside its seed-0 row (of ``defaults``, every default row: the latest made before the
    dataset's first seed row): per dataset the continuous flow's RMSE at each seed, their mean
    and how many seeds are at or below SDS-RM's ``rmse_full``; ``title`` the heading."""
    if not seeds:
        return []
    sdsrm = sdsrm_rows() if sdsrm is None else sdsrm
    by: dict[str, dict[int, float]] = {}
    # seed 0: per dataset the latest default row made before its first other seed (the recipe
    # the seeds ran with: a later default, e.g. a changed architecture, is not their recipe)
    first = {}
    for r in seeds:
        first[r["dataset"]] = min(first.get(r["dataset"], r["date"]), r["date"])
    zero: dict[str, dict] = {}
    for r in defaults:
        d = r["dataset"]
        if r["seed"] == "0" and d in first and r["date"] <= first[d]:
            if d not in zero or r["date"] >= zero[d]["date"]:
                zero[d] = r
    for r in list(zero.values()) + seeds:
        if r.get("rmse_flow"):
            by.setdefault(r["dataset"], {})[int(r["seed"])] = float(r["rmse_flow"])
    shown = list(dict.fromkeys(r["dataset"] for r in seeds))
    all_seeds = sorted({int(r["seed"]) for r in seeds} | {0})
    out = [
        f"## {title}",
        "",
        "The default recipe of the seeds' commit (one config, one trial per row) trained "
        "again at other seeds; seed 0 is that recipe's default row (the latest made before "
        "the seeds: where the default changed since, the default section's row is a later "
        "recipe's). `flow` RMSE as there; `at or below` counts the seeds whose flow is at or "
        "below SDS-RM's `full`.",
        "",
        "| dataset | SDS-RM full | "
        + " | ".join(f"seed {k}" for k in all_seeds)
        + " | mean | at or below |",
        "|---|---|" + "---|" * len(all_seeds) + "---|---|",
    ]
    for d in shown:
        vals = [by.get(d, {}).get(k) for k in all_seeds]
        base = sdsrm.get((d, "script"))
        full = float(base["rmse_full"]) if base else None
        have = [v for v in vals if v is not None]
        met = "—" if full is None else f"{sum(v <= full for v in have)}/{len(have)}"
        out.append(
            f"| {d} | {'—' if full is None else base['rmse_full']} | "
            + " | ".join("—" if v is None else f"{v:.4g}" for v in vals)
            + f" | {statistics.mean(have):.4g} | {met} |"
        )
    return out + ["", _provenance(seeds), ""]


def comparison_section(rows: list[dict]) -> list[str]:
    out = ["## Solver comparison (Table comparison-lasa)", ""]
    if not rows:
        return out + ["_Missing: run `python experiments/lasa.py comparison`._", ""]
    families = list(dict.fromkeys(_fam(r) for r in rows))
    solvers = ["ts", "exp", "dc"]
    for fam in families:
        fr = [r for r in rows if _fam(r) == fam]
        shapes = list(dict.fromkeys(_shape(r) for r in fr))
        out += [f"### {fam}", ""]
        reach = [float(r["mean_goal_distance"]) for r in fr if r.get("mean_goal_distance")]
        note = FAMILY_NOTES.get(fam, "")
        if reach:
            note += (
                f" Mean distance of the demos to the goal: {min(reach):.3g}-{max(reach):.3g}"
                " over these shapes."
            )
        if note:
            out += [note.strip(), ""]
        head = "| shape | " + " | ".join(f"{s} RMSE (rel.)" for s in solvers)
        head += " | best | paper best | met | median time (s) |"
        out += [head, "|" + "---|" * (len(solvers) + 5)]
        for shape in shapes:
            cells, best, times = [], None, []
            for s in solvers:
                rs = [r for r in fr if _shape(r) == shape and r["solver"] == s]
                if not rs:
                    cells.append("—")
                    continue
                v = statistics.median(float(r["rmse"]) for r in rs)
                rel = statistics.median(float(r["rmse_relative"]) for r in rs)
                times += [float(r["time_s"]) for r in rs]
                cells.append(f"{v:.3g} ({rel:.2f})")
                best = v if best is None else min(best, v)
            paper = _paper_of(fam, shape)
            met = _met(best, paper)
            t = f"{statistics.median(times):.0f}" if times else "—"
            out.append(
                f"| {shape} | {' | '.join(cells)} | {best:.3g} | "
                f"{paper if paper is not None else '—'} | {met} | {t} |"
            )
        out.append("")
    times = [float(r["time_s"]) for r in rows]
    out += [
        f"Median training time per model: {statistics.median(times):.0f} s over {len(rows)} "
        f"models (paper: {PAPER_MEDIAN_TIME:.0f} s on a 24-core CPU).",
        "",
        _provenance(rows),
        "",
    ]
    return out


def all30_section(rows: list[dict]) -> list[str]:
    out = ["## All 30 shapes", ""]
    if not rows:
        return out + ["_Missing: run `python experiments/lasa.py all30`._", ""]
    for fam in dict.fromkeys(_fam(r) for r in rows):
        fr = sorted((r for r in rows if _fam(r) == fam), key=lambda r: _shape(r).lower())
        out += [
            f"### {fam} ({fr[0]['solver']})",
            "",
            "| shape | RMSE | flow | relative | time (s) | commit |",
            "|---|---|---|---|---|---|",
        ]
        for r in fr:
            flow = f"{float(r['rmse_flow']):.3g}" if r.get("rmse_flow") else "—"
            out.append(
                f"| {_shape(r)} | {float(r['rmse']):.3g} | {flow} | "
                f"{float(r['rmse_relative']):.3f} | {float(r['time_s']):.0f} | {r['commit']} |"
            )
        med = statistics.median(float(r["rmse"]) for r in fr)
        times = [float(r["time_s"]) for r in fr]
        out += [
            "",
            f"{len(fr)} shapes, one trial each (the latest row per shape); median RMSE "
            f"{med:.3g}; training time median {statistics.median(times):.0f} s, slowest "
            f"{max(times):.0f} s.",
            "",
        ]
        pic = RESULTS / f"all30-{fam.replace(':', '-')}.png"
        if pic.is_file():
            out += [f"![{fam}]({pic.name})", ""]
    return out + [_provenance(rows), ""]


def tuned_section(rows: list[dict], comparison: list[dict]) -> list[str]:
    """Solver-comparison jobs retrained with a config found by ``snmode tune`` (``--config`` in
    the row's command), beside the default config's row and the paper's best."""
    if not rows:
        return []
    out = ["## Tuned configs (`snmode tune`) on the solver comparison", ""]
    # the legend of the config names (every tuned row names its --config)
    out += [
        "A run spec (`training/run_specs.yaml`) named `*-std-pin` is the tuned spec of the "
        "same name without the suffix, with `standardize: scalar` and `pin_start: true` "
        "added, and `*-pin` the same with `pin_start: true` alone (neither retuned); a "
        "`*-retuned` spec is `snmode tune` run again around one of these, and a "
        "`*-from-mm3` spec is `snmode tune` on its shape around Multi_Models_3's retuned "
        "config. Each spec's note names its study, base config and record. A `*-wide` spec is not "
        "tuned: it is the shape's best config before it with 128-unit networks instead of "
        "64, four times the steps of stages 1b, 2 and 3, a third of the learning rates of "
        "stages 1a, 1b and 3, and "
        "ten times stage 2's projection weight; its note names the spec it came from. "
        "Suffixes after these change one thing each, against the config named without "
        "them: `-gN` and `-fN` N times the steps of stage 1b and of stage 3, `-flrN` N "
        "times stage 3's learning rate, `-pN` stage 2's projection weight N, `-evN` stage "
        "3 evaluated every N steps, `-dN` N hidden layers in the base network, `-ms3`, "
        "`-ms03`, `-ms02`, `-ms01` and `-ms003` stage 3's continuity weight (`lambda_ms`) "
        "times 3, 0.3, 0.2, 0.1 and 0.03, `-lf001` stage 3's learning rate decayed to 0.01 "
        "of itself instead of 0.1 (`lr_final`).",
        "",
    ]
    out += [
        "`tried`: the configs tried on the dataset besides the default, its run specs and "
        "its `snmode tune` trials (`tried_per_dataset`); each row is the selected one of them.",
        "",
        "| dataset | solver | tuned RMSE | default RMSE | paper best | met | time (s) | config "
        "| tried |",
    ]
    out.append("|---|---|---|---|---|---|---|---|---|")
    tried = tried_per_dataset()
    for r in rows:
        base = [
            float(c["rmse"])
            for c in comparison
            if (c["dataset"], c["solver"], c["seed"]) == (r["dataset"], r["solver"], r["seed"])
        ]
        paper = _paper_of(_fam(r), _shape(r))
        rmse = float(r["rmse"])
        met = _met(rmse, paper)
        config = _config_of(r) or "—"
        out.append(
            f"| {r['dataset']} | {r['solver']} | {rmse:.4g} | "
            f"{f'{statistics.median(base):.4g}' if base else '—'} | "
            f"{paper if paper is not None else '—'} | {met} | {float(r['time_s']):.0f} | "
            f"`{config}` | {tried.get(r['dataset'], 0)} |"
        )
    return out + ["", _provenance(rows), ""]


def finetune_section(rows: list[dict]) -> list[str]:
    """Comparison jobs whose three-stage model was then fine-tuned on the reproduction loss
    (``experiments/lasa.py --fine-tune``): the RMSE before and after, against the paper."""
    if not rows:
        return []
    out = [
        "## Fine-tuning on the reproduction loss (`--fine-tune`)",
        "",
        "Each three-stage model fine-tuned as `snmode train --init MODEL --set "
        "shoot_f.steps=N` does: N steps on the RMSE itself (one solution per demo from its "
        "first sample over the whole demo) at stage 3's learning rate, risen to over the first "
        "tenth of the steps, the start kept unless an evaluation beats it. Time is the "
        "three-stage training's and the fine-tuning's together; the fine-tuning's own is in "
        "brackets.",
        "",
        "| dataset | solver | steps | RMSE before | RMSE after | change | paper best | met "
        "| time (s) | config |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        before, after = float(r["rmse_before_fine_tune"]), float(r["rmse"])
        paper = _paper_of(_fam(r), _shape(r))
        own = json.loads(r["stage_times_s"]).get("fine_tune", 0.0)
        out.append(
            f"| {r['dataset']} | {r['solver']} | {r['fine_tune_steps']} | {before:.4g} | "
            f"{after:.4g} | {100 * (after / before - 1):+.0f} % | "
            f"{paper if paper is not None else '—'} | {_met(after, paper)} | "
            f"{float(r['time_s']):.0f} ({own:.0f}) | {_config_name(r)} |"
        )
    return out + ["", _provenance(rows), ""]


def best_per_shape(rows: list[dict]) -> list[str]:
    """The comparison-lasa targets, one row per dataset of the improved sets with a paper
    figure: the row of lowest RMSE among ``rows`` (the comparison's, the tuned configs' and the
    fine-tuned models'),
    its solver, config and time, against the paper's best for the shape."""
    paper_rows = [r for r in rows if _fam(r).startswith("rlasa2") and _shape(r) in PAPER_BEST]
    best = _best_rows(paper_rows, "dataset")
    if not best:
        return []
    out = [
        "## Best per shape against the paper",
        "",
        "The row of lowest RMSE for each shape of the paper's table among the comparison's rows, "
        "the tuned configs' and the fine-tuned models' above, and whether it is at or below the "
        "paper's best; `tried`: the configs tried on the dataset (the default, its run specs "
        "and its `snmode tune` trials), of which the row is the best.",
        "",
        "| dataset | RMSE | paper best | met | solver | time (s) | config | tried |",
        "|---|---|---|---|---|---|---|---|",
    ]
    tried = tried_per_dataset()
    met: dict[str, list[bool]] = {}
    for name, r in best.items():
        rmse, paper = float(r["rmse"]), PAPER_BEST[_shape(r)]
        met.setdefault(_fam(r), []).append(rmse <= paper)
        config = _config_name(r)
        if r.get("fine_tune_steps"):
            config += f" + {r['fine_tune_steps']} fine-tuning steps"
        out.append(
            f"| {name} | {rmse:.4g} | {paper} | {_met(rmse, paper)} "
            f"| {r['solver']} | {float(r['time_s']):.0f} | {config} | "
            f"{1 + tried.get(name, 0)} |"
        )
    counts = "; ".join(f"{fam}: {sum(m)} of {len(m)}" for fam, m in met.items())
    return out + ["", f"Met per family: {counts}.", ""]


def strategies_section(rows: list[dict], comparison: list[dict]) -> list[str]:
    out = ["## Training strategies (three-stage vs direct, Exp)", ""]
    if not rows:
        return out + ["_Missing: run `python experiments/lasa.py strategies`._", ""]
    fams = {_fam(r) for r in rows}
    # Three-stage runs missing here are the comparison's Exp runs where it has them: same data,
    # config and seed, and training is deterministic given the seed (times differ by load).
    have = {(r["dataset"], r["seed"]) for r in rows if r["strategy"] == "three-stage"}
    reuse = [
        r
        for r in comparison
        if r["solver"] == "exp"
        and _fam(r) in fams
        and r["strategy"] == "three-stage"
        and (r["dataset"], r["seed"]) not in have
    ]
    rows = rows + reuse
    if reuse:
        out += [
            f"Three-stage rows of seed {', '.join(sorted({r['seed'] for r in reuse}))}: the Exp "
            "rows of the solver comparison (same data, config and seed; training is "
            "deterministic given the seed).",
            "",
        ]
    out += ["| strategy | runs | median time (s) | median RMSE | paper time (s) | paper RMSE |"]
    out.append("|---|---|---|---|---|---|")
    med = {}
    for strategy in ("three-stage", "direct"):
        rs = [r for r in rows if r["strategy"] == strategy]
        if not rs:
            continue
        t = statistics.median(float(r["time_s"]) for r in rs)
        v = statistics.median(float(r["rmse"]) for r in rs)
        med[strategy] = (t, v)
        pt, pv = PAPER_STRATEGIES[strategy]
        out.append(f"| {strategy} | {len(rs)} | {t:.0f} | {v:.3g} | {pt:.0f} | {pv} |")
    if len(med) == 2:
        out += [
            "",
            f"Speed-up of three-stage over direct (ratio of median times): "
            f"{med['direct'][0] / med['three-stage'][0]:.2f}x (paper: 1.99x at 0.11 vs 0.14).",
        ]
        per_seed = []
        for seed in sorted({r["seed"] for r in rows}, key=int):
            t = {}
            for strategy in ("three-stage", "direct"):
                rs = [r for r in rows if r["strategy"] == strategy and r["seed"] == seed]
                if rs:
                    t[strategy] = (
                        statistics.median(float(r["time_s"]) for r in rs),
                        statistics.median(float(r["rmse"]) for r in rs),
                        len(rs),
                    )
            if len(t) == 2:
                (a, va, na), (b, vb, nb) = t["three-stage"], t["direct"]
                per_seed.append(
                    f"seed {seed}: {b / a:.2f}x ({a:.0f} s at {va:.3g} vs {b:.0f} s at {vb:.3g}; "
                    f"{na} + {nb} runs)"
                )
        if per_seed:
            out += ["", "Per seed (medians over its shapes): " + "; ".join(per_seed) + "."]
    return out + ["", _provenance(rows), ""]
