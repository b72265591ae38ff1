"""Did the shelving task succeed? The book's final pose and contacts along a rollout.

    check = ShelvingCheck()                      # its own plant: Panda (primitive collision),
    outcome = check.check(result.q)              # the scene's boxes and the book
    outcome.success, outcome.reason, outcome.max_penetration, outcome.upright_deg

The check is geometric and runs after the rollout on its logged joint positions (one row per
control period): the plant of `diagrams.builder` simulates the arm without contact (scene
geometry is illustration there), so this is where the scene's contacts are measured. For every
logged sample, Drake's `QueryObject.ComputeSignedDistancePairClosestPoints` gives the signed
distance between each collision geometry of the hand, the two fingers and the book (the
Panda's ``"primitive"`` spheres and cylinders, the book's box) and each box of the scene
(table, shelf base, side panels, back, top). A pair closer than ``-PENETRATION_TOLERANCE``
penetrates: the demonstrations themselves hold the book on the table at the start and on the
shelf board at the goal (distance 0), so touching is allowed, pressing into a surface is not.

The task succeeds when the book ends upright on the shelf board inside the compartment and
nothing penetrated along the way:

- upright: the book's spine (its x axis) within `UPRIGHT_TOLERANCE_DEG` of the world's z;
- on the board: the book's lowest corner within `BOARD_TOLERANCE` of the board's top;
- inside: the book's centre between the side panels and in front of the back panel, in x and
  y within the compartment's inner extent;
- no penetration at any sample, the start included.

Torch-free; one diagram per `ShelvingCheck`, built once and reused for every rollout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from diagrams.builder import add_shelving_scene
from diagrams.panda import add_panda

#: m, how far a hand or book geometry may press into a scene box before it counts as
#: penetration (contact at distance 0 is part of the task: the book lies on the table at the
#: start and stands on the board at the goal)
PENETRATION_TOLERANCE = 1e-3
#: deg, the largest angle between the book's spine and the vertical that counts as upright
UPRIGHT_TOLERANCE_DEG = 5.0
#: m, the largest gap (or overlap) between the book's lowest corner and the board's top
BOARD_TOLERANCE = 5e-3
#: the robot's bodies whose collision geometry is checked against the scene
CHECKED_BODIES = ("panda_hand", "panda_leftfinger", "panda_rightfinger", "book")


#: the task's columns of the demo's and the robot sweep's CSV files (`csv_cells`)
CSV_FIELDS = (
    "shelving_success",
    "shelving_start_clear",
    "shelving_max_penetration_mm",
    "shelving_penetration_pair",
    "shelving_upright_deg",
    "shelving_board_gap_mm",
    "shelving_reason",
)


def csv_cells(summary: dict) -> dict:
    """`CSV_FIELDS` from a `TaskOutcome.summary` (or a row holding one), lengths in mm; a
    missing entry (a row of another scene) is None."""

    def mm(key):
        v = summary.get(key)
        return None if v is None else 1e3 * v

    return {
        "shelving_success": summary.get("shelving_success"),
        "shelving_start_clear": summary.get("shelving_start_clear"),
        "shelving_max_penetration_mm": mm("shelving_max_penetration_m"),
        "shelving_penetration_pair": summary.get("shelving_penetration_pair"),
        "shelving_upright_deg": summary.get("shelving_upright_deg"),
        "shelving_board_gap_mm": mm("shelving_board_gap_m"),
        "shelving_reason": summary.get("shelving_reason"),
    }


@dataclass(frozen=True)
class TaskOutcome:
    """The shelving task's outcome of one rollout (`ShelvingCheck.check`).

    Attributes:
        success: the book ends upright on the board inside the compartment and nothing
            penetrated (module docstring).
        reason: ``""`` on success, else what failed, in words (every failed condition).
        max_penetration: m, the deepest penetration of a checked geometry into a scene box
            over the rollout, ``max(0, -d_min)`` with ``d_min`` the smallest signed distance
            (0 when nothing touches).
        penetration_pair: ``"body/scene box"`` of that deepest penetration (``""`` if none).
        penetration_time: s from the start of the deepest penetration (None if none).
        start_penetration: m, the same at the first sample (a start inside the table).
        min_clearance: m, the smallest signed distance between a checked geometry and the
            shelf's boxes (not the table) over the rollout.
        upright_deg: deg, the book's spine from the vertical at the last sample.
        board_gap: m, the book's lowest corner above the board's top at the last sample
            (negative: below it).
        inside: the book's centre ends inside the compartment (in x and y).
    """

    success: bool
    reason: str
    max_penetration: float
    penetration_pair: str
    penetration_time: float | None
    start_penetration: float
    min_clearance: float
    upright_deg: float
    board_gap: float
    inside: bool

    @property
    def start_clear(self) -> bool:
        """The start itself penetrates nothing (by more than `PENETRATION_TOLERANCE`)."""
        return bool(self.start_penetration <= PENETRATION_TOLERANCE)

    def short(self) -> str:
        """One cell of a table: ``"ok"``, ``"start in scene (...)"`` or the first failure."""
        if self.success:
            return "ok"
        if not self.start_clear:
            return f"start in scene ({1e3 * self.start_penetration:.0f} mm)"
        return self.reason.split("; ")[0]

    def summary(self) -> dict:
        """The outcome as a JSON-able dict (keys prefixed ``shelving_``)."""
        return {
            "shelving_success": bool(self.success),
            "shelving_start_clear": self.start_clear,
            "shelving_reason": self.reason,
            "shelving_max_penetration_m": float(self.max_penetration),
            "shelving_penetration_pair": self.penetration_pair,
            "shelving_penetration_time_s": self.penetration_time,
            "shelving_start_penetration_m": float(self.start_penetration),
            "shelving_min_shelf_clearance_m": float(self.min_clearance),
            "shelving_upright_deg": float(self.upright_deg),
            "shelving_board_gap_m": float(self.board_gap),
            "shelving_inside": bool(self.inside),
        }


class ShelvingCheck:
    """The shelving task's checks on logged joint positions (module docstring).

    Args:
        cache: root of the converted Panda cache (`diagrams.panda.panda_cache`).
    """

    def __init__(self, cache=None):
        from snmode_drake.datasets.shelving import SCENE

        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
        panda = add_panda(plant, scene_graph, collision="primitive", cache=cache)
        add_shelving_scene(plant, panda, collision=True)
        plant.Finalize()
        self._diagram = builder.Build()
        self._context = self._diagram.CreateDefaultContext()
        self._plant, self._scene_graph = plant, scene_graph
        self._plant_context = plant.GetMyContextFromRoot(self._context)
        self._sg_context = scene_graph.GetMyContextFromRoot(self._context)
        inspector = scene_graph.model_inspector()
        self._robot = [
            (name, g)
            for name in CHECKED_BODIES
            for g in plant.GetCollisionGeometriesForBody(
                plant.GetBodyByName(name, panda.model_instance)
            )
        ]
        self._scene = [
            (inspector.GetName(g), g)
            for g in plant.GetCollisionGeometriesForBody(plant.world_body())
        ]
        self._book = plant.GetBodyByName("book", panda.model_instance)
        self._ee = panda.ee_frame
        self._n = plant.num_positions()
        self.scene = SCENE
        self.board_top = SCENE.shelf_board_top()
        gx, gy, _ = SCENE.goal_position
        hw = SCENE.shelf_half_width
        back = gy + SCENE.book_size[2] / 2 + SCENE.shelf_back_gap
        #: the compartment's inner extent in x and y (m): side panels, opening, back panel
        self.compartment = ((gx - hw, gx + hw), (back - SCENE.shelf_depth, back))
        half = np.asarray(SCENE.book_size, dtype=np.float64) / 2
        self._corners = (
            np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
        )

    def distances(self, q) -> np.ndarray:
        """Signed distances (m) at joint positions ``q`` (7,): ``(robot geometries, scene
        boxes)``, in the order of `pairs`."""
        plant = self._plant
        plant.SetPositions(self._plant_context, np.asarray(q, dtype=np.float64))
        query = self._scene_graph.get_query_output_port().Eval(self._sg_context)
        out = np.empty((len(self._robot), len(self._scene)))
        for i, (_, a) in enumerate(self._robot):
            for j, (_, b) in enumerate(self._scene):
                out[i, j] = query.ComputeSignedDistancePairClosestPoints(a, b).distance
        return out

    def penetration(self, q) -> tuple[float, str]:
        """The deepest penetration (m, ``max(0, -d_min)``) at joint positions ``q`` and its
        ``"body/scene box"`` (``""`` when nothing penetrates)."""
        d = self.distances(q)
        i, j = np.unravel_index(np.argmin(d), d.shape)
        depth = max(0.0, -float(d[i, j]))
        robot, scene = self.pairs()
        return depth, (f"{robot[i]}/{scene[j]}" if depth > 0 else "")

    def pairs(self) -> tuple[list[str], list[str]]:
        """The names of `distances`' rows (robot bodies) and columns (scene boxes)."""
        return [n for n, _ in self._robot], [n for n, _ in self._scene]

    def book_pose(self, q):
        """The book's pose in the world (`RigidTransform`) at joint positions ``q``."""
        self._plant.SetPositions(self._plant_context, np.asarray(q, dtype=np.float64))
        return self._plant.EvalBodyPoseInWorld(self._plant_context, self._book)

    def check(self, q, times=None) -> TaskOutcome:
        """The outcome of a rollout whose logged joint positions are ``q`` ``(N, 7)`` rad
        (``times`` ``(N,)`` s, default the sample index). Non-finite rows are skipped; a
        rollout with none finite fails with that reason. ValueError for a wrong shape."""
        q = np.asarray(q, dtype=np.float64)
        if q.ndim != 2 or q.shape[1] != self._n or len(q) == 0:
            raise ValueError(f"check: q must be (N, {self._n}) joint positions, got {q.shape}")
        t = np.arange(len(q), dtype=np.float64) if times is None else np.asarray(times, float)
        finite = np.nonzero(np.all(np.isfinite(q), axis=1))[0]
        if len(finite) == 0:
            return TaskOutcome(
                False,
                "no finite joint positions",
                math.nan,
                "",
                None,
                math.nan,
                math.nan,
                math.nan,
                math.nan,
                False,
            )
        robot, scene = self.pairs()
        shelf = np.array([not n.endswith("table") for n in scene])
        worst, where, clearance, start = math.inf, ("", None), math.inf, math.nan
        for k in finite:
            d = self.distances(q[k])
            i, j = np.unravel_index(np.argmin(d), d.shape)
            if k == finite[0]:
                start = max(0.0, -float(d[i, j]))
            if d[i, j] < worst:
                worst, where = float(d[i, j]), (f"{robot[i]}/{scene[j]}", float(t[k]))
            if np.any(shelf):
                clearance = min(clearance, float(np.min(d[:, shelf])))
        penetration = max(0.0, -worst)
        X = self.book_pose(q[finite[-1]])
        R, p = X.rotation().matrix(), X.translation()
        upright = math.degrees(math.acos(min(1.0, abs(float(R[2, 0])))))
        lowest = float(np.min((self._corners @ R.T + p)[:, 2]))
        gap = lowest - self.board_top
        (x0, x1), (y0, y1) = self.compartment
        inside = bool(x0 <= p[0] <= x1 and y0 <= p[1] <= y1)
        reasons = []
        if penetration > PENETRATION_TOLERANCE:
            reasons.append(
                f"{where[0]} penetrated by {1e3 * penetration:.1f} mm at t = {where[1]:.2f} s"
            )
        if upright > UPRIGHT_TOLERANCE_DEG:
            reasons.append(f"book {upright:.1f} deg from upright")
        if abs(gap) > BOARD_TOLERANCE:
            reasons.append(f"book {1e3 * gap:+.1f} mm from the board")
        if not inside:
            reasons.append("book outside the compartment")
        pair, when = where if penetration > 0 else ("", None)
        return TaskOutcome(
            success=not reasons,
            reason="; ".join(reasons),
            max_penetration=penetration,
            penetration_pair=pair,
            penetration_time=when,
            start_penetration=start,
            min_clearance=clearance,
            upright_deg=upright,
            board_gap=gap,
            inside=inside,
        )
