"""The closed-loop diagram (diagrams/builder.py): it builds with its named handles and the
shelving scene, refuses bad options, and its desired-state system commands the IK step."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pydrake")
pytest.importorskip("torch")

from loop_models import make_models  # noqa: E402
from pydrake.systems.analysis import Simulator  # noqa: E402

from diagrams.builder import DesiredJointState, DiffIKLimits, build_closed_loop  # noqa: E402


@pytest.fixture(scope="module")
def models(tmp_path_factory, panda_cache_root):
    return make_models(tmp_path_factory.mktemp("loop-models"), panda_cache_root)


# --- the diagram ------------------------------------------------------------------------------
def test_the_diagram_builds_with_named_handles(models, panda_cache_root):
    loop = build_closed_loop(models["R3xS3"], scene="shelving", cache=panda_cache_root)
    plant = loop.plant
    assert plant.is_finalized() and plant.time_step() == pytest.approx(1e-3)
    assert plant.num_actuated_dofs() == 7 and plant.num_positions() == 7
    names = {loop.diagram.GetSubsystemByName(n).get_name() for n in ("plant", "snmode", "diff_ik")}
    assert names == {"plant", "snmode", "diff_ik"}
    assert loop.controller is not None and loop.controller_plant.num_positions() == 7
    assert loop.snmode.control_period == loop.control_period == pytest.approx(0.01)
    assert loop.diff_ik.get_parameters().get_time_step() == pytest.approx(loop.control_period)
    lo, hi = loop.diff_ik.get_parameters().get_joint_position_limits()
    np.testing.assert_allclose(lo, loop.panda.q_lower + loop.limits.joint_margin)
    np.testing.assert_allclose(hi, loop.panda.q_upper - loop.limits.joint_margin)
    # the shelving scene's table, shelf and the book held at the TCP
    assert {"table", "shelf_back", "book"} <= set(loop.scene_bodies)
    inspector = loop.scene_graph.model_inspector()
    book = [g for g in inspector.GetAllGeometryIds() if inspector.GetName(g).endswith("book")]
    assert len(book) == 1
    assert inspector.GetFrameId(book[0]) == plant.GetBodyFrameIdOrThrow(
        loop.panda.ee_frame.body().index()
    )
    # at rest at the ready pose the loop starts with the IK integrator there
    sim = Simulator(loop.diagram)
    ctx = sim.get_mutable_context()
    loop.set_initial_positions(ctx, loop.panda.q_ready)
    sim.Initialize()
    sim.AdvanceTo(0.05)
    assert loop.diff_ik_status(ctx) == "solution_found"
    assert loop.state_logger.FindLog(ctx).data().shape == (14, 6)
    assert loop.V_logger.FindLog(ctx).data().shape == (1, 6)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"scene": "moon"}, "scene"),
        ({"controller": "magic"}, "controller"),
        ({"control_period": 0.0105}, "whole number"),
        ({"time_step": -1.0}, "time_step"),
        ({"measurement_fault": (1.0, 0.5)}, "measurement_fault"),
        ({"gains": (-1.0, 1.0)}, "kp"),
        ({"limits": DiffIKLimits(ee_speed=0.0)}, "ee_speed"),
    ],
)
def test_invalid_options_are_refused(models, kwargs, match):
    with pytest.raises(ValueError, match=match):
        build_closed_loop(models["R3xS3"], **kwargs)


def test_desired_joint_state_commands_the_step_in_one_period():
    dt = 0.01
    system = DesiredJointState(7, dt)
    ctx = system.CreateDefaultContext()
    q = np.linspace(-1, 1, 7)
    q_cmd = q + 0.003
    system.GetInputPort("robot_state").FixValue(ctx, np.concatenate([q, np.ones(7)]))
    system.GetInputPort("q_cmd").FixValue(ctx, q_cmd)
    system.GetInputPort("V_WE_desired").FixValue(ctx, np.full(6, 0.1))
    sim = Simulator(system, ctx)
    sim.Initialize()  # samples q and that the sNMODE commands a motion
    out = system.get_output_port().Eval(ctx)
    np.testing.assert_allclose(out[:7], q_cmd)
    np.testing.assert_allclose(out[7:], 0.3, atol=1e-12)
    # the sNMODE holds (V_WE_desired = 0): from the next tick on, no velocity feed-forward
    system.GetInputPort("V_WE_desired").FixValue(ctx, np.zeros(6))
    sim.AdvanceTo(0.015)
    out = system.get_output_port().Eval(ctx)
    np.testing.assert_allclose(out, np.concatenate([q_cmd, np.zeros(7)]), atol=1e-15)
