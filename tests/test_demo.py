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
