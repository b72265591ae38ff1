"""SNMODESystem tested alone, Drake's way: FixValue on the input, Eval the outputs against the
numpy runtime's f, a short Simulator.AdvanceTo, and closed kinematic loops without a robot."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.common.eigen_geometry import AngleAxis, Quaternion
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, ZeroOrderHold

import snmode_drake
from snmode_drake.manifolds import Sphere, get_manifold
from snmode_drake.model.snmode import SNMODE, SNMODEConfig
from snmode_drake.quaternion import quat_mul
from systems import (
    SUPPORTED_MANIFOLDS,
    AddSNMODESystem,
    SNMODESystem,
    angular_velocity_body,
    angular_velocity_world,
)

S3 = Sphere(3)
SMALL = SNMODEConfig(hidden=16, features=4, feature_hidden=16, icnn_hidden=16, alpha=2.0)
# the goal's quaternion has w < 0: Drake's measured quaternions (w >= 0) often need the flip
Q_E = np.array([-0.3, 0.5, 0.2, 0.7]) / np.linalg.norm([-0.3, 0.5, 0.2, 0.7])
P_E = np.array([0.4, 0.1, 0.5])


def save_model(spec, x_e, path, config=SMALL, seed=0):
    model = SNMODE(spec, x_e, config, seed=seed)
    return snmode_drake.load_model(model.save(path / f"{spec.replace('^', 'p')}.npz"))


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    d = tmp_path_factory.mktemp("models")
    return {
        "R3xS3": save_model("R3xS3", np.concatenate([P_E, Q_E]), d),
        "S3": save_model("S3", Q_E, d),
    }


def pose(p, q) -> RigidTransform:
    return RigidTransform(RotationMatrix(Quaternion(np.asarray(q, dtype=float))), p)


def rotation(q) -> np.ndarray:
    return RotationMatrix(Quaternion(np.asarray(q, dtype=float))).matrix()


def near(q, angle, rng):
    """A unit quaternion at S^3 distance ``angle`` from ``q``, in a random direction."""
    u = S3.proj(q, rng.standard_normal(4))
    return S3.exp(q, angle * u / np.linalg.norm(u))


def rotvec(R: RotationMatrix) -> np.ndarray:
    aa = R.ToAngleAxis()
    return aa.angle() * aa.axis()


def fixed(system, X):
    context = system.CreateDefaultContext()
    system.get_pose_input_port().FixValue(context, X)
    return context


def outputs(system, context):
    return {
        "X": system.get_X_WE_desired_output_port().Eval(context),
        "V_WE": system.get_V_WE_desired_output_port().Eval(context),
        "V": system.get_V_output_port().Eval(context)[0],
        "err": system.get_goal_error_output_port().Eval(context),
        "rejected": system.get_rejected_count_output_port().Eval(context)[0],
        "has": system.get_has_desired_pose_output_port().Eval(context)[0],
    }


# --- the angular-velocity convention ----------------------------------------------------------
def test_angular_velocity_convention_against_drake_rotations():
    """dq/dt = u (u ⟂ q): w_W = 2 Im(u ⊗ q*), w_E = 2 Im(q* ⊗ u), checked by finite differences
    of Drake rotation matrices along the sphere's geodesic, and the geodesic is exactly a
    rotation at constant w_W (what makes X_WE_desired = the pose moved at V_WE_desired)."""
    rng = np.random.default_rng(0)
    h = 1e-6
    for q in S3.random_point(20, rng=rng):
        u = S3.proj(q, rng.standard_normal(4))
        R = lambda t, q=q, u=u: RotationMatrix(Quaternion(S3.exp(q, t * u)))
        w_W_fd = rotvec(R(h).multiply(R(-h).inverse())) / (2 * h)
        w_E_fd = rotvec(R(-h).inverse().multiply(R(h))) / (2 * h)
        w_W, w_E = angular_velocity_world(q, u), angular_velocity_body(q, u)
        np.testing.assert_allclose(w_W, w_W_fd, rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose(w_E, w_E_fd, rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose(R(0).matrix() @ w_E, w_W, atol=1e-12)
        assert not np.allclose(w_W, w_E, atol=1e-3)  # the frame matters
        # the same rotation from -q moving at -u (the double cover)
        np.testing.assert_allclose(angular_velocity_world(-q, -u), w_W, atol=1e-14)
        # a finite step along the geodesic = constant world angular velocity
        t = 0.37
        n = np.linalg.norm(w_W)
        R_t = RotationMatrix(AngleAxis(n * t, w_W / n)).multiply(R(0))
        np.testing.assert_allclose(R(t).matrix(), R_t.matrix(), atol=1e-12)


# --- outputs against the runtime -----------------------------------------------------------------
@pytest.mark.parametrize("speed, scale", [(1.0, 1.0), (2.5, 100.0)])
def test_outputs_match_the_runtime(models, speed, scale):
    rt = models["R3xS3"]
    dt = 0.02
    system = SNMODESystem(rt, control_period=dt, speed=speed, position_scale=scale)
    rng = np.random.default_rng(1)
    for _ in range(5):
        p = P_E / scale + rng.normal(scale=0.2, size=3)
        q = near(Q_E, 0.8, rng)
        ctx = fixed(system, pose(p, q))
        out = outputs(system, ctx)
        # the runtime, by hand: metres -> model units, Drake's w >= 0, then the hemisphere flip
        q_drake = RotationMatrix(Quaternion(q)).ToQuaternion().wxyz()
        x = rt.prepare(np.concatenate([scale * p, q_drake]))
        f = speed * rt.f(x)
        w_W = 2.0 * quat_mul(f[3:], x[3:] * [1, -1, -1, -1])[1:]
        np.testing.assert_allclose(out["V_WE"], np.concatenate([w_W, f[:3] / scale]), atol=1e-12)
        x_next = rt.manifold.exp(x, dt * f)
        np.testing.assert_allclose(out["X"].translation(), x_next[:3] / scale, atol=1e-12)
        R_next = RotationMatrix(Quaternion(x_next[3:])).matrix()
        np.testing.assert_allclose(out["X"].rotation().matrix(), R_next, atol=1e-12)
        # X_WE_desired is the measured pose moved for dt at V_WE_desired (Drake's rotations)
        w = out["V_WE"][:3]
        R_step = RotationMatrix(AngleAxis(np.linalg.norm(w) * dt, w / np.linalg.norm(w)))
        np.testing.assert_allclose(
            out["X"].rotation().matrix(),
            R_step.multiply(RotationMatrix(Quaternion(q))).matrix(),
            atol=1e-12,
        )
        np.testing.assert_allclose(out["X"].translation(), p + dt * out["V_WE"][3:], atol=1e-12)
        assert out["V"] == pytest.approx(float(rt.V(x)), rel=1e-12)
        angle = RotationMatrix(Quaternion(Q_E)).inverse().multiply(RotationMatrix(Quaternion(q)))
        np.testing.assert_allclose(
            out["err"],
            [np.linalg.norm(p - P_E / scale), angle.ToAngleAxis().angle()],
            atol=1e-9,
        )
        assert out["rejected"] == 0


def test_model_from_a_path_and_f_single_agree(models):
    rt = models["R3xS3"]
    system = SNMODESystem(rt.path)
    assert system.model.manifold.name == "R3xS3"
    x = rt.prepare(np.concatenate([P_E + 0.1, Q_E]))
    np.testing.assert_allclose(rt.f_single(x), rt.f(x), atol=1e-13)


def test_at_the_goal_the_command_is_zero(models):
    system = SNMODESystem(models["R3xS3"])
    out = outputs(system, fixed(system, pose(P_E, Q_E)))
    np.testing.assert_allclose(out["V_WE"], 0, atol=1e-12)
    np.testing.assert_allclose(out["X"].translation(), P_E, atol=1e-12)
    np.testing.assert_allclose(out["X"].rotation().matrix(), rotation(Q_E), atol=1e-12)
    assert out["V"] == pytest.approx(0, abs=1e-12)
    np.testing.assert_allclose(out["err"], 0, atol=1e-7)


def test_double_cover_q_and_minus_q_give_one_command(models):
    rt = models["R3xS3"]
    system = SNMODESystem(rt)
    rng = np.random.default_rng(2)
    flipped = 0
    for _ in range(10):
        p = P_E + rng.normal(scale=0.1, size=3)
        q = near(Q_E, 1.0, rng)
        a, b = (outputs(system, fixed(system, pose(p, s * q))) for s in (1, -1))
        np.testing.assert_array_equal(a["V_WE"], b["V_WE"])
        assert a["X"].IsExactlyEqualTo(b["X"]) and a["V"] == b["V"]
        # Drake hands over w >= 0; the model is evaluated on the goal's side
        q_drake = RotationMatrix(Quaternion(q)).ToQuaternion().wxyz()
        if q_drake @ Q_E < 0:
            flipped += 1
            f_aligned = rt.f(np.concatenate([p, -q_drake]))
            w_aligned = angular_velocity_world(-q_drake, f_aligned[3:])
            np.testing.assert_allclose(a["V_WE"][:3], w_aligned, atol=1e-12)
            f_raw = rt.f(np.concatenate([p, q_drake]))
            assert not np.allclose(a["V_WE"][:3], angular_velocity_world(q_drake, f_raw[3:]))
    assert flipped >= 3  # the flip was exercised


def test_the_sign_follows_the_path_past_the_goals_hemisphere(models):
    """Measured orientations turning steadily from 150 to 210 deg off the goal cross the edge
    of the goal's hemisphere (<q, q_e> = 0 at 180 deg). The system keeps the sign of the last
    update's quaternion: the model point and the command move continuously across it, where
    a flip into the goal's hemisphere at every tick jumps by 180 deg on S^3."""
    rt = models["S3"]
    system = SNMODESystem(rt, control_period=0.01)
    context = system.CreateDefaultContext()
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    R_e = RotationMatrix(Quaternion(Q_E))
    simulator = Simulator(system, context)
    xs, ws, jumps_if_flipped = [], [], 0
    for k, deg in enumerate(np.linspace(150.0, 210.0, 61)):
        R = RotationMatrix(AngleAxis(np.radians(deg), axis)).multiply(R_e)
        system.get_pose_input_port().FixValue(context, RigidTransform(R, P_E))
        if k == 0:
            simulator.Initialize()
        else:
            simulator.AdvanceTo(0.01 * k)  # one update: the sign reference moves on
        e = system.command(context)
        xs.append(e.x)
        ws.append(e.V_WE[:3])
        jumps_if_flipped += k > 0 and (xs[-1] @ Q_E < 0)
    xs, ws = np.array(xs), np.array(ws)
    assert xs[0] @ Q_E > 0  # the first on the goal's side
    assert np.all(np.sum(xs[1:] * xs[:-1], axis=1) > 0.99)  # 1 deg apart: no jump on S^3
    assert jumps_if_flipped > 20  # half the path lies outside the goal's hemisphere
    steps = np.linalg.norm(np.diff(ws, axis=0), axis=1)
    assert steps.max() < 10 * np.median(steps) + 1e-9  # the command has no jump either
    # the goal error is the physical angle (at most 180 deg) on either side
    assert np.degrees(system.get_goal_error_output_port().Eval(context)[1]) == pytest.approx(
        150.0, abs=1e-6
    )


def test_initialisation_puts_the_sign_on_the_goals_side_in_a_reused_context(models):
    rt = models["S3"]
    system = SNMODESystem(rt, control_period=0.01)
    q = near(Q_E, 0.5, np.random.default_rng(4))
    context = fixed(system, pose(P_E, q))
    fresh = system.command(context).x
    context.get_mutable_discrete_state(system._side).SetFromVector(-Q_E)  # a past rollout's
    assert system.command(context).x @ Q_E < 0
    Simulator(system, context).Initialize()
    np.testing.assert_array_equal(system.command(context).x, fresh)


# --- S^3 models: orientation only ---------------------------------------------------------------
def test_s3_model_commands_orientation_and_holds_position(models):
    rt = models["S3"]
    dt = 0.01
    system = SNMODESystem(rt, control_period=dt)
    rng = np.random.default_rng(3)
    q, p0, p1 = near(Q_E, 0.6, rng), np.array([0.3, 0.0, 0.6]), np.array([0.35, 0.05, 0.55])
    ctx = fixed(system, pose(p0, q))
    out = outputs(system, ctx)  # never initialised: holds the measured position
    np.testing.assert_allclose(out["X"].translation(), p0)
    system.ExecuteInitializationEvents(ctx)  # samples the position to hold
    system.get_pose_input_port().FixValue(ctx, pose(p1, q))
    out = outputs(system, ctx)
    x = rt.prepare(RotationMatrix(Quaternion(q)).ToQuaternion().wxyz())
    f = rt.f(x)
    np.testing.assert_allclose(out["V_WE"], np.concatenate([angular_velocity_world(x, f), [0] * 3]))
    np.testing.assert_allclose(out["X"].translation(), p0, atol=1e-15)
    np.testing.assert_allclose(
        out["X"].rotation().matrix(), rotation(S3.exp(x, dt * f)), atol=1e-12
    )
    assert out["err"][0] == pytest.approx(np.linalg.norm(p1 - p0))
    assert out["V"] == pytest.approx(float(rt.V(x)), rel=1e-12)
    # a given position to hold
    held = SNMODESystem(rt, hold_position=[0.1, 0.2, 0.3])
    ctx = fixed(held, pose(p1, q))
    held.ExecuteInitializationEvents(ctx)
    np.testing.assert_array_equal(
        held.get_X_WE_desired_output_port().Eval(ctx).translation(),
        [
            0.1,
            0.2,
            0.3,
        ],
    )
    with pytest.raises(ValueError, match="hold_position"):
        SNMODESystem(models["R3xS3"], hold_position=[0, 0, 0])
    with pytest.raises(ValueError, match="hold_position"):
        SNMODESystem(rt, hold_position=[0, np.nan, 0])


# --- time, rejected measurements ------------------------------------------------------------------
def nan_pose(kind):
    if kind == "nan position":
        return RigidTransform(RotationMatrix(), [np.nan, 0, 0])
    if kind == "nan rotation":
        return RigidTransform(RotationMatrix(np.full((3, 3), np.nan)), [0, 0, 0])
    if kind == "inf position":
        return RigidTransform(RotationMatrix(), [0, np.inf, 0])
    return RigidTransform(RotationMatrix(np.diag([1.0, 1.0, -1.0])), [0, 0, 0])  # reflection


@pytest.mark.parametrize("kind", ["nan position", "nan rotation", "inf position", "reflection"])
def test_rejected_measurements_hold_and_are_counted(models, kind):
    rt = models["R3xS3"]
    dt = 0.01
    system = SNMODESystem(rt, control_period=dt)
    ctx = fixed(system, nan_pose(kind))
    sim = Simulator(system, ctx)
    sim.Initialize()  # seeds the state, counts nothing: the periodic update at t = 0 counts
    assert outputs(system, ctx)["rejected"] == 0
    sim.AdvanceTo(0.035)  # periodic updates at 0, 0.01, 0.02, 0.03
    out = outputs(system, ctx)
    assert out["rejected"] == 4
    np.testing.assert_array_equal(out["V_WE"], np.zeros(6))
    # no accepted pose yet: X_WE_desired is the goal, flagged as no desired pose
    np.testing.assert_allclose(out["X"].translation(), P_E)
    assert out["has"] == 0
    assert np.isnan(out["V"]) and np.all(np.isnan(out["err"]))
    # a good pose: the outputs follow the input at once; no more rejections
    good = pose(P_E + [0.1, -0.05, 0.0], near(Q_E, 0.5, np.random.default_rng(4)))
    system.get_pose_input_port().FixValue(ctx, good)
    expected = outputs(system, ctx)
    assert np.linalg.norm(expected["V_WE"]) > 0 and np.isfinite(expected["V"])
    assert expected["has"] == 1  # at once: the current measurement is accepted
    sim.AdvanceTo(0.055)
    assert outputs(system, ctx)["rejected"] == 4
    # bad again: zero velocity, the last accepted desired pose, one more count per sample
    system.get_pose_input_port().FixValue(ctx, nan_pose(kind))
    out = outputs(system, ctx)
    np.testing.assert_array_equal(out["V_WE"], np.zeros(6))
    assert out["X"].IsNearlyEqualTo(expected["X"], 1e-12)
    assert out["has"] == 1  # it holds a desired pose now
    sim.AdvanceTo(0.075)
    assert outputs(system, ctx)["rejected"] == 6


def test_updates_happen_at_the_control_period(models):
    """Periodic updates at k * period from t = 0 (offset 0, like the IK integrator's and the
    plant's events); each rejected measurement is counted once per tick, t = 0 included."""
    system = SNMODESystem(models["R3xS3"], control_period=0.025)
    ctx = fixed(system, nan_pose("nan position"))
    sim = Simulator(system, ctx)
    sim.Initialize()  # the initialisation event samples t = 0 but counts nothing
    counts = [system.get_rejected_count_output_port().Eval(ctx)[0]]
    for t in (0.0, 0.01, 0.024, 0.026, 0.049, 0.051, 0.1):
        sim.AdvanceTo(t)
        counts.append(system.get_rejected_count_output_port().Eval(ctx)[0])
    # AdvanceTo(0) takes the (zero-length) step of the update at t = 0; an update at the end
    # time of a later AdvanceTo comes with the next step
    assert counts == [0, 1, 1, 1, 2, 2, 3, 4]

    # the ticks fall on the times of other offset-0 events of the same period (the IK
    # integrator's) and of a 1-ms clock (the plant's): the simulator takes no extra steps
    def steps(with_snmode: bool) -> int:
        builder = DiagramBuilder()
        src = builder.AddSystem(ConstantVectorSource([0.0]))
        for period in (0.001, 0.01):
            zoh = builder.AddSystem(ZeroOrderHold(period, 1))
            builder.Connect(src.get_output_port(), zoh.get_input_port())
        if with_snmode:
            a = builder.AddSystem(SNMODESystem(models["R3xS3"], control_period=0.01))
        diagram = builder.Build()
        ctx = diagram.CreateDefaultContext()
        if with_snmode:
            a.get_pose_input_port().FixValue(a.GetMyMutableContextFromRoot(ctx), nan_pose("x"))
        sim = Simulator(diagram, ctx)
        sim.AdvanceTo(3.0)
        if with_snmode:
            rejected = a.get_rejected_count_output_port().Eval(a.GetMyContextFromRoot(ctx))[0]
            assert rejected == 300  # ticks at 0, 0.01, ..., 2.99
        return sim.get_num_steps_taken()

    assert steps(True) == steps(False) == 3000


def test_no_desired_pose_before_the_first_accepted_measurement(models):
    """``has_desired_pose`` is 0 while every measurement so far was rejected (X_WE_desired is
    then the goal: not a pose to drive to), 1 once one is accepted, and stays 1 through later
    rejections (the last accepted desired pose is held)."""
    system = SNMODESystem(models["R3xS3"], control_period=0.01)
    ctx = fixed(system, nan_pose("nan rotation"))
    sim = Simulator(system, ctx)
    sim.AdvanceTo(0.025)
    assert outputs(system, ctx)["has"] == 0
    good = pose(P_E + [0.05, 0.0, 0.0], Q_E)
    system.get_pose_input_port().FixValue(ctx, good)
    assert outputs(system, ctx)["has"] == 1
    system.get_pose_input_port().FixValue(ctx, nan_pose("nan rotation"))
    assert outputs(system, ctx)["has"] == 0  # no update has stored the good one yet
    system.get_pose_input_port().FixValue(ctx, good)
    sim.AdvanceTo(0.035)  # the update at 0.03 stores it
    system.get_pose_input_port().FixValue(ctx, nan_pose("nan rotation"))
    out = outputs(system, ctx)
    assert out["has"] == 1
    np.testing.assert_allclose(out["X"].translation(), P_E + [0.05, 0.0, 0.0], atol=0.01)


def test_one_field_evaluation_per_measured_pose(models, monkeypatch):
    """Reading every output, updating the state and reading them again evaluates f once: the
    evaluation is cached per measured pose, and the system's own updates do not invalidate
    it (logging V or the goal error at the update times costs no second evaluation)."""
    rt = models["R3xS3"]
    calls = []
    f_single = rt.f_single
    monkeypatch.setattr(rt, "f_single", lambda x: calls.append(1) or f_single(x))
    system = SNMODESystem(rt, control_period=0.01)
    ctx = fixed(system, pose(P_E + [0.1, 0.0, 0.0], near(Q_E, 0.3, np.random.default_rng(8))))
    first = outputs(system, ctx)
    assert len(calls) == 1
    sim = Simulator(system, ctx)
    sim.AdvanceTo(0.035)  # initialisation and four updates change the state
    again = outputs(system, ctx)
    assert len(calls) == 1
    assert again["X"].IsExactlyEqualTo(first["X"])
    np.testing.assert_array_equal(again["V_WE"], first["V_WE"])
    system.get_pose_input_port().FixValue(ctx, pose(P_E, Q_E))  # a new measurement
    outputs(system, ctx)
    assert len(calls) == 2


def test_no_direct_feedthrough_to_the_count_and_declared_feedthrough_elsewhere(models):
    system = SNMODESystem(models["R3xS3"])
    rejected = system.get_rejected_count_output_port().get_index()
    assert not system.HasDirectFeedthrough(0, rejected)
    assert system.HasDirectFeedthrough(0, system.get_X_WE_desired_output_port().get_index())


# --- construction --------------------------------------------------------------------------------
@pytest.mark.parametrize("spec", ["R2", "R3", "SPD2", "S2", "(R3xS3)^2"])
def test_other_manifolds_are_refused_by_name(tmp_path, spec):
    m = get_manifold(spec)
    rt = save_model(spec, m.origin(), tmp_path)
    with pytest.raises(ValueError) as e:
        SNMODESystem(rt)
    msg = str(e.value)
    assert repr(spec) in msg and all(repr(s) in msg for s in SUPPORTED_MANIFOLDS)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"control_period": 0.0}, "control_period"),
        ({"control_period": float("nan")}, "control_period"),
        ({"speed": -1.0}, "speed"),
        ({"position_scale": 0}, "position_scale"),
        ({"pose_input": "q"}, "pose_input"),
        ({"pose_input": "body_poses"}, "body_index"),
        ({"body_index": 1}, "body_poses"),
    ],
)
def test_invalid_options_are_refused(models, kwargs, match):
    with pytest.raises(ValueError, match=match):
        SNMODESystem(models["R3xS3"], **kwargs)


# --- the plant-connected variant -----------------------------------------------------------------
def test_body_poses_from_a_plant(models):
    rt = models["R3xS3"]
    builder = DiagramBuilder()
    plant = builder.AddSystem(MultibodyPlant(0.0))
    body = plant.AddRigidBody("link", SpatialInertia.SolidSphereWithMass(1.0, 0.1))
    X_BE = RigidTransform(RotationMatrix.MakeXRotation(0.4), [0.0, 0.0, 0.1])
    frame_E = plant.AddFrame(FixedOffsetFrame("tcp", body.body_frame(), X_BE))
    plant.Finalize()
    system = AddSNMODESystem(builder, rt, plant, frame_E, control_period=0.02)
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    X_WB = pose(P_E + [0.2, 0.1, -0.1], near(Q_E, 0.7, np.random.default_rng(5)))
    plant.SetFreeBodyPose(plant.GetMyMutableContextFromRoot(ctx), body, X_WB)
    got = outputs(system, system.GetMyContextFromRoot(ctx))
    alone = SNMODESystem(rt, control_period=0.02)
    want = outputs(alone, fixed(alone, X_WB.multiply(X_BE)))
    np.testing.assert_allclose(got["V_WE"], want["V_WE"], atol=1e-12)
    assert got["X"].IsNearlyEqualTo(want["X"], 1e-12)
    assert system.get_name() == "snmode"
    assert system.get_pose_input_port().get_name() == "body_poses"


# --- closed kinematic loops --------------------------------------------------------------------
class PoseIntegrator(LeafSystem):
    """Integrates a spatial velocity ``[w_W; v_W]`` into a pose every ``dt`` (exact rotation
    exponential, world frame): a robot that does what it is told."""

    def __init__(self, X0: RigidTransform, dt: float):
        super().__init__()
        q0 = X0.rotation().ToQuaternion().wxyz()
        self._x = self.DeclareDiscreteState(np.concatenate([X0.translation(), q0]))
        self._V = self.DeclareVectorInputPort("V_WE", 6)
        self.DeclarePeriodicDiscreteUpdateEvent(dt, 0.0, self._step)
        self.DeclareAbstractOutputPort(
            "X_WE",
            lambda: AbstractValue.Make(RigidTransform()),
            self._pose,
            prerequisites_of_calc={self.discrete_state_ticket(self._x)},
        )
        self.dt = dt

    def _step(self, context, state):
        x = context.get_discrete_state(self._x).get_value()
        V = self._V.Eval(context)
        w = V[:3] * self.dt
        n = np.linalg.norm(w)
        dq = np.concatenate([[np.cos(n / 2)], np.sinc(n / (2 * np.pi)) * w / 2])
        q = quat_mul(dq, x[3:])
        state.get_mutable_vector(self._x).SetFromVector(
            np.concatenate([x[:3] + self.dt * V[3:], q / np.linalg.norm(q)])
        )

    def _pose(self, context, out):
        x = context.get_discrete_state(self._x).get_value()
        out.set_value(RigidTransform(RotationMatrix(Quaternion(x[3:])), x[:3]))


class PoseFollower(LeafSystem):
    """Jumps to the desired pose every ``dt``: an ideal differential-IK integrator."""

    def __init__(self, X0: RigidTransform, dt: float):
        super().__init__()
        self._X = self.DeclareAbstractState(AbstractValue.Make(X0))
        self._X_des = self.DeclareAbstractInputPort("X_WE_desired", AbstractValue.Make(X0))
        self.DeclarePeriodicUnrestrictedUpdateEvent(dt, 0.0, self._step)
        self.DeclareStateOutputPort("X_WE", self._X)

    def _step(self, context, state):
        state.get_mutable_abstract_state(int(self._X)).set_value(self._X_des.Eval(context))


def closed_loop(rt, X0, dt, T, follower: bool):
    builder = DiagramBuilder()
    motion = builder.AddSystem(SNMODESystem(rt, control_period=dt))
    robot = builder.AddSystem(PoseFollower(X0, dt) if follower else PoseIntegrator(X0, dt))
    builder.Connect(robot.get_output_port(), motion.get_pose_input_port())
    if follower:
        builder.Connect(motion.get_X_WE_desired_output_port(), robot.get_input_port())
    else:
        builder.Connect(motion.get_V_WE_desired_output_port(), robot.get_input_port())
    V_log = LogVectorOutput(motion.get_V_output_port(), builder, dt)
    err_log = LogVectorOutput(motion.get_goal_error_output_port(), builder, dt)
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(T)
    ctx = sim.get_context()
    return (
        V_log.FindLog(ctx).data()[0],
        err_log.FindLog(ctx).data(),
        robot.get_output_port().Eval(robot.GetMyContextFromRoot(ctx)),
    )


@pytest.mark.parametrize("spec", ["R3xS3", "S3"])
def test_closed_loop_converges_with_decreasing_V(models, spec):
    """Integrating V_WE_desired into the pose fed back: the untrained model is stable by
    construction. The guarantee L_f V <= -alpha V is for continuous time; Euler at 100 Hz keeps
    V decreasing over every 0.1 s, with rises of a few % at single steps late in the run, where
    the field is stiff (V ~ 1e-7, near where the ReHU term of V vanishes and grad V is small)."""
    rt = models[spec]
    dt, T = 0.01, 10.0
    X0 = pose(P_E + [0.3, -0.2, 0.1], near(Q_E, 1.0, np.random.default_rng(6)))
    V, err, X_T = closed_loop(rt, X0, dt, T, follower=False)
    assert len(V) >= T / dt
    assert np.all(V[10:] < V[:-10]), "V must decrease along the loop"
    assert V[-1] < np.exp(-0.5 * rt.alpha * T) * V[0]
    assert err[1, -1] < 0.02 * err[1, 0]
    if spec == "S3":
        np.testing.assert_allclose(X_T.translation(), X0.translation(), atol=1e-12)
        np.testing.assert_allclose(err[0], 0, atol=1e-12)
    else:
        assert err[0, -1] < 0.1 * err[0, 0]


def test_closed_loops_through_the_pose_and_the_velocity_are_exp_euler(models):
    """Following X_WE_desired, or integrating V_WE_desired, moves the pose along the model's
    own Exp-Euler solution, x_{k+1} = exp_{x_k}(dt f(x_k)): no extra period of delay."""
    rt = models["R3xS3"]
    dt, n = 0.01, 50
    X0 = pose(P_E + [0.2, 0.2, -0.1], near(Q_E, 0.9, np.random.default_rng(7)))
    x = rt.prepare(np.concatenate([X0.translation(), X0.rotation().ToQuaternion().wxyz()]))
    for _ in range(n):
        x = rt.align(rt.manifold.exp(x, dt * rt.f(x)))
    X_euler = pose(x[:3], x[3:])
    for follower in (True, False):
        *_, X_T = closed_loop(rt, X0, dt, (n - 0.5) * dt, follower)  # updates at 0 .. (n-1) dt
        assert X_T.IsNearlyEqualTo(X_euler, 1e-9), follower


def test_a_sample_and_hold_in_between_would_halve_the_speed(models):
    """Why the outputs are computed from the input rather than held in state: with a
    zero-order hold of X_WE_desired between, the follower after 2T is where it is after T
    without (two interleaved Euler chains, each one step per two periods)."""
    rt = models["R3xS3"]
    dt = 0.01
    X0 = pose(P_E + [0.3, -0.2, 0.1], near(Q_E, 1.0, np.random.default_rng(6)))

    def run(T, hold):
        builder = DiagramBuilder()
        motion = builder.AddSystem(SNMODESystem(rt, control_period=dt))
        robot = builder.AddSystem(PoseFollower(X0, dt))
        builder.Connect(robot.get_output_port(), motion.get_pose_input_port())
        src = motion.get_X_WE_desired_output_port()
        if hold:
            zoh = builder.AddSystem(ZeroOrderHold(dt, AbstractValue.Make(RigidTransform())))
            builder.Connect(src, zoh.get_input_port())
            src = zoh.get_output_port()
        builder.Connect(src, robot.get_input_port())
        sim = Simulator(builder.Build())
        sim.AdvanceTo(T)
        return robot.get_output_port().Eval(robot.GetMyContextFromRoot(sim.get_context()))

    direct, held = run(0.25, hold=False), run(0.5, hold=True)
    assert held.IsNearlyEqualTo(direct, 1e-12)
    assert not run(0.25, hold=True).IsNearlyEqualTo(direct, 1e-3)
