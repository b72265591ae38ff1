"""The closed loop's settings (diagrams/scenario.py): today's defaults, plain data and YAML in
and out, unknown keys and bad values refused by name, and a loop from a YAML file that is the
loop from the same `Scenario` made in Python."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

pytest.importorskip("pydrake")

import yaml  # noqa: E402

from diagrams.reference import PANDA_ACCELERATION_LIMITS, ReferenceLimits  # noqa: E402
from diagrams.scenario import Scenario, WrenchPulse  # noqa: E402

#: a scenario with every field off its default (the loop it builds stays cheap: no geometry)
CUSTOM = Scenario(
    controller="inverse_dynamics",
    control_period=0.01,
    time_step=5e-4,
    speed=1.5,
    position_scale=2.0,
    gains=(300.0, (20.0, 20.0, 20.0, 20.0, 30.0, 30.0, 40.0)),
    limits=ReferenceLimits(ee_speed=0.5, compensation="integral"),
    log_period=0.02,
    log_snmode=False,
    disturbance=WrenchPulse(force_W=(0.0, 5.0, 0.0), start=0.02, duration=0.05),
    measurement_fault=(0.06, 0.08),
    publish_period=0.05,
    payload=0.5,
)
CUSTOM_YAML = """\
control_period: 0.01
time_step: 5e-4            # YAML reads this as a string; the scenario takes it as a number
speed: 1.5
position_scale: 2
gains: [300, [20, 20, 20, 20, 30, 30, 40]]
limits: {ee_speed: 0.5, compensation: integral}
log_period: 0.02
log_snmode: false
disturbance: {force_W: [0, 5, 0], start: 0.02, duration: 0.05}
measurement_fault: [0.06, 0.08]
publish_period: 0.05
payload: 0.5
"""


# --- defaults and plain data -------------------------------------------------------------------
def test_the_defaults_are_build_closed_loops_of_before():
    """The keyword defaults `build_closed_loop` had before it took a Scenario."""
    expected = {
        "scene": "empty",
        "controller": "inverse_dynamics",
        "control_period": 0.02,
        "time_step": 1e-3,
        "speed": 1.0,
        "position_scale": 1.0,
        "gains": None,
        "limits": ReferenceLimits(),
        "collision": "none",
        "scene_collision": False,
        "log_period": None,
        "log_snmode": True,
        "disturbance": None,
        "measurement_fault": None,
        "publish_period": 1 / 32,
        "payload": 0.0,
    }
    s = Scenario()
    assert {f.name: getattr(s, f.name) for f in dataclasses.fields(s)} == expected
    assert s.limits.acceleration == PANDA_ACCELERATION_LIMITS
    assert Scenario(limits=None).limits == ReferenceLimits()  # None: the default limits
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.scene = "shelving"


def test_plain_data_and_yaml_round_trip(tmp_path):
    d = CUSTOM.to_dict()
    assert Scenario.from_dict(d) == CUSTOM
    # plain data only: yaml.safe_dump takes it, and it reads back as the same scenario
    text = yaml.safe_dump(d, sort_keys=False)
    path = tmp_path / "custom.yaml"
    path.write_text(text)
    assert Scenario.from_yaml(path) == CUSTOM
    assert d["gains"] == [300.0, [20.0, 20.0, 20.0, 20.0, 30.0, 30.0, 40.0]]
    assert d["disturbance"]["force_W"] == [0.0, 5.0, 0.0]
    assert d["limits"]["compensation"] == "integral"
    assert Scenario.from_dict(Scenario().to_dict()) == Scenario()


def test_a_hand_written_yaml_file_and_an_empty_one(tmp_path):
    path = tmp_path / "custom.yaml"
    path.write_text(CUSTOM_YAML)
    assert Scenario.from_yaml(path) == CUSTOM
    empty = tmp_path / "empty.yaml"
    empty.write_text("# nothing set\n")
    assert Scenario.from_yaml(empty) == Scenario()


def test_values_are_kept_as_plain_numbers_and_tuples():
    s = Scenario(
        control_period=1, gains=([1, 2, 3, 4, 5, 6, 7], np.float64(2)), measurement_fault=[1, 2]
    )
    assert s.control_period == 1.0 and isinstance(s.control_period, float)
    assert s.gains == ((1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0), 2.0)
    assert s.measurement_fault == (1.0, 2.0)
    assert WrenchPulse(force_W=[1, 0, 0]).force_W == (1.0, 0.0, 0.0)


def test_replace_checks_again():
    s = Scenario().replace(scene="shelving", payload=1.0)
    assert (s.scene, s.payload) == ("shelving", 1.0)
    with pytest.raises(ValueError, match="payload"):
        s.replace(payload=5.0)


# --- refused -----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "data, key, suggestion",
    [
        ({"contol_period": 0.01}, "contol_period", "control_period"),
        ({"scene": "shelving", "colision": "mesh"}, "colision", "collision"),
        ({"limits": {"ee_sped": 0.5}}, "ee_sped", "ee_speed"),
        ({"disturbance": {"force": [1, 0, 0]}}, "force", "force_W"),
    ],
)
def test_an_unknown_key_is_refused_with_the_closest_field(data, key, suggestion):
    with pytest.raises(ValueError, match="unknown key") as e:
        Scenario.from_dict(data)
    assert repr(key) in str(e.value) and f"did you mean {suggestion}?" in str(e.value)


def test_a_key_like_no_field_gets_no_suggestion():
    with pytest.raises(ValueError, match="unknown key 'zzz'") as e:
        Scenario.from_dict({"zzz": 1})
    assert "did you mean" not in str(e.value) and "known: scene, controller" in str(e.value)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"scene": "moon"}, "scene must be one of empty, shelving, got 'moon'"),
        ({"controller": "magic"}, "controller must be one of inverse_dynamics, pd"),
        ({"collision": "spheres"}, "collision must be one of none, primitive, mesh"),
        ({"control_period": 0.0105}, "whole number"),
        ({"time_step": -1.0}, "time_step"),
        ({"time_step": "fast"}, "time_step"),
        ({"speed": 0.0}, "speed"),
        ({"position_scale": math.inf}, "position_scale"),
        ({"publish_period": math.nan}, "publish_period"),
        ({"log_period": 0.0}, "log_period"),
        ({"log_snmode": "yes"}, "log_snmode must be true or false"),
        ({"scene_collision": 1}, "scene_collision"),
        ({"measurement_fault": (1.0, 0.5)}, "measurement_fault"),
        ({"measurement_fault": (1.0,)}, "measurement_fault"),
        ({"gains": (-1.0, 1.0)}, "kp"),
        ({"gains": (1.0, [1.0, 2.0])}, "kd"),
        ({"gains": (1.0, 2.0, 3.0)}, r"gains must be \(kp, kd\)"),
        ({"limits": ReferenceLimits(ee_speed=0.0)}, "ee_speed"),
        ({"limits": ReferenceLimits(acceleration=(1.0,))}, "acceleration"),
        ({"limits": ReferenceLimits(compensation="magic")}, "compensation"),
        ({"limits": "tight"}, "limits must be a ReferenceLimits"),
        ({"disturbance": (1.0, 0.0, 0.0)}, "disturbance must be a WrenchPulse"),
        ({"payload": -1.0}, "payload"),
        ({"payload": 10.0}, "payload"),
    ],
)
def test_bad_values_are_refused_naming_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Scenario(**kwargs)
    with pytest.raises(ValueError, match=match):  # and from plain data alike
        Scenario.from_dict(kwargs)


@pytest.mark.parametrize(
    "data, match",
    [
        ({"force_W": [1.0, 0.0]}, "WrenchPulse.force_W must be 3 finite numbers"),
        ({"force_W": [1.0, 0.0, 0.0], "duration": -1}, "WrenchPulse.duration"),
        ({"force_W": [1.0, 0.0, 0.0], "body": ""}, "WrenchPulse.body"),
    ],
)
def test_a_bad_wrench_pulse_is_refused(data, match):
    with pytest.raises(ValueError, match=match):
        Scenario.from_dict({"disturbance": data})


def test_yaml_errors_name_the_file(tmp_path):
    missing = tmp_path / "missing.yaml"
    with pytest.raises(ValueError, match=f"scenario {missing}: cannot be read"):
        Scenario.from_yaml(missing)
    broken = tmp_path / "broken.yaml"
    broken.write_text("scene: [shelving\n")
    with pytest.raises(ValueError, match=f"scenario {broken}: not valid YAML"):
        Scenario.from_yaml(broken)
    bad = tmp_path / "bad.yaml"
    bad.write_text("scene: moon\n")
    with pytest.raises(ValueError, match=f"scenario {bad}: scene must be one of"):
        Scenario.from_yaml(bad)
    typo = tmp_path / "typo.yaml"
    typo.write_text("paylod: 1.0\n")
    with pytest.raises(ValueError, match=f"scenario {typo}: unknown key 'paylod'; did you mean"):
        Scenario.from_yaml(typo)
    listed = tmp_path / "list.yaml"
    listed.write_text("- shelving\n")
    with pytest.raises(ValueError, match=f"scenario {listed}: expected a mapping"):
        Scenario.from_yaml(listed)


# --- the loop it builds ------------------------------------------------------------------------
def test_a_loop_from_yaml_is_the_loop_from_python(tmp_path, panda_cache_root):
    """Same systems, same connections, and a short simulation (through the disturbance and the
    measurement fault) bit for bit the same."""
    pytest.importorskip("torch")
    from loop_models import make_models
    from pydrake.systems.analysis import Simulator

    from diagrams.builder import build_closed_loop

    model = make_models(tmp_path, panda_cache_root)["R3xS3"]
    path = tmp_path / "custom.yaml"
    path.write_text(CUSTOM_YAML)
    loops = [
        build_closed_loop(model, s, cache=panda_cache_root)
        for s in (CUSTOM, Scenario.from_yaml(path))
    ]

    def wiring(loop):
        d = loop.diagram
        return sorted(
            (
                a.get_name(),
                a.get_output_port(o).get_name(),
                b.get_name(),
                b.get_input_port(i).get_name(),
            )
            for (b, i), (a, o) in d.connection_map().items()
        )

    def run(loop):
        sim = Simulator(loop.diagram)
        ctx = sim.get_mutable_context()
        loop.set_initial_positions(ctx, loop.panda.q_ready + 0.05)
        sim.Initialize()
        sim.AdvanceTo(0.1)
        groups = range(ctx.num_discrete_state_groups())
        x = np.concatenate([ctx.get_discrete_state(k).CopyToVector() for k in groups])
        return x, loop.state_logger.FindLog(ctx).data()

    a, b = loops
    assert [s.get_name() for s in a.diagram.GetSystems()] == [
        s.get_name() for s in b.diagram.GetSystems()
    ]
    assert wiring(a) == wiring(b) and len(wiring(a)) > 10
    assert a.options == b.options and a.log_period == b.log_period == 0.02
    assert a.disturbance is not None and a.V_logger is None and a.scene_graph is None
    (x_a, log_a), (x_b, log_b) = run(a), run(b)
    assert np.array_equal(x_a, x_b) and np.array_equal(log_a, log_b)
    assert log_a.shape == (14, 6)  # every 20 ms, t = 0 and 0.1 included
