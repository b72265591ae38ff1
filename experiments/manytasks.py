"""The paper's scaling experiment: RoboTasks9 task by task on R^3 x S^3, and k manipulators
learned jointly on (R^3 x S^3)^k.

    python experiments/manytasks.py single  [--tasks openbox,scoop] [--seeds 0]
    python experiments/manytasks.py multi   [--ks 2,3,5,7,9] [--seeds 0] [--max-time S]
    python experiments/manytasks.py fit     # manytasks-multi.csv -> manytasks.json, .png
    python experiments/manytasks.py profile --k 9 [--steps 20] [--steps-lyapunov 100]
    python experiments/manytasks.py stability --model MODEL.npz [--starts 1000] [--max-steps N]
    python experiments/manytasks.py floor   [--ks 2,...,9] [--growth 1,2,5] [--stride 10]

``single`` trains each RoboTasks9 task alone (``robottasks9:<task>``), ``multi`` the first k tasks
of the data folder's task order jointly (``multi:<k>``; ``k = 1`` is the first task alone, on
R3xS3), with the defaults of `training/config.py` (default solver: Exp, Euler, every 10th
sample) unless ``--config``. Each job appends one row to ``results/manytasks-single.csv`` or
``results/manytasks-multi.csv`` (``--out``), rewritten atomically after every job; a job whose
row (task or k, and seed) is already there is skipped, so an interrupted run resumes where it
stopped; ``--force`` retrains. The model goes to ``results/models/`` (not committed). A row has:

- ``rmse``: the trainer's reproduction RMSE (the paper's loss) on the strided grid, metres and
  radians mixed, as `training.trainer.Trainer.evaluate` reports it;
- ``rmse_paper_units``: the same with positions in the paper's unit (cm: the dataset's
  ``meta["to_paper_units"]`` = 100 times metres), the number to set beside the paper's loss;
- ``rmse_position_m`` / ``rmse_position_cm`` / ``rmse_orientation_rad``: the position and the
  orientation parts, from the model's solutions (`SNMODE.solve` with the training solver and
  method, from each demo's first point) against the demos on the trainer's strided grid. On
  ``(R3xS3)^k`` a point's position error is the Euclidean distance in ``R^{3k}`` (all arms) and
  its orientation error the distance in ``(S^3)^k``, so that ``rmse^2 = rmse_position_m^2 +
  rmse_orientation_rad^2`` and ``rmse_paper_units^2 = rmse_position_cm^2 +
  rmse_orientation_rad^2`` exactly (orientation: geodesic distance on S^3, half the rotation
  angle);
- ``time_s`` (training, from the trainer: all stages and the final evaluation), ``stage_times_s``;
  ``time_cut``: the stages that ``--max-time`` stopped early, each with the steps it ran and
  its configured steps (empty when none was);
- ``peak_rss_mib``: the peak resident memory of the job. Every job runs in a fresh child
  process (``subprocess``, a new interpreter), which reads its own high-water mark ``VmHWM``
  from ``/proc/self/status`` when it ends; ``rss_before_training_mib`` is its ``VmRSS`` just
  before training starts (after importing torch and loading the data), so the difference is
  what training added. Not ``resource.getrusage``: on Linux a child's ``ru_maxrss`` includes the
  parent's resident size at the fork (measured: a child that used 11 MiB reported the parent's
  512 MiB), and ``RUSAGE_CHILDREN`` is the maximum over all children, not per job. Where
  ``/proc`` is absent the child's ``ru_maxrss`` is recorded instead, and ``peak_rss_source``
  says which;
- ``commit``, ``machine``, ``date``, ``command``: provenance.

``fit`` reads ``manytasks-multi.csv`` and fits the training time linearly against the manifold's
dimension ``6k`` (``numpy.polyfit``; slope, intercept, R^2), writes ``results/manytasks.json``
(the fit, the rows per k beside the paper's numbers: its loss for k = 2..9 and its training
times, of which the paper gives only k = 2 and k = 9) and ``results/manytasks.png`` (time
against dimension with the fit, RMSE against k with the paper's loss, peak memory against k). It
is a function of the CSV and is recomputed every time.

``profile`` runs a few optimiser steps of stage 3 (``shoot_f``) and of stage 2 (``lyapunov``) on
``multi:<k>`` through `Trainer.run` with a config in which every other stage has 0 steps (the
trainer's public interface; trainer.py is not changed): ``--warmup`` steps first, then the
profiled steps, started and stopped from the trainer's ``on_step`` callback; stage 3 uses a fixed
shot length (the middle of the configured range) and no intermediate evaluations. Each stage is
run three times from the same seed: unprofiled (the wall time per step), under ``cProfile``, and
under a stack sampler (a thread reading the main thread's stack every ``--interval`` seconds).
The time goes into buckets: ``networks`` (the MLPs ``h``, ``H`` and the ICNN ``C``, forward and
backward, and the folding of their weights), ``lyapunov`` (``V``, ``grad V`` and the stability
projection, forward and backward), ``manifold`` (`snmode_drake.manifolds` and the fused field's
per-component maps), ``solver`` (`snmode_drake.solvers`) and ``other`` (losses, the optimiser,
gradient clipping, the autograd engine's own C++ work, the training loop). cProfile's self time
of a function that belongs to no bucket (numpy, torch operators, `snmode_drake.backend`)
goes to its callers, in proportion. The fused stable field (`snmode_drake.runtime.field`) evaluates
networks and Lyapunov gradient in one function each way, which cProfile cannot split: its time is
split by the sampler's share of their source sections (forward: from the first layers to ``C(F(x))``
is ``networks``, from the sigmoids on is ``lyapunov``; backward: down to "forward ICNN chain" is
``lyapunov``, the rest ``networks``). The table (seconds and share per bucket, cProfile and
sampled) is printed and stored under ``profiles/<k>`` in ``results/manytasks-profile.json``; a k
already there is skipped unless ``--force``. The backward of plain torch operations (stage 2
evaluates ``V`` and ``grad V`` with ordinary torch operations) runs inside the autograd engine and
is counted in ``other``.

``stability`` checks trained models as the issue asks of a 9-task one:
`snmode_drake.runtime.verify.verify` (``snmode verify``: the certificate on ``--points`` sampled
points and the demos) and `snmode_drake.analysis.field_sweep.field_sweep` (``snmode sweep``, level
(a): the field alone from ``--starts`` sampled starts, error-controlled RK4 on the Exp solver, at
most ``--max-steps`` step attempts per start). Each model's two reports go under
``models/<file name>`` in ``results/manytasks-stability.json``, with the model's training config
and provenance;
the basin picture of each to ``results/manytasks-stability-<file stem>.png``. A model already there
is skipped unless ``--force``. Exit status 0 when every model passed both, 1 otherwise.

``floor`` computes, from the demonstrations alone, `snmode_drake.analysis.metrics.separation_floor`
of ``multi:<k>``: the least RMSE (the paper's loss, on the trainer's strided grid) of any field
whose solutions separate by at most ``growth`` times their starts' distance (``growth = 1``: a field
that does not separate its solutions), for each ``--growth``, and by bisection the least growth
at which the floor comes down to the paper's loss for that k. The demos of ``multi:2`` start
0.036-0.105 apart (metres and radians) and every pair of them is 0.15-0.41 apart at its widest;
the floor says how much a field must pull them apart to reach a given loss. Written to
``results/manytasks-floor.json`` (recomputed every time; seconds).

Bad input (an unknown task, a k outside 1..9, a missing data folder or task file, a bad config)
is reported naming the problem, with exit status 2; 130 after Ctrl-C or SIGTERM (the rows so
far are kept; the running job's process ends with this one, not left training on).
"""

from __future__ import annotations

import argparse
import datetime
import json
import shlex
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # run as a script, the repository is not on the path
    sys.path.insert(0, str(ROOT))

from experiments.lasa import (  # noqa: E402
    floor_row,
    parse_growths,
    repo_relative,
    write_rows,
)
from experiments.manytasks_fit import (  # noqa: E402
    FitError,
    check_rows,
    fit_summary,
    plot_fit,
    print_fit,
    single_summary,
)
from experiments.manytasks_job import JobFailed, run_isolated  # noqa: E402
from experiments.manytasks_profile import (  # noqa: E402
    BUCKET_DESCRIPTIONS,
    print_profile,
    profile_stage,
)
from experiments.rows import read_rows  # noqa: E402
from snmode_drake.scripting import sigterm_as_interrupt  # noqa: E402
from training.run_specs import config_name, config_path  # noqa: E402

RESULTS = ROOT / "results"
DEFAULT_ROOT = ROOT.parent / "shared" / "data" / "robottasks9"
SCRIPT = "experiments/manytasks.py"

# The paper's numbers for jointly learning k manipulators (the table of its figure "manytasks"):
# the loss (root mean squared distance) and the training time per k, on a 24-core CPU.
PAPER_LOSS = {2: 0.05, 3: 0.12, 4: 0.19, 5: 0.21, 6: 0.31, 7: 0.29, 8: 0.26, 9: 0.26}
PAPER_TIME_S = {
    2: 1429.0, 3: 1636.0, 4: 1840.0, 5: 1998.0, 6: 2213.0, 7: 2416.0, 8: 2612.0, 9: 2794.0
}  # fmt: skip
MAX_K = 9

METRICS = [
    "rmse",
    "rmse_paper_units",
    "rmse_position_m",
    "rmse_position_cm",
    "rmse_orientation_rad",
    "rmse_per_demo",
    "time_s",
    "stage_times_s",
    "peak_rss_mib",
    "rss_before_training_mib",
    "peak_rss_source",
    "nonfinite_steps",
    "diverged",
    "time_cut",
    "solver",
    "method",
    "stride",
    "config",
    "max_time",
    "model",
    "commit",
    "machine",
    "date",
    "command",
]
SINGLE_FIELDS = ["task", "dataset", "seed", *METRICS]
MULTI_FIELDS = ["k", "dimension", "dataset", "tasks", "seed", *METRICS]


class UsageError(ValueError):
    """Bad input: reported with exit status 2."""


# --- CSV rows and files: experiments/lasa.py's (atomic writes through snmode_drake.fileio) ---
def _write_text(path: Path, text: str) -> None:
    from snmode_drake.fileio import write_atomic

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, text)


def _now() -> str:
    return datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")


# --- datasets ----------------------------------------------------------------------------------
def check_root(root) -> Path:
    """The data folder; UsageError naming the problem if it is missing."""
    from snmode_drake.datasets.robottasks import resolve_root

    try:
        return resolve_root(root)
    except ValueError as e:
        raise UsageError(str(e)) from None


def task_list(root: Path) -> list[str]:
    from snmode_drake.datasets.robottasks import task_order

    try:
        return task_order(root)[0]
    except ValueError as e:
        raise UsageError(str(e)) from None


def check_files(root: Path, tasks: list[str]) -> None:
    for t in tasks:
        if not (root / f"{t}.npy").is_file():
            raise UsageError(f"robottasks9: {root / (t + '.npy')} not found (data folder {root})")


def multi_spec(k: int, root: Path) -> tuple[str, list[str]]:
    """``(dataset name, tasks)`` of k jointly learned tasks: ``multi:<k>``, or for ``k = 1``
    the first task alone (``robottasks9:<task>``, on R3xS3 = (R3xS3)^1)."""
    tasks = task_list(root)[:k]
    return (f"robottasks9:{tasks[0]}" if k == 1 else f"multi:{k}"), tasks


def _ints(text: str, what: str) -> list[int]:
    try:
        out = [int(s) for s in str(text).split(",") if s.strip()]
    except ValueError:
        raise UsageError(f"{what}: expected comma-separated integers, got {text!r}") from None
    if not out:
        raise UsageError(f"{what}: empty list")
    return out


def parse_ks(text: str) -> list[int]:
    ks = _ints(text, "--ks")
    for k in ks:
        if not 1 <= k <= MAX_K:
            raise UsageError(
                f"--ks: k = {k} is outside 1..{MAX_K} (RoboTasks9 has {MAX_K} tasks to combine)"
            )
    return ks


def parse_tasks(text: str | None) -> list[str]:
    from snmode_drake.datasets.robottasks import TASKS, canonical_task

    if text is None:
        return list(TASKS)
    out = []
    for t in text.split(","):
        if not t.strip():
            continue
        try:
            out.append(canonical_task(t.strip()))
        except ValueError as e:
            raise UsageError(f"--tasks: {e}") from None
    if not out:
        raise UsageError("--tasks: empty list")
    return out


def parse_seeds(text: str) -> list[int]:
    seeds = _ints(text, "--seeds")
    if any(s < 0 for s in seeds):
        raise UsageError(f"--seeds: seeds must be non-negative, got {text!r}")
    return seeds


# --- single / multi ----------------------------------------------------------------------------
def _command(argv: list[str]) -> str:
    return f"python {SCRIPT} {shlex.join(argv)}".strip()


def _check_common(args) -> Path:
    if args.max_time is not None and not args.max_time > 0:
        raise UsageError(f"--max-time: must be a positive number of seconds, got {args.max_time}")
    from training.run_specs import is_spec

    if args.config and not is_spec(args.config) and not Path(args.config).is_file():
        raise UsageError(f"--config {args.config}: file not found")
    return check_root(args.root)


def _check_config(path, dataset: str, root: Path) -> None:
    if not path:
        return
    from snmode_drake.datasets import load_dataset
    from training.config import ConfigError, resolve_config

    try:
        resolve_config(path, load_dataset(dataset, str(root)).manifold)
    except (ConfigError, ValueError) as e:
        raise UsageError(str(e)) from None


def run_jobs(args, jobs: list[dict], out: Path, fields: list[str], key_names: list[str]) -> int:
    """Run ``jobs`` (each: the row's key columns plus ``dataset`` and ``seed``) one per fresh
    process, skipping those whose key is in ``out`` unless ``--force``. Ctrl-C or SIGTERM ends
    the running job (its row is not written) and returns 130."""
    rows = read_rows(out)

    def key(r):
        return tuple(str(r[n]) for n in key_names)

    done = {key(r) for r in rows}
    for i, job in enumerate(jobs):
        label = f"[{i + 1}/{len(jobs)}] {job['dataset']} seed {job['seed']}"
        if key(job) in done and not args.force:
            print(f"{label}: in {repo_relative(out)}, skipped (--force retrains)", flush=True)
            continue
        print(label, flush=True)
        spec = {
            "dataset": job["dataset"],
            "seed": int(job["seed"]),
            "root": str(args.root),
            "config": config_path(args.config),
            "max_time": args.max_time,
            "progress": bool(args.progress),
            "models": str(Path(args.models).resolve()) if args.models else None,
            "command": args.command,
        }
        try:
            # SIGTERM to this process alone (`kill PID`) would leave the job's process training
            # on as an orphan; as an interrupt, `subprocess.run` ends the job's process too
            with sigterm_as_interrupt():
                metrics = run_isolated(spec)
        except KeyboardInterrupt:
            print("interrupted; rows so far are saved", file=sys.stderr)
            return 130
        except JobFailed as e:
            print(f"{label}: failed: {e}", file=sys.stderr)
            return 1
        if args.config:
            metrics["config"] = config_name(args.config)
        if float(metrics.pop("_check", 0.0)) > 1e-6 * max(float(metrics["rmse"]), 1e-12):
            print("    warning: the parts do not recombine into the trainer's RMSE", flush=True)
        row = {**job, **metrics}
        rows = [r for r in rows if key(r) != key(job)] + [row]
        write_rows(out, rows, fields, extrasaction="ignore")
        print(
            f"    RMSE {float(row['rmse']):.4g} (m, rad); {float(row['rmse_paper_units']):.4g} "
            f"with cm: position {float(row['rmse_position_cm']):.4g} cm, orientation "
            f"{float(row['rmse_orientation_rad']):.4g} rad; {float(row['time_s']):.1f} s; "
            f"peak RSS {float(row['peak_rss_mib']):.0f} MiB",
            flush=True,
        )
    print(f"{repo_relative(out)}: {len(rows)} rows")
    return 0


def cmd_single(args) -> int:
    tasks = parse_tasks(args.tasks)
    seeds = parse_seeds(args.seeds)
    root = _check_common(args)
    check_files(root, tasks)
    _check_config(args.config, f"robottasks9:{tasks[0]}", root)
    jobs = [{"task": t, "dataset": f"robottasks9:{t}", "seed": s} for t in tasks for s in seeds]
    out = Path(args.out) if args.out else RESULTS / "manytasks-single.csv"
    return run_jobs(args, jobs, out, SINGLE_FIELDS, ["task", "seed"])


def cmd_multi(args) -> int:
    ks = parse_ks(args.ks)
    seeds = parse_seeds(args.seeds)
    root = _check_common(args)
    jobs = []
    for k in ks:
        dataset, tasks = multi_spec(k, root)
        if len(tasks) < k:
            raise UsageError(f"--ks: the task order of {root} lists {len(tasks)} tasks, k = {k}")
        check_files(root, tasks)
        for s in seeds:
            jobs.append(
                {
                    "k": k,
                    "dimension": 6 * k,
                    "dataset": dataset,
                    "tasks": ",".join(tasks),
                    "seed": s,
                }
            )
    _check_config(args.config, jobs[0]["dataset"], root)
    out = Path(args.out) if args.out else RESULTS / "manytasks-multi.csv"
    return run_jobs(args, jobs, out, MULTI_FIELDS, ["k", "seed"])


# --- fit ---------------------------------------------------------------------------------------
def cmd_fit(args) -> int:
    src = Path(args.csv) if args.csv else RESULTS / "manytasks-multi.csv"
    if not src.is_file():
        raise UsageError(f"fit: {src} not found (run `python {SCRIPT} multi` first)")
    rows = read_rows(src)
    try:
        check_rows(rows, src)
        summary = fit_summary(rows, PAPER_LOSS, PAPER_TIME_S)
    except FitError as e:
        raise UsageError(str(e)) from None
    from snmode_drake.scripting import git_commit, machine

    summary = {
        "command": args.command,
        "source": repo_relative(src),
        "commit": git_commit() or "",
        "machine": machine(),
        "date": _now(),
        **summary,
    }
    single = RESULTS / "manytasks-single.csv" if args.csv is None else None
    if single is not None and single.is_file():
        summary["single"] = single_summary(read_rows(single))
    out_json = Path(args.json) if args.json else RESULTS / "manytasks.json"
    out_png = Path(args.png) if args.png else out_json.with_suffix(".png")
    _write_text(out_json, json.dumps(summary, indent=2) + "\n")
    plot_fit(summary, rows, out_png, args.command)
    print_fit(summary)
    print(f"wrote {repo_relative(out_json)}, {repo_relative(out_png)}")
    return 0


# --- profile -----------------------------------------------------------------------------------
def cmd_profile(args) -> int:
    if not 1 <= args.k <= MAX_K:
        raise UsageError(f"--k: k = {args.k} is outside 1..{MAX_K}")
    root = check_root(args.root)
    dataset, tasks = multi_spec(args.k, root)
    check_files(root, tasks)
    stages = [s.strip() for s in args.stages.split(",") if s.strip()]
    for s in stages:
        if s not in ("shoot_f", "lyapunov", "shoot_g", "tangent"):
            raise UsageError(f"--stages: unknown stage {s!r} (shoot_f, lyapunov, shoot_g, tangent)")
    out = Path(args.out) if args.out else RESULTS / "manytasks-profile.json"
    data = json.loads(out.read_text()) if out.is_file() else {}
    profiles = data.setdefault("profiles", {})
    key = str(args.k)
    if key in profiles and not args.force:
        print(f"k = {args.k}: in {repo_relative(out)}, skipped (--force profiles again)\n")
        print_profile(profiles[key])
        return 0
    from snmode_drake.datasets import load_dataset
    from snmode_drake.scripting import git_commit, machine
    from training.config import ConfigError, for_dataset, resolve_config

    ds = load_dataset(dataset, str(root))
    try:
        cfg = for_dataset(resolve_config(args.config, ds.manifold), ds)
    except (ConfigError, ValueError) as e:
        raise UsageError(str(e)) from None
    steps = {"shoot_f": args.steps, "shoot_g": args.steps, "lyapunov": args.steps_lyapunov}
    entry = {
        "dataset": dataset,
        "manifold": ds.manifold.name,
        "k": args.k,
        "dimension": ds.manifold.dim,
        "solver": cfg.solver,
        "method": cfg.method,
        "stride": cfg.stride,
        "config": config_name(args.config) if args.config else "default",
        "seed": args.seed,
        "stages": {},
    }
    for s in stages:
        print(f"profiling stage {s} on {dataset} ...", flush=True)
        n = steps.get(s, args.steps_lyapunov)
        if args.warmup < 1 or n < 1:
            raise UsageError("profile: --warmup and --steps must be >= 1")
        try:
            with sigterm_as_interrupt():
                entry["stages"][s] = profile_stage(
                    ds,
                    cfg,
                    s,
                    steps=n,
                    warmup=args.warmup,
                    seed=args.seed,
                    interval=args.interval,
                )
        except KeyboardInterrupt:
            print("interrupted; nothing written", file=sys.stderr)
            return 130
    entry.update(commit=git_commit() or "", machine=machine(), date=_now(), command=args.command)
    data = json.loads(out.read_text()) if out.is_file() else {}  # re-read: others may write
    data.setdefault("profiles", {})[key] = entry
    data["buckets"] = dict(BUCKET_DESCRIPTIONS)
    _write_text(out, json.dumps(data, indent=2) + "\n")
    print()
    print_profile(entry)
    print(f"\nwrote {repo_relative(out)}")
    return 0


# --- stability: verify and the field sweep --------------------------------------------------
def cmd_stability(args) -> int:
    from snmode_drake.analysis.field_sweep import field_sweep
    from snmode_drake.analysis.sweep_report import plot_basin
    from snmode_drake.runtime import load_model
    from snmode_drake.runtime.verify import verify
    from snmode_drake.scripting import git_commit, machine

    for name in ("starts", "max_steps", "points"):
        v = getattr(args, name)
        if v < 1:
            raise UsageError(f"--{name.replace('_', '-')}: must be >= 1, got {v}")
    paths = [Path(m) for m in args.model]
    for path in paths:
        if not path.is_file():
            raise UsageError(f"--model {path}: file not found")
    models = []
    for path in paths:
        try:
            models.append(load_model(path))
        except (ValueError, OSError) as e:
            raise UsageError(f"--model {path}: {e}") from None
    out = Path(args.out) if args.out else RESULTS / "manytasks-stability.json"
    if not out.parent.is_dir():
        raise UsageError(f"--out {out}: folder {out.parent} not found")
    data = json.loads(out.read_text()) if out.is_file() else {}
    data.setdefault("models", {})
    passed = True
    for path, model in zip(paths, models, strict=True):
        key = path.name
        if key in data["models"] and not args.force:
            old = data["models"][key]
            print(
                f"{key}: already in {out} (verify passed: {old['verify']['passed']}, sweep "
                f"passed: {old['sweep']['passed']}); skipped, --force to run again"
            )
            passed &= bool(old["verify"]["passed"] and old["sweep"]["passed"])
            continue
        print(
            f"{key}: verify on {args.points} points, then the field sweep from {args.starts} "
            "starts",
            flush=True,
        )
        ver = verify(model, points=args.points, seed=args.seed, progress=True)
        rep = field_sweep(
            model, starts=args.starts, seed=args.seed, max_steps=args.max_steps, progress=True
        )
        png = out.with_name(f"{out.stem}-{path.stem}.png")
        plot_basin(rep, png, title=f"{key}: field sweep from {args.starts} starts")
        summ = rep.summary()
        entry = {
            "model": repo_relative(path.resolve()),
            "model_config": model.config,
            "provenance": model.provenance,
            "alpha": model.alpha,
            "eps": model.eps,
            "verify": {k: v for k, v in ver.items() if not k.startswith("worst")},
            "sweep": rep.to_dict(),
            "figure": png.name,
            "command": args.command,
            "commit": git_commit() or "",
            "machine": machine(),
            "date": _now(),
        }
        # after every model, merged into the file as it is now (another run may have added one)
        data = json.loads(out.read_text()) if out.is_file() else {}
        data.setdefault("models", {})[key] = entry
        _write_text(out, json.dumps(data, indent=1) + "\n")
        passed &= bool(ver["passed"] and rep.passed)
        t = summ["time to converge"]
        print(
            f"{key}: verify {'passed' if ver['passed'] else 'FAILED'}; sweep "
            f"{summ['converged']}/{summ['starts'] - summ['on cut locus']} converged "
            f"(ended: {summ['ended']}), time to converge median {t['median']} max {t['max']}, "
            f"min rate / alpha {summ['rate']['min / alpha']}, bound excess max "
            f"{summ['bound excess']['max']}; {rep.elapsed_s:.0f} s; {out}, {png}",
            flush=True,
        )
    return 0 if passed else 1


# --- floor -------------------------------------------------------------------------------------
def cmd_floor(args) -> int:
    from snmode_drake.datasets import load
    from snmode_drake.scripting import git_commit, machine

    ks = parse_ks(args.ks)
    try:
        growths = parse_growths(args.growth)
    except ValueError as e:
        raise UsageError(str(e)) from None
    if args.stride < 1:
        raise UsageError(f"--stride: must be >= 1, got {args.stride}")
    root = check_root(args.root)
    out = Path(args.out) if args.out else RESULTS / "manytasks-floor.json"
    if not out.parent.is_dir():
        raise UsageError(f"--out {out}: folder {out.parent} not found")
    floors = {}
    for k in ks:
        dataset, tasks = multi_spec(k, root)
        check_files(root, tasks)
        ds = load(dataset, root=root)
        entry, line = floor_row(ds, growths, args.stride, PAPER_LOSS.get(k), "paper_loss")
        floors[str(k)] = {"dataset": dataset, "tasks": ",".join(tasks), **entry}
        print(f"k = {k} ({dataset}): {line}", flush=True)
    data = {
        "command": args.command,
        "stride": args.stride,
        "floors": floors,
        "commit": git_commit() or "",
        "machine": machine(),
        "date": _now(),
    }
    _write_text(out, json.dumps(data, indent=1) + "\n")
    print(f"wrote {repo_relative(out)}")
    return 0


# --- command line ------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog=SCRIPT, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = ap.add_subparsers(dest="experiment", required=True, metavar="SUBCOMMAND")

    def common(p, csv_name):
        p.add_argument("--seeds", default="0", help="comma-separated seeds (default 0)")
        p.add_argument("--config", default=None, help="YAML training config for every job")
        p.add_argument("--max-time", type=float, default=None, help="budget per model (s)")
        p.add_argument(
            "--root",
            default=str(DEFAULT_ROOT),
            help="RoboTasks9 folder (default ../shared/data/robottasks9 beside the repository)",
        )
        p.add_argument("--force", action="store_true", help="retrain jobs already in the CSV")
        p.add_argument("--progress", action="store_true", help="tqdm bars per stage")
        p.add_argument("--out", default=None, help=f"CSV (default results/{csv_name})")
        p.add_argument("--models", default=None, help="model folder (default results/models)")

    p = sub.add_parser(
        "single",
        help="each RoboTasks9 task alone on R3xS3",
        description="Train each RoboTasks9 task alone on R3xS3 (robottasks9:<task>), one job per "
        "(task, seed) in a fresh process; rows in results/manytasks-single.csv. Jobs already "
        "there are skipped unless --force.",
    )
    p.add_argument("--tasks", default=None, help="comma-separated tasks (default all nine)")
    common(p, "manytasks-single.csv")
    p = sub.add_parser(
        "multi",
        help="the first k tasks jointly on (R3xS3)^k",
        description="Train multi:<k> (the first k tasks jointly on (R3xS3)^k; k = 1: the first "
        "task alone) for each k, one job per (k, seed) in a fresh process; rows in "
        "results/manytasks-multi.csv. Jobs already there are skipped unless --force.",
    )
    p.add_argument(
        "--ks", default="2,3,5,7,9", help="comma-separated k in 1..9 (default 2,3,5,7,9)"
    )
    common(p, "manytasks-multi.csv")
    p = sub.add_parser(
        "fit",
        help="linear fit of training time against dimension; JSON and figure",
        description="Fit training time against dimension 6k (numpy.polyfit) over the rows of "
        "results/manytasks-multi.csv; write results/manytasks.json (fit, rows per k beside the "
        "paper's numbers) and results/manytasks.png. Recomputed every time (cheap).",
    )
    p.add_argument("--csv", default=None, help="rows (default results/manytasks-multi.csv)")
    p.add_argument("--json", default=None, help="output (default results/manytasks.json)")
    p.add_argument("--png", default=None, help="figure (default: the JSON's name, .png)")
    p = sub.add_parser(
        "profile",
        help="where the time of a training step goes (cProfile and sampling)",
        description="Profile a few steps of stage 3 (shoot_f) and stage 2 (lyapunov) on "
        "multi:<k>, grouped into networks, lyapunov, manifold, solver, other (module docstring). "
        "Stored under profiles/<k> in results/manytasks-profile.json; a k already there is "
        "printed and skipped unless --force.",
    )
    p.add_argument("--k", type=int, default=9, help="manipulators, 1..9 (default 9)")
    p.add_argument("--stages", default="shoot_f,lyapunov", help="default shoot_f,lyapunov")
    p.add_argument("--steps", type=int, default=20, help="profiled steps of stage 3 (default 20)")
    p.add_argument(
        "--steps-lyapunov", type=int, default=100, help="profiled steps of stage 2 (default 100)"
    )
    p.add_argument("--warmup", type=int, default=2, help="unprofiled steps first (default 2)")
    p.add_argument("--interval", type=float, default=1e-3, help="sampling interval (s)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--config", default=None, help="YAML training config")
    p.add_argument("--root", default=str(DEFAULT_ROOT), help="RoboTasks9 folder")
    p.add_argument("--force", action="store_true", help="profile again a k already stored")
    p.add_argument("--out", default=None, help="JSON (default results/manytasks-profile.json)")
    p = sub.add_parser(
        "stability",
        help="snmode verify and snmode sweep (field) on trained models",
        description="For each --model: the certificate (snmode verify) and the field sweep "
        "(snmode sweep, level field); both reports and the model's config under models/<file> "
        "in results/manytasks-stability.json, the basin picture beside it. A model already "
        "there is skipped unless --force. Exit status 0 when every model passed both.",
    )
    p.add_argument("--model", action="append", required=True, help="model file (repeatable)")
    p.add_argument("--starts", type=int, default=1000, help="sweep starts (default 1000)")
    p.add_argument(
        "--max-steps", type=int, default=10_000, help="step attempts per start (default 10000)"
    )
    p.add_argument("--points", type=int, default=100_000, help="verify points (default 100000)")
    p.add_argument("--seed", type=int, default=0, help="sampling seed (default 0)")
    p.add_argument("--force", action="store_true", help="check again a model already stored")
    p.add_argument("--out", default=None, help="JSON (default results/manytasks-stability.json)")
    p = sub.add_parser(
        "floor",
        help="the least loss a field that does not separate its solutions can reach",
        description="separation_floor of multi:<k> for each --growth (the least RMSE of a field "
        "whose solutions separate by at most that factor of their starts' distance) and the "
        "least growth at which it reaches the paper's loss; results/manytasks-floor.json.",
    )
    p.add_argument("--ks", default="2,3,4,5,6,7,8,9", help="comma-separated k (default 2..9)")
    p.add_argument("--growth", default="1,2,5", help="comma-separated factors (default 1,2,5)")
    p.add_argument("--stride", type=int, default=10, help="every n-th sample (default 10)")
    p.add_argument("--root", default=str(DEFAULT_ROOT), help="RoboTasks9 folder")
    p.add_argument("--out", default=None, help="JSON (default results/manytasks-floor.json)")
    return ap


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    args.command = _command(argv)
    from snmode_drake.scripting import git_commit

    git_commit()  # rows name the tree as the run starts, whatever is edited while it runs
    handler = {
        "single": cmd_single,
        "multi": cmd_multi,
        "fit": cmd_fit,
        "profile": cmd_profile,
        "stability": cmd_stability,
        "floor": cmd_floor,
    }[args.experiment]
    try:
        return handler(args)
    except UsageError as e:
        print(f"{SCRIPT} {args.experiment}: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    from snmode_drake.scripting import run_main

    raise SystemExit(run_main(main))
