"""Command-line interface: ``snmode <command> [options]``.

Commands are registered from ``COMMANDS``: each entry is a function that adds one subparser and
sets its handler with ``set_defaults(handler=...)``. A handler takes the parsed
``argparse.Namespace`` and returns an exit code. Handlers import their modules lazily, so that
``snmode --help`` stays fast and pulls in neither torch nor drake.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence

from snmode_drake import __version__
from snmode_drake.fileio import bad_input
from snmode_drake.scripting import run_main


def _run_demo(args: argparse.Namespace) -> int:
    drake_only = {
        "--model": args.model is not None,
        "--train": args.train,
        "--perturbed": args.perturbed is not None,
        "--duration": args.duration is not None,
        "--sweep-starts": args.sweep_starts is not None,
        "--no-record": args.no_record,
        "--screenshot": args.screenshot,
    }
    if args.synthetic:
        bad = [flag for flag, given in drake_only.items() if given]
        if bad:
            return bad_input(f"snmode demo: {', '.join(bad)}: not options of --synthetic")
        from snmode_drake.demo import run_demo

        return run_demo(args)
    bad = getattr(args, "synthetic_options", [])
    if bad:
        return bad_input(
            f"snmode demo: {', '.join(bad)}: options of the synthetic demo; add --synthetic"
        )
    try:
        from diagrams.demo import (
            DEFAULT_OUT,
            DURATION,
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
    if args.train:
        # trained here: diagrams/ never imports torch (nor training)
        try:
            from training.commands import run_train
            from training.config import SHELVING_CONFIG
        except ImportError as e:  # torch missing
            msg = "pip install 'snmode-drake[torch]'"
            print(f"snmode demo --train: needs the torch extra ({e}); {msg}")
            return 2
        from pathlib import Path

        out = Path(args.out)
        if out.suffix.lower() == ".npz" or (out.exists() and not out.is_dir()):
            return bad_input(f"snmode demo: --out {out}: give a folder")
        out.mkdir(parents=True, exist_ok=True)
        train_args = argparse.Namespace(
            dataset="shelving",
            solver=None,
            method=None,
            config=str(SHELVING_CONFIG),  # the embedded model's config
            seed=args.seed,
            max_time=None,
            direct=False,
            out=str(out / "shelving.npz"),
            force=args.force,
            root=None,
            manifold=None,
            threads=1,
            quiet=False,
            json=False,
        )
        rc = run_train(train_args)
        if rc != 0:
            return rc
        args.model = train_args.out
    return run_demo(args)


def _add_demo(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "demo",
        help="run the embedded shelving model on the simulated Panda: rollouts, table, recording",
        description=(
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
        ),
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
    g = p.add_argument_group("the Drake demo")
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
    g.add_argument("--no-record", action="store_true", help="write no Meshcat recording")
    g.add_argument(
        "--screenshot",
        action="store_true",
        help="also render the recording to DIR/recording.png (headless Chromium)",
    )

    class SyntheticOption(argparse.Action):
        """Stores the value and notes the option: it belongs to ``--synthetic``."""

        def __call__(self, parser, namespace, values, option_string=None):
            setattr(namespace, self.dest, values)
            given = getattr(namespace, "synthetic_options", [])
            namespace.synthetic_options = [*given, option_string]

    g = p.add_argument_group("the synthetic demo")
    g.add_argument(
        "--synthetic",
        action="store_true",
        help="fit a small sNMODE to synthetic demos and check its stability certificate instead",
    )
    g.add_argument(
        "--manifold",
        default="S3",
        action=SyntheticOption,
        help="manifold to fit on (default: %(default)s)",
    )
    g.add_argument(
        "--steps",
        type=int,
        default=300,
        action=SyntheticOption,
        help="training steps (default: %(default)s)",
    )
    g.add_argument(
        "--points",
        type=int,
        default=10000,
        action=SyntheticOption,
        help="sampled points for the certificate check (default: %(default)s)",
    )
    p.set_defaults(handler=_run_demo, synthetic_options=[])


def _run_verify(args: argparse.Namespace) -> int:
    from snmode_drake.verify import run_verify

    return run_verify(args)


def _add_verify(subparsers: argparse._SubParsersAction) -> None:
    from snmode_drake.sampling import BOX_HALF_WIDTH, SPD_RADIUS

    p = subparsers.add_parser(
        "verify",
        help="check a model file's stability certificate on sampled points",
        description=(
            "Sample points over the model's manifold (uniform on sphere parts, a box around x_e "
            "on Euclidean parts, a geodesic ball on SPD parts), near x_e, near its cut locus and "
            "along recorded demonstrations, and check V(x_e) = 0, f(x_e) = 0, V >= eps d^2, "
            "L_f V <= -alpha V, a finite-difference decrease of V along f, and grad V != 0. "
            "Exit status 1 when a condition fails, 2 when the file cannot be read."
        ),
    )
    p.add_argument("model", help="model file (.npz) written by snmode")
    p.add_argument(
        "--points",
        type=int,
        default=100_000,
        help="points sampled over the region (default: %(default)s)",
    )
    p.add_argument("--seed", type=int, default=0, help="sampling seed (default: %(default)s)")
    p.add_argument(
        "--box",
        type=float,
        default=BOX_HALF_WIDTH,
        help="half-width of the box around x_e on Euclidean parts (default: %(default)s)",
    )
    p.add_argument(
        "--spd-radius",
        type=float,
        default=SPD_RADIUS,
        help="geodesic radius around x_e on SPD parts (default: %(default)s)",
    )
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(handler=_run_verify)


def _run_data(args: argparse.Namespace) -> int:
    from snmode_drake.datasets.commands import run_data

    return run_data(args)


def _run_data_generate(args: argparse.Namespace) -> int:
    from snmode_drake.datasets.shelving import run_generate

    return run_generate(args)


def _add_data(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "data",
        help="list the demonstration datasets, show one or plot it",
        description=(
            "Demonstration datasets by name: lasa:<Shape>, rlasa-s3:<Shape>, rlasa-spd:<Shape>, "
            "rlasa2-s3:<Shape>[:legible], rlasa2-spd:<Shape>[:literal], robottasks9:<task>, "
            "multi:<k>, shelving. RoboTasks9 names need the data folder (--root or "
            "the environment variable SNMODE_ROBOTTASKS9). Exit status 2 on an error."
        ),
    )
    p.set_defaults(handler=_run_data, data_action=None)
    sub = p.add_subparsers(title="subcommands", metavar="<subcommand>")
    root_help = "folder of the RoboTasks9 .npy files (default: $SNMODE_ROBOTTASKS9)"
    q = sub.add_parser("list", help="table of dataset names, manifolds and sizes")
    q.add_argument("--root", default=None, help=root_help)
    q.add_argument("--json", action="store_true", help="print the table as JSON")
    q.set_defaults(data_action="list")
    q = sub.add_parser("show", help="load one dataset and print its summary and metadata")
    q.add_argument("name", help="dataset name, e.g. rlasa-s3:Sshape (see `snmode data list`)")
    q.add_argument("--root", default=None, help=root_help)
    q.add_argument("--json", action="store_true", help="print the summary as JSON")
    q.set_defaults(data_action="show")
    q = sub.add_parser(
        "plot",
        help="draw one dataset, or a whole family as a grid, to a picture file",
        description=(
            "Draw dataset NAME (e.g. rlasa-s3:GShape) or, for a family name without :<arg> "
            "(lasa, rlasa-s3, rlasa-spd, robottasks9), all its members in a grid. S3 is drawn "
            "as r = log_{x_e}(q) in the goal's frame (rad, ball |r| = pi = cut locus); SPD2 as "
            "Mandel coordinates [S11, S22, sqrt2 S12]; R3xS3 as positions (m) with frames."
        ),
    )
    q.add_argument("name", help="dataset name (rlasa-s3:GShape) or family name (rlasa-s3)")
    q.add_argument("--out", required=True, help="picture file, e.g. out.png (folder must exist)")
    q.add_argument("--force", action="store_true", help=FORCE_HELP)
    q.add_argument("--root", default=None, help=root_help)
    q.add_argument(
        "--spd",
        choices=("mandel", "ellipses"),
        default="mandel",
        help="SPD2 view: 3-D Mandel coordinates or 2-D ellipses (default: %(default)s)",
    )
    q.set_defaults(data_action="plot")
    q = sub.add_parser(
        "generate",
        help="synthesise a generated dataset (shelving) from a seed into a file",
        description=(
            "Generate the synthesised shelving demonstrations (Panda end-effector poses on "
            "R3xS3, metres, 100 Hz, one shared goal in the shelf) from a seed and write them as "
            ".npz (Dataset.save_npz layout). Deterministic: --seed 0 gives the embedded default "
            "that `shelving` loads. Exit status 2 on an error."
        ),
    )
    q.add_argument("name", choices=("shelving",), help="dataset to generate")
    q.add_argument("--seed", type=int, default=0, help="random seed (default: %(default)s)")
    q.add_argument(
        "--n-demos", type=int, default=20, help="number of demonstrations (default: %(default)s)"
    )
    q.add_argument(
        "--rate-hz", type=float, default=100.0, help="sample rate in Hz (default: %(default)g)"
    )
    q.add_argument("--out", required=True, help="file to write (.npz); the folder must exist")
    q.add_argument("--force", action="store_true", help=FORCE_HELP)
    q.set_defaults(data_action="generate", handler=_run_data_generate)


DATASET_HELP = (
    "dataset name (e.g. rlasa2-s3:GShape; `snmode data list`) or a file of your own "
    "demonstrations: .npz (Dataset.save_npz layout) or .csv (with --manifold); append "
    "+trimmed to take each demo's leading rest away (shelving+trimmed)"
)
ROOT_HELP = "folder of the RoboTasks9 .npy files (default: $SNMODE_ROBOTTASKS9)"
#: the defaults of `snmode simulate` and `snmode record`: the demo's (`diagrams.demo.DURATION`,
#: `diagrams.demo.RECORD_DURATION`), long enough for the embedded model to converge; written
#: here so that parsing does not import Drake
SIMULATE_DURATION = 20.0
RECORD_DURATION = 8.0
FORCE_HELP = "replace output files that exist already (without it they are refused, exit 2)"


def _run_train(args: argparse.Namespace) -> int:
    try:
        from training.commands import run_train
    except ImportError as e:  # torch or pyyaml missing
        print(f"snmode train: needs the training extra ({e}); pip install 'snmode-drake[torch]'")
        return 2
    return run_train(args)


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
        help="manifold ODE solver (default: the config's; exp on S3 and R3xS3, ts on SPD2)",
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
    _add_set(p)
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


def _add_set(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--set",
        action="append",
        default=None,
        metavar="KEY=VALUE",
        help="change one config entry over --config, e.g. --set shoot_f.steps=44800 or --set "
        "solver=ts (repeatable; KEY is a field or stage.field of training/config.py)",
    )


def _run_config(args: argparse.Namespace) -> int:
    try:
        from training.commands import run_config
    except ImportError as e:  # pyyaml missing
        print(f"snmode config: needs the training extra ({e}); pip install 'snmode-drake[torch]'")
        return 2
    return run_config(args)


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
    _add_set(p)
    p.add_argument("--out", default=None, help="YAML file to write (default: stdout)")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out")
    p.add_argument(
        "--header",
        action="append",
        default=None,
        metavar="TEXT",
        help="a comment line to put first in the file (repeatable): where the config comes from",
    )
    p.set_defaults(handler=_run_config)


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


def _run_tune(args: argparse.Namespace) -> int:
    try:
        from training.tune import run_tune
    except ImportError as e:  # torch, pyyaml or optuna missing
        print(f"snmode tune: needs the training extra ({e}); pip install 'snmode-drake[torch]'")
        return 2
    return run_tune(args)


def _add_tune(subparsers: argparse._SubParsersAction) -> None:
    from snmode_drake.solvers import METHODS, SOLVERS

    p = subparsers.add_parser(
        "tune",
        help="Optuna search over learning rates, steps and shot lengths; best config as YAML",
        description=(
            "Search the learning rates, steps and shot lengths of the training stages and the "
            "loss weights of the shooting and Lyapunov stages (see "
            "training/tune.py) with Optuna's TPE sampler, minimising the final reproduction "
            "RMSE, and write the best config as YAML for `snmode train --config`. The study "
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
    _add_set(p)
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
    p.add_argument("--out", default=None, help="best config to write (default: STUDY.yaml)")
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
    p.add_argument("--root", default=None, help=ROOT_HELP)
    p.add_argument("--manifold", default=None, help="manifold of a .csv dataset (e.g. R3xS3)")
    p.set_defaults(handler=_run_tune)


def _run_simulate(args: argparse.Namespace) -> int:
    try:
        from diagrams.commands import run_simulate
    except ImportError as e:  # drake missing
        print(f"snmode simulate: needs the drake extra ({e}); pip install 'snmode-drake[drake]'")
        return 2
    return run_simulate(args)


def _add_simulate(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "simulate",
        help="run a model file on the simulated Panda (Drake) from a perturbed start",
        description=(
            "Simulate the Franka Panda in Drake (1 kHz plant, inverse-dynamics control) driven "
            "by the model through differential IK, from the model's first demonstration pose "
            "(else the ready pose) moved by the perturbations, and print the final position and "
            "orientation errors, the convergence time (errors stay <= 2 mm and 1 deg), the "
            "largest increase of V along the measured trajectory and the joint-limit margins. "
            "Exit status 0 when the rollout converged, 1 when it did not, 2 on bad input "
            "(missing model, wrong manifold, unreachable goal or start)."
        ),
    )
    p.add_argument("model", help="model file (.npz) on R3xS3 (or S3)")
    p.add_argument(
        "--perturb-joints",
        type=float,
        default=0.0,
        metavar="RAD",
        help="move each joint of the start by a uniform +-RAD (default: %(default)s)",
    )
    p.add_argument(
        "--perturb-pose",
        type=float,
        nargs=2,
        default=None,
        metavar=("M", "DEG"),
        help="move the start's TCP by a uniform +-M metres per axis and turn it by up to DEG "
        "degrees about a random axis (solved by IK)",
    )
    p.add_argument(
        "--duration",
        type=float,
        default=SIMULATE_DURATION,
        metavar="S",
        help="seconds (default: %(default)s, the demo's rollouts')",
    )
    p.add_argument("--seed", type=int, default=0, help="perturbation seed (default: %(default)s)")
    p.add_argument(
        "--scene",
        choices=("empty", "shelving"),
        default="empty",
        help="scene around the arm (default: %(default)s)",
    )
    p.add_argument(
        "--plot", default=None, metavar="FILE.png", help="draw errors, V and joint positions"
    )
    p.add_argument("--force", action="store_true", help=FORCE_HELP)
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(handler=_run_simulate)


def _run_record(args: argparse.Namespace) -> int:
    try:
        from diagrams.commands import run_record
    except ImportError as e:  # drake missing
        print(f"snmode record: needs the drake extra ({e}); pip install 'snmode-drake[drake]'")
        return 2
    return run_record(args)


def _add_record(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "record",
        help="record the shelving motion in Meshcat to one self-contained HTML file",
        description=(
            "Simulate the model in the shelving scene (table, shelf, book in the hand) from its "
            "first demonstration pose and write Drake's Meshcat recording as one self-contained "
            "HTML file (open it in a browser, no server). --screenshot also renders a PNG with "
            "headless Chromium (Debian package chromium; skipped with a message if missing). "
            "Exit status 2 on bad input."
        ),
    )
    p.add_argument("model", help="model file (.npz) on R3xS3 (or S3)")
    p.add_argument("--out", required=True, metavar="FILE.html", help="HTML file to write")
    p.add_argument("--screenshot", default=None, metavar="FILE.png", help="also render a picture")
    p.add_argument("--force", action="store_true", help=FORCE_HELP)
    p.add_argument(
        "--duration",
        type=float,
        default=RECORD_DURATION,
        metavar="S",
        help="seconds (default: %(default)s, the demo's recording)",
    )
    p.set_defaults(handler=_run_record)


def _run_sweep(args: argparse.Namespace) -> int:
    if args.level == "robot":
        try:
            from diagrams.sweep import run_sweep_robot
        except ImportError as e:  # drake missing
            print(f"snmode sweep: --level robot needs the drake extra ({e})")
            return 2
        return run_sweep_robot(args)
    from snmode_drake.sweep import run_sweep_field

    return run_sweep_field(args)


def _add_sweep(subparsers: argparse._SubParsersAction) -> None:
    from snmode_drake.sampling import BOX_HALF_WIDTH, SPD_RADIUS
    from snmode_drake.solvers import METHODS, SOLVERS
    from snmode_drake.sweep import MAX_STEPS, TOL

    p = subparsers.add_parser(
        "sweep",
        help="stability sweep over initial conditions: the field alone, or the robot in Drake",
        description=(
            "--level field (default; numpy only): integrate the learned field alone on its "
            "manifold from --starts starts (uniform on sphere parts, all of S3; a box around x_e "
            "on Euclidean parts; a geodesic ball on SPD parts), all at once with error-controlled "
            "steps, and report the convergence fraction (d(x(T), x_e) <= --tol), the time to "
            "converge, the empirical exponential rate of V against alpha, the bound "
            "V <= V0 exp(-alpha t) and the worst increase of V between steps; starts on the cut "
            "locus of x_e (f = 0 there) are counted apart. --level robot (Drake): closed-loop "
            "Panda rollouts from --joint-starts perturbed joint configurations and --pose-starts "
            "perturbed end-effector poses (solved by IK), in parallel over --workers processes, "
            "with a CSV and plots in --out-dir. Exit status 0 when every start (off the cut "
            "locus; reachable) converged, 1 otherwise, 2 on bad input."
        ),
    )
    p.add_argument("model", help="model file (.npz) written by snmode")
    p.add_argument(
        "--level",
        choices=("field", "robot"),
        default="field",
        help="what to sweep (default: %(default)s)",
    )
    p.add_argument("--seed", type=int, default=0, help="sampling seed (default: %(default)s)")
    p.add_argument(
        "--duration",
        type=float,
        default=None,
        help="time horizon (field default: the guarantee's time to bring the largest V0 down "
        "to eps tol^2 at rate alpha, x1.1, at most 1000; robot default: see diagrams/sweep.py)",
    )
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    f = p.add_argument_group("--level field")
    f.add_argument(
        "--starts", type=int, default=10_000, help="sampled starts (default: %(default)s)"
    )
    f.add_argument(
        "--dt", type=float, default=None, help="fixed time step (default: error-controlled)"
    )
    f.add_argument(
        "--tol",
        type=float,
        default=TOL,
        help="convergence radius, manifold distance (default: %(default)s)",
    )
    f.add_argument(
        "--box",
        type=float,
        default=BOX_HALF_WIDTH,
        help="half-width of the box around x_e on Euclidean parts (default: %(default)s)",
    )
    f.add_argument(
        "--spd-radius",
        type=float,
        default=SPD_RADIUS,
        help="geodesic radius around x_e on SPD parts (default: %(default)s)",
    )
    f.add_argument(
        "--solver", choices=SOLVERS, default="exp", help="manifold solver (default: %(default)s)"
    )
    f.add_argument(
        "--method", choices=tuple(METHODS), default="rk4", help="stepper (default: %(default)s)"
    )
    f.add_argument(
        "--max-steps",
        type=int,
        default=MAX_STEPS,
        help="step attempts per start before it is given up (default: %(default)s)",
    )
    f.add_argument("--plot", default=None, help="also draw the basin to this picture (PNG)")
    p.add_argument(
        "--force",
        action="store_true",
        help=FORCE_HELP + "; the field sweep's --plot, the robot sweep's files in --out-dir",
    )
    r = p.add_argument_group("--level robot")
    r.add_argument("--joint-starts", type=int, default=None, help="perturbed joint starts (50)")
    r.add_argument("--pose-starts", type=int, default=None, help="perturbed pose starts (50)")
    r.add_argument(
        "--joint-range", type=float, default=None, metavar="RAD", help="joint perturbation (0.3)"
    )
    r.add_argument(
        "--pose-range",
        type=float,
        nargs=2,
        default=None,
        metavar=("M", "DEG"),
        help="pose perturbation (0.10 m, 30 deg)",
    )
    r.add_argument("--workers", type=int, default=None, help="processes (default: CPU count)")
    r.add_argument(
        "--scene", choices=("empty", "shelving"), default=None, help="scene (default: empty)"
    )
    r.add_argument(
        "--ik-centering",
        type=float,
        default=None,
        metavar="GAIN",
        help="null-space pull of the IK integrator towards the ready pose, 1/s (default: 0)",
    )
    r.add_argument("--out-dir", default=None, help="folder for the CSV and plots")
    p.set_defaults(handler=_run_sweep)


# Later commands append their registration function here.
COMMANDS: list[Callable[[argparse._SubParsersAction], None]] = [
    _add_demo,
    _add_verify,
    _add_data,
    _add_train,
    _add_eval,
    _add_simulate,
    _add_record,
    _add_sweep,
    _add_tune,
    _add_config,
]


def build_parser() -> argparse.ArgumentParser:
    """Return the ``snmode`` argument parser with every command in ``COMMANDS`` registered."""
    parser = argparse.ArgumentParser(
        prog="snmode",
        description=(
            "Learn provably stable robot motions on Riemannian manifolds (sNMODE) from "
            "demonstrations and run them in Drake."
        ),
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    subparsers = parser.add_subparsers(title="commands", metavar="<command>")
    for register in COMMANDS:
        register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI on ``argv`` (default: ``sys.argv[1:]``) and return the exit code."""

    def dispatch() -> int:
        parser = build_parser()
        args = parser.parse_args(argv)
        handler = getattr(args, "handler", None)
        if handler is None:
            parser.print_help()
            return 0
        return int(handler(args) or 0)

    return run_main(dispatch)
