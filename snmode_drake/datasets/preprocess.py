"""Preprocessing of demonstrations that an autonomous first-order field cannot follow in time.

A field ``x' = f(x)`` moves at once from any point but the goal, so a demonstration that waits
at its start (a person's reaction time, a recording started early) cannot be reproduced in
time: the solution is seconds ahead of the demo for the rest of the motion. `trim_rest` takes
that wait away, with the slow creep that ends it: each demo starts at the last sample before
it leaves its first point and is held at its last point (the goal) for the samples it lost,
so the dataset keeps its time grid and shape. The paths themselves are unchanged; the
time-free comparison of paths is
`snmode_drake.analysis.metrics.path_distance`.

By name: ``<dataset>+trimmed`` (``shelving+trimmed``, ``demos.npz+trimmed``) is the dataset
trimmed with the default threshold (`snmode_drake.datasets.load_dataset`), so a model file
that records it reloads the same demos.
"""

from __future__ import annotations

import numpy as np

from snmode_drake.datasets.base import Dataset

#: the name suffix that selects `trim_rest` with its default threshold
TRIMMED_SUFFIX = "+trimmed"
#: a demo leaves its start at its first sample farther than this share of its largest distance
#: from its first point: beyond the noise of a resting hand, and past the slow first creep of
#: a bell-shaped speed profile, which a first-order field cannot follow either
REST_FRACTION = 0.03


def rest_samples(ds: Dataset, fraction: float = REST_FRACTION) -> np.ndarray:
    """Per demo, the number of leading samples at rest (shape ``(n_demos,)``, ints): the
    samples before the last one within ``fraction`` of the demo's largest distance from its
    first point, ahead of the first sample beyond it. ValueError unless ``0 < fraction < 1``."""
    if isinstance(fraction, bool) or not (0.0 < float(fraction) < 1.0):
        raise ValueError(f"trim_rest: fraction must be in (0, 1), got {fraction!r}")
    first = np.broadcast_to(ds.demos[:, :1], ds.demos.shape)
    d = np.asarray(ds.manifold.dist(first, ds.demos), dtype=np.float64)
    tol = float(fraction) * d.max(axis=1, keepdims=True)
    moved = d > tol
    # a demo that never moves (largest distance 0) has no rest to take away
    leave = np.where(moved.any(axis=1), np.argmax(moved, axis=1), 1)
    return np.maximum(leave - 1, 0)


def trim_rest(ds: Dataset, fraction: float = REST_FRACTION) -> Dataset:
    """``ds`` with each demo's leading rest (`rest_samples`) taken away: the demo moved earlier
    by that many samples and padded at its end with its last point, on the same time grid
    (times unchanged, same shape). Named ``<name>+trimmed`` (with a non-default ``fraction``:
    ``<name>+trimmed(<fraction>)``); ``meta["preprocessing"]`` records the samples and
    seconds taken from each demo. ValueError unless ``0 < fraction < 1``."""
    k = rest_samples(ds, fraction)
    demos = np.array(ds.demos)
    n = ds.n_samples
    for i, ki in enumerate(k):
        if ki:
            demos[i, : n - ki] = ds.demos[i, ki:]
            demos[i, n - ki :] = ds.demos[i, -1]
    seconds = [float(ds.times[ki] - ds.times[0]) for ki in k]
    meta = dict(ds.meta)
    meta["preprocessing"] = list(meta.get("preprocessing", [])) + [
        {
            "step": "trim_rest",
            "fraction": float(fraction),
            "rule": "each demo starts at the last sample within `fraction` of its largest "
            "distance from its first point; held at its last point for the samples taken away",
            "samples_removed": [int(v) for v in k],
            "seconds_removed": seconds,
        }
    ]
    suffix = TRIMMED_SUFFIX if fraction == REST_FRACTION else f"{TRIMMED_SUFFIX}({fraction!r})"
    return ds.replace(name=ds.name + suffix, demos=demos, meta=meta)
