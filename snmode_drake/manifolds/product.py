"""Products of manifolds packed into one flat vector, e.g. ``R^3 x S^3`` as 7-vectors."""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

from snmode_drake.backend import Array, get_ops
from snmode_drake.manifolds.base import Manifold


class Product(Manifold):
    """``M_1 x ... x M_k``: a point is the concatenation of the flattened component points,
    shape ``(..., sum of ambient sizes)``, e.g. ``[px, py, pz, qw, qx, qy, qz]`` for
    ``R^3 x S^3``. Every map acts component-wise; ``inner``, ``norm^2`` and ``dist^2`` add up."""

    def __init__(self, components: Sequence[Manifold], name: str | None = None):
        comps: list[Manifold] = []
        for c in components:
            if not isinstance(c, Manifold):
                raise ValueError(f"Product: components must be manifolds, got {c!r}")
            comps.extend(c.components if isinstance(c, Product) else [c])
        if not comps:
            raise ValueError("Product: needs at least one component")
        self.components = tuple(comps)
        self.name = name or "x".join(c.name for c in comps)
        sizes = [c.ambient_size for c in comps]
        self.point_shape = (sum(sizes),)
        self.dim = sum(c.dim for c in comps)
        self.chart_radius = min(c.chart_radius for c in comps)
        offs = [0, *itertools.accumulate(sizes)]
        self.slices = tuple(slice(a, b) for a, b in zip(offs[:-1], offs[1:], strict=True))
        self.point_atol = dict(Manifold.point_atol)

    def split(self, x: Array) -> list[Array]:
        """Component views of ``x``, each in its component's point shape."""
        return [c.from_flat(x[..., s]) for c, s in zip(self.components, self.slices, strict=True)]

    def _join(self, parts: Sequence[Array]) -> Array:
        ops = get_ops(*parts)
        return ops.concat(
            [c.to_flat(p) for c, p in zip(self.components, parts, strict=True)], axis=-1
        )

    def _map(self, method: str, *arrays: Array) -> Array:
        splits = [self.split(a) for a in arrays]
        return self._join(
            [getattr(c, method)(*args) for c, *args in zip(self.components, *splits, strict=True)]
        )

    def _sum(self, method: str, *arrays: Array) -> Array:
        splits = [self.split(a) for a in arrays]
        terms = [
            getattr(c, method)(*args) for c, *args in zip(self.components, *splits, strict=True)
        ]
        total = terms[0]
        for t in terms[1:]:
            total = total + t
        return total

    def exp(self, x, u):
        return self._map("exp", x, u)

    def log(self, x, y):
        return self._map("log", x, y)

    def proj(self, x, v):
        return self._map("proj", x, v)

    def projx(self, x):
        return self._map("projx", x)

    def egrad2rgrad(self, x, g):
        return self._map("egrad2rgrad", x, g)

    def dlog(self, x, y, w):
        return self._map("dlog", x, y, w)

    def dexpinv(self, x, v, w):
        return self._map("dexpinv", x, v, w)

    def inner(self, x, u, v):
        return self._sum("inner", x, u, v)

    def sqdist(self, x, y):
        return self._sum("sqdist", x, y)

    def log_sqdist(self, x, y):
        logs, total = [], None
        for c, a, b in zip(self.components, self.split(x), self.split(y), strict=True):
            u, d2 = c.log_sqdist(a, b)
            logs.append(u)
            total = d2 if total is None else total + d2
        return self._join(logs), total

    def near_cut(self, x, y, tol):
        mask = None
        for c, a, b in zip(self.components, self.split(x), self.split(y), strict=True):
            near = c.near_cut(a, b, tol)
            if near is not None:
                mask = near if mask is None else mask | near
        return mask

    def cut_point(self, x):
        parts = self.split(x)
        cuts = [c.cut_point(p) for c, p in zip(self.components, parts, strict=True)]
        if all(c is None for c in cuts):
            return None
        return self._join([p if c is None else c for p, c in zip(parts, cuts, strict=True)])

    def origin(self, like=None):
        return self._join([c.origin(like) for c in self.components])

    def random_point(self, *batch, rng=None, scale=1.0, like=None):
        rng = np.random.default_rng(rng)
        return self._join(
            [c.random_point(*batch, rng=rng, scale=scale, like=like) for c in self.components]
        )

    def _manifold_error(self, x):
        errs = [c._manifold_error(p) for c, p in zip(self.components, self.split(x), strict=True)]
        errs = [e for e in errs if e is not None]
        return np.max(np.stack(errs), axis=0) if errs else None

    @property
    def _off_manifold_hint(self):
        return "in a component: " + ", ".join(
            f"{c.name}: {c._off_manifold_hint}" for c in self.components if c._off_manifold_hint
        )

    def check_point(self, x, arg="x", atol=None):
        self.check_shape(x, arg)
        if atol is None:
            for c, p in zip(self.components, self.split(x), strict=True):
                c.check_point(p, f"{arg} (component {c.name})")
            return
        super().check_point(x, arg, atol)


def power(m: Manifold, k: int) -> Product:
    """``m^k`` as a flat product, named ``(m)^k``."""
    if int(k) != k or k < 1:
        raise ValueError(f"power: exponent must be a positive integer, got {k!r}")
    name = f"({m.name})^{k}" if "x" in m.name else f"{m.name}^{k}"
    return Product([m] * int(k), name=name)
