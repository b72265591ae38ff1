"""The RoboTasks9 and k-manipulator sections of the results report (`experiments.report`):
the figure's rows, the configs tried per k, the best per k, the training profile and the
stability sweeps."""

from __future__ import annotations

import json
from pathlib import Path

from experiments.report_common import RESULTS, _best_rows, _cell, _provenance


def manytasks_section() -> list[str]:
    """RoboTasks9 and k manipulators (``experiments/manytasks.py``): the per-k rows beside the
    paper's, the linear fit of time against dimension, the single-task rows."""
    out = ["## RoboTasks9 and k manipulators (figure manytasks)", ""]
    p = RESULTS / "manytasks.json"
    if not p.is_file():
        return out + ["_Missing: run `python experiments/manytasks.py multi` and `fit`._", ""]
    data = json.loads(p.read_text())
    out += [
        "| k | dim | RMSE (m, rad) | RMSE (cm, rad) | paper loss | time (s) | paper time (s) "
        "| peak MiB |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in data.get("per_k", []):
        paper_time = _cell(r["paper_time_s"]) if r["paper_time_s"] is not None else "—"
        out.append(
            f"| {r['k']} | {r['dimension']} | {_cell(r['rmse'])} | {_cell(r['rmse_paper_units'])} "
            f"| {_cell(r['paper_loss'])} | {_cell(r['time_s'])} | {paper_time} "
            f"| {_cell(r['peak_rss_mib'])} |"
        )
    fit = data.get("fit") or {}
    pfit = data.get("paper", {}).get("fit") or {}
    if fit:
        out += [
            "",
            f"Linear fit of time against dimension over {fit.get('n')} k: slope "
            f"{_cell(fit.get('slope'))} s/dim, intercept {_cell(fit.get('intercept'))} s, "
            f"R^2 {_cell(fit.get('r2'))}; the paper's eight times: slope "
            f"{_cell(pfit.get('slope'))} s/dim, intercept {_cell(pfit.get('intercept'))} s, "
            f"R^2 {_cell(pfit.get('r2'))}.",
        ]
    single = data.get("single") or []
    if single:
        out += [
            "",
            "| task alone | seed | RMSE (m, rad) | RMSE (cm, rad) | position (cm) "
            "| orientation (rad) | time (s) | peak MiB |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in single:
            out.append(
                f"| {r['task']} | {r['seed']} | {_cell(r['rmse'])} "
                f"| {_cell(r['rmse_paper_units'])} "
                f"| {_cell(r.get('rmse_position_cm'))} | {_cell(r.get('rmse_orientation_rad'))} "
                f"| {_cell(r['time_s'])} | {_cell(r['peak_rss_mib'])} |"
            )
    out += ["", "![manytasks](manytasks.png)", ""]
    prov = [f"Command: `{data.get('command')}` (rows: `{data.get('source')}`)."]
    prov += [f"{k.capitalize()}: {data[k]}." for k in ("commit", "machine", "date") if k in data]
    return out + [" ".join(prov), ""]


#: the buckets of `experiments.manytasks_profile` (`manytasks.py profile`), in the report's order
PROFILE_BUCKETS = ("networks", "lyapunov", "manifold", "solver", "other")


def _shares(entry: dict) -> str:
    """A profile bucket's ``"cProfile / sampled %"``."""
    c, t = (100 * entry.get(key, 0) for key in ("cprofile_share", "sampled_share"))
    return f"{c:.0f} / {t:.0f} %"


def profile_section(path: Path | None = None) -> list[str]:
    """Where a k-manipulator training step spends its time (``python experiments/manytasks.py
    profile``, ``results/manytasks-profile.json``): per profiled k and stage, the wall time per
    step and each bucket's share of it, by cProfile and by the sampler."""
    command = "python experiments/manytasks.py profile --k 9"
    out = ["### Where a training step spends its time (profile)", ""]
    p = path or RESULTS / "manytasks-profile.json"
    if not p.is_file():
        return out + [f"_Missing: run `{command}`._", ""]
    data = json.loads(p.read_text())
    buckets = data.get("buckets", {})
    out += [
        "Share of each stage's step time per bucket, by cProfile / by sampling the stack ("
        + "; ".join(f"{b}: {buckets[b]}" for b in PROFILE_BUCKETS if b in buckets)
        + "). The autograd engine's own work (the backward of torch operations) is part of "
        "`other`, and shown apart too.",
        "",
        "| k | stage | shot | s per step | "
        + " | ".join(PROFILE_BUCKETS)
        + " | of which autograd engine |",
        "|---|---|---|---|" + "---|" * (len(PROFILE_BUCKETS) + 1),
    ]  # fmt: skip
    prov = []
    for k, prof in sorted(data.get("profiles", {}).items(), key=lambda kv: int(kv[0])):
        for name, st in prof["stages"].items():
            shares = [st["buckets"].get(b, {}) for b in PROFILE_BUCKETS]
            shares.append(st.get("autograd_engine", {}))
            cells = [_shares(b) for b in shares]
            out.append(
                f"| {k} | {name} | {st.get('shot') or '—'} | {_cell(st['wall_s_per_step'])} | "
                + " | ".join(cells)
                + " |"
            )
        prov.append(
            f"k = {k}: `{prof.get('command', command)}`, config {prof.get('config')}, "
            f"commit {prof.get('commit')}, {prof.get('machine')}, {prof.get('date')}."
        )
    return out + [""] + prov + [""]


def stability_section(
    path: Path | None = None,
    title: str = "Stability of the k-manipulator models (verify and the field sweep)",
    command: str = "python experiments/manytasks.py stability --model MODEL",
) -> list[str]:
    """`snmode verify` and `snmode sweep` (level field) on trained models, one row each
    (``python experiments/manytasks.py stability``; by default the multi-manipulator models of
    ``results/manytasks-stability.json``)."""
    out = [f"### {title}", ""]
    p = path or RESULTS / "manytasks-stability.json"
    if not p.is_file():
        return out + [f"_Missing: run `{command}`._", ""]
    models = json.loads(p.read_text()).get("models", {})
    out += [
        "| model | eps | rehu d | training RMSE | verify | starts | converged | ended "
        "| time to converge median / max | min rate / alpha | bound excess max | sweep (s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    figures, prov = [], []
    for name, r in models.items():
        sw, cfg = r["sweep"], r.get("model_config") or {}
        summ, st = sw["summary"], sw["settings"]
        n_off = summ["starts"] - summ["on cut locus"]
        ended = ", ".join(f"{k} {v}" for k, v in summ["ended"].items() if v)
        tc = summ["time to converge"]
        out.append(
            f"| {name} | {_cell(cfg.get('eps'))} | {_cell(cfg.get('rehu_d'))} "
            f"| {_cell(r.get('provenance', {}).get('rmse'))} "
            f"| {'passed' if r['verify']['passed'] else 'failed'} ({r['verify']['points']} pts) "
            f"| {summ['starts']} (max {st['max_steps']} steps) | {summ['converged']} / {n_off} "
            f"| {ended} | {_cell(tc['median'] or '—')} / {_cell(tc['max'] or '—')} "
            f"| {_cell(summ['rate']['min / alpha'])} | {_cell(summ['bound excess']['max'])} "
            f"| {_cell(sw['elapsed_s'])} |"
        )
        figures.append(f"![{name}]({r['figure']})")
        prov.append(
            f"{name}: `{r['command']}`, commit {r['commit']}, {r['machine']}, {r['date']}; "
            f"trained by `{r.get('provenance', {}).get('command')}`."
        )
    return out + [""] + figures + [""] + prov + [""]


#: the k-manipulator CSVs of rows trained with a config of their own, in the report's order
MANYTASKS_CONFIG_CSVS = (
    "manytasks-stable",
    "manytasks-tuned",
    "manytasks-std",
    "manytasks-retuned",
    "manytasks-wide",
)
#: every CSV of k-manipulator rows: the default config's and the others'
MANYTASKS_ROW_CSVS = ("manytasks-multi", *MANYTASKS_CONFIG_CSVS)


def config_rows(rows: list[dict], default_json: Path | None = None) -> list[str]:
    """The k-manipulator rows trained with a config of their own (``manytasks multi --config
    FILE --out results/<one of MANYTASKS_CONFIG_CSVS>.csv``) beside the default
    config's (``default_json``, ``results/manytasks.json``) and the paper's."""
    if not rows:
        return []
    from experiments.manytasks import PAPER_LOSS
    from experiments.manytasks_fit import linear_fit

    p = default_json or RESULTS / "manytasks.json"
    default = {r["k"]: r for r in json.loads(p.read_text()).get("per_k", [])} if p.is_file() else {}
    configs = sorted({r["config"] for r in rows})
    out = [
        f"### k manipulators with {', '.join(f'`{c}`' for c in configs)}",
        "",
        "Beside the default config's rows:",
        "",
        "| k | RMSE (m, rad) | default config | paper loss | time (s) | default config (s) "
        "| peak MiB |" + (" config |" if len(configs) > 1 else ""),
        "|---|---|---|---|---|---|---|" + ("---|" if len(configs) > 1 else ""),
    ]
    for r in sorted(rows, key=lambda r: (int(r["k"]), r["config"], int(r["seed"]))):
        k = int(r["k"])
        d = default.get(k, {})
        out.append(
            f"| {k} | {_cell(float(r['rmse']))} | {_cell(d.get('rmse', '—'))} "
            f"| {_cell(PAPER_LOSS.get(k, '—'))} | {_cell(float(r['time_s']))} "
            f"| {_cell(d.get('time_s', '—'))} | {_cell(float(r['peak_rss_mib']))} |"
            + (f" `{Path(r['config']).name}` |" if len(configs) > 1 else "")
        )
    ks = {int(r["k"]) for r in rows}
    if len(ks) >= 2 and len(configs) == 1:  # a fit across configs would mix their costs
        f = linear_fit([6 * int(r["k"]) for r in rows], [float(r["time_s"]) for r in rows])
        out += [
            "",
            f"Linear fit of time against dimension over {f['n']} rows: slope "
            f"{_cell(f['slope'])} s/dim, intercept {_cell(f['intercept'])} s, "
            f"R^2 {_cell(f['r2'])}.",
        ]
    return out + ["", _provenance(rows), ""]


def best_per_k(rows: list[dict]) -> list[str]:
    """The k-manipulator targets, one row per k of the paper: the row of lowest RMSE among
    ``rows`` (every k-manipulator CSV), its time and config, against the paper's loss and time
    for that k, and whether each is met (at or below the paper's)."""
    from experiments.manytasks import PAPER_LOSS, PAPER_TIME_S

    best = {int(k): r for k, r in _best_rows(rows, "k").items() if int(k) in PAPER_LOSS}
    if not best:
        return []
    out = [
        "### Best per k against the paper",
        "",
        "The row of lowest RMSE for each k among all the k-manipulator rows of this section, "
        "and whether its loss and its time are at or below the paper's for that k.",
        "",
        "| k | RMSE (m, rad) | paper loss | loss met | time (s) | paper time (s) | time met "
        "| config |",
        "|---|---|---|---|---|---|---|---|",
    ]
    met_loss = met_time = 0
    for k in sorted(PAPER_LOSS):
        r = best.get(k)
        if r is None:
            paper = f"{_cell(PAPER_LOSS[k])} | — | — | {_cell(PAPER_TIME_S[k])}"
            out.append(f"| {k} | — | {paper} | — | — |")
            continue
        rmse, t = float(r["rmse"]), float(r["time_s"])
        loss_ok, time_ok = rmse <= PAPER_LOSS[k], t <= PAPER_TIME_S[k]
        met_loss, met_time = met_loss + loss_ok, met_time + time_ok
        config = f"`{Path(r['config']).name}`" if r["config"] not in ("", "default") else "default"
        out.append(
            f"| {k} | {_cell(rmse)} | {_cell(PAPER_LOSS[k])} | {'yes' if loss_ok else 'no'} "
            f"| {_cell(t)} | {_cell(PAPER_TIME_S[k])} | {'yes' if time_ok else 'no'} "
            f"| {config} |"
        )
    n = len(PAPER_LOSS)
    out += ["", f"Loss met for {met_loss} of {n} k; time met for {met_time} of {n} k.", ""]
    return out
