"""The sNMODE as a Drake ``LeafSystem``: measured end-effector pose in, commanded motion out.

    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=1e-3)
    ...
    motion = AddSNMODESystem(builder, "motion.npz", plant, plant.GetFrameByName("panda_hand"))
    builder.Connect(motion.get_X_WE_desired_output_port(), diff_ik.GetInputPort("X_AE_desired"))

The model is the numpy runtime (`snmode_drake.runtime.Model`): no torch here.

Conventions (DESIGN.md §2):

- A model point is ``[p, q]`` on ``R^3 x S^3`` (``p`` in model units, ``position_scale`` of them
  per metre; ``q`` a unit quaternion ``[w, x, y, z]``), or ``q`` alone on ``S^3``, expressed in
  the world frame W (the robot base frame when the robot is welded at the origin). ``q`` is the
  orientation of E in W, i.e. ``R_WE = R(q)``.
- The model's field ``f(x)`` is a tangent vector at ``x``: ``[v, u]`` with ``v`` the velocity of
  ``p`` (model units per model time unit) and ``u = dq/dt``, a 4-vector orthogonal to ``q``.
- Angular velocity. From ``q' = 1/2 w_W (x) q`` (world frame) ``= 1/2 q (x) w_E`` (body frame),
  with ``(x)`` the Hamilton product and ``w`` a pure quaternion:
  ``w_W = 2 Im(u (x) conj(q))`` and ``w_E = 2 Im(conj(q) (x) u)`` (both real parts are
  ``<q, u> = 0``). The sphere's geodesic ``exp_q(t u) = q (x) Exp(t a)`` with
  ``a = Im(conj(q) (x) u)`` is a rotation at the constant angular velocity ``w_E = 2 a`` (and
  ``w_W = R(q) w_E``, also constant), so the desired pose ``exp_x(dt f(x))`` is exactly the
  measured pose moved for ``dt`` at the commanded spatial velocity. Verified numerically in
  ``tests/systems/test_snmode_system.py`` against Drake's ``RotationMatrix`` / ``AngleAxis``.
- Drake orders spatial velocities ``[w; v]``; ``V_WE_desired`` is ``[w_W; v_W]`` (rad/s, m/s),
  the spatial velocity of E in W expressed in W, as ``DoDifferentialInverseKinematics`` takes it.
- Double cover: Drake's ``RotationMatrix.ToQuaternion()`` returns ``w >= 0``, and ``q`` and
  ``-q`` are one rotation but two points of S^3 where the field differs. The sign is chosen
  once, at initialisation, in the hemisphere of the model's goal (``<q, q_e> >= 0``); from
  then on each measurement takes the sign nearer the last one evaluated at an update
  (``<q, q_last> >= 0``), so the model sees the measured orientations as the continuous path
  on S^3 they are, also where that path leaves the goal's hemisphere (a start about 180 deg
  from the goal: a flip to the goal's side at every tick would jump by 180 deg on S^3 there,
  and ``V`` with it). The desired pose is a ``RigidTransform``, where the sign does not matter.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import LeafSystem, ValueProducer

from snmode_drake.checks import check_positive
from snmode_drake.quaternion import quat_mul
from snmode_drake.runtime import Model, load_model

#: the manifolds a model may have: position and orientation (``R3xS3``), orientation alone (``S3``).
SUPPORTED_MANIFOLDS = ("R3xS3", "S3")
POSE_INPUTS = ("X_WE", "body_poses")
#: max |R R^T - I| of a measured rotation matrix; beyond it (or with det R < 0) the measurement
#: is rejected. Drake's own ``RotationMatrix.IsValid()`` allows only 128 eps.
ROTATION_TOLERANCE = 1e-6

_CONJ = np.array([1.0, -1.0, -1.0, -1.0])


def angular_velocity_world(q: np.ndarray, u: np.ndarray) -> np.ndarray:
    """World-frame angular velocity ``w_W = 2 Im(u (x) conj(q))`` (rad per time unit) of a unit
    quaternion ``q (..., 4)`` ``[w, x, y, z]`` moving at ``dq/dt = u (..., 4)``, ``u`` orthogonal
    to ``q`` (a tangent vector of S^3). Returns ``(..., 3)``."""
    return 2.0 * quat_mul(u, q * _CONJ)[..., 1:]


def angular_velocity_body(q: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Body-frame angular velocity ``w_E = 2 Im(conj(q) (x) u)`` (see `angular_velocity_world`)."""
    return 2.0 * quat_mul(q * _CONJ, u)[..., 1:]


@dataclass(frozen=True)
class MotionCommand:
    """What `SNMODESystem` commands for one measured pose.

    Attributes:
        accepted: False when the measurement was rejected (non-finite, not a rotation); then
            the velocity is zero and the desired pose is the last accepted one.
        V_WE: ``(6,)`` ``[w_W; v_W]`` (rad/s, m/s).
        p_des: ``(3,)`` desired position (m, world frame).
        q_des: ``(4,)`` desired orientation ``[w, x, y, z]`` (in the model's hemisphere).
        goal_error: ``(2,)`` ``[position error (m), rotation angle (rad)]`` to the goal; NaN
            when rejected.
        x: the model point evaluated (aligned), or None when rejected.
    """

    accepted: bool
    V_WE: np.ndarray
    p_des: np.ndarray
    q_des: np.ndarray
    goal_error: np.ndarray
    x: np.ndarray | None = None


class _Evaluation:
    """The cache value of `SNMODESystem`: what one measured pose gives, independent of the
    system's state (so the system's own updates never invalidate it).

    ``accepted`` False: the measurement was rejected (then only ``accepted`` is meaningful).
    Otherwise ``x`` the aligned model point, ``V_WE`` ``(6,)``, ``p`` the measured position (m,
    3 floats), ``p_next`` the Euler step's position (m; the measured one for S3), ``q_next`` the
    Euler step's unit quaternion (4 floats), ``angle`` the rotation angle to the goal (rad)."""

    __slots__ = ("accepted", "x", "V_WE", "p", "p_next", "q_next", "angle")

    def __init__(self, accepted, x=None, V_WE=None, p=None, p_next=None, q_next=None, angle=None):
        self.accepted = accepted
        self.x = x
        self.V_WE = V_WE
        self.p = p
        self.p_next = p_next
        self.q_next = q_next
        self.angle = angle


_REJECTED = _Evaluation(False)


def rotation_to_quaternion(R) -> tuple[float, float, float, float] | None:
    """The unit quaternion ``(w, x, y, z)``, ``w >= 0``, of a rotation matrix given as 9 floats
    row by row, as Drake's ``RotationMatrix.ToQuaternion()`` computes it (to rounding); None
    when the matrix is not a rotation (non-finite, off orthonormal by more than
    `ROTATION_TOLERANCE`, or a reflection). Plain float arithmetic: a few microseconds."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R
    if not math.isfinite(r00 + r01 + r02 + r10 + r11 + r12 + r20 + r21 + r22):
        return None
    # R R^T - I, its six distinct entries
    tol = ROTATION_TOLERANCE
    if (
        abs(r00 * r00 + r01 * r01 + r02 * r02 - 1.0) > tol
        or abs(r10 * r10 + r11 * r11 + r12 * r12 - 1.0) > tol
        or abs(r20 * r20 + r21 * r21 + r22 * r22 - 1.0) > tol
        or abs(r00 * r10 + r01 * r11 + r02 * r12) > tol
        or abs(r00 * r20 + r01 * r21 + r02 * r22) > tol
        or abs(r10 * r20 + r11 * r21 + r12 * r22) > tol
    ):
        return None
    det = (
        r00 * (r11 * r22 - r12 * r21)
        - r01 * (r10 * r22 - r12 * r20)
        + r02 * (r10 * r21 - r11 * r20)
    )
    if det < 0:
        return None
    # Shepperd's choice of the largest of 1 + trace and the diagonal (as Eigen and Drake)
    tr = r00 + r11 + r22
    if tr >= r00 and tr >= r11 and tr >= r22:
        w, x, y, z = 1.0 + tr, r21 - r12, r02 - r20, r10 - r01
    elif r00 >= r11 and r00 >= r22:
        w, x, y, z = r21 - r12, 1.0 - (tr - 2.0 * r00), r10 + r01, r02 + r20
    elif r11 >= r22:
        w, x, y, z = r02 - r20, r10 + r01, 1.0 - (tr - 2.0 * r11), r21 + r12
    else:
        w, x, y, z = r10 - r01, r02 + r20, r21 + r12, 1.0 - (tr - 2.0 * r22)
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if w < 0:
        n = -n
    return w / n, x / n, y / n, z / n


class SNMODESystem(LeafSystem):
    """Maps the measured end-effector pose to the sNMODE's commanded motion.

    For the measured pose ``X_WE`` the system makes the model point ``x`` (positions times
    ``position_scale``, quaternion sign continuous along the motion: module docstring),
    evaluates ``f(x)`` (`Model.f_single`: compiled where numba is installed) and outputs

    - ``V_WE_desired = speed * [w_W; v_W / position_scale]`` from ``f(x)`` (module docstring),
    - ``X_WE_desired = exp_x(speed * control_period * f(x))``, one Euler step on the manifold
      (sphere exponential on ``q``, ``p + dt v`` on the position), in metres,
    - ``V(x)`` and the goal error, for logging, and ``has_desired_pose``.

    Outputs are computed from the current input (direct feedthrough), not sampled into state.
    The reason is the consumer: ``DifferentialInverseKinematicsIntegrator`` is itself a discrete
    system that samples ``X_WE_desired`` at its updates. Fed directly, it commands
    ``exp_x(dt f(x))`` at the pose ``x`` it measures now and the robot makes exactly one Euler
    step per period. A sample-and-hold copy here would add a period of delay: the measured pose
    would then be two periods behind the pose commanded from it, and the motion would play at
    half speed. Give the integrator the time step ``control_period``. The IK integrator's
    output is its state, so plant -> this system -> IK -> plant has no algebraic loop; the
    ports declare their prerequisites, so no symbolic conversion is needed to find that out.

    Cost. ``f`` is evaluated once per new measured pose, into a cache entry that depends on the
    pose input only: the system's own updates do not invalidate it, so reading every output
    (and logging ``V`` or the goal error at the update times) evaluates ``f`` once per tick.
    Everything around ``f`` is plain float arithmetic (no `RigidTransform` arithmetic, no
    manifold calls).

    State, set at initialisation (``Simulator.Initialize()``) and updated every
    ``control_period`` seconds from t = 0 (offset 0, as the IK integrator's and the plant's
    periodic events, so their ticks fall on the same floating-point times and the simulator
    takes no extra steps between them): the last accepted desired pose, whether there is one,
    the held position of an S3 model, the quaternion the next measurement's sign is chosen
    against (the goal's until initialisation), and the number of rejected measurements. The
    initialisation event only seeds the state; rejected measurements are counted by the
    periodic updates, once per tick (t = 0 included).

    Time and units: the model's field is per model time unit; ``speed`` multiplies it (the
    motion plays ``speed`` times faster; 1: the model's time unit is the second). Model
    positions are in units of ``1 / position_scale`` metres (1: metres, as the project's
    datasets; 100 for a model trained on centimetres).

    An ``S3`` model (orientation only) commands the orientation; the position is held at
    ``hold_position`` (metres, world frame) or, when None, at the first position accepted at
    an update (initialisation included; the measured position itself in a context never
    updated); ``v_W`` is 0.

    A measurement that is non-finite, or whose rotation matrix is not a rotation (off
    orthonormal by more than `ROTATION_TOLERANCE`, or a reflection), is rejected: zero velocity,
    the desired pose stays the last accepted one (sampled at the updates), ``V`` and the goal
    error are NaN, and each periodic update that samples such a measurement adds one to
    ``rejected_count``. Before any accepted measurement there is no desired pose to hold:
    ``has_desired_pose`` is 0 and ``X_WE_desired`` is the model's goal (for S3 at
    ``hold_position``, else the origin), which is not a pose to drive to. Whoever follows
    ``X_WE_desired`` must hold the robot where it is while ``has_desired_pose`` is 0; the
    closed loop of `diagrams.builder` does (its `diagrams.reference.JointReference` holds).

    Ports:

    - input ``X_WE`` (abstract ``RigidTransform``) when ``pose_input="X_WE"``, or ``body_poses``
      (abstract ``list[RigidTransform]``, `MultibodyPlant.get_body_poses_output_port`) with
      ``pose_input="body_poses"``: then ``X_WE = body_poses[body_index] * X_BE``.
    - output ``X_WE_desired`` (abstract ``RigidTransform``): the next desired pose.
    - output ``V_WE_desired`` (vector, 6): ``[w_W; v_W]``, rad/s and m/s.
    - output ``V`` (vector, 1): the Lyapunov function at the measured point (model units;
      evaluated only when this port is read, ~0.1 ms).
    - output ``goal_error`` (vector, 2): ``[position error (m), rotation angle (rad)]`` from the
      measured pose to the goal (to the held position for S3); the angle is ``2 d_S3(q, q_e)``.
    - output ``has_desired_pose`` (vector, 1): 1 when ``X_WE_desired`` comes from an accepted
      measurement (the current one or an earlier one), 0 before any.
    - output ``rejected_count`` (vector, 1): rejected measurements sampled so far.
    """

    def __init__(
        self,
        model: Model | str | os.PathLike,
        *,
        control_period: float = 0.01,
        speed: float = 1.0,
        position_scale: float = 1.0,
        pose_input: str = "X_WE",
        body_index: BodyIndex | int | None = None,
        X_BE: RigidTransform | None = None,
        hold_position=None,
    ):
        """
        Args:
            model: a loaded `Model` or the path of a model file (`load_model`).
            control_period: seconds (> 0): the step of ``X_WE_desired`` and the update period.
            speed: time-scale factor applied to the field (> 0).
            position_scale: model position units per metre (> 0); ignored by S3 models.
            pose_input: ``"X_WE"`` (a pose input port) or ``"body_poses"`` (a plant's body
                poses, with ``body_index`` and optional ``X_BE``, the pose of E in that body).
            hold_position: S3 models only: the position (3, metres) to hold; None: the first
                one accepted (see the class docstring).

        Raises ValueError for a model on another manifold than ``R3xS3`` or ``S3`` and for
        invalid options, naming the problem.
        """
        super().__init__()
        if not isinstance(model, Model):
            model = load_model(model)
        name = model.manifold.name
        if name not in SUPPORTED_MANIFOLDS:
            raise ValueError(
                f"SNMODESystem: the model's manifold is {name!r}; this system drives one end "
                f"effector and supports {' and '.join(repr(s) for s in SUPPORTED_MANIFOLDS)} "
                "(position and orientation, or orientation only)"
            )
        for arg, v in (
            ("control_period", control_period),
            ("speed", speed),
            ("position_scale", position_scale),
        ):
            check_positive(f"SNMODESystem: {arg}", v)
        if pose_input not in POSE_INPUTS:
            raise ValueError(
                f"SNMODESystem: pose_input must be one of {POSE_INPUTS}, got {pose_input!r}"
            )
        if pose_input == "body_poses" and body_index is None:
            raise ValueError("SNMODESystem: pose_input='body_poses' needs a body_index")
        if pose_input == "X_WE" and (body_index is not None or X_BE is not None):
            raise ValueError(
                "SNMODESystem: body_index and X_BE apply to pose_input='body_poses' only"
            )
        self._orientation_only = name == "S3"
        if hold_position is not None:
            if not self._orientation_only:
                raise ValueError(
                    "SNMODESystem: hold_position applies to S3 (orientation-only) models only"
                )
            hold_position = np.asarray(hold_position, dtype=np.float64)
            if hold_position.shape != (3,) or not np.all(np.isfinite(hold_position)):
                raise ValueError(
                    f"SNMODESystem: hold_position must be 3 finite numbers (metres), got "
                    f"{hold_position!r}"
                )

        self.model = model
        self.control_period = float(control_period)
        self.speed = float(speed)
        self.position_scale = 1.0 if self._orientation_only else float(position_scale)
        self.pose_input = pose_input
        self._body_index = None if body_index is None else int(body_index)
        self._X_BE = X_BE
        self._M_BE = None if X_BE is None else X_BE.GetAsMatrix4()
        self._q_e = model.x_e[-4:].copy()
        self._q_e_t = tuple(float(v) for v in self._q_e)
        self._p_e = None if self._orientation_only else model.x_e[:3] / self.position_scale
        self._p_e_t = None if self._p_e is None else tuple(float(v) for v in self._p_e)
        self._zero6 = np.zeros(6)
        self._nan2 = np.full(2, np.nan)

        if pose_input == "X_WE":
            self._pose_port = self.DeclareAbstractInputPort(
                "X_WE", AbstractValue.Make(RigidTransform())
            )
        else:
            self._pose_port = self.DeclareAbstractInputPort(
                "body_poses", AbstractValue.Make([RigidTransform()])
            )

        p0 = np.zeros(3) if self._orientation_only else self._p_e
        if hold_position is not None:
            p0 = hold_position
        held = 0.0 if hold_position is None else 1.0
        self._last_desired = self.DeclareDiscreteState(np.concatenate([p0, self._q_e]))
        self._hold = self.DeclareDiscreteState(np.concatenate([[held], p0]))  # [held?, p (m)]
        self._has_desired = self.DeclareDiscreteState(1)
        self._rejected = self.DeclareDiscreteState(1)
        self._side = self.DeclareDiscreteState(self._q_e.copy())  # sign reference (module doc)
        self._memo = (None, None)  # (x, f(x)) of the last evaluation: f is a function of x
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        # offset 0, as the IK integrator and the plant: their ticks coincide exactly
        self.DeclarePeriodicDiscreteUpdateEvent(self.control_period, 0.0, self._update)

        self._eval_cache = self.DeclareCacheEntry(
            description="snmode evaluation of the measured pose",
            value_producer=ValueProducer(
                allocate=lambda: AbstractValue.Make(_REJECTED),
                calc=lambda context, value: value.set_value(self._evaluate(context)),
            ),
            prerequisites_of_calc={
                self._pose_port.ticket(),
                self.discrete_state_ticket(self._side),
            },
        )
        ev = self._eval_cache.ticket()
        last = self.discrete_state_ticket(self._last_desired)
        hold = self.discrete_state_ticket(self._hold)
        has = self.discrete_state_ticket(self._has_desired)
        self._X_des_port = self.DeclareAbstractOutputPort(
            "X_WE_desired",
            alloc=lambda: AbstractValue.Make(RigidTransform()),
            calc=self._calc_X_WE_desired,
            prerequisites_of_calc={ev, last, hold},
        )
        self._V_des_port = self.DeclareVectorOutputPort(
            "V_WE_desired", 6, self._calc_V_WE_desired, prerequisites_of_calc={ev}
        )
        self._V_port = self.DeclareVectorOutputPort(
            "V", 1, self._calc_V, prerequisites_of_calc={ev}
        )
        self._error_port = self.DeclareVectorOutputPort(
            "goal_error", 2, self._calc_goal_error, prerequisites_of_calc={ev, hold}
        )
        self._has_desired_port = self.DeclareVectorOutputPort(
            "has_desired_pose", 1, self._calc_has_desired, prerequisites_of_calc={ev, has}
        )
        self._rejected_port = self.DeclareStateOutputPort("rejected_count", self._rejected)

    # --- ports ----------------------------------------------------------------------------------
    def get_pose_input_port(self):
        """The measured pose: ``X_WE`` or ``body_poses`` (see the class docstring)."""
        return self._pose_port

    def get_X_WE_desired_output_port(self):
        return self._X_des_port

    def get_V_WE_desired_output_port(self):
        return self._V_des_port

    def get_V_output_port(self):
        return self._V_port

    def get_goal_error_output_port(self):
        return self._error_port

    def get_has_desired_pose_output_port(self):
        return self._has_desired_port

    def get_rejected_count_output_port(self):
        return self._rejected_port

    # --- evaluation -----------------------------------------------------------------------------
    def measured_pose(self, context) -> RigidTransform:
        """``X_WE`` from the input port (composed with ``X_BE`` for body poses)."""
        if self.pose_input == "X_WE":
            return self._pose_port.Eval(context)
        X_WB = self._pose_port.Eval(context)[self._body_index]
        return X_WB if self._X_BE is None else X_WB.multiply(self._X_BE)

    def model_point(self, X_WE: RigidTransform) -> np.ndarray:
        """The model point of a pose before `Model.prepare`: ``[position_scale * p, q]``, or
        ``q`` for S3, with ``q`` as Drake gives it (``w >= 0``)."""
        q = X_WE.rotation().ToQuaternion().wxyz()
        if self._orientation_only:
            return np.asarray(q, dtype=np.float64)
        return np.concatenate([self.position_scale * X_WE.translation(), q])

    def command(self, context) -> MotionCommand:
        """The `MotionCommand` for the pose at the input port (its evaluation is cached per
        input)."""
        e = self._eval_cache.Eval(context)
        if not e.accepted:
            last = context.get_discrete_state(self._last_desired).get_value()
            return MotionCommand(
                False, np.zeros(6), last[:3].copy(), last[3:].copy(), np.full(2, np.nan)
            )
        return MotionCommand(
            True,
            e.V_WE.copy(),
            np.array(self._p_desired(context, e)),
            np.array(e.q_next),
            self._goal_error(context, e),
            e.x.copy(),
        )

    def _measured_matrix(self, context) -> list:
        """The measured ``X_WE`` as its 4x4 matrix, rows as lists of floats."""
        if self.pose_input == "X_WE":
            return self._pose_port.Eval(context).GetAsMatrix4().tolist()
        M = self._pose_port.Eval(context)[self._body_index].GetAsMatrix4()
        if self._M_BE is not None:
            M = M @ self._M_BE
        return M.tolist()

    def _evaluate(self, context, side=None) -> _Evaluation:
        """One measured pose -> `_Evaluation` (plain float arithmetic around ``f``), its
        quaternion's sign chosen against ``side`` (default: the state's; module docstring)."""
        (r00, r01, r02, px), (r10, r11, r12, py), (r20, r21, r22, pz), _ = self._measured_matrix(
            context
        )
        if not math.isfinite(px + py + pz):
            return _REJECTED
        q = rotation_to_quaternion((r00, r01, r02, r10, r11, r12, r20, r21, r22))
        if q is None:
            return _REJECTED
        qw, qx, qy, qz = q
        if side is None:
            side = context.get_discrete_state(self._side).get_value()
        rw, rx, ry, rz = side.tolist() if isinstance(side, np.ndarray) else side
        if qw * rw + qx * rx + qy * ry + qz * rz < 0:  # on the side of the reference
            qw, qx, qy, qz = -qw, -qx, -qy, -qz
        ew, ex, ey, ez = self._q_e_t
        c = abs(qw * ew + qx * ex + qy * ey + qz * ez)
        s = self.position_scale
        if self._orientation_only:
            key = (qw, qx, qy, qz)
            x = np.array(key)
            uw, ux, uy, uz = self._f(key, x)
        else:
            key = (s * px, s * py, s * pz, qw, qx, qy, qz)
            x = np.array(key)
            vx, vy, vz, uw, ux, uy, uz = self._f(key, x)
        k, dt = self.speed, self.control_period
        uw, ux, uy, uz = k * uw, k * ux, k * uy, k * uz
        # w_W = 2 Im(u (x) conj(q))
        wx = 2.0 * (-uw * qx + ux * qw - uy * qz + uz * qy)
        wy = 2.0 * (-uw * qy + ux * qz + uy * qw - uz * qx)
        wz = 2.0 * (-uw * qz - ux * qy + uy * qx + uz * qw)
        # exp_q(dt u) on S^3 (as `Sphere.exp`: sin(n)/n finite at u = 0, renormalised)
        n = math.sqrt(dt * dt * (uw * uw + ux * ux + uy * uy + uz * uz) + 1e-300)
        cn, sn = math.cos(n), dt * math.sin(n) / n
        nw, nx, ny, nz = cn * qw + sn * uw, cn * qx + sn * ux, cn * qy + sn * uy, cn * qz + sn * uz
        m = math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
        q_next = (nw / m, nx / m, ny / m, nz / m)
        # rotation angle to the goal: 2 atan2(|Im(conj(q_e) q)|, |<q, q_e>|)
        iw = ew * qx - ex * qw - ey * qz + ez * qy
        jw = ew * qy + ex * qz - ey * qw - ez * qx
        kw = ew * qz - ex * qy + ey * qx - ez * qw
        angle = 2.0 * math.atan2(math.sqrt(iw * iw + jw * jw + kw * kw), c)
        p = (px, py, pz)
        if self._orientation_only:
            V_WE = np.array((wx, wy, wz, 0.0, 0.0, 0.0))
            return _Evaluation(True, x, V_WE, p, p, q_next, angle)
        vx, vy, vz = k * vx / s, k * vy / s, k * vz / s
        V_WE = np.array((wx, wy, wz, vx, vy, vz))
        p_next = (px + dt * vx, py + dt * vy, pz + dt * vz)
        return _Evaluation(True, x, V_WE, p, p_next, q_next, angle)

    def _f(self, key: tuple, x: np.ndarray) -> list:
        """``f(x)`` as floats, from the memo when ``x`` is the last point evaluated (a state
        update that leaves the sign as it was re-runs the cache's calculation, not ``f``)."""
        last, value = self._memo
        if last != key:
            value = self.model.f_single(x).tolist()
            self._memo = (key, value)
        return value

    def _p_desired(self, context, e: _Evaluation):
        if self._orientation_only:
            hold = context.get_discrete_state(self._hold).get_value()
            if hold[0]:
                return hold[1:].tolist()
        return e.p_next

    def _goal_error(self, context, e: _Evaluation) -> np.ndarray:
        if self._orientation_only:
            hold = context.get_discrete_state(self._hold).get_value()
            goal = hold[1:].tolist() if hold[0] else e.p
        else:
            goal = self._p_e_t
        d = math.dist(e.p, goal)
        return np.array((d, e.angle))

    def _store(self, context, discrete_state, count: bool, e: _Evaluation | None = None):
        e = self._eval_cache.Eval(context) if e is None else e
        if not e.accepted:
            if count:
                n = context.get_discrete_state(self._rejected).get_value()[0]
                discrete_state.get_mutable_vector(self._rejected).SetAtIndex(0, n + 1.0)
            return
        p_des = self._p_desired(context, e)
        discrete_state.get_mutable_vector(self._last_desired).SetFromVector(
            np.array((*p_des, *e.q_next))
        )
        discrete_state.get_mutable_vector(self._has_desired).SetAtIndex(0, 1.0)
        discrete_state.get_mutable_vector(self._side).SetFromVector(e.x[-4:])
        if self._orientation_only and not context.get_discrete_state(self._hold).get_value()[0]:
            discrete_state.get_mutable_vector(self._hold).SetFromVector(np.array((1.0, *p_des)))

    def _initialize(self, context, discrete_state):
        # the sign starts on the goal's side, whatever a reused context's state says
        discrete_state.get_mutable_vector(self._side).SetFromVector(self._q_e)
        self._store(context, discrete_state, count=False, e=self._evaluate(context, self._q_e_t))

    def _update(self, context, discrete_state):
        self._store(context, discrete_state, count=True)

    def _calc_X_WE_desired(self, context, output):
        e = self._eval_cache.Eval(context)
        if e.accepted:
            p, q = self._p_desired(context, e), e.q_next
        else:
            last = context.get_discrete_state(self._last_desired).get_value()
            p, q = last[:3], last[3:] / np.linalg.norm(last[3:])
        output.set_value(RigidTransform(Quaternion(np.array(q)), np.array(p)))

    def _calc_V_WE_desired(self, context, output):
        e = self._eval_cache.Eval(context)
        output.SetFromVector(e.V_WE if e.accepted else self._zero6)

    def _calc_V(self, context, output):
        e = self._eval_cache.Eval(context)
        output.SetAtIndex(0, float(self.model.V(e.x)) if e.accepted else math.nan)

    def _calc_goal_error(self, context, output):
        e = self._eval_cache.Eval(context)
        output.SetFromVector(self._goal_error(context, e) if e.accepted else self._nan2)

    def _calc_has_desired(self, context, output):
        e = self._eval_cache.Eval(context)
        has = e.accepted or context.get_discrete_state(self._has_desired).get_value()[0] > 0
        output.SetAtIndex(0, 1.0 if has else 0.0)


def AddSNMODESystem(
    builder, model, plant, frame_E, *, name: str = "snmode", **kwargs
) -> SNMODESystem:
    """Add an `SNMODESystem` named ``name`` to ``builder``, fed by ``plant``'s body poses at
    ``frame_E`` (any frame of the plant: its body's pose times the frame's fixed offset), and
    return it. ``kwargs`` go to `SNMODESystem` (``control_period``, ``speed``, ...)."""
    body = frame_E.body()
    X_BE = frame_E.GetFixedPoseInBodyFrame()
    system = builder.AddSystem(
        SNMODESystem(model, pose_input="body_poses", body_index=body.index(), X_BE=X_BE, **kwargs)
    )
    system.set_name(name)
    builder.Connect(plant.get_body_poses_output_port(), system.get_pose_input_port())
    return system
