"""A controller's compiled form, and how the compiled loop reaches its kernel without knowing it.

Every compiled law has one signature::

    kernel(m, xr, dxr, ddxr, e_I, u_hat, P) -> (u_c, du^/dt, e_P, e_D, z1, z2, u^ used)

m: the model quantities at the measured state (:class:`ModelQuantities`, the same record for
every law); (xr, dxr, ddxr): the reference row; (e_I, u_hat): the law's state (read only); P:
the law's own parameters, a named record (a ``typing.NamedTuple`` of arrays, floats and bools,
one class per law). u_c = [h_c; tau] (6n + N,); the u^ used is u_hat itself (read it before
the Euler update) or zeros.

A controller hands the loop a :class:`CompiledLaw` (its kernel and its record). Constructing
one binds the record's class to the kernel (one class, one kernel: binding another is an error
naming both), and the loop calls :func:`law_kernel`, which numba resolves *at compile time*
from the record's type: the compiled loop is specialised per kernel, cached on disk like any
other function, and holds no law code and no switch. Measured alternatives (numba 0.68, this
machine): a kernel passed as a first-class dispatcher argument costs ~10 us a call from Python
(its type resolved on every call) and numba never caches a function that takes one; a closure
per kernel is not cached either. The type dispatch is cached and costs nothing per step.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numba import njit
from numba.core.errors import TypingError
from numba.core.registry import CPUDispatcher
from numba.extending import overload

from ..errors import CoopmanipError
from ..geometry import Array
from ..model.rigid_chain import rigid_chain_terms
from ..model.team import GRAVITY_MPS2

# ruff: noqa: N815  (the paper's upper-case matrix names as record fields)


class ModelQuantities(NamedTuple):
    """The model at one measured state, as every compiled law receives it (the names of
    :class:`coopmanip.model.team.TeamQuantities` and of the measurement).

    offs (n+1,): arm offsets into the joints; mass, grav: the load's mass and gravity; r_b (n, 3):
    the grasp points in the load frame; R, T, Ti, dT: the load's attitude, its rate map, its
    inverse and derivative; deta: attitude rates; I_w: world inertia; b_L: the load's bias
    wrench; G, Gp: the grasp matrix and its pseudoinverse; J, dJ: the grasp frames' Jacobians
    and derivative; B, b_R: the arms' inertia and bias torques; r (n, 3): the grasp points from
    the load in world; p: the grasp points; p_L, eta, v_L: the load's pose and twist; q, dq: the
    joints; q_nom: the posture of redundant arms (TeamModel.q_nominal); A (6, N), Mt (6, 6),
    bt (6,): the rigid-chain terms at this state (coopmanip.model.rigid_chain.rigid_chain_terms)
    when the loop has computed them (the observed and fused allocation layers need them each
    step; a law that needs them too reads them here instead of solving again), else A (6, 0),
    Mt and bt empty (:func:`no_terms`).
    """

    offs: Array
    mass: float
    grav: float
    r_b: Array
    R: Array
    T: Array
    Ti: Array
    dT: Array
    deta: Array
    I_w: Array
    b_L: Array
    G: Array
    Gp: Array
    J: Array
    dJ: Array
    B: Array
    b_R: Array
    r: Array
    p: Array
    p_L: Array
    eta: Array
    v_L: Array
    q: Array
    dq: Array
    q_nom: Array
    A: Array
    Mt: Array
    bt: Array


@njit(cache=True)
def no_terms():
    """The (A, Mt, bt) of a record without the rigid-chain terms (compiled: the loop's
    layer_terms returns them too)."""
    return np.zeros((6, 0)), np.zeros((0, 0)), np.zeros(0)


def model_quantities(team: Any, s: Any, q: Any, terms: bool = False) -> ModelQuantities:
    """The record of a TeamModel ``team`` at state ``s`` with quantities ``q`` (TeamQuantities),
    from Python: what the compiled loop builds inside control_step (for tests and callers of a
    kernel outside the loop); with the rigid-chain terms when ``terms``."""
    T_inv = q.T_inv if q.T_inv is not None else np.linalg.inv(q.T)
    I_w = q.I_w if q.I_w is not None else q.M[3:, 3:]
    A, Mt, bt = no_terms()
    if terms:
        A, Mt, bt = rigid_chain_terms(
            team.arm_offsets, q.M, q.b_L, q.G, q.J, q.dJ, q.B, q.b_R, q.r, s.v_L, s.dq
        )
    return ModelQuantities(
        team.arm_offsets, float(team.mass_kg), GRAVITY_MPS2, team.r_b, q.R_L, q.T, T_inv, q.dT,
        q.deta, I_w, q.b_L, q.G, q.G_pinv, q.J, q.dJ, q.B, q.b_R, q.r, q.p, s.p_L, s.eta_L,
        s.v_L, s.q, s.dq, team.q_nominal, A, Mt, bt,
    )  # fmt: skip


class KernelError(CoopmanipError, TypeError):
    """A compiled form that is not one: no compiled kernel, no record, or a record of another
    law's kernel."""


def f64(values: Any, size: int, name: str = "field") -> Array:
    """A record's float field: a contiguous float64 array of exactly ``size`` values (one
    type for every record of a class, so one compiled specialisation); KernelError otherwise."""
    a = np.ascontiguousarray(np.atleast_1d(np.asarray(values, float)).ravel())
    if a.size != size:
        raise KernelError(f"{name} has {a.size} values, the record wants {size}")
    return a


# the record class of each law -> its kernel (filled by CompiledLaw; read at compile time)
_KERNELS: dict[type, Any] = {}


def bind_kernel(record: type, kernel: Any, owner: str) -> None:
    """Bind a parameter record's class to its kernel; KernelError naming ``owner`` when the
    kernel is not compiled, the class is no NamedTuple, or it is bound to another kernel."""
    if not isinstance(kernel, CPUDispatcher):
        raise KernelError(f"{owner}: the compiled law's kernel {kernel!r} is not an njit function")
    if not (issubclass(record, tuple) and hasattr(record, "_fields")):
        raise KernelError(f"{owner}: the compiled law's parameters {record!r} are no NamedTuple")
    bound = _KERNELS.setdefault(record, kernel)
    if bound is not kernel:
        raise KernelError(
            f"{owner}: the record {record.__name__} is the parameters of "
            f"{bound.py_func.__qualname__}, not of {kernel.py_func.__qualname__}"
        )


@dataclass(frozen=True)
class CompiledLaw:
    """A controller's compiled form: its kernel (module docstring's signature) and its
    parameters, a named record whose class is bound to that kernel."""

    kernel: Any
    params: Any
    owner: str = "controller"

    def __post_init__(self) -> None:
        bind_kernel(type(self.params), self.kernel, self.owner)


def law_kernel(m, xr, dxr, ddxr, e_I, u_hat, P):  # noqa: N803
    """The kernel bound to ``type(P)``, called (compiled code only: numba resolves it when it
    compiles the caller; there is no Python form)."""
    raise NotImplementedError("law_kernel runs in compiled code only")


@overload(law_kernel)
def _law_kernel(m, xr, dxr, ddxr, e_I, u_hat, P):  # noqa: N803
    kernel = _KERNELS.get(getattr(P, "instance_class", type(None)))
    if kernel is None:
        raise TypingError(f"no compiled kernel is bound to the parameter record {P}")

    def call(m, xr, dxr, ddxr, e_I, u_hat, P):  # noqa: N803
        return kernel(m, xr, dxr, ddxr, e_I, u_hat, P)

    return call
