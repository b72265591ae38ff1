"""Rollouts of the closed loop (diagrams/rollout.py): convergence from small perturbations,
tracking of the model's own Euler solution, one Simulator reused exactly, V in one batch, the
default start, S3 models, and bad input (missing or wrong-manifold model, unreachable goal, bad
starts, NaN measurements held, a stuck IK integrator stopped)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pydrake")
pytest.importorskip("torch")

from loop_models import Q_GOAL, make_models, save_model, tcp_pose  # noqa: E402

from diagrams.reference import ReferenceLimits  # noqa: E402
from diagrams.rollout import STUCK_WINDOW, RolloutRunner, simulate_rollout  # noqa: E402

DURATION = 2.5


@pytest.fixture(scope="module")
def models(tmp_path_factory, panda_cache_root):
    return make_models(tmp_path_factory.mktemp("loop-models"), panda_cache_root)


@pytest.fixture(scope="module")
def runner(models, panda_cache_root):
    return RolloutRunner(models["R3xS3"], cache=panda_cache_root)


# --- rollouts ---------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "kwargs", [{"perturb_pose": (0.02, 5.0), "seed": 0}, {"perturb_joints": 0.1, "seed": 1}]
)
def test_a_rollout_converges_from_a_small_perturbation(runner, kwargs):
    r = runner.run(q0=Q_GOAL, duration=DURATION, **kwargs)
    assert r.status == "converged" and r.converged
    assert r.position_error[0] > 0.005 or r.angle_error[0] > 2.0  # it really started away
    assert r.final_position_error < 1e-3 and r.final_orientation_error < 0.2
    # measured: converged (2 mm, 1 deg) at 1.44-1.50 s (control 20 ms; 1.47-1.52 s at 10 ms)
    assert 0.5 < r.convergence_time < 2.2
    assert np.all(r.position_error[r.times >= r.convergence_time] <= 2e-3)
    # V along the measured trajectory: down by orders of magnitude, no rise beyond round-off
    assert r.V[-1] < 1e-3 * r.V[0]
    assert r.max_V_increase_relative < 1e-3
    assert r.min_joint_margin > 0.1 and r.joint_margins.shape == (7,)
    assert r.q.shape == (len(r.times), 7) and r.poses.shape == (len(r.times), 7)
    np.testing.assert_allclose(np.diff(r.times), runner.loop.control_period, atol=1e-9)
    assert r.rejected_measurements == 0 and r.diff_ik_failures == 0
    assert r.wall_time > 0 and r.real_time_factor == pytest.approx(DURATION / r.wall_time)


def test_the_arm_follows_the_models_own_euler_solution(runner):
    """The controller choice: the measured TCP stays within 3 mm (a tenth of the distance to go)
    and 0.3 deg of the model's Exp-Euler solution at the control period (a perfect kinematic
    robot) from the same start. Measured (control 20 ms): 1.95 mm / 0.10 deg at most, at the
    start of the motion (the arm starts at rest, the field at full speed), 0.27 mm at the end
    (10 ms: 2.0 mm / 0.10 deg, 0.25 mm)."""
    r = runner.run(q0=Q_GOAL, duration=1.5, perturb_pose=(0.03, 8.0), seed=3)
    model, dt = runner.model, runner.loop.control_period
    x = model.align(r.poses[0])
    euler = [x]
    for _ in range(len(r.times) - 1):
        x = model.align(model.manifold.exp(x, dt * model.f_single(x)))
        euler.append(x)
    euler = np.array(euler)
    dev_p = np.linalg.norm(r.poses[:, :3] - euler[:, :3], axis=1)
    dev_q = np.degrees(
        2 * np.arccos(np.clip(np.abs(np.sum(r.poses[:, 3:] * euler[:, 3:], 1)), 0, 1))
    )
    assert r.position_error[0] > 0.02  # a real motion, not a rest
    assert dev_p.max() < min(3e-3, 0.1 * r.position_error[0]), dev_p.max()
    assert dev_q.max() < 0.3, dev_q.max()


def test_one_simulator_reused_gives_identical_rollouts(runner, models, panda_cache_root):
    a = runner.run(q0=Q_GOAL, duration=1.0, perturb_joints=0.05, seed=7)
    b = runner.run(q0=Q_GOAL, duration=1.0, perturb_joints=0.05, seed=7)
    fresh = simulate_rollout(
        models["R3xS3"],
        q0=Q_GOAL,
        duration=1.0,
        perturb_joints=0.05,
        seed=7,
        cache=panda_cache_root,
    )
    for other in (b, fresh):
        np.testing.assert_array_equal(a.q, other.q)
        np.testing.assert_array_equal(a.poses, other.poses)
        np.testing.assert_array_equal(a.V, other.V)


def test_batch_V_equals_the_systems_V_port(models, panda_cache_root):
    runner = RolloutRunner(models["R3xS3"], log_snmode=True, cache=panda_cache_root)
    r = runner.run(q0=Q_GOAL, duration=0.5, perturb_pose=(0.02, 5.0), seed=0)
    ctx = runner.simulator.get_context()
    logged = runner.loop.V_logger.FindLog(ctx).data()[0]
    errors = runner.loop.error_logger.FindLog(ctx).data()
    np.testing.assert_allclose(r.V, logged[: len(r.V)], rtol=1e-10, atol=1e-15)
    np.testing.assert_allclose(r.position_error, errors[0, : len(r.V)], atol=1e-12)
    np.testing.assert_allclose(np.radians(r.angle_error), errors[1, : len(r.V)], atol=1e-9)


def test_default_start_is_the_first_demo_pose(tmp_path, models, panda_cache_root):
    x_e = models["x_e"]
    start = tcp_pose(Q_GOAL + np.array([0.0, -0.2, 0.0, -0.2, 0.0, 0.2, 0.1]), panda_cache_root)
    demos = np.stack([start, x_e])[None]  # one demo of two samples
    path = save_model(tmp_path / "demo.npz", "R3xS3", x_e, demos=demos)
    runner = RolloutRunner(path, cache=panda_cache_root)
    q0 = runner.start()
    X = runner.fk(q0)
    np.testing.assert_allclose(X.translation(), start[:3], atol=2e-4)
    r = runner.run(duration=0.2)
    np.testing.assert_allclose(r.q0, q0)


def test_an_s3_model_turns_the_hand_and_holds_its_position(models, panda_cache_root):
    r = simulate_rollout(
        models["S3"],
        q0=Q_GOAL,
        duration=DURATION,
        perturb_pose=(0.02, 8.0),
        seed=2,
        cache=panda_cache_root,
    )
    assert r.converged, r.summary()
    np.testing.assert_allclose(r.goal[:3], r.poses[0, :3])
    assert np.max(np.linalg.norm(r.poses[:, :3] - r.poses[0, :3], axis=1)) < 2e-3


# --- bad input --------------------------------------------------------------------------------
def test_a_missing_model_file_is_a_clear_error(tmp_path):
    with pytest.raises(ValueError, match="model file not found"):
        RolloutRunner(tmp_path / "nothing.npz")


def test_a_model_on_another_manifold_is_refused(models):
    with pytest.raises(ValueError, match="manifold is 'R3'.*R3xS3"):
        simulate_rollout(models["R3"])


def test_an_unreachable_goal_is_refused_before_simulating(models, panda_cache_root):
    with pytest.raises(ValueError, match="out of the Panda's reach"):
        RolloutRunner(models["far"], cache=panda_cache_root)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"q0": np.full(7, np.nan)}, "q0"),
        ({"q0": np.zeros(3)}, "q0"),
        ({"duration": 0.0}, "duration"),
        ({"perturb_joints": -0.1}, "perturb_joints"),
        ({"perturb_pose": (0.01,)}, "perturb_pose"),
        ({"X_WE0": [2.0, 0, 0.5, 1, 0, 0, 0]}, "start pose X_WE0 is out of reach"),
    ],
)
def test_bad_starts_are_clear_errors(runner, kwargs, match):
    with pytest.raises(ValueError, match=match):
        runner.run(**kwargs)


def test_nan_measurements_are_held_then_the_motion_goes_on(models, panda_cache_root):
    """0.3 s of NaN TCP measurements mid-motion: the sNMODE rejects and counts them and holds
    the last desired pose (the arm stops), then converges once they are good again."""
    runner = RolloutRunner(models["R3xS3"], measurement_fault=(0.3, 0.6), cache=panda_cache_root)
    r = runner.run(q0=Q_GOAL, duration=DURATION, perturb_pose=(0.03, 8.0), seed=4)
    dt = runner.loop.control_period
    assert r.rejected_measurements == round(0.3 / dt)  # one per tick in [0.3, 0.6)
    assert np.all(np.isfinite(r.q)) and np.all(np.isfinite(r.V))
    # the TCP (logged from the plant, not from the faulty measurement) stops within 0.1 s at the
    # last desired pose, one Euler step ahead of the last accepted measurement (measured, control
    # 20 ms: 0.99 mm travelled in the fault, 0.08 mm per tick from 0.4 s on against 0.70 mm per
    # tick before; 10 ms: 0.4 mm, 0.04 against 0.34 mm per tick)
    fault = (r.times >= 0.3) & (r.times < 0.6)
    spread = np.linalg.norm(r.poses[fault, :3] - r.poses[fault][0, :3], axis=1)
    assert spread.max() < 1.5e-3, spread.max()
    held = r.poses[(r.times >= 0.4) & (r.times < 0.6)]
    moving = r.poses[(r.times >= 0.1) & (r.times < 0.3)]
    step = lambda x: np.max(np.linalg.norm(np.diff(x[:, :3], axis=0), axis=1))  # noqa: E731
    assert step(held) < 0.25 * step(moving), (step(held), step(moving))
    # and moves on afterwards
    assert r.converged, r.summary()
    assert r.position_error[r.times >= 0.6][0] > 2e-3


def test_nan_from_the_start_holds_the_arm_then_it_converges(models, panda_cache_root):
    """NaN measurements from t = 0 for 0.3 s: the sNMODE has no desired pose at all (its
    X_WE_desired is then the goal), so the loop holds the joints where they are instead of
    following the IK integrator towards the goal: the arm does not move, then starts when the
    measurements are good and converges. Measured: 0.0 mm moved during the fault (before the
    hold existed: 7 mm towards the goal), converged at 1.72 s (1.42 s without the fault)."""
    runner = RolloutRunner(models["R3xS3"], measurement_fault=(0.0, 0.3), cache=panda_cache_root)
    r = runner.run(q0=Q_GOAL, duration=DURATION, perturb_pose=(0.03, 8.0), seed=4)
    dt = runner.loop.control_period
    assert r.rejected_measurements == round(0.3 / dt)  # one per tick in [0, 0.3)
    fault = r.times < 0.3
    moved = np.linalg.norm(r.poses[fault, :3] - r.poses[0, :3], axis=1)
    assert moved.max() < 1e-3, moved.max()
    assert np.max(np.abs(r.q[fault] - r.q0)) < 1e-6
    assert r.position_error[0] > 0.02  # there was a way to go
    assert r.diff_ik_failures == 0  # the IK integrator's command is not followed while holding
    # it proceeds once the measurements are good, and converges
    after = r.times >= 0.3 + 3 * dt
    assert np.linalg.norm(r.poses[after][0, :3] - r.poses[0, :3]) > 1e-3
    assert r.converged and r.status == "converged", r.summary()
    assert 0.3 < r.convergence_time < DURATION


def test_one_field_evaluation_per_tick_and_one_simulator_step_per_plant_step(
    models, panda_cache_root, monkeypatch
):
    """The sNMODE's ticks coincide with the IK integrator's and the plant's (offset 0): a 1-s
    rollout takes 1000 simulator steps, and the field is evaluated once per tick, also with V
    and the goal error logged in the diagram. Before (sNMODE offset = period, sampled plant
    output ports; control 10 ms): 1017 steps, its ticks split from the others by rounding, and
    103 evaluations for 100 ticks, 204 with V and the goal error logged."""
    import diagrams.rollout as rollout

    # the model's own path, measured after the run, evaluates f too: not counted here
    monkeypatch.setattr(rollout, "model_path", lambda m, x0, t: np.repeat(x0[None], len(t), 0))
    runner = RolloutRunner(models["R3xS3"], log_snmode=True, cache=panda_cache_root)
    model = runner.model
    calls = []
    f_single = model.f_single
    model.f_single = lambda x: calls.append(1) or f_single(x)
    try:
        r = runner.run(q0=Q_GOAL, duration=1.0, perturb_pose=(0.02, 5.0), seed=0)
    finally:
        del model.f_single
    ticks = round(1.0 / runner.loop.control_period)
    assert runner.simulator.get_num_steps_taken() == round(1.0 / runner.loop.time_step)
    # ticks at 0 .. 1 - dt, and the loggers' last sample at t = 1
    assert len(calls) == ticks + 1
    ctx = runner.simulator.get_context()
    assert runner.loop.V_logger.FindLog(ctx).num_samples() == len(r.times) == ticks + 1


def test_a_stuck_ik_integrator_stops_the_rollout(models, panda_cache_root):
    """Joint speeds capped at 1e-5 of the limits: every commanded step needs scaling far below
    the stuck threshold; the monitor stops the run after half a second."""
    runner = RolloutRunner(
        models["R3xS3"], limits=ReferenceLimits(velocity_fraction=1e-5), cache=panda_cache_root
    )
    r = runner.run(q0=Q_GOAL, duration=3.0, perturb_pose=(0.03, 8.0), seed=0)
    assert r.status == "stuck" and not r.converged
    # stopped once half the ticks of the last STUCK_WINDOW seconds failed
    ticks = round(STUCK_WINDOW / runner.loop.control_period)
    assert r.simulated < 1.0 and r.diff_ik_failures >= ticks / 2


def test_the_path_deviation_is_measured_against_the_models_own_flow(runner):
    """The rollout's path deviation is the largest distance from the model's own flow from the
    same start (`model_path`), which at the control period's substeps agrees with a plain
    Exp-Euler at 1 ms to well under a millimetre."""
    from diagrams.rollout import model_path

    r = runner.run(q0=Q_GOAL, duration=1.5, perturb_pose=(0.03, 8.0), seed=3)
    model = runner.model
    flow = model_path(model, r.poses[0].copy(), r.times)
    x, fine = r.poses[0].copy(), [r.poses[0].copy()]
    for _ in range(len(r.times) - 1):
        for _ in range(20):
            x = model.manifold.exp(x, 1e-3 * model.f_single(x))
        fine.append(x)
    fine = np.array(fine)
    assert np.max(np.linalg.norm(flow[:, :3] - fine[:, :3], axis=1)) < 2e-4
    dev = np.max(np.linalg.norm(r.poses[:, :3] - flow[:, :3], axis=1))
    assert r.path_deviation == pytest.approx(dev, rel=1e-12)
    assert 0 < r.path_deviation < 3e-3 and 0 <= r.path_deviation_deg < 0.5
