"""Speed and tracking of the closed loop (diagrams/builder.py, diagrams/rollout.py).

Time per 5-s rollout and the real-time factor (simulated seconds per wall-clock second; target
>= 10x on the project's 2-core machine), for the default loop and for the settings that trade
fidelity for speed; then how closely the arm follows the model's own Exp-Euler solution (a
perfect kinematic robot) with each controller, with and without the velocity feed-forward.

The model is an untrained default-size R3xS3 sNMODE (stable by construction) with its goal near
the ready pose; rollouts start from seeded pose perturbations (3 cm, 8 deg). One
`RolloutRunner` per setting, reused across the rollouts (context reset + Initialize). Wall
times are the median of ``--reps`` rollouts; CPU time (``time.process_time``) is printed beside
them because other jobs share the machine: where wall > CPU the process waited for a core.

    python benchmarks/closed_loop_speed.py [--reps 5] [--profile]
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import statistics
import tempfile
import time

import numpy as np

from diagrams.panda import Q_READY
from diagrams.rollout import RolloutRunner

DURATION = 5.0
Q_GOAL = Q_READY + np.array([0.1, 0.1, 0.0, 0.15, 0.0, -0.1, 0.0])
#: the fastest settings measured: plant at 500 Hz, control at 50 Hz
FAST = {"time_step": 2e-3, "control_period": 0.02}
SETTINGS = [
    ("default: plant 1 ms, control 10 ms, inverse dynamics", {}),
    ("  + V and goal error logged in the diagram", {"log_snmode": True}),
    ("  control 20 ms", {"control_period": 0.02}),
    ("  plant 2 ms", {"time_step": 2e-3}),
    ("  plant 2 ms, control 20 ms", FAST),
    ("  PD in the plant (SAP, lagged)", {"controller": "pd"}),
    ("  mesh collision geometry", {"collision": "mesh"}),
    ("  shelving scene (illustration only)", {"scene": "shelving"}),
]
TRACKING = [
    ("inverse dynamics, kp 100, kd 20, feed-forward", {}),
    ("inverse dynamics, no feed-forward", {"feedforward": False}),
    ("inverse dynamics, kp 400, kd 40, feed-forward", {"gains": (400.0, 40.0)}),
    ("PD in the plant (600..50 N m/rad), feed-forward", {"controller": "pd"}),
    ("PD in the plant, no feed-forward", {"controller": "pd", "feedforward": False}),
    ("inverse dynamics, plant 2 ms, control 20 ms", FAST),
]


def make_model(folder: str) -> str:
    """An untrained default-size R3xS3 sNMODE with its goal at the TCP pose of `Q_GOAL`."""
    from pydrake.multibody.plant import MultibodyPlant

    from diagrams.panda import add_panda
    from snmode_drake.nmode import SNMODE, SNMODEConfig

    plant = MultibodyPlant(0.0)
    panda = add_panda(plant, collision="primitive")
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, Q_GOAL)
    X = panda.ee_frame.CalcPoseInWorld(ctx)
    x_e = np.concatenate([X.translation(), X.rotation().ToQuaternion().wxyz()])
    return str(
        SNMODE("R3xS3", x_e, SNMODEConfig(alpha=2.0, eps=0.05), seed=0).save(
            os.path.join(folder, "model.npz")
        )
    )


def timed(runner: RolloutRunner, reps: int) -> dict:
    runner.run(q0=Q_GOAL, duration=0.5, perturb_pose=(0.03, 8.0), seed=99)  # warm-up
    walls, cpus, results = [], [], []
    for seed in range(reps):
        c0 = time.process_time()
        r = runner.run(q0=Q_GOAL, duration=DURATION, perturb_pose=(0.03, 8.0), seed=seed)
        cpus.append(time.process_time() - c0)
        walls.append(r.wall_time)
        results.append(r)
    wall, cpu = statistics.median(walls), statistics.median(cpus)
    return {
        "wall": wall,
        "cpu": cpu,
        "rtf": DURATION / wall,
        "rtf_cpu": DURATION / cpu,
        "converged": sum(r.converged for r in results),
        "final_mm": max(1e3 * r.final_position_error for r in results),
    }


def euler_deviation(runner: RolloutRunner, seed: int, duration: float = 2.0):
    """Max deviation (mm, deg) of the measured TCP from the model's Exp-Euler solution at the
    control period started at the same pose, and the rollout."""
    r = runner.run(q0=Q_GOAL, duration=duration, perturb_pose=(0.03, 8.0), seed=seed)
    model, dt = runner.model, runner.loop.control_period
    x = model.align(r.poses[0])
    euler = [x]
    for _ in range(len(r.times) - 1):
        x = model.align(model.manifold.exp(x, dt * model.f_single(x)))
        euler.append(x)
    euler = np.array(euler)
    dp = np.linalg.norm(r.poses[:, :3] - euler[:, :3], axis=1)
    dq = 2 * np.arccos(np.clip(np.abs(np.sum(r.poses[:, 3:] * euler[:, 3:], axis=1)), 0, 1))
    return 1e3 * dp.max(), np.degrees(dq.max()), r


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--reps", type=int, default=5, help="rollouts per setting (default 5)")
    ap.add_argument("--profile", action="store_true", help="cProfile one default rollout")
    args = ap.parse_args()
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at start")
    with tempfile.TemporaryDirectory() as d:
        path = make_model(d)
        print(
            f"\ntime per {DURATION:g}-s rollout (median of {args.reps}; real-time factor = "
            f"{DURATION:g} s / time)"
        )
        print(
            f"{'setting':58s} {'wall s':>7s} {'x real':>7s} {'CPU s':>7s} {'x (CPU)':>8s}"
            f"  converged"
        )
        default_runner = None
        for name, options in SETTINGS:
            t0 = time.perf_counter()
            runner = RolloutRunner(path, **options)
            build = time.perf_counter() - t0
            m = timed(runner, args.reps)
            if not options:
                default_runner = runner
            print(
                f"{name:58s} {m['wall']:7.3f} {m['rtf']:7.1f} {m['cpu']:7.3f} "
                f"{m['rtf_cpu']:8.1f}  {m['converged']}/{args.reps} (build {build:.1f} s)"
            )
        print("\ntracking: max deviation from the model's own Exp-Euler solution (2 s, 3 seeds)")
        print(f"{'controller':58s} {'mm':>7s} {'deg':>7s}  final error")
        for name, options in TRACKING:
            runner = RolloutRunner(path, **options)
            devs = [euler_deviation(runner, seed) for seed in range(3)]
            final = max(1e3 * r.final_position_error for *_, r in devs)
            print(
                f"{name:58s} {max(d[0] for d in devs):7.2f} {max(d[1] for d in devs):7.2f}"
                f"  {final:.2f} mm at 2 s"
            )
        a = default_runner.run(q0=Q_GOAL, duration=2.0, perturb_pose=(0.03, 8.0), seed=0)
        b = RolloutRunner(path, **FAST).run(
            q0=Q_GOAL, duration=2.0, perturb_pose=(0.03, 8.0), seed=0
        )
        ta = np.round(a.times / 0.02).astype(int)
        tb = np.round(b.times / 0.02).astype(int)
        common = np.intersect1d(ta, tb)
        pa = a.poses[np.searchsorted(ta, common)]
        pb = b.poses[np.searchsorted(tb, common)]
        diff = np.linalg.norm(pa[:, :3] - pb[:, :3], axis=1)
        print(
            f"plant 2 ms + control 20 ms against the default, same start: TCP paths apart by at "
            f"most {1e3 * diff.max():.2f} mm over 2 s (distance to go at the start "
            f"{1e3 * a.position_error[0]:.1f} mm)"
        )
        if args.profile:
            pr = cProfile.Profile()
            pr.enable()
            default_runner.run(q0=Q_GOAL, duration=DURATION, perturb_pose=(0.03, 8.0), seed=0)
            pr.disable()
            out = io.StringIO()
            pstats.Stats(pr, stream=out).sort_stats("tottime").print_stats(15)
            print("\ncProfile, one default rollout (tottime):\n" + out.getvalue())
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
