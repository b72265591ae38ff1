"""snmode verify: passes on a fitted model, fails clearly on broken ones."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from snmode_drake.cli import main
from snmode_drake.model.snmode import SNMODE, SNMODEConfig
from snmode_drake.runtime.modelfile import read_model_file


def fit(model, steps, target):
    m = model.manifold
    x = torch.tensor(m.random_point(128, rng=0, scale=0.8))
    opt = torch.optim.AdamW(model.parameters(), lr=3e-3)
    for _ in range(steps):
        opt.zero_grad()
        out = model.g(x) if model.variant == "manek_kolter" else model.f(x)
        ((out - m.proj(x, target(x))) ** 2).mean().backward()
        opt.step()
    return model


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("verify")
    m_spec = "R3xS3"
    good = SNMODE(m_spec, [0.1, 0.0, 0.2, 1.0, 0.0, 0.0, 0.0], seed=0)
    rng = np.random.default_rng(1)
    W = torch.tensor(rng.standard_normal((7, 7)))
    fit(good, 300, lambda x: torch.tanh(x @ W.T))
    demos = good.manifold.random_point(2, 20, rng=2)
    good_path = good.save(d / "good.npz", demos=demos, provenance={"dataset": "synthetic"})
    mk = SNMODE("S3", [1.0, 0, 0, 0], SNMODEConfig(manek_kolter=True), seed=1)
    drift = torch.tensor([0.0, 0.5, -0.2, 0.1], dtype=torch.float64)
    fit(mk, 200, lambda x: drift.expand_as(x))
    mk_path = mk.save(d / "mk.npz")
    # tampered x_e: the equilibrium array changed behind the metadata's back
    content = read_model_file(good_path)
    arrays = dict(content.arrays)
    arrays["x_e"] = arrays["x_e"].copy()
    arrays["x_e"][0] += 0.05
    blob = np.frombuffer(json.dumps(content.meta).encode(), np.uint8)
    np.savez(d / "tampered.npz", **arrays, __meta__=blob)
    return good_path, mk_path, d / "tampered.npz"


def test_verify_passes_on_a_fitted_model(files, capsys):
    assert main(["verify", str(files[0]), "--points", "20000"]) == 0
    out = capsys.readouterr().out
    assert "certificate: PASS" in out and "demos 40" in out
    checksum = read_model_file(files[0]).checksum
    assert f"file checksum: SHA-256 matches ({checksum[:16]}...)" in out
    for name in (
        "V(x_e) = 0",
        "f(x_e) = 0",
        "V >= eps d^2",
        "L_f V + alpha V <= 0",
        "finite-difference decrease",
        "grad V != 0",
    ):
        assert name in out
    # each row says what it measured and the test it passed, tolerances included
    assert "max L_f V + alpha V" in out and "<= 1e-09 (1 + |L_g V| + alpha V) at each" in out
    assert "min V / d^2 off x_e" in out and ">= eps (1 - 1e-09)" in out


def test_verify_json_report(files, capsys):
    assert main(["verify", str(files[0]), "--points", "5000", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["passed"] and r["points"] == 5000 + 1000 + 600 + 40
    assert all(c["passed"] for c in r["checks"].values())
    assert r["checks"]["f(x_e) = 0"]["value"] == 0.0
    assert r["checks"]["f(x_e) = 0"]["passes when"] == "<= 1e-12"
    assert r["checksum"] == read_model_file(files[0]).checksum
    assert len(r["worst (L_f V + alpha V)"]) == 5


def test_verify_fails_on_a_manek_kolter_model(files, capsys):
    assert main(["verify", str(files[1]), "--points", "5000"]) == 1
    out = capsys.readouterr().out
    assert "certificate: FAIL" in out and "Manek-Kolter" in out
    line = next(s for s in out.splitlines() if "f(x_e) = 0" in s)
    assert line.strip().endswith("FAIL")


def test_verify_reports_a_tampered_file(files, capsys):
    assert main(["verify", str(files[2])]) == 2
    assert "x_e in the arrays disagrees with the metadata" in capsys.readouterr().err


def test_verify_refuses_no_points_as_bad_input(files, capsys):
    assert main(["verify", str(files[0]), "--points", "0"]) == 2
    assert "--points must be in 1..5,000,000" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--box", "-1"], "--box: must be a finite number > 0, got -1.0"),
        (["--box", "nan"], "--box: must be a finite number > 0, got nan"),
        (["--spd-radius", "0"], "--spd-radius: must be a finite number > 0, got 0.0"),
        (["--seed", "-1"], "--seed must be an integer >= 0, got -1"),
    ],
)
def test_verify_refuses_a_bad_box_radius_or_seed_before_sampling(files, capsys, argv, message):
    assert main(["verify", str(files[0]), "--points", "10", *argv]) == 2
    captured = capsys.readouterr()
    assert captured.err == f"snmode verify: {message}\n" and captured.out == ""


def test_verify_missing_file(tmp_path, capsys):
    assert main(["verify", str(tmp_path / "none.npz")]) == 2
    assert "snmode verify: model file not found" in capsys.readouterr().err
