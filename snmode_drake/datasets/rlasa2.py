"""The improved Riemannian LASA of the paper (section "Datasets"), on ``S3`` and ``SPD2``.

The original R-LASA (`snmode_drake.datasets.rlasa`) maps each LASA-derived sequence
``v(t) in R^3`` to the manifold by one exponential map at the goal, so every shape stays within
0.78 (rad, or affine-invariant distance) of the goal. The improved set instead *integrates* the
demonstration velocities on the manifold, so that the shapes bend with its geometry and reach
much farther. The paper states: forward-difference velocities of the four R^3 sequences, linear
interpolation, gain 20, integrated on the manifold from the goal with the DC solver and RK4. It
leaves the tangent frame and the tangent scale implicit; here both are explicit parameters and
every choice is recorded in ``meta["construction"]``.

Construction, for each of the four sequences ``v_i`` of `rlasa.tangent_coordinates` (raw LASA
units, shape ``(1000, 3)``, ending at 0) on the grid ``t_k = 0.003 k``, ``k = 0..999``:

1. ``u = tangent_scale * v`` (S3 default ``1/100``, SDS-RM's S^3 scale).
2. Forward differences ``w_k = (u_{k+1} - u_k) / dt`` for ``k < 999``, ``w_999 = 0``, and the
   piecewise-linear interpolant ``w(t)`` through ``(t_k, w_k)``.
3. The demo is the solution of ``x'(t) = gain * F_x(w(t))`` ending at the goal, ``x(T) = goal``,
   ``T = t_999``, where ``F_x`` maps a velocity in R^3 to a tangent vector at ``x``:

   - ``S3`` (quaternions ``[w, x, y, z]``), ``frame="body"`` (default):
     ``F_q(w) = q (x) [0, w]`` (Hamilton product), the velocity of ``q (x) exp([0, s w])`` at
     ``s = 0`` with the project's (and SDS-RM's) quaternion exponential
     ``exp([0, u]) = [cos|u|, sin|u| u/|u|]`` (no 1/2 factor, so ``|F_q(w)| = |w|`` rad/s);
     ``frame="world"``: ``F_q(w) = [0, w] (x) q``.
   - ``SPD2``, ``frame="body"`` (the only frame): ``F_S(w) = S^1/2 W S^1/2`` with the
     symmetric square root ``S^1/2`` and ``W = [[w1, w3/sqrt2], [w3/sqrt2, w2]]`` (Mandel, as the
     original's ``M``), the velocity of ``S^1/2 expm(s W) S^1/2`` at ``s = 0``. Its
     affine-invariant norm is ``|W|_F = |w|``, so ``tangent_scale`` is the scale of the
     *whitened* tangent. At the goal ``100 I`` the original R-LASA uses the tangent
     ``M = 100 (v/100)``, i.e. whitened scale ``1/100``: that is the ``"literal"`` preset.

4. It is solved backwards from the goal: ``y(s) = x(T - s)`` solves
   ``y' = -gain * F_y(w(T - s))``, ``y(0) = goal``, integrated with
   ``odeint(..., solver="dc", method="rk4", substeps=substeps)`` on ``s_k = 0.003 k`` as an ODE
   on ``R1 x M`` whose first coordinate is the time ``s`` (``s' = 1``), so RK4 sees the
   time-dependent ``w`` at its stage times. The demo is ``y`` reversed, so its last sample is
   the goal exactly.

Goals: ``[1, 0, 0, 0]`` and ``100 I`` (as the original). Times ``0.003 * arange(1000)``.

Presets (`PRESETS_S3`, `PRESETS_SPD`): ``"literal"`` is the paper's text on SDS-RM's tangent
scale (gain 20, scale 1/100, body frame). It is the default on ``S3``, where the 30 shapes
reach 2.5-3.1 rad from the goal (up to ~0.02 rad from the antipode, the hard case for
quasi-global stability; the original reaches at most 0.78). On ``SPD2`` it reaches
affine-invariant distances 7-14 (eigenvalue ratios ~1e6), which the paper's small SPD errors
make unlikely, so the SPD default (``"default"``) keeps gain 20 and the body frame and scales the
whitened tangent down to ``SPD_DEFAULT_SCALE = 0.002`` (the literal scale / 5), which takes
the 30 shapes to 1.39-3.09 (PShape to NShape; the literal spread 6.6-14.1 is wider than a factor
2, so no single scale fits 1.5-3 exactly). ``"ambient"`` is the other literal reading: the
chart coordinates at SDS-RM's S^3 scale (``v/100``) taken as an *ambient* tangent ``U`` at the goal
``100 I``, whose affine-invariant norm is ``|U|_F / 100``, i.e. whitened scale
``SPD_AMBIENT_SCALE = 1e-4``. It is the smallest scale the text admits and reaches 0.09-0.15 from
the goal for the five shapes of the paper's table (the order of magnitude the paper's SPD errors,
0.002-0.016 for sNMODE and SDS-RM, suggest); the curvature there is small.
On ``S3`` the literal demos wind around the sphere (paths of 23-37 rad for the five shapes of
the paper's table, about 20 times the original's) and are illegible in the axis-angle view,
unlike the paper's figure of distorted but recognisable shapes. ``"legible"`` keeps gain 20 and
the body frame at a tenth of the tangent scale (``S3_LEGIBLE_SCALE = 0.001``): the 30 shapes
reach 0.80-1.43 rad (Multi_Models_1 to Khamesh), and the letters stay recognisable, as in the
paper's figure. Select it with the name ``rlasa2-s3:<Shape>:legible``.
``gain``, ``tangent_scale`` and ``frame`` given explicitly override the preset.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from snmode_drake.datasets.base import Dataset
from snmode_drake.datasets.lasa import canonical_shape
from snmode_drake.datasets.rlasa import (
    DEMO_PAIRS,
    DT,
    S3_SCALE,
    SPD_GOAL_SCALE,
    tangent_coordinates,
)
from snmode_drake.manifolds import Euclidean, Product, get_manifold
from snmode_drake.quaternion import quat_mul

GAIN = 20.0
SUBSTEPS = 1
SPD_DEFAULT_SCALE = 0.002
#: S3_SCALE read as an ambient tangent at the goal SPD_GOAL_SCALE * I: whitened S3_SCALE / 100
SPD_AMBIENT_SCALE = S3_SCALE / SPD_GOAL_SCALE

S3_LEGIBLE_SCALE = 0.001

PRESETS_S3: dict[str, dict[str, Any]] = {
    "literal": {"gain": GAIN, "tangent_scale": S3_SCALE, "frame": "body"},
    "legible": {"gain": GAIN, "tangent_scale": S3_LEGIBLE_SCALE, "frame": "body"},
}
PRESETS_SPD: dict[str, dict[str, Any]] = {
    "default": {"gain": GAIN, "tangent_scale": SPD_DEFAULT_SCALE, "frame": "body"},
    "literal": {"gain": GAIN, "tangent_scale": 1.0 / SPD_GOAL_SCALE, "frame": "body"},
    "ambient": {"gain": GAIN, "tangent_scale": SPD_AMBIENT_SCALE, "frame": "body"},
}
FRAMES_S3 = ("body", "world")
FRAMES_SPD = ("body",)

_SOURCE = (
    "integrated on the manifold from LASA (Khansari-Zadeh & Billard 2011) by the construction "
    "of the paper's improved Riemannian LASA (section 'Datasets'), from the four R^3 sequences "
    "of SDS-RM's Riemannian LASA (Saveriano, Abu-Dakka, Kyrki, RAS 2023)"
)


def velocities(u: np.ndarray, dt: float = DT) -> np.ndarray:
    """Forward differences ``(u_{k+1} - u_k) / dt`` along axis -2, the last one 0."""
    w = np.zeros_like(u)
    w[..., :-1, :] = np.diff(u, axis=-2) / dt
    return w


def _interp(w: np.ndarray, t: float, dt: float) -> np.ndarray:
    """Piecewise-linear ``w(t)`` on the grid ``dt * arange(n)`` at one time ``t`` (clamped at
    the ends): ``w (*batch, n, 3) -> (*batch, 3)``."""
    n = w.shape[-2]
    pos = min(max(float(t) / dt, 0.0), n - 1.0)
    k = min(int(math.floor(pos)), n - 2)
    f = pos - k
    return (1.0 - f) * w[..., k, :] + f * w[..., k + 1, :]


def _mandel(w: np.ndarray) -> np.ndarray:
    r = 1.0 / math.sqrt(2.0)
    W = np.empty((*w.shape[:-1], 2, 2))
    W[..., 0, 0] = w[..., 0]
    W[..., 1, 1] = w[..., 1]
    W[..., 0, 1] = W[..., 1, 0] = w[..., 2] * r
    return W


def _sqrtm(S: np.ndarray) -> np.ndarray:
    lam, V = np.linalg.eigh(0.5 * (S + np.swapaxes(S, -1, -2)))
    return np.einsum("...ij,...j,...kj->...ik", V, np.sqrt(lam), V)


def _integrate(
    w: np.ndarray, goal: np.ndarray, manifold: str, tangent, gain: float, substeps: int
) -> np.ndarray:
    """Demos ``(n_demos, n, *point_shape)`` solving ``x' = gain * tangent(x, w(t))`` with
    ``x(T) = goal``, integrated backwards from the goal (module docstring, step 4)."""
    from snmode_drake.solvers import odeint

    m = get_manifold(manifold)
    aug = Product([Euclidean(1), m])
    n_demos, n = w.shape[:2]
    T = DT * (n - 1)
    psize = m.ambient_size

    def field(z):
        # Every demo carries the same time s (its first coordinate, s' = 1): read it once.
        x = m.from_flat(z[..., 1:])
        v = -gain * tangent(x, _interp(w, T - z.reshape(-1)[0], DT))
        return np.concatenate([np.ones_like(z[..., :1]), m.to_flat(v)], axis=-1)

    z0 = np.concatenate(
        [np.zeros((n_demos, 1)), np.broadcast_to(m.to_flat(goal), (n_demos, psize))], axis=-1
    )
    s = DT * np.arange(n)
    traj = odeint(field, z0, s, aug, solver="dc", method="rk4", substeps=substeps)
    y = m.from_flat(np.asarray(traj)[..., 1:])  # (n, n_demos, *point_shape), y[0] = goal
    demos = np.moveaxis(y[::-1], 0, 1).copy()
    demos[:, -1] = goal
    return demos


def _resolve(
    presets: dict[str, dict[str, Any]],
    preset: str,
    frames: tuple[str, ...],
    family: str,
    gain,
    tangent_scale,
    frame,
    substeps,
) -> dict[str, Any]:
    if preset not in presets:
        raise ValueError(f"{family}: unknown preset {preset!r}; choose one of {', '.join(presets)}")
    p = dict(presets[preset])
    if gain is not None:
        p["gain"] = gain
    if tangent_scale is not None:
        p["tangent_scale"] = tangent_scale
    if frame is not None:
        p["frame"] = frame
    for key in ("gain", "tangent_scale"):
        val = p[key]
        if isinstance(val, bool) or not isinstance(val, int | float) or not math.isfinite(val):
            raise ValueError(f"{family}: {key} must be a finite number, got {val!r}")
        if val <= 0:
            raise ValueError(f"{family}: {key} must be positive, got {val!r}")
        p[key] = float(val)
    if p["frame"] not in frames:
        raise ValueError(
            f"{family}: unknown frame {p['frame']!r}; choose one of {', '.join(frames)}"
        )
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ValueError(f"{family}: substeps must be a positive integer, got {substeps!r}")
    p["substeps"] = substeps
    return p


def _name(family: str, shape: str, preset: str, default: str, presets: dict, p: dict) -> str:
    """The dataset's name, which `snmode_drake.datasets.load` turns back into it: that of the
    preset with this tangent scale (``preset`` first; none for the default preset, so
    ``rlasa2-s3:GShape:scale=0.001`` is ``rlasa2-s3:GShape:legible``), else ``:scale=X``.
    Presets differ only in the tangent scale, so this names every construction made with the
    default gain, frame and substeps."""
    scale = p["tangent_scale"]
    names = [preset] + [n for n in presets if n != preset]
    same = [n for n in names if presets[n]["tangent_scale"] == scale]
    if not same:
        return f"{family}:{shape}:scale={scale!r}"
    return f"{family}:{shape}" + ("" if same[0] == default else f":{same[0]}")


def _meta(shape: str, manifold: str, preset: str, p: dict[str, Any], extra: dict) -> dict:
    return {
        "source": _SOURCE,
        "shape": shape,
        "lasa_shape": f"lasa:{shape}",
        "original": f"rlasa-{'s3' if manifold == 'S3' else 'spd'}:{shape}",
        "construction": {
            "demo_pairs": [list(q) for q in DEMO_PAIRS],
            "sequences": "v_i = [x_{2i}; y_{2i}; x_{(2i+1) mod 7}] of the LASA demos (raw units)",
            "preset": preset,
            "gain": p["gain"],
            "tangent_scale": p["tangent_scale"],
            "frame": p["frame"],
            "velocities": "forward differences w_k = (u_{k+1} - u_k) / dt, u = tangent_scale v, "
            "w_999 = 0",
            "interpolation": "piecewise linear in t",
            "ode": "x'(t) = gain * F_x(w(t)), x(T) = goal, T = 0.003 * 999",
            "integration": "backwards from the goal: y(s) = x(T - s), y' = -gain F_y(w(T - s)), "
            "y(0) = goal, on R1 x M with time as the first coordinate; demo = y reversed",
            "solver": "dc",
            "method": "rk4",
            "substeps": p["substeps"],
            **extra,
        },
        "units": "dimensionless points of " + manifold,
        "dt": DT,
    }


def rlasa2_s3(
    shape: str,
    preset: str = "literal",
    *,
    gain: float | None = None,
    tangent_scale: float | None = None,
    frame: str | None = None,
    substeps: int = SUBSTEPS,
    root: str | Path | None = None,
) -> Dataset:
    """Improved R-LASA shape ``shape`` on ``S3``: 4 demos x 1000 unit quaternions, goal
    ``[1, 0, 0, 0]`` (module docstring). ``preset``: ``"literal"`` (gain 20, tangent scale
    1/100, body frame) or ``"legible"`` (tangent scale 1/1000); ``gain``, ``tangent_scale``,
    ``frame`` (``"body"``: ``q' = gain q (x) [0, w]``, ``"world"``: ``q' = gain [0, w] (x) q``)
    override it;
    ``substeps``: RK4 steps per 0.003 s interval; ``root``: a folder of LASA ``.mat`` files."""
    shape = canonical_shape(shape, "rlasa2-s3")
    p = _resolve(PRESETS_S3, preset, FRAMES_S3, "rlasa2-s3", gain, tangent_scale, frame, substeps)
    w = velocities(p["tangent_scale"] * tangent_coordinates(shape, root))
    body = p["frame"] == "body"

    def tangent(q, wt):
        u = np.concatenate([np.zeros_like(wt[..., :1]), wt], axis=-1)
        return quat_mul(q, u) if body else quat_mul(u, q)

    e = np.array([1.0, 0.0, 0.0, 0.0])
    q = _integrate(w, e, "S3", tangent, p["gain"], p["substeps"])
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    q[:, -1] = e
    return Dataset(
        name=_name("rlasa2-s3", shape, preset, "literal", PRESETS_S3, p),
        manifold="S3",
        demos=q,
        times=DT * np.arange(q.shape[1]),
        goal=e,
        meta=_meta(
            shape,
            "S3",
            preset,
            p,
            {
                "tangent": "body: F_q(w) = q (x) [0, w]; world: F_q(w) = [0, w] (x) q "
                "(Hamilton product, quaternions [w, x, y, z], no 1/2 factor: the velocity of "
                "q (x) exp([0, s w]) with exp([0, u]) = [cos|u|, sin|u| u/|u|])",
                "goal": [1.0, 0.0, 0.0, 0.0],
            },
        ),
        require_common_goal=True,
        goal_atol=1e-12,
    )


def rlasa2_spd(
    shape: str,
    preset: str = "default",
    *,
    gain: float | None = None,
    tangent_scale: float | None = None,
    frame: str | None = None,
    substeps: int = SUBSTEPS,
    root: str | Path | None = None,
) -> Dataset:
    """Improved R-LASA shape ``shape`` on ``SPD2``: 4 demos x 1000 matrices, goal ``100 I``
    (module docstring). ``preset``: ``"default"`` (gain 20, whitened tangent scale
    ``SPD_DEFAULT_SCALE``, body frame), ``"literal"`` (gain 20, SDS-RM's scale 1/100) or
    ``"ambient"`` (gain 20, whitened scale ``SPD_AMBIENT_SCALE = 1e-4``);
    ``gain``, ``tangent_scale``, ``frame`` (only ``"body"``: ``S' = gain S^1/2 W S^1/2``)
    override it; ``substeps``: RK4 steps per 0.003 s interval; ``root``: LASA ``.mat`` folder."""
    shape = canonical_shape(shape, "rlasa2-spd")
    p = _resolve(
        PRESETS_SPD, preset, FRAMES_SPD, "rlasa2-spd", gain, tangent_scale, frame, substeps
    )
    w = velocities(p["tangent_scale"] * tangent_coordinates(shape, root))

    def tangent(S, wt):
        R = _sqrtm(S)
        V = R @ _mandel(wt) @ R
        return 0.5 * (V + np.swapaxes(V, -1, -2))

    goal = SPD_GOAL_SCALE * np.eye(2)
    spd = _integrate(w, goal, "SPD2", tangent, p["gain"], p["substeps"])
    spd = 0.5 * (spd + np.swapaxes(spd, -1, -2))
    spd[:, -1] = goal
    return Dataset(
        name=_name("rlasa2-spd", shape, preset, "default", PRESETS_SPD, p),
        manifold="SPD2",
        demos=spd,
        times=DT * np.arange(spd.shape[1]),
        goal=goal,
        meta=_meta(
            shape,
            "SPD2",
            preset,
            p,
            {
                "tangent": "body: F_S(w) = S^1/2 W S^1/2, S^1/2 the symmetric square root, "
                "W = [[w1, w3/sqrt2], [w3/sqrt2, w2]] (Mandel); |F_S(w)|_S = |w|, so "
                "tangent_scale scales the whitened tangent (SDS-RM's original: 1/100 at 100 I)",
                "goal_scale": SPD_GOAL_SCALE,
            },
        ),
        require_common_goal=True,
        goal_atol=1e-12,
    )
