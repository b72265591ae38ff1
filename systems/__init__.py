"""Drake ``LeafSystem`` wrappers around the numpy runtime of ``snmode_drake``.

A learned sNMODE vector field becomes a Drake system here, evaluated with numpy only (float64).

Import rule: ``systems`` may import ``snmode_drake`` (and pydrake), never ``training`` and never
torch. ``diagrams`` builds on ``systems``, not the other way round.
"""

from systems.snmode_system import (
    SUPPORTED_MANIFOLDS,
    AddSNMODESystem,
    MotionCommand,
    SNMODESystem,
    angular_velocity_body,
    angular_velocity_world,
)

__all__ = [
    "SUPPORTED_MANIFOLDS",
    "AddSNMODESystem",
    "MotionCommand",
    "SNMODESystem",
    "angular_velocity_body",
    "angular_velocity_world",
]
