"""Case A (paper III-A): track the load pose and the grasp-point positions (theory §4).

x = [x_L; p] in R^S, S = 6 + 3n; dx/dt = W v with W = blkdiag(TT^-1, J_p);
e = [e_I; e_P; e_D] in R^(3S).

  Gamma   = [G1 + G3 G2 G1 + G3 | G2 G1 + G3 G1 + G3 G2 + 2 I | G1 + G2 + G3 (+ dW W^+)]
  Gamma_a = [G2 G1 + I | G1 + G2 | I]
  phi     = ddx_r - dW W^+ dx_r      ("paper", with the dW W^+ term in Gamma)
          = ddx_r - dW v             ("exact", without it)
  Lambda  = [[G^+ M TT, 0], [J^T G^+ M TT, B J_p^+]]
  Lambda_d = [[TT^-1 M^-1 G, 0], [-J_p B^-1 J^T, J_p B^-1]]

Null space. With 6-DoF arms, J_p (3n x N) leaves each arm a 3-D null space (the grasp frame's
orientation) that case A does not control: on the ideal plant (no grasp constraint) the
null-space joint speed grows without bound while V_A still decreases (measured: 0 -> 440 rad/s
in 2.3 s on the paper's scene). In the physical plant the welds remove those directions. The
optional ``null_space_damping`` k adds tau_n = B (I - J_p^+ J_p)(-k dgamma), which changes
ddgamma only inside ker J_p and the load rows not at all, so the task-space closed loop, V_A and
its derivative are exactly those of the paper's law. Default 0 (the paper's law).
"""

from __future__ import annotations

import numpy as np

from ...errors import ConfigError
from ...geometry import Array, wrap_angle
from ...model.team import TeamQuantities, TeamState
from ..gains import GainsA, backstepping_diagonals
from ..law import LawTerms
from ..reference import grasp_point_reference

FEEDFORWARDS = ("exact", "paper")


class CaseA:
    """Error metric and law terms of case A for a team of n arms with N joints."""

    name = "a"

    def __init__(
        self,
        n: int,
        N: int,
        r_b: Array,
        gains: GainsA,
        feedforward: str = "exact",
        null_space_damping: float = 0.0,
    ):
        if feedforward not in FEEDFORWARDS:
            raise ConfigError("controller.feedforward", feedforward, f"one of {FEEDFORWARDS}")
        gains.check(n, N)
        self.n, self.N, self.S = n, N, 6 + 3 * n
        self.r_b = np.asarray(r_b, float)
        self.gains = gains
        self.feedforward = feedforward
        if not (np.isfinite(null_space_damping) and null_space_damping >= 0):
            raise ConfigError(
                "controller.null_space_damping", null_space_damping, "a non-negative rate [1/s]"
            )
        self.null_space_damping = float(null_space_damping)
        G1, G2, G3 = gains.G1, gains.G2, gains.G3
        # Diagonals of the three blocks of Gamma (without dW W^+) and of Gamma_a.
        self.K_I, self.K_P, self.K_D, self.A_I, self.A_P = backstepping_diagonals(G1, G2, G3)

    @property
    def integral_size(self) -> int:
        return self.S

    def terms(
        self, q: TeamQuantities, s: TeamState, e_I: Array, ref: tuple[Array, Array, Array]
    ) -> LawTerms:
        n, N, S = self.n, self.N, self.S
        x_Lr, dx_Lr, ddx_Lr = ref
        p_r, dp_r, ddp_r = grasp_point_reference(x_Lr, dx_Lr, ddx_Lr, self.r_b)
        x_r = np.concatenate([x_Lr, p_r])
        dx_r = np.concatenate([dx_Lr, dp_r])
        ddx_r = np.concatenate([ddx_Lr, ddp_r])
        J_p, dJ_p = q.J_p, q.dJ_p
        dx_L = np.concatenate([s.v_L[:3], q.deta])
        x = np.concatenate([s.p_L, s.eta_L, q.p])
        dx = np.concatenate([dx_L, J_p @ s.dq])
        e_P = x_r - x
        e_P[3:6] = wrap_angle(e_P[3:6])
        e_D = dx_r - dx
        e = np.concatenate([e_I, e_P, e_D])

        TT, TT_inv, dTT = q.TT, q.TT_inv, q.dTT
        J_p_pinv = J_p.T @ np.linalg.inv(J_p @ J_p.T)
        I_S = np.eye(S)
        Gamma = np.hstack([np.diag(self.K_I), np.diag(self.K_P), np.diag(self.K_D)])
        if self.feedforward == "paper":
            dWW = np.zeros((S, S))
            dWW[:6, :6] = -TT_inv @ dTT
            dWW[6:, 6:] = dJ_p @ J_p_pinv
            Gamma[:, 2 * S :] += dWW
            phi = ddx_r - dWW @ dx_r
        else:
            dWv = np.concatenate([-TT_inv @ dTT @ dx_L, dJ_p @ s.dq])
            phi = ddx_r - dWv
        Gamma_a = np.hstack([np.diag(self.A_I), np.diag(self.A_P), I_S])

        n6 = 6 * n
        GpMTT = q.G_pinv @ q.M @ TT
        Lambda = np.zeros((n6 + N, S))
        Lambda[:n6, :6] = GpMTT
        Lambda[n6:, :6] = q.J.T @ GpMTT
        Lambda[n6:, 6:] = q.B @ J_p_pinv
        B_inv = np.linalg.inv(q.B)
        Lambda_d = np.zeros((S, n6 + N))
        Lambda_d[:6, :n6] = TT_inv @ np.linalg.solve(q.M, q.G)
        Lambda_d[6:, :n6] = -J_p @ B_inv @ q.J.T
        Lambda_d[6:, n6:] = J_p @ B_inv

        G1, G2 = self.gains.G1, self.gains.G2
        z1 = -G1 * e_I - e_P
        z2 = -G2 * z1 + e_I + G1 * e_P + e_D
        tau_extra = None
        if self.null_space_damping > 0:
            null = s.dq - J_p_pinv @ (J_p @ s.dq)
            tau_extra = q.B @ (-self.null_space_damping * null)
        return LawTerms(e, Gamma, phi, Lambda, Lambda_d, Gamma_a, e_I, e_P, e_D, z1, z2, tau_extra)
