"""``snmode data plot`` and `snmode_drake.datasets.plot`: every kind of dataset to a PNG."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from shared_data import ROBOTTASKS9 as ROOT
from shared_data import needs_robottasks

from snmode_drake.cli import main
from snmode_drake.datasets import load
from snmode_drake.datasets.plot import (
    plot_dataset,
    plot_family,
    plot_named,
    quat_mul,
    s3_goal_tangent,
    save_figure,
)

needs_root = needs_robottasks
PNG = b"\x89PNG\r\n\x1a\n"


def _is_png(path: Path) -> None:
    data = path.read_bytes()
    assert data[:8] == PNG
    assert 5_000 < len(data) < 300_000


@pytest.mark.parametrize(
    "name,spd",
    [
        ("lasa:GShape", "mandel"),
        ("rlasa-s3:GShape", "mandel"),
        ("rlasa-spd:GShape", "mandel"),
        ("rlasa-spd:GShape", "ellipses"),
    ],
)
def test_plot_dataset_png(tmp_path, name, spd):
    out = save_figure(plot_dataset(load(name), spd=spd), tmp_path / "a.png")
    _is_png(out)
    assert [p.name for p in tmp_path.iterdir()] == ["a.png"]  # no temporary file left


@needs_root
@pytest.mark.parametrize("name", ["robottasks9:pouring", "multi:3"])
def test_plot_poses_cli(tmp_path, name, capsys):
    out = tmp_path / "p.png"
    assert main(["data", "plot", name, "--root", str(ROOT), "--out", str(out)]) == 0
    _is_png(out)
    assert "wrote" in capsys.readouterr().out


def test_family_grid_lasa(tmp_path):
    out = tmp_path / "lasa.png"
    assert main(["data", "plot", "lasa", "--out", str(out)]) == 0
    _is_png(out)
    fig = plot_family("lasa")
    assert len(fig.axes) == 30


def test_plot_named(tmp_path):
    out = plot_named(" lasa:Angle ", tmp_path / "one.png")
    assert out == tmp_path / "one.png"
    _is_png(out)
    out = plot_named("rlasa-spd", str(tmp_path / "grid.png"), spd="ellipses")  # a family
    assert out == tmp_path / "grid.png"
    _is_png(out)
    with pytest.raises(ValueError, match="--root applies to robottasks9 and multi"):
        plot_named("lasa:Angle", tmp_path / "x.png", root="x")
    with pytest.raises(ValueError, match="--spd must be one of"):
        plot_named("lasa:Angle", tmp_path / "x.png", spd="cubes")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["grid.png", "one.png"]


def test_s3_view_is_goal_tangent():
    ds = load("rlasa-s3:Sshape")
    r = s3_goal_tangent(ds.goal, ds.demos)
    assert np.allclose(np.linalg.norm(r, axis=-1), ds.goal_distances(), atol=1e-9)
    # Identity goal: exactly the vector part of log_{x_e}(q).
    v = ds.manifold.log(np.broadcast_to(ds.goal, ds.demos.shape), ds.demos)
    assert np.allclose(r, v[..., 1:])
    # Another goal: the norm is still the S3 distance, and a goal-frame rotation of the data
    # leaves r unchanged.
    g = np.array([0.5, 0.5, -0.5, 0.5])
    moved = quat_mul(np.broadcast_to(g, ds.demos.shape), ds.demos)
    assert np.allclose(s3_goal_tangent(g, moved), r, atol=1e-9)


@pytest.mark.parametrize(
    "argv,message",
    [
        (["data", "plot", "lasa:Nope"], "unknown shape"),
        (["data", "plot", "nofamily"], "not a dataset name"),
        (["data", "plot", "multi"], "multi needs k"),
        (["data", "plot", "lasa:Angle", "--root", "x"], "--root applies to"),
    ],
)
def test_plot_errors_exit_2(tmp_path, capsys, argv, message):
    out = tmp_path / "x.png"
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("snmode data: ") and message in err
    assert not out.exists()


def test_missing_out_folder_exit_2(tmp_path, capsys):
    out = tmp_path / "missing" / "x.png"
    assert main(["data", "plot", "lasa:Angle", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("snmode data: ") and "does not exist" in err
    assert not out.parent.exists() and list(tmp_path.iterdir()) == []


def test_failed_save_leaves_nothing(tmp_path):
    fig = plot_dataset(load("lasa:Angle"))
    with pytest.raises(ValueError, match="unsupported picture format"):
        save_figure(fig, tmp_path / "x.nope")
    with pytest.raises(ValueError, match="is a folder"):
        save_figure(fig, tmp_path)
    assert list(tmp_path.iterdir()) == []
