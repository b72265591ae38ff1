"""`Dataset`: validation errors, summary, npz and CSV round trips, quaternion sign continuity."""

import json

import numpy as np
import pytest

from snmode_drake.datasets import Dataset, csv_columns, sign_continuous
from snmode_drake.manifolds import get_manifold


def quat_demos(n_demos=3, n_samples=20, seed=0):
    """Unit quaternions along smooth paths that end at the identity."""
    rng = np.random.default_rng(seed)
    s = np.linspace(1.0, 0.0, n_samples)[None, :, None]
    v = rng.normal(size=(n_demos, 1, 3)) * 0.8 * s
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    q = np.concatenate([np.cos(n), np.sinc(n / np.pi) * v], axis=-1)
    return q


def pose_demos(n_demos=3, n_samples=20, seed=0):
    rng = np.random.default_rng(seed)
    s = np.linspace(1.0, 0.0, n_samples)[None, :, None]
    p = rng.normal(size=(n_demos, 1, 3)) * s + np.array([0.4, 0.0, 0.3])
    return np.concatenate([p, quat_demos(n_demos, n_samples, seed + 1)], axis=-1)


def make(**changes):
    q = quat_demos()
    args = dict(
        name="test:s3",
        manifold="S3",
        demos=q,
        times=np.linspace(0.0, 1.0, q.shape[1]),
        goal=np.array([1.0, 0.0, 0.0, 0.0]),
        meta={"source": "test"},
    )
    args.update(changes)
    return Dataset(**args)


# --- construction and validation --------------------------------------------------------------
def test_valid_dataset_is_read_only_float64():
    ds = make(demos=quat_demos().astype(np.float32).astype(np.float64).tolist())
    assert ds.demos.dtype == np.float64 and ds.demos.shape == (3, 20, 4)
    assert ds.manifold == get_manifold("S3")
    assert (ds.n_demos, ds.n_samples) == (3, 20)
    with pytest.raises(ValueError):
        ds.demos[0, 0, 0] = 2.0
    with pytest.raises(AttributeError):
        ds.name = "other"


def test_dataset_copies_its_inputs():
    q = quat_demos()
    ds = make(demos=q)
    q[0, 0] = [0.0, 1.0, 0.0, 0.0]
    assert not np.array_equal(ds.demos[0, 0], q[0, 0])


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"demos": [quat_demos()[0], quat_demos()[1][:10]]}, "ragged"),
        ({"demos": quat_demos()[0]}, "demos must have shape"),
        ({"demos": quat_demos()[..., :3]}, "demos must have shape"),
        ({"demos": quat_demos()[:, :1]}, "at least 2 samples"),
        ({"demos": np.where(np.arange(4) == 2, np.nan, quat_demos())}, "non-finite"),
        ({"demos": quat_demos() * 1.01}, "not a point of S3"),
        ({"times": np.linspace(0, 1, 19)}, "times must have shape (20,)"),
        ({"times": np.r_[np.linspace(0, 1, 19), 0.5]}, "strictly increasing"),
        ({"times": np.r_[np.linspace(0, 1, 19), np.inf]}, "non-finite"),
        ({"goal": np.array([1.0, 0.0, 0.0])}, "goal must be one point"),
        ({"goal": np.array([2.0, 0.0, 0.0, 0.0])}, "goal: not a point of S3"),
        ({"goal": np.array([np.nan, 0.0, 0.0, 0.0])}, "goal contains non-finite"),
        ({"meta": {"x": object()}}, "JSON"),
        ({"meta": [1, 2]}, "meta must be a dict"),
        ({"manifold": "Q7"}, "unknown manifold"),
        ({"name": ""}, "name must be"),
    ],
)
def test_validation_errors_name_the_problem(changes, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        make(**changes)


def test_off_manifold_error_names_demo_and_sample():
    q = quat_demos()
    q[2, 7] *= 1.5
    with pytest.raises(ValueError, match="demo 2, sample 7"):
        make(demos=q)


def test_off_manifold_in_a_product_names_component():
    x = pose_demos()
    x[1, 3, 3:] *= 2.0
    with pytest.raises(ValueError, match=r"demo 1, sample 3.*S3"):
        Dataset("t", "R3xS3", x, np.arange(20.0), x[0, -1])


def test_spd_points_checked():
    S = np.broadcast_to(np.diag([2.0, 1.0]), (2, 5, 2, 2)).copy()
    Dataset("spd", "SPD2", S, np.arange(5.0), np.eye(2))
    S[1, 2] = [[1.0, 0.0], [0.0, -1.0]]
    with pytest.raises(ValueError, match="demo 1, sample 2.*SPD2"):
        Dataset("spd", "SPD2", S, np.arange(5.0), np.eye(2))


def test_require_common_goal_names_demo_and_distance():
    q = quat_demos()
    make(require_common_goal=True)  # the demos end at the identity
    q[1, -1] = [np.cos(0.1), np.sin(0.1), 0.0, 0.0]
    with pytest.raises(ValueError, match=r"demo 1 ends 0\.1 from the goal"):
        make(demos=q, require_common_goal=True)
    make(demos=q, require_common_goal=True, goal_atol=0.2)
    make(demos=q)  # not required by default


def test_summary_figures():
    ds = make()
    s = ds.summary()
    assert s["name"] == "test:s3" and s["manifold"] == "S3"
    assert (s["n_demos"], s["n_samples"]) == (3, 20)
    assert s["duration"] == pytest.approx(1.0)
    d = np.arccos(np.clip(ds.demos[..., 0], -1, 1))  # distance to the identity on S3
    assert s["max_goal_distance"] == pytest.approx(d.max(), abs=1e-9)
    assert s["mean_goal_distance"] == pytest.approx(d.mean(), abs=1e-9)
    assert s["max_final_goal_distance"] == pytest.approx(0.0, abs=1e-9)
    q = ds.demos
    steps = np.arccos(np.clip(np.sum(q[:, 1:] * q[:, :-1], axis=-1), -1, 1))
    np.testing.assert_allclose(ds.path_lengths(), steps.sum(axis=1), atol=1e-9)
    assert s["mean_path_length"] == pytest.approx(steps.sum(axis=1).mean(), abs=1e-9)
    assert s["max_path_length"] == pytest.approx(steps.sum(axis=1).max(), abs=1e-9)
    assert s["max_path_length"] >= s["max_goal_distance"]  # a path is at least that long
    assert s["meta"] == {"source": "test"}
    json.dumps(s)


def test_summary_of_product_lists_components():
    x = pose_demos()
    s = Dataset("t", "R3xS3", x, np.arange(20.0), x[0, -1]).summary()
    assert [c["component"] for c in s["components"]] == ["R3", "S3"]


# --- npz ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("spec", ["S3", "R3xS3", "SPD2"])
def test_npz_round_trip(tmp_path, spec):
    if spec == "S3":
        ds = make(meta={"source": "test", "nested": {"a": [1, 2.5]}})
    elif spec == "R3xS3":
        x = pose_demos()
        ds = Dataset("pose", spec, x, np.arange(20.0) * 0.1, x[0, -1], {"units": "m"})
    else:
        S = np.broadcast_to(np.diag([2.0, 1.0]), (2, 5, 2, 2))
        ds = Dataset("spd", spec, S, np.arange(5.0), np.eye(2))
    path = ds.save_npz(tmp_path / "d.data")  # no suffix is added
    assert path == tmp_path / "d.data" and path.is_file()
    back = Dataset.from_npz(path)
    assert back.name == ds.name and back.manifold == ds.manifold and back.meta == ds.meta
    for a in ("demos", "times", "goal"):
        np.testing.assert_array_equal(getattr(back, a), getattr(ds, a))
    with np.load(path, allow_pickle=False) as z:
        assert sorted(z.files) == ["demos", "goal", "meta", "times"]
        header = json.loads(str(z["meta"]))
    assert header["format"] == "snmode-dataset" and header["format_version"] == 1


def test_npz_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such file"):
        Dataset.from_npz(tmp_path / "missing.npz")
    bad = tmp_path / "bad.npz"
    bad.write_text("not a zip")
    with pytest.raises(ValueError, match="not a readable .npz"):
        Dataset.from_npz(bad)
    part = tmp_path / "part.npz"
    np.savez(part, demos=quat_demos(), times=np.arange(20.0))
    with pytest.raises(ValueError, match="missing array"):
        Dataset.from_npz(part)
    other = tmp_path / "other.npz"
    np.savez(other, demos=quat_demos(), times=np.arange(20.0), goal=np.eye(4)[0], meta="{}")
    with pytest.raises(ValueError, match="not an snmode dataset"):
        Dataset.from_npz(other)
    ds = make()
    path = ds.save_npz(tmp_path / "v.npz")
    with np.load(path) as z:
        header = json.loads(str(z["meta"]))
        arrays = {k: z[k] for k in ("demos", "times", "goal")}
    header["format_version"] = 99
    np.savez(path, meta=json.dumps(header), **arrays)
    with pytest.raises(ValueError, match="format_version 99"):
        Dataset.from_npz(path)
    # A file whose content fails validation fails like the constructor.
    header["format_version"] = 1
    arrays["demos"] = arrays["demos"] * 2.0
    np.savez(path, meta=json.dumps(header), **arrays)
    with pytest.raises(ValueError, match="not a point of S3"):
        Dataset.from_npz(path)


# --- csv ----------------------------------------------------------------------------------------
def test_csv_columns():
    assert csv_columns("R3xS3") == ["px", "py", "pz", "qw", "qx", "qy", "qz"]
    assert csv_columns("R2") == ["x", "y"]
    assert csv_columns("SPD2") == ["a11", "a12", "a21", "a22"]
    cols = csv_columns("(R3xS3)^2")
    assert cols[:3] == ["px_1", "py_1", "pz_1"] and cols[7:10] == ["px_2", "py_2", "pz_2"]


@pytest.mark.parametrize("spec", ["R3xS3", "S3", "SPD2", "(R3xS3)^2"])
def test_csv_round_trip(tmp_path, spec):
    if spec == "S3":
        ds = make()
    elif spec == "SPD2":
        S = np.broadcast_to(np.diag([2.0, 1.0]), (2, 5, 2, 2)).copy()
        S[:, :, 0, 1] = S[:, :, 1, 0] = 0.3
        ds = Dataset("spd", spec, S, np.arange(5.0), S[0, -1])
    else:
        x = pose_demos()
        if spec != "R3xS3":
            x = np.concatenate([x, pose_demos(seed=5)], axis=-1)
        ds = Dataset("pose", spec, x, np.arange(20.0) * 0.1, x[0, -1])
    path = ds.to_csv(tmp_path / "demos.csv")
    header = path.read_text().splitlines()[0]
    assert header == ",".join(["demo", "t", *csv_columns(spec)])
    back = Dataset.from_csv(path, manifold=spec, require_common_goal=spec != "(R3xS3)^2")
    np.testing.assert_allclose(back.demos, ds.demos, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(back.times, ds.times)
    np.testing.assert_allclose(back.goal, ds.demos[0, -1], atol=1e-15)
    assert back.name == "csv:demos" and back.meta["sign_flips"] == 0
    assert back.meta["demo_ids"] == [str(i) for i in range(ds.n_demos)]


def write_csv(path, rows, header="demo,t,px,py,pz,qw,qx,qy,qz"):
    path.write_text(header + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")
    return path


def pose_rows(n_demos=2, n_samples=4):
    rows = []
    for d in range(n_demos):
        for j in range(n_samples):
            rows.append([f"d{d}", 0.5 * j, 0.1 * j, 0.2, 0.3 - 0.01 * d, 1.0, 0.0, 0.0, 0.0])
    return rows


def test_csv_sign_continuity_and_goal(tmp_path):
    rows = pose_rows()
    a = 0.3
    rows[1][5:] = [np.cos(a), np.sin(a), 0.0, 0.0]
    rows[2][5:] = [-np.cos(a), -np.sin(a), 0.0, 0.0]  # flipped sign: same rotation
    rows[3][5:] = [-1.0, 0.0, 0.0, 0.0]
    ds = Dataset.from_csv(write_csv(tmp_path / "a.csv", rows), "R3xS3", units="m")
    q = ds.demos[0, :, 3:]
    assert np.all(np.einsum("ij,ij->i", q[1:], q[:-1]) > 0)
    np.testing.assert_allclose(q[2], [np.cos(a), np.sin(a), 0, 0])
    assert ds.meta["sign_flips"] == 2 and ds.meta["units"] == "m"
    np.testing.assert_allclose(ds.goal, [0.3, 0.2, 0.3, 1.0, 0.0, 0.0, 0.0])  # demo 0's last
    goal = [0.3, 0.2, 0.29, 1.0, 0.0, 0.0, 0.0]
    ds = Dataset.from_csv(tmp_path / "a.csv", "R3xS3", goal=goal, name="mine")
    assert ds.name == "mine" and ds.meta["goal"] == "given"
    np.testing.assert_allclose(ds.goal, goal)
    with pytest.raises(ValueError, match=r"demo 0 ends 0\.01 from the goal"):
        Dataset.from_csv(tmp_path / "a.csv", "R3xS3", goal=goal, require_common_goal=True)


def test_csv_small_norm_errors_are_normalised(tmp_path):
    rows = pose_rows()
    rows[1][5] = 1.0 + 5e-7
    ds = Dataset.from_csv(write_csv(tmp_path / "n.csv", rows), "R3xS3")
    assert abs(np.linalg.norm(ds.demos[0, 1, 3:]) - 1.0) < 1e-15


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda r: r.pop(), "ragged demos"),
        (lambda r: r[5].__setitem__(5, 1.01), r"line 7 \(demo 'd1'\).*not a unit vector"),
        (lambda r: r[2].__setitem__(1, 0.0), r"line 4 \(demo 'd0'\).*times must increase"),
        (lambda r: r[4].__setitem__(1, 0.25), "share one time grid"),
        (lambda r: r[1].__setitem__(3, "abc"), "line 3 has a non-numeric value"),
        (lambda r: r[1].__setitem__(3, "nan"), "line 3 has a non-finite value"),
        (lambda r: r[1].pop(), "line 3 has 8 fields, expected 9"),
        (lambda r: r.append(list(r[0])), "not contiguous"),
        (lambda r: r[0].__setitem__(0, " "), "empty demo id"),
    ],
)
def test_csv_errors(tmp_path, edit, message):
    rows = pose_rows()
    edit(rows)
    with pytest.raises(ValueError, match=message):
        Dataset.from_csv(write_csv(tmp_path / "e.csv", rows), "R3xS3")


def test_csv_header_and_file_errors(tmp_path):
    rows = pose_rows()
    p = write_csv(tmp_path / "h.csv", rows, header="demo,t,px,py,pz,qx,qy,qz,qw")
    with pytest.raises(ValueError, match="expected 'demo,t,px,py,pz,qw,qx,qy,qz'"):
        Dataset.from_csv(p, "R3xS3")
    p = write_csv(tmp_path / "upper.csv", rows, header="Demo,T,PX,PY,PZ,QW,QX,QY,QZ")
    Dataset.from_csv(p, "R3xS3")  # names are case-insensitive
    (tmp_path / "empty.csv").write_text("")
    with pytest.raises(ValueError, match="empty file"):
        Dataset.from_csv(tmp_path / "empty.csv", "R3xS3")
    (tmp_path / "head.csv").write_text("demo,t,px,py,pz,qw,qx,qy,qz\n")
    with pytest.raises(ValueError, match="no data rows"):
        Dataset.from_csv(tmp_path / "head.csv", "R3xS3")
    with pytest.raises(FileNotFoundError, match="no such file"):
        Dataset.from_csv(tmp_path / "missing.csv", "R3xS3")


def test_csv_spd_off_manifold_names_line(tmp_path):
    rows = [[0, t, 1.0, 0.0, 0.0, 1.0] for t in range(3)] + [[1, t, 1, 0, 0, 1] for t in range(3)]
    rows[4] = [1, 1, 1.0, 0.5, 0.0, 1.0]
    p = write_csv(tmp_path / "s.csv", rows, header="demo,t,a11,a12,a21,a22")
    with pytest.raises(ValueError, match=r"demo 1, sample 1 \(line 6\)"):
        Dataset.from_csv(p, "SPD2")


# --- sign continuity ----------------------------------------------------------------------------
def test_sign_continuous():
    q = quat_demos(2, 50)
    flip = np.random.default_rng(3).random((2, 50)) < 0.4
    flip[:, 0] = False
    noisy = np.where(flip[..., None], -q, q)
    fixed, n = sign_continuous(noisy)
    np.testing.assert_array_equal(fixed, q)
    assert n == int(flip.sum())
    fixed, n = sign_continuous(-q)  # sample 0 keeps its sign
    np.testing.assert_array_equal(fixed, -q)
    assert n == 0
