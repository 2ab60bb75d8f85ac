"""A per-joint momentum residual from wrist force/torque sensors (theory §13): what each joint
delivered, without joint torque sensors. The allocation layer's ``fused`` mode
(coopmanip.control.allocation) reads it as a virtual torque sensor per joint, beside the load-
space fault estimator of coopmanip.control.allocation.fault_observer.

**The residual.** Arm i's joints obey B_i ddq_i + b_i = tau_i + f_i - J_i^T h_i (theory §1:
h_i the wrench arm i applies to the load at its grasp point, in the world frame, J_i its
grasp Jacobian; f_i what the joints fail to deliver). With a wrist force/torque sensor
measuring h_i, everything but f is measured or the model's, so over each control period
[t_{j-1}, t_j], in which the torque sent at t_{j-1} acted,

    r_j = B (dq(t_j) - dq(t_{j-1})) / T_c + b + J^T h(t_j) - tau_sent      (B, b, J at t_{j-1})

is the fault averaged over the period: the generalized momentum's change p = B dq, less what
the model and the sensed wrench account for (the same Euler step as the plant's, so on exact
arms it is the fault to the plant's integration error). h(t_j) is the wrench the sensor
measured over that period (the loops' wrench is the last constraint solve's). The residual is
low-passed, r^ <- r^ + a (r_j - r^), a = 1 - exp(-K T_c): the discrete form of the momentum
observer dr^/dt = K (f - r^) (De Luca and Mattone, 2003), K the ``gain_per_s``; the
differentiated rate noise and the wrench noise are what K trades against delay (1/K).

The readable form, :func:`joint_residual_sample`, is one sample in numpy; the fast one,
:func:`advance_joint_residual`, keeps the previous step's terms in a flat state and is held to
it by tests/test_joint_residual.py.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ...geometry import Array

# ruff: noqa: N803, N806  (the paper's upper-case matrix names)


@njit(cache=True)
def joint_residual_state_size(N, m):
    """Size of the residual's state for N joints and m = 6n wrench rows: the previous step's
    B (N, N), J^T (N, m), b - B dq / T_c (N), the filtered residual (N) and a flag."""
    return N * N + N * m + 2 * N + 1


@njit(cache=True)
def joint_residual_views(st, N, m):
    """(B (N, N), J^T (N, m), c (N), r^ (N), [ready]): views of the state."""
    o = N * N
    Bp = st[:o].reshape((N, N))
    JTp = st[o : o + N * m].reshape((N, m))
    o += N * m
    return Bp, JTp, st[o : o + N], st[o + N : o + 2 * N], st[o + 2 * N : o + 2 * N + 1]


@njit(cache=True)
def advance_joint_residual(st, B, b, J, dq, h, sent_prev, dt, gain, delivered, raw):
    """One control step: with this step's measured dq (N,) and wrist wrenches h (m,), the
    residual of the last period from the previous step's terms, filtered; delivered (N,) gets
    sent_prev + r^ (the torque each joint delivered over the period), raw (N,) the period's
    residual r_j unfiltered. Then this step's B (N, N),
    b (N,), J (m, N) are kept for the next. Returns False on the first step (no period yet:
    delivered and raw are left alone)."""
    N = dq.shape[0]
    m = J.shape[0]
    Bp, JTp, c, r, ready = joint_residual_views(st, N, m)
    ok = ready[0] != 0.0
    if ok:
        a = 1.0 - math.exp(-gain * dt)
        for i in range(N):
            acc = c[i] - sent_prev[i]
            for j in range(N):
                acc += Bp[i, j] * dq[j] / dt
            for j in range(m):
                acc += JTp[i, j] * h[j]
            raw[i] = acc
            r[i] += a * (acc - r[i])
            delivered[i] = sent_prev[i] + r[i]
    for i in range(N):
        acc = b[i]
        for j in range(N):
            Bp[i, j] = B[i, j]
            acc -= B[i, j] * dq[j] / dt
        c[i] = acc
        for j in range(m):
            JTp[i, j] = J[j, i]
    if not ok:
        ready[0] = 1.0
    return ok


def joint_residual_sample(
    B: Array, b: Array, J: Array, dq_prev: Array, dq: Array, h: Array, sent: Array, dt: float
) -> Array:
    """The readable residual of one period (module docstring), unfiltered: B (dq - dq_prev) /
    T_c + b + J^T h - tau_sent, with B, b, J of the period's start."""
    return B @ (np.asarray(dq) - dq_prev) / dt + b + J.T @ h - sent
