"""``snmode eval``: a model file against its demonstrations."""

from __future__ import annotations

import argparse

from snmode_drake.cli.common import DATASET_HELP, FORCE_HELP, ROOT_HELP, add_threads


def _fail(message, status: int = 2) -> int:
    """Print ``snmode eval: <message>`` to stderr; returns ``status`` (2: bad input)."""
    import sys

    print(f"snmode eval: {message}", file=sys.stderr)
    return status


def _load_inputs(args: argparse.Namespace):
    """The model and its demonstrations for ``args``: returns ``(model, data)``, a runtime
    `Model` and `eval_dataset`'s result, after printing to stderr where the demonstrations
    came from when that is not what was asked. Checks ``--plot`` and ``--curve`` before the
    work, so that a bad file name loses nothing. Raises ModelFileError, ValueError
    (a bad output file, ``--curve`` for a file without learning curves, ``--stride`` < 1),
    FileNotFoundError or NotImplementedError."""
    import sys

    from snmode_drake.analysis.evaluate import eval_dataset
    from snmode_drake.fileio import check_output
    from snmode_drake.runtime import load_model

    for flag, path in (("--plot", args.plot), ("--curve", args.curve)):
        if path:
            check_output(path, flag, force=args.force)
    model = load_model(args.model, allow_unstable=True)
    data = eval_dataset(model, dataset=args.dataset, root=args.root, manifold=args.manifold)
    if data.load_error is not None:
        print(f"snmode eval: {data.load_error}", file=sys.stderr)
    if data.from_model_file:
        print(
            f"snmode eval: using the {data.dataset.n_demos} demos the model file holds (the "
            "training grid's samples); --dataset NAME for others",
            file=sys.stderr,
        )
    if args.curve and not model.provenance.get("curves"):
        raise ValueError(
            f"--curve: {args.model} records no learning curves (a model file from an older "
            "snmode train, or not trained by it)"
        )
    if args.stride is not None and args.stride < 1:
        raise ValueError(f"--stride: must be a positive integer, got {args.stride}")
    return model, data


def _draw(args: argparse.Namespace, model, ds, rep, report: dict) -> int | None:
    """Draw ``--plot`` (the demos of the dataset ``ds`` against the reproduction ``rep``) and
    ``--curve`` (the model file's learning curves), those asked for, and add their paths to
    ``report`` under ``"plot"`` and ``"curve"``. Returns None, or 2 after printing why a
    picture could not be drawn."""
    from snmode_drake.analysis.evaluate import plot_curves, plot_reproduction

    if args.plot:
        try:
            plot_reproduction(rep, model.manifold, model.x_e, args.plot, title=f"{ds.name}")
        except (ValueError, NotImplementedError, OSError) as e:
            return _fail(f"--plot: {e}")
        report["plot"] = args.plot
    if args.curve:
        try:
            init = model.provenance.get("init", {})
            plot_curves(
                model.provenance.get("curves"),
                args.curve,
                title=f"{args.model} ({ds.name})",
                start_rmse=init.get("start_rmse"),
                fine_tune_loss=init.get("loss"),
            )
        except (ValueError, OSError) as e:
            return _fail(f"--curve: {e}")
        report["curve"] = args.curve
    return None


def _print_table(args: argparse.Namespace, ds, result, report: dict) -> None:
    """Print the human-readable report of `evaluate`'s ``result`` on the dataset ``ds``: the
    settings, the RMSE over all demos and per demo, the continuous flow's RMSE and path
    distance, and the pictures written."""
    from snmode_drake.analysis.metrics import FLOW_METHOD

    rep = result.reproduction
    print(
        f"{ds.name}: solver {report['solver']}/{report['method']}, stride "
        f"{report['stride']} ({report['samples']} samples per demo)"
    )
    print(
        f"RMSE {rep.rmse:.4g}  (relative to the mean distance to the goal "
        f"{report['mean_goal_distance']:.4g}: {report['rmse_relative']:.4g})"
    )
    for i, v in enumerate(rep.rmse_per_demo):
        print(f"  demo {i}: RMSE {v:.4g}, final distance {rep.errors[i, -1]:.4g}")
    print(
        f"continuous flow (solver {report['solver']}/{FLOW_METHOD}, every sample): RMSE "
        f"{result.flow.rmse:.4g}, what a controller following the field sees; path distance "
        f"{report['path_distance_flow']:.4g} (time-free: mean distance to the nearest point "
        "of the other path, both ways, mean over demos)"
    )
    if args.plot:
        print(f"wrote {args.plot}")
    if args.curve:
        print(f"wrote {args.curve}")


def _run_eval(args: argparse.Namespace) -> int:
    """``snmode eval``: errors print ``snmode eval: <message>``; 2 for bad input, 1 when a
    solution leaves the manifold."""
    import json

    import numpy as np

    from snmode_drake.cli.common import apply_threads

    if not apply_threads(args, "eval"):
        return 2

    from snmode_drake.analysis.evaluate import evaluate
    from snmode_drake.runtime.modelfile import ModelFileError

    try:
        model, data = _load_inputs(args)
    except (ModelFileError, ValueError, FileNotFoundError, NotImplementedError) as e:
        return _fail(e)
    try:
        result = evaluate(model, data, solver=args.solver, method=args.method, stride=args.stride)
    except np.linalg.LinAlgError as e:  # a ValueError, but the model's fault, not the input's
        return _fail(e, 1)
    except (ValueError, NotImplementedError) as e:  # e.g. the dataset is on another manifold
        return _fail(e)
    report = dict(result.report)
    failed = _draw(args, model, data.dataset, result.reproduction, report)
    if failed is not None:
        return failed
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    _print_table(args, data.dataset, result, report)
    return 0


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
    add_threads(p)
    p.set_defaults(handler=_run_eval)
