"""``snmode verify``: the stability certificate of a model file."""

from __future__ import annotations

import argparse
import json
import sys


def _run_verify(args: argparse.Namespace) -> int:
    from snmode_drake.checks import check_positive
    from snmode_drake.cli.common import apply_threads, check_seed
    from snmode_drake.runtime import load_model
    from snmode_drake.runtime.modelfile import ModelFileError
    from snmode_drake.runtime.verify import MAX_POINTS, format_report, verify

    if not apply_threads(args, "verify"):
        return 2
    if not 1 <= args.points <= MAX_POINTS:
        print(
            f"snmode verify: --points must be in 1..{MAX_POINTS:,} (about 150 bytes of memory "
            f"each), got {args.points}",
            file=sys.stderr,
        )
        return 2
    try:
        check_seed(args.seed)
        check_positive("--box", args.box)
        check_positive("--spd-radius", args.spd_radius)
    except ValueError as e:
        print(f"snmode verify: {e}", file=sys.stderr)
        return 2
    try:
        model = load_model(args.model, allow_unstable=True)
    except (FileNotFoundError, ModelFileError) as e:
        print(f"snmode verify: {e}", file=sys.stderr)
        return 2
    client = None
    if args.cluster is not None:
        from snmode_drake.runtime import cluster

        try:
            client = cluster.connect(args.cluster)
        except (ValueError, ImportError, OSError) as e:
            print(f"snmode verify: {e}", file=sys.stderr)
            return 2
    try:
        report = verify(
            model,
            points=args.points,
            seed=args.seed,
            box=args.box,
            spd_radius=args.spd_radius,
            progress=not args.json,
            client=client,
        )
    finally:
        if client is not None:
            cluster.close(client)
    print(json.dumps(report, indent=1) if args.json else format_report(report))
    return 0 if report["passed"] else 1


def _add_verify(subparsers: argparse._SubParsersAction) -> None:
    from snmode_drake.cli.common import add_threads
    from snmode_drake.runtime.sampling import BOX_HALF_WIDTH, SPD_RADIUS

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
    add_threads(p)
    p.add_argument(
        "--cluster",
        metavar="ADDRESS",
        default=None,
        help="split the points across the workers of a Dask cluster: its scheduler's address "
        "(tcp://host:8786), or 'local' / 'local:N' to start N worker processes here (needs "
        "pip install 'snmode-drake[cluster]'); the report is the single-machine one",
    )
    p.set_defaults(handler=_run_verify)
