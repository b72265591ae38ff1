"""Rollouts of the closed loop (`diagrams.builder`) from perturbed starts, and what they measure.

    result = simulate_rollout("motion.npz", perturb_pose=(0.05, 10.0), seed=0)
    print(result.final_position_error, result.convergence_time, result.max_V_increase)

    runner = RolloutRunner("motion.npz")          # one diagram and one Simulator ...
    results = [runner.run(perturb_joints=0.1, seed=s) for s in range(20)]   # ... many rollouts

`RolloutRunner` builds the diagram once and reuses one `Simulator`: every rollout resets the
context to the default one (``SetTimeStateAndParametersFrom``), sets the start, clears the logs
and calls ``Initialize()`` (DESIGN.md §8: bit-identical to a fresh simulator).

Before anything is simulated the runner checks its inputs: the model file (missing, unreadable,
or on a manifold the arm cannot follow: ValueError), the goal pose (solved by inverse
kinematics within the joint limits: unreachable -> ValueError), the start (finite, reachable).
During the run the loop's `diagrams.reference.StuckMonitor` looks at the IK integrator at every
control tick (a publish event in the diagram, not a per-step simulator monitor): if it reports
"stuck" or "no solution" on at least half of the last `STUCK_WINDOW` seconds' ticks, the
rollout stops early with ``status = "stuck"``; a non-finite plant state stops it with
``"diverged"``. Drake errors inside the run come out as RuntimeError naming the time.
Non-finite measurements reach the sNMODE only through the `Scenario`'s
``measurement_fault``: the `SNMODESystem` then holds the last accepted desired pose (zero
velocity) and counts them (`RolloutResult.rejected_measurements`); before any accepted
measurement there is no desired pose, and the loop holds the joints where they are
(`ClosedLoop.holding`; those ticks do not count for the stuck monitor).

Errors along the run are measured from the logged TCP pose (every control period): position
error in metres to the goal position (for an S3 model, to the position held), orientation error
as the rotation angle in degrees; ``V`` is the model's Lyapunov function at the logged poses,
evaluated in one batch afterwards (the same values the system's ``V`` port gives at the
samples).
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis, Quaternion
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.analysis import Simulator

from diagrams.builder import ClosedLoop, as_model, build_closed_loop
from diagrams.ik import IKError, solve_pose_ik
from diagrams.scenario import Scenario
from snmode_drake.checks import check_positive
from snmode_drake.quaternion import quat_mul, sign_continuous
from snmode_drake.runtime import Model
from snmode_drake.runtime.field import component_kinds
from snmode_drake.runtime.single_point import exp_at

if TYPE_CHECKING:
    from diagrams.task import TaskOutcome

#: convergence: the error must stay within these from some time on (m, deg)
CONVERGED_POSITION = 2e-3
CONVERGED_ANGLE_DEG = 1.0
#: seconds of IK-integrator history the stuck monitor looks at
STUCK_WINDOW = 0.5
#: inverse-kinematics tolerances for starts and the goal check (m, rad)
IK_POS_TOL = 1e-4
IK_ANGLE_TOL = 1e-3
#: extra seeds (besides the start and the ready pose) for the goal's reachability check
GOAL_IK_SEEDS = 4
#: shelving scene: a start inside the table is lifted by its depth plus this (m), at
#: most this many times (`RolloutRunner.start`)
START_CLEARANCE = 2e-3
START_LIFTS = 3

_CONJ = np.array([1.0, -1.0, -1.0, -1.0])


@dataclass(frozen=True, eq=False)
class RolloutResult:
    """One rollout. Arrays are float64, one row per logged sample (every control period).

    Attributes:
        times: ``(N,)`` s.
        q, v: ``(N, 7)`` joint positions (rad) and velocities (rad/s).
        poses: ``(N, 7)`` TCP poses ``[p (m), q wxyz]``, the quaternions' signs continuous
            along the rollout from the goal's hemisphere (as the sNMODE chooses them,
            `snmode_drake.quaternion.sign_continuous`).
        V: ``(N,)`` the model's Lyapunov function along the measured poses.
        position_error: ``(N,)`` m; angle_error: ``(N,)`` deg.
        final_position_error (m), final_orientation_error (deg): at the last sample.
        convergence_time: s, the first sample time after which the errors stay within
            `CONVERGED_POSITION` and `CONVERGED_ANGLE_DEG`; None if they do not end there.
        max_V_increase: the largest rise of ``V`` between consecutive samples (0 if it never
            rises); ``max_V_increase_relative``: the same divided by ``V`` before the rise.
        joint_margins: ``(7,)`` rad, per joint the smallest distance to a position limit over
            the run; min_joint_margin: their minimum (negative: a limit was crossed).
        path_deviation: m, path_deviation_deg: the largest distance of the measured TCP pose
            from the model's own flow from the same start at the same time (`model_path`):
            how closely the arm moved as the model says, not only where it ended.
        converged: the errors end (and stay) within the tolerances.
        status: ``"converged"``, ``"not converged"``, ``"stuck"`` (stopped: the IK
            integrator could not follow) or ``"diverged"`` (stopped: non-finite plant state).
        rejected_measurements: measurements the sNMODE rejected (held instead).
        diff_ik_failures: control ticks at which the IK integrator reported stuck or no
            solution.
        q0: the start (rad); goal: ``[p (m), q wxyz]`` the goal pose.
        q_lower, q_upper: ``(7,)`` the joints' position limits (rad); alpha: the model's rate.
        duration: s asked for; simulated: s simulated (less when stopped).
        wall_time: s of wall clock for ``Initialize`` + ``AdvanceTo``;
        real_time_factor: ``simulated / wall_time``.
        task: in the shelving scene, the task's outcome (`diagrams.task.TaskOutcome`: the book
            upright on the board, no penetration along the way); None in other scenes.
    """

    times: np.ndarray
    q: np.ndarray
    v: np.ndarray
    poses: np.ndarray
    V: np.ndarray
    position_error: np.ndarray
    angle_error: np.ndarray
    final_position_error: float
    final_orientation_error: float
    convergence_time: float | None
    max_V_increase: float
    max_V_increase_relative: float
    joint_margins: np.ndarray
    min_joint_margin: float
    path_deviation: float
    path_deviation_deg: float
    converged: bool
    status: str
    rejected_measurements: int
    diff_ik_failures: int
    q0: np.ndarray
    goal: np.ndarray
    q_lower: np.ndarray
    q_upper: np.ndarray
    alpha: float
    duration: float
    simulated: float
    wall_time: float
    real_time_factor: float
    task: TaskOutcome | None = None

    def summary(self) -> dict:
        """The scalar figures (and the per-joint margins, start and goal) as a JSON-able dict;
        in the shelving scene also the task's (`TaskOutcome.summary`, keys ``shelving_*``)."""
        out = {
            "status": self.status,
            "converged": bool(self.converged),
            "final_position_error_m": float(self.final_position_error),
            "final_orientation_error_deg": float(self.final_orientation_error),
            "convergence_time_s": self.convergence_time,
            "max_V_increase": float(self.max_V_increase),
            "max_V_increase_relative": float(self.max_V_increase_relative),
            "V_start": float(self.V[0]) if len(self.V) else math.nan,
            "V_end": float(self.V[-1]) if len(self.V) else math.nan,
            "min_joint_margin_rad": float(self.min_joint_margin),
            "path_deviation_m": float(self.path_deviation),
            "path_deviation_deg": float(self.path_deviation_deg),
            "joint_margins_rad": [float(m) for m in self.joint_margins],
            "rejected_measurements": int(self.rejected_measurements),
            "diff_ik_failures": int(self.diff_ik_failures),
            "duration_s": float(self.duration),
            "simulated_s": float(self.simulated),
            "wall_time_s": float(self.wall_time),
            "real_time_factor": float(self.real_time_factor),
            "q0": [float(v) for v in self.q0],
            "goal": [float(v) for v in self.goal],
        }
        if self.task is not None:
            out.update(self.task.summary())
        return out


def pose_from_vector(x) -> RigidTransform:
    """``[p (m), q wxyz]`` (7) -> RigidTransform (the quaternion normalised)."""
    x = np.asarray(x, dtype=np.float64).reshape(-1)
    if x.shape != (7,) or not np.all(np.isfinite(x)) or np.linalg.norm(x[3:]) < 1e-9:
        raise ValueError(f"a pose must be 7 finite numbers [p (m), q wxyz], got {x!r}")
    return RigidTransform(RotationMatrix(Quaternion(x[3:] / np.linalg.norm(x[3:]))), x[:3])


def angle_to(q: np.ndarray, q_ref: np.ndarray) -> np.ndarray:
    """Rotation angles (rad) between unit quaternions ``q (..., 4)`` and ``q_ref (4,)``, either
    sign: ``2 atan2(|Im(conj(q_ref) q)|, |<q, q_ref>|)``."""
    s = np.linalg.norm(quat_mul(q_ref * _CONJ, q)[..., 1:], axis=-1)
    return 2.0 * np.arctan2(s, np.abs(q @ q_ref))


class RolloutRunner:
    """One closed-loop diagram and one `Simulator`, for many rollouts (module docstring).

    Args:
        model: a runtime `Model` or a model file (``R3xS3`` or ``S3``).
        scene: ``"empty"`` or ``"shelving"``.
        meshcat: a `Meshcat` to visualise in (`ClosedLoop.visualizer`), or None.
        stop_when_stuck: stop a rollout whose IK integrator stays stuck (module docstring).
        build_options: ``cache`` (the Panda cache of `build_closed_loop`) and more fields of
            the loop's `diagrams.scenario.Scenario` (``control_period``, ``gains``,
            ``disturbance``, ``measurement_fault``, ...; ``log_snmode`` is off by default).

    Raises ValueError for a model it cannot load or drive, and for an R3xS3 model whose goal
    the arm cannot reach within its joint limits (checked by IK from several seeds).
    """

    def __init__(
        self,
        model: Model | str | os.PathLike,
        *,
        scene: str = "empty",
        meshcat=None,
        stop_when_stuck: bool = True,
        **build_options,
    ):
        self.model = as_model(model)
        cache = build_options.pop("cache", None)
        build_options.setdefault("log_snmode", False)
        self.scenario = Scenario(scene=scene, **build_options)
        self.loop: ClosedLoop = build_closed_loop(
            self.model, self.scenario, meshcat=meshcat, cache=cache
        )
        self.simulator = Simulator(self.loop.diagram)
        self._default_context = self.simulator.get_context().Clone()
        self.stop_when_stuck = bool(stop_when_stuck)
        self.scene = scene
        self._task_check = None
        self._cache = cache
        self._orientation_only = self.model.manifold.name == "S3"
        self._scale = self.loop.snmode.position_scale
        self._ik_context = self.loop.plant.CreateDefaultContext()
        self.goal_q: np.ndarray | None = None
        if not self._orientation_only:
            self.goal_q = self.check_goal(self.goal_pose())

    # --- poses and inverse kinematics -----------------------------------------------------------
    @property
    def panda(self):
        return self.loop.panda

    def goal_pose(self, position=None) -> RigidTransform:
        """The model's goal as a TCP pose in metres (an S3 model's goal orientation at
        ``position``, m)."""
        q_e = self.model.x_e[-4:]
        p = position if self._orientation_only else self.model.x_e[:3] / self._scale
        if p is None:
            raise ValueError("goal_pose: an S3 model's goal needs the held position")
        return RigidTransform(RotationMatrix(Quaternion(q_e / np.linalg.norm(q_e))), p)

    def fk(self, q) -> RigidTransform:
        """The TCP pose at joint positions ``q`` (rad)."""
        return self.loop.fk(q)

    def ik(self, X_WE: RigidTransform, seed) -> np.ndarray:
        """Joint positions putting the TCP at ``X_WE`` (`solve_pose_ik` from ``seed``; IKError
        when it finds none)."""
        n = self.loop.plant.num_positions()
        seed = np.asarray(seed, dtype=np.float64)
        if seed.shape != (n,):
            raise ValueError(f"ik: the seed must have {n} joint positions, got {seed.shape}")
        return solve_pose_ik(
            self.loop.plant,
            self._ik_context,
            self.panda.ee_frame,
            X_WE,
            seed,
            IK_POS_TOL,
            IK_ANGLE_TOL,
        )

    def check_goal(self, X_goal: RigidTransform, seeds=()) -> np.ndarray:
        """Joint positions reaching ``X_goal``, tried from ``seeds``, the ready pose and
        `GOAL_IK_SEEDS` random ones; ValueError naming the pose if none reaches it."""
        panda = self.panda
        rng = np.random.default_rng(0)
        tries = [np.asarray(s, dtype=np.float64) for s in seeds] + [panda.q_ready]
        tries += [rng.uniform(panda.q_lower, panda.q_upper) for _ in range(GOAL_IK_SEEDS)]
        last = None
        for seed in tries:
            try:
                return self.ik(X_goal, seed)
            except IKError as e:
                last = e
        p = np.round(X_goal.translation(), 4).tolist()
        q = np.round(X_goal.rotation().ToQuaternion().wxyz(), 4).tolist()
        raise ValueError(
            f"the model's goal pose p = {p} m, q = {q} (wxyz) is out of the Panda's reach "
            f"within its joint limits (inverse kinematics from {len(tries)} seeds; last: {last})"
        )

    def default_start(self) -> np.ndarray:
        """The start when none is given: IK of the model's first demonstration pose (seeded at
        the ready pose) if the model file has demos, else the ready pose."""
        panda = self.panda
        demos = self.model.demos
        if demos is None or len(demos) == 0:
            return panda.q_ready.copy()
        x = np.asarray(demos[0, 0], dtype=np.float64)
        if self._orientation_only:
            X = RigidTransform(
                RotationMatrix(Quaternion(x / np.linalg.norm(x))),
                self.fk(panda.q_ready).translation(),
            )
        else:
            X = pose_from_vector(np.concatenate([x[:3] / self._scale, x[3:]]))
        try:
            return self.ik(X, panda.q_ready)
        except IKError as e:
            raise ValueError(f"the model's first demonstration pose is out of reach: {e}") from None

    def start(
        self,
        *,
        q0=None,
        X_WE0=None,
        seed: int | None = None,
        perturb_joints: float = 0.0,
        perturb_pose: tuple[float, float] = (0.0, 0.0),
    ) -> np.ndarray:
        """The start of a rollout (rad): ``q0`` (default `default_start`), or IK of the TCP
        pose ``X_WE0`` (RigidTransform or ``[p, q wxyz]``) seeded at ``q0``; then moved by
        ``perturb_pose = (M, DEG)``: the TCP shifted by a uniform offset in ``[-M, M]^3`` m
        and turned about a uniform random axis (world frame) by a uniform angle in ``[-DEG,
        DEG]`` degrees, solved by IK; then each joint moved by a uniform ``[-perturb_joints,
        perturb_joints]`` rad. Clipped into the IK integrator's joint limits. In the shelving
        scene a start whose hand or book is inside the table is then lifted straight up until
        clear (`_lift_clear`): a real arm cannot start inside the table.
        ``seed`` seeds `numpy.random.default_rng`. ValueError for bad values or an unreachable
        start."""
        panda = self.panda
        rng = np.random.default_rng(seed)
        pj = float(perturb_joints)
        try:
            pm, pdeg = (float(v) for v in perturb_pose)
        except (TypeError, ValueError):
            msg = f"perturb_pose must be (metres, degrees), got {perturb_pose!r}"
            raise ValueError(msg) from None
        for name, v in (("perturb_joints", pj), ("perturb_pose metres", pm), ("degrees", pdeg)):
            check_positive(name, v, zero_ok=True)
        if q0 is None:
            q = self.default_start() if X_WE0 is None else panda.q_ready.copy()
        else:
            q = np.asarray(q0, dtype=np.float64).reshape(-1)
            if q.shape != (len(panda.joints),) or not np.all(np.isfinite(q)):
                n = len(panda.joints)
                raise ValueError(f"q0 must be {n} finite joint positions, got {q0!r}")
        if X_WE0 is not None:
            X = X_WE0 if isinstance(X_WE0, RigidTransform) else pose_from_vector(X_WE0)
            try:
                q = self.ik(X, q)
            except IKError as e:
                raise ValueError(f"the start pose X_WE0 is out of reach: {e}") from None
        if pm > 0 or pdeg > 0:
            X = self.fk(q)
            axis = rng.normal(size=3)
            axis /= np.linalg.norm(axis)
            turn = RotationMatrix(AngleAxis(math.radians(rng.uniform(-pdeg, pdeg)), axis))
            X = RigidTransform(
                turn.multiply(X.rotation()), X.translation() + rng.uniform(-pm, pm, size=3)
            )
            try:
                q = self.ik(X, q)
            except IKError as e:
                raise ValueError(
                    f"the perturbed start pose (±{pm:g} m, ±{pdeg:g} deg, seed {seed}) is out of "
                    f"reach: {e}"
                ) from None
        if pj > 0:
            q = q + rng.uniform(-pj, pj, size=q.shape)
        margin = self.loop.limits.joint_margin
        q = np.clip(q, panda.q_lower + margin, panda.q_upper - margin)
        if self.scene == "shelving":
            q = self._lift_clear(q)
        return q

    def _lift_clear(self, q: np.ndarray) -> np.ndarray:
        """In the shelving scene: ``q`` with the TCP lifted straight up (IK from ``q``,
        orientation and x, y kept) until the hand and book are clear of the table
        (`diagrams.task.ShelvingCheck`, within its tolerance), at most `START_LIFTS` times.
        A start inside the shelf, or one no lift clears, stays as it is: the rollout's task
        outcome names it (``start_clear`` false)."""
        from diagrams.task import PENETRATION_TOLERANCE

        check = self.task_check()
        for _ in range(START_LIFTS):
            depth, pair = check.penetration(q)
            if depth <= PENETRATION_TOLERANCE or not pair.endswith("/table"):
                return q
            X = self.fk(q)
            X = RigidTransform(X.rotation(), X.translation() + [0.0, 0.0, depth + START_CLEARANCE])
            try:
                q = self.ik(X, q)
            except IKError:
                return q
        return q

    # --- running ----------------------------------------------------------------------------------
    def run(
        self,
        *,
        q0=None,
        X_WE0=None,
        duration: float = 5.0,
        seed: int | None = None,
        perturb_joints: float = 0.0,
        perturb_pose: tuple[float, float] = (0.0, 0.0),
    ) -> RolloutResult:
        """Simulate one rollout of ``duration`` seconds from `start` (same arguments) and
        measure it (`RolloutResult`). ValueError for bad arguments or an unreachable goal (S3:
        at the start's position); RuntimeError when Drake fails inside the run."""
        duration = check_positive("duration", float(duration), unit="seconds")
        q_start = self.start(
            q0=q0, X_WE0=X_WE0, seed=seed, perturb_joints=perturb_joints, perturb_pose=perturb_pose
        )
        p_start = self.fk(q_start).translation()
        if self._orientation_only:
            self.check_goal(self.goal_pose(p_start), seeds=[q_start])
            goal_p = p_start
        else:
            goal_p = self.model.x_e[:3] / self._scale
        goal = np.concatenate([goal_p, self.model.x_e[-4:]])

        loop, sim = self.loop, self.simulator
        context = sim.get_mutable_context()
        context.SetTimeStateAndParametersFrom(self._default_context)
        loop.set_initial_positions(context, q_start)
        monitor = loop.monitor
        monitor.reset(max(1, int(round(STUCK_WINDOW / loop.control_period))), self.stop_when_stuck)
        start = time.perf_counter()
        try:
            sim.Initialize()
            sim.AdvanceTo(duration)
        except RuntimeError as e:
            raise RuntimeError(
                f"rollout failed inside Drake at t = {context.get_time():.4f} s: {e}"
            ) from e
        wall = time.perf_counter() - start
        result = self._measure(context, q_start, goal, duration, wall, monitor)
        if self.scene == "shelving":
            task = self.task_check().check(result.q, result.times)
            result = dataclasses.replace(result, task=task)
        return result

    def task_check(self):
        """The shelving scene's `diagrams.task.ShelvingCheck` (built on first use)."""
        if self._task_check is None:
            from diagrams.task import ShelvingCheck

            self._task_check = ShelvingCheck(cache=self._cache)
        return self._task_check

    def _measure(self, context, q_start, goal, duration, wall, monitor) -> RolloutResult:
        loop, panda, model = self.loop, self.panda, self.model
        state_log = loop.state_logger.FindLog(context)
        pose_log = loop.pose_logger.FindLog(context)
        times = pose_log.sample_times().copy()
        poses = pose_log.data().T.copy()
        X = state_log.data().T
        n = len(panda.joints)
        m = min(len(times), len(X))
        times, poses, q, v = times[:m], poses[:m], X[:m, :n].copy(), X[:m, n:].copy()
        finite = np.all(np.isfinite(poses), axis=1)
        if np.any(finite):
            poses[finite, 3:] = sign_continuous(poses[finite, 3:], goal[3:])
        pos_err = np.linalg.norm(poses[:, :3] - goal[:3], axis=1)
        ang_err = np.degrees(angle_to(poses[:, 3:], goal[3:]))
        V = np.full(m, np.nan)
        if np.any(finite):
            if self._orientation_only:
                x = poses[finite, 3:]
            else:
                x = np.concatenate([self._scale * poses[finite, :3], poses[finite, 3:]], axis=1)
            x[:, -4:] /= np.linalg.norm(x[:, -4:], axis=1, keepdims=True)
            V[finite] = model.V(x)
        ok = (pos_err <= CONVERGED_POSITION) & (ang_err <= CONVERGED_ANGLE_DEG)
        bad = np.nonzero(~ok)[0]
        if m == 0 or (len(bad) and bad[-1] == m - 1):
            t_conv = None
        else:
            t_conv = float(times[bad[-1] + 1]) if len(bad) else float(times[0])
        dV = np.diff(V[finite]) if np.sum(finite) > 1 else np.zeros(0)
        rise = float(max(0.0, np.max(dV))) if len(dV) else 0.0
        if len(dV):
            Vb = V[finite][:-1]
            rel = np.where(dV > 0, dV / np.maximum(Vb, np.finfo(float).tiny), 0.0)
            rise_rel = float(np.max(rel))
        else:
            rise_rel = 0.0
        qf = q[np.all(np.isfinite(q), axis=1)]
        if len(qf):
            margins = np.min(np.minimum(qf - panda.q_lower, panda.q_upper - qf), axis=0)
        else:
            margins = np.full(n, np.nan)
        rejected = loop.snmode.get_rejected_count_output_port().Eval(
            loop.snmode.GetMyContextFromRoot(context)
        )[0]
        converged = t_conv is not None and monitor.status is None
        status = monitor.status or ("converged" if converged else "not converged")
        dev_p = dev_q = math.nan
        if m and np.all(finite):
            x0 = poses[0, 3:] if self._orientation_only else poses[0].copy()
            if not self._orientation_only:
                x0[:3] *= self._scale
            flow = model_path(model, x0, times)
            if not self._orientation_only:
                dev_p = float(
                    np.max(np.linalg.norm(flow[:, :3] / self._scale - poses[:, :3], axis=1))
                )
            else:
                dev_p = float(np.max(np.linalg.norm(poses[:, :3] - poses[0, :3], axis=1)))
            cos = np.abs(np.sum(flow[:, -4:] * poses[:, 3:], axis=1))
            dev_q = float(np.degrees(2 * np.arccos(np.clip(np.min(cos), 0.0, 1.0))))
        simulated = float(context.get_time())
        return RolloutResult(
            times=times,
            q=q,
            v=v,
            poses=poses,
            V=V,
            position_error=pos_err,
            angle_error=ang_err,
            final_position_error=float(pos_err[-1]) if m else math.nan,
            final_orientation_error=float(ang_err[-1]) if m else math.nan,
            convergence_time=t_conv,
            max_V_increase=rise,
            max_V_increase_relative=rise_rel,
            joint_margins=margins,
            min_joint_margin=float(np.min(margins)),
            path_deviation=dev_p,
            path_deviation_deg=dev_q,
            converged=bool(converged),
            status=status,
            rejected_measurements=int(rejected),
            diff_ik_failures=int(monitor.failures),
            q0=np.asarray(q_start, dtype=np.float64),
            goal=goal,
            q_lower=panda.q_lower.copy(),
            q_upper=panda.q_upper.copy(),
            alpha=float(model.alpha),
            duration=float(duration),
            simulated=simulated,
            wall_time=float(wall),
            real_time_factor=simulated / wall if wall > 0 else math.inf,
        )


#: Exp-Euler steps of `model_path` per logged sample
MODEL_PATH_SUBSTEPS = 10


def model_path(model: Model, x0: np.ndarray, times: np.ndarray) -> np.ndarray:
    """The model's own flow from the model point ``x0`` (model units), sampled at ``times``
    (s, from ``times[0]``): Exp-Euler with `MODEL_PATH_SUBSTEPS` steps per sample interval,
    the quaternion's sign continuous from ``x0``'s. Once a step moves less than 1e-12 the
    point is held (the flow has converged). Returns ``(len(times), *point_shape)``."""
    m = model.manifold
    kinds = component_kinds(m)
    if kinds is not None and all(k in "RS" for k, _ in kinds):  # R^n x S^n: flat points
        spheres = [s for k, s in kinds if k == "S"]

        def exp(x, u):
            return exp_at(x, u, spheres)
    else:
        exp = m.exp
    x = np.array(x0, dtype=np.float64)
    out = np.empty((len(times),) + x.shape)
    out[0] = x
    still = False
    for k in range(1, len(times)):
        if not still:
            h = (times[k] - times[k - 1]) / MODEL_PATH_SUBSTEPS
            for _ in range(MODEL_PATH_SUBSTEPS):
                u = h * model.f_single(x)
                x = exp(x, u)
            still = float(np.max(np.abs(u))) < 1e-12
        out[k] = x
    return out


def simulate_rollout(
    model: Model | str | os.PathLike,
    *,
    q0=None,
    X_WE0=None,
    duration: float = 5.0,
    seed: int | None = None,
    perturb_joints: float = 0.0,
    perturb_pose: tuple[float, float] = (0.0, 0.0),
    scene: str = "empty",
    meshcat=None,
    **build_options,
) -> RolloutResult:
    """One rollout of ``model`` (a model file or runtime `Model`) on a fresh `RolloutRunner`
    (see `RolloutRunner` and `RolloutRunner.run` for the arguments; ``build_options``: fields
    of the loop's `Scenario` and ``cache``). For many rollouts make one runner and call its
    ``run``."""
    runner = RolloutRunner(model, scene=scene, meshcat=meshcat, **build_options)
    return runner.run(
        q0=q0,
        X_WE0=X_WE0,
        duration=duration,
        seed=seed,
        perturb_joints=perturb_joints,
        perturb_pose=perturb_pose,
    )
