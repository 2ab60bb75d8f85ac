"""The joint-space PD with gravity compensation, readable (numpy).

Each arm i tracks the joint motion that carries its grasp frame with the load's reference, to
first order about the measured configuration (differential inverse kinematics through the grasp
map G_i^T, the load twist -> grasp-frame twist, and J_i^+ = J_i^T (J_i J_i^T)^-1):

  e_P = x_r - x_L (attitude wrapped),  e_D = dx_r - dx_L,  dx_L = [v_L; deta]
  e_q,i  = J_i^+ G_i^T [e_P,lin; T e_P,ang]      (the joint error that closes the pose error)
  dq_r,i = J_i^+ G_i^T [dx_r,lin; T dx_r,ang]    (the joint rates of the reference twist)
  h      = G^+ b_L                               (each arm's share of the load's weight)
  tau    = b_R + J^T h + K_p e_q + K_d (dq_r - dq)

K_p = diag(B_jj) omega^2 and K_d = 2 zeta omega diag(B_jj), with B_jj each joint's inertia where
the run starts (fixed then: constant gains, as a lab would tune them joint by joint).
b_R = C dgamma + g_R: the arms' nonlinear effects (gravity and Coriolis), so that with the
gravity compensation at rest the PD's equilibrium is at zero error. No integral action and no
estimate: a load or arm model error leaves a steady offset of about (error torque) / K_p. The
compiled form (coopmanip.control.pd.kernel) is held to this one by the registry's generated
test (tests/test_compiled_laws.py).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...geometry import Array, wrap_angle
from ...model.team import TeamModel, TeamQuantities, TeamState
from ..base import Controller, ControllerInternal
from ..command import Command
from ..compiled_law import CompiledLaw, f64
from ..law import LawTerms
from ..reference import Reference
from .kernel import PDParams, pd_law


class PDController(Controller):
    """Joint-space PD with gravity compensation (module docstring)."""

    kind = "pd"
    adaptive = False
    implementation = "reference"
    name = "pd"  # type: ignore[assignment]
    integral_size = 6  # type: ignore[assignment]  # (no integral action: e_I stays zero)
    integrates_error = False

    def __init__(
        self,
        team: TeamModel,
        reference: Reference,
        natural_frequency_rad_s: float = 50.0,
        damping_ratio: float = 1.0,
        gravity_compensation: bool = True,
    ):
        self.team, self.reference = team, reference
        self.omega, self.zeta = float(natural_frequency_rad_s), float(damping_ratio)
        self.gravity_compensation = bool(gravity_compensation)
        self.kp: Array | None = None  # (fixed by start: module docstring)
        self.kd: Array | None = None
        self.internal = self.initial_internal()

    def start(self, s: TeamState) -> None:
        """Fix each joint's gains from its inertia at the state the run starts from."""
        b = np.diag(self.team.update(s).B).copy()
        self.kp, self.kd = b * self.omega**2, b * (2.0 * self.zeta * self.omega)

    def no_compiled_form(self) -> str:
        return "needs start(s) first (the joint gains come from the inertia at the start)"

    def initial_internal(self) -> ControllerInternal:
        return ControllerInternal(np.zeros(6), np.zeros(6 * self.team.n + self.team.N))

    def compiled_law(self) -> CompiledLaw | None:
        if self.kp is None or self.kd is None:
            return None
        N = self.team.N
        rec = PDParams(f64(self.kp, N, "kp"), f64(self.kd, N, "kd"), self.gravity_compensation)
        return CompiledLaw(pd_law, rec, self.name)

    def evaluate(
        self, s: TeamState, t: float, internal: ControllerInternal, q: TeamQuantities | None = None
    ) -> tuple[Any, Array, Array]:
        if q is None:
            q = self.team.update(s)
        if self.kp is None or self.kd is None:  # (a first step without start: fixed here)
            self.start(s)
        assert self.kp is not None and self.kd is not None
        tm = self.team
        x_r, dx_r, _ = self.reference(t)
        e_P = x_r - s.x_L
        e_P[3:] = wrap_angle(e_P[3:])
        e_D = dx_r - np.concatenate([s.v_L[:3], q.deta])
        pose = np.concatenate([e_P[:3], q.T @ e_P[3:]])
        twist = np.concatenate([dx_r[:3], q.T @ dx_r[3:]])
        e_q, dq_r = np.zeros(tm.N), np.zeros(tm.N)
        for i, sl in enumerate(tm.arm_slices):
            Ji = q.J[6 * i : 6 * i + 6, sl]
            GiT = q.G[:, 6 * i : 6 * i + 6].T
            Jp = Ji.T @ np.linalg.inv(Ji @ Ji.T)
            e_q[sl] = Jp @ (GiT @ pose)
            dq_r[sl] = Jp @ (GiT @ twist)
        h = q.G_pinv @ q.b_L if self.gravity_compensation else np.zeros(6 * tm.n)
        tau = self.kp * e_q + self.kd * (dq_r - s.dq)
        if self.gravity_compensation:
            tau = tau + q.b_R + q.J.T @ h
        e_I = internal.e_I
        terms = LawTerms.vectors(np.concatenate([e_I, e_P, e_D]), e_I, e_P, e_D, -e_P, e_D)
        cmd = Command.without_estimate(h, tau, terms, x_r, dx_r)
        return cmd, np.zeros(6), np.zeros(6 * tm.n + tm.N)
