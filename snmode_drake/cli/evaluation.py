"""``snmode eval``: a model file against its demonstrations."""

from __future__ import annotations

import argparse

from snmode_drake.cli.common import DATASET_HELP, FORCE_HELP, ROOT_HELP


def _run_eval(args: argparse.Namespace) -> int:
    from snmode_drake.evaluate import run_eval

    return run_eval(args)


def _add_eval(subparsers: argparse._SubParsersAction) -> None:
    from snmode_drake.solvers import METHODS, SOLVERS

    p = subparsers.add_parser(
        "eval",
        help="RMSE of a model's solutions against demonstrations (the paper's loss)",
        description=(
            "Solve the model from each demo's first point on the demo's time grid and print the "
            "RMSE of the manifold distance to the demo, over all demos and per demo (numpy "
            "runtime; no torch). Solver, method and stride default to the model's training "
            "settings. Exit status 2 on bad input, 1 when a solution leaves the manifold (an "
            "SPD matrix no longer positive definite: the model diverges from those starts)."
        ),
    )
    p.add_argument("model", help="model file (.npz)")
    p.add_argument(
        "--dataset", default=None, help=DATASET_HELP + " (default: the model's training dataset)"
    )
    p.add_argument("--solver", choices=SOLVERS, default=None, help="override the solver")
    p.add_argument("--method", choices=tuple(METHODS), default=None, help="override the stepper")
    p.add_argument("--stride", type=int, default=None, help="override the sample stride")
    p.add_argument("--plot", default=None, help="also draw demos against solutions (PNG)")
    p.add_argument("--force", action="store_true", help=FORCE_HELP)
    p.add_argument(
        "--curve",
        default=None,
        metavar="FILE.png",
        help="also draw the learning curves that snmode train recorded in the model file: "
        "each stage's loss and stage 3's reproduction RMSE",
    )
    p.add_argument("--root", default=None, help=ROOT_HELP)
    p.add_argument("--manifold", default=None, help="manifold of a .csv dataset (e.g. R3xS3)")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(handler=_run_eval)
