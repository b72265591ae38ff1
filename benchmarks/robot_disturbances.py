"""What the closed loop does against what a real arm meets: an unmodelled payload, a steady
push, torque pulses at the hand (diagrams/builder.py, diagrams/reference.py).

    python benchmarks/robot_disturbances.py [--model FILE] [--starts N] [--duration S]

For each case, ``--starts`` rollouts of the model (default: the embedded shelving model) from
its first demonstration pose moved by up to 10 cm and 30 deg (seeds 0 .. N-1; the nominal
start as well), each with a fresh `RolloutRunner` per case. Printed per case: how many
converged (<= 2 mm, <= 1 deg at the end), the worst final errors, the smallest joint-limit
margin over every rollout (negative: a URDF limit was crossed) and the largest deviation from
the model's own flow. The cases:

- none; an unmodelled payload of 0.5 and 1 kg at the TCP (``payload``);
- a constant 5 N push on the hand along x and along -z (the whole rollout);
- torque pulses of 10 N m about x, y and z (world frame) on the hand for 0.1 s at 1 s;
- and, no disturbance, ``--far`` starts at the goal's position turned 170-180 deg about random
  axes (seeds 0, 1, ...; starts the arm cannot reach are skipped and counted): where the
  orientation path leaves the goal's hemisphere (the double cover, `systems.snmode_system`).

Figures come from this machine, one process; nothing is timed here (see
``benchmarks/closed_loop_speed.py`` for speed).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from snmode_drake.scripting import run_main  # noqa: E402

EMBEDDED = Path(__file__).resolve().parents[1] / "snmode_drake" / "models" / "shelving.npz"


def cases():
    from diagrams.builder import WrenchPulse

    forever = 1e9
    yield "none", {}
    yield "payload 0.5 kg", {"payload": 0.5}
    yield "payload 1 kg", {"payload": 1.0}
    yield "push 5 N along x", {"disturbance": WrenchPulse((5.0, 0, 0), start=0.0, duration=forever)}
    yield "push 5 N down", {"disturbance": WrenchPulse((0, 0, -5.0), start=0.0, duration=forever)}
    for axis, name in ((0, "x"), (1, "y"), (2, "z")):
        tau = [0.0, 0.0, 0.0]
        tau[axis] = 10.0
        pulse = WrenchPulse((0.0, 0.0, 0.0), tuple(tau), start=1.0, duration=0.1)
        yield f"pulse 10 N m about {name}", {"disturbance": pulse}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", default=str(EMBEDDED))
    ap.add_argument("--starts", type=int, default=10, help="perturbed starts per case")
    ap.add_argument("--duration", type=float, default=20.0, help="seconds per rollout")
    ap.add_argument("--far", type=int, default=8, help="starts 170-180 deg from the goal")
    args = ap.parse_args(argv)
    if args.starts < 0 or not (math.isfinite(args.duration) and args.duration > 0):
        ap.error("--starts must be >= 0 and --duration > 0")
    from diagrams.rollout import RolloutRunner

    print(f"model {args.model}; {args.starts} starts (+-10 cm, +-30 deg) and the nominal one")
    head = (
        f"{'case':26s} {'converged':>9s} {'worst mm':>9s} {'worst deg':>9s} "
        f"{'min margin rad':>14s} {'path dev mm/deg':>16s}"
    )
    print(head)
    print("-" * len(head))
    total = crossings = 0
    for name, options in cases():
        runner = RolloutRunner(args.model, **options)
        results = [runner.run(duration=args.duration)]
        for seed in range(args.starts):
            try:
                results.append(
                    runner.run(duration=args.duration, seed=seed, perturb_pose=(0.10, 30.0))
                )
            except ValueError:  # a start out of reach
                continue
        conv = sum(r.converged for r in results)
        mm = max(1e3 * r.final_position_error for r in results)
        deg = max(r.final_orientation_error for r in results)
        margin = min(r.min_joint_margin for r in results)
        dev = max(1e3 * r.path_deviation for r in results)
        dev_deg = max(r.path_deviation_deg for r in results)
        total += len(results)
        crossings += sum(r.min_joint_margin < 0 for r in results)
        print(
            f"{name:26s} {conv:>4d}/{len(results):<4d} {mm:9.3f} {deg:9.3f} {margin:14.3f} "
            f"{dev:8.1f}/{dev_deg:<7.2f}",
            flush=True,
        )
    far, skipped = far_starts(RolloutRunner(args.model), args.far, args.duration)
    if far:
        conv = sum(r.converged for r in far)
        mm = max(1e3 * r.final_position_error for r in far)
        deg = max(r.final_orientation_error for r in far)
        margin = min(r.min_joint_margin for r in far)
        print(
            f"{'start 170-180 deg off':26s} {conv:>4d}/{len(far):<4d} {mm:9.3f} {deg:9.3f} "
            f"{margin:14.3f}   ({skipped} unreachable start(s) skipped)"
        )
        total += len(far)
        crossings += sum(r.min_joint_margin < 0 for r in far)
    print(f"{total} rollouts, {crossings} past a joint limit")
    return 0


def far_starts(runner, n: int, duration: float):
    """``n`` rollouts from the goal's position turned by 170-180 deg about a random axis
    (seeded 0, 1, ...), and how many drawn starts were out of reach."""
    import numpy as np
    from pydrake.common.eigen_geometry import AngleAxis
    from pydrake.math import RigidTransform, RotationMatrix

    goal = runner.goal_pose()
    results, skipped, seed = [], 0, 0
    while len(results) < n and seed < 20 * max(n, 1):
        rng = np.random.default_rng(seed)
        seed += 1
        axis = rng.normal(size=3)
        turn = AngleAxis(math.radians(rng.uniform(170.0, 180.0)), axis / np.linalg.norm(axis))
        X = RigidTransform(RotationMatrix(turn).multiply(goal.rotation()), goal.translation())
        try:
            results.append(runner.run(X_WE0=X, q0=runner.goal_q, duration=duration))
        except ValueError:
            skipped += 1
    return results, skipped


if __name__ == "__main__":
    raise SystemExit(run_main(main))
