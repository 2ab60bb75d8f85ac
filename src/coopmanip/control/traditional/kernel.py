"""The traditional baseline compiled (numba): coopmanip.control.traditional.controller's law,
one step."""

from __future__ import annotations

import numpy as np
from numba import njit

from ...linalg import mv
from ..fast import _rigid_grasp_torques, backstepping_errors, load_pid_acceleration, load_wrench

# ruff: noqa: N803, N806  (the paper's upper-case matrix names)


@njit(cache=True)
def traditional_kernel(
    offs, mass, T, dT, deta, I_w, b_L, G, Gp, J, dJ, B, b_R, r, p_L, eta, v_L, q, dq, q_nom, xr,
    dxr, ddxr, e_I, K_I, K_P, K_D, G4, G5,
):  # fmt: skip
    """The traditional baseline (coopmanip.control.traditional.controller), one step: load-pose PID,
    dv_L = TT ddx_cmd + dTT dx_L, h = G^+ (M dv_L + b_L), and per arm the rigid-grasp
    acceleration J_i ddgamma_i = G_i^T dv_L + [omega x (omega x r_i); 0] - dJ_i dgamma_i
    solved in the least-squares / minimum-norm sense (numpy's lstsq for a full-rank J_i),
    tau_i = B_i ddgamma_i + b_R,i + J_i^T h_i. Returns u_c = [h; tau], e_P, e_D, z1, z2."""
    n = offs.shape[0] - 1
    N = dq.shape[0]
    e_P, e_D, dv = load_pid_acceleration(xr, dxr, ddxr, p_L, eta, v_L, deta, e_I, K_I, K_P,
                                         K_D, T, dT)  # fmt: skip
    h = mv(Gp, load_wrench(mass, I_w, b_L, dv))
    u = np.empty(6 * n + N)
    u[: 6 * n] = h
    _rigid_grasp_torques(offs, J, dJ, B, b_R, r, v_L[3:], q, dq, q_nom, dv, h, u, np.empty((N, 6)))
    z1, z2 = backstepping_errors(G4, G5, e_I, e_P, e_D)
    return u, e_P, e_D, z1, z2
