"""The shelving task's check (`diagrams.task`): a demonstration placed by IK succeeds (touching
the table and the board is contact, not penetration); pressing the book into the table, into
the shelf, ending tilted or outside the compartment each fail and are named."""

import math

import numpy as np
import pytest

pytest.importorskip("pydrake")

from pydrake.common.eigen_geometry import AngleAxis, Quaternion  # noqa: E402
from pydrake.math import RigidTransform, RotationMatrix  # noqa: E402

from diagrams.ik import solve_pose_ik  # noqa: E402
from diagrams.panda import Q_READY  # noqa: E402
from diagrams.task import (  # noqa: E402
    BOARD_TOLERANCE,
    PENETRATION_TOLERANCE,
    UPRIGHT_TOLERANCE_DEG,
    ShelvingCheck,
)
from snmode_drake.datasets import load  # noqa: E402
from snmode_drake.datasets.shelving import SCENE  # noqa: E402


@pytest.fixture(scope="module")
def check(panda_cache_root):
    return ShelvingCheck(cache=panda_cache_root)


def _ik(check, x, seed=Q_READY):
    X = RigidTransform(Quaternion(x[3:] / np.linalg.norm(x[3:])), x[:3])
    plant = check._plant
    return solve_pose_ik(plant, plant.CreateDefaultContext(), check._ee, X, np.asarray(seed))


@pytest.fixture(scope="module")
def demo_q(check):
    """The first demonstration, every 30th sample and the last, by IK (rad)."""
    demo = load("shelving").demos[0]
    idx = list(range(0, len(demo), 30)) + [len(demo) - 1]
    out, seed = [], Q_READY
    for k in idx:
        seed = _ik(check, demo[k], seed)
        out.append(seed)
    return np.array(out)


def test_a_demonstration_succeeds_touching_is_not_penetration(check, demo_q):
    t = check.check(demo_q)
    assert t.success, t.reason
    assert t.start_clear and t.inside
    # the book lies on the table at the start and stands on the board at the end: contact
    assert t.max_penetration <= PENETRATION_TOLERANCE
    assert t.upright_deg < 0.5
    assert abs(t.board_gap) < 1e-3
    d0 = check.distances(demo_q[0])
    robot, scene = check.pairs()
    assert abs(d0[robot.index("book"), scene.index("table")]) < 1e-3


def test_the_book_pressed_into_the_table_fails_and_is_named(check, demo_q):
    x = load("shelving").demos[0][0].copy()
    x[2] -= 0.02  # 2 cm into the table
    q = np.vstack([_ik(check, x, demo_q[0]), demo_q[1:]])
    t = check.check(q, times=0.1 * np.arange(len(q)))
    assert not t.success and not t.start_clear
    assert t.start_penetration == pytest.approx(0.02, abs=2e-3)
    assert t.penetration_pair.endswith("/table") and t.penetration_time == 0.0
    assert "penetrated by" in t.reason and t.short().startswith("start in scene")


def test_a_path_through_the_shelf_board_fails(check, demo_q):
    goal = SCENE.goal()
    below = goal.copy()
    below[1] -= 0.05  # 5 cm in front of the goal, 3 cm lower: the book's foot in the board
    below[2] -= 0.03
    q = np.vstack([demo_q[:-1], _ik(check, below, demo_q[-1]), demo_q[-1:]])
    t = check.check(q)
    assert not t.success and t.start_clear
    assert t.max_penetration > 0.02
    assert "shelf_base" in t.penetration_pair


def test_a_tilted_or_misplaced_end_fails(check, demo_q):
    goal = SCENE.goal()
    R = RotationMatrix(Quaternion(goal[3:]))
    turn = RotationMatrix(AngleAxis(math.radians(2 * UPRIGHT_TOLERANCE_DEG), [0.0, 1.0, 0.0]))
    tilted = np.concatenate([goal[:3] + [0, 0, 0.01], turn.multiply(R).ToQuaternion().wxyz()])
    t = check.check(np.vstack([demo_q[:-1], _ik(check, tilted, demo_q[-1])]))
    assert not t.success
    assert t.upright_deg == pytest.approx(2 * UPRIGHT_TOLERANCE_DEG, abs=0.5)
    assert "from upright" in t.reason

    lifted = goal.copy()
    lifted[2] += 3 * BOARD_TOLERANCE
    t = check.check(np.vstack([demo_q[:-1], _ik(check, lifted, demo_q[-1])]))
    assert not t.success and "from the board" in t.reason
    assert t.board_gap == pytest.approx(3 * BOARD_TOLERANCE, abs=1e-3)


def test_bad_input_is_refused(check):
    with pytest.raises(ValueError, match=r"\(N, 7\)"):
        check.check(np.zeros((3, 6)))
    t = check.check(np.full((2, 7), np.nan))
    assert not t.success and "no finite" in t.reason


def test_a_shelving_start_inside_the_table_is_lifted_clear(panda_cache_root):
    from diagrams.rollout import RolloutRunner
    from diagrams.task import PENETRATION_TOLERANCE as TOL

    runner = RolloutRunner(
        "snmode_drake/models/shelving.npz", scene="shelving", cache=panda_cache_root
    )
    q0 = runner.default_start()
    check = runner.task_check()
    assert check.penetration(q0)[0] <= TOL  # the demonstration's start touches the table
    # seed 1's joint perturbation puts the book 48 mm into the table; the start comes out
    # lifted straight up until clear, its orientation kept
    drawn = q0 + np.random.default_rng(1).uniform(-0.3, 0.3, size=7)
    assert check.penetration(drawn)[0] > 0.04
    q = runner.start(q0=q0, seed=1, perturb_joints=0.3)
    assert check.penetration(q)[0] <= TOL
    X, Xd = runner.fk(q), runner.fk(drawn)
    assert X.translation()[2] > Xd.translation()[2] + 0.04
    assert np.allclose(X.translation()[:2], Xd.translation()[:2], atol=1e-3)
    assert np.allclose(X.rotation().matrix(), Xd.rotation().matrix(), atol=2e-3)
