"""Shelving: 20 synthesised demonstrations of the paper's robot experiment on ``R3xS3``.

A book lying flat on a table is picked up by a Franka Panda and placed upright on a shelf. The
paper's 20 human demonstrations are not public; `generate_shelving` synthesises demonstrations
with human-like variety from a seed, and ``load("shelving")`` returns the embedded default,
``data/shelving.npz``, made by (`COMMAND`)::

    snmode data generate shelving --seed 0 --out snmode_drake/datasets/data/shelving.npz

(`write_shelving` writes such a file).

Points are end-effector poses ``[px, py, pz, qw, qx, qy, qz]`` in the Panda's base frame
(``panda_link0``, which is also the scene's world frame): positions in metres, unit quaternions
scalar-first. The end effector is the tool centre point ``panda_hand_tcp`` of
``diagrams/panda.py`` (between the fingertip pads; z out of the gripper, y the fingers' closing
direction). Samples are at `RATE_HZ` on one time grid shared by all demos.

The scene (`ShelvingScene`, one frozen dataclass of constants, with the boxes a Drake diagram
needs in `ShelvingScene.boxes`):

- The robot stands on the table, whose top is the plane ``z = 0``.
- The book is a box of ``book_size = (L, W, T)`` along its own x, y, z (spine length, width,
  thickness). The hand holds it with the book frame equal to the end-effector frame: the
  fingers (open 8 cm) pinch its 7 cm width at mid-thickness, the gripper's approach axis along
  its thickness.
- Start: the book lies flat (thickness vertical) with its centre in the region ``start_x`` x
  ``start_y`` of the table and its spine at a yaw in ``start_yaw`` about z, so the hand points
  straight down (its z is ``-z``), at the grasp height ``T / 2``.
- Goal (shared by all demos): the book stands upright (spine vertical, hand x up) on the shelf
  board with its covers facing the shelf's opening, which faces ``-y``; the hand points ``+y``
  into the shelf. `ShelvingScene.goal` is that pose, ``[0.52, 0.30, 0.32, 0.5, -0.5, -0.5,
  -0.5]``: the start-to-goal rotation is a 90 deg pitch about the fingers' axis (for a start
  yaw of 90 deg) plus the yaw difference.

Each demonstration (`generate_shelving`; parameters drawn from ``numpy.random.default_rng(seed)``):

- position keys: the grasp point; a lift point above it (0.14-0.24 m up, drifting 10-30 %
  towards the shelf); a pre-place point 0.16-0.22 m in front of the goal (+-3 cm sideways,
  1-4 cm higher); the goal. A clamped cubic spline through them in the chord length, leaving
  the table straight up and entering the shelf along ``+y``;
- orientation keys: start, a partial slerp towards the goal (10-35 %) at the lift point and the
  goal at the pre-place point, each turned by a random rotation of at most 6 and 4 deg, and the
  goal. They are interpolated by the same kind of spline in the goal's chart (rotation vectors
  ``log(conj(q_goal) q)``, zero end slopes) and mapped back to S^3 (an exact slerp when the keys
  lie on one geodesic), so every quaternion is a unit quaternion in the goal's hemisphere
  (``dot(q, q_goal) > 0``, sign-continuous) and the last sample is the goal exactly;
- timing: the path parameter follows a minimum-jerk profile ``10 s^3 - 15 s^4 + 6 s^5`` of a
  power-warped time (exponent 0.85-1.2, a faster or slower start) over 3-5.5 s, after a rest
  of 0-0.4 s; the demo then rests at the goal until the common end `WINDOW_S`. Velocity and
  acceleration are zero at both ends.

A draw whose book would pass through the table or the shelf (oriented-box overlap test on a
book shrunk by 1 mm) is redrawn; the count is in the metadata. Whether the Panda reaches every
pose within its joint limits is checked with Drake inverse kinematics in
``tests/diagrams/test_shelving_reachable.py`` (this module imports neither drake nor torch).
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from snmode_drake.datasets.base import Dataset
from snmode_drake.quaternion import quat_mul, quat_to_matrix

NAME = "shelving"
GENERATOR_VERSION = 1
SEED = 0
N_DEMOS = 20
RATE_HZ = 100.0
# Common length of every demo: the slowest draw (0.4 s rest + 5.5 s motion) still rests 0.1 s.
WINDOW_S = 6.0
DATA_FILE = Path(__file__).resolve().parent / "data" / "shelving.npz"
COMMAND = "snmode data generate shelving --seed 0 --out snmode_drake/datasets/data/shelving.npz"
# Book shrink (m per side) for the overlap test: the book touches the table at the start and the
# shelf board at the goal.
CONTACT_SLACK = 1e-3


@dataclass(frozen=True)
class Box:
    """A box of full extents ``size`` (m, along its own axes), centred at ``center`` (m) and
    turned by the unit quaternion ``quat`` ``[w, x, y, z]``, in the robot's base frame."""

    name: str
    size: tuple[float, float, float]
    center: tuple[float, float, float]
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)

    def rotation(self) -> np.ndarray:
        """The 3x3 rotation matrix of ``quat``."""
        return quat_to_matrix(np.asarray(self.quat, dtype=np.float64))


@dataclass(frozen=True)
class ShelvingScene:
    """The scene's constants (m, rad; see the module docstring). Frames: the Panda's base frame
    ``panda_link0`` is the world; z up."""

    # Table (the robot stands on it): top plane z = table_top_z, extents in x and y.
    table_top_z: float = 0.0
    table_x: tuple[float, float] = (-0.30, 0.85)
    table_y: tuple[float, float] = (-0.60, 0.75)
    table_thickness: float = 0.04
    # Book (L, W, T) along its x (spine), y (width), z (thickness); held with book frame = EE.
    book_size: tuple[float, float, float] = (0.18, 0.07, 0.03)
    # Start: book centre region on the table and yaw of its spine (hand x) about z.
    start_x: tuple[float, float] = (0.36, 0.58)
    start_y: tuple[float, float] = (-0.36, -0.08)
    start_yaw: tuple[float, float] = (math.pi / 2 - 0.6, math.pi / 2 + 0.6)
    # Goal: the book centre (= TCP) standing on the shelf board, hand pointing +y into the shelf.
    goal_position: tuple[float, float, float] = (0.52, 0.30, 0.32)
    # Shelf compartment around the goal: inner half width (x), depth from the opening to the
    # back panel (y), gap behind the book, headroom above it, panel thickness.
    shelf_half_width: float = 0.18
    shelf_depth: float = 0.18
    shelf_back_gap: float = 0.005
    shelf_headroom: float = 0.20
    shelf_panel: float = 0.02

    # --- poses --------------------------------------------------------------------------------
    def goal_quaternion(self) -> np.ndarray:
        """Hand x up (book spine vertical), hand y = +x, hand z = +y: ``[0.5, -0.5, -0.5,
        -0.5]``."""
        R = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
        return matrix_to_quat(R)

    def goal(self) -> np.ndarray:
        """The shared goal pose, a flat 7-vector ``[p (m), q wxyz]``."""
        return np.concatenate(
            [np.asarray(self.goal_position, dtype=np.float64), self.goal_quaternion()]
        )

    def start_pose(self, x: float, y: float, yaw: float) -> np.ndarray:
        """Grasp pose of the book lying flat with centre ``(x, y)`` and spine yaw ``yaw``: hand
        pointing down (hand z = -z, hand x = spine), TCP at half the book's thickness. The
        quaternion is in the goal's hemisphere."""
        c, s = math.cos(yaw / 2), math.sin(yaw / 2)
        q = quat_mul(np.array([c, 0.0, 0.0, s]), np.array([0.0, 1.0, 0.0, 0.0]))
        if float(q @ self.goal_quaternion()) < 0:
            q = -q
        p = np.array([x, y, self.table_top_z + self.book_size[2] / 2])
        return np.concatenate([p, q])

    # --- boxes for a Drake scene --------------------------------------------------------------
    def shelf_board_top(self) -> float:
        """Height of the shelf board the book stands on (the book's bottom at the goal)."""
        return self.goal_position[2] - self.book_size[0] / 2

    def boxes(self) -> tuple[Box, ...]:
        """The static scene: ``table`` and the shelf (``shelf_base`` under the board, the side
        panels ``shelf_side_near`` (smaller x) and ``shelf_side_far``, ``shelf_back``,
        ``shelf_top``), axis-aligned in the base frame."""
        L, _, T = self.book_size
        gx, gy, _ = self.goal_position
        tz, pt = self.table_top_z, self.shelf_panel
        board = self.shelf_board_top()
        back = gy + T / 2 + self.shelf_back_gap  # front face of the back panel
        front = back - self.shelf_depth
        top = board + L + self.shelf_headroom  # underside of the top board
        hw = self.shelf_half_width
        xs = (gx - hw - pt, gx + hw + pt)  # outer x extent of the shelf
        ys = (front, back + pt)
        height = top + pt - tz

        def box(name, lo, hi) -> Box:
            lo, hi = np.asarray(lo, float), np.asarray(hi, float)
            return Box(name, tuple((hi - lo).tolist()), tuple(((hi + lo) / 2).tolist()))

        return (
            box(
                "table",
                (self.table_x[0], self.table_y[0], tz - self.table_thickness),
                (self.table_x[1], self.table_y[1], tz),
            ),
            box("shelf_base", (xs[0], ys[0], tz), (xs[1], ys[1], board)),
            box("shelf_side_near", (xs[0], ys[0], board), (xs[0] + pt, ys[1], tz + height)),
            box("shelf_side_far", (xs[1] - pt, ys[0], board), (xs[1], ys[1], tz + height)),
            box("shelf_back", (xs[0] + pt, back, board), (xs[1] - pt, ys[1], top)),
            box("shelf_top", (xs[0] + pt, ys[0], top), (xs[1] - pt, ys[1], top + pt)),
        )

    def book_box(self) -> Box:
        """The book in the end-effector frame while held (centred at the TCP, axes aligned)."""
        return Box("book", tuple(self.book_size), (0.0, 0.0, 0.0))

    def to_dict(self) -> dict:
        """The constants as a JSON-able dict (tuples become lists)."""
        return json_ready(dataclasses.asdict(self))


SCENE = ShelvingScene()


# --- quaternions and rotation vectors ---------------------------------------------------------
def matrix_to_quat(R: np.ndarray) -> np.ndarray:
    """Unit quaternion ``[w, x, y, z]`` (w >= 0) of one 3x3 rotation matrix (Shepperd)."""
    R = np.asarray(R, dtype=np.float64)
    tr = np.trace(R)
    d = np.array([tr, R[0, 0], R[1, 1], R[2, 2]])
    k = int(np.argmax(d))
    if k == 0:
        w = math.sqrt(1 + tr) / 2
        q = [
            w,
            (R[2, 1] - R[1, 2]) / (4 * w),
            (R[0, 2] - R[2, 0]) / (4 * w),
            (R[1, 0] - R[0, 1]) / (4 * w),
        ]
    elif k == 1:
        x = math.sqrt(1 + 2 * R[0, 0] - tr) / 2
        q = [
            (R[2, 1] - R[1, 2]) / (4 * x),
            x,
            (R[0, 1] + R[1, 0]) / (4 * x),
            (R[0, 2] + R[2, 0]) / (4 * x),
        ]
    elif k == 2:
        y = math.sqrt(1 + 2 * R[1, 1] - tr) / 2
        q = [
            (R[0, 2] - R[2, 0]) / (4 * y),
            (R[0, 1] + R[1, 0]) / (4 * y),
            y,
            (R[1, 2] + R[2, 1]) / (4 * y),
        ]
    else:
        z = math.sqrt(1 + 2 * R[2, 2] - tr) / 2
        q = [
            (R[1, 0] - R[0, 1]) / (4 * z),
            (R[0, 2] + R[2, 0]) / (4 * z),
            (R[1, 2] + R[2, 1]) / (4 * z),
            z,
        ]
    q = np.asarray(q)
    q /= np.linalg.norm(q)
    return -q if q[0] < 0 else q


def _conj(q: np.ndarray) -> np.ndarray:
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def rotvec_from_quat(q: np.ndarray) -> np.ndarray:
    """Rotation vectors ``(..., 3)`` (rad) of unit quaternions with ``w >= 0``."""
    q = np.asarray(q, dtype=np.float64)
    v = q[..., 1:]
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2 * np.arctan2(n, q[..., :1])
    safe = np.where(n > 0, n, 1.0)
    return np.where(n > 0, v * (angle / safe), 2 * v)


def quat_from_rotvec(r: np.ndarray) -> np.ndarray:
    """Unit quaternions ``(..., 4)`` of rotation vectors ``r`` (rad); ``[1, 0, 0, 0]`` exactly
    for ``r = 0``."""
    r = np.asarray(r, dtype=np.float64)
    a = np.linalg.norm(r, axis=-1, keepdims=True)
    half = a / 2
    # sin(a/2)/a, with its series near 0.
    k = np.where(a > 1e-8, np.sin(half) / np.where(a > 0, a, 1.0), 0.5 - a * a / 48)
    return np.concatenate([np.cos(half), k * r], axis=-1)


def _slerp(q0: np.ndarray, q1: np.ndarray, t: float) -> np.ndarray:
    d = float(np.clip(q0 @ q1, -1.0, 1.0))
    if d < 0:
        q1, d = -q1, -d
    theta = math.acos(d)
    if theta < 1e-12:
        return q0.copy()
    return (math.sin((1 - t) * theta) * q0 + math.sin(t * theta) * q1) / math.sin(theta)


def _random_turn(rng: np.random.Generator, max_angle: float) -> np.ndarray:
    """A quaternion turning by a uniform angle in [0, max_angle] about a uniform axis."""
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    return quat_from_rotvec(axis * rng.uniform(0.0, max_angle))


# --- oriented-box overlap ---------------------------------------------------------------------
def boxes_overlap(
    c1: np.ndarray, R1: np.ndarray, h1: np.ndarray, c2: np.ndarray, R2: np.ndarray, h2: np.ndarray
) -> np.ndarray:
    """Whether oriented boxes overlap (separating-axis test), batched over leading axes.

    ``c``: centres ``(..., 3)``; ``R``: rotations ``(..., 3, 3)`` (columns = box axes); ``h``:
    half extents ``(..., 3)``. Returns a bool array of the broadcast batch shape; touching boxes
    count as overlapping."""
    c1, R1, h1, c2, R2, h2 = (np.asarray(a, dtype=np.float64) for a in (c1, R1, h1, c2, R2, h2))
    d = c2 - c1
    axes = [R1[..., :, i] for i in range(3)] + [R2[..., :, j] for j in range(3)]
    for i in range(3):
        for j in range(3):
            axes.append(np.cross(R1[..., :, i], R2[..., :, j]))
    separated = None
    for a in axes:
        n = np.linalg.norm(a, axis=-1)
        r1 = sum(
            h1[..., i] * np.abs(np.einsum("...k,...k->...", a, R1[..., :, i])) for i in range(3)
        )
        r2 = sum(
            h2[..., j] * np.abs(np.einsum("...k,...k->...", a, R2[..., :, j])) for j in range(3)
        )
        dist = np.abs(np.einsum("...k,...k->...", a, d))
        # Cross products of (nearly) parallel axes are no separating axis.
        sep = (n > 1e-9) & (dist > r1 + r2 + 1e-12 * n)
        separated = sep if separated is None else separated | sep
    return ~separated


def book_collisions(poses: np.ndarray, scene: ShelvingScene = SCENE, slack: float = CONTACT_SLACK):
    """For end-effector poses ``(..., 7)`` holding the book, a dict ``{box name: bool array}``
    saying where the book (shrunk by ``slack`` per side) overlaps each scene box."""
    poses = np.asarray(poses, dtype=np.float64)
    R = quat_to_matrix(poses[..., 3:])
    h = np.broadcast_to(np.asarray(scene.book_size) / 2 - slack, poses.shape[:-1] + (3,))
    out = {}
    for b in scene.boxes():
        out[b.name] = boxes_overlap(
            poses[..., :3], R, h, np.asarray(b.center), b.rotation(), np.asarray(b.size) / 2
        )
    return out


# --- generation -------------------------------------------------------------------------------
def _min_jerk(s: np.ndarray) -> np.ndarray:
    return s**3 * (10 - 15 * s + 6 * s * s)


def _draw(rng: np.random.Generator, scene: ShelvingScene) -> dict:
    goal = np.asarray(scene.goal_position, dtype=np.float64)
    return {
        "book": [
            rng.uniform(*scene.start_x),
            rng.uniform(*scene.start_y),
            rng.uniform(*scene.start_yaw),
        ],
        "lift_height": rng.uniform(0.14, 0.24),
        "lift_drift": rng.uniform(0.10, 0.30),
        "preplace": (
            goal
            + np.array(
                [rng.uniform(-0.03, 0.03), -rng.uniform(0.16, 0.22), rng.uniform(0.01, 0.04)]
            )
        ).tolist(),
        "lift_turn_fraction": rng.uniform(0.10, 0.35),
        "lift_turn": _random_turn(rng, math.radians(6.0)).tolist(),
        "preplace_turn": _random_turn(rng, math.radians(4.0)).tolist(),
        "delay": rng.uniform(0.0, 0.4),
        "duration": rng.uniform(3.0, 5.5),
        "warp": rng.uniform(0.85, 1.2),
    }


def _demo(d: dict, times: np.ndarray, scene: ShelvingScene) -> np.ndarray:
    """One demonstration ``(n_samples, 7)`` from the drawn parameters ``d``."""
    goal = scene.goal()
    qg = goal[3:]
    start = scene.start_pose(*d["book"])
    p0, p3 = start[:3], goal[:3]
    p2 = np.asarray(d["preplace"])
    p1 = p0 + np.array([0.0, 0.0, d["lift_height"]])
    p1[:2] += d["lift_drift"] * (p2[:2] - p0[:2])
    keys_p = np.stack([p0, p1, p2, p3])

    q0 = start[3:]
    q1 = quat_mul(_slerp(q0, qg, d["lift_turn_fraction"]), np.asarray(d["lift_turn"]))
    q2 = quat_mul(qg, np.asarray(d["preplace_turn"]))
    keys_q = np.stack([q0, q1, q2, qg])
    keys_q *= np.where(keys_q @ qg < 0, -1.0, 1.0)[:, None]
    # Rotation vectors in the goal's frame; the goal's is 0.
    keys_r = rotvec_from_quat(quat_mul(_conj(qg)[None], keys_q))
    keys_r[-1] = 0.0

    # Chord-length knots; unit-length end slopes: straight up off the table, +y into the shelf.
    u = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(keys_p, axis=0), axis=1))])
    path = CubicSpline(
        u, keys_p, bc_type=((1, np.array([0.0, 0.0, 1.0])), (1, np.array([0.0, 1.0, 0.0])))
    )
    turn = CubicSpline(u, keys_r, bc_type=((1, np.zeros(3)), (1, np.zeros(3))))

    tau = np.clip((times - times[0] - d["delay"]) / d["duration"], 0.0, 1.0)
    s = _min_jerk(tau ** d["warp"])
    us = u[-1] * s
    p = path(us)
    q = quat_mul(qg[None], quat_from_rotvec(turn(us)))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    x = np.concatenate([p, q], axis=-1)
    x[tau >= 1.0] = goal  # exactly at rest at the goal
    x[tau <= 0.0] = start
    return x


def generate_shelving(
    seed: int = SEED,
    n_demos: int = N_DEMOS,
    rate_hz: float = RATE_HZ,
    scene: ShelvingScene = SCENE,
) -> Dataset:
    """``n_demos`` synthesised demonstrations on ``R3xS3`` at ``rate_hz`` (see the module
    docstring), deterministic in ``seed``. Every demo ends exactly at ``scene.goal()``."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"shelving: seed must be a non-negative integer, got {seed!r}")
    if isinstance(n_demos, bool) or not isinstance(n_demos, int | np.integer) or n_demos < 1:
        raise ValueError(f"shelving: n_demos must be a positive integer, got {n_demos!r}")
    if not (isinstance(rate_hz, int | float) and 10.0 <= float(rate_hz) <= 1000.0):
        raise ValueError(f"shelving: rate_hz must be in 10..1000 Hz, got {rate_hz!r}")
    rng = np.random.default_rng(int(seed))
    n = int(round(WINDOW_S * float(rate_hz))) + 1
    times = np.arange(n) / float(rate_hz)
    demos, draws, rejected = [], [], 0
    while len(demos) < n_demos:
        d = _draw(rng, scene)
        x = _demo(d, times, scene)
        if any(np.any(hit) for hit in book_collisions(x, scene).values()):
            rejected += 1
            if rejected > 50 * n_demos:
                raise RuntimeError("shelving: the scene leaves (almost) no collision-free draw")
            continue
        demos.append(x)
        draws.append(d)
    goal = scene.goal()
    command = (
        f"snmode data generate shelving --seed {int(seed)}"
        + (f" --n-demos {int(n_demos)}" if n_demos != N_DEMOS else "")
        + (f" --rate-hz {float(rate_hz):g}" if float(rate_hz) != RATE_HZ else "")
    )
    meta = {
        "source": "synthesised demonstrations of the paper's robot experiment (place a lying "
        "book upright on a shelf); the paper's 20 human demonstrations are not public",
        "generator": "snmode_drake.datasets.shelving.generate_shelving",
        "generator_version": GENERATOR_VERSION,
        "command": command,
        "seed": int(seed),
        "n_demos": int(n_demos),
        "rate_hz": float(rate_hz),
        "units": "positions m, quaternions scalar-first [w, x, y, z]",
        "position_unit": "m",
        "frame": "Panda base frame panda_link0 (the scene's world frame), z up",
        "end_effector": "panda_hand_tcp (diagrams/panda.py): between the fingertip pads, z out "
        "of the gripper, y along the fingers' closing direction",
        "grasp": "book frame = end-effector frame (book x spine, y width, z thickness)",
        "goal": "book upright on the shelf board, hand pointing +y into the shelf",
        "reachability": "every pose checked with Drake IK within the Panda's joint limits "
        "(tests/diagrams/test_shelving_reachable.py)",
        "window_s": WINDOW_S,
        "rejected_draws": int(rejected),
        "scene": scene.to_dict(),
        # Per demo, rounded (the seed reproduces them exactly): book start (centre m, yaw rad),
        # rest before the motion and its duration (s), lift height (m).
        "book_start_xy_yaw": [[round(v, 4) for v in d["book"]] for d in draws],
        "start_delay_s": [round(d["delay"], 3) for d in draws],
        "motion_duration_s": [round(d["duration"], 3) for d in draws],
        "lift_height_m": [round(d["lift_height"], 3) for d in draws],
    }
    return Dataset(
        name=NAME,
        manifold="R3xS3",
        demos=np.stack(demos),
        times=times,
        goal=goal,
        meta=meta,
        require_common_goal=True,
        goal_atol=1e-12,
    )


def shelving(**options) -> Dataset:
    """The embedded default (`DATA_FILE`, made by `COMMAND`); with options ``seed``,
    ``n_demos`` or ``rate_hz``, a freshly generated set instead (`generate_shelving`)."""
    unknown = set(options) - {"seed", "n_demos", "rate_hz"}
    if unknown:
        raise ValueError(
            f"shelving: unknown option(s) {', '.join(sorted(unknown))} (it takes seed, n_demos, "
            "rate_hz; --root applies to robottasks9 and multi)"
        )
    if options:
        return generate_shelving(**options)
    if not DATA_FILE.is_file():
        raise FileNotFoundError(
            f"shelving: the embedded file {DATA_FILE} is missing (package data not installed?); "
            f"make it with `{COMMAND}`"
        )
    return Dataset.from_npz(DATA_FILE, require_common_goal=True, goal_atol=1e-12)


def json_ready(x):
    """Tuples and numpy values as JSON-able lists and floats (recursively)."""
    if isinstance(x, dict):
        return {k: json_ready(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [json_ready(v) for v in x]
    if isinstance(x, np.ndarray):
        return json_ready(x.tolist())
    if isinstance(x, np.floating | np.integer):
        return x.item()
    return x


def write_shelving(
    out: str | os.PathLike, *, seed: int = SEED, n_demos: int = N_DEMOS, rate_hz: float = RATE_HZ
) -> Dataset:
    """Generate demonstrations (`generate_shelving` with ``seed``, ``n_demos``, ``rate_hz``)
    and write them to ``out`` (`Dataset.save_npz`, no suffix added) atomically: a temporary
    file beside it, then a rename, so a failed write leaves nothing behind and an existing
    ``out`` is replaced only by a complete file. Returns the dataset. Raises ValueError for a
    bad option, RuntimeError where the scene leaves no collision-free draw, OSError
    (FileNotFoundError for a missing folder) where ``out`` cannot be written."""
    import tempfile

    out = Path(out)
    ds = generate_shelving(seed=seed, n_demos=n_demos, rate_hz=rate_hz)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent)
    os.close(fd)
    try:
        ds.save_npz(tmp)
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return ds
