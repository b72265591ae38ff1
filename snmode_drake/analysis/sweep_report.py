"""A field sweep's report (`snmode_drake.analysis.field_sweep.SweepReport`) for people: the basin
picture (`plot_basin`) and the table ``snmode sweep --level field`` prints (`format_report`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from snmode_drake.analysis.field_sweep import BOUND_TOL, SweepReport
from snmode_drake.manifolds import SPD, Euclidean, Product, Sphere

if TYPE_CHECKING:
    from matplotlib.colors import Colormap, Normalize


# --- picture ----------------------------------------------------------------------------------
def _views(
    manifold, x_e: np.ndarray, x: np.ndarray
) -> list[tuple[str, np.ndarray, list[str], bool]]:
    """``[(title, coordinates (n, 2 or 3), axis labels, is S^3), ...]`` for at most two components
    with a picture view: S^3 as ``r = vec(conj(x_e) log_{x_e}(q))`` (rad), R^2/R^3 and spheres
    in R^2/R^3 as their coordinates, SPD(2) in Mandel coordinates."""
    from snmode_drake.datasets.plot import s3_goal_tangent, spd_mandel

    comps = manifold.components if isinstance(manifold, Product) else (manifold,)
    xs = manifold.split(x) if isinstance(manifold, Product) else [x]
    es = manifold.split(x_e) if isinstance(manifold, Product) else [x_e]
    out = []
    for c, xc, ec in zip(comps, xs, es, strict=True):
        if isinstance(c, Sphere) and c.ambient_size == 4:
            out.append(
                (
                    f"{c.name}: r = log_x_e(q) in the goal's frame (|r| = pi: cut locus)",
                    s3_goal_tangent(ec, xc),
                    ["rx (rad)", "ry (rad)", "rz (rad)"],
                    True,
                )
            )
        elif isinstance(c, Euclidean | Sphere) and c.ambient_size in (2, 3):
            labels = ["x", "y", "z"][: c.ambient_size]
            out.append((f"{c.name}: coordinates (data units)", np.asarray(xc), labels, False))
        elif isinstance(c, SPD) and c.n == 2:
            out.append(
                (
                    f"{c.name}: Mandel coordinates",
                    spd_mandel(xc),
                    ["S11", "S22", "sqrt2 S12"],
                    False,
                )
            )
        if len(out) == 2:
            break
    return out


@dataclass(frozen=True)
class _Marks:
    """How `plot_basin` marks the starts of a report with ``n`` starts."""

    tc: np.ndarray  #: (n,) time to converge (NaN where not converged)
    norm: Normalize  #: time to converge -> [0, 1], over the converged starts' range
    cmap: Colormap  #: viridis without its yellow end
    #: the not converged, by how they ended: ``(mask (n,), colour, label)``
    groups: list[tuple[np.ndarray, str, str]]
    size: float  #: converged dots, pt^2 (smaller above 2000 starts)
    cross: float  #: not-converged crosses, pt^2
    cross_lw: float  #: their line width, pt


def _marks(r: SweepReport) -> _Marks:
    """The colours, groups and marker sizes `plot_basin` draws ``r``'s starts with."""
    from matplotlib import colormaps
    from matplotlib.colors import ListedColormap, Normalize

    bad = ~r.on_cut & ~r.converged
    # not converged, by how they ended: red at the duration (or non-finite), orange out of steps
    groups = [
        (bad & (r.status == "step budget"), "orange", "gave up: step budget"),
        (bad & (r.status != "step budget"), "red", "not converged"),
    ]
    tc = r.time_to_converge
    vmin = float(np.nanmin(tc)) if np.isfinite(tc).any() else 0.0
    vmax = float(np.nanmax(tc)) if np.isfinite(tc).any() else 1.0
    n = len(r.starts)
    cross, cross_lw = (18, 0.8) if n <= 2000 else (6, 0.5)
    return _Marks(
        tc=tc,
        norm=Normalize(vmin, max(vmax, vmin + 1e-12)),
        # viridis without its yellow end, which reads as the orange of "step budget"
        cmap=ListedColormap(colormaps["viridis"](np.linspace(0.0, 0.8, 256))),
        groups=groups,
        size=6 if n <= 2000 else 2,
        cross=cross,
        cross_lw=cross_lw,
    )


def _draw_view(fig, cell, view, goal: np.ndarray, r: SweepReport, mk: _Marks) -> None:
    """One component's view of the starts in the grid cell ``cell``: the not converged as
    crosses, the converged coloured by time to converge, those on the cut locus as black
    triangles, ``goal`` (x_e in the view, (2,) or (3,)) as a black star. ``view`` is one of
    `_views`' tuples."""
    from snmode_drake.datasets.plot import _ball

    name, p, labels, is_s3 = view
    three = p.shape[-1] == 3
    ax = fig.add_subplot(cell, projection="3d" if three else None)
    if three:
        ax.computed_zorder = False  # draw in call order: the converged over the crosses
    if is_s3:
        _ball(ax, math.pi, small=False)
    for sel, color, label in mk.groups:
        if sel.any():
            ax.scatter(*p[sel].T, marker="x", color=color, s=mk.cross, lw=mk.cross_lw, label=label)
    conv = r.converged
    ax.scatter(
        *p[conv].T,
        c=mk.tc[conv],
        cmap=mk.cmap,
        norm=mk.norm,
        s=mk.size,
        alpha=0.8,
        lw=0,
        label="converged",
        **({"depthshade": False} if three else {}),
    )
    if r.on_cut.any():
        ax.scatter(*p[r.on_cut].T, marker="^", color="k", s=18, label="on cut locus")
    ax.plot(*([v] for v in goal), marker="*", color="k", ms=9, ls="none", label="x_e", zorder=10)
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    if three:
        ax.set_zlabel(labels[2])
        ax.set_box_aspect((1, 1, 1))
    else:
        ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(name, fontsize=10)
    leg = ax.legend(fontsize=8, loc="upper left", frameon=False)
    for hnd in leg.legend_handles:
        if hasattr(hnd, "set_sizes"):  # scatter markers at a legible size
            hnd.set_sizes([20])


def _draw_colorbar(fig, r: SweepReport, mk: _Marks) -> None:
    """The time-to-converge colour bar, right of the views."""
    from matplotlib.cm import ScalarMappable

    cax = fig.add_axes((0.93, 0.56, 0.012, 0.3))
    cb = fig.colorbar(ScalarMappable(norm=mk.norm, cmap=mk.cmap), cax=cax)
    cb.set_label(f"time to converge (d <= {r.settings['tol']:g})")


def _draw_traces(ax, r: SweepReport, mk: _Marks) -> None:
    """``V(t)/V_0`` of the traced starts on ``ax`` (log scale), coloured like their starts,
    against the bound ``exp(-alpha t)`` and the stopping level of the largest ``V_0``."""
    t_end = 0.0
    for i, t, V in r.traces:
        ok = V > 0
        ax.semilogy(
            t[ok],
            V[ok] / r.V0[i],
            lw=0.8,
            color=mk.cmap(mk.norm(mk.tc[i]))
            if r.converged[i]
            else ("orange" if r.status[i] == "step budget" else "red"),
        )
        t_end = max(t_end, float(t[-1]) if len(t) else 0.0)
    tt = np.linspace(0.0, max(t_end, 1e-12), 200)
    ax.semilogy(
        tt, np.exp(-r.alpha * tt), "k--", lw=1.5, label=f"bound exp(-alpha t), alpha = {r.alpha:g}"
    )
    ax.axhline(
        r.settings["stop at V <="] / max(float(np.max(r.V0[~r.on_cut], initial=0)), 1e-300),
        color="0.5",
        lw=0.8,
        ls=":",
        label="stop at V = eps tol^2 (for the largest V0)",
    )
    ax.set_xlabel("t")
    ax.set_ylabel("V(x(t)) / V(x(0))")
    ax.set_title(f"V along {len(r.traces)} trajectories", fontsize=10)
    ax.legend(fontsize=8, frameon=False, loc="lower left")
    ax.grid(True, which="major", lw=0.3)


def _draw_time_to_converge(ax, r: SweepReport, mk: _Marks) -> None:
    """Time to converge against the initial distance on ``ax``; the not converged as crosses
    at their last time."""
    conv = r.converged
    ax.scatter(
        r.initial_distance[conv],
        mk.tc[conv],
        c=mk.tc[conv],
        cmap=mk.cmap,
        norm=mk.norm,
        s=mk.size,
        lw=0,
        zorder=2,
    )
    for sel, color, label in mk.groups:
        if sel.any():
            ax.scatter(
                r.initial_distance[sel],
                r.final_time[sel],
                marker="x",
                color=color,
                s=mk.cross,
                lw=mk.cross_lw,
                label=f"{label} (at its last time)",
                zorder=1,
            )
    if (~r.on_cut & ~conv).any():
        ax.legend(fontsize=8, frameon=True, framealpha=0.8, loc="best")
    ax.set_xlabel("d(x(0), x_e)")
    ax.set_ylabel("time to converge")
    ax.set_title("time to converge against the initial distance", fontsize=10)
    ax.grid(True, lw=0.3)


def _bottom_cells(gs, n_views: int):
    """The grid cells of the ``V(t)`` traces and of the time-to-converge plot: with one view,
    time to converge beside it and the traces below across; with none, side by side over
    both rows; else both below."""
    if n_views == 1:
        return gs[1, :], gs[0, 1]
    if not n_views:
        return gs[:, 0], gs[:, 1]
    return gs[1, 0], gs[1, 1]


def _suptitle(r: SweepReport, title: str | None) -> str:
    """The figure's title: ``title`` (default: the model, its manifold and alpha), then the
    starts, the share converged and the solver."""
    s = r.summary()
    frac = s["convergence fraction"]
    return (
        (title or f"{r.model or 'model'} ({r.manifold}, alpha = {r.alpha:g})")
        + f"\n{s['starts']} starts ({r.settings['region']}): "
        + (f"{100 * frac:.2f}% converged" if frac is not None else "none off the cut locus")
        + f", {s['on cut locus']} on the cut locus; {r.settings['solver']}/{r.settings['method']}"
    )


def plot_basin(report: SweepReport, out, *, title: str | None = None):
    """Draw the basin of a `SweepReport` to ``out`` (PNG; `datasets.plot.save_figure`).

    Top row: the starts in the view of each component (S^3: axis-angle ``r``, R^3: positions,
    SPD(2): Mandel coordinates; at most two components), coloured by time to converge;
    not converged: red crosses; on the cut locus: black triangles; ``x_e``: a black star.
    Bottom row: ``V(t)/V_0`` of the traced starts (log scale) against the bound
    ``exp(-alpha t)``, and time to converge against the initial distance. Returns the path;
    raises what `save_figure` raises (ValueError for an unsupported format, OSError)."""
    from matplotlib.figure import Figure

    from snmode_drake.datasets.plot import save_figure
    from snmode_drake.manifolds import get_manifold

    r = report
    m = get_manifold(r.manifold)
    views = _views(m, r.x_e, r.starts)
    goal = _views(m, r.x_e, r.x_e[None])
    mk = _marks(r)
    ncols = max(len(views), 2)
    fig = Figure(figsize=(6.0 * ncols, 10.4), dpi=100)
    gs = fig.add_gridspec(2, ncols, height_ratios=(1.25, 1.0))
    for k, view in enumerate(views):
        _draw_view(fig, gs[0, k], view, goal[k][1][0], r, mk)
    if views:
        _draw_colorbar(fig, r, mk)
    trace_cell, time_cell = _bottom_cells(gs, len(views))
    _draw_traces(fig.add_subplot(trace_cell), r, mk)
    _draw_time_to_converge(fig.add_subplot(time_cell), r, mk)
    fig.suptitle(_suptitle(r, title), fontsize=11)
    fig.subplots_adjust(left=0.06, right=0.9, bottom=0.06, top=0.9, wspace=0.25, hspace=0.25)
    return save_figure(fig, out, dpi=100)


# --- text -----------------------------------------------------------------------------
def format_report(r: SweepReport) -> str:
    """The human-readable table of `snmode sweep MODEL --level field`."""
    s, st = r.summary(), r.settings

    def g(v, fmt=".4g"):
        return "n/a" if v is None else format(v, fmt)

    tc, rate, ex, inc = s["time to converge"], s["rate"], s["bound excess"], s["V increase"]
    frac = s["convergence fraction"]
    n_off = s["starts"] - s["on cut locus"]
    ctl = st["step control"]
    steps = (
        f"fixed dt = {st['dt']:g}" if ctl is None else f"adaptive steps (h <= {ctl['h_max']:.3g})"
    )
    ended = ", ".join(f"{k} {v}" for k, v in s["ended"].items() if v and k != "cut locus")
    rows = [
        (
            "converged",
            f"{s['converged']} / {n_off}" + (f" ({100 * frac:.2f}%)" if frac is not None else ""),
        ),
        (
            "time to converge  median / p95 / max",
            f"{g(tc['median'])} / {g(tc['p95'])} / {g(tc['max'])}",
        ),
        ("empirical rate  median / min", f"{g(rate['median'])} / {g(rate['min'])}"),
        ("  min rate / alpha", g(rate["min / alpha"])),
        ("bound  max ln(V e^(alpha t) / V0)", g(ex["max"], ".3g")),
        (
            f"  starts above {BOUND_TOL:g}",
            g(None if ex["fraction above tol"] is None else 100 * ex["fraction above tol"], ".2f")
            + "%",
        ),
        (
            "V increase per step  max abs / rel",
            f"{g(inc['max'], '.3g')} / {g(inc['max relative'], '.3g')}",
        ),
        (
            "  starts with an increase",
            g(None if inc["fraction of starts"] is None else 100 * inc["fraction of starts"], ".2f")
            + "%",
        ),
        (
            "steps  max / total (rejected; V rose)",
            f"{s['steps']['max']} / {s['steps']['total']} ({s['steps']['rejected']}; "
            f"{s['steps']['rejected for a rise of V']})",
        ),
        ("final distance  max", g(s["final distance max"], ".3g")),
        (
            "final time  min / median / max",
            " / ".join(g(s["final time"][k], ".4g") for k in ("min", "median", "max")),
        ),
    ]
    lines = [
        f"model {r.model}: {r.manifold}, variant {r.variant}, alpha = {r.alpha:g}, eps = {r.eps:g}",
        f"{s['starts']} starts ({st['region']}; seed {st['seed']}); "
        f"{s['on cut locus']} on the cut locus (f = 0 there; excluded)",
        f"{st['solver']}/{st['method']}, duration {st['duration']:.4g} ({st['duration rule']}), "
        f"{steps}; converged: d(x(T), x_e) <= {st['tol']:g}; stop at V <= {st['stop at V <=']:.3g}",
        f"ended: {ended}" if ended else "",
        "",
        f"  {'quantity':<40}value",
    ]
    lines += [f"  {k:<40}{v}" for k, v in rows]
    lines.append(f"  {'elapsed':<40}{r.elapsed_s:.1f} s")
    bad = r.worst()["not converged"]
    if bad:
        w = bad[0]
        lines += [
            "",
            f"farthest not converged (start {w['index']}): "
            f"{np.array2string(np.asarray(w['x0']), precision=4, max_line_width=200)}, "
            f"ended: {w['ended']}, final distance {g(w['final distance'], '.3g')}, "
            f"V {g(w['V0'], '.3g')} -> {g(w['V final'], '.3g')}",
        ]
    lines += [
        "",
        "sweep: "
        + (
            "PASS (every start off the cut locus converged)"
            if r.passed
            else "FAIL (not every start off the cut locus converged)"
        ),
    ]
    if r.variant == "manek_kolter":
        lines.append("(a Manek-Kolter model: its base field is not pinned at x_e)")
    return "\n".join(line for i, line in enumerate(lines) if line or i > 3)
