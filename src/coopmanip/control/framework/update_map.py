"""Case A's update law (6) with the rigid chain's map in place of the ideal plant's Lambda_d
(``controller.update_map: rigid_chain``)."""

from __future__ import annotations

import numpy as np

from ...geometry import Array, skew
from ...model.rigid_chain import rigid_chain
from ...model.team import TeamModel, TeamQuantities, TeamState

# ruff: noqa: N806  (the paper's upper-case matrix names)


def rigid_chain_update_map(q: TeamQuantities, s: TeamState, team: TeamModel) -> Array:
    """Lambda_d of the paper's case A law on the rigid chain, (S, 6n+N), S = 6 + 3n: how the
    paper's disturbance u_d = [d; delta] accelerates case A's task x = [x_L; p] when the grasps
    are rigid. A grasp-wrench disturbance d pushes the load by G d and the arms back by -J^T d,
    whose load-space effect A J^T d = G d cancels it: on the rigid chain d moves nothing. A joint
    torque delta moves the load by M_t^-1 A delta; the load pose follows through TT^-1 and each
    grasp point through the linear rows of G_i^T = [I, -S(r_i)]:

        Lambda_d,rc = W M_t^-1 [0_(6 x 6n), A],   W = [TT^-1; G_p^T]   (S x 6)

    ``controller.update_map: rigid_chain`` puts it in place of the ideal plant's Lambda_d in
    update law (6); the control law (5) is unchanged."""
    rc = rigid_chain(q, s, team.arm_slices)
    n, N = team.n, team.N
    W = np.zeros((6 + 3 * n, 6))
    W[:6] = q.TT_inv
    for i in range(n):
        W[6 + 3 * i : 9 + 3 * i, :3] = np.eye(3)
        W[6 + 3 * i : 9 + 3 * i, 3:] = -skew(q.r[i])
    out = np.zeros((6 + 3 * n, 6 * n + N))
    out[:, 6 * n :] = W @ np.linalg.solve(rc.M_t, rc.A)
    return out
