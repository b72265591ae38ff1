import numpy as np
import pytest

from snmode_drake.manifolds import Sphere
from snmode_drake.quaternion import quat_mul, quat_to_matrix


def test_rotation_matrix_agrees_with_the_hamilton_product():
    q = Sphere(3).random_point(50, rng=0)
    v = np.random.default_rng(1).standard_normal((50, 3))
    conj = q * np.array([1.0, -1, -1, -1])
    pure = np.concatenate([np.zeros((50, 1)), v], -1)
    rotated = quat_mul(quat_mul(q, pure), conj)[:, 1:]
    R = quat_to_matrix(q)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", R, v), rotated, atol=1e-12)
    np.testing.assert_allclose(
        R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-12
    )
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    # q and -q are the same rotation
    np.testing.assert_allclose(quat_to_matrix(-q), R, atol=1e-15)


def test_sign_continuous_follows_a_path_across_any_hemisphere():
    from snmode_drake.quaternion import sign_continuous

    rng = np.random.default_rng(0)
    axis = np.array([0.0, 0.6, 0.8])
    t = np.linspace(0.0, 4 * np.pi, 400)  # two full turns: q passes -q_0 and back
    path = np.column_stack([np.cos(t / 2), np.sin(t / 2)[:, None] * axis])
    signs = rng.choice([-1.0, 1.0], size=len(t))
    ref = np.array([1.0, 0.0, 0.0, 0.0])
    out = sign_continuous(signs[:, None] * path, ref)
    np.testing.assert_allclose(out, path, atol=1e-15)  # the continuous path comes back
    assert sign_continuous(-path[:1], ref)[0] @ ref > 0  # the first on the reference's side
    assert sign_continuous(np.zeros((0, 4)), ref).shape == (0, 4)
    with pytest.raises(ValueError, match="quaternions"):
        sign_continuous(path[:, :3], ref)
