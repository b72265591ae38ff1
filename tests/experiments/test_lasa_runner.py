"""The experiment runner: one tiny job end to end, resuming, and the report built from its CSV."""

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("torch")

from experiments import report  # noqa: E402
from experiments.lasa import select  # noqa: E402
from experiments.rows import dataset_name, read_rows, split_name  # noqa: E402
from snmode_drake.datasets import load_dataset  # noqa: E402
from training.config import dump_config  # noqa: E402
from training.run_specs import specs  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "training"))
from training_data import tiny_config  # noqa: E402


def test_names_round_trip():
    assert dataset_name("rlasa2-s3:legible", "GShape") == "rlasa2-s3:GShape:legible"
    assert split_name("rlasa2-s3:GShape:legible") == ("rlasa2-s3:legible", "GShape")
    assert split_name(dataset_name("rlasa-spd", "Leaf_1")) == ("rlasa-spd", "Leaf_1")


def test_only_keeps_the_datasets_containing_any_of_its_texts():
    names = [dataset_name("rlasa2-spd:ambient", s) for s in ("CShape", "Leaf_1", "Sshape")]
    assert select(names, None) == names
    assert select(names, "Leaf_1") == [names[1]]
    assert select(names, "Leaf_1,Sshape") == names[1:]  # a list, in the families' order
    assert select(names, " Sshape , CShape") == [names[0], names[2]]
    with pytest.raises(ValueError, match="contains 'Leaf1'"):  # a misspelt shape
        select(names, "CShape,Leaf1")
    with pytest.raises(ValueError, match="no text to match"):
        select(names, ",")


def test_an_only_that_matches_no_dataset_is_an_error(tmp_path, capsys):
    from experiments import lasa

    out = tmp_path / "comparison.csv"
    argv = ["comparison", "--families", "rlasa2-spd:ambient", "--solvers", "ts"]
    with pytest.raises(SystemExit) as e:
        lasa.main([*argv, "--only", "Leaf_1,Sshpe", "--out", str(out)])
    assert e.value.code == 2 and "contains 'Sshpe'" in capsys.readouterr().err
    assert not out.exists()
    floor = ["floor", "--families", "rlasa2-spd:ambient", "--only", "Leaf1"]
    assert lasa.main([*floor, "--out", str(tmp_path / "f.json")]) == 2
    assert "contains 'Leaf1'" in capsys.readouterr().err and not (tmp_path / "f.json").exists()


def test_one_job_resumes_and_reports(tmp_path):
    cfg = tmp_path / "tiny.yaml"
    dump_config(tiny_config("S3", steps=5).replace(stride=20), cfg)
    out = tmp_path / "comparison.csv"
    cmd = [
        sys.executable,
        "experiments/lasa.py",
        "comparison",
        "--families",
        "rlasa-s3",
        "--solvers",
        "exp",
        "--only",
        "WShape",
        "--config",
        str(cfg),
        "--out",
        str(out),
        "--models",
        str(tmp_path / "models"),
    ]
    first = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert first.returncode == 0, first.stderr
    rows = read_rows(out)
    assert len(rows) == 1 and rows[0]["dataset"] == "rlasa-s3:WShape"
    assert float(rows[0]["rmse"]) > 0 and Path(rows[0]["model"]).is_file()
    assert rows[0]["time_cut"] == ""  # no --max-time: no stage stopped early
    # a job with --config has its own model file, apart from the default config's
    assert Path(rows[0]["model"]).name == "rlasa-s3-WShape-exp-three-stage-s0-tiny.npz"
    again = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0 and "[1/1]" not in again.stdout  # skipped: already done
    text = "\n".join(report.comparison_section(rows))
    assert "### rlasa-s3" in text and "| WShape |" in text
    # a row retrained with a tuned config sits beside the default config's row
    tuned = [dict(rows[0], rmse="0.01", command=rows[0]["command"] + " --out results/tuned.csv")]
    text = "\n".join(report.tuned_section(tuned, rows))
    line = next(ln for ln in text.splitlines() if ln.startswith("| rlasa-s3:WShape |"))
    assert f"| {float(rows[0]['rmse']):.4g} |" in line and "| 0.01 |" in line
    assert f"`{cfg}`" in line
    assert report.tuned_section([], rows) == []


def test_best_per_shape_takes_the_lowest_rmse_of_the_improved_sets():
    from experiments import report

    def row(dataset, rmse, command="python experiments/lasa.py comparison"):
        return {
            "dataset": dataset,
            "rmse": rmse,
            "solver": "ts",
            "time_s": "311",
            "command": command,
        }

    tuned = "python experiments/lasa.py comparison --config spec:z-wide"
    rows = [
        row("rlasa2-spd:Zshape:ambient", "0.0099"),
        row("rlasa2-spd:Zshape:ambient", "0.00602", tuned),  # lower, and at most 0.0061: met
        row("rlasa2-spd:Sshape:ambient", "0.0065"),  # above the paper's 0.0049
        row("rlasa-spd:Sshape", "0.001"),  # the original data: the paper has no figure for it
    ]
    text = "\n".join(report.best_per_shape(rows))
    assert (
        "| rlasa2-spd:Zshape:ambient | 0.00602 | 0.0061 | yes | ts | 311 | `spec:z-wide` | " in text
    )
    assert "| rlasa2-spd:Sshape:ambient | 0.0065 | 0.0049 | no | ts | 311 | default |" in text
    assert "rlasa-spd:Sshape" not in text
    assert "Met per family: rlasa2-spd:ambient: 1 of 2." in text
    assert report.best_per_shape([]) == []


def test_fine_tuned_rows_have_their_section_and_count_in_the_best_per_shape():
    from experiments import report

    base = {
        "solver": "exp",
        "seed": "0",
        "commit": "abc",
        "machine": "vm",
        "date": "2026-12-18T00:00:00+00:00",
        "command": "python experiments/lasa.py comparison --fine-tune 400",
    }

    def row(dataset, rmse, before, time_s, stage_times):
        return dict(
            base,
            dataset=dataset,
            rmse=rmse,
            rmse_before_fine_tune=before,
            fine_tune_steps="400",
            time_s=time_s,
            stage_times_s=stage_times,
        )

    rows = [
        row("rlasa2-s3:GShape:legible", "0.06", "0.12", "170", '{"shoot_f": 50, "fine_tune": 60}'),
        row("rlasa-s3:GShape", "0.05", "0.05", "100", '{"fine_tune": 40}'),
    ]
    text = "\n".join(report.finetune_section(rows))
    line = "| rlasa2-s3:GShape:legible | exp | 400 | 0.12 | 0.06 | -50 % | 0.11 | yes | 170 (60) |"
    assert line + " default |" in text
    assert "| rlasa-s3:GShape | exp | 400 | 0.05 | 0.05 | +0 % | — | — | 100 (40) |" in text
    assert report.finetune_section([]) == []
    comparison = dict(
        base,
        dataset="rlasa2-s3:GShape:legible",
        rmse="0.12",
        time_s="110",
        command="python experiments/lasa.py comparison",
    )
    best = "\n".join(report.best_per_shape([comparison, *rows]))
    assert "| rlasa2-s3:GShape:legible | 0.06 | 0.11 | yes | exp | 170 | default + 400 " in best


def test_the_suffix_legend_explains_every_suffix_of_the_tuned_configs():
    # each one-change suffix in a tuned config's name (`-f16`, `-ms02`, `-lf001`, ...) is in the
    # hand-written legend of the tuned section, by itself or as its family (`-fN`)
    import re

    from experiments import report

    command = "python experiments/lasa.py comparison --config spec:x-pin"
    row = {"dataset": "rlasa2-spd:Sshape:ambient", "solver": "ts", "seed": "0", "rmse": "0.005"}
    row |= {"time_s": "1", "commit": "", "machine": "vm", "date": "2026-12-18"}
    text = "\n".join(report.tuned_section([dict(row, command=command)], []))
    legend = next(ln for ln in text.splitlines() if "Suffixes after these" in ln)
    suffix = re.compile(r"(g|f|flr|p|ev|d|ms|lf)\d+")
    missing = {
        f"{name}: -{part}"
        for name in specs()
        for part in name.split("-")
        if (m := suffix.fullmatch(part))
        and f"`-{part}`" not in legend
        and f"`-{m.group(1)}N`" not in legend
    }
    assert not missing, f"suffixes the legend does not explain: {sorted(missing)}"


def _tiny_wshape_job(tmp_path):
    """``lasa.main`` arguments of one tiny comparison job (rlasa-s3 WShape, Exp), and its CSV."""
    cfg = tmp_path / "tiny.yaml"
    dump_config(tiny_config("S3", steps=5).replace(stride=20), cfg)
    out = tmp_path / "comparison.csv"
    argv = ["comparison", "--families", "rlasa-s3", "--solvers", "exp", "--only", "WShape"]
    argv += ["--config", str(cfg), "--out", str(out), "--models", str(tmp_path / "models")]
    return argv, out


def test_sigterm_stops_the_job_and_writes_no_row(tmp_path, monkeypatch, capsys, sigterm_guard):
    from experiments import lasa
    from training.trainer import Trainer

    run_stage = Trainer._run_stage
    stages = []

    def run_stage_then_sigterm(self, name, *args):
        stages.append(name)
        run_stage(self, name, *args)
        os.kill(os.getpid(), signal.SIGTERM)  # as `kill` or a scheduler would

    monkeypatch.setattr(Trainer, "_run_stage", run_stage_then_sigterm)
    argv, out = _tiny_wshape_job(tmp_path)
    assert lasa.main(argv) == 130
    assert "interrupted; rows so far are saved" in capsys.readouterr().err
    assert stages == ["tangent"] and not sigterm_guard and not out.exists()
    os.kill(os.getpid(), signal.SIGTERM)  # the caller's handler is back after the job
    assert sigterm_guard == [1]


def test_rows_name_the_tree_as_the_run_started(tmp_path, monkeypatch):
    """A file edited while a run trains does not stamp its rows ``+dirty`` (or with another
    commit): the commit is the tree's as the run started."""
    from experiments import lasa
    from snmode_drake import scripting
    from snmode_drake.runtime import load_model

    trees = iter(["abc123", "abc123+dirty"])  # as the run starts, then after an edit
    monkeypatch.setattr(scripting, "_COMMIT", [])
    monkeypatch.setattr(scripting, "_git_describe", lambda: next(trees))
    argv, out = _tiny_wshape_job(tmp_path)
    assert lasa.main(argv) == 0
    (row,) = read_rows(out)
    assert row["commit"] == "abc123"
    assert load_model(row["model"]).provenance["commit"] == "abc123"


def test_floor_of_a_shape_and_its_report(tmp_path, monkeypatch):
    import json

    from experiments import lasa
    from snmode_drake.analysis.metrics import separation_floor
    from snmode_drake.datasets import load

    out = tmp_path / "floor.json"
    argv = ["floor", "--families", "rlasa2-spd:ambient", "--only", "CShape", "--out", str(out)]
    assert lasa.main(argv) == 0
    data = json.loads(out.read_text())
    assert data["command"] == "python experiments/lasa.py " + " ".join(argv)
    (row,) = data["floors"]
    assert row["dataset"] == "rlasa2-spd:CShape:ambient" and row["paper_best"] == 0.0064
    assert row["floor"]["1"] == pytest.approx(0.004057, abs=5e-6)  # below the paper's 0.0064
    assert row["floor"]["2"] < row["floor"]["1"]
    ds = load(row["dataset"])
    g = row["least_growth_for_paper_best"]  # 0.51: the paper's figure is within the demos' reach

    def floor(growth):
        return separation_floor(ds.manifold, ds.demos, ds.times, stride=10, growth=growth).rmse

    assert floor(g) <= 0.0064 < floor(0.99 * g)
    # the report's table, beside the lowest RMSE of the comparison rows
    rows = [{"dataset": row["dataset"], "rmse": "0.02"}]
    text = "\n".join(report.lasa_floor_section(out, rows))
    line = next(ln for ln in text.splitlines() if ln.startswith("| rlasa2-spd:CShape:ambient |"))
    assert line.endswith(f"| {g:.4g} | 0.02 | 0.0064 |")
    assert "_Missing" in "\n".join(report.lasa_floor_section(tmp_path / "none.json"))


@pytest.mark.parametrize(
    "argv",
    [
        ["floor", "--growth", "one"],
        ["floor", "--growth", "1,-2"],
        ["floor", "--stride", "0"],
        ["floor", "--families", "lasa"],
    ],
)
def test_floor_bad_input_exits_2(argv, tmp_path):
    from experiments import lasa

    with pytest.raises(SystemExit) as e:
        lasa.main([*argv, "--out", str(tmp_path / "f.json")])
    assert e.value.code == 2 and not (tmp_path / "f.json").exists()


def test_floor_unknown_preset_writes_nothing(tmp_path, capsys):
    from experiments import lasa

    out = tmp_path / "f.json"
    argv = ["floor", "--families", "rlasa2-spd:bogus", "--only", "CShape", "--out", str(out)]
    assert lasa.main(argv) == 2
    assert "unknown preset 'bogus'" in capsys.readouterr().err and not out.exists()


def test_fine_tune_rows_are_the_fine_tuned_models(tmp_path, capsys):
    from experiments import lasa
    from snmode_drake.runtime import load_model

    cfg = tmp_path / "tiny.yaml"
    dump_config(tiny_config("S3", steps=5).replace(stride=20), cfg)
    out, models = tmp_path / "finetune.csv", tmp_path / "models"
    argv = ["comparison", "--families", "rlasa-s3", "--solvers", "exp", "--only", "WShape"]
    argv += ["--config", str(cfg), "--out", str(out), "--models", str(models)]
    assert lasa.main([*argv, "--fine-tune", "6"]) == 0
    (row,) = read_rows(out)
    assert row["fine_tune_steps"] == "6"
    assert float(row["rmse"]) <= float(row["rmse_before_fine_tune"])  # the start is kept
    first = models / "rlasa-s3-WShape-exp-three-stage-s0-tiny.npz"
    assert Path(row["model"]).name == "rlasa-s3-WShape-exp-three-stage-s0-tiny-ft6.npz"
    prov = load_model(row["model"]).provenance
    assert prov["init"]["path"] == str(first) and prov["init"]["loss"] == "rmse"
    assert float(row["rmse_before_fine_tune"]) == pytest.approx(prov["init"]["rmse"], rel=1e-5)
    assert float(row["rmse"]) == pytest.approx(prov["rmse"], rel=1e-5)
    assert prov["train_config"]["reproduce"]["steps"] == 6
    assert prov["train_config"]["reproduce"]["lr"] == prov["train_config"]["shoot_f"]["lr"]
    times = json.loads(row["stage_times_s"])
    assert list(times) == ["tangent", "shoot_g", "lyapunov", "shoot_f", "reproduce", "fine_tune"]
    # the continuous flow's RMSE (RK4 at every sample) beside the discretisation's
    flow = lasa.flow_rmse(Path(row["model"]), load_dataset("rlasa-s3:WShape"))
    assert float(row["rmse_flow"]) == pytest.approx(flow, rel=1e-5) and flow != float(row["rmse"])
    assert float(row["time_s"]) >= sum(times.values()) - 0.05
    assert "before fine-tuning" in capsys.readouterr().out
    # the same job without fine-tuning is another row of the same file
    assert lasa.main(argv) == 0
    rows = read_rows(out)
    assert [r["fine_tune_steps"] for r in rows] == ["6", ""]
    with pytest.raises(SystemExit) as e:
        lasa.main([*argv, "--fine-tune", "0"])
    assert e.value.code == 2 and "--fine-tune: a positive number of steps, got 0" in (
        capsys.readouterr().err
    )


def test_the_default_section_compares_the_flows_with_sdsrm():
    """Ours ``rmse_flow`` against SDS-RM's ``rmse_full``; for ``:ambient`` also against its
    ``scale20`` variant and the paper's best; the count and the median time below."""
    from experiments import report

    base = {
        "solver": "exp",
        "seed": "0",
        "commit": "abc",
        "machine": "vm",
        "date": "2026-12-21T00:00:00+00:00",
        "command": "python experiments/lasa.py comparison --out results/default-s3.csv",
    }
    rows = [
        dict(base, dataset="rlasa-s3:GShape", rmse="0.022", rmse_flow="0.0221", time_s="100"),
        dict(base, dataset="rlasa-s3:NShape", rmse="0.03", rmse_flow="0.04", time_s="300"),
        dict(
            base, dataset="rlasa2-spd:CShape:ambient", rmse="0.01", rmse_flow="0.01", time_s="200"
        ),
    ]
    sdsrm = {
        ("rlasa-s3:GShape", "script"): {"rmse_grid10": "0.0221", "rmse_full": "0.0227"},
        ("rlasa-s3:NShape", "script"): {"rmse_grid10": "0.0188", "rmse_full": "0.0193"},
        ("rlasa2-spd:CShape:ambient", "script"): {"rmse_grid10": "0.0258", "rmse_full": "0.0261"},
        ("rlasa2-spd:CShape:ambient", "scale20"): {"rmse_grid10": "0.0138", "rmse_full": "0.0136"},
    }
    text = "\n".join(report.default_section(rows, sdsrm))
    assert "| rlasa-s3:GShape | 0.022 | 0.0221 | 0.0221 | 0.0227 | — | — | yes | 100 | abc" in text
    assert "| rlasa-s3:NShape | 0.03 | 0.04 | 0.0188 | 0.0193 | — | — | no (2.07x) | 300 |" in text
    # the ambient row's target is the least of SDS-RM full, scale20 full and the paper's 0.0064
    assert "| 0.0136 | 0.0064 | no (1.56x) | 200 | abc |" in text
    assert "At or below every target: 1 of 3." in text and "median 200 s, slowest 300 s" in text
    assert "_Missing" in "\n".join(report.default_section([], sdsrm))


def test_the_seeds_section_pairs_the_seeds_with_the_default_of_their_time():
    """Seed 0 of the seeds table is the default row made before the seeds (their recipe), not
    a later default made with another recipe."""
    from experiments import report

    base = {"solver": "exp", "commit": "abc", "machine": "vm", "command": "python x"}
    row = dict(base, dataset="rlasa-s3:GShape")
    old = dict(row, seed="0", rmse_flow="0.03", date="2026-12-01T00:00:00+00:00")
    new = dict(row, seed="0", rmse_flow="0.01", date="2026-12-20T00:00:00+00:00")
    seeds = [
        dict(row, seed="1", rmse_flow="0.02", date="2026-12-10T00:00:00+00:00"),
        dict(row, seed="2", rmse_flow="0.04", date="2026-12-10T01:00:00+00:00"),
    ]
    sdsrm = {("rlasa-s3:GShape", "script"): {"rmse_full": "0.025"}}
    text = "\n".join(report.seeds_section(seeds, [old, new], sdsrm))
    assert "| rlasa-s3:GShape | 0.025 | 0.03 | 0.02 | 0.04 | 0.03 | 1/3 |" in text
    assert report.seeds_section([], [old], sdsrm) == []


def test_the_paper_v_section_pairs_each_baseline_row_with_the_default_of_its_commit():
    """Only a default row of the baseline's commit is its pair (a default of another commit
    is another recipe); both flows are counted against SDS-RM's ``rmse_full``."""
    from experiments import report

    base = {"solver": "exp", "machine": "vm", "command": "python x", "date": "2026-12-22"}
    paper = [
        dict(base, dataset="rlasa-s3:GShape", commit="c1", rmse_flow="0.03"),
        dict(base, dataset="rlasa-s3:NShape", commit="c1", rmse_flow="0.01"),
    ]
    defaults = [
        dict(base, dataset="rlasa-s3:GShape", commit="c1", rmse_flow="0.02"),
        dict(base, dataset="rlasa-s3:NShape", commit="c0", rmse_flow="0.005"),
    ]
    sdsrm = {
        ("rlasa-s3:GShape", "script"): {"rmse_full": "0.025"},
        ("rlasa-s3:NShape", "script"): {"rmse_full": "0.02"},
    }
    text = "\n".join(report.paper_v_section(paper, defaults, sdsrm))
    assert "| rlasa-s3:GShape | 0.03 | 0.02 | 0.025 | no / yes |" in text
    assert "| rlasa-s3:NShape | 0.01 | — | 0.02 | yes / no |" in text
    assert "paper's V 1 of 2, centred 1." in text
    assert "_Missing" in "\n".join(report.paper_v_section([], defaults, sdsrm))


def test_the_coverage_curve_takes_the_latest_row_per_cell_and_counts_the_claim(tmp_path):
    """Cells by tangent scale (``:legible`` 0.001, the literal set 0.01, ``:scale=X``), the
    latest row of a job superseding an older one, the claim counted against SDS-RM's
    ``rmse_full`` and the bound 0.3, and a picture drawn."""
    from experiments import coverage_curve as cc
    from experiments.report import latest

    assert cc.scale_of("rlasa2-s3:GShape:legible") == 0.001
    assert cc.scale_of("rlasa2-s3:GShape") == 0.01
    assert cc.scale_of("rlasa2-s3:GShape:scale=0.003") == 0.003
    assert cc.scale_of("rlasa2-spd:CShape") is None and cc.scale_of("rlasa-s3:GShape") is None
    base = {"solver": "exp", "strategy": "three-stage", "seed": "0", "fine_tune_steps": ""}
    base |= {"commit": "c", "command": "cmd", "time_s": "100", "mean_goal_distance": "1.2"}
    rows = [
        dict(base, dataset="rlasa2-s3:GShape:scale=0.002", rmse_flow="0.5", date="2026-01-01"),
        dict(base, dataset="rlasa2-s3:GShape:scale=0.002", rmse_flow="0.09", date="2026-02-01"),
        dict(base, dataset="rlasa2-s3:NShape:scale=0.003", rmse_flow="0.2", date="2026-02-01"),
        dict(base, dataset="rlasa2-s3:WShape", rmse_flow="1.2", date="2026-02-01"),
    ]
    ours = cc.coverage_rows(latest(rows))
    assert ours[("GShape", 0.002)]["rmse_flow"] == "0.09" and len(ours) == 3
    sdsrm = {
        ("GShape", 0.002): {"rmse_full": "0.1149", "data_mean_dist": "1.254"},
        ("NShape", 0.003): {"rmse_full": "0.2284", "data_mean_dist": "1.485"},
        ("WShape", 0.01): {"rmse_full": "1.428", "data_mean_dist": "1.493"},
    }
    text = "\n".join(cc.coverage_section(ours, sdsrm))
    assert "0.09 / 0.115 * (d 1.20)" in text and "0.2 / 0.228 * (d 1.20)" in text
    assert "1.2 / 1.43 (d 1.20)" in text  # below SDS-RM but above 0.3: the claim fails there
    assert "The claim holds in 2 of 3 cells with both figures (3 of 30 cells trained)" in text
    (png,) = cc.coverage_figure(ours, sdsrm, [tmp_path / "c.png"])
    assert png.stat().st_size > 10_000
