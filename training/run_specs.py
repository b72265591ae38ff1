"""Run specs: the experiments' variants of the default recipe (`training/run_specs.yaml`).

A spec is a ``--set`` list over the per-manifold defaults of `training.config`; commands name
one as ``--config spec:NAME`` wherever they take a YAML file (`training.config.load_config`
reads it through `spec_config`).
"""

from __future__ import annotations

import hashlib
import json
from functools import cache
from pathlib import Path

SPECS = Path(__file__).with_name("run_specs.yaml")
PREFIX = "spec:"


@cache
def specs() -> dict[str, dict]:
    """The specs by name: ``{"dataset", "manifold", "sets", "config_sha256", "note"}``."""
    import yaml

    return yaml.safe_load(SPECS.read_text())


def is_spec(config) -> bool:
    return isinstance(config, str) and config.startswith(PREFIX)


def spec_name(config: str) -> str:
    return config[len(PREFIX) :]


def spec_config(config: str, manifold):
    """The `TrainConfig` of the run spec ``spec:NAME``: its sets over the defaults of
    ``manifold``; ConfigError naming an unknown spec."""
    from training.config import ConfigError, apply_sets, default_config

    name = spec_name(config)
    if name not in specs():
        raise ConfigError(
            f"{config}: no such run spec in training/{SPECS.name} ({len(specs())} specs, e.g. "
            f"spec:{next(iter(specs()))})"
        )
    try:
        return apply_sets(default_config(manifold), specs()[name]["sets"])
    except ConfigError as e:
        raise ConfigError(f"{config}: {e}") from None


#: entries added after specs were recorded, with the value every older config had implicitly:
#: left out of the digest at that value, so adding an entry changes no recorded digest
ADDED_LATER = {
    ("model", "centered"): False,
    ("model", "chart"): False,
    ("model", "body_frame"): False,
}


def config_digest(cfg) -> str:
    """sha256 of the config's entries (sorted JSON, `ADDED_LATER` entries at their old value
    left out): what a spec's ``config_sha256`` records."""
    d = cfg.to_dict()
    for (section, key), old in ADDED_LATER.items():
        if d.get(section, {}).get(key, old) == old:
            d[section].pop(key, None)
    text = json.dumps(d, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def tag(config) -> str:
    """The model-file suffix of a job run with ``config`` (``-NAME`` for a spec or a YAML
    file's stem; ``""`` for the defaults or a config object)."""
    if is_spec(config):
        return f"-{spec_name(config)}"
    return f"-{Path(config).stem}" if isinstance(config, str | Path) and config else ""


def config_name(config) -> str:
    """How a row names ``config``: ``spec:NAME`` as it is, a YAML file by its path relative
    to the repository."""
    if is_spec(config):
        return config
    from experiments.lasa import repo_relative

    return repo_relative(Path(config))


def config_path(config) -> str | None:
    """``config`` for a job's own process: a spec as it is, a file as an absolute path."""
    if not config:
        return None
    return config if is_spec(config) else str(Path(config).resolve())
