"""``snmode tune``: an Optuna search around a config."""

from __future__ import annotations

import argparse

from snmode_drake.cli.common import DATASET_HELP, FORCE_HELP, ROOT_HELP, add_set, request_of


def _run_tune(args: argparse.Namespace) -> int:
    try:
        from training.tune import TuneRequest, run_tune
    except ImportError as e:  # torch, pyyaml or optuna missing
        print(f"snmode tune: needs the training extra ({e}); pip install 'snmode-drake[torch]'")
        return 2
    return run_tune(request_of(TuneRequest, args))


def _add_tune(subparsers: argparse._SubParsersAction) -> None:
    from snmode_drake.solvers import METHODS, SOLVERS

    p = subparsers.add_parser(
        "tune",
        help="Optuna search over learning rates, steps and shot lengths; best config as YAML",
        description=(
            "Search the learning rates, steps and shot lengths of the training stages and the "
            "loss weights of the shooting and Lyapunov stages (see training/search_space.py) "
            "with Optuna's TPE sampler, minimising the final reproduction RMSE, and write the "
            "best config as YAML for `snmode train --config`. The study "
            "lives in SQLite beside --out by default; any Optuna RDB URL works, and running the "
            "same command with the same --storage and --study on several machines shares one "
            "study (give each its own --sampler-seed). One line per trial goes to stderr. "
            "Ctrl-C or SIGTERM writes the best config so far (exit status 130). Exit status 2 on "
            "bad input (checked before any trial), 1 if no trial completed."
        ),
    )
    p.add_argument("--dataset", required=True, help=DATASET_HELP)
    p.add_argument(
        "--trials",
        type=int,
        required=True,
        metavar="N",
        help="trials to run in this process (0: write the best config and record of an existing "
        "study, running none)",
    )
    p.add_argument(
        "--storage",
        default=None,
        help="Optuna RDB URL, e.g. postgresql://user@host/db (default: sqlite:///OUT.db)",
    )
    p.add_argument("--study", default=None, help="study name (default: DATASET-SOLVER)")
    p.add_argument(
        "--solver", choices=SOLVERS, default=None, help="manifold ODE solver (default: config's)"
    )
    p.add_argument(
        "--method",
        choices=tuple(METHODS),
        default=None,
        help="stepper (default: the config's, midpoint)",
    )
    p.add_argument("--config", default=None, help="base YAML config the search is centred on")
    add_set(p)
    p.add_argument(
        "--max-time-per-trial",
        dest="max_time",
        type=float,
        default=None,
        metavar="S",
        help="wall-clock budget of each training run in seconds (default: no limit); a trial "
        "it stops short of its steps is pruned, its RMSE not being the config's",
    )
    p.add_argument("--seed", type=int, default=0, help="training seed of every trial (default: 0)")
    p.add_argument(
        "--sampler-seed",
        type=int,
        default=None,
        help="TPE sampler seed (default: --seed); differ per machine sharing a study",
    )
    p.add_argument(
        "--out",
        default=None,
        help="best config to write (default: STUDY.yaml); a file there is replaced only when "
        "its record (--record) is this study's, i.e. the study run again, or with --force",
    )
    p.add_argument("--force", action="store_true", help=FORCE_HELP)
    p.add_argument(
        "--record",
        default=None,
        metavar="FILE",
        help="the study's JSON record, named in the config's header (default: OUT with the "
        "suffix .tune.json)",
    )
    p.add_argument(
        "--timeout",
        type=float,
        default=None,
        metavar="S",
        help="start no new trial after S seconds (default: no limit)",
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=1,
        metavar="N",
        help="run the trials in N processes sharing the study (this one and N - 1 workers, "
        "each with its own sampler seed and 1/N of the torch threads; default: 1)",
    )
    p.add_argument("--root", default=None, help=ROOT_HELP)
    p.add_argument("--manifold", default=None, help="manifold of a .csv dataset (e.g. R3xS3)")
    p.set_defaults(handler=_run_tune)
