"""The closed loop: the Panda in a discrete `MultibodyPlant`, driven by an sNMODE through Drake's
differential inverse kinematics into a joint reference with a position memory.

    loop = build_closed_loop("motion.npz", scene="shelving")
    simulator = Simulator(loop.diagram)
    loop.set_initial_positions(simulator.get_mutable_context(), q0)
    simulator.Initialize()
    simulator.AdvanceTo(5.0)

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
(book frame = TCP frame) and massless. Scene geometry is illustration only unless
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
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.math import RigidTransform, RotationMatrix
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
from snmode_drake.runtime import Model, load_model
from systems.snmode_system import (
    SUPPORTED_MANIFOLDS,
    AddSNMODESystem,
    SNMODESystem,
    rotation_to_quaternion,
)

SCENES = ("empty", "shelving")
#: the arm's collision geometry (`build_closed_loop`)
COLLISIONS = ("none", "primitive", "mesh")
CONTROLLERS = ("inverse_dynamics", "pd")
#: plant step (s): 1 kHz
TIME_STEP = 1e-3
#: control period (s): the sNMODE's Euler step and the IK integrator's step
CONTROL_PERIOD = 0.02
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


@dataclass(frozen=True)
class WrenchPulse:
    """A constant wrench on a body of the arm for ``duration`` seconds from ``start``.

    Attributes:
        force_W: N, ``(3,)``, in the world frame.
        torque_W: N m, ``(3,)``, in the world frame, about the application point.
        start, duration: s.
        body: name of the arm's body (default the hand).
        p_BoBq_B: m, application point in the body frame.
    """

    force_W: tuple[float, float, float]
    torque_W: tuple[float, float, float] = (0.0, 0.0, 0.0)
    start: float = 1.0
    duration: float = 0.1
    body: str = "panda_hand"
    p_BoBq_B: tuple[float, float, float] = (0.0, 0.0, 0.0)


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


class FramePose(LeafSystem):
    """The pose of a frame from a plant's body poses.

    Ports: input ``body_poses``; output ``X_WE`` (abstract ``RigidTransform``) and ``pose``
    (vector 7, ``[p (m), q wxyz]``, the quaternion flipped into the hemisphere of
    ``q_reference``, so a log is sign-continuous). With ``nan_window = (t0, t1)`` the ``X_WE``
    output is NaN for ``t0 <= t < t1`` (a measurement fault for whoever reads it, for tests of
    the safe hold; it then also depends on time); ``pose`` always gives the true pose.
    """

    def __init__(
        self,
        body_index,
        X_BE: RigidTransform,
        q_reference: Sequence[float] = (1.0, 0.0, 0.0, 0.0),
        nan_window: tuple[float, float] | None = None,
    ):
        super().__init__()
        self._body = int(body_index)
        self._X_BE = X_BE
        self._M_BE = X_BE.GetAsMatrix4()
        self._q_ref = np.asarray(q_reference, dtype=np.float64)
        self._q_ref_t = tuple(float(v) for v in self._q_ref)
        self._nan = None if nan_window is None else (float(nan_window[0]), float(nan_window[1]))
        self._poses = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()])
        )
        deps = {self._poses.ticket()}
        self.DeclareAbstractOutputPort(
            "X_WE",
            lambda: AbstractValue.Make(RigidTransform()),
            self._calc_X,
            prerequisites_of_calc=deps if self._nan is None else deps | {self.time_ticket()},
        )
        self.DeclareVectorOutputPort("pose", 7, self._calc_pose, prerequisites_of_calc=deps)

    def _faulty(self, context) -> bool:
        return self._nan is not None and self._nan[0] <= context.get_time() < self._nan[1]

    def _X(self, context) -> RigidTransform:
        return self._poses.Eval(context)[self._body].multiply(self._X_BE)

    def _calc_X(self, context, output):
        if self._faulty(context):
            output.set_value(RigidTransform(RotationMatrix(), np.full(3, np.nan)))
        else:
            output.set_value(self._X(context))

    def _calc_pose(self, context, output):
        M = (self._poses.Eval(context)[self._body].GetAsMatrix4() @ self._M_BE).tolist()
        (r00, r01, r02, px), (r10, r11, r12, py), (r20, r21, r22, pz), _ = M
        q = rotation_to_quaternion((r00, r01, r02, r10, r11, r12, r20, r21, r22))
        if q is None:  # a non-finite (diverged) plant state
            output.SetFromVector(np.full(7, np.nan))
            return
        qw, qx, qy, qz = q
        rw, rx, ry, rz = self._q_ref_t
        if qw * rw + qx * rx + qy * ry + qz * rz < 0:
            qw, qx, qy, qz = -qw, -qx, -qy, -qz
        output.SetFromVector(np.array((px, py, pz, qw, qx, qy, qz)))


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
      keyword arguments it was built with);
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
    *,
    scene: str = "empty",
    controller: str = "inverse_dynamics",
    control_period: float = CONTROL_PERIOD,
    time_step: float = TIME_STEP,
    speed: float = 1.0,
    position_scale: float = 1.0,
    gains: tuple[Sequence[float] | float, Sequence[float] | float] | None = None,
    limits: ReferenceLimits | None = None,
    collision: str = "none",
    scene_collision: bool = False,
    log_period: float | None = None,
    log_snmode: bool = True,
    disturbance: WrenchPulse | None = None,
    measurement_fault: tuple[float, float] | None = None,
    meshcat: Meshcat | None = None,
    publish_period: float = 1 / 32,
    cache: str | os.PathLike | None = None,
    payload: float = 0.0,
) -> ClosedLoop:
    """Build the closed loop (module docstring) and return its `ClosedLoop` handles.

    Args:
        model: a runtime `Model` or a model file (``R3xS3`` or ``S3``; `as_model`).
        scene: ``"empty"`` or ``"shelving"``.
        controller: ``"inverse_dynamics"`` (default) or ``"pd"`` (module docstring).
        control_period: s, the sNMODE's step and the reference's update period.
        time_step: s, the plant's discrete step (1 ms).
        speed, position_scale: passed to `SNMODESystem`.
        gains: ``(kp, kd)``, a number or 7 per joint: 1/s^2 and 1/s for inverse dynamics
            (default `ID_KP`, `ID_KD`), N m/rad and N m s/rad for ``"pd"`` (`PD_KP`, `PD_KD`).
        limits: `diagrams.reference.ReferenceLimits` (default ``ReferenceLimits()``).
        collision: the Panda's collision geometry: ``"none"`` (default: no contact is
            simulated, the arm's links only move), ``"primitive"`` (spheres and cylinders) or
            ``"mesh"`` (convex meshes).
        scene_collision: register the scene's boxes and the book as proximity geometry too.
            The plant gets a `SceneGraph` only when there is geometry to use: ``meshcat``,
            the shelving scene, ``scene_collision`` or arm collision; otherwise the loop has
            none (``scene_graph`` None), which spares the plant its geometry queries.
        log_period: s, the loggers' period (default ``control_period``).
        log_snmode: log the sNMODE's ``V`` and goal error in the diagram. The field is not
            evaluated again for them (the system caches its evaluation per measured pose), but
            each sample of ``V`` costs one batch evaluation of ``V`` (~0.1 ms);
            `diagrams.rollout` turns this off and evaluates ``V`` in one batch from the logged
            TCP poses.
        disturbance: a `WrenchPulse` applied through the plant's applied-spatial-force port.
        measurement_fault: ``(t0, t1)``: the sNMODE then reads the TCP pose from
            `FramePose` and sees NaN during ``[t0, t1)`` (it holds; see `SNMODESystem`).
        meshcat: add a `MeshcatVisualizer` (illustration role) publishing every
            ``publish_period`` s.
        cache: root of the converted Panda cache (`diagrams.panda.panda_cache`).
        payload: kg, an unmodelled mass at the hand (`add_payload`; 0: none).

    Raises ValueError for unknown options and models it cannot drive.
    """
    model = as_model(model)
    if scene not in SCENES:
        raise ValueError(f"scene must be one of {', '.join(SCENES)}, got {scene!r}")
    if controller not in CONTROLLERS:
        raise ValueError(f"controller must be one of {', '.join(CONTROLLERS)}, got {controller!r}")
    if collision not in COLLISIONS:
        raise ValueError(f"collision must be one of {', '.join(COLLISIONS)}, got {collision!r}")
    for name, v in (("control_period", control_period), ("time_step", time_step)):
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
    ratio = control_period / time_step
    if abs(ratio - round(ratio)) > 1e-9 * ratio:
        raise ValueError(
            f"control_period ({control_period:g} s) must be a whole number of plant steps "
            f"({time_step:g} s)"
        )
    log_period = control_period if log_period is None else float(log_period)
    if not (math.isfinite(log_period) and log_period > 0):
        raise ValueError(f"log_period must be a finite number > 0, got {log_period!r}")
    if measurement_fault is not None:
        t0, t1 = (float(t) for t in measurement_fault)
        if not (math.isfinite(t0) and math.isfinite(t1) and 0 <= t0 < t1):
            raise ValueError(f"measurement_fault must be (t0, t1) with 0 <= t0 < t1, got {t0, t1}")
    limits = ReferenceLimits() if limits is None else limits
    options = {
        "scene": scene,
        "controller": controller,
        "control_period": float(control_period),
        "time_step": float(time_step),
        "speed": float(speed),
        "position_scale": float(position_scale),
        "collision": collision,
        "scene_collision": bool(scene_collision),
        "payload": float(payload),
    }

    builder = DiagramBuilder()
    geometry = meshcat is not None or scene != "empty" or scene_collision or collision != "none"
    if geometry:
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, float(time_step))
    else:  # nothing to draw or touch: no SceneGraph, no geometry queries at every step
        plant, scene_graph = builder.AddSystem(MultibodyPlant(float(time_step))), None
    plant.set_name("plant")
    use_pd = controller == "pd"
    kp, kd = _gains(gains, use_pd)
    panda = add_panda(
        plant,
        scene_graph,
        collision="primitive" if collision == "none" else collision,
        pd_gains=(kp, kd) if use_pd else None,
        cache=cache,
    )
    mi = panda.model_instance
    if collision == "none" and scene_graph is not None:
        _remove_proximity(plant, scene_graph, mi)
    if check_payload(payload):
        add_payload(plant, panda, payload)
    scene_bodies: tuple[str, ...] = ()
    if scene == "shelving":
        scene_bodies = add_shelving_scene(plant, panda, collision=scene_collision)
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

    q_ref = model.x_e[-4:]
    ee_body = panda.ee_frame.body()
    X_BE = panda.ee_frame.GetFixedPoseInBodyFrame()
    tcp = builder.AddSystem(FramePose(ee_body.index(), X_BE, q_ref, measurement_fault))
    tcp.set_name("tcp_pose")
    builder.Connect(plant.get_body_poses_output_port(), tcp.get_input_port())
    snmode_options = dict(control_period=control_period, speed=speed, position_scale=position_scale)
    if measurement_fault is None:
        motion = AddSNMODESystem(builder, model, plant, panda.ee_frame, **snmode_options)
    else:
        # the sNMODE reads the (faulty) pose from FramePose instead of the body poses
        motion = builder.AddSystem(SNMODESystem(model, **snmode_options))
        motion.set_name("snmode")
        builder.Connect(tcp.GetOutputPort("X_WE"), motion.get_pose_input_port())

    n = len(panda.joints)
    # the known arm alone: the reference's kinematics and the computed torque's dynamics
    arm_plant = MultibodyPlant(0.0)
    arm = add_panda(arm_plant, collision="primitive", cache=cache)
    arm_plant.Finalize()
    if use_pd and limits.compensation == "observer":  # it models computed-torque tracking
        limits = dataclasses.replace(limits, compensation="integral")
    desired = builder.AddSystem(
        JointReference(
            arm_plant,
            arm.ee_frame,
            arm,
            control_period,
            limits,
            tracking_gains=None if use_pd else (kp, kd),
        )
    )
    desired.set_name("reference")
    builder.Connect(plant.get_state_output_port(mi), desired.GetInputPort("robot_state"))
    builder.Connect(motion.get_V_WE_desired_output_port(), desired.GetInputPort("V_WE_desired"))
    builder.Connect(
        motion.get_has_desired_pose_output_port(), desired.GetInputPort("has_desired_pose")
    )

    monitor = builder.AddSystem(StuckMonitor(n, control_period))
    monitor.set_name("monitor")
    builder.Connect(desired.GetOutputPort("status"), monitor.GetInputPort("reference_status"))
    builder.Connect(plant.get_state_output_port(mi), monitor.GetInputPort("robot_state"))

    idc = controller_plant = None
    if use_pd:
        builder.Connect(
            desired.GetOutputPort("desired_state"), plant.get_desired_state_input_port(mi)
        )
        zero = builder.AddSystem(ConstantVectorSource(np.zeros(n)))
        builder.Connect(zero.get_output_port(), plant.get_actuation_input_port(mi))
    else:
        controller_plant = arm_plant
        idc = builder.AddSystem(computed_torque_controller(controller_plant, kp, kd))
        idc.set_name("controller")
        builder.Connect(plant.get_state_output_port(mi), idc.GetInputPort("estimated_state"))
        builder.Connect(desired.GetOutputPort("desired_state"), idc.GetInputPort("desired_state"))
        builder.Connect(idc.GetOutputPort("control"), plant.get_actuation_input_port(mi))

    pulse = None
    if disturbance is not None:
        body = plant.GetBodyByName(disturbance.body, mi)
        pulse = builder.AddSystem(SpatialForcePulse(disturbance, body.index()))
        pulse.set_name("disturbance")
        builder.Connect(pulse.get_output_port(), plant.get_applied_spatial_force_input_port())

    state_log = LogVectorOutput(plant.get_state_output_port(mi), builder, log_period)
    pose_log = LogVectorOutput(tcp.GetOutputPort("pose"), builder, log_period)
    V_log = error_log = None
    if log_snmode:
        V_log = LogVectorOutput(motion.get_V_output_port(), builder, log_period)
        error_log = LogVectorOutput(motion.get_goal_error_output_port(), builder, log_period)
    rejected_log = LogVectorOutput(motion.get_rejected_count_output_port(), builder, log_period)
    for logger, name in (
        (state_log, "state_logger"),
        (pose_log, "pose_logger"),
        (V_log, "V_logger"),
        (error_log, "error_logger"),
        (rejected_log, "rejected_logger"),
    ):
        if logger is not None:
            logger.set_name(name)

    visualizer = None
    if meshcat is not None:
        params = MeshcatVisualizerParams()
        params.role = Role.kIllustration
        params.publish_period = float(publish_period)
        visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)

    diagram = builder.Build()
    diagram.set_name("snmode_closed_loop")
    return ClosedLoop(
        diagram=diagram,
        plant=plant,
        scene_graph=scene_graph,
        panda=panda,
        model=model,
        snmode=motion,
        reference=desired,
        monitor=monitor,
        controller=idc,
        controller_plant=controller_plant,
        tcp_pose=tcp,
        state_logger=state_log,
        pose_logger=pose_log,
        V_logger=V_log,
        error_logger=error_log,
        rejected_logger=rejected_log,
        disturbance=pulse,
        meshcat=meshcat,
        visualizer=visualizer,
        scene=scene,
        scene_bodies=scene_bodies,
        control_period=float(control_period),
        time_step=float(time_step),
        log_period=log_period,
        limits=limits,
        options=options,
        fk_context=plant.CreateDefaultContext(),
    )


#: kg, the shelving scene's book (a hardcover of its size); the controllers' model lacks it
BOOK_MASS = 0.5
#: kg, the most `add_payload` takes: the Panda's rated payload
MAX_PAYLOAD = 3.0
#: radius (m) of the solid sphere that stands for an unmodelled payload (`add_payload`)
PAYLOAD_RADIUS = 0.03


def check_payload(mass) -> float:
    """``mass`` as a float if it is a payload the loop takes (0 .. `MAX_PAYLOAD` kg), else
    ValueError naming it."""
    if (
        isinstance(mass, bool)
        or not isinstance(mass, int | float)
        or not (math.isfinite(mass) and 0 <= mass <= MAX_PAYLOAD)
    ):
        raise ValueError(
            f"payload must be a mass in 0..{MAX_PAYLOAD:g} kg (the Panda's rated payload), "
            f"got {mass!r}"
        )
    return float(mass)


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


def _gains(gains, use_pd: bool) -> tuple[np.ndarray, np.ndarray]:
    if gains is None:
        gains = (PD_KP, PD_KD) if use_pd else (ID_KP, ID_KD)
    out = []
    for name, g in zip(("kp", "kd"), gains, strict=True):
        a = np.broadcast_to(np.asarray(g, dtype=np.float64), (7,)).copy()
        if not (np.all(np.isfinite(a)) and np.all(a >= 0)):
            raise ValueError(f"gains: {name} must be finite and >= 0, got {g!r}")
        out.append(a)
    return out[0], out[1]
