"""The experiment runner: one tiny job end to end, resuming, and the report built from its CSV."""

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("torch")

from experiments import report  # noqa: E402
from experiments.lasa import dataset_name, read_rows, split_name  # noqa: E402
from training.config import dump_config  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "training"))
from training_data import tiny_config  # noqa: E402


def test_names_round_trip():
    assert dataset_name("rlasa2-s3:legible", "GShape") == "rlasa2-s3:GShape:legible"
    assert split_name("rlasa2-s3:GShape:legible") == ("rlasa2-s3:legible", "GShape")
    assert split_name(dataset_name("rlasa-spd", "Leaf_1")) == ("rlasa-spd", "Leaf_1")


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
