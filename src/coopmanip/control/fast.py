"""Compiled (numba) pieces the controller kinds share: the load-pose errors and PID
acceleration, the load wrench, the backstepping errors, the rigid-grasp torques (the readable
form: :mod:`coopmanip.control.rigid_grasp`) and the grasp points' reference. Each kind's own
kernel lives in its package (coopmanip.control.framework.kernels, .traditional.kernel,
.decentralized.kernel, .rigid_chain.controller, .pd.kernel); tests/test_fast.py and
tests/test_compiled_laws.py hold them to their readable forms.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..linalg import (
    consistent_inverse,
    cross3,
    mtv,
    mtv_add,
    mv,
    mv_into,
    spd_solve,
)
from ..rotations import rpy_matrices, rpy_rate_matrix_dot, wrap
from .gains import POSTURE_KD_PER_S, POSTURE_KP_PER_S2

# ruff: noqa: N803, N806  (the paper's upper-case matrix names)


@njit(cache=True)
def _load_errors(xr, dxr, p_L, eta, v_L, deta, e_P, e_D):
    """Fill the load rows of e_P = x_r - x (angles wrapped) and e_D = dx_r - dx, (6,) each."""
    for k in range(3):
        e_P[k] = xr[k] - p_L[k]
        e_P[3 + k] = wrap(xr[3 + k] - eta[k])
        e_D[k] = dxr[k] - v_L[k]
        e_D[3 + k] = dxr[3 + k] - deta[k]


@njit(cache=True)
def _rigid_grasp_torques(offs, J, dJ, B, b_R, r, omega, q, dq, q_nom, dv, h, u, Jbars):
    """Open-loop allocation for a rigid grasp (coopmanip.control.rigid_grasp.rigid_grasp_torques)
    into u[6n:]: J_i ddgamma_i = G_i^T dv_L + [omega x (omega x r_i); 0] - dJ_i dgamma_i solved
    in the least-squares / minimum-norm sense (numpy's lstsq for a full-rank J_i) for an arm of
    at most 6 joints; for a redundant arm by the dynamically consistent inverse plus the
    posture task in its null space (rigid_grasp's module docstring; q_nom (N,) the posture);
    then tau_i = B_i ddgamma_i + b_R,i + J_i^T h_i. Jbars (N, 6) receives each redundant
    arm's consistent inverse in its rows (the rigid-chain law's M_t reuses it); the rows of
    the other arms are left as they are."""
    n = offs.shape[0] - 1
    for i in range(n):
        a0, a1 = offs[i], offs[i + 1]
        Ji = J[6 * i : 6 * i + 6, a0:a1]
        ri = r[i]
        rhs = dv.copy()
        rhs[:3] += cross3(dv[3:], ri) + cross3(omega, cross3(omega, ri))
        rhs -= mv(dJ[6 * i : 6 * i + 6, a0:a1], dq[a0:a1])
        m = a1 - a0
        if m > 6:  # redundant: Jbar rhs + (I - Jbar J) ddq_0, the posture task's acceleration
            Bi = B[a0:a1, a0:a1]
            Jbar, _ = consistent_inverse(Ji, Bi)
            Jbars[a0:a1] = Jbar
            ddq = mv(Jbar, rhs)
            d0 = np.empty(m)
            for j in range(m):
                d0[j] = (
                    POSTURE_KP_PER_S2 * (q_nom[a0 + j] - q[a0 + j]) - POSTURE_KD_PER_S * dq[a0 + j]
                )
            Jd0 = mv(np.ascontiguousarray(Ji), d0)
            ddq += d0 - mv(Jbar, Jd0)
        elif m == 6:  # minimum norm: J^T (J J^T)^-1 rhs
            JJt = np.empty((6, 6))
            for a in range(6):
                for b in range(6):
                    acc = 0.0
                    for j in range(m):
                        acc += Ji[a, j] * Ji[b, j]
                    JJt[a, b] = acc
            ddq = mtv(Ji, spd_solve(JJt, rhs))
        else:  # least squares: (J^T J)^-1 J^T rhs
            JtJ = np.empty((m, m))
            for a in range(m):
                for b in range(m):
                    acc = 0.0
                    for j in range(6):
                        acc += Ji[j, a] * Ji[j, b]
                    JtJ[a, b] = acc
            ddq = spd_solve(JtJ, mtv(Ji, rhs))
        mv_into(u, 6 * n + a0, B[a0:a1, a0:a1], ddq)
        mtv_add(u, 6 * n + a0, Ji, h[6 * i : 6 * i + 6], 1.0)
        for k in range(a0, a1):
            u[6 * n + k] += b_R[k]


@njit(cache=True)
def load_pid_acceleration(xr, dxr, ddxr, p_L, eta, v_L, deta, e_I, K_I, K_P, K_D, T, dT):
    """(e_P, e_D, dv_L): the load-pose errors and the load acceleration a load-pose PID asks
    for, ddx = ddx_r + K_D e_D + K_P e_P + K_I e_I, dv_L = TT ddx + dTT dx_L (all (6,))."""
    e_P = np.empty(6)
    e_D = np.empty(6)
    _load_errors(xr, dxr, p_L, eta, v_L, deta, e_P, e_D)
    ddx = np.empty(6)
    for k in range(6):
        ddx[k] = ddxr[k] + K_D[k] * e_D[k] + K_P[k] * e_P[k] + K_I[k] * e_I[k]
    dv = np.empty(6)
    dv[:3] = ddx[:3]
    dv[3:] = mv(T, ddx[3:]) + mv(dT, deta)
    return e_P, e_D, dv


@njit(cache=True)
def load_wrench(mass, I_w, b_L, dv):
    """M dv_L + b_L, (6,) (M = blkdiag(m I3, I_w))."""
    w = np.empty(6)
    w[:3] = mass * dv[:3]
    w[3:] = mv(I_w, dv[3:])
    for k in range(6):
        w[k] += b_L[k]
    return w


@njit(cache=True)
def backstepping_errors(Ga, Gb, e_I, e_P, e_D):
    """z_1 = -Ga e_I - e_P, z_2 = -Gb z_1 + e_I + Ga e_P + e_D (the load rows), (6,) each."""
    z1 = np.empty(6)
    z2 = np.empty(6)
    for k in range(6):
        z1[k] = -Ga[k] * e_I[k] - e_P[k]
        z2[k] = -Gb[k] * z1[k] + e_I[k] + Ga[k] * e_P[k] + e_D[k]
    return z1, z2


@njit(cache=True)
def grasp_point_reference_kernel(x_r, dx_r, ddx_r, r_b):
    """Compiled :func:`coopmanip.control.reference.grasp_point_reference` (same formulas)."""
    n = r_b.shape[0]
    R, T = rpy_matrices(x_r[3:6].copy())
    deta = dx_r[3:6].copy()
    dT = rpy_rate_matrix_dot(x_r[3:6].copy(), deta)
    omega = mv(T, deta)
    alpha = mv(T, ddx_r[3:6]) + mv(dT, deta)
    p = np.empty(3 * n)
    dp = np.empty(3 * n)
    ddp = np.empty(3 * n)
    for i in range(n):
        r = mv(R, r_b[i])
        wr = cross3(omega, r)
        p[3 * i : 3 * i + 3] = x_r[:3] + r
        dp[3 * i : 3 * i + 3] = dx_r[:3] + wr
        ddp[3 * i : 3 * i + 3] = ddx_r[:3] + cross3(alpha, r) + cross3(omega, wr)
    return p, dp, ddp
