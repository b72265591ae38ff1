"""The three-stage training strategy and direct training (paper, "Training Strategy").

Stages (`training.config` has their settings):

1a. ``tangent``: fit the base field ``g`` to the tangents ``u_i = log_{x_i}(x_{i+1}) / dt``.
1b. ``shoot_g``: multiple shooting with ``g``; the shot length grows linearly over the stage.
2.  ``lyapunov``: fit ``V`` (the networks ``H`` and ``C``) so that it decays exponentially along
    the demonstrations and solutions of ``g``: ``ReLU(V(x_i) - exp(-alpha t_i) V(x_0))``.
3.  ``shoot_f``: fine-tune every parameter of the assembled stable field ``f`` by multiple
    shooting; a full-length evaluation every ``eval_every`` steps keeps the best model, the
    assembled ``f`` of stage 2 among the candidates: stages 3 and 4 never return a model
    worse than the one they start from.
4.  ``reproduce``: from stage 3's best model, minimise the reproduction loss, the evaluation's
    own: one solution per demo from its first sample over the whole grid, its mean squared
    distance to the demo (the squared RMSE). Stage 3's multiple shooting is a different
    objective: at a short shot length or a weak continuity penalty its optimum is not the model
    of least RMSE. Each step's loss is the RMSE of the model before the step, so (with every
    demo in the batch) every step's model is a candidate for the best, at no extra solve.

The shooting stages solve with the config's ``shooting_method`` (Euler by default, as the
paper); stage 4 and every evaluation with its ``method`` (midpoint by default): a model trained
and judged with Euler at the training stride learns Euler's error into its field, and its
continuous flow, which the robot follows, then misses the demos by more than its RMSE says.

Direct training is stage 3 alone from the random initialisation; fine-tuning (``fine_tune``) is
stage 4 alone from a given model (``fine_tune_loss="shooting"``: stage 3 alone), which is the
best model until a step or an evaluation beats it. Stage 4 and any fine-tuning raise the
learning rate linearly over the first ``FINE_TUNE_WARMUP`` of their steps before the cosine.

Multiple shooting (eq. multishoot-loss): each demo is cut into ``K`` consecutive fragments of
``n`` steps (at a random phase each step, so that every sample is used). Each fragment's initial
value is a free variable ``x_0^(k) = exp_{x_s}(delta_s)`` (``delta`` learned, starting at 0, at
the data point ``x_s`` where the fragment starts); the loss is the mean squared distance of the
fragment solutions to the data plus ``lambda_ms`` times the mean distance between the end of
fragment ``k`` and the initial value of fragment ``k + 1``.

SPD data are trained at unit scale and the model folded back exactly (`training.scaling`);
the config's ``standardize`` lets the networks read centred and scaled coordinates, folded
into ordinary weights in the result the same way.

Every model along the way is stable by construction (sNMODE's ``f`` is assembled from ``g`` and
``V`` whatever their parameters), so the model saved on an interruption is a valid one.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import torch
from tqdm import tqdm

from snmode_drake.analysis.metrics import strided_indices
from snmode_drake.datasets import Dataset
from snmode_drake.model.snmode import SNMODE
from snmode_drake.solvers import odeint
from training.config import STAGE_TITLES, STAGES, StageConfig, TrainConfig, for_dataset
from training.scaling import input_standardization, rescale_model, scaled_dataset, spd_scale

# Consecutive steps with a non-finite loss after which training stops (the equilibrium
# experiment counts these aborts).
MAX_NONFINITE = 10
# what a Cholesky factorisation of a matrix that is no longer SPD raises: numpy's (the fused
# field) and torch's
LINALG_ERRORS = (np.linalg.LinAlgError, torch.linalg.LinAlgError)
GRAD_CLIP = 100.0
#: the field evaluated at the end of each stage before stage 3 (`TrainResult.stage_rmse`)
STAGE_FIELD = {"tangent": "g", "shoot_g": "g", "lyapunov": "f"}
#: what fine-tuning minimises (`Trainer`'s ``fine_tune_loss``)
FINE_TUNE_LOSSES = ("rmse", "shooting")
#: the share of stage 4 and of a fine-tuning run over which the learning rate rises linearly
#: to the stage's: a fresh AdamW moves every weight by about the full rate at once, which threw
#: a converged model off (BendedLine, `lasa.py comparison --families rlasa2-s3:legible --solvers exp
#: --fine-tune 400`: the start's 0.092 kept at 165385e, before the warm-up; 0.03315 with it)
FINE_TUNE_WARMUP = 0.1
#: stage 4 (and fine-tuning on the RMSE): when the best model is `ROLLBACK_PATIENCE` of the
#: stage's steps old and the current one's RMSE is above `ROLLBACK` times the best, the best
#: model comes back, AdamW's moments are cleared and the learning rate is multiplied by
#: `ROLLBACK_LR` and warmed up again. A rate that suits most runs threw some far off and never
#: back (rlasa-s3:BendedLine from 0.091 to 0.27 at once, its best being its first step); others
#: leap as far and come back better within tens of steps (rlasa-s3:Multi_Models_4 0.022 ->
#: 0.066 -> 0.0136), which a rollback at the leap cost (0.0168)
ROLLBACK = 1.25
ROLLBACK_PATIENCE = 0.1
ROLLBACK_LR = 0.5
#: L-BFGS in stage 4 (`StageConfig.optimizer`): curvature pairs kept, loss evaluations per
#: iteration at most (its line search's), and evaluations in a row without a new best after
#: which the stage ends (the line search found no descent)
LBFGS_HISTORY = 20
LBFGS_LINE_SEARCH = 25
LBFGS_STALE = 50
#: ``max_time`` sets aside this many times one evaluation's time per stage (and one for the
#: run's end): the evaluations that end the stages are not inside any stage's budget
EVALUATION_RESERVE = 1.5


def lr_factor(step: int, steps: int, lr_final: float, warmup: int = 0, since: int = 0) -> float:
    """The learning rate of ``step`` (from 0) as a fraction of the stage's: a cosine from 1 to
    ``lr_final`` over ``steps``, times a linear rise over the ``warmup`` steps from step
    ``since`` (a rollback's restart; 0: the stage's first)."""
    cosine = lr_final + (1 - lr_final) * 0.5 * (1 + math.cos(math.pi * step / steps))
    return cosine * min(1.0, (step - since + 1) / warmup) if warmup > 0 else cosine


class TrainingDiverged(RuntimeError):
    """The loss stayed non-finite for `MAX_NONFINITE` consecutive steps."""


@dataclass
class TrainResult:
    """What `train` returns: the trained model (best evaluation of stage 3 restored), the
    reproduction RMSE on the strided grid, and the record of the run."""

    model: SNMODE
    rmse: float
    rmse_per_demo: list[float]
    elapsed: float
    stage_times: dict[str, float]
    #: the reproduction RMSE (as ``rmse``) of the field each stage that ran trains, at its end
    #: (`STAGE_FIELD`): ``g`` after ``tangent`` and ``shoot_g``, the stable ``f`` after
    #: ``lyapunov``, and after ``shoot_f`` the best of its evaluations, ``rmse``. How far ``g``
    #: alone fits the demos, and what the stability projection costs before fine-tuning.
    stage_rmse: dict[str, float] = field(default_factory=dict)
    history: list[dict] = field(default_factory=list)
    interrupted: bool = False
    diverged: str | None = None
    nonfinite_steps: int = 0
    #: stage 4's rollbacks to its best model (`ROLLBACK`)
    rollbacks: int = 0
    #: stages that ``max_time`` stopped before their configured steps: name -> (steps run,
    #: steps configured)
    time_cut: dict[str, tuple[int, int]] = field(default_factory=dict)
    #: fine-tuning: the reproduction RMSE of the given model before stage 3 (None otherwise)
    start_rmse: float | None = None

    def time_cut_text(self) -> str:
        """The stages stopped early, e.g. ``"stage shoot_f after 512 of 774 steps"``."""
        return ", ".join(
            f"stage {name} after {ran} of {planned} steps"
            for name, (ran, planned) in self.time_cut.items()
        )


class _Data:
    """The strided demonstrations as tensors, and the uniform part of their grid."""

    def __init__(self, ds: Dataset, cfg: TrainConfig, dtype: torch.dtype):
        self.manifold = ds.manifold
        idx = strided_indices(ds.n_samples, cfg.stride)
        self.times = torch.as_tensor(ds.times[idx] - ds.times[0], dtype=dtype)
        self.demos = torch.as_tensor(ds.demos[:, idx], dtype=dtype)
        steps = np.diff(ds.times[idx])
        self.dt = float(steps[0])
        uniform = np.abs(steps - self.dt) <= 1e-6 * max(self.dt, 1e-12)
        # The shooting fragments need one step size: use the samples up to the first
        # irregular step (the appended last sample of a stride that does not divide the grid).
        self.n_uniform = int(np.argmin(uniform)) + 1 if not uniform.all() else len(idx)
        if self.n_uniform < 0.9 * len(idx) or self.n_uniform < 3:
            raise ValueError(
                f"{ds.name}: training needs a uniform time grid; the steps of the strided grid "
                f"vary from {steps.min():.6g} to {steps.max():.6g} s (resample the demos)"
            )
        self.n_demos = self.demos.shape[0]

    def batch(self, gen: torch.Generator, size: int) -> torch.Tensor:
        """Indices of ``size`` demos drawn at random (0 or at least all: every demo)."""
        return draw_indices(gen, self.n_demos, size)


def draw_indices(gen: torch.Generator, n: int, size: int) -> torch.Tensor:
    """``size`` of ``range(n)`` drawn at random without repetition; all of them, in order, when
    ``size`` is 0 or at least ``n``."""
    if size <= 0 or size >= n:
        return torch.arange(n)
    return torch.randperm(n, generator=gen)[:size]


class Trainer:
    """Runs the stages of a `TrainConfig` on a `Dataset` (see the module docstring).

    Args:
        dataset: demonstrations with a common goal (the model's ``x_e``).
        config: the training config.
        seed: seeds the initialisation and every random choice (deterministic on one machine).
        max_time: wall-clock budget in seconds, split over the stages by their ``time_share``
            (a stage that ends early passes its time on). A stage stopped by its budget is
            named in the result's ``time_cut`` with the steps it ran of its configured ones.
        progress: show tqdm progress bars.
        on_step: called with each history row (stage, step, loss, elapsed, ...).
        model: continue from (a copy of) this model instead of a fresh one.
        fine_tune: run stage 4 alone (the config's ``reproduce``) from ``model``, which counts
            as the best model until a step or an evaluation beats it: the result is never worse
            than it.
        fine_tune_loss: what fine-tuning minimises: ``"rmse"`` (default) the reproduction loss
            (`reproduction_loss`, stage 4), ``"shooting"`` stage 3's multiple shooting (the
            config's ``shoot_f``).
        threads: torch intra-op threads while training (default 1: the tensors are small, and
            on a loaded 2-core machine more threads made a batched SPD(2) step 16 times slower,
            19 s against 1.2 s; None leaves torch's setting).
    """

    def __init__(
        self,
        dataset: Dataset,
        config: TrainConfig,
        *,
        seed: int = 0,
        max_time: float | None = None,
        progress: bool = True,
        on_step: Callable[[dict], None] | None = None,
        model: SNMODE | None = None,
        threads: int | None = 1,
        fine_tune: bool = False,
        fine_tune_loss: str = "rmse",
    ):
        if fine_tune and model is None:
            raise ValueError("fine_tune: needs the model to start from")
        if fine_tune and config.direct:
            raise ValueError("fine_tune: stage 3 from a given model, not direct training")
        if fine_tune_loss not in FINE_TUNE_LOSSES:
            raise ValueError(
                f"fine_tune_loss: one of {', '.join(FINE_TUNE_LOSSES)}, got {fine_tune_loss!r}"
            )
        stage = "reproduce" if fine_tune_loss == "rmse" else "shoot_f"
        if fine_tune and config.stage(stage).steps == 0:
            raise ValueError(
                f"fine-tuning: the config gives it no steps ({stage}.steps is 0, as in a "
                f"config from before stage 4); set them, e.g. --set {stage}.steps=600"
            )
        if max_time is not None and not (max_time > 0 and math.isfinite(max_time)):
            raise ValueError(f"max_time: must be a positive number of seconds, got {max_time!r}")
        config = for_dataset(config, dataset)  # stride 0: from the demos
        # SPD data train at unit scale and the model is folded back exactly (training.scaling)
        self.scale = spd_scale(dataset)
        self.ds = scaled_dataset(dataset, self.scale)
        dataset = self.ds
        self.cfg = config
        self.seed = int(seed)
        self.max_time = max_time
        self.progress = progress
        self.on_step = on_step
        self.dtype = torch.float64 if config.dtype == "float64" else torch.float32
        self.threads = threads
        self.fine_tune = fine_tune
        self.fine_tune_loss = fine_tune_loss
        self.start_rmse: float | None = None
        torch.manual_seed(self.seed)
        self.gen = torch.Generator().manual_seed(self.seed)
        self.data = _Data(dataset, config, self.dtype)
        # the first optimizer imports torch._dynamo (seconds): here, not on the clock of
        # ``max_time``
        torch.optim.AdamW([torch.zeros(1, requires_grad=True)])
        self.m = dataset.manifold
        if model is not None:
            self.model = rescale_model(model, 1.0 / self.scale)  # a copy, at unit scale
        else:
            self.model = SNMODE(
                self.m, dataset.goal, config.model, dtype=self.dtype, seed=self.seed
            )
        if config.standardize != "none":
            # a parametrisation of the first layers; a given model keeps its function
            shift, scale = input_standardization(
                dataset, config.standardize, chart=self.model.config.chart
            )
            self.model.standardize_inputs(shift, scale, keep_function=model is not None)
        self.history: list[dict] = []
        self.stage_times: dict[str, float] = {}
        self.stage_rmse: dict[str, float] = {}
        self.time_cut: dict[str, tuple[int, int]] = {}
        self.best: tuple[float, dict] | None = None
        self.nonfinite = 0
        self.rollbacks = 0
        self._t0 = 0.0

    # --- fields and losses --------------------------------------------------------------
    def _field(self, which: str):
        return self.model.field(which)

    def _solve(self, fn, x0, t, method: str | None = None):
        """Solutions of ``fn`` from ``x0`` over ``t`` by the config's solver and ``method``
        (default: the config's ``method``, the evaluation's)."""
        return odeint(
            fn,
            x0,
            t,
            self.m,
            solver=self.cfg.solver,
            method=method or self.cfg.method,
            x_ref=self.model.x_e,
            check=False,
        )

    def tangent_loss(self, idx: torch.Tensor) -> torch.Tensor:
        """Mean squared Riemannian norm of ``g(x_i) - u_i`` over the batch."""
        m, d = self.m, self.data
        x = d.demos[idx, : d.n_uniform]
        u = m.log(x[:, :-1], x[:, 1:]) / d.dt
        r = self.model.g(x[:, :-1]) - u
        return m.inner(x[:, :-1], r, r).mean()

    def shooting_loss(
        self, which: str, idx: torch.Tensor, n: int, phase: int, delta: torch.Tensor
    ) -> torch.Tensor:
        """Eq. multishoot-loss for fragments of ``n`` steps starting at ``phase``."""
        m, d = self.m, self.data
        last = d.n_uniform - 1
        n = max(1, min(n, last))
        phase = phase % n if last - phase >= n else 0
        starts = torch.arange(phase, last - n + 1, n)
        K = len(starts)
        x = d.demos[idx]  # (B, N, *ps)
        seg = x[:, starts[:, None] + torch.arange(n + 1)]  # (B, K, n+1, *ps)
        xs = seg[:, :, 0]
        dx = delta[idx][:, starts]
        if self.cfg.pin_start and phase == 0:
            # the fragment at the demo's start starts there, as the evaluation does
            dx = torch.cat([torch.zeros_like(dx[:, :1]), dx[:, 1:]], dim=1)
        x0 = m.exp(xs, m.proj(xs, dx))
        t = d.times[: n + 1]
        sol = self._solve(self._field(which), x0, t, self.cfg.shooting_method)  # (n+1, B, K, *ps)
        sol = sol.movedim(0, 2)
        loss = m.sqdist(sol, seg).mean()
        if K > 1 and self.cfg.stage(self._stage).lambda_ms > 0:
            gap = m.dist(sol[:, :-1, -1], x0[:, 1:])
            loss = loss + self.cfg.stage(self._stage).lambda_ms * gap.mean()
        return loss

    def reproduction_loss(self, idx: torch.Tensor) -> torch.Tensor:
        """Mean squared distance between the demos ``idx`` and the solutions of ``f`` from their
        first samples over the whole grid: the square of `evaluate`'s RMSE on those demos."""
        d = self.data
        sol = self._solve(self._field("f"), d.demos[idx, 0], d.times).movedim(0, 1)
        return self.m.sqdist(sol, d.demos[idx]).mean()

    def lyapunov_loss(self, traj: torch.Tensor) -> torch.Tensor:
        """``mean ReLU(V(x_i) - exp(-alpha t_i) V(x_0))`` over trajectories ``(B, N, *ps)``
        (the paper's), plus ``lyapunov_projection`` times the mean squared size of the
        stability projection's correction ``|f - g| = ReLU(L_g V + alpha V) / |grad V|`` at
        their points: the paper's loss compares each point with the start only, so V may rise
        and fall between samples, and wherever it does not fall at rate alpha the projection
        bends f away from the g fitted in stage 1."""
        m, mdl = self.m, self.model
        consts = mdl.constants()
        V, gV = mdl.lyapunov(traj, consts)
        decay = torch.exp(-mdl.alpha * self.data.times)
        loss = torch.relu(V - decay * V[:, :1]).mean()
        w = self.cfg.lyapunov_projection
        if w > 0:
            with torch.no_grad():
                g = mdl.g(traj, consts)
            lg = m.inner(traj, gV, g)
            n2 = m.inner(traj, gV, gV)
            corr2 = torch.relu(lg + mdl.alpha * V) ** 2 / (n2 + torch.finfo(n2.dtype).tiny ** 0.5)
            loss = loss + w * corr2.mean()
        w = self.cfg.lyapunov_alive
        if w > 0:
            # keep the learned part of V alive on the data: ReHU(z) passes no gradient at z <= 0
            loss = loss + w * torch.relu(-mdl.convex_gap(traj, consts)).mean()
        return loss

    # --- evaluation ---------------------------------------------------------------------
    @torch.no_grad()
    def evaluate(self, which: str = "f") -> tuple[float, np.ndarray]:
        """RMSE of the solutions from the demo starts on the strided grid (paper's loss)."""
        d = self.data
        try:
            sol = self._solve(self._field(which), d.demos[:, 0], d.times).movedim(0, 1)
            err = self.m.dist(sol, d.demos)
        except LINALG_ERRORS:  # a solution that left SPD (see `_run_stage`): no finite RMSE
            return math.nan, np.full(d.n_demos, np.nan)
        per = torch.sqrt((err**2).mean(dim=1))
        return float(torch.sqrt((err**2).mean())), per.cpu().numpy()

    # --- the loop -----------------------------------------------------------------------
    def _budgets(
        self, stages: list[tuple[str, StageConfig]], reserve: float = 0.0
    ) -> dict[str, float]:
        """Each stage's share of ``max_time`` less ``reserve`` (the evaluations')."""
        if self.max_time is None:
            return {}
        shares = {n: s.time_share for n, s in stages}
        total = sum(shares.values()) or 1.0
        usable = max(self.max_time - reserve, 0.0)
        return {n: usable * v / total for n, v in shares.items()}

    def _evaluation_reserve(self, n_stages: int) -> float:
        """Time set aside from ``max_time`` for the evaluations that end each stage and the
        run (`EVALUATION_RESERVE` times one evaluation's, timed here), at most half of it."""
        t = time.perf_counter()
        self.evaluate("f")
        once = time.perf_counter() - t
        return min(0.5 * self.max_time, EVALUATION_RESERVE * once * (n_stages + 1))

    def run(self) -> TrainResult:
        cfg = self.cfg
        if self.fine_tune:
            name = "reproduce" if self.fine_tune_loss == "rmse" else "shoot_f"
            plan = [(name, cfg.stage(name))]
        elif cfg.direct:
            direct = dataclasses.replace(cfg.shoot_f, steps=cfg.direct_steps)
            plan = [("shoot_f", direct)]
        else:
            plan = [(n, cfg.stage(n)) for n in STAGES if cfg.stage(n).steps > 0]
        threads_before = torch.get_num_threads()
        if self.threads is not None:
            torch.set_num_threads(self.threads)
        self._t0 = time.perf_counter()
        reserve = self._evaluation_reserve(len(plan)) if self.max_time is not None else 0.0
        budgets = self._budgets(plan, reserve)
        interrupted = False
        diverged = None
        carry = 0.0
        g_kept: tuple[float, dict] | None = None  # the best g of stages 1a and 1b
        try:
            if self.fine_tune:  # the given model is the one to beat
                self.start_rmse = self.evaluate("f")[0]
                if math.isfinite(self.start_rmse):
                    self.best = (self.start_rmse, copy.deepcopy(self.model.state_dict()))
            for name, stage in plan:
                t_stage = time.perf_counter()
                budget = budgets.get(name)
                deadline = None if budget is None else t_stage + budget + carry
                self._run_stage(name, stage, deadline)
                self.stage_times[name] = time.perf_counter() - t_stage
                if name in STAGE_FIELD:
                    self.stage_rmse[name] = rmse = self.evaluate(STAGE_FIELD[name])[0]
                    if STAGE_FIELD[name] == "g":
                        if g_kept is not None and not rmse <= g_kept[0]:
                            # stage 1b made g worse than 1a (a short or unstable run): 1a's g
                            self.model.load_state_dict(g_kept[1])
                            self.stage_rmse[name] = rmse = g_kept[0]
                        elif math.isfinite(rmse):
                            g_kept = (rmse, copy.deepcopy(self.model.state_dict()))
                    if STAGE_FIELD[name] == "f" and math.isfinite(rmse):
                        # the assembled f of stage 2 is the model stages 3 and 4 must beat
                        self.best = (rmse, copy.deepcopy(self.model.state_dict()))
                elif self.best is not None:  # shoot_f, reproduce: the best model so far
                    self.stage_rmse[name] = self.best[0]
                if budget is not None:  # the evaluation counts against the next stage's time
                    carry = max(0.0, budget + carry - (time.perf_counter() - t_stage))
        except KeyboardInterrupt:
            interrupted = True
        except TrainingDiverged as e:
            diverged = str(e)
        if self.best is not None:
            self.model.load_state_dict(self.best[1])
        try:
            rmse, per = self.evaluate("f")
        except KeyboardInterrupt:
            interrupted, rmse, per = True, float("nan"), np.full(self.data.n_demos, np.nan)
        finally:
            torch.set_num_threads(threads_before)
        return TrainResult(
            model=rescale_model(self.model.folded(), self.scale),
            rmse=rmse,
            rmse_per_demo=[float(v) for v in per],
            elapsed=time.perf_counter() - self._t0,
            stage_times=self.stage_times,
            stage_rmse={
                **self.stage_rmse,
                **({plan[-1][0]: rmse} if plan[-1][0] in self.stage_times else {}),
            },
            history=self.history,
            interrupted=interrupted,
            diverged=diverged,
            nonfinite_steps=self.nonfinite,
            rollbacks=self.rollbacks,
            time_cut=dict(self.time_cut),
            start_rmse=self.start_rmse,
        )

    def _params(self, name: str):
        mdl = self.model
        if name in ("tangent", "shoot_g"):
            return list(mdl.h.parameters())
        if name == "lyapunov":
            return list(mdl.H.parameters()) + list(mdl.C.parameters())
        return list(mdl.parameters())

    def _run_stage(self, name: str, st: StageConfig, deadline: float | None) -> None:
        self._stage = name
        if st.optimizer == "lbfgs":
            return self._run_lbfgs(name, st, deadline)
        d = self.data
        params = self._params(name)
        groups = [{"params": params, "weight_decay": st.weight_decay}]
        delta = None
        reproduce = name == "reproduce"
        if reproduce and self.best is not None:  # from stage 3's best model
            self.model.load_state_dict(self.best[1])
        # with every demo in each step's batch, a step's loss is the squared RMSE of the
        # model it starts from: each step's model is a candidate for the best
        every_step = reproduce and (st.batch <= 0 or st.batch >= d.n_demos)
        if name in ("shoot_g", "shoot_f"):
            delta = torch.zeros_like(d.demos, requires_grad=True)
            groups.append({"params": [delta], "weight_decay": 0.0})
        opt = torch.optim.AdamW(groups, lr=st.lr)
        warmup = math.ceil(FINE_TUNE_WARMUP * st.steps) if self.fine_tune or reproduce else 0
        # a rollback (every_step only) scales the rate and warms it up again from its step
        rate = {"scale": 1.0, "since": 0}
        best_step, patience = 0, max(1, math.ceil(ROLLBACK_PATIENCE * st.steps))

        def factor(k: int) -> float:
            return rate["scale"] * lr_factor(k, st.steps, st.lr_final, warmup, rate["since"])

        sched = torch.optim.lr_scheduler.LambdaLR(opt, factor)
        trajs = None
        if name == "lyapunov":
            trajs = self._lyapunov_trajectories()
        bar = tqdm(
            total=st.steps,
            desc=(
                "fine-tune (stage 3)"
                if self.fine_tune
                else "direct (stage 3)"
                if self.cfg.direct
                else f"stage {STAGE_TITLES[name]}"
            ),
            disable=not self.progress,
            leave=True,
            dynamic_ncols=True,
        )
        bad = 0
        kept = None  # stage 2: the V whose f reproduces the demos best (lyapunov_keep_best)
        last_step = 0.0  # the last step's duration: a deadline stops the step that would pass it
        try:
            for step in range(st.steps):
                now = time.perf_counter()
                if deadline is not None and now + last_step > deadline:
                    self.time_cut[name] = (step, st.steps)  # the next step would overrun
                    break
                idx = d.batch(self.gen, st.batch)
                shot = None
                try:
                    if name == "tangent":
                        loss = self.tangent_loss(idx)
                    elif name == "lyapunov":
                        # demos and solutions of g alike (batch 0: all of them)
                        sel = draw_indices(self.gen, len(trajs), 2 * st.batch)
                        loss = self.lyapunov_loss(trajs[sel])
                    elif reproduce:
                        loss = self.reproduction_loss(idx)
                    else:
                        frac = step / max(1, st.steps - 1)
                        shot = int(round(st.shot_min + (st.shot_max - st.shot_min) * frac))
                        phase = int(torch.randint(0, max(1, shot), (1,), generator=self.gen))
                        loss = self.shooting_loss(
                            "g" if name == "shoot_g" else "f", idx, shot, phase, delta
                        )
                    value = float(loss.detach())
                except LINALG_ERRORS:
                    # a solution that left SPD in floating point (an overflowing exp) fails
                    # its Cholesky factorisation: a non-finite step like any other
                    value = math.nan
                if not math.isfinite(value):
                    bad += 1
                    self.nonfinite += 1
                    opt.zero_grad(set_to_none=True)
                    if bad >= MAX_NONFINITE:
                        raise TrainingDiverged(
                            f"stage {name}: loss non-finite for {bad} consecutive steps "
                            f"(step {step})"
                        )
                    continue
                bad = 0
                if every_step and (self.best is None or math.sqrt(value) < self.best[0]):
                    self.best = (math.sqrt(value), copy.deepcopy(self.model.state_dict()))
                    best_step = step
                if (
                    every_step
                    and step - best_step >= patience
                    and math.sqrt(value) > ROLLBACK * self.best[0]
                ):
                    best_step = step  # patience again, from here
                    self.model.load_state_dict(self.best[1])
                    opt.state.clear()
                    opt.zero_grad(set_to_none=True)
                    rate["scale"] *= ROLLBACK_LR
                    rate["since"] = step + 1
                    sched.step()
                    self.rollbacks += 1
                    row = {"stage": name, "step": step, "loss": value, "rmse": math.sqrt(value)}
                    row.update(rollback=rate["scale"], elapsed=time.perf_counter() - self._t0)
                    self.history.append(row)
                    if self.on_step is not None:
                        self.on_step(row)
                    last_step = time.perf_counter() - now
                    bar.update(1)
                    continue
                opt.zero_grad(set_to_none=True)
                loss.backward()
                torch.nn.utils.clip_grad_norm_(params, GRAD_CLIP)
                opt.step()
                sched.step()
                row = {
                    "stage": name,
                    "step": step,
                    "loss": value,
                    "elapsed": time.perf_counter() - self._t0,
                }
                if shot is not None:
                    row["shot"] = shot
                if (
                    name == "lyapunov"
                    and self.cfg.lyapunov_keep_best
                    and ((step + 1) % st.eval_every == 0 or step == st.steps - 1)
                ):
                    rmse, _ = self.evaluate("f")
                    row["rmse_f"] = rmse  # not "rmse": the learning curves' is stages 3-4's
                    if math.isfinite(rmse) and (kept is None or rmse < kept[0]):
                        kept = (rmse, copy.deepcopy(self.model.state_dict()))
                if every_step:
                    row["rmse"] = math.sqrt(value)  # of the model before this step
                elif name in ("shoot_f", "reproduce") and (
                    (step + 1) % st.eval_every == 0 or step == st.steps - 1
                ):
                    rmse, _ = self.evaluate("f")
                    row["rmse"] = rmse
                    if math.isfinite(rmse) and (self.best is None or rmse < self.best[0]):
                        self.best = (rmse, copy.deepcopy(self.model.state_dict()))
                self.history.append(row)
                if self.on_step is not None:
                    self.on_step(row)
                last_step = time.perf_counter() - now
                bar.update(1)
                post = {"loss": f"{value:.3g}"}
                if shot is not None:
                    post["shot"] = shot
                if self.best is not None:
                    post["best"] = f"{self.best[0]:.3g}"
                bar.set_postfix(post, refresh=False)
        finally:
            bar.close()
            if kept is not None:
                self.model.load_state_dict(kept[1])
        if name in ("shoot_f", "reproduce") and (
            every_step or self.best is None or not self.history or "rmse" not in self.history[-1]
        ):  # the model after the last step
            rmse, _ = self.evaluate("f")
            if math.isfinite(rmse) and (self.best is None or rmse < self.best[0]):
                self.best = (rmse, copy.deepcopy(self.model.state_dict()))
            if every_step and self.history and self.history[-1]["stage"] == name:
                # in the record (the learning curves) as one more step's, past the last
                last = self.history[-1]
                self.history.append(
                    {
                        "stage": name,
                        "step": last["step"] + 1,
                        "loss": rmse**2,
                        "rmse": rmse,
                        "elapsed": time.perf_counter() - self._t0,
                    }
                )

    def _run_lbfgs(self, name: str, st: StageConfig, deadline: float | None) -> None:
        """Stage 4 by L-BFGS (`StageConfig.optimizer`): each loss evaluation (one of the
        line search's too) is of the model it is evaluated at, so each is a candidate for the
        best; ``st.steps`` evaluations, or up to ``deadline``."""
        if self.best is not None:  # from stage 3's best model
            self.model.load_state_dict(self.best[1])
        params = self._params(name)
        opt = torch.optim.LBFGS(
            params,
            lr=1.0,
            max_iter=1,
            max_eval=LBFGS_LINE_SEARCH,
            history_size=LBFGS_HISTORY,
            tolerance_grad=0.0,
            tolerance_change=0.0,
            line_search_fn="strong_wolfe",
        )
        idx = self.data.batch(self.gen, 0)
        bar = tqdm(
            total=st.steps,
            desc="fine-tune (stage 3)" if self.fine_tune else f"stage {STAGE_TITLES[name]}",
            disable=not self.progress,
            leave=True,
            dynamic_ncols=True,
        )
        count = {"evals": 0, "stale": 0}

        def closure() -> torch.Tensor:
            opt.zero_grad(set_to_none=False)
            try:
                loss = self.reproduction_loss(idx)
                value = float(loss.detach())
            except LINALG_ERRORS:
                loss, value = None, math.nan
            count["evals"] += 1
            bar.update(1)
            if not math.isfinite(value):  # a step too far: the line search shortens it
                self.nonfinite += 1
                for p in params:
                    p.grad = torch.zeros_like(p)
                return torch.tensor(math.inf, dtype=self.dtype)
            rmse = math.sqrt(value)
            if self.best is None or rmse < self.best[0]:
                self.best = (rmse, copy.deepcopy(self.model.state_dict()))
                count["stale"] = 0
            else:
                count["stale"] += 1
            row = {"stage": name, "step": count["evals"] - 1, "loss": value, "rmse": rmse}
            row["elapsed"] = time.perf_counter() - self._t0
            self.history.append(row)
            if self.on_step is not None:
                self.on_step(row)
            bar.set_postfix({"loss": f"{value:.3g}", "best": f"{self.best[0]:.3g}"}, refresh=False)
            loss.backward()
            return loss

        last = 0.0
        try:
            while count["evals"] < st.steps and count["stale"] < LBFGS_STALE:
                now = time.perf_counter()
                if deadline is not None and now + last > deadline:
                    self.time_cut[name] = (count["evals"], st.steps)
                    break
                opt.step(closure)
                last = time.perf_counter() - now  # the next iteration's, about
        finally:
            bar.close()

    @torch.no_grad()
    def _lyapunov_trajectories(self) -> torch.Tensor:
        """Demos and solutions of ``g`` from their starts (and perturbed starts)."""
        d, m = self.data, self.m
        out = [d.demos]
        x0 = d.demos[:, 0]
        for r in range(self.cfg.lyapunov_rollouts):
            start = x0
            if r > 0:
                rng = np.random.default_rng(self.seed + r)
                v = m.random_tangent(x0.cpu().numpy(), rng=rng, scale=0.1)
                start = m.exp(x0, torch.as_tensor(v, dtype=x0.dtype))
            try:
                sol = self._solve(self._field("g"), start, d.times, self.cfg.shooting_method)
                sol = sol.movedim(0, 1)
            except LINALG_ERRORS:  # left SPD: skipped, as a non-finite solution is
                continue
            if torch.isfinite(sol).all():
                out.append(sol)
        return torch.cat(out, dim=0)


def train(
    dataset: Dataset,
    config: TrainConfig,
    *,
    seed: int = 0,
    max_time: float | None = None,
    progress: bool = True,
    on_step: Callable[[dict], None] | None = None,
) -> TrainResult:
    """Train an sNMODE on ``dataset`` with ``config`` (see `Trainer`)."""
    return Trainer(
        dataset, config, seed=seed, max_time=max_time, progress=progress, on_step=on_step
    ).run()
