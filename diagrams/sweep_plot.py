"""The robot sweep's picture (`plot_sweep`): final errors, convergence times and start
positions by outcome, from the rows of `diagrams.robot_sweep.robot_sweep`."""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from diagrams.robot_sweep import ERROR, KINDS, UNREACHABLE, is_reachable, meets_target
from diagrams.rollout import CONVERGED_ANGLE_DEG, CONVERGED_POSITION
from snmode_drake.fileio import write_atomic

#: outcome -> (colour, marker) of the start-position views
_OUTCOMES = {
    "converged": ("tab:green", "o"),
    "not converged": ("tab:red", "o"),
    "stuck": ("tab:orange", "s"),
    "diverged": ("tab:purple", "D"),
    ERROR: ("black", "*"),
    UNREACHABLE: ("0.6", "x"),
}


def plot_sweep(rows: Sequence[dict], path, *, goal=None, nominal=None, title: str = "") -> Path:
    """Draw the sweep to ``path`` (PNG, written atomically): the final errors of the reachable
    rollouts (position in mm against orientation in deg, log scales, the 2 mm / 1 deg box
    shaded; zeros drawn at the axis floor), the histogram of convergence times by kind, and the
    TCP start positions seen from above (x-y) and from the side (x-z), coloured by outcome,
    with the goal (``goal``, ``[p, q]``) and the nominal start (``nominal``, ``[p, q]``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    reach = [r for r in rows if is_reachable(r)]
    fig, axes = plt.subplots(2, 2, figsize=(12, 9.5), constrained_layout=True)
    ax = axes[0, 0]
    floor_mm, floor_deg = 1e-4, 1e-4
    box_mm, box_deg = 1e3 * CONVERGED_POSITION, CONVERGED_ANGLE_DEG
    ax.fill_between([floor_mm, box_mm], floor_deg, box_deg, color="tab:green", alpha=0.12)
    ax.axvline(box_mm, color="tab:green", ls=":", lw=1)
    ax.axhline(box_deg, color="tab:green", ls=":", lw=1)
    for kind, marker in zip(KINDS, ("o", "^"), strict=True):
        rs = [r for r in reach if r["kind"] == kind]
        if not rs:
            continue
        mm = np.maximum([1e3 * r["final_position_error_m"] for r in rs], floor_mm)
        dg = np.maximum([r["final_orientation_error_deg"] for r in rs], floor_deg)
        colours = ["tab:green" if meets_target(r) else "tab:red" for r in rs]
        ax.scatter(mm, dg, c=colours, marker=marker, s=28, alpha=0.8, label=f"{kind} starts")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("final position error (mm)")
    ax.set_ylabel("final orientation error (deg)")
    ax.set_title(f"final errors ({len(reach)} reachable rollouts; box: 2 mm, 1 deg)")
    if reach:
        ax.legend(loc="upper left", fontsize=8)

    ax = axes[0, 1]
    times = {k: [r["convergence_time_s"] for r in reach if r["kind"] == k] for k in KINDS}
    times = {k: [t for t in v if t is not None] for k, v in times.items()}
    data = [v for v in times.values() if v]
    if data:
        ax.hist(data, bins=20, stacked=True, label=[k for k, v in times.items() if v])
        ax.legend(fontsize=8)
    ax.set_xlabel("convergence time (s)")
    ax.set_ylabel("rollouts")
    n_conv = sum(len(v) for v in times.values())
    ax.set_title(f"convergence time ({n_conv} rollouts; errors stay within 2 mm, 1 deg)")

    views = ((0, 1, "x-y (from above)"), (0, 2, "x-z (side)"))
    for ax, (i, j, name) in zip(axes[1], views, strict=True):
        for outcome, (colour, marker) in _OUTCOMES.items():
            ps = [r["start_pose"] for r in rows if r["status"] == outcome and r.get("start_pose")]
            if ps:
                ps = np.asarray(ps)
                label = f"{outcome} ({len(ps)})"
                ax.scatter(ps[:, i], ps[:, j], c=colour, marker=marker, s=24, label=label)
        if nominal is not None:
            ax.scatter(nominal[i], nominal[j], c="tab:blue", marker="P", s=120, label="nominal")
        if goal is not None:
            ax.scatter(goal[i], goal[j], c="gold", edgecolors="k", marker="*", s=220, label="goal")
        ax.set_xlabel("xyz"[i] + " (m)")
        ax.set_ylabel("xyz"[j] + " (m)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"TCP start positions, {name}")
        ax.legend(fontsize=7, loc="best")
    if title:
        fig.suptitle(title)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return write_atomic(path, buf.getvalue())


# --- the command --------------------------------------------------------------------------------
