"""`snmode config`: the config that `snmode train` would use, as YAML, and `--set` over it."""

import dataclasses

import pytest
import yaml

from snmode_drake.cli import main
from training.config import (
    ConfigError,
    apply_overrides,
    default_config,
    load_config,
    parse_assignments,
    resolve_config,
)


def test_parse_assignments_nests_stage_fields_and_reads_yaml_scalars():
    got = parse_assignments(["shoot_f.steps=44800", "shoot_f.lr=0.5", "solver=ts", "direct=true"])
    assert got == {"shoot_f": {"steps": 44800, "lr": 0.5}, "solver": "ts", "direct": True}
    # YAML 1.1 reads 3e-4 as a string; the config takes it as the float it means, as in a file
    cfg = apply_overrides(default_config("S3"), parse_assignments(["shoot_f.lr=3e-4"]))
    assert cfg.shoot_f.lr == 3e-4


@pytest.mark.parametrize(
    "items, message",
    [
        (["steps"], "expected KEY=VALUE"),
        (["a.b.c=1"], "expected KEY=VALUE"),
        ([".steps=1"], "expected KEY=VALUE"),
        (["shoot_f.steps=[1, 2]"], "a single number, word or flag"),
        (["shoot_f.steps=1", "shoot_f=2"], "shoot_f is a block"),
    ],
)
def test_parse_assignments_names_a_malformed_argument(items, message):
    with pytest.raises(ConfigError, match=message):
        parse_assignments(items)


def test_resolve_config_is_the_file_over_the_defaults_then_the_sets(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("stride: 4\nshoot_f:\n  steps: 9\n")
    assert resolve_config(None, "SPD2") == default_config("SPD2")
    got = resolve_config(path, "SPD2", ["shoot_f.steps=11"])
    defaults = default_config("SPD2")
    shoot_f = dataclasses.replace(defaults.shoot_f, steps=11)  # the --set over the file's 9
    assert got == defaults.replace(stride=4, shoot_f=shoot_f)
    with pytest.raises(ConfigError, match="--set stride: "):
        resolve_config(path, "SPD2", ["stride=-1"])


def test_config_prints_the_manifold_defaults_with_the_sets_applied(capsys):
    argv = ["config", "--manifold", "SPD2", "--set", "shoot_f.steps=7", "--set", "stride=3"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert text.splitlines()[0] == (
        "# made with: snmode config --manifold SPD2 --set shoot_f.steps=7 --set stride=3"
    )
    want = default_config("SPD2").to_dict()
    want["shoot_f"]["steps"], want["stride"] = 7, 3
    assert yaml.safe_load(text) == want
    assert want["solver"] == "dc"  # the manifold's default, not the general one


def test_a_one_change_config_is_its_base_with_one_set(tmp_path, capsys):
    """-f16-ms03 is -f8-ms03 with twice stage 3's steps: `snmode config` writes its YAML from
    the run spec of the one and a --set, and it loads as the other's."""
    base = "spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f8-ms03-ev5"
    made = "spec:rlasa2-spd-Sshape-ambient-ts-wide-flr3-f16-ms03-ev5"
    out = tmp_path / "f16.yaml"
    argv = ["config", "--manifold", "SPD2", "--config", base, "--set", "shoot_f.steps=44800"]
    assert main([*argv, "--out", str(out), "--header", "from -f8-ms03"]) == 0
    assert capsys.readouterr().out == f"wrote {out}\n"
    text = out.read_text()
    assert text.startswith(
        f"# from -f8-ms03\n# made with: snmode config --manifold SPD2 --config {base}"
    )
    assert load_config(out, "SPD2") == load_config(made, "SPD2")


@pytest.mark.parametrize(
    "args, message",
    [
        (["--set", "shoot_f.stepz=3"], "--set shoot_f.stepz: unknown key (known: batch,"),
        (["--set", "shoot_f.steps=abc"], "--set shoot_f.steps: must be a non-negative integer"),
        (["--set", "solver=rk45"], "--set solver: unknown solver 'rk45'"),
        (["--set", "model.hidden=-1"], "hidden: must be a positive integer"),
        (["--manifold", "Q9"], "unknown manifold 'Q9'"),
        (["--dataset", "rlasa9:GShape"], "unknown family 'rlasa9'"),
        (["--config", "/nonexistent.yaml"], "cannot be read"),
        (["--out", "/nonexistent/dir/c.yaml"], "does not exist"),
        (["--out", "c.json"], "--out c.json: give a .yaml or .yml file name"),
        (["--out", "c"], "--out c: give a .yaml or .yml file name"),
    ],
)
def test_bad_input_is_named_and_nothing_is_written(args, message, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["config", *args]) == 2
    captured = capsys.readouterr()
    assert message in captured.err and captured.out == ""
    assert list(tmp_path.iterdir()) == []


def test_a_yml_out_is_written(tmp_path, capsys):
    out = tmp_path / "c.YML"
    assert main(["config", "--out", str(out)]) == 0
    assert load_config(out).shoot_f.steps == default_config().shoot_f.steps


def test_an_existing_out_is_kept_unless_force(tmp_path, capsys):
    out = tmp_path / "c.yaml"
    out.write_text("# mine\n")
    assert main(["config", "--out", str(out)]) == 2
    assert "exists (--force to overwrite)" in capsys.readouterr().err
    assert out.read_text() == "# mine\n"
    assert main(["config", "--out", str(out), "--set", "shoot_f.steps=9", "--force"]) == 0
    assert load_config(out).shoot_f.steps == 9
    # reading and writing the same file would drop the comments that say where it came from
    assert main(["config", "--config", str(out), "--out", str(out), "--force"]) == 2
    assert "is the --config file it is read from" in capsys.readouterr().err
    assert [p.name for p in tmp_path.iterdir()] == ["c.yaml"]  # no temporary file left
