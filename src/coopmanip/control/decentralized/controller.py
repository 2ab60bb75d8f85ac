"""A decentralized adaptive baseline after Culbertson, Slotine and Schwager, "Decentralized
Adaptive Control for Collaborative Manipulation of Rigid Bodies", IEEE T-RO 2021: every agent
keeps and adapts its own estimate of the load's inertial parameters and exchanges nothing with
the others; all use a common measurement of the load's state.

Our implementation (a Slotine-Li design on the load, written from the rigid-body equations;
simplifications against the paper are listed last). With s = v_L - v_r, v_r = [dp_r + lam_p e_p;
omega_r + lam_R e_R] (e_R the rotation vector of R_r R^T), and the regressor Y (6 x 7),

  Y(omega, v_r, dv_r) a = [m (dv_r,lin + g0 e_z); I_w domega_r + omega x (I_w omega_r)],
  a = [m, Ixx, Iyy, Izz, Ixy, Ixz, Iyz] (body frame, about the CoM),

agent i applies at the CoM the wrench F_i = Y a^_i - K_D s, i.e. h_i = G_i^-1 F_i at its grasp,
and adapts da^_i/dt = -Gamma Y^T s (a lower bound keeps m^_i >= 0). Summed over the team,
sum F_i = Y sum a^_i - n K_D s, and V = s^T M s / 2 + sum |a~_i|^2_Gamma^-1 / 2 does not grow
(omega x (I_w s) + I_w dot terms cancel: S(omega) I_w + I_w S(omega) is antisymmetric). Each
arm then applies tau_i = J_i^T h_i + B_i ddgamma_i + b_R,i with ddgamma_i from the rigid-grasp
kinematics of the reference acceleration dv_r (its own, locally known, arm model).

Simplifications: the agents know their grasp points r_i (the paper estimates them inside
a^_i), no friction terms, the common measurement is the CoM state (the paper allows an IMU
anywhere on the body), and de_R/dt ~ omega_r - omega in dv_r.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np
from numba import njit

from ...errors import ConfigError
from ...geometry import (
    Array,
    rotation_log,
    rpy_rate_matrix,
    rpy_rate_matrix_dot,
    rpy_to_matrix,
    skew,
    wrap_angle,
)
from ...model.team import GRAVITY_MPS2, TeamModel, TeamQuantities, TeamState
from ..allocation import WithAllocation
from ..base import Controller, ControllerInternal
from ..command import Command
from ..compiled_law import CompiledLaw, f64
from ..law import LawTerms, lyapunov_terms
from ..reference import Reference
from ..rigid_grasp import rigid_grasp_torques
from .kernel import decentralized_kernel

_E = [
    np.diag([1.0, 0, 0]),
    np.diag([0, 1.0, 0]),
    np.diag([0, 0, 1.0]),
    np.array([[0, 1.0, 0], [1.0, 0, 0], [0, 0, 0]]),
    np.array([[0, 0, 1.0], [0, 0, 0], [1.0, 0, 0]]),
    np.array([[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]]),
]


@dataclass(frozen=True)
class DecentralizedGains:
    """lam_p, lam_R [1/s]: sliding-surface slopes; K_D (6,): damping on s [N s/m, N m s/rad];
    Gamma (7,): adaptation gains; a0 (7,): each agent's initial estimate (default: none)."""

    lam_p: float = 5.0
    lam_R: float = 5.0
    K_D: tuple[float, ...] = (20.0, 20.0, 20.0, 1.0, 1.0, 1.0)
    Gamma: tuple[float, ...] = (2.0, 0.02, 0.02, 0.02, 0.01, 0.01, 0.01)
    a0: tuple[float, ...] = (0.0,) * 7

    def check(self) -> None:
        for name, v, size in (("K_D", self.K_D, 6), ("Gamma", self.Gamma, 7), ("a0", self.a0, 7)):
            a = np.asarray(v, float)
            if a.shape != (size,) or not np.isfinite(a).all():
                raise ConfigError(f"gains.{name}", v, f"{size} finite numbers")
        if min(self.K_D) <= 0 or min(self.Gamma) <= 0 or self.lam_p <= 0 or self.lam_R <= 0:
            raise ConfigError("gains", self, "lam_p, lam_R, K_D and Gamma must be positive")


def regressor(R: Array, omega: Array, dv_lin: Array, omega_r: Array, domega_r: Array) -> Array:
    """Y (6 x 7) with Y a = [m (dv_lin + g0 e_z); I_w domega_r + omega x (I_w omega_r)]."""
    Y = np.zeros((6, 7))
    Y[:3, 0] = dv_lin + np.array([0.0, 0.0, GRAVITY_MPS2])
    S = skew(omega)
    for k, E in enumerate(_E):
        Ew = R @ E @ R.T
        Y[3:, 1 + k] = Ew @ domega_r + S @ (Ew @ omega_r)
    return Y


class DecentralizedParams(NamedTuple):
    """The decentralized controller's compiled parameters (DecentralizedGains): the sliding
    surfaces' slopes, the damping K_D (6,) and the adaptation gains Gamma (7,)."""

    lam_p: float
    lam_R: float
    K_D: Array
    Gamma: Array


@njit(cache=True)
def decentralized_law(m, xr, dxr, ddxr, e_I, u_hat, P):  # noqa: N803
    """The decentralized controller's compiled law (coopmanip.control.compiled_law's
    signature); u^ holds the n agents' estimates."""
    u, du, e_P, e_D, z1, z2 = decentralized_kernel(
        m.offs, m.R, m.J, m.dJ, m.B, m.b_R, m.r, m.p_L, m.eta, m.v_L, m.deta, m.q, m.dq,
        m.q_nom, xr, dxr, ddxr, u_hat, P.lam_p, P.lam_R, P.K_D, P.Gamma, m.grav,
    )  # fmt: skip
    return u, du, e_P, e_D, z1, z2, u_hat


class DecentralizedConfig(WithAllocation):
    """``controller.kind: decentralized``: the decentralized adaptive baseline (module
    docstring), with DecentralizedGains' defaults."""

    kind: Literal["decentralized"] = "decentralized"

    def build(self, team: TeamModel, reference: Reference) -> DecentralizedAdaptiveController:
        return DecentralizedAdaptiveController(team, reference)


class DecentralizedAdaptiveController(Controller):
    """See the module docstring. Internal state: u_hat holds the n agents' estimates, (7n,)."""

    kind = "decentralized"
    adaptive = True
    implementation = "reference"
    name = "decentralized"  # type: ignore[assignment]
    integral_size = 6  # type: ignore[assignment]  # (no integral action: e_I stays zero)
    integrates_error = False

    def __init__(
        self, team: TeamModel, reference: Reference, gains: DecentralizedGains | None = None
    ):
        self.team = team
        self.reference = reference
        self.gains = gains or DecentralizedGains()
        self.gains.check()
        self.internal = self.initial_internal()

    def estimate_groups(self) -> list[tuple[str, int, int]]:
        return [(f"|a^_{i + 1}| arm {i + 1} (mass, m c, inertia)", 7 * i, 7 * i + 7)
                for i in range(self.team.n)]  # fmt: skip

    def initial_internal(self) -> ControllerInternal:
        a0 = np.tile(np.asarray(self.gains.a0, float), self.team.n)
        return ControllerInternal(np.zeros(6), a0)

    def compiled_law(self) -> CompiledLaw:
        g = self.gains
        rec = DecentralizedParams(float(g.lam_p), float(g.lam_R), f64(g.K_D, 6), f64(g.Gamma, 7))
        return CompiledLaw(decentralized_law, rec, self.name)

    def estimates(self, internal: ControllerInternal | None = None) -> Array:
        """Each agent's estimate a^_i, (n, 7)."""
        return (internal or self.internal).u_hat.reshape(self.team.n, 7)

    def evaluate(
        self, s: TeamState, t: float, internal: ControllerInternal, q: TeamQuantities | None = None
    ) -> tuple[Command, Array, Array]:
        if q is None:
            q = self.team.update(s)
        g = self.gains
        n = self.team.n
        x_r, dx_r, ddx_r = self.reference(t)
        R, Rr = q.R_L, rpy_to_matrix(x_r[3:])
        Tr = rpy_rate_matrix(x_r[3:])
        omega_r = Tr @ dx_r[3:]
        alpha_r = Tr @ ddx_r[3:] + rpy_rate_matrix_dot(x_r[3:], dx_r[3:]) @ dx_r[3:]
        e_p = x_r[:3] - s.p_L
        e_R = rotation_log(Rr @ R.T)
        omega = s.v_L[3:]
        v_r = np.concatenate([dx_r[:3] + g.lam_p * e_p, omega_r + g.lam_R * e_R])
        dv_r = np.concatenate(
            [ddx_r[:3] + g.lam_p * (dx_r[:3] - s.v_L[:3]), alpha_r + g.lam_R * (omega_r - omega)]
        )
        sl = s.v_L - v_r
        Y = regressor(R, omega, dv_r[:3], v_r[3:], dv_r[3:])
        A = self.estimates(internal)
        KD = np.asarray(g.K_D)
        h = np.empty(6 * n)
        for i in range(n):
            F = Y @ A[i] - KD * sl  # agent i's wrench at the CoM
            r = q.r[i]
            h[6 * i : 6 * i + 3] = F[:3]
            h[6 * i + 3 : 6 * i + 6] = F[3:] - np.cross(r, F[:3])  # G_i^-1 F
        tau = rigid_grasp_torques(self.team, q, s, dv_r, h)
        dA = -(Y.T @ sl)[None, :] * np.asarray(g.Gamma)[None, :]
        dA = np.repeat(dA, n, axis=0)
        # projection: no agent's mass estimate goes below zero
        low = (A[:, 0] <= 0.0) & (dA[:, 0] < 0.0)
        dA[low, 0] = 0.0
        e_P = np.concatenate([e_p, x_r[3:] - s.eta_L])
        e_P[3:] = wrap_angle(e_P[3:])
        e_D = dx_r - np.concatenate([s.v_L[:3], q.deta])
        zero6 = np.zeros(6)
        terms = LawTerms.vectors(np.concatenate([zero6, e_P, e_D]), zero6, e_P, e_D, -e_P, sl)
        cmd = Command(
            tau=tau,
            h_c=h,
            u_c=np.concatenate([h, tau]),
            terms=terms,
            u_hat=internal.u_hat.copy(),
            du_hat=dA.ravel(),
            lyapunov=lyapunov_terms(terms, None),
            x_r=x_r,
            dx_r=dx_r,
        )
        return cmd, np.zeros(6), dA.ravel()
