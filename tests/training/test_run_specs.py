"""The run specs (`training/run_specs.yaml`): each gives the config it was recorded with, cites
exactly the rows made with it, and every config a results row names can be loaded."""

import csv
import re
from functools import cache
from pathlib import Path

import pytest

from training.config import ConfigError, load_config, resolve_config
from training.run_specs import config_digest, spec_config, specs

ROOT = Path(__file__).parents[2]
SPECS = specs()


def test_the_specs_are_found():
    # an empty file would leave the tests below with no cases, passing by checking nothing
    assert len(SPECS) >= 60 and "rlasa2-spd-CShape-ambient-ts" in SPECS


@pytest.mark.parametrize("name", SPECS, ids=str)
def test_a_spec_gives_the_config_it_was_recorded_with(name):
    """A changed default changes the config of every spec that does not set it: pin the old
    value in the spec's sets (its rows were made with it)."""
    spec = SPECS[name]
    cfg = resolve_config(f"spec:{name}", spec["manifold"])
    assert config_digest(cfg) == spec["config_sha256"], (
        f"spec:{name}: its sets give another config than its rows were made with; a default "
        "changed? pin the old value in its sets"
    )
    assert cfg == load_config(f"spec:{name}", spec["manifold"])
    assert spec["dataset"] and spec["note"]


def test_an_unknown_spec_is_refused_by_name():
    with pytest.raises(ConfigError, match=r"spec:nope: no such run spec .* e\.g\. spec:"):
        spec_config("spec:nope", "S3")


@cache
def _result_commands():
    # results/<name>.csv -> the whitespace-collapsed `command` of each of its rows
    commands = {}
    for path in sorted((ROOT / "results").glob("*.csv")):
        with path.open(newline="") as fh:
            rows = list(csv.DictReader(fh))
        commands[f"results/{path.name}"] = {" ".join(r["command"].split()) for r in rows}
    return commands


def _option(command, name):
    words = command.split()
    return words[words.index(name) + 1] if name in words[:-1] else None


def _cited(note: str) -> set[str]:
    return {" ".join(m.split()) for m in re.findall(r"python experiments/\S+ .*?--out \S+", note)}


@pytest.mark.parametrize("name", SPECS, ids=str)
def test_a_spec_note_cites_exactly_the_rows_made_with_it(name):
    config = f"spec:{name}"
    cited = {c for c in _cited(SPECS[name]["note"]) if _option(c, "--config") == config}
    results = _result_commands()
    for command in sorted(cited):
        out = _option(command, "--out")
        assert out in results, f"{config}: its row's --out {out} is no CSV under results/"
        assert command in results[out], f"{config}: no row of {out} was made by `{command}`"
    made = {c for cs in results.values() for c in cs if _option(c, "--config") == config}
    assert not sorted(made - cited), f"{config}: its note does not cite the rows {made - cited}"


def test_every_config_a_results_row_names_exists():
    for out, commands in _result_commands().items():
        for command in commands:
            config = _option(command, "--config")
            if config is None:
                continue
            if config.startswith("spec:"):
                assert config[5:] in SPECS, f"{out}: `{command}` names an unknown spec"
            else:
                assert (ROOT / config).is_file(), f"{out}: `{command}`: no {config}"
