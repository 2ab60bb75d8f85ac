"""Baseline controllers with the interface of the adaptive controller (step, evaluate, reset).

``TraditionalController``: the load-pose controller with open-loop torque allocation that the
paper contrasts case B against (theory §4, case B; the classical computed-torque
cooperative scheme, e.g. Erhart & Hirche, IEEE T-RO 2015, for the load distribution):

  ddx_cmd = ddx_r + K_D e_D + K_P e_P + K_I e_I        (load-pose PID, case B's K from G4..G6)
  dv_L    = TT ddx_cmd + dTT dx_L                      (v_L = TT dx_L)
  h       = G^+ (M dv_L + b_L)                          (minimum-norm grasp wrenches)
  J_i ddgamma_i = G_i^T dv_L + [omega x (omega x r_i); 0] - dJ_i dgamma_i   (rigid grasp)
  tau     = B ddgamma + C dgamma + g_R + J^T h

The other baseline, the framework without the kernel projection of disturbances, is
``AdaptiveController(..., disturbance_map="identity")``.
"""

from __future__ import annotations

from typing import Any, Literal, NamedTuple

import numpy as np
from numba import njit

from ...geometry import Array, wrap_angle
from ...model.team import TeamModel, TeamQuantities, TeamState
from ..allocation import WithAllocation
from ..base import Controller, ControllerInternal
from ..command import Command
from ..compiled_law import CompiledLaw, f64
from ..gains import TABLE_I_B, GainsB, backstepping_diagonals, merged_table, paper_gains_b
from ..law import LawTerms
from ..reference import Reference
from ..rigid_grasp import rigid_grasp_torques
from .kernel import traditional_kernel


class TraditionalParams(NamedTuple):
    """The traditional controller's compiled parameters: the load PID's diagonals K_I, K_P,
    K_D and case B's G4, G5 (6,)."""

    K_I: Array
    K_P: Array
    K_D: Array
    G4: Array
    G5: Array


@njit(cache=True)
def traditional_law(m, xr, dxr, ddxr, e_I, u_hat, P):  # noqa: N803
    """The traditional controller's compiled law (coopmanip.control.compiled_law's
    signature); it has no estimate."""
    u, e_P, e_D, z1, z2 = traditional_kernel(
        m.offs, m.mass, m.T, m.dT, m.deta, m.I_w, m.b_L, m.G, m.Gp, m.J, m.dJ, m.B, m.b_R, m.r,
        m.p_L, m.eta, m.v_L, m.q, m.dq, m.q_nom, xr, dxr, ddxr, e_I, P.K_I, P.K_P, P.K_D, P.G4,
        P.G5,
    )  # fmt: skip
    return u, np.zeros(u_hat.shape[0]), e_P, e_D, z1, z2, np.zeros(u_hat.shape[0])


class TraditionalConfig(WithAllocation):
    """``controller.kind: traditional``: the computed-torque baseline (module docstring), with
    case B's load gains (Table I, G4-G6) and their overrides."""

    kind: Literal["traditional"] = "traditional"
    gains_b: dict[str, dict[str, Any]] | None = None

    def build(self, team: TeamModel, reference: Reference) -> TraditionalController:
        dofs = [sl.stop - sl.start for sl in team.arm_slices]
        gains = GainsB.from_kinds(merged_table(TABLE_I_B, self.gains_b), team.n, dofs)
        return TraditionalController(team, reference, gains)


class TraditionalController(Controller):
    """Computed-torque load-pose PID with open-loop torque allocation (module docstring)."""

    kind = "traditional"
    adaptive = False
    implementation = "reference"
    integral_size = 6  # type: ignore[assignment]

    def __init__(self, team: TeamModel, reference: Reference, gains: GainsB | None = None):
        dofs = [sl.stop - sl.start for sl in team.arm_slices]
        self.team = team
        self.reference = reference
        self.gains = gains if gains is not None else paper_gains_b(team.n, dofs)
        self.gains.check(team.n, team.N)
        g = self.gains
        self.K_I, self.K_P, self.K_D, _, _ = backstepping_diagonals(g.G4, g.G5, g.G6)
        self.internal = self.initial_internal()

    name = "traditional"

    def initial_internal(self) -> ControllerInternal:
        return ControllerInternal(np.zeros(6), np.zeros(6 * self.team.n + self.team.N))

    def compiled_law(self) -> CompiledLaw:
        g = self.gains
        rec = TraditionalParams(f64(self.K_I, 6), f64(self.K_P, 6), f64(self.K_D, 6),
                                f64(g.G4, 6), f64(g.G5, 6))  # fmt: skip
        return CompiledLaw(traditional_law, rec, self.name)

    def evaluate(
        self, s: TeamState, t: float, internal: ControllerInternal, q: TeamQuantities | None = None
    ) -> tuple[Command, Array, Array]:
        if q is None:
            q = self.team.update(s)
        n, N = self.team.n, self.team.N
        x_r, dx_r, ddx_r = self.reference(t)
        dx_L = np.concatenate([s.v_L[:3], q.deta])
        e_P = x_r - s.x_L
        e_P[3:] = wrap_angle(e_P[3:])
        e_D = dx_r - dx_L
        e_I = internal.e_I
        ddx_cmd = ddx_r + self.K_D * e_D + self.K_P * e_P + self.K_I * e_I
        dv_L = q.TT @ ddx_cmd + q.dTT @ dx_L
        h = q.G_pinv @ (q.M @ dv_L + q.b_L)
        tau = rigid_grasp_torques(self.team, q, s, dv_L, h)
        g = self.gains
        z1 = -g.G4 * e_I - e_P
        z2 = -g.G5 * z1 + e_I + g.G4 * e_P + e_D
        terms = LawTerms.vectors(np.concatenate([e_I, e_P, e_D]), e_I, e_P, e_D, z1, z2)
        cmd = Command.without_estimate(h, tau, terms, x_r, dx_r)
        return cmd, e_P, np.zeros(6 * n + N)
