"""The rigid-grasp torque allocation shared by the computed-torque laws (the traditional
baseline, the decentralized baseline, the rigid-chain law): each arm accelerates with the load
and transmits its grasp wrench."""

from __future__ import annotations

import numpy as np

from ..geometry import Array
from ..model.team import TeamModel, TeamQuantities, TeamState


def rigid_grasp_torques(
    team: TeamModel, q: TeamQuantities, s: TeamState, dv_L: Array, h: Array
) -> Array:
    """Open-loop torque allocation for a rigid grasp, (N,): each arm accelerates with the load,
    J_i ddgamma_i = G_i^T dv_L + [omega x (omega x r_i); 0] - dJ_i dgamma_i, and transmits h_i:
    tau_i = B_i ddgamma_i + b_R,i + J_i^T h_i."""
    omega = s.v_L[3:]
    tau = np.empty(team.N)
    for i, sl in enumerate(team.arm_slices):
        r = q.r[i]
        a_grasp = dv_L.copy()
        a_grasp[:3] += np.cross(dv_L[3:], r) + np.cross(omega, np.cross(omega, r))
        Ji = q.J[6 * i : 6 * i + 6, sl]
        rhs = a_grasp - q.dJ[6 * i : 6 * i + 6, sl] @ s.dq[sl]
        ddq = np.linalg.lstsq(Ji, rhs, rcond=None)[0]
        tau[sl] = q.B[sl, sl] @ ddq + q.b_R[sl] + Ji.T @ h[6 * i : 6 * i + 6]
    return tau
