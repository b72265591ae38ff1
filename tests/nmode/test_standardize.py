"""Input standardisation (`SNMODE.standardize_inputs`): a parametrisation of the first layers
that `folded` and `save` turn back into ordinary weights, with the same field."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from snmode_drake.manifolds import get_manifold
from snmode_drake.model.snmode import SNMODE, SNMODEConfig
from snmode_drake.runtime import load_model

SPECS = ["S3", "SPD2", "R3xS3"]
CONFIG = SNMODEConfig(hidden=16, features=4, feature_hidden=16, icnn_hidden=16)


def _case(spec):
    m = get_manifold(spec)
    x_e = m.random_point(rng=np.random.default_rng(0), scale=0.3)
    x = torch.as_tensor(m.random_point(32, rng=np.random.default_rng(1), scale=0.6))
    rng = np.random.default_rng(2)
    shift = rng.normal(size=m.ambient_size) * 0.2
    scale = np.exp(rng.normal(size=m.ambient_size))
    return m, x_e, x, shift, scale


def _outputs(model, x):
    with torch.no_grad():
        out = model.evaluate(x)
        return [out["f"], out["V"], out["grad_V"], out["g"], model.f(x), model.f_reference(x)]


@pytest.mark.parametrize("spec", SPECS)
def test_keep_function_leaves_the_field_as_it_was(spec):
    _, x_e, x, shift, scale = _case(spec)
    model = SNMODE(spec, x_e, CONFIG, seed=0)
    before = _outputs(model, x)
    model.standardize_inputs(shift, scale, keep_function=True)
    assert model.standardized
    for a, b in zip(_outputs(model, x), before, strict=True):
        torch.testing.assert_close(a, b, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("spec", SPECS)
def test_a_fresh_standardisation_folds_into_ordinary_weights(spec, tmp_path):
    _, x_e, x, shift, scale = _case(spec)
    plain = SNMODE(spec, x_e, CONFIG, seed=0)
    model = SNMODE(spec, x_e, CONFIG, seed=0).standardize_inputs(shift, scale)
    out = _outputs(model, x)
    # the same initial weights read standardised inputs: another field
    assert not torch.allclose(out[0], _outputs(plain, x)[0])
    # the fused path (f) and the plain-torch reference agree under the parametrisation
    torch.testing.assert_close(out[4], out[5], rtol=1e-9, atol=1e-12)
    folded = model.folded()
    assert model.standardized and not folded.standardized
    for a, b in zip(_outputs(folded, x), out, strict=True):
        torch.testing.assert_close(a, b, rtol=1e-9, atol=1e-12)
    # the model file holds the folded weights, under the usual names only
    path = model.save(tmp_path / "m.npz")
    rt = load_model(path)
    np.testing.assert_allclose(rt.f(x.numpy()), out[4].numpy(), rtol=1e-9, atol=1e-12)
    back = SNMODE.load(path)
    assert not back.standardized
    assert set(back.state_dict()) == set(plain.state_dict())


def test_gradients_reach_the_raw_weights_alike_on_both_paths():
    """The optimiser moves ``W'``: the fused field's hand-written backward and autograd
    through the reference give it the same gradient."""
    _, x_e, x, shift, scale = _case("R3xS3")
    model = SNMODE("R3xS3", x_e, CONFIG, seed=0).standardize_inputs(shift, scale)
    grads = []
    for fn in (model.f, model.f_reference):
        model.zero_grad()
        (fn(x) ** 2).sum().backward()
        grads.append({k: p.grad.clone() for k, p in model.named_parameters()})
    for k in grads[0]:
        torch.testing.assert_close(grads[0][k], grads[1][k], rtol=1e-7, atol=1e-10, msg=k)
    assert grads[0]["h.layers.0.weight"].abs().max() > 0


@pytest.mark.parametrize(
    "shift, scale, match",
    [
        (np.zeros(3), np.ones(7), "shift must be 7 finite numbers"),
        (np.zeros(7), np.ones(6), "scale must be 7 finite numbers"),
        (np.full(7, np.nan), np.ones(7), "shift must be 7 finite numbers"),
        (np.zeros(7), np.r_[np.ones(6), 0.0], "scale must be positive"),
    ],
)
def test_bad_standardisation_is_refused_before_anything_changes(shift, scale, match):
    _, x_e, x, _, _ = _case("R3xS3")
    model = SNMODE("R3xS3", x_e, CONFIG, seed=0)
    state = {k: v.clone() for k, v in model.state_dict().items()}
    with pytest.raises(ValueError, match=match):
        model.standardize_inputs(shift, scale, keep_function=True)
    assert not model.standardized
    for k, v in model.state_dict().items():
        torch.testing.assert_close(v, state[k], rtol=0, atol=0)
