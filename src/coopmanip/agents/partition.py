"""The paper's case A split by arm (theory §16): what agent i computes from its own arm, the
load state, the reference and the one 6-vector it receives.

Agent i holds its share of the controller's state: the load block of the integral e_I,L (6; an
identical copy in every agent while their load measurements agree), its grasp-point block
e_I,p,i (3), and its blocks of the estimate, d^_i (6) and delta^_i (d_i). Per period it
contributes c_i = G_i d^_i (6) to the all-reduce s = sum_j c_j, and from s computes

    tau_i = J_i^T (G^+)_i (M TT a_L + b_L - s) + B_i J_p,i^+ a_p,i + b_R,i + J_i^T d^_i - delta^_i
    dd^_i/dt     = -Gamma_d,i (G_i^T M^-1 TT^-T z_L - J_i B_i^-1 J_p,i^T z_p,i + Sigma_d,i d^_i)
    ddelta^_i/dt = -Gamma_delta,i (B_i^-1 J_p,i^T z_p,i + Sigma_delta,i delta^_i)

with a = Gamma e + phi split into its load rows a_L and arm i's grasp rows a_p,i (Gamma is
diagonal per row, and the paper feed-forward's dW W^+ is block-diagonal: the split is exact).
The base law (u^_d = 0) and the identity disturbance map need no s: nothing is exchanged.
:class:`CaseAShare` is that share; tests/test_agents.py holds it equal to the centralized law.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..control.reference import grasp_point_reference
from ..errors import ConfigError
from ..geometry import Array, wrap_angle
from ..model.team import TeamQuantities, TeamState


@dataclass
class ShareState:
    """Agent i's share of case A's state: e_I,L (6), e_I,p,i (3), d^_i (6), delta^_i (d_i)."""

    e_I_L: Array
    e_I_p: Array
    d_hat: Array
    delta_hat: Array


@dataclass(frozen=True)
class ShareOutput:
    """One period of agent i's share: its torques tau_i (d_i,) [N m] and grasp wrench h_i (6,),
    the rates of its state, and its rows of the errors (load rows then its grasp rows)."""

    tau: Array
    h: Array
    de_I_L: Array
    de_I_p: Array
    dd_hat: Array
    ddelta_hat: Array
    e_P: Array
    e_D: Array
    z1: Array
    z2: Array


class CaseAShare:
    """Agent ``arm``'s share of a case A :class:`~coopmanip.control.framework.controller.
    AdaptiveController` (module docstring); refuses a controller whose law does not split."""

    def __init__(self, controller: Any, arm: int):
        from ..control.framework.case_a import CaseA

        c = getattr(controller, "case", None)
        if not isinstance(c, CaseA):
            raise ConfigError("controller.case", getattr(c, "name", None), "a: case A splits")
        if getattr(controller, "update_map", "ideal") != "ideal":
            raise ConfigError(
                "controller.update_map",
                controller.update_map,
                "ideal: the rigid chain's map couples the arms",
            )
        team = controller.team
        self.team, self.arm, self.case = team, arm, c
        self.reference = controller.reference
        self.adaptive = bool(controller.adaptive)
        self.pd_identity = bool(controller.pd_identity)
        n, N = team.n, team.N
        self.sl = team.arm_slices[arm]
        rows = np.r_[0:6, 6 + 3 * arm : 9 + 3 * arm]  # its rows of x = [x_L; p]
        self.rows = rows
        self.K_I, self.K_P, self.K_D = c.K_I[rows], c.K_P[rows], c.K_D[rows]
        self.G1, self.G2 = np.asarray(c.gains.G1)[rows], np.asarray(c.gains.G2)[rows]
        gd = controller.gamma_d_eff
        sg = controller.sigma
        d_rows = np.r_[6 * arm : 6 * arm + 6]
        t_rows = 6 * n + np.r_[self.sl]
        self.gamma_d, self.sigma_d = gd[d_rows], sg[d_rows]
        self.gamma_t, self.sigma_t = gd[t_rows], sg[t_rows]
        self.paper_ff = c.feedforward == "paper"
        self.k_null = c.null_space_damping
        self.N = N
        # what stands in for the other arms' joints in the model update: a constant of the
        # model (never another arm's measurement); arm i's blocks do not depend on it
        self._q_others = np.asarray(team.q_nominal, float).copy()

    @property
    def exchanges(self) -> bool:
        """Whether this share needs s (an all-reduce of 6 numbers per period)."""
        return self.adaptive and not self.pd_identity

    def initial_state(self) -> ShareState:
        d = self.sl.stop - self.sl.start
        return ShareState(np.zeros(6), np.zeros(3), np.zeros(6), np.zeros(d))

    def quantities(self, q_i: Array, dq_i: Array, tracker: Array) -> TeamQuantities:
        """The model at arm i's own joints and the load state (tracker [p_L, eta_L, v_L])."""
        q = self._q_others.copy()
        dq = np.zeros(self.N)
        q[self.sl], dq[self.sl] = q_i, dq_i
        s = TeamState(q=q, dq=dq, p_L=tracker[:3], eta_L=tracker[3:6], v_L=tracker[6:12])
        return self.team.update(s)

    def contribution(self, qq: TeamQuantities, st: ShareState) -> Array:
        """c_i = G_i d^_i (6,): agent i's term of s."""
        if not self.exchanges:
            return np.zeros(6)
        i = self.arm
        return qq.G[:, 6 * i : 6 * i + 6] @ st.d_hat

    def output(
        self, qq: TeamQuantities, dq_i: Array, tracker: Array, t: float, st: ShareState, s: Array
    ) -> ShareOutput:
        """Agent i's torques, grasp wrench and state rates at time t, given s = sum_j G_j d^_j."""
        i, sl = self.arm, self.sl
        d_hat = st.d_hat if self.adaptive else np.zeros(6)
        delta_hat = st.delta_hat if self.adaptive else np.zeros_like(st.delta_hat)
        x_Lr, dx_Lr, ddx_Lr = self.reference(t)
        p_r, dp_r, ddp_r = grasp_point_reference(x_Lr, dx_Lr, ddx_Lr, self.team.r_b)
        pr, dpr, ddpr = (v[3 * i : 3 * i + 3] for v in (p_r, dp_r, ddp_r))
        J_i = qq.J[6 * i : 6 * i + 6, sl]
        Jp = J_i[:3]
        dJp = qq.dJ[6 * i : 6 * i + 3, sl]
        B_i = qq.B[sl, sl]
        Jp_pinv = Jp.T @ np.linalg.inv(Jp @ Jp.T)
        dx_L = np.concatenate([tracker[6:9], qq.deta])
        x_L = tracker[:6]
        e_P = np.concatenate([x_Lr - x_L, pr - qq.p[3 * i : 3 * i + 3]])
        e_P[3:6] = wrap_angle(e_P[3:6])
        e_D = np.concatenate([dx_Lr - dx_L, dpr - Jp @ dq_i])
        e_I = np.concatenate([st.e_I_L, st.e_I_p])
        dWL = -qq.TT_inv @ qq.dTT  # the load block of dW W^+
        a = self.K_I * e_I + self.K_P * e_P + self.K_D * e_D
        if self.paper_ff:
            dWp = dJp @ Jp_pinv
            a[:6] += dWL @ e_D[:6] + ddx_Lr - dWL @ dx_Lr
            a[6:] += dWp @ e_D[6:] + ddpr - dWp @ dpr
        else:
            a[:6] += ddx_Lr - dWL @ dx_L
            a[6:] += ddpr - dJp @ dq_i
        Gp_i = qq.G_pinv[6 * i : 6 * i + 6]
        load = qq.M @ qq.TT @ a[:6] + qq.b_L
        if self.pd_identity:
            h = Gp_i @ load - d_hat
            tau = J_i.T @ (Gp_i @ load) + B_i @ (Jp_pinv @ a[6:]) + qq.b_R[sl] - delta_hat
        else:
            h = Gp_i @ (load - (s if self.exchanges else np.zeros(6)))
            tau = J_i.T @ h + B_i @ (Jp_pinv @ a[6:]) + qq.b_R[sl] + J_i.T @ d_hat - delta_hat
        if self.k_null > 0:
            null = dq_i - Jp_pinv @ (Jp @ dq_i)
            tau = tau + B_i @ (-self.k_null * null)
        z1 = -self.G1 * e_I - e_P
        z2 = -self.G2 * z1 + e_I + self.G1 * e_P + e_D
        if self.adaptive:
            G_i = qq.G[:, 6 * i : 6 * i + 6]
            zL, zp = z2[:6], z2[6:]
            Binv_Jpt_zp = np.linalg.solve(B_i, Jp.T @ zp)
            MinvTTt_zL = np.linalg.solve(qq.M, qq.TT_inv.T @ zL)
            dd = -self.gamma_d * (G_i.T @ MinvTTt_zL - J_i @ Binv_Jpt_zp + self.sigma_d * d_hat)
            ddel = -self.gamma_t * (Binv_Jpt_zp + self.sigma_t * delta_hat)
        else:
            dd, ddel = np.zeros(6), np.zeros_like(delta_hat)
        return ShareOutput(tau, h, e_P[:6].copy(), e_P[6:].copy(), dd, ddel, e_P, e_D, z1, z2)
