import numpy as np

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
