"""The synthesised shelving demonstrations (snmode_drake.datasets.shelving): validity, smoothness,
determinism against the embedded file, the scene, the registry and the generate command."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from snmode_drake.cli import main
from snmode_drake.datasets import SINGLES, catalog, load, names
from snmode_drake.datasets.shelving import (
    DATA_FILE,
    GENERATOR_VERSION,
    SCENE,
    WINDOW_S,
    book_collisions,
    boxes_overlap,
    generate_shelving,
    matrix_to_quat,
    quat_from_rotvec,
    rotvec_from_quat,
    write_shelving,
)
from snmode_drake.quaternion import quat_mul, quat_to_matrix

ROOT = Path(__file__).resolve().parents[2]
DT = 0.01


@pytest.fixture(scope="module")
def ds():
    return load("shelving")


def angular_speed(q):
    """Rotation rate (rad/s) between consecutive unit quaternions (..., n, 4)."""
    d = np.abs(np.einsum("...i,...i->...", q[..., 1:, :], q[..., :-1, :]))
    return 2 * np.arccos(np.clip(d, -1.0, 1.0)) / DT


# --- the embedded file ------------------------------------------------------------------------
def test_embedded_file_is_small_and_loads(ds):
    assert DATA_FILE.is_file() and DATA_FILE.stat().st_size < 1_000_000
    assert ds.name == "shelving" and ds.manifold.name == "R3xS3"
    assert ds.demos.shape == (20, int(round(WINDOW_S * 100)) + 1, 7)
    assert (SINGLES["shelving"]["n_demos"], SINGLES["shelving"]["n_samples"]) == (20, 601)
    np.testing.assert_allclose(np.diff(ds.times), DT, atol=1e-12)
    assert ds.times[0] == 0.0 and ds.duration == pytest.approx(WINDOW_S)


def test_regenerated_with_seed_0_equals_the_embedded_file(ds):
    fresh = generate_shelving(seed=0)
    np.testing.assert_allclose(fresh.demos, ds.demos, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fresh.times, ds.times, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fresh.goal, ds.goal, rtol=0, atol=1e-12)
    assert fresh.meta == ds.meta
    other = generate_shelving(seed=1)
    assert np.max(np.abs(other.demos - ds.demos)) > 0.05
    np.testing.assert_array_equal(other.goal, ds.goal)  # one shared goal whatever the seed


def test_metadata(ds):
    m = ds.meta
    assert m["command"] == "snmode data generate shelving --seed 0"
    assert m["seed"] == 0 and m["n_demos"] == 20 and m["rate_hz"] == 100.0
    assert m["generator_version"] == GENERATOR_VERSION
    assert m["position_unit"] == "m" and "[w, x, y, z]" in m["units"]
    assert "panda_link0" in m["frame"] and "panda_hand_tcp" in m["end_effector"]
    assert m["scene"] == SCENE.to_dict()
    assert m["rejected_draws"] >= 0
    for key in ("book_start_xy_yaw", "start_delay_s", "motion_duration_s", "lift_height_m"):
        assert len(m[key]) == 20, key
    json.dumps(m)
    source = (ROOT / "snmode_drake" / "datasets" / "shelving.py").read_text()
    assert (
        "snmode data generate shelving --seed 0 --out snmode_drake/datasets/data/shelving.npz"
        in (source)
    )


# --- validity ---------------------------------------------------------------------------------
def test_unit_quaternions_sign_continuous_in_the_goal_hemisphere(ds):
    q = ds.demos[..., 3:]
    assert np.max(np.abs(np.linalg.norm(q, axis=-1) - 1)) <= 1e-12
    assert np.min(np.einsum("...i,...i->...", q[:, 1:], q[:, :-1])) > 0.99
    assert np.min(q @ ds.goal[3:]) > 0


def test_every_demo_ends_exactly_at_the_goal_at_rest(ds):
    np.testing.assert_array_equal(ds.goal, SCENE.goal())
    # At least the last 0.1 s rest exactly at the goal.
    np.testing.assert_array_equal(ds.demos[:, -10:], np.broadcast_to(ds.goal, (20, 10, 7)))
    assert np.all(ds.final_goal_distances() == 0)


def test_start_at_rest_on_the_table(ds):
    x = ds.demos
    v0 = np.linalg.norm(x[:, 1, :3] - x[:, 0, :3], axis=-1) / DT
    assert np.max(v0) < 1e-3
    assert np.max(angular_speed(x[:, :2, 3:])) < 1e-2
    L, W, T = SCENE.book_size
    np.testing.assert_allclose(x[:, 0, 2], SCENE.table_top_z + T / 2, atol=1e-15)
    assert np.all((x[:, 0, 0] >= SCENE.start_x[0]) & (x[:, 0, 0] <= SCENE.start_x[1]))
    assert np.all((x[:, 0, 1] >= SCENE.start_y[0]) & (x[:, 0, 1] <= SCENE.start_y[1]))
    R = quat_to_matrix(x[:, 0, 3:])
    np.testing.assert_allclose(R[:, :, 2], np.broadcast_to([0, 0, -1.0], (20, 3)), atol=1e-12)
    yaw = np.arctan2(R[:, 1, 0], R[:, 0, 0])
    assert np.all((yaw >= SCENE.start_yaw[0] - 1e-12) & (yaw <= SCENE.start_yaw[1] + 1e-12))


def test_smooth_bounded_speeds_and_accelerations(ds):
    p = ds.demos[..., :3]
    v = np.diff(p, axis=1) / DT
    a = np.diff(v, axis=1) / DT
    j = np.diff(a, axis=1) / DT
    w = angular_speed(ds.demos[..., 3:])
    alpha = np.diff(w, axis=1) / DT
    # Measured: 0.53 m/s, 0.70 m/s^2, 1.9 rad/s, 4.4 rad/s^2.
    assert np.max(np.linalg.norm(v, axis=-1)) < 1.0
    assert np.max(np.linalg.norm(a, axis=-1)) < 2.0
    assert np.max(np.linalg.norm(j, axis=-1)) < 20.0
    assert np.max(w) < 3.0 and np.max(np.abs(alpha)) < 10.0


def test_human_like_variety(ds):
    m = ds.meta
    durations = np.array(m["motion_duration_s"])
    assert np.all((durations >= 3.0) & (durations <= 5.5)) and np.ptp(durations) > 1.0
    starts = ds.demos[:, 0, :2]
    assert np.ptp(starts[:, 0]) > 0.1 and np.ptp(starts[:, 1]) > 0.1
    yaws = np.array(m["book_start_xy_yaw"])[:, 2]
    assert np.ptp(yaws) > 0.6
    # Different paths: mid-motion samples differ by centimetres between demos.
    mid = ds.demos[:, ds.n_samples // 3, :3]
    gaps = np.linalg.norm(mid[:, None] - mid[None], axis=-1)
    assert np.min(gaps[np.triu_indices(20, 1)]) > 0.005


def test_the_book_clears_table_and_shelf(ds):
    hits = book_collisions(ds.demos)
    assert set(hits) == {b.name for b in SCENE.boxes()}
    for name, hit in hits.items():
        assert not np.any(hit), name
    # Without the contact slack the book touches the table at the start and the board at the
    # goal (it rests on them).
    exact = book_collisions(ds.demos[:, [0, -1]], slack=0.0)
    assert np.all(exact["table"][:, 0]) and np.all(exact["shelf_base"][:, 1])


# --- the scene --------------------------------------------------------------------------------
def test_goal_pose_and_scene_geometry():
    R = quat_to_matrix(SCENE.goal_quaternion())
    np.testing.assert_allclose(R[:, 0], [0, 0, 1], atol=1e-15)  # hand x up: the spine upright
    np.testing.assert_allclose(R[:, 2], [0, 1, 0], atol=1e-15)  # hand points +y into the shelf
    np.testing.assert_allclose(SCENE.goal_quaternion(), [0.5, -0.5, -0.5, -0.5], atol=1e-15)
    boxes = {b.name: b for b in SCENE.boxes()}
    assert set(boxes) == {
        "table",
        "shelf_base",
        "shelf_side_near",
        "shelf_side_far",
        "shelf_back",
        "shelf_top",
    }
    for b in boxes.values():
        assert min(b.size) > 0 and b.quat == (1.0, 0.0, 0.0, 0.0)
    L, W, T = SCENE.book_size
    assert W < 0.08  # the open fingers (8 cm apart) straddle the book's width
    gx, gy, gz = SCENE.goal_position

    def top(b):
        return b.center[2] + b.size[2] / 2

    def lo(b, k):
        return b.center[k] - b.size[k] / 2

    assert top(boxes["table"]) == SCENE.table_top_z
    assert top(boxes["shelf_base"]) == pytest.approx(gz - L / 2, abs=1e-12)  # book stands on it
    assert lo(boxes["shelf_back"], 1) == pytest.approx(gy + T / 2 + SCENE.shelf_back_gap)
    assert lo(boxes["shelf_top"], 2) > gz + L / 2 + 0.1
    near, far = boxes["shelf_side_near"], boxes["shelf_side_far"]
    assert near.center[0] + near.size[0] / 2 < gx - 0.15 and lo(far, 0) > gx + 0.15
    # The start region lies on the table, clear of the shelf.
    assert SCENE.start_y[1] < lo(boxes["shelf_base"], 1)
    assert lo(boxes["table"], 0) < SCENE.start_x[0] and SCENE.start_x[1] < 0.85


def test_boxes_overlap_cases():
    eye = np.eye(3)
    h = np.full(3, 0.5)
    assert boxes_overlap(np.zeros(3), eye, h, [0.9, 0, 0], eye, h)
    assert not boxes_overlap(np.zeros(3), eye, h, [1.1, 0, 0], eye, h)
    # A cube turned 45 deg about z reaches sqrt(2)/2 along x.
    Rz = quat_to_matrix(np.array([math.cos(math.pi / 8), 0, 0, math.sin(math.pi / 8)]))
    assert boxes_overlap(np.zeros(3), eye, h, [1.15, 0, 0], Rz, h)
    assert not boxes_overlap(np.zeros(3), eye, h, [1.25, 0, 0], Rz, h)
    # Batched.
    c = np.array([[0.9, 0, 0], [1.1, 0, 0]])
    assert boxes_overlap(np.zeros(3), eye, h, c, eye, h).tolist() == [True, False]


def test_boxes_overlap_matches_a_linear_program():
    """Random box pairs: overlap iff some point lies in both (an LP feasibility problem)."""
    from scipy.optimize import linprog

    rng = np.random.default_rng(7)
    n = 300
    q = rng.normal(size=(2, n, 4))
    R = quat_to_matrix(q / np.linalg.norm(q, axis=-1, keepdims=True))
    h = rng.uniform(0.05, 0.6, size=(2, n, 3))
    c = rng.uniform(-0.8, 0.8, size=(2, n, 3))
    got = boxes_overlap(c[0], R[0], h[0], c[1], R[1], h[1])
    for k in range(n):
        # |R^T (x - c)| <= h for both boxes, as A x <= b.
        A = np.concatenate([R[0, k].T, -R[0, k].T, R[1, k].T, -R[1, k].T])
        b = np.concatenate(
            [
                h[0, k] + R[0, k].T @ c[0, k],
                h[0, k] - R[0, k].T @ c[0, k],
                h[1, k] + R[1, k].T @ c[1, k],
                h[1, k] - R[1, k].T @ c[1, k],
            ]
        )
        lp = linprog(np.zeros(3), A_ub=A, b_ub=b, bounds=[(None, None)] * 3)
        assert got[k] == (lp.status == 0), k
    assert 0.2 < np.mean(got) < 0.8  # both outcomes well represented


def test_quaternion_helpers():
    rng = np.random.default_rng(3)
    q = rng.normal(size=(200, 4))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    q[q[:, 0] < 0] *= -1
    back = np.array([matrix_to_quat(R) for R in quat_to_matrix(q)])
    np.testing.assert_allclose(back, q, atol=1e-12)
    for R in (np.diag([1.0, -1, -1]), np.diag([-1.0, 1, -1]), np.diag([-1.0, -1, 1])):
        np.testing.assert_allclose(quat_to_matrix(matrix_to_quat(R)), R, atol=1e-15)
    np.testing.assert_allclose(quat_from_rotvec(rotvec_from_quat(q)), q, atol=1e-12)
    np.testing.assert_array_equal(quat_from_rotvec(np.zeros(3)), [1.0, 0, 0, 0])
    r = rng.normal(size=(50, 3))
    np.testing.assert_allclose(rotvec_from_quat(quat_from_rotvec(r * 0.5)), r * 0.5, atol=1e-12)
    # The goal times the identity turn is the goal, bit for bit (how demos end exactly there).
    g = SCENE.goal_quaternion()
    np.testing.assert_array_equal(quat_mul(g, quat_from_rotvec(np.zeros(3))), g)


# --- registry, command, layout ----------------------------------------------------------------
def test_registry():
    assert "shelving" in names() and names()[-1] == "shelving"
    row = {r["name"]: r for r in catalog()}["shelving"]
    assert row == {
        "name": "shelving",
        "manifold": "R3xS3",
        "n_demos": 20,
        "n_samples": 601,
        "available": True,
    }
    assert load(" Shelving ").name == "shelving"
    with pytest.raises(ValueError, match="takes no argument"):
        load("shelving:1")
    with pytest.raises(ValueError, match="--root applies to robottasks9"):
        load("shelving", root="x")
    small = load("shelving", seed=4, n_demos=3, rate_hz=50.0)
    assert small.demos.shape == (3, 301, 7) and small.meta["seed"] == 4
    assert (
        small.meta["command"] == "snmode data generate shelving --seed 4 --n-demos 3 --rate-hz 50"
    )
    with pytest.raises(ValueError, match="n_demos must be a positive integer"):
        generate_shelving(n_demos=0)


def test_generate_command(tmp_path, capsys, ds):
    out = tmp_path / "s.npz"
    assert main(["data", "generate", "shelving", "--seed", "0", "--out", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    again = type(ds).from_npz(out)
    # the same construction, to rounding: the embedded file was written on another machine,
    # and regenerating it on an AMD EPYC changed 3.6 % of the entries by at most 1.3e-15 (the
    # last bits of vectorised maths depend on the CPU's instruction set)
    np.testing.assert_allclose(again.demos, ds.demos, rtol=0, atol=1e-12)
    assert [p.name for p in tmp_path.iterdir()] == ["s.npz"]
    assert main(["data", "generate", "shelving", "--out", str(tmp_path / "missing" / "s.npz")]) == 2
    assert capsys.readouterr().err.startswith("snmode data: --out ")


def test_write_shelving(tmp_path):
    out = tmp_path / "s.npz"
    out.write_bytes(b"old")
    ds = write_shelving(out, seed=3, n_demos=2, rate_hz=20.0)
    assert ds.demos.shape == (2, 121, 7) and ds.meta["seed"] == 3
    again = type(ds).from_npz(out)
    np.testing.assert_array_equal(again.demos, ds.demos)
    assert [p.name for p in tmp_path.iterdir()] == ["s.npz"]  # replaced, no temporary file
    with pytest.raises(ValueError, match="n_demos must be a positive integer"):
        write_shelving(tmp_path / "t.npz", n_demos=0)
    with pytest.raises(FileNotFoundError):
        write_shelving(tmp_path / "missing" / "t.npz", n_demos=1)
    assert [p.name for p in tmp_path.iterdir()] == ["s.npz"]


def test_cli_show_and_plot(tmp_path, capsys):
    assert main(["data", "show", "shelving", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["n_demos"] == 20 and s["components"][0]["max_final_goal_distance"] == 0
    out = tmp_path / "shelving.png"
    assert main(["data", "plot", "shelving", "--out", str(out)]) == 0
    assert out.stat().st_size > 10_000


def test_shelving_imports_neither_drake_nor_torch():
    code = (
        "import sys; import snmode_drake.datasets.shelving; "
        "print(sorted(m for m in ('pydrake', 'torch') if m in sys.modules))"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"
