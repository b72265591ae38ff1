"""Training as a library call: `TrainRequest` says what to train, `prepare` checks it and
loads the dataset and config, `train` runs the trainer and writes the model file with its
provenance (`save_result`). `snmode train` (`snmode_drake.cli.train`) parses its flags into a
`TrainRequest` and prints what `train` returns; the experiments call `save_result` with their
own trainer's result.

Everything that can be checked is checked in `prepare`, before training starts: the dataset (a
name or a ``.npz`` / ``.csv`` file of one's own demonstrations), the solver, the config file and
the output path. Ctrl-C or SIGTERM stops training and still writes the best model so far
(atomically: never a half-written file; an existing file is never replaced by an interrupted
run).
"""

from __future__ import annotations

import dataclasses
import shlex
import time
from pathlib import Path

from snmode_drake.scripting import git_commit, machine, sigterm_as_interrupt

#: stretches of steps per stage that a model file's learning curves keep (`training_curves`)
CURVE_POINTS = 200


@dataclasses.dataclass(frozen=True)
class TrainRequest:
    """What to train: the arguments of ``snmode train`` (its ``--help`` says each one).

    ``dataset`` a registry name or a ``.npz`` / ``.csv`` file (``manifold`` for a CSV, ``root``
    for the RoboTasks9 files); ``config`` a YAML file or ``spec:NAME``, then each of ``sets``
    (``"stage.field=value"``); ``solver`` / ``method`` / ``direct`` override the config;
    ``max_time`` seconds shared by the stages (None or inf: no limit); ``init`` a model file to
    fine-tune, minimising ``fine_tune_loss`` (``"rmse"``, the default, or ``"shooting"``);
    ``out`` the ``.npz`` to write, which must not exist unless ``force``; ``threads`` torch
    threads; ``quiet`` no progress bars.
    """

    dataset: str
    out: str
    solver: str | None = None
    method: str | None = None
    config: str | None = None
    sets: tuple[str, ...] = ()
    seed: int = 0
    max_time: float | None = None
    direct: bool = False
    init: str | None = None
    fine_tune_loss: str | None = None
    force: bool = False
    root: str | None = None
    manifold: str | None = None
    threads: int = 1
    quiet: bool = False

    @property
    def loss(self) -> str:
        """What ``init`` fine-tuning minimises: ``fine_tune_loss``, by default the RMSE."""
        return self.fine_tune_loss or "rmse"

    def command(self) -> str:
        """The ``snmode train`` command line that makes this request."""
        parts = ["snmode", "train", "--dataset", self.dataset]
        for flag, value in (
            ("--solver", self.solver),
            ("--method", self.method),
            ("--config", self.config),
            ("--init", self.init),
            ("--fine-tune-loss", self.fine_tune_loss),
            ("--seed", self.seed),
            ("--max-time", self.max_time),
            ("--out", self.out),
        ):
            if value is not None:
                parts += [flag, str(value)]
        for item in self.sets:
            parts += ["--set", shlex.quote(item)]
        if self.direct:
            parts.append("--direct")
        return " ".join(parts)


@dataclasses.dataclass(frozen=True)
class TrainJob:
    """A checked `TrainRequest`: its dataset, the resolved config, the model to fine-tune
    (``start``, or None) and the time budget (None: no limit)."""

    request: TrainRequest
    ds: object
    cfg: object
    start: object = None
    max_time: float | None = None


@dataclasses.dataclass(frozen=True)
class TrainOutcome:
    """What `train` did: the file written (``out``; ``OUT.interrupted.npz`` when an interrupted
    run met an existing file, which is then left as it was: ``kept`` true), the trainer's
    result and the wall-clock seconds."""

    job: TrainJob
    out: Path
    result: object
    elapsed: float
    kept: bool = False


def prepare(req: TrainRequest) -> TrainJob:
    """Dataset and config of ``req``, checked before any work: ValueError (a ConfigError or
    FileNotFoundError for a missing file) naming the argument."""
    from snmode_drake.datasets import load_dataset
    from snmode_drake.fileio import check_output
    from training.config import apply_sets, config_from_dict, for_dataset, resolve_config

    sets = list(req.sets)
    max_time = req.max_time
    if max_time is not None and not max_time > 0:
        raise ValueError(f"--max-time: must be a positive number of seconds, got {max_time}")
    if max_time == float("inf"):
        max_time = None  # no limit, as without the option
    check_output(req.out, "--out", suffixes=(".npz",), force=req.force)
    if req.init is not None and req.direct:
        raise ValueError("--init and --direct: --init fine-tunes a model (stage 4 alone from it)")
    if req.init is None and req.fine_tune_loss is not None:
        raise ValueError("--fine-tune-loss: only with --init (what fine-tuning a model minimises)")
    if req.fine_tune_loss not in (None, "rmse", "shooting"):
        raise ValueError(f"--fine-tune-loss: rmse or shooting, got {req.fine_tune_loss!r}")
    ds = load_dataset(req.dataset, req.root, req.manifold)
    start = load_start_model(req.init, ds) if req.init is not None else None
    if not req.config and start is not None and start.provenance.get("train_config"):
        cfg = apply_sets(config_from_dict(start.provenance["train_config"], ds.manifold), sets)
    else:
        cfg = resolve_config(req.config, ds.manifold, sets)
    if start is not None:
        # the architecture is the model file's; fine-tuning is stage 4 (or 3) whatever the
        # config says
        cfg = cfg.replace(model=start.config, direct=False)
    changes = {}
    if req.solver is not None:
        changes["solver"] = req.solver
    if req.method is not None:
        changes["method"] = req.method
    if req.direct:
        changes["direct"] = True
    if changes:
        cfg = cfg.replace(**changes)
    cfg = for_dataset(cfg, ds)  # stride 0: from the demos, recorded as resolved
    return TrainJob(req, ds, cfg, start, max_time)


def load_start_model(path: str, ds):
    """The torch model of ``--init``'s file, checked against the dataset: ValueError naming the
    mismatch (another manifold, another equilibrium than the dataset's goal)."""
    import numpy as np

    from snmode_drake.model.snmode import SNMODE
    from snmode_drake.runtime.modelfile import ModelFileError

    p = Path(path)
    if not p.is_file():
        raise ValueError(f"--init {path}: not found")
    try:
        model = SNMODE.load(p)
    except (ModelFileError, KeyError, ValueError, OSError) as e:
        raise ValueError(f"--init {path}: not a model file snmode can read ({e})") from None
    if model.manifold.name != ds.manifold.name:
        raise ValueError(
            f"--init {path}: a model on {model.manifold.name}, the dataset {ds.name} is on "
            f"{ds.manifold.name}"
        )
    x_e = model.x_e.detach().numpy()
    gap = float(ds.manifold.dist(x_e, ds.goal))
    scale = float(np.mean(ds.goal_distances())) or 1.0
    if not gap <= 1e-6 * scale:
        raise ValueError(
            f"--init {path}: its equilibrium is {gap:.3g} from the goal of {ds.name} (the "
            "equilibrium is fixed by construction; a model for another goal cannot be tuned to it)"
        )
    return model


def stage_rmse_text(stage_rmse: dict[str, float]) -> str:
    """``TrainResult.stage_rmse`` as ``"tangent (g) 0.133, ..., shoot_f (f) 0.078"``."""
    from training.trainer import STAGE_FIELD

    return ", ".join(
        f"{name} ({STAGE_FIELD.get(name, 'f')}) {v:.4g}" for name, v in stage_rmse.items()
    )


def provenance(
    ds, cfg, result, command: str, *, seed: int, max_time, init=None, loss: str = "rmse"
) -> dict:
    """The provenance a model file holds: the command, dataset, config, seed and budget,
    commit and machine, times and RMSE per stage, learning curves; with ``init`` (the model
    file fine-tuned, minimising ``loss``) what that file's own provenance says."""
    return {
        "command": command,
        "dataset": ds.name,
        "dataset_meta": ds.meta,
        "solver": cfg.solver,
        "method": cfg.method,
        "stride": cfg.stride,
        "direct": cfg.direct,
        "train_config": cfg.to_dict(),
        "seed": seed,
        "max_time": max_time,
        "commit": git_commit(),
        "machine": machine(),
        "elapsed_s": round(result.elapsed, 3),
        "stage_times_s": {k: round(v, 3) for k, v in result.stage_times.items()},
        "stage_rmse": result.stage_rmse,
        "rmse": result.rmse,
        "rmse_per_demo": result.rmse_per_demo,
        "interrupted": result.interrupted,
        "diverged": result.diverged,
        "nonfinite_steps": result.nonfinite_steps,
        "rollbacks": result.rollbacks,
        "time_cut": result.time_cut,
        **({"init": init_record(init, result, loss)} if init else {}),
        "curves": training_curves(result.history),
    }


def training_curves(history: list[dict], points: int = CURVE_POINTS) -> dict:
    """The run's learning curves, small enough for the model file (`snmode eval --curve` draws
    them): per stage the mean loss over at most ``points`` equal stretches of its steps
    (``{"step": [last step of each], "loss": [...]}``), and under ``"rmse"`` the best
    reproduction RMSE of stages 3 and 4 in each stretch of their evaluations, its step counted
    from the start of stage 3; six significant digits each."""
    import numpy as np

    curves: dict[str, dict[str, list]] = {}
    for stage in dict.fromkeys(row["stage"] for row in history):
        rows = [r for r in history if r["stage"] == stage]
        steps, losses = [], []
        for part in np.array_split(np.arange(len(rows)), min(points, len(rows))):
            vals = [rows[i]["loss"] for i in part]
            steps.append(int(rows[part[-1]]["step"]))
            losses.append(float(f"{np.mean(vals):.6g}"))
        curves[stage] = {"step": steps, "loss": losses}
    stage_3 = sum(r["stage"] == "shoot_f" for r in history)
    evals = [
        {**r, "step": r["step"] + (stage_3 if r["stage"] == "reproduce" else 0)}
        for r in history
        if "rmse" in r and np.isfinite(r["rmse"])
    ]
    if evals:
        steps, best = [], []
        for part in np.array_split(np.arange(len(evals)), min(points, len(evals))):
            i = min(part, key=lambda k: evals[k]["rmse"])
            steps.append(int(evals[i]["step"]))
            best.append(float(f"{evals[i]['rmse']:.6g}"))
        curves["rmse"] = {"step": steps, "rmse": best}
    return curves


def init_record(path: str, result, loss: str) -> dict:
    """What a fine-tuned model's provenance says of the model it started from."""
    from snmode_drake.runtime.modelfile import read_model_file

    prov = read_model_file(path).meta.get("provenance", {})
    return {
        "path": str(path),
        "sha256": file_sha256(path),
        "start_rmse": result.start_rmse,
        "loss": loss,
        **{k: prov[k] for k in ("command", "commit", "rmse", "seed", "elapsed_s") if k in prov},
    }


def file_sha256(path: str) -> str:
    import hashlib

    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def save_result(
    path, ds, cfg, result, command: str, *, seed: int, max_time, init=None, loss: str = "rmse"
):
    """Write ``result.model`` to ``path`` (atomically) with its `provenance` and the demos on
    the training grid; returns the path written."""
    from snmode_drake.analysis.metrics import strided_indices

    idx = strided_indices(ds.n_samples, cfg.stride)
    return result.model.save(
        path,
        provenance=provenance(
            ds, cfg, result, command, seed=seed, max_time=max_time, init=init, loss=loss
        ),
        demos=ds.demos[:, idx],
        demo_times=ds.times[idx],
    )


def trainer_for(job: TrainJob):
    """The `training.trainer.Trainer` of a prepared job (ValueError on a config the trainer
    refuses)."""
    from training.trainer import Trainer

    req = job.request
    return Trainer(
        job.ds,
        job.cfg,
        seed=req.seed,
        max_time=job.max_time,
        progress=not req.quiet,
        threads=req.threads,
        model=job.start,
        fine_tune=job.start is not None,
        fine_tune_loss=req.loss,
    )


def describe(job: TrainJob) -> str:
    """One line on what the job trains (dataset, solver, stride, mode, seed)."""
    ds, cfg, req = job.ds, job.cfg, job.request
    mode = "direct" if cfg.direct else "three-stage"
    if job.start is not None:
        loss = "reproduction loss" if req.loss == "rmse" else "multiple shooting"
        stage = cfg.reproduce if req.loss == "rmse" else cfg.shoot_f
        mode = f"fine-tuning {req.init} ({stage.steps} steps, {loss})"
    return (
        f"training {ds.name} on {ds.manifold.name}: {ds.n_demos} demos x {ds.n_samples} "
        f"samples, solver {cfg.solver}/{cfg.method}, stride {cfg.stride}, {mode}, seed {req.seed}"
    )


def train(job: TrainJob, trainer=None, command: str | None = None) -> TrainOutcome:
    """Run ``job`` (with ``trainer``, default `trainer_for`) and write its model file; Ctrl-C
    or SIGTERM ends training early and the best model so far is written
    (``result.interrupted``), to ``OUT.interrupted.npz`` where ``out`` existed. ``command``:
    what the provenance records (default: the request's own command line)."""
    req = job.request
    trainer = trainer or trainer_for(job)
    command = command or req.command()
    git_commit()  # the tree as training starts (see git_commit)
    t0 = time.perf_counter()
    out = Path(req.out)
    existed = out.exists()
    with sigterm_as_interrupt():
        result = trainer.run()
    kept = bool(result.interrupted and existed)
    if kept:
        from snmode_drake.fileio import interrupted_path

        out = interrupted_path(out)  # an interrupted run never replaces a file
    out = save_result(
        out,
        job.ds,
        job.cfg,
        result,
        command,
        seed=req.seed,
        max_time=job.max_time,
        init=req.init,
        loss=req.loss,
    )
    return TrainOutcome(job, Path(out), result, time.perf_counter() - t0, kept)


def config_command(*, dataset=None, manifold=None, root=None, config=None, sets=()) -> str:
    """The ``snmode config`` command that makes this config (without --out and --header)."""
    parts = ["snmode", "config"]
    for flag, value in (
        ("--dataset", dataset),
        ("--manifold", manifold),
        ("--root", root),
        ("--config", config),
    ):
        if value is not None:
            parts += [flag, value]
    for item in sets:
        parts += ["--set", item]
    return shlex.join(parts)


def resolve_for(*, dataset=None, manifold=None, root=None, config=None, sets=()):
    """The `training.config.TrainConfig` that ``snmode train`` would use: the defaults of the
    manifold of ``dataset`` (or of ``manifold``; neither: the general defaults), then the
    ``config`` file, then each of ``sets``. ConfigError / ValueError / FileNotFoundError name
    the argument."""
    from snmode_drake.datasets import load_dataset
    from training.config import resolve_config

    if dataset is not None:
        manifold = load_dataset(dataset, root, manifold).manifold
    return resolve_config(config, manifold, list(sets))
