"""``snmode demo``: the embedded shelving model on the simulated Panda, from start to finish.

    snmode demo [--out DIR] [--model FILE | --train] [--perturbed N] [--seed S]
                [--duration S] [--sweep-starts N] [--no-record] [--screenshot]

The job (`run_demo`, the handler `snmode_drake.cli` calls; ``--train`` trains the model there
first, because this package never imports torch):

1. The model: ``--model FILE``, else the package's embedded `embedded_model_path`
   (``snmode_drake/models/shelving.npz``, trained on the ``shelving`` dataset by the command in
   its provenance). One line names the file, the training command, the dataset and the RMSE.
2. Rollouts on one `RolloutRunner` in the shelving scene (one diagram, one Simulator): the
   nominal one from the first demonstration's start pose (`RolloutRunner.default_start`), then
   ``--perturbed`` ones (`perturbations`): odd-numbered ones move every joint by a uniform
   ``+-JOINT_PERTURBATION`` rad, even-numbered ones move the start's TCP by up to
   ``+-POSE_PERTURBATION[0]`` m per axis and turn it by up to ``POSE_PERTURBATION[1]`` deg
   (solved by IK), each seeded by ``1000 seed + i``. A perturbed start that inverse kinematics
   cannot reach is reported as unreachable and left out of the exit status.
3. A table (`format_table`): final position and orientation errors, convergence time (errors
   stay <= 2 mm and 1 deg), largest increase of ``V`` between samples, smallest joint-limit
   margin, converged, and the shelving task's outcome (`diagrams.task`: the book ends upright
   on the shelf board inside the compartment, and the hand and book never press more than
   `PENETRATION_TOLERANCE` into the table or the shelf; ``ok``, ``start in scene`` for a start
   whose book or hand is already inside the table, or the first failure); then the fraction
   converged and the task's count over the converged rollouts from a clear start.
4. Files in ``--out DIR`` (created): ``rollouts.csv`` (the table, `write_csv`),
   ``rollouts.png`` (errors against time for every rollout, `plot_rollouts`),
   ``recording.html`` (the nominal motion recorded by `diagrams.recording.record_html`, as
   ``snmode record`` writes it; not with ``--no-record``), ``recording.png`` (with
   ``--screenshot``: headless Chromium, skipped with a message when none is installed) and
   ``sweep.png`` (the level (a) field sweep of `snmode_drake.analysis.field_sweep`: the learned
   field alone from ``--sweep-starts`` starts over all of S^3 and a box around the goal, and its
   basin picture).

Exit status 0 when every reachable rollout converged, 1 when one did not (the task's outcome is
reported, not part of the exit status: perturbed starts inside the table are common), 2 on bad
input
(missing or unusable model, unreachable goal or nominal start, an ``--out`` that is a file).

Time: from a fresh install (Panda mesh conversion and numba compilation included) the whole job
took 72 s of wall time on the 2-core development machine at a load average of 2.5-3.3 and
116-119 s at 5-7, 62-65 s of CPU time: ~3 s per 20-s rollout, ~4 s for the recording, ~27 s
for the default sweep (`SWEEP_STARTS` starts, at most `SWEEP_MAX_STEPS` steps each).
"""

from __future__ import annotations

import csv
import importlib.resources
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from diagrams.rollout import CONVERGED_ANGLE_DEG, CONVERGED_POSITION, RolloutResult, RolloutRunner
from diagrams.task import CSV_FIELDS as TASK_CSV_FIELDS
from diagrams.task import PENETRATION_TOLERANCE
from diagrams.task import csv_cells as task_csv_cells

DEFAULT_OUT = "snmode-demo"
#: seconds simulated per rollout (the slowest perturbed start of the default set converges at
#: ~16 s; the nominal one at ~5.5 s)
DURATION = 20.0
#: seconds of the nominal motion in the recording
RECORD_DURATION = 8.0
PERTURBED = 10
#: rad, uniform per joint
JOINT_PERTURBATION = 0.3
#: (m per axis, deg about a random axis)
POSE_PERTURBATION = (0.10, 30.0)
#: field sweep: starts and step budget per start (a start that spends it counts as not converged)
SWEEP_STARTS = 1000
#: the most perturbed rollouts of one demo
MAX_PERTURBED = 1000
SWEEP_MAX_STEPS = 1500
FILES = {
    "csv": "rollouts.csv",
    "plot": "rollouts.png",
    "recording": "recording.html",
    "screenshot": "recording.png",
    "sweep": "sweep.png",
}


def refuse_earlier(out: Path, force: bool, extra: tuple[str, ...] = ()) -> str | None:
    """Why ``--out`` folder ``out`` is refused (None if it is not): it holds files of an earlier
    demo (`FILES`, and ``extra`` names) and ``force`` is not given."""
    earlier = [n for n in (*extra, *FILES.values()) if (Path(out) / n).exists()]
    if earlier and not force:
        return (
            f"--out {out}: holds an earlier demo's {', '.join(earlier)}; --force to replace "
            "them, or another folder"
        )
    return None


def embedded_model_path() -> Path:
    """The package's trained shelving model, ``snmode_drake/models/shelving.npz``."""
    return Path(str(importlib.resources.files("snmode_drake").joinpath("models/shelving.npz")))


@dataclass(frozen=True)
class Perturbation:
    """How a rollout's start is moved from the nominal one (`RolloutRunner.start`).

    Attributes:
        name: ``"nominal"`` or the rollout's number as text.
        joints: rad, each joint moved by a uniform ``[-joints, joints]``.
        pose: ``(m, deg)``, the TCP shifted per axis and turned about a random axis.
        seed: the start's seed (None for the nominal one).
    """

    name: str
    joints: float = 0.0
    pose: tuple[float, float] = (0.0, 0.0)
    seed: int | None = None

    @property
    def text(self) -> str:
        """The perturbation in words, e.g. ``joints ±0.3 rad``."""
        parts = []
        if self.joints > 0:
            parts.append(f"joints ±{self.joints:g} rad")
        if self.pose[0] > 0 or self.pose[1] > 0:
            parts.append(f"pose ±{100 * self.pose[0]:g} cm ±{self.pose[1]:g}°")
        return ", ".join(parts) or "none"


def perturbations(n: int = PERTURBED, seed: int = 0) -> list[Perturbation]:
    """The nominal start and ``n`` perturbed ones (module docstring): rollout ``i`` (1..n)
    moves the joints when ``i`` is odd, the pose when it is even, seeded by ``1000 seed + i``."""
    if n < 0:
        raise ValueError(f"--perturbed must be >= 0, got {n}")
    if n > MAX_PERTURBED:
        raise ValueError(
            f"--perturbed must be at most {MAX_PERTURBED:,} (each a rollout of seconds; "
            f"`snmode sweep --level robot` runs many in parallel), got {n}"
        )
    out = [Perturbation("nominal")]
    for i in range(1, n + 1):
        s = 1000 * seed + i
        if i % 2:
            out.append(Perturbation(str(i), joints=JOINT_PERTURBATION, seed=s))
        else:
            out.append(Perturbation(str(i), pose=POSE_PERTURBATION, seed=s))
    return out


@dataclass(frozen=True, eq=False)
class DemoRow:
    """One line of the table: the perturbation and its rollout, or why there is none."""

    perturbation: Perturbation
    result: RolloutResult | None
    unreachable: str | None = None

    @property
    def reachable(self) -> bool:
        return self.result is not None

    @property
    def converged(self) -> bool:
        return self.result is not None and self.result.converged


def run_rollouts(
    runner: RolloutRunner,
    perts: list[Perturbation],
    *,
    duration: float = DURATION,
    q_nominal=None,
    progress: bool = True,
) -> list[DemoRow]:
    """Run every perturbation on ``runner`` (each from ``q_nominal``, default
    `RolloutRunner.default_start`). A start IK cannot reach becomes an unreachable row; other
    errors propagate."""
    q0 = runner.default_start() if q_nominal is None else np.asarray(q_nominal, dtype=np.float64)
    rows = []
    with tqdm(perts, desc="rollouts", unit="rollout", disable=not progress) as bar:
        for p in bar:
            bar.set_postfix_str(p.text, refresh=True)
            try:
                q_start = runner.start(
                    q0=q0, seed=p.seed, perturb_joints=p.joints, perturb_pose=p.pose
                )
            except ValueError as e:
                rows.append(DemoRow(p, None, str(e)))
                continue
            # the start is already perturbed: the run itself moves nothing
            rows.append(DemoRow(p, runner.run(q0=q_start, duration=duration)))
    return rows


_COLUMNS = (
    ("rollout", 8),
    ("perturbation", 22),
    ("final pos err (mm)", 18),
    ("final ori err (deg)", 19),
    ("conv time (s)", 13),
    ("max V increase", 14),
    ("path dev (mm / deg)", 19),
    ("min joint margin (rad)", 22),
    ("converged", 22),
    ("task", 9),
)


def format_table(rows: list[DemoRow]) -> str:
    """The table of rollouts: one line each, unreachable starts named as such."""
    head = "  ".join(f"{name:<{w}}" for name, w in _COLUMNS)
    lines = [head, "-" * len(head)]
    for row in rows:
        p, r = row.perturbation, row.result
        cells = [p.name, p.text]
        if r is None:
            cells += ["unreachable start (IK found no solution within the joint limits)"]
        else:
            cells += [
                f"{1e3 * r.final_position_error:.3g}",
                f"{r.final_orientation_error:.3g}",
                "-" if r.convergence_time is None else f"{r.convergence_time:.2f}",
                f"{r.max_V_increase:.3g}",
                f"{1e3 * r.path_deviation:.3g} / {r.path_deviation_deg:.3g}",
                f"{r.min_joint_margin:.3f}",
                "yes" if r.converged else f"no ({r.status})",
                "-" if r.task is None else r.task.short(),
            ]
        lines.append(
            "  ".join(f"{c:<{w}}" for c, (_, w) in zip(cells, _COLUMNS, strict=False)).rstrip()
        )
    return "\n".join(lines)


def task_line(rows: list[DemoRow]) -> str | None:
    """``task (...): k of n converged rollouts with a clear start``, and how many starts lay
    inside the scene; None when no rollout has a task (not the shelving scene)."""
    done = [r.result for r in rows if r.result is not None and r.result.task is not None]
    if not done:
        return None
    clear = [r for r in done if r.converged and r.task.start_clear]
    k = sum(r.task.success for r in clear)
    inside = sum(not r.task.start_clear for r in done)
    return (
        "task (book upright on the shelf board, hand and book never "
        f"{1e3 * PENETRATION_TOLERANCE:g} mm into the table or shelf): {k} of {len(clear)} "
        "converged rollouts from a clear start"
        + (f"; {inside} start(s) inside the table or shelf" if inside else "")
    )


def summary_line(rows: list[DemoRow], elapsed: float) -> str:
    """``converged: k of n reachable rollouts (...)``, the unreachable count and the time."""
    reach = [r for r in rows if r.reachable]
    k = sum(r.converged for r in reach)
    frac = f"{100 * k / len(reach):.0f}%" if reach else "-"
    unreach = len(rows) - len(reach)
    return (
        f"converged (<= {1e3 * CONVERGED_POSITION:g} mm, <= {CONVERGED_ANGLE_DEG:g} deg): "
        f"{k} of {len(reach)} reachable rollouts ({frac})"
        + (f", {unreach} start(s) out of reach" if unreach else "")
        + f"; total time {elapsed:.1f} s"
    )


def write_csv(rows: list[DemoRow], path) -> None:
    """The table as CSV: one row per rollout, errors in mm and deg, times in s."""
    fields = (
        "rollout",
        "perturbation",
        "seed",
        "status",
        "final_position_error_mm",
        "final_orientation_error_deg",
        "convergence_time_s",
        "max_V_increase",
        "path_deviation_mm",
        "path_deviation_deg",
        "min_joint_margin_rad",
        "converged",
        "wall_time_s",
        *TASK_CSV_FIELDS,
    )
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(fields)
        for row in rows:
            p, r = row.perturbation, row.result
            if r is None:
                w.writerow([p.name, p.text, p.seed, "unreachable"] + [""] * (len(fields) - 4))
                continue
            cells = {} if r.task is None else task_csv_cells(r.task.summary())
            task = [_csv_cell(cells.get(k)) for k in TASK_CSV_FIELDS]
            w.writerow(
                [
                    p.name,
                    p.text,
                    "" if p.seed is None else p.seed,
                    r.status,
                    f"{1e3 * r.final_position_error:.6g}",
                    f"{r.final_orientation_error:.6g}",
                    "" if r.convergence_time is None else f"{r.convergence_time:.3f}",
                    f"{r.max_V_increase:.6g}",
                    f"{1e3 * r.path_deviation:.6g}",
                    f"{r.path_deviation_deg:.6g}",
                    f"{r.min_joint_margin:.6g}",
                    int(r.converged),
                    f"{r.wall_time:.3f}",
                ]
                + task
            )


def _csv_cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return str(int(v))
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def plot_rollouts(rows: list[DemoRow], path, title: str = "") -> None:
    """Position error (mm), orientation error (deg) and ``V`` against time for every reachable
    rollout (log scales; the nominal one in black, the tolerances dotted) to ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8), constrained_layout=True)
    cmap = plt.get_cmap("tab10")
    for k, row in enumerate(rows):
        r = row.result
        if r is None or not len(r.times):
            continue
        nominal = row.perturbation.name == "nominal"
        style = dict(color="k", lw=2.0, zorder=3) if nominal else dict(color=cmap(k % 10), lw=1)
        label = f"{row.perturbation.name}: {row.perturbation.text}"
        tiny = np.finfo(float).tiny
        axes[0].plot(r.times, np.maximum(1e3 * r.position_error, tiny), label=label, **style)
        axes[1].plot(r.times, np.maximum(r.angle_error, tiny), **style)
        axes[2].plot(r.times, r.V, **style)
    for ax, tol, ylabel in (
        (axes[0], 1e3 * CONVERGED_POSITION, "position error (mm)"),
        (axes[1], CONVERGED_ANGLE_DEG, "orientation error (deg)"),
        (axes[2], None, "V"),
    ):
        if tol is not None:
            ax.axhline(tol, color="0.4", ls=":", lw=1)
        ax.set_yscale("log")
        ax.set_xlabel("t (s)")
        ax.set_ylabel(ylabel)
        ax.grid(True, which="major", lw=0.3)
    axes[0].set_title("position error (dotted: 2 mm)")
    axes[1].set_title("orientation error (dotted: 1 deg)")
    axes[2].set_title("Lyapunov function V along the measured poses")
    axes[0].legend(fontsize=7, loc="lower left", frameon=False)
    if title:
        fig.suptitle(title)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def provenance_line(model, path, embedded: bool) -> str:
    """One line: the model file, its training command, dataset and RMSE (from its provenance)."""
    prov = model.provenance or {}
    rmse = prov.get("rmse")
    parts = [
        f"model {path}" + (" (embedded)" if embedded else ""),
        f"{model.manifold.name}, alpha {model.alpha:g}",
    ]
    if prov.get("command"):
        parts.append(f"trained by `{prov['command']}`")
    parts.append(f"dataset {prov.get('dataset') or 'unknown'}")
    parts.append("RMSE " + (f"{rmse:.4g}" if isinstance(rmse, int | float) else "unknown"))
    return "; ".join(parts)


def _sweep(model, path, *, starts: int, seed: int, progress: bool):
    from snmode_drake.analysis.field_sweep import field_sweep
    from snmode_drake.analysis.sweep_report import plot_basin

    report = field_sweep(
        model, starts=starts, seed=seed, max_steps=SWEEP_MAX_STEPS, progress=progress
    )
    plot_basin(report, path, title=f"{Path(model.path or 'model').name}: field sweep, level (a)")
    return report


def run_demo(
    *,
    out=None,
    model=None,
    perturbed: int = PERTURBED,
    seed: int = 0,
    duration: float = DURATION,
    sweep_starts: int = SWEEP_STARTS,
    record: bool = True,
    screenshot: bool = False,
    payload: float = 0.0,
    progress: bool = True,
    force: bool = False,
) -> int:
    """The job of ``snmode demo`` (module docstring), printing as it goes; the exit status.

    ``out`` the folder to write (None: `DEFAULT_OUT`), refused (2) when it holds any of
    `FILES` unless ``force``; ``model`` a model file (None: the embedded one); ``perturbed``
    rollouts beside the nominal one, drawn with ``seed``; ``duration`` seconds each;
    ``sweep_starts`` starts of the field sweep (0: none); ``record`` the Meshcat recording, and
    with ``screenshot`` its picture; ``payload`` kg at the hand, unknown to the controller.
    0 when every reachable rollout converged, 1 otherwise, 2 on bad input."""
    from diagrams import recording
    from snmode_drake.runtime import load_model

    t0 = time.perf_counter()
    out = Path(out if out is not None else DEFAULT_OUT)
    duration = float(duration)
    sweep_starts = int(sweep_starts)
    embedded = model is None
    model_path = embedded_model_path() if embedded else Path(model)

    def fail(msg: str) -> int:
        print(f"snmode demo: {msg}", file=sys.stderr)
        return 2

    if out.suffix.lower() == ".npz":
        return fail(
            f"--out {out}: the Drake demo writes a folder; the synthetic demo's model file is "
            "`snmode demo --synthetic --out FILE.npz`"
        )
    if out.exists() and not out.is_dir():
        return fail(f"--out {out}: is a file, not a folder")
    refused = refuse_earlier(out, force)
    if refused:
        return fail(refused)
    if not (math.isfinite(duration) and duration > 0):
        return fail(f"--duration must be a number of seconds > 0, got {duration}")
    if sweep_starts < 0:
        return fail(f"--sweep-starts must be >= 0, got {sweep_starts}")
    try:
        perts = perturbations(perturbed, seed)
        model = load_model(model_path)
    except (ValueError, OSError) as e:
        return fail(str(e))
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        return fail(f"--out {out}: {e}")
    print(provenance_line(model, model_path, embedded), flush=True)

    from diagrams.scenario import check_payload

    payload = payload or 0.0
    try:
        check_payload(payload)
    except ValueError as e:
        return fail(f"--{e}")
    try:
        runner = RolloutRunner(model, scene="shelving", payload=payload)
        q_nominal = runner.default_start()
    except ValueError as e:
        return fail(str(e))
    print(
        f"{len(perts)} rollout{'s' * (len(perts) > 1)} of {duration:g} s in the shelving scene: "
        f"the nominal start (the first demonstration's) and {len(perts) - 1} perturbed "
        f"(seed {seed})",
        flush=True,
    )
    try:
        rows = run_rollouts(
            runner, perts, duration=duration, q_nominal=q_nominal, progress=progress
        )
    except (ValueError, RuntimeError) as e:
        return fail(str(e))
    print(format_table(rows))
    for row in rows:
        if not row.reachable:
            print(f"  rollout {row.perturbation.name}: {row.unreachable}")
    reach = [r for r in rows if r.reachable]
    n_conv = sum(r.converged for r in reach)
    print(f"{n_conv} of {len(reach)} reachable rollouts converged", flush=True)
    task = task_line(rows)
    if task:
        print(task, flush=True)

    written = []
    write_csv(rows, out / FILES["csv"])
    written.append(out / FILES["csv"])
    plot_rollouts(rows, out / FILES["plot"], title=f"{model_path.name}: {len(rows)} rollouts")
    written.append(out / FILES["plot"])

    if record:
        html = out / FILES["recording"]
        print(f"recording the nominal motion ({RECORD_DURATION:g} s) ...", flush=True)
        info = recording.record_html(model, html, duration=RECORD_DURATION, q0=q_nominal)
        written.append(html)
        print(f"  {html}: {info['bytes'] / 2**20:.1f} MiB, open it in a browser", flush=True)
        if screenshot:
            chromium = recording.find_chromium()
            png = out / FILES["screenshot"]
            if chromium is None:
                print("  --screenshot skipped: no Chromium found (Debian package chromium)")
            else:
                try:
                    recording.screenshot(html, png, chromium=chromium)
                    written.append(png)
                except (RuntimeError, OSError) as e:
                    print(f"  --screenshot failed: {e}", file=sys.stderr)
    elif screenshot:
        print("--screenshot skipped: nothing recorded (--no-record)")

    if sweep_starts > 0:
        print(
            f"field sweep (level a): {sweep_starts} starts over S^3 and a box around the goal ...",
            flush=True,
        )
        report = _sweep(
            model, out / FILES["sweep"], starts=sweep_starts, seed=seed, progress=progress
        )
        s = report.summary()
        frac = s["convergence fraction"]
        print(
            f"  {s['converged']} of {s['starts'] - s['on cut locus']} starts off the cut locus "
            f"converged ({'-' if frac is None else f'{100 * frac:.1f}%'}; "
            f"{s['ended']['step budget']} out of step budget), median time "
            f"{_fmt(s['time to converge']['median'])} s, in {report.elapsed_s:.1f} s",
            flush=True,
        )
        written.append(out / FILES["sweep"])

    print("wrote " + ", ".join(str(p) for p in written))
    print(summary_line(rows, time.perf_counter() - t0))
    return 0 if n_conv == len(reach) else 1


def _fmt(v) -> str:
    return "-" if v is None else f"{v:.3g}"
