"""The closed-loop diagram (diagrams/builder.py): it builds with its named handles and the
shelving scene, refuses bad options, and its desired-state system commands the IK step."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pydrake")
pytest.importorskip("torch")

from loop_models import make_models  # noqa: E402
from pydrake.systems.analysis import Simulator  # noqa: E402

from diagrams.builder import (  # noqa: E402
    CONTROL_PERIOD,
    DesiredJointState,
    DiffIKLimits,
    build_closed_loop,
    computed_torque_controller,
)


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
    assert loop.snmode.control_period == loop.control_period == pytest.approx(CONTROL_PERIOD)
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
    sim.AdvanceTo(0.1)
    assert loop.diff_ik_status(ctx) == "solution_found"
    samples = round(0.1 / CONTROL_PERIOD) + 1  # every control period, t = 0 and 0.1 included
    assert loop.state_logger.FindLog(ctx).data().shape == (14, samples)
    assert loop.V_logger.FindLog(ctx).data().shape == (1, samples)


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
        ({"collision": "spheres"}, "collision"),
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


def test_desired_joint_state_holds_the_joints_without_a_desired_pose():
    """While the sNMODE has no desired pose (``has_desired_pose`` 0) the output is the joints
    sampled at the first tick of the hold with zero velocity, whatever the IK integrator
    commands; once there is one, it follows the IK integrator again."""
    dt = 0.01
    system = DesiredJointState(7, dt)
    ctx = system.CreateDefaultContext()
    q = np.linspace(-1, 1, 7)
    system.GetInputPort("robot_state").FixValue(ctx, np.concatenate([q, np.zeros(7)]))
    system.GetInputPort("q_cmd").FixValue(ctx, q + 0.05)  # towards somewhere else
    system.GetInputPort("V_WE_desired").FixValue(ctx, np.zeros(6))
    system.GetInputPort("has_desired_pose").FixValue(ctx, [0.0])
    sim = Simulator(system, ctx)
    sim.Initialize()
    np.testing.assert_array_equal(system.get_output_port().Eval(ctx), np.r_[q, np.zeros(7)])
    # the arm drifts, the command changes: the hold stays at the joints of its first tick
    system.GetInputPort("robot_state").FixValue(ctx, np.concatenate([q + 0.01, np.zeros(7)]))
    system.GetInputPort("q_cmd").FixValue(ctx, q + 0.2)
    sim.AdvanceTo(0.035)
    np.testing.assert_array_equal(system.get_output_port().Eval(ctx), np.r_[q, np.zeros(7)])
    # a desired pose: the IK integrator's command with the step's velocity from the next tick
    system.GetInputPort("has_desired_pose").FixValue(ctx, [1.0])
    system.GetInputPort("V_WE_desired").FixValue(ctx, np.full(6, 0.1))
    sim.AdvanceTo(0.045)
    out = system.get_output_port().Eval(ctx)
    np.testing.assert_allclose(out, np.r_[q + 0.2, np.full(7, 0.19 / dt)], rtol=1e-12)
    # unconnected, the input counts as "has a desired pose"
    free = DesiredJointState(7, dt)
    fc = free.CreateDefaultContext()
    free.GetInputPort("robot_state").FixValue(fc, np.concatenate([q, np.zeros(7)]))
    free.GetInputPort("q_cmd").FixValue(fc, q + 0.05)
    free.GetInputPort("V_WE_desired").FixValue(fc, np.zeros(6))
    free.ExecuteInitializationEvents(fc)
    np.testing.assert_array_equal(free.get_output_port().Eval(fc), np.r_[q + 0.05, np.zeros(7)])


def test_geometry_only_where_it_is_used(models, panda_cache_root):
    """No SceneGraph for the bare arm without collision (nothing to draw or touch); the arm's
    collision geometry on request; the shelving scene's geometry illustration only, the arm's
    too unless asked."""
    from pydrake.geometry import Role

    def proximity(loop):
        inspector = loop.scene_graph.model_inspector()
        return inspector.NumGeometriesWithRole(Role.kProximity)

    bare = build_closed_loop(models["R3xS3"], cache=panda_cache_root)
    assert bare.scene_graph is None and bare.options["collision"] == "none"
    arm = build_closed_loop(models["R3xS3"], collision="primitive", cache=panda_cache_root)
    assert proximity(arm) > 10
    shelf = build_closed_loop(models["R3xS3"], scene="shelving", cache=panda_cache_root)
    assert proximity(shelf) == 0
    inspector = shelf.scene_graph.model_inspector()
    assert inspector.NumGeometriesWithRole(Role.kIllustration) > 10
    touching = build_closed_loop(
        models["R3xS3"], scene="shelving", scene_collision=True, cache=panda_cache_root
    )
    assert proximity(touching) == len(touching.scene_bodies)


def test_computed_torque_equals_drakes_inverse_dynamics_controller(panda_cache_root):
    """The stateless controller gives the torques of `InverseDynamicsController` with ki = 0
    (which carries a PID integral as continuous state)."""
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.systems.controllers import InverseDynamicsController

    from diagrams.panda import add_panda

    plant = MultibodyPlant(0.0)
    add_panda(plant, collision="primitive", cache=panda_cache_root)
    plant.Finalize()
    kp, kd = np.linspace(50, 150, 7), np.full(7, 20.0)
    ours = computed_torque_controller(plant, kp, kd)
    drakes = InverseDynamicsController(plant, kp, np.zeros(7), kd, False)
    assert ours.num_continuous_states() == 0 and drakes.num_continuous_states() == 7
    rng = np.random.default_rng(0)
    for _ in range(5):
        x, x_d = rng.normal(size=14), rng.normal(size=14)
        a, b = ours.CreateDefaultContext(), drakes.CreateDefaultContext()
        ours.GetInputPort("estimated_state").FixValue(a, x)
        ours.GetInputPort("desired_state").FixValue(a, x_d)
        drakes.get_input_port_estimated_state().FixValue(b, x)
        drakes.get_input_port_desired_state().FixValue(b, x_d)
        np.testing.assert_allclose(
            ours.GetOutputPort("control").Eval(a),
            drakes.get_output_port_control().Eval(b),
            rtol=1e-12,
            atol=1e-9,
        )
