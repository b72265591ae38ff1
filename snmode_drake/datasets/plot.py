"""Pictures of demonstration datasets: `plot_dataset`, `plot_family`, `plot_named`,
`save_figure`.

One view per manifold:

- ``R2`` (``lasa``): the 2-D paths; the goal is a black star.
- ``S3`` (``rlasa-s3``): each unit quaternion ``q = [w, x, y, z]`` is drawn as the tangent
  vector at the goal ``x_e``, ``v = log_{x_e}(q)`` (the S^3 logarithm), expressed in the goal's
  frame: ``r = vec(conj(x_e) * v)`` in R^3, in rad. ``|r|`` is the geodesic distance on S^3 (half
  the rotation angle between ``q`` and ``x_e``), and for the identity goal ``x_e = [1, 0, 0, 0]``
  (every ``rlasa-s3`` shape) ``r = log_{x_e}(q)[1:]`` exactly, half the rotation vector. The ball
  ``|r| = pi`` is drawn faintly: its boundary is the cut locus ``-x_e`` (the antipode), so the
  picture shows how close the demos come to it.
- ``SPD2`` (``rlasa-spd``): the Mandel coordinates ``[S11, S22, sqrt2 * S12]`` in 3-D (the
  Frobenius norm of ``S`` is the Euclidean norm of these), or with ``spd="ellipses"`` the
  ellipses ``{u : u^T S^-1 u = 1}`` (semi-axes sqrt of the eigenvalues) at about 15 evenly spaced
  samples, one row per demo, time running left to right.
- ``R3xS3`` (``robottasks9``): the position path in 3-D (m) with short orientation frames (the
  columns of the rotation matrix of the quaternion, red x, green y, blue z) at about 10 samples
  per demo.
- ``(R3xS3)^k`` (``multi:k``): one such 3-D subplot per component task, in a grid.

Figures are made with `matplotlib.figure.Figure` directly (the Agg canvas, no display and no
pyplot state). `save_figure` writes a temporary file beside the target and renames it into
place, so a failed save leaves nothing half-written.
"""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from snmode_drake.manifolds import Euclidean, Product, Sphere
from snmode_drake.manifolds.spd import SPD
from snmode_drake.quaternion import quat_mul, quat_to_matrix

SPD_VIEWS = ("mandel", "ellipses")
# Samples drawn per line: every demo is thinned to about this many points (keeps files small).
LINE_POINTS = 250
FRAMES_PER_DEMO = 10
ELLIPSES_PER_DEMO = 15
DPI = 90


def _colors(n: int) -> list:
    from matplotlib import colormaps

    cmap = colormaps["tab10"]
    return [cmap(i % 10) for i in range(n)]


def _thin(n_samples: int, n_points: int = LINE_POINTS) -> np.ndarray:
    """Indices of about ``n_points`` evenly spaced samples, always the first and the last."""
    if n_samples <= n_points:
        return np.arange(n_samples)
    return np.unique(np.linspace(0, n_samples - 1, n_points).round().astype(int))


# --- coordinates ------------------------------------------------------------------------------
def s3_goal_tangent(goal: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``vec(conj(x_e) * log_{x_e}(q))``, shape ``(..., 3)``, rad (see the module docstring).

    Equals ``log_{x_e}(q)[1:]`` when ``x_e`` is the identity; its norm is the S^3 distance."""
    s3 = Sphere(3)
    goal = np.asarray(goal, dtype=np.float64)
    q = np.asarray(q, dtype=np.float64)
    g = np.broadcast_to(goal, q.shape)
    v = np.asarray(s3.log(g, q), dtype=np.float64)
    conj = goal * np.array([1.0, -1.0, -1.0, -1.0])
    return quat_mul(np.broadcast_to(conj, v.shape), v)[..., 1:]


def spd_mandel(s: np.ndarray) -> np.ndarray:
    """Mandel coordinates ``[S11, S22, sqrt2 * S12]`` of 2x2 symmetric matrices, ``(..., 3)``."""
    s = np.asarray(s, dtype=np.float64)
    return np.stack([s[..., 0, 0], s[..., 1, 1], math.sqrt(2.0) * s[..., 0, 1]], axis=-1)


def _goal_star3d(ax, g, small: bool) -> None:
    """The goal as a black star on a 3-D axis."""
    ax.plot(
        *([g[k]] for k in range(3)),
        marker="*",
        color="k",
        ms=6 if small else 10,
        ls="none",
        label="goal",
    )


# --- kinds ------------------------------------------------------------------------------------
def _kind(m) -> tuple[str, int]:
    """(view, number of pose tasks) for a manifold; NotImplementedError if there is no view."""
    if isinstance(m, Euclidean) and m.ambient_size == 2:
        return "r2", 0
    if isinstance(m, Euclidean) and m.ambient_size == 3:
        return "r3", 0
    if isinstance(m, Sphere) and m.ambient_size == 4:
        return "s3", 0
    if isinstance(m, SPD) and m.n == 2:
        return "spd2", 0
    if isinstance(m, Product):
        comps = m.components
        pairs = len(comps) // 2
        if len(comps) % 2 == 0 and all(
            isinstance(comps[2 * i], Euclidean)
            and comps[2 * i].ambient_size == 3
            and isinstance(comps[2 * i + 1], Sphere)
            and comps[2 * i + 1].ambient_size == 4
            for i in range(pairs)
        ):
            return ("pose", 1) if pairs == 1 else ("poses", pairs)
    raise NotImplementedError(f"no picture for datasets on {m.name} (R2, S3, SPD2, (R3xS3)^k)")


def _equal_3d(ax, pts: np.ndarray, pad: float = 0.05) -> None:
    """Cube limits around ``pts`` (n, 3) so that one unit is as long on every axis."""
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    mid = (lo + hi) / 2
    half = max(float(np.max(hi - lo)) / 2 * (1 + pad), 1e-9)
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_box_aspect((1, 1, 1))


def _small(ax, small: bool) -> None:
    """Grid cells: small ticks, three per axis, no axis labels (the figure title gives units)."""
    if not small:
        return
    from matplotlib.ticker import MaxNLocator

    axes = ("x", "y", "z") if hasattr(ax, "zaxis") else ("x", "y")
    ax.tick_params(labelsize=5, pad=0)
    for a in axes:
        axis = getattr(ax, f"{a}axis")
        axis.set_major_locator(MaxNLocator(3))
        getattr(ax, f"set_{a}label")("")


def _plot_r2(ds, ax, small: bool) -> None:
    idx = _thin(ds.n_samples)
    lw = 0.7 if small else 1.0
    for i, c in enumerate(_colors(ds.n_demos)):
        d = ds.demos[i, idx]
        ax.plot(d[:, 0], d[:, 1], color=c, lw=lw, label=f"demo {i}")
        ax.plot(d[0, 0], d[0, 1], "o", color=c, ms=2 if small else 3)
    ax.plot(*ds.goal, marker="*", color="k", ms=6 if small else 10, ls="none", label="goal")
    ax.set_aspect("equal", adjustable="datalim")
    unit = "m" if ds.meta.get("position_unit") == "m" else "LASA units"
    ax.set_xlabel(f"x ({unit})")
    ax.set_ylabel(f"y ({unit})")


def _ball(ax, radius: float, small: bool) -> None:
    u = np.linspace(0, 2 * np.pi, 25)
    v = np.linspace(0, np.pi, 13)
    x = radius * np.outer(np.cos(u), np.sin(v))
    y = radius * np.outer(np.sin(u), np.sin(v))
    z = radius * np.outer(np.ones_like(u), np.cos(v))
    ax.plot_wireframe(x, y, z, color="0.6", lw=0.2 if small else 0.3, alpha=0.35)


def _plot_s3(ds, ax, small: bool, view: str = "ball") -> None:
    """``view="ball"``: the whole ball ``|r| <= pi`` (the cut locus is its boundary);
    ``"zoom"``: cube limits around the demos, with the largest ``|r|`` in the corner."""
    idx = _thin(ds.n_samples)
    r = s3_goal_tangent(ds.goal, ds.demos[:, idx])
    if view == "ball":
        _ball(ax, math.pi, small)
    lw = 0.7 if small else 1.0
    for i, c in enumerate(_colors(ds.n_demos)):
        ax.plot(r[i, :, 0], r[i, :, 1], r[i, :, 2], color=c, lw=lw, label=f"demo {i}")
        ax.plot(*([r[i, 0, k]] for k in range(3)), "o", color=c, ms=2 if small else 3)
    ax.plot([0], [0], [0], marker="*", color="k", ms=6 if small else 10, ls="none", label="goal")
    if view == "ball":
        lim = math.pi * 1.02
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_zlim(-lim, lim)
        ax.set_box_aspect((1, 1, 1))
        ticks = [-3, 0, 3]
        ax.set_xticks(ticks)
        ax.set_yticks(ticks)
        ax.set_zticks(ticks)
    else:
        _equal_3d(ax, np.concatenate([r.reshape(-1, 3), np.zeros((1, 3))]))
    if not small:
        ax.text2D(
            0.98,
            0.98,
            f"max |r| = {_s3_rmax(ds):.2f} rad\n(cut locus at pi)",
            transform=ax.transAxes,
            ha="right",
            va="top",
            fontsize=7,
        )
    for n in ("x", "y", "z"):
        getattr(ax, f"set_{n}label")(f"r{n} (rad)")


def _s3_rmax(ds) -> float:
    return float(np.max(np.linalg.norm(s3_goal_tangent(ds.goal, ds.demos), axis=-1)))


def _plot_spd_mandel(ds, ax, small: bool) -> None:
    idx = _thin(ds.n_samples)
    m = spd_mandel(ds.demos[:, idx])
    g = spd_mandel(ds.goal)
    lw = 0.7 if small else 1.0
    for i, c in enumerate(_colors(ds.n_demos)):
        ax.plot(m[i, :, 0], m[i, :, 1], m[i, :, 2], color=c, lw=lw, label=f"demo {i}")
        ax.plot(*([m[i, 0, k]] for k in range(3)), "o", color=c, ms=2 if small else 3)
    _goal_star3d(ax, g, small)
    _equal_3d(ax, np.concatenate([m.reshape(-1, 3), g[None]]))
    ax.set_xlabel("S11")
    ax.set_ylabel("S22")
    ax.set_zlabel(r"$\sqrt{2}$ S12")


def _plot_spd_ellipses(ds, ax, small: bool) -> None:
    from matplotlib.patches import Ellipse

    idx = np.unique(np.linspace(0, ds.n_samples - 1, ELLIPSES_PER_DEMO).round().astype(int))
    s = ds.demos[:, idx]
    w, v = np.linalg.eigh(np.concatenate([s.reshape(-1, 2, 2), ds.goal[None]]))
    semi = np.sqrt(np.clip(w, 0, None))
    step = 2.2 * float(semi.max())
    lw = 0.6 if small else 0.9
    for i, c in enumerate(_colors(ds.n_demos)):
        for j in range(len(idx)):
            k = i * len(idx) + j
            angle = math.degrees(math.atan2(v[k, 1, 1], v[k, 0, 1]))
            e = Ellipse(
                (j * step, -i * step),
                2 * semi[k, 1],
                2 * semi[k, 0],
                angle=angle,
                fill=False,
                color=c,
                lw=lw,
            )
            ax.add_patch(e)
    angle = math.degrees(math.atan2(v[-1, 1, 1], v[-1, 0, 1]))
    ax.add_patch(
        Ellipse(
            (len(idx) * step, -(ds.n_demos - 1) * step / 2),
            2 * semi[-1, 1],
            2 * semi[-1, 0],
            angle=angle,
            fill=False,
            color="k",
            ls="--",
            lw=lw,
        )
    )
    ax.set_xlim(-step, (len(idx) + 1) * step)
    ax.set_ylim(-ds.n_demos * step, step)
    ax.set_aspect("equal")
    ax.set_xticks([0, (len(idx) - 1) * step, len(idx) * step])
    ax.set_xticklabels(["t0", "tN", "goal"])
    ax.set_yticks([-i * step for i in range(ds.n_demos)])
    ax.set_yticklabels([f"demo {i}" for i in range(ds.n_demos)])
    ax.set_xlabel(f"{len(idx)} samples per demo, time left to right")


def _plot_pose(ds, ax, small: bool, part: int = 0, n_frames: int = FRAMES_PER_DEMO) -> None:
    """Positions and orientation frames of pose task ``part`` of an ``(R3xS3)^k`` dataset."""
    m = ds.manifold
    split = m.split(ds.demos)
    gsplit = m.split(ds.goal)
    p, q = split[2 * part], split[2 * part + 1]
    gp, gq = gsplit[2 * part], gsplit[2 * part + 1]
    idx = _thin(ds.n_samples)
    pts = np.concatenate([p.reshape(-1, 3), gp[None]])
    size = float(np.max(pts.max(axis=0) - pts.min(axis=0)))
    length = 0.06 * size
    lw = 0.6 if small else 0.9
    fidx = np.unique(np.linspace(0, ds.n_samples - 1, n_frames).round().astype(int))
    axis_colors = ("r", "g", "b")
    from matplotlib import colormaps

    path_colors = [
        colormaps["copper"](0.15 + 0.7 * i / max(ds.n_demos - 1, 1)) for i in range(ds.n_demos)
    ]
    for i, c in enumerate(path_colors):
        ax.plot(p[i, idx, 0], p[i, idx, 1], p[i, idx, 2], color=c, lw=lw, label=f"demo {i}")
        ax.plot(
            [p[i, 0, 0]],
            [p[i, 0, 1]],
            [p[i, 0, 2]],
            marker="o",
            color=c,
            ms=2 if small else 3.5,
            ls="none",
        )  # start
        rot = quat_to_matrix(q[i, fidx])
        base = p[i, fidx]
        for a, ac in enumerate(axis_colors):
            tip = base + length * rot[:, :, a]
            # One polyline per axis colour: base -> tip, a nan break, the next base -> tip, ...
            segs = np.stack([base, tip, np.full_like(base, np.nan)], axis=1)
            line = segs.reshape(-1, 3)
            ax.plot(line[:, 0], line[:, 1], line[:, 2], color=ac, lw=0.5 if small else 0.8)
    _goal_star3d(ax, gp, small)
    grot = quat_to_matrix(gq)
    for a, ac in enumerate(axis_colors):
        tip = gp + 1.6 * length * grot[:, a]
        ax.plot(*([gp[k], tip[k]] for k in range(3)), color=ac, lw=1.2 if small else 1.8)
    _equal_3d(ax, pts)
    unit = ds.meta.get("position_unit", "m")
    ax.set_xlabel(f"x ({unit})")
    ax.set_ylabel(f"y ({unit})")
    ax.set_zlabel(f"z ({unit})")


# --- public API -------------------------------------------------------------------------------
def plot_dataset(
    ds, ax=None, *, spd: str = "mandel", small: bool = False, title: str | None = None
):
    """Draw dataset ``ds`` (see the module docstring for the view of each manifold).

    ``ax``: a matplotlib Axes to draw into (3-D for S3, SPD2 in Mandel view and R3xS3, made with
    ``projection="3d"``); ``None`` makes a new figure. ``(R3xS3)^k`` datasets need ``ax=None``
    (they draw a grid of k subplots). ``spd``: ``"mandel"`` or ``"ellipses"``. Returns the
    Figure. ValueError for a bad option, NotImplementedError for a manifold without a view.
    """
    from matplotlib.figure import Figure

    if spd not in SPD_VIEWS:
        raise ValueError(f"--spd must be one of {', '.join(SPD_VIEWS)}, got {spd!r}")
    kind, tasks = _kind(ds.manifold)
    if kind == "poses":
        if ax is not None:
            raise ValueError(f"{ds.name}: (R3xS3)^{tasks} draws a grid of subplots; pass ax=None")
        return _plot_poses_grid(ds, small=small, title=title)
    three_d = kind in ("r3", "s3", "pose") or (kind == "spd2" and spd == "mandel")
    if kind == "s3" and ax is None:
        return _plot_s3_pair(ds, title=title)
    if ax is None:
        fig = Figure(figsize=(6.4, 5.6) if three_d else (6.4, 5.2), dpi=DPI)
        ax = fig.add_subplot(projection="3d" if three_d else None)
    elif three_d and not hasattr(ax, "zaxis"):
        raise ValueError(f"{ds.name}: this view is 3-D; pass an Axes made with projection='3d'")
    if kind == "r2":
        _plot_r2(ds, ax, small)
    elif kind == "s3":
        _plot_s3(ds, ax, small, view="zoom" if small else "ball")
    elif kind == "spd2" and spd == "mandel":
        _plot_spd_mandel(ds, ax, small)
    elif kind == "spd2":
        _plot_spd_ellipses(ds, ax, small)
    elif kind == "pose":
        _plot_pose(ds, ax, small)
    else:  # r3
        idx = _thin(ds.n_samples)
        for i, c in enumerate(_colors(ds.n_demos)):
            d = ds.demos[i, idx]
            ax.plot(d[:, 0], d[:, 1], d[:, 2], color=c, lw=1.0)
        ax.plot(*([ds.goal[k]] for k in range(3)), marker="*", color="k", ms=10, ls="none")
        _equal_3d(ax, ds.demos.reshape(-1, 3))
    _small(ax, small)
    ax.set_title(title if title is not None else _title(ds), fontsize=7 if small else 10)
    if not small and ds.n_demos <= 10 and ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="upper left", frameon=False)
    return ax.figure


def _plot_s3_pair(ds, title: str | None = None):
    """The whole ball ``|r| <= pi`` beside a zoom on the demos."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11.0, 5.4), dpi=DPI)
    for i, view in enumerate(("ball", "zoom")):
        ax = fig.add_subplot(1, 2, i + 1, projection="3d")
        _plot_s3(ds, ax, False, view=view)
        ax.set_title(
            "ball |r| <= pi (boundary: cut locus -x_e)" if view == "ball" else "zoom on the demos",
            fontsize=9,
        )
        if view == "zoom" and ds.n_demos <= 10:
            ax.legend(fontsize=7, loc="upper left", frameon=False)
    fig.suptitle(
        (title if title is not None else _title(ds))
        + "\nr = vec(conj(x_e) * log_{x_e}(q)) (rad; = log_{x_e}(q)[1:] for the identity goal, "
        "half the rotation vector)",
        fontsize=9,
    )
    fig.subplots_adjust(left=0.02, right=0.97, bottom=0.04, top=0.88, wspace=0.1)
    return fig


def _title(ds) -> str:
    return f"{ds.name} ({ds.manifold.name}, {ds.n_demos} demos x {ds.n_samples})"


def _grid(n: int) -> tuple[int, int]:
    """(rows, cols): 30 -> 5 x 6, 9 -> 3 x 3."""
    cols = 6 if n > 16 else math.ceil(math.sqrt(n))
    return math.ceil(n / cols), cols


def _plot_poses_grid(ds, *, small: bool = True, title: str | None = None):
    from matplotlib.figure import Figure

    _, k = _kind(ds.manifold)
    tasks = list(ds.meta.get("tasks", [])) or [f"task {i}" for i in range(k)]
    rows, cols = _grid(k)
    fig = Figure(figsize=(3.0 * cols, 3.0 * rows), dpi=DPI)
    for i in range(k):
        ax = fig.add_subplot(rows, cols, i + 1, projection="3d")
        _plot_pose(ds, ax, True, part=i)
        _small(ax, True)
        ax.set_title(f"{i + 1}: {tasks[i] if i < len(tasks) else i}", fontsize=7)
    fig.suptitle(
        (title if title is not None else _title(ds)) + "\n" + _AXES_NOTE["pose"], fontsize=10
    )
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.03, top=0.92, wspace=0.15, hspace=0.15)
    return fig


def plot_family(family: str, out: str | Path | None = None, *, root=None, spd: str = "mandel"):
    """One small subplot per member of ``family`` (``lasa``, ``rlasa-s3``, ``rlasa-spd``,
    ``robottasks9``, ...): 30 shapes in a 5 x 6 grid, 9 tasks in 3 x 3. ``root`` goes to
    families that need the RoboTasks9 folder. Saves to ``out`` when given (`save_figure`) and
    returns the Figure."""
    from matplotlib.figure import Figure

    from snmode_drake.datasets import FAMILIES, load

    fam = family.strip().lower()
    if fam not in FAMILIES:
        raise ValueError(f"unknown family {family!r} (families: {', '.join(FAMILIES)})")
    if fam == "multi":
        raise ValueError("multi needs k (multi:2 .. multi:9); multi:k is itself a grid")
    if spd not in SPD_VIEWS:
        raise ValueError(f"--spd must be one of {', '.join(SPD_VIEWS)}, got {spd!r}")
    if out is not None:
        _check_out(out)
    options = {"root": root} if FAMILIES[fam]["needs_root"] else {}
    args = FAMILIES[fam]["args"]
    dsets = [load(f"{fam}:{a}", **options) for a in args]
    kind, _ = _kind(dsets[0].manifold)
    three_d = kind in ("r3", "s3", "pose") or (kind == "spd2" and spd == "mandel")
    rows, cols = _grid(len(dsets))
    cell = (2.4 if three_d else 2.1) if cols > 3 else 3.0
    height = cell * rows + 0.6
    fig = Figure(figsize=(cell * cols, height), dpi=DPI)
    for i, (a, ds) in enumerate(zip(args, dsets, strict=True)):
        ax = fig.add_subplot(rows, cols, i + 1, projection="3d" if three_d else None)
        label = f"{a}  (max |r| {_s3_rmax(ds):.2f} rad)" if kind == "s3" else a
        plot_dataset(ds, ax, spd=spd, small=True, title=label)
    d0 = dsets[0]
    about = FAMILIES[fam]["about"]
    fig.suptitle(
        f"{fam}: {about}\n{d0.manifold.name}, {d0.n_demos} demos x {d0.n_samples} each "
        f"(black star: goal, dot: start)\n{_AXES_NOTE[kind if kind != 'spd2' else spd]}",
        fontsize=10 if cols > 3 else 8,
    )
    top = 1 - 0.75 / height
    if three_d:
        fig.subplots_adjust(left=0.01, right=0.99, bottom=0.02, top=top, wspace=0.1, hspace=0.2)
    else:
        fig.subplots_adjust(left=0.05, right=0.99, bottom=0.05, top=top, wspace=0.4, hspace=0.5)
    if out is not None:
        save_figure(fig, out)
    return fig


def plot_named(
    name: str, out: str | Path, *, root: str | Path | None = None, spd: str = "mandel"
) -> Path:
    """Draw the dataset or family called ``name`` to the picture file ``out`` and return its
    path: a family name without ``:<arg>`` (``lasa``, ``rlasa-s3``, ``robottasks9``, ...) as
    `plot_family`'s grid, any other name (`load`) as `plot_dataset`'s picture (`save_figure`).
    ``root``: the RoboTasks9 folder (`root_option`); ``spd``: the SPD2 view. Raises ValueError
    for an unknown name, a root that does not apply, a bad ``spd`` or picture format,
    FileNotFoundError for a missing folder or data, NotImplementedError for a manifold
    without a view."""
    from snmode_drake.datasets import FAMILIES, load, root_option

    name = name.strip()
    options = root_option(name, root)
    if ":" not in name and name.lower() in FAMILIES:
        plot_family(name, out, spd=spd, **options)
        return Path(out)
    return save_figure(plot_dataset(load(name, **options), spd=spd), out)


_AXES_NOTE = {
    "r2": "axes: x, y (LASA tablet units), equal aspect",
    "r3": "axes: x, y, z, equal aspect",
    "s3": "axes: r = vec(conj(x_e) * log_{x_e}(q)) in rad (= log_{x_e}(q)[1:], identity goal), "
    "zoomed, equal aspect; the cut locus is at |r| = pi",
    "mandel": "axes: Mandel coordinates S11, S22, sqrt2 S12 (dimensionless), equal aspect",
    "ellipses": "ellipses u^T S^-1 u = 1 at 15 samples per demo, time left to right",
    "pose": "axes: x, y, z in m, equal aspect; frames: red x, green y, blue z",
}


def _check_out(out: str | Path) -> Path:
    out = Path(out)
    folder = out.parent
    if not folder.is_dir():
        raise FileNotFoundError(f"--out {out}: folder {folder} does not exist (create it first)")
    if out.is_dir():
        raise ValueError(f"--out {out} is a folder; give a file name such as {out / 'plot.png'}")
    return out


def save_figure(fig, out: str | Path, *, dpi: int = DPI, **kwargs: Any) -> Path:
    """Save ``fig`` to ``out`` (format from the suffix, png when none) through a temporary file
    in the same folder and `os.replace`, so ``out`` is either complete or untouched. The folder
    must exist (FileNotFoundError)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    out = _check_out(out)
    fmt = out.suffix.lstrip(".").lower() or "png"
    if fmt not in FigureCanvasAgg(fig).get_supported_filetypes():
        raise ValueError(f"--out {out}: unsupported picture format {fmt!r} (use .png)")
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            if fmt == "png":
                _save_png_small(fig, f, dpi, **kwargs)
            else:
                fig.savefig(f, format=fmt, dpi=dpi, **kwargs)
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)  # mkstemp makes 0600; give the usual file mode
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return out


def _save_png_small(fig, f, dpi: int, **kwargs: Any) -> None:
    """A PNG with a 256-colour palette (line drawings lose nothing visible; files are ~4x
    smaller). Pillow comes with matplotlib."""
    import io

    from PIL import Image

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, **kwargs)
    buf.seek(0)
    with Image.open(buf) as im:
        im.convert("RGB").quantize(256, dither=Image.Dither.NONE).save(f, "png", optimize=True)
