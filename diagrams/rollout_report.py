"""What one closed-loop rollout did, for a reader: a text summary (`rollout_text`) and a
picture of its logs (`plot_rollout`). Never imports torch."""

from __future__ import annotations

import math


def rollout_text(result, report: dict) -> str:
    """The human-readable summary of a rollout (a `diagrams.rollout.RolloutResult`) for
    ``snmode simulate``: ``report`` gives the model's name (``"model"``) and the picture
    written (``"plot"``, optional)."""
    t_conv = result.convergence_time
    lines = [
        f"{report['model']}: {result.status} ({result.simulated:g} s simulated in "
        f"{result.wall_time:.2f} s, {result.real_time_factor:.1f}x real time)",
        f"  final position error     {1e3 * result.final_position_error:.3f} mm",
        f"  final orientation error  {result.final_orientation_error:.3f} deg",
        "  convergence time         "
        + ("not converged" if t_conv is None else f"{t_conv:.2f} s")
        + " (errors stay <= 2 mm and 1 deg)",
        f"  max increase of V        {result.max_V_increase:.3g} (relative "
        f"{result.max_V_increase_relative:.3g}; V {result.V[0]:.3g} -> {result.V[-1]:.3g})",
        f"  min joint-limit margin   {result.min_joint_margin:.3f} rad; per joint "
        + " ".join(f"{m:.2f}" for m in result.joint_margins),
        f"  off the model's own path {1e3 * result.path_deviation:.3g} mm, "
        f"{result.path_deviation_deg:.3g} deg at most (its flow from the same start)",
    ]
    if result.rejected_measurements or result.diff_ik_failures:
        lines.append(
            f"  rejected measurements {result.rejected_measurements}, IK ticks stuck or without "
            f"solution {result.diff_ik_failures}"
        )
    if report.get("plot"):
        lines.append(f"  plot: {report['plot']}")
    return "\n".join(lines)


def plot_rollout(result, path, title: str = "") -> None:
    """Draw a rollout's logs to ``path`` (PNG): position and orientation error against time,
    ``V`` against time (log scale), and each joint's position with its limits."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from diagrams.panda import JOINT_NAMES

    t = result.times
    lower, upper = result.q_lower, result.q_upper
    fig = plt.figure(figsize=(13, 8.5), constrained_layout=True)
    grid = fig.add_gridspec(3, 4)
    ax = fig.add_subplot(grid[0, :2])
    ax.plot(t, 1e3 * result.position_error, color="tab:blue")
    ax.axhline(2.0, color="tab:blue", ls=":", lw=1)
    ax.set_yscale("log")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("position error (mm)", color="tab:blue")
    ax2 = ax.twinx()
    ax2.plot(t, result.angle_error, color="tab:red")
    ax2.axhline(1.0, color="tab:red", ls=":", lw=1)
    ax2.set_yscale("log")
    ax2.set_ylabel("orientation error (deg)", color="tab:red")
    if result.convergence_time is not None:
        ax.axvline(result.convergence_time, color="k", ls="--", lw=1)
    ax.set_title("error to the goal (dotted: 2 mm, 1 deg; dashed: converged)")
    ax = fig.add_subplot(grid[0, 2:])
    V = result.V
    ax.plot(t, V, color="tab:green")
    if len(V) and math.isfinite(float(V[0])):
        bound = V[0] * np.exp(-result.alpha * (t - t[0]))
        ax.plot(t, bound, color="0.5", ls=":", lw=1, label="V(0) exp(-alpha t)")
        ax.legend(loc="upper right", fontsize=8)
    ax.set_yscale("log")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("V")
    ax.set_title(f"Lyapunov function (max increase {result.max_V_increase:.2g})")
    for j in range(result.q.shape[1]):
        ax = fig.add_subplot(grid[1 + j // 4, j % 4])
        ax.plot(t, result.q[:, j], color="tab:purple")
        for lim in (lower[j], upper[j]):
            ax.axhline(lim, color="k", ls="--", lw=1)
        pad = 0.05 * (upper[j] - lower[j])
        ax.set_ylim(lower[j] - pad, upper[j] + pad)
        ax.set_title(f"{JOINT_NAMES[j]} (margin {result.joint_margins[j]:.2f} rad)", fontsize=9)
        ax.set_xlabel("t (s)", fontsize=8)
        ax.set_ylabel("rad", fontsize=8)
    ax = fig.add_subplot(grid[2, 3])
    ax.axis("off")
    ax.text(
        0.0,
        0.9,
        "\n".join(
            [
                f"status: {result.status}",
                f"final error {1e3 * result.final_position_error:.2f} mm, "
                f"{result.final_orientation_error:.2f} deg",
                "converged at "
                + ("-" if result.convergence_time is None else f"{result.convergence_time:.2f} s"),
                f"min joint margin {result.min_joint_margin:.3f} rad",
                f"{result.real_time_factor:.1f}x real time",
            ]
        ),
        va="top",
        fontsize=9,
    )
    if title:
        fig.suptitle(title)
    fig.savefig(path, dpi=100)
    plt.close(fig)
