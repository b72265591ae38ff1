"""Gradient cost of a solution loss through the base field g vs the stable field f.

Side by side in one run, on S^3 with 4 trajectories: the time of forward + backward of the loss
of a 100-step Exp-Euler solution, for g, for f (hand-written grad V), and for f with grad V by
torch.autograd.grad(create_graph=True) as a baseline; ratios to g (the paper: 0.18 s vs 0.85 s,
ratio 4.7, on a 24-core CPU).

    python benchmarks/gradient_cost.py [--reps 100] [--threads N] [--dtype float64]
                                       [--json results/gradient-cost.json]

``--json FILE`` also writes the figures (medians, IQRs, ratios, command, commit, machine) for
``experiments/report.py``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch

from snmode_drake.manifolds import Sphere
from snmode_drake.model.snmode import SNMODE, SNMODEConfig


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--reps", type=int, default=100)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--trajectories", type=int, default=4)
    ap.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's)")
    ap.add_argument("--dtype", choices=["float32", "float64"], default="float64")
    ap.add_argument("--json", default=None, help="also write the figures to this JSON file")
    args = ap.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    dtype = getattr(torch, args.dtype)
    m = Sphere(3)
    model = SNMODE(m, m.origin(), SNMODEConfig(), dtype=dtype, seed=0)
    rng = np.random.default_rng(0)
    x0 = torch.tensor(m.random_point(args.trajectories, rng=rng, scale=0.6), dtype=dtype)
    demo = torch.tensor(m.random_point(args.steps + 1, args.trajectories, rng=rng), dtype=dtype)
    t = torch.linspace(0, 1, args.steps + 1, dtype=dtype)

    def naive_f(x):
        """f with grad V from torch.autograd.grad(create_graph=True): the naive double backward
        (DESIGN.md §10 measured ratio 9.0 with it); same function as model.f."""
        x = x if x.requires_grad else x.detach().requires_grad_(True)
        V = model.V(x)
        (eg,) = torch.autograd.grad(V.sum(), x, create_graph=True)
        gV = m.egrad2rgrad(x, eg)
        g = model.g(x)
        scale = torch.relu((gV * g).sum(-1) + model.alpha * V) / ((gV * gV).sum(-1) + 1e-150)
        return g - gV * scale[..., None]

    def grad_time(which: str) -> float:
        model.zero_grad()
        t0 = time.perf_counter()
        if which == "f (naive)":
            from snmode_drake.solvers import odeint

            traj = odeint(naive_f, x0, t, m, solver="exp", method="euler", check=False)
        else:
            traj = model.solve(x0, t, solver="exp", method="euler", field=which)
        loss = m.sqdist(traj, demo).mean()
        loss.backward()
        return time.perf_counter() - t0

    fields = ("g", "f", "f (naive)")
    for which in fields:  # warm-up
        for _ in range(3):
            grad_time(which)
    times = {k: [] for k in fields}
    for _ in range(args.reps):  # interleaved, so machine noise hits all alike
        for which in fields:
            times[which].append(grad_time(which))
    med = {k: statistics.median(v) for k, v in times.items()}
    print(
        f"S^3, {args.trajectories} trajectories, {args.steps} Exp-Euler steps, {args.dtype}, "
        f"torch {torch.__version__}, {torch.get_num_threads()} threads, {args.reps} reps"
    )
    print(f"{'field':<12}{'median s':>10}{'min s':>10}{'max s':>10}{'ratio to g':>12}")
    for k in fields:
        print(
            f"{k:<12}{med[k]:>10.4f}{min(times[k]):>10.4f}{max(times[k]):>10.4f}"
            f"{med[k] / med['g']:>12.2f}"
        )
    paired = statistics.median(a / b for a, b in zip(times["f"], times["g"], strict=True))
    print(
        f"ratio f/g: {med['f'] / med['g']:.2f} of medians, {paired:.2f} median of paired reps"
        f"  (paper: 0.85 s / 0.18 s = 4.7; target <= 2.5 with f <= 0.2 s)"
    )
    print("f (naive): grad V by torch.autograd.grad(create_graph=True), the double backward")
    if args.json:
        write_json(args, times, med, paired)


def write_json(args, times: dict, med: dict, paired: float) -> None:
    import datetime
    import json
    import os
    import platform
    import sys

    def q(v, p):
        return float(np.quantile(v, p))

    summary = {
        k: {"median_s": med[k], "iqr_s": [q(v, 0.25), q(v, 0.75)], "ratio_to_g": med[k] / med["g"]}
        for k, v in times.items()
    }
    summary["paired_ratio_f_g"] = paired
    summary["paper"] = {"g_s": 0.18, "f_s": 0.85, "ratio": 0.85 / 0.18}
    data = {
        "summary": summary,
        "reps": args.reps,
        "steps": args.steps,
        "trajectories": args.trajectories,
        "dtype": args.dtype,
        "torch": torch.__version__,
        "threads": torch.get_num_threads(),
        "command": " ".join(["python", "benchmarks/gradient_cost.py", *sys.argv[1:]]),
        "machine": f"{platform.node()} ({platform.machine()}, {os.cpu_count()} CPUs)",
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }
    try:
        from snmode_drake.scripting import git_commit

        data["commit"] = git_commit()
    except ImportError:
        pass
    with open(args.json, "w") as fh:
        json.dump(data, fh, indent=2)
    print(f"wrote {args.json}")


if __name__ == "__main__":
    from snmode_drake.scripting import run_main

    raise SystemExit(run_main(main))
