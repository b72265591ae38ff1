"""``snmode sweep``: convergence over many initial conditions (field or robot)."""

from __future__ import annotations

import argparse
import json
import math
import sys

from snmode_drake.cli.common import FORCE_HELP, add_payload, add_threads, apply_threads, noting


def _run_sweep(args: argparse.Namespace) -> int:
    if not apply_threads(args, "sweep"):
        return 2
    if args.level == "robot":
        field_only = list(dict.fromkeys(getattr(args, "field_options", [])))
        if field_only:
            print(
                f"snmode sweep: {', '.join(field_only)}: options of --level field (this is a "
                "robot sweep)",
                file=sys.stderr,
            )
            return 2
        try:
            from snmode_drake.cli.sweep_robot import run_sweep_robot
        except ImportError as e:  # drake missing
            print(f"snmode sweep: --level robot needs the drake extra ({e})")
            return 2
        return run_sweep_robot(args)
    robot_only = [
        opt for opt, dest in ROBOT_OPTIONS if getattr(args, dest, None) not in (None, 0.0)
    ]
    if robot_only:
        print(
            f"snmode sweep: {', '.join(robot_only)}: options of --level robot (this is a field "
            "sweep)",
            file=sys.stderr,
        )
        return 2
    return run_sweep_field(args)


#: the robot sweep's options (flag, argparse dest): refused at --level field
ROBOT_OPTIONS = (
    ("--joint-starts", "joint_starts"),
    ("--pose-starts", "pose_starts"),
    ("--joint-range", "joint_range"),
    ("--pose-range", "pose_range"),
    ("--workers", "workers"),
    ("--scene", "scene"),
    ("--payload", "payload"),
    ("--ik-centering", "ik_centering"),
    ("--out-dir", "out_dir"),
)


_SWEEP_DESCRIPTION = (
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
)


def _add_sweep(subparsers: argparse._SubParsersAction) -> None:
    """Register ``snmode sweep``: the options both levels read, the field sweep's group, the
    robot sweep's group; the handler is `_run_sweep`. The order of the calls is the order of
    the options in the usage line."""
    p = subparsers.add_parser(
        "sweep",
        help="stability sweep over initial conditions: the field alone, or the robot in Drake",
        description=_SWEEP_DESCRIPTION,
    )
    _add_shared_options(p)
    _add_field_options(p.add_argument_group("--level field"))
    p.add_argument(
        "--force",
        action="store_true",
        help=FORCE_HELP + "; the field sweep's --plot, the robot sweep's files in --out-dir",
    )
    _add_robot_options(p.add_argument_group("--level robot"))
    p.set_defaults(handler=_run_sweep, field_options=[])


#: stores the value and notes the option in ``field_options``: it belongs to ``--level field``,
#: and `_run_sweep` refuses it at ``--level robot`` (given, not defaulted)
_FieldOption = noting("field_options")


def _add_shared_options(p: argparse.ArgumentParser) -> None:
    """The model file and the options of both levels: ``--level``, ``--seed``,
    ``--duration``, ``--json``."""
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
        "to eps tol^2 at rate alpha, x1.1, at most 1000; robot default: see "
        "diagrams/robot_sweep.py)",
    )
    p.add_argument("--json", action="store_true", help="print the report as JSON")


def _add_field_options(f: argparse._ArgumentGroup) -> None:
    """The field sweep's options into the group ``f``: starts, step control, convergence
    radius, sampling region, solver, step budget, ``--plot``, ``--threads``; defaults from
    `field_sweep` and `runtime.sampling`. Each but ``--threads`` (which `_run_sweep` applies
    at both levels) is a `_FieldOption`."""
    from snmode_drake.analysis.field_sweep import MAX_STEPS, TOL
    from snmode_drake.runtime.sampling import BOX_HALF_WIDTH, SPD_RADIUS
    from snmode_drake.solvers import METHODS, SOLVERS

    def add(*flags, **kwargs) -> None:
        f.add_argument(*flags, action=_FieldOption, **kwargs)

    add("--starts", type=int, default=10_000, help="sampled starts (default: %(default)s)")
    add("--dt", type=float, default=None, help="fixed time step (default: error-controlled)")
    add(
        "--tol",
        type=float,
        default=TOL,
        help="convergence radius, manifold distance (default: %(default)s)",
    )
    add(
        "--box",
        type=float,
        default=BOX_HALF_WIDTH,
        help="half-width of the box around x_e on Euclidean parts (default: %(default)s)",
    )
    add(
        "--spd-radius",
        type=float,
        default=SPD_RADIUS,
        help="geodesic radius around x_e on SPD parts (default: %(default)s)",
    )
    add("--solver", choices=SOLVERS, default="exp", help="manifold solver (default: %(default)s)")
    add("--method", choices=tuple(METHODS), default="rk4", help="stepper (default: %(default)s)")
    add(
        "--max-steps",
        type=int,
        default=MAX_STEPS,
        help="step attempts per start before it is given up (default: %(default)s)",
    )
    add("--plot", default=None, help="also draw the basin to this picture (PNG)")
    add_threads(f)


def _add_robot_options(r: argparse._ArgumentGroup) -> None:
    """The robot sweep's options into the group ``r`` (the flags of `ROBOT_OPTIONS`): None
    by default (``--payload``: 0), which `run_sweep_robot` replaces by the defaults of
    `diagrams.robot_sweep`."""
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
    add_payload(r)
    r.add_argument(
        "--ik-centering",
        type=float,
        default=None,
        metavar="GAIN",
        help="null-space pull of the joint reference away from the joint limits, 1/s "
        "(default: diagrams.reference.ReferenceLimits' 4)",
    )
    r.add_argument("--out-dir", default=None, help="folder for the CSV and plots")


def run_sweep_field(args) -> int:
    """``snmode sweep MODEL --level field``: exit status 0 when every start off the cut locus
    converged, 1 otherwise, 2 on bad input (unreadable model file, bad numbers, a --plot
    folder that does not exist). Options absent from ``args`` or None take the defaults of
    `field_sweep` (``--starts`` 10,000, ``--seed`` 0), so one parser can serve every level."""
    from snmode_drake.analysis.field_sweep import MAX_STARTS, field_sweep
    from snmode_drake.analysis.sweep_report import format_report, plot_basin
    from snmode_drake.runtime import load_model
    from snmode_drake.runtime.modelfile import ModelFileError

    def fail(msg: str) -> int:
        print(f"snmode sweep: {msg}", file=sys.stderr)
        return 2

    starts = getattr(args, "starts", None)
    starts = 10_000 if starts is None else starts
    seed = getattr(args, "seed", None)
    seed = 0 if seed is None else seed
    for name, v in (("starts", starts), ("max_steps", getattr(args, "max_steps", None))):
        if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 1):
            return fail(f"--{name.replace('_', '-')} must be an integer >= 1, got {v!r}")
    if starts > MAX_STARTS:
        return fail(
            f"--starts must be at most {MAX_STARTS:,} (each start's solution is held), got {starts}"
        )
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        return fail(f"--seed must be an integer >= 0, got {seed!r}")
    for name in ("duration", "dt", "tol", "box", "spd_radius"):
        v = getattr(args, name, None)
        if v is not None and not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            return fail(f"--{name.replace('_', '-')} must be a finite number > 0, got {v!r}")
    plot = getattr(args, "plot", None)
    if plot:
        from snmode_drake.fileio import check_output

        try:
            check_output(plot, "--plot", force=bool(getattr(args, "force", False)))
        except ValueError as e:
            return fail(str(e))
    try:
        model = load_model(args.model, allow_unstable=True)
    except (FileNotFoundError, IsADirectoryError, ModelFileError) as e:
        return fail(str(e))
    options = {
        k: getattr(args, k)
        for k in ("duration", "dt", "tol", "box", "spd_radius", "solver", "method", "max_steps")
        if getattr(args, k, None) is not None
    }
    try:
        report = field_sweep(
            model,
            starts=starts,
            seed=seed,
            # the bar is on stderr: with --json (stdout) it shows where a person watches
            progress=not getattr(args, "json", False) or sys.stderr.isatty(),
            **options,
        )
    except ValueError as e:
        return fail(str(e))
    if plot:
        try:
            plot_basin(report, plot)
        except (ValueError, OSError) as e:
            return fail(f"--plot: {e}")
    if getattr(args, "json", False):
        d = report.to_dict()
        if plot:
            d["plot"] = str(plot)
        print(json.dumps(d, indent=1, allow_nan=False))
    else:
        print(format_report(report))
        if plot:
            print(f"wrote {plot}")
    return 0 if report.passed else 1
