"""Points at which a stability certificate is checked (numpy only).

Random points over the manifold, plus the places where numerics are delicate: shells around the
equilibrium ``x_e`` (down to 1e-10) and around the cut locus of ``x_e`` (the antipode on the
sphere parts, down to 1e-6), where ``log_x(x_e)`` and hence ``grad V`` degenerate.
"""

from __future__ import annotations

import numpy as np

from snmode_drake.manifolds import Manifold

#: distances of the shells around x_e and around its cut locus
NEAR_EQUILIBRIUM = (1e-2, 1e-4, 1e-6, 1e-8, 1e-10)
NEAR_CUT = (1e-2, 1e-4, 1e-6)


def shell(m: Manifold, center: np.ndarray, radius: float, n: int, rng) -> np.ndarray:
    """``n`` points at Riemannian distance ``radius`` from ``center`` in random directions."""
    c = np.broadcast_to(center, (n, *center.shape)).copy()
    v = m.random_tangent(c, rng=rng)
    v = v / np.sqrt(m.inner(c, v, v))[(...,) + (None,) * len(m.point_shape)]
    return m.exp(c, radius * v)


def certificate_points(
    m: Manifold,
    x_e: np.ndarray,
    n: int = 10_000,
    *,
    per_shell: int = 200,
    scale: float = 1.0,
    rng=None,
) -> dict[str, np.ndarray]:
    """Named groups of float64 points: ``"random"`` (``n`` points: uniform on spheres, spread
    ``scale`` elsewhere — see `Manifold.random_point`), ``"near x_e"`` and ``"near cut locus"``
    (``per_shell`` points on each shell of `NEAR_EQUILIBRIUM` / `NEAR_CUT`)."""
    rng = np.random.default_rng(rng)
    x_e = np.asarray(x_e, dtype=np.float64)
    groups = {"random": m.random_point(n, rng=rng, scale=scale)}
    groups["near x_e"] = np.concatenate(
        [shell(m, x_e, r, per_shell, rng) for r in NEAR_EQUILIBRIUM]
    )
    cut = m.cut_point(x_e)
    if cut is not None:
        groups["near cut locus"] = np.concatenate(
            [shell(m, cut, r, per_shell, rng) for r in NEAR_CUT]
        )
    return groups
