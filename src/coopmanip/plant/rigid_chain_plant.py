"""The rigid-chain plant (``plant.kind: rigid_chain``): the closed chain without compliance,
theory (11a) integrated directly, what the rigid-chain controller's proofs hold for (as the ideal
plant is for the paper's).

    M_t dv_L + b_t = A tau + w_ext,     A = G J^-T,  M_t = M + A B A^T      (11a)
    dgamma_i = J_i^-1 G_i^T v_L           (each grasp frame moves with the load)

The state y = [p_L (3), eta (3), v_L (6), gamma (N)] is integrated by RK4 with the input held
over each step; the joint rates are not states (the rigid grasps fix them), and the grasp
constraint holds to the integrator's accuracy (:meth:`RigidChainPlant.grasp_error`).

Redundant arms (n_i > 6, theory §14): the grasps fix only J_i dgamma_i = G_i^T v_L, the rest
is the arms' self-motion, so the state holds every joint rate, y = [p_L, eta, v_L, gamma,
dgamma (N)], with dv_L from (14a) and each arm's ddgamma_i = B_i^-1 (tau_i - b_R,i -
J_i^T h_i), h_i = Jbar_i^T (tau_i - b_R,i) - Lambda_i (G_i^T dv_L + dG_i^T v_L - dJ_i
dgamma_i): the unreduced dynamics, which keep J dgamma = G^T v_L in continuous time (RK4
keeps it to its accuracy: :meth:`RigidChainPlant.rate_error`). Only joint
torques act (clipped at the URDF effort limits, as MuJoCo's motors are) and an external load
wrench; joint-torque disturbances reach it through the torques, as on every plant. Its joint
torque sensors are exact (tau_sensed: the torque applied).
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from pydantic import Field

from ..config import Strict
from ..geometry import Array, rpy_rate_matrix
from ..model.rigid_chain import RigidChain, grasp_jacobian_blocks, rigid_chain
from ..model.team import TeamModel, TeamQuantities, TeamState
from .base import PlantInput, rk4_steps


class RigidChainConfig(Strict):
    """``plant.kind: rigid_chain`` (module docstring), RK4 at ``timestep_s``."""

    kind: Literal["rigid_chain"] = "rigid_chain"
    timestep_s: float = Field(0.001, gt=0, le=0.01, allow_inf_nan=False)

    def build(self, team: TeamModel, q0: Array, requirements: dict[str, Any]) -> RigidChainPlant:
        from ..errors import ConfigError

        if requirements.get("lockable_joints") or requirements.get("obstacles"):
            raise ConfigError(
                "plant.kind",
                "rigid_chain",
                "locked joints and collisions need the MuJoCo plant (plant.kind: mujoco)",
            )
        if "load_mass_kg" in requirements:
            raise ConfigError(
                "plant.kind", "rigid_chain", "a payload mismatch needs the MuJoCo plant"
            )
        return RigidChainPlant(team, q0, self.timestep_s)


class RigidChainPlant:
    """theory (11a) integrated by RK4 (module docstring).

    Args:
        team: the model whose equations are integrated. q0: joint angles of the initial grasp
            (normally from IK), (N,), with the load at rest at the team's initial pose.
        timestep_s: RK4 step [s].
    """

    def __init__(self, team: TeamModel, q0: Array, timestep_s: float = 0.001) -> None:
        self.team = team
        self.timestep_s = float(timestep_s)
        self._q0 = np.asarray(q0, float).copy()
        self.limits = team.torque_limits
        self.redundant = any(sl.stop - sl.start > 6 for sl in team.arm_slices)
        self.reset()

    def reset(self) -> None:
        t = self.team
        self.y = np.concatenate(
            [
                np.asarray(t.spec.load_position0_m, float),
                np.asarray(t.spec.load_rpy0_rad, float),
                np.zeros(6),
                self._q0,
                np.zeros(t.N if self.redundant else 0),
            ]
        )
        self.time_s = 0.0
        self._tau = np.zeros(t.N)

    # -- the chain's kinematics and dynamics ---------------------------------------------
    def state(self, y: Array) -> tuple[TeamState, TeamQuantities, RigidChain]:
        """The TeamState at y (joint rates from the load twist, or the state's own with
        redundant arms) with its model quantities and rigid-chain terms."""
        tm, N = self.team, self.team.N
        p, eta, v, q = y[:3], y[3:6], y[6:12], y[12 : 12 + N]
        if self.redundant:
            s = TeamState(q.copy(), y[12 + N : 12 + 2 * N].copy(), p.copy(), eta.copy(), v.copy())
            qq = tm.update(s)
            return s, qq, rigid_chain(qq, s, tm.arm_slices)
        s = TeamState(q.copy(), np.zeros(N), p.copy(), eta.copy(), v.copy())
        q0 = tm.update(s)  # J at q (dq does not enter J)
        grasp_jacobian_blocks(q0, tm.arm_slices)
        grasp_twists = q0.G.T @ v
        dq = np.empty(N)
        for i, sl in enumerate(tm.arm_slices):
            dq[sl] = np.linalg.solve(q0.J[6 * i : 6 * i + 6, sl], grasp_twists[6 * i : 6 * i + 6])
        s.dq = dq
        qq = tm.update(s)
        return s, qq, rigid_chain(qq, s, tm.arm_slices)

    def derivative(self, y: Array, u: PlantInput) -> Array:
        """dy/dt for the input u (torques clipped at the effort limits)."""
        s, q, rc = self.state(y)
        tau = np.clip(u.tau, -self.limits, self.limits)
        dv = rc.load_acceleration(tau, u.load_wrench_w)
        deta = np.linalg.solve(rpy_rate_matrix(s.eta_L), s.v_L[3:])
        if not self.redundant:
            return np.concatenate([s.v_L[:3], deta, dv, s.dq])
        omega = s.v_L[3:]
        ddq = np.empty(self.team.N)
        for i, sl in enumerate(self.team.arm_slices):
            Ji, Bi = q.J[6 * i : 6 * i + 6, sl], q.B[sl, sl]
            Jbar = rc.J_inv[sl, 6 * i : 6 * i + 6]  # Jbar_i (J_i^-1 for a 6-DoF arm)
            Lam = Jbar.T @ Bi @ Jbar
            a = q.G[:, 6 * i : 6 * i + 6].T @ dv
            a[:3] += np.cross(omega, np.cross(omega, q.r[i]))
            a -= q.dJ[6 * i : 6 * i + 6, sl] @ s.dq[sl]
            free = tau[sl] - q.b_R[sl]
            h = Jbar.T @ free - Lam @ a
            ddq[sl] = np.linalg.solve(Bi, free - Ji.T @ h)
        return np.concatenate([s.v_L[:3], deta, dv, s.dq, ddq])

    def rate_error(self) -> float:
        """Largest |J_i dgamma_i - G_i^T v_L| [m/s, rad/s]: the velocity constraint the
        integration of a redundant team keeps only to its accuracy (0 for 6-DoF arms, whose
        rates are computed from it)."""
        s, q, _ = self.state(self.y)
        return float(np.abs(q.J @ s.dq - q.G.T @ s.v_L).max())

    # -- the Plant protocol -------------------------------------------------------------
    def measure(self) -> TeamState:
        s, _, _ = self.state(self.y)
        s.tau_sensed = self._tau.copy()
        return s

    def step(self, u: PlantInput, n_steps: int = 1) -> None:
        self._tau = np.clip(u.tau, -self.limits, self.limits)
        rk4_steps(self, PlantInput(self._tau, None, u.load_wrench_w), n_steps)

    def applied_torque(self) -> Array:
        return self._tau.copy()

    def grasp_error(self) -> float:
        """Largest distance [m] between a grasp frame (forward kinematics) and its grasp point
        on the load (the constraint the integration keeps only to its accuracy)."""
        s, q, _ = self.state(self.y)
        p_r = s.p_L + q.r.ravel().reshape(-1, 3)
        return float(np.abs(q.p.reshape(-1, 3) - p_r).max())
