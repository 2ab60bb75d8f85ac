"""The rigid load and the grasps on it (theory §1-§2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..geometry import Array, skew


def _vec(field: str, value: object, n: int) -> Array:
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(field, value, f"a list of {n} numbers") from None
    if a.shape != (n,) or not np.isfinite(a).all():
        raise ConfigError(field, value, f"a list of {n} finite numbers")
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class LoadSpec:
    """A rigid load. Its frame is at its centre of mass (CoM), axes along its box edges.

    Attributes:
        mass_kg: m > 0 [kg].
        inertia_b_kgm2: body-frame inertia about the CoM, symmetric positive definite, (3, 3).
        box_size_m: full edge lengths of the collision/visual box [m], (3,).
        box_offset_b_m: centre of the box relative to the CoM, body frame [m], (3,). The
            inertia is what is given, not the box's; the box is geometry only.
    """

    mass_kg: float
    inertia_b_kgm2: Array
    box_size_m: Array
    box_offset_b_m: Array

    @staticmethod
    def create(
        mass_kg: float,
        inertia_b_kgm2: object,
        box_size_m: object = (0.36, 0.35, 0.22),
        box_offset_b_m: object = (0.0, 0.0, 0.0),
    ) -> LoadSpec:
        """Validated constructor: raises :class:`ConfigError` naming the bad field."""
        try:
            m = float(mass_kg)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            raise ConfigError("load.mass_kg", mass_kg, "a positive number [kg]") from None
        if not (np.isfinite(m) and m > 0):
            raise ConfigError("load.mass_kg", mass_kg, "a positive number [kg]")
        inertia = np.array(inertia_b_kgm2, dtype=float)
        if inertia.shape == (3,):
            inertia = np.diag(inertia)
        if inertia.shape != (3, 3) or not np.isfinite(inertia).all():
            raise ConfigError(
                "load.inertia_b_kgm2", inertia_b_kgm2, "3 principal moments or a 3x3 matrix"
            )
        if not np.allclose(inertia, inertia.T, atol=1e-12):
            raise ConfigError("load.inertia_b_kgm2", inertia_b_kgm2, "a symmetric matrix")
        eig = np.linalg.eigvalsh(inertia)
        if eig.min() <= 0:
            raise ConfigError(
                "load.inertia_b_kgm2",
                inertia_b_kgm2,
                f"positive definite (its smallest eigenvalue is {eig.min():.3g})",
            )
        # Physical realisability: triangle inequality on the principal moments.
        if 2.0 * eig.max() > eig.sum() * (1 + 1e-9):
            raise ConfigError(
                "load.inertia_b_kgm2",
                inertia_b_kgm2,
                "physically realisable principal moments (each at most the sum of the others)",
            )
        inertia.setflags(write=False)
        box = _vec("load.box_size_m", box_size_m, 3)
        if (box <= 0).any():
            raise ConfigError("load.box_size_m", box_size_m, "three positive lengths [m]")
        return LoadSpec(m, inertia, box, _vec("load.box_offset_b_m", box_offset_b_m, 3))


@dataclass(frozen=True)
class Grasp:
    """Where and how arm i holds the load.

    Attributes:
        r_b_m: r_i^b, the grasp point relative to the load CoM in the load frame [m], (3,).
        R_load_grasp: orientation of the arm's grasp frame in the load frame, (3, 3).
    """

    r_b_m: Array
    R_load_grasp: Array

    @staticmethod
    def create(r_b_m: object, R_load_grasp: object, field: str = "grasp") -> Grasp:
        r = _vec(f"{field}.r_b_m", r_b_m, 3)
        R = np.array(R_load_grasp, dtype=float)
        if (
            R.shape != (3, 3)
            or not np.allclose(R.T @ R, np.eye(3), atol=1e-9)
            or np.linalg.det(R) < 0
        ):
            raise ConfigError(f"{field}.R_load_grasp", R_load_grasp, "a rotation matrix")
        R.setflags(write=False)
        return Grasp(r, R)


def face_grasp_rotation(
    outward_normal_b: Array, up_b: Array, approach_axis_g: Array, up_axis_g: Array
) -> Array:
    """R_load_grasp such that the gripper's approach axis points into the load (along
    ``-outward_normal_b``) and its ``up_axis_g`` points along ``up_b`` (projected), (3, 3)."""
    a_b = -np.asarray(outward_normal_b, float)
    a_b /= np.linalg.norm(a_b)
    u_b = np.asarray(up_b, float) - a_b * (a_b @ up_b)
    u_b /= np.linalg.norm(u_b)
    a_g = np.asarray(approach_axis_g, float) / np.linalg.norm(approach_axis_g)
    u_g = np.asarray(up_axis_g, float) - a_g * (a_g @ up_axis_g)
    u_g /= np.linalg.norm(u_g)
    Fb = np.column_stack([a_b, u_b, np.cross(a_b, u_b)])
    Fg = np.column_stack([a_g, u_g, np.cross(a_g, u_g)])
    return Fb @ Fg.T


def grasp_matrix_block(r_w: Array) -> Array:
    """G_i = [[I3, 0], [S(r_i), I3]], shape (6, 6), for the world vector r_i (theory §2)."""
    Gi = np.eye(6)
    Gi[3:, :3] = skew(r_w)
    return Gi
