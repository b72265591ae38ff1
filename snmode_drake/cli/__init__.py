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
from snmode_drake.cli.common import (  # noqa: F401  (re-exported)
    DATASET_HELP,
    FORCE_HELP,
    RECORD_DURATION,
    ROOT_HELP,
    SIMULATE_DURATION,
)
from snmode_drake.cli.data import _add_data
from snmode_drake.cli.demo import _add_demo
from snmode_drake.cli.evaluation import _add_eval
from snmode_drake.cli.simulate import _add_record, _add_simulate
from snmode_drake.cli.sweep import _add_sweep
from snmode_drake.cli.train import _add_config, _add_train
from snmode_drake.cli.tune import _add_tune
from snmode_drake.cli.verify import _add_verify
from snmode_drake.scripting import run_main  # noqa: F401  (re-exported)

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
