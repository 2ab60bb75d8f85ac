"""Initial configuration: inverse kinematics that puts every grasp frame on its grasp.

Uses pink (Pinocchio-based differential IK with joint limits, QP backend daqp) on the whole
team model at once, in two phases: (1) frame tasks plus a posture task towards each arm's
nominal configuration, which selects a comfortable IK branch; (2) frame tasks alone, which
converge to machine precision (a redundant arm's posture is then the one phase (1) left).
Several seeds are tried; the solution kept is the one whose smallest singular value over the
arms' J_i is largest, unless a reference path is given and that solution comes closer than
PATH_MARGIN_RAD to a joint limit somewhere along it: then the seed with the most joint-limit
margin along the path is kept (:func:`path_limit_margin` follows the path from each start by
Newton steps on the grasp poses, a redundant arm holding its start posture in its null space,
as the controllers' posture task does). A path that leaves the joint range from every seed is
refused (IKError naming the joint and the time).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import pink
import pinocchio as pin
from pink.tasks import FrameTask, PostureTask

from ..errors import IKError
from ..geometry import Array
from .team import TeamModel

# the least joint-limit margin along the path that the best-conditioned IK branch must keep;
# below it, the branch with the most margin along the path is taken instead
PATH_MARGIN_RAD = 0.05


@dataclass(frozen=True)
class IKResult:
    """Attributes:
    q: joint angles, (N,). position_error_m / orientation_error_rad: largest over the arms.
    sigma_min: smallest singular value of each J_i at q, (n,). limit_margin_rad: smallest
    distance of any joint to its limit. iterations: total solver iterations.
    path_margin_rad: smallest distance of any joint to its limit along the reference path
    (path_limit_margin; None without a path). path_margin_joint / path_margin_time_s: where.
    """

    q: Array
    position_error_m: float
    orientation_error_rad: float
    sigma_min: Array
    limit_margin_rad: float
    iterations: int
    path_margin_rad: float | None = None
    path_margin_joint: int | None = None
    path_margin_time_s: float | None = None


def _pose_errors(team: TeamModel, q: Array) -> tuple[float, float]:
    poses = team.grasp_poses(q)
    ep, eo = 0.0, 0.0
    for i, oMf in enumerate(poses):
        target = team.spec.T_world_grasp0(i)
        err = pin.log6(target.inverse() * oMf).vector
        ep = max(ep, float(np.linalg.norm(oMf.translation - target.translation)))
        eo = max(eo, float(np.linalg.norm(err[3:])))
    return ep, eo


def sigma_min_per_arm(team: TeamModel, q: Array) -> Array:
    """Smallest singular value of each arm's J_i at q, (n,)."""
    return np.array(
        [np.linalg.svd(team.arm_jacobian(q, i), compute_uv=False).min() for i in range(team.n)]
    )


def _solve_from(team: TeamModel, q0: Array, max_iter: int) -> tuple[Array, int]:
    model, data = team.model, team.model.createData()
    conf = pink.Configuration(model, data, q0.copy())
    frames = []
    for i, name in enumerate(team.grasp_frame_names):
        t = FrameTask(name, position_cost=1.0, orientation_cost=0.5)
        t.set_target(team.spec.T_world_grasp0(i))
        frames.append(t)
    posture = PostureTask(cost=1e-2)
    posture.set_target(q0.copy())
    dt = 0.05
    it = 0
    for phase_tasks, n_iter in ((frames + [posture], max_iter // 2), (frames, max_iter // 2)):
        for _ in range(n_iter):
            it += 1
            v = pink.solve_ik(
                conf, phase_tasks, dt, solver="daqp", damping=1e-12, safety_break=False
            )
            q = pin.integrate(model, conf.q, v * dt)
            q = np.clip(q, team.q_lower, team.q_upper)
            step = np.abs(q - conf.q).max()
            conf.update(q)
            if phase_tasks is frames and step < 1e-13:
                break
    return conf.q.copy(), it


def follow_path(
    team: TeamModel, q0: Array, path: Sequence[tuple[float, pin.SE3]], newton_steps: int = 4
) -> Iterator[tuple[float, Array]]:
    """(t, q) at each pose of ``path`` ((t, world pose of the load) pairs, in time order):
    the configuration whose grasps follow the load from q0 (at the path's first pose).

    Each pose's grasp targets are reached by Newton steps from the previous configuration
    (dq_i = J_i^+ e_i + (I - J_i^+ J_i)(q0_i - q_i), e_i the grasp frame's pose error in its
    own frame): the null-space term holds a redundant arm near its start posture, as the
    controllers' posture task does. Joint limits are not enforced."""
    model, data = team.model, team.model.createData()
    q = np.asarray(q0, float).copy()
    grasps = [pin.SE3(np.asarray(g.R_load_grasp), np.asarray(g.r_b_m)) for g in team.spec.grasps]
    for t, load_pose in path:
        targets = [load_pose * g for g in grasps]
        for _ in range(newton_steps):
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            dq = np.zeros(team.N)
            for i, (fid, sl) in enumerate(zip(team.grasp_frame_ids, team.arm_slices, strict=True)):
                err = pin.log6(data.oMf[fid].inverse() * targets[i]).vector
                Ji = pin.getFrameJacobian(model, data, fid, pin.LOCAL)[:, sl]
                Jp = np.linalg.pinv(Ji)
                dq[sl] = Jp @ err + (np.eye(sl.stop - sl.start) - Jp @ Ji) @ (q0[sl] - q[sl])
            q = q + dq
        yield float(t), q.copy()


def path_limit_margin(
    team: TeamModel, q0: Array, path: Sequence[tuple[float, pin.SE3]], newton_steps: int = 4
) -> tuple[float, int, float]:
    """(margin [rad], joint, time [s]): the smallest distance of any joint to its limit while
    the grasps follow the load along ``path`` from q0 (follow_path). A negative margin says
    how far the path leaves the range."""
    best = (np.inf, -1, 0.0)
    for t, q in follow_path(team, q0, path, newton_steps):
        gaps = np.minimum(q - team.q_lower, team.q_upper - q)
        j = int(np.argmin(gaps))
        if gaps[j] < best[0]:
            best = (float(gaps[j]), j, float(t))
    return best


def solve_initial_configuration(
    team: TeamModel,
    *,
    seeds: int = 6,
    rng_seed: int = 0,
    position_tol_m: float = 1e-9,
    orientation_tol_rad: float = 1e-8,
    max_iter: int = 400,
    path: Sequence[tuple[float, pin.SE3]] | None = None,
) -> IKResult:
    """Joint angles that place every grasp frame on its grasp at the initial load pose; with
    a reference path ((t, load pose) pairs), one with joint-limit margin along it (module
    docstring).

    Raises:
        IKError: no seed reached the tolerances inside the joint limits (the message gives the
            residual, typically a grasp out of reach), or the path leaves a joint's range from
            every seed that reached them.
    """
    rng = np.random.default_rng(rng_seed)
    q_nom = team.nominal_configuration()
    found: list[IKResult] = []
    worst_err = (np.inf, np.inf)
    for k in range(seeds):
        q0 = q_nom if k == 0 else q_nom + rng.normal(scale=0.3, size=team.N)
        q0 = np.clip(q0, team.q_lower, team.q_upper)
        q, it = _solve_from(team, q0, max_iter)
        ep, eo = _pose_errors(team, q)
        if ep > position_tol_m or eo > orientation_tol_rad:
            worst_err = min(worst_err, (ep, eo))
            continue
        smin = sigma_min_per_arm(team, q)
        margin = float(np.min(np.minimum(q - team.q_lower, team.q_upper - q)))
        found.append(IKResult(q, ep, eo, smin, margin, it))
    if not found:
        raise IKError(
            f"inverse kinematics could not reach the grasps from {seeds} seeds "
            f"(best residual {worst_err[0]:.3g} m, {worst_err[1]:.3g} rad); the grasp is "
            "probably out of reach: move the arm bases or the load's initial pose"
        )
    found.sort(key=lambda r: -float(r.sigma_min.min()))  # the best-conditioned first
    if path is None:
        return found[0]
    scored = []
    for res in found:
        m, j, t = path_limit_margin(team, res.q, path)
        scored.append(dataclasses.replace(res, path_margin_rad=m, path_margin_joint=j,
                                          path_margin_time_s=t))  # fmt: skip
        if m >= PATH_MARGIN_RAD and res is found[0]:
            return scored[0]  # the best-conditioned branch has margin: keep it
    best = max(scored, key=lambda r: float(r.path_margin_rad or -np.inf))
    margin, joint = float(best.path_margin_rad or 0.0), int(best.path_margin_joint or 0)
    if margin < 0:
        arm = next(i for i, sl in enumerate(team.arm_slices) if sl.start <= joint < sl.stop)
        raise IKError(
            f"the reference path leaves the joint range from every IK branch found: at best, "
            f"joint {joint - team.arm_slices[arm].start} of arm {arm} passes its limit by "
            f"{-margin:.3g} rad at t = {best.path_margin_time_s:.2f} s; move the arm bases or "
            "the load, or shrink the reference's amplitude"
        )
    return best
