"""The deployable runtime: a model file evaluated with numpy, never importing torch.

This package holds `Model` and `load_model` (here), the model file format (`modelfile`), the
batched field kernel (`field`, on the array namespace of `snmode_drake.backend`), the
single-point kernel of the control loop (`single_point`), and the certificate check
(`verify`, sampling the manifold with `sampling`).

    model = snmode_drake.load_model("motion.npz")
    q = model.prepare(measured_pose)      # checks, renormalises quaternions, aligns hemispheres
    v = model.f(q)                        # tangent velocity, float64

Everything is float64 numpy and batched over leading dimensions. ``grad_V`` is the hand-written
backward pass through the exported networks (`snmode_drake.runtime.field`), the same arithmetic the
torch model trains with. Importing this module never imports torch.
"""

from __future__ import annotations

import math
import os

import numpy as np

from snmode_drake.backend import get_ops
from snmode_drake.manifolds import SPD, Manifold, Product, Sphere, get_manifold
from snmode_drake.runtime import parallel, single_point
from snmode_drake.runtime.chart import require_blocks
from snmode_drake.runtime.field import component_kinds, has_body_frame, stable_field_forward
from snmode_drake.runtime.modelfile import ModelFile, ModelFileError, read_model_file

#: |‖q‖ - 1| up to which `prepare` renormalises a quaternion (or any sphere component);
#: beyond it the input is rejected as not a unit quaternion.
QUATERNION_NORM_TOLERANCE = 1e-3
#: asymmetry (max |S - S^T|, relative to max |S|) beyond which `prepare` rejects an SPD part.
SPD_SYMMETRY_TOLERANCE = 1e-8

#: rows per pass in `Model.evaluate`: a chunk's intermediate arrays stay in cache, and the
#: chunks are what `parallel.map_chunks` spreads over the worker threads
EVAL_CHUNK = 2048
#: batches of at most this many points are evaluated in the caller's thread, without the pool
#: and the BLAS pin: BLAS does not split products this small, so the values are the same
DIRECT_ROWS = 8

_CONFIG_KEYS = (
    "hidden",
    "depth",
    "features",
    "feature_hidden",
    "icnn_hidden",
    "icnn_depth",
    "alpha",
    "eps",
    "rehu_d",
    "manek_kolter",
)


def expected_shapes(m: Manifold, config: dict) -> dict[str, tuple[int, ...]]:
    """The array names and shapes a model of this architecture has (torch ``state_dict``)."""
    a, c = m.ambient_size, config
    shapes: dict[str, tuple[int, ...]] = {"x_e": m.point_shape}
    sizes = [a] + [c["hidden"]] * c["depth"] + [a]
    for i, (n_in, n_out) in enumerate(zip(sizes[:-1], sizes[1:], strict=True)):
        shapes[f"h.layers.{i}.weight"] = (n_out, n_in)
        shapes[f"h.layers.{i}.bias"] = (n_out,)
    shapes["H.layers.0.weight"] = (c["feature_hidden"], a)
    shapes["H.layers.0.bias"] = (c["feature_hidden"],)
    shapes["H.layers.1.weight"] = (c["features"], c["feature_hidden"])
    shapes["H.layers.1.bias"] = (c["features"],)
    p, w = c["features"] + a, c["icnn_hidden"]
    shapes["C.W.weight"] = (w * c["icnn_depth"], p)
    shapes["C.W.bias"] = (w * c["icnn_depth"],)
    for l in range(c["icnn_depth"] - 1):
        shapes[f"C.U_raw.{l}"] = (w, w)
    shapes["C.u_raw"] = (w,)
    shapes["C.w"] = (p,)
    return shapes


def _softplus(x):
    return get_ops(x).softplus(x)


#: the message of the ValueError `Model.f_single` raises for a non-finite input (on every path)
NON_FINITE_MESSAGE = single_point.NON_FINITE_MESSAGE


def _check_finite(x: np.ndarray) -> None:
    if not np.isfinite(x).all():
        raise ValueError(NON_FINITE_MESSAGE)


class Model:
    """A deployed sNMODE (numpy, float64). See `load_model`.

    Attributes:
        manifold, x_e, alpha, eps, variant (``"snmode"`` or ``"manek_kolter"``), config (dict),
        provenance (dict), demos / demo_times (arrays or None), path, checksum (the file's
        verified SHA-256, None for a file written before checksums).
    """

    def __init__(self, content: ModelFile, path: str | None = None):
        meta, arr = content.meta, content.arrays
        self.path = path
        self.meta = meta
        try:
            self.manifold = get_manifold(meta["manifold"])
        except ValueError as e:
            raise ModelFileError(f"{path}: {e}") from None
        cfg = meta["config"]
        missing = [k for k in _CONFIG_KEYS if k not in cfg]
        if missing:
            raise ModelFileError(f"{path}: config lacks {missing}")
        self.config = {k: cfg[k] for k in _CONFIG_KEYS}
        for key in ("chart", "body_frame"):  # absent in older files
            self.config[key] = bool(cfg.get(key, False))
        if self.config["chart"]:
            try:
                require_blocks(component_kinds(self.manifold), self.manifold.name)
            except ValueError as e:
                raise ModelFileError(f"{path}: {e}") from None
        if self.config["body_frame"] and not has_body_frame(component_kinds(self.manifold)):
            raise ModelFileError(
                f"{path}: body_frame needs an SPD or S^3 component; {self.manifold.name} has none"
            )
        if bool(cfg["manek_kolter"]) != (meta["variant"] == "manek_kolter"):
            raise ModelFileError(f"{path}: variant {meta['variant']!r} disagrees with the config")
        want = expected_shapes(self.manifold, self.config)
        params = {k: v for k, v in arr.items() if k not in ("demos", "demo_times")}
        got = {k: tuple(v.shape) for k, v in params.items()}
        if got != want:
            diff = sorted(set(want) ^ set(got)) + sorted(
                k for k in set(want) & set(got) if want[k] != got[k]
            )
            raise ModelFileError(
                f"{path}: arrays disagree with the architecture in the metadata "
                f"({self.manifold.name}, {self.config}): {diff[:6]}"
            )
        x_e = np.asarray(arr["x_e"], dtype=np.float64)
        try:
            self.manifold.check_point(x_e, "x_e")
        except ValueError as e:
            raise ModelFileError(f"{path}: {e}") from None
        self.x_e = x_e
        self.alpha = float(cfg["alpha"])
        self.eps = float(cfg["eps"])
        self.variant = meta["variant"]
        self.provenance = dict(meta.get("provenance", {}))
        #: the file's verified SHA-256 (`snmode_drake.runtime.modelfile`), None for an older file
        self.checksum = content.checksum
        self.demos = arr.get("demos")
        self.demo_times = arr.get("demo_times")
        if self.demos is not None:
            self.manifold.check_shape(self.demos, "demos")
        self._prepare_weights({k: np.asarray(v, dtype=np.float64) for k, v in params.items()})

    def _prepare_weights(self, a: dict[str, np.ndarray]) -> None:
        """Fold the exported parameters the way `SNMODE.constants` does, once."""
        c = self.config
        k = c["features"]
        Us = [_softplus(a[f"C.U_raw.{l}"]) for l in range(c["icnn_depth"] - 1)]
        u = _softplus(a["C.u_raw"])
        A2, c2 = a["H.layers.1.weight"], a["H.layers.1.bias"]
        W, b, w = a["C.W.weight"], a["C.W.bias"], a["C.w"]
        WH, Wx, wH, wx = W[:, :k], W[:, k:], w[:k], w[k:]
        Wf = np.concatenate(
            [np.concatenate([WH @ A2, Wx], 1), np.concatenate([wH @ A2, wx])[None]], 0
        )
        bf = np.concatenate([b + WH @ c2, [wH @ c2]])
        n_h = c["depth"] + 1
        Wt = np.concatenate([a["h.layers.0.weight"], a["H.layers.0.weight"]])
        bt = np.concatenate([a["h.layers.0.bias"], a["H.layers.0.bias"]])
        hp = [a[f"h.layers.{i}.{t}"] for i in range(1, n_h) for t in ("weight", "bias")]
        self._weights = (Wf, bf, u, Us, Wt, bt, hp)
        self._info = (
            component_kinds(self.manifold),
            self.alpha,
            self.eps,
            float(c["rehu_d"]),
            bool(c["manek_kolter"]),
            int(c["icnn_hidden"]),
            math.sqrt(float(np.finfo(np.float64).tiny)),
            c["chart"],
            c["body_frame"],
        )
        self._xe_flat = self.manifold.to_flat(self.x_e)
        self._single_numpy = self._single = None
        if single_point.supports(self):
            self._single_numpy = single_point.SinglePoint(self)
            self._single = self._single_numpy
            if single_point.available():
                self._single = single_point.SinglePoint(self, compiled=True)

    # --- evaluation -----------------------------------------------------------------------------
    def evaluate(self, x, *, threads: int | None = None) -> dict[str, np.ndarray]:
        """``{"f", "V", "grad_V", "g"}`` at ``x (..., *point_shape)`` in one pass (no checks
        beyond the shape: see `prepare` for control input). Batches run in chunks of
        `EVAL_CHUNK` points on ``threads`` workers (default `parallel.threads`); the values do
        not depend on the number of workers."""
        return self._batched(x, threads, value_only=False)

    def _batched(self, x, threads: int | None, value_only: bool) -> dict[str, np.ndarray]:
        m = self.manifold
        x = np.asarray(x, dtype=np.float64)
        m.check_shape(x, "x")
        batch = x.shape[: x.ndim - len(m.point_shape)]
        xf = np.ascontiguousarray(m.to_flat(x).reshape(-1, m.ambient_size))
        keys = ("V",) if value_only else ("f", "V", "G", "g")

        def run(s: slice) -> dict:
            xc = xf[s]
            f, cache = stable_field_forward(
                get_ops(xc),
                self._info,
                xc,
                self._xe_flat,
                *self._weights,
                manifold=m,
                value_only=value_only,
            )
            return {"f": f, **{k: cache[k] for k in keys if k != "f"}}

        if len(xf) <= DIRECT_ROWS:  # BLAS runs products this small on one thread anyway
            parts = [run(slice(0, len(xf)))]
        else:
            parts = parallel.map_chunks(run, parallel.chunks(len(xf), EVAL_CHUNK), threads)
        out = {
            k: np.concatenate([p[k] for p in parts]) if len(parts) > 1 else parts[0][k]
            for k in keys
        }
        V = out["V"].reshape(batch)
        if value_only:
            return {"V": V}

        def shape(a):
            return m.from_flat(a.reshape(*batch, m.ambient_size))

        return {"f": shape(out["f"]), "V": V, "grad_V": shape(out["G"]), "g": shape(out["g"])}

    def f(self, x, *, threads: int | None = None) -> np.ndarray:
        """The stable field (tangent vectors, same shape as ``x``)."""
        return self.evaluate(x, threads=threads)["f"]

    def f_single(self, x: np.ndarray) -> np.ndarray:
        """``f`` at one point, the control-loop entry: one point of ``point_shape`` in (for
        products of R^n and S^n a vector of the ambient size), its tangent vector out (float64,
        same shape). The input is checked at every call, compiled path included: its shape must
        be exactly ``point_shape``, its dtype real (bool, integer or float; converted to
        float64), its entries finite; anything else raises ValueError naming the problem. It is
        not checked to lie on the manifold (use `prepare` first). On products of R^n and S^n
        (ICNN depth 2) this is a dedicated path, `snmode_drake.runtime.single_point`: compiled where
        numba is installed, else the same function in numpy on vectors; elsewhere it is `f`."""
        x = self._single_input(x)
        if self._single is None:
            _check_finite(x)
            return self.f(x)
        return self._single(x)  # both single-point paths check finiteness themselves

    def _single_input(self, x) -> np.ndarray:
        """``x`` as a C-contiguous float64 array of exactly ``point_shape``, or ValueError
        (finiteness is checked by the path that evaluates). A C-contiguous float64 ndarray of
        the right shape passes through without a copy."""
        shape = self.manifold.point_shape
        if not (
            type(x) is np.ndarray
            and x.dtype == np.float64
            and x.shape == shape
            and x.flags.c_contiguous
        ):
            try:
                a = np.asarray(x)
            except (TypeError, ValueError) as e:  # ragged sequences
                raise ValueError(f"x: not an array of numbers ({e})") from None
            if a.dtype.kind not in "biuf":
                raise ValueError(
                    f"x: expected real numbers (float64), got an array of dtype {a.dtype}"
                )
            if a.shape != shape:
                raise ValueError(
                    f"x: expected one point of {self.manifold.name}, an array of shape "
                    f"{shape}, got shape {a.shape}"
                )
            x = np.ascontiguousarray(a, dtype=np.float64)
        return x

    def V(self, x, *, threads: int | None = None) -> np.ndarray:
        """The Lyapunov function (batch shape), without computing ``f`` (see `evaluate`)."""
        return self._batched(x, threads, value_only=True)["V"]

    def grad_V(self, x) -> np.ndarray:
        """The Riemannian gradient of ``V`` (same shape as ``x``)."""
        return self.evaluate(x)["grad_V"]

    def g(self, x) -> np.ndarray:
        """The base field before the stability projection."""
        return self.evaluate(x)["g"]

    # --- control input ------------------------------------------------------------------------
    def _sphere_parts(self):
        m = self.manifold
        if isinstance(m, Product):
            return [
                (c, s) for c, s in zip(m.components, m.slices, strict=True) if isinstance(c, Sphere)
            ]
        return [(m, slice(None))] if isinstance(m, Sphere) else []

    def align(self, x) -> np.ndarray:
        """``x`` with every sphere component (quaternion) sign-flipped into the hemisphere of
        the matching component of ``x_e`` (``<q, q_e> >= 0``): ``q`` and ``-q`` are the same
        rotation but different points of S^3 (DESIGN.md §2)."""
        x = np.array(x, dtype=np.float64)
        self.manifold.check_shape(x, "x")
        for _, s in self._sphere_parts():
            q = x[..., s]
            flip = np.sum(q * self.x_e[s], axis=-1, keepdims=True) < 0
            x[..., s] = np.where(flip, -q, q)
        return x

    def prepare(self, x, *, align: bool = True) -> np.ndarray:
        """Validate a measured state for control: shape, finiteness; sphere components
        (quaternions) with ``| |q| - 1 | <= QUATERNION_NORM_TOLERANCE`` are renormalised, others
        rejected; SPD parts must be symmetric (to `SPD_SYMMETRY_TOLERANCE`) and positive
        definite. With ``align``, quaternions are flipped into the model's hemisphere.
        Raises ValueError naming the problem."""
        m = self.manifold
        x = np.array(x, dtype=np.float64)
        m.check_shape(x, "x")
        if not np.all(np.isfinite(x)):
            raise ValueError(NON_FINITE_MESSAGE)
        for c, s in self._sphere_parts():
            q = x[..., s]
            n = np.linalg.norm(q, axis=-1, keepdims=True)
            off = np.abs(n - 1.0)
            if np.any(off > QUATERNION_NORM_TOLERANCE):
                raise ValueError(
                    f"x: a {c.name} component has norm {float(n.flat[int(np.argmax(off))]):.6g}, "
                    f"off unit length by more than {QUATERNION_NORM_TOLERANCE:g}"
                )
            x[..., s] = q / n
        comps = m.components if isinstance(m, Product) else (m,)
        parts = m.split(x) if isinstance(m, Product) else [x]
        for c, p in zip(comps, parts, strict=True):
            if isinstance(c, SPD):
                scale = max(1.0, float(np.max(np.abs(p))))
                if np.max(np.abs(p - np.swapaxes(p, -1, -2))) > SPD_SYMMETRY_TOLERANCE * scale:
                    raise ValueError(f"x: an {c.name} component is not symmetric")
                if np.min(np.linalg.eigvalsh(p)) <= 0:
                    raise ValueError(f"x: an {c.name} component is not positive definite")
        return self.align(x) if align else x

    def __repr__(self) -> str:
        return (
            f"Model({self.manifold.name}, variant={self.variant!r}, alpha={self.alpha:g}, "
            f"path={self.path!r})"
        )


def load_model(path: str | os.PathLike, *, allow_unstable: bool = False) -> Model:
    """Load a model file for evaluation with numpy.

    Raises FileNotFoundError for a missing file and ModelFileError (a ValueError) for a
    truncated or corrupted file, an unknown format version, arrays that disagree with the
    metadata, or a Manek–Kolter model (no stability guarantee) unless ``allow_unstable``."""
    content = read_model_file(path)
    if content.variant == "manek_kolter" and not allow_unstable:
        raise ModelFileError(
            f"{path}: holds the Manek-Kolter variant (base field not pinned at x_e, no "
            "stability guarantee); pass allow_unstable=True to load it anyway"
        )
    return Model(content, path=str(path))
