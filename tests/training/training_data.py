"""Small datasets and configs for the training tests: seconds per stage, not minutes."""

import numpy as np
import pytest

from snmode_drake.datasets import Dataset
from snmode_drake.manifolds import get_manifold
from snmode_drake.synthetic_demo import synthetic_demos
from training.config import StageConfig, default_config

pytest.importorskip("torch")
pytest.importorskip("yaml")


def small_dataset(spec: str = "S3", n_samples: int = 41) -> Dataset:
    m = get_manifold(spec)
    x_e = m.projx(np.asarray(m.random_point(rng=np.random.default_rng(3), scale=0.3)))
    demos, t = synthetic_demos(m, x_e, n_demos=3, n_samples=n_samples, duration=2.0, seed=1)
    # The spirals end near x_e; finish each demo exactly at the goal.
    demos = np.concatenate([demos, np.broadcast_to(x_e, (3, 1, *m.point_shape))], axis=1)
    t = np.append(t, t[-1] + (t[1] - t[0]))
    return Dataset(f"small-{spec}", m, demos, t, x_e, meta={"units": "test"})


def tiny_config(spec: str = "S3", steps: int = 30):
    stage = StageConfig(steps=steps, lr=3e-3, shot_min=2, shot_max=6, eval_every=10)
    cfg = default_config(spec)
    # SPD: the tiny model's base field is the ambient one, integrated by TS as before
    solver = "ts" if cfg.model.body_frame else cfg.solver
    return cfg.replace(
        solver=solver,
        model=cfg.model.__class__(hidden=16, features=4, feature_hidden=16, icnn_hidden=16),
        stride=1,
        tangent=stage.__class__(**{**stage.__dict__, "lr": 1e-2}),
        shoot_g=stage,
        lyapunov=stage,
        shoot_f=stage,
        reproduce=stage,
        direct_steps=steps,
    )


def rising_dataset() -> Dataset:
    """Three demos on S^3 whose distance to the goal first rises (0.5 -> 0.8 rad), then falls:
    ``eps d^2`` alone does not decrease along them."""
    m = get_manifold("S3")
    e = np.array([1.0, 0.0, 0.0, 0.0])
    t = np.linspace(0.0, 2.0, 61)
    s = t / 2
    demos = []
    for phi in (0.0, 0.4, 0.8):
        r = (0.5 + 0.6 * np.sin(np.pi * s)) * (1 - s) ** 0.7
        th = phi + 2.5 * s
        v = np.stack([np.zeros_like(r), r * np.cos(th), r * np.sin(th), 0.2 * r], -1)
        demos.append(m.exp(np.broadcast_to(e, v.shape), v))
    demos = np.array(demos)
    demos[:, -1] = e
    return Dataset("rising-S3", m, demos, t, e)
