"""The default recipe end to end (slow, ``-m slow``): ``snmode train --dataset NAME`` with no
config on one original R-LASA shape meets issue 25's target there, the GMM baseline SDS-RM's
continuous-flow RMSE (``../shared/baselines/sdsrm.csv``), and the model passes verify."""

import csv
import json
from pathlib import Path

import pytest

from snmode_drake.cli import main

SDSRM = Path(__file__).resolve().parents[2].parent / "shared" / "baselines" / "sdsrm.csv"
DATASET = "rlasa-spd:CShape"  # about 120 s on one core of the 2-core development machine


@pytest.mark.slow
@pytest.mark.skipif(not SDSRM.is_file(), reason=f"SDS-RM's figures not found at {SDSRM}")
def test_default_recipe_beats_sdsrm_on_one_original_shape(tmp_path, capsys):
    with SDSRM.open(newline="") as fh:
        rows = [
            r for r in csv.DictReader(fh) if (r["dataset"], r["variant"]) == (DATASET, "script")
        ]
    target = float(rows[0]["rmse_full"])
    out = tmp_path / "leaf.npz"
    assert main(["train", "--dataset", DATASET, "--seed", "0", "--out", str(out), "--quiet"]) == 0
    capsys.readouterr()
    assert main(["eval", str(out), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["rmse_flow"] <= target, (report["rmse_flow"], target)
    assert main(["verify", str(out)]) == 0
