"""The `Dataset` container shared by every loader: demonstrations on one manifold.

A dataset holds ``n_demos`` demonstrations sampled on one common time grid, as a float64 array
``demos`` of shape ``(n_demos, n_samples, *point_shape)`` (batch dimensions lead, the point is
last, as everywhere in snmode-drake), the time grid ``times`` (seconds, strictly increasing), one
goal point ``goal`` (the equilibrium ``x_e`` a model is trained to converge to) and a JSON-able
``meta`` dict (source, units, construction parameters).

Files:

- ``.npz`` (`Dataset.save_npz` / `Dataset.from_npz`, read with ``allow_pickle=False``): float64
  arrays ``demos``, ``times``, ``goal`` and a 0-d string array ``meta`` holding a JSON object
  ``{"format": "snmode-dataset", "format_version": 1, "name": ..., "manifold": ...,
  "meta": {...}}``.
- ``.csv`` (`Dataset.from_csv` / `Dataset.to_csv`), for user demonstrations: a header
  ``demo,t,<coordinate names>`` and one row per sample; rows of one demo are contiguous and in
  time order. The coordinate names follow the manifold (`csv_columns`), e.g.
  ``demo,t,px,py,pz,qw,qx,qy,qz`` for ``R3xS3`` (quaternions scalar-first).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import zipfile
from collections.abc import Sequence
from dataclasses import InitVar, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from snmode_drake.manifolds import Euclidean, Manifold, Product, Sphere, get_manifold
from snmode_drake.manifolds.spd import SPD

NPZ_FORMAT = "snmode-dataset"
NPZ_FORMAT_VERSION = 1

# Unit-norm tolerance of quaternions (and other sphere points) read from user files.
CSV_UNIT_ATOL = 1e-6
# Demos of one CSV file must share one time grid to within this many seconds.
CSV_TIME_ATOL = 1e-6


@dataclass(frozen=True, eq=False)
class Dataset:
    """Demonstrations on one manifold (see the module docstring for shapes and files).

    The arrays are float64 copies made read-only, so a dataset cannot change after it was
    validated. ``require_common_goal`` (init only) also checks that every demo ends within
    ``goal_atol`` (geodesic distance) of ``goal``.

    Raises ValueError naming the problem: ragged or wrong shapes, non-finite values, points off
    the manifold, times not strictly increasing or of the wrong length, a goal off the manifold,
    a demo ending away from the goal (with ``require_common_goal``), or ``meta`` that JSON
    cannot hold.
    """

    name: str
    manifold: Manifold
    demos: np.ndarray
    times: np.ndarray
    goal: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)
    require_common_goal: InitVar[bool] = False
    goal_atol: InitVar[float] = 1e-6

    def __post_init__(self, require_common_goal: bool, goal_atol: float) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"dataset: name must be a non-empty string, got {self.name!r}")
        try:
            m = get_manifold(self.manifold)
        except ValueError as e:
            raise ValueError(f"dataset {self.name}: {e}") from None
        where = f"dataset {self.name}"
        demos = _float_array(self.demos, f"{where}: demos")
        k = len(m.point_shape)
        if demos.ndim != 2 + k or demos.shape[2:] != m.point_shape:
            raise ValueError(
                f"{where}: demos must have shape (n_demos, n_samples, "
                f"{', '.join(map(str, m.point_shape))}) for {m.name}, got {demos.shape}"
            )
        n_demos, n_samples = demos.shape[:2]
        if n_demos < 1 or n_samples < 2:
            raise ValueError(
                f"{where}: needs at least 1 demo of at least 2 samples, got shape {demos.shape}"
            )
        _check_finite(demos, f"{where}: demos", point_ndim=k)
        _check_on_manifold(m, demos, f"{where}: demos")

        times = _float_array(self.times, f"{where}: times")
        if times.shape != (n_samples,):
            raise ValueError(
                f"{where}: times must have shape ({n_samples},) (one per sample), got {times.shape}"
            )
        if not np.all(np.isfinite(times)):
            raise ValueError(f"{where}: times contain non-finite values (nan or inf)")
        steps = np.diff(times)
        if np.any(steps <= 0):
            i = int(np.argmax(steps <= 0))
            raise ValueError(
                f"{where}: times must be strictly increasing, but times[{i + 1}] = "
                f"{times[i + 1]!r} <= times[{i}] = {times[i]!r}"
            )

        goal = _float_array(self.goal, f"{where}: goal")
        if goal.shape != m.point_shape:
            raise ValueError(
                f"{where}: goal must be one point of shape {m.point_shape} for {m.name}, "
                f"got {goal.shape}"
            )
        if not np.all(np.isfinite(goal)):
            raise ValueError(f"{where}: goal contains non-finite values (nan or inf)")
        m.check_point(goal, f"{where}: goal")

        if not isinstance(self.meta, dict):
            raise ValueError(f"{where}: meta must be a dict, got {type(self.meta).__name__}")
        try:
            meta = json.loads(json.dumps(self.meta, allow_nan=False))
        except (TypeError, ValueError) as e:
            raise ValueError(f"{where}: meta must be JSON-serialisable: {e}") from None

        for a in (demos, times, goal):
            a.setflags(write=False)
        object.__setattr__(self, "manifold", m)
        object.__setattr__(self, "demos", demos)
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "goal", goal)
        object.__setattr__(self, "meta", meta)

        if require_common_goal:
            final = self.final_goal_distances()
            worst = int(np.argmax(final))
            if final[worst] > goal_atol:
                raise ValueError(
                    f"{where}: demo {worst} ends {final[worst]:.3g} from the goal (geodesic "
                    f"distance on {m.name}), more than the tolerance {goal_atol:g}"
                    + (f"; {int(np.sum(final > goal_atol))} demos do" if n_demos > 1 else "")
                )

    # --- shapes -------------------------------------------------------------------------------
    @property
    def n_demos(self) -> int:
        return int(self.demos.shape[0])

    @property
    def n_samples(self) -> int:
        return int(self.demos.shape[1])

    @property
    def duration(self) -> float:
        """``times[-1] - times[0]`` in seconds."""
        return float(self.times[-1] - self.times[0])

    # --- figures ------------------------------------------------------------------------------
    def goal_distances(self) -> np.ndarray:
        """Geodesic distance of every sample to the goal, shape ``(n_demos, n_samples)``."""
        g = np.broadcast_to(self.goal, self.demos.shape)
        return np.asarray(self.manifold.dist(g, self.demos), dtype=np.float64)

    def final_goal_distances(self) -> np.ndarray:
        """Geodesic distance of each demo's last sample to the goal, shape ``(n_demos,)``."""
        last = self.demos[:, -1]
        g = np.broadcast_to(self.goal, last.shape)
        return np.asarray(self.manifold.dist(g, last), dtype=np.float64)

    def path_lengths(self) -> np.ndarray:
        """Each demo's geodesic length, the sum of the distances between consecutive samples,
        shape ``(n_demos,)``: how far a field must carry a solution, against the distance to
        the goal it starts at (a demo that winds around a sphere is many times longer)."""
        step = self.manifold.dist(self.demos[:, :-1], self.demos[:, 1:])
        return np.asarray(step, dtype=np.float64).sum(axis=1)

    def summary(self) -> dict[str, Any]:
        """Name, manifold, sizes, duration, distances to the goal, path lengths and the
        metadata (JSON-able)."""
        d = self.goal_distances()
        lengths = self.path_lengths()
        out = {
            "name": self.name,
            "manifold": self.manifold.name,
            "dim": int(self.manifold.dim),
            "point_shape": list(self.manifold.point_shape),
            "n_demos": self.n_demos,
            "n_samples": self.n_samples,
            "duration": self.duration,
            "max_goal_distance": float(np.max(d)),
            "mean_goal_distance": float(np.mean(d)),
            "max_final_goal_distance": float(np.max(d[:, -1])),
            "mean_path_length": float(np.mean(lengths)),
            "max_path_length": float(np.max(lengths)),
        }
        if isinstance(self.manifold, Product):
            # Per factor, since a product distance mixes units (metres and radians).
            comps = []
            g = self.manifold.split(np.broadcast_to(self.goal, self.demos.shape))
            x = self.manifold.split(self.demos)
            for c, gc, xc in zip(self.manifold.components, g, x, strict=True):
                dc = np.asarray(c.dist(gc, xc), dtype=np.float64)
                comps.append(
                    {
                        "component": c.name,
                        "max_goal_distance": float(np.max(dc)),
                        "max_final_goal_distance": float(np.max(dc[:, -1])),
                    }
                )
            out["components"] = comps
        out["meta"] = self.meta
        return out

    def replace(self, **changes) -> Dataset:
        """A validated copy with some fields replaced (`dataclasses.replace`)."""
        return dataclasses.replace(self, **changes)

    # --- npz ----------------------------------------------------------------------------------
    def save_npz(self, path: str | Path) -> Path:
        """Write the dataset to ``path`` exactly (no suffix is added); returns the path."""
        path = Path(path)
        header = {
            "format": NPZ_FORMAT,
            "format_version": NPZ_FORMAT_VERSION,
            "name": self.name,
            "manifold": self.manifold.name,
            "meta": self.meta,
        }
        with open(path, "wb") as f:
            np.savez_compressed(
                f,
                demos=self.demos,
                times=self.times,
                goal=self.goal,
                meta=np.array(json.dumps(header)),
            )
        return path

    @classmethod
    def from_npz(cls, path: str | Path, **options) -> Dataset:
        """Read a file written by `save_npz` (``allow_pickle=False``). ``options`` go to the
        constructor (``require_common_goal``, ``goal_atol``)."""
        path = Path(path)
        where = f"dataset file {path}"
        if path.is_file() and not zipfile.is_zipfile(path):
            raise ValueError(f"{where}: not a readable .npz file (not a zip archive)")
        try:
            with np.load(path, allow_pickle=False) as z:
                missing = [k for k in ("demos", "times", "goal", "meta") if k not in z.files]
                if missing:
                    raise ValueError(
                        f"{where}: missing array(s) {', '.join(missing)} (has {z.files})"
                    )
                arrays = {k: np.asarray(z[k]) for k in ("demos", "times", "goal", "meta")}
        except FileNotFoundError:
            raise FileNotFoundError(f"{where}: no such file") from None
        except (OSError, EOFError, zipfile.BadZipFile) as e:
            raise ValueError(f"{where}: not a readable .npz file ({e})") from None
        text = arrays["meta"]
        if text.shape != () or text.dtype.kind != "U":
            raise ValueError(f"{where}: 'meta' must be a 0-d string array holding JSON")
        try:
            header = json.loads(str(text))
        except json.JSONDecodeError as e:
            raise ValueError(f"{where}: 'meta' is not valid JSON ({e})") from None
        if not isinstance(header, dict) or header.get("format") != NPZ_FORMAT:
            raise ValueError(f"{where}: not an snmode dataset file (format {NPZ_FORMAT!r})")
        if header.get("format_version") != NPZ_FORMAT_VERSION:
            raise ValueError(
                f"{where}: format_version {header.get('format_version')!r} is not supported "
                f"(this version reads {NPZ_FORMAT_VERSION})"
            )
        for key in ("name", "manifold"):
            if not isinstance(header.get(key), str):
                raise ValueError(f"{where}: metadata lacks the string field {key!r}")
        return cls(
            name=header["name"],
            manifold=header["manifold"],
            demos=arrays["demos"],
            times=arrays["times"],
            goal=arrays["goal"],
            meta=header.get("meta", {}),
            **options,
        )

    # --- csv ----------------------------------------------------------------------------------
    def to_csv(self, path: str | Path) -> Path:
        """Write the documented CSV layout (demo ids 0..n-1, full float64 precision)."""
        path = Path(path)
        flat = self.demos.reshape(self.n_demos, self.n_samples, -1)
        with open(path, "w", newline="", encoding="utf-8") as f:
            w = csv.writer(f)
            w.writerow(["demo", "t", *csv_columns(self.manifold)])
            for i in range(self.n_demos):
                for t, x in zip(self.times, flat[i], strict=True):
                    w.writerow([i, repr(float(t)), *(repr(float(v)) for v in x)])
        return path

    @classmethod
    def from_csv(
        cls,
        path: str | Path,
        manifold: str | Manifold,
        *,
        name: str | None = None,
        goal: Sequence[float] | np.ndarray | None = None,
        units: str | None = None,
        require_common_goal: bool = False,
        goal_atol: float = 1e-6,
        meta: dict[str, Any] | None = None,
    ) -> Dataset:
        """User demonstrations from a CSV file (layout in the module docstring).

        - The header must be ``demo,t,`` followed by ``csv_columns(manifold)`` (names compared
          case-insensitively), so that, e.g., a scalar-last quaternion order is caught.
        - Rows of one demo are contiguous; every demo has the same number of samples (ragged
          demos are rejected, not resampled) and the same time stamps (to within 1e-6 s).
        - Points of sphere factors (quaternions on ``S3``) off unit norm by more than 1e-6 are
          rejected with their line number; those within are normalised.
        - Quaternions (``S3`` factors) are made sign-continuous along each demo: sample ``j`` is
          negated when its dot product with the (already corrected) sample ``j - 1`` is
          negative; the number of flips is recorded in ``meta["sign_flips"]``.
        - ``goal`` defaults to the last sample of demo 0 (after the sign correction).

        ``name`` defaults to ``csv:<file stem>``; ``meta`` records the source, ``units``
        (default: "as in the file"), the demo ids in file order, the sign flips and where the
        goal came from, and the given ``meta`` is merged over it. Raises FileNotFoundError for
        a missing file and ValueError for a file the rules above refuse (naming its line where
        there is one), or for what the constructor refuses.
        """
        m = get_manifold(manifold)
        path = Path(path)
        where = f"csv {path}"
        columns = ["demo", "t", *csv_columns(m)]
        rows = _read_csv_rows(path, where, columns, m.name)
        ids, data, linenos = _csv_demos(rows, where, len(columns))
        times = data[..., 0]
        _check_csv_times(times, ids, linenos, where)
        points = data[..., 1:]
        flips = _normalise_sphere_parts(m, points, ids, linenos, columns, where)
        pts = m.from_flat(points)
        _check_on_manifold(m, pts, f"{where}: demos", linenos=linenos)
        g = pts[0, -1] if goal is None else np.asarray(goal, dtype=np.float64)
        return cls(
            name=name or f"csv:{path.stem}",
            manifold=m,
            demos=pts,
            times=times[0],
            goal=g,
            meta=_csv_meta(path, units, ids, flips, goal is None, meta),
            require_common_goal=require_common_goal,
            goal_atol=goal_atol,
        )


# --- csv reading: the steps of Dataset.from_csv -----------------------------------------------
def _csv_meta(
    path: Path,
    units: str | None,
    ids: list[str],
    flips: int,
    goal_from_file: bool,
    meta: dict[str, Any] | None,
) -> dict[str, Any]:
    """The ``meta`` of a dataset read from the CSV file ``path``: its source, units, demo ids
    in file order, quaternion sign flips and where the goal came from, with ``meta`` (the
    caller's) merged over them."""
    info = {
        "source": str(path),
        "units": units or "as in the file",
        "demo_ids": ids,
        "sign_flips": int(flips),
        "goal": "last sample of demo 0" if goal_from_file else "given",
    }
    info.update(meta or {})
    return info


def _read_csv_rows(path: Path, where: str, columns: list[str], manifold: str) -> list[list[str]]:
    """The rows of the CSV file ``path`` (the header first) once its header matches
    ``columns`` (case-insensitively). ``where`` leads every message, ``manifold`` (a name)
    is named in the header's. Raises FileNotFoundError for a missing file, ValueError for an
    empty file or another header."""
    try:
        f = open(path, newline="", encoding="utf-8")
    except FileNotFoundError:
        raise FileNotFoundError(f"{where}: no such file") from None
    with f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError(f"{where}: empty file (expected the header {','.join(columns)})")
    header = [h.strip().lower() for h in rows[0]]
    if header != [c.lower() for c in columns]:
        raise ValueError(
            f"{where}: header {','.join(rows[0])!r} does not match the layout for {manifold}: "
            f"expected {','.join(columns)!r}"
        )
    return rows


def _csv_demos(
    rows: list[list[str]], where: str, n_fields: int
) -> tuple[list[str], np.ndarray, np.ndarray]:
    """The data rows of ``rows`` (the header first; blank rows skipped), as
    ``(ids, data, linenos)``: the demo ids in file order, ``data`` (n_demos, n_samples,
    n_fields - 1) float64 (column 0 the time, then the coordinates) and ``linenos``
    (n_demos, n_samples), each sample's 1-based line in the file. Raises ValueError for a
    row of another length, an empty demo id, a demo's rows not contiguous, a non-numeric or
    non-finite value, no data rows, or demos of different lengths."""
    ids: list[str] = []
    blocks: dict[str, list[list[float]]] = {}
    lines: dict[str, list[int]] = {}
    for lineno, row in enumerate(rows[1:], start=2):
        if not row or all(not c.strip() for c in row):
            continue
        demo = _csv_demo_id(row, lineno, where, n_fields)
        if demo not in blocks:
            blocks[demo] = []
            lines[demo] = []
            ids.append(demo)
        elif ids[-1] != demo:
            raise ValueError(
                f"{where}: line {lineno}: rows of demo {demo!r} are not contiguous "
                "(write each demo as one block of rows)"
            )
        blocks[demo].append(_csv_values(row, lineno, where))
        lines[demo].append(lineno)
    if not ids:
        raise ValueError(f"{where}: no data rows after the header")
    counts = {d: len(blocks[d]) for d in ids}
    if len(set(counts.values())) > 1:
        listing = ", ".join(f"{d!r}: {c}" for d, c in counts.items())
        raise ValueError(
            f"{where}: ragged demos (samples per demo: {listing}); every demo must have the "
            "same number of samples on one time grid (resample before loading)"
        )
    data = np.array([blocks[d] for d in ids], dtype=np.float64)
    return ids, data, np.array([lines[d] for d in ids])


def _csv_demo_id(row: list[str], lineno: int, where: str, n_fields: int) -> str:
    """The demo id of a data row (stripped). Raises ValueError for a row of other than
    ``n_fields`` fields or an empty id."""
    if len(row) != n_fields:
        raise ValueError(f"{where}: line {lineno} has {len(row)} fields, expected {n_fields}")
    demo = row[0].strip()
    if not demo:
        raise ValueError(f"{where}: line {lineno} has an empty demo id")
    return demo


def _csv_values(row: list[str], lineno: int, where: str) -> list[float]:
    """The time and coordinates of a data row (all but its first field). Raises ValueError
    for a non-numeric or non-finite value."""
    try:
        values = [float(c) for c in row[1:]]
    except ValueError:
        raise ValueError(f"{where}: line {lineno} has a non-numeric value") from None
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"{where}: line {lineno} has a non-finite value")
    return values


def _check_csv_times(times: np.ndarray, ids: list[str], linenos: np.ndarray, where: str) -> None:
    """Check the time stamps ``times`` (n_demos, n_samples), s: strictly increasing within
    each demo and within `CSV_TIME_ATOL` of demo 0's. Raises ValueError naming the line or
    the demo."""
    for i, d in enumerate(ids):
        steps = np.diff(times[i])
        if np.any(steps <= 0):
            j = int(np.argmax(steps <= 0)) + 1
            raise ValueError(
                f"{where}: line {linenos[i, j]} (demo {d!r}): time {times[i, j]!r} is "
                "not after the previous row's; times must increase within a demo"
            )
        off = float(np.max(np.abs(times[i] - times[0])))
        if off > CSV_TIME_ATOL:
            raise ValueError(
                f"{where}: demo {d!r}: its times differ from demo {ids[0]!r}'s by up to "
                f"{off:.3g} s; all demos must share one time grid"
            )


def _normalise_sphere_parts(
    m: Manifold,
    points: np.ndarray,
    ids: list[str],
    linenos: np.ndarray,
    columns: list[str],
    where: str,
) -> int:
    """Normalise, in place, the sphere factors of ``points`` (n_demos, n_samples, flat
    coordinates of ``m``) and make the quaternions (``S3`` factors) sign-continuous along each
    demo (`sign_continuous`). Returns the number of quaternions negated. Raises ValueError,
    naming the line and its ``columns``, for a factor off unit norm by more than
    `CSV_UNIT_ATOL`."""
    flips = 0
    for s, unit in _sphere_slices(m):
        q = points[..., s]
        err = np.abs(np.linalg.norm(q, axis=-1) - 1.0)
        if np.any(err > CSV_UNIT_ATOL):
            i, j = np.unravel_index(int(np.argmax(err > CSV_UNIT_ATOL)), err.shape)
            raise ValueError(
                f"{where}: line {linenos[i, j]} (demo {ids[i]!r}): columns "
                f"{','.join(columns[2 + s.start : 2 + s.stop])} are not a unit vector "
                f"(| |q| - 1 | = {err[i, j]:.3g} > {CSV_UNIT_ATOL:g})"
            )
        q = q / np.linalg.norm(q, axis=-1, keepdims=True)
        if unit == "quaternion":
            q, n = sign_continuous(q)
            flips += n
        points[..., s] = q
    return flips


def csv_columns(manifold: str | Manifold) -> list[str]:
    """Coordinate column names of the CSV layout for ``manifold``.

    ``R3`` -> ``px,py,pz``; ``R2`` -> ``x,y``; other ``Rn`` -> ``x1..xn``; ``S3`` ->
    ``qw,qx,qy,qz``; other ``Sn`` -> ``s1..s(n+1)``; ``SPDn`` -> ``a11,a12,..,ann`` (row-major).
    In a product whose factors would repeat a name, each name gets the factor's number
    (``px_1 .. qz_1, px_2 ..`` for ``(R3xS3)^k``).
    """
    m = get_manifold(manifold)
    comps = m.components if isinstance(m, Product) else (m,)
    names = [_atom_columns(c) for c in comps]
    flat = [n for ns in names for n in ns]
    if len(set(flat)) != len(flat):
        # Number by repeat of the same factor kind: (R3xS3)^2 -> px_1..qz_1, px_2..qz_2.
        seen: dict[tuple[str, ...], int] = {}
        numbered = []
        for ns in names:
            key = tuple(ns)
            seen[key] = seen.get(key, 0) + 1
            numbered.append([f"{n}_{seen[key]}" for n in ns])
        names = numbered
    return [n for ns in names for n in ns]


def _atom_columns(m: Manifold) -> list[str]:
    if isinstance(m, Euclidean):
        n = m.ambient_size
        return {2: ["x", "y"], 3: ["px", "py", "pz"]}.get(n, [f"x{i + 1}" for i in range(n)])
    if isinstance(m, Sphere):
        n = m.ambient_size
        return ["qw", "qx", "qy", "qz"] if n == 4 else [f"s{i + 1}" for i in range(n)]
    if isinstance(m, SPD):
        return [f"a{i + 1}{j + 1}" for i in range(m.n) for j in range(m.n)]
    raise ValueError(f"csv: no column names for manifold {m.name}")


def _sphere_slices(m: Manifold) -> list[tuple[slice, str]]:
    """Flat-coordinate slices of the sphere factors of ``m``, tagged ``"quaternion"`` for S3."""
    if isinstance(m, Product):
        pairs = zip(m.components, m.slices, strict=True)
    else:
        pairs = [(m, slice(0, m.ambient_size))]
    return [
        (s, "quaternion" if c.ambient_size == 4 else "sphere")
        for c, s in pairs
        if isinstance(c, Sphere)
    ]


def sign_continuous(q: np.ndarray) -> tuple[np.ndarray, int]:
    """Make quaternions sign-continuous along the sample axis (the second to last).

    ``q`` has shape ``(..., n_samples, 4)``; sample ``j`` is negated when its dot product with
    the corrected sample ``j - 1`` is negative (``q`` and ``-q`` are the same rotation), so
    sample 0 keeps its sign. Returns the corrected copy and the number of samples negated.
    """
    q = np.array(q, dtype=np.float64, copy=True)
    # The sign of sample j relative to sample 0 is the product of the signs of consecutive dots.
    dots = np.einsum("...i,...i->...", q[..., 1:, :], q[..., :-1, :])
    step = np.where(dots < 0, -1.0, 1.0)
    sign = np.concatenate([np.ones_like(step[..., :1]), np.cumprod(step, axis=-1)], axis=-1)
    return q * sign[..., None], int(np.sum(sign < 0))


def _float_array(a, where: str) -> np.ndarray:
    try:
        out = np.array(a, dtype=np.float64, copy=True)
    except ValueError as e:
        if isinstance(a, Sequence) and not isinstance(a, str | bytes):
            lens = []
            for d in a:
                try:
                    lens.append(len(d))
                except TypeError:
                    lens.append(None)
            raise ValueError(
                f"{where}: ragged or inhomogeneous (lengths of the entries: {lens}); every demo "
                "must have the same number of samples"
            ) from None
        raise ValueError(f"{where}: not a float array ({e})") from None
    except TypeError as e:
        raise ValueError(f"{where}: not a float array ({e})") from None
    return out


def _check_finite(a: np.ndarray, where: str, point_ndim: int) -> None:
    bad = ~np.isfinite(a)
    if np.any(bad):
        axes = tuple(range(2, 2 + point_ndim))
        mask = np.any(bad, axis=axes) if axes else bad
        i, j = np.unravel_index(int(np.argmax(mask)), mask.shape)
        raise ValueError(
            f"{where}: contains non-finite values (nan or inf), first at demo {i}, sample {j}"
        )


def _check_on_manifold(
    m: Manifold, demos: np.ndarray, where: str, linenos: np.ndarray | None = None
) -> None:
    """``m.check_point`` on all samples; on failure, name the first bad demo and sample."""
    try:
        m.check_point(demos, where)
        return
    except ValueError as whole:
        first = whole
    for i in range(demos.shape[0]):
        try:
            m.check_point(demos[i], where)
            continue
        except ValueError:
            pass
        for j in range(demos.shape[1]):
            try:
                m.check_point(demos[i, j], where)
            except ValueError as e:
                at = f"demo {i}, sample {j}"
                if linenos is not None:
                    at += f" (line {linenos[i, j]})"
                msg = str(e)
                rest = msg[len(where) :].lstrip(": ") if msg.startswith(where) else msg
                raise ValueError(f"{where}: {at}: {rest}") from None
    raise first
