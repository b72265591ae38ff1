"""``snmode data``: list, show, plot and generate datasets."""

from __future__ import annotations

import argparse

from snmode_drake.cli.common import FORCE_HELP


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
