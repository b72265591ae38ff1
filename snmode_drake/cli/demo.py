"""``snmode demo``: the whole pipeline on an embedded default, in one command."""

from __future__ import annotations

import argparse
import sys

from snmode_drake.cli.common import noting
from snmode_drake.fileio import bad_input, check_output_dir


def _run_demo(args: argparse.Namespace) -> int:
    from snmode_drake.cli.common import check_seed

    try:
        check_seed(args.seed)
    except ValueError as e:
        return bad_input(f"snmode demo: {e}")
    drake_only = {
        "--model": args.model is not None,
        "--train": args.train,
        "--perturbed": args.perturbed is not None,
        "--duration": args.duration is not None,
        "--sweep-starts": args.sweep_starts is not None,
        "--payload": args.payload is not None,
        "--no-record": args.no_record,
        "--screenshot": args.screenshot,
    }
    if args.synthetic:
        bad = [flag for flag, given in drake_only.items() if given]
        if bad:
            return bad_input(f"snmode demo: {', '.join(bad)}: not options of --synthetic")
        from snmode_drake.synthetic_demo import run_demo

        return run_demo(
            manifold=args.manifold,
            steps=args.steps,
            points=args.points,
            seed=args.seed,
            out=args.out,
            force=args.force,
        )
    bad = getattr(args, "synthetic_options", [])
    if bad:
        return bad_input(
            f"snmode demo: {', '.join(bad)}: options of the synthetic demo; add --synthetic"
        )
    try:
        from diagrams.shelving_demo import (
            DEFAULT_OUT,
            DURATION,
            FILES,
            PERTURBED,
            SWEEP_STARTS,
            refuse_earlier,
            run_demo,
        )
    except ImportError as e:  # drake missing
        print(f"snmode demo: needs the drake extra ({e}); pip install 'snmode-drake[drake]'")
        print("  (`snmode demo --synthetic` runs without drake)")
        return 2
    args.out = args.out if args.out is not None else DEFAULT_OUT
    args.perturbed = PERTURBED if args.perturbed is None else args.perturbed
    args.duration = DURATION if args.duration is None else args.duration
    args.sweep_starts = SWEEP_STARTS if args.sweep_starts is None else args.sweep_starts
    refused = refuse_earlier(args.out, args.force, ("shelving.npz",) if args.train else ())
    if refused:
        print(f"snmode demo: {refused}", file=sys.stderr)
        return 2
    names = [FILES["csv"], FILES["plot"]]
    names += [FILES["recording"]] if not args.no_record else []
    names += [FILES["screenshot"]] if args.screenshot and not args.no_record else []
    names += [FILES["sweep"]] if args.sweep_starts > 0 else []
    names += ["shelving.npz"] if args.train else []
    try:
        check_output_dir(args.out, "--out", names=names, force=args.force)
    except ValueError as e:
        return bad_input(f"snmode demo: {e}")
    if args.train:
        # trained here: diagrams/ never imports torch (nor training)
        try:
            from snmode_drake.cli.train import train_and_report
            from training.config import SHELVING_CONFIG
            from training.run import TrainRequest
        except ImportError as e:  # torch missing
            msg = "pip install 'snmode-drake[torch]'"
            print(f"snmode demo --train: needs the torch extra ({e}); {msg}")
            return 2
        from pathlib import Path

        out = Path(args.out)
        if out.suffix.lower() == ".npz" or (out.exists() and not out.is_dir()):
            return bad_input(f"snmode demo: --out {out}: give a folder")
        out.mkdir(parents=True, exist_ok=True)
        req = TrainRequest(
            dataset="shelving",
            out=str(out / "shelving.npz"),
            config=str(SHELVING_CONFIG),  # the embedded model's config
            seed=args.seed,
            force=args.force,
        )
        rc = train_and_report(req)
        if rc != 0:
            return rc
        args.model = req.out
    return run_demo(
        out=args.out,
        model=args.model,
        perturbed=args.perturbed,
        seed=args.seed,
        duration=args.duration,
        sweep_starts=args.sweep_starts,
        record=not args.no_record,
        screenshot=args.screenshot,
        payload=args.payload or 0.0,
        force=args.force,
    )


_DEMO_DESCRIPTION = (
    "Run the package's embedded shelving model (trained by `snmode train --dataset "
    "shelving`) on the simulated Panda in Drake: the nominal rollout from the first "
    "demonstration's start and --perturbed ones (joints +-0.3 rad, or the pose +-10 cm "
    "and +-30 deg), printed as a table; writes rollouts.csv, rollouts.png (errors "
    "against time), recording.html (Meshcat recording of the nominal motion) and "
    "sweep.png (a field sweep of the learned field and its basin) into --out. Exit "
    "status 0 when every reachable rollout converged (<= 2 mm, <= 1 deg), 1 otherwise, "
    "2 on bad input. --train trains a fresh model on the shelving demos first (the "
    "embedded model's command). "
    "--synthetic runs the older demo instead: a small sNMODE fitted on --manifold and "
    "its stability certificate (no drake needed)."
)


def _add_demo(subparsers: argparse._SubParsersAction) -> None:
    """Register ``snmode demo``: the options both demos read (``--out``, ``--seed``,
    ``--force``), the Drake demo's group and the synthetic demo's; the handler is
    `_run_demo`, and ``synthetic_options`` (the synthetic-only flags given) starts empty."""
    p = subparsers.add_parser(
        "demo",
        help="run the embedded shelving model on the simulated Panda: rollouts, table, recording",
        description=_DEMO_DESCRIPTION,
    )
    p.add_argument(
        "--out",
        default=None,
        metavar="DIR",
        help="folder to write into (default: ./snmode-demo); with --synthetic: the model file "
        "(.npz) to write",
    )
    p.add_argument("--seed", type=int, default=0, help="random seed (default: %(default)s)")
    p.add_argument(
        "--force", action="store_true", help="replace the files of an earlier run in --out"
    )
    _add_drake_options(p.add_argument_group("the Drake demo"))
    _add_synthetic_options(p.add_argument_group("the synthetic demo"))
    p.set_defaults(handler=_run_demo, synthetic_options=[])


def _add_drake_options(g: argparse._ArgumentGroup) -> None:
    """The Drake demo's options into the group ``g``: ``--model`` or ``--train`` (exclusive),
    the rollouts, the sweep, the payload and the recording. None by default: `_run_demo`
    fills in the defaults of `diagrams.shelving_demo`."""
    src = g.add_mutually_exclusive_group()
    src.add_argument(
        "--model",
        default=None,
        metavar="FILE",
        help="model file to run instead of the embedded one",
    )
    src.add_argument(
        "--train",
        action="store_true",
        help="first train a fresh model on the shelving dataset (snmode train, minutes; saved "
        "as DIR/shelving.npz), then run it",
    )
    g.add_argument(
        "--perturbed", type=int, default=None, metavar="N", help="perturbed rollouts (default: 10)"
    )
    g.add_argument(
        "--duration",
        type=float,
        default=None,
        metavar="S",
        help="seconds simulated per rollout (default: 20)",
    )
    g.add_argument(
        "--sweep-starts",
        type=int,
        default=None,
        metavar="N",
        help="starts of the field sweep (default: 1000; 0: no sweep)",
    )
    g.add_argument(
        "--payload",
        type=float,
        default=None,
        metavar="KG",
        help="an unmodelled mass at the hand besides the book, kg (default: 0)",
    )
    g.add_argument("--no-record", action="store_true", help="write no Meshcat recording")
    g.add_argument(
        "--screenshot",
        action="store_true",
        help="also render the recording to DIR/recording.png (headless Chromium)",
    )


#: stores the value and notes the option: it belongs to ``--synthetic``
_SyntheticOption = noting("synthetic_options")


def _add_synthetic_options(g: argparse._ArgumentGroup) -> None:
    """The synthetic demo's options into the group ``g``: ``--synthetic`` and those only it
    reads (`_SyntheticOption`: each given one is listed in ``synthetic_options``, so that
    `_run_demo` refuses it without ``--synthetic``)."""
    g.add_argument(
        "--synthetic",
        action="store_true",
        help="fit a small sNMODE to synthetic demos and check its stability certificate instead",
    )
    g.add_argument(
        "--manifold",
        default="S3",
        action=_SyntheticOption,
        help="manifold to fit on (default: %(default)s)",
    )
    g.add_argument(
        "--steps",
        type=int,
        default=300,
        action=_SyntheticOption,
        help="training steps (default: %(default)s)",
    )
    g.add_argument(
        "--points",
        type=int,
        default=10000,
        action=_SyntheticOption,
        help="sampled points for the certificate check (default: %(default)s)",
    )
