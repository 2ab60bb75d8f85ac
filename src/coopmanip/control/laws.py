"""The compiled laws, by code: what a controller's :class:`~coopmanip.control.base.CompiledLaw`
selects. :func:`law_step` is the one compiled entry point the compiled loop calls; each branch
unpacks that controller's own parameters (packed by its PackedLayout, in
:mod:`coopmanip.control.layouts`) and calls its kernel (coopmanip.control.fast, or the
controller's own module: the same kernels as the controller's Python "fast" implementation,
held to the readable form by tests/test_fast.py and tests/test_rigid_chain.py).

Adding a compiled controller: its kernel, its code and layout in layouts.py, one branch here,
and its class returning ``CompiledLaw(code, *layout.pack(...))``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .fast import (
    case_a_kernel,
    case_b_kernel,
    decentralized_kernel,
    grasp_point_reference_kernel,
    traditional_kernel,
)
from .layouts import (
    LAW_CASE_A,
    LAW_CASE_B,
    LAW_DECENTRALIZED,
    LAW_RIGID_CHAIN,
    LAW_TRADITIONAL,
)
from .rigid_chain import rigid_chain_kernel

# ruff: noqa: N803, N806  (the paper's upper-case matrix names)


@njit(cache=True)
def ffield(fp, ip, i):
    """Float field i of a packed layout (coopmanip.control.base.PackedLayout)."""
    return fp[ip[1 + i] : ip[2 + i]]


@njit(cache=True)
def ifield(ip, j):
    """Int scalar j of a packed layout."""
    return ip[2 + ip[0] + j]


@njit(cache=True)
def law_step(code, fp, ip, offs, mass, grav, r_b, R, T, Ti, dT, deta, I_w, b_L, G, Gp, J, dJ,
             B, b_R, r, p, p_L, eta, v_L, q, dq, q_nom, xr, dxr, ddxr, e_I, u_hat):  # fmt: skip
    """One evaluation of the law with code ``code`` and parameters (fp, ip), at the model
    quantities of one state (names of coopmanip.model.team.TeamQuantities) and the reference
    row (xr, dxr, ddxr). q_nom (N,): the posture of redundant arms (TeamModel.q_nominal).
    e_I (S,), u_hat (U,): the internal state (read only).

    Returns (u_c, du^/dt, e_P, e_D, z1, z2, u^ used): u_c = [h_c; tau] (6n+N,); the u^ used
    is u_hat itself (a view: read it before the Euler update) or zeros. A code of no law
    (coopmanip.control.layouts.LAW_CODES) gives a non-finite u_c."""
    if code == LAW_DECENTRALIZED:
        lam = ffield(fp, ip, 0)
        u, du, e_P, e_D, z1, z2 = decentralized_kernel(
            offs, R, J, dJ, B, b_R, r, p_L, eta, v_L, deta, q, dq, q_nom, xr, dxr, ddxr, u_hat,
            lam[0], lam[1], ffield(fp, ip, 1), ffield(fp, ip, 2), grav,
        )  # fmt: skip
        return u, du, e_P, e_D, z1, z2, u_hat
    if code == LAW_RIGID_CHAIN:
        adaptive = ifield(ip, 0) != 0
        uh = u_hat if adaptive else np.zeros(u_hat.shape[0])
        u, du, e_P, e_D, z1, z2 = rigid_chain_kernel(
            offs, mass, T, Ti, dT, deta, I_w, b_L, G, Gp, J, dJ, B, b_R, r, p_L, eta, v_L, dq,
            xr, dxr, ddxr, e_I, uh, ffield(fp, ip, 0), ffield(fp, ip, 1), ffield(fp, ip, 2),
            ffield(fp, ip, 3), ffield(fp, ip, 4), ffield(fp, ip, 5), ffield(fp, ip, 6),
            ffield(fp, ip, 7).reshape((ffield(fp, ip, 5).shape[0] - 6,
                                       ffield(fp, ip, 5).shape[0] - 6)), adaptive,
            ffield(fp, ip, 8), ffield(fp, ip, 9)[0], ffield(fp, ip, 10)[0], ffield(fp, ip, 11),
            q, q_nom, ffield(fp, ip, 12), ffield(fp, ip, 13), ffield(fp, ip, 14)[0],
        )  # fmt: skip
        return u, du, e_P, e_D, z1, z2, uh
    if code == LAW_TRADITIONAL:
        u, e_P, e_D, z1, z2 = traditional_kernel(
            offs, mass, T, dT, deta, I_w, b_L, G, Gp, J, dJ, B, b_R, r, p_L, eta, v_L, q, dq,
            q_nom, xr, dxr, ddxr, e_I, ffield(fp, ip, 0), ffield(fp, ip, 1), ffield(fp, ip, 2),
            ffield(fp, ip, 3), ffield(fp, ip, 4),
        )  # fmt: skip
        return u, np.zeros(u_hat.shape[0]), e_P, e_D, z1, z2, np.zeros(u_hat.shape[0])
    if code == LAW_CASE_B:
        adaptive = ifield(ip, 0) != 0
        uh = u_hat if adaptive else np.zeros(u_hat.shape[0])
        u, du, e_P, e_D, z1, z2 = case_b_kernel(
            offs, mass, T, Ti, dT, deta, I_w, b_L, G, Gp, J, B, b_R, p_L, eta, v_L, dq,
            xr, dxr, ddxr, e_I, uh, ffield(fp, ip, 0), ffield(fp, ip, 1), ffield(fp, ip, 2),
            ffield(fp, ip, 3), ffield(fp, ip, 4), ffield(fp, ip, 5), ffield(fp, ip, 6),
            ffield(fp, ip, 7), adaptive, ifield(ip, 1) != 0,
        )  # fmt: skip
        return u, du, e_P, e_D, z1, z2, uh
    if code != LAW_CASE_A:  # no such law (pack_parameters refuses it first): a non-finite
        # command, which the compiled loop stops on as a divergence, never another law
        nan = np.full(6 * (offs.shape[0] - 1) + dq.shape[0], np.nan)
        z = np.zeros(6)
        return nan, np.zeros(u_hat.shape[0]), z, z, z, z, np.zeros(u_hat.shape[0])
    adaptive = ifield(ip, 0) != 0
    uh = u_hat if adaptive else np.zeros(u_hat.shape[0])
    pr, dpr, ddpr = grasp_point_reference_kernel(xr, dxr, ddxr, r_b)
    u, du, e_P, e_D, z1, z2 = case_a_kernel(
        offs, mass, T, Ti, dT, deta, I_w, b_L, G, Gp, J, dJ, B, b_R, p, p_L, eta, v_L, dq,
        xr, dxr, ddxr, pr, dpr, ddpr, e_I, uh, ffield(fp, ip, 0), ffield(fp, ip, 1),
        ffield(fp, ip, 2), ffield(fp, ip, 3), ffield(fp, ip, 4), ffield(fp, ip, 5),
        ffield(fp, ip, 6), adaptive, ifield(ip, 1) != 0, ffield(fp, ip, 7)[0],
        ifield(ip, 2) != 0,
    )  # fmt: skip
    return u, du, e_P, e_D, z1, z2, uh
