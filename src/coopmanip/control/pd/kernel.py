"""The joint-space PD's compiled form (coopmanip.control.compiled_law's signature): the law of
coopmanip.control.pd.law, in the compiled loop."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from ...geometry import Array
from ...linalg import mm, mtv, mv, spd_solve
from ...rotations import wrap

# ruff: noqa: N803, N806  (the paper's upper-case matrix names)


class PDParams(NamedTuple):
    """kp, kd (N,): the joint stiffness and damping; gravity: the compensation on."""

    kp: Array
    kd: Array
    gravity: bool


@njit(cache=True)
def pd_law(m, xr, dxr, ddxr, e_I, u_hat, P):
    """The joint-space PD with gravity compensation, one step (coopmanip.control.pd.law)."""
    offs, T, G, J, dq = m.offs, m.T, m.G, m.J, m.dq
    n, N = offs.shape[0] - 1, dq.shape[0]
    e_P, e_D = np.empty(6), np.empty(6)
    for k in range(3):
        e_P[k] = xr[k] - m.p_L[k]
        e_P[3 + k] = wrap(xr[3 + k] - m.eta[k])
        e_D[k] = dxr[k] - m.v_L[k]
        e_D[3 + k] = dxr[3 + k] - m.deta[k]
    pose, twist = np.empty(6), np.empty(6)
    pose[:3], twist[:3] = e_P[:3], dxr[:3]
    pose[3:], twist[3:] = mv(T, e_P[3:]), mv(T, dxr[3:])
    u = np.zeros(6 * n + N)
    if P.gravity:
        u[: 6 * n] = mv(m.Gp, m.b_L)
    tau = u[6 * n :]
    for i in range(n):
        a, b = offs[i], offs[i + 1]
        Ji = J[6 * i : 6 * i + 6, a:b]
        Gi = G[:, 6 * i : 6 * i + 6]
        JJt = mm(Ji, Ji.T)
        e_q = mtv(Ji, spd_solve(JJt, mtv(Gi, pose)))
        dq_r = mtv(Ji, spd_solve(JJt, mtv(Gi, twist)))
        for j in range(b - a):
            tau[a + j] = P.kp[a + j] * e_q[j] + P.kd[a + j] * (dq_r[j] - dq[a + j])
    if P.gravity:
        tau += m.b_R + mtv(J, u[: 6 * n])
    z = np.zeros(u_hat.shape[0])
    return u, z, e_P, e_D, -e_P, e_D, z
