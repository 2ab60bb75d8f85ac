"""The rigid-grasp torque allocation shared by the computed-torque laws (the traditional
baseline, the decentralized baseline, the rigid-chain law): each arm accelerates with the load
and transmits its grasp wrench.

Redundant arms (n_i > 6 joints, theory §14): the grasp acceleration fixes J_i ddgamma_i only;
the rest, the arm's self-motion, is owned by a posture task. With the dynamically consistent
inverse Jbar_i = B_i^-1 J_i^T Lambda_i (Lambda_i = (J_i B_i^-1 J_i^T)^-1),

    ddgamma_i = Jbar_i a_i + (I - Jbar_i J_i) d0_i,   d0_i = K_p (q_nom,i - gamma_i) - K_d dgamma_i

(a_i the grasp acceleration above; K_p, K_d in coopmanip.control.gains, q_nom the team's
nominal posture, TeamModel.q_nominal). Then tau_i = B_i ddgamma_i + b_R,i + J_i^T h_i =
B_i Jbar_i a_i + b_R,i + J_i^T h_i + N_i^T B_i d0_i with N_i^T = I - J_i^T Jbar_i^T: the
posture enters as a null-space torque, which Jbar_i^T (and so A = G Jbar^T) does not see, so
the load's motion and the grasp wrenches are those of the square case. Arms of 6 joints are
solved as before (no posture term: there is no self-motion).
"""

from __future__ import annotations

import numpy as np

from ..geometry import Array
from ..model.rigid_chain import consistent_inverse
from ..model.team import TeamModel, TeamQuantities, TeamState
from .gains import POSTURE_KD_PER_S, POSTURE_KP_PER_S2


def rigid_grasp_torques(
    team: TeamModel, q: TeamQuantities, s: TeamState, dv_L: Array, h: Array
) -> Array:
    """Open-loop torque allocation for a rigid grasp, (N,): each arm accelerates with the load,
    J_i ddgamma_i = G_i^T dv_L + [omega x (omega x r_i); 0] - dJ_i dgamma_i (with the posture
    task in the null space of a redundant arm: module docstring), and transmits h_i:
    tau_i = B_i ddgamma_i + b_R,i + J_i^T h_i."""
    omega = s.v_L[3:]
    tau = np.empty(team.N)
    for i, sl in enumerate(team.arm_slices):
        r = q.r[i]
        a_grasp = dv_L.copy()
        a_grasp[:3] += np.cross(dv_L[3:], r) + np.cross(omega, np.cross(omega, r))
        Ji = q.J[6 * i : 6 * i + 6, sl]
        rhs = a_grasp - q.dJ[6 * i : 6 * i + 6, sl] @ s.dq[sl]
        Bi = q.B[sl, sl]
        ddq: Array
        if sl.stop - sl.start > 6:
            Jbar, _ = consistent_inverse(Ji, Bi)
            d0 = POSTURE_KP_PER_S2 * (team.q_nominal[sl] - s.q[sl]) - POSTURE_KD_PER_S * s.dq[sl]
            ddq = np.asarray(Jbar @ rhs + d0 - Jbar @ (Ji @ d0), dtype=np.float64)
        else:
            ddq = np.asarray(np.linalg.lstsq(Ji, rhs, rcond=None)[0], dtype=np.float64)
        tau[sl] = Bi @ ddq + q.b_R[sl] + Ji.T @ h[6 * i : 6 * i + 6]
    return tau
