"""One job of ``experiments/manytasks.py``: train a dataset with a seed and return its CSV row.

`train_job` trains in this process (a `snmode_drake.datasets.load_dataset` name, a seed and a
config in; the row's metrics and provenance out, as strings and numbers, and the model saved to
the models folder); `run_isolated` runs `train_job` in a fresh Python process, so that the row's
memory figures are the job's alone, and returns its row (KeyboardInterrupt if the job was
interrupted, JobFailed if it failed). `peak_rss` and `current_rss` read this process's resident
size from ``/proc/self/status``. `error_parts` splits a model's reproduction error into its
position and orientation parts.
"""

from __future__ import annotations

import datetime
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from experiments.lasa import config_tag, repo_relative
from snmode_drake.scripting import sigterm_as_interrupt
from training.run_specs import config_name

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"


def _proc_status_mib(field: str) -> float | None:
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith(field + ":"):
                    return int(line.split()[1]) / 1024.0  # kB
    except OSError:
        return None
    return None


def peak_rss() -> tuple[float, str]:
    """``(MiB, source)``: this process's peak resident size (``VmHWM``; else ``ru_maxrss``)."""
    hwm = _proc_status_mib("VmHWM")
    if hwm is not None:
        return hwm, "VmHWM"
    import resource

    kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return kib / (1024.0 if sys.platform != "darwin" else 1024.0**2), "ru_maxrss"


def current_rss() -> float | None:
    return _proc_status_mib("VmRSS")


def error_parts(model, ds, cfg) -> dict[str, float]:
    """Position and orientation parts of the reproduction error: the model's solutions from each
    demo's first point (its training solver and method) against the demos on the trainer's
    strided grid (the grid of `Trainer.evaluate`); see the docstring of
    ``experiments/manytasks.py``."""
    import numpy as np
    import torch

    from snmode_drake.analysis.metrics import strided_indices
    from snmode_drake.manifolds import Euclidean, Sphere

    m = ds.manifold
    comps = getattr(m, "components", (m,))
    slices = getattr(m, "slices", (slice(0, m.ambient_size),))
    idx = strided_indices(ds.n_samples, cfg.stride)
    dtype = model.x_e.dtype
    demos = torch.as_tensor(np.array(ds.demos[:, idx]), dtype=dtype)
    t = torch.as_tensor(ds.times[idx] - ds.times[0], dtype=dtype)
    with torch.no_grad():
        sol = model.solve(demos[:, 0], t, solver=cfg.solver, method=cfg.method).movedim(0, 1)
    pos2 = torch.zeros(demos.shape[:2], dtype=dtype)
    ori2 = torch.zeros(demos.shape[:2], dtype=dtype)
    for c, s in zip(comps, slices, strict=True):
        d2 = c.sqdist(sol[..., s], demos[..., s])
        if isinstance(c, Euclidean):
            pos2 = pos2 + d2
        elif isinstance(c, Sphere):
            ori2 = ori2 + d2
        else:
            raise ValueError(f"{ds.name}: no position/orientation split for component {c.name}")
    unit = float(ds.meta.get("to_paper_units", 100.0))
    p2, o2 = float(pos2.mean()), float(ori2.mean())
    return {
        "rmse_recomputed": (p2 + o2) ** 0.5,
        "rmse_paper_units": (unit**2 * p2 + o2) ** 0.5,
        "rmse_position_m": p2**0.5,
        "rmse_position_cm": unit * p2**0.5,
        "rmse_orientation_rad": o2**0.5,
    }


def train_job(
    dataset: str,
    seed: int,
    *,
    root=None,
    config=None,
    max_time: float | None = None,
    progress: bool = False,
    models: str | Path | None = None,
    command: str = "",
    isolated: bool = False,
) -> dict:
    """Train ``dataset`` (a `snmode_drake.datasets.load_dataset` name) with ``seed`` in this
    process and return the row's metrics and provenance (the columns of
    `experiments.manytasks.METRICS`). ``config``: a `TrainConfig`, a YAML path, or None for the
    defaults of the dataset's manifold. The memory figures are this process's: per job only in
    a fresh process (`run_isolated`, which passes ``isolated=True``)."""
    import numpy as np

    from snmode_drake.datasets import load_dataset
    from snmode_drake.scripting import git_commit, machine
    from training.config import TrainConfig, default_config, for_dataset, resolve_config
    from training.run import save_result
    from training.trainer import Trainer

    ds = load_dataset(dataset, str(root) if root is not None else None)
    if isinstance(config, TrainConfig):
        cfg, cfg_name = config, "given"
    elif config:
        cfg, cfg_name = resolve_config(config, ds.manifold), config_name(config)
    else:
        cfg, cfg_name = default_config(ds.manifold), "default"
    cfg = for_dataset(cfg, ds)  # stride 0: from the demos
    trainer = Trainer(ds, cfg, seed=seed, max_time=max_time, progress=progress)
    git_commit()  # a job's own process: the tree as its training starts
    rss0 = current_rss()
    result = trainer.run()
    if result.interrupted:
        raise KeyboardInterrupt
    parts = error_parts(result.model, ds, cfg)
    models = Path(models) if models else RESULTS / "models"
    models.mkdir(parents=True, exist_ok=True)
    path = models / f"manytasks-{dataset.replace(':', '-')}-s{seed}{config_tag(config)}.npz"
    save_result(path, ds, cfg, result, command, seed=seed, max_time=max_time)
    peak, source = peak_rss()
    return {
        "rmse": f"{result.rmse:.6g}",
        "rmse_paper_units": f"{parts['rmse_paper_units']:.6g}",
        "rmse_position_m": f"{parts['rmse_position_m']:.6g}",
        "rmse_position_cm": f"{parts['rmse_position_cm']:.6g}",
        "rmse_orientation_rad": f"{parts['rmse_orientation_rad']:.6g}",
        "rmse_per_demo": json.dumps([round(v, 6) for v in result.rmse_per_demo]),
        "time_s": f"{result.elapsed:.2f}",
        "stage_times_s": json.dumps({k: round(v, 2) for k, v in result.stage_times.items()}),
        "peak_rss_mib": f"{peak:.1f}",
        "rss_before_training_mib": "" if rss0 is None else f"{rss0:.1f}",
        "peak_rss_source": f"{'child' if isolated else 'in-process'} {source}",
        "nonfinite_steps": result.nonfinite_steps,
        "diverged": result.diverged or "",
        "time_cut": json.dumps(result.time_cut) if result.time_cut else "",
        "solver": cfg.solver,
        "method": cfg.method,
        "stride": cfg.stride,
        "config": cfg_name,
        "max_time": "" if max_time is None else max_time,
        "model": repo_relative(path),
        "commit": git_commit() or "",
        "machine": machine(),
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "command": command,
        "_check": float(np.abs(parts["rmse_recomputed"] - result.rmse)),
    }


class JobFailed(RuntimeError):
    """The job's process failed: its error, or its exit status."""


_CHILD = (
    "import sys; sys.path.insert(0, sys.argv[1]); "
    "from experiments.manytasks_job import _child_main; "
    "raise SystemExit(_child_main(*sys.argv[2:]))"
)


def run_isolated(spec: dict) -> dict:
    """`train_job` with ``spec``'s keyword arguments in a fresh Python process (per-job peak
    memory); KeyboardInterrupt if the job was interrupted, JobFailed if it failed."""
    with tempfile.TemporaryDirectory(prefix="manytasks-") as tmp:
        spec_path, out_path = Path(tmp) / "spec.json", Path(tmp) / "row.json"
        from snmode_drake.scripting import git_commit

        spec_path.write_text(json.dumps({"job": spec, "commit": git_commit()}))
        proc = subprocess.run(
            [sys.executable, "-c", _CHILD, str(ROOT), str(spec_path), str(out_path)], cwd=ROOT
        )
        if proc.returncode == 130:
            raise KeyboardInterrupt
        out = json.loads(out_path.read_text()) if out_path.is_file() else {}
        if proc.returncode != 0 or "row" not in out:
            raise JobFailed(out.get("error") or f"the job's process exited with {proc.returncode}")
        return out["row"]


def _child_main(spec_path: str, out_path: str) -> int:
    from snmode_drake.scripting import pin_commit

    spec = json.loads(Path(spec_path).read_text())
    pin_commit(spec["commit"])  # the tree as the runner started, not as it is now
    try:
        with sigterm_as_interrupt():
            row = train_job(**spec["job"], isolated=True)
    except KeyboardInterrupt:
        return 130
    except Exception as e:  # reported by the parent
        import traceback

        traceback.print_exc()
        Path(out_path).write_text(json.dumps({"error": f"{type(e).__name__}: {e}"}))
        return 1
    Path(out_path).write_text(json.dumps({"row": row}))
    return 0
