"""The decentralized adaptive baseline compiled (numba): the law of
coopmanip.control.decentralized.controller, one step."""

from __future__ import annotations

import numpy as np
from numba import njit

from ...linalg import cross3, mm, mtv, mv
from ...rotations import rotation_log3, rpy_matrices, rpy_rate_matrix_dot
from ..fast import _load_errors, _rigid_grasp_torques

# ruff: noqa: N803, N806  (the paper's upper-case matrix names)


@njit(cache=True)
def decentralized_kernel(
    offs, R, J, dJ, B, b_R, r, p_L, eta, v_L, deta, q, dq, q_nom, xr, dxr, ddxr, u_hat, lam_p,
    lam_R, K_D, Gamma, grav,
):  # fmt: skip
    """The decentralized adaptive baseline (coopmanip.control.decentralized), one step: the
    agents' wrenches F_i = Y a^_i - K_D s at the CoM, h_i = G_i^-1 F_i, the rigid-grasp
    allocation of dv_r, and da^_i/dt = -Gamma Y^T s (m^_i kept >= 0). u_hat = [a^_1; ...] (7n,).
    Returns u_c, du (7n,), e_P, e_D, z1 = -e_P, z2 = s."""
    n = offs.shape[0] - 1
    N = dq.shape[0]
    Rr, Tr = rpy_matrices(xr[3:6].copy())
    omega_r = mv(Tr, dxr[3:6])
    alpha_r = mv(Tr, ddxr[3:6]) + mv(rpy_rate_matrix_dot(xr[3:6].copy(), dxr[3:6].copy()), dxr[3:6])
    omega = v_L[3:]
    e_R = rotation_log3(mm(Rr, R.T))
    v_r = np.empty(6)
    dv_r = np.empty(6)
    for k in range(3):
        v_r[k] = dxr[k] + lam_p * (xr[k] - p_L[k])
        v_r[3 + k] = omega_r[k] + lam_R * e_R[k]
        dv_r[k] = ddxr[k] + lam_p * (dxr[k] - v_L[k])
        dv_r[3 + k] = alpha_r[k] + lam_R * (omega_r[k] - omega[k])
    sl = v_L - v_r
    # regressor Y (6 x 7): Y a = [m (dv_lin + g e_z); I_w domega_r + omega x (I_w omega_r)]
    Y = np.zeros((6, 7))
    Y[0, 0], Y[1, 0], Y[2, 0] = dv_r[0], dv_r[1], dv_r[2] + grav
    E = np.zeros((3, 3))
    pairs = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))
    for k in range(6):
        a, b = pairs[k]
        E[:, :] = 0.0
        E[a, b] = 1.0
        E[b, a] = 1.0
        Ew = mm(mm(R, E), R.T)
        col = mv(Ew, dv_r[3:6]) + cross3(omega, mv(Ew, v_r[3:6]))
        Y[3, 1 + k], Y[4, 1 + k], Y[5, 1 + k] = col[0], col[1], col[2]
    u = np.empty(6 * n + N)
    h = np.empty(6 * n)
    for i in range(n):
        F = mv(Y, u_hat[7 * i : 7 * i + 7]) - K_D * sl
        m_ = F[3:] - cross3(r[i], F[:3])
        for k in range(3):
            h[6 * i + k] = F[k]
            h[6 * i + 3 + k] = m_[k]
    u[: 6 * n] = h
    _rigid_grasp_torques(offs, J, dJ, B, b_R, r, omega, q, dq, q_nom, dv_r, h, u, np.empty((N, 6)))
    g = mtv(Y, sl)
    du = np.empty(7 * n)
    for i in range(n):
        for k in range(7):
            du[7 * i + k] = -g[k] * Gamma[k]
        if u_hat[7 * i] <= 0.0 and du[7 * i] < 0.0:  # no mass estimate below zero
            du[7 * i] = 0.0
    e_P = np.empty(6)
    e_D = np.empty(6)
    _load_errors(xr, dxr, p_L, eta, v_L, deta, e_P, e_D)
    return u, du, e_P, e_D, -e_P, sl
