"""``snmode simulate`` and ``snmode record``: the Drake loop and its Meshcat recording."""

from __future__ import annotations

import argparse

from snmode_drake.cli.common import FORCE_HELP, RECORD_DURATION, SIMULATE_DURATION, add_payload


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
    add_payload(p)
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
