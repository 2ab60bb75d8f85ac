"""Case B (paper III-B): track the load pose, with the joint speeds in the Lyapunov function
(theory §4).

x = x_L; e = [e_I; e_P; e_D; -dgamma] in R^(18+N).

  Gamma   = [[G4 + G6 G5 G4 + G6 | G5 G4 + G6 G4 + G6 G5 + 2 I | G4 + G5 + G6 - TT^-1 dTT | 0],
             [0 | G7]]
  Gamma_a = [[G5 G4 + I | G4 + G5 | I | 0], [0 | I_N]]
  phi     = [ddx_L,r + TT^-1 dTT dx_L,r; 0_N]
  Lambda  = [[G^+ M TT, 0], [J^T G^+ M TT, B]]
  Lambda_d = [[TT^-1 M^-1 G, 0], [-B^-1 J^T, B^-1]]
"""

from __future__ import annotations

import numpy as np

from ...geometry import Array, wrap_angle
from ...model.team import TeamQuantities, TeamState
from ..gains import GainsB, backstepping_diagonals
from ..law import LawTerms


class CaseB:
    """Error metric and law terms of case B for a team of n arms with N joints."""

    name = "b"
    feedforward = "exact"  # case B's printed feed-forward is exact (the load block of W is square)

    def __init__(self, n: int, N: int, gains: GainsB):
        gains.check(n, N)
        self.n, self.N = n, N
        self.gains = gains
        G4, G5, G6 = gains.G4, gains.G5, gains.G6
        self.K_I, self.K_P, self.K_D, self.A_I, self.A_P = backstepping_diagonals(G4, G5, G6)

    @property
    def integral_size(self) -> int:
        return 6

    def terms(
        self, q: TeamQuantities, s: TeamState, e_I: Array, ref: tuple[Array, Array, Array]
    ) -> LawTerms:
        n, N = self.n, self.N
        x_r, dx_r, ddx_r = ref
        dx_L = np.concatenate([s.v_L[:3], q.deta])
        e_P = x_r - s.x_L
        e_P[3:6] = wrap_angle(e_P[3:6])
        e_D = dx_r - dx_L
        e = np.concatenate([e_I, e_P, e_D, -s.dq])
        TT, TT_inv, dTT = q.TT, q.TT_inv, q.dTT
        TinvdT = TT_inv @ dTT
        Gamma = np.zeros((6 + N, 18 + N))
        Gamma[:6, 0:6] = np.diag(self.K_I)
        Gamma[:6, 6:12] = np.diag(self.K_P)
        Gamma[:6, 12:18] = np.diag(self.K_D) - TinvdT
        Gamma[6:, 18:] = np.diag(self.gains.G7)
        Gamma_a = np.zeros((6 + N, 18 + N))
        Gamma_a[:6, 0:6] = np.diag(self.A_I)
        Gamma_a[:6, 6:12] = np.diag(self.A_P)
        Gamma_a[:6, 12:18] = np.eye(6)
        Gamma_a[6:, 18:] = np.eye(N)
        phi = np.concatenate([ddx_r + TinvdT @ dx_r, np.zeros(N)])
        n6 = 6 * n
        GpMTT = q.G_pinv @ q.M @ TT
        Lambda = np.zeros((n6 + N, 6 + N))
        Lambda[:n6, :6] = GpMTT
        Lambda[n6:, :6] = q.J.T @ GpMTT
        Lambda[n6:, 6:] = q.B
        B_inv = np.linalg.inv(q.B)
        Lambda_d = np.zeros((6 + N, n6 + N))
        Lambda_d[:6, :n6] = TT_inv @ np.linalg.solve(q.M, q.G)
        Lambda_d[6:, :n6] = -B_inv @ q.J.T
        Lambda_d[6:, n6:] = B_inv
        G4, G5 = self.gains.G4, self.gains.G5
        z1 = -G4 * e_I - e_P
        z2 = -G5 * z1 + e_I + G4 * e_P + e_D
        return LawTerms(e, Gamma, phi, Lambda, Lambda_d, Gamma_a, e_I, e_P, e_D, z1, z2)
