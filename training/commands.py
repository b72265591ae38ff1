"""``snmode train`` and ``snmode config``: the handlers behind `snmode_drake.cli`.

Everything that can be checked is checked before training starts: the dataset (a name or a
``.npz`` / ``.csv`` file of one's own demonstrations), the solver, the config file and the
output path. Progress goes to stderr (tqdm bars per stage); the summary to stdout. Ctrl-C stops
training and still writes the best model so far (atomically: never a half-written file); the
exit status is then 130. SIGTERM does the same (`sigterm_as_interrupt`). Exit status 2 on bad
input, 1 when training diverged.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from pathlib import Path

from snmode_drake.scripting import (  # noqa: F401  (re-exported: the scripts' old imports)
    git_commit,
    machine,
    pin_commit,
    sigterm_as_interrupt,
)

#: stretches of steps per stage that a model file's learning curves keep (`training_curves`)
CURVE_POINTS = 200


def prepare(args: argparse.Namespace):
    """Dataset and config from the command line; ValueError (ConfigError) on bad input."""
    from snmode_drake.evaluate import load_dataset
    from training.config import apply_sets, config_from_dict, for_dataset, resolve_config

    sets = getattr(args, "set", None) or []
    if args.max_time is not None and not args.max_time > 0:
        raise ValueError(f"--max-time: must be a positive number of seconds, got {args.max_time}")
    if args.max_time == float("inf"):
        args.max_time = None  # no limit, as without the option
    from snmode_drake.fileio import check_output

    check_output(args.out, "--out", suffixes=(".npz",), force=getattr(args, "force", False))
    init = getattr(args, "init", None)
    if init is not None and getattr(args, "direct", False):
        raise ValueError("--init and --direct: --init fine-tunes a model (stage 4 alone from it)")
    if init is None and getattr(args, "fine_tune_loss", None) is not None:
        raise ValueError("--fine-tune-loss: only with --init (what fine-tuning a model minimises)")
    ds = load_dataset(args.dataset, getattr(args, "root", None), getattr(args, "manifold", None))
    start = load_start_model(init, ds) if init is not None else None
    if not args.config and start is not None and start.provenance.get("train_config"):
        cfg = apply_sets(config_from_dict(start.provenance["train_config"], ds.manifold), sets)
    else:
        cfg = resolve_config(args.config, ds.manifold, sets)
    if start is not None:
        # the architecture is the model file's; fine-tuning is stage 4 (or 3) whatever the
        # config says
        cfg = cfg.replace(model=start.config, direct=False)
    changes = {}
    if args.solver is not None:
        changes["solver"] = args.solver
    if getattr(args, "method", None) is not None:
        changes["method"] = args.method
    if getattr(args, "direct", False):
        changes["direct"] = True
    if changes:
        cfg = cfg.replace(**changes)
    cfg = for_dataset(cfg, ds)  # stride 0: from the demos, recorded as resolved
    if start is not None:
        return ds, cfg, start
    return ds, cfg


def load_start_model(path: str, ds):
    """The torch model of ``--init``'s file, checked against the dataset: ValueError naming the
    mismatch (another manifold, another equilibrium than the dataset's goal)."""
    import numpy as np

    from snmode_drake.modelfile import ModelFileError
    from snmode_drake.nmode import SNMODE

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


def provenance(args, ds, cfg, result, command: str) -> dict:
    return {
        "command": command,
        "dataset": ds.name,
        "dataset_meta": ds.meta,
        "solver": cfg.solver,
        "method": cfg.method,
        "stride": cfg.stride,
        "direct": cfg.direct,
        "train_config": cfg.to_dict(),
        "seed": args.seed,
        "max_time": args.max_time,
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
        **(
            {"init": init_record(args.init, result, fine_tune_loss(args))}
            if getattr(args, "init", None)
            else {}
        ),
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
    from snmode_drake.modelfile import read_model_file

    prov = read_model_file(path).meta.get("provenance", {})
    return {
        "path": str(path),
        "sha256": file_sha256(path),
        "start_rmse": result.start_rmse,
        "loss": loss,
        **{k: prov[k] for k in ("command", "commit", "rmse", "seed", "elapsed_s") if k in prov},
    }


def fine_tune_loss(args: argparse.Namespace) -> str:
    """What ``--init`` fine-tuning minimises: ``--fine-tune-loss``, by default the RMSE."""
    return getattr(args, "fine_tune_loss", None) or "rmse"


def file_sha256(path: str) -> str:
    import hashlib

    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def save_result(path, args, ds, cfg, result, command: str):
    from snmode_drake.metrics import strided_indices

    idx = strided_indices(ds.n_samples, cfg.stride)
    return result.model.save(
        path,
        provenance=provenance(args, ds, cfg, result, command),
        demos=ds.demos[:, idx],
        demo_times=ds.times[idx],
    )


def run_train(args: argparse.Namespace) -> int:
    from training.config import ConfigError
    from training.trainer import Trainer

    try:
        ds, cfg, *start = prepare(args)
        trainer = Trainer(
            ds,
            cfg,
            seed=args.seed,
            max_time=args.max_time,
            progress=not args.quiet,
            threads=getattr(args, "threads", 1),
            model=start[0] if start else None,
            fine_tune=bool(start),
            fine_tune_loss=fine_tune_loss(args),
        )
    except (ConfigError, ValueError, FileNotFoundError) as e:
        print(f"snmode train: {e}", file=sys.stderr)
        return 2
    command = "snmode " + " ".join(sys.argv[1:]) if sys.argv[1:2] == ["train"] else None
    command = command or _reconstruct(args)
    mode = "direct" if cfg.direct else "three-stage"
    if start:
        loss = "reproduction loss" if fine_tune_loss(args) == "rmse" else "multiple shooting"
        stage = cfg.reproduce if fine_tune_loss(args) == "rmse" else cfg.shoot_f
        mode = f"fine-tuning {args.init} ({stage.steps} steps, {loss})"
    print(
        f"training {ds.name} on {ds.manifold.name}: {ds.n_demos} demos x {ds.n_samples} samples, "
        f"solver {cfg.solver}/{cfg.method}, stride {cfg.stride}, "
        f"{mode}, seed {args.seed}",
        file=sys.stderr,
    )
    git_commit()  # the tree as training starts (see git_commit)
    t0 = time.perf_counter()
    existed = Path(args.out).exists()
    with sigterm_as_interrupt():
        result = trainer.run()
    out = Path(args.out)
    if result.interrupted and existed:
        from snmode_drake.fileio import interrupted_path

        out = interrupted_path(out)  # an interrupted run never replaces a file
    out = save_result(out, args, ds, cfg, result, command)
    summary = {
        "model": str(out),
        "dataset": ds.name,
        "solver": cfg.solver,
        "rmse": result.rmse,
        "rmse_per_demo": result.rmse_per_demo,
        "elapsed_s": round(time.perf_counter() - t0, 2),
        "stage_times_s": {k: round(v, 2) for k, v in result.stage_times.items()},
        "stage_rmse": result.stage_rmse,
        "interrupted": result.interrupted,
        "diverged": result.diverged,
        "time_cut": result.time_cut,
        **({"start_rmse": result.start_rmse} if start else {}),
    }
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        stages = ", ".join(f"{k} {v:.1f} s" for k, v in result.stage_times.items())
        print(f"wrote {out}")
        per = ", ".join(f"{v:.4g}" for v in result.rmse_per_demo)
        print(f"RMSE {result.rmse:.4g} (per demo: {per})")
        print(f"time {summary['elapsed_s']:.1f} s ({stages})")
        if result.start_rmse is not None:
            print(f"RMSE of {args.init} before fine-tuning: {result.start_rmse:.4g}")
        if result.stage_rmse:
            print(f"RMSE at the end of each stage: {stage_rmse_text(result.stage_rmse)}")
    if result.time_cut:
        print(
            f"snmode train: --max-time {args.max_time:g} s stopped {result.time_cut_text()}",
            file=sys.stderr,
        )
    if result.interrupted:
        print(
            f"snmode train: interrupted; the best model so far was saved to {out}"
            + (f" ({args.out} left as it was)" if existed else ""),
            file=sys.stderr,
        )
        return 130
    if result.diverged:
        print(f"snmode train: {result.diverged}; the best model so far was saved", file=sys.stderr)
        return 1
    return 0


def _reconstruct(args: argparse.Namespace) -> str:
    parts = ["snmode", "train", "--dataset", args.dataset]
    for flag, value in (
        ("--solver", args.solver),
        ("--method", getattr(args, "method", None)),
        ("--config", args.config),
        ("--init", getattr(args, "init", None)),
        ("--fine-tune-loss", getattr(args, "fine_tune_loss", None)),
        ("--seed", args.seed),
        ("--max-time", args.max_time),
        ("--out", args.out),
    ):
        if value is not None:
            parts += [flag, str(value)]
    for item in getattr(args, "set", None) or []:
        parts += ["--set", shlex.quote(item)]
    if getattr(args, "direct", False):
        parts.append("--direct")
    return " ".join(parts)


def config_command(args: argparse.Namespace) -> str:
    """The ``snmode config`` command that makes this config (without --out and --header)."""
    parts = ["snmode", "config"]
    for flag, value in (
        ("--dataset", args.dataset),
        ("--manifold", args.manifold),
        ("--root", getattr(args, "root", None)),
        ("--config", args.config),
    ):
        if value is not None:
            parts += [flag, value]
    for item in args.set or []:
        parts += ["--set", item]
    return shlex.join(parts)


def run_config(args: argparse.Namespace) -> int:
    """``snmode config``: the training config that ``snmode train`` would use, as YAML, on
    stdout or written atomically to ``--out`` (which must not exist unless ``--force``)."""
    from snmode_drake.evaluate import load_dataset
    from snmode_drake.fileio import check_output
    from training.config import ConfigError, dump_config, resolve_config

    try:
        out = None
        if args.out is not None:
            out = check_output(args.out, "--out", force=True)
            if out.exists() and not args.force:
                raise ValueError(f"--out {out}: exists (--force to overwrite)")
            if args.config is not None and out.resolve() == Path(args.config).resolve():
                raise ValueError(f"--out {out}: is the --config file it is read from")
        if args.dataset is not None:
            manifold = load_dataset(args.dataset, args.root, args.manifold).manifold
        else:
            manifold = args.manifold
        cfg = resolve_config(args.config, manifold, args.set or [])
    except (ConfigError, ValueError, FileNotFoundError) as e:
        print(f"snmode config: {e}", file=sys.stderr)
        return 2
    header = "\n".join([*(args.header or []), f"made with: {config_command(args)}"])
    text = dump_config(cfg, out, header=header)
    if out is None:
        sys.stdout.write(text)
    else:
        print(f"wrote {out}")
    return 0
