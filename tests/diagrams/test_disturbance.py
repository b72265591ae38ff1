"""A disturbance (diagrams/builder.py WrenchPulse through the plant's applied-spatial-force
port): the arm, pushed off its path mid-motion, recovers and converges."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pydrake")
pytest.importorskip("torch")

from loop_models import Q_GOAL, make_models  # noqa: E402

from diagrams.builder import WrenchPulse  # noqa: E402
from diagrams.rollout import RolloutRunner  # noqa: E402


@pytest.fixture(scope="module")
def models(tmp_path_factory, panda_cache_root):
    return make_models(tmp_path_factory.mktemp("loop-models"), panda_cache_root)


# --- a disturbance ----------------------------------------------------------------------------
def test_the_arm_recovers_from_a_wrench_pulse_on_the_hand(models, panda_cache_root):
    """30 N sideways and 3 N m for 0.1 s on the hand at 0.4 s, while the TCP is moving: the arm is
    pushed off the undisturbed path (measured: 12 cm and 39 deg at 0.6 s; V rises, the only rise
    of the run), then converges to the goal all the same (measured: at 2.3 s, 0.94 s without the
    push)."""
    start = {"q0": Q_GOAL, "perturb_pose": (0.03, 8.0), "seed": 5}
    pulse = WrenchPulse(force_W=(0.0, 30.0, 0.0), torque_W=(3.0, 0.0, 0.0), start=0.4, duration=0.1)
    calm = RolloutRunner(models["R3xS3"], cache=panda_cache_root).run(duration=3.0, **start)
    pushed = RolloutRunner(models["R3xS3"], disturbance=pulse, cache=panda_cache_root).run(
        duration=3.0, **start
    )
    before = calm.times < 0.4
    np.testing.assert_allclose(pushed.poses[before], calm.poses[before], atol=1e-12)
    assert np.linalg.norm(calm.poses[40, :3] - calm.poses[0, :3]) > 5e-3  # moving at 0.4 s
    off = np.max(np.linalg.norm(pushed.poses[:, :3] - calm.poses[:, :3], axis=1))
    assert off > 0.01, off
    assert pushed.max_V_increase > 0 and calm.max_V_increase_relative < 1e-3
    assert pushed.converged and pushed.status == "converged", pushed.summary()
    assert pushed.final_position_error < 1e-3 and pushed.convergence_time < 2.8
