"""RoboTasks9 on R3xS3 (metres) and the multi-manipulator sets on (R3xS3)^k, from
../shared/data/robottasks9."""

import numpy as np
import pytest
from shared_data import ROBOTTASKS9 as ROOT
from shared_data import needs_robottasks

from snmode_drake.datasets import TASKS, load, multi, robottasks9
from snmode_drake.datasets.robottasks import ENV_VAR, positions_to_paper_units, task_order
from snmode_drake.manifolds import get_manifold

pytestmark = needs_robottasks


def test_task_order_from_file():
    order, source = task_order(ROOT)
    assert order == list(TASKS)
    assert source.endswith("robottasks_pos_ori_sequence_all.txt")


@pytest.mark.parametrize("task", TASKS)
def test_robottasks9_task(task):
    ds = robottasks9(task, ROOT)
    raw = np.load(ROOT / f"{task}.npy")
    assert ds.name == f"robottasks9:{task}" and ds.manifold.name == "R3xS3"
    assert ds.demos.shape == (9, 1000, 7)
    p, q = ds.demos[..., :3], ds.demos[..., 3:]
    # Metres: the source's cm / 100; |p| between ~0.05 and ~0.72 m.
    np.testing.assert_allclose(p, raw[..., :3] / 100.0, rtol=0, atol=1e-15)
    assert 0.3 < np.max(np.abs(p)) < 0.75 and np.max(np.linalg.norm(p, axis=-1)) < 1.2
    assert ds.meta["position_unit"] == "m" and ds.meta["source_position_unit"] == "cm"
    assert ds.meta["to_paper_units"] == 100.0
    # Unit quaternions, the same rotations as the source, sign-continuous, goal hemisphere.
    assert np.max(np.abs(np.linalg.norm(q, axis=-1) - 1.0)) < 1e-12
    assert np.min(np.abs(np.einsum("dti,dti->dt", q, raw[..., 3:]))) > 1 - 1e-12
    assert np.min(np.einsum("dti,dti->dt", q[:, 1:], q[:, :-1])) >= 0.99
    q_goal = ds.goal[3:]
    assert abs(np.linalg.norm(q_goal) - 1.0) < 1e-12
    assert np.all(q[:, -1] @ q_goal > 0)
    # Goal: the common final position; the mean final orientation.
    np.testing.assert_allclose(ds.goal[:3], p[0, -1], atol=1e-12)
    assert ds.meta["max_final_position_offset_m"] < 1e-12
    off = ds.meta["final_orientation_offsets_rad"]
    assert len(off) == 9
    np.testing.assert_allclose(off, np.arccos(np.clip(q[:, -1] @ q_goal, -1, 1)), atol=1e-12)
    assert 0 < ds.meta["max_final_orientation_offset_rad"] < 0.2
    s3 = ds.summary()["components"][1]
    assert s3["max_final_goal_distance"] == pytest.approx(max(off), abs=1e-9)
    np.testing.assert_allclose(ds.times, np.linspace(0, 1000, 1000) / 60)


def test_paper_units():
    ds = robottasks9("openbox", ROOT)
    back = positions_to_paper_units(ds.demos)
    np.testing.assert_allclose(back[..., :3], np.load(ROOT / "openbox.npy")[..., :3], atol=1e-12)
    np.testing.assert_array_equal(back[..., 3:], ds.demos[..., 3:])


def test_quaternions_flipped_in_the_file_are_fixed(tmp_path):
    raw = np.load(ROOT / "scoop.npy")
    raw[2, 500:, 3:] *= -1.0  # a sign jump along demo 2
    raw[4, :, 3:] *= -1.0  # demo 4 wholly in the other hemisphere
    np.save(tmp_path / "scoop.npy", raw)
    ds = robottasks9("scoop", tmp_path)
    ref = robottasks9("scoop", ROOT)
    np.testing.assert_allclose(ds.demos, ref.demos, atol=1e-15)
    np.testing.assert_allclose(ds.goal, ref.goal, atol=1e-15)
    assert (
        ds.meta["sign_flips_along_demos"] == 500
        and ds.meta["demos_negated_to_goal_hemisphere"] == 1
    )


def test_root_from_environment_and_errors(monkeypatch, tmp_path):
    with pytest.raises(ValueError, match="SNMODE_ROBOTTASKS9"):
        robottasks9("openbox")
    monkeypatch.setenv(ENV_VAR, str(ROOT))
    assert robottasks9("openbox").demos.shape == (9, 1000, 7)
    with pytest.raises(ValueError, match="does not exist"):
        robottasks9("openbox", tmp_path / "nowhere")
    with pytest.raises(FileNotFoundError, match="openbox.npy not found"):
        robottasks9("openbox", tmp_path)
    with pytest.raises(ValueError, match="did you mean pouring"):
        robottasks9("pourin", ROOT)


@pytest.mark.parametrize("k, dim", [(2, 12), (3, 18), (9, 54)])
def test_multi(k, dim):
    ds = multi(k, ROOT)
    assert ds.name == f"multi:{k}" and ds.manifold == get_manifold(f"(R3xS3)^{k}")
    assert ds.manifold.dim == dim and ds.demos.shape == (9, 1000, 7 * k)
    assert ds.meta["tasks"] == list(TASKS[:k])
    for j, task in enumerate(TASKS[:k]):
        one = robottasks9(task, ROOT)
        np.testing.assert_array_equal(ds.demos[..., 7 * j : 7 * j + 7], one.demos)
        np.testing.assert_array_equal(ds.goal[7 * j : 7 * j + 7], one.goal)
    assert ds.meta["max_final_orientation_offset_rad"] < 0.25
    assert len(ds.summary()["components"]) == 2 * k


def test_multi_errors_and_order_fallback(tmp_path):
    for k in (1, 10, 2.5, True):
        with pytest.raises(ValueError, match="2..9"):
            multi(k, ROOT)
    with pytest.raises(ValueError, match="2..9"):
        load("multi:x", root=ROOT)
    for t in TASKS[:2]:
        (tmp_path / f"{t}.npy").write_bytes((ROOT / f"{t}.npy").read_bytes())
    ds = multi(2, tmp_path)  # no order file: the built-in copy of the order
    assert "built-in" in ds.meta["task_order_source"]
    (tmp_path / "robottasks_pos_ori_sequence_all.txt").write_text("bottle2shelf.npy\nopenbox.npy\n")
    assert multi(2, tmp_path).meta["tasks"] == ["bottle2shelf", "openbox"]
    with pytest.raises(ValueError, match="fewer than k = 3"):
        multi(3, tmp_path)


def test_load_by_name():
    assert load("robottasks9:wineglass", root=ROOT).name == "robottasks9:wineglass"
    assert load("multi:2", root=ROOT).manifold.name == "(R3xS3)^2"
