"""Handlers of ``snmode simulate`` and ``snmode record`` (registered in `snmode_drake.cli`).

- `run_simulate`: one closed-loop rollout (`diagrams.rollout`) from a perturbed start; prints
  the final position and orientation errors, the convergence time, the largest increase of
  ``V`` and the joint-limit margins (or JSON), and with ``--plot`` draws the logs. Exit status
  0 when the rollout converged, 1 when it did not (or stopped: IK stuck, diverged), 2 on bad
  input.
- `run_record`: the shelving scene's motion recorded with Drake's Meshcat into one
  self-contained HTML file (``StartRecording`` / ``StopRecording`` / ``PublishRecording``, then
  ``StaticHtml()``), with the camera on the robot, the shelf and the book; ``--screenshot``
  renders it to PNG with headless Chromium (`find_chromium`), skipped with a message when no
  Chromium is installed. Exit status 0, 2 on bad input or a failed write.

Both import drake lazily (the CLI's ``--help`` stays fast) and never import torch.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from snmode_drake.fileio import write_atomic

#: camera for recordings and screenshots (m, world frame): in front of the shelf's opening (-y),
#: to the robot's right, looking at the middle of robot, table and shelf
CAMERA_POSITION = (0.8, -1.2, 0.7)
CAMERA_TARGET = (0.3, 0.05, 0.2)
#: Chromium flags that render Meshcat's WebGL headless on a CPU (DESIGN.md §8)
CHROMIUM_FLAGS = (
    "--headless=new",
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--hide-scrollbars",
)
#: the page's virtual time when the picture is taken (ms): the recording plays from its start,
#: so this is the time of the motion shown (the end, for a recording shorter than this)
SCREENSHOT_AT_MS = 15000
CHROMIUM_ENV = "SNMODE_CHROMIUM"
SCREENSHOT_SIZE = (1280, 800)
SCREENSHOT_TIMEOUT = 180.0


# --- simulate ---------------------------------------------------------------------------------
def run_simulate(args: argparse.Namespace) -> int:
    """``snmode simulate MODEL [--perturb-joints RAD] [--perturb-pose M DEG] [--duration S]
    [--seed N] [--scene empty|shelving] [--plot FILE.png] [--json]``."""
    from diagrams.rollout import simulate_rollout

    perturb_pose = tuple(args.perturb_pose) if args.perturb_pose is not None else (0.0, 0.0)
    payload = getattr(args, "payload", 0.0) or 0.0
    try:
        if args.plot is not None:
            _check_out(args.plot, ".png", "--plot", args)
        result = simulate_rollout(
            args.model,
            duration=args.duration,
            seed=args.seed,
            perturb_joints=args.perturb_joints,
            perturb_pose=perturb_pose,
            scene=args.scene,
            payload=payload,
        )
    except (ValueError, RuntimeError) as e:
        print(f"snmode simulate: {e}", file=sys.stderr)
        return 2
    report = {"model": str(args.model), "scene": args.scene, "seed": args.seed}
    if payload:
        report["payload_kg"] = payload
    report.update(result.summary())
    if args.plot is not None:
        try:
            plot_rollout(result, args.plot, title=f"{Path(args.model).name} ({args.scene})")
        except (OSError, ValueError) as e:
            print(f"snmode simulate: --plot: {e}", file=sys.stderr)
            return 2
        report["plot"] = str(args.plot)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(format_report(result, report))
    return 0 if result.converged else 1


def format_report(result, report: dict) -> str:
    """The human-readable summary of a rollout (`run_simulate`)."""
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


# --- record -----------------------------------------------------------------------------------
def run_record(args: argparse.Namespace) -> int:
    """``snmode record MODEL --out FILE.html [--screenshot FILE.png] [--duration S]``."""
    from diagrams.demo import RECORD_DURATION

    duration = getattr(args, "duration", RECORD_DURATION)
    try:
        _check_out(args.out, ".html", "--out", args)
        if args.screenshot is not None:
            _check_out(args.screenshot, ".png", "--screenshot", args)
        info = record_html(args.model, args.out, duration=duration)
    except (ValueError, RuntimeError, OSError) as e:
        print(f"snmode record: {e}", file=sys.stderr)
        return 2
    result = info["result"]
    print(
        f"wrote {args.out} ({info['bytes'] / 2**20:.1f} MiB, {result.simulated:g} s of motion, "
        f"{result.status}: final error {1e3 * result.final_position_error:.2f} mm, "
        f"{result.final_orientation_error:.2f} deg)"
    )
    if args.screenshot is not None:
        chromium = find_chromium()
        if chromium is None:
            print(
                "snmode record: --screenshot skipped: no Chromium found (install the Debian "
                f"package chromium, or set {CHROMIUM_ENV} to a Chromium binary)",
                file=sys.stderr,
            )
            return 0
        try:
            screenshot(args.out, args.screenshot, chromium=chromium)
        except (RuntimeError, OSError) as e:
            print(f"snmode record: --screenshot: {e}", file=sys.stderr)
            return 2
        print(f"wrote {args.screenshot}")
    return 0


def record_html(model, out, *, duration: float = 8.0, scene: str = "shelving", **run_options):
    """Simulate ``model`` in ``scene`` with Meshcat recording and write the recording to
    ``out`` as one self-contained HTML file (written atomically). ``run_options`` go to
    `RolloutRunner.run` (``q0``, ``seed``, ``perturb_pose``, ...). Returns ``{"result",
    "bytes"}``."""
    from pydrake.geometry import Meshcat

    from diagrams.rollout import RolloutRunner

    meshcat = Meshcat()
    try:
        runner = RolloutRunner(model, scene=scene, meshcat=meshcat)
        visualizer = runner.loop.visualizer
        visualizer.StartRecording(True)
        result = runner.run(duration=duration, **run_options)
        visualizer.StopRecording()
        visualizer.PublishRecording()
        meshcat.SetProperty("/Grid", "visible", False)
        meshcat.SetCameraPose(list(CAMERA_POSITION), list(CAMERA_TARGET))
        html = meshcat.StaticHtml()
    finally:
        del meshcat
    data = html.encode("utf-8")
    write_atomic(out, data)
    return {"result": result, "bytes": len(data)}


def find_chromium() -> str | None:
    """A Chromium binary: ``$SNMODE_CHROMIUM``, ``/usr/bin/chromium``, or ``chromium`` /
    ``chromium-browser`` / ``google-chrome`` on the PATH; None when there is none."""
    env = os.environ.get(CHROMIUM_ENV, "").strip()
    if env:
        return env if os.access(env, os.X_OK) else None
    if os.access("/usr/bin/chromium", os.X_OK):
        return "/usr/bin/chromium"
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


def screenshot(
    html,
    png,
    *,
    chromium: str | None = None,
    size=SCREENSHOT_SIZE,
    at_ms: int = SCREENSHOT_AT_MS,
) -> None:
    """Render the HTML file ``html`` to ``png`` with headless Chromium (`CHROMIUM_FLAGS`), the
    page's clock run ``at_ms`` virtual milliseconds first (a recording autoplays: its motion
    at that time). RuntimeError when Chromium is missing, fails or writes no picture."""
    chromium = chromium or find_chromium()
    if chromium is None:
        raise RuntimeError("no Chromium found (Debian package chromium)")
    png = Path(png).resolve()
    url = Path(html).resolve().as_uri()
    with tempfile.TemporaryDirectory(prefix="snmode-chromium-") as profile:
        cmd = [
            chromium,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={profile}",
            f"--window-size={size[0]},{size[1]}",
            f"--virtual-time-budget={int(at_ms)}",
            f"--screenshot={png}",
            url,
        ]
        try:
            proc = subprocess.run(
                cmd, capture_output=True, text=True, timeout=SCREENSHOT_TIMEOUT, check=False
            )
        except subprocess.TimeoutExpired:
            raise RuntimeError(f"Chromium took over {SCREENSHOT_TIMEOUT:g} s") from None
    if proc.returncode != 0 or not png.is_file() or png.stat().st_size == 0:
        tail = (proc.stderr or "").strip().splitlines()[-3:]
        raise RuntimeError(f"Chromium (exit {proc.returncode}) wrote no picture: {tail}")


def _check_out(path, suffix: str, option: str, args=None) -> None:
    """`snmode_drake.fileio.check_output` of ``option``'s ``path`` with its ``suffix``; an
    existing file only with ``args.force``."""
    from snmode_drake.fileio import check_output

    check_output(path, option, suffixes=(suffix,), force=bool(getattr(args, "force", False)))
