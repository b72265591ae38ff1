"""The offline Panda (diagrams/panda.py) and pose IK (diagrams/ik.py)."""

import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pydrake")

from pydrake.geometry import SceneGraph  # noqa: E402
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix  # noqa: E402
from pydrake.multibody.parsing import Parser  # noqa: E402
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant  # noqa: E402
from pydrake.systems.framework import DiagramBuilder  # noqa: E402

from diagrams import panda  # noqa: E402
from diagrams.ik import IKError, solve_pose_ik  # noqa: E402
from diagrams.panda import Q_READY, add_panda, panda_cache, visual_bounds_check  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
# Franka Emika Panda joint limits as published in the Franka Control Interface documentation
# (rad, rad/s, N m), independent of the URDF.
FRANKA_Q_MIN = [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]
FRANKA_Q_MAX = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]
FRANKA_DQ_MAX = [2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100]
FRANKA_TAU_MAX = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]
# Franka's modified (Craig) DH parameters (a, d, alpha), then the flange 0.107 m along z7.
FRANKA_DH = [
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -np.pi / 2),
    (0.0, 0.316, np.pi / 2),
    (0.0825, 0.0, np.pi / 2),
    (-0.0825, 0.384, -np.pi / 2),
    (0.0, 0.0, np.pi / 2),
    (0.088, 0.0, np.pi / 2),
]
FLANGE_D = 0.107
TCP_OFFSET = 0.1034  # panda_hand_tcp along the hand's z


def dh_flange(q):
    """Pose (4x4) of the flange from Franka's DH table: an expectation independent of the URDF."""

    def link(a, d, alpha, theta):
        ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
        return np.array(
            [
                [ct, -st, 0, a],
                [st * ca, ct * ca, -sa, -d * sa],
                [st * sa, ct * sa, ca, d * ca],
                [0, 0, 0, 1],
            ]
        )

    M = np.eye(4)
    for (a, d, alpha), theta in zip(FRANKA_DH, q, strict=True):
        M = M @ link(a, d, alpha, theta)
    return M @ link(0.0, FLANGE_D, 0.0, 0.0)


def build(cache, collision="mesh", **kw):
    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlantSceneGraph(builder, 0.001)
    model = add_panda(plant, collision=collision, cache=cache, **kw)
    plant.Finalize()
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    return plant, sg, model, diagram, context


def body_name(plant, inspector, geometry_id):
    return plant.GetBodyFromFrameId(inspector.GetFrameId(geometry_id)).name()


# --- the cache --------------------------------------------------------------------------------
def test_cache_contents(panda_cache_root):
    folder = panda_cache(panda_cache_root)
    assert folder.parent == panda_cache_root
    assert folder.name == f"panda-{panda.source_hash()}"
    manifest = json.loads((folder / "manifest.json").read_text())
    assert manifest["converter_version"] == panda.CONVERTER_VERSION
    assert manifest["source_distribution"].startswith("example-robot-data ")
    for f in manifest["files"]:
        assert (folder / f).is_file(), f
    assert len(list((folder / "meshes" / "collision").glob("*.obj"))) == 10
    assert len(list((folder / "meshes" / "visual").glob("*.gltf"))) == 10
    assert not list(folder.rglob("*.bin")), "glTF buffers must be embedded"
    size = sum(f.stat().st_size for f in folder.rglob("*") if f.is_file())
    assert 5e6 < size < 30e6
    for urdf in panda.URDFS.values():
        text = (folder / urdf).read_text()
        assert "package://" not in text and "<safety_controller" not in text
        robot = ET.fromstring(text)
        for mesh in robot.iter("mesh"):
            path = mesh.get("filename")
            assert path.endswith((".obj", ".gltf")), path
            assert not os.path.isabs(path) and (folder / path).is_file(), path
        joints = {j.get("name"): j for j in robot.iter("joint")}
        for finger in ("panda_finger_joint1", "panda_finger_joint2"):
            assert joints[finger].get("type") == "fixed"
            y = float(joints[finger].find("origin").get("xyz").split()[1])
            assert abs(abs(y) - panda.FINGER_OPENING) < 1e-12
        revolute = [n for n, j in joints.items() if j.get("type") == "revolute"]
        assert revolute == list(panda.JOINT_NAMES)


def test_visual_meshes_oriented_like_collision(panda_cache_root):
    """glTF visuals, as Drake reads them (Y-up turned to Z-up), cover the same box in the link
    frame as the collision meshes; an unrotated export would swap the y and z ranges."""
    bounds = visual_bounds_check(panda_cache_root)
    assert len(bounds) == 10
    for link, b in bounds.items():
        for k in ("min", "max"):
            err = np.abs(np.subtract(b[f"visual_{k}"], b[f"collision_{k}"]))
            assert np.all(err < 0.01), (link, k, b)
    # link1 hangs below its joint frame (z down to -0.19 m): a swapped export would not.
    assert bounds["link1"]["visual_min"][2] < -0.18


def test_cache_is_reused_and_incomplete_folders_replaced(tmp_path, panda_cache_root):
    folder = panda_cache(panda_cache_root)
    stamp = (folder / "manifest.json").stat().st_mtime_ns
    assert panda_cache(panda_cache_root) == folder
    assert (folder / "manifest.json").stat().st_mtime_ns == stamp
    # A half-written folder (no manifest) at the final name is replaced, not trusted.
    broken = tmp_path / folder.name
    (broken / "meshes").mkdir(parents=True)
    (broken / "panda.urdf").write_text("half")
    assert panda_cache(tmp_path) == broken
    assert json.loads((broken / "manifest.json").read_text())["files"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_crashed_conversion_leaves_nothing(tmp_path, monkeypatch):
    import trimesh

    calls = []

    def failing_load(*args, **kwargs):
        calls.append(args)
        if len(calls) == 3:
            raise OSError("disk full")
        return real_load(*args, **kwargs)

    real_load = trimesh.load
    monkeypatch.setattr(trimesh, "load", failing_load)
    with pytest.raises(OSError, match="disk full"):
        panda_cache(tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_concurrent_conversions_offline(tmp_path):
    """Two processes converting into the same empty cache both succeed with one result and no
    temporary folder left. Offline: the URDFs name no package:// URI (test_cache_contents), the
    processes run with proxies on a dead port, and Drake's download cache stays empty.
    (DRAKE_ALLOW_NETWORK=none cannot be used: Parser() itself then refuses to register Drake's
    remote drake_models package, whether or not anything would be fetched.)"""
    cache = tmp_path / "cache"
    code = (
        "import sys\n"
        "from pydrake.multibody.plant import MultibodyPlant\n"
        "from diagrams.panda import add_panda, panda_cache\n"
        "print(panda_cache(sys.argv[1]))\n"
        "plant = MultibodyPlant(0.0)\n"
        "add_panda(plant, cache=sys.argv[1])\n"
        "plant.Finalize()\n"
        "print(plant.num_actuators())\n"
    )
    env = dict(os.environ, PYTHONPATH=str(ROOT), XDG_CACHE_HOME=str(tmp_path / "xdg"))
    for k in ("http_proxy", "https_proxy", "HTTP_PROXY", "HTTPS_PROXY", "ALL_PROXY"):
        env[k] = "http://127.0.0.1:9"
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", code, str(cache)],
            cwd=ROOT,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for _ in range(2)
    ]
    outs = [p.communicate(timeout=120) for p in procs]
    for p, (_, err) in zip(procs, outs, strict=True):
        assert p.returncode == 0, err
    lines = [out.split() for out, _ in outs]
    assert lines[0] == lines[1] and lines[0][1] == "7"
    assert sorted(p.name for p in cache.iterdir()) == [Path(lines[0][0]).name]
    downloads = tmp_path / "xdg" / "drake"
    assert not downloads.exists() or not any(downloads.rglob("*"))


# --- the plant --------------------------------------------------------------------------------
@pytest.mark.parametrize("collision", ["mesh", "primitive"])
def test_joints_limits_and_actuators(panda_cache_root, collision):
    plant, _, model, _, context = build(panda_cache_root, collision)
    assert plant.num_positions() == 7 and plant.num_velocities() == 7  # fingers fixed
    assert plant.num_actuators() == 7
    assert [j.type_name() for j in model.joints] == ["revolute"] * 7
    assert [j.name() for j in model.joints] == [f"panda_joint{i}" for i in range(1, 8)]
    np.testing.assert_allclose(model.q_lower, FRANKA_Q_MIN, atol=1e-9)
    np.testing.assert_allclose(model.q_upper, FRANKA_Q_MAX, atol=1e-9)
    np.testing.assert_allclose(model.v_max, FRANKA_DQ_MAX, atol=1e-9)
    np.testing.assert_allclose(model.effort_max, FRANKA_TAU_MAX, atol=1e-9)
    np.testing.assert_allclose(plant.GetPositionLowerLimits(), FRANKA_Q_MIN, atol=1e-9)
    np.testing.assert_allclose(
        [a.effort_limit() for a in model.actuators], FRANKA_TAU_MAX, atol=1e-9
    )
    assert [a.joint().name() for a in model.actuators] == list(model.joint_names)
    # The ready pose is the default state and inside the limits.
    np.testing.assert_allclose(
        plant.GetPositions(plant.GetMyContextFromRoot(context)), Q_READY, atol=0
    )
    assert np.all(Q_READY > model.q_lower) and np.all(Q_READY < model.q_upper)
    assert len(model.filtered_pairs) == 35


def test_forward_kinematics_matches_franka_dh(panda_cache_root):
    plant, _, model, _, context = build(panda_cache_root, "primitive")
    pc = plant.GetMyContextFromRoot(context)
    rng = np.random.default_rng(0)
    for q in [Q_READY, *rng.uniform(model.q_lower, model.q_upper, size=(5, 7))]:
        plant.SetPositions(pc, q)
        X = model.flange_frame.CalcPoseInWorld(pc).GetAsMatrix4()
        np.testing.assert_allclose(X, dh_flange(q), atol=1e-12)
        tcp = model.ee_frame.CalcPoseInWorld(pc)
        np.testing.assert_allclose(tcp.translation(), X[:3, 3] + TCP_OFFSET * X[:3, 2], atol=1e-12)
    # The ready pose: flange at about (0.307, 0, 0.590), TCP 0.1034 m lower, hand pointing
    # straight down with its x along the world x (fingers along y).
    plant.SetPositions(pc, Q_READY)
    flange = model.flange_frame.CalcPoseInWorld(pc)
    np.testing.assert_allclose(flange.translation(), [0.30689, 0.0, 0.59028], atol=1e-5)
    tcp = model.ee_frame.CalcPoseInWorld(pc)
    np.testing.assert_allclose(tcp.translation(), [0.30689, 0.0, 0.48688], atol=1e-5)
    np.testing.assert_allclose(tcp.rotation().matrix(), np.diag([1.0, -1.0, -1.0]), atol=1e-9)


def test_base_weld_pose(panda_cache_root):
    X_WB = RigidTransform(RollPitchYaw(0, 0, np.pi / 2), [0.1, -0.2, 0.75])
    plant, _, model, _, context = build(panda_cache_root, "primitive", X_WB=X_WB)
    pc = plant.GetMyContextFromRoot(context)
    X_BE = dh_flange(Q_READY)
    X_WE = model.flange_frame.CalcPoseInWorld(pc).GetAsMatrix4()
    np.testing.assert_allclose(X_WE, X_WB.GetAsMatrix4() @ X_BE, atol=1e-12)
    np.testing.assert_allclose(
        model.base_frame.CalcPoseInWorld(pc).GetAsMatrix4(), X_WB.GetAsMatrix4(), atol=1e-15
    )


@pytest.mark.parametrize("collision", ["mesh", "primitive"])
def test_no_self_collision_at_ready_pose(panda_cache_root, collision):
    plant, sg, model, _, context = build(panda_cache_root, collision)
    query = sg.get_query_output_port().Eval(sg.GetMyContextFromRoot(context))
    inspector = query.inspector()
    assert query.ComputePointPairPenetration() == []
    distances = query.ComputeSignedDistancePairwiseClosestPoints(10.0)
    assert distances, "no collision candidates at all"
    # Closest unfiltered pair of links at the ready pose: 0.133 m (mesh hulls).
    assert min(d.distance for d in distances) > 0.02
    filtered = {frozenset(p) for p in model.filtered_pairs}
    for d in distances:
        pair = {body_name(plant, inspector, d.id_A), body_name(plant, inspector, d.id_B)}
        assert frozenset(pair) not in filtered


def test_srdf_filters_are_needed(panda_cache_root):
    """Without the SRDF pairs (Drake filters only adjacent links), the primitive model's link 1
    and link 3 overlap by 4.4 cm at the ready pose: the filters of add_panda make it
    collision-free. (The convex mesh hulls happen not to overlap there.)"""
    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlantSceneGraph(builder, 0.0)
    folder = panda_cache(panda_cache_root)
    (model,) = Parser(plant).AddModels(str(folder / "panda_collision.urdf"))
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("panda_link0", model))
    plant.Finalize()
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant.SetPositions(plant.GetMyContextFromRoot(context), Q_READY)
    query = sg.get_query_output_port().Eval(sg.GetMyContextFromRoot(context))
    inspector = query.inspector()
    pairs = {
        frozenset((body_name(plant, inspector, p.id_A), body_name(plant, inspector, p.id_B)))
        for p in query.ComputePointPairPenetration()
    }
    assert pairs == {frozenset(("panda_link1", "panda_link3"))}


def test_pd_gains_and_desired_state_port(panda_cache_root):
    kp, kd = np.full(7, 100.0), np.full(7, 20.0)
    plant, _, model, _, _ = build(panda_cache_root, "primitive", pd_gains=(kp, kd))
    assert [a.get_controller_gains().p for a in model.actuators] == list(kp)
    assert [a.get_controller_gains().d for a in model.actuators] == list(kd)
    assert plant.get_desired_state_input_port(model.model_instance).size() == 14


def test_add_panda_without_scene_graph_and_errors(panda_cache_root):
    plant = MultibodyPlant(0.0)
    model = add_panda(plant, collision="primitive", cache=panda_cache_root)
    assert model.filtered_pairs == ()  # no geometry, nothing to filter
    with pytest.raises(ValueError, match="collision must be one of mesh, primitive"):
        add_panda(MultibodyPlant(0.0), collision="spheres", cache=panda_cache_root)
    plant.Finalize()
    with pytest.raises(ValueError, match="already finalized"):
        add_panda(plant, cache=panda_cache_root)
    with pytest.raises(ValueError, match="7 kp and 7 kd"):
        add_panda(MultibodyPlant(0.0), pd_gains=([1.0], [1.0]), cache=panda_cache_root)
    # Two Pandas in one plant with a name prefix.
    two = MultibodyPlant(0.0)
    sg = SceneGraph()
    two.RegisterAsSourceForSceneGraph(sg)
    a = add_panda(two, sg, cache=panda_cache_root)
    b = add_panda(
        two,
        sg,
        X_WB=RigidTransform([0.0, 1.0, 0.0]),
        model_name_prefix="right",
        cache=panda_cache_root,
    )
    two.Finalize()
    assert two.num_actuators() == 14 and a.model_instance != b.model_instance
    assert len(b.filtered_pairs) == 35


# --- inverse kinematics -----------------------------------------------------------------------
def test_solve_pose_ik(panda_cache_root):
    plant = MultibodyPlant(0.0)
    model = add_panda(plant, collision="primitive", cache=panda_cache_root)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    target = RigidTransform(
        RotationMatrix.MakeZRotation(0.4) @ RotationMatrix(np.diag([1.0, -1.0, -1.0])),
        [0.5, -0.2, 0.1],
    )
    q = solve_pose_ik(plant, context, model.ee_frame, target, Q_READY, 1e-4, 1e-3)
    assert np.all(q >= model.q_lower) and np.all(q <= model.q_upper)
    plant.SetPositions(context, q)
    X = model.ee_frame.CalcPoseInWorld(context)
    assert np.max(np.abs(X.translation() - target.translation())) <= 1e-4
    assert target.rotation().InvertAndCompose(X.rotation()).ToAngleAxis().angle() <= 1e-3
    # Seeded from the solution, a nearby target gives a nearby solution.
    near = RigidTransform(target.rotation(), target.translation() + [0.0, 0.0, 0.01])
    q2 = solve_pose_ik(plant, context, model.ee_frame, near, q)
    assert np.max(np.abs(q2 - q)) < 0.1
    with pytest.raises(IKError, match=r"panda_hand_tcp at p = \[1.5, 0.0, 0.5\] m"):
        solve_pose_ik(plant, context, model.ee_frame, RigidTransform([1.5, 0.0, 0.5]), Q_READY)
    with pytest.raises(ValueError, match="q_seed must have 7 entries"):
        solve_pose_ik(plant, context, model.ee_frame, target, np.zeros(9))
