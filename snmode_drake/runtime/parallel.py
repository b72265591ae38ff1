"""Batched work on several threads: chunks of points mapped over a thread pool, BLAS on one
thread per worker.

The runtime's batch paths (`snmode_drake.runtime.Model.evaluate`, `snmode verify`, the field
sweep's steps) cut their points into fixed chunks and hand them to `map_chunks`. The number of
workers is set explicitly, not left to the libraries: `threads` (default: the CPUs this process
may run on, `os.sched_getaffinity`), changed with `set_threads` or the environment variable
``SNMODE_THREADS``. The chunks run with the BLAS library on one thread (threadpoolctl), on one
worker or several, so that workers and BLAS threads do not compete for the same cores and a
chunk's values do not depend on either count; numpy releases the GIL in its array operations
(and `snmode_drake.elementwise`'s compiled loops do), so the workers run in parallel. Each chunk is
computed the same way whatever the number of workers, so the results do not depend on it.

A chunk allocates its intermediate arrays (about a megabyte each) afresh. glibc's malloc hands
such blocks back to the operating system at every free and faults the pages in again at the
next allocation, which can cost as much system time as the arithmetic (`benchmarks/README.md`,
the batch field). The first batch run on several chunks therefore sets glibc's
``M_MMAP_THRESHOLD`` to 32 MB and ``M_TRIM_THRESHOLD`` to 256 MB (`keep_freed_memory`): freed
blocks stay with the process for the next chunk, so its resident memory stays near its peak.
Elsewhere than glibc this does nothing.
"""

from __future__ import annotations

import ctypes
import os
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_EXCEPTION, ThreadPoolExecutor, wait
from typing import Any

#: environment variable read by `threads` when `set_threads` was not called
ENV = "SNMODE_THREADS"

_lock = threading.Lock()
_threads: int | None = None
_pool: ThreadPoolExecutor | None = None
_pool_size = 0
_controller = None
_local = threading.local()
_allocator_tuned = False


def available_cpus() -> int:
    """The CPUs this process may run on (its affinity mask where the OS has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - platforms without affinity
        return max(1, os.cpu_count() or 1)


def _check(n: Any, where: str) -> int:
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"{where}: the number of threads must be a positive integer, got {n!r}")
    return n


def threads() -> int:
    """The number of worker threads of the batch paths: `set_threads`'s value, else
    ``$SNMODE_THREADS`` (ValueError if it is not a positive integer), else `available_cpus`."""
    if _threads is not None:
        return _threads
    env = os.environ.get(ENV)
    if env is not None and env.strip():
        try:
            value = int(env)
        except ValueError:
            value = env
        return _check(value, f"${ENV}")
    return available_cpus()


def set_threads(n: int | None) -> None:
    """Use ``n`` worker threads from now on (None: back to the default of `threads`)."""
    global _threads
    _threads = None if n is None else _check(n, "set_threads")


def _executor(n: int) -> ThreadPoolExecutor:
    global _pool, _pool_size
    with _lock:
        if _pool is None or _pool_size != n:
            if _pool is not None:
                _pool.shutdown(wait=False)
            _pool = ThreadPoolExecutor(n, thread_name_prefix="snmode-batch")
            _pool_size = n
        return _pool


class _SingleBlasThread:
    """The context of `single_blas_thread`: the first of overlapping entries (from any thread)
    limits BLAS, the last exit restores it."""

    def __init__(self):
        self.depth = 0
        self.limit = None

    def __enter__(self):
        global _controller
        with _lock:
            if self.depth == 0:
                if _controller is None:
                    try:
                        from threadpoolctl import ThreadpoolController
                    except ImportError:  # pragma: no cover - threadpoolctl is a dependency
                        _controller = False
                    else:
                        _controller = ThreadpoolController()
                self.limit = _controller.limit(limits=1, user_api="blas") if _controller else None
            self.depth += 1
        return self

    def __exit__(self, *exc):
        with _lock:
            self.depth -= 1
            if self.depth == 0 and self.limit is not None:
                self.limit.restore_original_limits()
                self.limit = None
        return False


_single_blas = _SingleBlasThread()


def single_blas_thread() -> _SingleBlasThread:
    """A context in which the BLAS library runs on one thread (threadpoolctl): the batch paths
    run inside it, on one worker or several, so a chunk's values do not depend on how many BLAS
    threads the machine would otherwise use. Reentrant, and shared by concurrent callers."""
    return _single_blas


def keep_freed_memory() -> bool:
    """Let glibc's malloc keep freed blocks up to 32 MB for reuse instead of returning them to
    the operating system (module docstring); once per process. False where that is not
    possible (not glibc)."""
    global _allocator_tuned
    if _allocator_tuned:
        return True
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):  # pragma: no cover - not glibc
        return False
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3  # <malloc.h>
    ok = bool(mallopt(M_MMAP_THRESHOLD, 32 << 20)) and bool(mallopt(M_TRIM_THRESHOLD, 256 << 20))
    _allocator_tuned = ok
    return ok


def chunks(n: int, size: int) -> list[slice]:
    """``[0, n)`` cut into consecutive slices of ``size`` (the last one shorter)."""
    size = _check(size, "chunks")
    return [slice(i, min(i + size, n)) for i in range(0, n, size)]


def map_chunks(
    fn: Callable[[slice], Any], parts: Sequence[slice], n_threads: int | None = None
) -> list:
    """``[fn(s) for s in parts]``, in order, on ``n_threads`` workers (default `threads`), BLAS
    on one thread (`single_blas_thread`). ``fn`` must not change shared state.
    Called from inside a worker (``fn`` itself mapping chunks), it runs serially there. An
    exception in a chunk is raised once every started chunk has finished; the chunks not yet
    started are cancelled (so is everything on KeyboardInterrupt)."""
    n = threads() if n_threads is None else _check(n_threads, "map_chunks")
    n = min(n, len(parts))
    if len(parts) > 1 and not _allocator_tuned:
        keep_freed_memory()
    if getattr(_local, "worker", False):
        return [fn(s) for s in parts]
    if n <= 1:
        with single_blas_thread():
            return [fn(s) for s in parts]

    def run(s):
        _local.worker = True
        try:
            return fn(s)
        finally:
            _local.worker = False

    with single_blas_thread():
        futures = [_executor(n).submit(run, s) for s in parts]
        try:
            wait(futures, return_when=FIRST_EXCEPTION)
            failed = [f for f in futures if f.done() and f.exception() is not None]
            if failed:
                for f in futures:
                    f.cancel()
                wait(futures)
                raise failed[0].exception()
            return [f.result() for f in futures]
        except BaseException:
            for f in futures:
                f.cancel()
            raise
