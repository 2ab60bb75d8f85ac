"""The paper's law compiled (numba): law (5) + update law (6) for cases A and B, written block
by block per arm.

They compute exactly what :mod:`coopmanip.control.framework.case_a` /
:mod:`~coopmanip.control.framework.case_b`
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

from ...linalg import cholesky, cholesky_solve, mtv, mtv_add, mv, mv_into, spd_solve
from ..fast import _load_errors

# ruff: noqa: N803, N806  (the paper's upper-case matrix names)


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
