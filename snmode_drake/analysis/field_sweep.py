"""Stability sweep, level (a): the learned field alone on its manifold (numpy only).

``snmode sweep MODEL --level field`` integrates ``x' = f(x)`` from many starts at once and
measures what the stability theorem promises: every start off the cut locus reaches ``x_e``, and
``V(x(t)) <= V(x_0) exp(-alpha t)``.

Starts (`field_sweep`, ``starts=10_000``): `snmode_drake.runtime.sampling.region_points` with
``seed``, i.e. uniform on sphere parts (all of S^3, the neighbourhood of the antipode included),
uniform in the box ``x_e +- box`` (`BOX_HALF_WIDTH`, data units) on Euclidean parts, uniform in
geodesic radius up to ``spd_radius`` (`SPD_RADIUS`, affine-invariant distance) around ``x_e`` on SPD
parts. Or any array of points.

Cut locus: starts within ``sqrt(machine eps)`` of the cut locus of ``x_e`` (a sphere component at
the antipode of its goal; the field's own test, where ``f = 0`` by construction) stay put. They
are counted as "on cut locus", not integrated, and left out of the convergence fraction: the
guarantee is quasi-global.

Integration: up to ``chunk`` starts at once (refilled from the rest as starts stop), one
`snmode_drake.solvers.odeint` call per step (``solver="exp"``, ``method="rk4"`` by default). Each
start keeps its own clock and step ``h``: ``x' = h f(x)`` over ``[0, 1]`` is ``x' = f(x)`` over
``[0, h]``, so one call advances every start by its own step. The first stage reuses ``f`` from
the evaluation that gave ``V`` at the step's start (4 evaluations per RK4 step). Unless a fixed
``dt`` is given the step is error-controlled: a step is accepted when its distance from the
Exp-Euler step ``exp_x(h f(x))`` (``~ h^2 |f' f| / 2``) is at most `STEP_RTOL` times its length
``h |f|`` (``f`` changes by at most ~10 % over a step), else retried shorter; ``h`` is at most
``duration / MIN_STEPS`` and ``STEP_LENGTH / |f|``, at least ``H_MIN`` times that (accepted there
regardless, counted as forced). A step whose trial stages leave the field's domain (an SPD
stage past float range, rounded indefinite) or whose end has a non-finite ``V`` is rejected the
same way; at the smallest step the start ends "non-finite". A start gets `MAX_STEPS` step
attempts (``max_steps``); one that spends them ends as "step budget", not converged.

Stiffness: with the paper's ``V`` and a small ``eps`` the field is stiff in a thin layer at the
edge of the zone where the ReHU term of ``V`` switches on (``C(F(x)) ~ C(F(x_e))``): there
``V ~ eps d^2``, ``grad V`` turns over a distance ``~ eps * rehu_d``, and trajectories slide
along the layer. An explicit step must resolve it; larger fixed steps chatter across it, raise
``V`` and stall. Such starts end as "step budget", and no budget cures it: the remedy is at
training time, a centred ICNN (``SNMODEConfig.centered``, the S^3 default: ``C(F(x)) -
C(F(x_e)) >= 0`` everywhere, so no such zone) or a larger ``eps`` and ReHU width (measurements:
``benchmarks/README.md``, "The field sweep"; ``results/README.md``).

Stopping and convergence (``tol``, default `TOL` = 1e-3 in the manifold distance: rad on S^3,
data units on R^n, affine-invariant on SPD, ``sqrt(dp^2 + dtheta^2)`` on products):

- a start stops once ``V <= eps tol^2``. Since ``V >= eps d(x, x_e)^2`` exactly (the ReHU term is
  >= 0) and ``V`` does not increase along the continuous flow, ``d <= tol`` holds from then on;
- otherwise it runs to ``duration``. Default: the time the guarantee needs to bring the largest
  ``V(x_0)`` down to that level, ``1.1 ln(max V(x_0) / (eps tol^2)) / alpha``, at most
  `DURATION_CAP` (time units of the model, e.g. s);
- converged: ``d(x(T), x_e) <= tol`` at its last time ``T``; time to converge: the first sampled
  time after which ``d <= tol`` up to ``T``.

Per start: the empirical exponential rate, minus the least-squares slope of ``ln V(x(t))`` over the
samples with ``V >= V_FIT_MIN``; the excess over the bound, ``max_t ln(V(t) / V_0) + alpha t``
(<= 0 when the bound holds); the worst increase of ``V`` between consecutive steps, absolute and
relative (a solver can show increases of the order of its step error; an increase counts when it
exceeds ``INCREASE_RTOL V + INCREASE_ATOL``). Since the exact flow of ``f`` never raises ``V``,
the adaptive step control rejects and halves a step that raises it by more than that (not for
``ts``; a step at the smallest size is accepted and counted as forced), so increases left in the
report come from forced steps (an accepted step costs no more for the rule: its evaluation at
the new point is the next step's first; a rejected one costs that evaluation more). The Exp
solver is second order whatever the stepper (`snmode_drake.solvers`), so its own excess over
the bound is larger than RK4's; ``solver="dc"`` keeps RK4's order at about twice the cost.
``solver="ts"`` integrates a different ODE away from ``x_e`` (the projection onto the tangent
space at ``x_e`` is not the push-forward of ``f``), which the guarantee does not cover.
``V(t)`` of the first `TRACES` starts is kept for the picture
(`snmode_drake.analysis.sweep_report.plot_basin`; the table is its `format_report`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from tqdm import tqdm

from snmode_drake.checks import check_positive
from snmode_drake.manifolds import SPD, Euclidean, Product, Sphere
from snmode_drake.runtime import Model
from snmode_drake.runtime.sampling import BOX_HALF_WIDTH, SPD_RADIUS, region_points
from snmode_drake.solvers import METHODS, SOLVERS, odeint

#: convergence radius around x_e (manifold distance)
TOL = 1e-3
#: the most starts ``snmode sweep --starts`` takes (the field sweep holds every solution)
MAX_STARTS = 1_000_000
#: default duration at most this (time units of the model)
DURATION_CAP = 1000.0
#: adaptive steps: at most duration / MIN_STEPS and STEP_LENGTH / |f| long, at least H_MIN
#: times duration / MIN_STEPS; accepted when the step's distance from the Exp-Euler step is at
#: most STEP_RTOL times its length (+ STEP_ATOL); grown by at most GROWTH after a step
MIN_STEPS = 100
STEP_LENGTH = 0.25
STEP_RTOL = 0.05
GROWTH = 1.5
STEP_ATOL = 1e-12
H_MIN = 1e-6
#: default budget of step attempts per start (a start that spends it ends as "step budget");
#: a start of a smooth field needs MIN_STEPS to a few hundred
MAX_STEPS = 2_000
#: how a start ended: not integrated (on the cut locus), V <= eps tol^2, at the duration, out of
#: step attempts, or at a non-finite value
STATUS = ("cut locus", "stopped", "duration", "step budget", "non-finite")
#: the rate fit uses samples with V at least this
V_FIT_MIN = 1e-10
#: a step's V increase counts when above INCREASE_RTOL * V + INCREASE_ATOL (beyond rounding)
INCREASE_RTOL = 1e-6
INCREASE_ATOL = 1e-12
#: the bound V <= V0 exp(-alpha t) counts as broken when exceeded by this factor (log)
BOUND_TOL = 1e-2
#: starts integrated together (two of `snmode_drake.runtime.EVAL_CHUNK`'s chunks: one per worker
#: on two cores), and starts whose V(t) is kept for the picture
CHUNK = 4096
TRACES = 40
#: samples kept per trace at most (longer traces are thinned)
TRACE_POINTS = 4000


@dataclass
class SweepReport:
    """Result of `field_sweep`. Per-start arrays have length ``n`` (the number of starts);
    ``rate``, ``time_to_converge`` are nan where undefined (on the cut locus, not converged,
    too few samples). `to_dict` gives the JSON-ready summary."""

    model: str | None
    manifold: str
    variant: str
    alpha: float
    eps: float
    x_e: np.ndarray
    settings: dict
    starts: np.ndarray  # (n, *point_shape)
    on_cut: np.ndarray  # (n,) bool
    converged: np.ndarray  # (n,) bool, False on the cut locus
    initial_distance: np.ndarray  # (n,)
    final_distance: np.ndarray  # (n,) at the last time
    final_time: np.ndarray  # (n,) last time (stop or duration)
    time_to_converge: np.ndarray  # (n,)
    V0: np.ndarray  # (n,)
    V_final: np.ndarray  # (n,)
    rate: np.ndarray  # (n,) fitted exponential rate of V
    bound_excess: np.ndarray  # (n,) max_t ln(V(t)/V0) + alpha t
    max_increase: np.ndarray  # (n,) worst V(t_{i+1}) - V(t_i)
    max_increase_rel: np.ndarray  # (n,) worst (V(t_{i+1}) - V(t_i)) / V(t_i)
    increased: np.ndarray  # (n,) bool, an increase beyond INCREASE_RTOL/ATOL
    steps: np.ndarray  # (n,) steps taken
    rejected: np.ndarray  # (n,) step attempts rejected by the step control
    rejected_rise: np.ndarray  # (n,) of which because V rose over the step
    forced: np.ndarray  # (n,) steps accepted at the smallest step above the error target
    status: np.ndarray  # (n,) str, one of STATUS
    traces: list = field(default_factory=list)  # [(start index, t (k,), V (k,)), ...]
    elapsed_s: float = 0.0

    @property
    def passed(self) -> bool:
        """Every start off the cut locus converged."""
        return bool(np.all(self.converged[~self.on_cut]))

    def summary(self) -> dict:
        """Counts, fractions and statistics (JSON-ready: a statistic that is not a finite
        number, e.g. the largest final distance where a start ended "non-finite", is None)."""
        off = ~self.on_cut
        n_off = int(off.sum())
        conv = self.converged & off
        tc = self.time_to_converge[conv]
        rate = self.rate[off & np.isfinite(self.rate)]
        excess = self.bound_excess[off]
        inc = self.max_increase[off]
        inc_rel = self.max_increase_rel[off]

        def stat(a, fn):  # JSON-ready: None for no data and for inf / nan (a non-finite end)
            return _num(fn(a)) if a.size else None

        return {
            "starts": int(len(self.starts)),
            "on cut locus": int(self.on_cut.sum()),
            "converged": int(conv.sum()),
            "not converged": int(n_off - conv.sum()),
            "convergence fraction": float(conv.sum() / n_off) if n_off else None,
            "time to converge": {
                "median": stat(tc, np.median),
                "p95": stat(tc, lambda a: np.percentile(a, 95)),
                "max": stat(tc, np.max),
            },
            "rate": {
                "alpha": self.alpha,
                "median": stat(rate, np.median),
                "p05": stat(rate, lambda a: np.percentile(a, 5)),
                "min": stat(rate, np.min),
                "min / alpha": (
                    stat(rate, np.min) / self.alpha if rate.size and self.alpha > 0 else None
                ),
            },
            "bound excess": {
                "max": stat(excess[np.isfinite(excess)], np.max),
                "fraction above tol": float(np.mean(excess > BOUND_TOL)) if n_off else None,
            },
            "V increase": {
                "max": stat(inc[np.isfinite(inc)], np.max),
                "max relative": stat(inc_rel[np.isfinite(inc_rel)], np.max),
                "fraction of starts": float(np.mean(self.increased[off])) if n_off else None,
            },
            "steps": {
                "max": int(self.steps.max(initial=0)),
                "total": int(self.steps.sum()),
                "rejected": int(self.rejected.sum()),
                "rejected for a rise of V": int(self.rejected_rise.sum()),
                "forced at the smallest step": int(self.forced.sum()),
            },
            "ended": {k: int(np.sum(self.status == k)) for k in STATUS},
            "initial distance max": stat(self.initial_distance[off], np.max),
            # how far in time the starts got: below the duration for those out of steps
            "final time": {
                "min": stat(self.final_time[off], np.min),
                "median": stat(self.final_time[off], np.median),
                "max": stat(self.final_time[off], np.max),
            },
            "final distance max": stat(self.final_distance[off], np.max),
        }

    def worst(self, n: int = 5) -> dict:
        """The ``n`` slowest converged starts and up to ``n`` non-converged ones."""
        off = ~self.on_cut

        def row(i):
            return {
                "index": int(i),
                "x0": self.starts[i].tolist(),
                "initial distance": _num(self.initial_distance[i]),
                "final distance": _num(self.final_distance[i]),
                "time to converge": _num(self.time_to_converge[i]),
                "V0": _num(self.V0[i]),
                "V final": _num(self.V_final[i]),
                "ended": str(self.status[i]),
            }

        conv = np.flatnonzero(self.converged & off)
        slow = conv[np.argsort(-self.time_to_converge[conv], kind="stable")[:n]]
        bad = np.flatnonzero(~self.converged & off)
        bad = bad[np.argsort(-self.final_distance[bad], kind="stable")[:n]]
        return {"slowest": [row(i) for i in slow], "not converged": [row(i) for i in bad]}

    def to_dict(self, per_start: bool = False) -> dict:
        """The summary, settings and worst starts; with ``per_start`` also every per-start
        array as lists (nan as None)."""
        d = {
            "level": "field",
            "model": self.model,
            "manifold": self.manifold,
            "variant": self.variant,
            "alpha": self.alpha,
            "eps": self.eps,
            "x_e": self.x_e.tolist(),
            "settings": self.settings,
            "summary": self.summary(),
            "worst": self.worst(),
            "elapsed_s": self.elapsed_s,
            "passed": self.passed,
        }
        if per_start:
            names = (
                "on_cut",
                "converged",
                "initial_distance",
                "final_distance",
                "final_time",
                "time_to_converge",
                "V0",
                "V_final",
                "rate",
                "bound_excess",
                "max_increase",
                "max_increase_rel",
                "increased",
                "steps",
                "rejected",
                "rejected_rise",
                "forced",
            )
            d["per_start"] = {k: [_num(v) for v in getattr(self, k).tolist()] for k in names}
            d["per_start"]["starts"] = self.starts.tolist()
            d["per_start"]["status"] = self.status.tolist()
        return d


def _num(v):
    """A JSON number (nan and inf as None)."""
    if isinstance(v, bool | np.bool_):
        return bool(v)
    v = float(v)
    return v if math.isfinite(v) else None


def field_sweep(
    model: Model,
    *,
    starts: int | np.ndarray = 10_000,
    box: float = BOX_HALF_WIDTH,
    spd_radius: float = SPD_RADIUS,
    seed: int = 0,
    duration: float | None = None,
    dt: float | None = None,
    solver: str = "exp",
    method: str = "rk4",
    tol: float = TOL,
    chunk: int = CHUNK,
    max_steps: int = MAX_STEPS,
    progress: bool = False,
) -> SweepReport:
    """Integrate ``model.f`` from many starts and measure convergence (module docstring).

    Args:
        model: a loaded model (`snmode_drake.runtime.load_model`).
        starts: how many starts to sample over the region, or an array ``(n, *point_shape)``.
        box, spd_radius: the region on Euclidean parts (half-width around ``x_e``, data units)
            and SPD parts (geodesic radius); sphere parts are sampled whole.
        seed: sampling seed.
        duration: integration horizon (time units of the model); default: the guarantee's time
            to reach ``eps tol^2`` from the largest ``V(x_0)`` (times 1.1), at most
            `DURATION_CAP`.
        dt: a fixed time step; default: adaptive (module docstring).
        solver, method: as `snmode_drake.solvers.odeint`.
        tol: convergence radius (manifold distance).
        chunk: starts integrated together (refilled from the rest as starts stop).
        max_steps: step attempts per start before it is given up as "step budget".
        progress: a tqdm bar (stderr) counting finished starts.

    Returns:
        a `SweepReport`. Raises ValueError for a bad argument.
    """
    m = model.manifold
    t_start = time.perf_counter()
    check_positive("tol", tol)
    check_positive("box", box)
    check_positive("spd_radius", spd_radius)
    if duration is not None:
        check_positive("duration", duration)
    if dt is not None:
        check_positive("dt", dt)
    if solver not in SOLVERS:
        raise ValueError(f"solver: unknown solver {solver!r}; choose one of {', '.join(SOLVERS)}")
    if method not in METHODS:
        raise ValueError(f"method: unknown method {method!r}; choose one of {', '.join(METHODS)}")
    for name, v in (("chunk", chunk), ("max_steps", max_steps)):
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 1:
            raise ValueError(f"{name}: must be a positive integer, got {v!r}")
    rng = np.random.default_rng(seed)
    if isinstance(starts, int | np.integer) and not isinstance(starts, bool):
        if starts < 1:
            raise ValueError(f"starts: must be >= 1, got {starts}")
        x0 = region_points(m, model.x_e, int(starts), box=box, spd_radius=spd_radius, rng=rng)
        region = _region_text(m, box, spd_radius)
    else:
        x0 = np.array(starts, dtype=np.float64)
        m.check_point(x0, "starts")
        if x0.ndim != 1 + len(m.point_shape) or len(x0) < 1:
            raise ValueError(f"starts: expected (n, {m.point_shape}) points, got {x0.shape}")
        region = "given points"
    n = len(x0)
    xe = model.x_e
    xe_b = np.broadcast_to(xe, x0.shape)
    cut = m.near_cut(xe_b, x0, float(np.finfo(np.float64).eps) ** 0.5)
    on_cut = np.zeros(n, bool) if cut is None else np.asarray(cut, bool)
    V0, d0 = model.V(x0), m.dist(xe_b, x0)
    v_stop = model.eps * tol * tol
    off = ~on_cut
    v0_max = float(V0[off].max()) if off.any() else 0.0
    if duration is None:
        if model.alpha > 0 and v0_max > v_stop:
            duration = min(1.1 * math.log(v0_max / v_stop) / model.alpha, DURATION_CAP)
        elif model.alpha > 0:
            duration = min(1.0 / model.alpha, DURATION_CAP)
        else:
            duration = DURATION_CAP
        duration_rule = "guarantee" if duration < DURATION_CAP else "cap"
    else:
        duration = float(duration)
        duration_rule = "given"
    h_max = duration / MIN_STEPS if dt is None else float(dt)
    out = _Results(n, x0)
    out.V0[:] = V0
    out.d0[:] = d0
    trace_ids = set(np.flatnonzero(off)[:TRACES].tolist())
    traces: dict[int, list] = {i: [] for i in trace_ids}
    # the count, not tqdm's percentage: 4996 of 5000 would read as 100 % (rounded up)
    bar_format = "{desc}: {n_fmt}/{total_fmt} |{bar}| [{elapsed}<{remaining}, {rate_fmt}{postfix}]"
    with tqdm(
        total=n,
        desc="sweep",
        unit="start",
        disable=not progress,
        mininterval=0.5,
        bar_format=bar_format,
    ) as bar:
        bar.update(int(on_cut.sum()))
        # trial stages past float range are rejected (non-finite), not warned about
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            _integrate(
                model,
                out,
                np.flatnonzero(off),
                traces,
                pool=int(chunk),
                duration=duration,
                dt_fixed=dt,
                h_max=h_max,
                max_steps=int(max_steps),
                v_stop=v_stop,
                tol=tol,
                solver=solver,
                method=method,
                bar=bar,
            )
    out.final_distance[on_cut] = d0[on_cut]
    out.V_final[on_cut] = V0[on_cut]
    settings = {
        "region": region,
        "box": box,
        "spd_radius": spd_radius,
        "seed": seed,
        "duration": duration,
        "duration rule": duration_rule,
        "dt": dt,
        "step control": None
        if dt is not None
        else {
            "h_max": h_max,
            "rtol": STEP_RTOL,
            "step length": STEP_LENGTH,
            "h_min": H_MIN * h_max,
        },
        "solver": solver,
        "method": method,
        "tol": tol,
        "stop at V <=": v_stop,
        "chunk": chunk,
        "max_steps": max_steps,
    }
    return SweepReport(
        model=model.path,
        manifold=m.name,
        variant=model.variant,
        alpha=model.alpha,
        eps=model.eps,
        x_e=np.array(xe),
        settings=settings,
        starts=x0,
        on_cut=on_cut,
        converged=(out.final_distance <= tol) & off,
        initial_distance=d0,
        final_distance=out.final_distance,
        final_time=out.final_time,
        time_to_converge=np.where((out.final_distance <= tol) & off, out.t_in, np.nan),
        V0=V0,
        V_final=out.V_final,
        rate=out.rate(),
        bound_excess=out.excess,
        max_increase=out.inc,
        max_increase_rel=out.inc_rel,
        increased=out.increased,
        steps=out.steps,
        rejected=out.rejected,
        rejected_rise=out.rejected_rise,
        forced=out.forced,
        status=np.array(STATUS, dtype=object)[out.status].astype(str),
        traces=[
            (i, np.array([a for a, _ in traces[i]]), np.array([b for _, b in traces[i]]))
            for i in sorted(traces)
        ],
        elapsed_s=time.perf_counter() - t_start,
    )


class _Results:
    """Per-start running statistics of `field_sweep`."""

    def __init__(self, n: int, x0: np.ndarray):
        nan = np.full(n, np.nan)
        self.x = x0.copy()
        self.V0, self.d0 = nan.copy(), nan.copy()
        self.final_distance, self.final_time, self.V_final = nan.copy(), nan.copy(), nan.copy()
        self.t_in = nan.copy()  # start of the current stretch with d <= tol
        self.V_prev = nan.copy()
        self.excess = np.full(n, -np.inf)
        self.inc = np.full(n, -np.inf)
        self.inc_rel = np.full(n, -np.inf)
        self.increased = np.zeros(n, bool)
        self.steps = np.zeros(n, np.int64)
        self.rejected = np.zeros(n, np.int64)
        self.rejected_rise = np.zeros(n, np.int64)  # of which for a rise of V
        self.forced = np.zeros(n, np.int64)
        self.status = np.full(n, STATUS.index("cut locus"), np.int64)
        self.sums = np.zeros((5, n))  # count, sum t, sum t^2, sum y, sum t y (y = ln V)

    def record(self, i, t, V, d, alpha, tol):
        """Sample ``(t, V, d)`` of the starts ``i``."""
        prev = self.V_prev[i]
        has = np.isfinite(prev)
        inc = np.where(has, V - prev, -np.inf)
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = np.where(has & (prev > 0), inc / prev, -np.inf)
            ex = np.where((V > 0) & (self.V0[i] > 0), np.log(V / self.V0[i]) + alpha * t, -np.inf)
        self.inc[i] = np.maximum(self.inc[i], inc)
        self.inc_rel[i] = np.maximum(self.inc_rel[i], rel)
        self.increased[i] |= inc > INCREASE_RTOL * np.abs(prev) + INCREASE_ATOL
        self.excess[i] = np.maximum(self.excess[i], ex)
        self.V_prev[i] = V
        inside = d <= tol
        tin = self.t_in[i]
        self.t_in[i] = np.where(inside, np.where(np.isnan(tin), t, tin), np.nan)
        fit = V >= V_FIT_MIN
        y = np.log(np.where(fit, V, 1.0))
        w = fit.astype(np.float64)
        self.sums[:, i] += np.stack([w, w * t, w * t * t, w * y, w * t * y])

    def rate(self) -> np.ndarray:
        n, st, stt, sy, sty = self.sums
        den = n * stt - st * st
        with np.errstate(divide="ignore", invalid="ignore"):
            slope = (n * sty - st * sy) / den
        scale = np.maximum(n * stt, 1e-300)
        return np.where((n >= 3) & (den > 1e-12 * scale), -slope, np.nan)


def _integrate(
    model,
    out,
    todo,
    traces,
    *,
    pool,
    duration,
    dt_fixed,
    h_max,
    max_steps,
    v_stop,
    tol,
    solver,
    method,
    bar,
):
    """Integrate the starts ``todo``, at most ``pool`` at a time (refilled as starts stop), each
    with its own clock and step, until each stops (module docstring)."""
    m = model.manifold
    xe = model.x_e
    bshape = (...,) + (None,) * len(m.point_shape)
    n = len(out.x)
    x, f = out.x, np.zeros_like(out.x)
    V, t, h = np.zeros(n), np.zeros(n), np.zeros(n)
    h_min = H_MIN * h_max
    tracked = np.zeros(n, bool)
    tracked[list(traces)] = True
    known = np.zeros(n, bool)  # f and V are those of the current point
    # the exact flow of f never raises V; ts integrates another ODE (module docstring)
    monotone = solver != "ts"
    active = np.zeros(0, np.int64)  # starts in flight
    fresh = np.zeros(0, np.int64)  # starts at a new point: evaluate and record
    new = np.zeros(0, np.int64)  # starts entering the pool
    queue = 0
    shown = time.monotonic()
    while True:
        if active.size and time.monotonic() - shown > 1.0:  # the stiff tail finishes rarely
            shown = time.monotonic()
            bar.set_postfix_str(f"{active.size} running, slowest at t = {t[active].min():.4g}")
        if active.size < pool and queue < len(todo):
            new = todo[queue : queue + pool - active.size]
            queue += len(new)
            active = np.concatenate([active, new])
        e = np.concatenate([fresh, new])
        stale = e[~known[e]]  # f and V not yet evaluated at the current point
        if stale.size:
            ev = _evaluate_or_nan(model, x[stale])
            f[stale], V[stale] = ev["f"], ev["V"]
            known[stale] = True
        if new.size:
            if dt_fixed is not None:
                h[new] = float(dt_fixed)
            else:
                speed = np.sqrt(np.maximum(m.inner(x[new], f[new], f[new]), 0.0))
                h[new] = np.minimum(h_max, STEP_LENGTH / np.maximum(speed, 1e-300))
            new = new[:0]
        if e.size:
            d = m.dist(np.broadcast_to(xe, x[e].shape), x[e])
            out.record(e, t[e], V[e], d, model.alpha, tol)
            for j in e[tracked[e]]:
                tr = traces[int(j)]
                tr.append((float(t[j]), float(V[j])))
                if len(tr) > TRACE_POINTS:  # thin out a long (stiff) trace, keep its ends
                    tr[1:-1] = tr[2:-1:2]
            finite = np.isfinite(V[e]) & np.all(np.isfinite(m.to_flat(x[e])), axis=-1)
            budget = out.steps[e] + out.rejected[e] >= max_steps
            done = (V[e] <= v_stop) | ~finite | (t[e] >= duration * (1 - 1e-12)) | budget
            if done.any():
                k = e[done]
                out.final_distance[k] = np.where(finite[done], d[done], np.inf)
                out.final_time[k] = t[k]
                out.V_final[k] = V[k]
                out.status[k] = np.where(
                    V[k] <= v_stop,
                    STATUS.index("stopped"),
                    np.where(
                        ~finite[done],
                        STATUS.index("non-finite"),
                        np.where(
                            budget[done], STATUS.index("step budget"), STATUS.index("duration")
                        ),
                    ),
                )
                active = np.setdiff1d(active, k, assume_unique=True)
                if not active.size and queue >= len(todo):
                    bar.set_postfix_str("none running", refresh=False)  # not a stale count
                bar.update(int(done.sum()))
        if not active.size:
            if queue >= len(todo):
                break
            fresh = fresh[:0]
            continue
        a = active
        xa, fa = x[a], f[a]
        ha = np.minimum(h[a], duration - t[a])
        hb = ha[bshape]
        hf = hb * fa

        def field(z, xa=xa, hf=hf, hb=hb):
            # x' = h f(x) over [0, 1] is x' = f(x) over [0, h], start by start; the first
            # evaluation of a step is at exactly xa, whose f is known
            return hf if z is xa else hb * _f_or_nan(model, z)

        xn = odeint(
            field, xa, np.array([0.0, 1.0]), m, solver=solver, method=method, x_ref=xe, check=False
        )[-1]
        # a stage past float range can leave the domain (an SPD matrix rounded indefinite):
        # such a step is too long; the old point stands in for it until it is rejected
        dom = _in_domain(m, xn)
        if not dom.all():
            xn = np.where(dom[bshape], xn, xa)
        if dt_fixed is not None:  # a fixed step out of the domain ends its start there
            ok = np.ones(len(a), bool)
            xn[~dom] = np.nan
        else:
            # the step's error scale: its distance from the same solver's Euler step (for Exp
            # exp_x(h f(x)), no new evaluation), ~ h^2 |f'f| / 2, against the length of the
            # step: f changes by at most about 2 STEP_RTOL of itself over an accepted step
            move = np.sqrt(np.maximum(m.inner(xa, hf, hf), 0.0))
            if solver == "exp":
                xe1 = m.exp(xa, hf)
                xe1 = np.where(_in_domain(m, xe1)[bshape], xe1, xa)
            else:
                xe1 = odeint(
                    field,
                    xa,
                    np.array([0.0, 1.0]),
                    m,
                    solver=solver,
                    method="euler",
                    x_ref=xe,
                    check=False,
                )[-1]
            err = m.dist(xn, xe1)
            target = STEP_RTOL * move + STEP_ATOL
            # a step that raises V is an error of the step (the exact flow of f does not):
            # rejected and halved, as an error over the target would be
            evn = _evaluate_or_nan(model, xn)
            Va = V[a]
            rise = (evn["V"] > Va + INCREASE_RTOL * np.abs(Va) + INCREASE_ATOL) & monotone
            # a step whose trial stages left the manifold's domain (an SPD stage past float
            # range: no Cholesky factor) is too long, as one over the error target is
            bad = ~(err <= target) | ~np.isfinite(evn["V"]) | ~dom | rise
            forced = bad & (ha <= h_min)
            ok = ~bad | forced
            if (forced & ~dom).any():  # even the shortest step leaves the domain: stop there
                xn[forced & ~dom] = np.nan
                evn["V"][forced & ~dom] = np.nan
            out.forced[a[forced]] += 1
            out.rejected_rise[a[rise & ~forced]] += 1
            with np.errstate(divide="ignore", invalid="ignore"):
                fac = np.clip(0.9 * target / err, 0.2, GROWTH)  # err / move grows like h
            fac = np.where(np.isfinite(fac), fac, np.where(np.isfinite(err), GROWTH, 0.2))
            fac = np.where(rise, np.minimum(fac, 0.5), fac)
            speed = move / np.maximum(ha, 1e-300)
            cap = np.minimum(h_max, STEP_LENGTH / np.maximum(speed, 1e-300))
            h[a] = np.clip(ha * fac, h_min, np.maximum(cap, h_min))
        acc = a[ok]
        out.steps[acc] += 1
        out.rejected[a[~ok]] += 1
        x[acc] = xn[ok]
        if dt_fixed is None:  # evaluated at the new points already
            f[acc], V[acc] = evn["f"][ok], evn["V"][ok]
        else:
            known[acc] = False
        last = duration - t[acc] - ha[ok] <= 1e-12 * duration
        t[acc] = np.where(last, duration, t[acc] + ha[ok])
        fresh = acc
        rej = a[~ok]
        if rej.size:  # rejected starts at their old point still count against the budget
            over = rej[out.steps[rej] + out.rejected[rej] >= max_steps]
            fresh = np.concatenate([fresh, over])


def _in_domain(m, x) -> np.ndarray:
    """Per point: finite, and positive definite in every SPD part (the field's domain)."""
    finite = np.all(np.isfinite(m.to_flat(x)), axis=-1)
    ok = finite.copy()
    if finite.any():
        err = m._manifold_error(np.asarray(x[finite], dtype=np.float64))
        if err is not None:
            ok[finite] = np.isfinite(err)
    return ok


def _evaluate_or_nan(model, x) -> dict[str, np.ndarray]:
    """``model.evaluate(x)``, with NaN ``f`` and ``V`` at the points outside the field's domain
    (`_in_domain`: an SPD matrix that rounding made indefinite) instead of an error for the
    batch; the points inside are evaluated together."""
    dom = _in_domain(model.manifold, x)
    if dom.all():
        try:
            return model.evaluate(x)
        except np.linalg.LinAlgError:  # positive eigenvalues, yet no Cholesky factor: rare
            pass
    f = np.full_like(x, np.nan)
    V = np.full(len(x), np.nan)
    idx = np.flatnonzero(dom)
    if not idx.size:
        return {"f": f, "V": V}
    try:
        ev = model.evaluate(x[idx])
        f[idx], V[idx] = ev["f"], ev["V"]
    except np.linalg.LinAlgError:  # the rare point again: one by one
        for j in idx:
            try:
                ev = model.evaluate(x[j : j + 1])
            except np.linalg.LinAlgError:
                continue
            f[j], V[j] = ev["f"][0], ev["V"][0]
    return {"f": f, "V": V}


def _f_or_nan(model, x) -> np.ndarray:
    return _evaluate_or_nan(model, x)["f"]


def _region_text(m, box: float, spd_radius: float) -> str:
    comps = m.components if isinstance(m, Product) else (m,)
    parts = []
    for c in comps:
        if isinstance(c, Sphere):
            parts.append(f"uniform on {c.name}")
        elif isinstance(c, Euclidean):
            parts.append(f"{c.name}: box x_e +- {box:g}")
        elif isinstance(c, SPD):
            parts.append(f"{c.name}: geodesic ball of radius {spd_radius:g} around x_e")
        else:  # pragma: no cover
            parts.append(f"{c.name}: random")
    # a power such as (R3xS3)^9: its factor's text once
    for period in range(1, len(parts)):
        reps, rest = divmod(len(parts), period)
        if not rest and parts == parts[:period] * reps:
            return f"each of {reps} factors: " + ", ".join(parts[:period])
    return ", ".join(parts)
