"""``snmode simulate`` and ``snmode record`` (snmode_drake/cli/simulate.py) through the CLI, and
the recording's pieces (diagrams/recording.py)."""

from __future__ import annotations

import base64
import json
import re

import numpy as np
import pytest

pytest.importorskip("pydrake")
pytest.importorskip("torch")

from loop_models import make_models, save_model  # noqa: E402

from diagrams.recording import find_chromium, screenshot  # noqa: E402
from snmode_drake.cli import main  # noqa: E402


@pytest.fixture(scope="module")
def models(tmp_path_factory, panda_cache_root):
    return make_models(tmp_path_factory.mktemp("cli-models"), panda_cache_root)


@pytest.fixture(autouse=True)
def panda_cache_env(panda_cache_root, monkeypatch):
    monkeypatch.setenv("SNMODE_CACHE", str(panda_cache_root))


def simulate(model, *, perturb_joints=0.0, perturb_pose=None, duration=2.5, **kw) -> int:
    """``snmode simulate MODEL`` with these options (``plot``, ``scene``, ``payload``, ``json``)."""
    argv = ["simulate", str(model), "--perturb-joints", str(perturb_joints)]
    argv += ["--duration", str(duration), "--scene", kw.pop("scene", "empty")]
    if perturb_pose is not None:
        argv += ["--perturb-pose", *map(str, perturb_pose)]
    for key, value in kw.items():
        argv += [f"--{key}"] if value is True else [f"--{key}", str(value)]
    try:
        return main(argv)
    except SystemExit as e:  # argparse's refusal of an option
        return e.code


def record(model, out, *, duration, screenshot=None) -> int:
    argv = ["record", str(model), "--out", str(out), "--duration", str(duration)]
    return main(argv + (["--screenshot", str(screenshot)] if screenshot else []))


def test_simulate_prints_the_figures_and_plots(models, tmp_path, capsys):
    """A model without demos starts at the ready pose; the goal is near it (Q_GOAL)."""
    plot = tmp_path / "rollout.png"
    rc = simulate(models["R3xS3"], perturb_pose=[0.01, 3.0], plot=plot)
    out = capsys.readouterr().out
    assert rc == 0, out
    for text in (
        "converged",
        "final position error",
        "final orientation error",
        "convergence time",
        "max increase of V",
        "min joint-limit margin",
    ):
        assert text in out
    assert plot.is_file() and plot.stat().st_size > 20_000
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_simulate_json(models, capsys):
    rc = simulate(models["R3xS3"], perturb_joints=0.05, duration=0.5, json=True)
    report = json.loads(capsys.readouterr().out)
    assert rc == 1 and report["status"] == "not converged"  # 0.5 s is too short
    assert report["seed"] == 0 and len(report["joint_margins_rad"]) == 7
    assert report["final_position_error_m"] > 0 and report["convergence_time_s"] is None
    assert np.isfinite(report["max_V_increase"]) and report["real_time_factor"] > 0


@pytest.mark.parametrize(
    "which, kw, match",
    [
        ("missing", {}, "model file not found"),
        ("R3", {}, "manifold is 'R3'"),
        ("far", {}, "out of the Panda's reach"),
        ("R3xS3", {"plot": "/nonexistent/folder/x.png"}, "does not exist"),
        ("R3xS3", {"scene": "moon"}, "argument --scene: invalid choice: 'moon'"),
        ("R3xS3", {"payload": 5.0}, "rated payload"),
        ("R3xS3", {"payload": -0.5}, "payload must be a mass"),
        ("R3xS3", {"seed": -1}, "--seed must be an integer >= 0, got -1"),
    ],
)
def test_simulate_bad_input_exits_2_with_a_message(models, tmp_path, capsys, which, kw, match):
    model = tmp_path / "missing.npz" if which == "missing" else models[which]
    assert simulate(model, **kw) == 2
    err = capsys.readouterr().err
    # argparse's own refusals come after its usage line
    first = err.splitlines()[-1] if err.startswith("usage:") else err
    assert first.startswith("snmode simulate: ") and match in first


@pytest.fixture(scope="module")
def shelving_model(tmp_path_factory):
    from snmode_drake.datasets import load
    from snmode_drake.datasets.shelving import SCENE

    ds = load("shelving")
    demos = np.asarray(ds.demos[:2, ::60])
    path = tmp_path_factory.mktemp("shelving-model") / "shelving.npz"
    return save_model(path, "R3xS3", SCENE.goal(), demos=demos)


def test_record_writes_one_self_contained_html(shelving_model, tmp_path, capsys):
    out = tmp_path / "shelving.html"
    assert record(shelving_model, out, duration=1.0) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    html = out.read_text(encoding="utf-8")
    assert len(html) > 1_000_000  # meshes and the animation are inside
    assert html.lstrip().lower().startswith("<!doctype html") or "<html" in html[:1000].lower()
    assert '<script src="http' not in html and "<script src='http" not in html
    assert 'src="http' not in html
    # the scene travels as base64 msgpack commands: robot, scene, animation, camera
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    data = b"".join(base64.b64decode(b) for b in blobs)
    for name in (b"book", b"table", b"shelf_back", b"panda_link0", b"animation", b"Cameras"):
        assert name in data, name


def test_record_bad_output_exits_2(shelving_model, tmp_path, capsys):
    assert record(shelving_model, tmp_path / "x.txt", duration=1.0) == 2
    assert "give a .html file name" in capsys.readouterr().err


@pytest.mark.skipif(find_chromium() is None, reason="no Chromium (Debian package chromium)")
def test_record_plays_in_headless_chromium_and_shows_the_robot_move(shelving_model, tmp_path):
    """A real browser renders the recording: the table, the book and the white arm are in the
    picture (not a blank page), and the frames at 0.3 s and at 4 s of the motion differ
    (the arm has carried the book to the shelf)."""
    import matplotlib.image as mpimg
    import numpy as np

    out, png = tmp_path / "s.html", tmp_path / "s.png"
    assert record(shelving_model, out, duration=4.0, screenshot=png) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    frames = []
    for at_ms in (300, 4000):
        screenshot(out, tmp_path / f"{at_ms}.png", size=(640, 400), at_ms=at_ms)
        frames.append(mpimg.imread(tmp_path / f"{at_ms}.png")[..., :3])
    for x in frames:
        assert ((x[..., 0] - x[..., 2]) > 0.2).mean() > 0.05  # the wooden table
        assert (x.min(axis=-1) > 0.9).mean() > 0.003  # the white links of the arm
        assert ((x[..., 0] > 0.6) & (x[..., 1] < 0.2)).mean() > 0.0001  # the red book
    moved = np.abs(frames[0] - frames[1]).max(axis=-1) > 0.2
    assert moved.mean() > 0.005  # about 2 % of the picture changes as the arm moves


def test_record_without_chromium_says_so_and_skips(shelving_model, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("diagrams.recording.find_chromium", lambda: None)
    out, png = tmp_path / "n.html", tmp_path / "n.png"
    assert record(shelving_model, out, duration=0.3, screenshot=png) == 0
    assert "--screenshot skipped: no Chromium found" in capsys.readouterr().err
    assert out.is_file() and not png.exists()
