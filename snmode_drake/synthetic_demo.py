"""``snmode demo --synthetic``: fit an sNMODE to synthetic demonstrations and check its
certificate (the main ``snmode demo``, the Drake shelving job, is `diagrams.shelving_demo`).

An embedded default that needs no data: three demonstrations on the chosen manifold, spirals
into the goal drawn in its tangent space and mapped onto the manifold. An sNMODE is fitted to
their tangents for a few hundred AdamW steps; the report gives the RMSE of its solutions
against the demonstrations on the same time grid, then the model is written to a model file
(``--out``, else a temporary one), read back by the numpy runtime and checked by the
certificate of ``snmode verify``. Exit status 0 when the certificate holds. Needs neither
Drake nor any data.
"""

from __future__ import annotations

import os
import tempfile
import time

import numpy as np
import torch
from tqdm import tqdm

from snmode_drake.fileio import bad_input
from snmode_drake.manifolds import Euclidean, Manifold, get_manifold
from snmode_drake.model.snmode import SNMODE, SNMODEConfig
from snmode_drake.runtime import load_model
from snmode_drake.runtime.verify import format_report, verify
from snmode_drake.solvers import odeint


def synthetic_demos(
    m: Manifold,
    x_e: np.ndarray,
    *,
    n_demos: int = 3,
    n_samples: int = 60,
    duration: float = 5.0,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """Demonstrations ``(n_demos, n_samples, *point_shape)`` ending near ``x_e`` and their times
    ``(n_samples,)``: spirals ``zeta' = proj(-zeta + A zeta)`` (``A`` skew) in the tangent space
    at ``x_e``, started at norm 1.2, mapped onto the manifold by ``exp_{x_e}``."""
    rng = np.random.default_rng(seed)
    n = m.ambient_size
    A = rng.standard_normal((n, n))
    A = 1.5 * (A - A.T) / np.sqrt(n)
    xe = np.broadcast_to(x_e, (n_demos, *m.point_shape))

    def spiral(z):
        return m.to_flat(m.proj(xe, m.from_flat(z @ (A.T - np.eye(n)))))

    v = m.random_tangent(xe.copy(), rng=rng)
    v = 1.2 * v / np.sqrt(m.inner(xe, v, v))[(...,) + (None,) * len(m.point_shape)]
    t = np.linspace(0.0, duration, n_samples)
    zeta = odeint(spiral, m.to_flat(v), t, Euclidean(n), method="rk4", substeps=4)
    demos = m.exp(np.broadcast_to(x_e, (n_samples, *xe.shape)), m.from_flat(zeta))
    return np.moveaxis(demos, 0, 1), t


def run_demo(
    *,
    manifold: str = "S3",
    steps: int = 300,
    points: int = 10_000,
    seed: int = 0,
    out: str | None = None,
    force: bool = False,
) -> int:
    """The synthetic demo (module docstring), printing as it goes: fit an sNMODE on
    ``manifold`` to synthetic spirals for ``steps`` steps, write it to ``out`` (a ``.npz``,
    refused when it exists unless ``force``; None: a temporary file) and check its certificate
    at ``points`` points. 0 when it holds, 1 when not, 2 on bad input."""
    if steps < 0 or points < 1:
        return bad_input("snmode demo: --steps must be >= 0 and --points >= 1")
    if out:
        from snmode_drake.fileio import check_output

        try:  # before the fitting, which takes a minute
            check_output(out, "--out", suffixes=(".npz",), force=force)
        except ValueError as e:
            return bad_input(f"snmode demo: {e}")
    try:
        m = get_manifold(manifold)
    except ValueError as e:
        return bad_input(f"snmode demo: {e}")
    torch.manual_seed(seed)
    x_e = m.random_point(rng=seed + 1, scale=0.5)
    demos, t = synthetic_demos(m, x_e, seed=seed)
    print(
        f"snmode demo on {m.name}: {demos.shape[0]} synthetic demonstrations x "
        f"{demos.shape[1]} samples over {t[-1]:.1f} s, goal x_e fixed by construction"
    )

    model = SNMODE(m, x_e, SNMODEConfig(), seed=seed)
    # Tangent targets u_i = log_{x_i}(x_{i+1}) / dt (paper, stage 1a), fitted through f itself.
    dt = float(t[1] - t[0])
    xs = torch.tensor(demos[:, :-1].reshape(-1, *m.point_shape))
    us = torch.tensor(m.log(demos[:, :-1], demos[:, 1:]).reshape(-1, *m.point_shape) / dt)
    opt = torch.optim.AdamW(model.parameters(), lr=5e-3, weight_decay=1e-4)
    t0 = time.perf_counter()
    with tqdm(
        range(steps),
        desc="fit f to demo tangents",
        unit="step",
        mininterval=0.5,
        disable=steps == 0,
    ) as bar:
        for _ in bar:
            opt.zero_grad()
            r = model.f(xs) - us
            loss = m.inner(xs, r, r).mean()
            loss.backward()
            opt.step()
            bar.set_postfix(loss=f"{loss.item():.3g}", refresh=False)
    fit_s = time.perf_counter() - t0

    with torch.no_grad():
        sol = model.solve(torch.tensor(demos[:, 0]), torch.tensor(t), solver="exp", method="rk4")
    sol = np.moveaxis(sol.numpy(), 0, 1)
    err = m.dist(sol, demos)
    rmse = float(np.sqrt(np.mean(err**2)))
    scale = float(np.mean(m.dist(demos, np.broadcast_to(x_e, demos.shape))))
    print(f"fitted in {fit_s:.1f} s ({steps} steps)")
    print(
        f"solution RMSE vs demonstrations (manifold distance, same grid): {rmse:.4f} "
        f"(mean distance to goal {scale:.3f}; relative {rmse / scale:.3f})"
    )
    # The certificate is the deployed model's: written to a model file, read back by the numpy
    # runtime and checked by `snmode verify`.
    provenance = {
        "dataset": "snmode demo (synthetic spirals)",
        "solver": "tangent fit",
        "seed": seed,
        "steps": steps,
        "final_loss": float(loss.item()) if steps else None,
    }
    with tempfile.TemporaryDirectory() as tmp:
        path = out or os.path.join(tmp, "demo.npz")
        model.save(path, demos=demos, demo_times=t, provenance=provenance)
        report = verify(load_model(path), points=points, seed=seed)
    print(format_report(report))
    if out:
        print(f"model written to {out}  (check it again: snmode verify {out})")
    return 0 if report["passed"] else 1
