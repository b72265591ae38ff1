"""The paper's improved Riemannian LASA (`snmode_drake.datasets.rlasa2`): valid points, demos
ending exactly at the goal, determinism, the metadata, and pinned coverage figures (max
geodesic distance to the goal over the 4 demos)."""

import functools

import numpy as np
import pytest

from snmode_drake.datasets import FAMILIES, SHAPES, load, rlasa2_s3, rlasa2_spd
from snmode_drake.manifolds import get_manifold

# Max distance to the goal (rad on S3, affine-invariant on SPD2) with the default settings.
S3_COVERAGE = {
    "GShape": 3.041806945,
    "NShape": 3.062833405,
    "WShape": 2.934208394,
    "BendedLine": 3.095329910,
    "Multi_Models_4": 2.530789382,
}
LEGIBLE_GSHAPE = 1.411465218  # max distance to the goal of rlasa2-s3:GShape:legible
SPD_COVERAGE = {
    "CShape": 2.742232903,
    "Sshape": 2.757021140,
    "Zshape": 2.874847405,
    "Leaf_1": 2.004775908,
    "Multi_Models_3": 1.802990003,
}


@functools.cache
def _load(name):
    return load(name)


def _check_valid(ds):
    if ds.manifold.name == "S3":
        assert np.max(np.abs(np.linalg.norm(ds.demos, axis=-1) - 1.0)) <= 1e-12
        np.testing.assert_array_equal(ds.goal, [1.0, 0.0, 0.0, 0.0])
    else:
        assert np.array_equal(ds.demos, np.swapaxes(ds.demos, -1, -2))
        assert np.min(np.linalg.eigvalsh(ds.demos)) > 0
        np.testing.assert_array_equal(ds.goal, 100.0 * np.eye(2))
    get_manifold(ds.manifold).check_point(ds.demos, ds.name, atol=1e-12)
    assert ds.demos.shape[:2] == (4, 1000)
    np.testing.assert_allclose(ds.times, 0.003 * np.arange(1000))
    for i in range(4):
        np.testing.assert_array_equal(ds.demos[i, -1], ds.goal)
    assert np.all(ds.final_goal_distances() <= 1e-12)


@pytest.mark.parametrize("shape", sorted(S3_COVERAGE))
def test_s3_valid_and_coverage(shape):
    ds = _load(f"rlasa2-s3:{shape}")
    assert ds.name == f"rlasa2-s3:{shape}"
    _check_valid(ds)
    assert float(np.max(ds.goal_distances())) == pytest.approx(S3_COVERAGE[shape], abs=1e-6)
    c = ds.meta["construction"]
    assert (c["preset"], c["gain"], c["tangent_scale"], c["frame"]) == (
        "literal",
        20.0,
        0.01,
        "body",
    )
    assert (c["solver"], c["method"], c["substeps"]) == ("dc", "rk4", 1)


@pytest.mark.parametrize("shape", sorted(SPD_COVERAGE))
def test_spd_valid_and_coverage(shape):
    ds = _load(f"rlasa2-spd:{shape}")
    _check_valid(ds)
    assert float(np.max(ds.goal_distances())) == pytest.approx(SPD_COVERAGE[shape], abs=1e-6)
    c = ds.meta["construction"]
    assert (c["preset"], c["gain"], c["tangent_scale"], c["frame"]) == (
        "default",
        20.0,
        0.002,
        "body",
    )


def test_deterministic():
    a = _load("rlasa2-s3:GShape")
    b = rlasa2_s3("gshape")  # a fresh computation, case-insensitive name
    assert b.name == a.name
    np.testing.assert_array_equal(a.demos, b.demos)
    assert a.meta == b.meta


def test_far_beyond_the_original():
    """The integrated shapes reach far past the original R-LASA's <= 0.78."""
    orig = load("rlasa-s3:NShape")
    assert (
        np.max(orig.goal_distances())
        < 0.79
        < 2.5
        < np.max(_load("rlasa2-s3:NShape").goal_distances())
    )


def test_registry_and_options():
    assert (
        FAMILIES["rlasa2-s3"]["manifold"] == "S3" and FAMILIES["rlasa2-spd"]["manifold"] == "SPD2"
    )
    assert FAMILIES["rlasa2-s3"]["args"] == list(SHAPES)
    with pytest.raises(ValueError, match="preset"):
        load("rlasa2-spd:CShape", preset="paper")
    with pytest.raises(ValueError, match="preset"):
        rlasa2_s3("CShape", preset="default")
    with pytest.raises(ValueError, match="frame"):
        load("rlasa2-spd:CShape", frame="world")
    with pytest.raises(ValueError, match="frame"):
        rlasa2_s3("CShape", frame="space")
    with pytest.raises(ValueError, match="gain"):
        rlasa2_s3("CShape", gain=0)
    with pytest.raises(ValueError, match="tangent_scale"):
        rlasa2_spd("CShape", tangent_scale=float("nan"))
    with pytest.raises(ValueError, match="substeps"):
        rlasa2_spd("CShape", substeps=0)
    with pytest.raises(ValueError, match="unknown shape"):
        load("rlasa2-s3:Circle")


def test_legible_preset_by_name():
    ds = load("rlasa2-s3:GShape:legible")
    assert ds.name == "rlasa2-s3:GShape:legible"
    _check_valid(ds)
    c = ds.meta["construction"]
    assert (c["preset"], c["gain"], c["tangent_scale"]) == ("legible", 20.0, 0.001)
    # a tenth of the literal tangent scale: far beyond the original (0.38 rad), no winding
    assert float(np.max(ds.goal_distances())) == pytest.approx(LEGIBLE_GSHAPE, abs=1e-6)
    path = ds.manifold.dist(ds.demos[:, :-1], ds.demos[:, 1:]).sum(axis=1)
    assert np.all(path < 4.0)
    assert load("rlasa2-spd:CShape:literal").name == "rlasa2-spd:CShape:literal"
    with pytest.raises(ValueError, match="preset"):
        load("rlasa2-s3:GShape:paper")


def test_tangent_scale_by_name_round_trips():
    """``:scale=X`` names the coverage curve's datasets; the name a dataset carries loads it
    again (model files record it), and the literal scale is named as the literal set."""
    ds = load("rlasa2-s3:GShape:scale=0.002")
    assert ds.name == "rlasa2-s3:GShape:scale=0.002"
    assert ds.meta["construction"]["tangent_scale"] == 0.002
    _check_valid(ds)
    # the GMM baseline's coverage file gives 1.254 for this set's mean distance to the goal
    assert float(np.mean(ds.goal_distances())) == pytest.approx(1.254, abs=5e-4)
    np.testing.assert_array_equal(load(ds.name).demos, ds.demos)
    assert rlasa2_s3("GShape", tangent_scale=0.001).name == "rlasa2-s3:GShape:legible"
    assert load("rlasa2-spd:Leaf_1:scale=0.002").name == "rlasa2-spd:Leaf_1"
    assert load("rlasa2-s3:GShape:legible", tangent_scale=0.01).name == "rlasa2-s3:GShape"
    for bad, match in [
        ("rlasa2-s3:GShape:scale=abc", "scale must be a number"),
        ("rlasa2-s3:GShape:scale=0", "tangent_scale must be positive"),
        ("rlasa2-s3:GShape:gain=3", "unknown option 'gain'"),
    ]:
        with pytest.raises(ValueError, match=match):
            load(bad)
    with pytest.raises(ValueError, match="tangent_scale given both"):
        load("rlasa2-s3:GShape:scale=0.002", tangent_scale=0.003)


def test_ambient_spd_preset():
    """The chart coordinates at S^3's scale read as an ambient tangent at 100 I: whitened
    scale 1e-4, a hundredth of the literal preset's; the five shapes of the paper's table stay
    within 0.09-0.15 of the goal (all five: test_all_shapes_coverage)."""
    ds = load("rlasa2-spd:CShape:ambient")
    assert ds.name == "rlasa2-spd:CShape:ambient"
    _check_valid(ds)
    c = ds.meta["construction"]
    assert (c["preset"], c["gain"], c["tangent_scale"]) == ("ambient", 20.0, 1e-4)
    assert float(np.max(ds.goal_distances())) == pytest.approx(0.138137, abs=1e-6)
    lit = rlasa2_spd("CShape", preset="literal").meta["construction"]["tangent_scale"]
    assert c["tangent_scale"] == pytest.approx(lit / 100.0, rel=1e-12)


@pytest.mark.slow
def test_all_shapes_coverage():
    """All 30 shapes (about 2 minutes): S3 literal 2.53-3.11 rad, gain 1 0.40-0.74 rad, legible
    0.80-1.43 rad; SPD
    default 1.39-3.09, literal preset 6.6-14.1; ambient 0.09-0.15 for the table's five."""
    for shape in SHAPES:
        d = np.max(load(f"rlasa2-s3:{shape}").goal_distances())
        assert 2.4 <= d <= 3.15, (shape, d)
        d1 = np.max(rlasa2_s3(shape, gain=1).goal_distances())
        assert 0.39 <= d1 <= 0.75, (shape, d1)
        d = np.max(load(f"rlasa2-s3:{shape}:legible").goal_distances())
        assert 0.80 <= d <= 1.44, (shape, d)
        ds = load(f"rlasa2-spd:{shape}")
        _check_valid(ds)
        d = np.max(ds.goal_distances())
        assert 1.35 <= d <= 3.1, (shape, d)
        lit = rlasa2_spd(shape, preset="literal")
        _check_valid(lit)
        d = np.max(lit.goal_distances())
        assert 6.5 <= d <= 14.2, (shape, d)
    for shape in SPD_COVERAGE:  # the five shapes of the paper's table, ambient preset
        d = np.max(load(f"rlasa2-spd:{shape}:ambient").goal_distances())
        assert 0.09 <= d <= 0.15, (shape, d)
