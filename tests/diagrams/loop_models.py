"""Model files for the closed-loop tests: untrained sNMODEs (stable by construction, converging to
their x_e), made with torch in the tests only."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from diagrams.panda import Q_READY

#: the goal's joint positions: the ready pose moved a little (a reachable, comfortable TCP pose)
Q_GOAL = Q_READY + np.array([0.1, 0.1, 0.0, 0.15, 0.0, -0.1, 0.0])
#: alpha large and eps not tiny: from 2 cm / 5 deg away an untrained model converges in ~1.5 s
ALPHA, EPS = 5.0, 0.1


def tcp_pose(q, cache) -> np.ndarray:
    """``[p, q wxyz]`` of the TCP at joint positions ``q`` (forward kinematics)."""
    from pydrake.multibody.plant import MultibodyPlant

    from diagrams.panda import add_panda

    plant = MultibodyPlant(0.0)
    panda = add_panda(plant, collision="primitive", cache=cache)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, np.asarray(q, dtype=np.float64))
    X = panda.ee_frame.CalcPoseInWorld(context)
    return np.concatenate([X.translation(), X.rotation().ToQuaternion().wxyz()])


def save_model(path: Path, spec: str, x_e, *, alpha=ALPHA, eps=EPS, seed=0, demos=None) -> Path:
    """An untrained sNMODE on ``spec`` with equilibrium ``x_e``, written to ``path``."""
    import torch  # noqa: F401  (tests only: the model file is written with the torch model)

    from snmode_drake.model.snmode import SNMODE, SNMODEConfig

    config = SNMODEConfig(
        hidden=16, features=4, feature_hidden=16, icnn_hidden=16, alpha=alpha, eps=eps
    )
    model = SNMODE(spec, np.asarray(x_e, dtype=np.float64), config, seed=seed)
    times = None if demos is None else np.arange(demos.shape[1]) * 0.01
    return Path(model.save(path, demos=demos, demo_times=times))


def make_models(folder: Path, cache) -> dict:
    """The tests' model files in ``folder``: ``R3xS3`` (goal at the TCP pose of `Q_GOAL`),
    ``S3`` (its orientation), ``R3`` (its position: a manifold the arm cannot follow) and
    ``far`` (an R3xS3 goal 1.6 m out: unreachable); ``x_e`` is the goal pose."""
    x_e = tcp_pose(Q_GOAL, cache)
    far = np.concatenate([[1.6, 0.0, 0.5], x_e[3:]])
    return {
        "R3xS3": save_model(folder / "pose.npz", "R3xS3", x_e),
        "S3": save_model(folder / "s3.npz", "S3", x_e[3:]),
        "R3": save_model(folder / "r3.npz", "R3", x_e[:3]),
        "far": save_model(folder / "far.npz", "R3xS3", far),
        "x_e": x_e,
    }
