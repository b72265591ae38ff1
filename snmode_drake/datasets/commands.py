"""``snmode data list``, ``snmode data show NAME`` and ``snmode data plot NAME --out FILE``: the
handlers behind `snmode_drake.cli`."""

from __future__ import annotations

import argparse
import json
import sys


def run_data(args: argparse.Namespace) -> int:
    """Dispatch ``snmode data <list|show|plot>``; errors print ``snmode data: <message>`` and
    give 2."""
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


def _options(name: str, root) -> dict:
    from snmode_drake.datasets import FAMILIES

    family = name.split(":", 1)[0].strip().lower()
    if root is None:
        return {}
    if family in FAMILIES and not FAMILIES[family]["needs_root"]:
        raise ValueError(f"--root applies to robottasks9 and multi, not to {family}")
    return {"root": root}


def _show(args: argparse.Namespace) -> int:
    from snmode_drake.datasets import load

    ds = load(args.name, **_options(args.name, args.root))
    summary = ds.summary()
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


def _plot(args: argparse.Namespace) -> int:
    from snmode_drake.datasets import FAMILIES, load
    from snmode_drake.datasets.plot import plot_dataset, plot_family, save_figure

    name = args.name.strip()
    options = _options(name, args.root)
    from snmode_drake.fileio import check_output

    # before loading anything: folder, writability, and no existing file without --force
    check_output(args.out, "--out", force=getattr(args, "force", False))
    if ":" not in name and name.lower() in FAMILIES:
        plot_family(name, args.out, spd=args.spd, **options)
    else:
        fig = plot_dataset(load(name, **options), spd=args.spd)
        save_figure(fig, args.out)
    print(f"wrote {args.out}")
    return 0


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list):
        return "(" + ", ".join(map(str, v)) + ")"
    return str(v)
