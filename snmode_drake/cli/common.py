"""What the commands' parsers share: help texts, defaults and the ``--set`` option."""

from __future__ import annotations

import argparse
import dataclasses

DATASET_HELP = (
    "dataset name (e.g. rlasa2-s3:GShape; `snmode data list`) or a file of your own "
    "demonstrations: .npz (Dataset.save_npz layout) or .csv (with --manifold); append "
    "+trimmed to take each demo's leading rest away (shelving+trimmed)"
)


ROOT_HELP = "folder of the RoboTasks9 .npy files (default: $SNMODE_ROBOTTASKS9)"


#: the defaults of `snmode simulate` and `snmode record`: the demo's
#: (`diagrams.shelving_demo.DURATION`, `diagrams.shelving_demo.RECORD_DURATION`), long enough for
#: the embedded model to converge; written here so that parsing does not import Drake
SIMULATE_DURATION = 20.0


RECORD_DURATION = 8.0


FORCE_HELP = "replace output files that exist already (without it they are refused, exit 2)"


def add_set(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--set",
        action="append",
        default=None,
        metavar="KEY=VALUE",
        help="change one config entry over --config, e.g. --set shoot_f.steps=44800 or --set "
        "solver=ts (repeatable; KEY is a field or stage.field of training/config.py)",
    )


def add_payload(p) -> None:
    """``--payload KG``: an unmodelled mass at the hand (`diagrams.builder.add_payload`)."""
    p.add_argument(
        "--payload",
        type=float,
        default=0.0,
        metavar="KG",
        help="an unmodelled mass at the hand, kg (the controllers do not know it; default: 0)",
    )


def add_threads(p: argparse.ArgumentParser) -> None:
    """``--threads N``: the worker threads of the batch evaluation
    (`snmode_drake.runtime.parallel`)."""
    p.add_argument(
        "--threads",
        type=int,
        default=None,
        metavar="N",
        help="worker threads for the batched field evaluation (default: $SNMODE_THREADS, else "
        "the CPUs this process may use)",
    )


def apply_threads(args: argparse.Namespace, command: str) -> bool:
    """Set `--threads` (`add_threads`) for the run; False, with the message printed, for a
    value that is not a positive integer."""
    import sys

    from snmode_drake.runtime import parallel

    n = getattr(args, "threads", None)
    if n is not None and n < 1:
        print(f"snmode {command}: --threads: must be a positive integer, got {n}", file=sys.stderr)
        return False
    try:
        if n is not None:
            parallel.set_threads(n)
        parallel.threads()  # a bad $SNMODE_THREADS is named before any work
    except ValueError as e:
        print(f"snmode {command}: {e}", file=sys.stderr)
        return False
    return True


def check_seed(seed, flag: str = "--seed") -> int:
    """``seed`` if it is an integer >= 0 (a random seed numpy takes), else ValueError naming
    ``flag`` and the value, for the commands to refuse before any work starts."""
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"{flag} must be an integer >= 0, got {seed!r}")
    return seed


def request_of(cls, args: argparse.Namespace):
    """The request dataclass ``cls`` (e.g. `training.run.TrainRequest`) of a command's parsed
    flags: each field from the flag of the same name, ``sets`` from the repeatable ``--set``.
    A field with no flag is an AttributeError: the parser and the request must agree."""
    values = {f.name: getattr(args, f.name) for f in dataclasses.fields(cls) if f.name != "sets"}
    return cls(**values, sets=tuple(args.set or ()))


def noting(attr: str) -> type[argparse.Action]:
    """An argparse action that stores an option's value and appends the option string to the
    list ``namespace.<attr>`` (set that list's default to ``[]``): which options of a group
    the user actually gave, so that a handler can refuse them where they do not apply
    (defaults never appear there). For options that take a value."""

    class Noted(argparse.Action):
        def __call__(self, parser, namespace, values, option_string=None):
            setattr(namespace, self.dest, values)
            setattr(namespace, attr, [*getattr(namespace, attr, []), option_string])

    Noted.__name__ = Noted.__qualname__ = f"Noted[{attr}]"
    return Noted
