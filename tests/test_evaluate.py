"""snmode_drake.analysis.evaluate called as a library: the dataset an evaluation uses and its result
(the command around it, ``snmode eval``, is tested in tests/training/test_train_command.py)."""

import copy
from pathlib import Path

import numpy as np
import pytest

import snmode_drake
from snmode_drake.analysis.evaluate import eval_dataset, evaluate, evaluate_model_file
from snmode_drake.runtime import load_model
from snmode_drake.runtime.modelfile import read_model_file, write_model_file

MODEL = Path(snmode_drake.__file__).parent / "models" / "shelving.npz"


@pytest.fixture(scope="module")
def variant(tmp_path_factory):
    """A copy of the embedded model with its provenance's dataset set (None: removed) and,
    with ``demos=False``, without the demos it holds."""
    content = read_model_file(MODEL)
    folder = tmp_path_factory.mktemp("models")

    def make(name, dataset, demos=True):
        meta = copy.deepcopy(content.meta)
        meta["provenance"].pop("dataset")
        if dataset is not None:
            meta["provenance"]["dataset"] = dataset
        arrays = {
            k: v for k, v in content.arrays.items() if demos or k not in ("demos", "demo_times")
        }
        return str(write_model_file(folder / name, meta, arrays))

    return make


def test_evaluate_model_file_on_the_recorded_dataset():
    result = evaluate_model_file(MODEL, stride=50)
    report = result.report
    assert report["model"] == str(MODEL) and report["dataset"] == "shelving"
    assert (report["solver"], report["method"], report["stride"]) == ("exp", "euler", 50)
    assert not result.data.from_model_file and result.data.load_error is None
    assert report["samples"] == len(result.reproduction.times)
    assert report["rmse"] == result.reproduction.rmse and report["rmse_flow"] == result.flow.rmse
    assert len(report["rmse_per_demo"]) == result.data.dataset.n_demos == 20
    assert report["rmse_relative"] == pytest.approx(report["rmse"] / report["mean_goal_distance"])


def test_eval_dataset_falls_back_to_the_model_files_demos(variant):
    model = load_model(variant("gone.npz", "/nowhere/mine.npz"))
    data = eval_dataset(model)
    assert data.from_model_file and "/nowhere/mine.npz: not found" in data.load_error
    assert data.dataset.name == "/nowhere/mine.npz (the model file's copy)"
    np.testing.assert_array_equal(data.dataset.demos, model.demos)
    result = evaluate(model, data)
    assert result.report["stride"] == 1  # the training grid already
    assert result.report["samples"] == model.demos.shape[1]
    # none recorded: the demos, without a reason
    data = eval_dataset(load_model(variant("unnamed.npz", None)))
    assert data.from_model_file and data.load_error is None
    # a dataset named is loaded or refused, never replaced
    with pytest.raises(ValueError, match="not found"):
        eval_dataset(model, dataset="/nowhere/mine.npz")


def test_evaluation_errors(variant):
    with pytest.raises(FileNotFoundError, match="model file not found"):
        evaluate_model_file("/nowhere/model.npz")
    with pytest.raises(ValueError, match="records no dataset"):
        evaluate_model_file(variant("bare.npz", None, demos=False))
    with pytest.raises(ValueError, match="is on R2, the model on R3xS3"):
        evaluate_model_file(MODEL, dataset="lasa:Angle")
    model = load_model(MODEL)
    data = eval_dataset(model)
    with pytest.raises(ValueError, match="stride: must be a positive integer, got 0"):
        evaluate(model, data, stride=0)


def test_a_solution_leaving_the_manifold_is_a_linalg_error(monkeypatch):
    from snmode_drake.analysis import evaluate as module

    def leaves(*args, **kwargs):  # as numpy's Cholesky of a matrix no longer SPD raises
        raise np.linalg.LinAlgError("Matrix is not positive definite")

    monkeypatch.setattr(module, "reproduction", leaves)
    model = load_model(MODEL)
    with pytest.raises(np.linalg.LinAlgError) as e:
        evaluate(model, eval_dataset(model))
    assert str(e.value) == (
        f"a solution of {MODEL} left R3xS3 (Matrix is not positive definite): the model "
        "diverges from the demos' starts"
    )
