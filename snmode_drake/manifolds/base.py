"""The manifold interface shared by every manifold of snmode-drake.

Conventions (as in geoopt): batch dimensions lead and the point is last; ``x`` is a point,
``u, v, w`` are tangent (or ambient) vectors. Every method accepts numpy arrays or torch tensors
(float32 or float64) and returns the same kind; under torch every method is differentiable.

What a manifold must provide: ``exp, log, inner, proj, projx, random_point, origin, dlog``
and its shapes. ``dist, sqdist, norm, egrad2rgrad`` have generic definitions that subclasses
replace where a closed form is more accurate.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from snmode_drake.backend import Array, get_ops, is_torch


class Manifold:
    """A Riemannian manifold embedded in an ambient Euclidean space.

    Attributes:
        name: a spec string that ``get_manifold`` parses back, e.g. ``"S3"``.
        point_shape: trailing shape of one point, e.g. ``(4,)`` or ``(2, 2)``.
        dim: intrinsic dimension.
        chart_radius: the DC solver re-centres its chart when a chart coordinate grows past this
            (Riemannian norm of the tangent vector).
    """

    name: str = "manifold"
    point_shape: tuple[int, ...] = ()
    dim: int = 0
    chart_radius: float = math.inf

    # Points whose distance to the manifold (unit-norm error, asymmetry) exceeds this are
    # rejected by `check_point`. Documented tolerance for user input, per dtype.
    point_atol = {"float64": 1e-6, "float32": 1e-4}

    _CHECKED = (
        "exp",
        "log",
        "dist",
        "sqdist",
        "inner",
        "norm",
        "proj",
        "projx",
        "egrad2rgrad",
        "dlog",
        "dexpinv",
        "log_sqdist",
    )

    def __init_subclass__(cls, **kwargs):
        # Every public map checks that its array arguments end in the point shape, so that a
        # wrong width raises instead of broadcasting into a wrong answer.
        super().__init_subclass__(**kwargs)
        for name in cls._CHECKED:
            fn = cls.__dict__.get(name)
            if fn is not None and not getattr(fn, "_shape_checked", False):
                setattr(cls, name, _shape_checked(fn, name))

    @property
    def ambient_size(self) -> int:
        """Number of ambient coordinates of one point (``prod(point_shape)``)."""
        return math.prod(self.point_shape)

    # --- required -----------------------------------------------------------------------------
    def exp(self, x: Array, u: Array) -> Array:
        """Exponential map ``exp_x(u)``."""
        raise NotImplementedError

    def log(self, x: Array, y: Array) -> Array:
        """Logarithmic map ``log_x(y)`` (tangent at ``x``)."""
        raise NotImplementedError

    def inner(self, x: Array, u: Array, v: Array) -> Array:
        """Riemannian inner product ``<u, v>_x``; shape: the batch shape."""
        raise NotImplementedError

    def proj(self, x: Array, v: Array) -> Array:
        """Orthogonal projection of an ambient vector ``v`` onto the tangent space at ``x``."""
        raise NotImplementedError

    def projx(self, x: Array) -> Array:
        """Closest point of the manifold to an ambient point."""
        raise NotImplementedError

    def dlog(self, x: Array, y: Array, w: Array) -> Array:
        """Differential of ``log_x`` at ``y`` applied to ``w`` (tangent at ``y``): the exact
        push-forward the DC solver needs."""
        raise NotImplementedError

    def dexpinv(self, x: Array, v: Array, w: Array) -> Array:
        """Inverse differential of ``exp_x`` at ``v`` applied to ``w`` (tangent at
        ``exp_x(v)``), i.e. ``dlog(x, exp(x, v), w)``: the DC solver's chart velocity."""
        return self.dlog(x, self.exp(x, v), w)

    def origin(self, like=None) -> Array:
        """A canonical point (zero, identity quaternion, identity matrix) as numpy float64 or in
        the dtype of ``like``."""
        raise NotImplementedError

    def _random(self, rng: np.random.Generator, n: int, scale: float) -> np.ndarray:
        raise NotImplementedError

    # --- generic ------------------------------------------------------------------------------
    def norm(self, x: Array, u: Array) -> Array:
        """Riemannian norm ``||u||_x``."""
        return _safe_sqrt(get_ops(u), self.inner(x, u, u))

    def sqdist(self, x: Array, y: Array) -> Array:
        """Squared geodesic distance ``d(x, y)^2`` (smooth at ``x = y``, unlike ``dist``)."""
        u = self.log(x, y)
        return self.inner(x, u, u)

    def log_sqdist(self, x: Array, y: Array) -> tuple[Array, Array]:
        """``(log_x(y), d(x, y)^2)`` computed together (what the Lyapunov function needs)."""
        u = self.log(x, y)
        return u, self.inner(x, u, u)

    def near_cut(self, x: Array, y: Array, tol: float) -> Array | None:
        """Mask of ``y`` within about ``tol`` of the cut locus of ``x`` (where ``log_x`` is
        undefined); None for manifolds without one."""
        return None

    def dist(self, x: Array, y: Array) -> Array:
        """Geodesic distance ``d(x, y)``."""
        return _safe_sqrt(get_ops(x, y), self.sqdist(x, y))

    def egrad2rgrad(self, x: Array, g: Array) -> Array:
        """Riemannian gradient from the Euclidean gradient ``g`` of an ambient extension."""
        return self.proj(x, g)

    def cut_point(self, x: Array) -> Array | None:
        """A point of the cut locus of ``x`` where ``log_x`` is undefined, or None if none."""
        return None

    def random_point(self, *batch: int, rng=None, scale: float = 1.0, like=None) -> Array:
        """Random points of shape ``(*batch, *point_shape)``.

        Uniform on compact parts (spheres); ``scale`` sets the spread elsewhere (standard
        deviation of Euclidean coordinates, of the symmetric logarithm on SPD). ``rng`` is a
        numpy Generator or seed; ``like`` picks backend, dtype and device.
        """
        rng = np.random.default_rng(rng)
        n = math.prod(batch)
        pts = self._random(rng, n, scale).reshape(*batch, *self.point_shape)
        return _like(pts, like)

    def random_tangent(self, x: Array, *, rng=None, scale: float = 1.0) -> Array:
        """Random tangent vectors at ``x`` (ambient Gaussian of std ``scale``, projected)."""
        rng = np.random.default_rng(rng)
        v = _like(rng.standard_normal(tuple(x.shape)) * scale, x)
        return self.proj(x, v)

    def to_flat(self, x: Array) -> Array:
        """``(..., *point_shape) -> (..., ambient_size)`` (a view where possible)."""
        if len(self.point_shape) == 1:
            return x
        return x.reshape(*x.shape[: x.ndim - len(self.point_shape)], self.ambient_size)

    def from_flat(self, x: Array) -> Array:
        """Inverse of `to_flat`."""
        if len(self.point_shape) == 1:
            return x
        return x.reshape(*x.shape[:-1], *self.point_shape)

    # --- validation ---------------------------------------------------------------------------
    def check_shape(self, x: Array, arg: str = "x") -> None:
        """Raise ValueError unless ``x`` ends in ``point_shape``."""
        shape = tuple(getattr(x, "shape", ()))
        k = len(self.point_shape)
        if len(shape) < k or shape[len(shape) - k :] != self.point_shape:
            raise ValueError(
                f"{arg}: expected an array of shape (..., {', '.join(map(str, self.point_shape))})"
                f" for a point of {self.name}, got shape {shape}"
            )

    def check_point(self, x: Array, arg: str = "x", atol: float | None = None) -> None:
        """Raise ValueError naming ``arg`` if ``x`` has the wrong shape, non-finite entries, or
        lies off the manifold by more than ``atol`` (default: `point_atol` for its dtype)."""
        self.check_shape(x, arg)
        ops = get_ops(x)
        if not ops.all_finite(x):
            raise ValueError(f"{arg}: contains non-finite values (nan or inf)")
        if atol is None:
            atol = self.point_atol["float32" if "float32" in str(x.dtype) else "float64"]
        err = self._manifold_error(ops.to_numpy(x).astype(np.float64))
        if err is not None and err.size and float(np.max(err)) > atol:
            worst = float(np.max(err))
            raise ValueError(
                f"{arg}: not a point of {self.name} (off by {worst:.3g} > tolerance {atol:g}:"
                f" {self._off_manifold_hint})"
            )

    _off_manifold_hint = ""

    def _manifold_error(self, x: np.ndarray) -> np.ndarray | None:
        """Per-point distance from the manifold (numpy float64), or None if always on it."""
        return None

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r})"

    def __eq__(self, other) -> bool:
        return isinstance(other, Manifold) and other.name == self.name

    def __hash__(self) -> int:
        return hash(self.name)


def _shape_checked(fn, name):
    @functools.wraps(fn)
    def wrapper(self, *arrays):
        k = len(self.point_shape)
        for i, a in enumerate(arrays):
            shape = getattr(a, "shape", None)
            if (
                shape is None
                or tuple(shape[len(shape) - k :]) != self.point_shape
                or len(shape) < k
            ):
                self.check_shape(a, f"{type(self).__name__}.{name} argument {i + 1}")
        return fn(self, *arrays)

    wrapper._shape_checked = True
    return wrapper


def _safe_sqrt(ops, s: Array) -> Array:
    """``sqrt(s)`` for ``s >= 0`` with gradient 0 (not inf/nan) at ``s = 0``."""
    pos = s > 0
    return ops.where(pos, ops.sqrt(ops.where(pos, s, ops.ones_like(s))), ops.zeros_like(s))


def _like(a: np.ndarray, like) -> Array:
    """Convert a numpy float64 array to the backend/dtype/device of ``like`` (None: numpy)."""
    if like is None:
        return a
    if is_torch(like):
        return get_ops(like).asarray(a, like=like)
    return np.asarray(a, dtype=like.dtype)
