"""The team model's per-step kinematics, compiled (numba): the load terms (theory §2) and
the grasp frames' J, dJ, positions and orientations from Pinocchio's joint quantities (held
to pin.getFrameJacobian / getFrameJacobianTimeVariation by tests/test_compiled.py).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..linalg import mm, mv, spd_inverse
from ..rotations import rpy_matrices, rpy_rate_matrix_dot

# ruff: noqa: N803, N806


@njit(cache=True)
def load_inertia(mass, I_w):
    """M = blkdiag(m I3, I_w) (6, 6), the load's inertia in world axes."""
    M = np.zeros((6, 6))
    for i in range(3):
        M[i, i] = mass
    M[3:, 3:] = I_w
    return M


@njit(cache=True)
def load_terms(eta, omega, r_b, mass, I_b, grav):
    """R, T, T^-1, dT, deta, G, G^+, I_w, b_L and r (n, 3: r_i = R r_i^b) of the load at Euler
    angles eta and world angular velocity omega; r_b (n, 3) the grasp points, load frame."""
    R, T = rpy_matrices(eta)
    ct, st = math.cos(eta[1]), math.sin(eta[1])
    cp, sp = math.cos(eta[2]), math.sin(eta[2])
    Ti = np.zeros((3, 3))  # closed-form inverse of T
    Ti[0, 0] = cp / ct
    Ti[0, 1] = sp / ct
    Ti[1, 0] = -sp
    Ti[1, 1] = cp
    Ti[2, 0] = cp * st / ct
    Ti[2, 1] = sp * st / ct
    Ti[2, 2] = 1.0
    deta = mv(Ti, omega)
    dT = rpy_rate_matrix_dot(eta, deta)
    n = r_b.shape[0]
    G = np.zeros((6, 6 * n))
    r_w = np.empty((n, 3))
    for i in range(n):
        r = mv(R, r_b[i])
        r_w[i] = r
        for k in range(6):
            G[k, 6 * i + k] = 1.0
        G[3, 6 * i + 1] = -r[2]
        G[3, 6 * i + 2] = r[1]
        G[4, 6 * i + 0] = r[2]
        G[4, 6 * i + 2] = -r[0]
        G[5, 6 * i + 0] = -r[1]
        G[5, 6 * i + 1] = r[0]
    Gp = mm(G.T, spd_inverse(mm(G, G.T)))
    I_w = mm(mm(R, I_b), R.T)
    Iw_om = mv(I_w, omega)
    b_L = np.zeros(6)
    b_L[2] = mass * grav
    b_L[3] = omega[1] * Iw_om[2] - omega[2] * Iw_om[1]
    b_L[4] = omega[2] * Iw_om[0] - omega[0] * Iw_om[2]
    b_L[5] = omega[0] * Iw_om[1] - omega[1] * Iw_om[0]
    return R, T, Ti, dT, deta, G, Gp, I_w, b_L, r_w


@njit(cache=True)
def grasp_kinematics(Jw, dJw, oMi, frame_parent, frame_t, support, dq):
    """J (6n, N), dJ (6n, N) and p (3n,) of the grasp frames, LOCAL_WORLD_ALIGNED (what
    pin.getFrameJacobian / getFrameJacobianTimeVariation return), from the world-frame joint
    Jacobians Jw, dJw (6, N) and the joint placements oMi (njoints, 12).

    Column c of Jw is the twist [v_c; w_c] of the world origin; at the frame origin p_f:
    J_c = [v_c + w_c x p_f; w_c], and its rate dJ_c = [dv_c + dw_c x p_f + w_c x dp_f; dw_c]
    with dp_f = J_lin dq. Columns outside the frame's support are zero."""
    n = frame_parent.shape[0]
    N = dq.shape[0]
    J = np.zeros((6 * n, N))
    dJ = np.zeros((6 * n, N))
    p = np.empty(3 * n)
    for i in range(n):
        j = frame_parent[i]
        for r in range(3):  # p_f = R_j t + p_j, R_j stored column-major
            p[3 * i + r] = (
                oMi[j, r] * frame_t[i, 0]
                + oMi[j, 3 + r] * frame_t[i, 1]
                + oMi[j, 6 + r] * frame_t[i, 2]
                + oMi[j, 9 + r]
            )
        px, py, pz = p[3 * i], p[3 * i + 1], p[3 * i + 2]
        vx = vy = vz = 0.0  # dp_f = J_lin dq
        for c in range(N):
            if support[i, c]:
                wx, wy, wz = Jw[3, c], Jw[4, c], Jw[5, c]
                lx = Jw[0, c] + wy * pz - wz * py
                ly = Jw[1, c] + wz * px - wx * pz
                lz = Jw[2, c] + wx * py - wy * px
                J[6 * i, c], J[6 * i + 1, c], J[6 * i + 2, c] = lx, ly, lz
                J[6 * i + 3, c], J[6 * i + 4, c], J[6 * i + 5, c] = wx, wy, wz
                vx += lx * dq[c]
                vy += ly * dq[c]
                vz += lz * dq[c]
        for c in range(N):
            if support[i, c]:
                wx, wy, wz = Jw[3, c], Jw[4, c], Jw[5, c]
                ax, ay, az = dJw[3, c], dJw[4, c], dJw[5, c]
                dJ[6 * i, c] = dJw[0, c] + ay * pz - az * py + wy * vz - wz * vy
                dJ[6 * i + 1, c] = dJw[1, c] + az * px - ax * pz + wz * vx - wx * vz
                dJ[6 * i + 2, c] = dJw[2, c] + ax * py - ay * px + wx * vy - wy * vx
                dJ[6 * i + 3, c], dJ[6 * i + 4, c], dJ[6 * i + 5, c] = ax, ay, az
    return J, dJ, p


@njit(cache=True)
def grasp_rotations(oMi, frame_parent, frame_R):
    """World orientation of each grasp frame, (n, 3, 3): R_f = R_j R_local, R_j from the joint
    placements oMi (njoints, 12, rotation column-major), frame_R (n, 3, 3) the local ones."""
    n = frame_parent.shape[0]
    out = np.empty((n, 3, 3))
    for i in range(n):
        j = frame_parent[i]
        for r in range(3):
            for c in range(3):
                out[i, r, c] = (
                    oMi[j, r] * frame_R[i, 0, c]
                    + oMi[j, 3 + r] * frame_R[i, 1, c]
                    + oMi[j, 6 + r] * frame_R[i, 2, c]
                )
    return out
