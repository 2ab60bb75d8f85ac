"""Compiled (numba) numerics shared by the model, the plant and the control kernels.

Small fixed-size arithmetic (3x3, 6x6, per-arm blocks) costs microseconds per numpy call but
well under one compiled; these kernels implement formulas stated in SPEC.md and are held by
tests against the plain numpy implementations (coopmanip.geometry, coopmanip.model.team).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# ruff: noqa: N803, N806  (the paper's upper-case matrix names)


@njit(cache=True)
def wrap(a: float) -> float:
    w = (a + math.pi) % (2.0 * math.pi) - math.pi
    return math.pi if w == -math.pi else w


# -- small dense linear algebra -------------------------------------------------------------
# Plain loops: for the 3x3 to 6x12 blocks of one control step they beat numba's BLAS/LAPACK
# calls (which copy to contiguous/Fortran order and allocate per call) several times over, and
# they take strided views (blocks of J, B) without copies. Tested against numpy.


@njit(cache=True)
def mv(A, x):
    """A x, A (m, n), x (n,) -> (m,)."""
    m, n = A.shape
    y = np.empty(m)
    for i in range(m):
        acc = 0.0
        for j in range(n):
            acc += A[i, j] * x[j]
        y[i] = acc
    return y


@njit(cache=True)
def mtv(A, x):
    """A^T x, A (m, n), x (m,) -> (n,)."""
    m, n = A.shape
    y = np.zeros(n)
    for i in range(m):
        xi = x[i]
        for j in range(n):
            y[j] += A[i, j] * xi
    return y


@njit(cache=True)
def mv_into(out, o, A, x):
    """out[o : o + m] = A x, in place (no temporaries), A (m, n), x (n,)."""
    m, n = A.shape
    for i in range(m):
        acc = 0.0
        for j in range(n):
            acc += A[i, j] * x[j]
        out[o + i] = acc


@njit(cache=True)
def mtv_add(out, o, A, x, scale):
    """out[o : o + n] += scale A^T x, in place, A (m, n), x (m,)."""
    m, n = A.shape
    for i in range(m):
        xi = scale * x[i]
        for j in range(n):
            out[o + j] += A[i, j] * xi


@njit(cache=True)
def mm(A, B):
    """A B, A (m, k), B (k, n) -> (m, n)."""
    m, kk = A.shape
    n = B.shape[1]
    C = np.zeros((m, n))
    for i in range(m):
        for k in range(kk):
            a = A[i, k]
            for j in range(n):
                C[i, j] += a * B[k, j]
    return C


@njit(cache=True)
def cholesky(A):
    """Lower Cholesky factor L of a symmetric positive definite A (n, n), A = L L^T. A matrix
    that is not positive definite gives NaN entries (which the loop's check then catches as a
    non-finite command) instead of an exception."""
    n = A.shape[0]
    L = np.zeros((n, n))
    for j in range(n):
        d = A[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k]
        L[j, j] = math.sqrt(d) if d > 0.0 else math.nan
        for i in range(j + 1, n):
            acc = A[i, j]
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            L[i, j] = acc / L[j, j]
    return L


@njit(cache=True)
def cholesky_solve(L, b):
    """x with L L^T x = b, b (n,)."""
    n = L.shape[0]
    y = np.empty(n)
    for i in range(n):
        acc = b[i]
        for k in range(i):
            acc -= L[i, k] * y[k]
        y[i] = acc / L[i, i]
    x = np.empty(n)
    for i in range(n - 1, -1, -1):
        acc = y[i]
        for k in range(i + 1, n):
            acc -= L[k, i] * x[k]
        x[i] = acc / L[i, i]
    return x


@njit(cache=True)
def spd_solve(A, b):
    """A^-1 b for symmetric positive definite A (n, n), b (n,)."""
    return cholesky_solve(cholesky(A), b)


@njit(cache=True)
def spd_inverse(A):
    """A^-1 for symmetric positive definite A (n, n)."""
    n = A.shape[0]
    L = cholesky(A)
    out = np.empty((n, n))
    e = np.zeros(n)
    for j in range(n):
        e[j] = 1.0
        out[:, j] = cholesky_solve(L, e)
        e[j] = 0.0
    return out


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


@njit(cache=True)
def symmetrize_upper(M):
    """The symmetric matrix whose upper triangle is M's (crba fills only that), C order."""
    N = M.shape[0]
    out = np.empty((N, N))
    for i in range(N):
        for j in range(i, N):
            out[i, j] = M[i, j]
            out[j, i] = M[i, j]
    return out


@njit(cache=True)
def cross3(a, b):
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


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
def sinusoid_reference(t, x0, amplitude, period_s, phase_rad, blend_s):
    """coopmanip.control.reference.Sinusoid.__call__, compiled: x0 + s(t) A sin(w t + phase),
    s the quintic blend-in over blend_s; returns x, dx, ddx (6,) each."""
    if blend_s <= 0.0 or t >= blend_s:
        s, ds, dds = 1.0, 0.0, 0.0
    elif t <= 0.0:
        s, ds, dds = 0.0, 0.0, 0.0
    else:
        a = t / blend_s
        s = a**3 * (10.0 - 15.0 * a + 6.0 * a * a)
        ds = 30.0 * a * a * (1.0 - a) ** 2 / blend_s
        dds = 60.0 * a * (1.0 - a) * (1.0 - 2.0 * a) / (blend_s * blend_s)
    x = np.empty(6)
    dx = np.empty(6)
    ddx = np.empty(6)
    for k in range(6):
        w = 2.0 * math.pi / period_s[k]
        arg = w * t + phase_rad[k]
        f = amplitude[k] * math.sin(arg)
        df = amplitude[k] * w * math.cos(arg)
        ddf = -amplitude[k] * w * w * math.sin(arg)
        x[k] = x0[k] + s * f
        dx[k] = ds * f + s * df
        ddx[k] = dds * f + 2.0 * ds * df + s * ddf
    return x, dx, ddx


@njit(cache=True)
def sinusoid_table(times, x0, amplitude, period_s, phase_rad, blend_s):
    """sinusoid_reference at each of times (K,), stacked as (K, 18) rows [x, dx, ddx]."""
    out = np.empty((times.shape[0], 18))
    for k in range(times.shape[0]):
        x, dx, ddx = sinusoid_reference(times[k], x0, amplitude, period_s, phase_rad, blend_s)
        out[k, :6] = x
        out[k, 6:12] = dx
        out[k, 12:] = ddx
    return out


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


# Torque rules: the joint-torque disturbances in compiled form, one row each of
# (kind, joint index k in gamma, t_start_s, t_end_s, value), applied in order.
RULE_SATURATE = 0  # tau_k <- clip(tau_k, -value, value); effect: the torque removed
RULE_BIAS = 1  # tau_k <- tau_k + value; effect: value
RULE_ZERO = 2  # tau_k <- 0 (a free joint failure); effect: the commanded torque
RULE_RECORD = 3  # tau_k unchanged (a locked joint: it acts against the brake); effect: tau_k


@njit(cache=True)
def apply_torque_rules(t, tau, rules, effect):
    """Apply the active rules (rows of ``rules``, (R, 5)) to tau (N,) in place, in order, and
    add each one's effect into ``effect`` (N,). Holds coopmanip.disturbances' ``apply`` chain
    (tested)."""
    for r in range(rules.shape[0]):
        if not (rules[r, 2] <= t < rules[r, 3]):
            continue
        kind, k, value = int(rules[r, 0]), int(rules[r, 1]), rules[r, 4]
        if kind == RULE_SATURATE:
            out = min(max(tau[k], -value), value)
            effect[k] += tau[k] - out
            tau[k] = out
        elif kind == RULE_BIAS:
            tau[k] += value
            effect[k] += value
        elif kind == RULE_ZERO:
            effect[k] += tau[k]
            tau[k] = 0.0
        else:
            effect[k] += tau[k]
