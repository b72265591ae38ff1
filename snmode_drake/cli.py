"""Command-line interface: ``snmode <command> [options]``.

Commands are registered from ``COMMANDS``: each entry is a function that adds one subparser and
sets its handler with ``set_defaults(handler=...)``. A handler takes the parsed
``argparse.Namespace`` and returns an exit code. Handlers import their modules lazily, so that
``snmode --help`` stays fast and pulls in neither torch nor drake.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence

from snmode_drake import __version__


def _run_demo(args: argparse.Namespace) -> int:
    from snmode_drake.demo import run_demo

    return run_demo(args)


def _add_demo(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "demo",
        help="fit an sNMODE on a manifold for a few steps and check its stability certificate",
        description=(
            "Fit a small sNMODE on the chosen manifold for a few hundred steps, then check the "
            "stability certificate L_f V <= -alpha V on sampled points."
        ),
    )
    p.add_argument("--manifold", default="S3", help="manifold to fit on (default: %(default)s)")
    p.add_argument("--steps", type=int, default=300, help="training steps (default: %(default)s)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default: %(default)s)")
    p.add_argument(
        "--points",
        type=int,
        default=10000,
        help="sampled points for the certificate check (default: %(default)s)",
    )
    p.set_defaults(handler=_run_demo)


# Later commands append their registration function here.
COMMANDS: list[Callable[[argparse._SubParsersAction], None]] = [_add_demo]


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
    parser = build_parser()
    args = parser.parse_args(argv)
    handler = getattr(args, "handler", None)
    if handler is None:
        parser.print_help()
        return 0
    return int(handler(args) or 0)
