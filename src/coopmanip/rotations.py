"""Rotation and Euler-angle helpers, compiled (numba): the fast forms of
:mod:`coopmanip.geometry` (same conventions: R(eta) = Rz(psi) Ry(theta) Rx(phi), quaternions
[w, x, y, z]), held to it by tests.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# ruff: noqa: N803, N806


@njit(cache=True)
def wrap(a: float) -> float:
    w = (a + math.pi) % (2.0 * math.pi) - math.pi
    return math.pi if w == -math.pi else w


@njit(cache=True)
def rotation_log3(R):
    """coopmanip.geometry.rotation_log, compiled: rotation vector (axis * angle) of R, (3,)."""
    c = min(1.0, max(-1.0, (R[0, 0] + R[1, 1] + R[2, 2] - 1.0) / 2.0))
    angle = math.acos(c)
    out = np.empty(3)
    out[0] = R[2, 1] - R[1, 2]
    out[1] = R[0, 2] - R[2, 0]
    out[2] = R[1, 0] - R[0, 1]
    if angle < 1e-9:
        return 0.5 * out
    if math.pi - angle < 1e-6:  # near pi: axis from the largest diagonal entry of (R + I) / 2
        k = 0
        for j in range(1, 3):
            if R[j, j] > R[k, k]:
                k = j
        bkk = (R[k, k] + 1.0) / 2.0
        for j in range(3):
            out[j] = ((R[j, k] + (1.0 if j == k else 0.0)) / 2.0) / math.sqrt(bkk) * angle
        return out
    return angle / (2.0 * math.sin(angle)) * out


@njit(cache=True)
def rpy_matrices(eta):
    """R(eta) and T(eta) (coopmanip.geometry.rpy_to_matrix / rpy_rate_matrix), compiled."""
    phi, th, ps = eta[0], eta[1], eta[2]
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(th), math.sin(th)
    cp, sp = math.cos(ps), math.sin(ps)
    R = np.empty((3, 3))
    R[0, 0] = cp * ct
    R[0, 1] = cp * st * sf - sp * cf
    R[0, 2] = cp * st * cf + sp * sf
    R[1, 0] = sp * ct
    R[1, 1] = sp * st * sf + cp * cf
    R[1, 2] = sp * st * cf - cp * sf
    R[2, 0] = -st
    R[2, 1] = ct * sf
    R[2, 2] = ct * cf
    T = np.zeros((3, 3))
    T[0, 0] = ct * cp
    T[0, 1] = -sp
    T[1, 0] = ct * sp
    T[1, 1] = cp
    T[2, 0] = -st
    T[2, 2] = 1.0
    return R, T


@njit(cache=True)
def rpy_rate_matrix_dot(eta, deta):
    """dT/dt for Euler rates deta (coopmanip.geometry.rpy_rate_matrix_dot), compiled."""
    ct, st = math.cos(eta[1]), math.sin(eta[1])
    cp, sp = math.cos(eta[2]), math.sin(eta[2])
    dth, dps = deta[1], deta[2]
    dT = np.zeros((3, 3))
    dT[0, 0] = -st * cp * dth - ct * sp * dps
    dT[0, 1] = -cp * dps
    dT[1, 0] = -st * sp * dth + ct * cp * dps
    dT[1, 1] = -sp * dps
    dT[2, 0] = -ct * dth
    return dT


@njit(cache=True)
def quat_to_matrix(buf, a):
    """Rotation matrix of the (normalised) quaternion [w, x, y, z] = buf[a : a + 4], (3, 3)."""
    w, x, y, z = buf[a], buf[a + 1], buf[a + 2], buf[a + 3]
    nrm = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / nrm, x / nrm, y / nrm, z / nrm
    R = np.empty((3, 3))
    R[0, 0] = 1 - 2 * (y * y + z * z)
    R[0, 1] = 2 * (x * y - z * w)
    R[0, 2] = 2 * (x * z + y * w)
    R[1, 0] = 2 * (x * y + z * w)
    R[1, 1] = 1 - 2 * (x * x + z * z)
    R[1, 2] = 2 * (y * z - x * w)
    R[2, 0] = 2 * (x * z - y * w)
    R[2, 1] = 2 * (y * z + x * w)
    R[2, 2] = 1 - 2 * (x * x + y * y)
    return R
