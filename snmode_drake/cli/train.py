"""``snmode train`` and ``snmode config``: training and its configs."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from snmode_drake.cli.common import DATASET_HELP, ROOT_HELP, add_set, request_of


def _run_train(args: argparse.Namespace) -> int:
    try:
        from training.run import TrainRequest
    except ImportError as e:  # torch or pyyaml missing
        print(f"snmode train: needs the training extra ({e}); pip install 'snmode-drake[torch]'")
        return 2
    command = "snmode " + " ".join(sys.argv[1:]) if sys.argv[1:2] == ["train"] else None
    return train_and_report(request_of(TrainRequest, args), as_json=args.json, command=command)


def train_and_report(req, *, as_json: bool = False, command: str | None = None) -> int:
    """Train ``req`` (a `training.run.TrainRequest`) and print its summary: the file, the RMSE
    (per demo and per stage) and the times, or JSON. Exit status 0, 2 on bad input (nothing
    trained), 1 when training diverged, 130 when interrupted (the best model so far written)."""
    from training.config import ConfigError
    from training.run import describe, prepare, stage_rmse_text, train, trainer_for

    try:
        job = prepare(req)
        trainer = trainer_for(job)
    except (ConfigError, ValueError, FileNotFoundError) as e:
        print(f"snmode train: {e}", file=sys.stderr)
        return 2
    print(describe(job), file=sys.stderr)
    done = train(job, trainer, command)
    result, out = done.result, done.out
    summary = {
        "model": str(out),
        "dataset": job.ds.name,
        "solver": job.cfg.solver,
        "rmse": result.rmse,
        "rmse_per_demo": result.rmse_per_demo,
        "elapsed_s": round(done.elapsed, 2),
        "stage_times_s": {k: round(v, 2) for k, v in result.stage_times.items()},
        "stage_rmse": result.stage_rmse,
        "interrupted": result.interrupted,
        "diverged": result.diverged,
        "time_cut": result.time_cut,
        **({"start_rmse": result.start_rmse} if job.start is not None else {}),
    }
    if as_json:
        print(json.dumps(summary, indent=2))
    else:
        stages = ", ".join(f"{k} {v:.1f} s" for k, v in result.stage_times.items())
        print(f"wrote {out}")
        per = ", ".join(f"{v:.4g}" for v in result.rmse_per_demo)
        print(f"RMSE {result.rmse:.4g} (per demo: {per})")
        print(f"time {summary['elapsed_s']:.1f} s ({stages})")
        if result.start_rmse is not None:
            print(f"RMSE of {req.init} before fine-tuning: {result.start_rmse:.4g}")
        if result.stage_rmse:
            print(f"RMSE at the end of each stage: {stage_rmse_text(result.stage_rmse)}")
    if result.time_cut:
        print(
            f"snmode train: --max-time {job.max_time:g} s stopped {result.time_cut_text()}",
            file=sys.stderr,
        )
    if result.interrupted:
        print(
            f"snmode train: interrupted; the best model so far was saved to {out}"
            + (f" ({req.out} left as it was)" if done.kept else ""),
            file=sys.stderr,
        )
        return 130
    if result.diverged:
        print(f"snmode train: {result.diverged}; the best model so far was saved", file=sys.stderr)
        return 1
    return 0


def _add_train(subparsers: argparse._SubParsersAction) -> None:
    from snmode_drake.solvers import METHODS, SOLVERS

    p = subparsers.add_parser(
        "train",
        help="learn an sNMODE from demonstrations (three-stage or direct training)",
        description=(
            "Train an sNMODE on a dataset with the three-stage strategy (1a tangents, "
            "1b multiple shooting of g, 2 Lyapunov function, 3 multiple shooting of f) or "
            "directly (--direct), and write a model file with its provenance. Progress bars go "
            "to stderr. --init MODEL fine-tunes a model file instead. Ctrl-C or SIGTERM saves "
            "the best model so far (exit status 130). Exit "
            "status 2 on bad input (checked before training), 1 if training diverged."
        ),
    )
    p.add_argument("--dataset", required=True, help=DATASET_HELP)
    p.add_argument(
        "--solver",
        choices=SOLVERS,
        default=None,
        help="manifold ODE solver (default: the config's; exp on S3 and R3xS3, dc on SPD2)",
    )
    p.add_argument(
        "--method",
        choices=tuple(METHODS),
        default=None,
        help="stepper (default: the config's, midpoint)",
    )
    p.add_argument(
        "--config",
        default=None,
        help="YAML training config (see training/config.py) or a run spec spec:NAME",
    )
    add_set(p)
    p.add_argument("--seed", type=int, default=0, help="random seed (default: %(default)s)")
    p.add_argument(
        "--max-time",
        type=float,
        default=None,
        help="wall-clock budget in seconds, shared by the stages (default: no limit); a "
        "stage it stops early is named, with the steps it ran",
    )
    p.add_argument("--direct", action="store_true", help="stage 3 alone from random init")
    p.add_argument(
        "--init",
        default=None,
        metavar="MODEL",
        help="fine-tune MODEL (a model file for the dataset's goal): stage 4, the config's "
        "reproduce steps (e.g. --set reproduce.steps=1000), from its weights (with "
        "--fine-tune-loss shooting: stage 3, the shoot_f steps), "
        "with its architecture and, without --config, its training config; the result is never "
        "worse than MODEL",
    )
    p.add_argument(
        "--fine-tune-loss",
        choices=("rmse", "shooting"),
        default=None,
        help="with --init: what fine-tuning minimises; rmse (default): stage 4's reproduction "
        "loss, the square of the RMSE that snmode eval reports (one solution per demo from its "
        "first sample over the whole demo); shooting: stage 3's multiple shooting",
    )
    p.add_argument("--out", required=True, help="model file to write (.npz)")
    p.add_argument(
        "--force",
        action="store_true",
        help="replace an existing --out (an interrupted run still leaves it as it was and "
        "writes OUT.interrupted.npz)",
    )
    p.add_argument("--root", default=None, help=ROOT_HELP)
    p.add_argument("--manifold", default=None, help="manifold of a .csv dataset (e.g. R3xS3)")
    p.add_argument(
        "--threads",
        type=int,
        default=1,
        help="torch threads (default: %(default)s; the tensors are small, more threads rarely "
        "help and slow a loaded machine down)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(handler=_run_train)


def _run_config(args: argparse.Namespace) -> int:
    """``snmode config``: the training config that ``snmode train`` would use, as YAML, on
    stdout or written atomically to ``--out`` (which must not exist unless ``--force``)."""
    try:
        from training.config import ConfigError, dump_config
        from training.run import config_command, resolve_for
    except ImportError as e:  # pyyaml missing
        print(f"snmode config: needs the training extra ({e}); pip install 'snmode-drake[torch]'")
        return 2
    from snmode_drake.fileio import check_output

    which = dict(
        dataset=args.dataset,
        manifold=args.manifold,
        root=args.root,
        config=args.config,
        sets=tuple(args.set or ()),
    )
    try:
        out = None
        if args.out is not None:
            out = check_output(args.out, "--out", suffixes=(".yaml", ".yml"), force=True)
            if out.exists() and not args.force:
                raise ValueError(f"--out {out}: exists (--force to overwrite)")
            if args.config is not None and out.resolve() == Path(args.config).resolve():
                raise ValueError(f"--out {out}: is the --config file it is read from")
        cfg = resolve_for(**which)
    except (ConfigError, ValueError, FileNotFoundError) as e:
        print(f"snmode config: {e}", file=sys.stderr)
        return 2
    header = "\n".join([*(args.header or []), f"made with: {config_command(**which)}"])
    text = dump_config(cfg, out, header=header)
    if out is None:
        sys.stdout.write(text)
    else:
        print(f"wrote {out}")
    return 0


def _add_config(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "config",
        help="print or write the training config that `snmode train` would use, as YAML",
        description=(
            "The training config as YAML: the documented defaults for the dataset's manifold "
            "(--dataset or --manifold; neither: the general defaults), then --config, then each "
            "--set, in that order, as `snmode train` applies them. Without --out it goes to "
            "stdout; with --out it is written atomically, after the --header lines and a "
            "'made with:' line that gives this command. Unknown keys and invalid values are "
            "refused, naming the key (exit status 2), and nothing is written."
        ),
    )
    p.add_argument(
        "--dataset", default=None, help=DATASET_HELP + " whose manifold's defaults to start from"
    )
    p.add_argument(
        "--manifold",
        default=None,
        help="manifold whose defaults to start from (S3, SPD2, R3xS3, R3)",
    )
    p.add_argument("--root", default=None, help=ROOT_HELP)
    p.add_argument("--config", default=None, help="YAML training config to start from")
    add_set(p)
    p.add_argument(
        "--out", default=None, help="YAML file to write, .yaml or .yml (default: stdout)"
    )
    p.add_argument("--force", action="store_true", help="overwrite an existing --out")
    p.add_argument(
        "--header",
        action="append",
        default=None,
        metavar="TEXT",
        help="a comment line to put first in the file (repeatable): where the config comes from",
    )
    p.set_defaults(handler=_run_config)
