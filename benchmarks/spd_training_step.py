"""Cost of a training step on SPD(2): the fused path against plain autograd, side by side.

One shooting step of stage 3 in miniature: forward and backward of the loss of a ``--steps``
step Euler solution from ``--trajectories`` starts, for each solver (TS, Exp, DC), once with the
fused code (the stable field as one autograd node, `snmode_drake.model.fused`; ``SPD.exp`` and
``SPD.dexpinv`` as one node each, `snmode_drake.backend`) and once with plain torch autograd
through the same formulas (the field through `SNMODE.evaluate`, the maps through Cholesky
whitening, the polynomial and the spectral functions), as before commit 0c04d9f. Medians of
``--reps`` repetitions and their ratio; then the fused SPD(2) step against the same step on S^3
with the same architecture (TS and Exp; issue 28's target: at most 1.2x).

    python benchmarks/spd_training_step.py [--reps 20] [--steps 20] [--trajectories 40]
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch

from snmode_drake.manifolds import SPD
from snmode_drake.model.snmode import SNMODE
from snmode_drake.solvers import odeint


class PlainSPD(SPD):
    """SPD(n) with ``exp`` and ``dexpinv`` composed of ordinary torch operations."""

    exp = SPD.exp_reference
    dexpinv = SPD.dexpinv_reference


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--reps", type=int, default=20)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--trajectories", type=int, default=40)
    ap.add_argument("--threads", type=int, default=1, help="torch threads (default: 1)")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    fused_m, plain_m = SPD(2), PlainSPD(2)
    model = SNMODE(fused_m, fused_m.random_point(rng=0, scale=0.5), seed=1)
    x0 = torch.tensor(fused_m.random_point(args.trajectories, rng=2, scale=0.5))
    target = torch.tensor(fused_m.random_point(args.trajectories, rng=3, scale=0.5))
    t = torch.linspace(0, 0.2, args.steps + 1, dtype=torch.float64)

    def step(path: str, solver: str) -> float:
        m = fused_m if path == "fused" else plain_m
        field = model.f if path == "fused" else (lambda x: model.evaluate(x)["f"])
        t0 = time.perf_counter()
        sol = odeint(field, x0, t, m, solver=solver, method="euler", x_ref=model.x_e, check=False)
        loss = m.sqdist(sol[-1], target).mean()
        model.zero_grad(set_to_none=True)
        loss.backward()
        return time.perf_counter() - t0

    print(
        f"SPD(2), {args.trajectories} trajectories x {args.steps} Euler steps, forward + backward,"
        f" median of {args.reps} ({args.threads} torch thread(s))"
    )
    print(f"{'solver':>6} {'fused s':>9} {'autograd s':>11} {'ratio':>6}")
    for solver in ("ts", "exp", "dc"):
        med = {}
        for path in ("fused", "autograd"):
            step(path, solver)  # warm-up
            med[path] = statistics.median(step(path, solver) for _ in range(args.reps))
        print(
            f"{solver:>6} {med['fused']:>9.4f} {med['autograd']:>11.4f} "
            f"{med['autograd'] / med['fused']:>5.2f}x"
        )
    # the same step on S^3 with the same architecture (issue 28: SPD at most 1.2x S^3)
    from snmode_drake.manifolds import Sphere

    s3 = Sphere(3)
    s3_model = SNMODE(s3, s3.random_point(rng=0, scale=0.5), seed=1)
    y0 = torch.tensor(s3.random_point(args.trajectories, rng=2, scale=0.5))
    y_target = torch.tensor(s3.random_point(args.trajectories, rng=3, scale=0.5))

    def s3_step(solver: str) -> float:
        t0 = time.perf_counter()
        sol = odeint(s3_model.f, y0, t, s3, solver=solver, method="euler", x_ref=s3_model.x_e,
                     check=False)  # fmt: skip
        loss = s3.sqdist(sol[-1], y_target).mean()
        s3_model.zero_grad(set_to_none=True)
        loss.backward()
        return time.perf_counter() - t0

    head = f"{'solver':>6} {'SPD(2) s':>9} {'S^3 s':>9} {'SPD / S^3':>10}"
    print(f"\n{head}  (fused, same architecture)")
    for solver in ("ts", "exp"):
        step("fused", solver)
        s3_step(solver)
        spd_t = statistics.median(step("fused", solver) for _ in range(args.reps))
        s3_t = statistics.median(s3_step(solver) for _ in range(args.reps))
        print(f"{solver:>6} {spd_t:>9.4f} {s3_t:>9.4f} {spd_t / s3_t:>9.2f}x")
    # the two paths compute the same numbers
    with torch.no_grad():
        a = odeint(model.f, x0, t, fused_m, solver="dc", method="euler", check=False)
        b = odeint(
            lambda x: model.evaluate(x)["f"], x0, t, plain_m, solver="dc", method="euler",
            check=False,
        )  # fmt: skip
    print(f"largest difference of the DC solutions: {float((a - b).abs().max()):.2e}")


if __name__ == "__main__":
    from snmode_drake.scripting import run_main

    raise SystemExit(run_main(main))
