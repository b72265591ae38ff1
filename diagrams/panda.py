"""The Franka Emika Panda for Drake 1.51, offline: a converted cache of the ``example-robot-data``
model and `add_panda`, which adds it to a `MultibodyPlant`.

Drake's own Panda (``package://drake_models/...``) is downloaded at run time, and the PyPI
package ``example-robot-data`` (Apache-2.0, from ``franka_ros/franka_description``) ships a Panda
with ``.dae`` visuals and ``.stl`` collisions, which Drake 1.51 rejects. `panda_cache` converts
that model once (``trimesh`` + ``pycollada``, no network):

- collision meshes ``.stl -> .obj``;
- visual meshes ``.dae -> .gltf`` with embedded buffers (separate ``gltf_buffer_N.bin`` names
  would collide across links), pre-rotated by -90 deg about x: the COLLADA files are Z-up and
  trimesh writes their vertices unchanged, while Drake reads glTF as Y-up and turns it by +90 deg
  about x into its Z-up frames. `visual_bounds_check` compares the bounding boxes Drake sees
  for every visual and collision mesh in the link frames;
- both URDFs (``panda.urdf`` with mesh collisions, ``panda_collision.urdf`` with spheres and
  cylinders) rewritten to point at the converted files by relative paths, the two finger joints
  made ``fixed`` at ``FINGER_OPENING`` (each finger 4 cm out, fully open: the model has no
  gripper state) and the ``<safety_controller>`` tags stripped; the SRDF is copied beside them.

The cache is ``$SNMODE_CACHE/panda-<hash>`` (else ``~/.cache/snmode-drake/panda-<hash>``), the
hash covering the source files and `CONVERTER_VERSION`. It is written into a temporary folder
beside it and renamed into place, so a crashed conversion leaves no half cache and concurrent
processes race harmlessly (the first rename wins, the others use its result).

Frames (see `PandaModel`): the base ``panda_link0`` is welded to the world at ``X_WB``; the
end-effector frame ``E`` is the URDF's ``panda_hand_tcp``: 0.1034 m along the hand's z from the
flange ``panda_link8`` (itself 0.107 m beyond the joint-7 axis), which puts its origin between
the fingertip pads. Its z axis points out of the gripper (approach), y is the fingers' closing
direction and x completes the right-handed frame; the hand is turned -45 deg about z against the
flange.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.metadata
import json
import math
import os
import shutil
import tempfile
import time
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.geometry import CollisionFilterDeclaration, GeometrySet, Mesh, SceneGraph
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    Frame,
    JointActuator,
    ModelInstanceIndex,
    PdControllerGains,
    RevoluteJoint,
)

# Bump when the converted files or the URDF rewrite change: the cache folder name changes with it.
CONVERTER_VERSION = 1
CACHE_ENV = "SNMODE_CACHE"
DISTRIBUTION = "example-robot-data"
SOURCE_SUBDIR = "cmeel.prefix/share/example-robot-data/robots/panda_description"
# Each fixed finger's offset along its (former) prismatic axis, m: the upper limit, fully open.
FINGER_OPENING = 0.04
URDFS = {"mesh": "panda.urdf", "primitive": "panda_collision.urdf"}
SRDF = "panda.srdf"

JOINT_NAMES: tuple[str, ...] = tuple(f"panda_joint{i}" for i in range(1, 8))
BASE_LINK = "panda_link0"
FLANGE_LINK = "panda_link8"
HAND_LINK = "panda_hand"
EE_LINK = "panda_hand_tcp"
# The usual Panda "ready" pose (franka_ros / MoveIt), rad.
Q_READY = np.array([0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4])

# glTF is Y-up: Drake maps glTF (x, y, z) to (x, -z, y), a +90 deg turn about x. Vertices that
# are already Z-up (COLLADA Z_UP, unchanged by trimesh) get the inverse turn before export.
_GLTF_PRE_ROTATION = np.array(
    [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
)
_MANIFEST = "manifest.json"


# --- the converted cache ----------------------------------------------------------------------
def panda_source_dir() -> Path:
    """The ``panda_description`` folder of the installed ``example-robot-data`` distribution.

    FileNotFoundError (saying what to install) when the distribution or the folder is missing."""
    try:
        dist = importlib.metadata.distribution(DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError:
        raise FileNotFoundError(
            f"panda: the PyPI package {DISTRIBUTION} is not installed (pip install "
            f"'{DISTRIBUTION}>=4', or the project's drake extra)"
        ) from None
    path = Path(dist.locate_file(SOURCE_SUBDIR))
    if not (path / "urdf" / URDFS["mesh"]).is_file():
        raise FileNotFoundError(
            f"panda: {DISTRIBUTION} {dist.version} has no Panda at {path} "
            f"(expected urdf/{URDFS['mesh']})"
        )
    return path


def _source_files(src: Path) -> list[Path]:
    files = [src / "urdf" / u for u in URDFS.values()] + [src / "srdf" / SRDF]
    files += sorted((src / "meshes" / "collision").glob("*.stl"))
    files += sorted((src / "meshes" / "visual").glob("*.dae"))
    return files


def source_hash(src: Path | None = None) -> str:
    """Hex digest (16 characters) of the Panda source files and `CONVERTER_VERSION`."""
    src = panda_source_dir() if src is None else Path(src)
    h = hashlib.sha256(f"snmode-drake panda converter {CONVERTER_VERSION}\n".encode())
    h.update(f"finger opening {FINGER_OPENING!r}\n".encode())
    for f in _source_files(src):
        h.update(f.relative_to(src).as_posix().encode() + b"\0")
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def cache_root(root: str | Path | None = None) -> Path:
    """``root``, else ``$SNMODE_CACHE``, else ``~/.cache/snmode-drake``."""
    if root is None:
        env = os.environ.get(CACHE_ENV, "").strip()
        root = env or Path.home() / ".cache" / "snmode-drake"
    return Path(root).expanduser()


def panda_cache(root: str | Path | None = None) -> Path:
    """The converted Panda (see the module docstring), converting it first if needed.

    Returns the folder holding ``panda.urdf``, ``panda_collision.urdf``, ``panda.srdf``,
    ``meshes/`` and ``manifest.json`` (source, versions, conversion time). Safe to call from
    concurrent processes."""
    src = panda_source_dir()
    base = cache_root(root)
    digest = source_hash(src)
    final = base / f"panda-{digest}"
    if _complete(final):
        return final
    base.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.tmp-", dir=base))
    try:
        _convert(src, tmp, digest)
        for _ in range(3):
            try:
                os.rename(tmp, final)
                return final
            except OSError:
                # Another process renamed its copy first (the target exists and is not empty):
                # use it. Or an incomplete folder (not written by this code, whose folders
                # appear whole) is in the way: move it aside and try again.
                if _complete(final):
                    return final
                stale = final.with_name(f".{final.name}.stale-{os.getpid()}")
                with contextlib.suppress(OSError):
                    os.rename(final, stale)
                    shutil.rmtree(stale, ignore_errors=True)
        raise OSError(f"panda: could not move the converted Panda into place at {final}")
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def _complete(folder: Path) -> bool:
    try:
        manifest = json.loads((folder / _MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return all((folder / f).is_file() for f in manifest.get("files", []))


def _convert(src: Path, out: Path, digest: str) -> None:
    import trimesh
    from trimesh.exchange.gltf import export_gltf

    start = time.perf_counter()
    written: list[str] = []
    (out / "meshes" / "collision").mkdir(parents=True)
    (out / "meshes" / "visual").mkdir(parents=True)
    for stl in sorted((src / "meshes" / "collision").glob("*.stl")):
        rel = f"meshes/collision/{stl.stem}.obj"
        mesh = trimesh.load(stl, force="mesh")
        (out / rel).write_text(trimesh.exchange.obj.export_obj(mesh), encoding="utf-8")
        written.append(rel)
    for dae in sorted((src / "meshes" / "visual").glob("*.dae")):
        rel = f"meshes/visual/{dae.stem}.gltf"
        scene = trimesh.load(dae, force="scene")
        scene.apply_transform(_GLTF_PRE_ROTATION)
        files = export_gltf(scene, embed_buffers=True)
        if set(files) != {"model.gltf"}:
            raise RuntimeError(f"panda: glTF export of {dae.name} wrote {sorted(files)}")
        (out / rel).write_bytes(files["model.gltf"])
        written.append(rel)
    for urdf in URDFS.values():
        _rewrite_urdf(src / "urdf" / urdf, out / urdf)
        written.append(urdf)
    shutil.copyfile(src / "srdf" / SRDF, out / SRDF)
    written.append(SRDF)
    dist = importlib.metadata.distribution(DISTRIBUTION)
    manifest = {
        "source": str(src),
        "source_distribution": f"{DISTRIBUTION} {dist.version}",
        "source_hash": digest,
        "converter_version": CONVERTER_VERSION,
        "trimesh": importlib.metadata.version("trimesh"),
        "finger_opening_m": FINGER_OPENING,
        "conversion_seconds": round(time.perf_counter() - start, 3),
        "files": written,
    }
    # Written last: a folder with a manifest naming files that all exist is complete.
    (out / _MANIFEST).write_text(json.dumps(manifest, indent=2), encoding="utf-8")


def _rewrite_urdf(src: Path, dst: Path) -> None:
    tree = ET.parse(src)
    robot = tree.getroot()
    for mesh in robot.iter("mesh"):
        name = Path(mesh.get("filename", "")).name
        stem, suffix = os.path.splitext(name)
        if suffix == ".dae":
            mesh.set("filename", f"meshes/visual/{stem}.gltf")
        elif suffix == ".stl":
            mesh.set("filename", f"meshes/collision/{stem}.obj")
        else:
            raise RuntimeError(f"panda: {src.name}: unexpected mesh file {name!r}")
    for joint in robot.iter("joint"):
        for tag in joint.findall("safety_controller"):
            joint.remove(tag)
        if joint.get("name", "").startswith("panda_finger_joint"):
            axis = np.array(joint.find("axis").get("xyz").split(), dtype=float)
            origin = joint.find("origin")
            xyz = np.array(origin.get("xyz").split(), dtype=float) + FINGER_OPENING * axis
            origin.set("xyz", " ".join(repr(float(v)) for v in xyz))
            joint.set("type", "fixed")
            for tag in ("axis", "limit", "mimic", "dynamics"):
                for e in joint.findall(tag):
                    joint.remove(e)
    robot.insert(
        0,
        ET.Comment(
            f" Converted by snmode-drake diagrams/panda.py (converter {CONVERTER_VERSION}) from "
            f"{DISTRIBUTION} {src.name}: meshes .dae -> .gltf, .stl -> .obj, finger joints fixed "
            f"at {FINGER_OPENING} m, safety_controller tags removed. "
        ),
    )
    ET.indent(tree)
    tree.write(dst, encoding="utf-8", xml_declaration=True)


def srdf_disabled_pairs(srdf: str | Path) -> list[tuple[str, str]]:
    """The ``<disable_collisions link1= link2=>`` pairs of an SRDF file, in file order."""
    root = ET.parse(srdf).getroot()
    return [(e.get("link1"), e.get("link2")) for e in root.iter("disable_collisions")]


def visual_bounds_check(root: str | Path | None = None) -> dict[str, dict[str, list[float]]]:
    """Axis-aligned bounds (m, in the link frame) that Drake sees for each converted visual
    ``.gltf`` and collision ``.obj`` (convex hulls): ``{link: {"visual_min", "visual_max",
    "collision_min", "collision_max"}}``. A wrongly oriented glTF shows as swapped y/z ranges."""
    folder = panda_cache(root)
    out: dict[str, dict[str, list[float]]] = {}
    for obj in sorted((folder / "meshes" / "collision").glob("*.obj")):
        gltf = folder / "meshes" / "visual" / f"{obj.stem}.gltf"
        row = {}
        for kind, path in (("visual", gltf), ("collision", obj)):
            hull = Mesh(str(path)).GetConvexHull()
            v = np.array([hull.vertex(i) for i in range(hull.num_vertices())])
            row[f"{kind}_min"] = v.min(axis=0).tolist()
            row[f"{kind}_max"] = v.max(axis=0).tolist()
        out[obj.stem] = row
    return out


# --- adding the Panda to a plant --------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class PandaModel:
    """What `add_panda` added. Frames belong to the plant; arrays are float64, one entry per arm
    joint in ``joint_names`` order (joint 1 .. 7).

    - ``ee_frame``: ``panda_hand_tcp``, the tool centre point between the fingertip pads (see
      the module docstring); ``flange_frame``: ``panda_link8``; ``hand_frame``: ``panda_hand``.
    - ``q_lower``/``q_upper`` (rad), ``v_max`` (rad/s), ``effort_max`` (N m): the URDF limits.
    - ``q_ready``: the ready pose, also set as the joints' default positions.
    - ``filtered_pairs``: the SRDF link pairs whose collisions were filtered (empty when the
      plant has no SceneGraph).
    """

    model_instance: ModelInstanceIndex
    base_frame: Frame
    ee_frame: Frame
    flange_frame: Frame
    hand_frame: Frame
    joints: tuple[RevoluteJoint, ...]
    actuators: tuple[JointActuator, ...]
    joint_names: tuple[str, ...]
    q_lower: np.ndarray
    q_upper: np.ndarray
    v_max: np.ndarray
    effort_max: np.ndarray
    q_ready: np.ndarray
    collision: str
    urdf: Path
    filtered_pairs: tuple[tuple[str, str], ...]


def add_panda(
    plant: MultibodyPlant,
    scene_graph: SceneGraph | None = None,
    *,
    X_WB: RigidTransform | None = None,
    collision: str = "mesh",
    pd_gains: tuple[Sequence[float], Sequence[float]] | None = None,
    model_name_prefix: str = "",
    cache: str | Path | None = None,
) -> PandaModel:
    """Add the Panda arm with its (fixed, open) hand to ``plant`` (not yet finalized).

    - ``X_WB``: pose of the base ``panda_link0`` in the world; the base is welded there
      (default identity).
    - ``collision``: ``"mesh"`` (the converted convex collision meshes) or ``"primitive"``
      (spheres and cylinders, ``panda_collision.urdf``; faster queries). Visuals are the same.
    - One `JointActuator` per arm joint (the URDF has no ``<transmission>``), effort limits from
      the URDF; ``pd_gains = (kp, kd)`` (7 each) also sets the actuators' PD gains, for the
      plant's desired-state input port.
    - The SRDF's ``disable_collisions`` pairs become SceneGraph collision filters
      (`CollisionFilterDeclaration.ExcludeBetween`), on ``scene_graph`` or the one the plant is
      registered with; nothing is filtered when the plant has no geometry source.
    - ``model_name_prefix``: scope for the model instance name (to add several Pandas).
    - ``cache``: root folder of the converted cache (default `cache_root`).
    """
    if plant.is_finalized():
        raise ValueError("add_panda: the plant is already finalized")
    if collision not in URDFS:
        raise ValueError(
            f"add_panda: collision must be one of {', '.join(URDFS)}, got {collision!r}"
        )
    folder = panda_cache(cache)
    parser = Parser(plant, scene_graph, model_name_prefix)
    (model,) = parser.AddModels(str(folder / URDFS[collision]))
    sg = scene_graph if scene_graph is not None else parser.scene_graph()

    X_WB = RigidTransform() if X_WB is None else X_WB
    base_frame = plant.GetFrameByName(BASE_LINK, model)
    plant.WeldFrames(plant.world_frame(), base_frame, X_WB)

    joints = tuple(plant.GetJointByName(n, model) for n in JOINT_NAMES)
    lower = np.array([j.position_lower_limits()[0] for j in joints])
    upper = np.array([j.position_upper_limits()[0] for j in joints])
    vmax = np.array([j.velocity_upper_limits()[0] for j in joints])
    effort = _urdf_efforts(folder / URDFS[collision])
    if pd_gains is not None:
        kp, kd = (np.asarray(g, dtype=np.float64).reshape(-1) for g in pd_gains)
        if kp.shape != (7,) or kd.shape != (7,):
            raise ValueError(f"add_panda: pd_gains needs 7 kp and 7 kd, got {kp.shape}, {kd.shape}")
    actuators = []
    for i, j in enumerate(joints):
        a = plant.AddJointActuator(j.name(), j, float(effort[j.name()]))
        if pd_gains is not None:
            a.set_controller_gains(PdControllerGains(p=float(kp[i]), d=float(kd[i])))
        actuators.append(a)
        j.set_default_angle(float(Q_READY[i]))

    pairs: list[tuple[str, str]] = []
    if sg is not None and plant.geometry_source_is_registered():
        manager = sg.collision_filter_manager()
        for a, b in srdf_disabled_pairs(folder / SRDF):
            ga = plant.GetCollisionGeometriesForBody(plant.GetBodyByName(a, model))
            gb = plant.GetCollisionGeometriesForBody(plant.GetBodyByName(b, model))
            if ga and gb:
                manager.Apply(
                    CollisionFilterDeclaration().ExcludeBetween(GeometrySet(ga), GeometrySet(gb))
                )
            pairs.append((a, b))

    return PandaModel(
        model_instance=model,
        base_frame=base_frame,
        ee_frame=plant.GetFrameByName(EE_LINK, model),
        flange_frame=plant.GetFrameByName(FLANGE_LINK, model),
        hand_frame=plant.GetFrameByName(HAND_LINK, model),
        joints=joints,
        actuators=tuple(actuators),
        joint_names=JOINT_NAMES,
        q_lower=lower,
        q_upper=upper,
        v_max=vmax,
        effort_max=np.array([effort[n] for n in JOINT_NAMES]),
        q_ready=Q_READY.copy(),
        collision=collision,
        urdf=folder / URDFS[collision],
        filtered_pairs=tuple(pairs),
    )


def _urdf_efforts(urdf: Path) -> dict[str, float]:
    out = {}
    for joint in ET.parse(urdf).getroot().iter("joint"):
        limit = joint.find("limit")
        if limit is not None and limit.get("effort") is not None:
            out[joint.get("name")] = float(limit.get("effort"))
    return out
