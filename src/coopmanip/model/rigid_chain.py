"""The team as the closed chain it really is (theory §11, §14): rigid grasps, only tau acts.

For n arms with square, nonsingular grasp Jacobians J_i (6-DoF arms away from singularities),
eliminating the grasp wrenches h and the joint accelerations from (2a), (2b) and the rigid-grasp
kinematics J ddgamma + dJ dgamma = G^T dv_L + dG^T v_L gives

    M_t dv_L + b_t = A tau (+ w_ext)                                           (theory (11a))
    A   = G J^-T                       (6, N)   load-space effect of the joint torques
    M_t = M + A B A^T                  (6, 6)   symmetric positive definite
    b_t = b_L + A (b_R + B J^-1 (dG^T v_L - dJ dgamma)),  dG_i^T v_L = [w x (w x r_i); 0]
    h   = J^-T (tau - B ddgamma - b_R)          the grasp wrenches that result.

Internal wrenches: N_G (6n, 6(n-1)) is a basis of ker G; tau -> tau + J^T N_G z changes A tau by
A J^T N_G z = G N_G z = 0, so neither the load nor any joint moves differently: only the
internal (squeezing) wrench P_G h changes. This is the freedom the allocation layer
(:mod:`coopmanip.control.allocation`) uses to relieve a joint that cannot deliver its torque.

Redundant arms (n_i > 6, theory §14, Khatib's augmented object): with Lambda_i =
(J_i B_i^-1 J_i^T)^-1 and the dynamically consistent inverse Jbar_i = B_i^-1 J_i^T Lambda_i,

    A_i = G_i Jbar_i^T,  M_t = M + sum_i G_i Lambda_i G_i^T,
    b_t = b_L + sum_i G_i [Lambda_i (dG_i^T v_L - dJ_i dgamma_i) + Jbar_i^T b_R,i]     (14a)

which is (11a) with J_i^-1 replaced by Jbar_i (with a square J_i, Jbar_i = J_i^-1): both
forms below compute it so. Null-space torques tau_i -> tau_i + N_i^T tau_0, N_i^T = I -
J_i^T Jbar_i^T, leave A tau unchanged too (A N^T = 0): the arm's self-motion, which a posture
task owns (coopmanip.control.rigid_grasp).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from ..errors import ModelError
from ..geometry import Array, skew
from ..linalg import consistent_inverse as consistent_inverse_kernel
from ..linalg import cross3, lu_solve, mm
from .team import TeamQuantities, TeamState


def internal_wrench_basis(r: Array) -> Array:
    """N_G, (6n, 6(n-1)): column block j-1 (j = 2..n) is the internal wrench in which arm j
    pushes with a unit wrench e (at its grasp point) and arm 1 holds it: h_j = e,
    h_1 = -G_1^-1 G_j e, every other h_i = 0; so G N_G = 0 and the columns are independent.

    r: world vectors load CoM -> grasp point i, (n, 3)."""
    n = r.shape[0]
    out = np.zeros((6 * n, 6 * (n - 1)))
    G1_inv = np.eye(6)
    G1_inv[3:, :3] = -skew(r[0])
    for j in range(1, n):
        Gj = np.eye(6)
        Gj[3:, :3] = skew(r[j])
        c = 6 * (j - 1)
        out[:6, c : c + 6] = -G1_inv @ Gj
        out[6 * j : 6 * j + 6, c : c + 6] = np.eye(6)
    return out


@njit(cache=True)
def add_internal_wrench(r, z, out):
    """out (6n,) += N_G z (internal_wrench_basis(r) @ z, z (6(n-1),)) without forming N_G:
    block j-1 of z, e = (f, m), adds e to h_j and -G_1^-1 G_j e = -(f, m + (r_j - r_1) x f)
    to h_1. The compiled loop's form (the allocation step logs the internal wrench it adds)."""
    n = r.shape[0]
    for j in range(1, n):
        c = 6 * (j - 1)
        d = r[j] - r[0]
        f = z[c : c + 3]
        m = z[c + 3 : c + 6]
        dxf = cross3(d, f)
        for a in range(3):
            out[6 * j + a] += f[a]
            out[6 * j + 3 + a] += m[a]
            out[a] -= f[a]
            out[3 + a] -= m[a] + dxf[a]


@dataclass(frozen=True)
class RigidChain:
    """The rigid-chain quantities at one state (theory §11); shapes for n arms, N joints.

    Attributes:
        A (6, N): G J^-T. M_t (6, 6): M + A B A^T. b_t (6,): the bias of (11a).
        N_G (6n, 6(n-1)): basis of ker G. D (N, 6(n-1)): J^T N_G, the joint torques of the
            internal wrenches (A D = 0). J_inv (N, 6n): J^-1 (block-diagonal), for a redundant
            arm its block Jbar_i (theory (14a)).
    """

    A: Array
    M_t: Array
    b_t: Array
    N_G: Array
    D: Array
    J_inv: Array

    def load_acceleration(self, tau: Array, w_ext: Array | None = None) -> Array:
        """dv_L from (11a) for joint torques tau (N,) and an external load wrench (6,)."""
        rhs = self.A @ tau - self.b_t
        if w_ext is not None:
            rhs = rhs + w_ext
        return np.asarray(np.linalg.solve(self.M_t, rhs), dtype=np.float64)


def consistent_inverse(Ji: Array, Bi: Array) -> tuple[Array, Array]:
    """(Jbar, Lambda) of an arm with J_i (6, m) of full row rank and inertia B_i (m, m): the
    dynamically consistent inverse Jbar = B^-1 J^T Lambda and the operational-space inertia
    Lambda = (J B^-1 J^T)^-1 (module docstring; the readable form of
    coopmanip.linalg.consistent_inverse, held equal by tests/test_redundant.py)."""
    BiJt = np.linalg.solve(Bi, Ji.T)
    Lam = np.linalg.inv(Ji @ BiJt)
    Lam = 0.5 * (Lam + Lam.T)
    return BiJt @ Lam, Lam


def grasp_jacobian_blocks(q: TeamQuantities, arm_slices: list[slice]) -> None:
    """Raise ModelError unless every arm has at least 6 joints: the rigid-chain form (11a) /
    (14a) eliminates the joint accelerations through J_i^-1 or the dynamically consistent
    inverse, which needs J_i of full row rank 6."""
    for i, sl in enumerate(arm_slices):
        if sl.stop - sl.start < 6:
            raise ModelError(
                f"the rigid-chain quantities need grasp Jacobians of full row rank: arm {i} "
                f"has {sl.stop - sl.start} joints (at least 6 are needed)"
            )


def rigid_chain(q: TeamQuantities, s: TeamState, arm_slices: list[slice]) -> RigidChain:
    """A, M_t, b_t, N_G, J^T N_G at the state s whose model quantities are q (theory (11a);
    (14a) for redundant arms: J_inv then holds each arm's dynamically consistent inverse
    Jbar_i = B_i^-1 J_i^T Lambda_i, with which A = G Jbar^T, M_t = M + A B A^T =
    M + sum_i G_i Lambda_i G_i^T and b_t = b_L + A (b_R + B Jbar (dG^T v_L - dJ dgamma)) are
    (14a)'s, written as (11a) is).

    Raises ModelError for an arm of fewer than 6 joints or a J_i that is singular."""
    grasp_jacobian_blocks(q, arm_slices)
    n, N = q.n, q.N
    J_inv = np.zeros((N, 6 * n))
    for i, sl in enumerate(arm_slices):
        Ji = q.J[6 * i : 6 * i + 6, sl]
        cond = np.linalg.cond(Ji)
        if not np.isfinite(cond) or cond > 1e8:
            raise ModelError(f"arm {i}'s grasp Jacobian is singular (condition number {cond:.3g})")
        if sl.stop - sl.start == 6:
            J_inv[sl, 6 * i : 6 * i + 6] = np.linalg.inv(Ji)
        else:
            J_inv[sl, 6 * i : 6 * i + 6] = consistent_inverse(Ji, q.B[sl, sl])[0]
    A = q.G @ J_inv.T
    M_t = q.M + A @ q.B @ A.T
    omega = s.v_L[3:]
    dGv = np.zeros(6 * n)  # dG^T v_L: [omega x (omega x r_i); 0] per arm
    for i in range(n):
        dGv[6 * i : 6 * i + 3] = np.cross(omega, np.cross(omega, q.r[i]))
    b_t = q.b_L + A @ (q.b_R + q.B @ (J_inv @ (dGv - q.dJ @ s.dq)))
    N_G = internal_wrench_basis(q.r)
    return RigidChain(A=A, M_t=0.5 * (M_t + M_t.T), b_t=b_t, N_G=N_G, D=q.J.T @ N_G, J_inv=J_inv)


@njit(cache=True)
def grasp_inverse_times(Ji, Bi, X):
    """J_i^-1 X for a square J_i (6, 6) (Gaussian elimination, as always), Jbar_i X for a
    redundant arm's J_i (6, m > 6), Jbar_i the dynamically consistent inverse with the arm's
    inertia Bi (m, m) (theory (14a)); X (6, k)."""
    if Ji.shape[1] == 6:
        return lu_solve(np.ascontiguousarray(Ji), X)
    Jbar, _ = consistent_inverse_kernel(Ji, Bi)
    return mm(Jbar, np.ascontiguousarray(X))


@njit(cache=True)
def rigid_chain_terms(offs, M, b_L, G, J, dJ, B, b_R, r, v_L, dq):
    """The compiled form of :func:`rigid_chain`'s A, M_t and b_t (held equal by
    tests/test_fault_observer.py): offs (n+1,) arm column offsets, M (6, 6) and b_L (6,) the
    load's inertia and bias, G (6, 6n), J and dJ (6n, N), B (N, N) (block-diagonal by arm),
    b_R (N,), r (n, 3), v_L (6,) the load's world twist, dq (N,). Arm by arm, with
    X_i = J_i^-1 G_i^T (the rows of A^T of arm i; Jbar_i G_i^T for a redundant arm, (13a)):
    A B A^T = sum X_i^T B_i X_i. A singular J_i gives non-finite values (the caller's
    check)."""
    n = offs.shape[0] - 1
    N = dq.shape[0]
    A = np.zeros((6, N))
    Mt = M.copy()
    bt = b_L.copy()
    om = v_L[3:]
    for i in range(n):
        a0, a1 = offs[i], offs[i + 1]
        m = a1 - a0
        Ji = J[6 * i : 6 * i + 6, a0:a1]
        Bi = B[a0:a1, a0:a1]
        # one solve for both right-hand sides, [G_i^T | dG_i^T v_L - dJ_i dq_i] (6, 7):
        # X = J_i^-1 G_i^T (m, 6), and y for b_R + B J^-1 (dG^T v_L - dJ dq), with
        # dG_i^T v_L = [w x (w x r_i); 0] (column by column the same arithmetic as two solves)
        R = np.empty((6, 7))
        R[:, :6] = G[:, 6 * i : 6 * i + 6].T
        wr = cross3(om, cross3(om, r[i]))
        for e in range(6):
            acc = wr[e] if e < 3 else 0.0
            for c in range(a0, a1):
                acc -= dJ[6 * i + e, c] * dq[c]
            R[e, 6] = acc
        XY = grasp_inverse_times(Ji, Bi, R)  # (m, 7)
        X = XY[:, :6]
        y = XY[:, 6]
        arm = np.empty(m)
        for j in range(m):
            acc = b_R[a0 + j]
            for c in range(m):
                acc += Bi[j, c] * y[c]
            arm[j] = acc
        BX = np.zeros((m, 6))
        for j in range(m):
            for c in range(m):
                bjc = Bi[j, c]
                for e in range(6):
                    BX[j, e] += bjc * X[c, e]
        for a in range(6):
            acc_b = 0.0
            for j in range(m):
                A[a, a0 + j] = X[j, a]
                acc_b += X[j, a] * arm[j]
            bt[a] += acc_b
            for e in range(a, 6):
                acc = 0.0
                for j in range(m):
                    acc += X[j, a] * BX[j, e]
                Mt[a, e] += acc
                if e != a:
                    Mt[e, a] += acc
    return A, Mt, bt
