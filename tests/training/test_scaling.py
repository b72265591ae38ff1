"""SPD models train at unit scale and are folded back exactly, and so do standardised inputs
(`training.scaling`)."""

import numpy as np
import pytest
import torch
from training_data import small_dataset, tiny_config

from snmode_drake.manifolds import get_manifold
from snmode_drake.model.snmode import SNMODE, SNMODEConfig
from training.scaling import (
    COORDINATE_FLOOR,
    input_standardization,
    rescale_model,
    scaled_dataset,
    spd_scale,
)
from training.trainer import Trainer


@pytest.mark.parametrize(("chart", "body"), [(False, False), (True, False), (True, True)])
def test_rescaled_model_is_the_scaled_model(chart, body):
    m = get_manifold("SPD2")
    x_e = np.array([[1.2, 0.3], [0.3, 0.9]])
    cfg = SNMODEConfig(hidden=16, features=4, icnn_hidden=16, chart=chart, body_frame=body)
    a = SNMODE("SPD2", x_e, cfg, seed=0)
    c = 100.0
    b = rescale_model(a, c)
    x = torch.as_tensor(m.random_point(20, rng=np.random.default_rng(1)))
    with torch.no_grad():
        fa, fb = a.f(x), b.f(c * x)
        torch.testing.assert_close(fb, c * fa, rtol=1e-10, atol=1e-12 * c)
        torch.testing.assert_close(b.V(c * x), a.V(x), rtol=1e-10, atol=1e-14)
        torch.testing.assert_close(b.grad_V(c * x), c * a.grad_V(x), rtol=1e-10, atol=1e-12)
    back = rescale_model(b, 1 / c)
    for k, v in a.state_dict().items():
        torch.testing.assert_close(back.state_dict()[k], v, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize(("solver", "body"), [("ts", False), ("exp", True)])
def test_spd_training_at_unit_scale_matches_the_runtime(tmp_path, solver, body):
    import dataclasses

    ds = small_dataset("SPD2")
    big = ds.replace(demos=100 * ds.demos, goal=100 * ds.goal)
    c = spd_scale(big)
    assert c == np.exp(np.linalg.slogdet(big.goal)[1] / 2)
    np.testing.assert_allclose(np.linalg.det(scaled_dataset(big, c).goal), 1.0)
    cfg = tiny_config("SPD2", steps=10)
    cfg = cfg.replace(solver=solver, model=dataclasses.replace(cfg.model, body_frame=body))
    result = Trainer(big, cfg, seed=0, progress=False).run()
    np.testing.assert_allclose(result.model.x_e.numpy(), big.goal)
    # the exported model on the data's scale reproduces the training's own evaluation
    from snmode_drake.analysis.metrics import reproduction

    with torch.no_grad():
        rep = reproduction(
            lambda x: result.model.f(torch.as_tensor(x)).numpy(),
            "SPD2",
            big.demos,
            big.times,
            solver=solver,
            method=cfg.method,
            x_ref=big.goal,
            stride=1,
        )
    assert rep.rmse == np.float64(result.rmse) or abs(rep.rmse - result.rmse) < 1e-9
    assert spd_scale(small_dataset("S3")) == 1.0
    # at c = 1 too the result is a new model: training it leaves the given one alone
    assert rescale_model(result.model, 1.0) is not result.model


def test_input_standardization_of_the_demos():
    ds = small_dataset("R3xS3")
    flat = ds.demos.reshape(-1, 7)
    shift, scale = input_standardization(ds, "scalar")
    np.testing.assert_allclose(shift, flat.mean(axis=0))
    rms = np.sqrt(np.mean(flat.std(axis=0) ** 2))
    np.testing.assert_allclose(scale, np.full(7, rms))
    _, per = input_standardization(ds, "coordinate")
    np.testing.assert_allclose(per, np.maximum(flat.std(axis=0), COORDINATE_FLOOR * rms))
    # a coordinate the demos keep fixed is scaled by the floor, not by its zero spread
    still = ds.demos.copy()
    still[..., 0] = 0.25
    _, per = input_standardization(ds.replace(demos=still), "coordinate")
    rms_still = np.sqrt(np.mean(still.reshape(-1, 7).std(axis=0) ** 2))
    assert per[0] == pytest.approx(COORDINATE_FLOOR * rms_still) and per[0] > 0
    with pytest.raises(ValueError, match="do not move"):
        input_standardization(ds.replace(demos=np.broadcast_to(ds.goal, ds.demos.shape)), "scalar")


@pytest.mark.parametrize("mode", ["scalar", "coordinate"])
def test_standardised_training_exports_ordinary_weights(mode, tmp_path):
    """On SPD data at the data's scale (both foldings at once): the exported model has the
    usual parameters only and reproduces the training's own evaluation in the runtime."""
    from snmode_drake.analysis.metrics import reproduction
    from snmode_drake.runtime import load_model

    ds = small_dataset("SPD2")
    big = ds.replace(demos=100 * ds.demos, goal=100 * ds.goal)
    cfg = tiny_config("SPD2", steps=10).replace(standardize=mode)
    result = Trainer(big, cfg, seed=0, progress=False).run()
    assert not result.model.standardized
    plain_cfg = cfg.replace(standardize="none")
    plain = Trainer(big, plain_cfg, seed=0, progress=False).run()
    assert result.rmse != plain.rmse  # the parametrisation changed the training
    path = result.model.save(tmp_path / "m.npz")
    rt = load_model(path)
    rep = reproduction(
        rt.f,
        "SPD2",
        big.demos,
        big.times,
        solver=cfg.solver,
        method=cfg.method,
        x_ref=big.goal,
        stride=1,
    )
    assert abs(rep.rmse - result.rmse) < 1e-9 * max(1.0, result.rmse)


def test_a_given_model_keeps_its_field_under_standardisation():
    ds = small_dataset("S3")
    cfg = tiny_config("S3", steps=10)
    given = SNMODE("S3", ds.goal, cfg.model, seed=3)
    tr = Trainer(ds, cfg.replace(standardize="coordinate"), seed=0, progress=False, model=given)
    assert tr.model.standardized and not given.standardized
    x = torch.as_tensor(ds.demos[:, ::5].reshape(-1, 4))
    with torch.no_grad():
        torch.testing.assert_close(tr.model.f(x), given.f(x), rtol=1e-9, atol=1e-12)
