"""The general framework (theory §3): control law (5) and update law (6).

Both are plain linear algebra on the terms a particularization (case A or B) supplies; see
:mod:`coopmanip.control.framework.case_a` and :mod:`coopmanip.control.framework.case_b`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import Array
from ..model.team import TeamQuantities


@dataclass
class LawTerms:
    """What a particularization supplies at one state (shapes for task size S, error size E).

    Attributes:
        e (E,): error metric. Gamma (S, E). phi (S,). Lambda (6n+N, S). Lambda_d (S, 6n+N).
        Gamma_a (S, E) with Gamma_a e = z_2 (case B: [z_2; -dgamma]).
        z1, z2 (task-space backstepping errors). e_I, e_P, e_D: error components.
        tau_extra (N,): an optional joint torque added to u_c that leaves the task-space closed
            loop unchanged (case A's null-space damping), or None.
    The compiled fast path (coopmanip.control.fast) fills only the vectors; the dense matrices
    are None there.
    """

    e: Array
    Gamma: Array | None
    phi: Array | None
    Lambda: Array | None
    Lambda_d: Array | None
    Gamma_a: Array | None
    e_I: Array
    e_P: Array
    e_D: Array
    z1: Array
    z2: Array
    tau_extra: Array | None = None

    @classmethod
    def vectors(
        cls, e: Array, e_I: Array, e_P: Array, e_D: Array, z1: Array, z2: Array
    ) -> LawTerms:
        """Terms with the vectors only (the fast path and the baselines)."""
        return cls(
            e=e,
            Gamma=None,
            phi=None,
            Lambda=None,
            Lambda_d=None,
            Gamma_a=None,
            e_I=e_I,
            e_P=e_P,
            e_D=e_D,
            z1=z1,
            z2=z2,
        )


def control_law(t: LawTerms, q: TeamQuantities, u_hat: Array, pd_identity: bool = False) -> Array:
    """u_c = Lambda (Gamma e + phi) + P_c^+ b - P_d u^_d, (6n+N,) (theory (5)).

    P_c^+ b and P_d u^_d are evaluated block-wise (G^+, J^T G^+, P_G), never as dense products.
    """
    n6 = 6 * q.n
    if t.Lambda is None or t.Gamma is None or t.phi is None:
        raise ValueError("control_law needs the dense terms (LawTerms from a case's terms())")
    u = t.Lambda @ (t.Gamma @ t.e + t.phi)
    hb = q.G_pinv @ q.b_L  # P_c^+ b, h rows
    u[:n6] += hb
    u[n6:] += q.J.T @ hb + q.b_R  # P_c^+ b, tau rows
    if pd_identity:  # baseline: P_d replaced by the identity
        u -= u_hat
        if t.tau_extra is not None:
            u[n6:] += t.tau_extra
        return u
    d_hat, delta_hat = u_hat[:n6], u_hat[n6:]
    Gd = q.G @ d_hat
    u[:n6] -= q.G_pinv @ Gd  # G^+ G d^
    u[n6:] -= -q.J.T @ (d_hat - q.G_pinv @ Gd) + delta_hat  # -J^T P_G d^ + delta^
    if t.tau_extra is not None:
        u[n6:] += t.tau_extra
    return u


def update_law(t: LawTerms, gamma_d_eff: Array, sigma: Array, u_hat: Array) -> Array:
    """du^_d/dt = -Gamma_d (Lambda_d^T Gamma_a e + Sigma u^_d), (6n+N,) (theory (6) with the
    sigma-modification). ``gamma_d_eff`` is the diagonal of the adaptation gain actually used
    (Gamma_d, or Gamma_d^-1 under the alternative reading of theory §9)."""
    if t.Lambda_d is None or t.Gamma_a is None:
        raise ValueError("update_law needs the dense terms (LawTerms from a case's terms())")
    out: Array = -gamma_d_eff * (t.Lambda_d.T @ (t.Gamma_a @ t.e) + sigma * u_hat)
    return out


def lyapunov_terms(t: LawTerms, dq: Array | None) -> dict[str, float]:
    """The error part of V_A: |e_I|^2/2, |z_1|^2/2, |z_2|^2/2 (and |dgamma|^2/2 for case B)."""
    out = {
        "V_eI": 0.5 * float(t.e_I @ t.e_I),
        "V_z1": 0.5 * float(t.z1 @ t.z1),
        "V_z2": 0.5 * float(t.z2 @ t.z2),
    }
    out["V_dq"] = 0.5 * float(dq @ dq) if dq is not None else 0.0
    return out


def diag(v: Array) -> Array:
    return np.diag(np.asarray(v, float))
