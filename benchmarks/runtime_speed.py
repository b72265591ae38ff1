"""Speed of the numpy runtime against the torch model, side by side in one run.

On R^3 x S^3 with the default architecture: one f(x) evaluation with the numpy runtime
(`Model.f`, and the control-loop entry `Model.f_single` where present) and with the torch model
(the paper reports ~2 ms per tangent vector in torch), and batch throughput for 10,000 points.
Targets: <= 25 us per single numpy evaluation, >= 50x faster than torch single evaluation,
>= 100,000 points/s batched.

    python benchmarks/runtime_speed.py [--reps 2000]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time

import numpy as np
import torch

import snmode_drake
from snmode_drake.manifolds import get_manifold
from snmode_drake.model.snmode import SNMODE


def per_call(fn, reps: int, rounds: int = 9) -> float:
    """Median over rounds of the mean time per call, in seconds."""
    for _ in range(max(10, reps // 20)):
        fn()
    out = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(reps):
            fn()
        out.append((time.perf_counter() - t0) / reps)
    return statistics.median(out)


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--reps", type=int, default=2000)
    ap.add_argument("--batch", type=int, default=10_000)
    args = ap.parse_args()
    m = get_manifold("R3xS3")
    model = SNMODE(m, m.random_point(rng=0, scale=0.5), seed=0)
    with tempfile.TemporaryDirectory() as d:
        rt = snmode_drake.load_model(model.save(f"{d}/model.npz"))
    x1 = m.random_point(rng=1)
    xb = m.random_point(args.batch, rng=2)
    x1t, xbt = torch.tensor(x1), torch.tensor(xb)
    rows = []
    t_np = per_call(lambda: rt.f(x1), args.reps)
    rows.append(("numpy Model.f, 1 point", t_np))
    if hasattr(rt, "f_single"):
        t_fast = per_call(lambda: rt.f_single(x1), args.reps)
        rows.append(("numpy Model.f_single, 1 point", t_fast))
    else:
        t_fast = t_np
    with torch.no_grad():
        t_th = per_call(lambda: model.f(x1t), max(50, args.reps // 10))
        t_th_ref = per_call(lambda: model.f_reference(x1t), max(50, args.reps // 10))
    rows.append(("torch SNMODE.f (no grad), 1 point", t_th))
    rows.append(("torch SNMODE.f_reference, 1 point", t_th_ref))
    tb = per_call(lambda: rt.f(xb), 3, rounds=15)
    with torch.no_grad():
        tbt = per_call(lambda: model.f(xbt), 3, rounds=15)
    print(
        f"R^3 x S^3, default architecture, torch {torch.__version__} "
        f"({torch.get_num_threads()} threads), numpy {np.__version__}"
    )
    for name, t in rows:
        print(f"  {name:<38}{t * 1e6:>10.1f} us")
    best = min(t_np, t_fast)
    print(
        f"  single evaluation: numpy {best * 1e6:.1f} us (target <= 25), "
        f"{t_th_ref / best:.0f}x faster than torch f_reference, {t_th / best:.0f}x than torch f "
        "(target >= 50x)"
    )
    print(
        f"  batch of {args.batch}: numpy {args.batch / tb:,.0f} points/s (median of 15 rounds; "
        f"target >= 100,000), torch {args.batch / tbt:,.0f} points/s"
    )


if __name__ == "__main__":
    from snmode_drake.scripting import run_main

    raise SystemExit(run_main(main))
