"""Offscreen pictures of a team from saved states (MuJoCo's renderer; ``MUJOCO_GL=egl`` on a
machine without a screen). Kinematic replay: each frame sets the joint angles and the load pose
of one logged step and runs the forward kinematics; nothing is simulated again."""

from __future__ import annotations

import mujoco
import numpy as np

from ..errors import CoopmanipError
from ..geometry import Array, matrix_to_quat, rpy_to_matrix
from .mujoco_plant import MujocoPlant


def render_states(
    plant: MujocoPlant,
    q: Array,
    x_L: Array,
    width: int = 480,
    height: int = 360,
    distance_m: float | None = None,
    azimuth_deg: float = 120.0,
    elevation_deg: float = -25.0,
    times: Array | None = None,
    x_ref: Array | None = None,
    highlight: Array | None = None,
) -> list[Array]:
    """One RGB image (height, width, 3) per row of q (K, N) and x_L (K, 6: [p_L; rpy]), seen
    by a free camera aimed at the load's initial position (distance: 3 x the bases' radius
    unless given). With ``times`` (K,), obstacles are placed where they were at each time;
    with ``x_ref`` (K, 6), the reference pose is drawn as a translucent ghost of the load;
    with ``highlight`` (K,), the joint of that team index (-1: none) is marked red.
    Raises CoopmanipError when MuJoCo cannot open an offscreen context."""
    m, d = plant.model, plant.data
    try:
        renderer = mujoco.Renderer(m, height, width)
    except Exception as exc:  # no GL context: say how to get one
        raise CoopmanipError(
            f"MuJoCo cannot render offscreen ({exc}); on a machine without a screen set "
            "MUJOCO_GL=egl (or osmesa)"
        ) from exc
    p0 = np.asarray(plant.team.spec.load_position0_m, float)
    bases = np.array([a.base_position_m for a in plant.team.spec.arms], float)
    cam = mujoco.MjvCamera()
    cam.lookat[:] = p0
    cam.distance = distance_m or 3.0 * float(np.linalg.norm(bases[:, :2] - p0[:2], axis=1).max())
    cam.azimuth, cam.elevation = azimuth_deg, elevation_deg
    qa, la = plant.qadr, plant.load_qadr
    joint_of = {int(m.jnt_qposadr[j]): j for j in range(m.njnt)}
    load_geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] == plant.load_body]
    box = m.geom_size[load_geoms[0]].copy() if load_geoms else np.full(3, 0.1)
    frames = []
    saved = d.qpos.copy()
    try:
        for k in range(len(q)):
            d.qpos[qa] = q[k]
            d.qpos[la : la + 3] = x_L[k, :3]
            d.qpos[la + 3 : la + 7] = matrix_to_quat(rpy_to_matrix(x_L[k, 3:]))
            if times is not None and plant.obstacles:
                plant.place_obstacles(float(times[k]))
            mujoco.mj_kinematics(m, d)
            renderer.update_scene(d, cam)
            _add_floor(renderer.scene, bases, p0)
            if x_ref is not None:
                _add_geom(renderer.scene, mujoco.mjtGeom.mjGEOM_BOX, box, x_ref[k, :3],
                          rpy_to_matrix(x_ref[k, 3:]), (0.25, 0.65, 1.0, 0.3))  # fmt: skip
            if highlight is not None and highlight[k] >= 0:
                j = joint_of[int(qa[int(highlight[k])])]
                _add_geom(renderer.scene, mujoco.mjtGeom.mjGEOM_SPHERE, np.full(3, 0.05),
                          d.xanchor[j], np.eye(3), (1.0, 0.1, 0.1, 0.85))  # fmt: skip
            frames.append(renderer.render().copy())
    finally:
        d.qpos[:] = saved
        mujoco.mj_forward(m, d)
        renderer.close()
    return frames


def _add_geom(
    scene: mujoco.MjvScene, kind: int, size: Array, pos: Array, mat: Array, rgba: tuple
) -> None:
    """A picture-only geometry in the scene (the ghost of the reference, a marker)."""
    if scene.ngeom >= scene.maxgeom:
        return
    mujoco.mjv_initGeom(scene.geoms[scene.ngeom], type=kind, size=np.asarray(size, float),
                        pos=np.asarray(pos, float), mat=np.asarray(mat, float).ravel(),
                        rgba=np.array(rgba, np.float32))  # fmt: skip
    scene.ngeom += 1


def _add_floor(scene: mujoco.MjvScene, bases: Array, p0: Array) -> None:
    """A grey floor under the bases (a picture aid: the plant itself has no floor)."""
    if scene.ngeom >= scene.maxgeom:
        return
    half = 1.5 * float(np.linalg.norm(bases[:, :2] - p0[:2], axis=1).max()) + 0.3
    mujoco.mjv_initGeom(
        scene.geoms[scene.ngeom],
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=np.array([half, half, 0.05]),
        pos=np.array([p0[0], p0[1], float(bases[:, 2].min())]),
        mat=np.eye(3).ravel(),
        rgba=np.array([0.35, 0.37, 0.4, 1.0], np.float32),
    )
    scene.ngeom += 1
