"""Dataset names (`load`, `names`, `catalog`, `dataset_summary`) and the ``snmode data``
command."""

import json

import numpy as np
import pytest
from shared_data import ROBOTTASKS9 as ROOT
from shared_data import needs_robottasks

from snmode_drake.cli import main
from snmode_drake.datasets import (
    FAMILIES,
    SINGLES,
    catalog,
    dataset_summary,
    load,
    names,
    root_option,
)
from snmode_drake.datasets.robottasks import ENV_VAR
from snmode_drake.manifolds import get_manifold


def test_names():
    all_names = names()
    assert len(all_names) == 30 * 5 + 9 + 8 + 1 == len(set(all_names))
    assert "rlasa-s3:heee" in all_names and "robottasks9:openbox" in all_names
    assert "multi:2" in all_names and "multi:9" in all_names and "multi:1" not in all_names
    assert {n.split(":")[0] for n in all_names} == set(FAMILIES) | set(SINGLES)
    assert "rlasa2-s3:GShape" in all_names and "rlasa2-spd:Leaf_1" in all_names
    assert all_names[-1] == "shelving"


def test_catalog_availability():
    rows = catalog()
    assert [r["name"] for r in rows] == names()
    by = {r["name"]: r for r in rows}
    assert by["lasa:Angle"]["available"] and not by["robottasks9:scoop"]["available"]
    assert by["multi:4"]["manifold"] == "(R3xS3)^4"
    if ROOT.is_dir():
        assert all(r["available"] for r in catalog(ROOT))


def test_every_name_loads_valid(monkeypatch):
    """Every listed name loads, and its points pass the manifold check (within 1e-12). The
    integrated rlasa2 families (~1.3 s a shape) are sampled here; test_dataset_rlasa2 checks
    them in full (all 30 shapes under -m slow)."""
    if ROOT.is_dir():
        monkeypatch.setenv(ENV_VAR, str(ROOT))
    for row in catalog():
        if not row["available"]:
            continue
        if row["name"].startswith("rlasa2") and not row["name"].endswith((":GShape", ":Leaf_1")):
            continue
        ds = load(row["name"])
        m = get_manifold(row["manifold"])
        assert ds.manifold == m, row["name"]
        assert ds.demos.shape[:2] == (row["n_demos"], row["n_samples"]), row["name"]
        m.check_point(ds.demos, row["name"], atol=1e-12)
        m.check_point(ds.goal, row["name"], atol=1e-12)
        assert np.all(np.diff(ds.times) > 0)


@pytest.mark.parametrize(
    "name, message",
    [
        ("Angle", "not a dataset name"),
        ("lasaa:Angle", "did you mean lasa"),
        ("rlasa-s4:Angle", "did you mean rlasa-s3"),
        ("shelving:1", "families: lasa, rlasa-s3, rlasa-spd, rlasa2-s3, rlasa2-spd, robottasks9"),
        ("rlasa-spd:Anglee", "did you mean Angle"),
    ],
)
def test_load_errors(name, message):
    with pytest.raises(ValueError, match=message):
        load(name)


def test_cli_data_list(capsys):
    assert main(["data", "list"]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert lines[0].split() == ["name", "manifold", "demos", "samples", "available"]
    assert any(line.split()[:4] == ["rlasa-spd:Sharpc", "SPD2", "4", "1000"] for line in lines)
    assert "needs --root" in out and "SNMODE_ROBOTTASKS9" in out
    # the presets are names too: each one listed loads
    words = [w.rstrip(",;") for w in out.split() if w.startswith("rlasa2-") and "<Shape>:" in w]
    presets = [w for w in words if not w.endswith(":scale=X")]
    assert len(presets) == 3 and len(words) == 5
    assert load("rlasa2-spd:CShape:scale=0.003").meta["construction"]["tangent_scale"] == 0.003
    # the count names what the table holds: the families and the single datasets
    assert "7 families (lasa, rlasa-s3, " in out and "1 single dataset (shelving)" in out
    for name in presets:
        assert load(name.replace("<Shape>", "CShape")).meta["construction"]["preset"] in name
    assert main(["data", "list", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert len(rows) == len(names())


@needs_robottasks
def test_cli_data_list_with_root(capsys):
    assert main(["data", "list", "--root", str(ROOT)]) == 0
    assert "needs --root" not in capsys.readouterr().out


def test_cli_data_show(capsys):
    assert main(["data", "show", "rlasa-s3:Sshape"]) == 0
    out = capsys.readouterr().out
    assert "rlasa-s3:Sshape" in out and "max_goal_distance" in out and "meta:" in out
    assert main(["data", "show", "lasa:Angle", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["n_demos"] == 7 and s["manifold"] == "R2" and "source" in s["meta"]


@needs_robottasks
def test_cli_data_show_robottasks(capsys):
    assert main(["data", "show", "robottasks9:pouring", "--root", str(ROOT), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["meta"]["position_unit"] == "m" and s["components"][0]["component"] == "R3"
    assert main(["data", "show", "multi:3", "--root", str(ROOT)]) == 0
    assert "(R3xS3)^3" in capsys.readouterr().out


def test_dataset_summary():
    s = dataset_summary("lasa:Angle")
    assert s["name"] == "lasa:Angle" and s["n_demos"] == 7 and s["manifold"] == "R2"
    assert s == load("lasa:Angle").summary()
    with pytest.raises(ValueError, match="--root applies to robottasks9 and multi, not to lasa"):
        dataset_summary("lasa:Angle", root="x")
    with pytest.raises(ValueError, match="unknown shape"):
        dataset_summary("lasa:Nope")


def test_root_option():
    assert root_option("lasa:Angle", None) == {}
    assert root_option(" robottasks9:pouring", "/data") == {"root": "/data"}
    assert root_option("shelving", "x") == {"root": "x"}  # load refuses it
    with pytest.raises(ValueError, match="not to rlasa-s3"):
        root_option("RLASA-S3:Sshape", "x")


@pytest.mark.parametrize(
    "argv, message",
    [
        (["data", "show", "lasa:Nope"], "unknown shape"),
        (["data", "show", "robottasks9:openbox"], "SNMODE_ROBOTTASKS9"),
        (["data", "show", "lasa:Angle", "--root", "x"], "--root applies to"),
        (["data"], "choose a subcommand"),
    ],
)
def test_cli_data_errors(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("snmode data: ") and message in err
