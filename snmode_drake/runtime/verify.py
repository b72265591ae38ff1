"""``snmode verify MODEL``: a sampled stability certificate for a model file (numpy only).

Points: `snmode_drake.runtime.sampling.certificate_points` (uniform on sphere parts, a box of
half-width ``box`` around ``x_e`` on Euclidean parts, a geodesic ball of radius ``spd_radius`` on
SPD parts, shells down to 1e-10 around ``x_e`` and 1e-6 around its cut locus) plus the recorded
training demonstrations, if the file has them. Conditions (all must hold):

    V(x_e) = 0 and f(x_e) = 0                      (to 1e-12)
    V(x) >= eps d(x, x_e)^2                        (the theorem's lower bound, to 1e-9 relative)
    L_f V + alpha V <= tol (1 + |L_g V| + alpha V)  off the cut locus, tol = 1e-9
    D + alpha V <= fd_tol (1 + |f|^2 + V),  h = 1e-6, fd_tol = 1e-4, with
        D = min(D(h), 2 D(h/2) - D(h)),  D(s) = (V(exp_x(s f)) - V(x)) / s
    grad V != 0 away from x_e and the cut locus

The last-but-one is an integration check independent of the hand-written gradient: Exp-Euler
steps of length h and h/2 must decrease V at the certified rate. Both quotients estimate the
true derivative of V along f: the plain one with the first-order bias ``(h/2) f^T Hess V f``,
which on a strongly curved V (a trained one far from the data) exceeds the tolerance although
``L_f V`` is right; the Richardson combination without it, but with three times the rounding
and no accuracy where V is not smooth on the scale of a step (within ``h |f|`` of the cut
locus). A wrong gradient, i.e. an f that does not decrease V, fails both.
"""

from __future__ import annotations

import math
import threading

import numpy as np
from tqdm import tqdm

from snmode_drake.runtime import Model, parallel
from snmode_drake.runtime.sampling import BOX_HALF_WIDTH, SPD_RADIUS, certificate_points

TOL = 1e-9
FD_STEP = 1e-6
FD_TOL = 1e-4
EXACT_TOL = 1e-12
CHUNK = 20_000
#: the most points ``snmode verify --points`` takes: their arrays are held at once
MAX_POINTS = 5_000_000


def chunk_columns(model: Model, xc: np.ndarray) -> dict[str, np.ndarray]:
    """What the certificate's checks read at the points ``xc``, on one thread: ``V``, ``L_f V``,
    ``L_g V``, ``d^2``, the cut-locus mask, the finite-difference quotient, ``|f|^2``,
    ``|grad V|^2``. `verify` maps it over chunks of its points (threads or a cluster)."""
    m = model.manifold
    xe = np.broadcast_to(model.x_e, xc.shape[1:])
    ev = model.evaluate(xc, threads=1)
    f, G, g, V = ev["f"], ev["grad_V"], ev["g"], ev["V"]
    Vh = model.V(m.exp(xc, FD_STEP * f), threads=1)
    Vh2 = model.V(m.exp(xc, (FD_STEP / 2) * f), threads=1)
    cut = m.near_cut(xe, xc, float(np.finfo(np.float64).eps) ** 0.5)
    D1 = (Vh - V) / FD_STEP
    D = np.minimum(D1, 2 * (Vh2 - V) / (FD_STEP / 2) - D1)
    return {
        "V": V,
        "lf": m.inner(xc, G, f),
        "lg": m.inner(xc, G, g),
        "d2": m.sqdist(xc, np.broadcast_to(xe, xc.shape)),
        "cut": np.zeros(len(xc), bool) if cut is None else cut,
        "fd": D + model.alpha * V,
        "nf2": m.inner(xc, f, f),
        "ng2": m.inner(xc, G, G),
    }


def _sample(
    model: Model, points: int, seed: int, box: float, spd_radius: float
) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray]:
    """The certificate's points: `certificate_points`' groups plus the model file's
    demonstrations (group ``"demos"``) where it has them. Returns ``(groups, names, x)``:
    each group's points ``(n_group, *point_shape)``, then all points ``x (n, *point_shape)``
    and each one's group name ``names (n,)``."""
    m = model.manifold
    groups = certificate_points(m, model.x_e, points, box=box, spd_radius=spd_radius, rng=seed)
    if model.demos is not None:
        groups["demos"] = model.demos.reshape(-1, *m.point_shape)
    names = np.concatenate([[g] * len(v) for g, v in groups.items()])
    x = np.concatenate(list(groups.values()))
    return groups, names, x


def _all_columns(
    model: Model, x: np.ndarray, progress: bool, threads: int | None, client
) -> dict[str, np.ndarray]:
    """`chunk_columns` over all the points ``x`` (n, *point_shape), in chunks of `CHUNK`: on
    ``threads`` workers, or on the cluster of ``client`` when it is not None; a progress bar
    on stderr with ``progress``. Returns each column over all points, (n,), in point order."""
    lock = threading.Lock()
    parts_of = parallel.chunks(len(x), CHUNK)
    with tqdm(total=len(x), desc="verify", unit="pt", disable=not progress, mininterval=0.5) as bar:
        if client is not None:
            from snmode_drake.runtime import cluster

            parts = cluster.map_model(client, model, chunk_columns, [x[s] for s in parts_of], bar)
        else:

            def columns(s: slice) -> dict[str, np.ndarray]:
                out = chunk_columns(model, x[s])
                with lock:
                    bar.update(s.stop - s.start)
                return out

            parts = parallel.map_chunks(columns, parts_of, threads)
    cols = {k: [p[k] for p in parts] for k in parts[0]}
    return {k: np.concatenate(v) for k, v in cols.items()}


def _margins(model: Model, c: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Per point, from `_all_columns`' ``c``: ``"lyap"`` (L_f V + alpha V) and its bound
    ``"lyap_bound"``, the finite-difference bound ``"fd_bound"``, the masks ``"off"`` (off the
    cut locus) and ``"away"`` (off it and off x_e), and ``"ratio"`` (V / d^2; inf where not
    away)."""
    off = ~c["cut"]
    away = off & (c["d2"] > 0)
    return {
        "off": off,
        "away": away,
        "lyap": c["lf"] + model.alpha * c["V"],
        "lyap_bound": TOL * (1 + np.abs(c["lg"]) + model.alpha * c["V"]),
        "fd_bound": FD_TOL * (1 + c["nf2"] + c["V"]),
        "ratio": np.where(away, c["V"] / np.where(away, c["d2"], 1.0), np.inf),
    }


def _checks(model: Model, c: dict[str, np.ndarray], mg: dict[str, np.ndarray]) -> dict:
    """The conditions of the module docstring, each as ``name: (passed, value)`` with the
    value of `CHECK_TEXT`'s ``measured`` (None where no point is away from x_e)."""
    at = model.evaluate(model.x_e)
    off, away, lyap, ratio = mg["off"], mg["away"], mg["lyap"], mg["ratio"]
    tiny = math.sqrt(float(np.finfo(np.float64).tiny))
    zero_grad = away & (c["ng2"] <= tiny)
    return {
        "V(x_e) = 0": (abs(float(at["V"])) <= EXACT_TOL, float(at["V"])),
        "f(x_e) = 0": (float(np.abs(at["f"]).max()) <= EXACT_TOL, float(np.abs(at["f"]).max())),
        "V >= eps d^2": (
            bool(ratio[away].min() >= model.eps * (1 - TOL)) if away.any() else True,
            float(ratio[away].min()) if away.any() else None,
        ),
        "L_f V + alpha V <= 0": (
            bool(np.all((lyap <= mg["lyap_bound"])[off])),
            float(lyap[off].max()),
        ),
        "finite-difference decrease": (
            bool(np.all((c["fd"] <= mg["fd_bound"])[off])),
            float(c["fd"][off].max()),
        ),
        "grad V != 0": (not bool(zero_grad.any()), float(zero_grad.mean())),
    }


def _worst(score, names, x, c, mg, n: int = 5) -> list[dict]:
    """The ``n`` points off the cut locus with the largest ``score`` (n_points,), largest
    first: each one's group, point, V, L_f V + alpha V and finite-difference quotient."""
    idx = np.argsort(-np.where(mg["off"], score, -np.inf))[:n]
    return [
        {
            "group": str(names[i]),
            "x": x[i].tolist(),
            "V": float(c["V"][i]),
            "L_f V + alpha V": float(mg["lyap"][i]),
            "fd": float(c["fd"][i]),
        }
        for i in idx
    ]


def verify(
    model: Model,
    *,
    points: int = 100_000,
    seed: int = 0,
    box: float = BOX_HALF_WIDTH,
    spd_radius: float = SPD_RADIUS,
    progress: bool = False,
    threads: int | None = None,
    client=None,
) -> dict:
    """Evaluate the certificate; returns a JSON-ready report with ``"passed"``. The points
    run in chunks on ``threads`` workers (default `parallel.threads`), or with ``client`` (a
    ``distributed.Client``, `snmode_drake.runtime.cluster.connect`) on the cluster's workers;
    the report does not depend on where they ran."""
    groups, names, x = _sample(model, points, seed, box, spd_radius)
    c = _all_columns(model, x, progress, threads, client)
    mg = _margins(model, c)
    checks = _checks(model, c, mg)
    return {
        "model": model.path,
        "manifold": model.manifold.name,
        "variant": model.variant,
        "alpha": model.alpha,
        "eps": model.eps,
        "points": int(len(x)),
        "groups": {k: int(len(v)) for k, v in groups.items()},
        "on cut locus (excluded)": int(c["cut"].sum()),
        "checks": {
            k: {
                "passed": bool(ok),
                "value": val,
                **dict(zip(("measured", "passes when"), CHECK_TEXT[k], strict=True)),
            }
            for k, (ok, val) in checks.items()
        },
        # ranked by the quantity relative to its tolerance scale: the nearest to failing first
        "worst (L_f V + alpha V)": _worst(mg["lyap"] / mg["lyap_bound"], names, x, c, mg),
        "worst (finite difference)": _worst(c["fd"] / mg["fd_bound"], names, x, c, mg),
        "settings": {
            "box": box,
            "spd_radius": spd_radius,
            "seed": seed,
            "tol": TOL,
            "fd_step": FD_STEP,
            "fd_tol": FD_TOL,
        },
        "checksum": model.checksum,
        "passed": all(ok for ok, _ in checks.values()),
    }


#: per check: what its ``value`` is, and the test it passes (the tolerances of this module)
CHECK_TEXT = {
    "V(x_e) = 0": ("|V(x_e)|", f"<= {EXACT_TOL:g}"),
    "f(x_e) = 0": ("max |f(x_e)|", f"<= {EXACT_TOL:g}"),
    "V >= eps d^2": ("min V / d^2 off x_e", f">= eps (1 - {TOL:g})"),
    "L_f V + alpha V <= 0": ("max L_f V + alpha V", f"<= {TOL:g} (1 + |L_g V| + alpha V) at each"),
    "finite-difference decrease": ("max D + alpha V", f"<= {FD_TOL:g} (1 + |f|^2 + V) at each"),
    "grad V != 0": ("share with grad V = 0", "= 0"),
}


def format_report(r: dict) -> str:
    """The human-readable table: per check the quantity measured, its value over the points
    (off the cut locus) and the test it passes."""
    groups = ", ".join(f"{k} {v}" for k, v in r["groups"].items())
    lines = [
        f"model {r['model']}: {r['manifold']}, variant {r['variant']}, alpha = {r['alpha']:g}, "
        f"eps = {r['eps']:g}",
        f"{r['points']} points ({groups}); {r['on cut locus (excluded)']} on the cut locus",
        "file checksum: "
        + (
            f"SHA-256 matches ({r['checksum'][:16]}...)"
            if r.get("checksum")
            else "none (a file written before checksums; saving it again adds one)"
        ),
        "",
        f"  {'condition':<28}{'measured':<24}{'value':>11}   {'passes when':<44}result",
    ]
    for name, chk in r["checks"].items():
        v = chk["value"]
        vs = "n/a" if v is None else f"{v:.4g}"
        lines.append(
            f"  {name:<28}{chk.get('measured', ''):<24}{vs:>11}   "
            f"{chk.get('passes when', ''):<44}{'ok' if chk['passed'] else 'FAIL'}"
        )
    w = r["worst (L_f V + alpha V)"][0] if r["worst (L_f V + alpha V)"] else None
    if w:
        lines += [
            "",
            f"worst point for L_f V + alpha V ({w['group']}): "
            f"{np.array2string(np.asarray(w['x']), precision=4, max_line_width=200)}, "
            f"L_f V + alpha V = {w['L_f V + alpha V']:.3g}, V = {w['V']:.3g}",
        ]
    lines += ["", "certificate: " + ("PASS" if r["passed"] else "FAIL")]
    if r["variant"] == "manek_kolter":
        lines.append("(a Manek-Kolter model: its base field is not pinned at x_e)")
    return "\n".join(lines)
