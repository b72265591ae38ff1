"""Where a training step's time goes: the profiler of ``experiments/manytasks.py profile``.

`profile_stage` runs a few optimiser steps of one training stage (a dataset and a `TrainConfig`
in, through `Trainer.run`) three times: unprofiled, under cProfile and under `StackSampler`, and
returns a JSON-ready dict of the wall times and of the seconds and shares per bucket of
`BUCKETS`; `print_profile` prints a stored entry of such stages. `classify` maps a function (its
file and name) to a bucket, `allocate_cprofile` hands cProfile's self time of functions with no
bucket to their callers, and `field_sections` splits the fused field's two functions by their
source lines. The buckets and the splitting rules are described in the docstring of
``experiments/manytasks.py``. Bad arguments raise ValueError.
"""

from __future__ import annotations

import re
import sys
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

BUCKETS = ("networks", "lyapunov", "manifold", "solver", "other")
#: what each bucket holds, stored beside the profiles
BUCKET_DESCRIPTIONS = {
    "networks": "the MLPs h, H and the ICNN C (forward and backward) and their weights",
    "lyapunov": "V, grad V and the stability projection (forward and backward)",
    "manifold": "snmode_drake/manifolds and the fused field's per-component maps",
    "solver": "snmode_drake/solvers",
    "other": "losses, optimiser, gradient clipping, autograd engine, training loop",
}


_FIELD_MANIFOLD = {
    "_proj",
    "_proj_vjp",
    "_log_sqdist",
    "_log_sqdist_vjp",
    "_off_cut_locus",
    # _Generic's methods (manifolds without a fast path)
    "proj",
    "rgrad",
    "log_sqdist",
    "inner",
    "__init__",
}
_NMODE_LYAPUNOV = {"lyapunov", "vjp", "rehu", "f", "f_reference", "V", "grad_V", "lie_derivative"}
_NMODE_NETWORKS = {"forward", "positive_weights", "constants", "g", "convex_gap", "_softplus"}
FUSED = {"stable_field_forward": "fused:forward", "stable_field_backward": "fused:backward"}


def classify(filename: str, name: str) -> str | None:
    """The bucket of a function (`BUCKETS`; see the docstring of ``experiments/manytasks.py``),
    ``fused:forward`` / ``fused:backward`` for the fused field's two functions, or None for a
    function whose time belongs to its caller (numpy, torch operators, builtins,
    `snmode_drake.backend`)."""
    p = filename.replace("\\", "/")
    if p.startswith(("~", "<")):
        return None
    rel = None
    if "/site-packages/" not in p and "/dist-packages/" not in p:
        try:
            rel = Path(p).resolve().relative_to(ROOT).as_posix()
        except (ValueError, OSError):
            rel = None
    if rel is not None:
        if rel.startswith("snmode_drake/manifolds/"):
            return "manifold"
        if rel == "snmode_drake/solvers.py":
            return "solver"
        if rel in ("snmode_drake/backend.py", "snmode_drake/elementwise.py"):
            return None  # array operations: their caller's time
        if rel == "snmode_drake/runtime/field.py":
            if name in FUSED:
                return FUSED[name]
            if name in _FIELD_MANIFOLD:
                return "manifold"
            return "networks" if name == "unpack" else None
        if rel == "snmode_drake/model/fused.py":
            return "networks"  # packing and unpacking the networks' weights around the field
        if rel == "snmode_drake/model/snmode.py":
            if name in _NMODE_LYAPUNOV:
                return "lyapunov"
            if name in _NMODE_NETWORKS:
                return "networks"
            return None
        return "other"
    if "/torch/" in p:
        if "/torch/nn/modules/" in p:
            return "networks"
        if any(s in p for s in ("/torch/optim/", "/torch/nn/utils/", "/torch/autograd/__init__")):
            return "other"
        if "/torch/autograd/graph.py" in p:
            return "other"
        if p.endswith("/torch/_tensor.py") and name == "backward":
            return "other"
        return None
    if "/numpy/" in p:
        return None
    return "other"


# Source sections of the fused field's functions: (regex of the line that starts a section,
# the section's bucket), in order; lines before the first marker are "other" (unpacking).
SECTION_MARKERS = {
    "stable_field_forward": [
        (r"^\s*X = xp\.concat\(\[x, x_e", "networks"),  # first layers of h and H, h, C(F(x))
        (r"^\s*L = len\(Us\) \+ 1", "lyapunov"),  # grad C, ReHU, V, grad V, the projection
        (r"^\s*cache = dict\(", "other"),
    ],
    "stable_field_backward": [
        (r"^\s*# projection", "lyapunov"),  # back through f = g - k G, grad V and grad C
        (r"^\s*# forward ICNN chain", "networks"),  # back through C(F(x)), H, h
    ],
}


def field_sections() -> dict[str, dict[int, str]] | None:
    """``{function: {line number: bucket}}`` for the fused field's two functions, from
    `SECTION_MARKERS`; None if a marker is not found exactly once (field.py changed)."""
    import inspect

    from snmode_drake.runtime import field

    out = {}
    for name, markers in SECTION_MARKERS.items():
        lines, start = inspect.getsourcelines(getattr(field, name))
        found = [[i for i, ln in enumerate(lines) if re.match(rx, ln)] for rx, _ in markers]
        if any(len(f) != 1 for f in found) or [f[0] for f in found] != sorted(f[0] for f in found):
            return None
        table, bucket, nxt = {}, "other", 0
        for i in range(len(lines)):
            if nxt < len(markers) and i == found[nxt][0]:
                bucket = markers[nxt][1]
                nxt += 1
            table[start + i] = bucket
        out[name] = table
    return out


class StackSampler:
    """Samples the calling thread's stack from a second thread every ``interval`` seconds and
    counts ``(bucket, where)`` of the innermost frame with a bucket (`classify`); frames of the
    fused field's functions count by their source section (`field_sections`)."""

    def __init__(self, interval: float = 1e-3):
        import threading

        self.interval = interval
        self.counts: dict[tuple[str, str], int] = defaultdict(int)
        self._sections = field_sections()
        self._cache: dict = {}
        self._threading = threading
        self._thread = None

    def label(self, frame) -> tuple[str, str]:
        f = frame
        while f is not None:
            code = f.f_code
            b = self._cache.get(code, "?")
            if b == "?":
                b = self._cache[code] = classify(code.co_filename, code.co_name)
            if b is not None:
                if b.startswith("fused:"):
                    sec = (self._sections or {}).get(code.co_name, {}).get(f.f_lineno)
                    return (sec or b, f"field.{code.co_name}")
                return (b, f"{Path(code.co_filename).name}:{code.co_qualname}")
            f = f.f_back
        return ("other", "unclassified")

    def start(self) -> None:
        self._tid = self._threading.get_ident()
        self._stop = self._threading.Event()
        self._switch = sys.getswitchinterval()
        sys.setswitchinterval(min(self._switch, self.interval / 5))
        self._thread = self._threading.Thread(target=self._loop, daemon=True)
        self._thread.start()

    def _loop(self) -> None:
        while not self._stop.wait(self.interval):
            frame = sys._current_frames().get(self._tid)
            if frame is not None:
                self.counts[self.label(frame)] += 1
            del frame

    def stop(self) -> None:
        if self._thread is not None:
            self._stop.set()
            self._thread.join()
            self._thread = None
            sys.setswitchinterval(self._switch)


def allocate_cprofile(stats: dict) -> tuple[dict[str, float], list[dict]]:
    """Seconds per bucket (and the ``fused:*`` placeholders) from `pstats.Stats.stats`: a
    function with a bucket keeps its self time; the self time of one without goes to its callers
    in proportion to its time under each (self time for the first step, inclusive time above),
    recursively; a caller-less or cyclic remainder is ``other``. Also the top functions."""
    memo: dict = {}

    def dist(func, w: int, seen: frozenset) -> dict[str, float]:
        if (func, w) in memo:
            return memo[(func, w)]
        b = classify(func[0], func[2])
        if b is not None:
            return {b: 1.0}
        callers = stats.get(func, (0, 0, 0, 0, {}))[4]
        total = sum(c[w] for c in callers.values())
        if not callers or total <= 0 or func in seen:
            return {"other": 1.0}
        out: dict[str, float] = defaultdict(float)
        for caller, c in callers.items():
            for k, v in dist(caller, 3, seen | {func}).items():
                out[k] += v * c[w] / total
        memo[(func, w)] = dict(out)
        return memo[(func, w)]

    alloc: dict[str, float] = defaultdict(float)
    top = []
    for func, (_cc, nc, tt, ct, _callers) in stats.items():
        if tt <= 0:
            continue
        d = dist(func, 2, frozenset())
        for k, v in d.items():
            alloc[k] += tt * v
        top.append(
            {
                "function": f"{_short(func[0])}:{func[1]}({func[2]})",
                "bucket": max(d, key=d.get),
                "calls": nc,
                "self_s": round(tt, 4),
                "cumulative_s": round(ct, 4),
            }
        )
    top.sort(key=lambda r: -r["self_s"])
    return dict(alloc), top[:20]


def _short(filename: str) -> str:
    p = filename.replace("\\", "/")
    for marker in ("/site-packages/", str(ROOT).replace("\\", "/") + "/"):
        if marker in p:
            return p.split(marker, 1)[1]
    return p


def _stage_config(cfg, stage: str, steps: int):
    """``cfg`` with only ``stage``: ``steps`` steps, no intermediate evaluation, and for a
    shooting stage a fixed shot length (the middle of its range)."""
    import dataclasses

    from training.config import STAGES

    changes = {n: dataclasses.replace(cfg.stage(n), steps=0) for n in STAGES}
    st = cfg.stage(stage)
    shot = None
    kw = {"steps": steps, "eval_every": 10**9}
    if stage in ("shoot_g", "shoot_f"):
        shot = int(round((st.shot_min + st.shot_max) / 2))
        kw.update(shot_min=shot, shot_max=shot)
    changes[stage] = dataclasses.replace(st, **kw)
    return cfg.replace(direct=False, **changes), shot


def profile_stage(ds, cfg, stage: str, *, steps: int, warmup: int, seed: int, interval: float):
    """Profile ``steps`` steps of ``stage`` after ``warmup`` steps: wall time unprofiled, buckets
    by cProfile and by sampling (see the docstring of ``experiments/manytasks.py``)."""
    import cProfile
    import pstats

    from training.trainer import Trainer

    if warmup < 1 or steps < 1:
        raise ValueError("profile: --warmup and --steps must be >= 1")
    scfg, shot = _stage_config(cfg, stage, warmup + steps + 1)

    def run(start, stop) -> float:
        marks = {}

        def on_step(row):
            if row["step"] == warmup - 1:
                marks["t0"] = time.perf_counter()
                start()
            elif row["step"] == warmup + steps - 1:
                stop()
                marks["t1"] = time.perf_counter()

        try:
            result = Trainer(ds, scfg, seed=seed, progress=False, on_step=on_step).run()
        finally:
            if "t0" in marks and "t1" not in marks:
                stop()
        if result.interrupted:
            raise KeyboardInterrupt
        if "t1" not in marks:
            raise RuntimeError(f"profile: stage {stage} stopped early ({result.diverged})")
        return marks["t1"] - marks["t0"]

    def nothing():
        return None

    wall = run(nothing, nothing)
    prof = cProfile.Profile()
    wall_cp = run(prof.enable, prof.disable)
    stats = pstats.Stats(prof).stats
    sampler = StackSampler(interval)
    wall_sm = run(sampler.start, sampler.stop)

    n = sum(sampler.counts.values())
    sampled: dict[str, float] = defaultdict(float)
    where: dict[str, dict[str, float]] = defaultdict(lambda: defaultdict(float))
    fused_split: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    for (b, w), c in sampler.counts.items():
        sampled[b] += c / max(n, 1)
        where[b][w] += c / max(n, 1)
        if w.startswith("field.stable_field_"):
            fused_split[FUSED[w.removeprefix("field.")]][b] += c
    alloc, top = allocate_cprofile(stats)
    buckets: dict[str, float] = defaultdict(float)
    unsplit = {}
    for b, sec in alloc.items():
        if b.startswith("fused:"):
            parts = fused_split.get(b)
            total = sum(parts.values()) if parts else 0
            if total:
                for pb, c in parts.items():
                    buckets[pb if pb in BUCKETS else "other"] += sec * c / total
            else:
                unsplit[b] = sec
                buckets["networks+lyapunov (fused, unsplit)"] += sec
        else:
            buckets[b] += sec
    for b in list(sampled):
        if b.startswith("fused:"):  # lines outside the known sections (field.py changed)
            sampled["networks+lyapunov (fused, unsplit)"] += sampled.pop(b)
    total_cp = sum(buckets.values())
    # the autograd engine's own work (backward of plain torch operations), counted in "other"
    engine_cp = sum(v[2] for f, v in stats.items() if "run_backward" in f[2])
    names = list(BUCKETS) + sorted(set(buckets) - set(BUCKETS))
    return {
        "stage": stage,
        "steps": steps,
        "warmup": warmup,
        "shot": shot,
        "wall_s": wall,
        "wall_s_per_step": wall / steps,
        "wall_s_cprofile": wall_cp,
        "wall_s_sampling": wall_sm,
        "cprofile_total_s": total_cp,
        "samples": n,
        "sample_interval_s": interval,
        "buckets": {
            b: {
                "cprofile_s": buckets.get(b, 0.0),
                "cprofile_share": buckets.get(b, 0.0) / total_cp if total_cp else 0.0,
                "sampled_share": sampled.get(b, 0.0),
                "sampled_s_unprofiled": wall * sampled.get(b, 0.0),
            }
            for b in names
        },
        "autograd_engine": {
            "cprofile_s": engine_cp,
            "cprofile_share": engine_cp / total_cp if total_cp else 0.0,
            "sampled_share": where["other"].get("graph.py:_engine_run_backward", 0.0),
        },
        "fused_field_sections_sampled": {
            k: {b: c / sum(v.values()) for b, c in v.items()} for k, v in fused_split.items()
        },
        "fused_unsplit_s": unsplit,
        "sampled_top": {
            b: dict(sorted(((w, round(s, 4)) for w, s in ws.items()), key=lambda x: -x[1])[:6])
            for b, ws in where.items()
        },
        "cprofile_top_self": top,
    }


def print_profile(entry: dict) -> None:
    print(f"{entry['dataset']} ({entry['manifold']}, dimension {entry['dimension']})")
    for stage, r in entry["stages"].items():
        shot = f", shot {r['shot']}" if r["shot"] else ""
        print(
            f"\nstage {stage}: {r['steps']} steps after {r['warmup']}{shot}: "
            f"{r['wall_s_per_step']:.4g} s/step unprofiled, {r['wall_s_cprofile'] / r['steps']:.4g}"
            f" under cProfile, {r['wall_s_sampling'] / r['steps']:.4g} sampled "
            f"({r['samples']} samples)"
        )
        print(
            f"  {'bucket':<26} {'cProfile s':>10} {'share':>7} {'sampled':>8} "
            f"{'x unprofiled s':>14}"
        )
        rows = list(r["buckets"].items()) + [("  of which autograd engine", r["autograd_engine"])]
        for b, v in rows:
            s = v.get("sampled_s_unprofiled")
            print(
                f"  {b:<26} {v['cprofile_s']:>10.3f} {100 * v['cprofile_share']:>6.1f}% "
                f"{100 * v['sampled_share']:>7.1f}% {'' if s is None else f'{s:.3f}':>14}"
            )
