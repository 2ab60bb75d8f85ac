"""Built-in teams: the paper's two-Jaco2 scene, and general ring placements for n arms."""

from __future__ import annotations

from typing import Any

import numpy as np

from .arms import ArmDescription, builtin_arm
from .load import Grasp, LoadSpec, face_grasp_rotation
from .team import ArmMount, TeamSpec

PAPER_LOAD_MASS_KG = 2.117
PAPER_LOAD_INERTIA = (0.0297, 0.0316, 0.0440)
PAPER_BOX_M = (0.36, 0.35, 0.22)


def paper_load() -> LoadSpec:
    """The paper's load: m = 2.117 kg, I_b = diag(0.0297, 0.0316, 0.0440) kg m^2."""
    return LoadSpec.create(PAPER_LOAD_MASS_KG, PAPER_LOAD_INERTIA, PAPER_BOX_M)


def ring_team(
    arms: list[ArmDescription],
    load: LoadSpec,
    *,
    base_radius_m: float = 0.75,
    load_height_m: float = 0.35,
    first_angle_rad: float = 0.0,
    up_axis_g: tuple[float, float, float] | None = None,
) -> TeamSpec:
    """n arms on a circle around the load, each facing the centre, grasping the load's side.

    Arm i stands at angle a_i = first_angle + 2 pi i / n, at ``base_radius_m`` from the load's
    vertical axis, and grasps the point of the load's box boundary in that direction, at CoM
    height, with its approach axis horizontal towards the centre.
    """
    n = len(arms)
    half = np.asarray(load.box_size_m) / 2.0
    mounts, grasps = [], []
    for i, desc in enumerate(arms):
        a = first_angle_rad + 2.0 * np.pi * i / n
        d = np.array([np.cos(a), np.sin(a), 0.0])
        # distance from the CoM to the box boundary along d (box centred at the CoM offset)
        scale = np.min(half[:2] / np.maximum(np.abs(d[:2]), 1e-12))
        r_b = d * scale + np.asarray(load.box_offset_b_m) * np.array([0, 0, 1.0])
        up_g = up_axis_g if up_axis_g is not None else _default_up_axis(desc)
        R_lg = face_grasp_rotation(
            d, np.array([0.0, 0.0, 1.0]), np.array(desc.approach_axis), np.array(up_g)
        )
        grasps.append(Grasp.create(r_b, R_lg, field=f"grasps[{i}]"))
        base_pos = d * base_radius_m
        base_rpy = np.array([0.0, 0.0, a + np.pi])  # facing the centre
        mounts.append(ArmMount(desc, base_pos, base_rpy))
    return TeamSpec(
        tuple(mounts), tuple(grasps), load, np.array([0.0, 0.0, load_height_m]), np.zeros(3)
    )


def _default_up_axis(desc: ArmDescription) -> tuple[float, float, float]:
    if desc.up_axis is not None:
        return desc.up_axis
    a = np.asarray(desc.approach_axis)
    # any grasp-frame axis orthogonal to the approach axis
    cand = np.eye(3)[int(np.argmin(np.abs(a)))]
    u = cand - a * (a @ cand)
    return tuple(u / np.linalg.norm(u))  # type: ignore[return-value]


def paper_team(**kw: Any) -> TeamSpec:
    """The paper's test bench: two Jaco2 arms facing each other across the 2.117 kg load."""
    jaco = builtin_arm("jaco2")
    return ring_team([jaco, jaco], paper_load(), **kw)
