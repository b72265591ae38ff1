"""Training configuration: typed dataclasses with documented defaults, loadable from YAML.

A config has the model's architecture (`snmode_drake.model.snmode.SNMODEConfig`), the solver, and
one block per stage::

    model:   {hidden: 64, depth: 2, features: 16, alpha: 0.1, eps: 0.001, ...}  # S^3: hidden 128
    solver: exp          # ts | exp | dc
    method: midpoint     # euler | midpoint | rk4: stage 4, the evaluation, the model's record
    shooting_method: euler  # the shooting stages' (1b, 3) and stage 2's solutions of g
    stride: 0            # every stride-th sample (and the last); 0: from the demos (auto_stride)
    direct: false        # true: stage 3 alone from random initialisation
    standardize: scalar  # none | scalar | coordinate: networks read centred, scaled inputs
    pin_start: true      # true: the fragment at a demo's first sample starts there
    tangent:   {steps: 400, lr: 0.01}                 # stage 1a
    shoot_g:   {steps: 400, lr: 0.003, shot_min: 4, shot_max: 40, lambda_ms: 1.0}  # 1b
    lyapunov:  {steps: 300, lr: 0.003}                # stage 2
    shoot_f:   {steps: 400, lr: 0.001, shot_min: 10, shot_max: 100, lambda_ms: 1.0}  # 3
    reproduce: {steps: 600, lr: 0.001}                # stage 4: the reproduction loss

`default_config(manifold)` gives the documented defaults per manifold; `load_config(path,
manifold)` starts from them and applies a YAML file; unknown keys and invalid values raise
`ConfigError` naming the key, before any training starts.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from snmode_drake.checks import check_positive
from snmode_drake.manifolds import Manifold, get_manifold
from snmode_drake.model.snmode import SNMODEConfig
from snmode_drake.solvers import METHODS, SOLVERS

#: the training config of the embedded shelving model (``snmode demo --train`` trains with it)
SHELVING_CONFIG = Path(__file__).with_name("configs") / "shelving.yaml"


#: `StageConfig.optimizer`'s choices
OPTIMIZERS = ("adamw", "lbfgs")


class ConfigError(ValueError):
    """A training config that cannot be used; the message names the key."""


@dataclass(frozen=True)
class StageConfig:
    """One training stage.

    Attributes:
        steps: optimiser steps (0 skips the stage).
        lr: AdamW learning rate (decayed by cosine to ``lr * lr_final`` over the stage).
        weight_decay: AdamW weight decay.
        lr_final: final learning rate as a fraction of ``lr``.
        batch: demonstrations per step (0: all of them).
        shot_min / shot_max: multiple-shooting shot length in (strided) samples, grown linearly
            from ``shot_min`` to ``shot_max`` over the stage (shooting stages only).
        lambda_ms: weight of the continuity penalty between consecutive fragments.
        time_share: this stage's share of ``--max-time`` (the shares are normalised).
        eval_every: steps between full-length evaluations that keep the best model (stage 3
            and direct training).
        optimizer: ``adamw`` (default) or, for stage 4 (``reproduce``) with every demo in the
            batch, ``lbfgs``: L-BFGS with a strong-Wolfe line search on the whole reproduction
            loss, ``steps`` counting its loss evaluations (each one a forward and a backward
            solve, as one AdamW step); ``lr``, ``lr_final`` and ``weight_decay`` are not read.
    """

    steps: int = 300
    lr: float = 3e-3
    weight_decay: float = 1e-4
    lr_final: float = 0.1
    batch: int = 0
    shot_min: int = 4
    shot_max: int = 40
    lambda_ms: float = 1.0
    time_share: float = 1.0
    eval_every: int = 50
    optimizer: str = "adamw"

    def validate(self, where: str) -> None:
        if self.optimizer not in OPTIMIZERS:
            raise ConfigError(
                f"{where}.optimizer: one of {', '.join(OPTIMIZERS)}, got {self.optimizer!r}"
            )
        if self.optimizer == "lbfgs" and (where.split(".")[-1] != "reproduce" or self.batch):
            raise ConfigError(
                f"{where}.optimizer: lbfgs is for stage 4 (reproduce) with batch 0 (every "
                f"demo), a deterministic loss"
            )
        for name in ("steps", "batch", "shot_min", "shot_max", "eval_every"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 0:
                raise ConfigError(f"{where}.{name}: must be a non-negative integer, got {v!r}")
        if self.shot_min < 1 or self.shot_max < self.shot_min:
            raise ConfigError(
                f"{where}: need 1 <= shot_min <= shot_max, got shot_min={self.shot_min}, "
                f"shot_max={self.shot_max}"
            )
        if self.eval_every < 1:
            raise ConfigError(f"{where}.eval_every: must be >= 1, got {self.eval_every}")
        for name, strict in (
            ("lr", True),
            ("weight_decay", False),
            ("lr_final", False),
            ("lambda_ms", False),
            ("time_share", False),
        ):
            check_positive(
                f"{where}.{name}", getattr(self, name), zero_ok=not strict, error=ConfigError
            )
        if self.lr_final > 1:
            raise ConfigError(f"{where}.lr_final: must be in [0, 1], got {self.lr_final!r}")


STANDARDIZE = ("none", "scalar", "coordinate")
STAGES = ("tangent", "shoot_g", "lyapunov", "shoot_f", "reproduce")
STAGE_TITLES = {
    "tangent": "1a tangents",
    "shoot_g": "1b shooting g",
    "lyapunov": "2 Lyapunov",
    "shoot_f": "3 shooting f",
    "reproduce": "4 reproduction",
}


def _default_stages() -> dict[str, StageConfig]:
    return {
        "tangent": StageConfig(steps=400, lr=1e-2, time_share=0.1, shot_min=1, shot_max=1),
        "shoot_g": StageConfig(steps=400, lr=3e-3, shot_min=4, shot_max=40, time_share=0.3),
        "lyapunov": StageConfig(steps=300, lr=3e-3, time_share=0.15),
        "shoot_f": StageConfig(steps=400, lr=1e-3, shot_min=10, shot_max=100, time_share=0.45),
        # shot_min / shot_max / lambda_ms are not read: one solution per demo over the grid
        "reproduce": StageConfig(steps=600, lr=1e-3, shot_min=1, shot_max=1, time_share=2.0),
    }


@dataclass(frozen=True)
class TrainConfig:
    """Everything that determines a training run, given the data and the seed.

    Attributes:
        model: the sNMODE architecture and stability parameters.
        solver: the manifold ODE solver (TS, Exp or DC) of every stage and the evaluation.
        method: the integrator of stage 4 (``reproduce``), of every evaluation (the RMSE that
            keeps the best model and that the result reports) and of the model file's record
            (``snmode eval``): ``midpoint`` by default, close to the continuous flow the robot
            follows, where Euler's error at the training stride was learned into the field.
        shooting_method: the integrator of the shooting stages (1b, 3) and of stage 2's
            solutions of ``g`` (``euler``, the paper's, by default: the cheap stages).
        stride: use every ``stride``-th sample (and the last) of the demonstrations; the
            solver takes one step per strided sample. 0 (default): from the data
            (`for_dataset`): about one step per `AUTO_STEP_LENGTH` of the demos' mean path
            length, `AUTO_STEPS` steps per demo at least and at most, and stage 4's steps
            scaled by ``REFERENCE_STEPS / steps per demo``, so that it does the solver work of
            ``reproduce.steps`` steps at ``REFERENCE_STEPS`` steps per demo.
        direct: train stage 3 alone from random initialisation (``direct_steps`` steps).
        direct_steps: steps of direct training.
        lyapunov_rollouts: solutions of ``g`` per demo start used in stage 2 (besides demos).
        lyapunov_projection: weight in stage 2 of the mean squared correction of the stability
            projection, ``(ReLU(L_g V + alpha V) / |grad V|)^2``, at the points of the demos and
            solutions (0: the paper's loss alone; see `training.trainer.Trainer.lyapunov_loss`);
            default 30, on SPD(2) 1 (`MANIFOLD_DEFAULTS`).
        lyapunov_alive: weight in stage 2 of ``mean ReLU(-(C(F(x)) - C(F(x_e))))`` at those
            points: where the ICNN term is below its value at x_e, the ReHU in V is 0 with zero
            gradient, V is ``eps d^2`` alone and stage 2 cannot shape it (0: off; always 0 for a
            centred ICNN, ``model.centered``, whose term is never below).
        lyapunov_keep_best: (default true) stage 2 evaluates the assembled ``f`` every
            ``eval_every`` steps and at its end, and ends with the V whose ``f`` reproduces the
            demos best: its loss is V's fit, not the reproduction, and the projection's cost
            to ``f`` does not fall with it steadily.
        dtype: ``float64`` (default; the runtime's arithmetic) or ``float32``.
        standardize: let the networks read the demos' flat coordinates centred and scaled
            (`training.scaling.input_standardization`): ``none``, ``scalar`` (default: one
            scale, the demos' root-mean-square standard deviation) or ``coordinate`` (each
            coordinate's own, floored at a tenth of the scalar one). A parametrisation of the
            first layers, folded into ordinary weights in the trained model.
        pin_start: (default true) in multiple shooting, the fragment that begins at a demo's
            first sample starts there instead of at a learned initial value (the others keep
            theirs): the reproduction is solved from that sample.
        tangent / shoot_g / lyapunov / shoot_f / reproduce: the stages (`StageConfig`); stage
            4 (``reproduce``) starts from stage 3's best model and minimises the reproduction
            loss, the square of the RMSE the evaluation reports, with a warm-up of its learning
            rate (`training.trainer.Trainer`).
    """

    model: SNMODEConfig = field(default_factory=SNMODEConfig)
    solver: str = "exp"
    method: str = "midpoint"
    shooting_method: str = "euler"
    stride: int = 0
    direct: bool = False
    direct_steps: int = 1200
    lyapunov_rollouts: int = 1
    lyapunov_projection: float = 30.0
    lyapunov_alive: float = 1.0
    lyapunov_keep_best: bool = True
    dtype: str = "float64"
    standardize: str = "scalar"
    pin_start: bool = True
    tangent: StageConfig = field(default_factory=lambda: _default_stages()["tangent"])
    shoot_g: StageConfig = field(default_factory=lambda: _default_stages()["shoot_g"])
    lyapunov: StageConfig = field(default_factory=lambda: _default_stages()["lyapunov"])
    shoot_f: StageConfig = field(default_factory=lambda: _default_stages()["shoot_f"])
    reproduce: StageConfig = field(default_factory=lambda: _default_stages()["reproduce"])

    def __post_init__(self):
        if self.solver not in SOLVERS:
            raise ConfigError(f"solver: unknown solver {self.solver!r}; choose one of {SOLVERS}")
        for name in ("method", "shooting_method"):
            if getattr(self, name) not in METHODS:
                raise ConfigError(
                    f"{name}: unknown method {getattr(self, name)!r}; choose one of "
                    f"{tuple(METHODS)}"
                )
        for name in ("stride", "direct_steps", "lyapunov_rollouts"):
            v = getattr(self, name)
            low = 0
            if not isinstance(v, int) or isinstance(v, bool) or v < low:
                raise ConfigError(f"{name}: must be an integer >= {low}, got {v!r}")
        for name in ("lyapunov_projection", "lyapunov_alive"):
            check_positive(name, getattr(self, name), zero_ok=True, error=ConfigError)
        for name in ("direct", "pin_start", "lyapunov_keep_best"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"{name}: must be true or false, got {getattr(self, name)!r}")
        if self.dtype not in ("float64", "float32"):
            raise ConfigError(f"dtype: must be float64 or float32, got {self.dtype!r}")
        if self.standardize not in STANDARDIZE:
            raise ConfigError(
                f"standardize: must be one of {', '.join(STANDARDIZE)}, got {self.standardize!r}"
            )
        for name in STAGES:
            getattr(self, name).validate(name)
        if self.model.body_frame and self.solver == "ts":
            raise ConfigError(
                "model.body_frame: a body-frame field is a vector field on the manifold; the ts "
                "solver reads a field as a velocity in the chart at the goal: use solver exp or dc"
            )

    def stage(self, name: str) -> StageConfig:
        return getattr(self, name)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def replace(self, **changes) -> TrainConfig:
        return dataclasses.replace(self, **changes)


# Documented defaults per manifold kind (applied over the dataclass defaults).
#   S^3, R^3 x S^3 and products: Exp (the paper's choice for them).
#   SPD(2): DC with a body-frame base field (the paper's TS reads a field as a velocity in the
#   chart at the goal; a body-frame field is a vector field on SPD, which DC integrates to the
#   stepper's order, Exp only to first order on SPD).
MANIFOLD_DEFAULTS: dict[str, dict[str, Any]] = {
    # a base network of width 128 (64 elsewhere) fit every rlasa-s3 and legible shape better
    # (rlasa-s3:Multi_Models_4 0.0112 -> 0.0078, rlasa2-s3:GShape:legible 0.051 -> 0.035) and
    # cost rlasa-spd:Sshape 0.031 -> 0.040 (issue 25's note of stop 28)
    # a centred ICNN (SNMODEConfig.centered): every rlasa-s3 and legible model's field sweep
    # converged from 200 of 200 starts with no forced step (the paper's V: rlasa-s3:WShape 56),
    # flow RMSE (issue 25's note of stop 29)
    "sphere": {"solver": "exp", "model": {"hidden": 128, "centered": True}},
    # weight 30 cost SPD(2) accuracy where it helped S^3: rlasa2-spd:Sshape 0.17 -> 0.42,
    # rlasa2-spd:Leaf_1:ambient 0.012 -> 0.030 (results/, issue 25's note of stop 25)
    # the stride from the demos (stride 0) cost SPD(2) more than it gave: rlasa2-spd:Leaf_1
    # 0.092 -> 0.163 at stride 16, Multi_Models_3 0.090 -> 0.123 at 20, rlasa-spd:Multi_Models_3
    # 0.0205 -> 0.0296 at 20 (better: Leaf_1 0.0357 -> 0.0299); S^3 gained on all five
    # original shapes (issue 25's note of stop 26)
    # the networks read SPD(2) in the log chart at the goal (SNMODEConfig.chart), with a centred
    # ICNN: V's learned part then grows with the distance to the goal (issue 25's note of stop 37)
    # the base field in the body frame (SNMODEConfig.body_frame, the improved set's own
    # construction S^1/2 W S^1/2) with the DC solver, flow RMSE against the TS default:
    # rlasa2-spd:Sshape 0.138 -> 0.121, CShape 0.118 -> 0.110, Zshape 0.101 -> 0.083,
    # Multi_Models_3 0.059 -> 0.021 (SDS-RM 0.033); with the Exp solver the stride-10 grid ran
    # 0.115 while the flow was 0.170 (Sshape): Exp is first order on SPD (issue 25's note of
    # stop 39)
    "spd": {
        "solver": "dc",
        "lyapunov_projection": 1.0,
        "stride": 10,
        "model": {"chart": True, "centered": True, "body_frame": True},
    },
    "euclidean": {"solver": "exp"},
    "product": {"solver": "exp"},
}


def _kind(m: Manifold) -> str:
    name = type(m).__name__.lower()
    for kind in MANIFOLD_DEFAULTS:
        if kind in name:
            return kind
    return "product"


#: ``stride: 0``: the solver's step, as a distance along the demos (the manifold's), and the
#: least and most steps per demo. Original LASA data (mean path 0.7-2 rad) and the legible
#: improved set (3.4 rad) get 50 steps per demo (stride 20 of 1000 samples), large-coverage
#: data 100 (stride 10). Stride 20 with 1200 stage-4 steps against stride 10 with 600, in about
#: the same time, flow RMSE: rlasa-s3:Multi_Models_4 0.0136 -> 0.0112, BendedLine 0.088 ->
#: 0.029, NShape 0.0210 -> 0.0206, rlasa-spd:Zshape 0.0291 -> 0.0279, Sshape 0.0315 -> 0.0337.
#: At 25 steps per demo (stride 40) the midpoint grid ran up to twice below the flow after
#: stage 4 (rlasa-spd:Sshape 0.032 grid, 0.067 flow): the field learned the midpoint's error
#: (issue 25's note of stop 26)
AUTO_STEP_LENGTH = 0.07
AUTO_STEPS = (50, 100)
#: with ``stride: 0``, ``reproduce.steps`` counts steps at this many solver steps per demo
REFERENCE_STEPS = 100


def auto_stride(dataset) -> int:
    """The stride of ``stride: 0`` for ``dataset`` (a `snmode_drake.datasets.Dataset`): about
    one solver step per `AUTO_STEP_LENGTH` of its demos' mean path length, between the
    `AUTO_STEPS` steps per demo."""
    import numpy as np

    m, demos = dataset.manifold, np.asarray(dataset.demos)
    length = float(np.mean([np.sum(m.dist(d[:-1], d[1:])) for d in demos]))
    lo, hi = AUTO_STEPS
    steps = min(hi, max(lo, math.ceil(length / AUTO_STEP_LENGTH)))
    return max(1, round((dataset.n_samples - 1) / steps))


def for_dataset(cfg: TrainConfig, dataset) -> TrainConfig:
    """``cfg`` with ``stride: 0`` resolved for ``dataset`` (`auto_stride`) and stage 4's steps
    scaled to the same solver work (``reproduce.steps * REFERENCE_STEPS / steps per demo``);
    a config with a stride is returned as it is."""
    if cfg.stride:
        return cfg
    from snmode_drake.analysis.metrics import strided_indices

    stride = auto_stride(dataset)
    per_demo = len(strided_indices(dataset.n_samples, stride)) - 1
    steps = round(cfg.reproduce.steps * REFERENCE_STEPS / per_demo)
    return cfg.replace(stride=stride, reproduce=dataclasses.replace(cfg.reproduce, steps=steps))


def default_config(manifold: Manifold | str | None = None) -> TrainConfig:
    """The documented defaults, with the per-manifold entries of `MANIFOLD_DEFAULTS`."""
    cfg = TrainConfig()
    if manifold is None:
        return cfg
    return apply_overrides(cfg, MANIFOLD_DEFAULTS[_kind(get_manifold(manifold))])


def apply_overrides(cfg: TrainConfig, overrides: dict[str, Any], where: str = "") -> TrainConfig:
    """``cfg`` with the (nested) entries of ``overrides`` applied; ConfigError for an unknown
    key or a value of the wrong type, naming it."""
    if not isinstance(overrides, dict):
        raise ConfigError(
            f"{where or 'config'}: expected a mapping, got {type(overrides).__name__}"
        )
    known = {f.name: f for f in fields(cfg)}
    changes: dict[str, Any] = {}
    for key, value in overrides.items():
        path = f"{where}{key}"
        if key not in known:
            raise ConfigError(f"{path}: unknown key (known: {', '.join(known)})")
        current = getattr(cfg, key)
        if dataclasses.is_dataclass(current):
            if not isinstance(value, dict):
                raise ConfigError(f"{path}: expected a mapping, got {value!r}")
            sub = {f.name for f in fields(current)}
            for k in value:
                if k not in sub:
                    raise ConfigError(f"{path}.{k}: unknown key (known: {', '.join(sorted(sub))})")
            try:
                value = dataclasses.replace(
                    current, **{k: _coerce(current, k, v) for k, v in value.items()}
                )
            except ValueError as e:  # SNMODEConfig's own validation
                raise ConfigError(f"{path}: {e}") from None
        else:
            value = _coerce(cfg, key, value)
        changes[key] = value
    try:
        return dataclasses.replace(cfg, **changes)
    except ConfigError:
        raise
    except ValueError as e:
        raise ConfigError(str(e)) from None


def parse_assignments(items: list[str] | tuple[str, ...]) -> dict[str, Any]:
    """``["shoot_f.steps=44800", "solver=ts"]`` (the ``--set`` arguments of ``snmode train``
    and ``snmode config``) as the nested overrides ``{"shoot_f": {"steps": 44800}, "solver":
    "ts"}`` that `apply_overrides` takes. A value is read as a YAML scalar (``3e-4``, ``true``,
    ``none``); ConfigError naming the argument for one without ``=`` or with an empty or
    too deep key. The keys themselves are checked by `apply_overrides`."""
    import yaml

    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        parts = key.strip().split(".")
        if not sep or not all(parts) or len(parts) > 2:
            raise ConfigError(
                f"--set {item!r}: expected KEY=VALUE with KEY a field (solver) or "
                f"stage.field (shoot_f.steps, model.hidden)"
            )
        try:
            value = yaml.safe_load(text) if text.strip() else text
        except yaml.YAMLError:
            value = text
        if isinstance(value, dict | list):
            raise ConfigError(f"--set {item!r}: the value must be a single number, word or flag")
        if len(parts) == 1:
            if isinstance(out.get(parts[0]), dict):
                raise ConfigError(f"--set {item!r}: {parts[0]} is a block; set its fields")
            out[parts[0]] = value
        else:
            block = out.setdefault(parts[0], {})
            if not isinstance(block, dict):
                raise ConfigError(f"--set {item!r}: {parts[0]} was set as a value before")
            block[parts[1]] = value
    return out


def apply_sets(cfg: TrainConfig, sets: list[str] | tuple[str, ...]) -> TrainConfig:
    """``cfg`` with the ``--set KEY=VALUE`` arguments applied; ConfigError naming the one that
    cannot be (an unknown key, a value of the wrong type)."""
    if not sets:
        return cfg
    try:
        return apply_overrides(cfg, parse_assignments(sets))
    except ConfigError as e:
        msg = str(e)
        raise ConfigError(msg if msg.startswith("--set") else f"--set {msg}") from None


def resolve_config(
    path: str | Path | None,
    manifold: Manifold | str | None = None,
    sets: list[str] | tuple[str, ...] = (),
) -> TrainConfig:
    """The config a command runs with: the YAML file ``path`` over the defaults for
    ``manifold`` (the defaults alone without a file), then the ``--set`` arguments ``sets``;
    ConfigError naming the problem."""
    cfg = load_config(path, manifold) if path else default_config(manifold)
    return apply_sets(cfg, sets)


def _coerce(obj, key: str, value):
    """YAML reads ``1e-3`` as a string and ``3`` as an int where a float is meant: accept
    numbers given either way for float fields."""
    current = getattr(obj, key)
    if isinstance(current, float) and isinstance(value, int | str) and not isinstance(value, bool):
        try:
            return float(value)
        except ValueError:
            return value
    return value


def config_from_dict(data: dict[str, Any], manifold: Manifold | str | None = None) -> TrainConfig:
    return apply_overrides(default_config(manifold), data)


def load_config(path: str | Path, manifold: Manifold | str | None = None) -> TrainConfig:
    """Read a YAML config over the defaults for ``manifold`` (or a run spec, ``spec:NAME``:
    `training.run_specs`); ConfigError on any problem."""
    import yaml

    if str(path).startswith("spec:"):  # a run spec (training/run_specs.yaml)
        from training.run_specs import spec_config

        return spec_config(str(path), manifold)
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as e:
        raise ConfigError(f"config {p}: cannot be read ({e.strerror or e})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise ConfigError(f"config {p}: not valid YAML ({e})") from None
    if data is None:
        data = {}
    try:
        return config_from_dict(data, manifold)
    except ConfigError as e:
        raise ConfigError(f"config {p}: {e}") from None


def dump_config(cfg: TrainConfig, path: str | Path | None = None, header: str = "") -> str:
    """The config as YAML (written atomically to ``path`` when given), after ``header`` as
    ``#`` comment lines (where the config came from, say)."""
    import os
    import tempfile

    import yaml

    comments = "".join(f"# {line}".rstrip() + "\n" for line in header.splitlines())
    text = comments + yaml.safe_dump(cfg.to_dict(), sort_keys=False)
    if path is not None:
        p = Path(path)
        fd, tmp = tempfile.mkstemp(dir=p.parent or ".", prefix=f".{p.name}.", suffix=".tmp")
        try:
            with os.fdopen(fd, "w") as fh:
                fh.write(text)
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; a config is no secret
            os.replace(tmp, p)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    return text
