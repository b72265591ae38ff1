"""``snmode demo --synthetic``: the synthetic S3 / SPD / R3xS3 fit and its certificate (no drake),
and the flags that belong to one demo or the other."""

import pytest

from snmode_drake.cli import main


@pytest.mark.parametrize("spec", ["S3", "SPD2", "R3xS3"])
def test_synthetic_demo_fits_and_passes_its_certificate(spec, capsys):
    argv = ["demo", "--synthetic", "--manifold", spec, "--steps", "30", "--points", "500"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "certificate: PASS" in out
    assert "solution RMSE" in out


def test_synthetic_demo_rejects_unknown_manifold(capsys):
    assert main(["demo", "--synthetic", "--manifold", "SO3"]) == 2  # bad input, as documented
    assert "snmode demo: manifold: unknown manifold 'SO3'" in capsys.readouterr().err


def test_synthetic_demo_writes_a_model_that_verifies(tmp_path, capsys):
    out = tmp_path / "demo.npz"
    argv = ["demo", "--synthetic", "--steps", "50", "--points", "300", "--out", str(out)]
    assert main(argv) == 0
    assert main(["verify", str(out), "--points", "3000"]) == 0
    assert "demos 180" in capsys.readouterr().out


@pytest.mark.parametrize("flag", [["--manifold", "S3"], ["--steps", "10"], ["--points", "10"]])
def test_synthetic_options_need_the_synthetic_flag(flag, capsys):
    assert main(["demo", *flag]) == 2
    assert f"{flag[0]}: options of the synthetic demo; add --synth" in capsys.readouterr().err


@pytest.mark.parametrize(
    "flag", [["--model", "m.npz"], ["--train"], ["--perturbed", "2"], ["--no-record"]]
)
def test_drake_options_are_refused_with_synthetic(flag, capsys):
    assert main(["demo", "--synthetic", *flag]) == 2
    assert f"{flag[0]}: not options of --synthetic" in capsys.readouterr().err


def test_model_and_train_exclude_each_other(capsys):
    with pytest.raises(SystemExit):
        main(["demo", "--model", "m.npz", "--train"])
    assert "not allowed with argument" in capsys.readouterr().err


def test_synthetic_demo_refuses_an_existing_model_file_before_fitting(tmp_path, capsys):
    out = tmp_path / "demo.npz"
    out.write_bytes(b"keep")
    assert main(["demo", "--synthetic", "--out", str(out)]) == 2
    assert "exists; --force to replace it" in capsys.readouterr().err
    assert out.read_bytes() == b"keep"


@pytest.mark.parametrize("extra", [[], ["--synthetic"]])
def test_a_negative_seed_is_refused_before_any_work(extra, tmp_path, capsys):
    out = tmp_path / ("m.npz" if extra else "demo")
    assert main(["demo", *extra, "--seed", "-1", "--out", str(out)]) == 2
    assert capsys.readouterr().err == "snmode demo: --seed must be an integer >= 0, got -1\n"
    assert list(tmp_path.iterdir()) == []
