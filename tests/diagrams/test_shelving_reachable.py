"""Every shelving demonstration is reachable by the Panda: Drake IK within the joint limits along
each demo (every 10th sample and the last, seeded from the previous solution), with joint speeds
within the Panda's limits and the arm clear of the table and the shelf."""

import time

import numpy as np
import pytest

pytest.importorskip("pydrake")

from pydrake.common.eigen_geometry import Quaternion  # noqa: E402
from pydrake.geometry import Box as BoxShape  # noqa: E402
from pydrake.math import RigidTransform  # noqa: E402
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, CoulombFriction  # noqa: E402
from pydrake.systems.framework import DiagramBuilder  # noqa: E402

from diagrams.ik import solve_pose_ik  # noqa: E402
from diagrams.panda import add_panda  # noqa: E402
from snmode_drake.datasets import load  # noqa: E402
from snmode_drake.datasets.shelving import SCENE  # noqa: E402

STRIDE = 10
POS_TOL, ANGLE_TOL = 1e-4, 1e-3
# Touching is expected here: the book lies on the table at the start and stands on the board at
# the goal; the robot's base stands on the table.
CONTACTS = {frozenset(("book", "table")), frozenset(("book", "shelf_base"))}


def pose(x):
    return RigidTransform(Quaternion(x[3:] / np.linalg.norm(x[3:])), x[:3])


def test_every_demo_is_reachable_and_clear(panda_cache_root):
    ds = load("shelving")
    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlantSceneGraph(builder, 0.0)
    panda = add_panda(plant, sg, collision="mesh", cache=panda_cache_root)
    friction = CoulombFriction(0.5, 0.5)
    for b in SCENE.boxes():
        X = RigidTransform(Quaternion(np.asarray(b.quat)), np.asarray(b.center))
        plant.RegisterCollisionGeometry(plant.world_body(), X, BoxShape(*b.size), b.name, friction)
    book = SCENE.book_box()
    ee_body = panda.ee_frame.body()
    plant.RegisterCollisionGeometry(
        ee_body, RigidTransform(), BoxShape(*book.size), book.name, friction
    )
    plant.Finalize()
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    pc = plant.GetMyContextFromRoot(context)
    sgc = sg.GetMyContextFromRoot(context)
    inspector = sg.model_inspector()

    def name(g):
        n = inspector.GetName(g).split("::")[-1]
        if n in {b.name for b in SCENE.boxes()} | {book.name}:
            return n
        return plant.GetBodyFromFrameId(inspector.GetFrameId(g)).name()

    idx = sorted({*range(0, ds.n_samples, STRIDE), ds.n_samples - 1})
    dt = np.diff(ds.times[idx])
    start = time.perf_counter()
    worst_margin, worst_speed, closest = np.inf, 0.0, np.inf
    for i, demo in enumerate(ds.demos):
        q = panda.q_ready
        qs = []
        for j in idx:
            q = solve_pose_ik(plant, pc, panda.ee_frame, pose(demo[j]), q, POS_TOL, ANGLE_TOL)
            qs.append(q)
            query = sg.get_query_output_port().Eval(sgc)
            for d in query.ComputeSignedDistancePairwiseClosestPoints(0.05):
                pair = frozenset((name(d.id_A), name(d.id_B)))
                if pair in CONTACTS or pair == frozenset(("panda_link0", "table")):
                    continue
                closest = min(closest, d.distance)
                assert d.distance > 0, (i, j, sorted(pair), d.distance)
        qs = np.array(qs)
        assert np.all(qs >= panda.q_lower) and np.all(qs <= panda.q_upper), i
        worst_margin = min(worst_margin, float(np.min([qs - panda.q_lower, panda.q_upper - qs])))
        # The first solve starts from the ready pose; after it the joint path is continuous.
        speed = np.abs(np.diff(qs[1:], axis=0)) / dt[1:, None]
        worst_speed = max(worst_speed, float(np.max(speed / panda.v_max)))
        assert np.all(speed < panda.v_max), (i, speed.max(axis=0))
    elapsed = time.perf_counter() - start
    # Measured: 1220 IK solves plus distance queries in ~3.8 s; joint-limit margin >= 0.358 rad,
    # peak joint speed 65 % of the limit, closest robot-scene distance 5.0 mm (fingertips over
    # the table at the grasp).
    assert elapsed < 45, elapsed
    assert worst_margin > 0.1, worst_margin
    assert worst_speed < 1.0 and closest > 0.002, (worst_speed, closest)
