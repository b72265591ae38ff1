"""Pose inverse kinematics: `solve_pose_ik` finds joint positions that put a frame at a target
pose within position and angle tolerances and inside the plant's joint limits (pydrake
`InverseKinematics` + `Solve`)."""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame
from pydrake.solvers import IpoptSolver, SnoptSolver, Solve, SolverOptions
from pydrake.systems.framework import Context

# The solver meets a bound only to its feasibility tolerance, and for the orientation bound
# (trace form, 1 + 2 cos(angle) >= 1 + 2 cos(angle_tol)) SNOPT's default 1e-6 is worth
# sqrt(angle_tol^2 + 1e-6) - angle_tol, ~4e-4 rad at 1e-3. So the bounds handed to the solver
# are a share of the tolerances, met to FEASIBILITY_TOL; a result that still misses the
# tolerances is solved again from itself with the next, smaller share.
BOUND_SHARES = (0.9, 0.5, 0.25)
FEASIBILITY_TOL = 1e-8


class IKError(RuntimeError):
    """No joint positions within the limits reach the target within the tolerances (from the
    given seed)."""


def solve_pose_ik(
    plant: MultibodyPlant,
    plant_context: Context,
    frame_E: Frame,
    X_WE_target: RigidTransform,
    q_seed: np.ndarray,
    pos_tol: float = 1e-4,
    angle_tol: float = 1e-3,
) -> np.ndarray:
    """Joint positions ``q`` (all ``plant.num_positions()``, rad) with the pose of ``frame_E``
    in the world within ``pos_tol`` (m, per coordinate of the origin) and ``angle_tol`` (rad,
    rotation angle) of ``X_WE_target``, inside the plant's joint limits.

    The solver starts at ``q_seed`` (clipped into the limits) and minimises ``|q - q_seed|^2``
    among the feasible ``q``, so a sequence of targets seeded from the previous solution gives a
    continuous joint path. The result is checked by forward kinematics (that check, not the
    solver's status, decides) and ``plant_context`` is left holding it. Raises `IKError` (with
    the target, the solver's status and the errors left) when no solution passes the check: the
    target is out of reach within the limits, or the solver found no way there from the seed.
    """
    q_seed = np.asarray(q_seed, dtype=np.float64).reshape(-1)
    n = plant.num_positions()
    if q_seed.shape != (n,):
        raise ValueError(f"solve_pose_ik: q_seed must have {n} entries, got {q_seed.shape}")
    if not (pos_tol > 0 and angle_tol > 0):
        raise ValueError(f"solve_pose_ik: tolerances must be > 0, got {pos_tol}, {angle_tol}")
    lower = plant.GetPositionLowerLimits()
    upper = plant.GetPositionUpperLimits()
    q0 = np.clip(q_seed, lower, upper)

    q_sol, guess = q0, q0
    for share in BOUND_SHARES:
        q_sol, result = _solve_once(
            plant,
            plant_context,
            frame_E,
            X_WE_target,
            q0,
            guess,
            share * pos_tol,
            share * angle_tol,
        )
        pos_err, ang_err = _pose_errors(plant, plant_context, frame_E, X_WE_target, q_sol)
        # The check decides, not the solver's status: at tight feasibility tolerances SNOPT can
        # stop at a feasible point it could not prove optimal.
        if pos_err <= pos_tol and ang_err <= angle_tol:
            break
        guess = q_sol
    else:
        raise IKError(
            f"solve_pose_ik: found no joint positions within the limits (from the seed) that put "
            f"{frame_E.name()} at "
            f"p = {np.round(X_WE_target.translation(), 4).tolist()} m, R rpy = "
            f"{np.round(_rpy(X_WE_target.rotation()), 4).tolist()} rad within {pos_tol:g} m / "
            f"{angle_tol:g} rad ({result.get_solver_id().name()}: "
            f"{result.get_solution_result()}; closest found: position error {pos_err:.3g} m, "
            f"angle error {ang_err:.3g} rad)"
        )
    return q_sol


def _solve_once(plant, plant_context, frame_E, X_WE_target, q_seed, guess, pos_bound, angle_bound):
    """One SNOPT (or the default solver's) solve; returns the clipped solution and the result."""
    n = plant.num_positions()
    world = plant.world_frame()
    p = X_WE_target.translation()
    ik = InverseKinematics(plant, plant_context, with_joint_limits=True)
    q = ik.q()
    ik.AddPositionConstraint(frame_E, np.zeros(3), world, p - pos_bound, p + pos_bound)
    ik.AddOrientationConstraint(
        world, X_WE_target.rotation(), frame_E, RotationMatrix(), angle_bound
    )
    prog = ik.get_mutable_prog()
    prog.AddQuadraticErrorCost(np.eye(n), q_seed, q)
    prog.SetInitialGuess(q, guess)
    result = Solve(prog, None, _solver_options())
    q_sol = np.clip(
        result.GetSolution(q), plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    )
    return q_sol, result


def _pose_errors(plant, plant_context, frame_E, X_WE_target, q) -> tuple[float, float]:
    """(max coordinate error of the origin in m, rotation angle error in rad) at ``q``; leaves
    ``plant_context`` at ``q``."""
    plant.SetPositions(plant_context, q)
    X = frame_E.CalcPoseInWorld(plant_context)
    pos = float(np.max(np.abs(X.translation() - X_WE_target.translation())))
    ang = float(X_WE_target.rotation().InvertAndCompose(X.rotation()).ToAngleAxis().angle())
    return pos, ang


def _solver_options() -> SolverOptions:
    options = SolverOptions()
    options.SetOption(SnoptSolver.id(), "Major feasibility tolerance", FEASIBILITY_TOL)
    options.SetOption(IpoptSolver.id(), "constr_viol_tol", FEASIBILITY_TOL)
    return options


def _rpy(R: RotationMatrix) -> np.ndarray:
    from pydrake.math import RollPitchYaw

    return RollPitchYaw(R).vector()
