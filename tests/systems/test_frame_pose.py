"""`systems.frame_pose.FramePose` alone, its input fixed."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pydrake")

from pydrake.math import RigidTransform, RotationMatrix  # noqa: E402

from systems.frame_pose import FramePose  # noqa: E402


def test_the_pose_of_a_frame_on_a_body_in_the_reference_hemisphere_and_the_fault_window():
    X_WB = RigidTransform(RotationMatrix.MakeZRotation(0.5), [0.1, 0.2, 0.3])
    X_BE = RigidTransform([0.0, 0.0, 0.1])
    system = FramePose(1, X_BE, q_reference=(-1.0, 0.0, 0.0, 0.0), nan_window=(1.0, 2.0))
    context = system.CreateDefaultContext()
    system.get_input_port().FixValue(context, [RigidTransform(), X_WB])
    pose = system.GetOutputPort("pose").Eval(context)
    X_WE = X_WB.multiply(X_BE)
    np.testing.assert_allclose(pose[:3], X_WE.translation(), atol=1e-15)
    q = X_WE.rotation().ToQuaternion().wxyz()
    np.testing.assert_allclose(pose[3:], -q if q[0] > 0 else q, atol=1e-15)
    assert pose[3] < 0  # flipped into the reference's hemisphere
    assert np.allclose(
        system.GetOutputPort("X_WE").Eval(context).GetAsMatrix4(), X_WE.GetAsMatrix4()
    )
    context.SetTime(1.5)
    assert np.isnan(system.GetOutputPort("X_WE").Eval(context).translation()).all()
    assert np.isfinite(system.GetOutputPort("pose").Eval(context)).all()
