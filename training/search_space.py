"""The search space of ``snmode tune`` (`training.tune`): one trial's training config.

Search space (`suggest`), around the base config ``base`` (``--config``, else the documented
defaults for the dataset's manifold); integer ranges are log-uniform and clipped at 1:

==========================  ==================================================================
``<stage>.lr``              log-uniform in ``[lr / LR_FACTOR, lr * LR_FACTOR]`` (10: a decade
                            each way), for every stage that runs
``<stage>.steps``           ``[steps / STEPS_FACTOR, steps * STEPS_FACTOR]`` (2), every stage
                            that runs; a stage with ``steps: 0`` stays skipped
``<shoot>.shot_max``        ``[shot_max / SHOT_FACTOR, shot_max * SHOT_FACTOR]`` (2), capped at
                            the strided demo length (longer shots are cut there anyway)
``<shoot>.shot_min``        ``[shot_min / SHOT_FACTOR**2, shot_min * SHOT_FACTOR**2]`` (4),
                            capped at the lower end of the ``shot_max`` range, so that
                            ``shot_min <= shot_max`` holds for every point of the space
``<shoot>.lambda_ms``       log-uniform in ``[lambda_ms / LAMBDA_FACTOR, lambda_ms *
                            LAMBDA_FACTOR]`` (10); a penalty switched off (0) stays off
``lyapunov_projection``     log-uniform in ``[w / LAMBDA_FACTOR, w * LAMBDA_FACTOR]`` around
                            the base's weight ``w`` of stage 2's projection term, when stage 2
                            runs; a term switched off (0) stays off
==========================  ==================================================================

``<stage>`` is each of ``tangent``, ``shoot_g``, ``lyapunov``, ``shoot_f``, ``reproduce``
(`training.config.STAGES`) and ``<shoot>`` the
shooting stages ``shoot_g`` and ``shoot_f``. A base config with ``direct: true`` trains stage 3
alone: then the space is ``direct_steps`` (as ``steps``) and the ``shoot_f`` entries only.
Everything else (architecture, solver, stride, weight decay, time shares) is the base's.
``lyapunov_projection`` is searched because it decides how close stage 2 leaves ``f`` to the
``g`` of stage 1 (``TrainResult.stage_rmse`` shows both), which stage 3 starts from. Studies
begun before it was searched have no such parameter; their trials rebuild from their
``config`` attribute.

A new study's first trial is the base config itself (`base_params`: its values, each clipped
into its range), so that the best config found is never worse than the base on the tuning
seed; the sampler's own points follow.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import optuna

from training.config import STAGES, TrainConfig

LR_FACTOR = 10.0
STEPS_FACTOR = 2.0
SHOT_FACTOR = 2.0
LAMBDA_FACTOR = 10.0
SHOOTING_STAGES = ("shoot_g", "shoot_f")


def _int_range(value: int, factor: float, cap: int | None = None) -> tuple[int, int]:
    """``[value / factor, value * factor]`` as integers >= 1, both ends at most ``cap``."""
    lo = max(1, math.ceil(value / factor))
    hi = max(lo, math.floor(value * factor))
    if cap is not None:
        cap = max(1, cap)
        lo, hi = min(lo, cap), min(hi, cap)
    return lo, hi


def suggest(
    trial: optuna.trial.BaseTrial, base: TrainConfig, *, max_shot: int | None = None
) -> TrainConfig:
    """The config of one trial: ``base`` with the entries of the search space (module
    docstring) drawn from ``trial``.

    Args:
        trial: an Optuna trial (or ``optuna.trial.FixedTrial`` to rebuild a config from its
            parameters, named ``"<stage>.<field>"`` or ``"direct_steps"``).
        base: the config the ranges are centred on.
        max_shot: the longest useful shot, in strided samples (the strided demo length minus
            one); ``shot_max`` and ``shot_min`` ranges are capped there.

    Returns:
        A valid `TrainConfig` (``1 <= shot_min <= shot_max``, positive steps and rates).
    """
    changes: dict[str, Any] = {}
    if base.direct:
        lo, hi = _int_range(base.direct_steps, STEPS_FACTOR)
        if base.direct_steps > 0:
            changes["direct_steps"] = trial.suggest_int("direct_steps", lo, hi, log=True)
        stages = ("shoot_f",)
    else:
        stages = tuple(n for n in STAGES if base.stage(n).steps > 0)
    for name in stages:
        st = base.stage(name)
        new: dict[str, Any] = {
            "lr": trial.suggest_float(f"{name}.lr", st.lr / LR_FACTOR, st.lr * LR_FACTOR, log=True)
        }
        if not base.direct:
            lo, hi = _int_range(st.steps, STEPS_FACTOR)
            new["steps"] = trial.suggest_int(f"{name}.steps", lo, hi, log=True)
        if name in SHOOTING_STAGES:
            max_lo, max_hi = _int_range(st.shot_max, SHOT_FACTOR, max_shot)
            min_lo, min_hi = _int_range(st.shot_min, SHOT_FACTOR**2, max_lo)
            new["shot_max"] = trial.suggest_int(f"{name}.shot_max", max_lo, max_hi, log=True)
            new["shot_min"] = trial.suggest_int(f"{name}.shot_min", min_lo, min_hi, log=True)
            if st.lambda_ms > 0:
                lam = st.lambda_ms
                new["lambda_ms"] = trial.suggest_float(
                    f"{name}.lambda_ms", lam / LAMBDA_FACTOR, lam * LAMBDA_FACTOR, log=True
                )
        changes[name] = dataclasses.replace(st, **new)
    w = base.lyapunov_projection
    if "lyapunov" in stages and w > 0:
        changes["lyapunov_projection"] = trial.suggest_float(
            "lyapunov_projection", w / LAMBDA_FACTOR, w * LAMBDA_FACTOR, log=True
        )
    return base.replace(**changes)


class _AtTheBase:
    """Stands in for a trial in `suggest` and answers each suggestion with the base config's
    own value, clipped into the suggestion's range; the answers collect in ``params``."""

    def __init__(self, base: TrainConfig):
        self.base = base
        self.params: dict[str, Any] = {}

    def _answer(self, name: str, lo, hi, kind):
        stage, _, key = name.rpartition(".")
        value = getattr(self.base.stage(stage) if stage else self.base, key)
        self.params[name] = kind(min(max(value, lo), hi))
        return self.params[name]

    def suggest_float(self, name: str, lo: float, hi: float, *, log: bool = False) -> float:
        return self._answer(name, lo, hi, float)

    def suggest_int(self, name: str, lo: int, hi: int, *, log: bool = False) -> int:
        return self._answer(name, lo, hi, int)


def base_params(base: TrainConfig, *, max_shot: int | None = None) -> dict[str, Any]:
    """The search-space parameters of ``base`` itself (each clipped into its range): a new
    study's first trial, so that the best config found is never worse than the base."""
    at = _AtTheBase(base)
    suggest(at, base, max_shot=max_shot)  # type: ignore[arg-type]
    return at.params


def max_shot_length(n_samples: int, stride: int) -> int:
    """The longest shot (strided samples) a demo of ``n_samples`` samples allows."""
    from snmode_drake.analysis.metrics import strided_indices

    return max(1, len(strided_indices(n_samples, stride)) - 1)
