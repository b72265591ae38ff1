"""The closed-loop diagram (diagrams/builder.py): it builds with its named handles and the
shelving scene and its book's mass, an unmodelled payload, and takes its settings as a
`Scenario` (tests/diagrams/test_scenario.py). The joint reference itself:
tests/diagrams/test_reference.py."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pydrake")
pytest.importorskip("torch")

from loop_models import make_models  # noqa: E402
from pydrake.systems.analysis import Simulator  # noqa: E402

from diagrams.builder import BOOK_MASS, build_closed_loop, computed_torque_controller  # noqa: E402
from diagrams.scenario import CONTROL_PERIOD, Scenario  # noqa: E402


@pytest.fixture(scope="module")
def models(tmp_path_factory, panda_cache_root):
    return make_models(tmp_path_factory.mktemp("loop-models"), panda_cache_root)


# --- the diagram ------------------------------------------------------------------------------
def test_the_diagram_builds_with_named_handles(models, panda_cache_root):
    loop = build_closed_loop(models["R3xS3"], Scenario(scene="shelving"), cache=panda_cache_root)
    plant = loop.plant
    assert plant.is_finalized() and plant.time_step() == pytest.approx(1e-3)
    assert plant.num_actuated_dofs() == 7 and plant.num_positions() == 7
    names = {
        loop.diagram.GetSubsystemByName(n).get_name() for n in ("plant", "snmode", "reference")
    }
    assert names == {"plant", "snmode", "reference"}
    assert loop.controller is not None and loop.controller_plant.num_positions() == 7
    assert loop.snmode.control_period == loop.control_period == pytest.approx(CONTROL_PERIOD)
    assert loop.reference.limits is loop.limits
    # the book: a body of its own at the TCP with its mass, unknown to the controller's model
    book_body = plant.GetBodyByName("book")
    assert book_body.default_mass() == pytest.approx(BOOK_MASS) and BOOK_MASS >= 0.4
    assert not loop.controller_plant.HasBodyNamed("book")
    # the shelving scene's table, shelf and the book held at the TCP
    assert {"table", "shelf_back", "book"} <= set(loop.scene_bodies)
    inspector = loop.scene_graph.model_inspector()
    book = [g for g in inspector.GetAllGeometryIds() if inspector.GetName(g).endswith("book")]
    assert len(book) == 1
    assert inspector.GetFrameId(book[0]) == plant.GetBodyFrameIdOrThrow(book_body.index())
    ctx0 = plant.CreateDefaultContext()
    X_E = loop.panda.ee_frame.CalcPoseInWorld(ctx0)
    assert book_body.EvalPoseInWorld(ctx0).IsNearlyEqualTo(X_E, 1e-12)  # centred at the TCP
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


def test_a_scenario_is_required_as_a_scenario(models):
    """Bad settings are refused by `Scenario` (tests/diagrams/test_scenario.py); the builder
    takes nothing else, and refuses a model on a manifold the arm cannot follow."""
    with pytest.raises(TypeError, match="Scenario"):
        build_closed_loop(models["R3xS3"], {"scene": "shelving"})
    with pytest.raises(ValueError, match="manifold"):
        build_closed_loop(models["R3"])


def test_an_unmodelled_payload_is_in_the_plant_only(models, panda_cache_root):
    bare = build_closed_loop(models["R3xS3"], cache=panda_cache_root)
    loaded = build_closed_loop(models["R3xS3"], Scenario(payload=1.0), cache=panda_cache_root)
    mi = loaded.panda.model_instance

    def mass(plant):
        ctx = plant.CreateDefaultContext()
        return plant.CalcTotalMass(
            ctx, [plant.GetModelInstanceByName(plant.GetModelInstanceName(mi))]
        )

    assert mass(loaded.plant) == pytest.approx(mass(bare.plant) + 1.0)
    assert not loaded.controller_plant.HasBodyNamed("payload")
    assert loaded.options["payload"] == 1.0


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
    arm = build_closed_loop(
        models["R3xS3"], Scenario(collision="primitive"), cache=panda_cache_root
    )
    assert proximity(arm) > 10
    shelf = build_closed_loop(models["R3xS3"], Scenario(scene="shelving"), cache=panda_cache_root)
    assert proximity(shelf) == 0
    inspector = shelf.scene_graph.model_inspector()
    assert inspector.NumGeometriesWithRole(Role.kIllustration) > 10
    touching = build_closed_loop(
        models["R3xS3"], Scenario(scene="shelving", scene_collision=True), cache=panda_cache_root
    )
    assert proximity(touching) == len(touching.scene_bodies)


def test_the_parts_compose_into_a_diagram_of_ones_own(panda_cache_root):
    """`add_panda_plant` and `add_controller` without the sNMODE: computed torque holding a
    constant desired state keeps the arm where it starts (the controller's model is the arm's),
    and the gravity-free PD plant does too."""
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from diagrams.builder import (
        add_controller,
        add_panda_plant,
        controller_gains,
        make_arm_plant,
    )

    for controller in ("inverse_dynamics", "pd"):
        scenario = Scenario(controller=controller)
        builder = DiagramBuilder()
        robot = add_panda_plant(builder, scenario, cache=panda_cache_root)
        assert robot.scene_graph is None and robot.plant.is_finalized()
        q0 = robot.panda.q_ready
        hold = builder.AddSystem(ConstantVectorSource(np.concatenate([q0, np.zeros(7)])))
        arm = make_arm_plant(panda_cache_root)
        gains = controller_gains(scenario)
        idc = add_controller(builder, controller, robot, hold.get_output_port(), arm, gains)
        assert (idc is None) == (controller == "pd")
        diagram = builder.Build()
        sim = Simulator(diagram)
        ctx = robot.plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
        robot.plant.SetPositions(ctx, q0)
        sim.AdvanceTo(0.2)
        np.testing.assert_allclose(robot.plant.GetPositions(ctx), q0, atol=1e-6)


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
