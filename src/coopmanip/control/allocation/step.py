"""The compiled step of the allocation layer around any law's kernel: the friction compensation,
the accommodation of a bias, the bounds' check, and the bounds of each mode (layer_bounds)."""

from __future__ import annotations

import math

from numba import njit

# ruff: noqa: N803, N806  (the paper's upper-case matrix names)


@njit(cache=True)
def friction_compensation(tau, dq, coulomb, viscous, eps):
    """Add c tanh(dq / eps) + v dq to tau (N,) in place (coulomb, viscous: (N,))."""
    for k in range(tau.shape[0]):
        tau[k] += coulomb[k] * math.tanh(dq[k] / eps) + viscous[k] * dq[k]


@njit(cache=True)
def accommodate(tau, f, limit):
    """The command of a joint that adds f to what it is sent: tau - f, within +-limit."""
    return min(limit, max(-limit, tau - f))


@njit(cache=True)
def breaks_bounds(tau, capacity):
    """True when some |tau_k| exceeds its capacity."""
    for k in range(tau.shape[0]):
        if abs(tau[k]) > capacity[k]:
            return True
    return False
