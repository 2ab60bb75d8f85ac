"""Small dense linear algebra, compiled (numba), for the 3x3 to 6x12 blocks of one control step.

Plain loops: for these sizes they beat numba's BLAS/LAPACK calls (which copy to contiguous or
Fortran order and allocate per call) several times over, and they take strided views (blocks
of J, B) without copies. Held against numpy by tests/test_compiled.py.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# ruff: noqa: N803, N806  (the paper's upper-case matrix names)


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
def cholesky_solve_into(L, b, out):
    """out (n,) = x with L L^T x = b, b (n,): forward, then back substitution in out."""
    n = L.shape[0]
    for i in range(n):
        acc = b[i]
        for k in range(i):
            acc -= L[i, k] * out[k]
        out[i] = acc / L[i, i]
    for i in range(n - 1, -1, -1):
        acc = out[i]
        for k in range(i + 1, n):
            acc -= L[k, i] * out[k]
        out[i] = acc / L[i, i]


@njit(cache=True)
def cholesky_solve(L, b):
    """x with L L^T x = b, b (n,)."""
    x = np.empty(L.shape[0])
    cholesky_solve_into(L, b, x)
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
def lu_solve(A, B):
    """X with A X = B for a square, nonsingular A (n, n) and B (n, m): Gaussian elimination with
    partial pivoting on copies (a singular A gives inf/NaN entries, which the loop's check then
    catches, instead of an exception)."""
    n = A.shape[0]
    M = A.copy()
    X = B.copy()
    m = X.shape[1]
    for c in range(n):
        p = c
        best = abs(M[c, c])
        for i in range(c + 1, n):
            if abs(M[i, c]) > best:
                best = abs(M[i, c])
                p = i
        if p != c:
            for j in range(n):
                M[c, j], M[p, j] = M[p, j], M[c, j]
            for j in range(m):
                X[c, j], X[p, j] = X[p, j], X[c, j]
        piv = M[c, c]
        for i in range(c + 1, n):
            f = M[i, c] / piv
            if f != 0.0:
                for j in range(c, n):
                    M[i, j] -= f * M[c, j]
                for j in range(m):
                    X[i, j] -= f * X[c, j]
    for c in range(n - 1, -1, -1):
        for j in range(m):
            acc = X[c, j]
            for k in range(c + 1, n):
                acc -= M[c, k] * X[k, j]
            X[c, j] = acc / M[c, c]
    return X


@njit(cache=True)
def consistent_inverse(Ji, Bi):
    """(Jbar, Lambda): the dynamically consistent inverse Jbar = B^-1 J^T Lambda (m, 6) of a
    full-row-rank J (6, m), m >= 6, and the operational-space inertia Lambda = (J B^-1 J^T)^-1
    (6, 6), B (m, m) symmetric positive definite (Khatib 1987; theory §14). J Jbar = I; with a
    square J, Jbar = J^-1 and Lambda = J^-T B J^-1."""
    # (written out with eight arrays made, against some forty for the same steps through
    # cholesky_solve, mm and spd_inverse: allocations were most of its cost, 3.4 us a call;
    # the operations and their order are theirs, so the results are the same bit for bit)
    m = Ji.shape[1]
    J = np.ascontiguousarray(Ji)
    L = cholesky(Bi)
    Yt = np.empty((6, m))  # (B^-1 J^T)^T, row by row
    for c in range(6):
        cholesky_solve_into(L, J[c], Yt[c])
    S = np.empty((6, 6))  # J B^-1 J^T, then symmetrised
    for a in range(6):
        for b in range(6):
            acc = 0.0
            for k in range(m):
                acc += J[a, k] * Yt[b, k]
            S[a, b] = acc
    for a in range(6):
        for b in range(a, 6):
            s = 0.5 * (S[a, b] + S[b, a])
            S[a, b] = s
            S[b, a] = s
    L6 = cholesky(S)
    Lt = np.empty((6, 6))  # (S^-1)^T = S^-1 row by row from the unit vectors
    e = np.zeros(6)
    for c in range(6):
        e[c] = 1.0
        cholesky_solve_into(L6, e, Lt[c])
        e[c] = 0.0
    Lam = Lt.T.copy()
    Jbar = np.empty((m, 6))
    for i in range(m):
        for j in range(6):
            acc = 0.0
            for k in range(6):
                acc += Yt[k, i] * Lam[k, j]
            Jbar[i, j] = acc
    return Jbar, Lam
