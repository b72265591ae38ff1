import pytest

from snmode_drake.cli import main


@pytest.mark.parametrize("spec", ["S3", "SPD2", "R3xS3"])
def test_demo_fits_and_passes_its_certificate(spec, capsys):
    assert main(["demo", "--manifold", spec, "--steps", "30", "--points", "500"]) == 0
    out = capsys.readouterr().out
    assert "certificate: PASS" in out
    assert "solution RMSE" in out


def test_demo_rejects_unknown_manifold():
    with pytest.raises(SystemExit, match="snmode demo: manifold: unknown manifold 'SO3'"):
        main(["demo", "--manifold", "SO3"])


def test_demo_writes_a_model_that_verifies(tmp_path, capsys):
    out = tmp_path / "demo.npz"
    assert main(["demo", "--steps", "50", "--points", "300", "--out", str(out)]) == 0
    assert main(["verify", str(out), "--points", "3000"]) == 0
    assert "demos 180" in capsys.readouterr().out
