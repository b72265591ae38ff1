"""`FramePose`: the pose of a frame on a plant's body, from the plant's body poses (Drake)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import LeafSystem

from systems.snmode_system import rotation_to_quaternion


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
