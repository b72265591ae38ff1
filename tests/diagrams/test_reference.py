"""The joint reference with a position memory (diagrams/reference.py), alone: it keeps its
reference against the measurement, integrates the tracking error, maps the commanded spatial
velocity within the joint limits with its direction kept, and holds without a desired pose."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pydrake")

from pydrake.multibody.plant import MultibodyPlant  # noqa: E402
from pydrake.multibody.tree import JacobianWrtVariable  # noqa: E402
from pydrake.systems.analysis import Simulator  # noqa: E402

from diagrams.panda import add_panda  # noqa: E402
from diagrams.reference import (  # noqa: E402
    INTEGRAL_LIMIT,
    LIMITED,
    LIMITED_PROGRESS,
    PANDA_ACCELERATION_LIMITS,
    SOLUTION_FOUND,
    JointReference,
    ReferenceLimits,
)

DT = 0.02
KP, KD = 400.0, 40.0  # the computed-torque gains of diagrams.builder


@pytest.fixture(scope="module")
def arm(panda_cache_root):
    plant = MultibodyPlant(0.0)
    panda = add_panda(plant, collision="primitive", cache=panda_cache_root)
    plant.Finalize()
    return plant, panda


def make(arm, limits=None):
    plant, panda = arm
    system = JointReference(plant, panda.ee_frame, panda, DT, limits, tracking_gains=(KP, KD))
    ctx = system.CreateDefaultContext()
    return system, ctx


def feed(system, ctx, q, V, valid=1.0):
    system.GetInputPort("robot_state").FixValue(ctx, np.concatenate([q, np.zeros(len(q))]))
    system.GetInputPort("V_WE_desired").FixValue(ctx, np.asarray(V, dtype=float))
    system.GetInputPort("has_desired_pose").FixValue(ctx, [valid])


def jacobian(arm, q):
    plant, panda = arm
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    w = plant.world_frame()
    return plant.CalcJacobianSpatialVelocity(
        ctx, JacobianWrtVariable.kV, panda.ee_frame, np.zeros(3), w, w
    )


def test_the_reference_is_kept_and_the_error_integrated(arm):
    """No motion commanded and the arm pushed 0.05 rad off: the reference stays where it was
    (a position memory, not reset to the measurement) and the integral of the error shifts
    the desired position further against the push, up to INTEGRAL_LIMIT."""
    plant, panda = arm
    system, ctx = make(arm, ReferenceLimits(centering_gain=0.0, compensation="integral"))
    q_ref = panda.q_ready.copy()
    feed(system, ctx, q_ref, np.zeros(6))
    sim = Simulator(system, ctx)
    sim.Initialize()
    feed(system, ctx, q_ref - 0.05, np.zeros(6))  # the arm sags by 0.05 rad on every joint
    sim.AdvanceTo(0.5)
    np.testing.assert_allclose(system.reference(ctx), q_ref, atol=1e-9)
    ki = system.limits.integral_gain
    ticks = round(0.5 / DT)  # the error is integrated at ticks 1 .. 25
    out = system.GetOutputPort("desired_state").Eval(ctx)
    np.testing.assert_allclose(out[:7], q_ref + ki * ticks * DT * 0.05, rtol=1e-6)
    np.testing.assert_allclose(out[7:], 0.0, atol=1e-9)
    sim.AdvanceTo(20.0)  # a lasting error: the shift stops at its limit
    out = system.GetOutputPort("desired_state").Eval(ctx)
    np.testing.assert_allclose(out[:7] - q_ref, INTEGRAL_LIMIT, rtol=1e-9)


def track(system, ctx, q0, a_dist, seconds, substeps=20):
    """The arm as the tracking controller's model has it, per joint ``q'' = kp (q_d - q) + kd
    (v_d - v)``, plus an acceleration ``a_dist`` the model lacks; the reference updates at its
    ticks from the measured state (no motion commanded)."""
    q, v = np.array(q0, dtype=float), np.zeros(len(q0))
    feed(system, ctx, q, np.zeros(6))
    sim = Simulator(system, ctx)
    sim.Initialize()
    h = DT / substeps
    for k in range(1, round(seconds / DT) + 1):
        d = system.GetOutputPort("desired_state").Eval(ctx)
        for _ in range(substeps):  # semi-implicit Euler, fine enough for the test
            v = v + h * (KP * (d[:7] - q) + KD * (d[7:] - v) + a_dist)
            q = q + h * v
        system.GetInputPort("robot_state").FixValue(ctx, np.concatenate([q, v]))
        sim.AdvanceTo(k * DT)
    return q


def test_the_observer_takes_up_a_constant_load_and_nothing_else(arm):
    """An arm the controller's model explains leaves the reference unshifted; a constant
    acceleration it lacks (the sag of an unmodelled payload: -0.5 rad/s^2 on joint 2, 0.3 on
    joint 4) is estimated and taken up: the arm comes to rest on the reference itself,
    where without the observer it would sag by a / kp."""
    plant, panda = arm
    q0 = panda.q_ready.copy()
    system, ctx = make(arm, ReferenceLimits(centering_gain=0.0))
    q = track(system, ctx, q0, np.zeros(7), 1.0)
    np.testing.assert_allclose(system.GetOutputPort("desired_state").Eval(ctx)[:7], q0, atol=1e-9)
    np.testing.assert_allclose(q, q0, atol=1e-9)
    a = np.array([0.0, -0.5, 0.0, 0.3, 0.0, 0.0, 0.0])
    system, ctx = make(arm, ReferenceLimits(centering_gain=0.0))
    q = track(system, ctx, q0, a, 3.0)
    np.testing.assert_allclose(q, q0, atol=1e-5)  # no sag left (a / kp = 5e-3 rad without)
    np.testing.assert_allclose(
        system.GetOutputPort("desired_state").Eval(ctx)[:7] - q0, -a / KP, atol=1e-5
    )
    bare, bctx = make(arm, ReferenceLimits(centering_gain=0.0, compensation="none"))
    np.testing.assert_allclose(track(bare, bctx, q0, a, 3.0) - q0, a / KP, atol=1e-5)


def test_the_null_space_pulls_from_the_limits_and_leaves_the_tcp_alone(arm):
    plant, panda = arm
    system, ctx = make(arm, ReferenceLimits(centering_gain=1.0))
    q = panda.q_ready.copy()
    q[6] = panda.q_upper[6] - 0.2  # joint 7 near its limit
    feed(system, ctx, q, np.zeros(6))
    sim = Simulator(system, ctx)
    sim.Initialize()
    sim.AdvanceTo(2.0)
    q_ref = system.reference(ctx)
    assert q_ref[6] < q[6] - 0.01  # away from the limit
    pc = plant.CreateDefaultContext()
    plant.SetPositions(pc, q)
    X0 = panda.ee_frame.CalcPoseInWorld(pc)
    plant.SetPositions(pc, q_ref)
    X1 = panda.ee_frame.CalcPoseInWorld(pc)  # the TCP stays, to the Euler steps' drift
    assert np.linalg.norm(X1.translation() - X0.translation()) < 2e-3
    assert X1.rotation().inverse().multiply(X0.rotation()).ToAngleAxis().angle() < 2e-3


def test_the_commanded_velocity_is_followed_in_its_direction(arm):
    plant, panda = arm
    system, ctx = make(arm)
    q = panda.q_ready.copy()
    V = np.array([0.1, -0.05, 0.2, 0.05, 0.02, -0.03])  # [w_W (rad/s); v_W (m/s)]
    feed(system, ctx, q, V)
    sim = Simulator(system, ctx)
    sim.Initialize()
    sim.AdvanceTo(DT)  # the first update: from rest, within the acceleration limits
    sim.AdvanceTo(5 * DT)
    v = system.GetOutputPort("desired_state").Eval(ctx)[7:]
    q_ref = system.reference(ctx)
    Jv = jacobian(arm, q_ref - DT * v) @ v  # the step was made with the Jacobian before it
    scale = Jv @ V / (V @ V)
    assert 0.99 < scale <= 1.0 + 1e-6
    np.testing.assert_allclose(Jv, scale * V, atol=1e-6)


def test_the_reference_never_passes_its_limits_and_keeps_the_direction(arm):
    """A command that turns the hand about its flange axis into joint 7's upper limit for 4 s:
    the reference stops at the limit less the margin, the velocity obeys the speed and
    acceleration limits at every tick, and what is commanded keeps the direction of V while
    it can (status solution found); at the limit, where V's direction has no speed left, the
    TCP still moves towards V off its direction (status limited: the other joints take the
    turn) or the reference brakes (no solution)."""
    plant, panda = arm
    limits = ReferenceLimits()
    system, ctx = make(arm, limits)
    q = panda.q_ready.copy()
    feed(system, ctx, q, np.zeros(6))
    sim = Simulator(system, ctx)
    sim.Initialize()
    lo, hi = panda.q_lower + limits.joint_margin, panda.q_upper - limits.joint_margin
    a_max = np.array(PANDA_ACCELERATION_LIMITS)
    v_prev = np.zeros(7)
    V = None
    refs, scales, braked, limited = [], [], 0, 0
    for k in range(1, 200):
        q_ref = system.reference(ctx)
        if V is None:  # move the TCP as joint 7 alone moves it
            e7 = np.zeros(7)
            e7[6] = 1.0
            V = 1.5 * jacobian(arm, q_ref) @ e7
        feed(system, ctx, q_ref, V)  # the arm tracks perfectly
        sim.AdvanceTo(k * DT)
        v = system.GetOutputPort("desired_state").Eval(ctx)[7:]
        refs.append(system.reference(ctx))
        assert np.all(np.abs(v) <= limits.velocity_fraction * panda.v_max + 1e-9)
        # where braking and the position limit conflict the position limit wins, by 1 % at most
        assert np.all(np.abs(v - v_prev) <= 1.01 * a_max * DT + 1e-6)
        Jv = jacobian(arm, q_ref) @ v
        s = Jv @ V / (V @ V)
        status = system.status(ctx)
        if status == SOLUTION_FOUND:
            np.testing.assert_allclose(Jv, s * V, atol=1e-3 * np.linalg.norm(V))
        elif status == LIMITED:
            limited += 1
            assert s >= LIMITED_PROGRESS - 1e-9
        else:
            braked += 1
        scales.append(s)
        v_prev = v
    refs = np.array(refs)
    assert np.all(refs >= lo - 1e-9) and np.all(refs <= hi + 1e-9)
    assert refs[:, 6].max() > hi[6] - 0.01  # it went all the way to the limit
    assert limited > 20 and braked < 20  # the limit bound, and the TCP went on towards V


def test_without_a_desired_pose_it_holds(arm):
    plant, panda = arm
    system, ctx = make(arm, ReferenceLimits(compensation="none"))
    q = panda.q_ready.copy()
    feed(system, ctx, q, np.full(6, 0.1), valid=0.0)
    sim = Simulator(system, ctx)
    sim.Initialize()
    feed(system, ctx, q + 0.02, np.full(6, 0.1), valid=0.0)  # drift and a command: ignored
    sim.AdvanceTo(0.3)
    assert system.holding(ctx)
    np.testing.assert_array_equal(
        system.GetOutputPort("desired_state").Eval(ctx), np.r_[q, np.zeros(7)]
    )
    feed(system, ctx, q, np.full(6, 0.1), valid=1.0)
    sim.AdvanceTo(0.3 + DT)
    assert not system.holding(ctx)
    assert np.any(system.GetOutputPort("desired_state").Eval(ctx)[7:] != 0)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"joint_margin": 0.0}, "joint_margin"),
        ({"velocity_fraction": 1.5}, "velocity_fraction"),
        ({"integral_gain": -1.0}, "integral_gain"),
        ({"acceleration": (1.0, 2.0)}, "acceleration"),
        ({"compensation": "magic"}, "compensation"),
    ],
)
def test_bad_limits_are_refused(arm, kwargs, match):
    with pytest.raises(ValueError, match=match):
        make(arm, ReferenceLimits(**kwargs))


def test_the_closed_form_is_drakes_qp_where_no_limit_binds(arm):
    """Away from every limit the tick's velocity comes in closed form (pseudo-inverse plus the
    null-space pull); it equals Drake's `DoDifferentialInverseKinematics` with the same
    centering cost at 300 random states, and a command a limit binds goes to the QP."""
    from diagrams.reference import DoDifferentialInverseKinematics

    plant, panda = arm
    system, _ = make(arm)
    p = system._params
    wide = np.full(7, 10.0)
    p.set_joint_velocity_limits((-wide, wide))
    p.set_joint_position_limits((-wide, wide))
    p.set_joint_acceleration_limits((-1e6 * wide, 1e6 * wide))
    rng = np.random.default_rng(0)
    compared = 0
    for _ in range(300):
        q = 0.6 * rng.uniform(system._lo, system._hi) + 0.4 * system._mid
        V = rng.normal(size=6) * [0.3, 0.3, 0.3, 0.1, 0.1, 0.1]
        J = jacobian(arm, q)
        r = (q - system._mid) / system._half
        K = system.limits.centering_gain * r * r
        v = system._unconstrained(J, V, K * (system._mid - q), -wide, wide)
        p.set_joint_centering_gain(np.diag(K))
        ref = DoDifferentialInverseKinematics(q, np.zeros(7), V, J, p)
        if int(ref.status) != SOLUTION_FOUND:
            continue
        expected = np.asarray(ref.joint_velocities).ravel()
        np.testing.assert_allclose(v, expected, atol=1e-6 * max(1.0, np.abs(expected).max()))
        compared += 1
    assert compared >= 290
    # a velocity box the unconstrained answer leaves: the QP's turn
    q = system._mid
    J = jacobian(arm, q)
    V = np.array([0.0, 0.0, 0.5, 0.2, 0.0, 0.0])
    assert system._unconstrained(J, V, np.zeros(7), -0.01 * wide, 0.01 * wide) is None
    # a TCP speed over its limit: the QP's turn too
    fast = np.array([0.0, 0.0, 0.0, 2 * system.limits.ee_speed, 0.0, 0.0])
    assert system._unconstrained(J, fast, np.zeros(7), -wide, wide) is None
