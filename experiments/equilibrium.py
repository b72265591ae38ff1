"""The equilibrium issue: the Manek-Kolter field against sNMODE, trained on the same data.

    python experiments/equilibrium.py [--dataset rlasa-s3:GShape] [--seeds 0,1,2,3,4]
                                      [--max-time 60] [--horizon 60]

Manek & Kolter (2019) project an unconstrained base field ``g(x) = proj_x(h(x))``; at ``x_e``,
``grad V = 0`` and the projection is undefined, so ``f(x_e) = g(x_e) != 0`` in general: the
goal is not an equilibrium and solutions near it are pushed away and pulled back (the paper's
figure "numerical-issues"). sNMODE's ``g(x) = proj_x(h(x) - h(x_e))`` fixes ``f(x_e) = 0``.

For each seed and variant, the same three-stage training runs (same data, config and seed) and
records every 25 steps of stage 3 the norm ``|f(x_e)|`` (in tangent units per second); the
trained model gives the RMSE and the distance to ``x_e`` of solutions started within 0.05 rad
of it, at 10 s and at the end of ``--horizon`` (s): a field whose goal is no equilibrium leaves
them at a distance that does not shrink with time, an alpha-stable one brings them to ``x_e``,
however slowly it starts (with ``alpha = 0.1`` the guarantee shrinks ``V`` by ``e`` every 10 s,
and the distance may grow for a while as ``V`` falls). The solutions come from the training
solver and step (Exp, Euler, the data's time step), and again from the runtime's
error-controlled RK4 of ``snmode sweep`` (`snmode_drake.analysis.field_sweep.field_sweep`, at most
``--max-steps`` step attempts per start) on the saved model
(``results/models/equilibrium-<variant>-s<seed>.npz``), each start until it is within ``1e-3``
of ``x_e`` (converged), reaches ``--horizon`` or spends its steps: a fixed step can stall in, or
chatter through, a stiff layer of the field (`snmode_drake.analysis.field_sweep`), and the two
integrations differ there. Training
runs that stop on non-finite losses are counted. Writes ``results/equilibrium.json`` and
``results/equilibrium.png`` (the solutions of every seed; the first seed's in colour).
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

    from experiments.lasa import repo_relative
    from snmode_drake.analysis.field_sweep import field_sweep
    from snmode_drake.datasets import load_dataset
    from snmode_drake.runtime import load_model
    from snmode_drake.scripting import git_commit, machine
    from snmode_drake.solvers import odeint
    from training.config import default_config, for_dataset
    from training.run import save_result
    from training.trainer import Trainer

    git_commit()  # the tree as the run starts (see git_commit)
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
    command = " ".join(["python", "experiments/equilibrium.py", *sys.argv[1:]])
    t_near = np.linspace(0.0, args.horizon, int(round(100 * args.horizon)) + 1)
    i10 = int(np.argmin(np.abs(t_near - min(10.0, args.horizon))))
    keep = slice(None, None, 10)  # the stored curves: every 10th sample
    out = {"runs": []}
    for variant in ("snmode", "manek_kolter"):
        for seed in [int(s) for s in args.seeds.split(",")]:
            cfg = for_dataset(default_config(m), ds)  # stride 0: from the demos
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
            # the same starts with the runtime's error-controlled RK4 (snmode sweep): the
            # training solver's fixed step can stall where the field is stiff
            path = Path(args.models) / f"equilibrium-{variant}-s{seed}.npz"
            path.parent.mkdir(parents=True, exist_ok=True)
            save_result(path, ds, cfg, res, command, seed=seed, max_time=args.max_time)
            sweep = field_sweep(
                load_model(path, allow_unstable=True),
                starts=starts,
                duration=args.horizon,
                max_steps=args.max_steps,
            )
            adaptive = np.where(np.isfinite(sweep.final_distance), sweep.final_distance, np.inf)
            out["runs"].append(
                {
                    "variant": variant,
                    "seed": seed,
                    "rmse": res.rmse,
                    "f_at_goal": fe,
                    "f_at_goal_trace": trace,
                    "distance_near_goal_10s": float(dist[i10].max()),
                    "final_distance_near_goal": float(dist[-1].max()),
                    "near_goal": dist[keep].tolist(),
                    "adaptive_final_distance_near_goal": float(adaptive.max()),
                    "adaptive_final_time": sweep.final_time.tolist(),
                    "adaptive_converged": int(sweep.converged.sum()),
                    "adaptive_ended": sweep.status.tolist(),
                    "model": repo_relative(path),
                    "diverged": res.diverged,
                    "nonfinite_steps": res.nonfinite_steps,
                    "time_s": res.elapsed,
                }
            )
            print(
                f"{variant} seed {seed}: RMSE {res.rmse:.4g}, |f(x_e)| {fe:.3g}, largest distance "
                f"of the starts 0.05 from x_e after {t_near[i10]:g} s: {dist[i10].max():.3g}, "
                f"after {args.horizon:g} s: {dist[-1].max():.3g}; adaptive RK4: "
                f"{int(sweep.converged.sum())}/{len(starts)} within {sweep.settings['tol']:g}, "
                f"{int(np.sum(sweep.status == 'step budget'))} out of steps, largest final "
                f"distance {adaptive.max():.3g}; diverged: {bool(res.diverged)}",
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
            f"max_distance_near_goal_at_{t_near[i10]:g}s": float(
                max(r["distance_near_goal_10s"] for r in rs)
            ),
            f"max_distance_near_goal_at_{args.horizon:g}s": float(
                max(r["final_distance_near_goal"] for r in rs)
            ),
            "adaptive_starts": int(sum(len(r["adaptive_ended"]) for r in rs)),
            "adaptive_converged": int(sum(r["adaptive_converged"] for r in rs)),
            "adaptive_out_of_steps": int(
                sum(e == "step budget" for r in rs for e in r["adaptive_ended"])
            ),
            "adaptive_max_final_distance": float(
                max(r["adaptive_final_distance_near_goal"] for r in rs)
            ),
            "aborted_nonfinite": int(sum(bool(r["diverged"]) for r in rs)),
            "nonfinite_steps": int(sum(r["nonfinite_steps"] for r in rs)),
        }
    out["summary"] = summary
    out["t_near"] = t_near[keep].tolist()
    out["horizon_s"] = args.horizon
    out["dataset"] = args.dataset
    out["command"] = command
    out["commit"] = git_commit()
    out["machine"] = machine()
    out["date"] = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    return out


def figure(data: dict, out: Path) -> Path:
    from matplotlib.figure import Figure

    from snmode_drake.datasets.plot import save_figure

    t = np.asarray(data["t_near"])
    first = data["runs"][0]["seed"]
    fig = Figure(figsize=(10, 3.6), dpi=130)
    axes = [fig.add_subplot(1, 3, i + 1) for i in range(3)]
    for ax, variant, title in (
        (axes[0], "snmode", "sNMODE"),
        (axes[1], "manek_kolter", "Manek-Kolter"),
    ):
        for r in data["runs"]:
            if r["variant"] == variant and r["seed"] != first:
                ax.semilogy(t, np.maximum(np.asarray(r["near_goal"]), 1e-16), color="0.75", lw=0.5)
        for r in data["runs"]:
            if r["variant"] == variant and r["seed"] == first:
                ax.semilogy(t, np.maximum(np.asarray(r["near_goal"]), 1e-16), lw=0.8)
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
    return save_figure(fig, out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--dataset", default="rlasa-s3:GShape")
    ap.add_argument("--seeds", default="0,1,2,3,4")
    ap.add_argument("--max-time", type=float, default=60.0, help="training budget per model (s)")
    ap.add_argument("--horizon", type=float, default=60.0, help="seconds of the solutions near x_e")
    ap.add_argument(
        "--max-steps", type=int, default=20_000, help="adaptive step attempts per start"
    )
    ap.add_argument(
        "--out",
        default=str(RESULTS / "equilibrium.json"),
        help="JSON; the figure goes beside it (.png)",
    )
    ap.add_argument("--models", default=str(RESULTS / "models"), help="model folder")
    args = ap.parse_args(argv)
    if not args.horizon > 0:
        ap.error(f"--horizon: must be > 0, got {args.horizon}")
    if args.max_steps < 1:
        ap.error(f"--max-steps: must be >= 1, got {args.max_steps}")
    out = Path(args.out)
    from snmode_drake.fileio import write_atomic

    data = run(args)
    data["figures"] = [out.with_suffix(".png").name]
    out.parent.mkdir(parents=True, exist_ok=True)
    png = figure(data, out.with_suffix(".png"))
    write_atomic(out, json.dumps(data, indent=1))
    print(f"wrote {out} and {png}")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    from snmode_drake.scripting import run_main

    raise SystemExit(run_main(main))
