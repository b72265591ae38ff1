"""``snmode simulate`` and ``snmode record``: the Drake loop and its Meshcat recording."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from snmode_drake.cli.common import (
    FORCE_HELP,
    RECORD_DURATION,
    SIMULATE_DURATION,
    add_payload,
    check_seed,
)


def _check_out(path, suffix: str, option: str, force: bool) -> None:
    """`snmode_drake.fileio.check_output` of ``option``'s ``path`` with its ``suffix``."""
    from snmode_drake.fileio import check_output

    check_output(path, option, suffixes=(suffix,), force=force)


def _run_simulate(args: argparse.Namespace) -> int:
    """One closed-loop rollout (`diagrams.rollout.simulate_rollout`) from a perturbed start:
    the final errors, convergence time, V's largest rise and the joint-limit margins (or JSON),
    and with ``--plot`` its logs. 0 converged, 1 not (or stopped), 2 bad input."""
    try:
        check_seed(args.seed)
    except ValueError as e:
        print(f"snmode simulate: {e}", file=sys.stderr)
        return 2
    try:
        from diagrams.rollout import simulate_rollout
        from diagrams.rollout_report import plot_rollout, rollout_text
    except ImportError as e:  # drake missing
        print(f"snmode simulate: needs the drake extra ({e}); pip install 'snmode-drake[drake]'")
        return 2
    perturb_pose = tuple(args.perturb_pose) if args.perturb_pose is not None else (0.0, 0.0)
    payload = args.payload or 0.0
    try:
        if args.plot is not None:
            _check_out(args.plot, ".png", "--plot", args.force)
        result = simulate_rollout(
            args.model,
            duration=args.duration,
            seed=args.seed,
            perturb_joints=args.perturb_joints,
            perturb_pose=perturb_pose,
            scene=args.scene,
            payload=payload,
        )
    except (ValueError, RuntimeError) as e:
        print(f"snmode simulate: {e}", file=sys.stderr)
        return 2
    report = {"model": str(args.model), "scene": args.scene, "seed": args.seed}
    if payload:
        report["payload_kg"] = payload
    report.update(result.summary())
    if args.plot is not None:
        try:
            plot_rollout(result, args.plot, title=f"{Path(args.model).name} ({args.scene})")
        except (OSError, ValueError) as e:
            print(f"snmode simulate: --plot: {e}", file=sys.stderr)
            return 2
        report["plot"] = str(args.plot)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(rollout_text(result, report))
    return 0 if result.converged else 1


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
    """The shelving motion recorded into one HTML file (`diagrams.recording.record_html`), and
    with ``--screenshot`` a picture of it (skipped with a message without Chromium). 0, or 2 on
    bad input or a failed write."""
    try:
        from diagrams import recording
    except ImportError as e:  # drake missing
        print(f"snmode record: needs the drake extra ({e}); pip install 'snmode-drake[drake]'")
        return 2
    try:
        _check_out(args.out, ".html", "--out", args.force)
        if args.screenshot is not None:
            _check_out(args.screenshot, ".png", "--screenshot", args.force)
        info = recording.record_html(args.model, args.out, duration=args.duration)
    except (ValueError, RuntimeError, OSError) as e:
        print(f"snmode record: {e}", file=sys.stderr)
        return 2
    result = info["result"]
    print(
        f"wrote {args.out} ({info['bytes'] / 2**20:.1f} MiB, {result.simulated:g} s of motion, "
        f"{result.status}: final error {1e3 * result.final_position_error:.2f} mm, "
        f"{result.final_orientation_error:.2f} deg)"
    )
    if args.screenshot is not None:
        chromium = recording.find_chromium()
        if chromium is None:
            print(
                "snmode record: --screenshot skipped: no Chromium found (install the Debian "
                f"package chromium, or set {recording.CHROMIUM_ENV} to a Chromium binary)",
                file=sys.stderr,
            )
            return 0
        try:
            recording.screenshot(args.out, args.screenshot, chromium=chromium)
        except (RuntimeError, OSError) as e:
            print(f"snmode record: --screenshot: {e}", file=sys.stderr)
            return 2
        print(f"wrote {args.screenshot}")
    return 0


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
