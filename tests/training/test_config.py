from pathlib import Path

import pytest

from training.config import (
    ConfigError,
    StageConfig,
    TrainConfig,
    config_from_dict,
    default_config,
    dump_config,
    load_config,
)


def test_defaults_per_manifold():
    assert default_config("S3").solver == "exp"
    assert default_config("R3xS3").solver == "exp"
    assert default_config("SPD2").solver == "dc"
    assert default_config("SPD2").model.body_frame and default_config("SPD2").model.chart
    assert default_config("(R3xS3)^3").solver == "exp"


def test_yaml_round_trip(tmp_path):
    cfg = default_config("SPD2").replace(stride=3, direct=True)
    cfg = cfg.replace(shoot_f=StageConfig(steps=7, lr=2e-4, shot_min=3, shot_max=9))
    path = tmp_path / "c.yaml"
    dump_config(cfg, path)
    back = load_config(path)
    assert back == cfg


def test_partial_yaml_applies_over_the_manifold_defaults(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("stride: 2\nshoot_f:\n  lr: 1e-4\nmodel:\n  alpha: 0.5\n")
    cfg = load_config(path, "SPD2")
    assert cfg.solver == "dc" and cfg.stride == 2
    assert cfg.shoot_f.lr == 1e-4 and cfg.shoot_f.steps == TrainConfig().shoot_f.steps
    assert cfg.model.alpha == 0.5


@pytest.mark.parametrize(
    "data, message",
    [
        ({"solverr": "exp"}, "solverr: unknown key"),
        ({"solver": "rk45"}, "unknown solver 'rk45'"),
        ({"stride": -1}, "stride: must be an integer >= 0"),
        ({"shoot_f": {"lr": -1}}, r"shoot_f.lr: must be a finite number > 0"),
        ({"shoot_f": {"shot_min": 9, "shot_max": 3}}, "shot_min <= shot_max"),
        ({"shoot_g": {"stepz": 3}}, "shoot_g.stepz: unknown key"),
        ({"model": {"hidden": 0}}, "model: SNMODEConfig.hidden: must be a positive integer"),
        ({"tangent": 5}, "tangent: expected a mapping"),
        ({"direct": "yes"}, "direct: must be true or false"),
        ({"pin_start": "yes"}, "pin_start: must be true or false"),
        ({"standardize": "zscore"}, "standardize: must be one of none, scalar, coordinate"),
        ({"solver": "ts", "model": {"body_frame": True}}, "model.body_frame: .* use solver exp"),
    ],
)
def test_bad_values_name_the_key(data, message):
    with pytest.raises(ConfigError, match=message):
        config_from_dict(data)


def test_unreadable_and_invalid_yaml(tmp_path):
    with pytest.raises(ConfigError, match="cannot be read"):
        load_config(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("stride: [1, 2\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_config(bad)


ROOT = Path(__file__).parents[2]
CONFIGS = sorted((ROOT / "training" / "configs").rglob("*.yaml"))


def test_the_committed_configs_are_found():
    # an empty glob would leave the test below with no cases, passing by having nothing to check
    names = {p.relative_to(p.parents[1]).as_posix() for p in CONFIGS}
    assert {"configs/shelving.yaml", "configs/manytasks-stable.yaml"} <= names


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.stem)
def test_every_committed_config_loads(path):
    # the configs the README, the results and the experiment commands name: all valid
    cfg = load_config(path)
    assert cfg.stage("shoot_f").steps > 0 or cfg.direct
    assert cfg.solver in ("ts", "exp", "dc")


def test_stride_0_takes_one_step_per_step_length_of_the_demos_path():
    """``stride: 0`` resolves per dataset: about one solver step per `AUTO_STEP_LENGTH` of
    the mean path, clamped to `AUTO_STEPS` per demo, and stage 4's steps scaled to do the
    solver work of ``reproduce.steps`` at `REFERENCE_STEPS` steps per demo."""
    import numpy as np

    from snmode_drake.datasets import Dataset
    from snmode_drake.manifolds import get_manifold
    from training.config import (
        AUTO_STEP_LENGTH,
        AUTO_STEPS,
        REFERENCE_STEPS,
        auto_stride,
        default_config,
        for_dataset,
    )

    m = get_manifold("R2")
    t = np.linspace(0.0, 1.0, 1001)

    def line(length):  # two straight demos of this length ending at the origin
        s = (1 - t)[:, None] * np.array([length, 0.0])
        return Dataset("line", m, np.stack([s, s[:, ::-1]]), t, np.zeros(2))

    cfg = default_config("R2")
    assert cfg.stride == 0
    # per demo: clamped below, 50.5 step lengths (51 steps), clamped above
    for length, per_demo in (
        (0.1, AUTO_STEPS[0]),
        (50.5 * AUTO_STEP_LENGTH, 51),
        (100.0, AUTO_STEPS[1]),
    ):
        ds = line(length)
        stride = auto_stride(ds)
        assert stride == round(1000 / per_demo), (length, stride)
        got = for_dataset(cfg, ds)
        n = len(range(0, 1001, stride)) - 1 + (1000 % stride != 0)
        assert got.stride == stride
        assert got.reproduce.steps == round(cfg.reproduce.steps * REFERENCE_STEPS / n)
        assert for_dataset(got, ds) == got  # a resolved config stays as it is
    explicit = cfg.replace(stride=7)
    assert for_dataset(explicit, line(1.0)) is explicit
