"""The joint reference with a position memory: the sNMODE's commanded velocity, mapped to the
joints within the Panda's limits and integrated into a reference that is kept.

    reference = JointReference(arm_plant, arm.ee_frame, arm, 0.02, tracking_gains=(100, 20))

At every control tick ``t_k`` (and at initialisation) the system reads the measured joint state
and the sNMODE's commanded spatial velocity ``V_WE_desired`` (evaluated at the measured pose)
and updates its state:

- ``v_k``: the joint velocity of Drake's `DoDifferentialInverseKinematics` QP at the
  reference ``q_ref`` (not the measurement; where no limit binds, the QP's solution in closed
  form, ``J^+ V`` plus the null-space pull: `JointReference._unconstrained`, the QP only
  where a limit binds): ``J(q_ref) v = s V_WE_desired`` with the largest scale
  ``0 <= s <= 1`` the limits allow (the direction is kept; ``s < 1`` when a limit binds),
  subject to the joint position limits (``q_ref + dt v`` within the URDF limits less
  ``joint_margin``), the velocity limits (``velocity_fraction`` of the URDF's, and no faster
  towards a limit than the joint could still brake at `BRAKING_SHARE` of its acceleration
  limit), the acceleration limits (the Panda's published ones, ``(v - v_(k-1)) / dt``) and
  the end effector's speed limits. When a limit leaves V's direction no speed (status stuck
  or no solution from Drake), the velocity within the same limits whose TCP motion comes
  closest to V (bounded least squares, the null-space pull weighted in by `NULL_WEIGHT`) is
  taken instead: the arm slides along the limit it met, towards the command off its
  direction (status `LIMITED` while that moves the TCP towards V by at least
  `LIMITED_PROGRESS` of it; a rollout stops only on ticks that do not). In J's null space it pulls
  the joints from their limits: towards the middle of their range at ``centering_gain *
  r^2`` per joint, ``r`` the joint's distance from the middle as a fraction of its half range.
- ``q_ref <- q_ref + dt v_k``: the reference is integrated and kept, never reset to the
  measurement, so a push or an unknown payload that moves the arm off it is corrected
  instead of followed.
- ``shift``: what is added to the reference's position in the output, the compensation of the
  load the tracking controller's model lacks (an unmodelled payload, a steady push), at most
  `INTEGRAL_LIMIT` per joint. ``compensation="observer"`` (default, for the computed-torque
  controller ``q'' = kp (q_d - q) + kd (v_d - v)`` in the model): a disturbance observer. Over
  each period the model predicts ``v_k - v_(k-1)`` from the desired state it was given; what
  it does not explain, ``a = (v_k - v_(k-1)) / dt - kp (q_d - (q_k + q_(k-1)) / 2) - kd (v_d -
  (q_k - q_(k-1)) / dt)``, is the unmodelled acceleration, filtered with `observer_time` into
  ``a_hat``, and ``shift = -a_hat / kp`` cancels it. Unlike an integral of the tracking error
  it does not wind up while the arm lags a moving reference (the lag is what the model
  predicts), so it adds no overshoot. At rest it leaves the arm exactly on the reference.
  ``"integral"`` (for another controller): ``shift += ki dt (q_ref - q)``; ``"none"``.

Output ``desired_state = [q_ref + shift; v_k]`` for the tracking controller
(`diagrams.builder.computed_torque_controller`, the known arm's inertia and gravity).

Why the sNMODE's field is still evaluated at the measured pose: the reference alone would be
an open-loop integration of the field; with the measurement in the loop the robot converges
where the field is zero at the arm's real pose. The reference runs ahead of an arm that lags
and the tracking controller pulls the arm after it; at rest ``f = 0`` at the measured pose
and the arm sits on the reference.

Hold: while the sNMODE has no desired pose (``has_desired_pose = 0``: every measurement so far
rejected) the reference stays where it is (velocity zero); the compensation goes on.

State groups, in this order: ``q_ref`` (n), ``v`` (n), ``shift`` (n), ``status``
(1: the last `DifferentialInverseKinematicsStatus`, as an integer), ``holding`` (1), ``last``
(2n: the state measured at the last tick), ``applied`` (2n: the output since then).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.inverse_kinematics import (
    DifferentialInverseKinematicsParameters,
    DifferentialInverseKinematicsStatus,
    DoDifferentialInverseKinematics,
)
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import EventStatus, LeafSystem

from snmode_drake.checks import check_positive

#: the Panda's published joint acceleration limits (rad/s^2), joints 1..7 (Franka Emika's
#: "Robot and interface specifications"; position and velocity limits are the URDF's)
PANDA_ACCELERATION_LIMITS = (15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0)
#: the most the compensation may shift the reference, per joint (rad)
INTEGRAL_LIMIT = 0.3
COMPENSATIONS = ("observer", "integral", "none")
#: braking towards a position limit is planned at this share of the acceleration limit (the
#: rest is slack for the QP solver's tolerance)
BRAKING_SHARE = 0.9
#: weight of the joint-space terms against the TCP velocity in the stuck fallback (`_velocity`)
NULL_WEIGHT = 0.1
#: Drake's statuses, as the ``status`` state holds them
SOLUTION_FOUND = int(DifferentialInverseKinematicsStatus.kSolutionFound)
STUCK = int(DifferentialInverseKinematicsStatus.kStuck)
NO_SOLUTION = int(DifferentialInverseKinematicsStatus.kNoSolutionFound)
#: our own status: a limit left V's direction no speed, and the fallback (`_velocity`) moves
#: the TCP towards V at a LIMITED_PROGRESS share of it or more, off its direction
LIMITED = 3
LIMITED_PROGRESS = 0.05


@dataclass(frozen=True)
class ReferenceLimits:
    """The limits and gains of `JointReference`.

    Attributes:
        joint_margin: rad kept from each joint's URDF position limits by the reference.
        velocity_fraction: share of the URDF joint speed limits allowed (<= 1).
        acceleration: rad/s^2 per joint (7), default the Panda's published limits.
        ee_speed: m/s, bound on each coordinate of the TCP's translational velocity.
        ee_angular_speed: rad/s, bound on the TCP's angular speed.
        centering_gain: 1/s, the null-space pull from the joint limits (module docstring).
        compensation: what takes up the load the tracking controller's model lacks:
            ``"observer"`` (a disturbance observer; needs the tracking gains), ``"integral"``
            (integral action at ``integral_gain``) or ``"none"`` (module docstring).
        integral_gain: 1/s, ``ki`` of ``"integral"``.
        observer_time: s, the disturbance observer's time constant.
    """

    joint_margin: float = 0.05
    velocity_fraction: float = 0.9
    acceleration: tuple[float, ...] = PANDA_ACCELERATION_LIMITS
    ee_speed: float = 1.0
    ee_angular_speed: float = 2.0
    centering_gain: float = 4.0
    compensation: str = "observer"
    integral_gain: float = 2.0
    observer_time: float = 0.1

    def check(self, n: int) -> None:
        """ValueError naming the first bad value."""
        for name in ("joint_margin", "velocity_fraction", "ee_speed", "ee_angular_speed"):
            check_positive(f"ReferenceLimits.{name}", getattr(self, name))
        if self.compensation not in COMPENSATIONS:
            raise ValueError(
                f"ReferenceLimits.compensation must be one of {', '.join(COMPENSATIONS)}, "
                f"got {self.compensation!r}"
            )
        for name in ("centering_gain", "integral_gain", "observer_time"):
            check_positive(f"ReferenceLimits.{name}", getattr(self, name), zero_ok=True)
        if self.velocity_fraction > 1:
            raise ValueError("ReferenceLimits.velocity_fraction must be <= 1")
        a = np.asarray(self.acceleration, dtype=np.float64)
        if a.shape != (n,) or not np.all(np.isfinite(a) & (a > 0)):
            raise ValueError(f"ReferenceLimits.acceleration must be {n} numbers > 0, got {a!r}")


class JointReference(LeafSystem):
    """The reference with a position memory (module docstring).

    Args:
        plant: a finalized plant holding the arm alone (the kinematics for the Jacobian); the
            system keeps a context of its own.
        frame_E: the end-effector frame of ``plant`` whose velocity ``V_WE_desired`` is.
        panda: the `diagrams.panda.PandaModel` added to ``plant`` (joint limits).
        control_period: s, the update period.
        limits: `ReferenceLimits`.

    Ports: input ``robot_state`` (2n, ``[q; v]`` measured), ``V_WE_desired`` (6, ``[w_W;
    v_W]``), ``has_desired_pose`` (1; unconnected means 1); output ``desired_state`` (2n) and
    ``status`` (2: the last status as a number, and 1 while holding, else 0).

    Counters since construction (plain attributes, for benchmarks): ``ticks`` (velocity
    updates) and ``closed_form_ticks`` (those that needed no QP).
    """

    def __init__(
        self, plant, frame_E, panda, control_period: float, limits=None, tracking_gains=None
    ):
        super().__init__()
        limits = ReferenceLimits() if limits is None else limits
        n = plant.num_positions()
        limits.check(n)
        self._gains = None
        if limits.compensation == "observer":
            if tracking_gains is None:
                raise ValueError(
                    "JointReference: the disturbance observer needs the tracking controller's "
                    "acceleration gains (tracking_gains=(kp, kd)); use compensation='integral' "
                    "for another controller"
                )
            kp, kd = (
                np.broadcast_to(np.asarray(g, dtype=np.float64), (n,)) for g in tracking_gains
            )
            if not (np.all(kp > 0) and np.all(kd >= 0)):
                raise ValueError("JointReference: tracking_gains need kp > 0 and kd >= 0")
            self._gains = (kp.copy(), kd.copy())
        check_positive("control_period", control_period)
        self._plant, self._frame = plant, frame_E
        self._world = plant.world_frame()
        self._ctx = plant.CreateDefaultContext()
        self._n, self._dt = n, float(control_period)
        self.limits = limits
        self._lo = panda.q_lower + limits.joint_margin
        self._hi = panda.q_upper - limits.joint_margin
        self._mid = 0.5 * (panda.q_lower + panda.q_upper)
        self._half = 0.5 * (panda.q_upper - panda.q_lower)
        self._v_max = limits.velocity_fraction * panda.v_max
        self._a_max = np.asarray(limits.acceleration, dtype=np.float64)
        self._blend = 1.0 - math.exp(-self._dt / limits.observer_time)
        self.ticks = self.closed_form_ticks = 0
        self._params = DifferentialInverseKinematicsParameters(n, n)
        p = self._params
        p.set_time_step(self._dt)
        p.set_joint_position_limits((self._lo, self._hi))
        p.set_joint_acceleration_limits((-self._a_max, self._a_max))
        s = np.full(3, limits.ee_speed)
        p.set_end_effector_translational_velocity_limits(-s, s)
        p.set_end_effector_angular_speed_limit(limits.ee_angular_speed)
        p.set_nominal_joint_position(self._mid)

        self._state = self.DeclareVectorInputPort("robot_state", 2 * n)
        self._motion = self.DeclareVectorInputPort("V_WE_desired", 6)
        self._valid = self.DeclareVectorInputPort("has_desired_pose", 1)
        self._q_ref = self.DeclareDiscreteState(n)
        self._v = self.DeclareDiscreteState(n)
        self._shift = self.DeclareDiscreteState(n)
        self._status = self.DeclareDiscreteState([float(SOLUTION_FOUND)])
        self._holding = self.DeclareDiscreteState(1)
        self._last = self.DeclareDiscreteState(2 * n)  # [q; v] measured at the last tick
        self._applied = self.DeclareDiscreteState(2 * n)  # the output since the last tick
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(self._dt, 0.0, self._update)
        self.DeclareVectorOutputPort(
            "desired_state",
            2 * n,
            self._calc,
            prerequisites_of_calc={
                self.discrete_state_ticket(self._q_ref),
                self.discrete_state_ticket(self._v),
                self.discrete_state_ticket(self._shift),
            },
        )

        self.DeclareVectorOutputPort(
            "status",
            2,
            self._calc_status,
            prerequisites_of_calc={
                self.discrete_state_ticket(self._status),
                self.discrete_state_ticket(self._holding),
            },
        )

    # --- state ----------------------------------------------------------------------------------
    def set_positions(self, context, q) -> None:
        """Start the reference at ``q`` at rest, with no compensation (and not holding)."""
        q = np.asarray(q, dtype=np.float64)
        rest = np.concatenate((q, np.zeros(self._n)))
        context.SetDiscreteState(self._q_ref, q)
        context.SetDiscreteState(self._v, np.zeros(self._n))
        context.SetDiscreteState(self._shift, np.zeros(self._n))
        context.SetDiscreteState(self._status, [float(SOLUTION_FOUND)])
        context.SetDiscreteState(self._holding, [0.0])
        context.SetDiscreteState(self._last, rest)
        context.SetDiscreteState(self._applied, rest)

    def status(self, context) -> int:
        """The last `DifferentialInverseKinematicsStatus` (an int)."""
        return int(round(context.get_discrete_state(self._status).get_value()[0]))

    def holding(self, context) -> bool:
        """Whether the reference holds at the last tick (the sNMODE has no desired pose)."""
        return bool(context.get_discrete_state(self._holding).get_value()[0] > 0)

    def reference(self, context) -> np.ndarray:
        """``q_ref`` (rad)."""
        return context.get_discrete_state(self._q_ref).get_value().copy()

    # --- updates --------------------------------------------------------------------------------
    def _initialize(self, context, discrete_state):
        x = self._state.Eval(context)
        q_ref = np.clip(x[: self._n], self._lo, self._hi)
        zero = np.zeros(self._n)
        discrete_state.get_mutable_vector(self._q_ref).SetFromVector(q_ref)
        discrete_state.get_mutable_vector(self._v).SetFromVector(zero)
        discrete_state.get_mutable_vector(self._shift).SetFromVector(zero)
        discrete_state.get_mutable_vector(self._last).SetFromVector(x)
        discrete_state.get_mutable_vector(self._applied).SetFromVector(
            np.concatenate((q_ref, zero))
        )
        valid = not self._valid.HasValue(context) or self._valid.Eval(context)[0] > 0
        discrete_state.get_mutable_vector(self._holding).SetAtIndex(0, 0.0 if valid else 1.0)

    def _update(self, context, discrete_state):
        n, dt = self._n, self._dt
        x = self._state.Eval(context)
        get = context.get_discrete_state
        q_ref, v_prev, shift = (
            get(self._q_ref).get_value(),
            get(self._v).get_value(),
            get(self._shift).get_value(),
        )
        last = get(self._last).get_value()
        if np.all(np.isfinite(x)):  # a diverged plant state changes nothing here
            if np.all(np.isfinite(last)):
                shift = self._compensate(x, q_ref, shift, last, get(self._applied).get_value())
            discrete_state.get_mutable_vector(self._last).SetFromVector(x)
        discrete_state.get_mutable_vector(self._shift).SetFromVector(shift)
        valid = not self._valid.HasValue(context) or self._valid.Eval(context)[0] > 0
        discrete_state.get_mutable_vector(self._holding).SetAtIndex(0, 0.0 if valid else 1.0)
        if valid:
            v, status = self._velocity(q_ref, v_prev, self._motion.Eval(context))
            q_ref = q_ref + dt * v
            discrete_state.get_mutable_vector(self._q_ref).SetFromVector(q_ref)
            discrete_state.get_mutable_vector(self._status).SetAtIndex(0, float(status))
        else:  # hold where the reference is
            v = np.zeros(n)
        discrete_state.get_mutable_vector(self._v).SetFromVector(v)
        discrete_state.get_mutable_vector(self._applied).SetFromVector(
            np.concatenate((q_ref + shift, v))
        )

    def _compensate(self, x, q_ref, shift, last, applied) -> np.ndarray:
        """The new shift of the desired position (module docstring)."""
        n, dt = self._n, self._dt
        if self.limits.compensation == "integral":
            shift = shift + self.limits.integral_gain * dt * (q_ref - x[:n])
        elif self.limits.compensation == "observer":
            kp, kd = self._gains
            q0, v0, q1, v1 = last[:n], last[n:], x[:n], x[n:]
            q_d, v_d = applied[:n], applied[n:]
            # the acceleration the controller's model does not explain, over the last period
            a_ext = (v1 - v0) / dt - kp * (q_d - 0.5 * (q0 + q1)) - kd * (v_d - (q1 - q0) / dt)
            a_hat = -kp * shift
            a_hat = a_hat + self._blend * (a_ext - a_hat)
            shift = -a_hat / kp
        else:
            return shift
        return np.clip(shift, -INTEGRAL_LIMIT, INTEGRAL_LIMIT)

    def _velocity(self, q_ref, v_prev, V) -> tuple[np.ndarray, int]:
        """The joint velocity for the commanded spatial velocity ``V`` at ``q_ref``."""
        plant, ctx, p = self._plant, self._ctx, self._params
        self.ticks += 1
        plant.SetPositions(ctx, q_ref)
        J = plant.CalcJacobianSpatialVelocity(
            ctx, JacobianWrtVariable.kV, self._frame, np.zeros(3), self._world, self._world
        )
        # no faster towards a limit than the joint can still brake from, step by step at
        # BRAKING_SHARE of its acceleration limit (viability: v^2 / 2a + v dt / 2 <= distance)
        a = BRAKING_SHARE * self._a_max
        h = 0.5 * a * self._dt
        up = np.sqrt(h * h + 2.0 * a * np.maximum(self._hi - q_ref, 0.0)) - h
        down = np.sqrt(h * h + 2.0 * a * np.maximum(q_ref - self._lo, 0.0)) - h
        v_lo, v_hi = -np.minimum(self._v_max, down), np.minimum(self._v_max, up)
        p.set_joint_velocity_limits((v_lo, v_hi))
        r = (q_ref - self._mid) / self._half
        K = self.limits.centering_gain * r * r
        step = self._a_max * self._dt
        dt = self._dt
        p_lo, p_hi = (self._lo - q_ref) / dt, (self._hi - q_ref) / dt
        lo = np.maximum.reduce([v_lo, v_prev - step, p_lo])
        hi = np.minimum.reduce([v_hi, v_prev + step, p_hi])
        # where braking and the position limit cannot both hold, the position limit wins
        lo = np.minimum(lo, hi)
        lo, hi = np.clip(lo, p_lo, p_hi), np.clip(hi, p_lo, p_hi)
        v = self._unconstrained(J, V, K * (self._mid - q_ref), lo, hi)
        if v is not None:
            return v, SOLUTION_FOUND
        p.set_joint_centering_gain(np.diag(K))
        result = DoDifferentialInverseKinematics(q_ref, v_prev, V, J, p)
        status = int(result.status)
        if status == SOLUTION_FOUND and result.joint_velocities is not None:
            v = np.asarray(result.joint_velocities, dtype=np.float64).reshape(-1)
        elif np.any(V != 0):
            # stuck (a limit leaves V's direction no speed) or no solution: the velocity within
            # the limits whose TCP motion comes closest to V, the joints' pull from their
            # limits (null space) weighted in, so the arm slides along the limit it met
            from scipy.optimize import lsq_linear

            pull = self.limits.centering_gain * r * r * (self._mid - q_ref)
            A = np.vstack([J, NULL_WEIGHT * np.eye(self._n)])
            b = np.concatenate([V, NULL_WEIGHT * pull])
            v = lsq_linear(A, b, bounds=(lo, hi + 1e-15)).x
            if (J @ np.clip(v, lo, hi)) @ V >= LIMITED_PROGRESS * (V @ V):
                status = LIMITED
        else:
            v = np.zeros(self._n)
        # the solvers' tolerance, taken off: every limit holds exactly (where braking and the
        # position limit cannot both hold, the position limit wins)
        return np.clip(v, lo, hi), status

    def _unconstrained(self, J, V, pull, lo, hi) -> np.ndarray | None:
        """Drake's QP's solution where no limit binds, in closed form: ``v = J^+ V + N pull``
        (``J^+ = J^T (J J^T)^-1`` the pseudo-inverse, ``N = I - J^+ J`` the null-space
        projector), which gives ``J v = V`` (scale 1) and minimises the QP's null-space cost
        ``|N (v - pull)|^2``: the ``v`` the QP returns whenever it lies inside every limit
        (then no constraint is active). None when it does not, or V exceeds the TCP speed
        limits: the QP decides then. Near a singularity ``v`` grows without bound and leaves
        the velocity limits, so the QP takes those ticks too."""
        lim = self.limits
        w, u = V[:3], V[3:]
        if np.any(np.abs(u) > lim.ee_speed) or float(w @ w) > lim.ee_angular_speed**2:
            return None
        try:
            y = np.linalg.solve(J @ J.T, np.stack((V, J @ pull), axis=1))
        except np.linalg.LinAlgError:
            return None
        v = J.T @ (y[:, 0] - y[:, 1]) + pull
        if np.all(v >= lo) and np.all(v <= hi):
            self.closed_form_ticks += 1
            return v
        return None

    def _calc_status(self, context, output):
        output.SetFromVector(
            [
                context.get_discrete_state(self._status).get_value()[0],
                context.get_discrete_state(self._holding).get_value()[0],
            ]
        )

    def _calc(self, context, output):
        q_ref = context.get_discrete_state(self._q_ref).get_value()
        v = context.get_discrete_state(self._v).get_value()
        shift = context.get_discrete_state(self._shift).get_value()
        output.SetFromVector(np.concatenate((q_ref + shift, v)))


class StuckMonitor(LeafSystem):
    """Watches a `JointReference` at every control tick (a periodic publish event, after the
    tick's update) and ends the simulation when the arm cannot go on: a non-finite measured
    position (``status = "diverged"``) or, with ``stop`` set, a reference whose status is
    stuck or no solution on at least half of the last ``window`` ticks (``"stuck"``; ticks
    spent holding, the sNMODE without a desired pose, do not count). ``failures`` counts the
    failed ticks. The simulator stops through the event's ``ReachedTermination``.

    Its record (``status``, ``failures``, the window) lives in the object, not in a context
    (publish events cannot change state): `reset` it before each simulation, as
    `diagrams.rollout.RolloutRunner.run` does. Built with ``stop`` off, so a diagram whose
    user never resets it is never stopped for being stuck.

    Ports: input ``reference_status`` (2, `JointReference`'s ``status``), ``robot_state``
    (2n, ``[q; v]`` measured).
    """

    def __init__(self, n: int, control_period: float):
        super().__init__()
        self._n = n
        self._status_in = self.DeclareVectorInputPort("reference_status", 2)
        self._state_in = self.DeclareVectorInputPort("robot_state", 2 * n)
        self.DeclarePeriodicPublishEvent(float(control_period), 0.0, self._check)
        self.reset(1, False)

    def reset(self, window: int, stop: bool) -> None:
        """Clear the record; ``window`` ticks (>= 1) and whether being stuck stops the run."""
        self._history: deque[bool] = deque(maxlen=max(1, int(window)))
        self._stop = bool(stop)
        self.failures = 0
        self.status: str | None = None

    def _check(self, context):
        q = self._state_in.Eval(context)[: self._n]
        if not math.isfinite(float(q.sum())):
            self.status = "diverged"
            return EventStatus.ReachedTermination(self, "non-finite plant state")
        status, holding = self._status_in.Eval(context)
        if holding > 0:
            return EventStatus.DidNothing()
        failed = int(round(status)) not in (SOLUTION_FOUND, LIMITED)
        self.failures += failed
        h = self._history
        h.append(failed)
        if self._stop and len(h) == h.maxlen and 2 * sum(h) >= len(h):
            self.status = "stuck"
            return EventStatus.ReachedTermination(self, "differential IK stuck")
        return EventStatus.DidNothing()
