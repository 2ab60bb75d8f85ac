"""What every controller returns for one control step (:class:`Command`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..geometry import Array
from .law import LawTerms, lyapunov_terms


@dataclass
class Command:
    """One control step's output.

    Attributes:
        tau: joint torques to send, (N,) [N m] (the tau block of u_c).
        h_c: commanded grasp wrenches, (6n,) (the h block of u_c).
        u_c: the full [h_c; tau], (6n+N,).
        terms: the law terms (e, z_1, z_2, ...). u_hat: the estimate used, (6n+N,).
        du_hat: its rate, (6n+N,). lyapunov: the error part of V_A.
        x_r, dx_r: the load-pose reference and its rate at this step, (6,).
        allocation: what the allocation layer did (coopmanip.control.allocation.
            AllocationStep), or None without the layer; tau is then the allocated torque.
    """

    tau: Array
    h_c: Array
    u_c: Array
    terms: LawTerms
    u_hat: Array
    du_hat: Array
    lyapunov: dict[str, float] = field(default_factory=dict)
    x_r: Array | None = None
    dx_r: Array | None = None
    allocation: Any = None

    @classmethod
    def without_estimate(
        cls, h: Array, tau: Array, terms: LawTerms, x_r: Array, dx_r: Array
    ) -> Command:
        """The command of a law that estimates nothing (u^ and its rate zero, V's error part
        from its terms alone)."""
        zeros = np.zeros(h.shape[0] + tau.shape[0])
        lyap = lyapunov_terms(terms, None)
        return cls(tau=tau, h_c=h, u_c=np.concatenate([h, tau]), terms=terms, u_hat=zeros,
                   du_hat=zeros, lyapunov=lyap, x_r=x_r, dx_r=dx_r)  # fmt: skip
