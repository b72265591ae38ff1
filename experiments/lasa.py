"""The paper's Riemannian LASA experiments: solver comparison, all 30 shapes, training strategies.

    python experiments/lasa.py comparison [--families rlasa2-s3:legible,rlasa2-spd,rlasa-s3,...]
                                          [--solvers ts,exp,dc] [--seeds 0] [--max-time S]
                                          [--config FILE] [--fine-tune STEPS]
    python experiments/lasa.py all30      [--families rlasa2-s3,rlasa2-spd] [--seeds 0]
    python experiments/lasa.py strategies [--seeds 0,1,2]      # three-stage vs direct, Exp, S^3
    python experiments/lasa.py grid       [--families ...]     # picture of all30's solutions
    python experiments/lasa.py floor      [--families ...] [--growth 1,2] [--stride 10]

A family may carry a dataset preset (``rlasa2-s3:legible`` -> ``rlasa2-s3:GShape:legible``).
Each job trains one model with `training.trainer.Trainer` (the defaults of `training/config.py`
unless ``--config``), writes it to ``results/models/`` (not committed; 140 kB each) and appends
one row to ``results/<experiment>.csv``: dataset, solver, strategy, seed, RMSE (the paper's
loss with the model's own discretisation, also relative to the dataset's mean distance to the
goal), ``rmse_flow`` (the continuous flow's: RK4 at every sample, by the numpy runtime),
training time per stage (and the stages ``--max-time`` stopped early, ``time_cut``),
commit, machine, date and the command. A job whose row is already in the CSV is skipped, so a
run split across days resumes where it stopped; ``--force`` retrains. The CSV is rewritten
atomically after every job; Ctrl-C or SIGTERM stops the running job (its row is not written)
with exit status 130. ``experiments/report.py`` turns the CSVs into ``results/README.md``.

``--fine-tune STEPS`` fine-tunes each trained model as ``snmode train --init MODEL --set
reproduce.steps=STEPS --set reproduce.lr=<stage 3's>`` does: STEPS steps of stage 4 on the
reproduction loss (the RMSE itself) at stage 3's learning rate (warmed up over the first
tenth), the model kept the best of them and of the start. The trained model is written as
without it, the fine-tuned one beside it
(``-ft<STEPS>``, its provenance naming the first); the row is the fine-tuned model's, with
``rmse_before_fine_tune``, the total time and the fine-tuning's own (``fine_tune`` in
``stage_times_s``).

``floor`` trains nothing: for the comparison's five shapes of each family it computes
`snmode_drake.analysis.metrics.separation_floor` of the demonstrations for each ``--growth`` (the
least RMSE of any field whose solutions separate by at most that factor of their starts' distance)
and, for the paper's improved sets, the least growth at which the floor comes down to the
paper's best RMSE for the shape (`snmode_drake.analysis.metrics.least_growth`). It tells whether a
paper figure is within reach of the demos as we build them: a floor far above it means the
paper's data cannot be ours. Written to ``results/lasa-floor.json`` (recomputed every time;
a minute or two, most of it building the datasets).
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
from collections.abc import Sequence
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # run as a script, the repository is not on the path
    sys.path.insert(0, str(ROOT))

from experiments.rows import dataset_name, key, read_rows  # noqa: E402

RESULTS = ROOT / "results"

# The paper's five "challenging" shapes per manifold (Table comparison-lasa).
SHAPES = {
    "s3": ["GShape", "NShape", "WShape", "BendedLine", "Multi_Models_4"],
    "spd": ["CShape", "Sshape", "Zshape", "Leaf_1", "Multi_Models_3"],
}
FIELDS = [
    "experiment",
    "dataset",
    "solver",
    "strategy",
    "seed",
    "rmse",
    "rmse_flow",
    "rmse_relative",
    "mean_goal_distance",
    "rmse_per_demo",
    "fine_tune_steps",
    "rmse_before_fine_tune",
    "time_s",
    "stage_times_s",
    "nonfinite_steps",
    "diverged",
    "time_cut",
    "model",
    "commit",
    "machine",
    "date",
    "command",
]


def _kind(family: str) -> str:
    return "s3" if family.split(":")[0].endswith("s3") else "spd"


def write_rows(path: Path, rows: list[dict], fields: Sequence[str] = FIELDS, **options) -> None:
    """Write ``rows`` to ``path`` (its folder created) atomically, one line per row;
    ``options`` go to `csv.DictWriter` (``extrasaction="ignore"`` drops keys not in ``fields``)."""
    from snmode_drake.fileio import write_csv_atomic

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_csv_atomic(path, rows, fields, **options)


def run_job(experiment, dataset, solver, strategy, seed, args) -> dict:
    import numpy as np

    from snmode_drake.datasets import load_dataset
    from snmode_drake.scripting import git_commit, machine
    from training.config import for_dataset, resolve_config
    from training.run import save_result
    from training.trainer import Trainer

    ds = load_dataset(dataset)
    cfg = resolve_config(args.config, ds.manifold)
    cfg = for_dataset(cfg.replace(solver=solver, direct=strategy == "direct"), ds)
    trainer = Trainer(ds, cfg, seed=seed, max_time=args.max_time, progress=args.progress)
    result = trainer.run()
    if result.interrupted:
        raise KeyboardInterrupt
    models = Path(args.models) if args.models else RESULTS / "models"
    models.mkdir(parents=True, exist_ok=True)
    name = f"{dataset.replace(':', '-')}-{solver}-{strategy}-s{seed}{config_tag(args.config)}.npz"
    command = " ".join(["python", Path(sys.argv[0]).as_posix(), *sys.argv[1:]])
    save_result(models / name, ds, cfg, result, command, seed=seed, max_time=args.max_time)
    first = result
    steps = getattr(args, "fine_tune", None)
    if steps:
        import dataclasses

        first_file = models / name
        reproduce = dataclasses.replace(cfg.reproduce, steps=steps, lr=cfg.shoot_f.lr)
        cfg = cfg.replace(reproduce=reproduce, direct=False)  # from the model, whatever trained it
        tuner = Trainer(
            ds, cfg, seed=seed, progress=args.progress, model=first.model, fine_tune=True
        )
        result = tuner.run()
        if result.interrupted:
            raise KeyboardInterrupt
        name = f"{first_file.stem}-ft{steps}.npz"
        save_result(
            models / name,
            ds,
            cfg,
            result,
            command,
            seed=seed,
            max_time=args.max_time,
            init=str(first_file),
            loss=tuner.fine_tune_loss,
        )
    stage_times = dict(first.stage_times)
    if steps:
        stage_times["fine_tune"] = result.elapsed
    flow = flow_rmse(models / name, ds)
    scale = float(np.mean(ds.goal_distances()))
    return {
        "experiment": experiment,
        "dataset": dataset,
        "solver": solver,
        "strategy": strategy,
        "seed": seed,
        "rmse": f"{result.rmse:.6g}",
        "rmse_flow": f"{flow:.6g}",
        "rmse_relative": f"{result.rmse / scale:.6g}",
        "mean_goal_distance": f"{scale:.6g}",
        "rmse_per_demo": json.dumps([round(v, 6) for v in result.rmse_per_demo]),
        "fine_tune_steps": steps or "",
        "rmse_before_fine_tune": f"{first.rmse:.6g}" if steps else "",
        "time_s": f"{first.elapsed + (result.elapsed if steps else 0.0):.2f}",
        "stage_times_s": json.dumps({k: round(v, 2) for k, v in stage_times.items()}),
        "nonfinite_steps": first.nonfinite_steps + (result.nonfinite_steps if steps else 0),
        "diverged": first.diverged or (result.diverged if steps else None) or "",
        "time_cut": json.dumps(first.time_cut) if first.time_cut else "",
        "model": repo_relative(models / name),
        "commit": git_commit() or "",
        "machine": machine(),
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "command": command,
    }


def flow_rmse(path: Path, ds) -> float:
    """The RMSE of the continuous flow (`snmode_drake.analysis.metrics.flow_reproduction`) of the
    model file ``path`` on ``ds``, by the numpy runtime, as a controller follows it."""
    from snmode_drake.analysis.metrics import flow_reproduction
    from snmode_drake.runtime import load_model

    model = load_model(path)
    solver = model.provenance.get("solver", "exp")
    return flow_reproduction(
        model.f, model.manifold, ds.demos, ds.times, solver=solver, x_ref=model.x_e
    ).rmse


def config_tag(config) -> str:
    """The model-file suffix of a job trained with ``config`` (a run spec ``spec:NAME`` or a
    YAML file: ``-NAME`` / ``-<stem>``; ``""`` for the default config or a config object): such
    a job does not overwrite the default config's model file."""
    from training.run_specs import tag

    return tag(config)


def repo_relative(p: Path) -> str:
    """``p`` relative to the repository (POSIX), else as given."""
    try:
        return Path(p).resolve().relative_to(ROOT).as_posix()
    except ValueError:
        return str(p)


def jobs(args) -> list[tuple]:
    fams = args.families.split(",")
    seeds = [int(s) for s in args.seeds.split(",")]
    out = []
    if args.experiment == "comparison":
        for fam in fams:
            for shape in SHAPES[_kind(fam)]:
                for solver in args.solvers.split(","):
                    for seed in seeds:
                        out.append((dataset_name(fam, shape), solver, "three-stage", seed))
    elif args.experiment == "all30":
        from snmode_drake.datasets.lasa import SHAPES as ALL
        from training.config import default_config

        for fam in fams:
            for shape in ALL:
                solver = default_config("S3" if _kind(fam) == "s3" else "SPD2").solver
                for seed in seeds:
                    out.append((dataset_name(fam, shape), solver, "three-stage", seed))
    elif args.experiment == "strategies":
        for shape in SHAPES["s3"]:
            for strategy in args.strategies.split(","):
                for seed in seeds:
                    out.append((dataset_name(fams[0], shape), "exp", strategy, seed))
    return out


def select(names: list[str], only: str | None) -> list[str]:
    """The ``names`` that ``--only`` keeps: those containing any of its comma-separated
    texts (all of them without ``--only``). ValueError naming the text when one of them is
    in no name, so a misspelt shape is an error, not a run that does nothing."""
    if only is None:
        return names
    texts = [t.strip() for t in only.split(",") if t.strip()]
    if not texts:
        raise ValueError(f"--only {only!r}: no text to match")
    for text in texts:
        if not any(text in n for n in names):
            raise ValueError(f"--only: no dataset of --families contains {text!r}")
    return [n for n in names if any(t in n for t in texts)]


DEFAULT_FAMILIES = {
    "comparison": "rlasa2-s3:legible,rlasa2-s3,rlasa2-spd,rlasa-s3,rlasa-spd",
    "all30": "rlasa2-s3:legible,rlasa2-spd",
    "strategies": "rlasa2-s3:legible",
    "grid": "rlasa2-s3:legible,rlasa2-spd",
    "floor": "rlasa2-s3:legible,rlasa2-spd,rlasa2-spd:ambient,rlasa-s3,rlasa-spd",
}


def parse_growths(text: str) -> list[float]:
    """``"1,2"`` -> ``[1.0, 2.0]``; ValueError naming ``--growth`` unless every entry is a
    finite number >= 0."""
    try:
        growths = [float(g) for g in text.split(",") if g.strip()]
    except ValueError:
        growths = []
    if not growths or any(not (0 <= g < float("inf")) for g in growths):
        raise ValueError(f"--growth: comma-separated numbers >= 0, got {text!r}")
    return growths


def floor_row(ds, growths, stride: int, paper: float | None, paper_key: str):
    """``(entry, line)``: the separation floor of dataset ``ds`` for each growth and, given the
    paper's figure ``paper``, the least growth that reaches it (JSON keys ``floor``,
    ``<paper_key>`` and ``least_growth_for_<paper_key>``); ``line`` says the same for the
    terminal. Shared by this script's and ``manytasks.py``'s ``floor``."""
    from snmode_drake.analysis.metrics import LEAST_GROWTH_HI, least_growth, separation_floor

    entry = {"floor": {}}
    for g in growths:
        f = separation_floor(ds.manifold, ds.demos, ds.times, stride=stride, growth=g)
        entry["floor"][f"{g:g}"] = round(f.rmse, 6)
    entry[paper_key] = paper
    line = "floor " + ", ".join(f"growth {g}: {v:.4g}" for g, v in entry["floor"].items())
    if paper is not None:
        lg = least_growth(ds.manifold, ds.demos, ds.times, paper, stride=stride)
        lg = None if lg is None else round(lg, 3)
        entry[f"least_growth_for_{paper_key}"] = lg
        line += (
            f"; above the paper's {paper} up to growth {LEAST_GROWTH_HI:g}"
            if lg is None
            else f"; down to the paper's {paper} at growth {lg}"
        )
    return entry, line


def floor(args) -> int:
    """The ``floor`` experiment (module docstring)."""
    from experiments.report_common import PAPER_BEST
    from snmode_drake.datasets import load
    from snmode_drake.scripting import git_commit, machine

    out = Path(args.out) if args.out else RESULTS / "lasa-floor.json"
    rows = []
    pairs = [(f, s) for f in args.families.split(",") for s in SHAPES[_kind(f)]]
    try:
        keep = set(select([dataset_name(f, s) for f, s in pairs], args.only))
    except ValueError as e:  # nothing is written
        print(f"lasa.py floor: {e}", file=sys.stderr)
        return 2
    for family, shape in pairs:
        dataset = dataset_name(family, shape)
        if dataset not in keep:
            continue
        try:
            ds = load(dataset)
        except ValueError as e:  # e.g. an unknown preset: nothing is written
            print(f"lasa.py floor: {e}", file=sys.stderr)
            return 2
        paper = PAPER_BEST.get(shape) if family.startswith("rlasa2") else None
        entry, line = floor_row(ds, args.growth, args.stride, paper, "paper_best")
        rows.append({"dataset": dataset, **entry})
        print(f"{dataset}: {line}", flush=True)
    data = {
        "command": " ".join(["python", "experiments/lasa.py", *(args.argv or sys.argv[1:])]),
        "stride": args.stride,
        "floors": rows,
        "commit": git_commit() or "",
        "machine": machine(),
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }
    from snmode_drake.fileio import write_atomic

    write_atomic(out, json.dumps(data, indent=1) + "\n")
    print(f"wrote {repo_relative(out)}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("experiment", choices=["comparison", "all30", "strategies", "grid", "floor"])
    ap.add_argument("--families", default=None, help="comma-separated dataset families")
    ap.add_argument("--solvers", default="ts,exp,dc")
    ap.add_argument("--seeds", default=None, help="comma-separated seeds")
    ap.add_argument(
        "--config",
        default=None,
        help="training config for every job: a run spec spec:NAME (training/run_specs.yaml) "
        "or a YAML file",
    )
    ap.add_argument("--max-time", type=float, default=None, help="budget per model (s)")
    ap.add_argument(
        "--only",
        default=None,
        help="only datasets containing one of these comma-separated texts (e.g. Leaf_1,Sshape)",
    )
    ap.add_argument(
        "--strategies", default="three-stage,direct", help="strategies of `strategies` jobs"
    )
    ap.add_argument(
        "--fine-tune",
        type=int,
        default=None,
        metavar="STEPS",
        help="then fine-tune each model for STEPS steps on the reproduction loss (as snmode "
        "train --init); the row is the fine-tuned model's",
    )
    ap.add_argument("--force", action="store_true", help="retrain jobs already in the CSV")
    ap.add_argument("--progress", action="store_true", help="tqdm bars per stage")
    ap.add_argument(
        "--growth", default="1,2", help="`floor`: comma-separated growth factors (default 1,2)"
    )
    ap.add_argument("--stride", type=int, default=10, help="`floor`: sample stride (default 10)")
    ap.add_argument(
        "--out",
        default=None,
        help="CSV (default results/<experiment>.csv; `floor`: JSON, results/lasa-floor.json)",
    )
    ap.add_argument("--models", default=None, help="model folder (default results/models)")
    args = ap.parse_args(argv)
    args.argv = argv
    from snmode_drake.scripting import git_commit

    git_commit()  # rows name the tree as the run starts, whatever is edited while it runs
    args.families = args.families or DEFAULT_FAMILIES[args.experiment]
    args.seeds = args.seeds or ("0,1,2" if args.experiment == "strategies" else "0")
    if args.experiment == "grid":
        from experiments.figures import all30_grid

        for fam in args.families.split(","):
            print(f"wrote {all30_grid(fam)}")
        return 0
    if args.experiment == "floor":
        try:
            args.growth = parse_growths(args.growth)
        except ValueError as e:
            ap.error(str(e))
        if args.stride < 1:
            ap.error(f"--stride: must be >= 1, got {args.stride}")
        families = args.families.split(",")
        known = ("rlasa-s3", "rlasa-spd", "rlasa2-s3", "rlasa2-spd")
        unknown = [f for f in families if f.split(":")[0] not in known]
        if unknown:
            ap.error(f"--families: unknown family {unknown[0]!r}")
        if args.out and not Path(args.out).parent.is_dir():
            ap.error(f"--out {args.out}: folder {Path(args.out).parent} not found")
        return floor(args)
    if args.fine_tune is not None and args.fine_tune < 1:
        ap.error(f"--fine-tune: a positive number of steps, got {args.fine_tune}")
    from snmode_drake.scripting import sigterm_as_interrupt

    out = Path(args.out) if args.out else RESULTS / f"{args.experiment}.csv"
    rows = read_rows(out)
    done = {key(r) for r in rows}
    every = jobs(args)
    try:
        keep = set(select(sorted({j[0] for j in every}), args.only))
    except ValueError as e:
        ap.error(str(e))
    todo = [j for j in every if j[0] in keep]
    for i, (dataset, solver, strategy, seed) in enumerate(todo):
        k = (dataset, solver, strategy, str(seed), str(args.fine_tune or ""))
        if k in done and not args.force:
            continue
        print(f"[{i + 1}/{len(todo)}] {dataset} {solver} {strategy} seed {seed}", flush=True)
        try:
            with sigterm_as_interrupt():  # `kill` or a scheduler's time limit, as Ctrl-C
                row = run_job(args.experiment, dataset, solver, strategy, seed, args)
        except KeyboardInterrupt:
            print("interrupted; rows so far are saved", file=sys.stderr)
            return 130
        rows = [r for r in rows if key(r) != k] + [row]
        write_rows(out, rows)
        print(
            f"    RMSE {float(row['rmse']):.4g} (relative {float(row['rmse_relative']):.3g}), "
            f"{float(row['time_s']):.1f} s"
            + (
                f" (before fine-tuning {float(row['rmse_before_fine_tune']):.4g})"
                if args.fine_tune
                else ""
            ),
            flush=True,
        )
    print(f"{out}: {len(rows)} rows")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    from snmode_drake.scripting import run_main

    raise SystemExit(run_main(main))
