"""What every controller returns for one control step (:class:`Command`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..geometry import Array
from .law import LawTerms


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
