"""`snmode_drake.datasets.preprocess`: the leading rest taken away, the paths kept, by name."""

import numpy as np
import pytest

from snmode_drake.analysis.metrics import path_distance
from snmode_drake.datasets import Dataset, load_dataset
from snmode_drake.datasets.preprocess import rest_samples, trim_rest


def _resting(waits=(0, 7, 15), n=30):
    """Demos on R2 that wait ``waits[i]`` samples at their start, then go straight to 0."""
    demos = []
    for i, w in enumerate(waits):
        start = np.array([1.0 + i, -0.5 * i])
        s = np.concatenate([np.zeros(w), np.linspace(0.0, 1.0, n - w)])
        demos.append(start * (1.0 - s)[:, None])
    return Dataset("resting", "R2", np.stack(demos), 0.01 * np.arange(n), np.zeros(2))


def test_the_wait_is_taken_away_and_the_path_kept():
    ds = _resting()
    assert list(rest_samples(ds)) == [0, 7, 15]
    tr = trim_rest(ds)
    assert tr.name == "resting+trimmed" and tr.demos.shape == ds.demos.shape
    np.testing.assert_array_equal(tr.times, ds.times)
    for i, w in enumerate((0, 7, 15)):
        np.testing.assert_array_equal(tr.demos[i, : 30 - w], ds.demos[i, w:])
        np.testing.assert_array_equal(tr.demos[i, 30 - w :], np.broadcast_to(ds.goal, (w, 2)))
    # every demo leaves its start at its second sample now
    assert list(rest_samples(tr)) == [0, 0, 0]
    step = tr.meta["preprocessing"][0]
    assert step["samples_removed"] == [0, 7, 15]
    assert step["seconds_removed"] == pytest.approx([0.0, 0.07, 0.15])
    # the same points in another order of time: no distance between the paths
    assert np.all(path_distance("R2", tr.demos, ds.demos) <= 1e-15)


def test_a_demo_that_never_moves_is_kept_and_bad_fractions_are_named():
    ds = Dataset("still", "R2", np.zeros((1, 5, 2)), np.arange(5.0), np.zeros(2))
    np.testing.assert_array_equal(trim_rest(ds).demos, ds.demos)
    for bad in (0, 1, -0.1, True):
        with pytest.raises(ValueError, match="fraction must be in"):
            trim_rest(_resting(), bad)
    assert trim_rest(_resting(), 0.05).name == "resting+trimmed(0.05)"


def test_trimmed_by_name_and_file(tmp_path):
    ds = _resting()
    f = ds.save_npz(tmp_path / "resting.npz")
    tr = load_dataset(f"{f}+trimmed")
    np.testing.assert_array_equal(tr.demos, trim_rest(ds).demos)
    assert load_dataset(f"{f}+trimmed(0.2)").meta["preprocessing"][0]["fraction"] == 0.2
    with pytest.raises(ValueError, match="needs a number"):
        load_dataset(f"{f}+trimmed(a)")
    shelving = load_dataset("shelving+trimmed")
    # the embedded demos wait 0.02-0.40 s at their start (their generator's start_delay_s)
    removed = np.array(shelving.meta["preprocessing"][0]["seconds_removed"])
    assert np.all(removed >= np.array(shelving.meta["start_delay_s"]) - 0.011)
