"""Model files: round trips, and clear errors with no partial state."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest
import torch

import snmode_drake
from snmode_drake.manifolds import get_manifold
from snmode_drake.model.snmode import SNMODE, SNMODEConfig
from snmode_drake.runtime.modelfile import (
    ModelFileError,
    content_checksum,
    read_model_file,
    write_model_file,
)


@pytest.fixture
def saved(tmp_path):
    m = get_manifold("R3xS3")
    model = SNMODE(m, m.random_point(rng=0, scale=0.5), SNMODEConfig(hidden=32), seed=1)
    demos = m.random_point(2, 10, rng=2)
    path = model.save(
        tmp_path / "model.npz",
        provenance={"dataset": "unit-test", "seed": 1},
        demos=demos,
        demo_times=np.linspace(0, 1, 10),
    )
    return model, path


def test_round_trip_torch_file_torch(saved):
    model, path = saved
    back = SNMODE.load(path)
    for (k, a), (k2, b) in zip(model.state_dict().items(), back.state_dict().items(), strict=True):
        assert k == k2 and torch.equal(a, b)
    assert back.config == model.config
    assert back.provenance["dataset"] == "unit-test" and "date" in back.provenance
    x = torch.tensor(model.manifold.random_point(20, rng=3))
    assert torch.equal(model.f(x), back.f(x))


def test_metadata_records_what_the_issue_asks(saved):
    _, path = saved
    content = read_model_file(path)
    meta = content.meta
    assert meta["format_version"] == 1 and meta["variant"] == "snmode"
    assert meta["manifold"] == "R3xS3"
    assert meta["config"]["alpha"] == 0.1 and meta["config"]["eps"] == 1e-3
    assert meta["config"]["rehu_d"] == 0.1 and meta["config"]["hidden"] == 32
    assert np.allclose(meta["x_e"], content.arrays["x_e"])
    assert content.arrays["demos"].shape == (2, 10, 7)
    with np.load(path, allow_pickle=False) as npz:  # plain arrays, no pickles
        assert "__meta__" in npz.files


def test_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="model file not found"):
        snmode_drake.load_model(tmp_path / "nope.npz")


def test_truncated_and_corrupted_files(saved, tmp_path):
    _, path = saved
    data = path.read_bytes()
    trunc = tmp_path / "trunc.npz"
    trunc.write_bytes(data[: len(data) // 2])
    with pytest.raises(ModelFileError, match="truncated or corrupted"):
        snmode_drake.load_model(trunc)
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip file at all")
    with pytest.raises(ModelFileError, match=r"not a model file: .* not \(it starts with b'not"):
        snmode_drake.load_model(junk)
    plain = tmp_path / "plain.npz"
    np.savez(plain, a=np.zeros(3))
    with pytest.raises(ModelFileError, match="not an snmode-drake model file"):
        snmode_drake.load_model(plain)


def rewrite(path, out, edit_meta=None, edit_arrays=None, resign=True):
    """``path`` written again to ``out`` with the edits, its checksum made anew (``resign``)
    so that the later checks are reached, or kept (an edit the checksum must catch)."""
    content = read_model_file(path)
    meta, arrays = content.meta, dict(content.arrays)
    if edit_meta:
        edit_meta(meta)
    if edit_arrays:
        edit_arrays(arrays)
    if resign:
        meta["checksum"]["value"] = content_checksum(meta, arrays)
    blob = np.frombuffer(json.dumps(meta).encode(), np.uint8)
    np.savez(out, **arrays, __meta__=blob)
    return out


def test_unknown_format_version(saved, tmp_path):
    _, path = saved
    bad = rewrite(path, tmp_path / "v9.npz", edit_meta=lambda m: m.update(format_version=9))
    with pytest.raises(ModelFileError, match="unknown model file format version 9"):
        snmode_drake.load_model(bad)


def test_arrays_that_disagree_with_the_metadata(saved, tmp_path):
    _, path = saved

    def shrink(a):
        a["h.layers.0.weight"] = a["h.layers.0.weight"][:, :5]

    bad = rewrite(path, tmp_path / "shape.npz", edit_arrays=shrink)
    with pytest.raises(ModelFileError, match=r"h\.layers\.0\.weight is \(32, 5\) but metadata"):
        snmode_drake.load_model(bad)

    def wrong_arch(meta):
        meta["config"]["hidden"] = 64

    bad = rewrite(path, tmp_path / "arch.npz", edit_meta=wrong_arch)
    with pytest.raises(ModelFileError, match="disagree with the architecture"):
        snmode_drake.load_model(bad)

    def tamper_xe(a):
        a["x_e"] = a["x_e"] + 0.1

    bad = rewrite(path, tmp_path / "xe.npz", edit_arrays=tamper_xe)
    with pytest.raises(ModelFileError, match="x_e in the arrays disagrees with the metadata"):
        snmode_drake.load_model(bad)

    def off_manifold(meta):
        meta["x_e"][3] = 2.0

    bad = rewrite(
        path,
        tmp_path / "xe2.npz",
        edit_meta=off_manifold,
        edit_arrays=lambda a: a["x_e"].__setitem__(3, 2.0),
    )
    with pytest.raises(ModelFileError, match=r"x_e \(component S3\): not a point of S3"):
        snmode_drake.load_model(bad)


def test_manek_kolter_files_are_refused_unless_asked(tmp_path):
    model = SNMODE("S3", [1.0, 0, 0, 0], SNMODEConfig(manek_kolter=True), seed=2)
    path = model.save(tmp_path / "mk.npz")
    with pytest.raises(ModelFileError, match="Manek-Kolter variant"):
        snmode_drake.load_model(path)
    rt = snmode_drake.load_model(path, allow_unstable=True)
    assert rt.variant == "manek_kolter"
    assert SNMODE.load(path).variant == "manek_kolter"


def test_failed_writes_leave_nothing_behind(tmp_path):
    model = SNMODE("S3", [1.0, 0, 0, 0], seed=3)
    with pytest.raises(ModelFileError, match="does not exist"):
        model.save(tmp_path / "missing-dir" / "m.npz")
    target = tmp_path / "m.npz"
    with pytest.raises(ModelFileError, match="dtype object"):
        write_model_file(target, {}, {"bad": np.array([object()], dtype=object)})
    with pytest.raises(ValueError, match="demos: not a point of S3"):
        model.save(target, demos=np.ones((2, 3, 4)))
    assert list(tmp_path.iterdir()) == []
    model.save(target)
    before = target.read_bytes()
    with pytest.raises(ValueError):
        model.save(target, demos=np.ones((2, 3, 4)))
    assert target.read_bytes() == before  # the old file is untouched
    assert zipfile.is_zipfile(target)


def test_a_checksum_catches_edits_of_the_metadata_and_of_the_arrays(saved, tmp_path):
    _, path = saved
    content = read_model_file(path)
    assert content.meta["checksum"]["algorithm"] == "sha256"
    assert (
        content.checksum
        == content.meta["checksum"]["value"]
        == content_checksum(content.meta, content.arrays)
    )
    assert snmode_drake.load_model(path).checksum == content.checksum

    def faster(meta):
        meta["config"]["alpha"] = 10.0

    def nudge(a):
        a["h.layers.1.weight"] = a["h.layers.1.weight"] + 1e-12

    for name, edit in (("alpha", {"edit_meta": faster}), ("weight", {"edit_arrays": nudge})):
        bad = rewrite(path, tmp_path / f"{name}.npz", resign=False, **edit)
        with pytest.raises(ModelFileError, match="checksum mismatch"):
            snmode_drake.load_model(bad)
    # a file written before checksums loads, and says it has none
    old = rewrite(path, tmp_path / "old.npz", edit_meta=lambda m: m.pop("checksum"), resign=False)
    assert read_model_file(old).checksum is None
    assert snmode_drake.load_model(old).checksum is None


@pytest.mark.parametrize(
    "key, value, message",
    [
        ("eps", -0.001, "eps: must be a finite number > 0"),
        ("eps", 0.0, "eps: must be a finite number > 0"),
        ("alpha", -0.1, "alpha: must be a finite number > 0"),
        ("alpha", 0.0, "alpha: must be a finite number > 0"),
        ("rehu_d", 0.0, "rehu_d: must be a finite number > 0"),
        ("alpha", "fast", "alpha: must be a finite number > 0"),
        ("hidden", 0, "hidden: must be a positive integer"),
        ("manek_kolter", 1, "manek_kolter: must be true or false"),
    ],
)
def test_config_values_out_of_range_are_refused_at_load(saved, tmp_path, key, value, message):
    _, path = saved
    bad = rewrite(path, tmp_path / "bad.npz", edit_meta=lambda m: m["config"].update({key: value}))
    with pytest.raises(ModelFileError, match=f"config.{message}"):
        snmode_drake.load_model(bad)
