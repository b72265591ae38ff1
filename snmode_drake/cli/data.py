"""``snmode data``: list, show, plot and generate datasets."""

from __future__ import annotations

import argparse
import json
import sys

from snmode_drake.cli.common import FORCE_HELP


def _run_data(args: argparse.Namespace) -> int:
    """``snmode data <list|show|plot>``; errors print ``snmode data: <message>`` and give 2."""
    action = getattr(args, "data_action", None)
    try:
        if action == "list":
            return _list(args)
        if action == "show":
            return _show(args)
        if action == "plot":
            return _plot(args)
    except (ValueError, FileNotFoundError, NotImplementedError) as e:
        print(f"snmode data: {e}", file=sys.stderr)
        return 2
    print(
        "snmode data: choose a subcommand: list, show NAME, plot NAME --out FILE or "
        "generate shelving --out FILE",
        file=sys.stderr,
    )
    return 2


def _list(args: argparse.Namespace) -> int:
    from snmode_drake.datasets import FAMILIES, catalog

    rows = catalog(args.root)
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    head = ("name", "manifold", "demos", "samples", "available")
    table = [
        (
            r["name"],
            r["manifold"],
            str(r["n_demos"]),
            str(r["n_samples"]),
            "yes" if r["available"] else "needs --root",
        )
        for r in rows
    ]
    widths = [max(len(h), *(len(t[i]) for t in table)) for i, h in enumerate(head)]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths)
    print(fmt.format(*head).rstrip())
    print(fmt.format(*("-" * w for w in widths)).rstrip())
    for t in table:
        print(fmt.format(*t).rstrip())
    from snmode_drake.datasets import SINGLES

    print(
        f"\n{len(rows)} datasets: {len(FAMILIES)} families ({', '.join(FAMILIES)}) and "
        f"{len(SINGLES)} single dataset{'s' * (len(SINGLES) != 1)} ({', '.join(SINGLES)})"
    )
    import inspect

    from snmode_drake.datasets.rlasa2 import PRESETS_S3, PRESETS_SPD, rlasa2_s3, rlasa2_spd

    for fam, presets, loader in (
        ("rlasa2-s3", PRESETS_S3, rlasa2_s3),
        ("rlasa2-spd", PRESETS_SPD, rlasa2_spd),
    ):
        default = inspect.signature(loader).parameters["preset"].default
        other = ", ".join(f"{fam}:<Shape>:{k}" for k in presets if k != default)
        print(
            f"{fam} presets (the scale of the tangent): {default} without a suffix; {other}; "
            f"any scale: {fam}:<Shape>:scale=X"
        )
    if any(not r["available"] for r in rows):
        print(
            "RoboTasks9 names need the data folder: --root FOLDER or SNMODE_ROBOTTASKS9=FOLDER "
            "(files from github.com/sayantanauddy/clfd-snode, datasets/robottasks/)"
        )
    return 0


def _show(args: argparse.Namespace) -> int:
    from snmode_drake.datasets import dataset_summary

    summary = dataset_summary(args.name, root=args.root)
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    meta = summary.pop("meta")
    comps = summary.pop("components", None)
    width = max(len(k) for k in summary)
    for k, v in summary.items():
        print(f"{k:<{width}}  {_fmt(v)}")
    for c in comps or []:
        print(
            f"{'  ' + c['component']:<{width}}  max goal distance {_fmt(c['max_goal_distance'])}"
            f", final {_fmt(c['max_final_goal_distance'])}"
        )
    print("meta:")
    for k, v in meta.items():
        text = json.dumps(v) if isinstance(v, dict | list) else str(v)
        print(f"  {k}: {text}")
    return 0


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list):
        return "(" + ", ".join(map(str, v)) + ")"
    return str(v)


def _plot(args: argparse.Namespace) -> int:
    from snmode_drake.datasets import root_option
    from snmode_drake.datasets.plot import plot_named
    from snmode_drake.fileio import check_output

    root_option(args.name, args.root)  # a --root that does not apply, before the --out checks
    # before loading anything: folder, writability, and no existing file without --force
    check_output(args.out, "--out", force=args.force)
    plot_named(args.name, args.out, root=args.root, spd=args.spd)
    print(f"wrote {args.out}")
    return 0


def _run_data_generate(args: argparse.Namespace) -> int:
    """``snmode data generate shelving``: writes ``--out`` and prints a line; errors print
    ``snmode data: <message>`` and give 2."""
    from snmode_drake.datasets.shelving import write_shelving
    from snmode_drake.fileio import check_output

    try:
        out = check_output(args.out, "--out", suffixes=(".npz",), force=args.force)
        ds = write_shelving(out, seed=args.seed, n_demos=args.n_demos, rate_hz=args.rate_hz)
    except (ValueError, FileNotFoundError, RuntimeError) as e:
        print(f"snmode data: {e}", file=sys.stderr)
        return 2
    print(
        f"wrote {out} ({ds.n_demos} demos x {ds.n_samples} samples at {args.rate_hz:g} Hz, "
        f"seed {args.seed}, {out.stat().st_size / 1024:.0f} KiB)"
    )
    return 0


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
