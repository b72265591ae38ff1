"""The equilibrium experiment end to end on a tiny budget: sNMODE's goal is an equilibrium,
Manek-Kolter's is not; the JSON, figure and model files it writes."""

import json
from pathlib import Path

import pytest

pytest.importorskip("torch")

from experiments import equilibrium  # noqa: E402


def test_tiny_run_writes_json_figure_and_models(tmp_path, capsys):
    out = tmp_path / "eq.json"
    argv = ["--seeds", "0", "--max-time", "2", "--horizon", "2", "--max-steps", "300"]
    argv += ["--out", str(out), "--models", str(tmp_path / "models")]
    assert equilibrium.main(argv) == 0
    data = json.loads(out.read_text())
    s = data["summary"]
    assert s["snmode"]["max_f_at_goal"] == 0.0 and s["snmode"]["max_f_at_goal_during_training"] == 0
    assert s["manek_kolter"]["max_f_at_goal"] > 1e-3  # its base field is not pinned at x_e
    for variant in ("snmode", "manek_kolter"):
        (run,) = [r for r in data["runs"] if r["variant"] == variant]
        assert Path(tmp_path / "models" / f"equilibrium-{variant}-s0.npz").is_file()
        assert len(run["near_goal"]) == len(data["t_near"]) and len(run["adaptive_ended"]) == 8
        assert s[variant]["adaptive_starts"] == 8 and s[variant]["runs"] == 1
    assert data["t_near"][-1] == pytest.approx(2.0) and data["figures"] == ["eq.png"]
    assert (tmp_path / "eq.png").is_file()
    assert "wrote" in capsys.readouterr().out


def test_bad_horizon_is_named(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        equilibrium.main(["--horizon", "0", "--out", str(tmp_path / "eq.json")])
    assert e.value.code == 2 and "--horizon: must be > 0" in capsys.readouterr().err
    assert not (tmp_path / "eq.json").exists()
