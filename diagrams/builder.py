"""The closed loop: the Panda in a discrete `MultibodyPlant`, driven by an sNMODE through Drake's
differential inverse kinematics into a joint reference with a position memory.

    loop = build_closed_loop("motion.npz", Scenario(scene="shelving"))
    simulator = Simulator(loop.diagram)
    loop.set_initial_positions(simulator.get_mutable_context(), q0)
    simulator.Initialize()
    simulator.AdvanceTo(5.0)

The settings are a `diagrams.scenario.Scenario` (plain data, loadable from YAML); the model, a
`Meshcat` and the Panda cache are arguments. `build_closed_loop` is a composition of small
functions, each adding its part to a `DiagramBuilder` and returning its handles, which serve
a diagram of one's own too: `add_panda_plant` (the simulated plant with the Panda, payload and
scene: a `PandaPlant`), `add_tcp_pose`, `add_snmode`, `make_arm_plant` (the known arm alone),
`add_reference`, `add_stuck_monitor`, `add_controller` (its gains: `controller_gains`),
`add_disturbance`, `add_loggers` (`Loggers`) and `add_visualizer`.

Signal flow (one control period ``dt``, default `CONTROL_PERIOD`; the plant steps at 1 kHz)::

    plant body poses -> SNMODESystem -> V_WE_desired = [w_W; v_W] from f(x) at the measured
      pose, has_desired_pose
      -> JointReference (`diagrams.reference`): v = DoDifferentialInverseKinematics at the
         reference q_ref within the joint position, velocity and acceleration limits (the
         direction of V kept, its size scaled down when a limit binds); q_ref += dt v, kept;
         the integral z of q_ref - q; desired state [q_ref + ki z; v]
      -> computed torque (inverse dynamics of the known arm, gravity included) -> actuation

Timing. Every periodic event of the loop has offset 0 (the plant's 1 ms steps, the sNMODE's,
the IK integrator's and the desired state's ticks, the loggers), so a tick is one simulator
step at one floating-point time (5000 steps for 5 s). The plant's output ports are unsampled
(`MultibodyPlant.SetUseSampledOutputPorts(False)`): at a tick, the loggers and the discrete
controllers see the same state, and the sNMODE evaluates its field once per tick even when
``V`` or the goal error are logged. The command computed at tick ``t_k`` from the state at
``t_k`` drives the plant steps from ``t_k + 1 ms`` on (a one-plant-step computation delay).

The controller. The default, ``controller="inverse_dynamics"``, is computed-torque control on
an arm-only copy of the plant (`computed_torque_controller`: Drake's `InverseDynamics` after a
gain): ``tau = M(q) (kp e + kd e') + C(q, v) v - tau_g(q)``, gravity compensation included,
with ``kp = 400 /s^2`` and ``kd = 40 /s`` (critically damped, 20 rad/s) on joints 1-4, 800
and 1600 /s^2 on the wrist (`ID_KP`, `ID_KD`). It
tracks the reference's desired state; the reference's integral action (`diagrams.reference`)
takes up what the known arm's model lacks: an unmodelled payload (``payload``, kg at the
hand), a steady push. The alternative ``controller="pd"`` puts PD gains in the plant's
actuators (implicit in Drake's SAP solver) with the arm's gravity switched off, which is a
gravity-compensation feed-forward ``-tau_g(q)`` exact at every plant step at no cost. Their
tracking and speed: ``benchmarks/closed_loop_speed.py`` (`benchmarks/README.md`).

Limits. The reference never leaves the URDF's joint position limits less a margin, nor the
velocity and acceleration limits (`diagrams.reference.ReferenceLimits`); the commanded
velocity is scaled down, its direction kept, when they bind, and in the Jacobian's null space
the joints are pulled from their limits. A command it cannot follow at all scales to nearly
zero and the reference reports "stuck": `ClosedLoop.diff_ik_status` reads its last status, and
`diagrams.rollout` stops a rollout whose reference stays stuck.

Scenes: ``"empty"`` (the arm alone) and ``"shelving"``: the table, the shelf and the book of
`snmode_drake.datasets.shelving` (its `ShelvingScene`), the book welded to the tool centre point
(book frame = TCP frame) with a mass of `BOOK_MASS` that the controllers' model of the arm
lacks. Scene geometry is illustration only unless
``scene_collision=True`` (the demonstrations touch the table at the start and the shelf board at
the goal).
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.common.value import AbstractValue
from pydrake.geometry import Box as BoxShape
from pydrake.geometry import (
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Role,
    SceneGraph,
)
from pydrake.math import RigidTransform
from pydrake.multibody.inverse_kinematics import DifferentialInverseKinematicsStatus
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import (
    AddMultibodyPlantSceneGraph,
    CoulombFriction,
    DiscreteContactApproximation,
    ExternallyAppliedSpatialForce,
    MultibodyPlant,
)
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import (
    ConstantVectorSource,
    LogVectorOutput,
    MatrixGain,
    Multiplexer,
)

from diagrams.panda import PandaModel, add_panda
from diagrams.reference import LIMITED, JointReference, ReferenceLimits, StuckMonitor
from diagrams.scenario import Scenario, WrenchPulse, check_payload
from snmode_drake.runtime import Model, load_model
from systems.frame_pose import FramePose
from systems.snmode_system import SUPPORTED_MANIFOLDS, AddSNMODESystem, SNMODESystem

#: inverse-dynamics gains, joints 1..7: kp in 1/s^2, kd = 2 sqrt(kp) in 1/s (critically
#: damped at 20 rad/s, the wrist's faster: computed torque's stiffness is M(q) kp and the
#: wrist's inertia is small, so at 400 a torque pulse on the hand drove joint 7 past its limit;
#: `benchmarks/robot_disturbances.py` measures it)
ID_KP = (400.0, 400.0, 400.0, 400.0, 800.0, 800.0, 1600.0)
ID_KD = tuple(2.0 * math.sqrt(k) for k in ID_KP)
#: plant PD gains (N m/rad, N m s/rad), joints 1..7 (Franka's joint-impedance example values)
PD_KP = (600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0)
PD_KD = (50.0, 50.0, 50.0, 20.0, 20.0, 20.0, 10.0)
_STATUS = {
    LIMITED: "limited",
    int(DifferentialInverseKinematicsStatus.kSolutionFound): "solution_found",
    int(DifferentialInverseKinematicsStatus.kNoSolutionFound): "no_solution",
    int(DifferentialInverseKinematicsStatus.kStuck): "stuck",
}


class SpatialForcePulse(LeafSystem):
    """Outputs ``spatial_forces`` (abstract ``list[ExternallyAppliedSpatialForce]``, for
    `MultibodyPlant.get_applied_spatial_force_input_port`): the `WrenchPulse`'s wrench during
    ``[start, start + duration)``, an empty list otherwise. Depends on time only."""

    def __init__(self, pulse: WrenchPulse, body_index):
        super().__init__()
        force = ExternallyAppliedSpatialForce()
        force.body_index = body_index
        force.p_BoBq_B = np.asarray(pulse.p_BoBq_B, dtype=np.float64)
        tau, f = (np.asarray(v, dtype=np.float64) for v in (pulse.torque_W, pulse.force_W))
        force.F_Bq_W = SpatialForce(tau, f)
        self._force = force
        self._window = (float(pulse.start), float(pulse.start + pulse.duration))
        self.DeclareAbstractOutputPort(
            "spatial_forces",
            lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc,
            prerequisites_of_calc={self.time_ticket()},
        )

    def _calc(self, context, output):
        t0, t1 = self._window
        output.set_value([self._force] if t0 <= context.get_time() < t1 else [])


def computed_torque_controller(plant: MultibodyPlant, kp, kd) -> Diagram:
    """Computed-torque control on ``plant`` (continuous, finalized; the result keeps it
    alive): ``tau = M(q) (kp (q_d - q) + kd (v_d - v)) + C(q, v) v - tau_g(q)``, the law of
    Drake's `InverseDynamicsController` with ``ki = 0`` and no reference acceleration, built
    from `InverseDynamics` and a `MatrixGain` so it has no state (the PID's integral is
    continuous state, which makes the simulator integrate it between the plant's steps).

    Ports: input ``estimated_state`` and ``desired_state`` (``[q; v]``, 2n), output
    ``control`` (n generalized forces)."""
    n = plant.num_velocities()
    K = np.hstack([np.diag(np.broadcast_to(kp, n)), np.diag(np.broadcast_to(kd, n))])
    builder = DiagramBuilder()
    mux = builder.AddSystem(Multiplexer([2 * n, 2 * n]))
    gain = builder.AddSystem(MatrixGain(np.hstack([K, -K])))  # K (x_d - x)
    dynamics = builder.AddSystem(
        InverseDynamics(plant, InverseDynamics.InverseDynamicsMode.kInverseDynamics)
    )
    builder.Connect(mux.get_output_port(), gain.get_input_port())
    builder.Connect(gain.get_output_port(), dynamics.get_input_port_desired_acceleration())
    builder.ExportInput(mux.get_input_port(1), "estimated_state")
    builder.ConnectInput("estimated_state", dynamics.get_input_port_estimated_state())
    builder.ExportInput(mux.get_input_port(0), "desired_state")
    builder.ExportOutput(dynamics.get_output_port_generalized_force(), "control")
    diagram = builder.Build()
    diagram.set_name("computed_torque")
    diagram._plant = plant  # InverseDynamics refers to the plant but does not keep it alive
    return diagram


@dataclass(frozen=True, eq=False)
class ClosedLoop:
    """What `build_closed_loop` built. Systems belong to ``diagram``; loggers log every
    ``log_period`` seconds (the control period by default).

    - ``plant`` (discrete), ``scene_graph`` (None when the loop has no geometry:
      `build_closed_loop`), ``panda`` (`PandaModel`), ``model`` (the runtime
      `Model`), ``snmode`` (`SNMODESystem`), ``reference`` (`diagrams.reference.JointReference`),
      ``monitor`` (`diagrams.reference.StuckMonitor`: stops a run whose reference is stuck,
      once `diagrams.rollout.RolloutRunner` resets it to do so),
      ``controller`` (`computed_torque_controller`, or None for ``"pd"``) and its arm-only
      ``controller_plant``;
    - ``tcp_pose`` (`FramePose`: the measured TCP pose, also what the sNMODE sees when a
      measurement fault is injected);
    - loggers: ``state_logger`` (the arm's ``[q; v]``, 14), ``pose_logger`` (TCP ``[p, q]``, 7),
      ``V_logger`` (the sNMODE's ``V``, 1) and ``error_logger`` (its goal error ``[m, rad]``,
      2), both None unless ``log_snmode``; ``rejected_logger`` (rejected measurements, 1);
    - ``disturbance`` (`SpatialForcePulse` or None), ``meshcat`` and ``visualizer`` (or None);
    - ``scene``, ``scene_bodies`` (names of the scene's geometries), ``control_period``,
      ``time_step``, ``log_period``, ``limits`` (`ReferenceLimits`), ``options`` (the main
      settings of the `Scenario` it was built from);
      ``fk_context``: a plant context of its own, for `fk`.
    """

    diagram: Diagram
    plant: MultibodyPlant
    scene_graph: object
    panda: PandaModel
    model: Model
    snmode: SNMODESystem
    reference: JointReference
    monitor: StuckMonitor
    controller: Diagram | None
    controller_plant: MultibodyPlant | None
    tcp_pose: FramePose
    state_logger: object
    pose_logger: object
    V_logger: object | None
    error_logger: object | None
    rejected_logger: object
    disturbance: SpatialForcePulse | None
    meshcat: Meshcat | None
    visualizer: MeshcatVisualizer | None
    scene: str
    scene_bodies: tuple[str, ...]
    control_period: float
    time_step: float
    log_period: float
    limits: ReferenceLimits
    options: dict = field(default_factory=dict)
    fk_context: object = field(default=None, repr=False)

    @property
    def loggers(self) -> tuple:
        """Every logger of the loop (None entries left out)."""
        logs = (
            self.state_logger,
            self.pose_logger,
            self.V_logger,
            self.error_logger,
            self.rejected_logger,
        )
        return tuple(g for g in logs if g is not None)

    def set_initial_positions(self, root_context, q0) -> None:
        """Put the arm at rest at ``q0`` (7 joint positions, rad) in ``root_context``: the
        plant's positions (velocities zero) and the reference (at rest, no integral), so the
        controller starts with zero error. Clears the loggers' logs."""
        q0 = np.asarray(q0, dtype=np.float64).reshape(-1)
        n = len(self.panda.joints)
        if q0.shape != (n,) or not np.all(np.isfinite(q0)):
            raise ValueError(f"set_initial_positions: q0 must be {n} finite numbers, got {q0!r}")
        mi = self.panda.model_instance
        pc = self.plant.GetMyMutableContextFromRoot(root_context)
        self.plant.SetPositions(pc, mi, q0)
        self.plant.SetVelocities(pc, mi, np.zeros(n))
        ref = self.reference
        ref.set_positions(ref.GetMyMutableContextFromRoot(root_context), q0)
        for logger in self.loggers:
            logger.FindMutableLog(root_context).Clear()

    def holding(self, root_context) -> bool:
        """Whether the reference holds at the last tick because the sNMODE has no desired pose
        yet (`diagrams.reference.JointReference`)."""
        return self.reference.holding(self.reference.GetMyContextFromRoot(root_context))

    def diff_ik_status(self, root_context) -> str:
        """The reference's last differential-IK status: ``"solution_found"``, ``"limited"`` (a
        limit bound; moving towards the command off its direction), ``"no_solution"`` or
        ``"stuck"``."""
        ref = self.reference
        return _STATUS[ref.status(ref.GetMyContextFromRoot(root_context))]

    def fk(self, q) -> RigidTransform:
        """The TCP pose at joint positions ``q`` (a private plant context)."""
        ctx = self.fk_context
        self.plant.SetPositions(ctx, self.panda.model_instance, np.asarray(q, dtype=np.float64))
        return self.panda.ee_frame.CalcPoseInWorld(ctx)


def as_model(model: Model | str | os.PathLike) -> Model:
    """A runtime `Model` from a `Model` or a model file's path, checked for a manifold the loop
    drives (``R3xS3`` or ``S3``). ValueError with a clear message for a missing or unreadable
    file and for another manifold."""
    if not isinstance(model, Model):
        path = os.fspath(model)
        try:
            model = load_model(path)
        except FileNotFoundError:
            raise ValueError(f"model file not found: {path}") from None
        except ValueError as e:  # ModelFileError
            raise ValueError(f"cannot read model file {path}: {e}") from None
    name = model.manifold.name
    if name not in SUPPORTED_MANIFOLDS:
        raise ValueError(
            f"the model's manifold is {name!r}: the Panda's end effector needs a model on "
            f"{' or '.join(repr(s) for s in SUPPORTED_MANIFOLDS)} (pose, or orientation only)"
        )
    return model


def add_shelving_scene(plant: MultibodyPlant, panda: PandaModel, *, collision: bool = False):
    """Register the shelving scene (`snmode_drake.datasets.shelving.SCENE`) on ``plant`` (not
    finalized): the table and the shelf boxes on the world body, the book a body of its own
    welded to the TCP (book frame = TCP frame) with `BOOK_MASS` kg and a solid box's inertia.
    Illustration geometry always; proximity geometry too with ``collision`` (friction 0.5).
    Returns the geometry names."""
    from pydrake.multibody.tree import SpatialInertia

    try:
        from snmode_drake.datasets.shelving import SCENE
    except ImportError as e:
        raise ValueError(
            f"scene 'shelving' takes its geometry from snmode_drake.datasets.shelving, which "
            f"cannot be imported ({e})"
        ) from None

    friction = CoulombFriction(0.5, 0.5)
    colours = {"table": [0.55, 0.42, 0.3, 1.0], "book": [0.75, 0.15, 0.12, 1.0]}
    shelf = [0.82, 0.7, 0.52, 1.0]
    names = []
    book = SCENE.book_box()
    book_body = plant.AddRigidBody(
        "book", panda.model_instance, SpatialInertia.SolidBoxWithMass(BOOK_MASS, *book.size)
    )
    X_EBook = RigidTransform(Quaternion(np.asarray(book.quat, dtype=np.float64)), book.center)
    plant.WeldFrames(panda.ee_frame, book_body.body_frame(), X_EBook)
    for b, on_world in [(b, True) for b in SCENE.boxes()] + [(book, False)]:
        if on_world:
            X = RigidTransform(Quaternion(np.asarray(b.quat, dtype=np.float64)), b.center)
        else:
            X = RigidTransform()
        target = plant.world_body() if on_world else book_body
        shape = BoxShape(*b.size)
        plant.RegisterVisualGeometry(target, X, shape, b.name, colours.get(b.name, shelf))
        if collision:
            plant.RegisterCollisionGeometry(target, X, shape, b.name, friction)
        names.append(b.name)
    return tuple(names)


def build_closed_loop(
    model: Model | str | os.PathLike,
    scenario: Scenario | None = None,
    *,
    meshcat: Meshcat | None = None,
    cache: str | os.PathLike | None = None,
) -> ClosedLoop:
    """Build the closed loop (module docstring) and return its `ClosedLoop` handles: the
    `add_*` functions below, in this order, in one `DiagramBuilder`.

    Args:
        model: a runtime `Model` or a model file (``R3xS3`` or ``S3``; `as_model`).
        scenario: the loop's settings (`diagrams.scenario.Scenario`; None: its defaults).
        meshcat: add a `MeshcatVisualizer` (illustration role) publishing every
            ``scenario.publish_period`` s.
        cache: root of the converted Panda cache (`diagrams.panda.panda_cache`).

    Raises ValueError for models it cannot drive (bad settings are refused by `Scenario`),
    TypeError for a ``scenario`` that is not a `Scenario`.
    """
    model = as_model(model)
    s = Scenario() if scenario is None else scenario
    if not isinstance(s, Scenario):
        raise TypeError(
            f"build_closed_loop: scenario must be a Scenario (Scenario.from_dict or from_yaml "
            f"for plain data), got {type(s).__name__}"
        )
    use_pd = s.controller == "pd"
    kp, kd = controller_gains(s)
    builder = DiagramBuilder()
    robot = add_panda_plant(builder, s, with_scene_graph=meshcat is not None, cache=cache)
    tcp = add_tcp_pose(builder, robot, model.x_e[-4:], s.measurement_fault)
    faulty_pose = None if s.measurement_fault is None else tcp.GetOutputPort("X_WE")
    snmode = add_snmode(builder, model, robot, s, pose_port=faulty_pose)
    arm = make_arm_plant(cache)
    reference = add_reference(
        builder,
        robot,
        snmode,
        arm,
        control_period=s.control_period,
        limits=s.limits,
        tracking_gains=None if use_pd else (kp, kd),
    )
    monitor = add_stuck_monitor(builder, robot, reference, s.control_period)
    desired_state = reference.GetOutputPort("desired_state")
    controller = add_controller(builder, s.controller, robot, desired_state, arm, (kp, kd))
    pulse = None if s.disturbance is None else add_disturbance(builder, robot, s.disturbance)
    log_period = s.control_period if s.log_period is None else s.log_period
    logs = add_loggers(builder, robot, tcp, snmode, log_period, log_snmode=s.log_snmode)
    visualizer = None
    if meshcat is not None:
        visualizer = add_visualizer(builder, robot.scene_graph, meshcat, s.publish_period)

    diagram = builder.Build()
    diagram.set_name("snmode_closed_loop")
    return ClosedLoop(
        diagram=diagram,
        plant=robot.plant,
        scene_graph=robot.scene_graph,
        panda=robot.panda,
        model=model,
        snmode=snmode,
        reference=reference,
        monitor=monitor,
        controller=controller,
        controller_plant=None if controller is None else arm.plant,
        tcp_pose=tcp,
        state_logger=logs.state,
        pose_logger=logs.pose,
        V_logger=logs.V,
        error_logger=logs.error,
        rejected_logger=logs.rejected,
        disturbance=pulse,
        meshcat=meshcat,
        visualizer=visualizer,
        scene=s.scene,
        scene_bodies=robot.scene_bodies,
        control_period=s.control_period,
        time_step=s.time_step,
        log_period=log_period,
        limits=reference.limits,
        options={name: getattr(s, name) for name in _OPTIONS},
        fk_context=robot.plant.CreateDefaultContext(),
    )


# --- the parts of the loop ---------------------------------------------------------------------
#: the `Scenario` fields `ClosedLoop.options` reports
_OPTIONS = (
    "scene",
    "controller",
    "control_period",
    "time_step",
    "speed",
    "position_scale",
    "collision",
    "scene_collision",
    "payload",
)


@dataclass(frozen=True, eq=False)
class PandaPlant:
    """A plant holding the Panda (`add_panda_plant`, `make_arm_plant`): ``plant`` (finalized),
    ``scene_graph`` (None when it has no geometry), ``panda`` (`PandaModel`) and
    ``scene_bodies`` (names of the scene's geometries)."""

    plant: MultibodyPlant
    scene_graph: SceneGraph | None
    panda: PandaModel
    scene_bodies: tuple[str, ...] = ()

    def state_output_port(self):
        """The arm's ``[q; v]`` (14) output port."""
        return self.plant.get_state_output_port(self.panda.model_instance)


def add_panda_plant(
    builder: DiagramBuilder,
    scenario: Scenario,
    *,
    with_scene_graph: bool = False,
    cache: str | os.PathLike | None = None,
) -> PandaPlant:
    """Add the simulated plant, named ``"plant"``, to ``builder`` and finalize it: a discrete
    `MultibodyPlant` stepping every ``scenario.time_step`` s holding the Panda with
    ``scenario.collision`` geometry, ``scenario.payload`` at the hand (`add_payload`) and
    ``scenario.scene`` (`add_shelving_scene`). For the ``"pd"`` controller the PD gains
    (``scenario.gains`` or `PD_KP`, `PD_KD`) go in its actuators with a SAP solver and the
    arm's gravity off (an exact gravity-compensation feed-forward); TAMSI otherwise. Its output
    ports are unsampled (module docstring: Timing).

    It gets a `SceneGraph` only when there is geometry to use: ``with_scene_graph`` (for a
    visualizer), the shelving scene, ``scenario.scene_collision`` or arm collision; otherwise
    none, which spares the plant its geometry queries."""
    s = scenario
    use_pd = s.controller == "pd"
    geometry = with_scene_graph or s.scene != "empty" or s.scene_collision or s.collision != "none"
    if geometry:
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, s.time_step)
    else:  # nothing to draw or touch: no SceneGraph, no geometry queries at every step
        plant, scene_graph = builder.AddSystem(MultibodyPlant(s.time_step)), None
    plant.set_name("plant")
    panda = add_panda(
        plant,
        scene_graph,
        collision="primitive" if s.collision == "none" else s.collision,
        pd_gains=controller_gains(s) if use_pd else None,
        cache=cache,
    )
    mi = panda.model_instance
    if s.collision == "none" and scene_graph is not None:
        _remove_proximity(plant, scene_graph, mi)
    if s.payload:
        add_payload(plant, panda, s.payload)
    scene_bodies: tuple[str, ...] = ()
    if s.scene == "shelving":
        scene_bodies = add_shelving_scene(plant, panda, collision=s.scene_collision)
    if use_pd:
        # PD in the plant needs a SAP-based discrete solver; gravity off on the arm = the exact
        # gravity-compensation feed-forward -tau_g(q) at every step.
        plant.set_discrete_contact_approximation(DiscreteContactApproximation.kLagged)
        plant.set_gravity_enabled(mi, False)
    else:
        plant.set_discrete_contact_approximation(DiscreteContactApproximation.kTamsi)
    # Unsampled output ports: the controllers' updates at a tick see the state the loggers log
    # at that tick (Drake's default, sampled ports, hands them the state one plant step later,
    # so logging V or the goal error cost a second evaluation of the field per tick).
    plant.SetUseSampledOutputPorts(False)
    plant.Finalize()
    return PandaPlant(plant, scene_graph, panda, scene_bodies)


def make_arm_plant(cache: str | os.PathLike | None = None) -> PandaPlant:
    """The known arm alone, in no diagram: a continuous, finalized plant with the Panda
    (primitive collision geometry, no SceneGraph), neither payload nor scene. The reference's
    kinematics and the computed torque's dynamics (`add_reference`, `add_controller`)."""
    plant = MultibodyPlant(0.0)
    panda = add_panda(plant, collision="primitive", cache=cache)
    plant.Finalize()
    return PandaPlant(plant, None, panda)


def add_tcp_pose(
    builder: DiagramBuilder,
    robot: PandaPlant,
    q_reference: Sequence[float],
    nan_window: tuple[float, float] | None = None,
) -> FramePose:
    """Add the measured TCP pose, a `FramePose` named ``"tcp_pose"`` of ``robot``'s
    ``panda.ee_frame`` fed by its body poses, its ``pose`` quaternion on the side of
    ``q_reference`` (wxyz, the goal's) and NaN in ``X_WE`` during ``nan_window`` (s, the
    measurement fault). Returns it."""
    ee_frame = robot.panda.ee_frame
    X_BE = ee_frame.GetFixedPoseInBodyFrame()
    tcp = builder.AddSystem(FramePose(ee_frame.body().index(), X_BE, q_reference, nan_window))
    tcp.set_name("tcp_pose")
    builder.Connect(robot.plant.get_body_poses_output_port(), tcp.get_input_port())
    return tcp


def add_snmode(
    builder: DiagramBuilder,
    model: Model,
    robot: PandaPlant,
    scenario: Scenario,
    *,
    pose_port=None,
) -> SNMODESystem:
    """Add the motion, an `SNMODESystem` named ``"snmode"`` of ``model`` (its
    ``scenario.control_period``, ``speed`` and ``position_scale``), measuring the TCP from
    ``robot``'s body poses (`AddSNMODESystem`), or from ``pose_port`` (an abstract
    ``RigidTransform`` output, e.g. a faulty `FramePose`'s ``X_WE``) when given. Its outputs are
    left for the reference and the loggers. Returns it."""
    options = dict(
        control_period=scenario.control_period,
        speed=scenario.speed,
        position_scale=scenario.position_scale,
    )
    if pose_port is None:
        return AddSNMODESystem(builder, model, robot.plant, robot.panda.ee_frame, **options)
    snmode = builder.AddSystem(SNMODESystem(model, **options))
    snmode.set_name("snmode")
    builder.Connect(pose_port, snmode.get_pose_input_port())
    return snmode


def add_reference(
    builder: DiagramBuilder,
    robot: PandaPlant,
    snmode: SNMODESystem,
    arm: PandaPlant,
    *,
    control_period: float,
    limits: ReferenceLimits,
    tracking_gains: tuple[np.ndarray, np.ndarray] | None = None,
) -> JointReference:
    """Add the joint reference (the differential IK with a position memory), a
    `diagrams.reference.JointReference` named ``"reference"`` on the kinematics of ``arm``
    (`make_arm_plant`), updated every ``control_period`` s within ``limits``: it reads
    ``robot``'s arm state and ``snmode``'s ``V_WE_desired`` and ``has_desired_pose``; its
    ``desired_state`` is left for the controller. Without ``tracking_gains`` (the computed
    torque's ``(kp, kd)``, which its disturbance observer models) an ``"observer"``
    compensation becomes ``"integral"``; ``reference.limits`` holds the limits it uses.
    Returns it."""
    if tracking_gains is None and limits.compensation == "observer":
        limits = dataclasses.replace(limits, compensation="integral")
    reference = builder.AddSystem(
        JointReference(
            arm.plant,
            arm.panda.ee_frame,
            arm.panda,
            control_period,
            limits,
            tracking_gains=tracking_gains,
        )
    )
    reference.set_name("reference")
    builder.Connect(robot.state_output_port(), reference.GetInputPort("robot_state"))
    builder.Connect(snmode.get_V_WE_desired_output_port(), reference.GetInputPort("V_WE_desired"))
    builder.Connect(
        snmode.get_has_desired_pose_output_port(), reference.GetInputPort("has_desired_pose")
    )
    return reference


def add_stuck_monitor(
    builder: DiagramBuilder, robot: PandaPlant, reference: JointReference, control_period: float
) -> StuckMonitor:
    """Add a `diagrams.reference.StuckMonitor` named ``"monitor"`` watching ``reference``'s
    status and ``robot``'s arm state every ``control_period`` s. Returns it."""
    monitor = builder.AddSystem(StuckMonitor(len(robot.panda.joints), control_period))
    monitor.set_name("monitor")
    builder.Connect(reference.GetOutputPort("status"), monitor.GetInputPort("reference_status"))
    builder.Connect(robot.state_output_port(), monitor.GetInputPort("robot_state"))
    return monitor


def add_controller(
    builder: DiagramBuilder,
    controller: str,
    robot: PandaPlant,
    desired_state,
    arm: PandaPlant,
    gains: tuple[np.ndarray, np.ndarray],
) -> Diagram | None:
    """Make ``robot`` track ``desired_state`` (an output port of the arm's ``[q; v]``, 14: the
    joint reference's). ``"inverse_dynamics"``: add `computed_torque_controller` on ``arm``'s
    plant (`make_arm_plant`) with ``gains = (kp, kd)``, named ``"controller"``, between the
    arm state and the actuation, and return it. ``"pd"``: the desired state goes to the
    plant's own PD (`add_panda_plant`) and the actuation is zero; returns None."""
    mi = robot.panda.model_instance
    plant = robot.plant
    if controller == "pd":
        builder.Connect(desired_state, plant.get_desired_state_input_port(mi))
        zero = builder.AddSystem(ConstantVectorSource(np.zeros(len(robot.panda.joints))))
        builder.Connect(zero.get_output_port(), plant.get_actuation_input_port(mi))
        return None
    kp, kd = gains
    idc = builder.AddSystem(computed_torque_controller(arm.plant, kp, kd))
    idc.set_name("controller")
    builder.Connect(robot.state_output_port(), idc.GetInputPort("estimated_state"))
    builder.Connect(desired_state, idc.GetInputPort("desired_state"))
    builder.Connect(idc.GetOutputPort("control"), plant.get_actuation_input_port(mi))
    return idc


def add_disturbance(
    builder: DiagramBuilder, robot: PandaPlant, pulse: WrenchPulse
) -> SpatialForcePulse:
    """Add ``pulse`` on its body of the arm as a `SpatialForcePulse` named ``"disturbance"``
    into ``robot``'s applied-spatial-force port. Returns it."""
    body = robot.plant.GetBodyByName(pulse.body, robot.panda.model_instance)
    system = builder.AddSystem(SpatialForcePulse(pulse, body.index()))
    system.set_name("disturbance")
    builder.Connect(system.get_output_port(), robot.plant.get_applied_spatial_force_input_port())
    return system


@dataclass(frozen=True, eq=False)
class Loggers:
    """What `add_loggers` added (`VectorLogSink`s): ``state`` (the arm's ``[q; v]``, 14),
    ``pose`` (TCP ``[p, q]``, 7), ``V`` (1) and ``error`` (the goal error, 2), both None
    without ``log_snmode``, and ``rejected`` (rejected measurements, 1)."""

    state: object
    pose: object
    V: object | None
    error: object | None
    rejected: object


def add_loggers(
    builder: DiagramBuilder,
    robot: PandaPlant,
    tcp: FramePose,
    snmode: SNMODESystem,
    period: float,
    *,
    log_snmode: bool = True,
) -> Loggers:
    """Add the loop's loggers, each sampling every ``period`` s and named as `ClosedLoop`'s
    fields (``state_logger``, ...): ``robot``'s arm state, ``tcp``'s ``pose``, ``snmode``'s
    ``V`` and goal error (with ``log_snmode``) and its rejected-measurement count."""
    state = LogVectorOutput(robot.state_output_port(), builder, period)
    pose = LogVectorOutput(tcp.GetOutputPort("pose"), builder, period)
    V = error = None
    if log_snmode:
        V = LogVectorOutput(snmode.get_V_output_port(), builder, period)
        error = LogVectorOutput(snmode.get_goal_error_output_port(), builder, period)
    rejected = LogVectorOutput(snmode.get_rejected_count_output_port(), builder, period)
    for logger, name in (
        (state, "state_logger"),
        (pose, "pose_logger"),
        (V, "V_logger"),
        (error, "error_logger"),
        (rejected, "rejected_logger"),
    ):
        if logger is not None:
            logger.set_name(name)
    return Loggers(state, pose, V, error, rejected)


def add_visualizer(
    builder: DiagramBuilder, scene_graph: SceneGraph, meshcat: Meshcat, publish_period: float
) -> MeshcatVisualizer:
    """Add a `MeshcatVisualizer` of ``scene_graph``'s illustration geometry in ``meshcat``,
    publishing every ``publish_period`` s. Returns it."""
    params = MeshcatVisualizerParams()
    params.role = Role.kIllustration
    params.publish_period = float(publish_period)
    return MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)


#: kg, the shelving scene's book (a hardcover of its size); the controllers' model lacks it
BOOK_MASS = 0.5
#: radius (m) of the solid sphere that stands for an unmodelled payload (`add_payload`)
PAYLOAD_RADIUS = 0.03


def add_payload(plant: MultibodyPlant, panda: PandaModel, mass: float) -> None:
    """Weld an unmodelled payload to the hand of ``plant`` (not finalized): a solid sphere of
    ``mass`` kg and radius `PAYLOAD_RADIUS` centred at the tool centre point. Only the
    simulated plant carries it; the controllers' models of the arm do not."""
    from pydrake.multibody.tree import SpatialInertia

    check_payload(mass)
    body = plant.AddRigidBody(
        "payload",
        panda.model_instance,
        SpatialInertia.SolidSphereWithMass(float(mass), PAYLOAD_RADIUS),
    )
    plant.WeldFrames(panda.ee_frame, body.body_frame(), RigidTransform())


def _remove_proximity(plant: MultibodyPlant, scene_graph, model_instance) -> None:
    """Take the proximity role from the collision geometry of ``model_instance``'s bodies
    (plant not finalized): it is then drawn but never touches anything."""
    source = plant.get_source_id()
    for index in plant.GetBodyIndices(model_instance):
        for g in plant.GetCollisionGeometriesForBody(plant.get_body(index)):
            scene_graph.RemoveRole(source, g, Role.kProximity)


def controller_gains(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """The controller's ``(kp, kd)``, 7 each: ``scenario.gains`` (checked there) broadcast per
    joint, or the defaults of ``scenario.controller`` (`ID_KP`, `ID_KD` or `PD_KP`, `PD_KD`)."""
    gains = scenario.gains
    if gains is None:
        gains = (PD_KP, PD_KD) if scenario.controller == "pd" else (ID_KP, ID_KD)
    kp, kd = (np.broadcast_to(np.asarray(g, dtype=np.float64), (7,)).copy() for g in gains)
    return kp, kd
