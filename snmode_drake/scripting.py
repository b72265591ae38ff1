"""What every entry point shares, without torch or drake: running ``main`` with quiet exits
(`run_main`), SIGTERM as Ctrl-C (`sigterm_as_interrupt`), and the provenance a result records
(`git_commit`, `machine`). The CLI, `training`, and the scripts of ``experiments/`` and
``benchmarks/`` import them from here.
"""

from __future__ import annotations

import contextlib
import os
import platform
import select
import signal
import subprocess
import sys
import threading
from collections.abc import Callable
from pathlib import Path


def run_main(fn: Callable[[], int | None]) -> int:
    """``fn()``'s exit code (None counts as 0), ending quietly with 141 when whoever read
    stdout has gone and with 130 and one line on Ctrl-C (no traceback; outputs are written
    atomically, so none is left half-written): the CLI and the scripts of ``experiments/`` and
    ``benchmarks/`` run their ``main`` through it (``python experiments/report.py | head``)."""
    try:
        code = int(fn() or 0)
        sys.stdout.flush()
        return code
    except KeyboardInterrupt:
        print(f"{os.path.basename(sys.argv[0])}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        if not _stdout_gone():
            raise  # a pipe of the command's own (a subprocess, a database connection)
        # Whoever read stdout has gone (`snmode eval MODEL | head`): stop quietly with the status a
        # shell gives a command killed by SIGPIPE, and point stdout at /dev/null so that the
        # interpreter's final flush does not fail again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 128 + 13


def _stdout_gone() -> bool:
    """Whether stdout is a pipe or socket whose reader has closed it (poll reports an error)."""
    try:
        poller = select.poll()
        poller.register(sys.stdout.fileno(), select.POLLOUT)
        return any(events & select.POLLERR for _, events in poller.poll(0))
    except (AttributeError, OSError, ValueError):  # no poll (Windows), or stdout has no fd
        return False


def _interrupt(signum, frame):
    raise KeyboardInterrupt(f"signal {signal.Signals(signum).name}")


@contextlib.contextmanager
def sigterm_as_interrupt():
    """Inside, SIGTERM stops the work as Ctrl-C does (a KeyboardInterrupt), so that what the
    work saves on Ctrl-C is saved on SIGTERM too. SIGTERM is what ``kill``, ``timeout`` and
    batch schedulers (SLURM at a job's time limit) send, and a background job started by a
    shell ignores SIGINT. The previous handler is back on leaving, so a second SIGTERM while
    the results are written ends the process at once. Outside the main thread (where Python
    cannot set handlers) it changes nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


_COMMIT: list = []  # git_commit's answer in this process, once asked (or pinned)


def git_commit() -> str | None:
    """The commit of the source tree this code runs from (``+dirty`` if modified), as it was
    at this process's first call: the entry points call it before any work, so that a file
    edited while a long job runs does not stamp the job's results with a tree that did not
    make them."""
    if not _COMMIT:
        _COMMIT.append(_git_describe())
    return _COMMIT[0]


def pin_commit(commit: str | None) -> None:
    """Make `git_commit` answer ``commit`` in this process: a job's own process, given the
    commit its parent saw as the run started."""
    _COMMIT[:] = [commit]


def _git_describe() -> str | None:
    here = Path(__file__).resolve().parent
    try:
        rev = subprocess.run(
            ["git", "rev-parse", "--short=12", "HEAD"],
            cwd=here,
            capture_output=True,
            text=True,
            timeout=5,
        )
        if rev.returncode != 0:
            return None
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=here,
            capture_output=True,
            text=True,
            timeout=5,
        )
        return rev.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return None


def machine() -> str:
    return f"{platform.node()} ({platform.machine()}, {os.cpu_count()} CPUs, {platform.system()})"
