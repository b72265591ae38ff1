"""Points at which a stability certificate is checked (numpy only).

Points over a region of the manifold (`region_points`: uniform on sphere parts, a box around
``x_e`` on Euclidean parts, a geodesic ball around ``x_e`` on SPD parts), plus the places where
numerics are delicate: shells around the equilibrium ``x_e`` (down to 1e-10) and around the cut
locus of ``x_e`` (the antipode on the sphere parts, down to 1e-6), where ``log_x(x_e)`` and hence
``grad V`` degenerate.
"""

from __future__ import annotations

import numpy as np

from snmode_drake.manifolds import SPD, Euclidean, Manifold, Product, Sphere

#: default half-width of the box on Euclidean parts (data units, e.g. metres) and radius of the
#: geodesic ball on SPD parts (affine-invariant distance)
BOX_HALF_WIDTH = 1.0
SPD_RADIUS = 2.0

#: distances of the shells around x_e and around its cut locus
NEAR_EQUILIBRIUM = (1e-2, 1e-4, 1e-6, 1e-8, 1e-10)
NEAR_CUT = (1e-2, 1e-4, 1e-6)


def shell(m: Manifold, center: np.ndarray, radius: float, n: int, rng) -> np.ndarray:
    """``n`` points at Riemannian distance ``radius`` from ``center`` in random directions."""
    c = np.broadcast_to(center, (n, *center.shape)).copy()
    v = m.random_tangent(c, rng=rng)
    v = v / np.sqrt(m.inner(c, v, v))[(...,) + (None,) * len(m.point_shape)]
    return m.exp(c, radius * v)


def region_points(
    m: Manifold,
    x_e: np.ndarray,
    n: int,
    *,
    box: float = BOX_HALF_WIDTH,
    spd_radius: float = SPD_RADIUS,
    rng=None,
) -> np.ndarray:
    """``n`` points: uniform on sphere parts, uniform in ``x_e +- box`` on Euclidean parts,
    uniform in geodesic radius (random direction) up to ``spd_radius`` around ``x_e`` on SPD
    parts."""
    rng = np.random.default_rng(rng)
    comps = m.components if isinstance(m, Product) else (m,)
    parts = m.split(np.asarray(x_e, dtype=np.float64)) if isinstance(m, Product) else [x_e]
    out = []
    for c, ce in zip(comps, parts, strict=True):
        if isinstance(c, Sphere):
            p = c.random_point(n, rng=rng)
        elif isinstance(c, Euclidean):
            p = ce + rng.uniform(-box, box, size=(n, *c.point_shape))
        elif isinstance(c, SPD):
            p = shell(c, ce, 1.0, n, rng)  # unit-radius directions, then rescaled
            v = c.log(np.broadcast_to(ce, p.shape), p)
            p = c.exp(np.broadcast_to(ce, p.shape), v * rng.uniform(0, spd_radius, size=(n, 1, 1)))
        else:  # pragma: no cover - every manifold of the project is handled above
            p = c.random_point(n, rng=rng)
        out.append(p)
    return (
        out[0]
        if len(out) == 1
        else np.concatenate([c.to_flat(p) for c, p in zip(comps, out, strict=True)], -1)
    )


def certificate_points(
    m: Manifold,
    x_e: np.ndarray,
    n: int = 10_000,
    *,
    per_shell: int = 200,
    box: float = BOX_HALF_WIDTH,
    spd_radius: float = SPD_RADIUS,
    rng=None,
) -> dict[str, np.ndarray]:
    """Named groups of float64 points: ``"region"`` (``n`` points of `region_points`),
    ``"near x_e"`` and ``"near cut locus"`` (``per_shell`` points on each shell of
    `NEAR_EQUILIBRIUM` / `NEAR_CUT`)."""
    rng = np.random.default_rng(rng)
    x_e = np.asarray(x_e, dtype=np.float64)
    groups = {"region": region_points(m, x_e, n, box=box, spd_radius=spd_radius, rng=rng)}
    groups["near x_e"] = np.concatenate(
        [shell(m, x_e, r, per_shell, rng) for r in NEAR_EQUILIBRIUM]
    )
    cut = m.cut_point(x_e)
    if cut is not None:
        groups["near cut locus"] = np.concatenate(
            [shell(m, cut, r, per_shell, rng) for r in NEAR_CUT]
        )
    return groups
