"""Speed and tracking of the closed loop (diagrams/builder.py, diagrams/rollout.py).

Time per 5-s rollout and the real-time factor (simulated seconds per wall-clock second; target
>= 20x on the project's 2-core machine with the plant at 1 kHz), for the default loop and for
the settings that trade fidelity for speed, and beside them the same plant and controller
holding a constant reference (`constant_reference`: the arm's own simulation, which the loop
should cost at most 1.5x of); then how closely the arm follows the model's own
Exp-Euler solution (a perfect kinematic robot) with each controller, and with an unmodelled
payload.

The model is an untrained default-size R3xS3 sNMODE (stable by construction) with its goal near
the ready pose; rollouts start from seeded pose perturbations (3 cm, 8 deg). One
`RolloutRunner` per setting, reused across the rollouts (context reset + Initialize). Wall
times are the median of ``--reps`` rollouts (``Initialize`` + ``AdvanceTo``, as
`RolloutResult.wall_time`); CPU time (``time.process_time``) is printed beside them, around the
whole `RolloutRunner.run` (start IK and the batch evaluation of ``V`` included), because other
jobs share the machine: where wall > CPU the process waited for a core. ``steps`` is the number
of simulator steps of a 5-s rollout (5000 = one per plant step).

``--compare TREE`` measures the default rollout of another source tree (e.g. the commit before
a change: ``git archive <commit> | tar -x -C /tmp/old``) against this one, alternating fresh
processes (``--rounds``) on the same machine state, and prints both side by side. Only the
public API both trees share is used (`RolloutRunner(model, **options).run(...)`).

OpenBLAS is limited to one thread (``OPENBLAS_NUM_THREADS=1`` unless set): on this loaded
2-core machine its worker threads spin and made the batch evaluation of ``V`` after each
rollout 10x dearer in CPU time (38 ms against 4 ms for 500 poses).

    python benchmarks/closed_loop_speed.py [--reps 5] [--profile] [--compare TREE]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import cProfile  # noqa: E402
import io  # noqa: E402
import json  # noqa: E402
import pstats  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

DURATION = 5.0
#: the goal's joint positions: the ready pose moved a little
Q_GOAL_OFFSET = (0.1, 0.1, 0.0, 0.15, 0.0, -0.1, 0.0)
START = {"perturb_pose": (0.03, 8.0)}
SETTINGS = [
    ("default (plant 1 ms, control 20 ms, no arm collision)", {}),
    ("  control 10 ms", {"control_period": 0.01}),
    ("  + V and goal error logged in the diagram", {"log_snmode": True}),
    ("  arm collision: primitives", {"collision": "primitive"}),
    ("  arm collision: meshes", {"collision": "mesh"}),
    ("  shelving scene (illustration only)", {"scene": "shelving"}),
    ("  PD in the plant (SAP, lagged)", {"controller": "pd"}),
    ("  plant 2 ms (not 1 kHz)", {"time_step": 2e-3}),
]
TRACKING = [
    ("inverse dynamics, kp 400 (wrist 800, 1600), kd 2 sqrt(kp)", {}),
    ("  control 10 ms", {"control_period": 0.01}),
    ("inverse dynamics, kp 100, kd 20", {"gains": (100.0, 20.0)}),
    ("  with an unmodelled 1 kg payload", {"payload": 1.0}),
    ("PD in the plant (600..50 N m/rad)", {"controller": "pd"}),
]
#: run in a fresh process by --compare, with the tree to measure first on sys.path
_CHILD = """
import json, os, sys, time
sys.path.insert(0, sys.argv[1])
import numpy as np
from diagrams.panda import Q_READY
from diagrams.rollout import RolloutRunner
path, reps, options = sys.argv[2], int(sys.argv[3]), json.loads(sys.argv[4])
q0 = Q_READY + np.array(json.loads(sys.argv[5]))
duration = float(sys.argv[6])
runner = RolloutRunner(path, **options)
runner.run(q0=q0, duration=0.5, perturb_pose=(0.03, 8.0), seed=99)
out = []
for seed in range(reps):
    c0 = time.process_time()
    r = runner.run(q0=q0, duration=duration, perturb_pose=(0.03, 8.0), seed=seed)
    out.append({"wall": r.wall_time, "cpu": time.process_time() - c0,
                "steps": runner.simulator.get_num_steps_taken(), "converged": bool(r.converged),
                "final_mm": 1e3 * r.final_position_error})
print(json.dumps(out))
"""


def q_goal() -> np.ndarray:
    from diagrams.panda import Q_READY

    return Q_READY + np.array(Q_GOAL_OFFSET)


def make_model(folder: str) -> str:
    """An untrained default-size R3xS3 sNMODE with its goal at the TCP pose of `q_goal`."""
    from pydrake.multibody.plant import MultibodyPlant

    from diagrams.panda import add_panda
    from snmode_drake.model.snmode import SNMODE, SNMODEConfig

    plant = MultibodyPlant(0.0)
    panda = add_panda(plant, collision="primitive")
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q_goal())
    X = panda.ee_frame.CalcPoseInWorld(ctx)
    x_e = np.concatenate([X.translation(), X.rotation().ToQuaternion().wxyz()])
    return str(
        SNMODE("R3xS3", x_e, SNMODEConfig(alpha=2.0, eps=0.05), seed=0).save(
            os.path.join(folder, "model.npz")
        )
    )


def constant_reference(reps: int) -> dict:
    """The same plant (1 kHz, TAMSI, no geometry) and computed-torque controller (the default
    gains) holding a constant desired state ``[q_goal; 0]``, without the sNMODE and the
    reference: what the loop costs beyond the arm's own simulation. Median wall and CPU time
    of ``reps`` runs of `DURATION` s from ``q_goal`` moved by 0.05 rad per joint."""
    from pydrake.multibody.plant import DiscreteContactApproximation, MultibodyPlant
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from diagrams.builder import ID_KD, ID_KP, computed_torque_controller
    from diagrams.panda import add_panda
    from diagrams.scenario import TIME_STEP

    builder = DiagramBuilder()
    plant = builder.AddSystem(MultibodyPlant(TIME_STEP))
    panda = add_panda(plant, collision="primitive")
    plant.set_discrete_contact_approximation(DiscreteContactApproximation.kTamsi)
    plant.SetUseSampledOutputPorts(False)
    plant.Finalize()
    arm = MultibodyPlant(0.0)
    add_panda(arm, collision="primitive")
    arm.Finalize()
    mi = panda.model_instance
    ctrl = builder.AddSystem(computed_torque_controller(arm, ID_KP, ID_KD))
    hold = builder.AddSystem(ConstantVectorSource(np.concatenate([q_goal(), np.zeros(7)])))
    builder.Connect(plant.get_state_output_port(mi), ctrl.GetInputPort("estimated_state"))
    builder.Connect(hold.get_output_port(), ctrl.GetInputPort("desired_state"))
    builder.Connect(ctrl.GetOutputPort("control"), plant.get_actuation_input_port(mi))
    diagram = builder.Build()
    sim = Simulator(diagram)
    default = sim.get_context().Clone()
    walls, cpus = [], []
    for _ in range(reps + 1):  # the first is a warm-up
        ctx = sim.get_mutable_context()
        ctx.SetTimeStateAndParametersFrom(default)
        plant.SetPositions(plant.GetMyMutableContextFromRoot(ctx), mi, q_goal() + 0.05)
        c0, t0 = time.process_time(), time.perf_counter()
        sim.Initialize()
        sim.AdvanceTo(DURATION)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    wall, cpu = statistics.median(walls[1:]), statistics.median(cpus[1:])
    return {"wall": wall, "cpu": cpu, "rtf": DURATION / wall, "rtf_cpu": DURATION / cpu}


def timed(runner, reps: int) -> dict:
    runner.run(q0=q_goal(), duration=0.5, seed=99, **START)  # warm-up
    walls, cpus, results = [], [], []
    for seed in range(reps):
        c0 = time.process_time()
        r = runner.run(q0=q_goal(), duration=DURATION, seed=seed, **START)
        cpus.append(time.process_time() - c0)
        walls.append(r.wall_time)
        results.append(r)
    wall, cpu = statistics.median(walls), statistics.median(cpus)
    return {
        "wall": wall,
        "cpu": cpu,
        "rtf": DURATION / wall,
        "rtf_cpu": DURATION / cpu,
        "steps": runner.simulator.get_num_steps_taken(),
        "converged": sum(r.converged for r in results),
        "final_mm": max(1e3 * r.final_position_error for r in results),
    }


def euler_deviation(runner, seed: int, duration: float = 2.0):
    """Max deviation (mm, deg) of the measured TCP from the model's Exp-Euler solution at the
    control period started at the same pose, and the rollout."""
    r = runner.run(q0=q_goal(), duration=duration, seed=seed, **START)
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


def compare(tree: str, path: str, reps: int, rounds: int) -> None:
    """The default rollout of ``tree`` against this tree's, in alternating fresh processes."""
    here = str(Path(__file__).resolve().parents[1])
    trees = {"this tree": here, f"{tree}": str(Path(tree).resolve())}
    runs: dict[str, list[dict]] = {k: [] for k in trees}
    for _ in range(rounds):
        for label, root in trees.items():
            env = dict(os.environ, PYTHONPATH=root)
            cmd = [sys.executable, "-c", _CHILD, root, path, str(reps), "{}"]
            cmd += [json.dumps(list(Q_GOAL_OFFSET)), str(DURATION)]
            out = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=root)
            if out.returncode != 0:
                raise SystemExit(f"--compare: {label} failed:\n{out.stderr[-2000:]}")
            runs[label] += json.loads(out.stdout.strip().splitlines()[-1])
    print(
        f"\n--compare: default rollout, {rounds} rounds x {reps} rollouts per tree, alternating "
        "processes (median; real-time factor = 5 s / time)"
    )
    print(f"{'tree':40s} {'wall s':>7s} {'x real':>7s} {'CPU s':>7s} {'x (CPU)':>8s} steps")
    for label, rs in runs.items():
        wall = statistics.median(r["wall"] for r in rs)
        cpu = statistics.median(r["cpu"] for r in rs)
        print(
            f"{label[-40:]:40s} {wall:7.3f} {DURATION / wall:7.1f} {cpu:7.3f} "
            f"{DURATION / cpu:8.1f} {rs[-1]['steps']}  (converged "
            f"{sum(r['converged'] for r in rs)}/{len(rs)})"
        )


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--reps", type=int, default=5, help="rollouts per setting (default 5)")
    ap.add_argument("--profile", action="store_true", help="cProfile one default rollout")
    ap.add_argument("--compare", metavar="TREE", help="also time another source tree")
    ap.add_argument("--rounds", type=int, default=3, help="--compare: rounds (default 3)")
    ap.add_argument("--speed-only", action="store_true", help="skip the tracking section")
    args = ap.parse_args()
    from diagrams.rollout import RolloutRunner

    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at start")
    with tempfile.TemporaryDirectory() as d:
        path = make_model(d)
        if args.compare:
            compare(args.compare, path, args.reps, args.rounds)
        print(
            f"\ntime per {DURATION:g}-s rollout (median of {args.reps}; real-time factor = "
            f"{DURATION:g} s / time)"
        )
        print(
            f"{'setting':55s} {'wall s':>7s} {'x real':>7s} {'CPU s':>7s} {'x (CPU)':>8s}"
            f" {'steps':>5s}  converged"
        )
        default_runner = default_wall = None
        for name, options in SETTINGS:
            t0 = time.perf_counter()
            runner = RolloutRunner(path, **options)
            build = time.perf_counter() - t0
            m = timed(runner, args.reps)
            if not options:
                default_runner, default_wall, default_cpu = runner, m["wall"], m["cpu"]
            print(
                f"{name:55s} {m['wall']:7.3f} {m['rtf']:7.1f} {m['cpu']:7.3f} "
                f"{m['rtf_cpu']:8.1f} {m['steps']:5d}  {m['converged']}/{args.reps} "
                f"(build {build:.1f} s)"
            )
        ref = default_runner.loop.reference
        print(
            f"  default: {ref.closed_form_ticks} of {ref.ticks} reference ticks in closed form "
            "(no limit bound), the rest by Drake's QP"
        )
        c = constant_reference(args.reps)
        print(
            f"{'the plant and controller holding a constant reference':55s} {c['wall']:7.3f} "
            f"{c['rtf']:7.1f} {c['cpu']:7.3f} {c['rtf_cpu']:8.1f}"
        )
        print(
            f"the default loop costs {default_wall / c['wall']:.2f}x (wall), "
            f"{default_cpu / c['cpu']:.2f}x (CPU) the constant-reference run"
        )
        if not args.speed_only:
            print(
                "\ntracking: max deviation from the model's own Exp-Euler solution (2 s, 3 seeds)"
            )
            print(f"{'controller':55s} {'mm':>7s} {'deg':>7s}  final error")
            for name, options in TRACKING:
                runner = RolloutRunner(path, **options)
                devs = [euler_deviation(runner, seed) for seed in range(3)]
                final = max(1e3 * r.final_position_error for *_, r in devs)
                print(
                    f"{name:55s} {max(d[0] for d in devs):7.2f} {max(d[1] for d in devs):7.2f}"
                    f"  {final:.2f} mm at 2 s"
                )
            a = default_runner.run(q0=q_goal(), duration=2.0, seed=0, **START)
            b = RolloutRunner(path, control_period=0.01).run(
                q0=q_goal(), duration=2.0, seed=0, **START
            )
            ta = np.round(a.times / 0.02).astype(int)
            tb = np.round(b.times / 0.02).astype(int)
            common = np.intersect1d(ta, tb)
            pa = a.poses[np.searchsorted(ta, common)]
            pb = b.poses[np.searchsorted(tb, common)]
            diff = np.linalg.norm(pa[:, :3] - pb[:, :3], axis=1)
            print(
                f"control 20 ms against 10 ms, same start: TCP paths apart by at most "
                f"{1e3 * diff.max():.2f} mm over 2 s (distance to go at the start "
                f"{1e3 * a.position_error[0]:.1f} mm)"
            )
        if args.profile:
            pr = cProfile.Profile()
            pr.enable()
            default_runner.run(q0=q_goal(), duration=DURATION, seed=0, **START)
            pr.disable()
            out = io.StringIO()
            pstats.Stats(pr, stream=out).sort_stats("tottime").print_stats(15)
            print("\ncProfile, one default rollout (tottime):\n" + out.getvalue())
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    from snmode_drake.scripting import run_main

    raise SystemExit(run_main(main))
