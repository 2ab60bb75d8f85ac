"""The allocation QP (the package's docstring): the correction's columns D (internal wrenches,
and null-space torques of redundant arms), its cost, and the solve with its least violation
when no correction is feasible."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import daqp
import numpy as np
from numba import njit

from ...geometry import Array
from ...linalg import consistent_inverse, mm, mv

# ruff: noqa: N803, N806  (the paper's upper-case matrix names)


STATUS_NONE, STATUS_CORRECTED, STATUS_LEAST_VIOLATION = 0, 1, 2

LEAST_VIOLATION_REG = 1e-6  # weight of |D z|^2_W beside |s|^2_W when infeasible

# A redundant arm's null-space torque costs (1 + NULL_SPACE_COST) x the weighted joint-torque
# change it makes, an internal wrench 1 x: null-space torques drive the arm's self-motion, which
# the posture task then pulls back, and a fast self-motion moves the load through what one
# control period does not resolve, so they are the last resort. Measured with a dead joint 2 of
# arm 1 over [4, 6) s: on the panda scene, at cost 0 the load moved 4.1 mm RMS over [4, 7) s,
# at 100 0.009 mm; on the panda-jaco2 scene (the Panda's shoulder) at 100 1.18 mm, at 1000 and
# at 1e6 0.010 mm.
NULL_SPACE_COST = 1000.0

DAQP_OPTIMAL = (1, 2)  # DAQP's exit flags for an optimal (2: soft-optimal) solution


@njit(cache=True)
def allocation_columns(offs):
    """How many freedoms the allocation QP has for arms with column offsets offs (n+1,):
    6(n-1) internal wrenches and, per redundant arm, n_i - 6 null-space torques."""
    n = offs.shape[0] - 1
    k = 6 * (n - 1)
    for i in range(n):
        k += max(offs[i + 1] - offs[i] - 6, 0)
    return k


@njit(cache=True)
def allocation_map(J, B, offs, r):
    """D = [J^T N_G, Z], (N, allocation_columns(offs)): the joint torques of the internal
    wrenches (internal_torque_map) and, for each redundant arm i, an orthonormal basis Z_i
    (n_i, n_i - 6) of its null-space torques, the range of N_i^T = I - J_i^T Jbar_i^T (theory
    §14; Jbar_i^T Z_i = 0, so A Z = 0: the load and the grasp wrenches do not see them, the
    arm's self-motion does, and the posture task of coopmanip.control.rigid_grasp pulls it
    back). In the QP each column costs the joint-torque change it makes, weighted by
    1 / limit^2, and a null-space column NULL_SPACE_COST times more (solve_allocation's
    ``internal``). With 6-DoF arms, D = internal_torque_map(J, offs, r)."""
    n = r.shape[0]
    N = J.shape[1]
    Dint = internal_torque_map(J, offs, r)
    k = allocation_columns(offs)
    if k == Dint.shape[1]:
        return Dint
    D = np.zeros((N, k))
    D[:, : Dint.shape[1]] = Dint
    c = Dint.shape[1]
    for i in range(n):
        a0, a1 = offs[i], offs[i + 1]
        m = a1 - a0
        if m <= 6:
            continue
        Ji = J[6 * i : 6 * i + 6, a0:a1]
        Jbar, _ = consistent_inverse(Ji, B[a0:a1, a0:a1])
        # N = I - Jbar J, whose rows are N^T's columns (contiguous: np.dot on a column copied
        # it, and numba warned at every compile; the products and sums are the same)
        Nr = np.eye(m) - mm(Jbar, np.ascontiguousarray(Ji))
        got = 0
        while got < m - 6:  # Gram-Schmidt on N^T's columns, the largest remaining first
            best, bj = -1.0, 0
            for j in range(m):
                v = Nr[j]
                nv = np.sqrt(np.sum(v * v))
                if nv > best:
                    best, bj = nv, j
            v = Nr[bj] / best
            D[a0:a1, c + got] = v
            for j in range(m):  # remove v from every column
                Nr[j] -= v * np.dot(v, Nr[j])
            got += 1
        c += m - 6
    return D


@njit(cache=True)
def internal_torque_map(J, offs, r):
    """D = J^T N_G, (N, 6(n-1)), with N_G of :func:`coopmanip.model.rigid_chain.
    internal_wrench_basis` (column block j-1: h_j = e, h_1 = -G_1^-1 G_j e), block by block.

    J (6n, N) stacked grasp Jacobians; offs (n+1,) arm column offsets; r (n, 3)."""
    n = r.shape[0]
    N = J.shape[1]
    D = np.zeros((N, 6 * (n - 1)))
    a0, a1 = offs[0], offs[1]
    for j in range(1, n):
        c = 6 * (j - 1)
        # -G_1^-1 G_j = -[[I, 0], [S(r_j - r_1), I]]
        d = r[j] - r[0]
        S = np.array([[0.0, -d[2], d[1]], [d[2], 0.0, -d[0]], [-d[1], d[0], 0.0]])
        b0, b1 = offs[j], offs[j + 1]
        for col in range(a0, a1):  # arm 1's rows of D: J_1^T (-G_1^-1 G_j)
            for e in range(6):
                acc = -J[e, col]
                if e < 3:
                    for m in range(3):
                        acc -= J[3 + m, col] * S[m, e]
                D[col, c + e] = acc
        for col in range(b0, b1):  # arm j's rows: J_j^T
            for e in range(6):
                D[col, c + e] = J[6 * j + e, col]
    return D


@njit(cache=True)
def allocation_hessian(D, limits, internal, H):
    """The allocation QP's cost, written into H (m, m): D^T W D + 1e-12 I with W =
    diag(1 / max(limit, 1e-9)^2), and the diagonal of each column from ``internal`` on (the
    null-space torques of allocation_map) NULL_SPACE_COST times more on top. One form, used
    by solve_allocation and by the compiled loop's allocation step."""
    N, m = D.shape
    w = np.empty(N)
    for i in range(N):
        li = max(limits[i], 1e-9)
        w[i] = 1.0 / (li * li)
    for a in range(m):
        for b in range(a, m):
            acc = 0.0
            for i in range(N):
                acc += D[i, a] * w[i] * D[i, b]
            H[a, b] = acc
            H[b, a] = acc
        H[a, a] += 1e-12
    for a in range(internal, m):
        H[a, a] += NULL_SPACE_COST * H[a, a]


class WarmQP:
    """DAQP kept set up between the allocation QPs of one run (``daqp.Model``): the workspace
    is allocated once and each solve starts from the previous active set, where
    ``daqp.solve`` sets up, factors and frees on every call. The QP is strictly convex, so
    the warm start changes the path to the optimum, not the optimum: on the panda scene's
    3809 QP steps the two agreed bit for bit, in the paper-faults campaigns 4 of 1650 runs
    moved in the 12th or 13th digit, and tests/test_allocation.py holds them equal to 1e-12
    along a drifting sequence of problems with infeasible ones between. Measured in that
    loop: 9.9 us a solve against 17.6 (medians; docs/speed.md). An update DAQP refuses (it
    returns < 0) sets the workspace up again."""

    def __init__(self) -> None:
        self._model: Any = None

    def solve(self, H: Array, f: Array, D: Array, upper: Array, lower: Array) -> tuple[Array, int]:
        """(z, DAQP's exit flag) of min 1/2 z^T H z + f^T z, lower <= D z <= upper."""
        if self._model is None or self._model.update(H=H, f=f, A=D, bupper=upper, blower=lower) < 0:
            self._model = daqp.Model()
            self._model.setup(H, f, D, upper, lower)
        z, _, flag, _ = self._model.solve()
        return np.asarray(z, float), int(flag)


@dataclass(frozen=True)
class AllocationResult:
    """One allocation. tau (N,): what is sent; z (6(n-1),): the internal-wrench coordinates
    (D z the torque change, N_G z the internal wrench it adds); status: 0 nothing needed,
    1 corrected inside the bounds, 2 infeasible (least violation); slack_nm: the largest bound
    violation of tau [N m] (0 unless status 2)."""

    tau: Array
    z: Array
    status: int
    slack_nm: float


def solve_allocation(
    tau_c: Array, D: Array, lo: Array, hi: Array, limits: Array, internal: int | None = None
) -> AllocationResult:
    """The allocation QP of the module docstring for the command tau_c (N,), D (N, m), bounds
    lo, hi (N,), limits (N,) (the weights W = diag(1/limit^2)). Never raises on infeasibility.
    internal: how many of D's columns are internal wrenches (allocation_map: the rest are
    null-space torques, which cost NULL_SPACE_COST more); None: all of them."""
    N, m = D.shape
    w = 1.0 / np.maximum(np.asarray(limits, float), 1e-9) ** 2
    D = np.ascontiguousarray(D, dtype=float)
    H = np.empty((m, m))
    allocation_hessian(D, np.asarray(limits, float), m if internal is None else internal, H)
    upper, lower = hi - tau_c, lo - tau_c
    z, _, flag, _ = daqp.solve(H, np.zeros(m), D, upper, lower)
    if flag in DAQP_OPTIMAL:
        # feasible: inside the bounds to DAQP's primal tolerance (~1e-15 N m here)
        # (D z by linalg.mv, as the compiled loop's allocation step: both round alike)
        z = np.asarray(z, float)
        return AllocationResult(tau_c + mv(D, z), z, STATUS_CORRECTED, 0.0)
    # infeasible: least violation, variables [z; s]
    Hf = np.zeros((m + N, m + N))
    Hf[:m, :m] = LEAST_VIOLATION_REG * H
    Hf[m:, m:] = np.diag(w)
    Hf[m:, m:] += 1e-12 * np.eye(N)
    Af = np.hstack([D, -np.eye(N)])
    x, _, flag2, _ = daqp.solve(Hf, np.zeros(m + N), Af, upper, lower)
    if flag2 not in DAQP_OPTIMAL:  # cannot happen for this always-feasible QP; be safe
        x = np.zeros(m + N)
    z = np.asarray(x[:m], float)
    tau = tau_c + mv(D, z)
    slack = float(max(0.0, np.max(tau - hi), np.max(lo - tau)))
    return AllocationResult(tau, z, STATUS_LEAST_VIOLATION, slack)
