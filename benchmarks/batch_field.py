"""Throughput of the batched field (`Model.evaluate`: f with grad V, V and g) and of
`snmode verify`, side by side with another source tree.

R^3 x S^3 with the default architecture, float64, 10^5 points (``--points``): points/s of
`Model.evaluate` with 1 and with ``--threads`` workers (default: the CPUs available), of
`Model.V` alone, and the fraction of the machine's float64 peak that the matrix products of one
evaluation reach (FLOPs counted from the weight shapes; the peak measured as a large dgemm per
thread, times the workers). ``--verify N`` also times `snmode_drake.runtime.verify.verify` at
N points. ``--compare TREE`` runs the same measurements on another source tree (e.g. ``git
worktree add /tmp/old HEAD~3``) in alternating fresh processes, ``--rounds`` times each.
Targets (issue 28): at least 300,000 points/s at 10^5 points on 2 cores; verify of 10^6 points
under 15 s.

    python benchmarks/batch_field.py [--points 100000] [--threads 2] [--verify 1000000]
        [--compare TREE] [--rounds 3]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

#: the measurement, run in a fresh process with the tree to measure first on sys.path
_CHILD = r"""
import inspect, json, statistics, sys, tempfile, time
sys.path.insert(0, sys.argv[1])
import numpy as np
import snmode_drake
from snmode_drake.manifolds import get_manifold
from snmode_drake.model.snmode import SNMODE
points, threads, n_verify = int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
m = get_manifold("R3xS3")
model = SNMODE(m, m.random_point(rng=0, scale=0.5), seed=0)
with tempfile.TemporaryDirectory() as d:
    rt = snmode_drake.load_model(model.save(f"{d}/model.npz"))
x = m.random_point(points, rng=2)
has_threads = "threads" in inspect.signature(rt.evaluate).parameters

def rate(fn, rounds=7):
    fn()
    fn()  # warm: compiled kernels, the allocator's pools
    ts = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return points / statistics.median(ts)

out = {"threads_option": has_threads}
if has_threads:
    out["evaluate_1"] = rate(lambda: rt.evaluate(x, threads=1))
    out["evaluate_n"] = rate(lambda: rt.evaluate(x, threads=threads))
    out["V_n"] = rate(lambda: rt.V(x, threads=threads))
else:
    out["evaluate_n"] = rate(lambda: rt.evaluate(x))
    out["V_n"] = rate(lambda: rt.V(x))
if n_verify:
    from snmode_drake.runtime.verify import verify
    t0 = time.perf_counter()
    rep = verify(rt, points=n_verify)
    out["verify_s"] = time.perf_counter() - t0
    out["verify_points"] = rep["points"]
    out["verify_passed"] = rep["passed"]
print(json.dumps(out))
"""


def flops_per_point() -> int:
    """Multiply-adds x 2 of the matrix products of one evaluation (forward and grad V) of the
    default R^3 x S^3 architecture, from its weight shapes."""
    import tempfile

    import snmode_drake
    from snmode_drake.manifolds import get_manifold
    from snmode_drake.model.snmode import SNMODE

    m = get_manifold("R3xS3")
    with tempfile.TemporaryDirectory() as d:
        rt = snmode_drake.load_model(SNMODE(m, m.random_point(rng=0), seed=0).save(f"{d}/m.npz"))
    Wf, _, u, Us, Wt, _, hp = rt._weights
    macs = Wt.size + sum(w.size for w in hp[0::2])  # first layers, the rest of h
    macs += Wf.size + sum(U.size for U in Us) + u.size  # the ICNN
    macs += Wf[:-1].size + sum(U.size for U in Us)  # its gradient (Delta @ W, deltas @ U)
    nH = Wf.shape[1] - m.ambient_size
    macs += nH * m.ambient_size  # tt @ A1
    return 2 * macs


def dgemm_peak(threads: int) -> float:
    """FLOP/s of a 2048^2 float64 matrix product on one BLAS thread, times ``threads``."""
    import numpy as np
    from threadpoolctl import threadpool_limits

    a = np.random.default_rng(0).standard_normal((2048, 2048))
    with threadpool_limits(1, user_api="blas"):
        a @ a
        t0 = time.perf_counter()
        for _ in range(3):
            a @ a
        dt = (time.perf_counter() - t0) / 3
    return threads * 2 * 2048**3 / dt


def run_tree(root: str, points: int, threads: int, n_verify: int) -> dict:
    env = dict(os.environ, PYTHONPATH=root)
    cmd = [sys.executable, "-c", _CHILD, root, str(points), str(threads), str(n_verify)]
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=root)
    if out.returncode != 0:
        raise SystemExit(f"{root}: the measurement failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--points", type=int, default=100_000)
    ap.add_argument("--threads", type=int, default=None, help="workers (default: the CPUs)")
    ap.add_argument("--verify", type=int, default=0, metavar="N", help="also time verify at N")
    ap.add_argument("--compare", metavar="TREE", help="also measure another source tree")
    ap.add_argument("--rounds", type=int, default=1, help="alternating rounds per tree")
    args = ap.parse_args()
    from snmode_drake.runtime import parallel

    threads = args.threads or parallel.available_cpus()
    here = str(Path(__file__).resolve().parents[1])
    trees = {"this tree": here}
    if args.compare:
        trees[args.compare] = str(Path(args.compare).resolve())
    runs: dict[str, list[dict]] = {k: [] for k in trees}
    for _ in range(args.rounds):
        for label, root in trees.items():
            runs[label].append(run_tree(root, args.points, threads, args.verify))
    flops = flops_per_point()
    peak = dgemm_peak(threads)
    print(
        f"R^3 x S^3, default architecture, float64, {args.points:,} points, {threads} workers; "
        f"{flops / 1e3:.1f} kFLOP of matrix products per point; float64 dgemm peak "
        f"{peak / 1e9:.1f} GFLOP/s on {threads} threads ({peak / flops:,.0f} points/s)"
    )
    head = f"{'tree':<28}{'evaluate, 1':>14}{'evaluate, n':>14}{'of peak':>9}{'V only, n':>14}"
    print(head, end="")
    print(f"{'verify s':>10}" if args.verify else "")
    for label, rs in runs.items():
        med = {k: statistics.median(r[k] for r in rs) for k in rs[0] if k != "threads_option"}
        one = f"{med['evaluate_1']:,.0f}" if "evaluate_1" in med else "-"
        print(
            f"{label[-28:]:<28}{one:>14}{med['evaluate_n']:>14,.0f}"
            f"{med['evaluate_n'] * flops / peak:>9.1%}{med['V_n']:>14,.0f}",
            end="",
        )
        print(f"{med['verify_s']:>10.2f}" if args.verify else "")
    print(
        "points/s (median of 7 passes after 2 warm-up passes, each tree in a fresh process; "
        "'evaluate, 1': one worker; a tree without the threads option runs its default)"
    )


if __name__ == "__main__":
    from snmode_drake.scripting import run_main

    raise SystemExit(run_main(main))
