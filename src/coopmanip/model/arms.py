"""Arm models loaded from URDF: built-in Kinova Jaco2 (``j2s6s200``), UR5, Franka Panda and
UFactory xArm7 (7-DoF), or any user URDF.

One URDF feeds both the controller's Pinocchio model and the MuJoCo plant (which is built from
the parsed Pinocchio model, see :mod:`coopmanip.plant.mujoco_plant`). Before parsing, each URDF
is rewritten once:

- every link and joint name is prefixed (``arm0/``...), so that several copies of one arm can
  share one model;
- ``continuous`` joints become ``revolute`` joints with their URDF limits (or +-2 pi when none
  are given), so that the joint state is one angle and one rate per joint (Pinocchio would
  otherwise represent them as unit complex numbers, nq = 2, nv = 1);
- every movable joint off the chain from the root to the grasp frame (a gripper's fingers: the
  Panda's two prismatic finger joints, one of them a mimic joint) becomes a ``fixed`` joint at
  its locked opening: 0 when the joint's range holds it (the Panda's fingers closed), else the
  limit nearest to 0. A rigid grasp holds the fingers still, so they are part of the last link's
  body; the arm's joints are exactly the chain's. A mimic joint on the chain itself cannot be
  one independent joint and is refused;
- visual and collision elements are dropped (the dynamics need none; the plant builds its own
  simple collision geometry).
"""

from __future__ import annotations

import functools
import glob
import os
import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import ConfigError, ModelError

_ROBOTS_SUBDIR = os.path.join("share", "example-robot-data", "robots")


@functools.cache
def example_robot_data_dir() -> Path:
    """The ``robots`` folder that the ``example-robot-data`` wheel installs (a cmeel prefix).

    ``COOPMANIP_ROBOTS_DIR`` overrides the search.
    """
    env = os.environ.get("COOPMANIP_ROBOTS_DIR")
    if env:
        return Path(env)
    for base in sys.path:
        cand = os.path.join(base, "cmeel.prefix", _ROBOTS_SUBDIR)
        if os.path.isdir(cand):
            return Path(cand)
    hits = glob.glob(os.path.join(sys.prefix, "**", _ROBOTS_SUBDIR), recursive=True)
    if hits:
        return Path(hits[0])
    raise ModelError(
        "example-robot-data is not installed (no 'cmeel.prefix/share/example-robot-data' on "
        "sys.path); install it with `pip install example-robot-data`, or set "
        "COOPMANIP_ROBOTS_DIR to its robots folder"
    )


@dataclass(frozen=True)
class ArmDescription:
    """What a URDF-described arm is, independent of where it stands.

    Attributes:
        name: a short identifier ("jaco2", "ur5", or a user's).
        urdf_path: path to the URDF file.
        grasp_frame: name of the frame (link) that grasps the load, as spelled in the URDF.
        approach_axis: unit vector, in the grasp frame, that points out of the gripper into the
            object (Jaco2: +x of ``j2s6s200_end_effector``; UR5: +z of ``tool0``).
        capsule_radius_m: radius of the plant's collision capsules along the links [m].
        up_axis: unit vector, in the grasp frame, orthogonal to the approach axis, that points
            up in a side grasp (None: the grasp-frame axis least aligned with the approach
            axis, made orthogonal to it).
        nominal_q: a comfortable joint configuration (used to seed IK and as IK posture), shape
            (n_joints,), or None for the mid-range of the joint limits.
    """

    name: str
    urdf_path: Path
    grasp_frame: str
    approach_axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    capsule_radius_m: float = 0.04
    nominal_q: tuple[float, ...] | None = None
    up_axis: tuple[float, float, float] | None = None


def _jaco2() -> ArmDescription:
    root = example_robot_data_dir()
    return ArmDescription(
        name="jaco2",
        urdf_path=root / "kinova_description" / "robots" / "kinova.urdf",
        grasp_frame="j2s6s200_end_effector",
        approach_axis=(1.0, 0.0, 0.0),
        capsule_radius_m=0.035,
        # An elbow-up configuration inside every joint limit, in front of the base.
        nominal_q=(0.0, 3.5, 1.8, 0.0, 3.0, 0.0),
    )


def _ur5() -> ArmDescription:
    root = example_robot_data_dir()
    return ArmDescription(
        name="ur5",
        urdf_path=root / "ur_description" / "urdf" / "ur5_robot.urdf",
        grasp_frame="tool0",
        approach_axis=(0.0, 0.0, 1.0),
        capsule_radius_m=0.05,
        nominal_q=(0.0, -1.6, 1.6, -1.6, -1.6, 0.0),
    )


def _panda() -> ArmDescription:
    root = example_robot_data_dir()
    return ArmDescription(
        name="panda",
        urdf_path=root / "panda_description" / "urdf" / "panda.urdf",
        # the tool centre point between the fingers, 0.1034 m along the hand's z
        grasp_frame="panda_hand_tcp",
        approach_axis=(0.0, 0.0, 1.0),
        capsule_radius_m=0.06,
        up_axis=(0.0, 1.0, 0.0),  # the fingers open vertically: 0.27 rad more joint margin
        # Franka's "ready" posture: every joint well inside its range
        nominal_q=(0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785),
    )


def _xarm7() -> ArmDescription:
    root = example_robot_data_dir()
    return ArmDescription(
        name="xarm7",
        urdf_path=root / "xarm_description" / "urdf" / "xarm7.urdf",
        grasp_frame="link_eef",
        approach_axis=(0.0, 0.0, 1.0),
        capsule_radius_m=0.05,
        nominal_q=(0.0, 0.3, 0.0, 1.2, 0.0, 0.9, 0.0),
    )


BUILTIN_ARMS = {"jaco2": _jaco2, "ur5": _ur5, "panda": _panda, "xarm7": _xarm7}


def builtin_arm(name: str) -> ArmDescription:
    """The built-in arm ``name`` ("jaco2", "ur5", "panda" or "xarm7")."""
    try:
        return BUILTIN_ARMS[name]()
    except KeyError:
        raise ConfigError(
            "arm",
            name,
            f"unknown arm; built-in arms are {sorted(BUILTIN_ARMS)}, or give "
            "'urdf' and 'grasp_frame' for your own",
        ) from None


def custom_arm(
    urdf_path: str | Path,
    grasp_frame: str,
    *,
    name: str | None = None,
    approach_axis: tuple[float, float, float] = (0.0, 0.0, 1.0),
    capsule_radius_m: float = 0.04,
    nominal_q: tuple[float, ...] | None = None,
) -> ArmDescription:
    """A user's arm from its URDF path and the name of its grasp frame (checked on load)."""
    p = Path(urdf_path)
    if not p.is_file():
        raise ConfigError("urdf", str(urdf_path), "no such file")
    a = np.asarray(approach_axis, dtype=float)
    if a.shape != (3,) or not np.isfinite(a).all() or np.linalg.norm(a) < 1e-9:
        raise ConfigError("approach_axis", approach_axis, "a non-zero 3-vector")
    if not (np.isfinite(capsule_radius_m) and capsule_radius_m > 0):
        raise ConfigError("capsule_radius_m", capsule_radius_m, "a positive length in metres")
    return ArmDescription(
        name=name or p.stem,
        urdf_path=p,
        grasp_frame=grasp_frame,
        approach_axis=tuple(a / np.linalg.norm(a)),  # type: ignore[arg-type]
        capsule_radius_m=capsule_radius_m,
        nominal_q=nominal_q,
    )


def prepared_urdf(desc: ArmDescription, prefix: str) -> str:
    """The URDF text of ``desc`` rewritten as described in the module docstring.

    Raises:
        ModelError: the file is not a URDF, or has no link named ``desc.grasp_frame``.
    """
    try:
        tree = ET.parse(desc.urdf_path)
    except (ET.ParseError, OSError) as exc:
        raise ModelError(f"cannot read URDF {desc.urdf_path}: {exc}") from exc
    robot = tree.getroot()
    if robot.tag != "robot":
        raise ModelError(f"{desc.urdf_path} is not a URDF (root element <{robot.tag}>)")
    chain = chain_joint_names(robot, desc.grasp_frame, str(desc.urdf_path))
    for joint in robot.findall("joint"):
        if joint.get("type") in _MOVABLE and joint.get("name") not in chain:
            _lock(joint)
    for link in robot.findall("link"):
        link.set("name", prefix + link.get("name", ""))
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    for joint in robot.findall("joint"):
        joint.set("name", prefix + joint.get("name", ""))
        for tag in ("parent", "child"):
            ref = joint.find(tag)
            if ref is not None:
                ref.set("link", prefix + ref.get("link", ""))
        mimic = joint.find("mimic")
        if mimic is not None:
            mimic.set("joint", prefix + mimic.get("joint", ""))
        if joint.get("type") == "continuous":
            joint.set("type", "revolute")
            lim = joint.find("limit")
            if lim is None:
                lim = ET.SubElement(joint, "limit", effort="0", velocity="0")
            lo = float(lim.get("lower", "0") or 0)
            hi = float(lim.get("upper", "0") or 0)
            if not hi > lo:
                lim.set("lower", str(-2 * np.pi))
                lim.set("upper", str(2 * np.pi))
    # Drop transmission/gazebo elements: irrelevant to the dynamics.
    for tag in ("transmission", "gazebo"):
        for el in robot.findall(tag):
            robot.remove(el)
    return ET.tostring(robot, encoding="unicode")


_MOVABLE = ("revolute", "continuous", "prismatic")


def chain_joint_names(robot: ET.Element, grasp_frame: str, where: str) -> set[str]:
    """Names of the movable joints on the chain from the URDF's root to ``grasp_frame``.

    Raises:
        ConfigError: no link ``grasp_frame``, or a mimic joint on the chain (it would not be an
            independent joint of the arm).
    """
    parent_joint = {}
    for joint in robot.findall("joint"):
        child = joint.find("child")
        if child is not None:
            parent_joint[child.get("link")] = joint
    links = {link.get("name") for link in robot.findall("link")}
    if grasp_frame not in links:
        raise ConfigError(
            "grasp_frame",
            grasp_frame,
            f"no such link in {Path(where).name}; links are {sorted(x for x in links if x)}",
        )
    names: set[str] = set()
    link: str | None = grasp_frame
    seen = 0
    while link in parent_joint and seen <= len(parent_joint):
        joint = parent_joint[link]
        if joint.get("type") in _MOVABLE:
            if joint.find("mimic") is not None:
                raise ConfigError(
                    "grasp_frame",
                    grasp_frame,
                    f"joint {joint.get('name')} of {Path(where).name} is a mimic joint on the "
                    "chain to the grasp frame; an arm's joints must be independent (grasp on a "
                    "link before it)",
                )
            names.add(joint.get("name", ""))
        parent = joint.find("parent")
        link, seen = (parent.get("link") if parent is not None else None), seen + 1
    return names


def _lock(joint: ET.Element) -> None:
    """Make a movable joint off the grasp chain ``fixed`` at its locked opening (the module
    docstring): its origin moved by that displacement along (prismatic) or about (revolute) its
    axis."""
    lim = joint.find("limit")
    lo = float(lim.get("lower", "0") or 0) if lim is not None else 0.0
    hi = float(lim.get("upper", "0") or 0) if lim is not None else 0.0
    value = 0.0 if (lo <= 0.0 <= hi or hi <= lo) else (lo if abs(lo) < abs(hi) else hi)
    if value != 0.0:
        axis_el = joint.find("axis")
        axis_text = axis_el.get("xyz", "1 0 0") if axis_el is not None else "1 0 0"
        axis = np.array([float(x) for x in axis_text.split()])
        origin = joint.find("origin")
        if origin is None:
            origin = ET.SubElement(joint, "origin", xyz="0 0 0", rpy="0 0 0")
        xyz = np.array([float(x) for x in origin.get("xyz", "0 0 0").split()])
        rpy = np.array([float(x) for x in origin.get("rpy", "0 0 0").split()])
        rot = pin.rpy.rpyToMatrix(*rpy)
        if joint.get("type") == "prismatic":
            xyz = xyz + rot @ axis * value
        else:
            rpy = pin.rpy.matrixToRpy(rot @ pin.exp3(axis / np.linalg.norm(axis) * value))
        origin.set("xyz", " ".join(repr(float(x)) for x in xyz))
        origin.set("rpy", " ".join(repr(float(x)) for x in rpy))
    joint.set("type", "fixed")
    for tag in ("limit", "mimic", "axis", "dynamics", "safety_controller", "calibration"):
        for el in joint.findall(tag):
            joint.remove(el)


@functools.cache
def movable_joint_count(urdf_path: str, grasp_frame: str | None = None) -> int:
    """Number of the arm's joints in a URDF, without building a model (for checks when a
    scenario is loaded): the one-DoF joints (revolute, continuous, prismatic) on the chain to
    ``grasp_frame``, or every one when no grasp frame is given."""
    try:
        robot = ET.parse(urdf_path).getroot()
    except (ET.ParseError, OSError) as exc:
        raise ModelError(f"cannot read URDF {urdf_path}: {exc}") from exc
    if grasp_frame is not None:
        return len(chain_joint_names(robot, grasp_frame, urdf_path))
    return sum(j.get("type") in _MOVABLE for j in robot.findall("joint"))
