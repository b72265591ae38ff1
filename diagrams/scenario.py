"""The settings of a closed loop (`diagrams.builder.build_closed_loop`) as plain data: a frozen
`Scenario`, checked when it is made and loadable from a YAML file.

    scenario = Scenario.from_yaml("push.yaml")
    loop = build_closed_loop("motion.npz", scenario, meshcat=meshcat)

with ``push.yaml`` holding any of the fields (the others keep their defaults)::

    scene: shelving
    payload: 0.5                      # kg at the hand, unknown to the controller
    limits: {compensation: integral}  # ReferenceLimits fields
    disturbance: {force_W: [5.0, 0.0, 0.0], start: 1.0, duration: 0.1}   # a WrenchPulse

Runtime objects stay out of it: the model, the `Meshcat` and the Panda cache are arguments of
`build_closed_loop`. A `Scenario` refuses bad values with a ValueError naming the field and
what it takes; `Scenario.from_dict` refuses unknown keys too, suggesting the closest one.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from diagrams.reference import ReferenceLimits
from snmode_drake.checks import check_positive, is_number

SCENES = ("empty", "shelving")
#: the arm's collision geometry
COLLISIONS = ("none", "primitive", "mesh")
CONTROLLERS = ("inverse_dynamics", "pd")
#: plant step (s): 1 kHz
TIME_STEP = 1e-3
#: control period (s): the sNMODE's Euler step and the IK integrator's step
CONTROL_PERIOD = 0.02
#: kg, the most a payload may be: the Panda's rated payload
MAX_PAYLOAD = 3.0
#: the Panda's joints (gains and acceleration limits per joint)
PANDA_JOINTS = 7


def check_payload(mass) -> float:
    """``mass`` as a float if it is a payload the loop takes (0 .. `MAX_PAYLOAD` kg), else
    ValueError naming it."""
    if (
        isinstance(mass, bool)
        or not isinstance(mass, int | float)
        or not (math.isfinite(mass) and 0 <= mass <= MAX_PAYLOAD)
    ):
        raise ValueError(
            f"payload must be a mass in 0..{MAX_PAYLOAD:g} kg (the Panda's rated payload), "
            f"got {mass!r}"
        )
    return float(mass)


@dataclass(frozen=True)
class WrenchPulse:
    """A constant wrench on a body of the arm for ``duration`` seconds from ``start``.

    Attributes:
        force_W: N, ``(3,)``, in the world frame.
        torque_W: N m, ``(3,)``, in the world frame, about the application point.
        start, duration: s (``duration`` >= 0; a large one for a steady push).
        body: name of the arm's body (default the hand).
        p_BoBq_B: m, application point in the body frame.

    ValueError naming the field for a vector that is not 3 finite numbers, a non-finite start
    or a negative duration.
    """

    force_W: tuple[float, float, float]
    torque_W: tuple[float, float, float] = (0.0, 0.0, 0.0)
    start: float = 1.0
    duration: float = 0.1
    body: str = "panda_hand"
    p_BoBq_B: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self):
        for name in ("force_W", "torque_W", "p_BoBq_B"):
            v = getattr(self, name)
            a = np.asarray(v, dtype=object)
            if a.shape != (3,) or not all(is_number(x) and math.isfinite(x) for x in a):
                raise ValueError(f"WrenchPulse.{name} must be 3 finite numbers, got {v!r}")
            object.__setattr__(self, name, tuple(float(x) for x in a))
        if not (is_number(self.start) and math.isfinite(self.start)):
            raise ValueError(f"WrenchPulse.start must be a finite number (s), got {self.start!r}")
        if not (is_number(self.duration) and self.duration >= 0):
            raise ValueError(
                f"WrenchPulse.duration must be a number >= 0 (s), got {self.duration!r}"
            )
        if not (isinstance(self.body, str) and self.body):
            raise ValueError(f"WrenchPulse.body must be a body name, got {self.body!r}")


@dataclass(frozen=True)
class Scenario:
    """The settings of a closed loop (`diagrams.builder`'s module docstring), checked on
    construction (ValueError naming the field and what it takes).

    Attributes:
        scene: ``"empty"`` (the arm alone) or ``"shelving"`` (table, shelf, the book at the TCP).
        controller: ``"inverse_dynamics"`` (computed torque, default) or ``"pd"`` (PD in the
            plant's actuators).
        control_period: s, the sNMODE's step and the reference's update period; a whole
            number of plant steps.
        time_step: s, the plant's discrete step (1 ms).
        speed, position_scale: of `systems.snmode_system.SNMODESystem` (> 0).
        gains: ``(kp, kd)``, each a number or one per joint (7), finite and >= 0: 1/s^2 and 1/s
            for inverse dynamics (default `diagrams.builder.ID_KP`, ``ID_KD``), N m/rad and
            N m s/rad for ``"pd"`` (``PD_KP``, ``PD_KD``); None: the controller's defaults.
            Kept as a pair of floats or 7-tuples.
        limits: `diagrams.reference.ReferenceLimits` of the joint reference (with ``"pd"``
            its ``"observer"`` compensation becomes ``"integral"``).
        collision: the Panda's collision geometry: ``"none"`` (default: no contact is
            simulated, the arm's links only move), ``"primitive"`` (spheres and cylinders) or
            ``"mesh"`` (convex meshes).
        scene_collision: register the scene's boxes and the book as proximity geometry too.
        log_period: s, the loggers' period; None: the control period.
        log_snmode: log the sNMODE's ``V`` and goal error in the diagram. The field is not
            evaluated again for them (the system caches its evaluation per measured pose), but
            each sample of ``V`` costs one batch evaluation of ``V`` (~0.1 ms);
            `diagrams.rollout` turns this off and evaluates ``V`` in one batch from the logged
            TCP poses.
        disturbance: a `WrenchPulse` applied through the plant's applied-spatial-force port,
            or None.
        measurement_fault: ``(t0, t1)`` s, ``0 <= t0 < t1``: the sNMODE then reads the TCP
            pose from `systems.frame_pose.FramePose` and sees NaN during ``[t0, t1)`` (it holds;
            see `SNMODESystem`); None: no fault.
        publish_period: s, the Meshcat visualizer's period (when there is a ``meshcat``).
        payload: kg, an unmodelled mass at the hand, 0 .. `MAX_PAYLOAD` (0: none).
    """

    scene: str = "empty"
    controller: str = "inverse_dynamics"
    control_period: float = CONTROL_PERIOD
    time_step: float = TIME_STEP
    speed: float = 1.0
    position_scale: float = 1.0
    gains: tuple[Sequence[float] | float, Sequence[float] | float] | None = None
    limits: ReferenceLimits = field(default_factory=ReferenceLimits)
    collision: str = "none"
    scene_collision: bool = False
    log_period: float | None = None
    log_snmode: bool = True
    disturbance: WrenchPulse | None = None
    measurement_fault: tuple[float, float] | None = None
    publish_period: float = 1 / 32
    payload: float = 0.0

    def __post_init__(self):
        for name, allowed in (
            ("scene", SCENES),
            ("controller", CONTROLLERS),
            ("collision", COLLISIONS),
        ):
            v = getattr(self, name)
            if v not in allowed:
                raise ValueError(f"{name} must be one of {', '.join(allowed)}, got {v!r}")
        for name in ("control_period", "time_step", "speed", "position_scale", "publish_period"):
            self._set(name, check_positive(name, getattr(self, name)))
        ratio = self.control_period / self.time_step
        if abs(ratio - round(ratio)) > 1e-9 * ratio:
            raise ValueError(
                f"control_period ({self.control_period:g} s) must be a whole number of plant "
                f"steps ({self.time_step:g} s)"
            )
        if self.log_period is not None:
            self._set("log_period", check_positive("log_period", self.log_period))
        for name in ("scene_collision", "log_snmode"):
            if not isinstance(getattr(self, name), bool | np.bool_):
                raise ValueError(f"{name} must be true or false, got {getattr(self, name)!r}")
            self._set(name, bool(getattr(self, name)))
        if self.measurement_fault is not None:
            self._set("measurement_fault", _fault_window(self.measurement_fault))
        if self.gains is not None:
            self._set("gains", _check_gains(self.gains))
        if self.limits is None:
            self._set("limits", ReferenceLimits())
        if not isinstance(self.limits, ReferenceLimits):
            raise ValueError(
                f"limits must be a ReferenceLimits (or a mapping of its fields), got "
                f"{self.limits!r}"
            )
        self.limits.check(PANDA_JOINTS)
        if self.disturbance is not None and not isinstance(self.disturbance, WrenchPulse):
            raise ValueError(
                f"disturbance must be a WrenchPulse (or a mapping of its fields) or None, got "
                f"{self.disturbance!r}"
            )
        self._set("payload", check_payload(self.payload))

    def _set(self, name: str, value) -> None:
        object.__setattr__(self, name, value)

    # --- plain data -----------------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Scenario:
        """A `Scenario` from plain data (a YAML mapping): the fields given, the defaults for
        the rest; ``limits`` and ``disturbance`` may be mappings of their fields, sequences
        lists, numbers strings such as ``"1e-3"`` (how YAML reads them). ValueError for a key
        that is not a field (naming it and the closest field) and for a bad value."""
        return cls(**_fields_from_dict(cls, data, "scenario"))

    @classmethod
    def from_yaml(cls, path: str | os.PathLike) -> Scenario:
        """`from_dict` of the mapping in the YAML file ``path`` (an empty file: the defaults);
        ValueError naming the file for one that cannot be read, is not YAML or holds a bad
        scenario."""
        import yaml

        try:
            with open(path, encoding="utf-8") as f:
                data = yaml.safe_load(f)
        except OSError as e:
            raise ValueError(
                f"scenario {os.fspath(path)}: cannot be read ({e.strerror or e})"
            ) from None
        except yaml.YAMLError as e:
            raise ValueError(f"scenario {os.fspath(path)}: not valid YAML ({e})") from None
        try:
            return cls.from_dict({} if data is None else data)
        except ValueError as e:
            msg = str(e).removeprefix("scenario: ")
            raise ValueError(f"scenario {os.fspath(path)}: {msg}") from None

    def to_dict(self) -> dict[str, Any]:
        """The fields as plain data (nested mappings, lists, numbers, strings, None), for
        ``yaml.safe_dump``; ``Scenario.from_dict(s.to_dict()) == s``."""
        return _plain(dataclasses.asdict(self))

    def replace(self, **changes) -> Scenario:
        """A copy with ``changes`` (`dataclasses.replace`, checked again)."""
        return dataclasses.replace(self, **changes)


#: the fields a string from YAML may give as a number ("1e-3"), by dataclass
_NUMBER_FIELDS = {
    "Scenario": {
        "control_period",
        "time_step",
        "speed",
        "position_scale",
        "log_period",
        "publish_period",
        "payload",
    },
    "ReferenceLimits": {
        "joint_margin",
        "velocity_fraction",
        "ee_speed",
        "ee_angular_speed",
        "centering_gain",
        "integral_gain",
        "observer_time",
    },
    "WrenchPulse": {"start", "duration"},
}
#: nested dataclasses a mapping may stand for, by field of `Scenario`
_NESTED = {"limits": ReferenceLimits, "disturbance": WrenchPulse}


def _fields_from_dict(cls, data, where: str) -> dict[str, Any]:
    """The keyword arguments of ``cls`` from the mapping ``data`` (``where``: its name in
    messages): unknown keys refused, nested mappings and lists converted."""
    if not isinstance(data, Mapping):
        raise ValueError(f"{where}: expected a mapping of fields, got {data!r}")
    known = [f.name for f in dataclasses.fields(cls)]
    out = {}
    for key, value in data.items():
        if key not in known:
            close = difflib.get_close_matches(str(key), known, n=1, cutoff=0.5)
            hint = f"; did you mean {close[0]}?" if close else ""
            raise ValueError(f"{where}: unknown key {key!r}{hint} (known: {', '.join(known)})")
        if cls is Scenario and key in _NESTED and isinstance(value, Mapping):
            value = _NESTED[key](**_fields_from_dict(_NESTED[key], value, key))
        elif key in _NUMBER_FIELDS.get(cls.__name__, ()) and isinstance(value, str):
            value = _number(value)
        elif isinstance(value, list):
            value = _tuples(value)
        out[key] = value
    return out


def _number(text: str):
    try:
        return float(text)
    except ValueError:
        return text  # refused by the field's check, which names it


def _tuples(value):
    """Lists (from YAML) as tuples, nested ones too."""
    return tuple(_tuples(v) for v in value) if isinstance(value, list | tuple) else value


def _plain(value):
    """Tuples as lists and numpy scalars as Python numbers, in nested dicts and sequences."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _fault_window(window) -> tuple[float, float]:
    try:
        t0, t1 = window
    except (TypeError, ValueError):
        raise ValueError(f"measurement_fault must be (t0, t1) in s, got {window!r}") from None
    if not (is_number(t0) and is_number(t1)):
        raise ValueError(f"measurement_fault must be (t0, t1) in s, got {window!r}")
    t0, t1 = float(t0), float(t1)
    if not (math.isfinite(t0) and math.isfinite(t1) and 0 <= t0 < t1):
        raise ValueError(f"measurement_fault must be (t0, t1) with 0 <= t0 < t1, got {t0, t1}")
    return t0, t1


def _check_gains(gains) -> tuple:
    """``(kp, kd)`` as a pair of floats or 7-tuples of floats; ValueError naming the bad one."""
    if isinstance(gains, str | Mapping) or not isinstance(gains, Sequence) or len(gains) != 2:
        raise ValueError(
            f"gains must be (kp, kd), each a number or {PANDA_JOINTS} numbers, got {gains!r}"
        )
    out = []
    for name, g in zip(("kp", "kd"), gains, strict=True):
        try:
            a = np.asarray(g, dtype=np.float64)
        except (TypeError, ValueError):
            a = None
        if (
            a is None
            or isinstance(g, bool | str)
            or a.shape not in ((), (PANDA_JOINTS,))
            or not (np.all(np.isfinite(a)) and np.all(a >= 0))
        ):
            raise ValueError(
                f"gains: {name} must be a number or {PANDA_JOINTS} numbers, finite and >= 0, "
                f"got {g!r}"
            )
        out.append(float(a) if a.shape == () else tuple(float(x) for x in a))
    return tuple(out)
