"""The equilibrium issue: the Manek-Kolter field against sNMODE, trained on the same data.

    python experiments/equilibrium.py [--dataset rlasa-s3:GShape] [--seeds 0,1,2,3,4]
                                      [--max-time 60]

Manek & Kolter (2019) project an unconstrained base field ``g(x) = proj_x(h(x))``; at ``x_e``,
``grad V = 0`` and the projection is undefined, so ``f(x_e) = g(x_e) != 0`` in general: the
goal is not an equilibrium and solutions near it are pushed away and pulled back (the paper's
figure "numerical-issues"). sNMODE's ``g(x) = proj_x(h(x) - h(x_e))`` fixes ``f(x_e) = 0``.

For each seed and variant, the same three-stage training runs (same data, config and seed) and
records every 25 steps of stage 3 the norm ``|f(x_e)|`` (in tangent units per second); the
trained model gives the RMSE and the distance to ``x_e`` of solutions started within 0.05 rad
of it, over 10 s. Training runs that stop on non-finite losses are counted. Writes
``results/equilibrium.json`` and ``results/equilibrium.png``.
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"


def run(args) -> dict:
    import torch

    from snmode_drake.evaluate import load_dataset
    from snmode_drake.solvers import odeint
    from training.commands import git_commit, machine
    from training.config import default_config
    from training.trainer import Trainer

    ds = load_dataset(args.dataset)
    m = ds.manifold
    rng = np.random.default_rng(0)
    starts = m.exp(
        np.broadcast_to(ds.goal, (8, *m.point_shape)),
        m.random_tangent(np.broadcast_to(ds.goal, (8, *m.point_shape)).copy(), rng=rng),
    )
    # rescale the start offsets to 0.05 (geodesic) from the goal
    v = m.log(np.broadcast_to(ds.goal, starts.shape), starts)
    v = (
        0.05
        * v
        / np.linalg.norm(v.reshape(len(v), -1), axis=1).reshape(-1, *[1] * len(m.point_shape))
    )
    starts = m.exp(np.broadcast_to(ds.goal, starts.shape), v)
    t_near = np.linspace(0.0, 10.0, 1001)
    out = {"runs": [], "near_goal": {}}
    for variant in ("snmode", "manek_kolter"):
        for seed in [int(s) for s in args.seeds.split(",")]:
            cfg = default_config(m)
            cfg = cfg.replace(
                model=cfg.model.__class__(
                    **{**cfg.model.to_dict(), "manek_kolter": variant == "manek_kolter"}
                )
            )
            trace = []
            tr = Trainer(ds, cfg, seed=seed, max_time=args.max_time, progress=False)
            xe = tr.model.x_e

            def on_step(row, tr=tr, trace=trace, xe=xe):
                if row["stage"] == "shoot_f" and row["step"] % 25 == 0:
                    with torch.no_grad():
                        fe = tr.model.f(xe[None])[0]
                    trace.append((row["elapsed"], float(torch.linalg.norm(fe))))

            tr.on_step = on_step
            res = tr.run()
            with torch.no_grad():
                fe = float(torch.linalg.norm(res.model.f(xe[None])[0]))
                sol = odeint(
                    res.model.field("f"),
                    torch.as_tensor(starts),
                    torch.as_tensor(t_near),
                    m,
                    solver=cfg.solver,
                    method=cfg.method,
                    x_ref=xe,
                    check=False,
                )
                dist = m.dist(sol, xe.expand_as(sol)).numpy()  # (T, 8)
            out["runs"].append(
                {
                    "variant": variant,
                    "seed": seed,
                    "rmse": res.rmse,
                    "f_at_goal": fe,
                    "f_at_goal_trace": trace,
                    "final_distance_near_goal": float(dist[-1].max()),
                    "diverged": res.diverged,
                    "nonfinite_steps": res.nonfinite_steps,
                    "time_s": res.elapsed,
                }
            )
            if seed == int(args.seeds.split(",")[0]):
                out["near_goal"][variant] = dist.tolist()
            print(
                f"{variant} seed {seed}: RMSE {res.rmse:.4g}, |f(x_e)| {fe:.3g}, distance after "
                f"10 s from 0.05: {dist[-1].max():.3g}, diverged: {bool(res.diverged)}",
                flush=True,
            )
    summary = {}
    for variant in ("snmode", "manek_kolter"):
        rs = [r for r in out["runs"] if r["variant"] == variant]
        summary[variant] = {
            "runs": len(rs),
            "median_rmse": float(np.median([r["rmse"] for r in rs])),
            "max_f_at_goal": float(max(r["f_at_goal"] for r in rs)),
            "max_f_at_goal_during_training": float(
                max((v for r in rs for _, v in r["f_at_goal_trace"]), default=0.0)
            ),
            "max_final_distance_near_goal": float(max(r["final_distance_near_goal"] for r in rs)),
            "aborted_nonfinite": int(sum(bool(r["diverged"]) for r in rs)),
            "nonfinite_steps": int(sum(r["nonfinite_steps"] for r in rs)),
        }
    out["summary"] = summary
    out["t_near"] = t_near.tolist()
    out["dataset"] = args.dataset
    out["command"] = " ".join(["python", "experiments/equilibrium.py", *sys.argv[1:]])
    out["commit"] = git_commit()
    out["machine"] = machine()
    out["date"] = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    out["figures"] = ["equilibrium.png"]
    return out


def figure(data: dict) -> Path:
    from matplotlib.figure import Figure

    from snmode_drake.datasets.plot import save_figure

    t = np.asarray(data["t_near"])
    fig = Figure(figsize=(10, 3.6), dpi=130)
    axes = [fig.add_subplot(1, 3, i + 1) for i in range(3)]
    for ax, variant, title in (
        (axes[0], "snmode", "sNMODE"),
        (axes[1], "manek_kolter", "Manek-Kolter"),
    ):
        d = np.asarray(data["near_goal"][variant])
        ax.semilogy(t, np.maximum(d, 1e-16), lw=0.8)
        ax.set_title(f"{title}: solutions from 0.05 of x_e", fontsize=9)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("d(x(t), x_e)")
    for variant, color in (("snmode", "tab:blue"), ("manek_kolter", "tab:red")):
        for r in data["runs"]:
            if r["variant"] == variant and r["f_at_goal_trace"]:
                tt, v = zip(*r["f_at_goal_trace"], strict=True)
                axes[2].semilogy(tt, np.maximum(v, 1e-17), color=color, lw=0.8)
        axes[2].plot([], [], color=color, label=variant)
    axes[2].set_title("|f(x_e)| during stage 3", fontsize=9)
    axes[2].set_xlabel("training time (s)")
    axes[2].legend(fontsize=7)
    fig.suptitle(f"The equilibrium issue on {data['dataset']}", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, RESULTS / "equilibrium.png")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--dataset", default="rlasa-s3:GShape")
    ap.add_argument("--seeds", default="0,1,2,3,4")
    ap.add_argument("--max-time", type=float, default=60.0)
    args = ap.parse_args(argv)
    data = run(args)
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "equilibrium.json").write_text(json.dumps(data, indent=1))
    print(f"wrote {RESULTS / 'equilibrium.json'} and {figure(data)}")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    raise SystemExit(main())
