"""``snmode tune``: an Optuna search over learning rates, durations and shot lengths.

Each trial trains one model with `training.trainer.Trainer` on the tuned config and returns its
final reproduction RMSE (`TrainResult.rmse`, the paper's loss on the strided grid), which the
study minimises. Every trial trains with the same ``--seed``, so trials differ only by their
hyperparameters.

Search space: `training.search_space` (its docstring), around the base config ``base``
(``--config``, else the documented defaults for the dataset's manifold).

Trials whose training diverged (`TrainResult.diverged`) or whose RMSE is not finite are
*pruned* (`optuna.TrialPruned`, the reason kept in the trial's ``pruned`` attribute): they never
become the best trial, and the TPE sampler counts them among the bad ones. So are trials that
``--max-time-per-trial`` stopped before a stage's configured steps (`TrainResult.time_cut`; the
RMSE of that shorter training is kept as ``rmse_time_cut``): the config written as the best
must train, without a time limit, to the best trial's RMSE. A trial that raises a
``RuntimeError`` (numerical failure inside torch) or numpy's ``LinAlgError`` is marked failed
and the study goes on.

Each complete trial records as user attributes: ``config`` (the full `TrainConfig` dict),
``elapsed_s`` (training time), ``stage_times_s``, ``stage_rmse``, ``rmse_per_demo``,
``nonfinite_steps``, ``seed``, ``commit`` and ``machine``.

Storage: ``sqlite:///<out>.db`` beside the output YAML by default; ``--storage`` takes any
Optuna RDB URL (``postgresql://user@host/db``, ``mysql+pymysql://...``; the driver must be
installed). The study is opened with ``load_if_exists=True``: to share one study between
processes or machines, run the same command with the same ``--storage`` and ``--study`` on each
(a server database across machines: SQLite is for one machine), and give each process its own
``--sampler-seed`` so that their first, random, trials differ. ``--trials N`` is the number of
trials *this* process runs; a second run with the same storage resumes the study. ``--trials 0``
runs none: it writes the best config and the record of an existing study as it stands (after
processes that shared it were stopped, say); it never creates a study or database.

Output: the best config so far, written atomically with `dump_config` after every trial that
improves on it (and on Ctrl-C), loadable by ``snmode train --config``; beside it
``<out>.tune.json`` (or ``--record FILE``) records the study, storage (password hidden), best
trial, trial counts, every trial's RMSE (``trial_values``), the command and every command that
added trials to the study (``study_commands``, one ``command:<time>-<id>`` study attribute per
command). The YAML starts with comment lines saying the same: trial, RMSE, study, base config,
record, commands, and the ``snmode train`` command that trains it. Progress goes to stderr,
one line per trial; the summary table to stdout. Exit status 0, 1 when the study has no complete
trial, 2 on bad input (checked before any trial), 130 after Ctrl-C or SIGTERM (the best config
so far is written, and the trial that was running is marked failed, so that a study stopped by
``kill`` or a batch scheduler is left with no trial stuck in the running state).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import shlex
import sys
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import optuna

from snmode_drake.checks import check_positive
from snmode_drake.fileio import check_output, write_atomic
from snmode_drake.scripting import sigterm_as_interrupt
from training.config import (
    ConfigError,
    TrainConfig,
    config_from_dict,
    dump_config,
    for_dataset,
)
from training.search_space import base_params, max_shot_length, suggest

if TYPE_CHECKING:
    from snmode_drake.datasets import Dataset

# a numerical failure in one trial's training (torch's errors, numpy's linear algebra in the
# fused field): that trial is marked failed and the study goes on
TRIAL_ERRORS = (RuntimeError, np.linalg.LinAlgError)


# --- the command ------------------------------------------------------------------------


@dataclass(frozen=True)
class TuneJob:
    """Everything `run_tune` checked before the first trial."""

    dataset: Dataset
    base: TrainConfig
    out: Path
    sidecar: Path
    storage: str
    study_name: str
    trials: int
    timeout: float | None
    max_time_per_trial: float | None
    seed: int
    sampler_seed: int
    max_shot: int
    command: str
    base_path: str | None = None  # --config, None for the manifold's defaults
    base_sets: tuple[str, ...] = ()  # the --set arguments applied over it
    train_command: str = ""  # the `snmode train` that trains the best config


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", text).strip("-.") or "study"


@dataclasses.dataclass(frozen=True)
class TuneRequest:
    """What to tune: the arguments of ``snmode tune`` (its ``--help`` says each one).

    ``dataset`` (with ``root`` / ``manifold`` as for training), ``config`` the base config
    (a file or ``spec:NAME``) with ``sets`` over it, ``solver`` / ``method`` over those;
    ``trials`` to run (0: only write what the study holds), ``timeout`` seconds for all of
    them and ``max_time`` for each; ``seed`` the training seed, ``sampler_seed`` TPE's (None:
    ``seed``); ``study`` its name and ``storage`` an Optuna RDB URL (None: SQLite beside
    ``out``); ``out`` the best config's YAML and ``record`` its JSON record (None: beside
    ``out``), replaced only when they are this study's own or with ``force``. ``jobs``: worker
    processes sharing the ``trials`` (`_run`).
    """

    dataset: str
    trials: int
    config: str | None = None
    sets: tuple[str, ...] = ()
    solver: str | None = None
    method: str | None = None
    max_time: float | None = None
    timeout: float | None = None
    seed: int = 0
    sampler_seed: int | None = None
    study: str | None = None
    storage: str | None = None
    out: str | None = None
    record: str | None = None
    force: bool = False
    root: str | None = None
    manifold: str | None = None
    jobs: int = 1


def prepare_tune(req: TuneRequest) -> TuneJob:
    """Check the command line and build the `TuneJob`; ValueError (ConfigError) naming the
    problem on bad input."""
    from snmode_drake.datasets import load_dataset
    from training.config import resolve_config
    from training.trainer import Trainer

    if req.trials < 0:  # 0: write what the study holds, run nothing
        raise ValueError(f"--trials: must be a positive integer or 0, got {req.trials}")
    if isinstance(req.jobs, bool) or not isinstance(req.jobs, int) or req.jobs < 1:
        raise ValueError(f"--jobs: must be a positive integer, got {req.jobs!r}")
    for flag, value in (("--timeout", req.timeout), ("--max-time-per-trial", req.max_time)):
        if value is not None:
            check_positive(flag, value, unit="seconds")
    if req.out is not None:
        _check_suffix("--out", req.out, (".yaml", ".yml"), "the best training config")
    record = req.record
    if record is not None:
        _check_suffix("--record", record, (".json",), "the study's record")
    ds = load_dataset(req.dataset, req.root, req.manifold)
    sets = req.sets
    base = resolve_config(req.config, ds.manifold, sets)
    changes = {k: v for k, v in (("solver", req.solver), ("method", req.method)) if v}
    base = base.replace(**changes) if changes else base
    Trainer(ds, base, seed=req.seed, progress=False)  # the data suit the base config
    study_name = req.study or f"{_slug(ds.name)}-{base.solver}"
    out = Path(req.out) if req.out is not None else Path(f"{_slug(study_name)}.yaml")
    sidecar = Path(record) if record is not None else out.with_suffix(".tune.json")
    # a study run again (more trials, the same storage) rewrites its own config and record;
    # any other existing file only with --force
    own = _records_study(sidecar, study_name)
    force = own or req.force
    check_output(str(out), "--out", force=force)
    check_output(str(sidecar), "--record", force=force)
    storage = req.storage or f"sqlite:///{out.with_suffix('.db').resolve()}"
    return TuneJob(
        dataset=ds,
        base=base,
        out=out,
        sidecar=sidecar,
        storage=storage,
        study_name=study_name,
        trials=req.trials,
        timeout=req.timeout,
        max_time_per_trial=req.max_time,
        seed=req.seed,
        sampler_seed=req.seed if req.sampler_seed is None else req.sampler_seed,
        max_shot=max_shot_length(ds.n_samples, for_dataset(base, ds).stride),
        command=_command(req),
        base_path=req.config,
        base_sets=sets,
        train_command=shlex.join(
            [
                "snmode",
                "train",
                "--dataset",
                req.dataset,
                *(["--root", req.root] if req.root else []),
                *(["--manifold", req.manifold] if req.manifold else []),
                "--config",
                str(out),
                "--seed",
                str(req.seed),
                "--out",
                "MODEL.npz",
            ]
        ),
    )


def _check_suffix(flag: str, path: str, suffixes: tuple[str, ...], what: str) -> None:
    """ValueError unless ``path`` (given by ``flag``) names a ``suffixes[0]`` file."""
    if Path(path).suffix.lower() not in suffixes:
        raise ValueError(f"{flag} {path}: give a {suffixes[0]} file name ({what})")


def _records_study(sidecar: Path, study_name: str) -> bool:
    """Whether ``sidecar`` is the JSON record `run_tune` wrote for the study ``study_name``."""
    try:
        return json.loads(sidecar.read_text()).get("study") == study_name
    except (OSError, ValueError, AttributeError):
        return False


def _command(req: TuneRequest) -> str:
    if sys.argv[1:2] == ["tune"]:
        return shlex.join(["snmode", *sys.argv[1:]])
    parts = ["snmode", "tune", "--dataset", req.dataset, "--trials", str(req.trials)]
    for flag, value in (
        ("--storage", req.storage),
        ("--study", req.study),
        ("--solver", req.solver),
        ("--method", req.method),
        ("--config", req.config),
        ("--max-time-per-trial", req.max_time),
        ("--seed", req.seed),
        ("--sampler-seed", req.sampler_seed),
        ("--timeout", req.timeout),
        ("--out", req.out),
        ("--root", req.root),
        ("--manifold", req.manifold),
        ("--jobs", req.jobs if req.jobs != 1 else None),
    ):
        if value is not None:
            parts += [flag, str(value)]
    for item in req.sets:
        parts += ["--set", item]
    return shlex.join(parts)


def open_study(job: TuneJob) -> optuna.Study:
    """The study ``job.study_name`` in ``job.storage``, created if missing, with a TPE sampler
    seeded by ``sampler_seed`` plus the number of trials already there (so a resumed study
    does not replay its first random trials). ValueError if it cannot be opened or belongs to
    another dataset or solver."""
    sqlite = job.storage.removeprefix("sqlite:///")
    if job.trials == 0 and sqlite != job.storage and not Path(sqlite).is_file():
        raise ValueError(f"--trials 0: no study database at {sqlite} (it writes an existing one's)")
    try:
        storage = optuna.storages.RDBStorage(job.storage)
    except Exception as e:  # sqlalchemy, driver and URL errors alike
        raise ValueError(f"--storage {hide_password(job.storage)}: cannot open ({e})") from None
    try:
        existing = optuna.load_study(study_name=job.study_name, storage=storage)
        n_before = len(existing.get_trials(deepcopy=False))
    except KeyError:
        existing, n_before = None, 0
    if existing is None and job.trials == 0:
        raise ValueError(
            f"--trials 0: no study {job.study_name} in {hide_password(job.storage)} "
            "(it writes the best config of an existing study)"
        )
    if existing is not None:
        if existing.direction != optuna.study.StudyDirection.MINIMIZE:
            raise ValueError(f"study {job.study_name}: exists and does not minimise")
        attrs = existing.user_attrs
        for key, mine in (("dataset", job.dataset.name), ("solver", job.base.solver)):
            if attrs.get(key, mine) != mine:
                raise ValueError(
                    f"study {job.study_name} in {hide_password(job.storage)}: belongs to "
                    f"{key} {attrs[key]!r}, not {mine!r} (choose another --study)"
                )
    study = optuna.create_study(
        storage=storage,
        study_name=job.study_name,
        sampler=optuna.samplers.TPESampler(seed=job.sampler_seed + n_before),
        direction="minimize",
        load_if_exists=True,
    )
    if existing is None:
        study.set_user_attr("dataset", job.dataset.name)
        study.set_user_attr("solver", job.base.solver)
        study.set_user_attr("base_config", job.base.to_dict())
        study.enqueue_trial(base_params(job.base, max_shot=job.max_shot))
    if job.trials > 0:  # each command that added trials, for the record
        # an attribute of its own per command: processes opening one study at the same moment
        # would lose each other's in a read-modify-write of one list
        key = f"{COMMAND_ATTR}{time.time_ns():020d}-{uuid.uuid4().hex[:8]}"
        study.set_user_attr(key, job.command)
    return study


COMMAND_ATTR = "command:"


def study_commands(study: optuna.Study) -> list[str]:
    """The commands that added trials to ``study``, oldest first: the ``commands`` list that
    studies of before kept, then one ``command:<time>-<id>`` attribute per command."""
    attrs = study.user_attrs
    keyed = sorted(k for k in attrs if k.startswith(COMMAND_ATTR))
    return [*attrs.get("commands", []), *(attrs[k] for k in keyed)]


def hide_password(url: str) -> str:
    """``url`` with its password replaced by ``***`` (for files and terminals)."""
    try:
        from sqlalchemy.engine import make_url

        return make_url(url).render_as_string(hide_password=True)
    except Exception:  # not a URL sqlalchemy parses: show it as given
        return url


class Objective:
    """Trains one model per trial and returns its RMSE (see the module docstring)."""

    def __init__(self, job: TuneJob):
        from snmode_drake.scripting import git_commit, machine

        self.job = job
        self.commit = git_commit()
        self.machine = machine()

    def __call__(self, trial: optuna.Trial) -> float:
        from training.trainer import Trainer

        job = self.job
        cfg = suggest(trial, job.base, max_shot=job.max_shot)
        trial.set_user_attr("config", cfg.to_dict())
        trial.set_user_attr("seed", job.seed)
        trial.set_user_attr("commit", self.commit)
        trial.set_user_attr("machine", self.machine)
        trial.set_user_attr("pid", os.getpid())  # which process of --jobs ran it
        try:
            trainer = Trainer(
                job.dataset, cfg, seed=job.seed, max_time=job.max_time_per_trial, progress=False
            )
            result = trainer.run()
        except TRIAL_ERRORS as e:
            trial.set_user_attr("error", f"{type(e).__name__}: {e}")
            raise
        if result.interrupted:
            raise KeyboardInterrupt
        trial.set_user_attr("elapsed_s", round(result.elapsed, 3))
        trial.set_user_attr(
            "stage_times_s", {k: round(v, 3) for k, v in result.stage_times.items()}
        )
        trial.set_user_attr("stage_rmse", result.stage_rmse)
        trial.set_user_attr("rmse_per_demo", result.rmse_per_demo)
        trial.set_user_attr("nonfinite_steps", result.nonfinite_steps)
        reason = result.diverged or (None if math.isfinite(result.rmse) else "RMSE not finite")
        if not reason and result.time_cut:
            # its RMSE is a shorter training's, not the config's: a config written as the best
            # must train (without a time limit) to the trial's figure
            trial.set_user_attr("rmse_time_cut", result.rmse)
            reason = f"--max-time-per-trial stopped {result.time_cut_text()}"
        if reason:
            trial.set_user_attr("pruned", reason)
            raise optuna.TrialPruned(reason)
        return result.rmse


def best_trial(study: optuna.Study) -> optuna.trial.FrozenTrial | None:
    """The complete trial with the lowest RMSE, or None."""
    try:
        return study.best_trial
    except ValueError:
        return None


def best_config(trial: optuna.trial.FrozenTrial, job: TuneJob) -> TrainConfig:
    """The config ``trial`` trained (its ``config`` attribute, else rebuilt from its
    parameters over the base)."""
    data = trial.user_attrs.get("config")
    if data is not None:
        return config_from_dict(data, job.dataset.manifold)
    return suggest(optuna.trial.FixedTrial(trial.params), job.base, max_shot=job.max_shot)


def _counts(study: optuna.Study) -> dict[str, int]:
    states = [t.state for t in study.get_trials(deepcopy=False)]
    S = optuna.trial.TrialState
    return {
        "trials": len(states),
        "complete": states.count(S.COMPLETE),
        "pruned": states.count(S.PRUNED),
        "failed": states.count(S.FAIL),
        "running": states.count(S.RUNNING),
    }


def _trial_values(study: optuna.Study) -> list[dict]:
    """Each trial's number, state, RMSE (None unless complete), training time and commit, so
    that a figure quoted from any trial (the base config's trial 0, say) is in the record."""
    return [
        {
            "number": t.number,
            "state": t.state.name,
            "rmse": t.value,
            "elapsed_s": t.user_attrs.get("elapsed_s"),
            "commit": t.user_attrs.get("commit"),
        }
        for t in study.get_trials(deepcopy=False)
    ]


def config_header(study: optuna.Study, job: TuneJob, best: optuna.trial.FrozenTrial) -> str:
    """Where a best config came from, for the top of its YAML: the trial and its RMSE, the
    study, the base config and its trial 0, the record, the commands that ran the trials and
    how to train it."""
    c = _counts(study)
    attrs = best.user_attrs
    took = attrs.get("elapsed_s")
    trained = " ".join(
        part
        for part in (
            f"in {took:.1f} s" if took is not None else "",
            f"at {attrs['commit']}" if attrs.get("commit") else "",
            f"on {attrs['machine']}" if attrs.get("machine") else "",
        )
        if part
    )
    trials = study.get_trials(deepcopy=False)  # in trial-number order: the base config's first
    first = trials[0].value if trials else None
    zero = f"; its trial 0: RMSE {first:.6g}" if first is not None else ""
    sets = " with " + " ".join(f"--set {s}" for s in job.base_sets) if job.base_sets else ""
    lines = [
        f"snmode tune: trial {best.number}, RMSE {best.value:.6g}, the best of {c['complete']} "
        f"complete trials ({c['trials']} in all) of study {job.study_name} in "
        f"{hide_password(job.storage)}" + (f", trained {trained}" if trained else "") + ".",
        f"Base config: {job.base_path or 'the defaults of ' + job.dataset.manifold.name}"
        f"{sets}{zero}.",
        f"Record: {job.sidecar}. The commands that ran the study's trials:",
        *(f"  {command}" for command in study_commands(study)),
        f"Train it: {job.train_command}",
    ]
    return "\n".join(lines)


def write_best(study: optuna.Study, job: TuneJob, *, this_run: int, interrupted: bool = False):
    """Write the best config (YAML) and its sidecar JSON; returns the best trial or None."""
    best = best_trial(study)
    if best is None:
        return None
    dump_config(best_config(best, job), job.out, header=config_header(study, job, best))
    record = {
        "study": job.study_name,
        "storage": hide_password(job.storage),
        "dataset": job.dataset.name,
        "solver": job.base.solver,
        "best_trial": best.number,
        "best_rmse": best.value,
        "best_params": best.params,
        "best_attrs": {k: v for k, v in best.user_attrs.items() if k != "config"},
        **_counts(study),
        "trials_this_run": this_run,
        "trial_values": _trial_values(study),
        "interrupted": interrupted,
        "command": job.command,
        "study_commands": study_commands(study),
        "config": str(job.out),
    }
    write_atomic(job.sidecar, json.dumps(record, indent=2) + "\n")
    return best


class _Progress:
    """Per-trial line on stderr; rewrites the best YAML whenever the best trial changes."""

    def __init__(self, job: TuneJob):
        self.job = job
        self.done = 0
        self.written: int | None = None

    def __call__(self, study: optuna.Study, trial: optuna.trial.FrozenTrial) -> None:
        self.done += 1
        S = optuna.trial.TrialState
        if trial.state == S.COMPLETE:
            what = f"rmse {trial.value:.4g}"
        elif trial.state == S.PRUNED:
            what = f"pruned ({trial.user_attrs.get('pruned', 'no reason given')})"
        else:
            what = f"failed ({trial.user_attrs.get('error', trial.state.name.lower())})"
        took = trial.user_attrs.get("elapsed_s")
        if took is None and trial.datetime_complete and trial.datetime_start:
            took = (trial.datetime_complete - trial.datetime_start).total_seconds()
        best = best_trial(study)
        if best is not None and best.number != self.written:
            write_best(study, self.job, this_run=self.done)
            self.written = best.number
        best_text = "none yet" if best is None else f"{best.value:.4g} (trial {best.number})"
        print(
            f"trial {trial.number} [{self.done}/{self.job.trials}]: {what}, "
            f"{took or 0.0:.1f} s, best {best_text}",
            file=sys.stderr,
            flush=True,
        )


def _start_workers(req: TuneRequest, job: TuneJob, shares: list[int]) -> list:
    """``--jobs``: one process per share after the first (this process runs the first), each
    with its own TPE seed, running its trials into the same study; every process trains on
    ``1 / jobs`` of the CPUs' torch threads."""
    import multiprocessing

    import torch

    if req.jobs <= 1:
        return []
    torch.set_num_threads(max(1, torch.get_num_threads() // req.jobs))
    ctx = multiprocessing.get_context("spawn")
    base = req.sampler_seed if req.sampler_seed is not None else req.seed
    workers = []
    for i, n in enumerate(shares[1:], start=1):
        if n <= 0:
            continue
        w = ctx.Process(
            target=_tune_worker,
            args=(req, job.storage, job.study_name, base + i, n, torch.get_num_threads()),
            daemon=True,
        )
        w.start()
        workers.append(w)
    return workers


def _tune_worker(
    req: TuneRequest, storage: str, study_name: str, sampler_seed: int, trials: int, threads: int
) -> None:
    """A ``--jobs`` worker process: ``trials`` trials into ``study_name`` in ``storage``, a line
    per trial on stderr; the best config is the first process's to write."""
    import tempfile

    import torch

    torch.set_num_threads(threads)
    optuna.logging.set_verbosity(optuna.logging.ERROR)
    with tempfile.TemporaryDirectory() as d:
        mine = dataclasses.replace(
            req,
            storage=storage,
            study=study_name,
            sampler_seed=sampler_seed,
            trials=trials,
            jobs=1,
            out=str(Path(d) / "worker.yaml"),
            record=None,
            force=True,
        )
        job = prepare_tune(mine)
        study = open_study(job)

        def line(study: optuna.Study, trial: optuna.trial.FrozenTrial) -> None:
            value = f"rmse {trial.value:.4g}" if trial.value is not None else trial.state.name
            print(f"trial {trial.number} (worker {os.getpid()}): {value}", file=sys.stderr)

        try:
            study.optimize(
                Objective(job), n_trials=trials, timeout=job.timeout, callbacks=[line],
                catch=TRIAL_ERRORS,
            )  # fmt: skip
        except KeyboardInterrupt:
            pass


def _done_by(study: optuna.Study, pid: int | None) -> int:
    """Trials of this study that process ``pid`` finished (complete, pruned or failed)."""
    running = optuna.trial.TrialState.RUNNING
    return sum(
        t.user_attrs.get("pid") == pid and t.state != running
        for t in study.get_trials(deepcopy=False)
    )


def _summary(study: optuna.Study, job: TuneJob, best, this_run: int, elapsed: float) -> str:
    c = _counts(study)
    lines = [
        f"study     {job.study_name} in {hide_password(job.storage)}",
        f"trials    {c['trials']} ({c['complete']} complete, {c['pruned']} pruned, "
        f"{c['failed']} failed, {c['running']} running); {this_run} in this run, "
        f"{elapsed:.1f} s",
    ]
    if best is None:
        lines.append("best      none: no trial completed")
        return "\n".join(lines)
    took = best.user_attrs.get("elapsed_s")
    lines += [
        f"best      trial {best.number}: RMSE {best.value:.6g}"
        + (f" ({took:.1f} s training)" if took is not None else ""),
        f"wrote     {job.out} ({job.sidecar.name})",
        "",
        f"{'parameter':<20} {'base':>12} {'best':>12}",
    ]
    base = job.base.to_dict()
    for name, value in sorted(best.params.items()):
        ref: Any = base
        for part in name.split("."):
            ref = ref.get(part) if isinstance(ref, dict) else None
        lines.append(f"{name:<20} {_fmt(ref):>12} {_fmt(value):>12}")
    return "\n".join(lines)


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return "-" if v is None else str(v)


def run_tune(req: TuneRequest) -> int:
    """The ``snmode tune`` handler (see the module docstring); returns the exit status."""
    verbosity = optuna.logging.get_verbosity()
    optuna.logging.set_verbosity(optuna.logging.ERROR)  # our own line per trial instead
    try:
        return _run(req)
    finally:
        optuna.logging.set_verbosity(verbosity)


def _run(req: TuneRequest) -> int:
    try:
        job = prepare_tune(req)
        study = open_study(job)
    except (ConfigError, ValueError, FileNotFoundError) as e:
        print(f"snmode tune: {e}", file=sys.stderr)
        return 2
    ds = job.dataset
    waiting = optuna.trial.TrialState.WAITING  # a new study's base trial, queued: not run yet
    ran = sum(t.state != waiting for t in study.get_trials(deepcopy=False))
    so_far = f"{ran} trial{'s' * (ran != 1)} so far" if ran else "a new study"
    where = f"{job.study_name} ({hide_password(job.storage)}, {so_far})"
    print(
        f"tuning {ds.name} on {ds.manifold.name}: {job.trials} trials into study {where}, "
        f"solver {job.base.solver}/{job.base.method}, seed {job.seed}"
        if job.trials > 0
        else f"writing the best config of study {where}; no trial run (--trials 0)",
        file=sys.stderr,
    )
    import torch

    shares = [job.trials // req.jobs + (i < job.trials % req.jobs) for i in range(req.jobs)]
    threads_before = torch.get_num_threads()  # `_start_workers` shares them out
    workers = _start_workers(req, job, shares) if job.trials > 0 else []
    own = dataclasses.replace(job, trials=shares[0]) if workers else job
    progress = _Progress(own)
    interrupted = False
    t0 = time.perf_counter()
    try:
        with sigterm_as_interrupt():
            if own.trials > 0:  # 0: only the config and record below
                study.optimize(
                    Objective(own),
                    n_trials=own.trials,
                    timeout=job.timeout,
                    callbacks=[progress],
                    catch=TRIAL_ERRORS,
                )
            for w in workers:
                w.join()
    except KeyboardInterrupt:
        interrupted = True
        for w in workers:
            w.terminate()
            w.join()
    finally:
        torch.set_num_threads(threads_before)
    done = progress.done + sum(_done_by(study, w.pid) for w in workers)
    best = write_best(study, job, this_run=done, interrupted=interrupted)
    print(_summary(study, job, best, done, time.perf_counter() - t0))
    if interrupted:
        print("snmode tune: interrupted; the best config so far was written", file=sys.stderr)
        return 130
    if best is None:
        print("snmode tune: no trial completed; no config written", file=sys.stderr)
        return 1
    return 0
