"""Decoding MuJoCo's state and constraint rows, compiled (numba): the measurement (free-joint
quaternion to roll-pitch-yaw, world twist), the divergence guard, and the welds' grasp wrenches
and residuals from the constraint rows.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..linalg import cross3, mv
from ..rotations import quat_to_matrix

# ruff: noqa: N803, N806


@njit(cache=True)
def weld_rows_kernel(
    efc_J, efc_force, efc_pos, efc_type, efc_id, eq_ids, eq_type, la, R, site_pos, p_L
):
    """From the first 6n constraint rows (MuJoCo puts equality rows first, 6 per weld): the
    wrench each weld transmits to the load [f; m about grasp point i] (6n,), and the residual
    norms (position, rotation) per weld (n,), (n,). ok is False when the rows are not laid out
    that way (the caller then takes the general path)."""
    n = eq_ids.shape[0]
    h = np.zeros(6 * n)
    pos = np.zeros(n)
    ang = np.zeros(n)
    if efc_J.shape[0] < 6 * n:
        return False, h, pos, ang
    for r in range(6 * n):
        if efc_type[r] != eq_type or efc_id[r] != eq_ids[r // 6]:
            return False, h, pos, ang
    for i in range(n):
        gen = np.zeros(6)
        for r in range(6 * i, 6 * i + 6):
            for c in range(6):
                gen[c] += efc_J[r, la + c] * efc_force[r]
        f = gen[:3]
        m_com = mv(R, gen[3:])
        ri = site_pos[i] - p_L
        h[6 * i : 6 * i + 3] = f
        h[6 * i + 3 : 6 * i + 6] = m_com - cross3(ri, f)
        pos[i] = math.sqrt(efc_pos[6 * i] ** 2 + efc_pos[6 * i + 1] ** 2 + efc_pos[6 * i + 2] ** 2)
        # the rotational residual is the vector part of the error quaternion: |v| = sin(angle/2)
        v = math.sqrt(efc_pos[6 * i + 3] ** 2 + efc_pos[6 * i + 4] ** 2 + efc_pos[6 * i + 5] ** 2)
        ang[i] = 2.0 * math.asin(min(1.0, v))
    return True, h, pos, ang


@njit(cache=True)
def guard_kernel(qvel, qpos, d0, d1, la_q, p0, max_speed, max_excursion):
    """The plant's per-step divergence check. Returns (code, value, index): code 0 ok,
    1 non-finite state, 2 a joint (index) faster than max_speed, 3 the load farther than
    max_excursion from p0 (NaN fails every comparison, so it is caught as code 1)."""
    worst, k = 0.0, -1
    for j in range(d0, d1):
        v = abs(qvel[j])
        if not v <= max_speed:
            if not math.isfinite(v):
                return 1, v, j - d0
            if v > worst:
                worst, k = v, j - d0
    if k >= 0:
        return 2, worst, k
    for j in range(qpos.shape[0]):
        if not math.isfinite(qpos[j]):
            return 1, qpos[j], j
    e = math.sqrt(
        (qpos[la_q] - p0[0]) ** 2 + (qpos[la_q + 1] - p0[1]) ** 2 + (qpos[la_q + 2] - p0[2]) ** 2
    )
    if not e <= max_excursion:
        return 3, e, -1
    return 0, 0.0, -1


@njit(cache=True)
def measure_kernel(qpos, qvel, q0, q1, d0, d1, la_q, la_v):
    """Joint angles and rates, load position, roll-pitch-yaw and world twist from MuJoCo's
    state (the free joint's angular velocity is body-local: omega_w = R omega_b)."""
    q = qpos[q0:q1].copy()
    dq = qvel[d0:d1].copy()
    p = qpos[la_q : la_q + 3].copy()
    R = quat_to_matrix(qpos, la_q + 3)
    eta = np.empty(3)
    eta[1] = math.asin(max(-1.0, min(1.0, -R[2, 0])))
    eta[0] = math.atan2(R[2, 1], R[2, 2])
    eta[2] = math.atan2(R[1, 0], R[0, 0])
    v = np.empty(6)
    v[:3] = qvel[la_v : la_v + 3]
    v[3:] = mv(R, qvel[la_v + 3 : la_v + 6])
    return q, dq, p, eta, v


@njit(cache=True)
def sense_joints(q, dq, resolution, noise):
    """What the encoders and rate sensors report for joint angles q and rates dq (N,): q
    quantised to ``resolution`` [rad] (0: exact), dq plus ``noise`` (N,)."""
    qm = q.copy()
    if resolution > 0:
        for i in range(q.shape[0]):
            qm[i] = resolution * np.round(q[i] / resolution)
    return qm, dq + noise


@njit(cache=True)
def sense_state(qpos, qvel, q0, q1, d0, d1, resolution, noise, qpos_m, qvel_m):
    """The measured copy (qpos_m, qvel_m, written in place) of MuJoCo's state: the arm joints
    through :func:`sense_joints`, everything else as it is."""
    qpos_m[:] = qpos
    qvel_m[:] = qvel
    q, dq = sense_joints(qpos[q0:q1], qvel[d0:d1], resolution, noise)
    qpos_m[q0:q1] = q
    qvel_m[d0:d1] = dq


# The sensors' errors of one control period, a row of MujocoPlant.sensor_noise_table, by block.
@njit(cache=True)
def noise_columns(N):
    """The first column of each block of a sensor_noise_table row for N joints: (the torque
    sensors' additive error (N), the measured twist's noise (6), the torque sensors' gain (N),
    the joint rates' noise (N), the wrist wrenches' noise (6n)); the row is 3N + 6 + 6n wide."""
    return 0, N, N + 6, 2 * N + 6, 3 * N + 6
