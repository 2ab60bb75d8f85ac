"""Compiled (numba) kernels of the per-step arithmetic: the load terms of the model update, and
law (5) + update law (6) for cases A and B, written block by block per arm.

They compute exactly what :mod:`coopmanip.control.case_a` / :mod:`~coopmanip.control.case_b`
and :func:`coopmanip.control.law.control_law` compute with dense matrices (the reference
implementation, kept for readability and tests; tests/test_fast.py holds the two together).
Block identities used (theory §3-§4, with B and J block-diagonal per arm i):

  Lambda (Gamma e + phi) + P_c^+ b - P_d u^ :
      h_c   = G^+ (M TT a + b_L - G d^)                         (a = first 6 rows of Gamma e + phi)
      tau_i = J_i^T (h_c,i + d^_i) + B_i y_i + b_R,i - delta^_i  (y_i = J_p,i^+ c_i in case A,
                                                                  c_i = -G7 dgamma_i in case B)
  Lambda_d^T z   (z = Gamma_a e):
      d^-rows  = G^T M^-1 TT^-T z_L - J B^-1 w,   delta^-rows = B^-1 w
      with w_i = J_p,i^T z_p,i (case A) or w = -dgamma (case B).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..linalg import (
    cholesky,
    cholesky_solve,
    consistent_inverse,
    cross3,
    mm,
    mtv,
    mtv_add,
    mv,
    mv_into,
    spd_solve,
)
from ..rotations import rotation_log3, rpy_matrices, rpy_rate_matrix_dot, wrap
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
def _wrench_terms(a, mass, T, I_w, b_L, G, Gp, d_hat, pd_identity):
    """(h_c, h_tau): the h rows of u_c, and the wrench that J^T maps into tau.

    With P_d (default): h_c = G^+ (M TT a + b_L - G d^) and h_tau = h_c + d^ (so that
    J^T h_tau = J^T G^+ (M TT a + b_L) + J^T P_G d^). With P_d replaced by the identity (the
    baseline that measures what P_d buys): h_c = G^+ (M TT a + b_L) - d^, h_tau = G^+ (...).
    M TT a = [m a_lin; I_w T a_ang]."""
    w = np.empty(6)
    w[:3] = mass * a[:3]
    w[3:] = mv(I_w, mv(T, a[3:6]))
    hb = mv(Gp, w + b_L)
    if pd_identity:
        return hb - d_hat, hb
    h_c = hb - mv(Gp, mv(G, d_hat))
    return h_c, h_c + d_hat


@njit(cache=True)
def _load_gradient(z_L, mass, Ti, I_w, G):
    """G^T M^-1 TT^-T z_L, (6n,)."""
    y = np.empty(6)
    y[:3] = z_L[:3] / mass
    y[3:] = spd_solve(I_w, mtv(Ti, z_L[3:6]))
    return mtv(G, y)


@njit(cache=True)
def case_a_kernel(
    offs,
    mass,
    T,
    Ti,
    dT,
    deta,
    I_w,
    b_L,
    G,
    Gp,
    J,
    dJ,
    B,
    b_R,
    p,
    p_L,
    eta,
    v_L,
    dq,
    xr,
    dxr,
    ddxr,
    pr,
    dpr,
    ddpr,
    e_I,
    u_hat,
    K_I,
    K_P,
    K_D,
    G1,
    G2,
    gamma_eff,
    sigma,
    adaptive,
    paper_ff,
    k_null,
    pd_identity,
):
    """Case A, one step. Returns u_c (6n+N), du (6n+N), e_P, e_D, z1, z2 (S each).

    Per arm, J_p,i^+ x = J_p,i^T (J_p,i J_p,i^T)^-1 x is applied through the Cholesky factor
    of J_p,i J_p,i^T (never formed as a matrix); loops write in place (no temporaries)."""
    n = offs.shape[0] - 1
    N = dq.shape[0]
    S = 6 + 3 * n
    e_P = np.empty(S)
    e_D = np.empty(S)
    _load_errors(xr, dxr, p_L, eta, v_L, deta, e_P, e_D)
    Jp_dq = np.empty(3 * n)
    dJp_dq = np.empty(3 * n)
    chol = np.empty((n, 3, 3))  # Cholesky factors of J_p,i J_p,i^T
    for i in range(n):
        a0, a1 = offs[i], offs[i + 1]
        Jp = J[6 * i : 6 * i + 3, a0:a1]
        JJt = np.empty((3, 3))
        for r in range(3):
            for c in range(3):
                acc = 0.0
                for j in range(a1 - a0):
                    acc += Jp[r, j] * Jp[c, j]
                JJt[r, c] = acc
        chol[i] = cholesky(JJt)
        mv_into(Jp_dq, 3 * i, Jp, dq[a0:a1])
        dJp = dJ[6 * i : 6 * i + 3, a0:a1]
        if paper_ff:  # dW W^+ dx for the EE rows: dJ_p J_p^+ J_p dgamma
            mv_into(dJp_dq, 3 * i, dJp, _pinv_apply(Jp, chol[i], Jp_dq[3 * i : 3 * i + 3]))
        else:  # dW v: dJ_p dgamma
            mv_into(dJp_dq, 3 * i, dJp, dq[a0:a1])
    for k in range(3 * n):
        e_P[6 + k] = pr[k] - p[k]
        e_D[6 + k] = dpr[k] - Jp_dq[k]
    z1 = np.empty(S)
    z2 = np.empty(S)
    v = np.empty(S)
    for k in range(S):
        z1[k] = -G1[k] * e_I[k] - e_P[k]
        z2[k] = -G2[k] * z1[k] + e_I[k] + G1[k] * e_P[k] + e_D[k]
        v[k] = K_I[k] * e_I[k] + K_P[k] * e_P[k] + K_D[k] * e_D[k]
    ff = mv(Ti, mv(dT, deta))  # - dW v, load rows: + T^-1 dT deta
    for k in range(6):
        v[k] += ddxr[k]
    for k in range(3):
        v[3 + k] += ff[k]
    for k in range(3 * n):
        v[6 + k] += ddpr[k] - dJp_dq[k]
    n6 = 6 * n
    d_hat = u_hat[:n6]
    delta_hat = u_hat[n6:]
    h_c, h_tau = _wrench_terms(v[:6], mass, T, I_w, b_L, G, Gp, d_hat, pd_identity)
    u = np.empty(n6 + N)
    u[:n6] = h_c
    for i in range(n):
        a0, a1 = offs[i], offs[i + 1]
        Jp = J[6 * i : 6 * i + 3, a0:a1]
        y = _pinv_apply(Jp, chol[i], v[6 + 3 * i : 9 + 3 * i])
        if k_null > 0.0:  # y -= k_null (dgamma_i - J_p^+ J_p dgamma_i)
            proj = _pinv_apply(Jp, chol[i], Jp_dq[3 * i : 3 * i + 3])
            for r in range(a1 - a0):
                y[r] -= k_null * (dq[a0 + r] - proj[r])
        # tau_i = J_i^T h_tau,i + B_i y + b_R,i - delta^_i
        mv_into(u, n6 + a0, B[a0:a1, a0:a1], y)
        mtv_add(u, n6 + a0, J[6 * i : 6 * i + 6, a0:a1], h_tau[6 * i : 6 * i + 6], 1.0)
        for r in range(a0, a1):
            u[n6 + r] += b_R[r] - delta_hat[r]
    du = np.zeros(n6 + N)
    if adaptive:
        g = np.empty(n6 + N)
        g[:n6] = _load_gradient(z2[:6], mass, Ti, I_w, G)
        for i in range(n):
            a0, a1 = offs[i], offs[i + 1]
            Ji = J[6 * i : 6 * i + 6, a0:a1]
            wrhs = np.zeros(a1 - a0)
            mtv_add(wrhs, 0, Ji[:3], z2[6 + 3 * i : 9 + 3 * i], 1.0)
            w = spd_solve(B[a0:a1, a0:a1], wrhs)
            Jw = mv(Ji, w)
            for r in range(6):
                g[6 * i + r] -= Jw[r]
            for r in range(a1 - a0):
                g[n6 + a0 + r] = w[r]
        for k in range(n6 + N):
            du[k] = -gamma_eff[k] * (g[k] + sigma[k] * u_hat[k])
    return u, du, e_P, e_D, z1, z2


@njit(cache=True)
def _pinv_apply(Jp, L, x):
    """J_p^+ x = J_p^T (J_p J_p^T)^-1 x with L the Cholesky factor of J_p J_p^T, (N_i,)."""
    return mtv(Jp, cholesky_solve(L, x))


@njit(cache=True)
def case_b_kernel(
    offs,
    mass,
    T,
    Ti,
    dT,
    deta,
    I_w,
    b_L,
    G,
    Gp,
    J,
    B,
    b_R,
    p_L,
    eta,
    v_L,
    dq,
    xr,
    dxr,
    ddxr,
    e_I,
    u_hat,
    K_I,
    K_P,
    K_D,
    G4,
    G5,
    G7,
    gamma_eff,
    sigma,
    adaptive,
    pd_identity,
):
    """Case B, one step. Returns u_c, du, e_P (6), e_D (6), z1, z2 (6)."""
    n = offs.shape[0] - 1
    N = dq.shape[0]
    e_P = np.empty(6)
    e_D = np.empty(6)
    _load_errors(xr, dxr, p_L, eta, v_L, deta, e_P, e_D)
    z1 = -G4 * e_I - e_P
    z2 = -G5 * z1 + e_I + G4 * e_P + e_D
    a = K_I * e_I + K_P * e_P + K_D * e_D + ddxr
    a[3:6] += mv(Ti, mv(dT, deta))  # -T^-1 dT e_D + T^-1 dT dx_r = T^-1 dT deta
    n6 = 6 * n
    d_hat = u_hat[:n6]
    delta_hat = u_hat[n6:]
    h_c, h_tau = _wrench_terms(a, mass, T, I_w, b_L, G, Gp, d_hat, pd_identity)
    u = np.empty(n6 + N)
    u[:n6] = h_c
    for i in range(n):
        a0, a1 = offs[i], offs[i + 1]
        Ji = J[6 * i : 6 * i + 6, a0:a1]
        Bi = B[a0:a1, a0:a1]
        u[n6 + a0 : n6 + a1] = (
            mtv(Ji, h_tau[6 * i : 6 * i + 6])
            + mv(Bi, -G7[a0:a1] * dq[a0:a1])
            + b_R[a0:a1]
            - delta_hat[a0:a1]
        )
    du = np.zeros(n6 + N)
    if adaptive:
        g = np.empty(n6 + N)
        g[:n6] = _load_gradient(z2, mass, Ti, I_w, G)
        for i in range(n):
            a0, a1 = offs[i], offs[i + 1]
            Ji = J[6 * i : 6 * i + 6, a0:a1]
            w = spd_solve(B[a0:a1, a0:a1], -dq[a0:a1])
            g[6 * i : 6 * i + 6] -= mv(Ji, w)
            g[n6 + a0 : n6 + a1] = w
        du = -gamma_eff * (g + sigma * u_hat)
    return u, du, e_P, e_D, z1, z2


@njit(cache=True)
def _rigid_grasp_torques(offs, J, dJ, B, b_R, r, omega, q, dq, q_nom, dv, h, u):
    """Open-loop allocation for a rigid grasp (coopmanip.control.rigid_grasp.rigid_grasp_torques)
    into u[6n:]: J_i ddgamma_i = G_i^T dv_L + [omega x (omega x r_i); 0] - dJ_i dgamma_i solved
    in the least-squares / minimum-norm sense (numpy's lstsq for a full-rank J_i) for an arm of
    at most 6 joints; for a redundant arm by the dynamically consistent inverse plus the
    posture task in its null space (rigid_grasp's module docstring; q_nom (N,) the posture);
    then tau_i = B_i ddgamma_i + b_R,i + J_i^T h_i."""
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
    _rigid_grasp_torques(offs, J, dJ, B, b_R, r, omega, q, dq, q_nom, dv_r, h, u)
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


@njit(cache=True)
def traditional_kernel(
    offs, mass, T, dT, deta, I_w, b_L, G, Gp, J, dJ, B, b_R, r, p_L, eta, v_L, q, dq, q_nom, xr,
    dxr, ddxr, e_I, K_I, K_P, K_D, G4, G5,
):  # fmt: skip
    """The traditional baseline (coopmanip.control.baselines), one step: load-pose PID,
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
    _rigid_grasp_torques(offs, J, dJ, B, b_R, r, v_L[3:], q, dq, q_nom, dv, h, u)
    z1, z2 = backstepping_errors(G4, G5, e_I, e_P, e_D)
    return u, e_P, e_D, z1, z2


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
