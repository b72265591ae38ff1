"""Stability sweep, level (a): the learned field alone on its manifold (numpy only).

``snmode sweep MODEL --level field`` integrates ``x' = f(x)`` from many starts at once and
measures what the stability theorem promises: every start off the cut locus reaches ``x_e``, and
``V(x(t)) <= V(x_0) exp(-alpha t)``.

Starts (`field_sweep`, ``starts=10_000``): `snmode_drake.sampling.region_points` with ``seed``,
i.e. uniform on sphere parts (all of S^3, the neighbourhood of the antipode included), uniform in
the box ``x_e +- box`` (`BOX_HALF_WIDTH`, data units) on Euclidean parts, uniform in geodesic
radius up to ``spd_radius`` (`SPD_RADIUS`, affine-invariant distance) around ``x_e`` on SPD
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

Stiffness: with a small ``eps`` the field is stiff in a thin layer at the edge of the zone where
the ReHU term of ``V`` switches on (``C(F(x)) ~ C(F(x_e))``): there ``V ~ eps d^2``, ``grad V``
turns over a distance ``~ eps * rehu_d``, and trajectories slide along the layer. An explicit
step must resolve it; larger fixed steps chatter across it, raise ``V`` and stall. Such starts
end as "step budget", and no budget cures it: the remedy is at training time, a larger ``eps``
and ReHU width (measurements: ``benchmarks/README.md``, "The field sweep").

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
``V(t)`` of the first `TRACES` starts is kept for the picture (`plot_basin`).
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass, field

import numpy as np
from tqdm import tqdm

from snmode_drake.manifolds import SPD, Euclidean, Product, Sphere
from snmode_drake.runtime import Model
from snmode_drake.sampling import BOX_HALF_WIDTH, SPD_RADIUS, region_points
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
#: starts integrated together, and starts whose V(t) is kept for the picture
CHUNK = 2048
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
        """Counts, fractions and statistics (JSON-ready)."""
        off = ~self.on_cut
        n_off = int(off.sum())
        conv = self.converged & off
        tc = self.time_to_converge[conv]
        rate = self.rate[off & np.isfinite(self.rate)]
        excess = self.bound_excess[off]
        inc = self.max_increase[off]
        inc_rel = self.max_increase_rel[off]

        def stat(a, fn):
            return float(fn(a)) if a.size else None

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
    _check_positive("tol", tol)
    _check_positive("box", box)
    _check_positive("spd_radius", spd_radius)
    if duration is not None:
        _check_positive("duration", duration)
    if dt is not None:
        _check_positive("dt", dt)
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
    with tqdm(total=n, desc="sweep", unit="start", disable=not progress, mininterval=0.5) as bar:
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


def _check_positive(name: str, v) -> None:
    if isinstance(v, bool) or not isinstance(v, int | float | np.floating | np.integer):
        raise ValueError(f"{name}: must be a number, got {v!r}")
    if not math.isfinite(v) or v <= 0:
        raise ValueError(f"{name}: must be a finite number > 0, got {v!r}")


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


# --- picture ----------------------------------------------------------------------------------
def _views(
    manifold, x_e: np.ndarray, x: np.ndarray
) -> list[tuple[str, np.ndarray, list[str], bool]]:
    """``[(title, coordinates (n, 2 or 3), axis labels, is S^3), ...]`` for at most two components
    with a picture view: S^3 as ``r = vec(conj(x_e) log_{x_e}(q))`` (rad), R^2/R^3 and spheres
    in R^2/R^3 as their coordinates, SPD(2) in Mandel coordinates."""
    from snmode_drake.datasets.plot import s3_goal_tangent, spd_mandel

    comps = manifold.components if isinstance(manifold, Product) else (manifold,)
    xs = manifold.split(x) if isinstance(manifold, Product) else [x]
    es = manifold.split(x_e) if isinstance(manifold, Product) else [x_e]
    out = []
    for c, xc, ec in zip(comps, xs, es, strict=True):
        if isinstance(c, Sphere) and c.ambient_size == 4:
            out.append(
                (
                    f"{c.name}: r = log_x_e(q) in the goal's frame (|r| = pi: cut locus)",
                    s3_goal_tangent(ec, xc),
                    ["rx (rad)", "ry (rad)", "rz (rad)"],
                    True,
                )
            )
        elif isinstance(c, Euclidean | Sphere) and c.ambient_size in (2, 3):
            labels = ["x", "y", "z"][: c.ambient_size]
            out.append((f"{c.name}: coordinates (data units)", np.asarray(xc), labels, False))
        elif isinstance(c, SPD) and c.n == 2:
            out.append(
                (
                    f"{c.name}: Mandel coordinates",
                    spd_mandel(xc),
                    ["S11", "S22", "sqrt2 S12"],
                    False,
                )
            )
        if len(out) == 2:
            break
    return out


def plot_basin(report: SweepReport, out, *, title: str | None = None):
    """Draw the basin of a `SweepReport` to ``out`` (PNG; `datasets.plot.save_figure`).

    Top row: the starts in the view of each component (S^3: axis-angle ``r``, R^3: positions,
    SPD(2): Mandel coordinates; at most two components), coloured by time to converge;
    not converged: red crosses; on the cut locus: black triangles; ``x_e``: a black star.
    Bottom row: ``V(t)/V_0`` of the traced starts (log scale) against the bound
    ``exp(-alpha t)``, and time to converge against the initial distance. Returns the path."""
    from matplotlib import colormaps
    from matplotlib.colors import ListedColormap, Normalize
    from matplotlib.figure import Figure

    from snmode_drake.datasets.plot import _ball, save_figure
    from snmode_drake.manifolds import get_manifold

    r = report
    m = get_manifold(r.manifold)
    views = _views(m, r.x_e, r.starts)
    goal = _views(m, r.x_e, r.x_e[None])
    off = ~r.on_cut
    conv = r.converged
    bad = off & ~conv
    # not converged, by how they ended: red at the duration (or non-finite), orange out of steps
    groups = [
        (bad & (r.status == "step budget"), "orange", "gave up: step budget"),
        (bad & (r.status != "step budget"), "red", "not converged"),
    ]
    tc = r.time_to_converge
    vmin = float(np.nanmin(tc)) if np.isfinite(tc).any() else 0.0
    vmax = float(np.nanmax(tc)) if np.isfinite(tc).any() else 1.0
    norm = Normalize(vmin, max(vmax, vmin + 1e-12))
    # viridis without its yellow end, which reads as the orange of "step budget"
    cmap = ListedColormap(colormaps["viridis"](np.linspace(0.0, 0.8, 256)))
    ncols = max(len(views), 2)
    fig = Figure(figsize=(6.0 * ncols, 10.4), dpi=100)
    gs = fig.add_gridspec(2, ncols, height_ratios=(1.25, 1.0))
    n = len(r.starts)
    size = 6 if n <= 2000 else 2
    cross, cross_lw = (18, 0.8) if n <= 2000 else (6, 0.5)
    sc = None
    for k, (name, p, labels, is_s3) in enumerate(views):
        three = p.shape[-1] == 3
        ax = fig.add_subplot(gs[0, k], projection="3d" if three else None)
        if three:
            ax.computed_zorder = False  # draw in call order: the converged over the crosses
        if is_s3:
            _ball(ax, math.pi, small=False)
        for sel, color, label in groups:
            if sel.any():
                ax.scatter(*p[sel].T, marker="x", color=color, s=cross, lw=cross_lw, label=label)
        sc = ax.scatter(
            *p[conv].T,
            c=tc[conv],
            cmap=cmap,
            norm=norm,
            s=size,
            alpha=0.8,
            lw=0,
            label="converged",
            **({"depthshade": False} if three else {}),
        )
        if r.on_cut.any():
            ax.scatter(*p[r.on_cut].T, marker="^", color="k", s=18, label="on cut locus")
        g = goal[k][1][0]
        ax.plot(*([v] for v in g), marker="*", color="k", ms=9, ls="none", label="x_e", zorder=10)
        ax.set_xlabel(labels[0])
        ax.set_ylabel(labels[1])
        if three:
            ax.set_zlabel(labels[2])
            ax.set_box_aspect((1, 1, 1))
        else:
            ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(name, fontsize=10)
        leg = ax.legend(fontsize=8, loc="upper left", frameon=False)
        for hnd in leg.legend_handles:
            if hasattr(hnd, "set_sizes"):  # scatter markers at a legible size
                hnd.set_sizes([20])
    if sc is not None:
        from matplotlib.cm import ScalarMappable

        cax = fig.add_axes((0.93, 0.56, 0.012, 0.3))
        cb = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), cax=cax)
        cb.set_label(f"time to converge (d <= {r.settings['tol']:g})")
    # V(t)/V0 against the bound
    # one view: time to converge beside it and V(t) below across; else both below
    if len(views) == 1:
        trace_cell, time_cell = gs[1, :], gs[0, 1]
    elif not views:
        trace_cell, time_cell = gs[:, 0], gs[:, 1]
    else:
        trace_cell, time_cell = gs[1, 0], gs[1, 1]
    ax = fig.add_subplot(trace_cell)
    t_end = 0.0
    for i, t, V in r.traces:
        ok = V > 0
        ax.semilogy(
            t[ok],
            V[ok] / r.V0[i],
            lw=0.8,
            color=cmap(norm(tc[i]))
            if conv[i]
            else ("orange" if r.status[i] == "step budget" else "red"),
        )
        t_end = max(t_end, float(t[-1]) if len(t) else 0.0)
    tt = np.linspace(0.0, max(t_end, 1e-12), 200)
    ax.semilogy(
        tt, np.exp(-r.alpha * tt), "k--", lw=1.5, label=f"bound exp(-alpha t), alpha = {r.alpha:g}"
    )
    ax.axhline(
        r.settings["stop at V <="] / max(float(np.max(r.V0[off], initial=0)), 1e-300),
        color="0.5",
        lw=0.8,
        ls=":",
        label="stop at V = eps tol^2 (for the largest V0)",
    )
    ax.set_xlabel("t")
    ax.set_ylabel("V(x(t)) / V(x(0))")
    ax.set_title(f"V along {len(r.traces)} trajectories", fontsize=10)
    ax.legend(fontsize=8, frameon=False, loc="lower left")
    ax.grid(True, which="major", lw=0.3)
    # time to converge against the initial distance
    ax = fig.add_subplot(time_cell)
    ax.scatter(
        r.initial_distance[conv], tc[conv], c=tc[conv], cmap=cmap, norm=norm, s=size, lw=0, zorder=2
    )
    for sel, color, label in groups:
        if sel.any():
            ax.scatter(
                r.initial_distance[sel],
                r.final_time[sel],
                marker="x",
                color=color,
                s=cross,
                lw=cross_lw,
                label=f"{label} (at its last time)",
                zorder=1,
            )
    if bad.any():
        ax.legend(fontsize=8, frameon=True, framealpha=0.8, loc="best")
    ax.set_xlabel("d(x(0), x_e)")
    ax.set_ylabel("time to converge")
    ax.set_title("time to converge against the initial distance", fontsize=10)
    ax.grid(True, lw=0.3)
    s = r.summary()
    frac = s["convergence fraction"]
    fig.suptitle(
        (title or f"{r.model or 'model'} ({r.manifold}, alpha = {r.alpha:g})")
        + f"\n{s['starts']} starts ({r.settings['region']}): "
        + (f"{100 * frac:.2f}% converged" if frac is not None else "none off the cut locus")
        + f", {s['on cut locus']} on the cut locus; {r.settings['solver']}/{r.settings['method']}",
        fontsize=11,
    )
    fig.subplots_adjust(left=0.06, right=0.9, bottom=0.06, top=0.9, wspace=0.25, hspace=0.25)
    return save_figure(fig, out, dpi=100)


# --- command line -----------------------------------------------------------------------------
def format_report(r: SweepReport) -> str:
    """The human-readable table of `snmode sweep MODEL --level field`."""
    s, st = r.summary(), r.settings

    def g(v, fmt=".4g"):
        return "n/a" if v is None else format(v, fmt)

    tc, rate, ex, inc = s["time to converge"], s["rate"], s["bound excess"], s["V increase"]
    frac = s["convergence fraction"]
    n_off = s["starts"] - s["on cut locus"]
    ctl = st["step control"]
    steps = (
        f"fixed dt = {st['dt']:g}" if ctl is None else f"adaptive steps (h <= {ctl['h_max']:.3g})"
    )
    ended = ", ".join(f"{k} {v}" for k, v in s["ended"].items() if v and k != "cut locus")
    rows = [
        (
            "converged",
            f"{s['converged']} / {n_off}" + (f" ({100 * frac:.2f}%)" if frac is not None else ""),
        ),
        (
            "time to converge  median / p95 / max",
            f"{g(tc['median'])} / {g(tc['p95'])} / {g(tc['max'])}",
        ),
        ("empirical rate  median / min", f"{g(rate['median'])} / {g(rate['min'])}"),
        ("  min rate / alpha", g(rate["min / alpha"])),
        ("bound  max ln(V e^(alpha t) / V0)", g(ex["max"], ".3g")),
        (
            f"  starts above {BOUND_TOL:g}",
            g(None if ex["fraction above tol"] is None else 100 * ex["fraction above tol"], ".2f")
            + "%",
        ),
        (
            "V increase per step  max abs / rel",
            f"{g(inc['max'], '.3g')} / {g(inc['max relative'], '.3g')}",
        ),
        (
            "  starts with an increase",
            g(None if inc["fraction of starts"] is None else 100 * inc["fraction of starts"], ".2f")
            + "%",
        ),
        (
            "steps  max / total (rejected; V rose)",
            f"{s['steps']['max']} / {s['steps']['total']} ({s['steps']['rejected']}; "
            f"{s['steps']['rejected for a rise of V']})",
        ),
        ("final distance  max", g(s["final distance max"], ".3g")),
        (
            "final time  min / median / max",
            " / ".join(g(s["final time"][k], ".4g") for k in ("min", "median", "max")),
        ),
    ]
    lines = [
        f"model {r.model}: {r.manifold}, variant {r.variant}, alpha = {r.alpha:g}, eps = {r.eps:g}",
        f"{s['starts']} starts ({st['region']}; seed {st['seed']}); "
        f"{s['on cut locus']} on the cut locus (f = 0 there; excluded)",
        f"{st['solver']}/{st['method']}, duration {st['duration']:.4g} ({st['duration rule']}), "
        f"{steps}; converged: d(x(T), x_e) <= {st['tol']:g}; stop at V <= {st['stop at V <=']:.3g}",
        f"ended: {ended}" if ended else "",
        "",
        f"  {'quantity':<40}value",
    ]
    lines += [f"  {k:<40}{v}" for k, v in rows]
    lines.append(f"  {'elapsed':<40}{r.elapsed_s:.1f} s")
    bad = r.worst()["not converged"]
    if bad:
        w = bad[0]
        lines += [
            "",
            f"farthest not converged (start {w['index']}): "
            f"{np.array2string(np.asarray(w['x0']), precision=4, max_line_width=200)}, "
            f"ended: {w['ended']}, final distance {g(w['final distance'], '.3g')}, "
            f"V {g(w['V0'], '.3g')} -> {g(w['V final'], '.3g')}",
        ]
    lines += [
        "",
        "sweep: "
        + (
            "PASS (every start off the cut locus converged)"
            if r.passed
            else "FAIL (not every start off the cut locus converged)"
        ),
    ]
    if r.variant == "manek_kolter":
        lines.append("(a Manek-Kolter model: its base field is not pinned at x_e)")
    return "\n".join(line for i, line in enumerate(lines) if line or i > 3)


def run_sweep_field(args) -> int:
    """``snmode sweep MODEL --level field``: exit status 0 when every start off the cut locus
    converged, 1 otherwise, 2 on bad input (unreadable model file, bad numbers, a --plot
    folder that does not exist). Options absent from ``args`` or None take the defaults of
    `field_sweep` (``--starts`` 10,000, ``--seed`` 0), so one parser can serve every level."""
    from snmode_drake.modelfile import ModelFileError
    from snmode_drake.runtime import load_model

    def fail(msg: str) -> int:
        print(f"snmode sweep: {msg}", file=sys.stderr)
        return 2

    starts = getattr(args, "starts", None)
    starts = 10_000 if starts is None else starts
    seed = getattr(args, "seed", None)
    seed = 0 if seed is None else seed
    for name, v in (("starts", starts), ("max_steps", getattr(args, "max_steps", None))):
        if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 1):
            return fail(f"--{name.replace('_', '-')} must be an integer >= 1, got {v!r}")
    if starts > MAX_STARTS:
        return fail(
            f"--starts must be at most {MAX_STARTS:,} (each start's solution is held), got {starts}"
        )
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        return fail(f"--seed must be an integer >= 0, got {seed!r}")
    for name in ("duration", "dt", "tol", "box", "spd_radius"):
        v = getattr(args, name, None)
        if v is not None and not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            return fail(f"--{name.replace('_', '-')} must be a finite number > 0, got {v!r}")
    plot = getattr(args, "plot", None)
    if plot:
        from snmode_drake.fileio import check_output

        try:
            check_output(plot, "--plot", force=bool(getattr(args, "force", False)))
        except ValueError as e:
            return fail(str(e))
    try:
        model = load_model(args.model, allow_unstable=True)
    except (FileNotFoundError, IsADirectoryError, ModelFileError) as e:
        return fail(str(e))
    options = {
        k: getattr(args, k)
        for k in ("duration", "dt", "tol", "box", "spd_radius", "solver", "method", "max_steps")
        if getattr(args, k, None) is not None
    }
    try:
        report = field_sweep(
            model,
            starts=starts,
            seed=seed,
            # the bar is on stderr: with --json (stdout) it shows where a person watches
            progress=not getattr(args, "json", False) or sys.stderr.isatty(),
            **options,
        )
    except ValueError as e:
        return fail(str(e))
    if plot:
        try:
            plot_basin(report, plot)
        except (ValueError, OSError) as e:
            return fail(f"--plot: {e}")
    if getattr(args, "json", False):
        d = report.to_dict()
        if plot:
            d["plot"] = str(plot)
        print(json.dumps(d, indent=1, allow_nan=False))
    else:
        print(format_report(report))
        if plot:
            print(f"wrote {plot}")
    return 0 if report.passed else 1
